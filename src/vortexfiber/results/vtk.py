"""VTK XML output: one UnstructuredGrid ``.vtu`` per step and a ``.pvd`` collection.

Written by hand (no VTK library): each ``.vtu`` holds the fibre as a chain of two-node line
cells (``VTK_LINE``, cell type 3) through its nodes, the node arrays as point data and the
step's time as the field ``TimeValue``. UnstructuredGrid (not PolyData ``.vtp``) and line cells
(not one ``VTK_POLY_LINE``) because that is what both ParaView/VTK and meshio read: meshio 5.3
has no PolyData reader and no poly-line cell. Arrays are inline ``binary``: base64 of one
little-endian UInt64 byte count followed by the raw little-endian values, encoded as one stream,
which is what vtkXMLWriter (and meshio) write without a compressor (``header_type="UInt64"``).
Binary keeps float64 exact and NaN readable, which VTK's ASCII parser is not. Connectivity and
offsets are Int64, the cell types UInt8, as VTK's own writer stores them.

In ParaView, "Render Lines As Tubes" or the Tube filter draws the fibre with its thickness;
the ``.pvd`` collection gives the time slider the step times (s, or the pseudo-time of a static
solve).

Units stay SI (m, N, ...): there is no unit metadata in VTK, so the array names should carry
the unit, e.g. ``contact_force_N`` or ``gap_m``.

The files are published atomically: every file is first written under a temporary name, then
the ``.vtu`` files are renamed and the ``.pvd`` last, so a ``.pvd`` under its final name only
ever points at complete step files.
"""

from __future__ import annotations

import base64
import os
from collections.abc import Mapping
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

from .netcdf import atomic_output

__all__ = ["encode_binary", "write_vtk_series"]

_VTK_TYPES: dict[str, tuple[str, str]] = {
    # numpy kind -> (VTK type name, little-endian numpy dtype written)
    "f": ("Float64", "<f8"),
    "i": ("Int64", "<i8"),
    "u": ("UInt8", "u1"),  # only the cell types: _check_point_data turns unsigned into Int64
    "b": ("UInt8", "u1"),
}

_VTK_LINE = 3  # VTK cell type of a two-node line segment (vtkCellType.h)


def encode_binary(values: npt.NDArray[np.generic]) -> str:
    """VTK inline ``binary`` text of an array: base64 of UInt64 byte count + raw bytes.

    Parameters
    ----------
    values : ndarray
        Already in the little-endian dtype to write.

    Returns
    -------
    str
        ASCII base64 text for the body of a ``<DataArray format="binary">``.
    """
    raw = np.ascontiguousarray(values).tobytes()
    header = np.array([len(raw)], dtype="<u8").tobytes()
    return base64.b64encode(header + raw).decode("ascii")


def _data_array(name: str | None, values: npt.NDArray[np.generic], components: int) -> str:
    vtk_type, dtype = _VTK_TYPES[values.dtype.kind]
    attrs = f'type="{vtk_type}"'
    if name is not None:
        attrs += f" Name={quoteattr(name)}"
    if components > 1:
        attrs += f' NumberOfComponents="{components}"'
    body = encode_binary(values.astype(dtype, copy=False))
    return f'<DataArray {attrs} format="binary">{body}</DataArray>'


def _vtu_text(
    points: npt.NDArray[np.float64],
    point_data: Mapping[str, npt.NDArray[np.generic]],
    time: float,
) -> str:
    n = points.shape[0]
    n_cells = max(n - 1, 0)
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">',
        "  <UnstructuredGrid>",
        "    <FieldData>",
        '      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" '
        f'format="binary">{encode_binary(np.array([time], dtype="<f8"))}</DataArray>',
        "    </FieldData>",
        f'    <Piece NumberOfPoints="{n}" NumberOfCells="{n_cells}">',
    ]
    scalars = [k for k, v in point_data.items() if v.ndim == 1]
    vectors = [k for k, v in point_data.items() if v.ndim == 2]
    active = ""
    if scalars:
        active += f" Scalars={quoteattr(scalars[0])}"
    if vectors:
        active += f" Vectors={quoteattr(vectors[0])}"
    lines.append(f"      <PointData{active}>")
    for name, values in point_data.items():
        comps = 1 if values.ndim == 1 else values.shape[1]
        lines.append("        " + _data_array(name, values, comps))
    lines.append("      </PointData>")
    lines.append("      <Points>")
    lines.append("        " + _data_array("Points", points, 3))
    lines.append("      </Points>")
    lines.append("      <Cells>")
    # segment i joins nodes i and i + 1
    conn = np.column_stack([np.arange(n_cells), np.arange(1, n_cells + 1)]).astype(np.int64)
    offsets = 2 * np.arange(1, n_cells + 1, dtype=np.int64)
    types = np.full(n_cells, _VTK_LINE, dtype=np.uint8)
    lines.append("        " + _data_array("connectivity", conn.ravel(), 1))
    lines.append("        " + _data_array("offsets", offsets, 1))
    lines.append("        " + _data_array("types", types, 1))
    lines.append("      </Cells>")
    lines.append("    </Piece>")
    lines.append("  </UnstructuredGrid>")
    lines.append("</VTKFile>")
    return "\n".join(lines) + "\n"


def _pvd_text(files: list[str], times: npt.NDArray[np.float64]) -> str:
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for name, t in zip(files, times, strict=True):
        lines.append(
            f'    <DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(name)}/>'
        )
    lines.append("  </Collection>")
    lines.append("</VTKFile>")
    return "\n".join(lines) + "\n"


def _check_point_data(
    point_data: Mapping[str, npt.ArrayLike], s: int, n: int
) -> dict[str, npt.NDArray[np.generic]]:
    out: dict[str, npt.NDArray[np.generic]] = {}
    for name, values in point_data.items():
        if not isinstance(name, str) or not name.strip():
            raise InputError(f"point_data names must be non-empty strings; got {name!r}")
        if name in ("Points", "TimeValue"):
            raise InputError(f"point_data name {name!r} is reserved; choose another")
        a = np.asarray(values)
        if a.dtype.kind not in _VTK_TYPES:
            raise InputError(f"point_data[{name!r}] must hold numbers; got dtype {a.dtype}")
        if a.dtype.kind == "u":
            a = a.astype(np.int64)
        if a.shape not in ((s, n), (s, n, 3)):
            raise InputError(
                f"point_data[{name!r}] must have shape ({s}, {n}) or ({s}, {n}, 3); "
                f"got shape {a.shape}"
            )
        out[name] = a
    return out


def write_vtk_series(
    path_pvd: str | os.PathLike[str],
    positions: npt.ArrayLike,
    point_data: Mapping[str, npt.ArrayLike] | None,
    times: npt.ArrayLike,
) -> list[Path]:
    """Write a fibre time (or load-step) series for ParaView.

    Parameters
    ----------
    path_pvd : path-like
        The collection file, ``<folder>/<stem>.pvd``. The step files are written beside it as
        ``<stem>_0000.vtu``, ``<stem>_0001.vtu``, ... (at least four digits).
    positions : array_like, shape (s, n, 3)
        Node positions (m) at s steps.
    point_data : mapping of str to array_like, optional
        Node arrays per step, shape (s, n) (scalars) or (s, n, 3) (vectors); names should state
        the unit (``gap_m``, ``drag_force_N``). Floats are written as Float64, integers as
        Int64, bools as UInt8. The first scalar and the first vector are marked active.
    times : array_like, shape (s,)
        The ``timestep`` value of each step in the collection: the time (s) of a dynamic run,
        the pseudo-time or load factor of a static solve; also stored as the field
        ``TimeValue`` of each step file.

    Returns
    -------
    list of pathlib.Path
        The step files in step order, then the ``.pvd``.

    Raises
    ------
    InputError
        For a path that does not end in ``.pvd`` or whose folder does not exist, arrays of the
        wrong shape or type, non-finite times or positions, or reserved array names.
    """
    pvd = Path(path_pvd)
    if pvd.suffix.lower() != ".pvd":
        raise InputError(f"path_pvd must end in .pvd; got {pvd}")
    if not pvd.parent.is_dir():
        raise InputError(f"cannot write {pvd}: folder {pvd.parent} does not exist")
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise InputError(f"positions must have shape (steps, nodes, 3); got shape {pos.shape}")
    s, n = pos.shape[:2]
    if s == 0:
        raise InputError("positions must hold at least one step")
    if not np.all(np.isfinite(pos)):
        raise InputError("positions must be finite (VTK cannot place NaN points)")
    t = np.asarray(times, dtype=np.float64)
    if t.shape != (s,):
        raise InputError(f"times must have shape ({s},); got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InputError("times must be finite")
    data = _check_point_data(point_data or {}, s, n)

    digits = max(4, len(str(s - 1)))
    names = [f"{pvd.stem}_{i:0{digits}d}.vtu" for i in range(s)]
    finals = [pvd.parent / name for name in names]
    staged: list[tuple[Path, Path]] = []
    try:
        for i, final in enumerate(finals):
            with atomic_output(final, replace=False) as tmp:
                text = _vtu_text(pos[i], {k: v[i] for k, v in data.items()}, float(t[i]))
                tmp.write_text(text, encoding="utf-8")
            staged.append((tmp, final))
        with atomic_output(pvd, replace=False) as tmp:
            tmp.write_text(_pvd_text(names, t), encoding="utf-8")
        staged.append((tmp, pvd))
        # Publish: step files first, the collection last.
        for tmp, final in staged:
            os.replace(tmp, final)
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    return [*finals, pvd]
