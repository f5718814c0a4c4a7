"""What a report shows: a result folder read back, and the analysis of its final state.

:func:`load_result` reads ``result.nc`` (and ``summary.json`` when present) of a folder that
``vortexfiber run -o OUT`` wrote and rebuilds the spindle from the scenario stored in the file;
:func:`analyse` runs the paper's analysis (wrapping angles and helix fit, velocities and their
fits, measured angles) on the last stored step or time. Nothing here draws or writes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vortexfiber.analysis import (
    PAPER_WRAP_ANGLES_DEG,
    AngleComparison,
    FibreVelocity,
    HelixAnalysis,
    MeasuredAngles,
    VelocityFits,
    analyse_helix,
    fit_velocity_sections,
    surface_nodes,
    velocity_from_result,
)
from vortexfiber.errors import InputError, VortexfiberError

__all__ = ["ReportAnalysis", "ResultData", "analyse", "load_result"]

RESULT_NAME = "result.nc"
SUMMARY_NAME = "summary.json"


@dataclass
class ResultData:
    """A result read back from its folder.

    Attributes
    ----------
    folder : pathlib.Path
        The result folder.
    dataset : xarray.Dataset
        ``result.nc``.
    summary : dict
        ``summary.json`` ({} when absent or unreadable; ``notes`` says so).
    scenario_text : str
        The scenario TOML stored in the result (attribute ``scenario``).
    scenario : Scenario or None
        The parsed scenario (None when it no longer validates; ``notes`` says why).
    spindle : object
        The spindle of the scenario (the paper's default spindle when the scenario is None).
    paper_spindle : bool
        Whether the spindle is the paper's two-cone one (the paper's numbers apply).
    fibre_diameter : float or None
        Fibre diameter (m).
    notes : list of str
        What could not be read and what was assumed instead.
    """

    folder: Path
    dataset: Any
    summary: dict[str, Any]
    scenario_text: str
    scenario: Any
    spindle: Any
    paper_spindle: bool
    fibre_diameter: float | None
    notes: list[str] = field(default_factory=list)

    @property
    def step_dim(self) -> str:
        """``"time"`` for a dynamic result, else ``"step"``."""
        return "time" if "time" in self.dataset["position"].dims else "step"

    def final_positions(self) -> np.ndarray:
        """Node positions (n, 3) in m of the last stored step or time."""
        return np.asarray(
            self.dataset["position"].isel({self.step_dim: -1}).values, dtype=np.float64
        )

    def final_gap(self) -> np.ndarray | None:
        """Fibre-to-spindle gaps (n,) in m of the last stored state, if stored."""
        if "gap" not in self.dataset.variables:
            return None
        return np.asarray(self.dataset["gap"].isel({self.step_dim: -1}).values, dtype=np.float64)


def load_result(folder: str | Path) -> ResultData:
    """Read a result folder written by ``vortexfiber run -o OUT``.

    Raises
    ------
    InputError
        When the folder or its ``result.nc`` is missing or unreadable, or the file has no
        node positions.
    """
    from vortexfiber.config import fibre_properties, loads_scenario
    from vortexfiber.geometry import paper_spindle
    from vortexfiber.results import read_result

    d = Path(folder)
    if not d.is_dir():
        raise InputError(
            f"result folder {d} does not exist; give a folder written by 'vortexfiber run -o "
            "OUT' or a scenario file SCENARIO.toml"
        )
    nc = d / RESULT_NAME
    if not nc.is_file():
        raise InputError(
            f"{d} holds no {RESULT_NAME}: it is not a result folder (run 'vortexfiber run -o "
            f"{d}' first, or give a scenario file)"
        )
    ds = read_result(nc)
    if "position" not in ds.variables or ds["position"].ndim != 3:
        raise InputError(f"{nc} has no node positions (variable 'position'): not a fibre result")
    notes: list[str] = []
    summary: dict[str, Any] = {}
    sfile = d / SUMMARY_NAME
    if sfile.is_file():
        try:
            summary = json.loads(sfile.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            notes.append(f"{SUMMARY_NAME} could not be read ({exc}); left out")
    else:
        notes.append(f"no {SUMMARY_NAME} in {d}: the run's summary and versions are left out")
    text = str(ds.attrs.get("scenario", ""))
    scenario = None
    if text:
        try:
            scenario = loads_scenario(text, source=f"{nc} (attribute 'scenario')")
        except VortexfiberError as exc:
            notes.append(f"the stored scenario does not validate any more ({exc})")
    else:
        notes.append("the result stores no scenario")
    if scenario is not None:
        # The one place that maps spindle settings to geometry (the run uses it too).
        from vortexfiber.scenario import make_spindle

        spindle = make_spindle(scenario)
        is_paper = not scenario.spindle.profile
        diameter: float | None = float(fibre_properties(scenario.fiber).diameter)
    else:
        spindle = paper_spindle()
        is_paper = True
        diameter = None
        notes.append("the spindle is taken as the paper's default spindle")
    fibre = summary.get("fibre", {}) if isinstance(summary.get("fibre"), dict) else {}
    if isinstance(fibre.get("diameter_m"), int | float):
        diameter = float(fibre["diameter_m"])
    return ResultData(
        folder=d,
        dataset=ds,
        summary=summary,
        scenario_text=text,
        scenario=scenario,
        spindle=spindle,
        paper_spindle=is_paper,
        fibre_diameter=diameter,
        notes=notes,
    )


@dataclass
class ReportAnalysis:
    """The analysis a report shows (:func:`analyse`).

    Attributes
    ----------
    positions : ndarray, shape (n, 3)
        Final node positions (m).
    helix : HelixAnalysis
        Wrapping angles and helix fit per cone section.
    velocity : FibreVelocity or None
        Fibre velocities (None: ``velocity_note`` says why).
    velocity_note : str
        Where the velocities come from, or why there are none.
    velocity_nodes : ndarray of bool, shape (n,)
        The nodes whose velocities are fitted (on the spindle surface, within the sections).
    fits : VelocityFits or None
        The per-section velocity fits.
    measured : MeasuredAngles or None
        The measured angles, when given.
    comparisons : list of (AngleComparison, AngleComparison)
        Per simulated reference angle: the comparison with all readings, and with the bobbin
        means (the second None with fewer than two bobbins).
    """

    positions: np.ndarray
    helix: HelixAnalysis
    velocity: FibreVelocity | None
    velocity_note: str
    velocity_nodes: np.ndarray
    fits: VelocityFits | None
    measured: MeasuredAngles | None
    comparisons: list[tuple[AngleComparison, AngleComparison | None]]


def _section_breaks(spindle: Any) -> tuple[float, ...]:
    """The spindle's cone sections, or one section from the tip to its end (custom profile)."""
    br = getattr(spindle, "section_breaks", None)
    if br is not None:
        return tuple(float(b) for b in br)
    return (0.0, float(spindle.z_range[1]))


def analyse(
    data: ResultData, measured: MeasuredAngles | None = None, *, confidence: float = 0.95
) -> ReportAnalysis:
    """Run the paper's analysis on the last stored state of a result."""
    pos = data.final_positions()
    gap = data.final_gap()
    d = data.fibre_diameter
    tol = max(10e-6, 2.0 * d) if d is not None else 10e-6  # as the run measures the wrap
    breaks = _section_breaks(data.spindle)
    helix = analyse_helix(
        pos,
        data.spindle,
        contact_gap=gap,
        contact_tolerance=tol,
        section_breaks=None if hasattr(data.spindle, "section_breaks") else breaks,
        paper_angles=PAPER_WRAP_ANGLES_DEG if data.paper_spindle else None,
    )

    velocity: FibreVelocity | None = None
    fits: VelocityFits | None = None
    nodes = np.zeros(pos.shape[0], dtype=bool)
    omega = data.summary.get("whirl_rate_rad_s")
    try:
        velocity = velocity_from_result(
            data.dataset, omega=float(omega) if isinstance(omega, int | float) else None
        )
        note = velocity.source
    except InputError as exc:
        note = str(exc)
    if velocity is not None:
        # The paper's forms are for its two cone sections; another spindle is cut at the
        # paper's H = 5.25 and 11.15 mm all the same, so that the fits stay comparable.
        br = breaks if len(breaks) == 3 else None
        lo, hi = (br[0], br[-1]) if br is not None else (0.0, 11.15e-3)
        in_range = (velocity.H >= lo) & (velocity.H <= hi)
        nodes = surface_nodes(helix.wrap) & in_range
        if np.count_nonzero(nodes) < 5:
            nodes = in_range
            note += (
                "; fewer than 5 nodes lie on the spindle surface, so all nodes in range are used"
            )
        else:
            note += "; nodes on the spindle surface"
        finite = (
            np.isfinite(velocity.radial)
            & np.isfinite(velocity.tangential)
            & np.isfinite(velocity.axial)
        )
        nodes &= finite
        fits = fit_velocity_sections(
            velocity.H[nodes],
            velocity.radial[nodes],
            velocity.tangential[nodes],
            velocity.axial[nodes],
            section_breaks=br,
        )

    comparisons: list[tuple[AngleComparison, AngleComparison | None]] = []
    if measured is not None and measured.n >= 2:
        refs: list[tuple[str, float]] = []
        for s in helix.sections:
            cone = f"cone {s.section + 1}"
            if math.isfinite(s.wrap_angle_deg):
                refs.append((f"simulated wrap angle to the generatrix, {cone}", s.wrap_angle_deg))
            if math.isfinite(s.helix_angle_deg):
                refs.append((f"simulated helix angle to the axis, {cone}", s.helix_angle_deg))
            if s.paper_angle_deg is not None:
                refs.append((f"paper, {cone} (sec. 3.3)", s.paper_angle_deg))
        two = len(measured.bobbins) >= 2
        for label, ang in refs:
            all_r = measured.compare(ang, confidence=confidence, reference_label=label)
            by_b = (
                measured.compare(ang, confidence=confidence, reference_label=label, by_bobbin=True)
                if two
                else None
            )
            comparisons.append((all_r, by_b))
    return ReportAnalysis(
        positions=pos,
        helix=helix,
        velocity=velocity,
        velocity_note=note,
        velocity_nodes=nodes,
        fits=fits,
        measured=measured,
        comparisons=comparisons,
    )
