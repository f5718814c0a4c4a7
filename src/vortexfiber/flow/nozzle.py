"""Swirl magnitudes from the nozzle: supply pressure and jet angle -> air velocities.

The jets are fed at the gauge pressure ``p`` and expand into the twisting chamber (close to
ambient pressure). The fully expanded isentropic jet speed (docs/physics.md sec. 4: about 490 m/s
at 0.55 MPa, T0 = 293 K) is

    v_j = sqrt(2 c_p T0 (1 - (p_a / (p + p_a))^((gamma - 1) / gamma))).

A jet inclined at ``theta`` to the spindle axis carries the tangential part ``v_j sin(theta)``
and the axial part ``v_j cos(theta)``. Mixing with the entrained air loses momentum, so the
chamber swirl and axial speed are these parts times efficiencies ``eta_t`` and ``eta_a``. The
default efficiencies (0.324 and 0.356) are a calibration, not a measurement: they make the paper's
0.55 MPa and 70 deg give the default swirl model's 150 m/s peak swirl and 60 m/s axial flow
(magnitudes of docs/physics.md sec. 4). The trend they encode (swirl grows weakly with pressure, as
v_j saturates, and strongly with the jet angle) is the one reported by Shang, Hu, Yu & Pei.
"""

from __future__ import annotations

import math

from vortexfiber.errors import ConfigError

__all__ = ["AMBIENT_PRESSURE", "jet_speed", "swirl_from_nozzle"]

AMBIENT_PRESSURE = 101_325.0  # Pa
GAMMA = 1.4
CP = 1004.5  # J/(kg K), dry air
T0 = 293.15  # K, supply temperature


def jet_speed(gauge_pressure: float, *, total_temperature: float = T0) -> float:
    """Fully expanded isentropic jet speed (m/s) for a supply at ``gauge_pressure`` (Pa)."""
    if not math.isfinite(gauge_pressure) or gauge_pressure <= 0:
        raise ConfigError(f"nozzle pressure must be > 0 Pa (gauge), got {gauge_pressure!r}")
    ratio = AMBIENT_PRESSURE / (gauge_pressure + AMBIENT_PRESSURE)
    return math.sqrt(2.0 * CP * total_temperature * (1.0 - ratio ** ((GAMMA - 1.0) / GAMMA)))


def swirl_from_nozzle(
    pressure_mpa: float,
    jet_angle_deg: float,
    *,
    swirl_efficiency: float = 0.324,
    axial_efficiency: float = 0.356,
) -> tuple[float, float]:
    """(peak tangential, axial) chamber air speeds in m/s from the nozzle settings."""
    if not 0 < jet_angle_deg <= 90:
        raise ConfigError(f"nozzle.jet_angle_deg = {jet_angle_deg!r}: must be in (0, 90]")
    v = jet_speed(pressure_mpa * 1e6)
    theta = math.radians(jet_angle_deg)
    return swirl_efficiency * v * math.sin(theta), axial_efficiency * v * math.cos(theta)
