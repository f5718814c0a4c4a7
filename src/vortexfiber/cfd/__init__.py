"""CFD airflow: import CFD results, and build and run an OpenFOAM case of the nozzle.

- :mod:`~vortexfiber.cfd.importers` reads OpenFOAM cases (foamlib), VTK/VTU files (meshio) and
  CSV point exports into a :class:`~vortexfiber.cfd.importers.PointCloud`;
  :mod:`~vortexfiber.cfd.resample` puts it once onto the regular grid of the ``grid`` flow
  model, :mod:`~vortexfiber.cfd.fieldimport` writes the file (``vortexfiber flow import``).
- :mod:`~vortexfiber.cfd.case` writes the parametric OpenFOAM case of a scenario's nozzle
  (geometry in :mod:`~vortexfiber.cfd.geometry`), :mod:`~vortexfiber.cfd.runner` runs it and
  imports the result; :mod:`~vortexfiber.cfd.openfoam` finds the installation.

Everything is described in docs/cfd.md. Modules load on use: ``import vortexfiber.cfd`` is
light.
"""

from __future__ import annotations

__all__: list[str] = []
