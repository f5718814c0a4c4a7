"""The ``measure`` command (registered by vortexfiber.cli).

::

    vortexfiber measure IMAGE [IMAGE ...] -o OUT [--pixel-size UM] [--yarn-axis auto|DEG]
                        [--sigma LEN] [--rho LEN] [--polarity auto|bright|dark] [--yarn LABEL]
    vortexfiber measure --render RUN -o OUT [--render-angle wrap|helix] [...]

Bad input raises :class:`~vortexfiber.errors.InputError` (exit code 2, one line).
"""

from __future__ import annotations

import argparse
from typing import Any

from vortexfiber.errors import InputError

__all__ = ["add_commands"]


def _settings(args: argparse.Namespace) -> Any:
    from .pipeline import MeasureSettings, parse_length, parse_yarn_axis

    ps: float | None = None
    if args.pixel_size is not None:
        try:
            ps = float(args.pixel_size)
        except ValueError:
            ps = float("nan")
        if not (ps > 0 and ps < float("inf")):
            raise InputError(
                f"--pixel-size must be a positive number of um per pixel, e.g. 0.8; got "
                f"{args.pixel_size!r}"
            )
    return MeasureSettings(
        sigma=parse_length(args.sigma, "--sigma"),
        rho=parse_length(args.rho, "--rho"),
        pixel_size_um=ps,
        yarn_axis_deg=parse_yarn_axis(args.yarn_axis),
        polarity=args.polarity,
    )


def _cmd_measure(args: argparse.Namespace) -> int:
    from .outputs import measure_files, render_run

    if args.render is not None and args.images:
        raise InputError("give images or --render RUN, not both")
    if args.render is None and not args.images:
        raise InputError("give at least one image (PNG, JPEG or TIFF), or --render RUN")
    if args.polarity not in ("auto", "bright", "dark"):
        raise InputError(f"--polarity must be auto, bright or dark; got {args.polarity!r}")
    st = _settings(args)
    if args.render is not None:
        outs = render_run(args.render, args.out, st, angle=args.render_angle)
    else:
        outs = measure_files(args.images, args.out, st, yarn=args.yarn)
    d = outs.data
    lo, hi = d["wrapper_angle_ci_deg"]
    ci = f" [{lo:.2f}, {hi:.2f}]" if lo is not None and hi is not None else ""
    diam = (
        f"{d['yarn_diameter_um']:.1f} um"
        if d.get("yarn_diameter_um") is not None
        else f"{d['yarn_diameter_px']:.1f} px"
    )
    print(
        f"wrapper angle {d['wrapper_angle_deg']:.2f} deg{ci} ({d['handedness']}), core "
        f"{d['core_angle_deg']:.1f} deg, yarn diameter {diam}, {d['n_readings']} readings from "
        f"{d['n_images']} image(s)"
    )
    if "render" in d:
        r = d["render"]
        print(
            f"run's {r['angle']} angle {r['run_angle_deg']:.2f} deg ({r['run_handedness']}): "
            f"measured - run = {r['measured_minus_run_deg']:+.2f} deg"
        )
    print(f"files in {outs.folder}: {', '.join(d['files'])}")
    return 0


def add_commands(sub: Any) -> None:
    """Add ``measure`` to the subcommands of ``vortexfiber``."""
    m = sub.add_parser(
        "measure",
        help="measure wrapper angles, handedness and diameter on yarn images",
        description="Find the yarn in each image, measure the local fibre orientation by a "
        "structure tensor, correct it for the cylinder's projection, separate wrapper from "
        "core fibres and write OUT/measurements.csv (for 'vortexfiber report --measured'), "
        "OUT/summary.json and OUT/overlay.png (docs/measure.md). With --render RUN, render "
        "the yarn a run's wrapper helix would make and measure it back.",
    )
    m.add_argument("images", nargs="*", metavar="IMAGE", help="PNG, JPEG or TIFF images")
    m.add_argument(
        "-o",
        "--out",
        default="out-measure",
        metavar="OUT",
        help="output folder (default: ./out-measure)",
    )
    m.add_argument(
        "--pixel-size",
        default=None,
        metavar="UM",
        help="pixel size in um (lengths in um; without it in px)",
    )
    m.add_argument(
        "--yarn-axis",
        default="auto",
        metavar="auto|DEG",
        help="direction of the yarn axis, deg counter-clockwise from the image's x axis "
        "(default: auto, found)",
    )
    m.add_argument(
        "--sigma",
        default="1px",
        metavar="LEN",
        help="derivative scale of the structure tensor, e.g. 1px or 0.8um (default 1px)",
    )
    m.add_argument(
        "--rho",
        default="2px",
        metavar="LEN",
        help="integration scale of the structure tensor (default 2px)",
    )
    m.add_argument(
        "--polarity",
        default="auto",
        metavar="auto|bright|dark",
        help="yarn lighter (reflected light) or darker (transmitted) than the ground",
    )
    m.add_argument("--yarn", default="", metavar="LABEL", help="yarn label for the CSV")
    m.add_argument(
        "--render",
        default=None,
        metavar="RUN",
        help="render the yarn of a run folder's wrapper helix and measure it back",
    )
    m.add_argument(
        "--render-angle",
        default="wrap",
        choices=("wrap", "helix"),
        help="the run's angle to render: wrap (to the cone generatrix, default) or helix "
        "(to the spindle axis)",
    )
    m.set_defaults(func=_cmd_measure)
