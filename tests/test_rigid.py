"""The two-way coupled rigid body: validation cases 6 (in smoke terms), 7 and 9 of
docs/validation.md, contacts, and what a scene without a body must not pay for.

Physics references: Batty, Bertails & Bridson 2007 (variational coupling, per-axis masses);
Lamb 1932, Hydrodynamics, sec. 92 (added mass of a circular cylinder = displaced fluid mass).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fluidrl.bench import cases
from fluidrl.solver import BatchSolver, Boundary, FlowSpec, JetSpec, PressureConfig, SolverConfig
from fluidrl.solver.config import TESTED_CFL, ConfigError
from fluidrl.solver.spec import BodySpec, Box

G = 9.81
PERIODIC = {side: Boundary(kind="periodic") for side in ("left", "right", "bottom", "top")}


def _periodic_box(n=128, size=4.0, tol=1e-10):
    return SolverConfig(nx=n, ny=n, width=size, height=size, gravity=0.0, pressure=PressureConfig(tol=tol))


# ----------------------------------------------------------------------------------------------
# case 6 in smoke terms: neutral buoyancy; heavier sinks, lighter rises
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", ["ball", "cross"])
@pytest.mark.parametrize("buoyancy", ["hydrostatic", "reduced_gravity"])
def test_neutral_body_stays_still(shape, buoyancy):
    """docs/validation.md case 6: a body of density ratio 1 in still fluid drifts <= 1e-6 sqrt(g R).

    With buoyancy=hydrostatic the fluid carries the full hydrostatic pressure and the body is held
    only by the discrete balance of the per-axis masses (and the fractions' centroid as the arm)
    against that pressure: this is the non-trivial check. The default reduced_gravity mode takes
    the hydrostatic part out analytically. Off-grid position and a tilt, at the default tol 1e-6,
    1000 steps. (The trapezoidal split is refused with hydrostatic buoyancy: see the solver.)"""
    body = BodySpec(shape=shape, density_ratio=1.0, position=[2.43, 1.37], angle=0.3)
    split = "plain" if buoyancy == "hydrostatic" else "trapezoidal"
    sim = BatchSolver(SolverConfig(buoyancy=buoyancy, pressure_split=split), FlowSpec(body=body), 1)
    reach = body.bounding_radius
    worst = 0.0
    for _ in range(1000):
        sim.step()
        v = sim.body_state[0]
        worst = max(worst, math.hypot(v[3], v[4]), abs(v[5]) * reach)
    bound = 1e-6 * math.sqrt(G * body.half_thickness)
    print(f"{shape} {buoyancy}: max drift speed {worst:.2e} m/s (bound {bound:.2e})")
    assert worst <= bound


@pytest.mark.parametrize("ratio,direction", [(1.5, -1.0), (0.5, 1.0)])
def test_heavier_sinks_lighter_rises_with_added_mass(ratio, direction):
    """A ball released from rest accelerates at (d_r - d_f) / (d_r + C_a d_f) g with the added
    mass coefficient C_a = 1 of a circular cylinder (Lamb sec. 92); the closed 5 x 3 m box adds a
    little blockage (C_a slightly above 1). Pass: first-step acceleration within 5 % of the
    unbounded value (R = 8 dx)."""
    sim = BatchSolver(SolverConfig(), FlowSpec(body=BodySpec(density_ratio=ratio, position=[2.5, 1.5])), 1)
    sim.step()
    accel = sim.body_state[0, 4] / sim.config.dt
    expected = -(ratio - 1.0) / (ratio + 1.0) * G   # positive up
    print(f"ratio {ratio}: first-step acceleration {accel:.4f} m/s^2, unbounded potential flow {expected:.4f}")
    assert np.sign(accel) == direction
    assert abs(accel - expected) <= 0.05 * abs(expected)
    sim.step(20)
    assert np.sign(sim.body_state[0, 1] - 1.5) == direction


# ----------------------------------------------------------------------------------------------
# case 7: two-way coupling conservation, heavy and light bodies
# ----------------------------------------------------------------------------------------------
def test_projection_conserves_fluid_plus_body_momentum():
    """docs/validation.md case 7: in a doubly periodic box without gravity or contacts, the coupled
    projection conserves fluid (face-weight sum) plus body (per-axis effective masses) momentum
    to <= 1e-8 relative. Both sums telescope exactly because w + s = 1 on every face, so only
    round-off remains. A random field, a moving, spinning cross."""
    body = BodySpec(shape="cross", density_ratio=2.0, position=[1.7, 2.2], angle=0.4, velocity=[0.3, -0.2],
                    angular_velocity=1.0)
    sim = BatchSolver(_periodic_box(tol=1e-6), FlowSpec(**PERIODIC, body=body), 1)
    rng = np.random.default_rng(0)
    sim.project()                       # rasterises the body: weights and masses at this position
    for trial in range(3):
        sim.u[...] = rng.normal(size=sim.u.shape)
        sim.u[:, :, -1] = sim.u[:, :, 0]
        sim.v[...] = rng.normal(size=sim.v.shape)
        sim.v[:, -1, :] = sim.v[:, 0, :]
        sim.body_velocity[...] = rng.normal(size=2)
        sim._fill_ghosts()
        before = sim.fluid_momentum()[0] + sim.body_momentum()[0]
        scale = np.abs(sim.u).sum() * sim.dx**2 + np.abs(sim.v).sum() * sim.dx**2
        div_before = np.abs(sim.divergence()).max()
        sim.project()
        after = sim.fluid_momentum()[0] + sim.body_momentum()[0]
        rel = np.abs(after - before).max() / scale
        print(f"trial {trial}: momentum before {before}, after {after}, relative change {rel:.2e}")
        assert rel <= 1e-8
        # docs/validation.md case 2's bound: max |div u| <= 10 tol max |div u*|
        assert np.abs(sim.divergence()).max() <= 10 * 1e-6 * div_before


def test_momentum_drift_over_whole_steps_is_reported():
    """docs/validation.md case 7, second part: over whole steps semi-Lagrangian advection and the
    re-rasterised body are not conservative. The drift over 100 steps of a ball crossing a
    periodic shear flow is reported; the bound checked is loose (a few per cent), as a guard
    against a coupling that leaks momentum wholesale."""
    body = BodySpec(density_ratio=1.5, position=[2.0, 2.0], velocity=[0.5, 0.2])
    sim = BatchSolver(_periodic_box(n=64, tol=1e-8), FlowSpec(**PERIODIC, body=body), 1)
    sim.set_velocity(lambda x, y: 0.5 + 0.2 * np.sin(2 * np.pi * y / 4.0), lambda x, y: 0.0 * x, project=True)
    p0 = sim.fluid_momentum()[0] + sim.body_momentum()[0]
    sim.step(100)
    p1 = sim.fluid_momentum()[0] + sim.body_momentum()[0]
    drift = np.abs(p1 - p0).max() / np.abs(p0).max()
    print(f"momentum over 100 steps: {p0} -> {p1}, relative drift {drift:.2e}")
    assert drift <= 0.05


@pytest.mark.parametrize("ratio", [0.01, 1.0, 1000.0])
def test_impulsive_flow_gives_the_added_mass_response(ratio):
    """A body at rest in a uniform stream U, projected once: potential flow gives it
    V = C_a / (ratio + C_a) U with C_a = 1 for a circular cylinder (Lamb sec. 92): a light body
    (0.01) is carried with the flow (V ~ U), a neutral one takes U / 2, a heavy one (1000) hardly
    moves. Blockage of the periodic cell (area fraction 1.2 %) raises C_a by ~2.5 %; the bound
    allows that plus the O(dx / R) geometry error at R = 8 dx: 3 % of U."""
    sim = BatchSolver(_periodic_box(), FlowSpec(**PERIODIC, body=BodySpec(density_ratio=ratio, position=[2.0, 2.0])), 1)
    sim.set_velocity(lambda x, y: 1.0 + 0.0 * x, lambda x, y: 0.0 * x)
    sim.project()
    v = sim.body_state[0, 3]
    expected = 1.0 / (ratio + 1.0)
    print(f"ratio {ratio}: V/U = {v:.5f}, potential flow {expected:.5f}")
    assert abs(v - expected) <= 0.03
    assert abs(sim.body_state[0, 4]) <= 1e-8


def test_heavy_body_moves_ballistically():
    """docs/validation.md case 7: a body of ratio 1000 thrown through still air follows the parabola
    of g (1 - 1/1000) (the trapezoidal position update is exact for constant acceleration); the
    fluid's added mass and drag act at the 1/1000 level. Pass: within 1 % of the displacement."""
    sim = BatchSolver(SolverConfig(), FlowSpec(body=BodySpec(density_ratio=1000.0, position=[1.0, 1.0],
                                                             velocity=[2.0, 3.0])), 1)
    sim.step(30)
    t = 30 * sim.config.dt
    a = G * (1.0 - 1e-3)
    exact = np.array([1.0 + 2.0 * t, 1.0 + 3.0 * t - 0.5 * a * t * t])
    err = np.hypot(*(sim.body_position[0] - exact))
    disp = np.hypot(*(exact - 1.0))
    print(f"ballistic: {sim.body_position[0]} vs {exact}, error {err:.2e} m over {disp:.3f} m")
    assert err <= 0.01 * disp


# ----------------------------------------------------------------------------------------------
# contacts
# ----------------------------------------------------------------------------------------------
def test_resting_ball_stays_put():
    """A heavy ball (ratio 1.5) resting on the floor of still air does not move or sink."""
    sim = BatchSolver(SolverConfig(), FlowSpec(body=BodySpec(density_ratio=1.5, position=[2.5, 0.25])), 1)
    sim.step(300)
    assert np.abs(sim.body_position[0] - [2.5, 0.25]).max() <= 1e-9
    assert np.abs(sim.body_state[0, 3:]).max() <= 1e-9
    assert sim.contact_touched[0, sim.contact_targets.index("bottom")] == 1.0
    assert sim.max_speed[0] <= 1e-9


def test_drop_bounces_with_the_set_restitution():
    """A heavy ball (ratio 1000, air effects ~1e-3) dropped 1 m onto the floor: at the impact the
    normal speed is reversed and scaled by the restitution e = 0.6 exactly; the rebound reaches
    e^2 h within 5 % (the impact falls inside a step, so the discrete rebound height is off by
    up to v dt / h ~ 3 %)."""
    e, h = 0.6, 1.0
    sim = BatchSolver(SolverConfig(), FlowSpec(body=BodySpec(density_ratio=1000.0, restitution=e,
                                                             position=[2.5, 0.25 + h])), 1)
    bottom = sim.contact_targets.index("bottom")
    ys, impact = [], None
    for _ in range(60):
        sim.step()
        ys.append(sim.body_position[0, 1])
        if impact is None and sim.contact_touched[0, bottom]:
            impact = (sim.contact_approach[0, bottom], sim.contact_impulse[0, bottom])
    approach, impulse = impact
    print(f"impact speed {approach:.4f} m/s (free fall {math.sqrt(2 * G * h):.4f}), impulse {impulse:.4f}")
    assert abs(approach - math.sqrt(2 * G * h)) <= 0.05 * math.sqrt(2 * G * h)
    assert impulse == pytest.approx((1.0 + e) * approach, rel=1e-9)
    ys = np.array(ys)
    k = int(np.argmin(ys[:40]))
    rebound = ys[k:].max() - 0.25
    print(f"rebound {rebound:.4f} m, e^2 h = {e * e * h:.4f} m")
    assert abs(rebound - e * e * h) <= 0.05 * e * e * h


def test_ceiling_mirrors_the_vertical_velocity():
    """The competitive game's ceiling: with mirror_sides=[top] the vertical velocity at the impact
    is reflected exactly and the horizontal one kept (no friction)."""
    sim = BatchSolver(SolverConfig(), FlowSpec(body=BodySpec(density_ratio=1000.0, mirror_sides=["top"],
                                                             friction=0.5, position=[2.5, 2.5],
                                                             velocity=[1.0, 4.0])), 1)
    top = sim.contact_targets.index("top")
    for _ in range(20):
        sim.step()
        if sim.contact_touched[0, top]:
            break
    else:
        pytest.fail("the ball never reached the ceiling")
    approach = sim.contact_approach[0, top]
    assert sim.contact_impulse[0, top] == pytest.approx(2.0 * approach, rel=1e-9)
    assert sim.body_velocity[0, 1] < 0.0


@pytest.mark.parametrize("shape", ["ball", "cross"])
def test_fast_body_never_tunnels_through_a_thin_board(shape):
    """A body thrown at 20 m/s (four times the jets' speed scale; 0.4 m per step) at a 0.1 m
    thick board stays on its side: the sub-steps never move it more than half the thinnest part.
    The event names the board."""
    board = Box(2.45, 0.0, 2.55, 1.8, name="board")
    body = BodySpec(shape=shape, density_ratio=5.0, restitution=0.5, position=[1.5, 1.0], velocity=[20.0, 0.0],
                    angular_velocity=3.0)
    sim = BatchSolver(SolverConfig(gravity=0.0), FlowSpec(obstacles=[board], body=body), 1)
    hit = False
    for _ in range(40):
        sim.step()
        hit = hit or sim.contact_touched[0, sim.contact_targets.index("board")] == 1.0
        assert sim.body_position[0, 0] < 2.45
    assert hit


# ----------------------------------------------------------------------------------------------
# forces and torques
# ----------------------------------------------------------------------------------------------
def test_cross_rotates_the_way_the_jet_torque_says():
    """A floor jet under the cross's right arm (0.3 m right of the centre) pushes that arm up: the
    pressure torque is counter-clockwise (positive) and the cross spins counter-clockwise."""
    flow = FlowSpec(top=Boundary(kind="open"), jets=[JetSpec(side="bottom")],
                    body=BodySpec(shape="cross", density_ratio=1.5, position=[2.5, 0.8]))
    sim = BatchSolver(SolverConfig(gravity=0.0), flow, 1)
    sim.jet_position[:] = 2.8
    sim.jet_on[:] = 1.0
    torque = []
    for _ in range(40):
        sim.step()
        torque.append(sim.body_force[0, 2])
    print(f"mean torque {np.mean(torque):.4f} N, omega {sim.body_angular_velocity[0]:.3f} rad/s")
    assert np.mean(torque) > 0.0
    assert sim.body_angular_velocity[0] > 0.1
    # mirrored: jet under the left arm
    sim2 = BatchSolver(SolverConfig(gravity=0.0), flow, 1)
    sim2.jet_position[:] = 2.2
    sim2.jet_on[:] = 1.0
    sim2.step(40)
    assert sim2.body_angular_velocity[0] == pytest.approx(-sim.body_angular_velocity[0], rel=1e-6, abs=1e-9)


def test_reported_force_is_buoyancy_plus_added_mass_reaction():
    """At release the pressure force on a ball equals its buoyancy d_f A g plus the added-mass
    reaction C_a d_f A a (Lamb sec. 92), reported the same in both buoyancy modes."""
    forces = []
    for mode in ("reduced_gravity", "hydrostatic"):
        sim = BatchSolver(SolverConfig(buoyancy=mode, pressure_split="plain", pressure=PressureConfig(tol=1e-10)),
                          FlowSpec(body=BodySpec(density_ratio=1.5, position=[2.5, 1.5])), 1)
        sim.step()
        forces.append(sim.body_force[0].copy())
    a = -sim.body_state[0, 4] / sim.config.dt
    area = math.pi * 0.25**2
    expected = area * G + area * a
    print(f"force {forces}, expected Fy {expected:.4f}")
    assert forces[0][1] == pytest.approx(expected, rel=0.03)
    assert np.allclose(forces[0], forces[1], rtol=1e-4, atol=1e-6)


# ----------------------------------------------------------------------------------------------
# case 9 with a body
# ----------------------------------------------------------------------------------------------
def _board_clearance(sim, board, b=0):
    """Smallest signed gap (m) between member b's body and a box obstacle (negative: overlap)."""
    cx, cy = 0.5 * (board.x0 + board.x1), 0.5 * (board.y0 + board.y1)
    hx, hy = 0.5 * (board.x1 - board.x0), 0.5 * (board.y1 - board.y0)

    def box_sdf(p):
        q = np.abs(p - [cx, cy]) - [hx, hy]
        return np.hypot(*np.maximum(q, 0.0).T) + np.minimum(q.max(axis=-1), 0.0)

    body = sim.flow.body
    if body.shape == "ball":
        return float(box_sdf(sim.body_position[b][None])[0] - body.radius)
    outline = sim.body_outline()[b]
    corners = np.array([[board.x0, board.y0], [board.x1, board.y0], [board.x0, board.y1], [board.x1, board.y1]])
    th = sim.body_angle[b]
    rel = corners - sim.body_position[b]
    local = np.stack([np.cos(th) * rel[:, 0] + np.sin(th) * rel[:, 1], -np.sin(th) * rel[:, 0] + np.cos(th) * rel[:, 1]], 1)
    a, w = body.arm_length, 0.5 * body.arm_width

    def bar(p, ex, ey):
        q = np.abs(p) - [ex, ey]
        return np.hypot(*np.maximum(q, 0.0).T) + np.minimum(q.max(axis=-1), 0.0)

    inside_cross = np.minimum(bar(local, a, w), bar(local, w, a))
    return float(min(box_sdf(outline).min(), inside_cross.min()))


STRESS = [pytest.param(5.0, 5.0, 1000, id="5-cfl5-1e3"),
          pytest.param(5.0, 5.0, 10_000, marks=pytest.mark.slow, id="5-cfl5-1e4"),
          pytest.param(18.0, TESTED_CFL, 10_000, marks=pytest.mark.slow, id="18-twice-shipped")]
"""(jet speed m/s, CFL number, steps): as tests/test_validation.py's stress test."""


@pytest.mark.parametrize(("speed", "cfl", "steps"), STRESS)
@pytest.mark.parametrize("shape", ["ball", "cross"])
def test_stability_with_body_at_large_cfl(shape, speed, cfl, steps):
    """docs/validation.md case 9 with a body: dt = cfl dx / speed at 160 x 96, the jet at full
    speed sweeping and tilting under the body, with the ball games' guard-board (0.1 m thick, 1 m
    high) in the way, ``steps`` steps: everything finite; fluid plus body energy (kinetic plus the net
    weight's potential, in the solver's effective masses) never above the initial plus what the
    jet injected; body speed bounded by the jet speed scale; the body never inside a wall or the
    board (beyond the 0.01 dx contact slop)."""
    base = SolverConfig()
    dt = cfl * base.dx / speed
    board = Box(2.45, 0.0, 2.55, 1.0, name="board")
    flow = cases.smoke_jet_flow(speed=speed)
    flow.obstacles = [board]
    flow.body = BodySpec(shape=shape, density_ratio=1.5, position=[1.5, 1.2])
    sim = BatchSolver(dataclasses.replace(base, dt=dt), flow, 1)
    sim.jet_on[:] = 1.0

    def energy():
        return sim.kinetic_energy[0] + sim.effective_body_energy()[0]

    sim.diagnostics()
    e0 = energy()
    injected, worst, vmax, lowest, gap = 0.0, -np.inf, 0.0, np.inf, np.inf
    reach = flow.body.bounding_radius
    touched = 0
    for k in range(steps):
        t = k * dt
        sim.jet_position[:, 0] = np.clip(sim.body_position[0, 0] + 0.3 * math.sin(2 * math.pi * t / 3.0), 0.2, 4.8)
        sim.jet_tilt[:, 0] = math.radians(60.0) * math.sin(2.0 * math.pi * t / 5.0)
        sim.step(1)
        injected += float(sim.injected_energy[0])
        worst = max(worst, energy() - (e0 + injected))
        vmax = max(vmax, math.hypot(*sim.body_velocity[0]) + abs(sim.body_angular_velocity[0]) * reach)
        outline = sim.body_outline()[0]
        lowest = min(lowest, outline[:, 0].min(), sim.config.width - outline[:, 0].max(), outline[:, 1].min())
        if abs(sim.body_position[0, 0] - 2.5) < reach + 0.1:
            gap = min(gap, _board_clearance(sim, board))
        touched += int(sim.contact_touched[0, sim.contact_targets.index("board")])
    assert np.all(np.isfinite(sim.u)) and np.all(np.isfinite(sim.body_state))
    print(f"{shape}, {speed:g} m/s at CFL {cfl:g} (dt {dt:.4g} s): worst energy excess {worst:.3e} J (injected {injected:.1f}), body speed <= {vmax:.2f} m/s, "
          f"closest approach of the outline to a wall {lowest:.2e} m, to the board {gap:.2e} m "
          f"({touched} steps touching it)")
    assert worst <= 0.0
    assert vmax <= 2.0 * speed
    assert lowest >= -0.02 * sim.dx     # the contact slop is 0.01 dx
    assert gap >= -0.02 * sim.dx


def test_cross_thrown_into_the_board_corners_at_large_cfl_stays_out():
    """The contact of case 9 with a body, short: at twice the shipped CFL (dt = TESTED_CFL dx /
    18 m/s = 0.04 s at 160 x 96), 8 members each throw the cross 40 times from still fluid at one of
    the guard-board's top corners (5.6 to 8 m/s, any angle, up to 8 rad/s of spin), 6 steps a throw:
    after every step no corner of the cross is inside the board, nor a corner of the board inside
    the cross, beyond the bound of the slow test. A cross's tip in the board's corner is a pair of
    contacts with normals up to 180 degrees apart, which the position projection must clear too."""
    base = SolverConfig()
    dt = TESTED_CFL * base.dx / 18.0
    board = Box(2.45, 0.0, 2.55, 1.0, name="board")
    flow = cases.smoke_jet_flow(speed=18.0)
    flow.obstacles = [board]
    flow.body = BodySpec(shape="cross", density_ratio=1.5, position=[1.5, 1.2])
    B = 8
    sim = BatchSolver(dataclasses.replace(base, dt=dt), flow, B)
    rng = np.random.default_rng(0)
    members = np.arange(B)
    worst, touched = np.inf, 0
    for _ in range(40):
        side = rng.choice([-1.0, 1.0], B)           # the board's left or right top corner
        rise = rng.uniform(0.15, 1.3, B)            # the approach's angle above the horizontal
        reach = rng.uniform(0.55, 0.7, B)           # start, m from the corner
        speed = rng.uniform(5.6, 8.0, B)
        throw = np.stack([2.5 + side * (0.05 + reach * np.cos(rise)), 1.0 + reach * np.sin(rise),
                          rng.uniform(0.0, 2.0 * np.pi, B), -side * speed * np.cos(rise), -speed * np.sin(rise),
                          rng.uniform(-8.0, 8.0, B)], axis=1)
        sim.reset_members(members, body_state=throw)
        for _ in range(6):
            sim.step(1)
            worst = min(worst, min(_board_clearance(sim, board, b) for b in members))
            touched += int(sim.contact_touched[:, sim.contact_targets.index("board")].sum())
    assert np.all(np.isfinite(sim.u)) and np.all(np.isfinite(sim.body_state))
    print(f"closest approach of the cross to the board {worst / sim.dx:.4f} dx ({touched} member steps touching it)")
    assert touched > 0
    assert worst >= -0.02 * sim.dx     # the contact slop is 0.01 dx


# ----------------------------------------------------------------------------------------------
# skipping, batching, errors
# ----------------------------------------------------------------------------------------------
def test_flow_without_body_allocates_no_coupling():
    sim = BatchSolver(SolverConfig(nx=32, ny=32, width=1.0, height=1.0), FlowSpec(), 2)
    assert "project_coupled" not in sim.stages and "rigid_body_predict" not in sim.stages
    assert sim._sx.shape == (2, 1, 1) and sim._jval.shape == (2, 1, 3)
    sim_b = BatchSolver(SolverConfig(nx=32, ny=32, width=1.0, height=1.0),
                        FlowSpec(body=BodySpec(radius=0.1, position=[0.5, 0.5])), 2)
    assert "project_coupled" in sim_b.stages and "project" not in sim_b.stages
    assert sim_b._sx.shape == (2, 34, 34)


def test_batched_body_equals_single():
    """Each member of a batch evolves exactly as the same simulation alone (serial vs parallel)."""
    flow = cases.smoke_jet_flow()
    flow.body = BodySpec(shape="cross", density_ratio=1.5, position=[2.5, 1.0])
    batch = BatchSolver(SolverConfig(), flow, 3)
    single = BatchSolver(SolverConfig(), flow, 1)
    for sim in (batch, single):
        sim.jet_on[:] = 1.0
    batch.jet_position[:, 0] = [2.0, 2.6, 3.0]
    single.jet_position[:, 0] = 2.6
    for _ in range(30):
        batch.step()
        single.step()
    assert np.array_equal(batch.body_state[1], single.body_state[0])
    assert np.array_equal(batch.u[1], single.u[0])
    assert not np.array_equal(batch.body_state[0], batch.body_state[1])


def test_body_too_large_for_a_periodic_domain_is_refused():
    with pytest.raises(ConfigError, match="solver.pressure_split"):
        BatchSolver(SolverConfig(buoyancy="hydrostatic"), FlowSpec(body=BodySpec()), 1)
    with pytest.raises(ConfigError, match="scene.body"):
        BatchSolver(SolverConfig(nx=16, ny=16, width=1.0, height=1.0),
                    FlowSpec(**PERIODIC, body=BodySpec(radius=0.4, position=[0.5, 0.5])), 1)
    with pytest.raises(ConfigError, match="scene.body.density_ratio"):
        FlowSpec(body=BodySpec(density_ratio=-1.0)).validate()


def test_body_crossing_a_periodic_seam_is_the_same_body():
    """The music scene's cylinder: in a domain periodic in x a body straddling the seam has the
    same fractions, masses and J as the same body shifted by half the domain (a whole number of
    cells), and a heavy body coasts across the seam without a jolt."""
    per = {"left": Boundary(kind="periodic"), "right": Boundary(kind="periodic")}
    cfg = SolverConfig(gravity=0.0)
    sims = [BatchSolver(cfg, FlowSpec(**per, body=BodySpec(shape="cross", density_ratio=2.0, position=[x, 1.5],
                                                           angle=0.4)), 1)
            for x in (0.02, 0.02 + 0.5 * cfg.width)]
    a, b = sims
    assert np.allclose(a.body_mass[:, :5], b.body_mass[:, :5], rtol=1e-12, atol=0)
    shift = cfg.nx // 2
    assert np.allclose(np.roll(a.face_weight_x[0][:, :-1], shift, axis=1), b.face_weight_x[0][:, :-1], atol=1e-12)
    assert np.allclose(np.roll(a.face_weight_y[0], shift, axis=1), b.face_weight_y[0], atol=1e-12)
    coast = BatchSolver(cfg, FlowSpec(**per, body=BodySpec(density_ratio=1000.0, position=[4.6, 1.5],
                                                           velocity=[3.0, 0.0])), 1)
    xs, vs = [], []
    for _ in range(20):
        coast.step()
        xs.append(coast.body_position[0, 0])
        vs.append(coast.body_velocity[0, 0])
    assert min(xs) < 0.5 and max(xs) > 4.6          # it wrapped
    assert np.all(np.abs(np.diff(vs)) <= 1e-3 * 3.0)  # no jolt at the seam
    assert abs(coast.body_velocity[0, 1]) <= 1e-6


@pytest.mark.parametrize("buoyancy", ["reduced_gravity", "hydrostatic"])
@pytest.mark.parametrize("shape", ["ball", "cross"])
def test_resting_body_stays_put_in_both_buoyancy_modes(shape, buoyancy):
    """A heavy body resting on the floor of a closed box of still fluid stays put and leaves the
    fluid still, also when the pressure solve carries the hydrostatic pressure (the contact then
    has to expect the solve's buoyancy), and for a cross standing on a bar end, whose flat face
    seals cells against the floor (J^T 1 != 0: the system is then not singular). Bound: case 6's
    drift speed 1e-6 sqrt(g R), at tol 1e-8 so that the solve's residual does not sit at the
    bound's own level (the hydrostatic ball: 4e-7 m/s at tol 1e-6, 4e-9 at 1e-8). The cross on its
    sealed bar end creeps at ~5e-7 m/s at either tolerance (measured over 1000 steps: a steady
    3.6e-7 m/s sideways and 9e-7 rad/s, 7 um in 20 s), inside the bound."""
    body = BodySpec(shape=shape, density_ratio=1.5, position=[2.5, 0.25 if shape == "ball" else 0.4])
    split = "plain" if buoyancy == "hydrostatic" else "trapezoidal"
    sim = BatchSolver(SolverConfig(buoyancy=buoyancy, pressure_split=split, pressure=PressureConfig(tol=1e-8)),
                      FlowSpec(body=body), 1)
    start = sim.body_position[0].copy()
    reach = body.bounding_radius
    worst = 0.0
    for _ in range(100):
        sim.step()
        v = sim.body_state[0]
        worst = max(worst, math.hypot(v[3], v[4]), abs(v[5]) * reach)
    moved = np.abs(sim.body_position[0] - start).max()
    bound = 1e-6 * math.sqrt(G * body.half_thickness)      # case 6's drift bound
    print(f"{shape} {buoyancy}: moved {moved:.2e} m, speed <= {worst:.2e} m/s (bound {bound:.2e}), "
          f"fluid max speed {sim.max_speed[0]:.2e} m/s, |J^T 1| = {sim.body_mass[0, 5]:.3g}")
    assert worst <= bound
    assert moved <= bound * 100 * sim.config.dt
    assert sim.max_speed[0] <= 1e-4


def test_body_sealing_cells_against_a_wall_keeps_the_projection_exact():
    """A cross standing on a bar end seals the cells under that end (floor below, body on the
    other three faces). Their wall-side boundary carries no fluid flux, so J^T 1 != 0 and the
    closed box's system is not singular; projecting out the constant would leave a uniform
    divergence behind. docs/validation.md case 2's bound must still hold."""
    body = BodySpec(shape="cross", density_ratio=1.5, position=[2.5, 0.4])
    sim = BatchSolver(SolverConfig(pressure=PressureConfig(tol=1e-10)), FlowSpec(body=body), 1)
    assert sim.body_mass[0, 5] > 0.5
    rng = np.random.default_rng(1)
    sim.u[...] = rng.normal(size=sim.u.shape)
    sim.v[...] = rng.normal(size=sim.v.shape)
    sim._fill_ghosts()
    before = np.abs(sim.divergence()).max()
    sim.project()
    after = np.abs(sim.divergence()).max()
    print(f"max |div| {before:.3e} -> {after:.3e}")
    assert after <= 10 * 1e-10 * before * 10   # tol 1e-10 on ||r||/||b||; max norm within sqrt-ish of it


def test_light_fast_body_never_tunnels():
    """A light ball (ratio 0.05, R = 0.1 m) thrown at 20 m/s at a 0.1 m board: the fluid brakes it
    hard in the first solve, so the step's mean velocity (what moves it) is far above its end
    velocity; the sub-steps must follow the former."""
    board = Box(1.0, 0.0, 1.1, 3.0, name="board")
    body = BodySpec(radius=0.1, density_ratio=0.05, position=[0.5, 1.5], velocity=[20.0, 0.0])
    sim = BatchSolver(SolverConfig(gravity=0.0), FlowSpec(obstacles=[board], body=body), 1)
    for _ in range(10):
        sim.step()
        assert sim.body_position[0, 0] <= 1.0 - 0.1 + 0.02 * sim.dx


def test_obstacle_across_a_periodic_seam_covers_both_sides():
    per = {"left": Boundary(kind="periodic"), "right": Boundary(kind="periodic")}
    cfg = SolverConfig(nx=64, ny=32, width=2.0, height=1.0)
    across = BatchSolver(cfg, FlowSpec(**per, obstacles=[Box(-0.1, 0.4, 0.1, 0.6)]), 1)
    inside = BatchSolver(cfg, FlowSpec(**per, obstacles=[Box(0.9, 0.4, 1.1, 0.6)]), 1)
    shift = cfg.nx // 2
    assert np.allclose(np.roll(across.face_weight_x[0][:, :-1], shift, axis=1), inside.face_weight_x[0][:, :-1],
                       rtol=0, atol=1e-12)
    assert np.allclose(np.roll(across.face_weight_y[0], shift, axis=1), inside.face_weight_y[0], rtol=0, atol=1e-12)


def test_both_pressure_solvers_move_the_body_alike():
    """MIC(0)-PCG refactors its preconditioner from the moved weights each step, MGPCG re-coarsens
    its levels: at the same tolerance both give the same coupled motion (to ~tol)."""
    runs = []
    for method in ("mgpcg", "mic0pcg"):
        flow = cases.smoke_body_flow(BodySpec(shape="cross"))
        sim = BatchSolver(SolverConfig(pressure=PressureConfig(method=method, tol=1e-9)), flow, 1)
        sim.jet_on[:] = 1.0
        sim.jet_position[:, 0] = 2.6
        sim.step(30)
        runs.append(sim.body_state[0].copy())
    print(f"MGPCG {runs[0]}, MIC(0) {runs[1]}")
    assert np.allclose(runs[0], runs[1], rtol=0, atol=1e-6)
