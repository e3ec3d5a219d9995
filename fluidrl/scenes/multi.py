"""The two-player ball games as a PettingZoo ``ParallelEnv`` (paper Section 5.2): both players act
every step, each in its own frame (the right player sees the mirrored scene, ``TwoPlayerScene``),
so one policy network can play both sides.

Rewards, terminations and truncations are per agent; both agents end together (a fall, a point
lost, or N steps), after which ``agents`` is empty until the next ``reset``. ``infos[agent]``
holds that player's reward terms (``reward_<term>``), the events of the step and, on the last
step, ``episode_metrics``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pettingzoo import ParallelEnv

from fluidrl.scenes.base import TwoPlayerScene
from fluidrl.scenes.env import action_space, observation_space


class FluidParallelEnv(ParallelEnv):
    """One simulation (batch 1) of a two-player scene.

    Args:
        scene: a :class:`TwoPlayerScene` with batch 1.
        render_mode: "rgb_array" or None.
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "name": "fluidrl_ballgame_v0", "render_fps": 50}

    def __init__(self, scene: TwoPlayerScene, render_mode: str | None = None):
        if not isinstance(scene, TwoPlayerScene):
            raise TypeError(f"FluidParallelEnv needs a two-player scene, got {type(scene).__name__}")
        if scene.batch != 1:
            raise ValueError(f"FluidParallelEnv steps one simulation; the scene has batch {scene.batch}")
        self.scene = scene
        self.possible_agents = list(scene.agent_names)
        self.agents: list[str] = []
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / scene.dt)}
        self._obs_space = observation_space(scene)
        self._action_space = action_space(scene)
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str):
        return self._obs_space

    def action_space(self, agent: str):
        return self._action_space

    def _observations(self) -> dict:
        return {a: {k: v[0] for k, v in self.scene.observe(i).items()} for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None:
            seed = int(self._rng.integers(2**31))
        else:
            self._rng = np.random.default_rng(seed)
        self.scene.reset([0], [seed])
        self.agents = list(self.possible_agents)
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: dict):
        sc = self.scene
        own = [np.asarray(actions[a], dtype=np.float64).reshape(1, 3) for a in self.possible_agents]
        res = sc.step(sc.joint_action(own))
        obs = self._observations()
        ended = bool(res.terminated[0] or res.truncated[0])
        rewards, terms, truncs, infos = {}, {}, {}, {}
        for i, a in enumerate(self.possible_agents):
            rewards[a] = float(res.reward[0, i])
            terms[a] = bool(res.terminated[0])
            truncs[a] = bool(res.truncated[0])
            info = {f"reward_{k}": float(v[0, i]) for k, v in res.terms.items()}
            info.update({k: float(v[0]) for k, v in res.events.items() if v[0]})
            if ended:
                info["episode_metrics"] = sc.episode_metrics(0)
            infos[a] = info
        if ended:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self):
        if self.render_mode == "rgb_array":
            from fluidrl.scenes.render import frame

            return frame(self.scene, 0)
        return None

    def close(self) -> None:
        pass
