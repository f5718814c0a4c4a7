"""Sweep throughput: cases per minute of examples/sweeps/quick.toml (four quick cases).

Runs the sweep with the local process pool at 1 and 2 workers and on a dask.distributed
LocalCluster of 2 worker processes, each into a fresh folder, and prints cases per minute and
the dask overhead against the 2-worker pool (cluster start-up included: what a user of
``--dask local`` waits for).

    .venv/bin/python benchmarks/bench_sweep.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from vortexfiber.sweep import load_sweep, run_sweep

QUICK = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "quick.toml"


def _time(label: str, **kwargs: object) -> float:
    spec = load_sweep(QUICK)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_sweep(spec, Path(tmp) / "out", plots=False, echo=None, **kwargs)  # type: ignore[arg-type]
        wall = time.perf_counter() - t0
    n = len(res.outcome.done)
    assert n == len(res.cases), res.outcome.line()
    print(f"{label:<28} {n} cases in {wall:6.1f} s  {60.0 * n / wall:5.1f} cases/min")
    return wall


def main() -> None:
    t1 = _time("pool, 1 worker", workers=1)
    t2 = _time("pool, 2 workers", workers=2)
    td = _time("dask LocalCluster, 2 workers", dask="local", workers=2)
    print(f"speed-up 2 workers / 1 worker: {t1 / t2:.2f}x")
    print(f"dask overhead against the 2-worker pool: {td - t2:+.1f} s ({td / t2 - 1:+.0%})")


if __name__ == "__main__":
    main()
