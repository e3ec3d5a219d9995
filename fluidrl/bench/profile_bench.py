"""The ``profile`` bench case: where a step's time goes, stage by stage, on each scene type.

The step kernel times its own stages (:mod:`fluidrl.solver.kernels.timing`), so the profile is
of the code that trains, in one run: the smoke jet scene, smoke with the ball and with the cross,
the liquid jet scene with the ball and with the cross (the coupled cases' scripted jet), and the
music scene (liquid, periodic in x, five jets) stepped through its environment under random
actions. One simulation on one core; ``outside`` is the wall time not spent in the kernel (Python,
the jets' script or the environment).
"""

from __future__ import annotations

import time

import numba
import numpy as np

from fluidrl.bench import cases
from fluidrl.solver import BatchSolver
from fluidrl.solver.kernels.timing import STAGE_NAMES

SHOWN = [name for name in STAGE_NAMES if name != "step"]


def _solver_scenes(bench, solver):
    lsolver = cases.liquid_config(solver)
    return {"smoke_jet": (solver, cases.smoke_jet_flow()),
            "smoke_ball": (solver, cases.smoke_body_flow(bench.ball)),
            "smoke_cross": (solver, cases.smoke_body_flow(bench.cross)),
            "liquid_ball": (lsolver, cases.liquid_jet_flow(bench.ball)),
            "liquid_cross": (lsolver, cases.liquid_jet_flow(bench.cross))}


def _profile(sim: BatchSolver, advance, steps: int) -> dict:
    """Per-stage ms a step over ``steps`` steps of ``advance(k)`` (after which the timers are read)."""
    sim.reset_stage_seconds()
    iters = 0
    t0 = time.perf_counter()
    for k in range(steps):
        advance(k)
        iters += int(sim.pressure_iterations[0])
    wall = time.perf_counter() - t0
    st = {name: float(v[0]) for name, v in sim.stage_seconds().items()}
    ms = {name: 1e3 * v / steps for name, v in st.items()}
    ms["outside"] = 1e3 * wall / steps - ms["step"]
    return {"steps_per_s": steps / wall, "wall_ms_per_step": 1e3 * wall / steps, "ms_per_step": ms,
            "share_of_kernel": {name: v / ms["step"] for name, v in ms.items() if name not in ("step", "outside")},
            "pressure_iterations": iters / steps, "levels": f"{list(sim._lnx)} x {list(sim._lny)}",
            "stages": sim.stages}


def case_profile(bench, solver, music=None) -> dict:
    """Stage profile of each scene type on one core.

    Args:
        solver: the validation cases' solver config (the liquid cases derive theirs from it).
        music: typed (scene, reward, solver) configs of the music scene, or None to leave it out.
    """
    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)   # one simulation runs serially; say so in the results
    steps = bench.windows * bench.window_steps
    out = {}
    for name, (cfg, flow) in _solver_scenes(bench, solver).items():
        sim = BatchSolver(cfg, flow, 1)
        cases.run_smoke_jet(sim, max(bench.warmup_steps, 1))

        def advance(_k, sim=sim):
            cases.drive_jet(sim)
            sim.step(1)

        out[name] = _profile(sim, advance, steps)
        print(f"  {name:13s} {out[name]['steps_per_s']:6.0f} steps/s  solve {out[name]['ms_per_step']['solve']:.3f} ms"
              f"  advection {out[name]['ms_per_step']['advect_velocity'] + out[name]['ms_per_step']['advect_scalar']:.3f} ms",
              flush=True)
    if music is not None:
        from fluidrl.scenes import build_scene
        from fluidrl.scenes.env import FluidVectorEnv

        env = FluidVectorEnv(build_scene(*music, 1))
        rng = np.random.default_rng(0)
        shape = (1, *env.single_action_space.shape)
        env.reset(seed=0)
        for _ in range(max(bench.warmup_steps, 1)):
            env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))

        def advance(_k):
            env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))

        out["music"] = _profile(env.scene.sim, advance, steps)
        out["music"]["driver"] = "FluidVectorEnv, random actions"
        print(f"  {'music':13s} {out['music']['steps_per_s']:6.0f} steps/s", flush=True)
    return {"steps": steps, "threads": 1, "scenes": out}


def profile_table(res: dict):
    """The rich table: ms a step per stage (and its share of the kernel) for each scene."""
    from rich.table import Table

    scenes = res["scenes"]
    table = Table(title=f"profile: ms a step by stage, share of the kernel (one simulation, one core, {res['steps']} steps)")
    table.add_column("stage")
    for name in scenes:
        table.add_column(name)
    rows = ["step", *SHOWN]
    levels = sorted({k for s in scenes.values() for k in s["ms_per_step"] if k.startswith("level_")})
    for stage in [*rows, *levels, "outside"]:
        cells = []
        for s in scenes.values():
            ms = s["ms_per_step"].get(stage)
            share = s["share_of_kernel"].get(stage)
            cells.append("-" if ms is None or (ms == 0.0 and stage != "step") else
                         f"{ms:.3f}" + (f" ({100 * share:.0f} %)" if share is not None else ""))
        table.add_row(stage, *cells)
    table.add_row("steps/s", *(f"{s['steps_per_s']:.0f}" for s in scenes.values()))
    table.add_row("PCG it", *(f"{s['pressure_iterations']:.1f}" for s in scenes.values()))
    return table
