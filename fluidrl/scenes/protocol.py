"""The scene protocol: what every scene class gives the environments, the evaluation and the
commands, the 2D scenes (:class:`~fluidrl.scenes.base.Scene`) and the shallow-water scene
(:class:`~fluidrl.scenes.shallow_water.ShallowWaterScene`) alike.

A scene class states at class level what callers look up before a scene is built (the task
metric and its direction, the 0/1 metrics, the field's channels, whether it draws RGB frames)
and answers, from a typed config alone, the action's size (:meth:`SceneBase.actions`), the
configs its evaluations score on and whether its kernels are compiled. A class that leaves one of
the class-level entries unset fails when it is defined, so a new scene is one class (listed in
``fluidrl.scenes.SCENE_KINDS``) and one ``conf/scene/*.yaml``, with nothing to add elsewhere.

An instance steps B episodes: ``reset(members, seeds)``, ``step(world_action) -> StepResult``,
``observe(agent)``, ``observation_shapes()``, ``idle_action()``, ``episode_metrics(b)``,
``markers(b)``, ``lit_solids(b)``, ``caption(b)``, ``scripted_action(agent)``, ``joint_action``
/ ``to_world_action`` and :meth:`SceneBase.draw`; besides ``batch``, ``dt``, ``n_agents``,
``action_size``, ``config``, ``sim`` (its solver), ``step_index``, ``episode_return`` and ``done``.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fluidrl.solver.config import _check

UNSEEDED_TAG = 0x5EED
"""Entropy tag of the generators of members never reset with a seed (disjoint from int seeds)."""
MAX_STEPS = 10**5
"""An episode's steps at most (``scene.steps``; ``algo.horizon``'s bound too): a rollout holds
every step of its trajectories (2000 s of simulated time at dt 0.02 s)."""


@dataclass
class StepResult:
    """One step of B simulations."""

    terms: dict[str, np.ndarray]
    """Reward terms, each (B, n_agents)."""
    reward: np.ndarray
    """(B, n_agents): the sum of the terms."""
    terminated: np.ndarray
    """(B,) the task ended (a fall, a point lost, the sheet played): no bootstrapping past it."""
    truncated: np.ndarray
    """(B,) the episode reached N steps without terminating: bootstrap from the last state."""
    events: dict[str, np.ndarray]
    """(B,) per event name: 1 on the step it happened (contact onsets, crossings, notes)."""


@dataclass(frozen=True)
class Actions:
    """A player's action: ``size`` values in [-1, 1], and what they are (for messages)."""

    size: int
    meaning: str
    """``track, tilt, on/off``; ``source depths``."""


CLASS_ENTRIES = ("reward_kind", "task_metric", "lower_is_better", "binary_metrics", "field_channels", "draws_frames")
"""What every concrete scene class sets (see :class:`SceneBase`)."""


class SceneBase(abc.ABC):
    """B episodes of one task (the module docstring has the protocol).

    A subclass that is a base for others rather than a task of its own is declared with
    ``class Scene(SceneBase, abstract=True)``; every other subclass must set (or inherit) each of
    :data:`CLASS_ENTRIES`, else defining it raises TypeError.
    """

    reward_kind: ClassVar[str]
    """The ``reward.kind`` this scene is scored by (its ``fluidrl.scenes.rewards`` schema)."""
    task_metric: ClassVar[str]
    """The episode metric the progress bar and the learning curve show, ``best.pt`` is chosen by
    and a sweep reports."""
    lower_is_better: ClassVar[bool]
    """The task metric's direction (a distance: True)."""
    binary_metrics: ClassVar[tuple[str, ...]]
    """The episode metrics that are 0/1 (their 95 % interval is Wilson's, the others' Student's t)."""
    field_channels: ClassVar[int]
    """The field observation is (field_channels, ny, nx)."""
    draws_frames: ClassVar[bool]
    """Whether ``fluidrl.scenes.render.frame`` draws it (``fluidrl play video=true``,
    ``render_mode="rgb_array"``); every scene draws into a Rerun recording (:meth:`draw`)."""
    n_agents: ClassVar[int] = 1
    agent_names: ClassVar[tuple[str, ...]] = ("player",)

    def __init_subclass__(cls, abstract: bool = False, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        missing = [] if abstract else [name for name in CLASS_ENTRIES if not hasattr(cls, name)]
        if missing:
            raise TypeError(f"scene class {cls.__module__}.{cls.__name__} must set {', '.join(missing)} "
                            "(fluidrl.scenes.protocol.SceneBase)")

    # ------------------------------------------------------------------------------------------
    # from the configs alone
    # ------------------------------------------------------------------------------------------
    @classmethod
    def check(cls, config, reward, solver):
        """Every rule the scene and its solver enforce on (scene, reward, solver), without building
        anything: a command runs this before it makes a run directory.

        Returns:
            What the scene's solver is built from (:meth:`solver_spec`).

        Raises:
            ConfigError: One line naming the key to change.
        """
        spec = cls.check_scene(config, reward, solver)
        cls.check_solver(solver, spec)
        return spec

    @classmethod
    def check_scene(cls, config, reward, solver):
        """The scene's own rules: its config against the domain, the reward's kind and weights,
        and what the scene asks of the solver section (:meth:`solver_spec`); the solver's own
        rules are :meth:`check_solver`'s, which the solver's constructor runs itself."""
        config.validate(solver.width, solver.height)
        _check(reward.kind == cls.reward_kind, "reward.kind", f"{cls.reward_kind!r} for scene kind {config.kind!r} "
               f"(reward={cls.reward_kind})", reward.kind)
        reward.validate()
        return cls.solver_spec(config, solver)

    @classmethod
    @abc.abstractmethod
    def solver_spec(cls, config, solver):
        """What the scene's solver is built from, once the rules between the scene and the solver
        section hold (the 2D scenes: the flow, within the stability limit)."""

    @classmethod
    @abc.abstractmethod
    def check_solver(cls, solver, spec) -> None:
        """The solver's own rules on ``spec`` (its class's ``check``)."""

    @classmethod
    @abc.abstractmethod
    def actions(cls, config) -> Actions:
        """A player's action in a scene of this config."""

    @classmethod
    @abc.abstractmethod
    def kernels_cached(cls, config) -> bool:
        """False where the first step will compile a kernel for a minute or more, which a command
        says before it does."""

    @classmethod
    def evaluation_configs(cls, config) -> dict:
        """The scene configs an evaluation scores on, by metric prefix: ``""`` the reported one
        (and the recorded episode); a scene trained on fixed episodes adds those."""
        return {"": config}

    # ------------------------------------------------------------------------------------------
    # episodes
    # ------------------------------------------------------------------------------------------
    @abc.abstractmethod
    def reset(self, members=None, seeds=None) -> None:
        """Start new episodes in ``members`` (default all), each from its own seed (an int, or
        None: continue that member's generator)."""

    @abc.abstractmethod
    def step(self, action: np.ndarray) -> StepResult:
        """Advance every member one env step with world-frame actions (2D: (B, J, 3) per jet;
        shallow water: (B, 1, K)), as :meth:`joint_action` makes them."""

    @abc.abstractmethod
    def episode_metrics(self, b: int) -> dict[str, float]:
        """The task metrics of member b's episode so far (read when it ends): ``return``,
        ``steps`` and the task's, :attr:`task_metric` among them."""

    @abc.abstractmethod
    def idle_action(self) -> np.ndarray:
        """(A,) a player's action that does nothing to the task."""

    @abc.abstractmethod
    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """The scripted baseline's (B, A) action for a player, in its own frame."""

    def joint_action(self, actions: list[np.ndarray]) -> np.ndarray:
        """World-frame (B, players, A) from each player's (B, A) action in its own frame."""
        return np.asarray(actions[0], dtype=np.float64).reshape(self.batch, 1, -1)

    def to_world_action(self, agent: int, action: np.ndarray) -> np.ndarray:
        """A player's action in its frame, in the world's."""
        return action

    # ------------------------------------------------------------------------------------------
    # observations and drawing
    # ------------------------------------------------------------------------------------------
    @abc.abstractmethod
    def observe(self, agent: int = 0) -> dict[str, np.ndarray]:
        """A player's observation: ``features`` (B, F) float32 and, with observation "field",
        ``field`` (B, field_channels, ny, nx) float32."""

    @abc.abstractmethod
    def feature_size(self) -> int:
        """F, the length of a player's feature vector."""

    def observation_shapes(self) -> dict[str, tuple[int, ...]]:
        """One player's observation shapes, without the batch axis (see :meth:`observe`)."""
        shapes = {}
        if self.config.observation == "field":
            shapes["field"] = (self.field_channels, self.sim.ny, self.sim.nx)
        shapes["features"] = (self.feature_size(),)
        return shapes

    def markers(self, b: int) -> dict[str, np.ndarray]:
        """Points (N, 2) in m to draw for member b (targets, the pad to hit); none by default."""
        return {}

    def lit_solids(self, b: int) -> dict[str, str]:
        """Static solids to draw lit for member b, by name, each with its state ("good" or "bad":
        ``fluidrl.scenes.render.STATE_COLOURS``); none by default."""
        return {}

    def caption(self, b: int) -> list[tuple[str, str]]:
        """Words to show beside member b's frame (a sheet of notes), each with its state ("good",
        "bad", "current" or ""); none by default."""
        return []

    @abc.abstractmethod
    def draw(self, log, member: int = 0) -> None:
        """Member ``member``'s state into a Rerun recording (a ``RerunLogger``): what
        ``fluidrl.scenes.record.log_scene_frame`` draws besides the reward terms and events."""
