"""Sweeps under interrupts, kills and bad input; their exit codes and their progress in logs.

The signal tests run the real command line in a subprocess and send it real signals. They wait
on files and processes (with generous limits, for a loaded machine), never on wall times. The
cases: a fast failing one (one increment, three pseudo-time steps allowed: about 2 s) and the
quick converging one of examples/sweeps/quick.toml (12 elements: 10-60 s).
"""

from __future__ import annotations

import csv
import logging
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vortexfiber.cli import main
from vortexfiber.progress import configure_logging, progress_bar, reset_logging
from vortexfiber.sweep import expand, load_sweep, run_sweep
from vortexfiber.sweep.execute import CaseLock, lock_is_held

ROOT = Path(__file__).resolve().parents[2]
QUICK_SET = (
    '["mesh.elements=12", "solver.tolerance=1e-4", "output.vtk=false", '
    '"output.figures=false", "output.every_increment=false", "contact.friction_coefficient=0"]'
)
FAIL = ("1", "3")  # solver.increments, solver.max_increments: fails in about 2 s
CONVERGE = ("20", "2000")  # the quick case: converges
WAIT_S = 240.0  # for anything that a loaded machine may make slow
STAMP = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d INFO ", re.MULTILINE)


def _sweep_file(folder: Path, *cases: tuple[str, str]) -> Path:
    inc = ", ".join(c[0] for c in cases)
    top = ", ".join(c[1] for c in cases)
    f = folder / "sweep.toml"
    f.write_text(
        f'[sweep]\nbase = "mvs-viscose-19.4tex"\nset = {QUICK_SET}\nmode = "zip"\n'
        f'[sweep.parameters]\n"solver.increments" = [{inc}]\n'
        f'"solver.max_increments" = [{top}]\n',
        encoding="utf-8",
    )
    return f


def _cmd(sweep: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "vortexfiber.cli", "sweep", str(sweep), "-o", str(out), *extra]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    env["VORTEXFIBER_PROGRESS_INTERVAL"] = "1"
    return env


def _index(out: Path) -> list[dict[str, str]]:
    with (out / "index.csv").open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(k) for k in (task / "children").read_text().split()]
    return kids


def _gone(pid: int) -> bool:
    """Dead: no process, or a zombie (nobody reaps orphans in some containers)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii")
    except (FileNotFoundError, ProcessLookupError):
        return True
    return stat.rpartition(")")[2].split()[0] in ("Z", "X")


def _wait(what: str, cond, proc: subprocess.Popen[str] | None = None) -> None:
    deadline = time.monotonic() + WAIT_S
    while not cond():
        if proc is not None and proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the sweep ended (rc {proc.returncode}) before {what}:\n{out}\n{err}")
        assert time.monotonic() < deadline, f"no {what} within {WAIT_S} s"
        time.sleep(0.05)


def _start(cmd: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        cmd,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )


linux_only = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads /proc for the worker processes"
)


# ------------------------------------------------------------------------------ locks


def test_case_lock_released_by_the_kernel_when_its_holder_dies(tmp_path: Path) -> None:
    path = tmp_path / ".lock"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; "
            "from vortexfiber.sweep.execute import CaseLock; "
            f"assert CaseLock(Path({str(path)!r})).acquire(); print('held', flush=True); "
            "time.sleep(600)",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    try:
        assert holder.stdout is not None
        assert holder.stdout.readline().strip() == "held"
        assert lock_is_held(path)
        assert not CaseLock(path).acquire()
    finally:
        holder.kill()
        holder.communicate()
    # No stale-lock rule: the dead holder's file is still there, but not locked.
    assert path.read_text().split()[0] == str(holder.pid)
    assert not lock_is_held(path)
    with CaseLock(path) as lock:
        assert lock.acquire()
        assert path.read_text().split()[0] == str(os.getpid())
    assert not path.exists()  # removed on release


def test_lock_file_of_a_live_process_without_flock_is_free(tmp_path: Path) -> None:
    # A file naming a live process (our parent) but not locked: free (a pid rule said busy).
    path = tmp_path / ".lock"
    path.write_text(f"{os.getppid()} {os.uname().nodename}\n", encoding="utf-8")
    lock = CaseLock(path)
    assert lock.acquire()
    lock.release()


# ------------------------------------------------------------------------------ signals


@linux_only
@pytest.mark.parametrize(
    ("signum", "group"),
    [(signal.SIGINT, True), (signal.SIGTERM, False)],
    ids=["SIGINT-to-group", "SIGTERM-to-main"],
)
def test_signal_stops_sweep_keeps_finished_cancels_queued(
    tmp_path: Path, signum: signal.Signals, group: bool
) -> None:
    """Ctrl-C (SIGINT to the process group) or SIGTERM to the main process: exit 130 soon,
    the finished case kept, the one in flight and the queued one not run, no worker left."""
    sweep = _sweep_file(tmp_path, FAIL, CONVERGE, CONVERGE)
    out = tmp_path / "out"
    ids = [c.case_id for c in expand(load_sweep(sweep))]
    proc = _start(_cmd(sweep, out, "--workers", "1", "--no-plots"))
    try:
        _wait(
            "finished first case with the second in flight",
            lambda: (
                (out / "cases" / ids[0] / "error.json").exists()
                and (out / "cases" / ids[1] / ".lock").exists()
            ),
            proc,
        )
        workers = _children(proc.pid)
        assert workers
        if group:
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)
        # Stopping takes a few seconds (the index is rebuilt); the limit is for a loaded
        # machine. Not stopping would run both quick cases to the end first.
        stdout, stderr = proc.communicate(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    # The case in flight and the queued one did not run; nothing is left locked or partial.
    assert not (out / "cases" / ids[1] / "summary.json").exists()
    assert not (out / "cases" / ids[2] / "summary.json").exists()
    assert not [p for p in (out / "cases").rglob("*") if p.name.startswith(".")]
    _wait("end of every worker", lambda: all(_gone(w) for w in workers))
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert [r["status"] for r in _index(out)] == ["failed", "pending", "pending"]
    name = signal.Signals(signum).name
    lines = [ln for ln in stderr.splitlines() if "interrupted" in ln]
    assert len(lines) == 1 and f"interrupted by {name}" in lines[0]
    assert "1 finished cases kept, 2 not run" in lines[0]
    assert f"0 done, 1 failed, 0 skipped (already done); 2 not run ({name})" in stdout


@linux_only
def test_sigkill_of_main_process_ends_workers_and_resume_reruns(tmp_path: Path) -> None:
    """SIGKILL of the main process alone: its pool worker dies with it (PR_SET_PDEATHSIG) and
    releases the case, so a resume runs the case to the end and exits 0, with progress lines
    in its log (stderr is a pipe here)."""
    sweep = _sweep_file(tmp_path, CONVERGE)
    out = tmp_path / "out"
    (cid,) = [c.case_id for c in expand(load_sweep(sweep))]
    cmd = _cmd(sweep, out, "--workers", "1", "--no-plots")
    proc = _start(cmd)
    try:
        _wait("case in flight", lambda: (out / "cases" / cid / ".lock").exists(), proc)
        workers = _children(proc.pid)
        assert workers
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.communicate()
    _wait("end of the orphaned workers", lambda: all(_gone(w) for w in workers))
    assert not (out / "cases" / cid / "summary.json").exists()
    rerun = subprocess.run(
        cmd, capture_output=True, text=True, timeout=600, check=False, env=_env()
    )
    assert rerun.returncode == 0, rerun.stderr
    assert "1 done, 0 failed, 0 skipped (already done)" in rerun.stdout
    assert [r["status"] for r in _index(out)] == ["converged"]
    assert sorted(p.name for p in (out / "cases" / cid).iterdir()) == [
        "result.nc",
        "summary.json",
    ]
    # Progress as plain, time-stamped lines (no carriage returns), the last one complete.
    assert "\r" not in rerun.stderr
    lines = [ln for ln in rerun.stderr.splitlines() if " sweep: " in ln]
    assert lines and all(STAMP.match(ln) for ln in lines)
    assert "sweep: 1/1 cases (100 %)" in lines[-1]


# ------------------------------------------------------------------------------ exit codes


def test_exit_codes_failed_and_pending(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = _sweep_file(tmp_path, FAIL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--no-plots"]) == 1
    # Failed before and not retried: the index still holds a failed case.
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--no-plots"]) == 1
    assert "1 failed before, not retried" in capsys.readouterr().out

    # Pending: another process (here: this one) holds the case while the sweep runs.
    other = _sweep_file(tmp_path, CONVERGE)
    out2 = tmp_path / "out2"
    (cid,) = [c.case_id for c in expand(load_sweep(other))]
    (out2 / "cases" / cid).mkdir(parents=True)
    with CaseLock(out2 / "cases" / cid / ".lock") as lock:
        assert lock.acquire()
        rc = main(["sweep", str(other), "-o", str(out2), "--workers", "1", "--no-plots"])
    assert rc == 3
    assert "1 run by another process at the same time" in capsys.readouterr().out
    assert [r["status"] for r in _index(out2)] == ["pending"]


# ------------------------------------------------------------------------------ bad input


def _one_line_error(capsys: pytest.CaptureFixture[str], *words: str) -> None:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("vortexfiber: error: ")
    for w in words:
        assert w in lines[0]


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc, unwritable even for root")
@pytest.mark.parametrize("out", ["/proc", "/proc/vortexfiber-test/out"])
def test_unwritable_output_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], out: str
) -> None:
    sweep = _sweep_file(tmp_path, FAIL)
    assert main(["sweep", str(sweep), "-o", out]) == 2
    _one_line_error(capsys, out, "choose another -o")


def test_bad_dask_address_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = _sweep_file(tmp_path, FAIL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "-o", str(out), "--dask", "not an address"]) == 2
    _one_line_error(capsys, "'not an address'", "tcp://HOST:PORT", "'local'")
    assert not out.exists()


def test_missing_dask_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # As if distributed were not installed: a None in sys.modules fails its import. (dask
    # itself stays: xarray looks for it on the path, not in sys.modules.)
    for name in [n for n in sys.modules if n.split(".")[0] == "distributed"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "distributed", None)
    sweep = _sweep_file(tmp_path, FAIL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "-o", str(out), "--dask", "local"]) == 2
    _one_line_error(capsys, "pip install 'vortexfiber[dask]'")
    assert not out.exists()
    # Without --dask the sweep does not need them.
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--no-plots"]) == 1


# ------------------------------------------------------------------------------ progress


def test_progress_lines_at_a_steady_interval(monkeypatch: pytest.MonkeyPatch) -> None:
    """Not a terminal, logging configured: time-stamped lines while the job runs, with the
    count, the share and an estimate of the time left."""
    import io

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    monkeypatch.setenv("VORTEXFIBER_PROGRESS_INTERVAL", "0.05")
    configure_logging(0)
    try:
        bar = progress_bar("sweep", 4, "cases")
        bar.update(1)
        deadline = time.monotonic() + WAIT_S
        while sys.stderr.getvalue().count("1/4 cases") < 2:  # beats without any update
            assert time.monotonic() < deadline
            time.sleep(0.02)
        bar.close()
    finally:
        reset_logging()
    lines = sys.stderr.getvalue().splitlines()
    assert all(STAMP.match(ln) for ln in lines)
    # (a beat may come before the update on a busy machine: "0/4 cases")
    counted = [ln for ln in lines if "sweep: 1/4 cases (25 %)" in ln]
    assert len(counted) >= 2 and all("elapsed, about" in ln and "left" in ln for ln in counted)
    # --quiet: nothing at all.
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    configure_logging(-1)
    try:
        quiet = progress_bar("sweep", 4, "cases")
        quiet.update(4)
        quiet.close()
    finally:
        reset_logging()
    assert sys.stderr.getvalue() == ""


def test_run_progress_lines_in_a_log(tmp_path: Path) -> None:
    """vortexfiber run with stderr not a terminal: the solver's progress as plain lines."""
    sets = ["mesh.elements=12", "solver.tolerance=1e-4", "output.vtk=false"]
    sets.append("contact.friction_coefficient=0")  # converges on 12 elements (quick.toml)
    cmd = [sys.executable, "-m", "vortexfiber.cli", "run", "-o", str(tmp_path / "out")]
    for s in sets:
        cmd += ["--set", s]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=900, check=False, env=_env())
    assert res.returncode == 0, res.stderr
    assert "\r" not in res.stderr
    # A bar is opened per solve (the contact-stiffness re-solves open new ones, counting from 0)
    # and how many lines it prints depends on the machine's speed: check the lines' content, not
    # their number or order. A heartbeat before the first step ends (a loaded machine, numba's
    # first compilation) has the count 0 and no residual yet.
    pat = (
        r"INFO (?:steady whirl, )?pseudo-time steps: (\d+) steps, (\d+):(\d\d) elapsed"
        r"(?:; residual=(\S+), omega=(\S+))?$"
    )
    lines = [re.search(pat, ln) for ln in res.stderr.splitlines() if "pseudo-time steps" in ln]
    assert lines and all(m is not None for m in lines), res.stderr
    full = [m for m in lines if m is not None and m[4] is not None]
    assert full, res.stderr  # the solve's closing line at least
    for m in lines:
        assert m is not None and 0 <= int(m[3]) < 60
        assert int(m[1]) > 0 or m[4] is None
    for m in full:
        assert math.isfinite(float(m[4])) and float(m[5]) > 0
    assert all(STAMP.match(ln) for ln in res.stderr.splitlines() if " INFO " in ln)


def test_quiet_and_verbose_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = _sweep_file(tmp_path, FAIL)
    args = ["-o", str(tmp_path / "out"), "--workers", "1", "--no-plots", "--retry-failed"]
    assert main(["sweep", str(sweep), *args]) == 1
    err = capsys.readouterr().err
    assert "INFO sweep: 1/1 cases (100 %)" in err and "DEBUG" not in err
    assert main(["sweep", str(sweep), *args, "--verbose"]) == 1
    err = capsys.readouterr().err
    assert re.search(r"DEBUG sweep: case 0000-\w+ failed", err)
    for quiet in (["--quiet", "sweep", str(sweep), *args], ["sweep", str(sweep), *args, "--quiet"]):
        assert main(quiet) == 1
        captured = capsys.readouterr()
        assert captured.err == ""
        assert "0 done, 1 failed" in captured.out  # the result line stays
    assert not logging.getLogger("vortexfiber").handlers  # main() leaves no handler behind


def test_dask_local_sweep_ends_without_warnings(tmp_path: Path) -> None:
    """The local cluster is closed at the end; its nannies' shutdown messages ("Worker process
    still alive after 3.2 seconds, killing" on a busy machine) are not reported as warnings.
    distributed logs through its own handler on the "distributed" logger (no propagation), so
    the records are collected there."""
    records: list[logging.LogRecord] = []

    class Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            records.append(record)

    handler = Collect(level=logging.WARNING)
    sweep = _sweep_file(tmp_path, FAIL)
    logging.getLogger("distributed").addHandler(handler)
    try:
        res = run_sweep(
            load_sweep(sweep), tmp_path / "out", dask="local", workers=1, plots=False, echo=None
        )
    finally:
        logging.getLogger("distributed").removeHandler(handler)
    assert len(res.outcome.failed) == 1
    assert res.exit_code == 1
    assert not records, [r.getMessage() for r in records]
