"""``vortexfiber report`` and :func:`vortexfiber.report.write_report`.

Result folders are made here from analytic fibres (isogonal helices on both cones of the paper
spindle, a fibre radius off the surface) with :func:`vortexfiber.results.build_dataset`, so the
expected numbers are known: the helix angles 53.5 and 59.3 deg and, for a "dynamic" result
that stores the paper's own velocities (eqs. 5-7) at its nodes, the paper's coefficients. One
test runs a quick scenario file end to end.
"""

from __future__ import annotations

import json
import math
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from vortexfiber.analysis import FIT_MODELS, PAPER_FITS, paper_velocity, read_measurements
from vortexfiber.cli import main
from vortexfiber.config import apply_overrides, dumps_toml, load_preset
from vortexfiber.geometry import paper_spindle
from vortexfiber.report import REPORT_NAME, resolve_report_paths, write_report
from vortexfiber.report.data import analyse, load_result
from vortexfiber.results import build_dataset, write_netcdf

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "examples" / "measurements" / "wrapping-angles-template.csv"
FIBRE_RADIUS = 0.5 * 10.556e-6  # m, the preset's viscose fibre
SECTION_IDS = ("run", "fibre", "velocity", "helix", "wrap", "measured", "scenario", "software")


def _helix(k: int, alpha: float, z_range: tuple[float, float], n: int) -> np.ndarray:
    """Isogonal helix on cone k of the paper spindle, a fibre radius off the surface."""
    sp = paper_spindle()
    beta = sp.half_angles[k]
    zk, rk = sp.section_breaks[k], sp.section_radii[k]
    r_a = rk + (z_range[0] - zk) * math.tan(beta)
    big_r0 = r_a + FIBRE_RADIUS * math.cos(beta)
    s = np.linspace(0.0, (z_range[1] - z_range[0]) / math.cos(beta), n)
    r = big_r0 + s * math.sin(beta)
    z = z_range[0] - FIBRE_RADIUS * math.sin(beta) + s * math.cos(beta)
    phi = 0.2 + math.tan(math.radians(alpha)) / math.sin(beta) * np.log(r / big_r0)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def make_result(
    folder: Path,
    *,
    dynamic: bool = False,
    omega: float = 1.2e4,
    summary: bool = True,
) -> Path:
    """A result folder like ``vortexfiber run`` writes, of an analytic wrapped fibre."""
    sp = paper_spindle()
    p = np.vstack([_helix(0, 53.5, (1.3e-3, 5.1e-3), 70), _helix(1, 59.3, (5.4e-3, 10.9e-3), 70)])
    n = p.shape[0]
    gap = np.asarray(sp.signed_distance(p)[0]) - FIBRE_RADIUS
    pos = np.stack([p * [1.0, 1.0, 0.5], p])  # two stored states, the last the one shown
    quat = np.zeros((2, n, 4))
    quat[..., 0] = 1.0
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    steps = {"times": [0.0, 1e-3]} if dynamic else {"load_factors": [0.5, 1.0]}
    ds = build_dataset(
        positions=pos,
        quaternions=quat,
        arc_length=arc,
        gap=np.stack([gap, gap]),
        status="converged",
        message="synthetic",
        scenario_toml=dumps_toml(load_preset()),
        attrs={
            "scenario_name": "synthetic-helix",
            "frame": "lab" if dynamic or not math.isfinite(omega) else "whirl",
            "omega_rad_s": float("nan") if dynamic else omega,
            "elements": n - 1,
        },
        **steps,
    )
    if dynamic:
        dim = ("time", "node")
        h_mm = 1e3 * p[:, 2]
        for comp in ("radial", "tangential", "axial"):
            v = paper_velocity(h_mm, comp)
            ds[f"velocity_{comp}"] = (dim, np.stack([v, v]), {"units": "m s-1"})
    folder.mkdir(parents=True, exist_ok=True)
    write_netcdf(ds, folder / "result.nc")
    if summary:
        data = {
            "status": "converged",
            "scenario": "synthetic-helix",
            "description": "two isogonal helices",
            "fibre": {"diameter_m": 2 * FIBRE_RADIUS},
            "versions": {"python": "3", "numpy": np.__version__},
        }
        (folder / "summary.json").write_text(json.dumps(data), encoding="utf-8")
    return folder


class _Sections(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: list[str] = []
        self.imgs: list[str] = []
        self.tags: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.add(tag)
        a = dict(attrs)
        if tag == "section":
            self.ids.append(str(a.get("id")))
        if tag == "img":
            self.imgs.append(str(a.get("src")))


@pytest.fixture(scope="module")
def whirl_report(tmp_path_factory) -> tuple[Path, str]:
    folder = make_result(tmp_path_factory.mktemp("whirl") / "out")
    path = write_report(folder, measured=TEMPLATE)
    return path, path.read_text(encoding="utf-8")


def test_report_has_every_section(whirl_report) -> None:
    path, text = whirl_report
    assert path.name == REPORT_NAME and path.parent.name == "out"
    parser = _Sections()
    parser.feed(text)
    assert parser.ids == list(SECTION_IDS)
    # Four figures, all embedded PNGs: trajectory, velocity, helix, measured angles.
    assert len(parser.imgs) == 4
    assert all(src.startswith("data:image/png;base64,") for src in parser.imgs)
    # Self-contained: no scripts, no style sheets or frames, nothing fetched from anywhere.
    assert not parser.tags & {"script", "link", "iframe", "object", "embed"}
    assert 'src="http' not in text and "url(" not in text
    # The paper's numbers next to the run's.
    for ref in ("53.5", "59.3", "223.93", "1023.89", "6121.98", "7.25", "257.32"):
        assert ref in text, ref
    assert "name = &quot;mvs-viscose-19.4tex&quot;" in text  # the stored scenario, escaped
    assert "vortexfiber 0.1.0" in text
    assert "Omega = 12000 rad/s" in text  # the whirl velocity, derived
    assert "NOT DATA FROM THE PAPER" in text  # the template's own warning
    assert "B6" in text and "bobbin means" in text


def test_report_numbers_of_the_analytic_fibre(tmp_path) -> None:
    data = load_result(make_result(tmp_path / "r"))
    an = analyse(data, read_measurements(TEMPLATE))
    fits = [s.fit for s in an.helix.sections]
    assert fits[0] is not None and fits[1] is not None
    assert fits[0].angle_deg == pytest.approx(53.5, abs=1e-6)
    assert fits[1].angle_deg == pytest.approx(59.3, abs=1e-6)
    # Whirl: v_T = Omega r; in a steady whirl radial and axial velocities are zero.
    assert an.velocity is not None
    r = np.hypot(an.positions[:, 0], an.positions[:, 1])
    np.testing.assert_allclose(an.velocity.tangential, 1.2e4 * r, rtol=1e-12)
    assert an.fits is not None and "nothing to fit" in an.fits.get("axial", 0).message
    # Six references (wrap angle, angle to the axis, paper; two cones), each tested twice.
    assert len(an.comparisons) == 6
    labels = [c.reference_label for c, _ in an.comparisons]
    assert "paper, cone 2 (sec. 3.3)" in labels
    c, cb = an.comparisons[labels.index("paper, cone 2 (sec. 3.3)")]
    assert c.simulated_deg == 59.3 and cb is not None and cb.df == 5


def test_dynamic_result_with_the_papers_velocities(tmp_path) -> None:
    folder = make_result(tmp_path / "dyn", dynamic=True)
    an = analyse(load_result(folder))
    assert an.velocity is not None and "stored velocity components" in an.velocity.source
    assert an.fits is not None
    for key, law in PAPER_FITS.items():
        f = an.fits.get(*key)
        if law.model is None:
            assert f.fit is None
            continue
        assert f.fit is not None, f.message
        true = np.array([law.params[p] for p in FIT_MODELS[law.model].params])
        np.testing.assert_allclose(f.fit.params, true, rtol=1e-5)
    # The command line writes its page.
    out = tmp_path / "pages" / "dyn.html"
    assert main(["report", str(folder), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "stored velocity components (last stored time)" in text
    assert "No measurements given" in text


def test_result_without_velocity_or_summary(tmp_path, capsys) -> None:
    folder = make_result(tmp_path / "lab", omega=float("nan"), summary=False)
    assert main(["report", str(folder)]) == 0
    assert "report: " in capsys.readouterr().out
    text = (folder / REPORT_NAME).read_text(encoding="utf-8")
    assert "No fibre velocity in this result" in text and "laboratory frame" in text
    assert "no summary.json" in text


def test_resolve_report_paths(tmp_path) -> None:
    folder = make_result(tmp_path / "res", summary=False)
    assert resolve_report_paths(folder) == (folder, folder / REPORT_NAME, False)
    assert resolve_report_paths(folder, tmp_path / "a.html")[1] == tmp_path / "a.html"
    assert resolve_report_paths(folder, tmp_path / "d")[1] == tmp_path / "d" / REPORT_NAME
    toml = tmp_path / "s.toml"
    toml.write_text("", encoding="utf-8")
    assert resolve_report_paths(toml, tmp_path / "o") == (
        tmp_path / "o",
        tmp_path / "o" / REPORT_NAME,
        True,
    )


BAD = [
    pytest.param(["missing-folder"], ["does not exist", "vortexfiber run -o OUT"], id="no-folder"),
    pytest.param(["{empty}"], ["holds no result.nc"], id="not-a-result"),
    pytest.param(["{result}/summary.json"], ["is a file, not a result folder"], id="a-file"),
    pytest.param(["missing.toml"], ["scenario file", "does not exist"], id="no-scenario"),
    pytest.param(["{broken}"], ["broken.toml", "invalid TOML", "line 1"], id="broken-toml"),
    pytest.param(["{result}", "--measured", "{csv}"], ["angles.csv, line 2",
                 "column 'angle_deg'"], id="bad-csv"),
    pytest.param(["{result}", "--measured", "nope.csv"], ["measurement file nope.csv"],
                 id="no-csv"),
]  # fmt: skip


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory) -> dict[str, str]:
    base = tmp_path_factory.mktemp("bad")
    (base / "empty").mkdir()
    (base / "broken.toml").write_text("name = = 3\n", encoding="utf-8")
    (base / "angles.csv").write_text("bobbin,angle_deg\nA,steep\n", encoding="utf-8")
    result = make_result(base / "result")
    return {
        "empty": str(base / "empty"),
        "broken": str(base / "broken.toml"),
        "csv": str(base / "angles.csv"),
        "result": str(result),
    }


@pytest.mark.parametrize(("args", "words"), BAD)
def test_bad_input_exit_2(capsys, bad_inputs, args, words, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["report", *(a.format(**bad_inputs) for a in args), "-o", str(tmp_path / "r.html")]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("vortexfiber: error: ") and "Traceback" not in err
    for w in words:
        assert w in err
    assert not (tmp_path / "r.html").exists()


def test_scenario_file_is_run_first(tmp_path, monkeypatch) -> None:
    # The solve itself is tested elsewhere (tests/examples, and the browser test runs one for
    # real); here the run is replaced by one that writes the analytic fibre's result.
    import vortexfiber.run as vf_run

    seen: list[object] = []

    def fake_run(scenario, out, **kwargs):
        seen.append(scenario)
        make_result(Path(out))

    monkeypatch.setattr(vf_run, "run", fake_run)
    toml = tmp_path / "quick.toml"
    toml.write_text(dumps_toml(apply_overrides(load_preset(), ["mesh.elements=10"])), "utf-8")
    out = tmp_path / "run"
    assert main(["report", str(toml), "-o", str(out), "--measured", str(TEMPLATE)]) == 0
    assert [s.mesh.elements for s in seen] == [10]  # the file's scenario, run into OUT
    assert (out / "result.nc").is_file()
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    assert text.count("data:image/png;base64,") == 4
