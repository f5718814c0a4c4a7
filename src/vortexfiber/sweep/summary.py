"""The results of a sweep, rebuilt from its case folders: index table, combined dataset, plots.

``OUT/index.csv``
    One row per case, in case order: case_id, each parameter, status, error, the wrap angle on
    each cone section (deg), turns on the cone, whirl rate (rad/s), largest penetration (m),
    pseudo-time steps, Newton iterations and the solve's wall time (s).
``OUT/sweep.nc``
    The same with a ``case`` dimension (parameters and scalar metrics as variables; the wrap
    angles as ``(case, section)``) and, when every finished case has the same node count, the
    final fibre positions ``(case, node, xyz)``. CF-1.10: a parameter's variable is its dotted
    key with every character other than a letter, digit or underscore replaced by ``_``
    (``fiber.linear_density_dtex`` -> ``fiber_linear_density_dtex``, :func:`cf_variable_name`),
    the key itself in the variable's attribute ``sweep_key``, its unit from the schema.
``OUT/plots/<metric>_vs_<param>.png``
    Each metric against each parameter, axes labelled with the setting's words and its unit
    from the schema, tick labels without an offset (a sweep over 0.002 deg reads plainly);
    failed and pending cases, and finished ones without a value, are marked along the bottom
    and counted in the legend and the title. For a two-parameter grid also
    ``OUT/plots/<metric>_map.png``, a heat map over the grid whose empty cells say why.

Everything is built from the files, never from the order in which cases finished, so the
tables of a resumed sweep, or of any backend and worker count, are the same.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from vortexfiber.results import atomic_output, history_line, write_netcdf
from vortexfiber.sweep.execute import CASES_DIR, ERROR_NAME, SUMMARY_NAME
from vortexfiber.sweep.spec import Case

__all__ = [
    "METRICS",
    "build_dataset",
    "cf_variable_name",
    "collect_rows",
    "metric_figure",
    "param_label",
    "write_index",
    "write_plots",
    "write_summary",
]

# Scalar metrics: column name, summary.json key, unit, long name.
METRICS: tuple[tuple[str, str, str, str], ...] = (
    ("turns", "turns", "1", "turns of the fibre about the axis on the cone"),
    ("whirl_rate_rad_s", "whirl_rate_rad_s", "rad/s", "whirl rate of the fibre"),
    ("max_penetration_m", "max_penetration_m", "m", "largest penetration into the spindle"),
    ("pseudo_steps", "increments", "1", "pseudo-time steps (or load increments) of the solve"),
    ("newton_iterations", "newton_iterations", "1", "Newton iterations of the solve"),
    ("wall_time_s", "wall_time_s", "s", "wall time of the solve"),
)


_INT_COLUMNS = frozenset({"pseudo_steps", "newton_iterations"})


def _num(x: Any) -> float:
    return float(x) if isinstance(x, int | float) and not isinstance(x, bool) else math.nan


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def collect_rows(out: Path, cases: list[Case]) -> tuple[list[dict[str, Any]], int]:
    """One dict per case (in case order) from the case folders, and the number of sections.

    Status is "converged" (or the solver's status word) for a finished case, "failed" with the
    message in "error", or "pending" for a case not run (yet).
    """
    raw: list[tuple[Case, dict[str, Any] | None, dict[str, Any] | None]] = []
    n_sections = 0
    for case in cases:
        folder = out / CASES_DIR / case.case_id
        summary = _read_json(folder / SUMMARY_NAME)
        error = None if summary is not None else _read_json(folder / ERROR_NAME)
        if summary is not None:
            n_sections = max(n_sections, len(summary.get("wrap_angle_deg") or []))
        raw.append((case, summary, error))
    rows = []
    for case, summary, error in raw:
        row: dict[str, Any] = {"case_id": case.case_id, **case.overrides}
        if summary is not None:
            row["status"] = str(summary.get("status", "done"))
            row["error"] = ""
        elif error is not None:
            row["status"] = "failed"
            row["error"] = str(error.get("message", ""))
        else:
            row["status"] = "pending"
            row["error"] = ""
        angles = (summary or {}).get("wrap_angle_deg") or []
        for k in range(n_sections):
            row[f"wrap_angle_cone{k + 1}_deg"] = _num(angles[k]) if k < len(angles) else math.nan
        for name, key, _, _ in METRICS:
            row[name] = _num((summary or {}).get(key))
        rows.append(row)
    return rows, n_sections


def _csv_text(rows: list[dict[str, Any]], columns: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        cells = []
        for c in columns:
            v = row.get(c, "")
            if isinstance(v, float):
                if math.isnan(v):
                    cells.append("")
                elif c in _INT_COLUMNS:
                    cells.append(str(round(v)))
                else:
                    cells.append(repr(v))
            elif isinstance(v, list):
                cells.append(json.dumps(v))
            else:
                cells.append(str(v))
        w.writerow(cells)
    return buf.getvalue()


def _columns(params: list[str], n_sections: int) -> list[str]:
    angles = [f"wrap_angle_cone{k + 1}_deg" for k in range(n_sections)]
    return ["case_id", *params, "status", "error", *angles, *(m[0] for m in METRICS)]


def write_index(path: Path, rows: list[dict[str, Any]], params: list[str], n_sections: int) -> Path:
    """Write ``index.csv`` atomically."""
    with atomic_output(path) as tmp:
        tmp.write_text(_csv_text(rows, _columns(params, n_sections)), encoding="utf-8")
    return path


def _final_positions(out: Path, rows: list[dict[str, Any]]) -> np.ndarray | None:
    """(case, node, 3) final positions (NaN for unfinished cases), or None if node counts differ."""
    import xarray as xr

    finals: list[np.ndarray | None] = []
    for row in rows:
        if row["status"] in ("failed", "pending"):
            finals.append(None)
            continue
        path = out / CASES_DIR / row["case_id"] / "result.nc"
        try:
            with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
                finals.append(np.asarray(ds["position"].isel({ds["position"].dims[0]: -1})))
        except (OSError, KeyError, ValueError):
            finals.append(None)
    shapes = {f.shape for f in finals if f is not None}
    if len(shapes) != 1:
        return None
    (shape,) = shapes
    arr = np.full((len(rows), *shape), np.nan)
    for i, f in enumerate(finals):
        if f is not None:
            arr[i] = f
    return arr


def cf_variable_name(key: str, taken: set[str] | frozenset[str] = frozenset()) -> str:
    """A CF variable name for a dotted setting key (CF 2.3: a letter first, then letters, digits
    and underscores): other characters become ``_``; ``p_`` is put in front of a name that does
    not start with a letter, and ``_param`` after one that is already in ``taken``."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", key)
    if not name[:1].isalpha():
        name = "p_" + name
    while name in taken:
        name += "_param"
    return name


def _cf_units(unit: str) -> str:
    # The schema writes angles as "deg", which UDUNITS (and so CF) does not know.
    return {"deg": "degree", "": "1"}.get(unit, unit)


def build_dataset(
    out: Path,
    rows: list[dict[str, Any]],
    params: list[str],
    n_sections: int,
    attrs: dict[str, Any] | None = None,
) -> Any:  # -> xarray.Dataset
    """The combined dataset of the sweep (``case`` dimension), see the module docstring."""
    import xarray as xr

    n = len(rows)
    coords: dict[str, Any] = {
        "case": ("case", np.arange(n, dtype=np.int64), {"units": "1", "long_name": "case index"})
    }
    data: dict[str, Any] = {
        "case_id": (
            "case",
            np.array([r["case_id"] for r in rows], dtype=object),
            {"long_name": "case folder name under cases/"},
        ),
        "status": (
            "case",
            np.array([r["status"] for r in rows], dtype=object),
            {"long_name": "status of the case (converged, failed, pending, ...)"},
        ),
        "error": (
            "case",
            np.array([r["error"] for r in rows], dtype=object),
            {"long_name": "error message of a failed case"},
        ),
    }
    from vortexfiber.config import field_spec

    taken = {"case", "section", "node", "xyz", *data, "wrap_angle_deg", "final_position"}
    taken |= {m[0] for m in METRICS}
    names: dict[str, str] = {}  # dotted key -> variable name
    for p in params:
        vals = [r.get(p) for r in rows]
        spec = field_spec(p)
        var_attrs = {"long_name": f"sweep parameter {p}", "sweep_key": p, "role": "parameter"}
        if spec is not None and spec.description:
            var_attrs["comment"] = spec.description
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals):
            arr: np.ndarray = np.array(vals, dtype=np.float64)
            var_attrs["units"] = _cf_units(spec.unit if spec is not None else "")
        else:
            arr = np.array(
                [json.dumps(v) if isinstance(v, list) else str(v) for v in vals], dtype=object
            )
        names[p] = cf_variable_name(p, taken)
        taken.add(names[p])
        data[names[p]] = ("case", arr, var_attrs)
    if n_sections:
        angles = np.array(
            [[r[f"wrap_angle_cone{k + 1}_deg"] for k in range(n_sections)] for r in rows],
            dtype=np.float64,
        ).reshape(n, n_sections)
        data["wrap_angle_deg"] = (
            ("case", "section"),
            angles,
            {"units": "degree", "long_name": "wrap angle between fibre and cone generatrix"},
        )
        coords["section"] = (
            "section",
            np.arange(1, n_sections + 1, dtype=np.int64),
            {"units": "1", "long_name": "cone section (1: at the tip)"},
        )
    for name, _, unit, long_name in METRICS:
        data[name] = (
            "case",
            np.array([r[name] for r in rows], dtype=np.float64),
            {"units": unit, "long_name": long_name},
        )
    pos = _final_positions(out, rows)
    if pos is not None:
        data["final_position"] = (
            ("case", "node", "xyz"),
            pos,
            {"units": "m", "long_name": "final (equilibrium) node position"},
        )
        # a label (CF 6.1), not a coordinate variable: CF coordinate variables are numeric
        coords["component"] = (
            "xyz",
            np.array(["x", "y", "z"], dtype=object),
            {"long_name": "Cartesian component"},
        )
    ds = xr.Dataset(data, coords=coords)
    from vortexfiber import __version__  # lazy: the package imports its submodules first

    created = datetime.now(UTC).isoformat(timespec="seconds")
    ds.attrs.update(
        {
            "title": "vortexfiber parameter sweep",
            "Conventions": "CF-1.10",
            "software": f"vortexfiber {__version__}",
            "created": created,
            "history": history_line(created),
            "parameters": json.dumps(params),
            "parameter_variables": json.dumps(names),
        }
    )
    if attrs:
        ds.attrs.update(attrs)
    return ds


# --------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def param_label(key: str) -> str:
    """Axis label of a setting: its words and its unit from the schema.

    ``nozzle.jet_angle_deg`` -> ``"nozzle jet angle (deg)"``, ``mesh.elements`` ->
    ``"mesh elements"`` (a unit suffix of the key's last part is dropped, the unit is stated).
    """
    from vortexfiber.config import field_spec

    spec = field_spec(key)
    unit = spec.unit if spec is not None else ""
    *sections, last = key.split(".")
    words = last.split("_")
    if unit and len(words) > 1 and words[-1].lower() == unit.lower():
        words = words[:-1]
    text = " ".join([*sections, *words]).replace("_", " ")
    return f"{text} ({unit})" if unit else text


def _metric_label(metric: str, unit: str) -> str:
    m = re.fullmatch(r"wrap_angle_cone(\d+)_deg", metric)
    if m:
        text = f"wrap angle on cone {m.group(1)}"
    else:
        text = next((lm for name, _, _, lm in METRICS if name == metric), metric)
    return f"{text} ({unit})" if unit and unit != "1" else text


def _plot_metrics(rows: list[dict[str, Any]], n_sections: int) -> list[tuple[str, str]]:
    names = [(f"wrap_angle_cone{k + 1}_deg", "deg") for k in range(n_sections)]
    names += [(m[0], m[2]) for m in METRICS]
    return names


def _save(fig: Any, path: Path) -> None:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def _plain_ticks(ax: Any) -> None:
    """No offset on either axis: a sweep over 30.000-30.002 deg reads 30.000, 30.001, ...,
    not 0.000 ... 0.002 + 3e1."""
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)


def _param_ticks(ax: Any, values: list[float]) -> None:
    """Ticks at the swept values when they are few, else at most six round ones; slanted when
    they are long, so that neighbours never overlap."""
    from matplotlib.ticker import MaxNLocator

    if len(values) <= 6:
        ax.set_xticks(values, [f"{v:.6g}" for v in values])
        longest = max(len(f"{v:.6g}") for v in values)
    else:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
        longest = max(len(f"{v:.6g}") for v in values)
    if longest * min(len(values), 7) > 36:
        ax.tick_params(axis="x", labelrotation=30)
        for label in ax.get_xticklabels():
            label.set_horizontalalignment("right")


def metric_figure(
    rows: list[dict[str, Any]], metric: str, unit: str, param: str, numeric: list[str], mode: str
) -> Any:  # -> matplotlib.figure.Figure
    """One metric against one parameter: finished cases as dots (lines per value of a grid's
    other parameter); failed and pending cases, and finished ones without a value (NaN), as
    marks along the bottom, counted in the legend and the title."""
    from matplotlib.figure import Figure
    from matplotlib.transforms import blended_transform_factory

    ok = [r for r in rows if r["status"] not in ("failed", "pending")]
    has = [r for r in ok if math.isfinite(_num(r[metric]))]
    no_value = [r for r in ok if not math.isfinite(_num(r[metric]))]
    failed = [r for r in rows if r["status"] == "failed"]
    pending = [r for r in rows if r["status"] == "pending"]
    fig = Figure(figsize=(6.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    others = [q for q in numeric if q != param]
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    if mode == "grid" and len(others) == 1:
        for r in has:
            groups.setdefault((r[others[0]],), []).append(r)
    else:
        groups[()] = has
    for key, grp in sorted(groups.items()):
        grp = sorted(grp, key=lambda r: r[param])
        label = f"{param_label(others[0])} = {key[0]:g}" if key else None
        ax.plot(
            [r[param] for r in grp], [r[metric] for r in grp], "o-" if key else "o", label=label
        )
    # cases without a value: at their parameter value, along the bottom of the axes
    bottom = blended_transform_factory(ax.transData, ax.transAxes)
    marks = (
        (failed, "x", "tab:red", "failed"),
        (pending, "+", "0.4", "pending (not run)"),
        (no_value, "v", "tab:orange", "finished, no value (NaN)"),
    )
    for grp, marker, colour, what in marks:
        if grp:
            ax.plot([r[param] for r in grp], [0.03] * len(grp), marker, ls="", color=colour,
                    ms=8, mew=2, transform=bottom, clip_on=False,
                    label=f"{what}: {len(grp)}")  # fmt: skip
    ax.set_xlabel(param_label(param))
    ax.set_ylabel(_metric_label(metric, unit))
    short = {"failed": "failed", "pending (not run)": "pending", "finished, no value (NaN)": "NaN"}
    missing = [f"{len(g)} {short[w]}" for g, _, _, w in marks if g]
    note = f"; marked at the bottom: {', '.join(missing)}" if missing else ""
    ax.set_title(f"{len(has)} of {len(rows)} cases plotted{note}", fontsize=10)
    ax.grid(True, alpha=0.3)
    _param_ticks(ax, sorted({r[param] for r in rows}))
    _plain_ticks(ax)
    if missing:
        ax.margins(y=0.15)  # room for the marks along the bottom
    if len(groups) > 1 or missing:
        ax.legend(fontsize=8)
    return fig


def write_plots(
    folder: Path, rows: list[dict[str, Any]], params: list[str], n_sections: int, mode: str
) -> list[Path]:
    """Each metric against each numeric parameter (:func:`metric_figure`), and for a
    two-parameter grid a heat map of each metric. A metric without a value in any finished
    case gets no plot."""
    from matplotlib.figure import Figure

    ok = [r for r in rows if r["status"] not in ("failed", "pending")]
    numeric = [p for p in params if all(isinstance(r.get(p), int | float) for r in rows)]
    if not ok or not numeric:
        return []
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for metric, unit in _plot_metrics(rows, n_sections):
        y_all = np.array([r[metric] for r in ok], dtype=np.float64)
        if not np.isfinite(y_all).any():
            continue
        for p in numeric:
            fig = metric_figure(rows, metric, unit, p, numeric, mode)
            path = folder / f"{_safe(metric)}_vs_{_safe(p)}.png"
            _save(fig, path)
            written.append(path)
        if mode == "grid" and len(numeric) == 2:
            px, py = numeric
            xs = sorted({r[px] for r in rows})
            ys = sorted({r[py] for r in rows})
            grid = np.full((len(ys), len(xs)), np.nan)
            state = np.full((len(ys), len(xs)), "pending", dtype=object)
            for r in rows:
                j, i = ys.index(r[py]), xs.index(r[px])
                state[j, i] = r["status"] if r["status"] in ("failed", "pending") else "no value"
                if r["status"] not in ("failed", "pending"):
                    grid[j, i] = r[metric]
            fig = Figure(figsize=(6.0, 4.6), layout="constrained")
            ax = fig.add_subplot()
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
            ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
            for j in range(len(ys)):
                for i in range(len(xs)):
                    ok_cell = np.isfinite(grid[j, i])
                    txt = f"{grid[j, i]:.4g}" if ok_cell else str(state[j, i])
                    colour = "w" if ok_cell else "tab:red"
                    ax.text(i, j, txt, ha="center", va="center", color=colour, fontsize=8)
            ax.set_xlabel(param_label(px))
            ax.set_ylabel(param_label(py))
            n_missing = int(np.count_nonzero(~np.isfinite(grid)))
            note = f"; {n_missing} of {grid.size} cells without a value" if n_missing else ""
            ax.set_title(_metric_label(metric, unit) + note, fontsize=10)
            fig.colorbar(im, ax=ax)
            path = folder / f"{_safe(metric)}_map.png"
            _save(fig, path)
            written.append(path)
    return written


def write_summary(
    out: Path,
    cases: list[Case],
    params: list[str],
    mode: str,
    *,
    plots: bool = True,
    attrs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Rebuild ``index.csv``, ``sweep.nc`` and the plots from the case folders.

    Returns
    -------
    dict
        ``rows`` (the index rows), ``index``, ``dataset`` and ``plots`` (paths).
    """
    rows, n_sections = collect_rows(out, cases)
    index = write_index(out / "index.csv", rows, params, n_sections)
    ds = build_dataset(out, rows, params, n_sections, attrs)
    dataset = write_netcdf(ds, out / "sweep.nc")
    figs = write_plots(out / "plots", rows, params, n_sections, mode) if plots else []
    return {"rows": rows, "index": index, "dataset": dataset, "plots": figs}
