"""Result files of a fibre solution: a self-describing xarray dataset, netCDF and VTK output.

Plain functions of arrays, independent of the solver:

- :func:`build_dataset` collects positions, quaternions and optional nodal fields into an
  :class:`xarray.Dataset` with units, derived tangents and cylindrical coordinates;
- :func:`write_netcdf` / :func:`read_result` store and load it (written atomically);
- :func:`write_vtk_series` writes VTK UnstructuredGrid ``.vtu`` files (ParaView, meshio) and a
  ``.pvd`` collection.
"""

from .dataset import (
    HISTORY_VARIABLE_PREFIX,
    RESERVED_ATTRS,
    TIME_UNITS,
    build_dataset,
    cylindrical,
    history_line,
    invocation,
    tangents_from_quaternions,
)
from .netcdf import atomic_output, read_result, write_netcdf
from .vtk import encode_binary, write_vtk_series

__all__ = [
    "HISTORY_VARIABLE_PREFIX",
    "RESERVED_ATTRS",
    "TIME_UNITS",
    "atomic_output",
    "build_dataset",
    "cylindrical",
    "encode_binary",
    "history_line",
    "invocation",
    "read_result",
    "tangents_from_quaternions",
    "write_netcdf",
    "write_vtk_series",
]
