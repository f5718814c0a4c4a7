"""Cost of one Newton iteration of the default static scenario against its floor.

Run: ``.venv/bin/python benchmarks/bench_iteration.py [--elements 400] [--quick] [--cold]``.

1. One Newton iteration at 400 elements (the default preset, its laid-back start state, whirl
   rate 1.4e4 rad/s): residual + tangent of the whole model (rod, drag, spindle and casing
   contact, centrifugal load) + banded LU factorisation and solve. Also the bordered whirl
   iteration (plus d force / d Omega and a second solve). The floor, measured in the same run
   and interleaved with it: the element residual alone (no loads, no tangent) + one banded LU
   and solve of the same system. Prints the ratio (target: within 3x).
2. Residual + tangent for 100 to 1600 elements and the fitted exponent of time ~ n^p.
3. With ``--cold``: the start-up cost of a fresh process (import, build, first residual with
   tangent), once with an empty numba cache (compilation) and once with the cache filled.

Numba's compilation is cached and every kernel is warmed up before timing. Times are CPU
times (process_time) of interleaved repetitions, the median of the faster half of them: on a
shared machine wall times wait for a core, and only ratios measured in one run mean
something.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import vortexfiber as vf
from vortexfiber.rod.assembly import assemble_internal
from vortexfiber.scenario import build_problem
from vortexfiber.solvers.linalg import BandLU

OMEGA = 1.4e4


def _problem(n: int):
    sc = vf.apply_overrides(vf.load_preset("mvs-viscose-19.4tex"), [f"mesh.elements={n}"])
    p = build_problem(sc)
    p.drag.frame_rotation = OMEGA
    if p.centrifugal is not None:
        p.centrifugal.omega = OMEGA
    return p, p.model.impose(p.initial, 1.0)


def _timer(fn) -> float:
    """CPU seconds of one call (process time: insensitive to waiting for a shared core)."""
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _estimate(samples: list[float]) -> float:
    """Median of the lower half of the samples: robust to the calls a busy machine slows."""
    low = sorted(samples)[: max(1, len(samples) // 2)]
    return statistics.median(low)


def iteration_vs_floor(n: int, repeat: int) -> dict[str, float]:
    p, st = _problem(n)
    model, rod = p.model, p.model.rod
    x, q = st.positions, st.quaternions
    arrays = rod.element_arrays
    r_el = np.zeros(rod.n_dofs)
    dummy = np.zeros((2, 2), order="F")
    _, ab_ref, _ = model.residual(st, 1.0, True)

    def element_residual() -> None:
        r_el[:] = 0.0
        assemble_internal(x, q, *arrays, r_el, dummy, False)

    def lu_copy() -> None:
        BandLU(ab_ref.copy(order="F")).solve(r_el)

    def copy_only() -> None:
        ab_ref.copy(order="F")

    def iteration() -> None:
        r, ab, _ = model.residual(st, 1.0, True)
        BandLU(ab).solve(-r)

    def whirl_iteration() -> None:
        r, ab, _ = model.residual(st, 1.0, True)
        dfd = p.drag.omega_derivative(rod, st)
        lu = BandLU(ab)
        lu.solve(-r)
        lu.solve(-dfd.reshape(-1))

    def residual_tangent() -> None:
        model.residual(st, 1.0, True)

    fns = {
        "iteration": iteration,
        "whirl_iteration": whirl_iteration,
        "residual_tangent": residual_tangent,
        "element_residual": element_residual,
        "lu_with_copy": lu_copy,
        "copy": copy_only,
    }
    for fn in fns.values():  # warm-up: load the cached kernels
        fn()
        fn()
    samples: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):  # interleaved, so that all share the machine's load
        for k, fn in fns.items():
            samples[k].append(_timer(fn))
    med = {k: _estimate(v) for k, v in samples.items()}
    med["lu"] = max(med["lu_with_copy"] - med["copy"], 0.0)
    med["floor"] = med["element_residual"] + med["lu"]
    return med


def scaling(ns: list[int], repeat: int) -> list[float]:
    out = []
    for n in ns:
        p, st = _problem(n)

        def call(model=p.model, st=st) -> None:
            model.residual(st, 1.0, True)

        call()
        out.append(_estimate([_timer(call) for _ in range(repeat)]))
    return out


def cold_start() -> tuple[float, float]:
    code = (
        "import time; t0 = time.perf_counter()\n"
        "import vortexfiber as vf\n"
        "from vortexfiber.scenario import build_problem\n"
        "p = build_problem(vf.load_preset('mvs-viscose-19.4tex'))\n"
        "s = p.model.impose(p.initial, 1.0)\n"
        "p.model.residual(s, 1.0, True); p.drag.omega_derivative(p.model.rod, s)\n"
        "print(time.perf_counter() - t0)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = []
        for _ in range(2):
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
            )
            times.append(float(out.stdout.strip().splitlines()[-1]))
    return times[0], times[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=400)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--cold", action="store_true", help="also measure the cold start")
    ap.add_argument(
        "--sizes", default="100,200,400,800,1600", help="element counts of part 2 (comma list)"
    )
    args = ap.parse_args()
    repeat = 30 if args.quick else 200
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load average {load:.2f}, python {platform.python_version()}, numpy {np.__version__}"
    )
    n = args.elements
    m = iteration_vs_floor(n, repeat)
    ms = {k: 1e3 * v for k, v in m.items()}
    print(f"\n1. one Newton iteration, default scenario, {n} elements ({6 * (n + 1)} DOFs)")
    print(
        f"   residual + tangent (rod, drag, 2 contacts, centrifugal) "
        f"{ms['residual_tangent']:7.3f} ms"
    )
    print(f"   iteration: residual + tangent + banded LU + solve      {ms['iteration']:7.3f} ms")
    print(
        f"   whirl iteration (+ d force/d Omega, second solve)      {ms['whirl_iteration']:7.3f} ms"
    )
    print(
        f"   floor: element residual {ms['element_residual']:.3f} ms + banded LU and solve "
        f"{ms['lu']:.3f} ms = {ms['floor']:.3f} ms"
    )
    ratio = m["iteration"] / m["floor"]
    print(
        f"   iteration / floor = {ratio:.2f} (target <= 3); whirl iteration / floor = "
        f"{m['whirl_iteration'] / m['floor']:.2f}"
    )

    ns = [int(v) for v in args.sizes.split(",")]
    times = scaling(ns, max(10, repeat // 5))
    print("\n2. residual + tangent against elements")
    for k, t in zip(ns, times, strict=True):
        print(f"   n={k:5d}: {t * 1e3:8.3f} ms  ({t / k * 1e6:.2f} us per element)")
    slope = float(np.polyfit(np.log(ns), np.log(times), 1)[0])
    print(f"   growth exponent (time ~ n^p): p = {slope:.2f}")

    if args.cold:
        compile_s, cached_s = cold_start()
        print("\n3. cold start of a fresh process (import, build, first residual + tangent)")
        print(f"   empty numba cache (compiles): {compile_s:6.1f} s")
        print(f"   cache filled                : {cached_s:6.1f} s")
    return 0 if np.isfinite(ratio) and np.isfinite(slope) else 1


if __name__ == "__main__":
    raise SystemExit(main())
