"""The sweep's plots: labels with the schema's units, plain ticks, failed and NaN cases shown.

The rows are those that :func:`vortexfiber.sweep.summary.collect_rows` builds from case
folders, written here by hand (no solve): a jet-angle sweep over 0.003 deg, one case failed,
one pending and one finished without a value on cone 2.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vortexfiber.sweep.summary import metric_figure, param_label, write_plots

KEY = "nozzle.jet_angle_deg"
ANGLES = [30.0, 30.0005, 30.001, 30.0015, 30.002, 30.003]
STATUS = ["converged", "converged", "failed", "converged", "pending", "converged"]
CONE2 = [48.1, math.nan, math.nan, 48.3, math.nan, 48.2]  # case 1 left no fibre on cone 2


def _rows() -> list[dict]:
    rows = []
    for k, (a, st, w2) in enumerate(zip(ANGLES, STATUS, CONE2, strict=True)):
        done = st == "converged"
        rows.append(
            {
                "case_id": f"{k:04d}-x",
                KEY: a,
                "status": st,
                "error": "did not converge" if st == "failed" else "",
                "wrap_angle_cone1_deg": 44.9 + k if done else math.nan,
                "wrap_angle_cone2_deg": w2,
                **{
                    m: (1.0 + k if done else math.nan)
                    for m in (
                        "turns",
                        "whirl_rate_rad_s",
                        "max_penetration_m",
                        "pseudo_steps",
                        "newton_iterations",
                        "wall_time_s",
                    )
                },
            }
        )
    return rows


def _draw(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return fig.axes[0]


@pytest.mark.parametrize(
    ("key", "label"),
    [
        ("nozzle.jet_angle_deg", "nozzle jet angle (deg)"),
        ("fiber.linear_density_dtex", "fiber linear density (dtex)"),
        ("airflow.swirl.peak_tangential_velocity", "airflow swirl peak tangential velocity (m/s)"),
        ("mesh.elements", "mesh elements"),
        ("nozzle.pressure_mpa", "nozzle pressure (MPa)"),
    ],
)
def test_parameter_labels_carry_the_schema_unit(key: str, label: str) -> None:
    assert param_label(key) == label


def test_labels_units_and_plain_ticks_for_a_tiny_range() -> None:
    ax = _draw(metric_figure(_rows(), "wrap_angle_cone1_deg", "deg", KEY, [KEY], "grid"))
    assert ax.get_xlabel() == "nozzle jet angle (deg)"  # not the dotted key
    assert ax.get_ylabel() == "wrap angle on cone 1 (deg)"
    # no "+3e1" offset: the ticks read 30.000 ... 30.003
    assert ax.xaxis.get_major_formatter().get_offset() == ""
    ticks = [t.get_text().replace("\u2212", "-") for t in ax.get_xticklabels() if t.get_text()]
    values = [float(t) for t in ticks]
    assert all(29.99 < v < 30.01 for v in values), ticks
    assert len(set(ticks)) == len(ticks) > 2
    # and the tick labels do not run into each other
    boxes = [t.get_window_extent() for t in ax.get_xticklabels() if t.get_text()]
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])


def test_many_values_get_round_ticks_that_do_not_overlap() -> None:
    rows = [
        {**_rows()[0], "case_id": f"{k:04d}-x", KEY: 30.0 + 1e-4 * k, "turns": 0.7 + 0.01 * k}
        for k in range(12)
    ]
    ax = _draw(metric_figure(rows, "turns", "1", KEY, [KEY], "grid"))
    assert ax.xaxis.get_major_formatter().get_offset() == ""
    boxes = [t.get_window_extent() for t in ax.get_xticklabels() if t.get_text()]
    assert len(boxes) >= 3
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])
    assert ax.get_title() == "12 of 12 cases plotted" and ax.get_legend() is None


def test_failed_pending_and_nan_cases_are_marked_and_counted() -> None:
    ax = _draw(metric_figure(_rows(), "wrap_angle_cone2_deg", "deg", KEY, [KEY], "grid"))
    # 3 cases with a value (0, 3, 5); marked: 1 failed (2), 1 pending (4), 1 NaN (1)
    assert (
        ax.get_title() == "3 of 6 cases plotted; marked at the bottom: 1 failed, 1 pending, 1 NaN"
    )
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["failed: 1", "pending (not run): 1", "finished, no value (NaN): 1"]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_array_equal(lines["failed: 1"].get_xdata(), [ANGLES[2]])
    np.testing.assert_array_equal(lines["pending (not run): 1"].get_xdata(), [ANGLES[4]])
    np.testing.assert_array_equal(lines["finished, no value (NaN): 1"].get_xdata(), [ANGLES[1]])
    (data,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("_")]
    np.testing.assert_array_equal(data.get_xdata(), [ANGLES[0], ANGLES[3], ANGLES[5]])
    np.testing.assert_array_equal(data.get_ydata(), [48.1, 48.3, 48.2])


def test_write_plots_keeps_file_names(tmp_path: Path) -> None:
    paths = write_plots(tmp_path, _rows(), [KEY], 2, "grid")
    names = {p.name for p in paths}
    assert "wrap_angle_cone2_deg_vs_nozzle.jet_angle_deg.png" in names
    assert "turns_vs_nozzle.jet_angle_deg.png" in names
    assert all(p.stat().st_size > 0 for p in paths)
