"""The hollow spindle of the seed paper as a solid of revolution.

Han, Gao & Chen (seed paper, sec. 3.3, eqs. 8-9) give the conical outer surface of the spindle
as ``r = r0 + H sin(delta)`` for 0 < H <= 5.25 mm (delta = 20 deg) and
``r = r1 + (H - 5.25 mm) sin(delta)`` for 5.25 <= H < 11.15 mm (delta = 60 deg), with the tip
radius r0 = 0.55 mm (bore diameter 1.1 mm) and r1 the radius at H = 5.25 mm. H = z here.

Readings of the cone angles (``SPINDLE_READINGS``)
--------------------------------------------------
``"full-angle"`` (default)
    20 and 60 deg are full apex angles: half-angles 10 and 30 deg, ``r = r0 + H tan(10 deg)``,
    then ``r1 + (H - 5.25 mm) tan(30 deg)``: 2.95 mm across at H = 5.25 mm and 9.76 mm across
    at H = 11.15 mm, which fits the 8-10 mm vortex tubes of real nozzles (docs/physics.md sec. 2).
``"literal"``
    Eqs. 8-9 exactly as printed: ``dr/dH = sin(delta)``, so the cone half-angles are
    ``atan(sin 20 deg) = 18.88 deg`` and ``atan(sin 60 deg) = 40.89 deg``; 4.69 mm across at
    5.25 mm and 14.91 mm across at 11.15 mm.

Tip placement (a judgement, documented here and in :func:`paper_spindle`)
------------------------------------------------------------------------
Taken literally the cone starts at r0, the bore radius, so the wall would have zero thickness at
the tip. The preset keeps what the paper states and what the analysis uses: the bore radius r0,
the tip at z = 0, the section ends 5.25 and 11.15 mm, the cone slopes and the cone radii r1, r2
at the section ends (the cone lines are not moved). It gives the tip a wall of thickness
``t = tip_wall_thickness`` (default ``2 * tip_edge_radius``): the outer radius is
``max(r0 + t, cone radius)``, i.e. a short cylindrical lip of radius r0 + t from z = 0 until the
first cone reaches it at ``z_lip = t / slope_1``, then the paper's cones, then a cylinder of
radius r2 from 11.15 mm to ``length``. The tip face (z = 0, from r0 to r0 + t) has both edges
rounded with ``tip_edge_radius``; with the default t the nose is a semicircle of that radius,
its foremost point at z = 0, r = r0 + tip_edge_radius. The lip corner, the cone break and the
cone-cylinder corner carry ``fillet_radius``; the downstream end face ``end_edge_radius``.
With the defaults (tip edge 0.1 mm, fillets 0.1 mm) the full-angle spindle is a 1.5 mm lip for
z < 1.134 mm, and the fillets move the surface off the cone corners by less than 4 um.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

from .revolution import FloatArray, SolidOfRevolution, _as_float, _mm, _non_negative, _positive

__all__ = ["SPINDLE_READINGS", "Spindle", "paper_spindle"]

SPINDLE_READINGS: tuple[str, ...] = ("full-angle", "literal")

# Seed paper sec. 3.3: section ends (m) and the printed "inclination angles" (deg).
PAPER_SECTION_ENDS: tuple[float, float] = (5.25e-3, 11.15e-3)
PAPER_CONE_ANGLES_DEG: tuple[float, float] = (20.0, 60.0)
PAPER_BORE_DIAMETER = 1.1e-3


class Spindle(SolidOfRevolution):
    """A conical hollow spindle: a :class:`SolidOfRevolution` with its cone sections named.

    Built by :func:`paper_spindle`; the extra attributes describe the nominal cones (before the
    tip lip and the fillets) that the analysis uses for wrapping angles per section.

    Attributes
    ----------
    reading : str
        How the paper's cone angles were read, one of ``SPINDLE_READINGS``.
    cone_angles_deg : tuple of float
        The paper's "inclination angles" delta (deg), one per cone section.
    half_angles : tuple of float
        Geometric cone half-angles from the axis (rad), ``atan(dr/dz)`` per section.
    section_breaks : tuple of float
        z (m) where the sections start and end: (0, 5.25e-3, 11.15e-3) for the paper.
    section_radii : tuple of float
        Nominal cone radius (m) at each section break: (r0, r1, r2).
    tip_wall_thickness : float
        Wall thickness of the tip lip (m).
    lip_end : float
        z (m) where the first cone reaches the lip radius r0 + tip_wall_thickness.
    """

    def __init__(
        self,
        profile: npt.ArrayLike,
        bore_radius: float,
        tip_edge_radius: float,
        fillet_radius: float,
        end_edge_radius: float,
        *,
        reading: str,
        cone_angles_deg: tuple[float, ...],
        half_angles: tuple[float, ...],
        section_breaks: tuple[float, ...],
        section_radii: tuple[float, ...],
        tip_wall_thickness: float,
        lip_end: float,
    ) -> None:
        super().__init__(profile, bore_radius, tip_edge_radius, fillet_radius, end_edge_radius)
        self.reading = reading
        self.cone_angles_deg = cone_angles_deg
        self.half_angles = half_angles
        self.section_breaks = section_breaks
        self.section_radii = section_radii
        self.tip_wall_thickness = tip_wall_thickness
        self.lip_end = lip_end

    def section_index(self, z: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Cone section of each axial position.

        Parameters
        ----------
        z : array_like, any shape
            Axial positions (m).

        Returns
        -------
        ndarray of int, same shape as z
            i for ``section_breaks[i] < z <= section_breaks[i + 1]`` (0 = first cone, as the
            paper's 0 < H <= 5.25 mm), -1 for z <= 0 and ``len(half_angles)`` beyond the last
            cone (the cylinder).
        """
        zz = np.asarray(z, dtype=np.float64)
        idx = np.searchsorted(np.asarray(self.section_breaks), zz, side="left") - 1
        return np.asarray(idx, dtype=np.int64)

    def nominal_radius(self, z: npt.ArrayLike) -> FloatArray:
        """Radius of the paper's cones (eqs. 8-9 in the chosen reading) at z, in m.

        Piecewise linear through ``section_radii`` (no lip, no fillets), constant r2 beyond the
        last section; NaN for z < 0 or beyond the spindle end.
        """
        zz = np.asarray(z, dtype=np.float64)
        out = np.interp(zz, np.asarray(self.section_breaks), np.asarray(self.section_radii))
        z0, z1 = self.z_range
        return np.where((zz >= z0) & (zz <= z1), out, np.nan)

    def __repr__(self) -> str:
        half = "/".join(f"{math.degrees(a):.4g}" for a in self.half_angles)
        diam = "/".join(f"{2e3 * r:.4g}" for r in self.section_radii[1:])
        at = "/".join(f"{1e3 * z:.4g}" for z in self.section_breaks[1:])
        return (
            f"Spindle(reading={self.reading!r}, bore diameter {_mm(2 * self.bore_radius)}, "
            f"cone half-angles {half} deg, diameters {diam} mm at z = {at} mm, tip lip "
            f"{_mm(self.tip_wall_thickness)} thick to z = {_mm(self.lip_end)}, tip edge radius "
            f"{_mm(self.tip_edge_radius)}, length {_mm(self.z_range[1])})"
        )


def paper_spindle(
    reading: str = "full-angle",
    *,
    bore_diameter: float = PAPER_BORE_DIAMETER,
    tip_edge_radius: float = 0.1e-3,
    tip_wall_thickness: float | None = None,
    fillet_radius: float = 0.1e-3,
    end_edge_radius: float | None = None,
    length: float = 20e-3,
    cone_angles_deg: tuple[float, float] = PAPER_CONE_ANGLES_DEG,
    section_ends: tuple[float, float] = PAPER_SECTION_ENDS,
) -> Spindle:
    """The hollow spindle of the seed paper (sec. 3.3, eqs. 8-9).

    Parameters
    ----------
    reading : {"full-angle", "literal"}
        How to read the paper's cone angles (see the module docstring). Default "full-angle":
        half-angles 10 and 30 deg, 2.95 mm across at 5.25 mm, 9.76 mm across at 11.15 mm.
    bore_diameter : float
        Bore diameter (m); the paper's tip radius r0 is half of it. Default 1.1e-3.
    tip_edge_radius : float
        Radius (m) of the two rounded edges of the tip face. Default 0.1e-3.
    tip_wall_thickness : float or None
        Wall thickness t (m) of the tip lip, >= 2 * tip_edge_radius (up to a fillet's share);
        None gives 2 * tip_edge_radius, a semicircular nose.
    fillet_radius : float
        Fillet radius (m, >= 0) at the lip-cone corner, the cone break and the cone-cylinder
        corner. Default 0.1e-3.
    end_edge_radius : float or None
        Radius (m, >= 0) of the downstream end edges; None gives ``fillet_radius``.
    length : float
        z (m) of the downstream end face, > the last section end. Default 20e-3.
    cone_angles_deg : (float, float)
        The paper's inclination angles delta (deg) of the two cones. Default (20, 60).
    section_ends : (float, float)
        z (m) where the first and the second cone end. Default (5.25e-3, 11.15e-3).

    Returns
    -------
    Spindle
        Tip at z = 0, bore radius r0, outer radius ``max(r0 + t, cone radius)`` rounded as the
        module docstring describes; ``section_breaks = (0, *section_ends)``.

    Raises
    ------
    InputError
        For an unknown reading, non-positive lengths or angles, section ends that do not
        increase, a lip that does not end on the first cone, or roundings that do not fit.
    """
    if reading not in SPINDLE_READINGS:
        raise InputError(
            f"reading must be one of {', '.join(repr(s) for s in SPINDLE_READINGS)}; "
            f"got {reading!r}"
        )
    r0 = _positive("bore_diameter", bore_diameter) / 2.0
    rho = _positive("tip_edge_radius", tip_edge_radius)
    t = (
        2.0 * rho
        if tip_wall_thickness is None
        else _positive("tip_wall_thickness", tip_wall_thickness)
    )
    fil = _non_negative("fillet_radius", fillet_radius)
    rho_end = fil if end_edge_radius is None else _non_negative("end_edge_radius", end_edge_radius)
    zend = _positive("length", length)
    if len(cone_angles_deg) != 2 or len(section_ends) != 2:
        raise InputError("cone_angles_deg and section_ends must each hold two values")
    angles = tuple(_as_float(f"cone_angles_deg[{i}]", a) for i, a in enumerate(cone_angles_deg))
    for i, a in enumerate(angles):
        if not 0.0 < a < 180.0:
            raise InputError(f"cone_angles_deg[{i}] must lie in (0, 180) deg; got {a!r}")
    h1 = _positive("section_ends[0]", section_ends[0])
    h2 = _positive("section_ends[1]", section_ends[1])
    if h2 <= h1:
        raise InputError(f"section_ends must increase; got ({h1!r}, {h2!r}) m")
    if zend <= h2:
        raise InputError(
            f"length must exceed the last section end {_mm(h2)} (the spindle continues as a "
            f"cylinder); got {_mm(zend)}"
        )
    if reading == "full-angle":
        slopes = [math.tan(math.radians(a) / 2.0) for a in angles]
    else:  # "literal": eqs. 8-9 as printed, dr/dH = sin(delta)
        slopes = [math.sin(math.radians(a)) for a in angles]
    r1 = r0 + h1 * slopes[0]
    r2 = r1 + (h2 - h1) * slopes[1]
    z_lip = t / slopes[0]
    if z_lip >= h1:
        raise InputError(
            f"tip_wall_thickness = {_mm(t)} is too thick: the first cone would reach the lip "
            f"radius only at z = {_mm(z_lip)}, beyond its end at {_mm(h1)}"
        )
    profile = [(0.0, r0 + t), (z_lip, r0 + t), (h1, r1), (h2, r2), (zend, r2)]
    return Spindle(
        profile,
        r0,
        rho,
        fil,
        rho_end,
        reading=reading,
        cone_angles_deg=angles,
        half_angles=tuple(math.atan(s) for s in slopes),
        section_breaks=(0.0, h1, h2),
        section_radii=(r0, r1, r2),
        tip_wall_thickness=t,
        lip_end=z_lip,
    )
