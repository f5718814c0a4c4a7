"""Running the cases of a sweep: one submit / as-completed loop over interchangeable backends.

The store is the output folder itself::

    OUT/cases/<case_id>/            what vortexfiber.run.run writes (result.nc, summary.json)
    OUT/cases/<case_id>/error.json  a failed case: its message (atomically written)
    OUT/cases/<case_id>/.lock       held while a process runs the case (its pid and host)
    OUT/index.csv, OUT/sweep.nc, OUT/plots/   rebuilt from the case folders at the end

A case is done when its ``summary.json`` exists (``run`` writes it last, atomically), so a
sweep killed at any moment loses at most the cases in flight, and a rerun runs only the rest.
A lock file created with ``O_CREAT | O_EXCL`` keeps two processes (two sweeps over one folder)
from running one case at once; a lock whose process is dead is taken over. The results do not
depend on the backend, the worker count or the completion order: every case is solved alone
(the solver is deterministic) and the tables are built from the case folders in case order.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures import as_completed as _futures_as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from vortexfiber.config import Scenario
from vortexfiber.errors import InputError, VortexfiberError
from vortexfiber.sweep.spec import Case

__all__ = [
    "Backend",
    "DaskBackend",
    "PoolBackend",
    "SweepOutcome",
    "case_state",
    "run_case",
    "run_cases",
]

CASES_DIR = "cases"
SUMMARY_NAME = "summary.json"
ERROR_NAME = "error.json"
LOCK_NAME = ".lock"


# --------------------------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------------------------


class Backend(Protocol):
    """What the loop needs of an executor: submit a call, iterate the finished ones."""

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any: ...

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]: ...

    def result(self, handle: Any) -> Any: ...

    def close(self) -> None: ...


class PoolBackend:
    """A local :class:`concurrent.futures.ProcessPoolExecutor` (default: one worker per CPU)."""

    def __init__(self, workers: int | None = None) -> None:
        n = (os.cpu_count() or 1) if workers is None else workers
        if n < 1:
            raise InputError(f"--workers must be at least 1, got {n}")
        self.workers = n
        self._pool = ProcessPoolExecutor(max_workers=n)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        return self._pool.submit(fn, *args)

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        return _futures_as_completed(list(handles))

    def result(self, handle: Any) -> Any:
        return handle.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend:
    """A dask.distributed client: to a running scheduler, or to a new local cluster.

    ``address = "local"`` starts a :class:`distributed.LocalCluster` of ``workers`` worker
    processes with one thread each (the solver is not thread-parallel; numba and the GIL make
    processes the unit of parallelism), closed again by :meth:`close`.
    """

    def __init__(self, address: str, workers: int | None = None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise InputError(
                "--dask needs the 'distributed' package (pip install distributed)"
            ) from None
        self._cluster = None
        if address == "local":
            n = workers or os.cpu_count() or 1
            self._cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(address, timeout="30s")
            except OSError as exc:
                raise InputError(
                    f"cannot connect to the dask scheduler {address!r}: {exc}"
                ) from None

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        # pure=False: a rerun of one case is a new task, never a cached result.
        return self.client.submit(fn, *args, pure=False)

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        from distributed import as_completed

        return iter(as_completed(list(handles)))

    def result(self, handle: Any) -> Any:
        return handle.result()

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


# --------------------------------------------------------------------------------------------
# One case (runs in the worker)
# --------------------------------------------------------------------------------------------


def _write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A killed process whose parent has not reaped it (an orphan in a container whose init
    # does not reap) still answers kill(pid, 0): a zombie holds no lock.
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii")
    except OSError:
        return True
    return stat.rpartition(")")[2].split()[:1] != ["Z"]


def _lock_owner(lock: Path) -> tuple[int, str] | None:
    try:
        text = lock.read_text(encoding="utf-8").split()
    except OSError:
        return None
    try:
        return int(text[0]), (text[1] if len(text) > 1 else "")
    except (ValueError, IndexError):
        return None


def lock_is_stale(lock: Path) -> bool:
    """A lock held by a dead process of this host (or unreadable, half-written)."""
    owner = _lock_owner(lock)
    if owner is None:
        # Created but not yet written by a live process, or left empty by a kill: treat as
        # stale only once it is old enough that no writer can still be on its way.
        try:
            return time.time() - lock.stat().st_mtime > 60.0
        except FileNotFoundError:
            return True
    pid, host = owner
    if host and host != socket.gethostname():
        return False  # another machine's process: cannot check, assume it is alive
    return pid == os.getpid() or not _pid_alive(pid)


def _acquire(lock: Path) -> bool:
    """Create ``lock`` exclusively (taking over a stale one); False if a live process has it."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if not lock_is_stale(lock):
                return False
            # Move the stale lock aside under a unique name: of two processes taking it over at
            # once only one rename succeeds, so only one of them goes on to create a new lock.
            aside = lock.with_name(f"{LOCK_NAME}.stale.{os.getpid()}")
            try:
                os.replace(lock, aside)
            except FileNotFoundError:
                continue
            aside.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(f"{os.getpid()} {socket.gethostname()}\n")
        return True
    return False


def clean_case_folder(folder: Path) -> None:
    """Remove what a killed run left behind (``.partial-*`` folders, temporary files)."""
    if not folder.is_dir():
        return
    for entry in folder.iterdir():
        if entry.name.startswith(".partial-") and entry.is_dir():
            shutil.rmtree(entry, ignore_errors=True)
        elif entry.name.startswith(".") and entry.name.endswith(".tmp"):
            entry.unlink(missing_ok=True)
        elif entry.name.startswith(f"{LOCK_NAME}.stale."):
            entry.unlink(missing_ok=True)


def case_state(folder: Path) -> str:
    """``done`` (summary.json), ``failed`` (error.json) or ``todo``."""
    if (folder / SUMMARY_NAME).is_file():
        return "done"
    if (folder / ERROR_NAME).is_file():
        return "failed"
    return "todo"


def run_case(case_id: str, scenario: Scenario, folder: str) -> dict[str, Any]:
    """Run one case into ``folder`` (in a worker process) and return a small record.

    Returns
    -------
    dict
        ``case_id``, ``status`` ("done", "failed", "skipped" when another process holds the
        case or finished it meanwhile), ``error`` (message or ""), ``wall_time_s`` (the whole
        case, with writing) and ``summary`` (a few numbers of summary.json, or None).
    """
    from vortexfiber.run import run

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    lock = out / LOCK_NAME
    record: dict[str, Any] = {"case_id": case_id, "error": "", "summary": None}
    if not _acquire(lock):
        # Another live process runs this case now (a second sweep over the same folder).
        return {**record, "status": "busy", "error": "run by another process", "wall_time_s": 0.0}
    t0 = time.perf_counter()
    try:
        clean_case_folder(out)
        if (out / SUMMARY_NAME).is_file():
            return {**record, "status": "skipped", "wall_time_s": 0.0}
        (out / ERROR_NAME).unlink(missing_ok=True)
        try:
            outputs = run(scenario, out, progress=False, echo=None, report=False)
        except Exception as exc:
            # Any error of one case (a solver that fails, an unexpected bug) is that case's
            # result; the sweep goes on with the others.
            kind = type(exc).__name__
            message = str(exc) if isinstance(exc, VortexfiberError) else f"{kind}: {exc}"
            wall = time.perf_counter() - t0
            _write_json_atomic(
                out / ERROR_NAME,
                {"case_id": case_id, "error_type": kind, "message": message, "wall_time_s": wall},
            )
            return {**record, "status": "failed", "error": message, "wall_time_s": wall}
        d = outputs.summary_data
        summary = {k: d.get(k) for k in ("status", "turns", "whirl_rate_rad_s", "wall_time_s")}
        return {
            **record,
            "status": "done",
            "wall_time_s": time.perf_counter() - t0,
            "summary": summary,
        }
    finally:
        lock.unlink(missing_ok=True)


# --------------------------------------------------------------------------------------------
# The loop
# --------------------------------------------------------------------------------------------


@dataclass
class SweepOutcome:
    """What one pass over the cases did.

    Attributes
    ----------
    done, failed : list of str
        Case ids run now that succeeded / failed.
    skipped : list of str
        Case ids done before (or finished by another process meanwhile).
    busy : list of str
        Case ids that another live process was running (not run here).
    failed_before : list of str
        Case ids that failed in an earlier pass and were not retried.
    records : dict
        case_id -> the record of :func:`run_case` for the cases run now.
    wall_time_s : float
        Time of the pass.
    """

    done: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed_before: list[str] = field(default_factory=list)
    busy: list[str] = field(default_factory=list)
    records: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time_s: float = 0.0

    def line(self) -> str:
        """``N done, M failed, K skipped (already done)``."""
        text = (
            f"{len(self.done)} done, {len(self.failed)} failed, "
            f"{len(self.skipped)} skipped (already done)"
        )
        if self.busy:
            text += f"; {len(self.busy)} run by another process at the same time"
        if self.failed_before:
            text += f"; {len(self.failed_before)} failed before, not retried (--retry-failed)"
        return text


def _progress_bar(total: int, enabled: bool | None) -> Any:
    show = sys.stderr.isatty() if enabled is None else enabled
    if not show or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="case", file=sys.stderr, dynamic_ncols=True, desc="sweep")


def run_cases(
    cases: list[Case],
    out: Path,
    backend_factory: Callable[[int], Backend],
    *,
    retry_failed: bool = False,
    progress: bool | None = None,
) -> SweepOutcome:
    """Run the cases not done yet through a backend made by ``backend_factory(n_to_run)``.

    The backend is created only when there is something to run, and closed at the end (also
    on an error or Ctrl-C: cases still queued are cancelled; finished ones stay done).
    """
    t0 = time.perf_counter()
    outcome = SweepOutcome()
    root = out / CASES_DIR
    root.mkdir(parents=True, exist_ok=True)
    todo: list[Case] = []
    for case in cases:
        state = case_state(root / case.case_id)
        if state == "done":
            outcome.skipped.append(case.case_id)
        elif state == "failed" and not retry_failed:
            outcome.failed_before.append(case.case_id)
        else:
            todo.append(case)
    if todo:
        backend = backend_factory(len(todo))
        bar = _progress_bar(len(todo), progress)
        try:
            handles = {
                backend.submit(run_case, c.case_id, c.scenario, str(root / c.case_id)): c
                for c in todo
            }
            for h in backend.as_completed(handles):
                case = handles[h]
                try:
                    rec = backend.result(h)
                except Exception as exc:
                    # The worker itself died (killed, out of memory): no error.json, so that a
                    # rerun tries the case again.
                    rec = {
                        "case_id": case.case_id,
                        "status": "failed",
                        "error": f"worker failed: {type(exc).__name__}: {exc}",
                        "wall_time_s": 0.0,
                        "summary": None,
                    }
                outcome.records[case.case_id] = rec
                {"done": outcome.done, "failed": outcome.failed, "busy": outcome.busy}.get(
                    rec["status"], outcome.skipped
                ).append(case.case_id)
                if bar is not None:
                    bar.set_postfix_str(f"{len(outcome.failed)} failed", refresh=False)
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
            backend.close()
    # Leftovers of a killed earlier pass in folders nobody holds now.
    for case in cases:
        folder = root / case.case_id
        lock = folder / LOCK_NAME
        if lock.exists() and lock_is_stale(lock):
            lock.unlink(missing_ok=True)
        if not lock.exists():
            clean_case_folder(folder)
    outcome.wall_time_s = time.perf_counter() - t0
    return outcome
