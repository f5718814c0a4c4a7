r"""Core and wrapper fibres: a von Mises mixture on doubled angles.

Fibre orientations are axial data (a line at theta is the same as at theta + 180 deg); doubling
the angle makes them circular (Mardia & Jupp, *Directional Statistics*, 2000, sec. 9.3). The
doubled angles ``psi = 2 alpha`` of the fibres, relative to the yarn axis, are modelled as a
mixture of

- a von Mises component near 0 for the core fibres (nearly parallel to the axis),
- a von Mises component for the wrapper fibres,
- a uniform component for what belongs to neither (hairs, noise, edges of ribbons),

.. math::

    f(\psi) = \pi_c \, VM(\psi; \mu_c, \kappa_c) + \pi_w \, VM(\psi; \mu_w, \kappa_w)
              + \pi_u / (2\pi),
    \qquad VM(\psi; \mu, \kappa) = \frac{e^{\kappa \cos(\psi - \mu)}}{2 \pi I_0(\kappa)},

fitted by weighted expectation-maximisation (Dempster, Laird & Rubin 1977; the von Mises M-step
of Banerjee et al., JMLR 6, 2005): the mean is the direction of the weighted resultant and the
concentration solves ``A(kappa) = I_1(kappa) / I_0(kappa) = Rbar`` (Best & Fisher 1981
approximation, then Newton steps). The data are the coherence-weighted histogram of the doubled
angles (0.25 deg bins), which makes the fit cost independent of the image size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import special

__all__ = ["AxialMixture", "fit_axial_mixture", "kappa_from_rbar"]

FloatArray = npt.NDArray[np.float64]

_KAPPA_MAX = 5.0e4


def kappa_from_rbar(rbar: float) -> float:
    """Von Mises concentration with ``I1(kappa) / I0(kappa) = rbar`` (0 <= rbar < 1)."""
    r = min(max(float(rbar), 0.0), 1.0 - 1e-12)
    # Best & Fisher (1981) starting value
    if r < 0.53:
        k = 2 * r + r**3 + 5 * r**5 / 6
    elif r < 0.85:
        k = -0.4 + 1.39 * r + 0.43 / (1 - r)
    else:
        k = 1 / (r**3 - 4 * r**2 + 3 * r)
    for _ in range(3):  # Newton on A(k) - r, A'(k) = 1 - A^2 - A / k
        if k <= 0 or k >= _KAPPA_MAX:
            break
        a = float(special.i1e(k) / special.i0e(k))
        da = 1.0 - a * a - a / k
        if da <= 0:
            break
        k = k - (a - r) / da
    return float(min(max(k, 0.0), _KAPPA_MAX))


def _vm_pdf(psi: FloatArray, mu: float, kappa: float) -> FloatArray:
    # exp(k cos) / (2 pi I0(k)) = exp(k (cos - 1)) / (2 pi i0e(k)), stable for large k
    return np.exp(kappa * (np.cos(psi - mu) - 1.0)) / (2.0 * math.pi * float(special.i0e(kappa)))


@dataclass(frozen=True)
class AxialMixture:
    """A fitted core / wrapper / uniform mixture on doubled angles (radians).

    Attributes
    ----------
    mu_core, mu_wrap : float
        Mean doubled angles (rad, in (-pi, pi]); the fibre angles are half of them.
    kappa_core, kappa_wrap : float
        Concentrations (of the doubled angles).
    weight_core, weight_wrap, weight_uniform : float
        Mixing proportions (sum 1).
    iterations : int
        EM iterations done.
    converged : bool
        Whether the parameters settled (change of the means below 1e-7 rad).
    """

    mu_core: float
    kappa_core: float
    mu_wrap: float
    kappa_wrap: float
    weight_core: float
    weight_wrap: float
    weight_uniform: float
    iterations: int
    converged: bool

    def responsibilities(self, psi: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Posterior probabilities (core, wrapper) of doubled angles ``psi`` (rad)."""
        p = np.asarray(psi, dtype=np.float64)
        fc = self.weight_core * _vm_pdf(p, self.mu_core, self.kappa_core)
        fw = self.weight_wrap * _vm_pdf(p, self.mu_wrap, self.kappa_wrap)
        tot = fc + fw + self.weight_uniform / (2.0 * math.pi)
        return fc / tot, fw / tot

    @property
    def wrap_angle_deg(self) -> float:
        """Signed wrapper angle to the axis (deg), half the doubled mean."""
        return 0.5 * math.degrees(self.mu_wrap)

    @property
    def core_angle_deg(self) -> float:
        """Signed core angle to the axis (deg)."""
        return 0.5 * math.degrees(self.mu_core)

    @property
    def wrap_spread_deg(self) -> float:
        """Circular standard deviation of the wrapper angles (deg): half that of psi."""
        return _circ_sd_deg(self.kappa_wrap)

    @property
    def core_spread_deg(self) -> float:
        """Circular standard deviation of the core angles (deg)."""
        return _circ_sd_deg(self.kappa_core)


def _circ_sd_deg(kappa: float) -> float:
    if kappa <= 0:
        return math.inf
    a = float(special.i1e(kappa) / special.i0e(kappa))
    return 0.5 * math.degrees(math.sqrt(-2.0 * math.log(max(a, 1e-300))))


def fit_axial_mixture(
    psi: npt.ArrayLike,
    weights: npt.ArrayLike,
    *,
    core_window_deg: float = 15.0,
    bins: int = 1440,
    max_iter: int = 300,
    tol: float = 1e-7,
) -> AxialMixture:
    """Fit the core / wrapper / uniform mixture to weighted doubled angles (module docstring).

    Parameters
    ----------
    psi : array_like
        Doubled fibre angles to the yarn axis (rad).
    weights : array_like
        Non-negative weights (coherence), the same shape.
    core_window_deg : float, optional
        The core starts at 0 and the wrapper at the histogram's peak outside
        ``|alpha| < core_window_deg`` (fibre angle, deg). Default 15.
    bins : int, optional
        Histogram bins over the circle. Default 1440 (0.25 deg of psi).
    max_iter, tol : optional
        EM stopping rule.

    Returns
    -------
    AxialMixture
    """
    p = np.asarray(psi, dtype=np.float64).reshape(-1)
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    edges = np.linspace(-math.pi, math.pi, bins + 1)
    hist, _ = np.histogram(np.angle(np.exp(1j * p)), bins=edges, weights=w)
    x = 0.5 * (edges[:-1] + edges[1:])
    h = hist / max(float(hist.sum()), 1e-300)
    # starting values: core at 0, wrapper at the smoothed peak outside the core window
    kernel = np.exp(-0.5 * (np.arange(-40, 41) / 12.0) ** 2)
    sm = np.convolve(np.concatenate([h[-40:], h, h[:40]]), kernel, mode="same")[40:-40]
    outside = np.abs(x) > 2.0 * math.radians(core_window_deg)
    mu_w = float(x[outside][np.argmax(sm[outside])]) if outside.any() else math.pi / 2
    mu_c, k_c, k_w = 0.0, 20.0, 20.0
    pi_c, pi_w, pi_u = 0.3, 0.5, 0.2
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        fc = pi_c * _vm_pdf(x, mu_c, k_c)
        fw = pi_w * _vm_pdf(x, mu_w, k_w)
        fu = np.full_like(x, pi_u / (2.0 * math.pi))
        tot = fc + fw + fu
        tot = np.where(tot > 0, tot, 1e-300)
        rc, rw, ru = h * fc / tot, h * fw / tot, h * fu / tot
        pi_c, pi_w, pi_u = float(rc.sum()), float(rw.sum()), float(ru.sum())
        zc = complex(np.sum(rc * np.exp(1j * x)))
        zw = complex(np.sum(rw * np.exp(1j * x)))
        new_mu_c = math.atan2(zc.imag, zc.real) if pi_c > 0 else mu_c
        new_mu_w = math.atan2(zw.imag, zw.real) if pi_w > 0 else mu_w
        k_c = kappa_from_rbar(abs(zc) / pi_c) if pi_c > 0 else k_c
        k_w = kappa_from_rbar(abs(zw) / pi_w) if pi_w > 0 else k_w
        k_c, k_w = max(k_c, 1.0), max(k_w, 1.0)
        change = max(abs(new_mu_c - mu_c), abs(new_mu_w - mu_w))
        mu_c, mu_w = new_mu_c, new_mu_w
        if change < tol and it > 5:
            converged = True
            break
    # keep the component nearer 0 as the core
    if abs(mu_w) < abs(mu_c):
        mu_c, mu_w, k_c, k_w, pi_c, pi_w = mu_w, mu_c, k_w, k_c, pi_w, pi_c
    return AxialMixture(mu_c, k_c, mu_w, k_w, pi_c, pi_w, pi_u, it, converged)


def mode_seek(
    psi: npt.ArrayLike,
    weights: npt.ArrayLike,
    mu0: float,
    kappa: float,
    *,
    max_iter: int = 50,
    tol: float = 1e-8,
) -> float:
    r"""The mode of weighted circular data near ``mu0``: mean shift with a von Mises kernel.

    Iterates ``mu <- arg sum_i w_i exp(kappa cos(psi_i - mu)) e^{i psi_i}`` (Comaniciu & Meer,
    IEEE PAMI 24, 2002, on the circle). Unlike the component mean, the result is not pulled by
    a one-sided shoulder of mixed orientations (windows that straddle core and wrapper fibres).

    Parameters
    ----------
    psi, weights : array_like
        Doubled angles (rad) and their weights.
    mu0 : float
        Start (rad), e.g. the wrapper component's mean.
    kappa : float
        Kernel concentration, e.g. the wrapper component's.

    Returns
    -------
    float
        The mode (rad, in (-pi, pi]).
    """
    p = np.asarray(psi, dtype=np.float64).reshape(-1)
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    e = np.exp(1j * p)
    mu = float(mu0)
    for _ in range(max_iter):
        k = w * np.exp(kappa * (np.cos(p - mu) - 1.0))
        z = complex(np.sum(k * e))
        if z == 0:
            break
        new = math.atan2(z.imag, z.real)
        done = abs(math.remainder(new - mu, 2 * math.pi)) < tol
        mu = new
        if done:
            break
    return mu
