"""Scenes from configs: the typed (scene, reward, solver) of a composed config, a named scene
composed from ``conf/scene/<name>.yaml``, and its gymnasium and PettingZoo environments."""

from __future__ import annotations

import functools
from typing import Any

from omegaconf import DictConfig, OmegaConf

from fluidrl.app.configs import (CONFIG_MODULE, PLAY_KEYS, check_dump_dir, compose, refuse_unknown_sections,
                                 solver_config, to_typed)
from fluidrl.scenes import SCENE_KINDS, scene_classes
from fluidrl.scenes.rewards import REWARDS
from fluidrl.solver.config import ConfigError


def scene_job(cfg: DictConfig, sections: tuple[str, ...] = ("scene", "reward", "solver")):
    """Typed (scene, reward, solver) configs from a composed config with those sections.

    The scene and reward schemas are chosen by their ``kind``; the scene's class then checks every
    rule between the three (``check``: its config against the domain, the reward's kind, what the
    scene and its solver need) without building anything.

    Raises:
        ConfigError: any key unknown, mistyped or out of range (one line naming it).
    """
    refuse_unknown_sections(cfg, sections)
    solver = solver_config(cfg.solver)
    kind = cfg.scene.get("kind", None)
    scene_class = scene_classes(kind)[1]   # refuses an unknown kind
    scene = _scene_config(kind, cfg.scene)
    reward = reward_config(cfg.reward)
    scene_class.check(scene, reward, solver)
    check_dump_dir(solver)
    return scene, reward, solver


def reward_config(cfg_reward: Any):
    """The reward section typed by the schema of its ``kind`` (``fluidrl.scenes.rewards.REWARDS``)."""
    kind = cfg_reward.get("kind", None)
    if kind not in REWARDS:
        raise ConfigError(f"reward.kind must be one of {tuple(REWARDS)}, got {kind!r}")
    return to_typed(REWARDS[kind], cfg_reward, "reward")


def _scene_config(kind: str, cfg_scene: Any):
    """The scene section typed by the schema of its kind; a kind changed by hand (``scene.kind=music``
    on a balance scene) is refused by naming the kind the keys belong to and the way to pick a
    scene of the asked kind, not by the first key that the asked kind lacks."""
    try:
        return to_typed(scene_classes(kind)[0], cfg_scene, "scene")
    except ConfigError as exc:
        if not str(exc).startswith("unknown key"):
            raise
        for other in SCENE_KINDS:
            if other == kind:
                continue
            try:
                to_typed(scene_classes(other)[0], {**OmegaConf.to_container(cfg_scene), "kind": other}, "scene")
            except ConfigError:
                continue
            raise ConfigError(f"scene.kind={kind}: the scene's keys are a {other} scene's ({exc}); pick a {kind} "
                              "scene with scene=<name> (the options: 'fluidrl play --help') instead of changing "
                              "scene.kind") from None
        raise


def compose_scene(scene: str, overrides: tuple[str, ...] | list[str] = ()):
    """Compose ``conf/play.yaml`` with ``scene=<scene>`` and the overrides (Hydra's compose API),
    and return the typed (scene, reward, solver) configs."""
    cfg = compose("play", [f"scene={scene}", *overrides])
    return scene_job(cfg, ("scene", "reward", "solver", *PLAY_KEYS))


def scene_files() -> set[str]:
    """The names of the shipped scenes (``conf/scene/<name>.yaml``)."""
    from importlib.resources import files

    return {p.name[:-5] for p in (files(CONFIG_MODULE) / "scene").iterdir() if p.name.endswith(".yaml")}


@functools.lru_cache(maxsize=None)
def scene_common_reward(name: str):
    """The reward every controller of a scene is scored on: the scene's reward file (its paper
    table's weights), whatever the training weights (Section 5.5's rescaled reward); None for a
    scene that is not a shipped one. Only the reward section is typed: the scene it is scored on
    is the caller's, checked there."""
    if name not in scene_files():
        return None
    reward = reward_config(compose("play", [f"scene={name}"]).reward)
    reward.validate()
    return reward


def make_scene(scene: str, overrides: tuple[str, ...] | list[str] = (), batch: int = 1):
    """A named scene (``conf/scene/<scene>.yaml``) over B simulations."""
    from fluidrl.scenes import build_scene

    return build_scene(*compose_scene(scene, overrides), batch=batch)


def make_env(scene: str = "balance_smoke_ball", overrides: tuple[str, ...] | list[str] = (), num_envs: int | None = None,
             render_mode: str | None = None, opponent=None):
    """The gymnasium entry point of the registered ``fluidrl/...`` environments.

    Args:
        scene: ``conf/scene/<scene>.yaml``.
        overrides: Hydra overrides, e.g. ``["scene.observation=low_dim", "solver.threads=1"]``.
        num_envs: None for a :class:`~fluidrl.scenes.env.FluidEnv`; B for a
            :class:`~fluidrl.scenes.env.FluidVectorEnv` stepping B simulations in one batch.
        render_mode: "rgb_array" or None (single environment only).
        opponent: the right player's controller in a ball game (default: scripted).
    """
    from fluidrl.scenes.env import FluidEnv, FluidVectorEnv

    if num_envs is None:
        return FluidEnv(make_scene(scene, overrides, 1), opponent=opponent, render_mode=render_mode)
    return FluidVectorEnv(make_scene(scene, overrides, num_envs), opponent=opponent)


def make_parallel_env(scene: str = "ballgame_winwin", overrides: tuple[str, ...] | list[str] = (),
                      render_mode: str | None = None):
    """A two-player scene (``conf/scene/<scene>.yaml``) as a PettingZoo ``ParallelEnv``
    (:class:`~fluidrl.scenes.multi.FluidParallelEnv`, one simulation)."""
    from fluidrl.scenes.multi import FluidParallelEnv

    return FluidParallelEnv(make_scene(scene, overrides, 1), render_mode=render_mode)


def announce_compilation(scene) -> None:
    """Say so before a scene's first step compiles the solver's kernels (the first run on a
    machine): where its class says they are not cached (``kernels_cached``)."""
    if not scene_classes(scene.kind)[1].kernels_cached(scene):
        print("compiling the solver's kernels for this kind of scene: first run only (1-2 minutes on 2 cores), "
              "then cached", flush=True)
