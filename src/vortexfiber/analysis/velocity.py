r"""Fibre velocity against H: the paper's fitted laws (eqs. 5-7) and fits of the same forms.

The seed paper (Han, Gao, Chen, sec. 3.2) fitted the velocity of points on the fibre axis
against H, the axial distance downstream of the spindle tip, with Origin 8.5, one law per cone
section (docs/physics.md sec. 4, "The paper's fitted velocity profiles"). H is in **mm** and the
velocities in **m/s** in every formula and fitted coefficient here, as in the paper, so that
fitted values stand next to the printed ones; positions and section breaks passed in from a
result are in m (SI, docs/CONVENTIONS.md) and converted at the edge.

The three forms
---------------
``sigmoid`` (Boltzmann), in the paper's parametrisation (eqs. 5 and 6)::

    v = a - b / (1 + exp(c H - d))

  Origin's ``A2 + (A1 - A2) / (1 + exp((x - x0) / dx))`` is the same curve with ``A2 = a``,
  ``A1 = a - b``, ``dx = 1 / c``, ``x0 = d / c``. ``(a, b, c, d)`` and ``(a - b, -b, -c, -d)``
  give one curve; ``c > 0`` (the paper's 2.18 and 1.70) makes the parameters unique.

``exp_decay`` (eqs. 5 and 7, H >= 5.25 mm)::

    v = y0 + A exp(-H / t),   t > 0

``lorentz`` (Origin's Lorentz peak; eq. 7, H < 5.25 mm)::

    v = y0 + (2 A / pi) w / (4 (H - xc)^2 + w^2),   w > 0

  The paper prints ``257.32 - 6121.98 / (1.81 pi (H - 1.81)^2 + 7.25 pi)``, i.e.
  ``y0 - N / (a pi (H - xc)^2 + b pi)``: Origin's form with numerator and denominator
  multiplied by ``a / 4``. Only four of ``(y0, N, a, xc, b)`` are identifiable (``a`` only sets
  the scale of ``N`` and ``b``), so the fit uses Origin's ``(y0, xc, w, A)`` and
  :func:`lorentz_paper_form` converts with ``a`` held at the printed 1.81:
  ``b = a w^2 / 4``, ``N = -A w a / 2``; back, ``w = 2 sqrt(b / a)``, ``A = -2 N / (a w)``.
  The printed numbers give ``w = 4.003`` mm and ``A = -1690.0`` (m/s mm), round Origin
  output, which confirms the reading.

The paper's coefficients are in :data:`PAPER_FITS`, keyed by (component, section). Its text
was garbled in extraction: :func:`paper_velocity` evaluates the ``"continuous"`` reading of
docs/physics.md by default and the ``"literal"`` one on request (the extra outer division of eqs. 5
and 7 below 5.25 mm; it gives 0.05 m/s tangential at 5.25 mm against 211 m/s on the other
branch, a transcription artefact). Both come from :func:`vortexfiber.flow.paper_fibre_velocity`.

Fitting
-------
:func:`vortexfiber.analysis.curvefit.fit_curve` fits one form (with standard errors, R^2, RMSE
and residuals); :func:`fit_velocity_sections` fits the paper's form for each component on each
cone section of fibre points; :func:`velocity_from_result` gets the fibre velocity of a result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from vortexfiber.analysis.curvefit import FIT_MODELS, CurveFit, fit_curve, float_vector
from vortexfiber.errors import InputError, SolverError
from vortexfiber.flow.paper import (
    PAPER_BRANCH_H_MM,
    PAPER_H_RANGE_MM,
    PAPER_READINGS,
    paper_fibre_velocity,
)

__all__ = [
    "COMPONENTS",
    "DEFAULT_SECTION_MODELS",
    "PAPER_FITS",
    "PAPER_LORENTZ_PRINTED",
    "PAPER_SECTION_BREAKS_MM",
    "FibreVelocity",
    "PaperFit",
    "SectionFit",
    "VelocityFits",
    "cylindrical_components",
    "fit_velocity_sections",
    "lorentz_paper_form",
    "paper_velocity",
    "velocity_from_result",
]

FloatArray = npt.NDArray[np.float64]

#: Cylindrical velocity components, in the order of the paper's eqs. 6, 5, 7 read by direction.
COMPONENTS: tuple[str, ...] = ("radial", "tangential", "axial")

#: Section ends of the paper's fits, H in mm (sec. 3.2: the switch at 5.25 mm, range 0-11.15).
PAPER_SECTION_BREAKS_MM: tuple[float, float, float] = (
    PAPER_H_RANGE_MM[0],
    PAPER_BRANCH_H_MM,
    PAPER_H_RANGE_MM[1],
)

#: The paper's eq. 7 (H < 5.25 mm) as printed: ``y0 - N / (a pi (H - xc)^2 + b pi)``.
PAPER_LORENTZ_PRINTED: Mapping[str, float] = {
    "y0": 257.32,
    "N": 6121.98,
    "a": 1.81,
    "xc": 1.81,
    "b": 7.25,
}


def lorentz_paper_form(
    y0: float,
    xc: float,
    w: float,
    A: float,
    *,
    a: float = PAPER_LORENTZ_PRINTED["a"],
    covariance: npt.ArrayLike | None = None,
) -> dict[str, float]:
    """Origin's Lorentz parameters in the printed form ``y0 - N / (a pi (H - xc)^2 + b pi)``.

    Parameters
    ----------
    y0, xc, w, A : float
        Lorentz parameters (m/s, mm, mm, m/s mm), e.g. from a fit.
    a : float, optional
        The normalisation held fixed (default the printed 1.81; only ratios are identifiable).
    covariance : array_like, shape (4, 4), optional
        Covariance of ``(y0, xc, w, A)``; with it the standard errors of ``N`` and ``b`` are
        added (first-order propagation) as ``N_stderr``, ``b_stderr``.

    Returns
    -------
    dict
        ``y0, N, a, xc, b`` (and the standard errors with ``covariance``).
    """
    out = {"y0": y0, "N": -A * w * a / 2.0, "a": a, "xc": xc, "b": a * w * w / 4.0}
    if covariance is not None:
        cov = np.asarray(covariance, dtype=np.float64)
        # d(N, b)/d(y0, xc, w, A)
        jac = np.array([[0.0, 0.0, -A * a / 2.0, -w * a / 2.0], [0.0, 0.0, a * w / 2.0, 0.0]])
        var = np.einsum("ij,jk,ik->i", jac, cov, jac)
        out["N_stderr"] = float(np.sqrt(var[0])) if var[0] >= 0 else math.nan
        out["b_stderr"] = float(np.sqrt(var[1])) if var[1] >= 0 else math.nan
    return out


def _lorentz_from_printed(printed: Mapping[str, float]) -> dict[str, float]:
    a, b, n = printed["a"], printed["b"], printed["N"]
    w = 2.0 * math.sqrt(b / a)
    return {"y0": printed["y0"], "xc": printed["xc"], "w": w, "A": -2.0 * n / (a * w)}


@dataclass(frozen=True)
class PaperFit:
    """The paper's fitted law for one velocity component on one cone section.

    Attributes
    ----------
    component : str
        ``"radial"``, ``"tangential"`` or ``"axial"``.
    section : int
        0 for H < 5.25 mm, 1 for H >= 5.25 mm.
    equation : str
        The paper's equation number.
    model : str or None
        Key of :data:`FIT_MODELS`; None where the paper gives no fit (radial, H < 5.25 mm: 0).
    params : mapping of str to float
        Coefficients in the model's parametrisation (H in mm, v in m/s).
    printed : str
        The law as the paper prints it (continuous reading).
    """

    component: str
    section: int
    equation: str
    model: str | None
    params: Mapping[str, float]
    printed: str

    def __call__(self, H_mm: npt.ArrayLike) -> FloatArray:
        """The law at H (mm), m/s."""
        h = np.asarray(H_mm, dtype=np.float64)
        if self.model is None:
            return np.zeros_like(h)
        m = FIT_MODELS[self.model]
        return m.func(h, *(self.params[p] for p in m.params))


#: The paper's eqs. 5-7 (continuous reading), keyed by (component, section).
PAPER_FITS: Mapping[tuple[str, int], PaperFit] = {
    ("tangential", 0): PaperFit(
        "tangential", 0, "5", "sigmoid", {"a": 223.93, "b": 180.24, "c": 2.18, "d": 2.97},
        "223.93 - 180.24 / (1 + exp(2.18 H - 2.97))",
    ),
    ("tangential", 1): PaperFit(
        "tangential", 1, "5", "exp_decay", {"y0": -1.65, "A": 1023.89, "t": 3.34},
        "-1.65 + 1023.89 exp(-H / 3.34)",
    ),
    ("radial", 0): PaperFit("radial", 0, "6", None, {}, "0 (not negligible, but no fit given)"),
    ("radial", 1): PaperFit(
        "radial", 1, "6", "sigmoid", {"a": 3.44, "b": -45.56, "c": 1.70, "d": 12.17},
        "3.44 + 45.56 / (1 + exp(1.70 H - 12.17))",
    ),
    ("axial", 0): PaperFit(
        "axial", 0, "7", "lorentz", _lorentz_from_printed(PAPER_LORENTZ_PRINTED),
        "257.32 - 6121.98 / (1.81 pi (H - 1.81)^2 + 7.25 pi)",
    ),
    ("axial", 1): PaperFit(
        "axial", 1, "7", "exp_decay", {"y0": -12.41, "A": 1071.19, "t": 2.51},
        "-12.41 + 1071.19 exp(-H / 2.51)",
    ),
}  # fmt: skip

#: The paper's choice of form per component and section (None: no fit).
DEFAULT_SECTION_MODELS: Mapping[str, tuple[str | None, ...]] = {
    "radial": (None, "sigmoid"),
    "tangential": ("sigmoid", "exp_decay"),
    "axial": ("lorentz", "exp_decay"),
}


def _check_component(component: str) -> str:
    if component not in COMPONENTS:
        raise InputError(
            f"component must be one of {', '.join(repr(c) for c in COMPONENTS)}; got {component!r}"
        )
    return component


def paper_velocity(H_mm: npt.ArrayLike, component: str, reading: str = "continuous") -> FloatArray:
    """One velocity component of the paper's eqs. 5-7 at H (mm).

    Parameters
    ----------
    H_mm : array_like
        Axial distance downstream of the spindle tip, mm (fitted range 0-11.15 mm; outside,
        the formulas are extrapolated as printed).
    component : {"radial", "tangential", "axial"}
        Which component.
    reading : {"continuous", "literal"}
        Reading of the garbled eqs. 5 and 7 (module docstring). Default ``"continuous"``.

    Returns
    -------
    ndarray
        m/s, shape of ``H_mm``; branch switch at H = 5.25 mm (H < 5.25 the first law).
    """
    _check_component(component)
    if reading not in PAPER_READINGS:
        raise InputError(
            f"reading must be one of {', '.join(repr(r) for r in PAPER_READINGS)}; got {reading!r}"
        )
    tangential, radial, axial = paper_fibre_velocity(H_mm, reading)
    return {"radial": radial, "tangential": tangential, "axial": axial}[component]


@dataclass(frozen=True, eq=False)
class SectionFit:
    """The fit of one velocity component on one cone section.

    Attributes
    ----------
    component : str
        ``"radial"``, ``"tangential"`` or ``"axial"``.
    section : int
        Section index k (``breaks[k] <= H < breaks[k + 1]``, the last end included).
    h_range_mm : tuple of float
        The section's H range, mm.
    model : str or None
        The form fitted (None: none asked for, as the paper's radial law below 5.25 mm).
    n_points : int
        Data points in the section.
    fit : CurveFit or None
        The fit; None when there is none (``message`` says why).
    message : str
        Empty for a fit without remarks, else why there is no fit or what to mind.
    paper : PaperFit or None
        The paper's law for this component and section (paper's two sections only).
    """

    component: str
    section: int
    h_range_mm: tuple[float, float]
    model: str | None
    n_points: int
    fit: CurveFit | None
    message: str
    paper: PaperFit | None


@dataclass(frozen=True, eq=False)
class VelocityFits:
    """Fits of the velocity components per cone section (:func:`fit_velocity_sections`).

    Attributes
    ----------
    section_breaks_mm : tuple of float
        Section ends, mm.
    fits : tuple of SectionFit
        One per component (order of :data:`COMPONENTS`) and section.
    """

    section_breaks_mm: tuple[float, ...]
    fits: tuple[SectionFit, ...]

    def get(self, component: str, section: int) -> SectionFit:
        """The fit of ``component`` on section ``section``."""
        for f in self.fits:
            if f.component == component and f.section == section:
                return f
        raise InputError(
            f"no fit of {component!r} on section {section}; there are "
            f"{len(self.section_breaks_mm) - 1} sections and components {', '.join(COMPONENTS)}"
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly summary."""
        return {
            "section_breaks_mm": list(self.section_breaks_mm),
            "fits": [
                {
                    "component": f.component,
                    "section": f.section,
                    "h_range_mm": list(f.h_range_mm),
                    "model": f.model,
                    "n_points": f.n_points,
                    "message": f.message,
                    "fit": f.fit.as_dict() if f.fit is not None else None,
                    "paper": dict(f.paper.params) if f.paper is not None else None,
                }
                for f in self.fits
            ],
        }


def _breaks_mm(section_breaks: Sequence[float] | None) -> tuple[float, ...]:
    if section_breaks is None:
        return PAPER_SECTION_BREAKS_MM
    try:
        br = 1e3 * np.asarray(section_breaks, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"section_breaks must be numbers in m; got {section_breaks!r}") from None
    if br.ndim != 1 or br.size < 2 or not np.all(np.isfinite(br)) or np.any(np.diff(br) <= 0):
        raise InputError(
            "section_breaks must be at least two finite, strictly increasing H values in m; "
            f"got {section_breaks!r}"
        )
    return tuple(float(b) for b in br)


def fit_velocity_sections(
    H: npt.ArrayLike,
    radial: npt.ArrayLike,
    tangential: npt.ArrayLike,
    axial: npt.ArrayLike,
    *,
    section_breaks: Sequence[float] | None = None,
    models: Mapping[str, Sequence[str | None]] | None = None,
) -> VelocityFits:
    """Fit the paper's forms to the velocity of fibre points, per cone section.

    Parameters
    ----------
    H : array_like, shape (n,)
        Axial position H = z of the points, **m** (as stored in a result).
    radial, tangential, axial : array_like, shape (n,)
        Cylindrical velocity components of the points, m/s.
    section_breaks : sequence of float, optional
        Section ends in m (e.g. ``spindle.section_breaks``); default the paper's
        (0, 5.25e-3, 11.15e-3). Points outside the first and last end are left out.
    models : mapping, optional
        Form per component and section, ``{component: (model or None, ...)}`` with one entry
        per section; default :data:`DEFAULT_SECTION_MODELS` (the paper's: tangential sigmoid /
        exp decay, radial none / sigmoid, axial Lorentz / exp decay), which needs two sections.

    Returns
    -------
    VelocityFits
        The fitted coefficients are in mm and m/s (the paper's units). A section with too few
        points, data without spread, a fit that did not converge or a fit whose parameters the
        data do not determine (``"fit not identifiable: ..."``,
        :attr:`~vortexfiber.analysis.curvefit.CurveFit.problems`) gets ``fit = None`` and the
        reason in ``message``; nothing is raised for those.

    Raises
    ------
    InputError
        Arrays of different lengths or with NaN/inf, bad section breaks, or models that do not
        name one known form (or None) per section for each component.
    """
    h = 1e3 * float_vector("H", H)
    comps = {
        "radial": float_vector("radial", radial),
        "tangential": float_vector("tangential", tangential),
        "axial": float_vector("axial", axial),
    }
    for name, a in comps.items():
        if a.size != h.size:
            raise InputError(f"H and {name} must have one length; got {h.size} and {a.size}")
    breaks = _breaks_mm(section_breaks)
    n_sec = len(breaks) - 1
    chosen = dict(DEFAULT_SECTION_MODELS if models is None else models)
    unknown = sorted(set(chosen) - set(COMPONENTS))
    if unknown:
        raise InputError(
            f"models names unknown components {', '.join(unknown)}; allowed: "
            f"{', '.join(COMPONENTS)}"
        )
    for comp in COMPONENTS:
        seq = tuple(chosen.get(comp, (None,) * n_sec))
        if len(seq) != n_sec:
            raise InputError(
                f"models[{comp!r}] must name one form (or None) per section: {n_sec} sections, "
                f"got {len(seq)}" + (" (the paper's forms are for two sections)" if models is None
                                     else "")
            )  # fmt: skip
        for mname in seq:
            if mname is not None and mname not in FIT_MODELS:
                raise InputError(
                    f"models[{comp!r}] has unknown form {mname!r}; allowed: "
                    f"{', '.join(FIT_MODELS)} or None"
                )
        chosen[comp] = seq
    paper_sections = n_sec == 2
    out: list[SectionFit] = []
    for comp in COMPONENTS:
        v_all = comps[comp]
        for k in range(n_sec):
            lo, hi = breaks[k], breaks[k + 1]
            sel = (h >= lo) & ((h < hi) if k < n_sec - 1 else (h <= hi))
            hk, vk = h[sel], v_all[sel]
            mname = chosen[comp][k]
            paper = PAPER_FITS.get((comp, k)) if paper_sections else None
            fit: CurveFit | None = None
            if mname is None:
                msg = "no form fitted (the paper gives none here)"
            elif hk.size == 0:
                msg = "no fibre points in this section"
            elif np.ptp(vk) <= 1e-9 * max(1.0, float(np.max(np.abs(vk)))):
                msg = f"constant {float(vk[0]):.4g} m/s at all {hk.size} points: nothing to fit"
            else:
                try:
                    fit = fit_curve(hk, vk, mname)
                    msg = "; ".join(fit.notes)
                    if not fit.identifiable:
                        # coefficients the data do not determine are not tabulated or drawn
                        msg, fit = fit.problem_message, None
                except (InputError, SolverError) as exc:
                    msg = str(exc)
            out.append(
                SectionFit(
                    component=comp,
                    section=k,
                    h_range_mm=(lo, hi),
                    model=mname,
                    n_points=int(hk.size),
                    fit=fit,
                    message=msg,
                    paper=paper,
                )
            )
    return VelocityFits(section_breaks_mm=breaks, fits=tuple(out))


# --------------------------------------------------------------------------------------------
# Velocities of a result
# --------------------------------------------------------------------------------------------


def cylindrical_components(
    positions: npt.ArrayLike, vectors: npt.ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Radial, tangential and axial components of vectors at points, about the z axis.

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Points (m).
    vectors : array_like, shape (n, 3)
        Vectors at the points (e.g. velocities, m/s).

    Returns
    -------
    radial, tangential, axial : ndarray, shape (n,)
        Components along e_r, e_theta (counter-clockwise about +z) and e_z
        (docs/CONVENTIONS.md). On the axis (r = 0) e_r is taken as e_x.
    """
    p = np.asarray(positions, dtype=np.float64)
    u = np.asarray(vectors, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or u.shape != p.shape:
        raise InputError(
            f"positions and vectors must both have shape (n, 3); got {p.shape} and {u.shape}"
        )
    r = np.hypot(p[:, 0], p[:, 1])
    safe = np.where(r > 0.0, r, 1.0)
    c = np.where(r > 0.0, p[:, 0] / safe, 1.0)
    s = np.where(r > 0.0, p[:, 1] / safe, 0.0)
    return c * u[:, 0] + s * u[:, 1], -s * u[:, 0] + c * u[:, 1], u[:, 2].copy()


@dataclass(frozen=True, eq=False)
class FibreVelocity:
    """Fibre node velocities of one stored state of a result, in cylindrical components.

    Attributes
    ----------
    positions : ndarray, shape (n, 3)
        Node positions, m.
    H : ndarray, shape (n,)
        H = z, m.
    radial, tangential, axial : ndarray, shape (n,)
        Velocity components, m/s.
    source : str
        Where the velocities come from, in words.
    """

    positions: FloatArray
    H: FloatArray
    radial: FloatArray
    tangential: FloatArray
    axial: FloatArray
    source: str


def velocity_from_result(ds: Any, *, omega: float | None = None) -> FibreVelocity:
    """Velocities of the fibre nodes in the last stored step (or time) of a result dataset.

    In order of preference: the stored ``velocity_radial``, ``velocity_tangential`` and
    ``velocity_axial`` (m/s); the stored ``velocity`` vectors (m/s), decomposed about the z
    axis; for a steady-whirl result (``omega_rad_s`` attribute, or ``omega``) the rigid
    rotation of the whirl, ``v = Omega e_z x position``.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`vortexfiber.results.read_result`), dims ``step`` or ``time``,
        ``node``, ``xyz``.
    omega : float, optional
        Whirl rate (rad/s, counter-clockwise about +z positive) to use when the dataset has
        neither velocities nor an ``omega_rad_s`` attribute (e.g. from ``summary.json``).

    Returns
    -------
    FibreVelocity

    Raises
    ------
    InputError
        When the dataset has no positions, or no velocity can be found or derived (a static
        solve in the laboratory frame: the fibre is at rest); the message says which.
    """
    if "position" not in getattr(ds, "variables", {}):
        raise InputError("the result has no variable 'position' (node positions)")
    dim = "time" if "time" in ds["position"].dims else "step"
    last = ds.isel({dim: -1})
    pos = np.asarray(last["position"].values, dtype=np.float64)
    where = f"last stored {dim}"
    names = ("velocity_radial", "velocity_tangential", "velocity_axial")
    if all(n in ds.variables for n in names):
        v_r, v_t, v_a = (np.asarray(last[n].values, dtype=np.float64) for n in names)
        return FibreVelocity(
            pos, pos[:, 2].copy(), v_r, v_t, v_a, source=f"stored velocity components ({where})"
        )
    if "velocity" in ds.variables:
        vel = np.asarray(last["velocity"].values, dtype=np.float64)
        return FibreVelocity(
            pos,
            pos[:, 2].copy(),
            *cylindrical_components(pos, vel),
            source=f"stored velocity vectors, decomposed about the z axis ({where})",
        )
    rate = ds.attrs.get("omega_rad_s")
    try:
        rate_f = float(rate) if rate is not None else math.nan
    except (TypeError, ValueError):
        rate_f = math.nan
    if not math.isfinite(rate_f) and omega is not None:
        rate_f = float(omega)
    if not math.isfinite(rate_f):
        frame = ds.attrs.get("frame", "unknown")
        raise InputError(
            "the result stores no fibre velocity ('velocity' or 'velocity_radial/_tangential/"
            f"_axial') and no whirl rate (frame {frame!r}): a static equilibrium in the "
            "laboratory frame is at rest, so there is no velocity to analyse"
        )
    vel = rate_f * np.column_stack([-pos[:, 1], pos[:, 0], np.zeros(pos.shape[0])])
    return FibreVelocity(
        pos,
        pos[:, 2].copy(),
        *cylindrical_components(pos, vel),
        source=f"rigid steady whirl v = Omega e_z x position, Omega = {rate_f:.5g} rad/s "
        f"({where}); radial and axial velocity are zero in a steady whirl",
    )
