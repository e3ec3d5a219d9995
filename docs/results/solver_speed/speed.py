"""Steps/s of one simulation on one core, per scene; usable against any checkout (PYTHONPATH)."""
import json, statistics, sys, time
import numpy as np
import numba
numba.set_num_threads(1)
from fluidrl.bench import cases
from fluidrl.solver import BatchSolver, SolverConfig
from fluidrl.solver.spec import BodySpec
from fluidrl.app import make_scene

ball = BodySpec(shape="ball", radius=0.25, density_ratio=1.5, restitution=0.5, friction=0.2, rest_speed=0.25)
cross = BodySpec(shape="cross", arm_length=0.4, arm_width=0.16, density_ratio=1.5, restitution=0.5, friction=0.2,
                 rest_speed=0.25)

def sim_of(name, batch=1, threads=None):
    threads = (1 if batch == 1 else 0) if threads is None else threads
    base = SolverConfig(threads=threads)
    if name == "smoke_jet":
        return BatchSolver(base, cases.smoke_jet_flow(), batch)
    if name == "smoke_ball":
        return BatchSolver(base, cases.smoke_body_flow(ball), batch)
    if name == "smoke_cross":
        return BatchSolver(base, cases.smoke_body_flow(cross), batch)
    if name == "liquid_ball":
        return BatchSolver(cases.liquid_config(base), cases.liquid_jet_flow(ball), batch)
    if name == "liquid_cross":
        return BatchSolver(cases.liquid_config(base), cases.liquid_jet_flow(cross), batch)
    if name == "music":
        return make_scene("music", [f"solver.threads={threads}"], batch).sim
    raise KeyError(name)

def rate(sim, steps, phase=None):
    drive = sim.flow.name != "music" and len(sim.flow.jets) == 1
    t0 = time.perf_counter()
    for _ in range(steps):
        if drive:
            cases.drive_jet(sim, phase)
        else:
            sim.jet_on[:] = (np.random.default_rng(sim.step_count).uniform(size=sim.jet_on.shape) < 0.5)
        sim.step(1)
    return steps / (time.perf_counter() - t0)

if __name__ == "__main__":
    names = sys.argv[1].split(",")
    windows = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    out = {}
    for name in names:
        sim = sim_of(name)
        rate(sim, 20)
        rs = [rate(sim, 50) for _ in range(windows)]
        out[name] = {"median": statistics.median(rs), "windows": rs, "pcg_it": float(sim.pressure_iterations.mean())}
    print(json.dumps(out))
