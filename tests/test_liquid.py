"""Liquid with a free surface: validation cases 5, 6, 8 and 9 of docs/validation.md, liquid
jets with drains, the push-only coupling, periodic x, and what smoke must not pay for.

References: Gibou, Fedkiw, Cheng & Kang 2002 (ghost-fluid Dirichlet surface); Batty, Bertails &
Bridson 2007 (variational coupling, the wall-separating condition); Ritter 1892 / Stoker 1957
(dry-bed dam-break front speed 2 sqrt(g h0)); Archimedes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fluidrl.bench import cases
from fluidrl.solver import BatchSolver, Boundary, Disk, FlowSpec, PressureConfig, SolverConfig
from fluidrl.solver.config import TESTED_CFL, ConfigError
from fluidrl.solver.kernels import liquid as lk
from fluidrl.solver.spec import BodySpec, Box, JetSpec, LiquidSpec

G = 9.81


def _liquid(**changes) -> SolverConfig:
    return cases.liquid_config(SolverConfig(), **changes)


# ----------------------------------------------------------------------------------------------
# case 5: hydrostatic tank
# ----------------------------------------------------------------------------------------------
def test_hydrostatic_tank_stays_at_rest():
    """docs/validation.md case 5: a tank with a curved wall (a disk half buried in the floor, cut
    cells) and a flat surface at a height not aligned to the grid, 1000 steps, PCG tol 1e-8
    (the suite's default). Ghost-fluid p = 0 at the surface plus face weights make the linear
    hydrostatic pressure the exact discrete solution, so what is left is the solver's tolerance.
    Pass: max |u| <= 1e-8 sqrt(g H); p = g (H - y) at every liquid cell to 1e-6 relative; liquid
    area drift <= 0.1 %."""
    depth = 0.6137
    cfg = _liquid(nx=64, ny=48, width=2.0, height=1.5, dt=0.01, pressure=PressureConfig(method="mic0pcg", tol=1e-8))
    flow = FlowSpec(obstacles=[Disk(0.7, 0.1, 0.3)], liquid=LiquidSpec(depth=depth))
    sim = BatchSolver(cfg, flow, 1)
    v0 = sim.liquid_volume()[0]
    sim.step(1000)
    speed = max(np.abs(sim.u).max(), np.abs(sim.v).max())
    _, y = sim.cell_coordinates()
    liquid = (sim.level_set[0] < 0) & (sim._dinv[0, 1:-1, 1:-1] > 0)
    p_exact = G * (depth - y)
    p_err = np.abs(sim.pressure[0] - p_exact)[liquid].max() / (G * depth)
    drift = abs(sim.liquid_volume()[0] / v0 - 1.0)
    print(f"max |u| {speed:.2e} m/s (bound {1e-8 * math.sqrt(G * depth):.2e}), pressure error {p_err:.2e}, "
          f"area drift {drift:.2e}")
    assert speed <= 1e-8 * math.sqrt(G * depth)
    assert p_err <= 1e-6
    assert drift <= 1e-3


# ----------------------------------------------------------------------------------------------
# case 6: Archimedes
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("body", [
    BodySpec(shape="ball", radius=0.25, density_ratio=0.5),
    # a square floats flat only for ratios < 0.211 or > 0.789 (metacentric height > 0): 0.85
    BodySpec(shape="box", side=0.5, density_ratio=0.85),
    BodySpec(shape="cross", density_ratio=0.5),
], ids=["disk", "box", "cross"])
def test_floating_body_displaces_its_weight(body):
    """docs/validation.md case 6: a body released 0.2 x its half thickness off its equilibrium, at
    dx = 1/32 m (R = 8 dx for the disk), settles with its submerged area fraction equal to its
    density ratio (for the box: draft = ratio x side). Pass: within 0.02, the time average over
    the last 4 s of 8 s (the heave decays only by numerical dissipation)."""
    mean, std, sim = cases.floating_body(SolverConfig(), body)
    print(f"{body.shape}: submerged fraction {mean:.4f} +- {std:.4f} (expected {body.density_ratio}), "
          f"angle {sim.body_angle[0]:.3f} rad")
    assert abs(mean - body.density_ratio) <= 0.02


def test_neutral_body_in_liquid_stays_still():
    """docs/validation.md case 6: a neutral body (ratio 1) fully under the surface drifts
    <= 1e-6 sqrt(g R) over 500 steps: the per-axis masses balance the ghost-fluid pressure."""
    body = BodySpec(shape="ball", density_ratio=1.0, position=[2.43, 0.77])
    flow = FlowSpec(liquid=LiquidSpec(depth=1.6137), body=body)
    sim = BatchSolver(_liquid(), flow, 1)
    worst = 0.0
    for _ in range(500):
        sim.step(1)
        v = sim.body_state[0]
        worst = max(worst, math.hypot(v[3], v[4]) + abs(v[5]) * body.radius)
    bound = 1e-6 * math.sqrt(G * body.radius)
    print(f"neutral ball under a free surface: max drift speed {worst:.2e} m/s (bound {bound:.2e})")
    assert worst <= bound


# ----------------------------------------------------------------------------------------------
# case 8: dam break
# ----------------------------------------------------------------------------------------------
def test_dam_break_converges_and_obeys_the_ritter_bound():
    """docs/validation.md case 8: a column a x 2a on a free-slip floor at 16, 24 and 32 cells across a.
    Pass: the front at t sqrt(g/a) = 2 converges (each refinement moves it less than the last,
    as a first-order method's O(dx) error must); the late front speed stays below Ritter's
    2 sqrt(g h0); the volume equals the initial one to 1e-9 (the correction) and the level set's
    own drift, which the correction puts back, is under 5 % (measured: 1.3-2.9 %)."""
    runs = [cases.dam_break(SolverConfig(), n, t_scaled=(1.0, 1.5, 2.0)) for n in (16, 24, 32)]
    fronts = [r["fronts"][-1] for r in runs]
    print("dam break fronts x/a at t* = 2:", [f"{f:.3f}" for f in fronts],
          "late speeds:", [f"{r['speeds'][-1]:.2f}" for r in runs], f"bound {runs[0]['ritter_bound']:.2f} m/s",
          "level-set drift:", [f"{r['level_set_drift']:.3f}" for r in runs])
    assert abs(fronts[2] - fronts[1]) < abs(fronts[1] - fronts[0])
    for r in runs:
        assert max(r["speeds"]) < r["ritter_bound"]
        assert abs(r["volume_error"]) <= 1e-9
        assert abs(r["level_set_drift"]) <= 0.05


# ----------------------------------------------------------------------------------------------
# case 9: stability with a liquid jet hammering the ball
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("speed", "cfl", "steps"), [
    pytest.param(5.0, 5.0, 1000, id="5-cfl5-1e3"), pytest.param(5.0, 5.0, 10_000, marks=pytest.mark.slow, id="5-cfl5-1e4"),
    pytest.param(18.0, TESTED_CFL, 10_000, marks=pytest.mark.slow, id="18-twice-shipped")])
def test_liquid_jet_hammering_the_ball_at_large_cfl(speed, cfl, steps):
    """docs/validation.md case 9 with liquid: dt = cfl dx / speed at 160 x 96 (a 5 m/s jet at CFL
    5; an 18 m/s jet at over twice the largest CFL number a shipped scene runs at, with the
    extrapolation reaching CFL + 1 faces as SolverConfig.liquid asks), the jet at full speed
    sweeping under the ball, ``steps`` steps (10^4 in the slow lane, the first 10^3 of the CFL-5
    run in the default one), drains open. Pass: all
    fields finite; no liquid inside solids (no pressure unknown and no counted liquid where the
    open area is 0); liquid kinetic energy never above everything the flow was given (initial
    kinetic and potential energy plus the jet's injected kinetic energy plus the potential energy
    of the injected and corrected volume at the ceiling's height); body speed bounded by the
    jet speed scale; the volume reported."""
    base = SolverConfig()
    dt = cfl * base.dx / speed
    flow = cases.liquid_jet_flow(BodySpec(shape="ball", density_ratio=1.5), position=(1.5, 1.2), speed=speed)
    layers = max(base.liquid.extrapolation_layers, math.ceil(cfl) + 1)
    sim = BatchSolver(_liquid(dt=dt, liquid=dataclasses.replace(base.liquid, extrapolation_layers=layers)), flow, 1)
    sim.jet_on[:] = 1.0
    _, y = sim.cell_coordinates()
    height = sim.config.height

    def potential():
        area = sim._area[0, 1:-1, 1:-1]
        return float((sim.liquid_fraction()[0] * area * y).sum() * sim.dx**2 * G)

    def energy():
        return sim.kinetic_energy[0] + potential() + float(sim.effective_body_energy()[0])

    sim.diagnostics()
    e0 = energy()
    given, excess, vmax, volumes = 0.0, -np.inf, 0.0, []
    last_inj = last_corr = 0.0
    for k in range(steps):
        t = k * dt
        sim.jet_position[:, 0] = np.clip(sim.body_position[0, 0] + 0.3 * math.sin(2 * math.pi * t / 3.0), 0.2, 4.8)
        sim.jet_tilt[:, 0] = math.radians(60.0) * math.sin(2.0 * math.pi * t / 5.0)
        sim.step(1)
        st = sim.liquid_stats[0]
        # what the step gave the flow: the jet's kinetic energy, and the potential energy of any
        # volume the jet or the volume correction added (at most at the ceiling's height)
        added = (st[lk.LS_INJECTED] - last_inj) + abs(st[lk.LS_CORRECTION] - last_corr)
        last_inj, last_corr = st[lk.LS_INJECTED], st[lk.LS_CORRECTION]
        given += float(sim.injected_energy[0]) + G * height * added
        excess = max(excess, energy() - (e0 + given))
        volumes.append(st[lk.LS_VOLUME])
        vmax = max(vmax, math.hypot(*sim.body_velocity[0]))
    st = sim.liquid_stats[0]
    assert np.all(np.isfinite(sim.u)) and np.all(np.isfinite(sim.v)) and np.all(np.isfinite(sim.body_state))
    assert np.all(np.isfinite(sim.level_set))
    area = sim._area[0, 1:-1, 1:-1]
    unknown = sim._dinv[0, 1:-1, 1:-1] > 0
    assert not np.any(unknown & (area == 0.0))
    assert sim.liquid_volume()[0] <= area.sum() * sim.dx**2
    print(f"liquid case 9, {speed:g} m/s at CFL {cfl:g} (dt {dt:.4g} s): worst energy excess {excess:.1f} J (given {given:.0f} J), body speed <= {vmax:.2f} m/s, volume "
          f"{min(volumes):.3f}..{max(volumes):.3f} m^2, injected {st[lk.LS_INJECTED]:.1f}, drained "
          f"{st[lk.LS_DRAINED]:.1f}, level-set correction {st[lk.LS_CORRECTION]:.3f} m^2")
    assert excess <= 0.0
    assert vmax <= 2.0 * speed + math.sqrt(2 * G * height)


# ----------------------------------------------------------------------------------------------
# the push-only (wall-separating) condition
# ----------------------------------------------------------------------------------------------
def _kicked_ball(push_only: bool):
    cfg = cases.liquid_config(SolverConfig(), liquid=dataclasses.replace(SolverConfig().liquid, push_only=push_only))
    body = BodySpec(shape="ball", density_ratio=1.5, position=[2.5, 0.25])
    sim = BatchSolver(cfg, FlowSpec(liquid=LiquidSpec(depth=0.6137), body=body), 1)
    sim.step(20)

    def body_pressure():
        cells = tuple(sim._jcell[0, :sim._nj[0]].T)
        return float(sim._q[0][cells].min() * sim.dx / sim.dt)

    at_rest = body_pressure()
    sim.body_state[0, 4] = 3.0      # the ball is kicked upwards off the floor
    lows, resid = [], []
    for _ in range(10):
        sim.step(1)
        lows.append(body_pressure())
        resid.append(float(sim.pressure_residual[0]))
    return at_rest, min(lows), float(sim.body_state[0, 1]), max(resid)


def test_push_only_liquid_never_pulls_the_body():
    """Batty et al. 2007's wall-separating condition. A ball resting on the floor under still
    liquid feels only positive pressure; kicked upwards off the floor, the liquid under it would
    pull it back by suction (an unconstrained solve gives p well below 0 in the widening gap).
    With push_only the pressure at every liquid cell next to the body stays >= 0, the natural
    residual of the complementarity problem is <= 1e-6 (the pressure tolerance), and the ball
    rises clearly higher than without the condition."""
    rest_on, low_on, y_on, res_on = _kicked_ball(True)
    rest_off, low_off, y_off, _ = _kicked_ball(False)
    print(f"at rest: min body pressure {rest_on:.3f} / {rest_off:.3f} m^2/s^2; kicked: min {low_on:.3f} (push-only) "
          f"vs {low_off:.2f} (unconstrained), height after 10 steps {y_on:.3f} vs {y_off:.3f} m, "
          f"complementarity residual <= {res_on:.1e}")
    assert rest_on > 0.0 and rest_off > 0.0
    assert low_on >= 0.0
    assert low_off < -1.0
    assert res_on <= 1e-6
    assert y_on > y_off + 0.05


# ----------------------------------------------------------------------------------------------
# jets, drains, volume
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", ["ball", "cross"])
def test_jet_episode_volume_stays_bounded_and_accounted(shape):
    """A 500-step episode (10 s at Table 2's dt) of the moving, firing jet with the body and the
    two floor drains: the volume stays bounded (never above half the tank, never empty), and the
    books balance: volume = initial + injected - drained (to 1e-9 with the correction on), with
    the level set's own drift (what the correction put back) reported."""
    sim = BatchSolver(_liquid(), cases.liquid_jet_flow(BodySpec(shape=shape)), 1)
    v0 = float(sim.liquid_volume()[0])
    volumes = []
    for _ in range(500):
        cases.drive_jet(sim)
        sim.step(1)
        volumes.append(float(sim.liquid_volume()[0]))
    st = sim.liquid_stats[0]
    books = v0 + st[lk.LS_INJECTED] - st[lk.LS_DRAINED]
    print(f"{shape}: volume {min(volumes):.3f}..{max(volumes):.3f} m^2 (start {v0:.3f}), injected "
          f"{st[lk.LS_INJECTED]:.2f}, drained {st[lk.LS_DRAINED]:.2f}, level-set drift {st[lk.LS_CORRECTION]:.3f} m^2")
    assert max(volumes) <= 0.5 * sim.config.width * sim.config.height
    assert min(volumes) > 0.0
    assert abs(volumes[-1] - books) <= 1e-9 * books
    assert st[lk.LS_INJECTED] > 1.0 and st[lk.LS_DRAINED] > 1.0


def test_inflow_jet_injects_its_flux():
    """A liquid inflow jet needs no open side (the free surface is the outlet); its injected
    volume is the boundary flux 2 r U per second."""
    flow = FlowSpec(jets=[JetSpec(side="bottom", radius=0.12, speed=5.0, model="inflow")],
                    liquid=LiquidSpec(depth=0.1))
    sim = BatchSolver(_liquid(), flow, 1)
    sim.jet_on[:] = 1.0
    sim.step(50)
    injected = sim.liquid_stats[0, lk.LS_INJECTED]
    expected = 2 * 0.12 * 5.0 * 50 * sim.dt
    print(f"inflow: injected {injected:.3f} m^2, flux x time {expected:.3f} m^2")
    assert abs(injected - expected) <= 0.02 * expected


def test_observed_velocity_is_zero_outside_the_liquid():
    """paper Section 4.1: the controller's velocity field is zero outside the liquid."""
    sim = BatchSolver(_liquid(), cases.liquid_jet_flow(), 1)
    sim.jet_on[:] = 1.0
    sim.step(20)
    obs = sim.observed_velocity()[0]
    air = sim.level_set[0] >= 0.0
    assert np.all(obs[air] == 0.0)
    assert np.abs(obs[~air]).max() > 1.0


# ----------------------------------------------------------------------------------------------
# periodic x, batching, skipping, errors
# ----------------------------------------------------------------------------------------------
def test_periodic_liquid_is_shift_invariant():
    """Periodic x (the music scene's cylinder): the pool, a jet across the seam, the drain and
    the ball shifted by 40 cells give the same flow shifted by 40 cells. Splashing liquid
    amplifies differences (MIC(0)'s ordering is not shift invariant: 1e-7 m/s at tol 1e-6 after
    one step, 0.06 m/s after 30), so the solves run at tol 1e-12 for 25 steps."""
    def run(offset):
        dx = SolverConfig().dx
        flow = cases.liquid_jet_flow(BodySpec(shape="ball"), position=(2.5 + offset * dx, 1.0), periodic=True)
        d = flow.liquid.drains[0]
        flow.liquid.drains = [Box(d.x0 + offset * dx + 1.0, d.y0, d.x1 + offset * dx + 1.0, d.y1)]
        sim = BatchSolver(_liquid(pressure=PressureConfig(tol=1e-12)), flow, 1)
        sim.jet_on[:] = 1.0
        for k in range(25):
            sim.jet_position[:, 0] = (0.1 + offset * dx + 0.02 * k) % 5.0
            sim.step(1)
        return sim

    a, b = run(0), run(40)
    du = np.abs(np.roll(a.u[0, :, :-1], 40, axis=1) - b.u[0, :, :-1]).max()
    dphi = np.abs(np.roll(a.level_set[0], 40, axis=1) - b.level_set[0]).max()
    dy = abs(a.body_state[0, 1] - b.body_state[0, 1])
    print(f"periodic shift: max |du| {du:.1e} m/s, |dphi| {dphi:.1e} m, body height {dy:.1e} m")
    assert du <= 1e-8 and dphi <= 1e-8 and dy <= 1e-8


def test_batched_liquid_equals_single():
    flow = cases.liquid_jet_flow(BodySpec(shape="cross"))
    one = BatchSolver(_liquid(), flow, 1)
    many = BatchSolver(_liquid(threads=2), flow, 3)
    for sim in (one, many):
        sim.jet_on[:] = 1.0
        sim.step(30)
    assert np.abs(many.u[2] - one.u[0]).max() <= 1e-12
    assert np.abs(many.body_state[2] - one.body_state[0]).max() <= 1e-12


def test_smoke_carries_no_liquid():
    sim = BatchSolver(SolverConfig(), cases.smoke_jet_flow(), 1)
    assert "advect_level_set" not in sim.stages and "project" in sim.stages
    assert sim._ox.shape == (1, 1, 1) and sim._mark_u.shape == (1, 1, 1)
    with pytest.raises(AttributeError):
        _ = sim.level_set


@pytest.mark.parametrize("key,change", [
    ("solver.buoyancy", {"buoyancy": "reduced_gravity"}),
    ("solver.pressure_split", {"pressure_split": "trapezoidal"}),
    ("solver.pressure.method", {"pressure": PressureConfig(method="mgpcg")}),
])
def test_liquid_refuses_what_it_cannot_do(key, change):
    cfg = dataclasses.replace(_liquid(), **change)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        BatchSolver(cfg, FlowSpec(liquid=LiquidSpec(depth=0.5)), 1)



def test_the_float_valve_closes_the_spout_at_the_volume_it_is_given():
    """A closed 5 m x 3 m tank, no drains, a 14 m/s inflow jet always on (3.36 m^2/s, which fills
    the tank in ~4 s): with ``max_volume`` the spout closes at it, so the volume stops there
    (within one step's inflow, 2 r U dt, and the level set's own correction), the jet injects
    nothing while it is closed, and without it the volume goes past the same mark."""
    config = _liquid(nx=80, ny=48)
    jet = JetSpec(side="bottom", radius=0.12, speed=14.0, model="inflow")

    def run(max_volume: float, steps: int = 250):
        sim = BatchSolver(config, FlowSpec(jets=[jet], liquid=LiquidSpec(depth=0.3, max_volume=max_volume)), 1)
        sim.jet_on[:] = 1.0
        volumes, injected = [], []
        for _ in range(steps):
            sim.step(1)
            volumes.append(float(sim.liquid_volume()[0]))
            injected.append(float(sim.liquid_stats[0, lk.LS_INJECTED]))
        return np.array(volumes), np.array(injected)

    cap = 8.0
    volumes, injected = run(cap)
    per_step = 2 * jet.radius * jet.speed * config.dt
    closed = volumes[:-1] >= cap
    print(f"valve at {cap} m^2: largest volume {volumes.max():.3f} m^2, closed in {closed.sum()} of {len(closed)} steps")
    assert volumes.max() <= cap + 1.5 * per_step
    assert closed.sum() > 50
    assert np.all(np.diff(injected)[closed] == 0.0)
    assert run(0.0)[0].max() > cap + 2.0


@pytest.mark.parametrize("liquid,key", [
    (LiquidSpec(depth=5.0), "scene.liquid.depth"),
    (LiquidSpec(), "scene.liquid"),
    (LiquidSpec(depth=0.5, drains=[Box(1.0, 0.0, 0.5, 0.1)]), r"scene.liquid.drains\[0\]"),
    (LiquidSpec(depth=0.5, max_volume=1.0), "scene.max_liquid_volume"),
    (LiquidSpec(depth=0.5, max_volume=20.0), "scene.max_liquid_volume"),
])
def test_bad_liquid_spec_names_the_key(liquid, key):
    with pytest.raises(ConfigError, match=key):
        BatchSolver(_liquid(), FlowSpec(liquid=liquid), 1)


def test_periodic_y_liquid_is_refused():
    flow = FlowSpec(bottom=Boundary(kind="periodic"), top=Boundary(kind="periodic"), liquid=LiquidSpec(depth=0.5))
    with pytest.raises(ConfigError, match="scene.bottom.kind"):
        BatchSolver(_liquid(), flow, 1)


def test_liquid_solver_config_composes_and_runs():
    """conf/solver/liquid.yaml is the default solver plus the three settings a liquid needs."""
    from hydra import compose, initialize_config_module

    from fluidrl import app

    with initialize_config_module(app.CONFIG_MODULE, version_base="1.3"):
        cfg = compose("bench", overrides=["solver=liquid"])
    solver = app.solver_config(cfg.solver)
    assert (solver.buoyancy, solver.pressure_split, solver.pressure.method) == ("hydrostatic", "plain", "mic0pcg")
    assert (solver.nx, solver.ny, solver.dt) == (160, 96, 0.02)
    sim = BatchSolver(solver, FlowSpec(liquid=LiquidSpec(depth=0.5)), 1)
    sim.step(2)
    assert sim.stages[0] == "advect_level_set" and "project_liquid" in sim.stages


def test_liquid_projection_and_blow_up_dump(tmp_path):
    """set_velocity(project=True) projects over the liquid only (the air keeps no divergence
    that matters); a blown-up liquid dumps its level set and its books with the state."""
    from fluidrl.log.hdf5 import read_h5
    from fluidrl.solver.solver import BlowUpError

    cfg = _liquid(nx=64, ny=32, width=2.0, height=1.0, dt=0.01,
                  blowup=dataclasses.replace(SolverConfig().blowup, max_kinetic_energy=50.0, dump_dir=str(tmp_path)))
    sim = BatchSolver(cfg, FlowSpec(liquid=LiquidSpec(depth=0.5), name="liquid_blowtest"), 1)
    sim.set_velocity(lambda x, y: np.sin(np.pi * x) * np.cos(3 * y), lambda x, y: np.cos(2 * x) * y, project=True)
    div = sim.divergence()[0][(sim.level_set[0] < 0) & (sim._dinv[0, 1:-1, 1:-1] > 0)]
    assert np.abs(div).max() <= 1e-4
    sim.set_velocity(lambda x, y: 100.0 + 0.0 * x, lambda x, y: 0.0 * x)
    with pytest.raises(BlowUpError, match="liquid_blowtest") as info:
        sim.step(3)
    arrays, _ = read_h5(info.value.dump_path)
    assert arrays["level_set"].shape == sim._c.shape and "liquid_stats" in arrays


def _extrapolate_by_layers(f, g, w, layers, n_j, n_i, nx, periodic_x):
    """The extrapolation's definition, scanned over the whole grid once per layer: a face of
    layer k (open, not yet known, next to a face of a layer < k) becomes the mean of those
    neighbours; faces beyond the last layer are set to 0."""
    f = f.copy()
    mark = np.zeros(f.shape, np.int64)
    mark[1:n_j + 1, 1:n_i + 1] = g[1:n_j + 1, 1:n_i + 1] > 0.0
    n_i = nx if periodic_x else n_i
    for layer in range(2, layers + 2):
        new = []
        for j in range(1, n_j + 1):
            for i in range(1, n_i + 1):
                if mark[j, i] or w[j, i] == 0.0:
                    continue
                il, ir = i - 1, i + 1
                if periodic_x:
                    il, ir = (il - 1) % nx + 1, (ir - 1) % nx + 1
                vals = [f[jj, ii] for jj, ii in ((j, il), (j, ir), (j - 1, i), (j + 1, i)) if 0 < mark[jj, ii] < layer]
                if vals:
                    new.append((j, i, sum(vals) / len(vals)))
        for j, i, val in new:
            f[j, i] = val
            mark[j, i] = layer
    rest = (mark[1:n_j + 1, 1:n_i + 1] == 0) & (w[1:n_j + 1, 1:n_i + 1] > 0.0)
    f[1:n_j + 1, 1:n_i + 1][rest] = 0.0
    return f


@pytest.mark.parametrize("periodic", [False, True])
def test_extrapolation_visits_only_the_front_and_matches_the_layer_definition(periodic):
    """The kernel keeps a queue of the faces next to the last layer instead of scanning the grid
    once per layer; its result equals the layer-by-layer definition to the last bit, for the
    u-faces and the v-faces, with solid faces in the way and liquid across a periodic seam."""
    nx, ny, layers = 14, 11, 4
    rng = np.random.default_rng(3)
    u = rng.standard_normal((ny + 2, nx + 3))
    v = rng.standard_normal((ny + 3, nx + 2))
    gx = np.where(rng.uniform(size=u.shape) < 0.12, 1.0, 0.0)
    gy = np.where(rng.uniform(size=v.shape) < 0.12, 1.0, 0.0)
    wx = np.where(rng.uniform(size=u.shape) < 0.1, 0.0, 1.0)
    wy = np.where(rng.uniform(size=v.shape) < 0.1, 0.0, 1.0)
    gx[:, 1] = 1.0   # liquid at the seam
    want_u = _extrapolate_by_layers(u, gx, wx, layers, ny, nx + 1, nx, periodic)
    want_v = _extrapolate_by_layers(v, gy, wy, layers, ny + 1, nx, nx, periodic)
    mark_u, mark_v = np.zeros(u.shape, np.int8), np.zeros(v.shape, np.int8)
    lk.extrapolate_velocity(u, v, gx, gy, wx, wy, mark_u, mark_v, layers, nx, ny, periodic)
    cols = slice(1, nx + 1) if periodic else slice(1, nx + 2)
    np.testing.assert_array_equal(u[1:ny + 1, cols], want_u[1:ny + 1, cols])
    np.testing.assert_array_equal(v[1:ny + 2, 1:nx + 1], want_v[1:ny + 2, 1:nx + 1])
    assert (mark_u[1:ny + 1, cols] == layers + 1).any()   # the last layer was reached
