"""The ``shallow_water`` bench case: the KP07 solver's sub-steps per second, the scene's sub-steps
per env step and env steps per second (one simulation, and a batch), the size of the ball's
neglected effect on the water, and the scripted baseline against random actions over seeded
episodes (``docs/shallow_water.md``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fluidrl.scenes import build_scene
from fluidrl.scenes.env import random_controller
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.scripted import scripted_controller


def _regrid(cfgs, nx: int, ny: int):
    scene, reward, solver = cfgs
    return scene, reward, dataclasses.replace(solver, nx=nx, ny=ny)


def _flooded(cfgs, batch: int, steps: int):
    """A scene after ``steps`` env steps of the scripted flood (the solver's busy regime)."""
    sc = build_scene(*cfgs, batch=batch)
    sc.reset(np.arange(batch), list(range(batch)))
    for _ in range(steps):
        sc.step(sc.scripted_action())
    return sc


def _median_rate(fn, windows: int) -> float:
    rates = []
    for _ in range(windows):
        t0 = time.perf_counter()
        n = fn()
        rates.append(n / (time.perf_counter() - t0))
    return float(np.median(rates))


def case_shallow_water(bench, cfgs, full: bool) -> dict:
    """Args: bench (BenchConfig), cfgs the typed (scene, reward, solver) of conf/scene/shallow_water.yaml."""
    scene, reward, solver = cfgs
    out: dict = {"grid": [solver.nx, solver.ny], "dt": solver.dt}
    windows = bench.windows
    # 1. solver sub-steps per second, one simulation, during the flood (wave speeds of ~5 m/s)
    sc = _flooded(cfgs, 1, 10)
    sim = sc.sim
    sim.source_depth[:] = scene.source_max

    def substeps():
        return int(sim.step(solver.dt).sum())

    substeps()
    out["substeps_per_s"] = _median_rate(substeps, windows)
    # 2. sub-steps per env step and env steps/s of the scene under the scripted flood, B = 1 and batched
    for label, batch in (("single", 1), ("batched", bench.batch)):
        sc = build_scene(*cfgs, batch=batch)
        sc.reset(np.arange(batch), list(range(batch)))
        counts = []

        def env_steps():
            nonlocal sc
            for _ in range(5):
                sc.step(sc.scripted_action())
                counts.append(sc.substeps.copy())
                if sc.done.any():
                    sc.reset(np.flatnonzero(sc.done))
            return 5 * batch

        env_steps()
        rate = _median_rate(env_steps, windows)
        c = np.concatenate(counts)
        out[label] = {"batch": batch, "env_steps_per_s": rate, "substeps_per_env_step_mean": float(c.mean()),
                      "substeps_per_env_step_max": int(c.max())}
    out["batched"]["over_single"] = out["batched"]["env_steps_per_s"] / out["single"]["env_steps_per_s"]
    # 3. the ball's effect on the water: its displaced volume over its footprint, and its momentum
    #    against the water's during a scripted episode (the most it could hand the water)
    ball = scene.ball
    v_sub = ball.density_ratio * ball.volume
    sc = build_scene(*cfgs, batch=1)
    sc.reset([0], [0])
    ratio = []
    for _ in range(scene.steps):
        res = sc.step(sc.scripted_action())
        p_ball = ball.density_ratio * ball.volume * np.linalg.norm(sc.ball_state[0, 3:])
        p_water = np.hypot(sc.sim.hu[0].sum(), sc.sim.hv[0].sum()) * sc.sim.dx * sc.sim.dy
        ratio.append(p_ball / max(p_water, 1e-12))
        if res.terminated[0] or res.truncated[0]:
            break
    out["ball_effect"] = {"displaced_volume_m3": v_sub, "footprint_depression_m": v_sub / (np.pi * ball.radius**2),
                          "depression_over_initial_depth": v_sub / (np.pi * ball.radius**2) / scene.initial_depth,
                          "max_ball_over_water_momentum": float(max(ratio))}
    # 4. scripted against random over seeded episodes, on the training grid (half the paper's): the
    #    batch runs until its last member ends, so one episode that never crosses costs all N steps
    #    for the batch (20 episodes on the paper grid went past 30 minutes on one loaded core)
    episodes = bench.scene_episodes if full else 4
    half = (solver.nx // 2, solver.ny // 2)
    grids = [(half, ("scripted", "random"))]
    out["evaluation"] = {}
    for (nx, ny), names in grids:
        g = _regrid(cfgs, nx, ny)
        row = {}
        for name in names:
            esc = build_scene(*g, batch=episodes)
            ctrl = scripted_controller(esc) if name == "scripted" else random_controller(1)
            t0 = time.perf_counter()
            ev = evaluate(esc, [ctrl], seed=0)
            row[name] = {"episodes": episodes, "wall_s": time.perf_counter() - t0,
                         **{k: list(v) for k, v in ev.summary.items()}}
        out["evaluation"][f"{nx}x{ny}"] = row
    return out


def shallow_table(res: dict):
    from rich.table import Table

    t = Table(title=f"shallow_water ({res['grid'][0]} x {res['grid'][1]}, env dt {res['dt']:g} s)")
    t.add_column("measure")
    t.add_column("value", justify="right")
    t.add_row("solver sub-steps/s, one simulation", f"{res['substeps_per_s']:.0f}")
    for label in ("single", "batched"):
        r = res[label]
        t.add_row(f"env steps/s, batch {r['batch']}", f"{r['env_steps_per_s']:.2f}")
        t.add_row(f"sub-steps per env step, batch {r['batch']} (mean / max)",
                  f"{r['substeps_per_env_step_mean']:.1f} / {r['substeps_per_env_step_max']}")
    t.add_row("batched over single", f"{res['batched']['over_single']:.2f}x")
    be = res["ball_effect"]
    t.add_row("ball: mean depression over its footprint, m", f"{be['footprint_depression_m']:.4f} "
              f"({100 * be['depression_over_initial_depth']:.1f} % of D_init)")
    t.add_row("ball: max momentum / water momentum", f"{be['max_ball_over_water_momentum']:.2e}")
    for grid, row in res["evaluation"].items():
        for name, r in row.items():
            s = r.get("success", [float("nan")] * 3)
            t.add_row(f"{grid} {name}: success over {r['episodes']} episodes [95 %]",
                      f"{s[0]:.2f} [{s[1]:.2f}, {s[2]:.2f}]")
    return t
