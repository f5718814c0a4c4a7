"""Scenario benchmark: the default scenario's static solve (steady whirl of the wrapped fibre)
at 100, 200, 400 and 800 elements; wall time and growth exponent.

Run: ``.venv/bin/python benchmarks/bench_scenario.py [--elements 100 200 400 800]``. The
pseudo-step count varies a little with the mesh, so the time per Newton iteration is reported
too (the cost the O(n) claim is about).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from vortexfiber.config import apply_overrides, load_preset
from vortexfiber.scenario import solve_scenario


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=[100, 200, 400, 800])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, python {platform.python_version()}")
    times, per_it = [], []
    for n in args.elements:
        s = apply_overrides(load_preset(), [f"mesh.elements={n}"])
        t0 = time.perf_counter()
        run = solve_scenario(s)
        wall = time.perf_counter() - t0
        its = sum(h.iterations for h in run.solution.history)
        times.append(wall)
        per_it.append(wall / its)
        print(
            f"n={n:5d}: {wall:7.1f} s, {len(run.solution.history)} pseudo steps, {its} Newton "
            f"iterations ({wall / its * 1e3:.2f} ms each), wrap angle cone 1 "
            f"{run.wrap.wrap_angle_deg[0]:.2f} deg, whirl {run.omega:.0f} rad/s"
        )
    if len(times) > 1:
        p_total = np.polyfit(np.log(args.elements), np.log(times), 1)[0]
        p_iter = np.polyfit(np.log(args.elements), np.log(per_it), 1)[0]
        print(
            f"growth exponent: total time n^{p_total:.2f}, time per Newton iteration n^{p_iter:.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
