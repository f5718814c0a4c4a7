"""Running the cases of a sweep: one submit / as-completed loop over interchangeable backends.

The store is the output folder itself::

    OUT/cases/<case_id>/            what vortexfiber.run.run writes (result.nc, summary.json)
    OUT/cases/<case_id>/error.json  a failed case: its message (atomically written)
    OUT/cases/<case_id>/.lock       flock'ed while a process runs the case (its pid and host)
    OUT/index.csv, OUT/sweep.nc, OUT/plots/   rebuilt from the case folders at the end

A case is done when its ``summary.json`` exists (``run`` writes it last, atomically), so a
sweep killed at any moment loses at most the cases in flight, and a rerun runs only the rest.
An exclusive ``flock`` on the case's lock file keeps two processes (two sweeps over one folder)
from running one case at once; the kernel drops it when its holder dies, however it dies. The
results do not depend on the backend, the worker count or the completion order: every case is
solved alone (the solver is deterministic) and the tables are built from the case folders in
case order.

Interrupts: SIGINT (Ctrl-C) or SIGTERM to the main process cancels the queued cases, ends the
workers (the cases in flight are abandoned and rerun by the next pass), keeps every finished
case and raises :class:`SweepInterrupted`. Pool workers die with the main process (Linux
``PR_SET_PDEATHSIG``), also when it is killed by SIGKILL.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import json
import logging
import os
import shutil
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures import as_completed as _futures_as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from vortexfiber.config import Scenario
from vortexfiber.errors import InputError, VortexfiberError
from vortexfiber.progress import auto_enabled, progress_bar
from vortexfiber.sweep.spec import Case

__all__ = [
    "Backend",
    "CaseLock",
    "DaskBackend",
    "PoolBackend",
    "SweepInterrupted",
    "SweepOutcome",
    "case_state",
    "run_case",
    "run_cases",
]

CASES_DIR = "cases"
SUMMARY_NAME = "summary.json"
ERROR_NAME = "error.json"
LOCK_NAME = ".lock"

log = logging.getLogger("vortexfiber.sweep")

DASK_MISSING = (
    "--dask needs the optional packages dask and distributed: pip install 'vortexfiber[dask]'"
)


class SweepInterrupted(VortexfiberError):
    """SIGINT or SIGTERM stopped a sweep: finished cases kept, the others not run (exit 130).

    ``result`` is the :class:`vortexfiber.sweep.SweepResult` of the pass (its index lists the
    cases not run as "pending") when :func:`vortexfiber.sweep.run_sweep` raised it.
    """

    exit_code = 130
    result: Any = None


class _Interrupt(BaseException):
    """Raised by the signal handler in the main thread; not an Exception, so no ``except
    Exception`` on the way swallows it."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


# --------------------------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------------------------


class Backend(Protocol):
    """What the loop needs of an executor: submit a call, iterate the finished ones, and stop
    everything at once on an interrupt (``terminate``)."""

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any: ...

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]: ...

    def result(self, handle: Any) -> Any: ...

    def terminate(self) -> None: ...

    def close(self) -> None: ...


class PoolBackend:
    """A local :class:`concurrent.futures.ProcessPoolExecutor` (default: one worker per CPU).

    Its workers die with the main process (:func:`_worker_init`); :meth:`terminate` cancels
    the queued calls and ends the workers.
    """

    def __init__(self, workers: int | None = None) -> None:
        n = (os.cpu_count() or 1) if workers is None else workers
        if n < 1:
            raise InputError(f"--workers must be at least 1, got {n}")
        self.workers = n
        self._pool = ProcessPoolExecutor(
            max_workers=n, initializer=_worker_init, initargs=(os.getpid(),)
        )
        self._futures: list[Future[Any]] = []

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        fut = self._pool.submit(fn, *args)
        self._futures.append(fut)
        return fut

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        return _futures_as_completed(list(handles))

    def result(self, handle: Any) -> Any:
        return handle.result()

    def worker_pids(self) -> list[int]:
        procs = getattr(self._pool, "_processes", None) or {}
        return [p.pid for p in procs.values() if p.pid is not None]

    def terminate(self) -> None:
        for fut in self._futures:
            fut.cancel()
        # ProcessPoolExecutor has no public way to end running calls before Python 3.14
        # (terminate_workers); its process table is the same in 3.11-3.14.
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                p.terminate()
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
                p.join(timeout=10.0)
                if p.is_alive():
                    p.kill()
                    p.join(timeout=5.0)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def check_dask_address(address: str) -> None:
    """Raise InputError unless dask is installed and ``address`` is 'local' or parses as a
    scheduler address (``tcp://host:port``); connects to nothing."""
    try:
        from distributed.comm.addressing import get_address_host_port, parse_address
    except ImportError:
        raise InputError(DASK_MISSING) from None
    if address == "local":
        return
    try:
        scheme, _ = parse_address(address)
        if scheme in ("tcp", "tls", "ws", "wss", "ucx"):
            get_address_host_port(address)
    except (ValueError, TypeError) as exc:
        raise InputError(
            f"--dask {address!r} is not a scheduler address ({exc}); give "
            "tcp://HOST:PORT or 'local'"
        ) from None


class DaskBackend:
    """A dask.distributed client: to a running scheduler, or to a new local cluster.

    ``address = "local"`` starts a :class:`distributed.LocalCluster` of ``workers`` worker
    processes with one thread each (the solver is not thread-parallel; numba and the GIL make
    processes the unit of parallelism), closed again by :meth:`close`.
    """

    def __init__(self, address: str, workers: int | None = None) -> None:
        check_dask_address(address)
        from distributed import Client, LocalCluster

        self._cluster = None
        self._futures: list[Any] = []
        if address == "local":
            n = workers or os.cpu_count() or 1
            self._cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(address, timeout="30s")
            except (OSError, ValueError, TypeError) as exc:
                raise InputError(
                    f"cannot connect to the dask scheduler {address!r}: {exc}"
                ) from None

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        # pure=False: a rerun of one case is a new task, never a cached result.
        fut = self.client.submit(fn, *args, pure=False)
        self._futures.append(fut)
        return fut

    def as_completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        from distributed import as_completed

        return iter(as_completed(list(handles)))

    def result(self, handle: Any) -> Any:
        return handle.result()

    def terminate(self) -> None:
        with contextlib.suppress(Exception):
            self.client.cancel(self._futures, force=True)

    def close(self) -> None:
        # A local cluster's nannies log "killing" warnings when a worker takes longer than
        # their timeout to stop (a busy machine): routine at the end of a sweep, not a failure.
        with _quiet_loggers("distributed"):
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()


@contextlib.contextmanager
def _quiet_loggers(prefix: str) -> Iterator[None]:
    names = [prefix] + [
        n for n in list(logging.root.manager.loggerDict) if n.startswith(prefix + ".")
    ]
    saved = {n: logging.getLogger(n).level for n in names}
    try:
        for n in names:
            logging.getLogger(n).setLevel(logging.ERROR)
        yield
    finally:
        for n, level in saved.items():
            logging.getLogger(n).setLevel(level)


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


class CaseLock:
    """An exclusive ``flock`` on ``OUT/cases/<case_id>/.lock`` while a process runs the case.

    The kernel releases the lock when its holder exits in any way (also SIGKILL, out of
    memory), so a lock is never stale and no rule about dead owners is needed. The file holds
    the holder's pid and host for a reader; it is removed on release. Between ``open`` and
    ``flock`` the previous holder may have removed the file: the lock is good only if the path
    still names the file locked (same inode), otherwise it is taken again.

    ``flock`` works on local file systems and, on Linux, on NFS (emulated there with byte-range
    locks, so across hosts too).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: int | None = None

    def acquire(self) -> bool:
        """Take the lock without waiting; False when another live process holds it."""
        while True:
            fd = os.open(self.path, os.O_CREAT | os.O_RDWR | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                return False
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # released and removed between our open and flock: take the new one
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
            self._fd = fd
            return True

    def release(self) -> None:
        """Remove the file while still holding it, then drop the lock."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> CaseLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock_is_held(path: Path) -> bool:
    """Whether a live process holds the case lock at ``path`` now."""
    if not path.exists():
        return False
    lock = CaseLock(path)
    if lock.acquire():
        lock.release()
        return False
    return True


# Linux prctl(2) option: the signal a process gets when the thread that created it exits.
_PR_SET_PDEATHSIG = 1


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent_pid:
            os._exit(1)


def _worker_init(parent_pid: int) -> None:
    """Initializer of every pool worker: it dies with the sweep's main process.

    SIGINT is ignored (Ctrl-C reaches the whole process group; the main process then ends its
    workers itself, so that no case is abandoned half-way and retried by the pool); SIGTERM
    ends the worker at once. On Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill
    the worker when the main process dies, even by SIGKILL; elsewhere a thread checks the
    parent every second. A parent that died before this ran is caught by ``getppid``.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    armed = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    if os.getppid() != parent_pid:
        os._exit(1)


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
            entry.unlink(missing_ok=True)  # left by versions before the flock locks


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
        ``case_id``, ``status`` ("done", "failed", "skipped" when it was finished meanwhile,
        "busy" when another live process holds the case), ``error`` (message or ""),
        ``wall_time_s`` (the whole case, with writing) and ``summary`` (a few numbers of
        summary.json, or None).
    """
    from vortexfiber.run import run

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    lock = CaseLock(out / LOCK_NAME)
    record: dict[str, Any] = {"case_id": case_id, "error": "", "summary": None}
    if not lock.acquire():
        # Another live process runs this case now (a second sweep over the same folder).
        return {**record, "status": "busy", "error": "run by another process", "wall_time_s": 0.0}
    t0 = time.perf_counter()
    with lock:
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
    cancelled : list of str
        Case ids not finished because the pass was interrupted (queued or in flight).
    interrupted : str
        The signal that stopped the pass ("SIGINT", "SIGTERM"), or "".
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
    cancelled: list[str] = field(default_factory=list)
    interrupted: str = ""
    records: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time_s: float = 0.0

    def line(self) -> str:
        """``N done, M failed, K skipped (already done)``, and what was not run."""
        text = (
            f"{len(self.done)} done, {len(self.failed)} failed, "
            f"{len(self.skipped)} skipped (already done)"
        )
        if self.cancelled:
            text += f"; {len(self.cancelled)} not run ({self.interrupted or 'interrupted'})"
        if self.busy:
            text += f"; {len(self.busy)} run by another process at the same time"
        if self.failed_before:
            text += f"; {len(self.failed_before)} failed before, not retried (--retry-failed)"
        return text


@contextlib.contextmanager
def _interrupts() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`_Interrupt` in the main thread while inside; only the
    first one, so that a second Ctrl-C does not break off the (bounded) clean-up."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum: int, frame: object) -> None:
        if not fired:
            fired.append(signum)
            raise _Interrupt(signum)

    saved = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h)


def run_cases(
    cases: list[Case],
    out: Path,
    backend_factory: Callable[[int], Backend],
    *,
    retry_failed: bool = False,
    progress: bool | None = None,
) -> SweepOutcome:
    """Run the cases not done yet through a backend made by ``backend_factory(n_to_run)``.

    The backend is created only when there is something to run, and closed at the end. On
    SIGINT (Ctrl-C) or SIGTERM the queued cases are cancelled, the workers ended and the pass
    returns at once with ``interrupted`` set; finished cases stay done, the cases in flight
    leave nothing behind (a rerun runs them). ``progress``: False for none, True for a bar on
    a terminal or log lines (:func:`vortexfiber.progress.progress_bar`), None for either
    where it can be seen (:func:`vortexfiber.progress.auto_enabled`).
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
        bar = None
        with _interrupts():
            backend = None
            try:
                backend = backend_factory(len(todo))
                log.debug("sweep: %d of %d cases to run", len(todo), len(cases))
                handles = {
                    backend.submit(run_case, c.case_id, c.scenario, str(root / c.case_id)): c
                    for c in todo
                }
                # After the submits: the pool forks its workers there, before any thread of
                # the progress display starts.
                bar = progress_bar(
                    "sweep", len(todo), "cases", enabled=auto_enabled(progress), each_update=True
                )
                for h in backend.as_completed(handles):
                    case = handles[h]
                    rec = _record(backend, h, case)
                    outcome.records[case.case_id] = rec
                    {"done": outcome.done, "failed": outcome.failed, "busy": outcome.busy}.get(
                        rec["status"], outcome.skipped
                    ).append(case.case_id)
                    wall = rec["wall_time_s"]
                    log.debug("sweep: case %s %s (%.1f s)", case.case_id, rec["status"], wall)
                    bar.set_postfix_str(f"{len(outcome.failed)} failed", refresh=False)
                    bar.update(1)
            except (_Interrupt, KeyboardInterrupt) as exc:
                signum = exc.signum if isinstance(exc, _Interrupt) else signal.SIGINT
                outcome.interrupted = signal.Signals(signum).name
                if backend is not None:
                    backend.terminate()
                # A case may have finished on disk before its result reached this process.
                for c in todo:
                    if c.case_id not in outcome.records:
                        state = case_state(root / c.case_id)
                        {"done": outcome.done, "failed": outcome.failed}.get(
                            state, outcome.cancelled
                        ).append(c.case_id)
            finally:
                if bar is not None:
                    bar.close()
                if backend is not None:
                    backend.close()
    # Leftovers of a killed or interrupted pass in folders nobody holds now.
    for case in cases:
        folder = root / case.case_id
        lock = CaseLock(folder / LOCK_NAME)
        if folder.is_dir() and lock.acquire():
            with lock:
                clean_case_folder(folder)
    outcome.wall_time_s = time.perf_counter() - t0
    return outcome


def _record(backend: Backend, handle: Any, case: Case) -> dict[str, Any]:
    try:
        rec: dict[str, Any] = backend.result(handle)
    except Exception as exc:
        # The worker itself died (killed, out of memory): no error.json, so that a rerun
        # tries the case again.
        rec = {
            "case_id": case.case_id,
            "status": "failed",
            "error": f"worker failed: {type(exc).__name__}: {exc}",
            "wall_time_s": 0.0,
            "summary": None,
        }
    return rec
