"""The README's Python examples run: the rod core (Mattiasson numbers) and a scenario run."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_example_runs() -> None:
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no python example"
    code = next(b for b in blocks if "solve_static" in b)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    printed = out.getvalue()
    assert "converged" in printed
    v = float(re.search(r"tip v/L = ([0-9.]+)", printed).group(1))
    rot = float(re.search(r"tip rotation = ([0-9.]+)", printed).group(1))
    assert abs(v - 0.81061) < 1e-3 * 0.81061
    assert abs(rot - 1.43029) < 1e-3 * 1.43029


def test_readme_scenario_example_runs(tmp_path, monkeypatch) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    code = next(b for b in blocks if "load_preset" in b)
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    printed = out.getvalue()
    assert printed.startswith("converged")
    assert (tmp_path / "out" / "result.nc").is_file()
    assert (tmp_path / "out" / "summary.json").is_file()
