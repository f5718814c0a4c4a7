"""Parameter studies: many scenarios from one sweep file, run in parallel, resumable.

Typical use::

    from vortexfiber.sweep import load_sweep, run_sweep

    result = run_sweep(load_sweep("examples/sweeps/quick.toml"), "out-sweep", workers=2)
    print(result.outcome.line(), result.index)

or ``vortexfiber sweep SWEEP.toml -o OUT [--workers N | --dask ADDRESS | --dask local]``.
The sweep file format is described in :mod:`vortexfiber.sweep.spec`, the store and the
backends in :mod:`vortexfiber.sweep.execute`, the tables and plots in
:mod:`vortexfiber.sweep.summary`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vortexfiber.errors import InputError
from vortexfiber.sweep.execute import (
    Backend,
    DaskBackend,
    PoolBackend,
    SweepOutcome,
    run_case,
    run_cases,
)
from vortexfiber.sweep.spec import Case, SweepSpec, expand, load_sweep, loads_sweep
from vortexfiber.sweep.summary import write_summary

__all__ = [
    "Backend",
    "Case",
    "DaskBackend",
    "PoolBackend",
    "SweepOutcome",
    "SweepResult",
    "SweepSpec",
    "expand",
    "load_sweep",
    "loads_sweep",
    "run_case",
    "run_sweep",
]


@dataclass
class SweepResult:
    """What :func:`run_sweep` did and wrote.

    Attributes
    ----------
    cases : list of Case
    outcome : SweepOutcome
        Counts of this pass (done, failed, skipped) and the records of the cases run now.
    rows : list of dict
        The rows of ``index.csv``, in case order.
    index, dataset : pathlib.Path
        ``OUT/index.csv`` and ``OUT/sweep.nc``.
    plots : list of pathlib.Path
    """

    cases: list[Case]
    outcome: SweepOutcome
    rows: list[dict[str, Any]]
    index: Path
    dataset: Path
    plots: list[Path]


def _manifest(spec: SweepSpec, cases: list[Case]) -> dict[str, Any]:
    return {
        "source": spec.source,
        "base": spec.base_label,
        "set": list(spec.fixed),
        "mode": spec.mode,
        "samples": spec.samples,
        "seed": spec.seed,
        "parameters": spec.parameter_names,
        "cases": [
            {"index": c.index, "case_id": c.case_id, "overrides": c.overrides} for c in cases
        ],
    }


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    dask: str | None = None,
    retry_failed: bool = False,
    progress: bool | None = None,
    plots: bool = True,
    echo: Callable[[str], object] | None = print,
) -> SweepResult:
    """Expand ``spec``, run the cases not done yet, and rebuild the index, dataset and plots.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`load_sweep`.
    out : path-like
        Output folder (created); cases go into ``out/cases/<case_id>``.
    workers : int, optional
        Worker processes (default: ``os.cpu_count()``; with ``dask="local"`` the local
        cluster's worker count).
    dask : str, optional
        None: a local process pool. A scheduler address (``tcp://host:8786``): that cluster.
        ``"local"``: a new :class:`distributed.LocalCluster`.
    retry_failed : bool
        Run cases with an ``error.json`` again.
    progress : bool or None
        Progress bar on stderr (None: only on a terminal).
    plots : bool
        Write ``out/plots``.
    echo : callable or None
        Called with the final line ``N done, M failed, K skipped (already done)``.

    Raises
    ------
    ConfigError
        Any case that is not a valid scenario (before anything runs).
    InputError
        ``out`` cannot be used, a bad worker count, a dask scheduler that cannot be reached.
    """
    cases = expand(spec)
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"output folder {out_dir} exists and is not a folder; choose another -o")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {out_dir}: {exc.strerror}") from None

    from vortexfiber.results import atomic_output

    with atomic_output(out_dir / "sweep.json") as tmp:
        tmp.write_text(json.dumps(_manifest(spec, cases), indent=2) + "\n", encoding="utf-8")

    def factory(n_todo: int) -> Backend:
        if dask is not None:
            return DaskBackend(dask, workers if workers is not None else None)
        n = workers if workers is not None else (os.cpu_count() or 1)
        return PoolBackend(max(1, min(n, n_todo)))

    outcome = run_cases(cases, out_dir, factory, retry_failed=retry_failed, progress=progress)
    built = write_summary(
        out_dir,
        cases,
        spec.parameter_names,
        spec.mode,
        plots=plots,
        attrs={"sweep_base": spec.base_label, "sweep_mode": spec.mode},
    )
    if echo is not None:
        echo(outcome.line())
    return SweepResult(
        cases=cases,
        outcome=outcome,
        rows=built["rows"],
        index=built["index"],
        dataset=built["dataset"],
        plots=built["plots"],
    )
