r"""Measured wrapping angles of wrapper fibres on yarn micrographs, and the comparison with a run.

The seed paper (sec. 4) looked at six bobbins from different spindles, ten readings per bobbin,
under a microscope at 160x, and found the wrapping angle of the wrapper fibres "consistent" with
the simulation, without numbers. This module reads such readings from a CSV file and does the
statistics a reader needs to say *how* consistent.

CSV file
--------
UTF-8 text (a byte-order mark is allowed); lines starting with ``#`` are comments; the first
other line is the header. Columns (any order; names are case-insensitive):

``bobbin`` (required)
    Label of the bobbin (or yarn sample) the reading comes from, e.g. ``B1``.
``angle_deg`` (required)
    The measured angle in degrees, 0 <= angle <= 90: the acute angle between the wrapper
    fibre and the reference line it is read against (the yarn axis on a yarn micrograph).
``replicate`` (optional)
    Number of the reading within its bobbin (integer >= 1); default the running count per
    bobbin. A (bobbin, replicate) pair may occur once.
``yarn`` (optional)
    Label of the yarn, e.g. ``19.4 tex``.
``image`` (optional)
    File name of the micrograph.
``note`` (optional)
    Free text.

Any other column is an error (a misspelt column would otherwise be ignored silently).

Statistics (n readings ``x_i``, confidence level ``1 - a``, default 0.95)
---------------------------------------------------------------------------
- mean ``m = sum(x_i) / n``; sample standard deviation ``s = sqrt(sum((x_i - m)^2) / (n - 1))``;
  standard error ``se = s / sqrt(n)``;
- confidence interval of the mean ``m +- t_{1-a/2, n-1} se`` (Student t quantile);
- against a simulated angle ``A``: the difference ``m - A`` with the interval
  ``(m - A) +- t_{1-a/2, n-1} se``, the one-sample t statistic ``t = (m - A) / se`` on
  ``n - 1`` degrees of freedom and its two-sided p-value (:func:`scipy.stats.ttest_1samp`).
  A lies inside the confidence interval of the mean exactly when ``p >= a``.

Readings on one bobbin are not independent of each other (same spindle, same yarn); with
``by_bobbin=True`` the comparison uses the bobbin means as the observations (n = number of
bobbins), the more cautious test when the bobbins differ.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import stats

from vortexfiber.errors import InputError

__all__ = [
    "MEASUREMENT_COLUMNS",
    "REQUIRED_COLUMNS",
    "AngleComparison",
    "AngleSummary",
    "MeasuredAngles",
    "compare_with_simulation",
    "read_measurements",
    "summarize_angles",
]

FloatArray = npt.NDArray[np.float64]

#: Columns of the measurement CSV, required first.
MEASUREMENT_COLUMNS: tuple[str, ...] = ("bobbin", "angle_deg", "replicate", "yarn", "image", "note")
#: Columns that must be present.
REQUIRED_COLUMNS: tuple[str, ...] = ("bobbin", "angle_deg")


@dataclass(frozen=True)
class AngleSummary:
    """Mean and confidence interval of a set of angles (deg).

    Attributes
    ----------
    label : str
        What was summarised (``"all readings"``, a bobbin label, ...).
    n : int
        Number of values.
    mean, std, sem : float
        Mean, sample standard deviation (n - 1) and standard error of the mean (deg); std,
        sem and the interval are NaN for a single value.
    confidence : float
        Confidence level of the interval, e.g. 0.95.
    t_critical : float
        Student t quantile ``t_{(1 + confidence) / 2, n - 1}``.
    ci_low, ci_high : float
        Confidence interval of the mean (deg).
    """

    label: str
    n: int
    mean: float
    std: float
    sem: float
    confidence: float
    t_critical: float
    ci_low: float
    ci_high: float

    @property
    def half_width(self) -> float:
        """Half width of the confidence interval (deg)."""
        return self.t_critical * self.sem

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dictionary (NaN -> None)."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in self.__dict__.items()}  # fmt: skip


@dataclass(frozen=True)
class AngleComparison:
    """Measured angles against one simulated angle (one-sample t-test).

    Attributes
    ----------
    reference_label : str
        What the simulated angle is (e.g. ``"simulated wrap angle, cone 2"``).
    simulated_deg : float
        The simulated angle A (deg).
    summary : AngleSummary
        Of the observations used (readings, or bobbin means with ``by_bobbin``).
    by_bobbin : bool
        Whether the observations are the bobbin means.
    difference_deg : float
        ``mean - A`` (deg).
    diff_ci_low, diff_ci_high : float
        Confidence interval of the difference (deg).
    t_statistic : float
        ``(mean - A) / sem``.
    df : int
        Degrees of freedom n - 1.
    p_value : float
        Two-sided p-value of the t-test.
    """

    reference_label: str
    simulated_deg: float
    summary: AngleSummary
    by_bobbin: bool
    difference_deg: float
    diff_ci_low: float
    diff_ci_high: float
    t_statistic: float
    df: int
    p_value: float

    @property
    def consistent(self) -> bool:
        """Whether A lies inside the confidence interval of the mean (p >= 1 - confidence)."""
        return bool(self.diff_ci_low <= 0.0 <= self.diff_ci_high)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dictionary."""
        d = {k: v for k, v in self.__dict__.items() if k != "summary"}
        d["summary"] = self.summary.as_dict()
        d["consistent"] = self.consistent
        return d


def _confidence(confidence: float) -> float:
    try:
        c = float(confidence)
    except (TypeError, ValueError):
        raise InputError(f"confidence must be a number in (0, 1); got {confidence!r}") from None
    if not 0.0 < c < 1.0:
        raise InputError(f"confidence must lie in (0, 1), e.g. 0.95; got {confidence!r}")
    return c


def _angles(values: npt.ArrayLike, name: str = "angles") -> FloatArray:
    try:
        a = np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers in deg") from None
    if a.size == 0:
        raise InputError(f"{name} is empty: no angles to summarise")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite angles in deg (no NaN or inf)")
    return a


def summarize_angles(
    angles: npt.ArrayLike, *, confidence: float = 0.95, label: str = "all readings"
) -> AngleSummary:
    """Mean, standard deviation and Student-t confidence interval of angles (deg).

    Parameters
    ----------
    angles : array_like, shape (n,)
        Angles in deg, n >= 1 (with n = 1 the spread and interval are NaN).
    confidence : float, optional
        Confidence level in (0, 1). Default 0.95.
    label : str, optional
        Label stored in the summary.

    Returns
    -------
    AngleSummary
    """
    a = _angles(angles)
    c = _confidence(confidence)
    n = a.size
    mean = float(np.mean(a))
    if n < 2:
        nan = math.nan
        return AngleSummary(label, n, mean, nan, nan, c, nan, nan, nan)
    std = float(np.std(a, ddof=1))
    sem = std / math.sqrt(n)
    t_crit = float(stats.t.ppf(0.5 * (1.0 + c), n - 1))
    return AngleSummary(label, n, mean, std, sem, c, t_crit, mean - t_crit * sem,
                        mean + t_crit * sem)  # fmt: skip


def compare_with_simulation(
    angles: npt.ArrayLike,
    simulated_deg: float,
    *,
    confidence: float = 0.95,
    reference_label: str = "simulated angle",
    label: str = "all readings",
    by_bobbin: bool = False,
) -> AngleComparison:
    """Compare measured angles with a simulated angle: difference, its interval, a t-test.

    Parameters
    ----------
    angles : array_like, shape (n,)
        The observations in deg (readings, or bobbin means), n >= 2.
    simulated_deg : float
        The simulated angle (deg).
    confidence : float, optional
        Confidence level in (0, 1). Default 0.95.
    reference_label, label : str, optional
        Labels stored in the result.
    by_bobbin : bool, optional
        Only recorded: whether ``angles`` are bobbin means (see
        :meth:`MeasuredAngles.compare`, which makes them).

    Returns
    -------
    AngleComparison

    Raises
    ------
    InputError
        Fewer than two observations, non-finite values, or a non-finite simulated angle.
    """
    a = _angles(angles)
    if a.size < 2:
        raise InputError(f"a t-test needs at least 2 observations; got {a.size}")
    try:
        sim = float(simulated_deg)
    except (TypeError, ValueError):
        raise InputError(f"simulated_deg must be an angle in deg; got {simulated_deg!r}") from None
    if not math.isfinite(sim):
        raise InputError(f"simulated_deg must be a finite angle in deg; got {simulated_deg!r}")
    summ = summarize_angles(a, confidence=confidence, label=label)
    diff = summ.mean - sim
    if summ.sem > 0.0:
        res = stats.ttest_1samp(a, popmean=sim)
        t_stat, p = float(res.statistic), float(res.pvalue)
    else:  # all readings equal: the t statistic is infinite unless they equal sim
        t_stat = 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
        p = 1.0 if diff == 0.0 else 0.0
    return AngleComparison(
        reference_label=reference_label,
        simulated_deg=sim,
        summary=summ,
        by_bobbin=by_bobbin,
        difference_deg=diff,
        diff_ci_low=diff - summ.half_width,
        diff_ci_high=diff + summ.half_width,
        t_statistic=t_stat,
        df=summ.n - 1,
        p_value=p,
    )


@dataclass(frozen=True, eq=False)
class MeasuredAngles:
    """Measured wrapping angles read from a CSV file (:func:`read_measurements`).

    Attributes
    ----------
    source : str
        The file name (or ``"<string>"``).
    angle_deg : ndarray, shape (n,)
        The readings (deg), in file order.
    bobbin : tuple of str
        Bobbin label of each reading.
    replicate : ndarray of int, shape (n,)
        Reading number within its bobbin.
    yarn, image, note : tuple of str
        The optional columns ("" where absent).
    columns : tuple of str
        The columns the file had.
    comments : tuple of str
        The file's comment lines, without the leading ``#`` (e.g. where the data come from).
    """

    source: str
    angle_deg: FloatArray
    bobbin: tuple[str, ...]
    replicate: npt.NDArray[np.int64]
    yarn: tuple[str, ...]
    image: tuple[str, ...]
    note: tuple[str, ...]
    columns: tuple[str, ...]
    comments: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Number of readings."""
        return int(self.angle_deg.size)

    @property
    def bobbins(self) -> tuple[str, ...]:
        """Bobbin labels in order of first appearance."""
        return tuple(dict.fromkeys(self.bobbin))

    @property
    def yarns(self) -> tuple[str, ...]:
        """Yarn labels in order of first appearance (empty labels left out)."""
        return tuple(y for y in dict.fromkeys(self.yarn) if y)

    def summary(self, confidence: float = 0.95) -> AngleSummary:
        """Summary of all readings."""
        return summarize_angles(self.angle_deg, confidence=confidence, label="all readings")

    def bobbin_summaries(self, confidence: float = 0.95) -> tuple[AngleSummary, ...]:
        """One summary per bobbin, in order of first appearance."""
        lab = np.array(self.bobbin, dtype=object)
        return tuple(
            summarize_angles(self.angle_deg[lab == b], confidence=confidence, label=b)
            for b in self.bobbins
        )

    def bobbin_means(self) -> FloatArray:
        """Mean angle (deg) of each bobbin, in the order of :attr:`bobbins`."""
        lab = np.array(self.bobbin, dtype=object)
        return np.array([float(np.mean(self.angle_deg[lab == b])) for b in self.bobbins])

    def compare(
        self,
        simulated_deg: float,
        *,
        confidence: float = 0.95,
        reference_label: str = "simulated angle",
        by_bobbin: bool = False,
    ) -> AngleComparison:
        """Compare with a simulated angle (:func:`compare_with_simulation`).

        With ``by_bobbin`` the observations are the bobbin means (needs two bobbins).
        """
        if by_bobbin:
            return compare_with_simulation(
                self.bobbin_means(),
                simulated_deg,
                confidence=confidence,
                reference_label=reference_label,
                label=f"means of {len(self.bobbins)} bobbins",
                by_bobbin=True,
            )
        return compare_with_simulation(
            self.angle_deg,
            simulated_deg,
            confidence=confidence,
            reference_label=reference_label,
            label="all readings",
        )


def _parse_rows(text: str, source: str) -> MeasuredAngles:
    lines = [
        (i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip() and
        not line.lstrip().startswith("#")
    ]  # fmt: skip
    if not lines:
        raise InputError(
            f"{source}: no header line; the file needs the columns "
            f"{', '.join(REQUIRED_COLUMNS)} (see docs/analysis.md)"
        )
    reader = csv.reader(io.StringIO("\n".join(line for _, line in lines)))
    rows = list(reader)
    header = [h.strip().lower() for h in rows[0]]
    head_line = lines[0][0]
    unknown = [h for h in header if h not in MEASUREMENT_COLUMNS]
    if unknown:
        raise InputError(
            f"{source}, line {head_line}: unknown column(s) {', '.join(repr(u) for u in unknown)}"
            f"; allowed: {', '.join(MEASUREMENT_COLUMNS)}"
        )
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InputError(f"{source}, line {head_line}: column(s) {', '.join(dup)} given twice")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"{source}, line {head_line}: missing column(s) {', '.join(missing)}; the header "
            f"has {', '.join(header) or 'nothing'}"
        )
    col = {h: i for i, h in enumerate(header)}
    angles: list[float] = []
    bobbins: list[str] = []
    reps: list[int] = []
    extra: dict[str, list[str]] = {"yarn": [], "image": [], "note": []}
    seen: dict[tuple[str, int], int] = {}
    counts: dict[str, int] = {}
    for (line_no, _), row in zip(lines[1:], rows[1:], strict=True):
        if len(row) != len(header):
            raise InputError(
                f"{source}, line {line_no}: {len(row)} fields, the header has {len(header)}"
            )
        cell = {h: row[i].strip() for h, i in col.items()}
        bob = cell["bobbin"]
        if not bob:
            raise InputError(f"{source}, line {line_no}: column 'bobbin' is empty")
        raw = cell["angle_deg"]
        try:
            ang = float(raw)
        except ValueError:
            raise InputError(
                f"{source}, line {line_no}: column 'angle_deg' must be a number in deg; got {raw!r}"
            ) from None
        if not (math.isfinite(ang) and 0.0 <= ang <= 90.0):
            raise InputError(
                f"{source}, line {line_no}: column 'angle_deg' must lie in [0, 90] deg (the "
                f"acute angle between two lines); got {raw!r}"
            )
        counts[bob] = counts.get(bob, 0) + 1
        if cell.get("replicate"):
            try:
                rep = int(cell["replicate"])
            except ValueError:
                rep = 0
            if rep < 1:
                raise InputError(
                    f"{source}, line {line_no}: column 'replicate' must be an integer >= 1; "
                    f"got {cell['replicate']!r}"
                )
        else:
            rep = counts[bob]
        if (bob, rep) in seen:
            raise InputError(
                f"{source}, line {line_no}: bobbin {bob!r} replicate {rep} was already given on "
                f"line {seen[(bob, rep)]}"
            )
        seen[(bob, rep)] = line_no
        angles.append(ang)
        bobbins.append(bob)
        reps.append(rep)
        for key in extra:
            extra[key].append(cell.get(key, ""))
    if not angles:
        raise InputError(f"{source}: the file has a header but no readings")
    return MeasuredAngles(
        source=source,
        angle_deg=np.array(angles, dtype=np.float64),
        bobbin=tuple(bobbins),
        replicate=np.array(reps, dtype=np.int64),
        yarn=tuple(extra["yarn"]),
        image=tuple(extra["image"]),
        note=tuple(extra["note"]),
        columns=tuple(header),
        comments=tuple(
            line.lstrip()[1:].strip() for line in text.splitlines() if line.lstrip().startswith("#")
        ),
    )


def read_measurements(
    path: str | os.PathLike[str] | None = None, *, text: str | None = None
) -> MeasuredAngles:
    """Read measured wrapping angles from a CSV file (columns: module docstring).

    Parameters
    ----------
    path : path-like, optional
        The CSV file.
    text : str, optional
        The CSV content instead of a file (exactly one of ``path`` and ``text``).

    Returns
    -------
    MeasuredAngles

    Raises
    ------
    InputError
        A missing or unreadable file, or bad content: the message names the file, the line and
        the column.
    """
    if (path is None) == (text is None):
        raise InputError("give exactly one of path (a CSV file) and text (CSV content)")
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"measurement file {p} does not exist (or is not a file)")
        try:
            content = p.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as exc:
            raise InputError(f"measurement file {p} is not UTF-8 text: {exc}") from None
        except OSError as exc:
            raise InputError(f"cannot read measurement file {p}: {exc.strerror}") from None
        return _parse_rows(content, str(p))
    assert text is not None
    return _parse_rows(text.lstrip("\ufeff"), "<string>")
