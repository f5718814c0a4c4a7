"""Static solver benchmarks (issue: rod core). Run: ``make bench`` or
``.venv/bin/python benchmarks/bench_statics.py [--quick]``.

1. Mattiasson cantilever P L^2/EI = 10, 50 elements, tip error <= 1e-3: vortexfiber's
   stepwise Newton against PyElastica 1.0's damped dynamic relaxation (the peer, set up fairly
   in ``benchmarks/peers/pyelastica_cantilever.py``), in the same run. Imports and JIT warm-up
   are excluded on both sides. Reports the wall-time ratio.
2. The same problem at fibre slenderness L/d = 3600 (a 38 mm x 10.56 um viscose fibre with
   its own E and G): our time should not grow with slenderness.
3. Cost against the number of elements, 50 to 1600: growth exponent of wall time.

Wall times are medians of repeated runs; only ratios measured in one run are meaningful on a
shared machine.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import vortexfiber as vf
from vortexfiber.validation.cases import MATTIASSON

REF_V, REF_U, REF_T = MATTIASSON[10]


def _ours(n_elements: int, slenderness: float | None = None) -> tuple[float, float, int]:
    """(wall time s, max relative tip error, Newton iterations) of one static solve."""
    if slenderness is None:
        length, ei = 1.0, 1.0
        section = vf.Section(EA=1e7, GA=1e7, EI=ei, GJ=ei)
    else:
        # a real fibre: circular section, E = 9.9 GPa, G = E (the peer's convention)
        length = 0.038
        d = length / slenderness
        section = vf.Section.circular(diameter=d, E=9.9e9, G=9.9e9)
        ei = section.bending[0]
    load = 10.0 * ei / length**2
    nodes = np.linspace([0.0, 0.0, 0.0], [length, 0.0, 0.0], n_elements + 1)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0).add_force(-1, [0.0, load, 0.0])
    t0 = time.perf_counter()
    sol = vf.solve_static(model)
    wall = time.perf_counter() - t0
    tip = sol.positions[-1, -1]
    err = max(abs(tip[1] / length - REF_V) / REF_V, abs(1 - tip[0] / length - REF_U) / REF_U)
    return wall, err, sol.iterations


def _median(fn, repeat: int) -> tuple[float, float, int]:
    runs = [fn() for _ in range(repeat)]
    return statistics.median(r[0] for r in runs), runs[-1][1], runs[-1][2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, no peer at L/d=3600")
    ap.add_argument("--no-peer", action="store_true", help="skip PyElastica")
    args = ap.parse_args()
    repeat = 3 if args.quick else 7
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    _ours(10)  # JIT warm-up (cached compilation is loaded here)

    print("\n1. Mattiasson P L^2/EI = 10, 50 elements")
    t_ours, e_ours, it = _median(lambda: _ours(50), repeat)
    print(
        f"   vortexfiber : {t_ours * 1e3:8.2f} ms, tip error {e_ours:.1e}, {it} Newton iterations"
    )
    peer = None
    if not args.no_peer:
        try:
            from peers.pyelastica_cantilever import solve_pyelastica_cantilever
        except ImportError as exc:  # pragma: no cover - optional peer
            print(f"   PyElastica not available ({exc}); install the 'bench' extra")
        else:
            peer = solve_pyelastica_cantilever(n_elements=50, slenderness=250.0, tol=1e-3)
            print(
                f"   PyElastica  : {peer['wall_time_s'] * 1e3:8.2f} ms, {peer['steps']} steps, "
                f"tip error v {peer['error_v']:.1e} u {peer['error_u']:.1e}, "
                f"converged={peer['converged']}"
            )
            print(f"   ratio PyElastica / vortexfiber = {peer['wall_time_s'] / t_ours:.0f}x")

    print("\n2. slenderness (50 elements)")
    t_250, _, _ = _median(lambda: _ours(50, 250.0), repeat)
    t_3600, e3600, it3600 = _median(lambda: _ours(50, 3600.0), repeat)
    print(f"   vortexfiber L/d=250 : {t_250 * 1e3:8.2f} ms")
    print(f"   vortexfiber L/d=3600: {t_3600 * 1e3:8.2f} ms (error {e3600:.1e}, {it3600} its)")
    print(f"   time ratio 3600/250 = {t_3600 / t_250:.2f}")
    if peer is not None and not args.quick:
        p3600 = solve_pyelastica_cantilever(n_elements=50, slenderness=3600.0, tol=1e-3)
        print(
            f"   PyElastica L/d=3600 : {p3600['wall_time_s']:8.2f} s, {p3600['steps']} steps, "
            f"converged={p3600['converged']}"
        )

    print("\n3. cost against elements")
    ns = [50, 100, 200, 400, 800, 1600]
    times = []
    for n in ns:
        t, e, it = _median(lambda n=n: _ours(n), max(3, repeat // 2))
        times.append(t)
        print(f"   n={n:5d}: {t * 1e3:9.2f} ms, error {e:.1e}, {it} iterations")
    slope = np.polyfit(np.log(ns), np.log(times), 1)[0]
    print(f"   growth exponent (time ~ n^p): p = {slope:.2f}")
    return 0 if math.isfinite(slope) else 1


if __name__ == "__main__":
    raise SystemExit(main())
