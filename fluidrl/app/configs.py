"""Config registration and typing: the structured schemas, the application's own (the run keys of
every command, ``fluidrl play``'s keys), one section to one typed object, and the checks every
command shares (the dump directory, the memory a run will hold).

Importing this module registers the structured schemas with Hydra's ConfigStore:

- ``solver_schema``: :class:`~fluidrl.solver.config.SolverConfig`, the base of every
  ``conf/solver/*.yaml`` (their defaults list starts with ``/solver_schema@_here_``);
- ``bench_schema``: :class:`~fluidrl.bench.config.BenchConfig`, placed at ``bench`` by
  ``conf/bench.yaml`` (``bench_schema@bench``);
- ``body_schema``: :class:`~fluidrl.solver.spec.BodySpec`, the base of every ``conf/body/*.yaml``;
- ``policy_schema``, ``algo_schema``, ``sweep_schema``: :class:`~fluidrl.rl.config.PolicyConfig`,
  :class:`~fluidrl.rl.config.AlgoConfig`, :class:`~fluidrl.sweep.config.SweepConfig`;
- ``<kind>_scene_schema`` (balance, winwin, zerosum, music, shallow_water): the scene configs of
  ``fluidrl.scenes``, the base of ``conf/scene_base/*.yaml``;
- ``<kind>_reward_schema``: the reward weights of ``fluidrl.scenes.rewards``, the base of
  ``conf/reward/*.yaml``;
- ``run_keys``: the keys of :class:`RunConfig` (``overwrite``) at their defaults, which
  ``conf/hydra/output/fluidrl.yaml`` places at the top level of every command's config.

So composing a config refuses an unknown key or a value of the wrong type, and converting a section
with :func:`to_typed` checks it again, refuses a number that is not finite and runs each
dataclass's ``__post_init__``.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

from fluidrl.bench.config import BenchConfig
from fluidrl.rl.config import AlgoConfig, PolicyConfig
from fluidrl.scenes import SCENE_KINDS, scene_classes
from fluidrl.scenes.rewards import REWARDS
from fluidrl.solver.config import ConfigError, SolverConfig, _check, check_finite
from fluidrl.solver.spec import BodySpec
from fluidrl.sweep.config import SweepConfig

CONFIG_MODULE = "fluidrl.conf"
"""The package holding the YAML configs (``conf/`` in the source tree)."""

_T = TypeVar("_T")


@dataclass
class RunConfig:
    """What every command's run directory obeys (top-level keys, ``fluidrl play overwrite=true``)."""

    overwrite: bool = False
    """Run into a directory that holds any command's results (``fluidrl.app.runs.RESULT_FILES``:
    trainer.pt, play.json, bench.json, summary.json, result.json), replacing them; without it such
    a directory is refused, whichever command made them."""


RUN_KEYS = tuple(f.name for f in dataclasses.fields(RunConfig))

CONTROLLERS = ("random", "scripted", "idle")


@dataclass
class PlayConfig:
    controller: str = "scripted"
    """random | scripted | idle | a shipped controller's name (``fluidrl.controllers``) | a
    ``fluidrl train`` run directory (its ``best.pt``, else its ``policy.pt``, in the mode the file
    names; the scene and grid are the run's unless overridden) or one of its policy files
    (``policies/policy_<k>.pt``). ``fluidrl play`` resolves a shipped name to its file
    (:func:`fluidrl.app.play.play_overrides`)."""
    opponent: str = ""
    """A ball game's right player: empty for the same controller as the left one, else any value
    ``controller`` takes (a head-to-head game: ``controller=<run> opponent=scripted``); refused on
    a scene of one player."""
    episodes: int = 4
    seed: int = 0
    record: bool = True
    record_every: int = 2
    video: bool = False
    video_fps: int = 25
    realtime: bool = False

    def validate(self) -> None:
        from fluidrl.controllers import shipped

        for key in ("controller", "opponent"):
            name = getattr(self, key)
            if name in CONTROLLERS or (key == "opponent" and not name):
                continue
            path = Path(name)
            if not ((path / "policy.pt").is_file() or (path.suffix == ".pt" and path.is_file())):
                raise ConfigError(f"{key} must be one of {CONTROLLERS}, a shipped controller ({', '.join(shipped())}), a run "
                                  "directory with a trained policy.pt (fluidrl train writes one) or a policy file"
                                  f"{' or empty' if key == 'opponent' else ''}, got {name!r}")
        _check(1 <= self.episodes <= 256, "episodes", "in [1, 256]", self.episodes)
        _check(self.seed >= 0, "seed", ">= 0 (episode k starts from seed + k)", self.seed)
        _check(self.record_every >= 1, "record_every", ">= 1", self.record_every)
        _check(1 <= self.video_fps <= 120, "video_fps", "in [1, 120]", self.video_fps)


PLAY_KEYS = tuple(f.name for f in dataclasses.fields(PlayConfig))


def run_config(cfg: DictConfig) -> RunConfig:
    """The typed run keys of a composed config (absent keys take their defaults)."""
    return to_typed(RunConfig, {k: cfg[k] for k in RUN_KEYS if k in cfg}, "")


def register_configs() -> None:
    """Store the structured schemas in Hydra's ConfigStore (idempotent: storing again replaces)."""
    cs = ConfigStore.instance()
    # Stored outside the groups, so that `solver=glob(*)` sweeps and option lists see only YAML files.
    cs.store(name="solver_schema", node=SolverConfig)
    cs.store(name="bench_schema", node=BenchConfig)
    cs.store(name="body_schema", node=BodySpec)
    cs.store(name="policy_schema", node=PolicyConfig)
    cs.store(name="algo_schema", node=AlgoConfig)
    cs.store(name="sweep_schema", node=SweepConfig)
    # plain values, not the dataclass: placed at the top level, a schema would type the whole config
    cs.store(name="run_keys", node=dataclasses.asdict(RunConfig()))
    for kind in SCENE_KINDS:
        cs.store(name=f"{kind}_scene_schema", node=scene_classes(kind)[0])
    for kind, schema in REWARDS.items():
        cs.store(name=f"{kind}_reward_schema", node=schema)


register_configs()


def compose(config_name: str, overrides: tuple[str, ...] | list[str] = ()) -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with the overrides through Hydra's compose API; inside a
    Hydra job (``fluidrl bench``'s recipes) the job's own search path serves."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        return hydra_compose(config_name, overrides=list(overrides))
    with initialize_config_module(CONFIG_MODULE, version_base="1.3"):
        return hydra_compose(config_name, overrides=list(overrides))


def override_value(overrides: list[str], key: str) -> str | None:
    """The value a command line gives ``key`` (the last one; ``+key=`` too), or None."""
    found = None
    for ov in overrides:
        k, eq, v = ov.partition("=")
        if eq and k.lstrip("+") == key:
            found = v
    return found


def to_typed(schema: type[_T], cfg: Any, key: str) -> _T:
    """Convert one config section to a validated instance of ``schema``.

    The section is turned into plain containers and merged onto a fresh copy of the schema, even
    when it was composed from that schema: a ``+solver.foo=1`` override adds a key under an open
    struct flag, and merging a DictConfig that already carries the schema's type keeps such a key,
    so only a merge of plain values refuses it. The same path types a dict built by hand.

    Args:
        schema: The dataclass to build.
        cfg: The section (a DictConfig or a plain mapping).
        key: Where the section lives in the full config (``"solver"``), for error messages.

    Raises:
        ConfigError: An unknown key, a value of the wrong type or a value out of range.
    """
    try:
        # throw_on_missing: merging a '???' onto the schema would silently keep the default.
        plain = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True) if OmegaConf.is_config(cfg) else cfg
        typed = OmegaConf.merge(OmegaConf.structured(schema), plain)
    except (ConfigKeyError, ConfigAttributeError) as exc:
        raise ConfigError(f"unknown key {_full_key(key, exc)}") from None
    except OmegaConfBaseException as exc:
        raise ConfigError(f"{_full_key(key, exc)}: {first_line(exc)}") from None
    obj = OmegaConf.to_object(typed)
    assert isinstance(obj, schema)
    check_finite(obj, key)
    return obj


def _full_key(section: str, exc: OmegaConfBaseException) -> str:
    """The key an OmegaConf error is about, from the root of the config.

    Errors raised on the composed section already carry the full path (``solver.dt``); errors
    from the merge of plain values carry it relative to the section (``dt``).
    """
    key = str(exc.full_key)
    if not section:
        return key
    return key if key == section or key.startswith(f"{section}.") else f"{section}.{key}"


def first_line(exc: BaseException) -> str:
    """An exception's first line (OmegaConf and Hydra append ``full_key: ...`` and hint lines)."""
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def refuse_unknown_sections(cfg: DictConfig, sections: tuple[str, ...]) -> None:
    """The primary configs have no schema of their own; refuse a stray top-level key by hand."""
    for key in cfg:
        if key not in sections and key != "hydra" and key not in RUN_KEYS:
            raise ConfigError(f"unknown key {key} (the sections are {', '.join(sections)})")


def top_level(schema: type[_T], cfg: DictConfig) -> _T:
    """A command's own keys, which sit at the top level of its config (``fluidrl play episodes=8``)."""
    return to_typed(schema, {f.name: cfg[f.name] for f in dataclasses.fields(schema)}, "")


def solver_config(cfg_solver: Any) -> SolverConfig:
    """Build the typed solver configuration from the ``solver`` section.

    Args:
        cfg_solver: The composed ``cfg.solver`` (or any mapping with SolverConfig's keys).

    Returns:
        A validated :class:`SolverConfig` with nested Pressure/Viscosity/Blowup configs.

    Raises:
        ConfigError: An unknown key, a wrong type or a value out of range; the one-line message
            names ``solver.<key>``.
    """
    return to_typed(SolverConfig, cfg_solver, "solver")


def bench_config(cfg_bench: Any) -> BenchConfig:
    """Build the typed benchmark configuration from the ``bench`` section.

    Args:
        cfg_bench: The composed ``cfg.bench`` (or any mapping with BenchConfig's keys).

    Returns:
        A validated :class:`BenchConfig`.

    Raises:
        ConfigError: An unknown key, a wrong type or a value out of range; the one-line message
            names ``bench.<key>``.
    """
    return to_typed(BenchConfig, cfg_bench, "bench")


PLUGIN_EXTRAS = {"hydra/launcher/ray": "ray", "hydra/launcher/submitit_local": "slurm",
                 "hydra/launcher/submitit_slurm": "slurm", "hydra/sweeper/optuna": "sweep"}
"""The configs of Hydra's plugins that conf/ chooses (launchers, a sweeper), and the extra of
pyproject.toml that installs each: without it, composing one fails for want of its config."""


def installed(module: str) -> bool:
    """Whether an optional dependency can be imported (without importing it)."""
    import importlib.util

    return importlib.util.find_spec(module) is not None


def check_installed(module: str, key: str, what: str, extra: str, instead: str) -> None:
    """Refuse a choice whose optional dependency is not installed (``fluidrl[<extra>]`` brings it).

    Args:
        module: The module the choice imports (``ray``).
        key: The choice, for the message (``ray_workers=2``).
        what: What the choice does with it (``sample on Ray actors``).
        extra: The extra of pyproject.toml that installs it.
        instead: The choice that needs nothing more.
    """
    if not installed(module):
        raise ConfigError(f"{key} needs {module} to {what}, and it is not installed: pip install 'fluidrl[{extra}]', "
                          f"or {instead}")


def check_dump_dir(solver: SolverConfig) -> None:
    """Refuse a blow-up dump directory that could not be written ("." is the run's own)."""
    path = Path(solver.blowup.dump_dir)
    if solver.blowup.dump_dir == ".":
        return
    if path.exists() and not path.is_dir():
        raise ConfigError(f"solver.blowup.dump_dir={path} is a file, not a directory")
    parent = next((p for p in (path, *path.parents) if p.exists()), Path("."))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"solver.blowup.dump_dir={path}: {parent} is not writable")


# ----------------------------------------------------------------------------------------------
# memory
# ----------------------------------------------------------------------------------------------
MEMORY_FRACTION = 0.5
"""A run may ask for at most this share of the machine's memory (the rest is the system's, the
Python process's own ~1 GB, and any other run beside it)."""

SOLVER_BYTES_PER_CELL = 700
"""Bytes per (nx + 3)(ny + 3) cells per simulation of a scene and its solver. Measured on
balance_smoke_cross (the largest of the shipped scenes), 640 x 384, B = 4, after two steps: 490
bytes of arrays and 645 of resident memory (the process's RSS growth) per cell and simulation;
rounded up. ``tests/test_configs.py`` counts every scene's arrays against it."""


def machine_memory() -> int:
    """Physical memory of this machine, bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def estimate_memory(solver: SolverConfig, batches: dict[str, int], extra: dict[str, int] | None = None) -> int:
    """Bytes a run's solvers (and buffers) will hold; refused above MEMORY_FRACTION of the machine.

    Args:
        solver: The grid.
        batches: The key that sets each batch of simulations built -> its size
            (``{"episodes": 4}``).
        extra: Other large buffers: the keys that size them -> bytes.

    Raises:
        ConfigError: One line naming the grid and batch keys and the estimate.
    """
    cells = (solver.nx + 3) * (solver.ny + 3)
    total = sum(SOLVER_BYTES_PER_CELL * cells * b for b in batches.values()) + sum((extra or {}).values())
    limit = MEMORY_FRACTION * machine_memory()
    if total > limit:
        keys = ", ".join(["solver.nx", "solver.ny", *batches, *(extra or {})])
        raise ConfigError(f"{keys}: the run would hold about {total / 2**30:.3g} GiB, more than "
                          f"{MEMORY_FRACTION:.0%} of this machine's {machine_memory() / 2**30:.3g} GiB; use a smaller "
                          "grid or batch")
    return total
