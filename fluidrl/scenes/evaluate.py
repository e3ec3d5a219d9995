"""The evaluation protocol: seeded episodes of a scene under given controllers, each episode's
task metrics, and their means with 95 % intervals.

All episodes run in one batched scene, driven through the vector env that training samples from
(:class:`~fluidrl.scenes.env.FluidVectorEnv`: its seeded reset, member k from seed ``seed + k``,
and its step), so evaluating 20 episodes costs about as much solver time as a few single ones on
two cores. The env runs without autoreset: a member whose episode ended holds still with its jets
off until the slowest member ends; its metrics were taken at its end.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy import special

from fluidrl.scenes.protocol import SceneBase
from fluidrl.scenes.env import FluidVectorEnv


def interval(values, binary: bool = False, level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high) of a sample: Student's t interval, or Wilson's score interval for a
    share of 0/1 outcomes (the t interval of an all-success sample would have zero width)."""
    x = np.asarray(values, dtype=np.float64)
    n = x.size
    m = float(x.mean()) if n else float("nan")
    if n < 2:
        return m, m, m
    if binary:
        z = special.ndtri(0.5 + level / 2)   # the normal quantile (scipy.special: scipy.stats costs seconds to import)
        centre = (m + z * z / (2 * n)) / (1 + z * z / n)
        half = z * np.sqrt(m * (1 - m) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        return m, float(centre - half), float(centre + half)
    half = special.stdtrit(n - 1, 0.5 + level / 2) * x.std(ddof=1) / np.sqrt(n)
    return m, float(m - half), float(m + half)


@dataclass
class Evaluation:
    episodes: list[dict[str, float]]
    """Each episode's metrics, in seed order."""
    summary: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    """metric -> (mean, low, high), 95 %."""
    env_steps_per_s: float = 0.0
    """Simulation steps (all members) per wall-clock second, controller time included."""

    def line(self, keys=None) -> str:
        keys = keys or list(self.summary)
        return ", ".join(f"{k} {m:.3g} [{lo:.3g}, {hi:.3g}]" for k, (m, lo, hi) in self.summary.items() if k in keys)


def evaluate(scene: SceneBase, controllers: list, seed: int = 0, on_step=None, on_episode=None) -> Evaluation:
    """Run one episode per batch member from seeds seed, seed + 1, ... until all have ended.

    Args:
        scene: a scene whose batch is the number of episodes.
        controllers: one controller ``(obs, scene, agent) -> (B, scene.action_size)`` per player;
            in a ball game the second is the env's opponent (it sees the mirrored scene).
        on_step: called as ``on_step(scene, result)`` after every step (recording, video), with the
            scene's :class:`~fluidrl.scenes.protocol.StepResult` (every player's terms, the events).
        on_episode: called as ``on_episode(k, metrics)`` when episode k ends (so a caller that is
            interrupted keeps the episodes that finished).
    """
    B = scene.batch
    env = FluidVectorEnv(scene, opponent=controllers[1] if scene.n_agents == 2 else None, autoreset=False)
    obs, _ = env.reset(seed=seed)
    metrics: list[dict | None] = [None] * B
    ended = np.zeros(B, dtype=bool)
    steps = 0
    t0 = time.perf_counter()
    while not ended.all():
        action = np.asarray(controllers[0](obs, scene, 0), dtype=np.float64).reshape(B, scene.action_size)
        obs, _, terminated, truncated, infos = env.step(action)
        steps += B
        if on_step is not None:
            on_step(scene, env.last_result)
        # final_info marks the members whose episode ended on this step, once each; their metrics
        # are read per member, so that each episode keeps its own keys in the scene's order
        for b in np.flatnonzero(infos.get("_final_info", np.zeros(B, dtype=bool))):
            metrics[b] = scene.episode_metrics(int(b))
            ended[b] = True
            if on_episode is not None:
                on_episode(int(b), metrics[b])
    wall = time.perf_counter() - t0
    episodes = [m for m in metrics if m is not None]
    # every key any episode has, in the order of first appearance: some belong to some episodes
    # only (a cross's spin_error_minus, music's timing_error), and episode 0 may lack them
    keys = list(dict.fromkeys(k for e in episodes for k in e))
    summary = {k: interval([e[k] for e in episodes if k in e], binary=k in scene.binary_metrics) for k in keys}
    return Evaluation(episodes=episodes, summary=summary, env_steps_per_s=steps / wall)
