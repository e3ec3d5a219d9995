"""The scenes behind the standard interfaces: a gymnasium ``Env`` (one simulation), a gymnasium
``VectorEnv`` (B simulations in one batched solver call per step), and, for the two-player ball
games, a PettingZoo ``ParallelEnv`` (``fluidrl.scenes.multi``).

A scene is any :class:`~fluidrl.scenes.protocol.SceneBase` (the 2D
:class:`~fluidrl.scenes.base.Scene` and the 3D
:class:`~fluidrl.scenes.shallow_water.ShallowWaterScene` alike); these views use its ``batch``,
``dt``, ``n_agents``, ``action_size``, ``reset(members, seeds)``, ``step(world_action) ->
StepResult`` (reward terms, terminated/truncated, events), ``observe(agent)``,
``observation_shapes()``, ``idle_action()``, ``episode_metrics(b)``, ``joint_action`` and
``to_world_action``.

A controller, here and in ``fluidrl play``, is a callable ``(obs, scene, agent) -> (B, A)``: the
player's observation (a dict of (B, ...) arrays), the scene (scripted controllers read its
privileged state) and the player index; it returns that player's action in its own frame.

In a two-player scene the single-agent views control the left player; the right one is played by
an opponent controller (scripted by default; ``set_opponent`` installs any controller, e.g. the
learner's own policy for self-play, which then sees the mirrored scene).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from fluidrl.scenes.protocol import SceneBase

Controller = Callable[[dict, SceneBase, int], np.ndarray]


def observation_space(scene: SceneBase) -> spaces.Dict:
    """One player's observation space (shapes without the batch axis), float32."""
    return spaces.Dict({k: spaces.Box(-np.inf, np.inf, shape, np.float32)
                        for k, shape in scene.observation_shapes().items()})


def action_space(scene: SceneBase) -> spaces.Box:
    """One player's action space: ``scene.action_size`` values in [-1, 1] (``scene.actions(config)``
    says what they are)."""
    return spaces.Box(-1.0, 1.0, (scene.action_size,), np.float32)


def random_controller(seed: int | None = None) -> Controller:
    """Uniform actions in [-1, 1]^A from its own generator."""
    rng = np.random.default_rng(seed)

    def act(obs: dict, scene: SceneBase, agent: int) -> np.ndarray:
        return rng.uniform(-1.0, 1.0, (scene.batch, scene.action_size))

    return act


def idle_controller(obs: dict, scene: SceneBase, agent: int) -> np.ndarray:
    """The scene's idle action (2D: jet off and still; shallow water: the rest depth)."""
    return np.tile(scene.idle_action(), (scene.batch, 1))


def _take(obs: dict, b) -> dict:
    """Member b's observation, copied: the arrays it comes from are overwritten by an autoreset."""
    return {k: np.array(v[b]) for k, v in obs.items()}


def _member_seeds(seed: int | list[int] | None, n: int) -> list[int]:
    """The first n episode seeds of a vector reset: fresh entropy, seed + k, or the given list."""
    if seed is None:
        return [int(s) for s in np.random.SeedSequence().generate_state(n)]
    if isinstance(seed, int):
        return [seed + k for k in range(n)]
    return list(seed)[:n]


def check_action(action, batch: int | None, size: int = 3) -> np.ndarray:
    """The action as float64 of shape (size,) or (batch, size), or a ValueError saying what is wrong."""
    shape = (size,) if batch is None else (batch, size)
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be an array of shape {shape} in [-1, 1], got {type(action).__name__}") from None
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"action must be finite, got {a[tuple(bad)]} at index {tuple(int(i) for i in bad)}: {a.tolist()}")
    return a


class _Stepper:
    """Shared by the single and vector views: the learner's player, the opponent, metrics."""

    def __init__(self, scene: SceneBase, opponent: Controller | None):
        self.scene = scene
        if scene.n_agents == 2 and opponent is None:
            from fluidrl.scenes.scripted import scripted_controller

            opponent = scripted_controller(scene)
        self.opponent = opponent

    def world_action(self, action: np.ndarray) -> np.ndarray:
        sc = self.scene
        a = check_action(action, sc.batch, sc.action_size)
        if sc.n_agents == 1:
            return a[:, None, :]
        other = self.opponent(sc.observe(1), sc, 1)
        return sc.joint_action([a, other])

    def infos(self, res, members) -> list[dict]:
        out = []
        for b in members:
            info: dict[str, Any] = {f"reward_{k}": float(v[b, 0]) for k, v in res.terms.items()}
            info.update({k: float(v[b]) for k, v in res.events.items() if v[b]})
            if res.terminated[b] or res.truncated[b]:
                info["episode_metrics"] = self.scene.episode_metrics(b)
            out.append(info)
        return out


class FluidEnv(gym.Env):
    """One simulation of a scene as a gymnasium environment (the left player in a ball game).

    ``reset(seed=s)`` starts the episode from seed s (the same seed, the same episode);
    ``info`` holds each reward term (``reward_<term>``), the events of the step and, on the last
    step, ``episode_metrics``.
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, scene: SceneBase, opponent: Controller | None = None, render_mode: str | None = None):
        if scene.batch != 1:
            raise ValueError(f"FluidEnv steps one simulation; the scene has batch {scene.batch} (use FluidVectorEnv)")
        if render_mode == "rgb_array" and not scene.draws_frames:
            raise ValueError(f"render_mode='rgb_array': {type(scene).__name__} draws no RGB frames (its recording "
                             "draws it: fluidrl.scenes.record.log_scene_frame)")
        self.scene = scene
        self._stepper = _Stepper(scene, opponent)
        self.observation_space = observation_space(scene)
        self.action_space = action_space(scene)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / scene.dt)}
        self._needs_reset = True

    def set_opponent(self, opponent: Controller) -> None:
        """The right player's controller (e.g. the learner itself, for self-play)."""
        self._stepper.opponent = opponent

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31))
        self.scene.reset([0], [seed])
        self._needs_reset = False
        return _take(self.scene.observe(0), 0), {}

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("FluidEnv.step called on a finished episode (or before reset): call reset() first")
        res = self.scene.step(self._stepper.world_action(check_action(action, None, self.scene.action_size)[None]))
        self._needs_reset = bool(res.terminated[0] or res.truncated[0])
        obs = _take(self.scene.observe(0), 0)
        info = self._stepper.infos(res, [0])[0]
        return obs, float(res.reward[0, 0]), bool(res.terminated[0]), bool(res.truncated[0]), info

    def render(self):
        if self.render_mode == "rgb_array":
            from fluidrl.scenes.render import frame

            return frame(self.scene, 0)
        return None


class FluidVectorEnv(VectorEnv):
    """B simulations of a scene stepped together: one batched solver call per step.

    Autoreset is SAME_STEP, and ``infos`` has gymnasium 1.x's vector layout (as
    ``VectorEnv._add_info`` builds it): ``infos["reward_<term>"]`` and each event of the step are
    (B,) arrays with a ``_<key>`` mask; when an episode ends, ``infos["final_obs"]`` (an object
    array of the ended members' own observation dicts, copies) and ``infos["final_info"]`` (a dict of
    arrays, ``episode_metrics`` among them) are masked by ``_final_obs`` / ``_final_info``, and the
    returned observation is that of the new episode.

    With ``autoreset=False`` (AutoresetMode.DISABLED, the evaluation protocol's mode,
    ``fluidrl.scenes.evaluate``) an episode that ended is not restarted: the member holds still,
    every player's action replaced by the idle one, until the next ``reset``, while the others run
    on. ``final_obs`` and ``final_info`` are given once, on the step it ended, and the observation
    returned for it is its own; its later steps' rewards and flags mean nothing.

    ``last_result``: the scene's :class:`~fluidrl.scenes.protocol.StepResult` of the last step (every
    player's reward terms, the events), for a caller that draws the steps.
    """

    metadata: ClassVar[dict] = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, scene: SceneBase, opponent: Controller | None = None, autoreset: bool = True):
        self.scene = scene
        self._stepper = _Stepper(scene, opponent)
        self.autoreset = autoreset
        if not autoreset:
            self.metadata = {**self.metadata, "autoreset_mode": AutoresetMode.DISABLED}
        self._ended = np.zeros(scene.batch, dtype=bool)
        self.last_result = None
        self.num_envs = scene.batch
        self.single_observation_space = observation_space(scene)
        self.single_action_space = action_space(scene)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def set_opponent(self, opponent: Controller) -> None:
        self._stepper.opponent = opponent

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        B = self.num_envs
        seeds = _member_seeds(seed, B)
        self.scene.reset(np.arange(B), seeds)
        self._ended[:] = False
        return self.scene.observe(0), {}

    def step(self, actions):
        sc = self.scene
        world = self._stepper.world_action(actions)
        if self._ended.any():
            world = world.copy()    # may be a view of the caller's actions
            world[self._ended] = sc.idle_action()
        res = self.last_result = sc.step(world)
        done = (res.terminated | res.truncated) & ~self._ended
        obs = sc.observe(0)
        # the layout VectorEnv._add_info builds, made from whole arrays: every member has each
        # reward term; an event is present (masked in) only where it happened
        infos: dict[str, Any] = {}
        for k, v in res.terms.items():
            infos[f"reward_{k}"], infos[f"_reward_{k}"] = v[:, 0].copy(), np.ones(self.num_envs, dtype=bool)
        for k, v in res.events.items():
            hit = v != 0
            if hit.any():
                infos[k], infos[f"_{k}"] = np.where(hit, v, 0.0), hit
        if done.any():
            ended = np.flatnonzero(done)
            for b, info in zip(ended, self._stepper.infos(res, ended), strict=True):
                infos = self._add_info(infos, {"final_obs": _take(obs, b), "final_info": info}, int(b))
            if self.autoreset:
                sc.reset(ended)
                fresh = sc.observe(0)
                for k in obs:
                    obs[k][ended] = fresh[k][ended]
            else:
                self._ended[ended] = True
        return obs, res.reward[:, 0].copy(), res.terminated.copy(), res.truncated.copy(), infos


class SelfPlayVectorEnv(VectorEnv):
    """Both players of B two-player scenes as 2B rows of one vector env (Section 5.2's one network
    for both players): rows 0..B-1 are the left players, rows B..2B-1 the right players, each
    observing and acting in its own frame (the right player's scene mirrored about x = W / 2), so
    one batched policy call acts for both and both players' samples train the one network.

    ``reset(seed=[s_0, .., s_{2B-1}])`` starts scene b from s_b (the seeds of the right players'
    rows are not used: a game is one episode for both). Rewards, terms and episode metrics are the
    row's player's (``return`` is that player's return); both rows of a scene end together.
    Autoreset and the ``infos`` layout are those of :class:`FluidVectorEnv`.
    """

    metadata: ClassVar[dict] = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, scene: SceneBase):
        if scene.n_agents != 2:
            raise ValueError(f"SelfPlayVectorEnv needs a two-player scene, got {type(scene).__name__}")
        self.scene = scene
        self.games = scene.batch
        self.num_envs = 2 * scene.batch
        self.single_observation_space = observation_space(scene)
        self.single_action_space = action_space(scene)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def _observe(self) -> dict[str, np.ndarray]:
        left = self.scene.observe(0)
        right = self.scene.mirrored(left)
        return {k: np.concatenate([left[k], right[k]]) for k in left}

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        B = self.games
        seeds = _member_seeds(seed, B)
        self.scene.reset(np.arange(B), seeds)
        return self._observe(), {}

    def _metrics(self, b: int, agent: int) -> dict[str, float]:
        m = self.scene.episode_metrics(b)
        m["return"] = float(self.scene.episode_return[b, agent])
        return m

    def step(self, actions):
        sc, B = self.scene, self.games
        a = check_action(actions, self.num_envs, sc.action_size)
        res = sc.step(sc.joint_action([a[:B], a[B:]]))
        rows = np.arange(self.num_envs)
        game, agent = rows % B, rows // B
        terminated, truncated = res.terminated[game], res.truncated[game]
        obs = self._observe()
        infos: dict[str, Any] = {}
        for k, v in res.terms.items():
            infos[f"reward_{k}"], infos[f"_reward_{k}"] = v[game, agent].copy(), np.ones(self.num_envs, dtype=bool)
        for k, v in res.events.items():
            hit = v[game] != 0
            if hit.any():
                infos[k], infos[f"_{k}"] = np.where(hit, v[game], 0.0), hit
        done = res.terminated | res.truncated
        if done.any():
            ended = np.flatnonzero(done)
            for r in np.flatnonzero(done[game]):
                b, k = int(game[r]), int(agent[r])
                info = {f"reward_{t}": float(v[b, k]) for t, v in res.terms.items()}
                info.update({e: float(v[b]) for e, v in res.events.items() if v[b]})
                info["episode_metrics"] = self._metrics(b, k)
                infos = self._add_info(infos, {"final_obs": _take(obs, r), "final_info": info}, int(r))
            sc.reset(ended)
            fresh = self._observe()
            for k in obs:
                obs[k][done[game]] = fresh[k][done[game]]
        return obs, res.reward[game, agent].copy(), terminated.copy(), truncated.copy(), infos
