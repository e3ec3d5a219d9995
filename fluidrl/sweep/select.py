"""The paper's selection rule (Section 5.5, "Parameter Selection"): train on a grid of reward
weights, then keep the controller that does best on one common rescaled reward.

1. Every finished controller is evaluated on the scene's common reward (balance: Eq. 5 with
   Table 2's weights, the scene's reward file) and its task metric, on the same seeded episodes
   (each job's ``best.pt`` in the mode it was chosen in, as ``fluidrl play`` plays it).
2. The settings (the swept values but the seed) are ranked by the mean over seeds of their
   controllers' mean return; the spread is the standard deviation over seeds.
3. The best controller of each of the ``top`` best settings is evaluated again on fresh episodes
   (the ranking's episodes chose it, so their means are biased upwards); the best is the one
   with the highest fresh mean, and it is *distinguishable* from the runner-up when their 95 %
   intervals do not overlap.
4. The fresh episodes chose it in turn: what it scores on episodes that chose nothing is its
   job's own test (the trainer's ``test_seed`` episodes, disjoint from both sets).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fluidrl.scenes.evaluate import Evaluation
from fluidrl.sweep.config import SweepConfig


@dataclass
class Candidate:
    """A finished job of a sweep, with what its evaluation needs."""

    job: str
    """The job's directory name inside the sweep directory."""
    run_dir: Path
    setting: str
    """Its swept values without the seed (``reward.w_v=1 reward.w_e=0.01``): the seeds of one
    setting are averaged."""
    seed: int
    scene: Any
    reward: Any
    """The scene's common reward (its reward file), not the training weights."""
    solver: Any
    metric: str
    """The scene's task metric (balance: distance, m)."""


Evaluate = Callable[[Candidate, int, int], Evaluation]
"""``evaluate(candidate, episodes, seed)``: the controller on ``episodes`` episodes from ``seed``."""


def evaluate_controller(c: Candidate, episodes: int, seed: int) -> Evaluation:
    """The trained controller of ``c.run_dir`` (its ``best.pt``, acting in the mode it was chosen
    in, as ``fluidrl play`` plays it) on seeded episodes of its scene, scored by ``c.reward``."""
    import torch

    from fluidrl.rl.trainer import controller, load_policy, policy_mode
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.evaluate import evaluate

    policy, meta = load_policy(c.run_dir)
    policy.requires_grad_(False)
    act_of = controller(policy, policy_mode(meta), seed)

    def act(obs: dict, scene, agent: int):
        with torch.inference_mode():
            return act_of(obs)

    return evaluate(build_scene(c.scene, c.reward, c.solver, batch=episodes), [act], seed=seed)


def _triple(ev: Evaluation, key: str) -> list[float]:
    return [float(v) for v in ev.summary.get(key, (math.nan,) * 3)]


def select(candidates: list[Candidate], sweep: SweepConfig, evaluate: Evaluate = evaluate_controller,
           on_progress: Callable[[str], None] | None = None) -> dict:
    """Rank the candidates (see the module docstring).

    Returns:
        ``runs`` (one row per candidate), ``settings`` (ranked, best first), ``fresh`` (the
        re-evaluated ones, best first), ``best`` (a row of ``fresh``, or None without candidates),
        ``distinguishable`` (bool, or None with fewer than two settings) and ``verdict`` (one line).
    """
    say = on_progress or (lambda line: None)
    runs = []
    for c in candidates:
        ev = evaluate(c, sweep.eval_episodes, sweep.eval_seed)
        runs.append({"job": c.job, "setting": c.setting, "seed": c.seed, "return": _triple(ev, "return"),
                     c.metric: _triple(ev, c.metric)})
        say(f"{c.job} ({c.setting}, seed {c.seed}): return {runs[-1]['return'][0]:.4g}, "
            f"{c.metric} {runs[-1][c.metric][0]:.3g}")
    metric = candidates[0].metric if candidates else "distance"
    settings = []
    for setting in dict.fromkeys(r["setting"] for r in runs):
        mine = [r for r in runs if r["setting"] == setting]
        ret = np.array([r["return"][0] for r in mine])
        met = np.array([r[metric][0] for r in mine])
        best_run = max(mine, key=lambda r: r["return"][0])
        settings.append({"setting": setting, "seeds": len(mine), "return_mean": float(ret.mean()),
                         "return_spread": float(ret.std(ddof=1)) if len(mine) > 1 else 0.0,
                         "return_min": float(ret.min()), "return_max": float(ret.max()),
                         f"{metric}_mean": float(met.mean()),
                         f"{metric}_spread": float(met.std(ddof=1)) if len(mine) > 1 else 0.0,
                         "best_job": best_run["job"]})
    settings.sort(key=lambda s: -s["return_mean"])
    for rank, s in enumerate(settings, 1):
        s["rank"] = rank
    by_job = {c.job: c for c in candidates}
    fresh = []
    for s in settings[:sweep.top]:
        ev = evaluate(by_job[s["best_job"]], sweep.fresh_episodes, sweep.fresh_seed)
        fresh.append({"job": s["best_job"], "setting": s["setting"], "rank": s["rank"], "return": _triple(ev, "return"),
                      metric: _triple(ev, metric)})
        say(f"fresh episodes, {s['best_job']} ({s['setting']}): return {fresh[-1]['return'][0]:.4g} "
            f"[{fresh[-1]['return'][1]:.4g}, {fresh[-1]['return'][2]:.4g}]")
    fresh.sort(key=lambda f: -f["return"][0])
    best = fresh[0] if fresh else None
    distinguishable = None
    if best is None:
        verdict = "no finished controller"
    elif len(fresh) < 2:
        verdict = f"one setting only: {best['setting']} ({best['job']})"
    else:
        second = fresh[1]
        distinguishable = bool(best["return"][1] > second["return"][2])
        verdict = (f"best {best['setting']} ({best['job']}) return {best['return'][0]:.4g} "
                   f"[{best['return'][1]:.4g}, {best['return'][2]:.4g}] vs runner-up {second['setting']} "
                   f"({second['job']}) {second['return'][0]:.4g} [{second['return'][1]:.4g}, {second['return'][2]:.4g}] "
                   f"on {sweep.fresh_episodes} fresh episodes: "
                   + ("distinguishable (the 95 % intervals do not overlap)" if distinguishable
                      else "NOT distinguishable (the 95 % intervals overlap)"))
    return {"metric": metric, "runs": runs, "settings": settings, "fresh": fresh, "best": best,
            "distinguishable": distinguishable, "verdict": verdict}
