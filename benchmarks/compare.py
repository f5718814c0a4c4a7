"""Side-by-side benchmark of the working tree against a git revision. Run:
``.venv/bin/python benchmarks/compare.py REV [--quick] [--repeat N] [--full-install]``.

The revision ``REV`` (a commit, tag or branch of this repository) is exported with
``git archive`` into a temporary folder and installed with ``pip install`` into a fresh
``python -m venv`` there. By default that venv sees the current interpreter's installed
packages (a ``.pth`` file) and only vortexfiber itself is installed (``--no-deps``), so both
sides run on the same numpy, scipy and numba and only the package under test differs, and no
network is needed. ``--full-install`` installs the revision with its declared dependencies from
PyPI instead (pip's own cache of downloaded wheels is reused).

Two worker processes, one per side, each import their vortexfiber once (the working tree's
from ``src/``), warm up numba, and then run the same cases on request. The cases are
interleaved (revision, working tree, revision, ...) so that a change of the machine's load
hits both alike, and repeated ``--repeat`` times (default 3). Cases:

static
    ``vortexfiber run`` of the default preset (400 elements; ``--quick``: 100), the solve's
    wall time from ``summary.json`` (files are written but not timed), with the status, wrap
    angles, whirl rate and Newton iterations of each side.
dynamic
    The default preset in dynamic mode at 150 elements, released for 1 ms (``--quick``:
    0.1 ms), the solve's wall time (150: with the default physics of 2026-12-19 the
    100-element release fails at 0.91 ms, its whirling end unresolved; bench_release.py).
mattiasson, slender
    The statics peer cases of ``bench_statics.py``: Mattiasson's cantilever (P L^2/EI = 10,
    50 elements) at L/d = 250 and at the fibre's L/d = 3600; best of 5 solves per repetition.
release
    The dynamics peer case of ``bench_dynamics.py``: the 50-element viscose cantilever released
    for 2 ms, generalised-alpha with rho_inf = 1 at the fixed 0.1 ms sampling step and with the
    adaptive step (the solver's default error control); best of 3 per repetition.
pyelastica
    A peer, run by the working tree's worker only (PyElastica, the ``bench`` extra): a bare
    PyElastica rod of the default scenario's fibre (150 elements, no air, no walls) for the
    simulated time of ``dynamic``, undamped PositionVerlet at 0.95 of its stability limit
    (``bench_release.bare_fibre``); the stepping loop's wall time. Printed against both
    sides' ``dynamic`` times.

Printed per case: both sides' times (min and median over the repetitions) and the ratio
revision / working tree (min over min and median over median: > 1 means the working tree is
faster), and the machine (CPU model, cores, load average before and after). Only ratios
measured in one run are meaningful on a shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
MARK = "@@compare "

CASES = ("static", "dynamic", "mattiasson", "slender", "release", "pyelastica")
#: cases of a peer code, run once per repetition by the working tree's worker only
PEER_CASES = ("pyelastica",)
# a few steps of the dynamic scenario on a coarse mesh touch every kernel
WARM_UP = [
    "solver.mode=dynamic",
    "mesh.elements=20",
    "solver.t_end=4e-6",
    "solver.output_interval=2e-6",
    "solver.dt=1e-6",
]


# ------------------------------------------------------------------------------ worker side
def _run_cli(overrides: list[str]) -> dict[str, Any]:
    """``vortexfiber run`` of the default preset in-process; the summary's numbers."""
    from vortexfiber.cli import main as cli_main

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        args = ["run", "-o", str(out), "--quiet"]
        for o in overrides:
            args += ["--set", o]
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            rc = cli_main(args)
        total = time.perf_counter() - t0
        summary = json.loads((out / "summary.json").read_text())
    keep = (
        "status",
        "wrap_angle_deg",
        "whirl_rate_rad_s",
        "newton_iterations",
        "increments",
        "converged_increments",
        "failed_steps",
        "wasted_iteration_fraction",
        "time_steps",
        "rejected_steps",
        "time_per_iteration_s",
    )
    info = {k: summary[k] for k in keep if k in summary}
    return {"time": float(summary["wall_time_s"]), "end_to_end": total, "rc": rc, **info}


def _mattiasson(slenderness: float | None, repeat: int = 5) -> dict[str, Any]:
    import numpy as np

    import vortexfiber as vf
    from vortexfiber.validation.cases import MATTIASSON

    ref_v, ref_u, _ = MATTIASSON[10]
    if slenderness is None:
        length, section = 1.0, vf.Section(EA=1e7, GA=1e7, EI=1.0, GJ=1.0)
    else:
        length = 0.038
        section = vf.Section.circular(diameter=length / slenderness, E=9.9e9, G=9.9e9)
    ei = section.bending[0]
    nodes = np.linspace([0.0, 0.0, 0.0], [length, 0.0, 0.0], 51)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0).add_force(-1, [0.0, 10 * ei / length**2, 0])
    best, sol = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        sol = vf.solve_static(model)
        best = min(best, time.perf_counter() - t0)
    assert sol is not None
    tip = sol.positions[-1, -1]
    err = max(abs(tip[1] / length - ref_v) / ref_v, abs(1 - tip[0] / length - ref_u) / ref_u)
    return {"time": best, "newton_iterations": sol.iterations, "tip_error": float(err)}


def _release(repeat: int = 3) -> dict[str, Any]:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_dynamics as bd  # the working tree's case definition (public API only)

    model, static = bd.bent_cantilever(bd.N_ELEMENTS)
    fixed = bd.release(model, static, "fixed", repeat, dt=bd.SAMPLE, adaptive=False, rho_inf=1.0)
    adaptive = bd.release(
        model, static, "adaptive", repeat, dt=1e-5, adaptive=True, error_tolerance=1e-6
    )
    return {
        "time": fixed.wall + adaptive.wall,
        "fixed_s": fixed.wall,
        "adaptive_s": adaptive.wall,
        "adaptive_steps": adaptive.steps,
        "newton_iterations": fixed.newton + adaptive.newton,
        "tip_end_m": [float(v) for v in adaptive.tip[-1]],
    }


def _pyelastica(quick: bool) -> dict[str, Any]:
    try:
        import elastica  # noqa: F401
    except ImportError as exc:
        raise RuntimeError(
            "PyElastica is not installed; the peer case needs the bench extra: "
            ".venv/bin/pip install -e '.[bench]'"
        ) from exc
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_release as br  # the working tree's peer case (PyElastica, the bench extra)

    t_end = 1e-4 if quick else 1e-3
    res = br.bare_fibre(t_end)
    return {
        "time": float(res["wall_time_s"]),
        "simulated_s": t_end,
        "steps": int(res["steps"]),
        "dt": float(res["dt"]),
        "us_per_step": float(res["us_per_step"]),
        "max_strain": float(res["max_strain"]),
    }


def _case(name: str, quick: bool) -> dict[str, Any]:
    if name == "static":
        return _run_cli(["mesh.elements=100"] if quick else [])
    if name == "dynamic":
        t_end = 1e-4 if quick else 1e-3
        return _run_cli(
            [
                "solver.mode=dynamic",
                "mesh.elements=150",
                f"solver.t_end={t_end:g}",
                f"solver.output_interval={min(1e-5, t_end):g}",
            ]
        )
    if name == "mattiasson":
        return _mattiasson(None)
    if name == "slender":
        return _mattiasson(3600.0)
    if name == "release":
        return _release()
    if name == "pyelastica":
        return _pyelastica(quick)
    raise ValueError(name)


def worker() -> int:
    """Read case names from stdin, answer one JSON line per case (prefixed by MARK)."""
    import vortexfiber

    out = sys.stdout
    # numba: load or build the compiled kernels (rod, drag, contact, integrator)
    _mattiasson(None, 1)
    with contextlib.suppress(Exception):
        _run_cli(WARM_UP)
    print(MARK + json.dumps({"ready": vortexfiber.__file__}), file=out, flush=True)
    for line in sys.stdin:
        name, quick = line.split()
        t0 = time.perf_counter()
        try:
            res = _case(name, quick == "1")
        except Exception as exc:  # reported, not raised: the other side goes on
            res = {"error": f"{type(exc).__name__}: {exc}"}
        res["wall"] = time.perf_counter() - t0
        print(MARK + json.dumps(res), file=out, flush=True)
    return 0


# ------------------------------------------------------------------------------ driver side
class Worker:
    def __init__(self, label: str, python: str, env: dict[str, str]) -> None:
        self.label = label
        self.proc = subprocess.Popen(
            [python, str(Path(__file__).resolve()), "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
            cwd=tempfile.gettempdir(),
        )
        self.origin = self._read()["ready"]

    def _read(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if line.startswith(MARK):
                return json.loads(line[len(MARK) :])
        raise RuntimeError(f"{self.label} worker ended (exit code {self.proc.wait()})")

    def run(self, case: str, quick: bool) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(f"{case} {int(quick)}\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def cpu_model() -> str:
    """The CPU model name (from /proc/cpuinfo on Linux)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def install_revision(rev: str, tmp: Path, full: bool) -> tuple[str, str]:
    """Export ``rev`` into ``tmp/src``, install it into the venv ``tmp/venv``; returns the
    venv's interpreter and the full commit hash."""
    commit = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--verify", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if commit.returncode != 0:
        raise SystemExit(f"compare.py: revision {rev!r} not found in {ROOT} (git rev-parse)")
    sha = commit.stdout.strip()
    src = tmp / "src"
    src.mkdir()
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", sha], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(src)], input=archive.stdout, check=True)
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    pip = [py, "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    if full:
        subprocess.run([*pip, str(src)], check=True)
    else:
        # the current interpreter's packages (numpy, scipy, numba, ...) for both sides
        import sysconfig

        site = subprocess.run(
            [py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        Path(site, "_compare_base.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
        subprocess.run([*pip, "--no-deps", str(src)], check=True)
    return py, sha


def _fmt(t: float) -> str:
    return f"{t:.3g} s" if t >= 0.1 else f"{t * 1e3:.3g} ms"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "rev", nargs="?", help="git revision to compare against (e.g. 01e58ab, main, HEAD~3)"
    )
    ap.add_argument("--quick", action="store_true", help="100-element static, 0.1 ms dynamics")
    ap.add_argument("--repeat", type=int, default=None, help="repetitions (default 3; quick 2)")
    ap.add_argument("--cases", default=None, help=f"comma-separated subset of {','.join(CASES)}")
    ap.add_argument("--full-install", action="store_true", help="install REV's deps from PyPI")
    ap.add_argument("--keep", action="store_true", help="keep the temporary venv (path printed)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker()
    if args.rev is None:
        ap.error("the revision REV is required")
    repeat = args.repeat if args.repeat is not None else (2 if args.quick else 3)
    cases = CASES if args.cases is None else tuple(c.strip() for c in args.cases.split(","))
    bad = [c for c in cases if c not in CASES]
    if bad or repeat < 1:
        print(
            f"compare.py: --cases must be a subset of {', '.join(CASES)} and --repeat >= 1; "
            f"got {','.join(bad) or repeat}",
            file=sys.stderr,
        )
        return 2

    tmp = Path(tempfile.mkdtemp(prefix="vf-compare-"))
    load_before = _load()
    t_script = time.perf_counter()
    try:
        print(f"installing {args.rev} into {tmp} ...", flush=True)
        py_rev, sha = install_revision(args.rev, tmp, args.full_install)
        env_rev = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        env_new = dict(os.environ)
        env_new["PYTHONPATH"] = str(ROOT / "src")
        head = subprocess.run(
            ["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
        ).stdout.strip()
        old = Worker(f"rev {sha[:7]}", py_rev, env_rev)
        new = Worker(f"tree {head}", sys.executable, env_new)
        print(
            f"machine: {cpu_model()}, {os.cpu_count()} CPUs, load average {load_before} "
            f"(1, 5, 15 min), python {platform.python_version()}"
        )
        print(f"revision {sha[:10]} ({old.origin})")
        print(f"working tree {head} ({new.origin})")
        print(f"{repeat} repetitions, interleaved{' (quick)' if args.quick else ''}\n")
        results: dict[str, dict[str, list[dict[str, Any]]]] = {
            c: {"rev": [], "new": []} for c in cases
        }
        for k in range(repeat):
            for case in cases:
                # alternate which side goes first, so neither always runs on a cooler machine
                order = [("rev", old), ("new", new)] if k % 2 == 0 else [("new", new), ("rev", old)]
                for key, w in order:
                    if case in PEER_CASES and key == "rev":
                        continue
                    r = w.run(case, args.quick)
                    results[case][key].append(r)
                    t = r.get("time")
                    print(
                        f"  [{k + 1}/{repeat}] {case:10s} {key:3s} "
                        + (_fmt(t) if t is not None else r.get("error", "?")),
                        flush=True,
                    )
        old.close()
        new.close()
        _report(results, repeat)
        print(
            f"\nload average after: {_load()}; compare.py took "
            f"{time.perf_counter() - t_script:.0f} s"
        )
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


def _report(results: dict[str, dict[str, list[dict[str, Any]]]], repeat: int) -> None:
    print(
        f"\n{'case':11s} {'revision min/median':>22s} {'tree min/median':>22s} {'ratio min':>10s}"
        f" {'ratio median':>13s}"
    )
    for case, sides in results.items():
        tr = [r["time"] for r in sides["rev"] if "time" in r]
        tn = [r["time"] for r in sides["new"] if "time" in r]
        if case in PEER_CASES and tn:
            med = _fmt(statistics.median(tn))
            print(f"{case:11s} {'(peer)':>22s} {_fmt(min(tn)):>10s} / {med:>9s}")
            continue
        if not tr or not tn:
            errs = [r.get("error") for r in sides["rev"] + sides["new"] if "error" in r]
            print(f"{case:11s} failed: {errs[0] if errs else '?'}")
            continue
        ratio_min = min(tr) / min(tn)
        ratio_med = statistics.median(tr) / statistics.median(tn)
        print(
            f"{case:11s} {_fmt(min(tr)):>10s} / {_fmt(statistics.median(tr)):>9s} "
            f"{_fmt(min(tn)):>10s} / {_fmt(statistics.median(tn)):>9s} "
            f"{ratio_min:9.2f}x {ratio_med:12.2f}x"
        )
    print("(ratio = revision time / working-tree time: > 1 means the working tree is faster)")
    peer = [r["time"] for r in results.get("pyelastica", {}).get("new", []) if "time" in r]
    dyn = results.get("dynamic", {})
    if peer and dyn:
        print(
            "pyelastica: a bare PyElastica rod of the same fibre (no air, no walls; "
            "benchmarks/bench_release.py) for the same simulated time as 'dynamic'"
        )
        for key, label in (("rev", "revision"), ("new", "tree")):
            td = [r["time"] for r in dyn[key] if "time" in r]
            if td:
                print(
                    f"  dynamic {label} / bare PyElastica rod: min {min(td) / min(peer):.2f}, "
                    f"median {statistics.median(td) / statistics.median(peer):.2f} "
                    "(< 1: vortexfiber with air and walls is faster)"
                )
    for case, sides in results.items():
        for key in ("rev", "new"):
            last = next((r for r in reversed(sides[key]) if "time" in r), None)
            if last is None:
                continue
            facts = {k: v for k, v in last.items() if k not in ("time", "wall", "rc")}
            print(f"  {case} {key}: {_short(facts)}")


def _short(d: dict[str, Any]) -> str:
    parts = []
    for k, v in d.items():
        if isinstance(v, float):
            parts.append(f"{k} {v:.6g}")
        elif isinstance(v, list):
            parts.append(
                f"{k} ["
                + ", ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in v)
                + "]"
            )
        else:
            parts.append(f"{k} {v}")
    return ", ".join(parts)


if __name__ == "__main__":
    raise SystemExit(main())
