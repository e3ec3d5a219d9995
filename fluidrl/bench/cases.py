"""Validation and benchmark problems (``../shared/validation.md``), shared by the tests and the bench.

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
from fluidrl.solver.spec import BodySpec

REFERENCE_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "reference"


def reference_dir() -> Path:
    """``../shared/reference`` beside the repository (or $FLUIDRL_REFERENCE_DIR)."""
    import os

    env = os.environ.get("FLUIDRL_REFERENCE_DIR")
    candidates = [Path(env)] if env else []
    candidates += [Path.cwd().parent / "shared" / "reference", REFERENCE_DIR]
    for c in candidates:
        if (c / "ghia1982_u_vertical_centerline_re100_re400.csv").exists():
            return c
    raise FileNotFoundError("Ghia et al. reference data not found: set FLUIDRL_REFERENCE_DIR to ../shared/reference")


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
    The Re = 400 point v(0.9063) is excluded (suspected misprint, see validation.md)."""
    col = {100: 1, 400: 2}[re]
    out = []
    for name in ("ghia1982_u_vertical_centerline_re100_re400.csv", "ghia1982_v_horizontal_centerline_re100_re400.csv"):
        with open(reference_dir() / name) as fh:
            rows = [r for r in csv.reader(line for line in fh if not line.startswith("#"))][1:]
        data = np.array([[float(x) for x in r] for r in rows])
        out.append(data[:, [0, col]])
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


def smoke_body_flow(body: BodySpec, position=(2.5, 1.2), density: bool = True) -> FlowSpec:
    """The smoke jet scene with a free body (a copy of ``body`` placed at ``position``)."""
    flow = smoke_jet_flow(density=density)
    flow.body = dataclasses.replace(body, position=list(position), velocity=[0.0, 0.0], angle=0.0,
                                    angular_velocity=0.0)
    flow.name = f"smoke_{body.shape}"
    return flow


def ball_on_jet(cfg: SolverConfig, body: BodySpec, t_end: float = 1.0, sample_dt: float = 0.02,
                height: float = 1.8):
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
