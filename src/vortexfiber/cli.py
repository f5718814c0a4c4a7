"""Command line: ``vortexfiber validate`` (and, as they land, run, presets, report, sweep).

Errors that a user can cause print one message and exit with code 2 (bad input) or 1 (a solve
that failed); no traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from vortexfiber import __version__
from vortexfiber.errors import VortexfiberError


def _cmd_validate(args: argparse.Namespace) -> int:
    from vortexfiber.validation import CASES, run_validation

    names = args.case or list(CASES)
    for n in names:
        if n not in CASES:
            raise VortexfiberError(f"unknown case {n!r}; allowed: {', '.join(CASES)}")
    t0 = time.perf_counter()
    rows = run_validation(names)
    w_case = max(len(r.case) for r in rows)
    w_q = max(len(r.quantity) for r in rows)
    head = (
        f"{'case':<{w_case}}  {'quantity':<{w_q}}  {'reference':>11}  {'computed':>11}  "
        f"{'error':>9}  {'tol':>7}  result"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        kind = "rel" if r.relative else "abs"
        print(
            f"{r.case:<{w_case}}  {r.quantity:<{w_q}}  {r.reference:11.5f}  {r.computed:11.5f}  "
            f"{r.error:9.2e}  {r.tolerance:7.0e}  {'pass' if r.passed else 'FAIL'} ({kind})"
        )
    failed = [r for r in rows if not r.passed]
    print(
        f"\n{len(rows) - len(failed)} passed, {len(failed)} failed "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vortexfiber",
        description="Free-end fibres as elastic thin rods in jet vortex spinning airflow.",
    )
    p.add_argument("--version", action="version", version=f"vortexfiber {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    v = sub.add_parser("validate", help="run the published benchmark cases and print a table")
    v.add_argument("case", nargs="*", help="cases to run (default: all)")
    v.set_defaults(func=_cmd_validate)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except VortexfiberError as exc:
        print(f"vortexfiber: error: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 1)
    except KeyboardInterrupt:
        print("vortexfiber: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
