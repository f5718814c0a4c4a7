"""The paper's velocity laws (eqs. 5-7) and fits of their forms.

References: the printed coefficients of the seed paper (Han, Gao, Chen, sec. 3.2) in the
continuous reading of docs/physics.md sec. 4; Origin's Boltzmann and Lorentz forms, whose
relation to the printed ones is worked out in vortexfiber.analysis.velocity. Synthetic data are
made with the paper's own formulas; fits must return the paper's numbers within 1 % without
noise and within 3 standard errors with noise (fixed seed).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from vortexfiber.analysis import (
    FIT_MODELS,
    PAPER_FITS,
    cylindrical_components,
    fit_curve,
    fit_velocity_sections,
    lorentz,
    lorentz_paper_form,
    paper_velocity,
    sigmoid,
    velocity_from_result,
)
from vortexfiber.errors import InputError
from vortexfiber.flow.paper import paper_fibre_velocity
from vortexfiber.results import build_dataset

FITTED = [key for key, law in PAPER_FITS.items() if law.model is not None]
SECTION_H_MM = {0: (0.0, 5.25), 1: (5.25, 11.15)}


def _true(key: tuple[str, int]) -> np.ndarray:
    law = PAPER_FITS[key]
    assert law.model is not None
    return np.array([law.params[p] for p in FIT_MODELS[law.model].params])


# ------------------------------------------------------------------------- the paper's laws


def test_paper_velocity_matches_printed_numbers() -> None:
    # Hand evaluation of the printed laws at H = 3 and 8 mm (continuous reading).
    tang3 = 223.93 - 180.24 / (1 + math.exp(2.18 * 3 - 2.97))
    axial3 = 257.32 - 6121.98 / (1.81 * math.pi * (3 - 1.81) ** 2 + 7.25 * math.pi)
    tang8 = -1.65 + 1023.89 * math.exp(-8 / 3.34)
    rad8 = 3.44 + 45.56 / (1 + math.exp(1.70 * 8 - 12.17))
    axial8 = -12.41 + 1071.19 * math.exp(-8 / 2.51)
    h = np.array([3.0, 8.0])
    assert paper_velocity(h, "tangential") == pytest.approx([tang3, tang8], rel=1e-12)
    assert paper_velocity(h, "radial") == pytest.approx([0.0, rad8], rel=1e-12)
    assert paper_velocity(h, "axial") == pytest.approx([axial3, axial8], rel=1e-12)
    # Branch values at the cone break quoted in vortexfiber.flow.paper (m/s).
    below, above = np.array([5.25 - 1e-12]), np.array([5.25])
    assert paper_velocity(below, "tangential")[0] == pytest.approx(223.89, abs=0.01)
    assert paper_velocity(above, "tangential")[0] == pytest.approx(210.97, abs=0.01)
    assert paper_velocity(above, "axial")[0] == pytest.approx(119.87, abs=0.01)


def test_literal_reading_is_the_transcription_artefact() -> None:
    # The literal reading of eq. 5 falls to 0.047 m/s at H = 5.25 mm (docs/physics.md sec. 4).
    v = paper_velocity(np.array([5.25 - 1e-9]), "tangential", reading="literal")[0]
    assert v == pytest.approx(0.047, abs=0.001)
    with pytest.raises(InputError, match="reading"):
        paper_velocity([1.0], "tangential", reading="garbled")
    with pytest.raises(InputError, match="component"):
        paper_velocity([1.0], "swirl")


def test_paper_fits_are_the_flow_models_laws() -> None:
    h = np.linspace(0.0, 11.15, 401)
    t, r, a = paper_fibre_velocity(h)
    for comp, ref in (("tangential", t), ("radial", r), ("axial", a)):
        mine = np.where(h < 5.25, PAPER_FITS[(comp, 0)](h), PAPER_FITS[(comp, 1)](h))
        np.testing.assert_allclose(mine, ref, rtol=1e-12, atol=1e-10)


def test_lorentz_parametrisation_of_eq7() -> None:
    # y0 - N / (a pi (H - xc)^2 + b pi) = y0 + (2A/pi) w / (4 (H - xc)^2 + w^2) with
    # w = 2 sqrt(b / a) and A = -2 N / (a w): by hand w = 2 sqrt(7.25 / 1.81) = 4.00276 mm,
    # A = -2 * 6121.98 / (1.81 * 4.00276) = -1689.99 m/s mm.
    p = PAPER_FITS[("axial", 0)].params
    assert p["w"] == pytest.approx(4.00276, abs=1e-5)
    assert p["A"] == pytest.approx(-1689.99, abs=0.01)
    h = np.linspace(0.0, 5.25, 50)
    printed = 257.32 - 6121.98 / (1.81 * math.pi * (h - 1.81) ** 2 + 7.25 * math.pi)
    np.testing.assert_allclose(lorentz(h, **p), printed, rtol=1e-12, atol=1e-12)
    back = lorentz_paper_form(**p)
    assert back["N"] == pytest.approx(6121.98, rel=1e-12)
    assert back["b"] == pytest.approx(7.25, rel=1e-12)
    assert back["a"] == 1.81 and back["xc"] == 1.81 and back["y0"] == 257.32


def test_sigmoid_is_origins_boltzmann() -> None:
    # Origin: A2 + (A1 - A2) / (1 + exp((x - x0) / dx)), A2 = a, A1 = a - b, dx = 1/c, x0 = d/c.
    a, b, c, d = 223.93, 180.24, 2.18, 2.97
    x = np.linspace(-1.0, 6.0, 30)
    a1, a2, dx, x0 = a - b, a, 1.0 / c, d / c
    np.testing.assert_allclose(
        sigmoid(x, a, b, c, d), a2 + (a1 - a2) / (1 + np.exp((x - x0) / dx)), rtol=1e-13
    )


@settings(max_examples=40, deadline=None)
@given(
    a=st.floats(-300, 300),
    b=st.floats(-300, 300),
    c=st.floats(0.05, 10),
    d=st.floats(-20, 20),
)
def test_sigmoid_parameter_symmetry(a: float, b: float, c: float, d: float) -> None:
    # (a, b, c, d) and (a - b, -b, -c, -d) are one curve: hence the bound c > 0.
    x = np.linspace(-2.0, 12.0, 25)
    np.testing.assert_allclose(
        sigmoid(x, a, b, c, d), sigmoid(x, a - b, -b, -c, -d), rtol=1e-9, atol=1e-9
    )


@settings(max_examples=40, deadline=None)
@given(
    w=st.floats(0.1, 20.0), amp=st.floats(-5e3, 5e3), a=st.floats(0.1, 10.0), xc=st.floats(-5, 5)
)
def test_lorentz_printed_form_round_trip(w: float, amp: float, a: float, xc: float) -> None:
    pf = lorentz_paper_form(10.0, xc, w, amp, a=a)
    h = np.linspace(-5.0, 10.0, 20)
    printed = pf["y0"] - pf["N"] / (pf["a"] * math.pi * (h - xc) ** 2 + pf["b"] * math.pi)
    np.testing.assert_allclose(lorentz(h, 10.0, xc, w, amp), printed, rtol=1e-9, atol=1e-9)


# ------------------------------------------------------------------------------- fits


@pytest.mark.parametrize("key", FITTED, ids=[f"{c}-{k}" for c, k in FITTED])
def test_fit_recovers_paper_coefficients_without_noise(key: tuple[str, int]) -> None:
    k = key[1]
    lo, hi = SECTION_H_MM[k]
    h = np.linspace(lo, hi, 80)
    law = PAPER_FITS[key]
    fit = fit_curve(h, law(h), str(law.model))
    true = _true(key)
    assert np.max(np.abs(fit.params / true - 1.0)) < 0.01  # the acceptance bound
    assert np.max(np.abs(fit.params / true - 1.0)) < 1e-6  # what it achieves
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.rmse < 1e-6
    assert fit.dof == 80 - true.size


@pytest.mark.parametrize("key", FITTED, ids=[f"{c}-{k}" for c, k in FITTED])
def test_fit_with_noise_within_three_standard_errors(key: tuple[str, int]) -> None:
    comp, k = key
    lo, hi = SECTION_H_MM[k]
    rng = np.random.default_rng(20240605 + 7 * k + len(comp))
    h = np.sort(rng.uniform(lo, hi, 150))
    law = PAPER_FITS[key]
    noise = 2.0  # m/s
    v = law(h) + rng.normal(0.0, noise, h.size)
    fit = fit_curve(h, v, str(law.model))
    true = _true(key)
    z = np.abs(fit.params - true) / fit.stderr
    assert np.all(np.isfinite(fit.stderr)) and np.all(fit.stderr > 0)
    assert np.all(z < 3.0), dict(zip(fit.param_names, z, strict=True))
    # The residuals are the noise: RMSE near 2 m/s, and they have zero mean.
    assert fit.rmse == pytest.approx(noise, rel=0.2)
    np.testing.assert_allclose(fit.residuals, v - fit(h), atol=1e-12)
    assert abs(float(np.mean(fit.residuals))) < 3 * noise / math.sqrt(h.size)


def test_unidentifiable_parameters_get_infinite_errors() -> None:
    # Constant data: the decay length of y0 + A exp(-H/t) is not determined (A = 0).
    h = np.linspace(5.25, 11.0, 30)
    fit = fit_curve(h, np.full(h.size, 3.0), "exp_decay")
    assert fit.value("y0") == pytest.approx(3.0, abs=1e-9)
    assert np.all(np.isinf(fit.stderr))
    assert any("not all determined" in n for n in fit.notes)
    assert math.isnan(fit.r_squared)


def test_straight_line_data_are_not_identifiable() -> None:
    # The degenerate case of the report's cone 2: v linear in H. y0 + A exp(-H/t) reaches a
    # line only as t -> inf with A ~ -y0 ~ t -> inf (here 1e8 m/s, errors infinite).
    h = np.linspace(5.3, 11.0, 40)
    exact = fit_curve(h, 150.0 - 3.0 * h, "exp_decay")
    assert abs(exact.value("A")) > 1e6 and not exact.identifiable
    assert exact.problem_message.startswith("fit not identifiable: infinite standard error")
    # with noise the errors are finite but larger than the values, which lie far outside
    noisy = 150.0 - 3.0 * h + np.random.default_rng(1).normal(0.0, 0.01, h.size)
    fit = fit_curve(h, noisy, "exp_decay")
    assert np.all(np.isfinite(fit.stderr)) and fit.value("t") > 100.0 * np.ptp(h)
    assert not fit.identifiable
    assert any(p.startswith("t = ") and "not determined" in p for p in fit.problems)
    assert fit.as_dict()["identifiable"] is False
    # too few points: 5 for the 4 of a sigmoid
    few = fit_curve(h[:5], np.tanh(h[:5] - 5.5), "sigmoid")
    assert "only 5 points for 4 parameters" in few.problem_message
    # the section fits report it and tabulate no coefficients
    hm = 1e-3 * np.linspace(0.1, 11.1, 120)
    v = paper_velocity(1e3 * hm, "tangential")
    v[1e3 * hm >= 5.25] = 150.0 - 3.0 * 1e3 * hm[1e3 * hm >= 5.25]
    sec = fit_velocity_sections(hm, np.zeros(hm.size), v, paper_velocity(1e3 * hm, "axial"))
    cone2 = sec.get("tangential", 1)
    assert cone2.fit is None and cone2.message.startswith("fit not identifiable: ")
    assert sec.get("tangential", 0).fit is not None  # cone 1 is the paper's own law


@pytest.mark.parametrize("key", FITTED, ids=[f"{c}-{k}" for c, k in FITTED])
def test_good_fits_are_identifiable(key: tuple[str, int]) -> None:
    lo, hi = SECTION_H_MM[key[1]]
    rng = np.random.default_rng(11)
    h = np.sort(rng.uniform(lo, hi, 150))
    law = PAPER_FITS[key]
    fit = fit_curve(h, law(h) + rng.normal(0.0, 2.0, h.size), str(law.model))
    assert fit.identifiable, fit.problems
    assert fit.problems == () and fit.problem_message == ""


@pytest.mark.parametrize(
    ("h", "v", "model", "match"),
    [
        ([1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0], "sigmoid", "at least 5 points"),
        ([1.0, 2.0, np.nan, 4.0, 5.0], [1.0] * 5, "exp_decay", "NaN"),
        ([1.0, 2.0, 3.0, 4.0, 5.0], [1.0, np.inf, 1.0, 1.0, 1.0], "exp_decay", "NaN or inf"),
        ([1.0, 2.0, 3.0], [1.0, 2.0], "exp_decay", "one length"),
        ([2.0] * 6, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "lorentz", "nothing to fit"),
        ([1.0, 2.0, 3.0, 4.0, 5.0], [1.0] * 5, "gauss", "model must be one of"),
        ([[1.0, 2.0]], [1.0, 2.0], "sigmoid", "one-dimensional"),
    ],
)
def test_fit_bad_input(h, v, model, match) -> None:
    with pytest.raises(InputError, match=match):
        fit_curve(h, v, model)


# ----------------------------------------------------------------------- per cone section


def test_sections_recover_the_paper_from_its_own_velocities() -> None:
    h_mm = np.linspace(0.05, 11.1, 221)
    v = {c: paper_velocity(h_mm, c) for c in ("radial", "tangential", "axial")}
    fits = fit_velocity_sections(1e-3 * h_mm, v["radial"], v["tangential"], v["axial"])
    assert fits.section_breaks_mm == (0.0, 5.25, 11.15)
    for key in FITTED:
        f = fits.get(*key)
        assert f.fit is not None and f.model == PAPER_FITS[key].model
        assert f.paper is PAPER_FITS[key]
        np.testing.assert_allclose(f.fit.params, _true(key), rtol=1e-6)
    below = fits.get("radial", 0)
    assert below.fit is None and below.model is None and "paper gives none" in below.message
    assert below.n_points == int(np.count_nonzero(h_mm < 5.25))


def test_sections_report_constant_and_sparse_data_without_raising() -> None:
    h = 1e-3 * np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    zeros = np.zeros(h.size)
    fits = fit_velocity_sections(h, zeros, paper_velocity(1e3 * h, "tangential"), zeros)
    assert "nothing to fit" in fits.get("axial", 0).message
    assert "needs at least 4 points" in fits.get("tangential", 1).message
    assert fits.get("tangential", 1).n_points == 2
    with pytest.raises(InputError, match="no fit of 'swirl'"):
        fits.get("swirl", 0)
    with pytest.raises(InputError, match="one form"):
        fit_velocity_sections(h, zeros, zeros, zeros, section_breaks=(0.0, 1e-2))
    with pytest.raises(InputError, match="unknown form"):
        fit_velocity_sections(h, zeros, zeros, zeros, models={"axial": ("gauss", None)})
    with pytest.raises(InputError, match="one length"):
        fit_velocity_sections(h, zeros[:3], zeros, zeros)


# ----------------------------------------------------------------------- result velocities


def test_cylindrical_components() -> None:
    p = np.array([[2.0, 0.0, 1.0], [0.0, 3.0, 2.0], [0.0, 0.0, 0.0]])
    u = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    r, t, a = cylindrical_components(p, u)
    np.testing.assert_allclose(r, [1.0, 2.0, 1.0])  # on the axis e_r = e_x
    np.testing.assert_allclose(t, [2.0, -1.0, 2.0])
    np.testing.assert_allclose(a, [3.0, 3.0, 3.0])


def _dataset(n: int = 5, **kwargs) -> xr.Dataset:
    rng = np.random.default_rng(3)
    pos = rng.uniform(-1e-3, 1e-3, (2, n, 3))
    quat = np.zeros((2, n, 4))
    quat[..., 0] = 1.0
    return build_dataset(
        positions=pos,
        quaternions=quat,
        arc_length=np.linspace(0, 1e-3, n),
        status="converged",
        message="",
        scenario_toml="",
        **kwargs,
    )


def test_velocity_of_a_steady_whirl() -> None:
    ds = _dataset(load_factors=[0.5, 1.0], attrs={"omega_rad_s": 1.0e4, "frame": "whirl"})
    vel = velocity_from_result(ds)
    p = ds["position"].values[-1]
    np.testing.assert_allclose(vel.tangential, 1.0e4 * np.hypot(p[:, 0], p[:, 1]), rtol=1e-12)
    np.testing.assert_allclose(vel.radial, 0.0, atol=1e-12)
    np.testing.assert_allclose(vel.axial, 0.0)
    assert "Omega = 10000 rad/s" in vel.source


def test_velocity_stored_by_a_dynamic_run() -> None:
    ds = _dataset(times=[0.0, 1e-3])
    u = np.broadcast_to([1.0, 2.0, 3.0], (2, 5, 3)).copy()
    ds["velocity"] = (("time", "node", "xyz"), u)
    vel = velocity_from_result(ds)
    r, t, _ = cylindrical_components(ds["position"].values[-1], u[-1])
    np.testing.assert_allclose(vel.radial, r)
    np.testing.assert_allclose(vel.tangential, t)
    assert "last stored time" in vel.source
    # Stored components win over the vectors.
    for name, value in (("radial", 7.0), ("tangential", 8.0), ("axial", 9.0)):
        ds[f"velocity_{name}"] = (("time", "node"), np.full((2, 5), value))
    vel = velocity_from_result(ds)
    assert vel.tangential[0] == 8.0 and "stored velocity components" in vel.source


def test_no_velocity_in_a_laboratory_frame_result() -> None:
    ds = _dataset(load_factors=[0.5, 1.0], attrs={"omega_rad_s": math.nan, "frame": "lab"})
    with pytest.raises(InputError, match="no fibre velocity"):
        velocity_from_result(ds)
    # A whirl rate from elsewhere (summary.json) is used when the file has none.
    assert velocity_from_result(ds, omega=2.0).tangential.shape == (5,)
