"""Measured wrapping angles: CSV reading, mean and Student-t interval, t-test against a run.

The reference numbers are worked out by hand below (small integers, a printed t table).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vortexfiber.analysis import (
    compare_with_simulation,
    read_measurements,
    summarize_angles,
)
from vortexfiber.errors import InputError

TEMPLATE = (
    Path(__file__).resolve().parents[2]
    / "examples"
    / "measurements"
    / "wrapping-angles-template.csv"
)


def test_hand_computed_example() -> None:
    # Readings 50, 52, 54, 56, 58 deg:
    #   mean = 270 / 5 = 54
    #   s^2 = (16 + 4 + 0 + 4 + 16) / 4 = 10, s = sqrt(10) = 3.16228
    #   se = s / sqrt(5) = sqrt(2) = 1.41421
    #   t_{0.975, 4} = 2.7764 (t table), CI = 54 -+ 2.7764 * 1.41421 = [50.0735, 57.9265]
    # Against a simulated 53.5 deg:
    #   difference 0.5 with the CI 0.5 -+ 3.9265 = [-3.4265, 4.4265];
    #   t = 0.5 / sqrt(2) = 0.35355 on 4 degrees of freedom;
    #   the 4-dof t CDF in closed form is F(t) = 1/2 + (3/4) v (1 - v^2 / 3) with
    #   v = t / sqrt(4 + t^2) = 0.174078: F = 0.5 + 0.75 * 0.174078 * 0.989899 = 0.629239,
    #   two-sided p = 2 (1 - F) = 0.741521.
    angles = [50.0, 52.0, 54.0, 56.0, 58.0]
    s = summarize_angles(angles)
    assert s.n == 5
    assert s.mean == 54.0
    assert s.std == pytest.approx(math.sqrt(10.0), rel=1e-14)
    assert s.sem == pytest.approx(math.sqrt(2.0), rel=1e-14)
    assert s.t_critical == pytest.approx(2.7764, abs=5e-5)
    assert s.ci_low == pytest.approx(50.0735, abs=1e-4)
    assert s.ci_high == pytest.approx(57.9265, abs=1e-4)
    c = compare_with_simulation(angles, 53.5, reference_label="cone 1")
    assert c.difference_deg == pytest.approx(0.5)
    assert c.diff_ci_low == pytest.approx(-3.4265, abs=1e-4)
    assert c.diff_ci_high == pytest.approx(4.4265, abs=1e-4)
    assert c.t_statistic == pytest.approx(0.5 / math.sqrt(2.0), rel=1e-12)
    assert c.df == 4
    assert c.p_value == pytest.approx(0.741521, abs=1e-6)
    assert c.consistent
    # 60 deg lies outside: t = -6 / sqrt(2) = -4.2426 and p < 0.05.
    far = compare_with_simulation(angles, 60.0)
    assert far.t_statistic == pytest.approx(-6.0 / math.sqrt(2.0))
    assert far.p_value < 0.05 and not far.consistent


def test_other_confidence_level() -> None:
    # 90 %: t_{0.95, 4} = 2.1318 (t table).
    s = summarize_angles([50.0, 52.0, 54.0, 56.0, 58.0], confidence=0.9)
    assert s.t_critical == pytest.approx(2.1318, abs=5e-5)
    assert s.half_width == pytest.approx(2.1318 * math.sqrt(2.0), abs=1e-4)
    with pytest.raises(InputError, match="confidence"):
        summarize_angles([1.0, 2.0], confidence=95)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(0.0, 90.0), min_size=2, max_size=30).filter(
        lambda v: float(np.std(v)) > 1e-6
    ),
    st.floats(0.0, 90.0),
)
def test_reference_inside_interval_iff_p_at_least_alpha(values: list[float], sim: float) -> None:
    c = compare_with_simulation(values, sim)
    if abs(c.p_value - 0.05) > 1e-9:
        assert c.consistent == (c.p_value > 0.05)


def test_single_reading_has_no_spread() -> None:
    s = summarize_angles([55.0])
    assert s.mean == 55.0 and math.isnan(s.std) and math.isnan(s.ci_low)
    with pytest.raises(InputError, match="at least 2"):
        compare_with_simulation([55.0], 53.5)


def test_template_file() -> None:
    m = read_measurements(TEMPLATE)
    assert m.n == 60
    assert m.bobbins == ("B1", "B2", "B3", "B4", "B5", "B6")
    assert [int(np.count_nonzero(np.array(m.bobbin) == b)) for b in m.bobbins] == [10] * 6
    assert m.yarns == ("19.4 tex",)
    assert any("NOT DATA FROM THE PAPER" in c for c in m.comments)
    means = m.bobbin_means()
    s = m.summary()
    # Equal group sizes: the mean of the bobbin means is the grand mean.
    assert float(np.mean(means)) == pytest.approx(s.mean, rel=1e-12)
    b = m.compare(59.3, by_bobbin=True)
    assert b.summary.n == 6 and b.df == 5 and b.by_bobbin
    assert b.summary.mean == pytest.approx(s.mean, rel=1e-12)
    per = m.bobbin_summaries()
    assert per[0].label == "B1" and per[0].n == 10


def test_csv_details(tmp_path: Path) -> None:
    p = tmp_path / "a.csv"
    p.write_text(
        "\ufeff# a comment\n\nBobbin,Angle_deg,note\nA,50,first\nA,52,\nB,54,x\n",
        encoding="utf-8",
    )
    m = read_measurements(p)
    assert m.angle_deg.tolist() == [50.0, 52.0, 54.0]
    assert m.replicate.tolist() == [1, 2, 1]  # numbered per bobbin when the column is absent
    assert m.note == ("first", "", "x") and m.yarn == ("", "", "")
    assert m.comments == ("a comment",)
    assert read_measurements(text="bobbin,angle_deg\nA,1\n").n == 1


BAD_CSV = [
    pytest.param("bobbin,angle\nA,50\n", "unknown column.*'angle'", id="unknown-column"),
    pytest.param("bobbin,note\nA,x\n", "missing column.*angle_deg", id="missing-column"),
    pytest.param("bobbin,angle_deg\nA,fifty\n", "line 2: column 'angle_deg'.*'fifty'",
                 id="not-a-number"),
    pytest.param("bobbin,angle_deg\nA,95\n", "line 2.*\\[0, 90\\]", id="out-of-range"),
    pytest.param("bobbin,angle_deg\nA,nan\n", "\\[0, 90\\]", id="nan"),
    pytest.param("bobbin,angle_deg\n,50\n", "column 'bobbin' is empty", id="empty-bobbin"),
    pytest.param("bobbin,angle_deg\nA,50,3\n", "line 2: 3 fields", id="extra-field"),
    pytest.param("bobbin,replicate,angle_deg\nA,1,50\nA,1,52\n", "replicate 1 was already",
                 id="duplicate"),
    pytest.param("bobbin,replicate,angle_deg\nA,0,50\n", "'replicate'.*integer >= 1",
                 id="bad-replicate"),
    pytest.param("bobbin,angle_deg,bobbin\nA,50,B\n", "given twice", id="doubled-column"),
    pytest.param("# only a comment\n", "no header", id="empty"),
    pytest.param("bobbin,angle_deg\n", "no readings", id="no-rows"),
]  # fmt: skip


@pytest.mark.parametrize(("content", "match"), BAD_CSV)
def test_bad_csv_names_file_line_and_column(tmp_path: Path, content: str, match: str) -> None:
    p = tmp_path / "angles.csv"
    p.write_text(content, encoding="utf-8")
    with pytest.raises(InputError, match=match) as err:
        read_measurements(p)
    assert str(p) in str(err.value)


def test_missing_or_binary_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        read_measurements(tmp_path / "nope.csv")
    b = tmp_path / "b.csv"
    b.write_bytes(b"\xff\xfe\x00bobbin")
    with pytest.raises(InputError, match="not UTF-8"):
        read_measurements(b)
    with pytest.raises(InputError, match="exactly one"):
        read_measurements()
