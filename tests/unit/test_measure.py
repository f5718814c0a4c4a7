"""``vortexfiber measure``: wrap angles, handedness and diameter measured on yarn images.

References: closed forms (a sinusoidal grating has the orientation it was drawn at; a helix on a
cylinder appears at ``tan(beta) = tan(alpha) sqrt(1 - (x/R)^2)``; the von Mises mean
resultant ``I1(k)/I0(k)``), samples from a known von Mises mixture, and synthetic yarn images
rendered with a known wrapper angle, handedness and diameter (docs/measure.md states the noise
and blur levels: noise 0.05 of full scale, Gaussian blur 1.5 px, fibres 6 px, D = 300 px).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import special, stats

from vortexfiber.analysis import read_measurements, wrap_metrics
from vortexfiber.cli import main
from vortexfiber.config import dumps_toml, load_preset
from vortexfiber.errors import InputError
from vortexfiber.geometry import paper_spindle
from vortexfiber.measure import (
    CSV_MARK,
    MeasureSettings,
    YarnSpec,
    find_yarn,
    fit_axial_mixture,
    measure_files,
    measure_image,
    parse_length,
    read_image,
    render_yarn,
    run_wrap_angle,
    structure_tensor_orientation,
    write_image,
)
from vortexfiber.measure.mixture import kappa_from_rbar
from vortexfiber.results import build_dataset, write_netcdf

FIBRE_RADIUS = 0.5 * 10.556e-6  # m, the preset's viscose fibre


def grating(theta_deg: float, period: float, shape=(160, 160), phase: float = 0.3) -> np.ndarray:
    """Lines at theta (counter-clockwise from x, y up): a sinusoid across them."""
    rows, cols = shape
    x = np.arange(cols)[None, :] - cols / 2
    y = -(np.arange(rows)[:, None] - rows / 2)
    th = math.radians(theta_deg)
    across = -x * math.sin(th) + y * math.cos(th)
    return 0.5 + 0.4 * np.cos(2 * math.pi * across / period + phase)


def centre_angle(img: np.ndarray, sigma: float = 1.0, rho: float = 4.0) -> tuple[float, float]:
    f = structure_tensor_orientation(img, sigma, rho)
    c = slice(30, -30)
    z = np.mean(f.doubled[c, c])
    return 0.5 * math.degrees(np.angle(z)), float(np.mean(f.coherence[c, c]))


# ------------------------------------------------------------------------- structure tensor


@pytest.mark.parametrize("theta", [-80.0, -45.0, -12.5, 0.0, 7.0, 33.0, 60.0, 89.0])
def test_grating_orientation_and_coherence(theta) -> None:
    got, coh = centre_angle(grating(theta, 8.0))
    assert abs(math.remainder(got - theta, 180.0)) < 0.05
    assert coh > 0.99


def test_isotropic_noise_has_no_preferred_orientation() -> None:
    rng = np.random.default_rng(3)
    f = structure_tensor_orientation(rng.normal(size=(400, 400)), 1.0, 2.0)
    a = f.angle_deg[20:-20:6, 20:-20:6].ravel()  # about uncorrelated samples
    counts, _ = np.histogram(a, bins=18, range=(-90, 90))
    chi2 = stats.chisquare(counts)
    assert chi2.pvalue > 1e-3  # flat histogram
    assert float(np.mean(f.coherence)) < 0.5


def test_gaussian_derivatives_beat_sobel_off_axis() -> None:
    """At a fine scale the Sobel tensor (scikit-image) is biased; the Gaussian one is not."""
    from skimage.feature import structure_tensor

    img = grating(22.5, 4.0)
    ours, _ = centre_angle(img, 1.0, 4.0)
    arr = structure_tensor(img, sigma=4.0, order="rc")  # (J_rr, J_rc, J_cc) of Sobel gradients
    j_rr, j_rc, j_cc = (np.mean(a[30:-30, 30:-30]) for a in arr)
    # x = col, y = -row: J_xx = J_cc, J_yy = J_rr, J_xy = -J_rc
    sob = 0.5 * math.degrees(math.atan2(-2 * -j_rc, -(j_cc - j_rr)))
    assert abs(ours - 22.5) < 0.05
    assert abs(ours - 22.5) < abs(math.remainder(sob - 22.5, 180.0))


# ------------------------------------------------------------------------------- mixture


@pytest.mark.parametrize("rbar", [0.05, 0.3, 0.6, 0.9, 0.99, 0.9995])
def test_kappa_inverts_the_mean_resultant(rbar) -> None:
    k = kappa_from_rbar(rbar)
    assert float(special.i1e(k) / special.i0e(k)) == pytest.approx(rbar, rel=1e-6)


def test_mixture_recovers_known_components() -> None:
    rng = np.random.default_rng(7)
    n_c, n_w, n_u = 6000, 9000, 1500
    psi = np.concatenate(
        [
            stats.vonmises.rvs(300.0, loc=math.radians(8.0), size=n_c, random_state=rng),
            stats.vonmises.rvs(150.0, loc=math.radians(-110.0), size=n_w, random_state=rng),
            rng.uniform(-math.pi, math.pi, n_u),
        ]
    )
    m = fit_axial_mixture(psi, np.ones_like(psi))
    assert m.converged
    assert math.degrees(m.mu_core) == pytest.approx(8.0, abs=0.2)
    assert math.degrees(m.mu_wrap) == pytest.approx(-110.0, abs=0.2)
    assert m.wrap_angle_deg == pytest.approx(-55.0, abs=0.1)
    assert m.kappa_wrap == pytest.approx(150.0, rel=0.1)
    assert m.weight_wrap == pytest.approx(n_w / (n_c + n_w + n_u), abs=0.02)
    assert m.weight_uniform == pytest.approx(n_u / (n_c + n_w + n_u), abs=0.02)


# ----------------------------------------------------------------------------- projection


def test_projection_formula_on_a_rendered_helix() -> None:
    """Uncorrected orientation across the yarn follows tan(b) = tan(a) sqrt(1 - (x/R)^2)."""
    spec = YarnSpec(wrap_angle_deg=50.0, wrapper_coverage=1.0, noise=0.0, hairs=0,
                    light_gradient=0.0, shading=0.0, blur_px=0.7, shape=(500, 700))  # fmt: skip
    img = render_yarn(spec)
    f = structure_tensor_orientation(img, 1.0, 2.0)
    rows, cols = img.shape
    t = -(np.arange(rows)[:, None] - 0.5 * (rows - 1)) + np.zeros((1, cols))
    r = spec.radius_px
    for rel in (0.0, 0.3, 0.5, 0.7):
        band = (np.abs(t / r - rel) < 0.03) & (np.arange(cols)[None, :] > 30)
        band &= np.arange(cols)[None, :] < cols - 30
        beta = 0.5 * math.degrees(np.angle(np.mean(f.doubled[band])))
        expected = -math.degrees(math.atan(math.tan(math.radians(50.0)) * math.sqrt(1 - rel**2)))
        assert beta == pytest.approx(expected, abs=0.3), rel


# ----------------------------------------------------------------------------- yarn finder


@pytest.mark.parametrize(("axis", "offset"), [(0.0, 0.0), (18.0, -30.0), (-30.0, 25.0)])
def test_find_yarn_axis_and_diameter(axis, offset) -> None:
    spec = YarnSpec(axis_angle_deg=axis, offset_px=offset, diameter_px=260.0, seed=5)
    g = find_yarn(render_yarn(spec))
    assert g.axis_angle_deg == pytest.approx(axis, abs=0.2)
    assert g.diameter_px == pytest.approx(260.0, rel=0.01)
    # the found centre lies on the true axis: its distance from it is the offset's error
    cx, cy = 0.5 * (spec.shape[1] - 1), -0.5 * (spec.shape[0] - 1)
    n = np.array([-math.sin(math.radians(axis)), math.cos(math.radians(axis))])
    assert float((np.array(g.centre) - [cx, cy]) @ n) == pytest.approx(offset, abs=1.5)
    assert g.polarity == "bright"


def test_dark_yarn_on_a_bright_ground() -> None:
    spec = YarnSpec(wrap_angle_deg=40.0, handedness="S", seed=9)
    img = 1.0 - render_yarn(spec)
    m = measure_image(img)
    assert m.yarn.polarity == "dark"
    assert m.handedness == "S"
    assert m.wrapper_angle_deg == pytest.approx(40.0, abs=1.0)


# ----------------------------------------------------------------------------- acceptance


@pytest.mark.parametrize(
    ("alpha", "hand", "axis"),
    [(20.0, "Z", 12.0), (20.0, "S", -25.0), (35.0, "S", 5.0), (45.0, "Z", -8.0),
     (55.0, "S", 30.0), (62.0, "Z", 20.0), (70.0, "Z", -30.0), (70.0, "S", 0.0)],
)  # fmt: skip
def test_wrapper_angle_handedness_and_diameter(alpha, hand, axis) -> None:
    spec = YarnSpec(wrap_angle_deg=alpha, handedness=hand, axis_angle_deg=axis,
                    seed=int(alpha) + len(hand) + int(abs(axis)), shape=(480, 640))  # fmt: skip
    assert spec.noise == 0.05 and spec.blur_px == 1.5  # the documented levels
    m = measure_image(render_yarn(spec), MeasureSettings(pixel_size_um=0.5))
    assert abs(m.wrapper_angle_deg - alpha) < 1.0
    assert m.handedness == hand
    assert m.diameter_px == pytest.approx(spec.diameter_px, rel=0.03)
    assert m.diameter_um == pytest.approx(0.5 * spec.diameter_px, rel=0.03)
    assert m.core_angle_deg < 10.0  # the core (4 deg) is told apart from the wrappers
    assert len(m.readings) >= 4
    assert m.ci_low <= m.wrapper_angle_deg <= m.ci_high


def test_turning_the_axis_leaves_the_result_unchanged() -> None:
    got = []
    for axis in (0.0, 15.0, 30.0, -30.0):
        spec = YarnSpec(wrap_angle_deg=48.0, handedness="Z", axis_angle_deg=axis, seed=11,
                        shape=(480, 640))  # fmt: skip
        m = measure_image(render_yarn(spec))
        assert m.handedness == "Z"
        got.append(m.wrapper_angle_deg)
    assert max(got) - min(got) < 1.0
    assert all(abs(g - 48.0) < 1.0 for g in got)


def test_given_axis_is_used() -> None:
    spec = YarnSpec(wrap_angle_deg=30.0, axis_angle_deg=15.0, seed=2)
    m = measure_image(render_yarn(spec), MeasureSettings(yarn_axis_deg=15.0))
    assert m.yarn.axis_angle_deg == pytest.approx(15.0, abs=1e-9)
    assert abs(m.wrapper_angle_deg - 30.0) < 1.0


# --------------------------------------------------------------------------- settings


def test_lengths_in_px_and_um() -> None:
    assert parse_length("1.5").pixels(None) == 1.5
    assert parse_length("3um").pixels(0.5) == 6.0
    assert parse_length("2 µm").pixels(0.25) == 8.0
    with pytest.raises(InputError, match="pixel size"):
        MeasureSettings(sigma="2um")
    for bad in ("0", "-1px", "3mm", "x"):
        with pytest.raises(InputError, match="positive length"):
            parse_length(bad)
    st = MeasureSettings(sigma="0.5um", rho="1um", pixel_size_um=0.5)
    assert st.as_dict()["sigma_px"] == 1.0 and st.as_dict()["rho_px"] == 2.0


# --------------------------------------------------------------------- files and the CLI


@pytest.fixture(scope="module")
def images(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("img")
    spec = YarnSpec(wrap_angle_deg=52.0, handedness="S", axis_angle_deg=-12.0, seed=4,
                    shape=(400, 640))  # fmt: skip
    g = render_yarn(spec)
    out = {
        "png8": write_image(d / "a.png", g),
        "tif16": write_image(d / "b.tif", g, bits=16),
        "jpg": write_image(d / "c.jpg", g),
    }
    import imageio.v3 as iio

    rgb = np.rint(np.stack([g * 0.9, g, 0.8 * g], axis=-1) * 255).astype(np.uint8)
    iio.imwrite(d / "d.png", rgb)
    out["rgb"] = d / "d.png"
    rng = np.random.default_rng(0)
    out["noise"] = write_image(d / "noise.png", np.clip(0.5 + 0.1 * rng.normal(size=(300, 400)),
                                                         0, 1))  # fmt: skip
    y, x = np.mgrid[0:300, 0:400]
    out["ramp"] = write_image(d / "ramp.png", x / 400.0)
    out["disc"] = write_image(d / "disc.png", 0.1 + 0.8 * (((x - 200) ** 2 + (y - 150) ** 2)
                                                          < 60**2))  # fmt: skip
    out["blank"] = write_image(d / "blank.png", np.full((300, 400), 0.4))
    (d / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00garbage" * 20)
    out["corrupt"] = d / "corrupt.png"
    (d / "e.bmp").write_bytes(b"BM" + b"\x00" * 60)
    out["bmp"] = d / "e.bmp"
    return out


def test_read_image_formats(images) -> None:
    a = read_image(images["png8"])
    b = read_image(images["tif16"])
    c = read_image(images["rgb"])
    assert a.shape == b.shape == c.shape == (400, 640)
    assert float(np.max(np.abs(a - b))) <= 0.5 / 255 + 1e-9  # 8 vs 16 bit of the same image
    assert 0.0 <= c.min() and c.max() <= 1.0
    j = read_image(images["jpg"])
    assert float(np.corrcoef(j.ravel(), a.ravel())[0, 1]) > 0.95  # lossy, but the same picture


def test_measure_cli_writes_the_report_csv(images, tmp_path, capsys) -> None:
    out = tmp_path / "m"
    paths = [str(images[k]) for k in ("tif16", "rgb")]
    rc = main(["measure", *paths, "-o", str(out), "--pixel-size", "0.8", "--yarn", "19.4 tex"])
    assert rc == 0
    assert "wrapper angle" in capsys.readouterr().out
    data = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert abs(data["wrapper_angle_deg"] - 52.0) < 1.0
    lo, hi = data["wrapper_angle_ci_deg"]
    assert lo <= data["wrapper_angle_deg"] <= hi
    assert data["handedness"] == "S"
    assert data["yarn_diameter_um"] == pytest.approx(0.8 * 300.0, rel=0.03)
    assert data["core_angle_deg"] < 10.0
    assert data["n_images"] == 2 and len(data["images"]) == 2
    m = read_measurements(out / "measurements.csv")
    assert m.n == data["n_readings"]
    assert m.bobbins == ("b", "d")
    assert m.comments[0].startswith(CSV_MARK)
    assert set(m.yarn) == {"19.4 tex"}
    assert all(n.startswith("tile=") and "weight=" in n for n in m.note)
    assert abs(float(np.mean(m.angle_deg)) - 52.0) < 1.0
    assert (out / "overlay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("key", "extra", "words"),
    [
        ("noise", [], "no yarn found"),
        ("ramp", [], "no yarn found"),
        ("disc", [], "no yarn found"),
        ("blank", [], "blank"),
        ("corrupt", [], "cannot be read"),
        ("bmp", [], "unsupported format"),
        ("png8", ["--pixel-size", "-2"], "--pixel-size"),
        ("png8", ["--pixel-size", "abc"], "--pixel-size"),
        ("png8", ["--yarn-axis", "400"], "--yarn-axis"),
        ("png8", ["--yarn-axis", "sideways"], "--yarn-axis"),
        ("png8", ["--sigma", "2mm"], "--sigma"),
        ("png8", ["--rho", "2um"], "pixel size"),
    ],
)
def test_bad_input_exit_2_one_line(images, tmp_path, capsys, key, extra, words) -> None:
    out = tmp_path / "bad"
    rc = main(["measure", str(images[key]), "-o", str(out), *extra])
    err = capsys.readouterr().err
    assert rc == 2
    assert words in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_missing_image_and_no_image(tmp_path, capsys) -> None:
    assert main(["measure", str(tmp_path / "none.png"), "-o", str(tmp_path / "o")]) == 2
    assert main(["measure", "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "does not exist" in err[0] and "at least one image" in err[1]


def test_python_api_mirrors_the_cli(images, tmp_path) -> None:
    outs = measure_files([images["png8"]], tmp_path / "api")
    assert outs.csv.is_file() and outs.summary.is_file() and outs.overlay.is_file()
    assert outs.data["yarn_diameter_um"] is None
    assert outs.data["yarn_diameter_px"] == pytest.approx(300.0, rel=0.03)


# ------------------------------------------------------------------------- from a run


def _cone_helix(alpha: float, z_range: tuple[float, float], n: int) -> np.ndarray:
    """Isogonal helix at ``alpha`` to the generatrix on cone 1 of the paper spindle (Z)."""
    sp = paper_spindle()
    beta = sp.half_angles[0]
    zk, rk = sp.section_breaks[0], sp.section_radii[0]
    r_a = rk + (z_range[0] - zk) * math.tan(beta)
    big_r0 = r_a + FIBRE_RADIUS * math.cos(beta)
    s = np.linspace(0.0, (z_range[1] - z_range[0]) / math.cos(beta), n)
    r = big_r0 + s * math.sin(beta)
    z = z_range[0] - FIBRE_RADIUS * math.sin(beta) + s * math.cos(beta)
    phi = 0.2 + math.tan(math.radians(alpha)) / math.sin(beta) * np.log(r / big_r0)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    """A result folder of an analytic fibre: a 53.5 deg helix on cone 1 (its wrap metrics
    computed by vortexfiber.analysis, as a run stores them)."""
    sp = paper_spindle()
    p = _cone_helix(53.5, (1.3e-3, 5.1e-3), 80)
    gap = np.asarray(sp.signed_distance(p)[0]) - FIBRE_RADIUS
    wm = wrap_metrics(p, sp, contact_gap=gap).as_dict()
    wm.pop("segments")
    quat = np.zeros((1, p.shape[0], 4))
    quat[..., 0] = 1.0
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    ds = build_dataset(
        positions=p[None], quaternions=quat, arc_length=arc, gap=gap[None], status="converged",
        message="analytic", scenario_toml=dumps_toml(load_preset()), load_factors=[1.0],
        attrs={"scenario_name": "analytic-helix", "wrap_metrics": wm},
    )  # fmt: skip
    folder = tmp_path_factory.mktemp("run") / "out"
    folder.mkdir()
    write_netcdf(ds, folder / "result.nc")
    return folder


def test_run_angle_from_result_nc_and_summary(run_folder, tmp_path) -> None:
    a_nc, hand_nc, src = run_wrap_angle(run_folder)
    assert src.endswith("result.nc")
    assert a_nc == pytest.approx(53.5, abs=0.5)  # the analytic helix
    assert hand_nc == "Z"
    sec = json.loads(json.dumps({"wrap": {"sections": [{"wrap_angle_deg": 41.0,
          "helix_angle_deg": 44.0, "wrapped_length_m": 3e-3}, {"wrap_angle_deg": 47.0,
          "helix_angle_deg": 49.0, "wrapped_length_m": 1e-3}]}, "helix": "S"}))  # fmt: skip
    other = tmp_path / "run2"
    other.mkdir()
    (other / "summary.json").write_text(json.dumps(sec), encoding="utf-8")
    a, hand, _ = run_wrap_angle(other)
    assert a == pytest.approx((41.0 * 3 + 47.0) / 4)  # length-weighted over the cones
    assert hand == "S"
    assert run_wrap_angle(other, "helix")[0] == pytest.approx((44.0 * 3 + 49.0) / 4)
    with pytest.raises(InputError, match="neither"):
        run_wrap_angle(tmp_path)


def test_render_loop_returns_the_runs_angle(run_folder, tmp_path, capsys) -> None:
    out = tmp_path / "render"
    assert main(["measure", "--render", str(run_folder), "-o", str(out)]) == 0
    data = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    run_angle = data["render"]["run_angle_deg"]
    assert run_angle == pytest.approx(53.5, abs=0.5)
    assert abs(data["wrapper_angle_deg"] - run_angle) < 1.0
    assert data["handedness"] == data["render"]["run_handedness"] == "Z"
    assert (out / "rendered.png").is_file()
    assert "measured - run" in capsys.readouterr().out
    # the report reads the CSV and shows the overlay beside the angles
    rep = tmp_path / "report.html"
    assert main(["report", str(run_folder), "-o", str(rep), "--measured",
                 str(out / "measurements.csv")]) == 0  # fmt: skip
    html = rep.read_text(encoding="utf-8")
    assert 'class="side-by-side"' in html and "overlay.png" in html
    assert html.count("data:image/png;base64,") >= 5


def test_without_scikit_image_one_line(images, tmp_path, capsys, monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "skimage", None)  # import skimage now raises ImportError
    rc = main(["measure", str(images["png8"]), "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert len(err) == 1 and "scikit-image" in err[0] and "vortexfiber[measure]" in err[0]
    assert not (tmp_path / "o").exists()
