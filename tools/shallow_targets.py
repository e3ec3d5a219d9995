"""Each shallow-water controller on each target: the learned runs of a ``fluidrl bench
bench.cases=[learn] bench.learn_scene=shallow_water`` study (their kept ``best.pt``, sampled and
mean actions), the scripted controller and random actions, on the test episodes (seeds
``test_seed`` ..) with fresh targets and with the training targets (evaluation member b has
training member b's target: ``scene.fixed_targets``), on the recipe's grid.

``python tools/shallow_targets.py <study bench.json> <out.json>`` writes per controller and target
set the summary (mean and 95 % interval) and each episode's target, start, success and crossing
distance; ``tools/results_tables.py`` makes the docs' per-target table from it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path, help="the learn study's bench.json")
    ap.add_argument("out", type=Path)
    args = ap.parse_args(argv)

    import numpy as np

    from fluidrl.app.bench import learn_recipe
    from fluidrl.app.play import make_controller
    from fluidrl.app.scene import scene_common_reward
    from fluidrl.atomic import write_json_atomic
    from fluidrl.bench.config import BenchConfig
    from fluidrl.rl.trainer import controller, load_policy
    from fluidrl.runtime import machine
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.evaluate import evaluate

    study = json.loads(args.study.read_text())["cases"]["learn"]
    bench = BenchConfig(learn_scene=study["scene"], learn_seeds=[int(s) for s in study["seeds"]],
                        learn_overrides=list(study["overrides"]))
    train, _, _, scene, reward, solver = learn_recipe(bench, bench.learn_seeds[0])
    eval_reward = scene_common_reward(scene.name) or reward
    episodes, seed = train.test_episodes, train.test_seed
    target_sets = {"fresh": dataclasses.replace(scene, fixed_targets=False),
                   "training": dataclasses.replace(scene, fixed_targets=True)}

    def learned(run_dir: str, mode: str):
        policy, _ = load_policy(Path(run_dir) / "best.pt")
        act = controller(policy, mode, seed)

        def play(obs, sc, agent):
            import torch

            with torch.inference_mode():
                return act(obs)
        return play

    names = {"scripted": lambda: make_controller("scripted", sc, seed), "random": lambda: make_controller("random", sc, seed)}
    for s, row in study["seeds"].items():
        for mode in ("sampled", "mean"):
            names[f"seed {s} {mode}"] = (lambda r=row["run_dir"], m=mode: learned(r, m))
    out: dict = {"study": str(args.study), "episodes": episodes, "seed": seed, "grid": [solver.nx, solver.ny],
                 "protocol": f"{episodes} episodes from seed {seed} (the trainer's test episodes, never used for a choice); "
                             "fresh: each episode's target drawn from its seed; training: episode b has training "
                             "trajectory b's fixed target (scene.fixed_targets); mean and 95 % interval (Wilson for success)",
                 "machine": machine(), "controllers": {}}
    for which, config in target_sets.items():
        sc = build_scene(config, eval_reward, solver, batch=episodes)
        for name, make in names.items():
            t0 = time.perf_counter()
            ev = evaluate(sc, [make()], seed=seed)
            sc.reset(np.arange(episodes), [seed + k for k in range(episodes)])   # the episodes' targets and starts
            rows = [{"target": [float(v) for v in sc.target[k, :2]], "start": [float(v) for v in sc.ball_state[k, :2]],
                     **{k2: ev.episodes[k].get(k2) for k2 in ("success", "cross_distance", "steps")}} for k in range(episodes)]
            out["controllers"].setdefault(name, {})[which] = {
                "summary": {k: list(v) for k, v in ev.summary.items()}, "episodes": rows,
                "wall_s": time.perf_counter() - t0}
            print(f"{which:8s} {name:16s} success {ev.summary['success'][0]:.2f} "
                  f"[{ev.summary['success'][1]:.2f}, {ev.summary['success'][2]:.2f}]", flush=True)
    write_json_atomic(args.out, out, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
