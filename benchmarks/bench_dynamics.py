"""Dynamic solver benchmark (issue 4, "Performance"). Run:
``.venv/bin/python benchmarks/bench_dynamics.py [--quick] [--no-peer] [--extras]``.

The 38 mm x 1.33 dtex viscose cantilever, 50 elements, clamped at s = 0, is bent by a dead tip
force P = 2 EI / L^2 (static equilibrium by ``solve_static``: tip at x/L = 0.839, y/L = 0.493),
then the force is removed and the fibre moves freely from rest for 2 ms; the tip position is
sampled every 0.1 ms (21 samples). Fibre: d = sqrt(4 T / (pi rho)) = 10.56 um from
T = 1.33 dtex and rho = 1520 kg/m^3, E = 6.5 N/tex rho = 9.88 GPa, G = 0.075 E (the
``[fiber]`` defaults for viscose, docs/physics.md sec. 3; the preset's "resolved" line), solid
round section with PyElastica's shear correction 27/28 on both sides.

Measured, in one run:

1. Reference: vortexfiber's generalised-alpha (rho_inf = 0.8) with a fixed step of 2.5 us
   (800 steps) and a Newton tolerance 100 times tighter than the default; converged in time
   when the run at twice the step (5 us) differs from it by less than 1e-6 L at every sample.
2. vortexfiber: the cheapest setting found that stays within 1e-3 L of the reference,
   generalised-alpha with rho_inf = 1 (no numerical dissipation, like PyElastica's
   PositionVerlet) and a fixed step equal to the sample interval, 0.1 ms (20 steps; the
   driver lands on every output time, so this is the fewest steps at this sampling); the
   default rho_inf = 0.8 with that step and the adaptive default (error tolerance 1e-6 m) are
   shown for comparison. Wall time of ``solve_dynamic``: best of several repeats after a
   warm-up solve (numba's cached compilation is loaded there).
3. PyElastica 1.0 (``benchmarks/peers/pyelastica_dynamics.py``): the same rod (E, G, density,
   diameter, length, 50 elements), clamped by ``OneEndFixedBC`` half an element behind the
   clamp so that its free length is exactly L, started from vortexfiber's static shape (its
   tangent angle mapped onto PyElastica's elements: zero stretch and shear), released with no
   load and no damping, undamped PositionVerlet at 0.95 times the measured stability limit
   (bisection on blow-up; about 7.3e-9 s, the element rotation-against-shear mode), shortened
   to a whole number of steps per sample. Wall time of the stepping loop only; best of two
   runs (one with ``--quick``). Imports, JIT warm-up, the dt search and building the
   simulator are excluded (reported separately).

Errors are max over the samples of |tip - tip_ref| / L. "disp" is the same for the tip
displacement tip(t) - tip(0), which leaves out the initial-shape mapping (PyElastica's
elements are not ours: 49.5 of them over L, angles at their centres). The tip moves only
about 1.3e-3 L in 2 ms (the first bending period is 0.38 s), so the issue's 1e-3 L is about
the whole excursion; the table therefore also shows the error relative to the excursion. A
third section compares with our 200-element solution: the PyElastica-vs-vortexfiber
difference is of the size of the 50-element spatial discretisation error of either code.
``--extras`` adds PyElastica with vortexfiber's rigid-segment rotary inertia (rho A h^3 / 12,
not the fair default) to separate the inertia model from the mesh.

Fairness: both sides integrate the same initial-value problem in double precision on one
process with no damping or load; each uses its best setting at the required accuracy (ours:
the largest step the sampling allows; PyElastica: the largest stable explicit step, whose
accuracy is far beyond what it needs). Only ratios measured in one run are meaningful on a
shared machine.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import vortexfiber as vf
from compare import cpu_model  # benchmarks/ is on the path of a script run from there
from vortexfiber.solvers.dynamic import DynamicSettings, solve_dynamic
from vortexfiber.solvers.newton import NewtonSettings

# 38 mm x 1.33 dtex viscose (docs/physics.md sec. 3; src/vortexfiber/config/presets/*.toml)
LENGTH = 0.038  # m
LINEAR_DENSITY = 1.33e-7  # kg/m (1.33 dtex)
DENSITY = 1520.0  # kg/m^3
YOUNGS = 6.5e6 * DENSITY  # Pa: specific modulus 6.5 N/tex
SHEAR_RATIO = 0.075  # G / E, the [fiber] default
DIAMETER = math.sqrt(4.0 * LINEAR_DENSITY / (math.pi * DENSITY))  # 10.56 um
SHEAR_CORRECTION = 27.0 / 28.0  # PyElastica's (Kaneko 1975), used on both sides

N_ELEMENTS = 50
LOAD = 2.0  # P L^2 / EI of the bending load
T_END = 2e-3  # s
SAMPLE = 1e-4  # s
TOL = 1e-3  # tip error / L
REF_DT = 2.5e-6  # s
CONVERGED = 1e-6  # halving the reference step must change the tip by less (/ L)


def fibre_section() -> vf.Section:
    """The viscose fibre's round section with mass and rotary inertia."""
    return vf.Section.circular(
        diameter=DIAMETER,
        E=YOUNGS,
        G=SHEAR_RATIO * YOUNGS,
        density=DENSITY,
        shear_correction=SHEAR_CORRECTION,
    )


def bent_cantilever(n_elements: int) -> tuple[vf.Model, vf.StaticSolution]:
    """The clamped model without load (for the release) and the static bent shape."""
    section = fibre_section()
    load = LOAD * section.bending[0] / LENGTH**2
    nodes = np.linspace([0.0, 0.0, 0.0], [LENGTH, 0.0, 0.0], n_elements + 1)
    rod = vf.Rod(nodes, section)
    static = vf.solve_static(vf.Model(rod).clamp(0).add_force(-1, [0.0, load, 0.0]))
    return vf.Model(rod).clamp(0), static


@dataclass
class Run:
    label: str
    steps: int
    wall: float
    tip: np.ndarray  # (samples, 3), m
    newton: int = 0


def release(
    model: vf.Model,
    static: vf.StaticSolution,
    label: str,
    repeat: int = 1,
    *,
    t_end: float = T_END,
    **settings: object,
) -> Run:
    """Best-of-``repeat`` wall time of the release run with these ``DynamicSettings``."""
    cfg = DynamicSettings(t_end=t_end, output_interval=SAMPLE, **settings)  # type: ignore[arg-type]
    best = math.inf
    sol = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        sol = solve_dynamic(model, static.state, settings=cfg)
        best = min(best, time.perf_counter() - t0)
    assert sol is not None
    return Run(
        label,
        sol.diagnostics["accepted_steps"] + sol.diagnostics["rejected_steps"],
        best,
        sol.positions[:, -1].copy(),
        sum(r.iterations for r in sol.history),
    )


def tip_error(tip: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """Max |tip - ref| / L and the same for the displacement from t = 0."""
    err = np.linalg.norm(tip - ref, axis=1).max() / LENGTH
    disp = np.linalg.norm((tip - tip[0]) - (ref - ref[0]), axis=1).max() / LENGTH
    return float(err), float(disp)


def tangent_angles(quaternions: np.ndarray) -> np.ndarray:
    """Rotation angles about e_z (rad) of planar node quaternions (w, x, y, z)."""
    if np.abs(quaternions[:, 1:3]).max() > 1e-12:
        raise ValueError("the bent shape is not planar in x-y")
    return 2.0 * np.arctan2(quaternions[:, 3], quaternions[:, 0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, PyElastica once")
    ap.add_argument("--no-peer", action="store_true", help="skip PyElastica")
    ap.add_argument("--extras", action="store_true", help="PyElastica with segment inertia")
    args = ap.parse_args()
    repeat = 3 if args.quick else 7
    peer_repeat = 1 if args.quick else 2
    t_script = time.perf_counter()
    print(
        f"machine: {cpu_model()}, {os.cpu_count()} CPUs, python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )

    model, static = bent_cantilever(N_ELEMENTS)
    section = model.rod.section
    ei = section.bending[0]
    omega1 = 1.875104068711961**2 * math.sqrt(ei / (section.mass_per_length * LENGTH**4))
    tip0 = static.positions[-1, -1] / LENGTH
    print(
        f"fibre: L = {LENGTH * 1e3:g} mm, d = {DIAMETER * 1e6:.2f} um, rho = {DENSITY:g} kg/m^3, "
        f"E = {YOUNGS / 1e9:.2f} GPa, G = {SHEAR_RATIO:g} E, EI = {ei:.3e} N m^2; "
        f"first period {2 * math.pi / omega1:.3f} s"
    )
    print(
        f"bent by P = {LOAD:g} EI/L^2 = {LOAD * ei / LENGTH**2:.3e} N ({static.iterations} Newton "
        f"iterations): tip x/L = {tip0[0]:.5f}, y/L = {tip0[1]:.5f}; released for "
        f"{T_END * 1e3:g} ms, {N_ELEMENTS} elements, tip sampled every {SAMPLE * 1e3:g} ms"
    )

    # warm-up: numba kernels of assembly and the integrator
    release(model, static, "warm-up", t_end=2 * SAMPLE, dt=SAMPLE, adaptive=False)

    print("\n1. reference (vortexfiber generalised-alpha rho_inf = 0.8, fixed step)")
    tight = NewtonSettings(tolerance=1e-10, increment_tolerance=1e-12, max_iterations=20)
    ref = release(model, static, "ref", dt=REF_DT, adaptive=False, newton=tight)
    half = release(model, static, "ref x2", dt=2 * REF_DT, adaptive=False, newton=tight)
    change = tip_error(half.tip, ref.tip)[0]
    excursion = float(np.linalg.norm(ref.tip - ref.tip[0], axis=1).max() / LENGTH)
    converged = change < CONVERGED
    print(
        f"   dt = {REF_DT * 1e6:g} us: {ref.steps} steps, {ref.wall:.2f} s; "
        f"dt = {2 * REF_DT * 1e6:g} us differs by {change:.1e} L "
        f"({'<' if converged else 'NOT <'} {CONVERGED:g} L: converged)"
    )
    print(
        f"   tip excursion in {T_END * 1e3:g} ms: {excursion:.3e} L "
        f"(a tip standing still would be off by that much)"
    )

    print(f"\n2. vortexfiber, best of {repeat} (after a warm-up)")
    ours = [
        release(
            model,
            static,
            "vortexfiber g-alpha rho 1, dt 0.1 ms",
            repeat,
            dt=SAMPLE,
            adaptive=False,
            rho_inf=1.0,
        ),
        release(
            model,
            static,
            "vortexfiber g-alpha rho 0.8, dt 0.1 ms",
            repeat,
            dt=SAMPLE,
            adaptive=False,
            rho_inf=0.8,
        ),
        release(
            model,
            static,
            "vortexfiber g-alpha rho 0.8, adaptive 1e-6 m",
            repeat,
            dt=1e-5,
            adaptive=True,
            rho_inf=0.8,
            error_tolerance=1e-6,
        ),
    ]
    for r in ours:
        print(f"   {r.label:<44s} {r.steps:4d} steps, {r.newton:4d} Newton its, {r.wall:.4f} s")
    headline = ours[0]

    peer = None
    peer_rows: list[tuple[str, int, float, np.ndarray]] = []
    if not args.no_peer:
        try:
            from elastica.version import VERSION as PYELASTICA_VERSION

            from peers.pyelastica_dynamics import solve_pyelastica_release
        except ImportError as exc:  # pragma: no cover - optional peer
            print(f"\nPyElastica not available ({exc}); install the 'bench' extra")
        else:
            print(f"\n3. PyElastica {PYELASTICA_VERSION}, undamped PositionVerlet")
            kwargs = {
                "length": LENGTH,
                "diameter": DIAMETER,
                "density": DENSITY,
                "E": YOUNGS,
                "G": SHEAR_RATIO * YOUNGS,
                "n_elements": N_ELEMENTS,
                "t_end": T_END,
                "sample_interval": SAMPLE,
            }
            s_nodes = model.rod.arc_length
            theta = tangent_angles(static.state.quaternions)
            runs = [solve_pyelastica_release(s_nodes, theta, **kwargs) for _ in range(peer_repeat)]
            peer = min(runs, key=lambda r: r["wall_time_s"])
            print(
                f"   dt = {peer['dt']:.4e} s = {peer['dt'] / peer['dt_crit']:.3f} dt_crit; "
                f"dt_crit = {peer['dt_crit']:.4e} s "
                f"(bisection, {runs[0]['dt_search_time_s']:.1f} s), "
                f"formula d/(2 sqrt(alpha_c G/rho)) = {peer['dt_shear_rotation']:.4e} s, "
                f"stretching h/c = {peer['dt_stretch']:.3e} s"
            )
            walls = ", ".join(f"{r['wall_time_s']:.2f}" for r in runs)
            print(
                f"   {peer['steps']:,} steps, wall {walls} s ({peer['us_per_step']:.1f} us/step), "
                f"setup {peer['setup_time_s'] * 1e3:.1f} ms; largest strain at the end "
                f"{peer['max_strain']:.1e} (stable), finite={peer['finite']}"
            )
            peer_rows.append(
                ("PyElastica PositionVerlet", peer["steps"], peer["wall_time_s"], peer["tip"])
            )
            if args.extras:
                extra = solve_pyelastica_release(
                    s_nodes, theta, dt=1e-7, segment_rotary_inertia=True, **kwargs
                )
                peer_rows.append(
                    (
                        "PyElastica + segment inertia (*)",
                        extra["steps"],
                        extra["wall_time_s"],
                        extra["tip"],
                    )
                )

    print(f"\nmax tip error against the reference (tolerance {TOL:g} L)")
    header = (
        f"{'method':<46s} {'steps':>9s} {'wall [s]':>9s} {'err / L':>9s} {'disp / L':>9s} "
        f"{'err/exc':>8s} {'PyEl/ours':>9s}"
    )
    print(header)
    print("-" * len(header))
    ok = converged

    def row(label: str, steps: int, wall: float, tip: np.ndarray, ratio: str) -> None:
        err, disp = tip_error(tip, ref.tip)
        print(
            f"{label:<46s} {steps:>9,d} {wall:>9.4f} {err:>9.2e} {disp:>9.2e} "
            f"{err / excursion:>8.2%} {ratio:>9s}"
        )

    for r in ours:
        ratio = f"{peer['wall_time_s'] / r.wall:.0f}x" if peer is not None else "-"
        row(r.label, r.steps, r.wall, r.tip, ratio)
        ok = ok and tip_error(r.tip, ref.tip)[0] <= TOL
    for label, steps, wall, tip in peer_rows:
        row(label, steps, wall, tip, "")
    row(f"reference g-alpha rho 0.8, dt {REF_DT * 1e6:g} us", ref.steps, ref.wall, ref.tip, "")

    if peer is not None:
        ratio = peer["wall_time_s"] / headline.wall
        err_peer = tip_error(peer["tip"], ref.tip)[0]
        print(
            f"\nratio PyElastica / vortexfiber ({headline.label}) = {ratio:.0f}x "
            f"(target >= 20x: {'met' if ratio >= 20 else 'NOT met'}); both within {TOL:g} L: "
            f"{'yes' if err_peer <= TOL and tip_error(headline.tip, ref.tip)[0] <= TOL else 'NO'}"
        )
        if args.extras:
            print(
                "(*) rho A h^3/12 added to PyElastica's element rotary inertia about the "
                "bending axes, as vortexfiber's rigid micro-segments; dt = 1e-7 s; not fair."
            )

    print("\n4. spatial discretisation (vortexfiber, 200 elements, dt 0.1 ms, rho_inf = 1)")
    fine_model, fine_static = bent_cantilever(4 * N_ELEMENTS)
    fine = release(fine_model, fine_static, "200", dt=SAMPLE, adaptive=False, rho_inf=1.0)
    err, disp = tip_error(ref.tip, fine.tip)
    print(f"   vortexfiber 50 elements vs 200: err {err:.2e} L, disp {disp:.2e} L")
    if peer is not None:
        err, disp = tip_error(peer["tip"], fine.tip)
        print(f"   PyElastica  50 elements vs 200: err {err:.2e} L, disp {disp:.2e} L")
    print(f"\ntotal script time {time.perf_counter() - t_script:.1f} s")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
