"""Benchmark of ``vortexfiber measure`` (issue 15): one 2048 x 1536 yarn image, target < 2 s.

Run: ``.venv/bin/python benchmarks/bench_measure.py [--repeat N]``.

A synthetic yarn (:func:`vortexfiber.measure.render_yarn`, diameter 800 px, the axis at 12 deg,
wrappers at 55 deg, Z, noise 0.05 and blur 1.5 px) is measured with the default settings;
the image is made once, outside the timing. Reported: the median wall time of
:func:`vortexfiber.measure.measure_image` (finding the yarn, structure tensor, mixture, tiles)
and of writing the outputs (CSV, summary.json, overlay.png), and the angle found. Wall times
on a shared machine vary; the median of a few repeats is quoted.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time

from vortexfiber.measure import MeasureSettings, YarnSpec, measure_image, render_yarn, write_outputs

TARGET_S = 2.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed repeats (default 3)")
    args = ap.parse_args(argv)
    spec = YarnSpec(shape=(1536, 2048), diameter_px=800.0, axis_angle_deg=12.0,
                    wrap_angle_deg=55.0, fibre_width_px=8.0, seed=1)  # fmt: skip
    img = render_yarn(spec)
    st = MeasureSettings()
    measure_image(img, st)  # warm-up (imports, caches)
    times, res = [], None
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        res = measure_image(img, st, name="bench.png")
        times.append(time.perf_counter() - t0)
    assert res is not None
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_outputs([img], [res], d)
        t_write = time.perf_counter() - t0
    t = statistics.median(times)
    print(f"image {spec.shape[1]} x {spec.shape[0]} px, yarn diameter {spec.diameter_px:.0f} px")
    print(
        f"measure_image: median {t:.2f} s over {len(times)} runs "
        f"({', '.join(f'{x:.2f}' for x in times)}); target < {TARGET_S:.0f} s: "
        f"{'met' if t < TARGET_S else 'MISSED'}"
    )
    print(f"writing measurements.csv, summary.json, overlay.png: {t_write:.2f} s")
    print(
        f"wrapper angle {res.wrapper_angle_deg:.2f} deg (true {spec.wrap_angle_deg:.2f}), "
        f"{res.handedness}, diameter {res.diameter_px:.1f} px (true {spec.diameter_px:.0f}), "
        f"{len(res.readings)} readings"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
