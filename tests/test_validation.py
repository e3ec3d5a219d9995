"""Validation cases 1, 3, 4 and 9 (no body) of docs/validation.md. Each test cites its reference;
bounds come from the method's known order/error. The slow lane runs each study to the resolutions
its docs name (N to 256-512, 10^4 stress steps); the default lane runs the same checks with the same
bounds on the coarser part of each ladder, where they already hold (measured: MacCormack advection
order 1.78 on 32..128, Taylor-Green orders 2.09 and 0.97, the cavity at Re 100 0.85 % at N = 32)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from fluidrl.bench import cases
from fluidrl.solver import BatchSolver, PressureConfig, SolverConfig
from fluidrl.solver.config import TESTED_CFL


def _fitted_order(ns, errors):
    slope, _ = np.polyfit(np.log(ns), np.log(errors), 1)
    return -slope


MACCORMACK = SolverConfig(advection="maccormack", pressure=PressureConfig(tol=1e-8))
SEMI_LAGRANGIAN = SolverConfig(advection="semi_lagrangian", pressure=PressureConfig(tol=1e-8))


# ----------------------------------------------------------------------------------------------
# case 1: advection order (Gaussian in rigid rotation, one turn, CFL 0.5)
# ----------------------------------------------------------------------------------------------
LADDER = [pytest.param((32, 64, 128), id="N32-128"), pytest.param((32, 64, 128, 256), marks=pytest.mark.slow, id="N32-256")]
"""Resolutions of an order study: the default lane's, and the full one in the slow lane."""


@pytest.mark.parametrize("ns", LADDER)
def test_advection_order_maccormack(ns):
    """MacCormack (Selle et al. 2008) is second order: fitted L1 order over the ladder >= 0.85 x 2."""
    errors = [cases.advection_rotation(n, "maccormack")["l1"] for n in ns]
    order = _fitted_order(ns, errors)
    print(f"MacCormack L1 {errors}, fitted order {order:.2f}")
    assert order >= 0.85 * 2.0


def test_advection_semi_lagrangian_is_bounded_on_coarse_grids():
    """Linear semi-Lagrangian is a convex combination: the max never grows (N = 32, 64). Its first
    order needs N = 512 to show (the slow test below)."""
    for n in (32, 64):
        r = cases.advection_rotation(n, "semi_lagrangian")
        assert r["max_value"] <= r["max_initial"] + 1e-12


@pytest.mark.slow
def test_advection_semi_lagrangian_is_first_order_and_bounded():
    """Linear semi-Lagrangian is first order and a convex combination (the max never grows).

    On N = 32..128 its L1 error is not yet in the asymptotic range (the scheme's numerical
    diffusion, ~ U dx s(1 - s) per unit time, spreads sigma = 0.1 by more than sigma itself at
    N = 32, where the error saturates near the Gaussian's own L1 norm), so the first-order bound
    is checked on the finest pair, 256 -> 512, where that spread is below a quarter of sigma^2."""
    ns = (32, 64, 128, 256, 512)
    runs = [cases.advection_rotation(n, "semi_lagrangian") for n in ns]
    errors = [r["l1"] for r in runs]
    local = [math.log2(a / b) for a, b in itertools.pairwise(errors)]
    print(f"semi-Lagrangian L1 {errors}, local orders {local}")
    assert all(r["max_value"] <= r["max_initial"] + 1e-12 for r in runs)
    assert all(b > a for a, b in itertools.pairwise(local))          # approaching its order from below
    assert local[-1] >= 0.85 * 1.0


# ----------------------------------------------------------------------------------------------
# case 4: Taylor-Green vortex
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("ns", LADDER)
def test_taylor_green_maccormack_second_order_and_energy(ns):
    """Taylor & Green 1937: exact decay exp(-2 nu t), nu = 0.01, t = 2, N over the ladder at CFL 0.5.
    Second-order scheme: fitted L2 order >= 1.8 and energy ratio within 1 % at N = 128."""
    runs = [cases.taylor_green(MACCORMACK, n) for n in ns]
    order = _fitted_order(ns, [r["l2"] for r in runs])
    print(f"MacCormack TG L2 {[r['l2'] for r in runs]}, order {order:.2f}, energy {[r['energy_ratio'] for r in runs]}")
    assert order >= 1.8
    assert abs(runs[2]["energy_ratio"] - 1.0) <= 0.01


@pytest.mark.parametrize("ns", LADDER)
def test_taylor_green_semi_lagrangian_first_order(ns):
    """Linear semi-Lagrangian: fitted L2 order >= 0.9; its energy ratio is reported (its numerical
    viscosity is comparable to nu = 0.01 here, docs/validation.md)."""
    runs = [cases.taylor_green(SEMI_LAGRANGIAN, n) for n in ns]
    order = _fitted_order(ns, [r["l2"] for r in runs])
    print(f"SL TG L2 {[r['l2'] for r in runs]}, order {order:.2f}, energy ratio {[r['energy_ratio'] for r in runs]}")
    assert order >= 0.9
    assert all(r["energy_ratio"] < 1.0 for r in runs)   # dissipative, never energy-gaining


# ----------------------------------------------------------------------------------------------
# case 3: lid-driven cavity (Ghia, Ghia & Shin 1982, J. Comput. Phys. 48:387, Tables I-II)
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("re,bound,ns", [(100, 0.02, (32,)), (400, 0.03, (32, 64))])
def test_lid_driven_cavity_on_coarse_grids(re, bound, ns):
    """Ghia et al. 1982 on coarse grids, with the N = 128 bounds below: at Re 100 N = 32 already
    reaches Ghia's ~1 % floor; at Re 400 the error falls from N = 32 to 64 and is within the bound
    at 64."""
    errors = {n: cases.lid_driven_cavity(MACCORMACK, n, re)["max_error"] for n in ns}
    print(f"cavity Re {re}: {errors}")
    assert errors[ns[-1]] <= bound
    assert all(b < a for a, b in itertools.pairwise(errors.values()))


@pytest.mark.slow
@pytest.mark.parametrize("re,bound", [(100, 0.02), (400, 0.03)])
def test_lid_driven_cavity_against_ghia(re, bound):
    """Second-order scheme at N = 128: max centreline error <= 0.02 (Re 100), <= 0.03 (Re 400);
    the error falls with N. Ghia's 129^2 table is itself ~1 % accurate: at Re 100 our error reaches
    that floor by N = 32, so there 'falls with N' is read as 'does not grow beyond half the floor'."""
    errors = {n: cases.lid_driven_cavity(MACCORMACK, n, re)["max_error"] for n in (32, 64, 128)}
    print(f"cavity Re {re}: {errors}")
    assert errors[128] <= bound
    if re == 400:
        assert errors[128] < errors[64] < errors[32]
    else:
        assert errors[128] <= errors[32] + 0.005


# ----------------------------------------------------------------------------------------------
# case 9 (no body): large time steps and strong jets
# ----------------------------------------------------------------------------------------------
def _drive_hard(sim, k, dt):
    t = k * dt
    sim.jet_position[:, 0] = 2.5 + 2.0 * math.sin(2.0 * math.pi * t / 7.0)
    sim.jet_tilt[:, 0] = math.radians(60.0) * math.sin(2.0 * math.pi * t / 5.0)


STRESS = [pytest.param(5.0, 5.0, 1000, id="5-cfl5-1e3"),
          pytest.param(5.0, 5.0, 10_000, marks=pytest.mark.slow, id="5-cfl5-1e4"),
          pytest.param(18.0, TESTED_CFL, 10_000, marks=pytest.mark.slow, id="18-twice-shipped")]
"""(jet speed m/s, CFL number u dt / dx, steps) of the stress tests: a 5 m/s jet at CFL 5, and
an 18 m/s jet at over twice the largest CFL number a shipped scene runs at (the limit the config
check enforces, fluidrl.solver.config.TESTED_CFL: dt 0.04 s at 160 x 96); 10^4 steps in the slow
lane, the first 10^3 of the CFL-5 run in the default one (same checks, same bounds)."""


@pytest.mark.parametrize(("speed", "cfl", "steps"), STRESS)
@pytest.mark.parametrize("top", ["open", "wall"])
def test_stability_at_large_cfl_with_jets_at_full_speed(top, speed, cfl, steps):
    """docs/validation.md case 9 without a body: dt = cfl dx / speed on the 160 x 96 scene, the
    jet at full speed, moving and tilting +-60 degrees for ``steps`` steps: all fields finite and the
    kinetic energy never above the initial plus what the jet injected.

    Then, jet off, in a closed box (through an open side fluid may carry energy in, so the
    open-ceiling scene is checked for the first part only): at CFL 5 the energy never rises, step
    by step, as for semi-Lagrangian advection followed by an orthogonal projection, which is
    dissipative. The default trapezoidal split is not that (half the pressure gradient goes through
    advection), and at twice the shipped CFL number it does gain energy without a source: measured
    over the 500 steps after the 10^4 jet steps, 258 steps rise, by up to 0.18 % each, and the
    energy peaks at 1.017 times its value when the jet stopped (over 500 steps after only 2000 jet
    steps: 171 rising steps, no rise above the first; with solver.pressure_split=plain no step
    rose). So at that point only the run's own bound (finite, below the initial plus the injected
    energy) is asserted for the jet-off phase, and the rise is printed."""
    base = SolverConfig()
    dt = cfl * base.dx / speed
    flow = cases.smoke_jet_flow(speed=speed)
    flow.top.kind = top
    sim = BatchSolver(dataclasses.replace(base, dt=dt), flow, 1)
    sim.jet_on[:] = 1.0
    injected = 0.0
    e0 = sim.weighted_kinetic_energy()[0]
    worst = -np.inf
    for k in range(steps):
        _drive_hard(sim, k, dt)
        sim.step(1)                       # raises BlowUpError on non-finite fields
        injected += float(sim.injected_energy[0])
        worst = max(worst, sim.kinetic_energy[0] - (e0 + injected))
    assert np.all(np.isfinite(sim.u)) and np.all(np.isfinite(sim.density))
    assert worst <= 0.0
    print(f"top={top}, {speed:g} m/s at CFL {cfl:g} (dt {dt:.4g} s): final KE {sim.kinetic_energy[0]:.3f}, injected "
          f"{injected:.1f}, worst excess {worst:.3e}, max speed {sim.max_speed[0]:.2f}")
    if top == "open":
        return
    sim.jet_on[:] = 0.0
    energies = []
    for _ in range(500 if steps >= 10_000 else 100):
        sim.step(1)
        energies.append(sim.kinetic_energy[0])
    increases = np.diff(energies)
    print(f"jet off: {int((increases > 1e-12 * energies[0]).sum())} of {len(increases)} steps rise, at most by "
          f"{increases.max() / energies[0]:.2e} of the energy; the largest energy {max(energies) / energies[0]:.4f} "
          f"and the last {energies[-1] / energies[0]:.4f} of the first")
    assert np.all(np.isfinite(energies)) and max(energies) <= e0 + injected
    if cfl <= 5.0:
        assert increases.max() <= 1e-12 * energies[0], increases.max()


# ----------------------------------------------------------------------------------------------
# 10. jet delivery: a free liquid jet keeps its exit speed, less what gravity takes (Bernoulli)
# ----------------------------------------------------------------------------------------------
def test_liquid_inflow_jet_delivers_its_speed_as_bernoulli_says():
    """A vertical liquid jet of the inflow model, 13 m/s at 80 x 48: its centreline speed at
    0.3, 0.5 and 1 m equals Bernoulli's sqrt(U^2 - 2 g h) for a free jet (any fluid-mechanics
    text, e.g. F. M. White, Fluid Mechanics, free jets), within 3 %: the jet is ~4 cells wide and
    stays inside its potential core (~5-6 widths, 1.2-1.4 m), where mixing does not yet slow the
    axis; the 3 % are what first-order numerical diffusion of a 4-cell profile can take over a
    metre's advection (measured: within 0.8 % at 80 x 48 and 160 x 96). The wind template, by contrast, delivers 0.5-0.9 U
    (the bench case jet_delivery), which is why the water games use this model."""
    from fluidrl.bench.cases import jet_delivery

    base = SolverConfig(nx=80, ny=48, width=5.0, height=3.0, dt=0.02, threads=1)
    out = jet_delivery(base, "liquid", "inflow", speed=13.0)
    for h, ratio in zip(out["heights"], out["axis"]):
        assert abs(ratio - 1.0) < 0.03, (h, out)
