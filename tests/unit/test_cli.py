"""Command line: validate table and exit codes."""

from __future__ import annotations

import subprocess
import sys

from vortexfiber.cli import main


def test_validate_prints_table_and_passes(capsys) -> None:
    assert main(["validate", "rollup", "euler"]) == 0
    out = capsys.readouterr().out
    assert "roll-up" in out and "Euler" in out
    assert "0 failed" in out


def test_unknown_case_exit_code() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "vortexfiber.cli", "validate", "nonsense"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2  # bad input
    assert "unknown validation case 'nonsense'" in proc.stderr
    assert "Traceback" not in proc.stderr
