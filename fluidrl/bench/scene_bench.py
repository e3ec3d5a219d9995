"""The ``scenes`` bench case: env-steps/s of each scene's batched vector environment and, in full
mode, the evaluation table of the random and the scripted controllers (20 seeded episodes each,
means with 95 % intervals), the figures the scene table of docs/results.md quotes.

Throughput is measured as the other cases do: the single environment and the batch alternate
window by window and the ratio is the median of the pairs' ratios. The controller is random
(uniform actions), so the jets move and fire as a learner's would early in training.
"""

from __future__ import annotations

import statistics
import time

import numba
import numpy as np

from fluidrl.scenes import build_scene
from fluidrl.scenes.env import FluidVectorEnv, random_controller
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.scripted import scripted_controller

TASK_METRICS = {"balance": ("distance", "success"), "winwin": ("crossings", "fell"), "zerosum": ("rally", "crossings"),
                "music": ("hit_share", "fell")}
"""The headline task metrics of each scene kind (the columns of docs/results.md's scene table)."""


def _window(env: FluidVectorEnv, steps: int, rng) -> float:
    """Steps per second of one timing window of random actions."""
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(rng.uniform(-1.0, 1.0, (env.num_envs, 3)).astype(np.float32))
    return steps / (time.perf_counter() - t0)


def case_scenes(bench, scenes: dict, full: bool) -> dict:
    """Per scene name: vector-env throughput and (full mode) the random/scripted evaluation.

    Args:
        scenes: name -> (scene config, reward config, solver config), typed.
    """
    out = {}
    rng = np.random.default_rng(0)
    for name, (scene, reward, solver) in scenes.items():
        one = FluidVectorEnv(build_scene(scene, reward, solver, 1))
        many = FluidVectorEnv(build_scene(scene, reward, solver, bench.batch))
        for env in (one, many):
            env.reset(seed=0)
            for _ in range(max(bench.warmup_steps, 1)):
                env.step(rng.uniform(-1.0, 1.0, (env.num_envs, 3)).astype(np.float32))
        singles, batches = [], []
        for _ in range(bench.windows):
            for env, rates in ((one, singles), (many, batches)):
                rates.append(_window(env, bench.window_steps, rng))
        ratios = [b * bench.batch / s for s, b in zip(singles, batches)]
        row = {"kind": scene.kind, "fluid": scene.fluid, "body": scene.body.shape, "batch": bench.batch,
               "threads": numba.get_num_threads(), "single_env_steps_per_s": statistics.median(singles),
               "vector_env_steps_per_s": statistics.median(batches) * bench.batch,
               "vector_over_single": statistics.median(ratios)}
        print(f"  {name:22s} vector env (B = {bench.batch}) {row['vector_env_steps_per_s']:6.0f} env-steps/s, "
              f"single {row['single_env_steps_per_s']:5.0f} ({row['vector_over_single']:.2f}x)", flush=True)
        if full:
            for ctrl in ("random", "scripted"):
                sc = build_scene(scene, reward, solver, bench.scene_episodes)
                c = random_controller(1) if ctrl == "random" else scripted_controller(sc)
                ev = evaluate(sc, [c] * sc.n_agents, seed=0)
                row[ctrl] = {k: list(v) for k, v in ev.summary.items()}
                print(f"    {ctrl:8s} {ev.line([*TASK_METRICS[scene.kind], 'return'])}  "
                      f"({bench.scene_episodes} episodes, {ev.env_steps_per_s:.0f} env-steps/s)", flush=True)
        out[name] = row
    return out


def scene_table(res: dict):
    """The rich table of the scenes case: throughput, and the evaluation when it ran."""
    from rich.table import Table

    table = Table(title="scenes: task metric and return (mean [95 % interval]) of random and scripted controllers; "
                        "env-steps/s of the vector env")
    for col in ("scene", "metric", "random", "scripted", "random return", "scripted return", "vector env-steps/s",
                "x single"):
        table.add_column(col)

    def cell(row, ctrl, key):
        if ctrl not in row or key not in row[ctrl]:
            return "-"
        m, lo, hi = row[ctrl][key]
        return f"{m:.3g} [{lo:.3g}, {hi:.3g}]"

    for name, row in res.items():
        for n, metric in enumerate(TASK_METRICS[row["kind"]]):
            first = n == 0
            table.add_row(name if first else "", metric, cell(row, "random", metric), cell(row, "scripted", metric),
                          cell(row, "random", "return") if first else "", cell(row, "scripted", "return") if first else "",
                          f"{row['vector_env_steps_per_s']:.0f} (B = {row['batch']}, {row['threads']} threads)" if first else "",
                          f"{row['vector_over_single']:.2f}" if first else "")
    return table
