"""The paper's scenes (Section 5: the 2D ones and the 3D shallow-water one): configs, batched episodes, rewards, gymnasium/PettingZoo views.

``SCENE_KINDS`` maps a scene config's ``kind`` to its config schema and scene class (imported on
first use, so that listing them loads no solver); every scene class implements the scene protocol
(``fluidrl.scenes.protocol.SceneBase``), whose class-level entries (the task metric, its direction,
the 0/1 metrics, the action's size, the drawing, the number of players) are what a caller looks up
by kind, from ``scene_classes(kind)``. ``build_scene`` makes the scene from typed configs;
``fluidrl.app.make_env`` composes a named ``conf/scene/*.yaml`` and wraps it.
"""

from __future__ import annotations

import importlib

import gymnasium

SCENE_KINDS = {
    "balance": ("fluidrl.scenes.balance", "BalanceConfig", "BalanceScene"),
    "winwin": ("fluidrl.scenes.ballgame", "WinWinConfig", "WinWinScene"),
    "zerosum": ("fluidrl.scenes.ballgame", "ZeroSumConfig", "ZeroSumScene"),
    "music": ("fluidrl.scenes.music", "MusicConfig", "MusicScene"),
    "shallow_water": ("fluidrl.scenes.shallow_water", "ShallowWaterConfig", "ShallowWaterScene"),
}

SCENE_NAMES = {
    "balance_smoke_ball": "BalanceSmokeBall",
    "balance_smoke_cross": "BalanceSmokeCross",
    "balance_liquid_ball": "BalanceLiquidBall",
    "balance_liquid_cross": "BalanceLiquidCross",
    "ballgame_winwin": "BallGameWinWin",
    "ballgame_zerosum": "BallGameZeroSum",
    "ballgame_winwin_smoke": "BallGameWinWinSmoke",
    "ballgame_zerosum_smoke": "BallGameZeroSumSmoke",
    "music": "MusicBallPlayer",
    "shallow_water": "ShallowWater",
}
"""conf/scene/<name>.yaml -> gymnasium id ``fluidrl/<Id>-v0``."""


def scene_classes(kind: str):
    """(config class, scene class) of a scene kind.

    Raises:
        ConfigError: ``kind`` is none of ``SCENE_KINDS`` (naming ``scene.kind``).
    """
    if kind not in SCENE_KINDS:
        from fluidrl.solver.config import ConfigError

        raise ConfigError(f"scene.kind must be one of {tuple(SCENE_KINDS)}, got {kind!r}")
    module, config_name, scene_name = SCENE_KINDS[kind]
    mod = importlib.import_module(module)
    return getattr(mod, config_name), getattr(mod, scene_name)


def build_scene(config, reward, solver, batch: int = 1):
    """The scene class of ``config.kind`` over B simulations."""
    return scene_classes(config.kind)[1](config, reward, solver, batch)


for _name, _id in SCENE_NAMES.items():
    if f"fluidrl/{_id}-v0" not in gymnasium.registry:
        gymnasium.register(id=f"fluidrl/{_id}-v0", entry_point="fluidrl.app:make_env", kwargs={"scene": _name})
