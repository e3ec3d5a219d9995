"""Validation and benchmark problems (``docs/validation.md``), used by the tests and the bench.

Each function builds its problem from a base :class:`SolverConfig` (whose numerical choices it
keeps: advection scheme, pressure solver and tolerance, precision) and returns the measured
error with the run's wall time. Sources are cited per function.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from fluidrl.solver import BatchSolver, Boundary, FlowSpec, JetSpec, SolverConfig
from fluidrl.solver.solver import advect_passive
from fluidrl.solver.spec import BodySpec, Box, LiquidSpec

DATA_DIR = Path(__file__).resolve().parent / "data"
"""Reference tables shipped with the package (``fluidrl/bench/data``), each citing its source in its
first line."""


def reference_table(name: str) -> np.ndarray:
    """A CSV table of ``fluidrl/bench/data``: its numeric rows (the ``#`` source line and the column
    header are skipped)."""
    path = DATA_DIR / name
    with open(path) as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))[1:]
    return np.array([[float(x) for x in r] for r in rows])


# ----------------------------------------------------------------------------------------------
# 1. advection order: a Gaussian in rigid rotation
# ----------------------------------------------------------------------------------------------
def advection_rotation(n: int, scheme: str, clamp: bool = True, cfl: float = 0.5, sigma: float = 0.1):
    """Validation case 1: a Gaussian (sigma 0.1) at (0.5, 0.75) in rigid rotation about the centre
    of [0, 1]^2 for one turn at CFL 0.5 (at the fastest corner speed). Exact answer: the initial field.

    Returns dict(l1, max_value, max_initial, seconds, steps).
    """
    dx = 1.0 / n
    omega = 2.0 * math.pi
    _xu, yu = np.meshgrid(np.arange(n + 1) * dx, (np.arange(n) + 0.5) * dx)
    xv, _yv = np.meshgrid((np.arange(n) + 0.5) * dx, np.arange(n + 1) * dx)
    u = -omega * (yu - 0.5)
    v = omega * (xv - 0.5)
    xc, yc = np.meshgrid((np.arange(n) + 0.5) * dx, (np.arange(n) + 0.5) * dx)
    f0 = np.exp(-((xc - 0.5) ** 2 + (yc - 0.75) ** 2) / (2.0 * sigma**2))
    speed = omega * 0.5 * math.sqrt(2.0)
    steps = math.ceil(1.0 / (cfl * dx / speed))
    t0 = time.perf_counter()
    f = advect_passive(f0, u, v, 1.0 / steps, dx, steps, scheme, clamp)
    seconds = time.perf_counter() - t0
    return {"l1": float(np.abs(f - f0).mean()), "max_value": float(f.max()), "max_initial": float(f0.max()),
            "seconds": seconds, "steps": steps}


# ----------------------------------------------------------------------------------------------
# 4. Taylor-Green vortex
# ----------------------------------------------------------------------------------------------
def taylor_green(base: SolverConfig, n: int, nu: float = 0.01, t_end: float = 2.0, cfl: float = 0.5):
    """Validation case 4: u = sin x cos y, v = -cos x sin y on the doubly periodic [0, 2 pi]^2;
    the exact solution decays as exp(-2 nu t), its energy as exp(-4 nu t) (Taylor & Green 1937).

    Returns dict(l2, energy_ratio (numerical / exact energy decay), seconds, steps, seconds_per_sim_second).
    """
    length = 2.0 * math.pi
    dx = length / n
    steps = math.ceil(t_end / (cfl * dx))
    cfg = dataclasses.replace(base, nx=n, ny=n, width=length, height=length, dt=t_end / steps,
                   viscosity=dataclasses.replace(base.viscosity, nu=nu))
    per = Boundary(kind="periodic")
    sim = BatchSolver(cfg, FlowSpec(left=per, right=per, bottom=per, top=per, name="taylor_green"), 1)
    sim.set_velocity(lambda x, y: np.sin(x) * np.cos(y), lambda x, y: -np.cos(x) * np.sin(y))
    e0 = sim.weighted_kinetic_energy()[0]
    sim.step(1)  # compile outside the clock
    t0 = time.perf_counter()
    sim.step(steps - 1)
    seconds = time.perf_counter() - t0
    decay = math.exp(-2.0 * nu * t_end)
    (xu, yu), (xv, yv) = sim.face_coordinates()
    eu = sim.u[0][:, :-1] - decay * (np.sin(xu) * np.cos(yu))[:, :-1]
    ev = sim.v[0][:-1, :] + decay * (np.cos(xv) * np.sin(yv))[:-1, :]
    l2 = math.sqrt((np.sum(eu**2) + np.sum(ev**2)) / (2 * n * n))
    ratio = sim.weighted_kinetic_energy()[0] / e0 / math.exp(-4.0 * nu * t_end)
    return {"l2": l2, "energy_ratio": float(ratio), "seconds": seconds, "steps": steps,
            "seconds_per_sim_second": seconds * steps / max(steps - 1, 1) / t_end,
            "pressure_iterations": int(sim.pressure_iterations[0])}


# ----------------------------------------------------------------------------------------------
# 3. lid-driven cavity
# ----------------------------------------------------------------------------------------------
def ghia_reference(re: int):
    """Ghia, Ghia & Shin 1982 (J. Comput. Phys. 48:387) Tables I-II: (y, u(0.5, y)), (x, v(x, 0.5)).
    The Re = 400 point v(0.9063) is excluded (a suspected misprint, see ``docs/validation.md``)."""
    col = {100: 1, 400: 2}[re]
    out = []
    for name in ("ghia1982_u_vertical_centerline_re100_re400.csv", "ghia1982_v_horizontal_centerline_re100_re400.csv"):
        out.append(reference_table(name)[:, [0, col]])
    u_ref, v_ref = out
    if re == 400:
        v_ref = v_ref[~np.isclose(v_ref[:, 0], 0.9063)]
    return u_ref, v_ref


def lid_driven_cavity(base: SolverConfig, n: int, re: int, cfl: float = 1.0, t_max: float = 80.0,
                      steady_tol: float = 1e-5):
    """Validation case 3: unit cavity, no-slip walls, lid speed 1, nu = 1 / Re, run until the
    velocity changes by less than steady_tol per simulated second. Error: max over Ghia's
    centreline points of |u - u_Ghia| and |v - v_Ghia| (linear interpolation of our profile).

    Returns dict(max_error, u_error, v_error, t_steady, seconds, steps).
    """
    dx = 1.0 / n
    cfg = dataclasses.replace(base, nx=n, ny=n, width=1.0, height=1.0, dt=cfl * dx,
                   viscosity=dataclasses.replace(base.viscosity, nu=1.0 / re))
    wall = Boundary(kind="wall", slip=False)
    flow = FlowSpec(left=wall, right=wall, bottom=wall, top=Boundary(kind="wall", slip=False, wall_speed=1.0),
                    name=f"cavity_re{re}")
    sim = BatchSolver(cfg, flow, 1)
    chunk = max(1, round(1.0 / cfg.dt))
    sim.step(1)
    prev = sim.u.copy()
    t0 = time.perf_counter()
    while sim.time < t_max:
        sim.step(chunk)
        change = float(np.abs(sim.u - prev).max())
        prev = sim.u.copy()
        if change < steady_tol:
            break
    seconds = time.perf_counter() - t0
    u_ref, v_ref = ghia_reference(re)
    centres = (np.arange(n) + 0.5) * dx
    y = np.concatenate([[0.0], centres, [1.0]])
    u_line = np.concatenate([[0.0], sim.u[0][:, n // 2], [1.0]])      # x-faces at x = 0.5 (n even)
    x = np.concatenate([[0.0], centres, [1.0]])
    v_line = np.concatenate([[0.0], sim.v[0][n // 2, :], [0.0]])      # y-faces at y = 0.5
    eu = float(np.abs(np.interp(u_ref[:, 0], y, u_line) - u_ref[:, 1]).max())
    ev = float(np.abs(np.interp(v_ref[:, 0], x, v_line) - v_ref[:, 1]).max())
    return {"max_error": max(eu, ev), "u_error": eu, "v_error": ev, "t_steady": sim.time, "seconds": seconds,
            "steps": sim.step_count, "seconds_per_sim_second": seconds / max(sim.time - cfg.dt, 1e-9)}


# ----------------------------------------------------------------------------------------------
# the smoke jet scene (paper Table 2 domain, a moving firing floor jet)
# ----------------------------------------------------------------------------------------------
def smoke_jet_flow(speed: float = 5.0, density: bool = True, model: str = "force") -> FlowSpec:
    """Table 2's 5 m x 3 m box with one floor jet (r_jet 0.12 m). The ceiling is open so that the
    inflow model has an outlet; the other sides are free-slip walls."""
    return FlowSpec(top=Boundary(kind="open"), jets=[JetSpec(side="bottom", radius=0.12, speed=speed, model=model)],
                    density=density, name="smoke_jet")


def drive_jet(sim: BatchSolver, phase: np.ndarray | None = None) -> None:
    """Scripted jet: sweeps x over the middle 60 % of the floor (period 4 s), tilts +-30 degrees
    (period 3 s), and pauses 0.5 s in every 3 s, so the bench exercises a moving, firing jet."""
    # the jet state is held over a step: sample the script at the step midpoint
    t = sim.time + 0.5 * sim.dt + (0.0 if phase is None else phase)
    width = sim.config.width
    sim.jet_position[:, 0] = 0.5 * width + 0.3 * width * np.sin(2.0 * np.pi * t / 4.0)
    sim.jet_tilt[:, 0] = np.deg2rad(30.0) * np.sin(2.0 * np.pi * t / 3.0)
    sim.jet_on[:, 0] = (np.mod(t, 3.0) < 2.5).astype(float)


def run_smoke_jet(sim: BatchSolver, steps: int, phase: np.ndarray | None = None) -> None:
    for _ in range(steps):
        drive_jet(sim, phase)
        sim.step(1)


BODY_START = (2.5, 1.2)
"""Where the coupled cases place a body (m), unless they say otherwise."""
DROP_HEIGHT = 1.8
"""The height (m) the ball-on-jet case releases its body from, above the middle of the floor."""


def smoke_body_flow(body: BodySpec, position=BODY_START, density: bool = True) -> FlowSpec:
    """The smoke jet scene with a free body (a copy of ``body`` placed at ``position``)."""
    flow = smoke_jet_flow(density=density)
    flow.body = dataclasses.replace(body, position=list(position), velocity=[0.0, 0.0], angle=0.0,
                                    angular_velocity=0.0)
    flow.name = f"smoke_{body.shape}"
    return flow


def ball_on_jet(cfg: SolverConfig, body: BodySpec, t_end: float = 1.0, sample_dt: float = 0.02,
                height: float = DROP_HEIGHT):
    """A ball released ``height`` m up, above a floor jet that fires straight up under it: it
    falls into the jet, which brakes it (the coupled benchmark's trajectory). Symmetric, so only
    y moves. Returns (times, y) sampled every ``sample_dt`` and the wall time in s.

    Beyond ~1 s, when the ball sinks towards the spout's source region, the trajectory depends
    on dt more than on the grid (the force jet relaxes with a time constant equal to the paper's
    dt, so its splitting error is O(dt / tau)); the benchmark stops before that."""
    import time

    sim = BatchSolver(cfg, smoke_body_flow(body, position=(0.5 * cfg.width, height), density=False), 1)
    sim.jet_on[:] = 1.0
    sim.jet_position[:] = 0.5 * cfg.width
    per = max(1, round(sample_dt / cfg.dt))
    ys, ts = [], []
    t0 = time.perf_counter()
    for k in range(round(t_end / cfg.dt)):
        sim.step(1)
        if (k + 1) % per == 0:
            ys.append(float(sim.body_position[0, 1]))
            ts.append(sim.time)
    return np.array(ts), np.array(ys), time.perf_counter() - t0


# ----------------------------------------------------------------------------------------------
# liquid: the jet scene with a pool and drains, floating bodies, the dam break
# ----------------------------------------------------------------------------------------------
def liquid_config(base: SolverConfig, **changes) -> SolverConfig:
    """``base`` with what a liquid needs (as conf/solver/liquid.yaml sets it): gravity on the
    fluid, the plain split and MIC(0)-PCG."""
    pressure = dataclasses.replace(changes.pop("pressure", base.pressure), method="mic0pcg")
    return dataclasses.replace(base, buoyancy="hydrostatic", pressure_split="plain", pressure=pressure, **changes)


def liquid_jet_flow(body: BodySpec | None = None, position=BODY_START, depth: float = 0.3, speed: float = 5.0,
                    periodic: bool = False) -> FlowSpec:
    """The 5 m x 3 m box with a pool of ``depth`` m, one floor jet that injects liquid, and two
    floor drains 0.6 m wide at the far ends (walls: x in [0, 0.6] and [4.4, 5]; periodic x: one
    0.6 m drain centred at x = 0.3), which keep the volume bounded over an episode."""
    drains = [Box(0.0, 0.0, 0.6, 0.07, name="drain_left")]
    if not periodic:
        drains.append(Box(4.4, 0.0, 5.0, 0.07, name="drain_right"))
    sides = {s: Boundary(kind="periodic") for s in ("left", "right")} if periodic else {}
    flow = FlowSpec(jets=[JetSpec(side="bottom", radius=0.12, speed=speed)], **sides,
                    liquid=LiquidSpec(depth=depth, drains=drains), name="liquid_jet")
    if body is not None:
        flow.body = dataclasses.replace(body, position=list(position), velocity=[0.0, 0.0], angle=0.0,
                                        angular_velocity=0.0)
        flow.name = f"liquid_{body.shape}"
    return flow


def surface_height(sim: BatchSolver, member: int = 0, away_from_body: float = 0.0) -> float:
    """Mean height of the free surface (m) over the columns further than ``away_from_body`` m
    from the body's centre (all columns if 0), each column's zero of phi by linear interpolation."""
    phi = sim.level_set[member]
    x = (np.arange(sim.nx) + 0.5) * sim.dx
    cols = np.abs(x - sim.body_position[member, 0]) > away_from_body if away_from_body > 0 else np.ones(sim.nx, bool)
    heights = []
    for i in np.flatnonzero(cols):
        col = phi[:, i]
        above = np.flatnonzero(col >= 0.0)
        above = above[above > 0]
        if above.size == 0 or col[above[0] - 1] >= 0.0:
            continue
        j = above[0]
        heights.append((j - 0.5 + (-col[j - 1]) / (col[j] - col[j - 1])) * sim.dx)
    return float(np.mean(heights))


def submerged_fraction(sim: BatchSolver, level: float, member: int = 0, samples: int = 400) -> float:
    """Share of the body's area below the height ``level`` (m), by sampling its exact shape."""
    body = sim.flow.body
    reach = body.bounding_radius
    s = np.linspace(-reach, reach, samples)
    X, Y = np.meshgrid(s, s)
    th = sim.body_angle[member]
    bx, by = np.cos(th) * X + np.sin(th) * Y, -np.sin(th) * X + np.cos(th) * Y
    if body.shape == "ball":
        inside = X**2 + Y**2 < body.radius**2
    else:
        a, w = body.bars
        inside = ((np.abs(bx) < a) & (np.abs(by) < 0.5 * w)) | ((np.abs(bx) < 0.5 * w) & (np.abs(by) < a))
    return float((inside & (Y + sim.body_position[member, 1] < level)).sum() / inside.sum())


def floating_body(base: SolverConfig, body: BodySpec, depth: float = 0.7, width: float = 2.5, height: float = 1.5,
                  offset: float = 0.2, t_end: float = 8.0, t_average: float = 4.0):
    """Validation case 6: ``body`` released ``offset`` x its half thickness above its
    Archimedes equilibrium in a tank of still liquid ``depth`` m deep. The heave and the waves it
    radiates decay slowly (the solver's dissipation is numerical only), so the equilibrium is
    the time average over the last ``t_average`` s of the submerged area fraction, each sample
    against the mean surface height away from the body. Returns (mean fraction, its standard
    deviation over the window, the sim)."""
    nx = round(width / base.dx)
    cfg = liquid_config(base, width=width, height=height, nx=nx, ny=round(nx * height / width))
    # start at the exact equilibrium draft (flat bottom / disk geometry) plus the offset
    flow = FlowSpec(liquid=LiquidSpec(depth=depth), name=f"floating_{body.shape}")
    half = body.half_thickness if body.shape != "cross" else body.bounding_radius
    ratio = body.density_ratio
    start = depth + (half - 2.0 * half * ratio if body.shape == "box" else 0.0) + offset * half
    flow.body = dataclasses.replace(body, position=[0.5 * width, start], velocity=[0.0, 0.0], angle=0.0,
                                    angular_velocity=0.0, restitution=0.0)
    sim = BatchSolver(cfg, flow, 1)
    fractions = []
    n_avg = round(t_average / cfg.dt)
    n = round(t_end / cfg.dt)
    for k in range(n):
        sim.step(1)
        if k >= n - n_avg:
            fractions.append(submerged_fraction(sim, surface_height(sim, away_from_body=2.0 * body.bounding_radius)))
    return float(np.mean(fractions)), float(np.std(fractions)), sim


def front_position(row: np.ndarray, dx: float) -> float:
    """x (m) of the rightmost zero of a row of the level set (the surge front along the floor)."""
    wet = np.flatnonzero(row < 0.0)
    i = int(wet.max())
    if i + 1 >= row.size:
        return row.size * dx
    return (i + 0.5 + (-row[i]) / (row[i + 1] - row[i])) * dx


def dam_break(base: SolverConfig, cells: int, a: float = 0.25, t_scaled=(1.0, 1.5, 2.0, 2.5), cfl: float = 0.5,
              volume_correction: bool = True):
    """Validation case 8: a liquid column a wide and 2a high at the left wall of a free-slip
    tank 5a x 2.5a, with ``cells`` cells across a. Returns the front position x / a at the scaled
    times t sqrt(g / a) in ``t_scaled``, the front speeds between them (m/s), the level set's own
    volume drift (the correction it needed, relative), the volume error, and the wall time."""
    import time

    dx = a / cells
    g = base.gravity
    h0 = 2.0 * a
    dt = cfl * dx / (2.0 * math.sqrt(g * h0))
    cfg = liquid_config(base, nx=5 * cells, ny=round(2.5 * cells), width=5.0 * a, height=2.5 * a, dt=dt,
                        liquid=dataclasses.replace(base.liquid, volume_correction=volume_correction))
    flow = FlowSpec(liquid=LiquidSpec(blocks=[Box(0.0, 0.0, a, h0)]), name="dam_break")
    sim = BatchSolver(cfg, flow, 1)
    v0 = float(sim.liquid_volume()[0])
    fronts = []
    t0 = time.perf_counter()
    for ts in t_scaled:
        while sim.time < ts * math.sqrt(a / g) - 1e-12:
            sim.step(1)
        fronts.append(front_position(sim.level_set[0][0], sim.dx) / a)
    seconds = time.perf_counter() - t0
    times = np.array(t_scaled) * math.sqrt(a / g)
    speeds = np.diff(np.array(fronts) * a) / np.diff(times)
    st = sim.liquid_stats[0]
    return {"cells": cells, "fronts": fronts, "speeds": speeds.tolist(), "ritter_bound": 2.0 * math.sqrt(g * h0),
            "level_set_drift": float(st[4] / v0), "volume_error": float(sim.liquid_volume()[0] / v0 - 1.0),
            "seconds": seconds, "steps": sim.step_count}


# ----------------------------------------------------------------------------------------------
# 10. jet delivery: what a jet's flow carries against its configured speed
# ----------------------------------------------------------------------------------------------
JET_HEIGHTS = (0.3, 0.5, 1.0)
"""Heights above the spout (m) where the jet delivery case measures."""


def jet_delivery(base: SolverConfig, fluid: str, model: str, speed: float = 13.0, t_end: float = 1.5,
                 average: float = 0.5, heights=JET_HEIGHTS, closed: bool = True):
    """Validation case 10: a vertical floor jet (r_jet 0.12 m, at x = 2.5 m of the 5 m x 3 m box)
    fires from t = 0; over the last ``average`` s before ``t_end`` the vertical velocity is
    averaged, and at each height h it returns the centreline speed and the momentum flux
    M = integral of v |v| dx over the row (liquid cells only), against the ideal: a free jet
    keeps its exit speed U along its core (plane-jet potential core ~5-6 widths, 1.2-1.4 m here)
    and, under gravity (the liquid), slows as Bernoulli says, v(h) = sqrt(U^2 - 2 g h);
    M_ideal = v(h)^2 2 r_jet (the core's flux, per unit density and depth).

    ``closed``: a smoke box with walls all round (the balance and game scenes); otherwise its
    ceiling is open (an inflow jet into a closed box of smoke has no divergence-free solution).
    A liquid always has a pool of 0.2 m and the game scenes' drains.

    Returns dict(axis (per height, v / v_ideal), flux (M / M_ideal), ideal (v_ideal / U), seconds).
    """
    if fluid == "liquid":
        # the velocity extrapolated into the air must reach as far as the liquid moves in a step
        layers = max(base.liquid.extrapolation_layers, math.ceil(speed * base.dt * base.nx / base.width) + 1)
        cfg = liquid_config(base, liquid=dataclasses.replace(base.liquid, extrapolation_layers=layers))
        flow = FlowSpec(jets=[JetSpec(side="bottom", radius=0.12, speed=speed, model=model)],
                        liquid=LiquidSpec(depth=0.2, drains=[Box(0.0, 0.0, 0.4, 0.07), Box(4.6, 0.0, 5.0, 0.07)]),
                        name="jet_delivery")
        g = cfg.gravity
    else:
        cfg = base
        flow = FlowSpec(top=Boundary(kind="wall" if closed else "open"),
                        jets=[JetSpec(side="bottom", radius=0.12, speed=speed, model=model)], name="jet_delivery")
        g = 0.0
    sim = BatchSolver(cfg, flow, 1)
    x0 = 0.5 * cfg.width
    sim.jet_position[:] = x0
    sim.jet_on[:] = 1.0
    dx = cfg.width / cfg.nx
    n_avg = max(1, round(average / cfg.dt))
    n = round(t_end / cfg.dt)
    rows = [round(h / dx) for h in heights]
    v_sum = np.zeros((len(rows), cfg.nx))
    m_sum = np.zeros(len(rows))
    xs = (np.arange(cfg.nx) + 0.5) * dx
    axis = int(np.argmin(np.abs(xs - x0)))
    t0 = time.perf_counter()
    for k in range(n):
        sim.step(1)
        if k >= n - n_avg:
            v = sim.v[0]
            frac = sim.liquid_fraction()[0] if flow.liquid is not None else None
            for r, j in enumerate(rows):
                f = 1.0 if frac is None else 0.5 * (frac[min(j, cfg.ny - 1)] + frac[max(j - 1, 0)])
                v_sum[r] += v[j]
                m_sum[r] += float(np.sum(f * v[j] * np.abs(v[j])) * dx)
    seconds = time.perf_counter() - t0
    ideal = [math.sqrt(max(speed * speed - 2.0 * g * h, 0.0)) for h in heights]
    return {"axis": [float(v_sum[r, axis] / n_avg / ideal[r]) for r in range(len(rows))],
            "flux": [float(m_sum[r] / n_avg / (ideal[r] ** 2 * 0.24)) for r in range(len(rows))],
            "ideal": [v / speed for v in ideal], "heights": list(heights), "seconds": seconds}
