r"""An analytic swirl-chamber vortex about the spindle axis (z), with an optional spindle wall.

This is the CFD-free flow model of docs/physics.md sec. 4: a kinematic field built from the classic
vortex profiles, not a Navier-Stokes solution (except the pure Burgers vortex, see below). With
``r`` the distance from the z axis, ``zeta = z - jet_plane_z`` and the sense
``sigma = swirl_direction`` (+1 = counter-clockwise about +z), the cylindrical components are

    u_theta = sigma * V * f(r) * A(zeta)
    u_r     = -U_r * h(r) * A(zeta)                  (profiles other than "burgers")
    u_r     = -a r / 2,  a = 2 U_r / r_m              ("burgers": the Burgers strain)
    u_z     = U_a * (1 - kappa * exp(-r^2 / r_m^2))  (+ a * zeta for "burgers")

with ``V = peak_tangential_velocity``, ``r_m = core_radius`` (where u_theta peaks),
``U_r = radial_velocity`` (positive inwards), ``U_a = axial_velocity`` (positive downstream),
``kappa = axial_deficit``.

Tangential profile ``f(r)``, normalised so that ``max f = f(r_m) = 1`` (docs/physics.md sec. 4, with
each profile's own core radius ``r_c`` derived from ``r_m``):

- ``"rankine"``: ``f = r / r_m`` for r <= r_m, ``r_m / r`` beyond (r_c = r_m,
  Omega = V / r_m). Continuous, with a kink at r_m.
- ``"lamb-oseen"`` and ``"burgers"``: ``u_theta = Gamma / (2 pi r) (1 - exp(-r^2 / r_c^2))``;
  the peak lies at ``r_m = sqrt(s*) r_c = 1.12091 r_c`` where ``s*`` solves
  ``exp(s) = 1 + 2 s`` (s* = 1.25643), so ``r_c = r_m / 1.12091`` and
  ``Gamma = 2 pi r_m V / (1 - exp(-s*))``.
- ``"vatistas"``: ``u_theta = Gamma / (2 pi r_c) (r / r_c) / (1 + (r / r_c)^(2 n))^(1 / n)``;
  the peak lies at r = r_c for every n, so r_c = r_m and ``Gamma = 2 pi r_m V 2^(1 / n)``.
  n = ``vatistas_n``: 1 is Scully's vortex, large n tends to Rankine, 2 fits many confined
  swirl chambers (the default).

Radial profile ``h(r)``: the Lamb-Oseen shape normalised to a peak of 1 at r_m, i.e. a line
sink ``-Q / (2 pi r)`` far out with a viscous core, so the inflow vanishes linearly on the axis.

Axial profile: uniform ``U_a`` far from the axis with a Gaussian deficit of relative depth ``kappa``
and width r_m at the axis (kappa = 0 uniform, 1 stagnant axis, > 1 reverse flow on the axis as CFD
of MVS nozzles shows, docs/physics.md sec. 4). The axial through-flow does not decay with z.

Axial envelope of the swirl (and of the sink), ``L_d = swirl_decay_length``,
``L_u = swirl_onset_length``, ``lambda = L_u / L_d``:

    A(zeta) = (1 + lambda) / (exp(zeta / L_d) + lambda * exp(-zeta / L_u))

This is smooth (C-infinity), has its maximum A = 1 exactly at the jet plane (zeta = 0), decays
as ``(1 + lambda) exp(-zeta / L_d)`` downstream (wall friction consumes the swirl) and as
``exp(zeta / L_u)`` upstream towards the fibre inlet. ``swirl_decay_length = inf`` gives a
z-independent vortex (A = 1 everywhere; the onset is then off too).

``"burgers"`` replaces the sink by the Burgers strain ``u_r = -a r / 2``, ``u_z += a zeta``
(divergence-free; the strain does not decay with z and grows linearly with |zeta|). With
``swirl_decay_length = inf`` and ``axial_deficit = 0`` the field is the Burgers vortex with an
eddy viscosity ``nu = a r_c^2 / 4`` and a uniform axial drift.

Optional ``wall`` (the spindle): the wall-normal part of the velocity is blended out over
``wall_layer`` so air slides along the cone (see :mod:`vortexfiber.flow.wall`).

Defaults (docs/physics.md sec. 4): V = 150 m/s at r_m = 1 mm, so u_theta is 110-150 m/s between the
spindle tip radius 0.55 mm and the chamber wall 1.75 mm at the jet plane (physical: 100-250 m/s; an
early CFD case of this project: about 140 m/s near the wall), 60 m/s axial, 5 m/s inflow, swirl
halved about 16 mm downstream of the jet plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from vortexfiber.flow.base import (
    AIR_DENSITY,
    AIR_VISCOSITY,
    BaseFlowField,
    FloatArray,
    check_air,
    check_choice,
    check_real,
    check_sign,
)
from vortexfiber.flow.wall import WallSurface, blend_tangent_to_wall, check_wall

SWIRL_PROFILES = ("rankine", "lamb-oseen", "burgers", "vatistas")


def _lamb_oseen_peak() -> float:
    """Root s* > 0 of ``exp(s) = 1 + 2 s``: the Lamb-Oseen peak at ``r^2 / r_c^2 = s*``."""
    s = 1.25
    for _ in range(50):
        step = (math.exp(s) - 1.0 - 2.0 * s) / (math.exp(s) - 2.0)
        s -= step
        if abs(step) < 1e-16:
            break
    return s


#: ``r_m^2 / r_c^2`` at the peak of the Lamb-Oseen profile (1.2564312086261696).
LAMB_OSEEN_S_PEAK = _lamb_oseen_peak()
#: ``r_m / r_c`` for the Lamb-Oseen and Burgers profiles (1.1209).
LAMB_OSEEN_PEAK_RATIO = math.sqrt(LAMB_OSEEN_S_PEAK)


_PROFILE_ID = {"rankine": 0, "lamb-oseen": 1, "burgers": 1, "vatistas": 2}


@njit(cache=True, inline="always")
def _lamb_oseen_point(r, r_m):
    """Normalised Lamb-Oseen profile: ``f / r`` (1/m) and ``f'`` (1/m), peak f(r_m) = 1."""
    s_star = LAMB_OSEEN_S_PEAK
    k = s_star / (-math.expm1(-s_star) * r_m)
    s = r * r * (s_star / (r_m * r_m))  # r^2 / r_c^2
    phi = -math.expm1(-s) / s if s > 0.0 else 1.0  # (1 - e^-s) / s, -> 1 on the axis
    return k * phi, k * (2.0 * math.exp(-s) - phi)


@njit(cache=True, inline="always")
def _rankine_point(r, r_m):
    """Normalised Rankine profile: ``f / r`` and ``f'`` (1/m)."""
    if r <= r_m:
        return 1.0 / r_m, 1.0 / r_m
    return r_m / (r * r), -r_m / (r * r)


@njit(cache=True, inline="always")
def _vatistas_point(r, r_m, n):
    """Normalised Vatistas profile (r_c = r_m): ``f / r`` and ``f'`` (1/m).

    Written with ``min(rho, 1 / rho)^(2 n)`` so that no power overflows far from the axis.
    """
    c = 2.0 ** (1.0 / n) / r_m
    rho = r / r_m
    if rho <= 1.0:
        t_in = rho ** (2.0 * n)
        p_in = (1.0 + t_in) ** (1.0 / n)
        return c / p_in, c * (1.0 - t_in) / ((1.0 + t_in) * p_in)
    t_out = rho ** (-2.0 * n)
    q_out = (1.0 + t_out) ** (1.0 / n)
    rho2 = rho * rho
    return c / (rho2 * q_out), c * (t_out - 1.0) / (rho2 * (1.0 + t_out) * q_out)


@njit(cache=True, inline="always")
def _envelope_point(z, jet, decay, onset, lam):
    """Axial envelope ``A`` and ``dA/dz`` (1/m) at one z (see SwirlFlow.envelope)."""
    if lam == 0.0:  # L_d = inf: z-independent vortex
        return 1.0, 0.0
    zeta = z - jet
    a_d = zeta / decay
    a_u = math.log(lam) - zeta / onset
    # overflow-free log(exp(a_d) + exp(a_u))
    if a_d >= a_u:
        log_den = a_d + math.log1p(math.exp(a_u - a_d))
    else:
        log_den = a_u + math.log1p(math.exp(a_d - a_u))
    env = (1.0 + lam) * math.exp(-log_den)
    w_d = math.exp(a_d - log_den)
    w_u = math.exp(a_u - log_den)
    return env, -env * (w_d / decay - w_u / onset)


@njit(cache=True)
def _envelope_loop(z, jet, decay, onset, lam, env, slope):
    for i in range(z.shape[0]):
        env[i], slope[i] = _envelope_point(z[i], jet, decay, onset, lam)


@njit(cache=True)
def swirl_kernel(
    x, prof, r_m, vn, amp, ua, kappa, urad, strain, jet, decay, onset, lam, u, g, want
):
    """Velocity (and, if ``want``, gradient) of the analytic swirl at points x (n, 3).

    One loop over points with the formulas of the module docstring; ``prof`` is 0 (Rankine),
    1 (Lamb-Oseen), 2 (Vatistas) or 3 (Burgers: Lamb-Oseen swirl, Burgers strain).
    """
    for p in range(x.shape[0]):
        xx = x[p, 0]
        yy = x[p, 1]
        z = x[p, 2]
        r = math.hypot(xx, yy)
        if r == 0.0:
            c = 1.0
            s = 0.0
        else:
            c = xx / r
            s = yy / r
        env, env_z = _envelope_point(z, jet, decay, onset, lam)
        if prof == 0:
            f_over_r, f_r = _rankine_point(r, r_m)
        elif prof == 2:
            f_over_r, f_r = _vatistas_point(r, r_m, vn)
        else:
            f_over_r, f_r = _lamb_oseen_point(r, r_m)
        ut_over_r = amp * f_over_r * env
        u_t = ut_over_r * r
        gauss = math.exp(-(r * r) / (r_m * r_m))
        u_z = ua * (1.0 - kappa * gauss)
        uz_r = ua * kappa * 2.0 * r / (r_m * r_m) * gauss
        uz_z = 0.0
        if prof == 3:
            ur_over_r = -0.5 * strain
            ur_r = ur_over_r
            ur_z = 0.0
            u_z = u_z + strain * (z - jet)
            uz_z = uz_z + strain
        else:
            h_over_r, h_r = _lamb_oseen_point(r, r_m)
            ur_over_r = -urad * h_over_r * env
            ur_r = -urad * h_r * env
            ur_z = -urad * h_over_r * r * env_z
        u_r = ur_over_r * r
        u[p, 0] = c * u_r - s * u_t
        u[p, 1] = s * u_r + c * u_t
        u[p, 2] = u_z
        if not want:
            continue
        # G = R m R^T, m = [[ur_r, -ut/r, ur_z], [ut_r, ur/r, ut_z], [uz_r, 0, uz_z]]
        m00 = ur_r
        m01 = -ut_over_r
        m02 = ur_z
        m10 = amp * f_r * env
        m11 = ur_over_r
        m12 = amp * f_over_r * r * env_z
        m20 = uz_r
        m21 = 0.0
        cc = c * c
        ss = s * s
        cs = c * s
        g[p, 0, 0] = cc * m00 - cs * (m01 + m10) + ss * m11
        g[p, 0, 1] = cs * (m00 - m11) + cc * m01 - ss * m10
        g[p, 1, 0] = cs * (m00 - m11) + cc * m10 - ss * m01
        g[p, 1, 1] = ss * m00 + cs * (m01 + m10) + cc * m11
        g[p, 0, 2] = c * m02 - s * m12
        g[p, 1, 2] = s * m02 + c * m12
        g[p, 2, 0] = c * m20 - s * m21
        g[p, 2, 1] = s * m20 + c * m21
        g[p, 2, 2] = uz_z


@dataclass(frozen=True, kw_only=True)
class SwirlFlow(BaseFlowField):
    """Analytic chamber vortex about the z axis (formulas in the module docstring).

    Parameters
    ----------
    profile
        Tangential profile: ``"rankine"``, ``"lamb-oseen"``, ``"burgers"`` or ``"vatistas"``
        (default).
    peak_tangential_velocity
        ``V``, the largest swirl speed (at r = core_radius on the jet plane), m/s,
        0 <= V <= 1000. Default 150.
    core_radius
        ``r_m``, radius at which u_theta peaks, m, 1e-6 <= r_m <= 0.05. Default 1.0e-3.
    vatistas_n
        Vatistas exponent n, 0.5 <= n <= 100 (only for ``"vatistas"``). Default 2. For n < 1
        the gradient stays finite but is not smooth across the axis (``(r / r_c)^(2 n)`` is
        not an even power of r there).
    swirl_direction
        +1 (default): counter-clockwise about +z; -1: clockwise.
    axial_velocity
        ``U_a``, axial speed far from the axis, m/s, positive downstream, |U_a| <= 600.
        Default 60.
    axial_deficit
        ``kappa``, relative axial deficit on the axis, 0 <= kappa <= 2. Default 0.5.
    radial_velocity
        ``U_r``, peak radial inflow (at r_m on the jet plane), m/s, positive inwards,
        |U_r| <= 600; for ``"burgers"`` it sets the strain rate ``a = 2 U_r / r_m``. Default 5.
    swirl_decay_length
        ``L_d``, e-folding length of the swirl downstream of the jet plane, m,
        1e-4 <= L_d <= inf. Default 0.02.
    swirl_onset_length
        ``L_u``, e-folding length of the swirl onset upstream of the jet plane, m,
        1e-5 <= L_u <= 1. Default 2.0e-3.
    jet_plane_z
        Axial position of the jet plane (swirl maximum), m, |z| <= 1. Default -1.5e-3
        (upstream of the spindle tip at z = 0).
    wall
        None (default) or the spindle surface with ``signed_distance(points)``.
    wall_layer
        ``delta``, thickness over which the wall-normal velocity is blended out, m,
        1e-7 <= delta <= 0.01. Default 2.0e-4.
    density
        Air density, kg/m^3, 0 < density <= 100. Default 1.2.
    viscosity
        Dynamic viscosity, Pa s, 0 < viscosity <= 1. Default 1.81e-5.
    """

    profile: str = "vatistas"
    peak_tangential_velocity: float = 150.0
    core_radius: float = 1.0e-3
    vatistas_n: float = 2.0
    swirl_direction: int = 1
    axial_velocity: float = 60.0
    axial_deficit: float = 0.5
    radial_velocity: float = 5.0
    swirl_decay_length: float = 0.02
    swirl_onset_length: float = 2.0e-3
    jet_plane_z: float = -1.5e-3
    wall: WallSurface | None = None
    wall_layer: float = 2.0e-4
    density: float = AIR_DENSITY
    viscosity: float = AIR_VISCOSITY
    _lambda: float = field(init=False, repr=False, compare=False, default=0.0)

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        check_choice("profile", self.profile, SWIRL_PROFILES)
        put(
            "peak_tangential_velocity",
            check_real(
                "peak_tangential_velocity",
                self.peak_tangential_velocity,
                unit="m/s",
                lo=0.0,
                hi=1000.0,
            ),
        )
        put("core_radius", check_real("core_radius", self.core_radius, unit="m", lo=1e-6, hi=0.05))
        put("vatistas_n", check_real("vatistas_n", self.vatistas_n, unit="", lo=0.5, hi=100.0))
        put("swirl_direction", check_sign("swirl_direction", self.swirl_direction))
        put(
            "axial_velocity",
            check_real("axial_velocity", self.axial_velocity, unit="m/s", lo=-600.0, hi=600.0),
        )
        put("axial_deficit", check_real("axial_deficit", self.axial_deficit, unit="", lo=0, hi=2))
        put(
            "radial_velocity",
            check_real("radial_velocity", self.radial_velocity, unit="m/s", lo=-600.0, hi=600.0),
        )
        put(
            "swirl_decay_length",
            check_real(
                "swirl_decay_length",
                self.swirl_decay_length,
                unit="m",
                lo=1e-4,
                hi=math.inf,
                allow_inf=True,
            ),
        )
        put(
            "swirl_onset_length",
            check_real("swirl_onset_length", self.swirl_onset_length, unit="m", lo=1e-5, hi=1.0),
        )
        put("jet_plane_z", check_real("jet_plane_z", self.jet_plane_z, unit="m", lo=-1, hi=1))
        put("wall", check_wall(self.wall))
        put("wall_layer", check_real("wall_layer", self.wall_layer, unit="m", lo=1e-7, hi=0.01))
        rho, mu = check_air(self.density, self.viscosity)
        put("density", rho)
        put("viscosity", mu)
        put("_lambda", self.swirl_onset_length / self.swirl_decay_length)

    # -- profiles -------------------------------------------------------------------------

    def envelope(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Axial envelope ``A(z)`` of the swirl (max 1 at the jet plane) and ``dA/dz`` (1/m)."""
        za = np.asarray(z, dtype=np.float64)
        flat = np.ascontiguousarray(za.reshape(-1))
        env, slope = np.empty_like(flat), np.empty_like(flat)
        _envelope_loop(
            flat,
            self.jet_plane_z,
            self.swirl_decay_length,
            self.swirl_onset_length,
            self._lambda,
            env,
            slope,
        )
        return env.reshape(za.shape), slope.reshape(za.shape)

    @property
    def strain_rate(self) -> float:
        """Burgers strain rate ``a = 2 U_r / r_m``, 1/s (used only by ``"burgers"``)."""
        return 2.0 * self.radial_velocity / self.core_radius

    @property
    def vortex_core_radius(self) -> float:
        """The profile's own core radius ``r_c``, m (r_m / 1.12091 for Lamb-Oseen/Burgers)."""
        if self.profile in ("lamb-oseen", "burgers"):
            return self.core_radius / LAMB_OSEEN_PEAK_RATIO
        return self.core_radius

    @property
    def circulation(self) -> float:
        """Circulation ``Gamma`` of the profile formula (docs/physics.md sec. 4), m^2/s."""
        v, r_m = self.peak_tangential_velocity, self.core_radius
        if self.profile in ("lamb-oseen", "burgers"):
            return 2.0 * math.pi * r_m * v / -math.expm1(-LAMB_OSEEN_S_PEAK)
        if self.profile == "vatistas":
            return 2.0 * math.pi * r_m * v * 2.0 ** (1.0 / self.vatistas_n)
        return 2.0 * math.pi * r_m * v

    # -- evaluation -----------------------------------------------------------------------

    def _evaluate(
        self, x: FloatArray, t: float, gradient: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        n = x.shape[0]
        u = np.empty((n, 3))
        g = np.empty((n, 3, 3) if gradient else (0, 3, 3))
        prof = 3 if self.profile == "burgers" else _PROFILE_ID[self.profile]
        swirl_kernel(
            np.ascontiguousarray(x, dtype=np.float64),
            prof,
            self.core_radius,
            float(self.vatistas_n),
            float(self.swirl_direction * self.peak_tangential_velocity),
            self.axial_velocity,
            self.axial_deficit,
            self.radial_velocity,
            self.strain_rate,
            self.jet_plane_z,
            self.swirl_decay_length,
            self.swirl_onset_length,
            self._lambda,
            u,
            g,
            gradient,
        )
        grad = g if gradient else None
        if self.wall is not None:
            u, grad = blend_tangent_to_wall(x, u, grad, self.wall, self.wall_layer)
        return u, grad

    def describe(self) -> str:
        sense = "counter-clockwise" if self.swirl_direction > 0 else "clockwise"
        prof = self.profile + (f" (n = {self.vatistas_n:g})" if self.profile == "vatistas" else "")
        radial = (
            f"Burgers strain a = {self.strain_rate:g} 1/s"
            if self.profile == "burgers"
            else f"radial inflow {self.radial_velocity:g} m/s at r = {self.core_radius:g} m"
        )
        wall = (
            f"; flow made tangent to the wall over {self.wall_layer:g} m"
            if self.wall is not None
            else ""
        )
        return (
            f"analytic swirl about the z axis, {prof} profile, peak "
            f"{self.peak_tangential_velocity:g} m/s {sense} at r = {self.core_radius:g} m "
            f"(r_c = {self.vortex_core_radius:g} m, "
            f"Gamma = {self.circulation:g} m^2/s) on the jet plane z = {self.jet_plane_z:g} m, "
            f"decay length {self.swirl_decay_length:g} m downstream, onset length "
            f"{self.swirl_onset_length:g} m upstream; axial {self.axial_velocity:g} m/s "
            f"(axis deficit {self.axial_deficit:g}); {radial}{wall}; air density "
            f"{self.density:g} kg/m^3, viscosity {self.viscosity:g} Pa s"
        )
