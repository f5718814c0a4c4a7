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
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vortexfiber.errors import InputError
from vortexfiber.sweep.execute import (
    Backend,
    DaskBackend,
    PoolBackend,
    SweepInterrupted,
    SweepOutcome,
    check_dask_address,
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
    "SweepInterrupted",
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

    @property
    def exit_code(self) -> int:
        """The command line's exit code for the index: 0 every case done, 1 some case failed
        (now or before), 3 none failed but some not finished ("pending": run by another
        process at the same time, or its worker died)."""
        statuses = {r["status"] for r in self.rows}
        if "failed" in statuses:
            return 1
        return 3 if "pending" in statuses else 0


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
        False: no progress display. True: a bar on a terminal, or log lines (logger
        ``vortexfiber.progress``, per case and at a steady interval) when stderr is not one
        and logging is configured (:mod:`vortexfiber.progress`). None: either, where it can
        be seen (not in an unconfigured script writing to a file).
    plots : bool
        Write ``out/plots``.
    echo : callable or None
        Called with the final line ``N done, M failed, K skipped (already done)``.

    Raises
    ------
    ConfigError
        Any case that is not a valid scenario (before anything runs).
    InputError
        ``out`` cannot be created or written, a bad worker count, dask not installed, a dask
        scheduler address that is malformed or cannot be reached (all checked before
        anything is written).
    SweepInterrupted
        SIGINT or SIGTERM stopped the pass: the queued cases were cancelled and the workers
        ended; the finished cases are kept, the index is rebuilt (without plots) and is in the
        exception's ``result``. Rerunning the same sweep runs the rest.
    """
    cases = expand(spec)
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"output folder {out_dir} exists and is not a folder; choose another -o")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    remote: Backend | None = None
    if dask is not None:
        check_dask_address(dask)
        if dask != "local":
            remote = DaskBackend(dask)  # connect now: a wrong address writes nothing
    try:
        _prepare_out(out_dir)
        from vortexfiber.results import atomic_output

        with atomic_output(out_dir / "sweep.json") as tmp:
            tmp.write_text(json.dumps(_manifest(spec, cases), indent=2) + "\n", encoding="utf-8")
    except BaseException:
        if remote is not None:
            remote.close()
        raise

    used: list[Backend] = []

    def factory(n_todo: int) -> Backend:
        backend: Backend
        if remote is not None:
            backend = remote
        elif dask is not None:
            backend = DaskBackend(dask, workers if workers is not None else None)
        else:
            n = workers if workers is not None else (os.cpu_count() or 1)
            backend = PoolBackend(max(1, min(n, n_todo)))
        used.append(backend)
        return backend

    try:
        outcome = run_cases(cases, out_dir, factory, retry_failed=retry_failed, progress=progress)
    finally:
        if remote is not None and not used:
            remote.close()  # nothing was left to run
    built = write_summary(
        out_dir,
        cases,
        spec.parameter_names,
        spec.mode,
        plots=plots and not outcome.interrupted,
        attrs={"sweep_base": spec.base_label, "sweep_mode": spec.mode},
    )
    if echo is not None:
        echo(outcome.line())
    result = SweepResult(
        cases=cases,
        outcome=outcome,
        rows=built["rows"],
        index=built["index"],
        dataset=built["dataset"],
        plots=built["plots"],
    )
    if outcome.interrupted:
        kept = len(outcome.done) + len(outcome.failed) + len(outcome.skipped)
        exc = SweepInterrupted(
            f"interrupted by {outcome.interrupted}: {kept} finished cases kept, "
            f"{len(outcome.cancelled)} not run; run the same sweep again to resume"
        )
        exc.result = result
        raise exc
    return result


def _prepare_out(out_dir: Path) -> None:
    """Create ``out_dir`` and check that files can be written into it (InputError if not)."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"cannot create output folder {out_dir}: {exc.strerror or exc}; choose another -o"
        ) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=out_dir)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(
            f"cannot write into output folder {out_dir}: {exc.strerror or exc}; choose another -o"
        ) from None
