r"""Least-squares fits of the seed paper's three velocity forms, with uncertainties.

The forms (H in mm, v in m/s, as in the paper; :mod:`vortexfiber.analysis.velocity` gives their
meaning and the paper's coefficients):

- ``sigmoid``: ``a - b / (1 + exp(c H - d))`` (Boltzmann, the paper's parametrisation), c > 0;
- ``exp_decay``: ``y0 + A exp(-H / t)``, t > 0;
- ``lorentz``: ``y0 + (2 A / pi) w / (4 (H - xc)^2 + w^2)`` (Origin's Lorentz peak), w > 0.

:func:`fit_curve` runs :func:`scipy.optimize.curve_fit` (trust-region reflective, bounds above,
analytic Jacobians) from initial values found by a grid over the nonlinear parameters with the
linear ones solved exactly by least squares (variable projection), so no user guess is needed.
Standard errors are ``sqrt(diag(pcov))`` with the covariance scaled by the residual variance
``SSR / (n - p)`` (``absolute_sigma=False``); ``R^2 = 1 - SSR / SST`` (NaN when the data have no
spread), ``RMSE = sqrt(SSR / n)``, residuals ``v - model``.

A fit can converge and still say nothing about its parameters: data that are a straight line in
H are reached by these forms only in a limit (an exponential decay length or a sigmoid width
far beyond the data, with amplitudes of 1e8 m/s that cancel). :attr:`CurveFit.problems` lists
why a fit is not identifiable, and :attr:`CurveFit.identifiable` is False then; the tests are a
judgement, each against the parameter's natural scale (m/s: the largest |v| or the spread of v;
mm: the largest |H| or the span of H; 1/mm: one over the span; the offset ``d``: ``c`` times the
mm scale):

- fewer than p + 2 points (one residual degree of freedom gives no usable error estimate);
- a singular covariance or an infinite standard error (rank-deficient Jacobian);
- a parameter at its bound (``c``, ``t`` or ``w`` within 1e-6 of its scale from 0);
- a standard error larger than its parameter, where the parameter lies more than 10 of its
  scales from 0 (a value far outside the data, not determined by them).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import OptimizeWarning, curve_fit

from vortexfiber.analysis.wrapping import _readonly
from vortexfiber.errors import InputError, SolverError

__all__ = [
    "FIT_MODELS",
    "CurveFit",
    "FitModel",
    "exp_decay",
    "fit_curve",
    "lorentz",
    "sigmoid",
]

FloatArray = npt.NDArray[np.float64]

# --------------------------------------------------------------------------------------------
# The forms
# --------------------------------------------------------------------------------------------


def _logistic_down(u: FloatArray) -> FloatArray:
    """``1 / (1 + exp(u))`` without overflow."""
    return 0.5 * (1.0 - np.tanh(0.5 * u))


def sigmoid(H: npt.ArrayLike, a: float, b: float, c: float, d: float) -> FloatArray:
    """Boltzmann sigmoid in the paper's form ``a - b / (1 + exp(c H - d))`` (eqs. 5, 6).

    Parameters
    ----------
    H : array_like
        Axial distance downstream of the spindle tip, mm.
    a, b : float
        m/s: the value as ``c H -> +inf`` and the step down to the value as ``c H -> -inf``.
    c : float
        Steepness, 1/mm.
    d : float
        Offset (1); the midpoint is at ``H = d / c``.

    Returns
    -------
    ndarray
        Velocity, m/s, of the shape of ``H``.
    """
    h = np.asarray(H, dtype=np.float64)
    return a - b * _logistic_down(c * h - d)


def exp_decay(H: npt.ArrayLike, y0: float, A: float, t: float) -> FloatArray:
    """Exponential decay ``y0 + A exp(-H / t)`` (eqs. 5 and 7 for H >= 5.25 mm).

    Parameters
    ----------
    H : array_like
        mm.
    y0, A : float
        m/s: the asymptote and the amplitude at H = 0.
    t : float
        Decay length, mm (> 0).

    Returns
    -------
    ndarray
        m/s.
    """
    h = np.asarray(H, dtype=np.float64)
    return y0 + A * np.exp(-h / t)


def lorentz(H: npt.ArrayLike, y0: float, xc: float, w: float, A: float) -> FloatArray:
    """Origin's Lorentz peak ``y0 + (2 A / pi) w / (4 (H - xc)^2 + w^2)`` (eq. 7, H < 5.25).

    Parameters
    ----------
    H : array_like
        mm.
    y0 : float
        Offset, m/s.
    xc : float
        Centre, mm.
    w : float
        Full width at half maximum, mm (> 0).
    A : float
        Area, m/s mm (negative for a dip, as in eq. 7).

    Returns
    -------
    ndarray
        m/s.
    """
    h = np.asarray(H, dtype=np.float64)
    return y0 + (2.0 * A / math.pi) * w / (4.0 * (h - xc) ** 2 + w * w)


def _sigmoid_jac(h: FloatArray, a: float, b: float, c: float, d: float) -> FloatArray:
    g = _logistic_down(c * h - d)
    s = g * (1.0 - g)
    return np.column_stack([np.ones_like(h), -g, b * s * h, -b * s])


def _exp_jac(h: FloatArray, y0: float, A: float, t: float) -> FloatArray:
    e = np.exp(-h / t)
    return np.column_stack([np.ones_like(h), e, A * e * h / (t * t)])


def _lorentz_jac(h: FloatArray, y0: float, xc: float, w: float, A: float) -> FloatArray:
    den = 4.0 * (h - xc) ** 2 + w * w
    k = 2.0 / math.pi
    return np.column_stack(
        [
            np.ones_like(h),
            k * A * w * 8.0 * (h - xc) / den**2,
            k * A * (den - 2.0 * w * w) / den**2,
            k * w / den,
        ]
    )


# --------------------------------------------------------------------------------------------
# Initial values: grid over the nonlinear parameters, linear ones by least squares
# --------------------------------------------------------------------------------------------


def _best_linear(
    h: FloatArray, v: FloatArray, columns: Callable[[Any], FloatArray], grid: Sequence[Any]
) -> tuple[Any, FloatArray]:
    """The grid point whose least-squares linear combination of ``columns`` fits best."""
    best: tuple[float, Any, Any] | None = None
    for g in grid:
        basis = columns(g)
        if not np.all(np.isfinite(basis)):
            continue
        coef, *_ = np.linalg.lstsq(basis, v, rcond=None)
        sse = float(np.sum((basis @ coef - v) ** 2))
        if best is None or sse < best[0]:
            best = (sse, g, coef)
    if best is None:  # pragma: no cover - the grids below always give finite columns
        raise SolverError("no initial values found for the fit")
    return best[1], best[2]


def _span(h: FloatArray) -> float:
    return max(float(np.ptp(h)), 1e-6)


def _sigmoid_guess(h: FloatArray, v: FloatArray) -> list[float]:
    span = _span(h)
    grid = [
        (c, x0)
        for c in np.geomspace(0.3, 80.0, 24) / span
        for x0 in np.linspace(h.min() - 0.5 * span, h.max() + 0.5 * span, 25)
    ]

    def cols(g: tuple[float, float]) -> FloatArray:
        c, x0 = g
        return np.column_stack([np.ones_like(h), -_logistic_down(c * (h - x0))])

    (c, x0), (a, b) = _best_linear(h, v, cols, grid)
    return [float(a), float(b), float(c), float(c * x0)]


def _exp_guess(h: FloatArray, v: FloatArray) -> list[float]:
    span = _span(h)
    # exp(h / t) must stay finite for the amplitude at H = 0.
    t_min = max(0.02 * span, float(np.max(np.abs(h))) / 600.0, 1e-9)
    grid = list(np.geomspace(t_min, max(200.0 * span, 2.0 * t_min), 40))

    def cols(t: float) -> FloatArray:
        return np.column_stack([np.ones_like(h), np.exp(-h / t)])

    t, (y0, amp) = _best_linear(h, v, cols, grid)
    return [float(y0), float(amp), float(t)]


def _lorentz_guess(h: FloatArray, v: FloatArray) -> list[float]:
    span = _span(h)
    grid = [
        (xc, w)
        for xc in np.linspace(h.min() - span, h.max() + span, 31)
        for w in np.geomspace(0.05 * span, 20.0 * span, 24)
    ]

    def cols(g: tuple[float, float]) -> FloatArray:
        xc, w = g
        return np.column_stack(
            [np.ones_like(h), (2.0 / math.pi) * w / (4.0 * (h - xc) ** 2 + w * w)]
        )

    (xc, w), (y0, amp) = _best_linear(h, v, cols, grid)
    return [float(y0), float(xc), float(w), float(amp)]


@dataclass(frozen=True)
class FitModel:
    """One fitted form: its function, Jacobian, parameters, bounds and initial values.

    Attributes
    ----------
    name : str
        Registry key (``"sigmoid"``, ``"exp_decay"``, ``"lorentz"``).
    formula : str
        The form as text, H in mm, v in m/s.
    params : tuple of str
        Parameter names in the order of ``func``.
    units : tuple of str
        Unit of each parameter.
    func : callable
        ``func(H_mm, *params) -> v`` (m/s).
    jac : callable
        ``jac(H_mm, *params) -> (n, p)`` derivatives.
    lower, upper : tuple of float
        Bounds of the parameters (``-inf``/``inf`` for none).
    guess : callable
        ``guess(H_mm, v) -> p0``, inside the bounds.
    """

    name: str
    formula: str
    params: tuple[str, ...]
    units: tuple[str, ...]
    func: Callable[..., FloatArray]
    jac: Callable[..., FloatArray]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    guess: Callable[[FloatArray, FloatArray], list[float]]


_INF = math.inf

#: The forms that :func:`fit_curve` fits, by name.
FIT_MODELS: Mapping[str, FitModel] = {
    "sigmoid": FitModel(
        "sigmoid",
        "a - b / (1 + exp(c H - d))",
        ("a", "b", "c", "d"),
        ("m/s", "m/s", "1/mm", "1"),
        sigmoid,
        _sigmoid_jac,
        (-_INF, -_INF, 0.0, -_INF),
        (_INF, _INF, _INF, _INF),
        _sigmoid_guess,
    ),
    "exp_decay": FitModel(
        "exp_decay",
        "y0 + A exp(-H / t)",
        ("y0", "A", "t"),
        ("m/s", "m/s", "mm"),
        exp_decay,
        _exp_jac,
        (-_INF, -_INF, 0.0),
        (_INF, _INF, _INF),
        _exp_guess,
    ),
    "lorentz": FitModel(
        "lorentz",
        "y0 + (2 A / pi) w / (4 (H - xc)^2 + w^2)",
        ("y0", "xc", "w", "A"),
        ("m/s", "mm", "mm", "m/s mm"),
        lorentz,
        _lorentz_jac,
        (-_INF, -_INF, 0.0, -_INF),
        (_INF, _INF, _INF, _INF),
        _lorentz_guess,
    ),
}

# --------------------------------------------------------------------------------------------
# Fitting
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CurveFit:
    """A least-squares fit of one of :data:`FIT_MODELS` to (H, v) data.

    Attributes
    ----------
    model : str
        Key of :data:`FIT_MODELS`.
    params : ndarray, shape (p,)
        Fitted parameters in the order of ``FIT_MODELS[model].params`` (H in mm, v in m/s).
    stderr : ndarray, shape (p,)
        Standard errors ``sqrt(diag(covariance))`` (inf where not identifiable).
    covariance : ndarray, shape (p, p)
        Parameter covariance, scaled by the residual variance.
    H_mm, v : ndarray, shape (n,)
        The data (mm, m/s).
    residuals : ndarray, shape (n,)
        ``v - model(H)`` (m/s).
    r_squared : float
        Coefficient of determination (NaN when ``v`` has no spread).
    rmse : float
        Root-mean-square residual, m/s.
    notes : tuple of str
        Warnings of the optimiser (e.g. a covariance that could not be estimated).
    problems : tuple of str
        Why the parameters are not identifiable from the data (module docstring); empty for a
        fit whose coefficients mean something.
    """

    model: str
    params: FloatArray
    stderr: FloatArray
    covariance: FloatArray
    H_mm: FloatArray
    v: FloatArray
    residuals: FloatArray
    r_squared: float
    rmse: float
    notes: tuple[str, ...] = field(default=())
    problems: tuple[str, ...] = field(default=())

    @property
    def identifiable(self) -> bool:
        """Whether the data determine the parameters (no :attr:`problems`)."""
        return not self.problems

    @property
    def problem_message(self) -> str:
        """``"fit not identifiable: <problems>"``, or "" for an identifiable fit."""
        return "fit not identifiable: " + "; ".join(self.problems) if self.problems else ""

    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of the parameters."""
        return FIT_MODELS[self.model].params

    @property
    def n_points(self) -> int:
        """Number of data points."""
        return int(self.H_mm.size)

    @property
    def dof(self) -> int:
        """Residual degrees of freedom ``n - p``."""
        return self.n_points - len(self.param_names)

    def value(self, name: str) -> float:
        """Fitted value of the parameter ``name``."""
        return float(self.params[self._index(name)])

    def error(self, name: str) -> float:
        """Standard error of the parameter ``name``."""
        return float(self.stderr[self._index(name)])

    def _index(self, name: str) -> int:
        try:
            return self.param_names.index(name)
        except ValueError:
            raise InputError(
                f"model {self.model!r} has no parameter {name!r}; its parameters are "
                f"{', '.join(self.param_names)}"
            ) from None

    def as_params(self) -> dict[str, float]:
        """``{name: value}``."""
        return {n: float(v) for n, v in zip(self.param_names, self.params, strict=True)}

    def __call__(self, H_mm: npt.ArrayLike) -> FloatArray:
        """The fitted law at H (mm), m/s."""
        return FIT_MODELS[self.model].func(np.asarray(H_mm, dtype=np.float64), *self.params)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly summary (no data arrays); NaN and inf become None."""

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "model": self.model,
            "formula": FIT_MODELS[self.model].formula,
            "params": {n: num(v) for n, v in zip(self.param_names, self.params, strict=True)},
            "stderr": {n: num(v) for n, v in zip(self.param_names, self.stderr, strict=True)},
            "r_squared": num(self.r_squared),
            "rmse_m_s": num(self.rmse),
            "n_points": self.n_points,
            "notes": list(self.notes),
            "identifiable": self.identifiable,
            "problems": list(self.problems),
        }


def float_vector(name: str, value: npt.ArrayLike) -> FloatArray:
    """``value`` as a finite 1-D float array; InputError naming ``name`` otherwise."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers; got {value!r:.80}") from None
    if a.ndim != 1:
        raise InputError(f"{name} must be one-dimensional; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.isfinite(a)))
        raise InputError(f"{name} has {bad} NaN or infinite values; drop them before fitting")
    return a


# From the grid start the paper's laws converge in under 15 evaluations, even with noise.
_MAX_NFEV = 500


def _shape_hint(h: FloatArray, y: FloatArray) -> str:
    """Why a form may not fit: most often data that are a straight line in H."""
    slope, icpt = np.polyfit(h, y, 1)
    sst = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - (slope * h + icpt)) ** 2)) / sst if sst > 0 else math.nan
    if r2 > 0.999:
        return (
            f"the data are a straight line in H (slope {slope:.4g} m/s per mm, R^2 = {r2:.5f}), "
            "which these forms reach only in a limit (parameters running off to infinity)"
        )
    return "the data may not have this shape"


def _scales(m: FitModel, h: FloatArray, y: FloatArray, popt: FloatArray) -> FloatArray:
    """The natural scale of each parameter (module docstring), for the identifiability tests."""
    v_scale = max(float(np.max(np.abs(y))), float(np.ptp(y)), 1e-12)
    mm = max(float(np.max(np.abs(h))), float(np.ptp(h)))
    per_mm = 1.0 / _span(h)
    steep = [abs(float(x)) for x, u in zip(popt, m.units, strict=True) if u == "1/mm"]
    by_unit = {
        "m/s": v_scale,
        "mm": mm,
        "1/mm": per_mm,
        "1": max(1.0, (steep[0] if steep else 0.0) * mm),
        "m/s mm": v_scale * mm,
    }
    return np.array([by_unit.get(u, 1.0) for u in m.units])


def _identifiability(
    m: FitModel, h: FloatArray, y: FloatArray, popt: FloatArray, stderr: FloatArray
) -> list[str]:
    """Why the data do not determine the parameters of a converged fit; [] when they do."""
    p = len(m.params)
    problems: list[str] = []
    if h.size < p + 2:
        problems.append(
            f"only {h.size} points for {p} parameters (at least {p + 2} are needed for "
            "standard errors)"
        )
    inf = [n for n, e in zip(m.params, stderr, strict=True) if not math.isfinite(float(e))]
    if inf:
        problems.append(
            f"infinite standard error of {', '.join(inf)} (singular covariance: the data do not "
            "determine them)"
        )
    scale = _scales(m, h, y, popt)
    for i, name in enumerate(m.params):
        value, err, unit = float(popt[i]), float(stderr[i]), m.units[i]
        for bound in (m.lower[i], m.upper[i]):
            if math.isfinite(bound) and abs(value - bound) <= 1e-6 * scale[i]:
                problems.append(f"{name} = {value:.3g} {unit} is at its bound {bound:g}")
        if math.isfinite(err) and abs(value) > 10.0 * scale[i] and err > abs(value):
            problems.append(
                f"{name} = {value:.3g} +- {err:.3g} {unit}: far outside the data and not "
                "determined by them"
            )
    return problems


def fit_curve(
    H_mm: npt.ArrayLike,
    v: npt.ArrayLike,
    model: str,
    *,
    p0: Sequence[float] | None = None,
    sigma: npt.ArrayLike | None = None,
) -> CurveFit:
    """Fit one of the paper's forms to velocity data with :func:`scipy.optimize.curve_fit`.

    Parameters
    ----------
    H_mm : array_like, shape (n,)
        Axial distance downstream of the spindle tip, mm.
    v : array_like, shape (n,)
        Velocity component, m/s.
    model : {"sigmoid", "exp_decay", "lorentz"}
        The form (module docstring; :data:`FIT_MODELS`).
    p0 : sequence of float, optional
        Initial values; default from a grid search (module docstring).
    sigma : array_like, shape (n,), optional
        Relative uncertainties of ``v`` (weights ``1 / sigma^2``; the covariance is still
        scaled by the residual variance).

    Returns
    -------
    CurveFit
        Also when the data do not determine the parameters: then ``identifiable`` is False and
        ``problems`` says why (module docstring).

    Raises
    ------
    InputError
        Unknown model, arrays of different lengths or with NaN/inf, fewer points than
        parameters + 1, or all H equal.
    SolverError
        The optimiser did not converge.
    """
    if model not in FIT_MODELS:
        raise InputError(
            f"model must be one of {', '.join(repr(m) for m in FIT_MODELS)}; got {model!r}"
        )
    m = FIT_MODELS[model]
    h = float_vector("H_mm", H_mm)
    y = float_vector("v", v)
    if h.size != y.size:
        raise InputError(f"H_mm and v must have one length; got {h.size} and {y.size}")
    p = len(m.params)
    if h.size < p + 1:
        raise InputError(
            f"a {model} fit has {p} parameters and needs at least {p + 1} points; got {h.size}"
        )
    if np.ptp(h) <= 0.0:
        raise InputError(f"all {h.size} points have H = {h[0]:g} mm: nothing to fit against")
    sig = None
    if sigma is not None:
        sig = float_vector("sigma", sigma)
        if sig.size != h.size or np.any(sig <= 0.0):
            raise InputError(f"sigma must have {h.size} positive values")
    start = list(p0) if p0 is not None else m.guess(h, y)
    if len(start) != p:
        raise InputError(f"p0 must have {p} values ({', '.join(m.params)}); got {len(start)}")
    lo, hi = np.array(m.lower), np.array(m.upper)
    # curve_fit needs a start strictly inside the bounds.
    inner_lo = np.where(
        np.isfinite(lo), lo + 1e-12 * (1.0 + np.abs(np.where(np.isfinite(lo), lo, 0.0))), lo
    )
    start_arr = np.clip(np.asarray(start, dtype=np.float64), inner_lo, hi)
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            popt, pcov = curve_fit(
                m.func,
                h,
                y,
                p0=start_arr,
                sigma=sig,
                jac=m.jac,
                bounds=(lo, hi),
                method="trf",
                x_scale="jac",
                ftol=1e-14,
                xtol=1e-14,
                gtol=1e-14,
                max_nfev=_MAX_NFEV,
            )
        except RuntimeError:
            raise SolverError(
                f"the {model} fit did not converge in {_MAX_NFEV} evaluations; " + _shape_hint(h, y)
            ) from None
    for w in caught:
        if issubclass(w.category, OptimizeWarning | RuntimeWarning):
            notes.append(str(w.message))
        else:  # pragma: no cover - not expected from curve_fit
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    popt = np.asarray(popt, dtype=np.float64)
    pcov = np.asarray(pcov, dtype=np.float64)
    # curve_fit inverts J^T J with a pseudo-inverse, which gives a finite (even zero) variance
    # to a parameter the data do not determine; such a fit gets infinite errors instead.
    jac = m.jac(h, *popt)
    if sig is not None:
        jac = jac / sig[:, None]
    sv = np.linalg.svd(jac, compute_uv=False)
    if not np.all(np.isfinite(sv)) or sv[-1] <= 1e-10 * sv[0]:
        pcov = np.full((p, p), np.inf)
        notes.append(
            "the parameters are not all determined by the data (rank-deficient Jacobian): "
            "standard errors are infinite"
        )
    diag = np.diag(pcov)
    stderr = np.where(np.isfinite(diag) & (diag >= 0.0), np.sqrt(np.abs(diag)), np.inf)
    resid = y - m.func(h, *popt)
    ssr = float(np.sum(resid**2))
    sst = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ssr / sst if sst > 0.0 else math.nan
    return CurveFit(
        model=model,
        params=_readonly(popt),
        stderr=_readonly(stderr),
        covariance=_readonly(pcov),
        H_mm=_readonly(h.copy()),
        v=_readonly(y.copy()),
        residuals=_readonly(resid),
        r_squared=r2,
        rmse=math.sqrt(ssr / h.size),
        notes=tuple(notes),
        problems=tuple(_identifiability(m, h, y, popt, stderr)),
    )


# --------------------------------------------------------------------------------------------
# Per cone section
# --------------------------------------------------------------------------------------------
