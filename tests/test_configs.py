"""Every config composes with Hydra's compose API and builds typed, validated objects.

In the manner of lightning-hydra-template's tests/test_configs.py: each primary config, with each
option of each group it uses, goes through ``fluidrl.app`` to typed objects; the YAML files state
exactly the dataclasses' fields and defaults; values out of range and unknown keys are refused
with a message naming the key.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from importlib.resources import files

import pytest
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import ConfigCompositionException
from omegaconf import DictConfig, OmegaConf

from fluidrl import app
from fluidrl.app.configs import PlayConfig
from fluidrl.bench.config import BenchConfig
from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
from fluidrl.scenes.rewards import REWARDS
from fluidrl.solver.config import ConfigError, SolverConfig
from fluidrl.solver.spec import BodySpec
from fluidrl.sweep.config import SweepConfig

PRIMARY_CONFIGS: dict[str, Callable[[DictConfig], object]] = {"bench": app.bench_job, "play": app.play_job,
                                                              "train": app.train_job}
"""Each primary config in conf/ and the app function that builds its job's typed objects."""

SCENE_SET_GROUPS = {"play": ("solver", "reward"), "train": ("solver", "reward")}
"""Groups a scene chooses itself (a liquid scene sets solver=liquid, each scene its reward): in
those primary configs only the scene's choice is composed, other combinations are refused by
design (test_scenes checks the refusal)."""

CONF = files(app.CONFIG_MODULE)


def _compose(name: str, overrides: Sequence[str] = ()) -> DictConfig:
    with initialize_config_module(app.CONFIG_MODULE, version_base="1.3"):
        return compose(name, overrides=list(overrides), return_hydra_config=True)


def _group_options(group: str) -> list[str]:
    with initialize_config_module(app.CONFIG_MODULE, version_base="1.3"):
        return GlobalHydra.instance().config_loader().get_group_options(group)


def _groups_used(name: str) -> list[str]:
    return [g for g in _compose(name).hydra.runtime.choices if not g.startswith("hydra/")]


def _cases() -> list[tuple[str, str, str]]:
    return [(name, group, option) for name in PRIMARY_CONFIGS for group in _groups_used(name)
            if group not in SCENE_SET_GROUPS.get(name, ()) for option in _group_options(group)]


def test_primary_configs_are_the_yaml_files_at_the_top_of_conf() -> None:
    on_disk = {p.name.removesuffix(".yaml") for p in CONF.iterdir() if p.name.endswith(".yaml")}
    assert on_disk == set(PRIMARY_CONFIGS)


def test_every_group_option_is_composed_by_some_primary_config() -> None:
    """No YAML file in a group goes untested: each belongs to a group a primary config uses."""
    groups = {g.split("@")[0] for name in PRIMARY_CONFIGS for g in _groups_used(name)}
    for folder in CONF.iterdir():
        # scene_base/ holds what scene variants share; each conf/scene/ file includes one; sweep/ holds
        # fluidrl sweep's grids, added as +sweep=<name> (tests/test_sweep.py composes each)
        if folder.is_dir() and folder.name not in ("hydra", "__pycache__", "scene_base", "sweep"):
            yamls = [p.name for p in folder.iterdir() if p.name.endswith(".yaml")]
            assert not yamls or folder.name in groups, f"conf/{folder.name}/ holds {yamls} but no primary config uses it"


@pytest.mark.parametrize("name", sorted(PRIMARY_CONFIGS))
def test_primary_config_builds_typed_objects(name: str) -> None:
    PRIMARY_CONFIGS[name](_compose(name))


@pytest.mark.parametrize(("name", "group", "option"), _cases())
def test_group_option_builds_typed_objects(name: str, group: str, option: str) -> None:
    # a recipe is its scene's (conf/train.yaml: recipe=${scene}): composed with that scene
    scene = [f"scene={option}"] if group == "recipe" else []
    PRIMARY_CONFIGS[name](_compose(name, [*scene, f"{group}={option}"]))


def _yaml_keys_and_values(path: str) -> dict:
    data = OmegaConf.to_container(OmegaConf.load(CONF.joinpath(path)))
    data.pop("defaults", None)
    return data


def _defaults(schema: type) -> dict:
    return dataclasses.asdict(schema())


def test_solver_default_yaml_states_every_field_at_its_default() -> None:
    assert _yaml_keys_and_values("solver/default.yaml") == _defaults(SolverConfig)


def test_bench_yaml_states_every_field_at_its_default() -> None:
    defaults = _defaults(BenchConfig)
    bodies = {key: defaults.pop(key) for key in ("ball", "cross")}   # composed from conf/body/
    assert _yaml_keys_and_values("bench.yaml")["bench"] == defaults
    bench = app.bench_config(_compose("bench").bench)
    for key, body in bodies.items():
        assert dataclasses.asdict(getattr(bench, key)) == body


TOP = ""
"""The section of a command's own keys: the top level of its primary config."""

DEFAULT_FILES: dict[type, tuple[str, str | None]] = {
    SolverConfig: ("solver/default.yaml", None),     # named variant: liquid
    BodySpec: ("body/ball.yaml", None),               # named variant: cross
    PolicyConfig: ("policy/default.yaml", None),      # named variants: paper, mlp
    AlgoConfig: ("algo/trpo.yaml", None),             # named variant: paper
    BenchConfig: ("bench.yaml", "bench"),
    SweepConfig: ("sweep/base.yaml", "sweep"),        # the other files are grids built on it
    TrainConfig: ("train.yaml", TOP),                 # a scene's training recipe (conf/recipe/) is a named variant
    PlayConfig: ("play.yaml", TOP),
    **{schema: (f"reward/{kind}.yaml", None) for kind, schema in REWARDS.items()},
}
"""Each config schema and the one YAML file that states its defaults; every other file of its group
is a named variant. The scene schemas have none: each conf/scene/*.yaml is a named scene."""


def _differences(stated: dict, default: dict, prefix: str = "") -> list[str]:
    out = []
    for key, value in stated.items():
        if isinstance(value, dict) and isinstance(default.get(key), dict):
            out += _differences(value, default[key], f"{prefix}{key}.")
        elif key not in default or value != default[key]:
            out.append(f"{prefix}{key}: {value!r} in the YAML, {default.get(key, 'no such field')!r} in the dataclass")
    return out


@pytest.mark.parametrize("schema", list(DEFAULT_FILES), ids=lambda schema: schema.__name__)
def test_the_default_yaml_of_a_schema_states_the_dataclass_defaults(schema: type) -> None:
    """One source for each default: a value the default file states is the dataclass's default, so
    an in-process ``Trainer(..., AlgoConfig(), ...)`` trains what ``fluidrl train`` trains."""
    path, section = DEFAULT_FILES[schema]
    data = _yaml_keys_and_values(path)
    default = _defaults(schema)
    stated = ({k: v for k, v in data.items() if k in default} if section == TOP else
              data[section] if section else data)
    assert stated, f"{path} states nothing of {schema.__name__}"
    assert not _differences(stated, default), f"{path}: {_differences(stated, default)}"


def test_every_registered_schema_has_its_default_file_or_is_a_scene() -> None:
    from hydra.core.config_store import ConfigStore

    from fluidrl.scenes import SCENE_KINDS, scene_classes

    store = ConfigStore.instance()
    registered = {OmegaConf.get_type(store.load(name).node) for name in store.list("") if name.endswith("_schema.yaml")}
    scenes = {scene_classes(kind)[0] for kind in SCENE_KINDS}
    assert registered - scenes <= set(DEFAULT_FILES), registered - scenes - set(DEFAULT_FILES)


@pytest.mark.parametrize("option", ["ball", "cross"])
def test_body_yaml_states_shape_constants_of_the_schema(option: str) -> None:
    """conf/body/*.yaml set the shape, size, density and contact constants, not a run's initial state."""
    data = _yaml_keys_and_values(f"body/{option}.yaml")
    fields = {f.name for f in dataclasses.fields(BodySpec)}
    assert set(data) <= fields and data["shape"] == option
    assert not set(data) & {"position", "velocity", "angle", "angular_velocity"}


def test_solver_defaults_are_the_papers_table_2() -> None:
    solver = app.solver_config(_compose("bench").solver)
    assert (solver.width, solver.height, solver.nx, solver.ny, solver.dt) == (5.0, 3.0, 160, 96, 0.02)


def test_overrides_reach_the_typed_objects() -> None:
    bench, solver = app.bench_job(_compose("bench", ["solver.nx=320", "solver.ny=192", "bench.mode=full"]))
    assert (solver.nx, solver.ny, solver.dx, bench.mode) == (320, 192, 5.0 / 320, "full")
    assert isinstance(solver.pressure, type(SolverConfig().pressure))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("solver.dt=-1", r"^solver\.dt must be > 0 s, got -1\.0$"),
        ("solver.nx=4", r"^solver\.nx must be in \[8, 4096\], got 4$"),
        ("solver.pressure.tol=0", r"^solver\.pressure\.tol must be in \(0, 1\), got 0\.0$"),
        ("bench.mode=bogus", r"^bench\.mode must be one of \('quick', 'full'\), got 'bogus'$"),
        ("bench.cases=[taylor_green,bogus]", r"^bench\.cases\[1\] must be one of"),
        ("bench.windows=0", r"^bench\.windows must be in \[1, 1000\], got 0$"),
        ("bench.batch=0", r"^bench\.batch must be in \[1, 4096\], got 0$"),
        ("bench.warmup_steps=-1", r"^bench\.warmup_steps must be >= 0, got -1$"),
        ("bench.window_steps=0", r"^bench\.window_steps must be >= 1, got 0$"),
        ("bench.ball.density_ratio=0", r"^bench\.ball\.density_ratio must be > 0, got 0\.0$"),
        ("bench.cross.restitution=2", r"^bench\.cross\.restitution must be in \[0, 1\], got 2\.0$"),
    ],
)
def test_out_of_range_values_are_refused_naming_the_key(override: str, message: str) -> None:
    cfg = _compose("bench", [override])
    with pytest.raises(ConfigError, match=message):
        app.bench_job(cfg)


def test_unknown_key_is_refused_when_composing() -> None:
    with pytest.raises(ConfigCompositionException) as info:
        _compose("bench", ["solver.foo=1"])
    assert "solver.foo" in str(info.value.__cause__)


@pytest.mark.parametrize(
    ("override", "key"),
    [("+solver.foo=1", "solver.foo"), ("++solver.pressure.foo=1", "solver.pressure.foo"), ("+bench.foo=1", "bench.foo"), ("+foo=1", "foo")],
)
def test_unknown_key_added_with_plus_is_refused_when_typing(override: str, key: str) -> None:
    # `+key=value` bypasses the struct flag while composing; the typing step must still refuse it.
    cfg = _compose("bench", [override])
    with pytest.raises(ConfigError, match=rf"^unknown key {key}\b"):
        app.bench_job(cfg)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("solver.dt=???", r"^solver\.dt: Missing mandatory value"),  # not silently the default
        ("solver.pressure.tol=${nope}", r"^solver\.pressure\.tol: Interpolation key 'nope' not found"),
    ],
)
def test_missing_and_unresolvable_values_are_refused(override: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        app.bench_job(_compose("bench", [override]))


def test_wrong_type_is_refused() -> None:
    with pytest.raises(ConfigCompositionException) as info:
        _compose("bench", ["solver.nx=abc"])
    assert "solver.nx" in str(info.value.__cause__)


def test_plain_mappings_are_typed_and_checked_the_same_way() -> None:
    assert app.solver_config({"nx": 320, "ny": 192}).dx == 5.0 / 320
    assert app.bench_config({}) == BenchConfig()
    with pytest.raises(ConfigError, match=r"^unknown key solver\.viscosity\.mu$"):
        app.solver_config({"viscosity": {"mu": 1.0}})
    with pytest.raises(ConfigError, match=r"^bench\.windows: "):
        app.bench_config({"windows": "many"})


def _scene_names() -> list[str]:
    return sorted(p.name.removesuffix(".yaml") for p in (CONF / "scene").iterdir() if p.name.endswith(".yaml"))


def test_the_stability_limit_is_twice_the_fastest_shipped_scene() -> None:
    """fluidrl.solver.config.SHIPPED_CFL is the largest u dt / dx of conf/scene/ (the fastest jet
    or initial body speed), and the stress tests at TESTED_CFL cover at least twice every shipped scene."""
    from fluidrl.solver.config import SHIPPED_CFL, TESTED_CFL

    cfls = {}
    for name in _scene_names():
        scene, _, solver = app.compose_scene(name)
        if not hasattr(scene, "jets"):     # shallow water: its sub-steps are CFL-bounded by construction
            continue
        fastest = max([jet.speed for jet in scene.jets] + [scene.init_speed])
        cfls[name] = fastest * solver.dt / solver.dx
    assert max(cfls.values()) == pytest.approx(SHIPPED_CFL), cfls
    assert TESTED_CFL >= 2.0 * SHIPPED_CFL


def test_every_scene_resolves_its_jets_to_the_explicit_lists_it_had() -> None:
    """tests/data/scene_jets.json holds every shipped scene's typed jets (JetTrack, and the solver's
    JetSpec) as commit c3113ea composed them, when each entry of ``scene.jets`` listed all its
    fields; stated once in ``scene.jet_defaults`` and per jet only where they differ, they are equal."""
    from pathlib import Path

    from fluidrl.scenes import scene_classes
    from fluidrl.scenes.jets import JetTrack
    from fluidrl.solver.spec import JetSpec

    expected = json.loads((Path(__file__).parent / "data" / "scene_jets.json").read_text())
    with_jets = [name for name in _scene_names() if hasattr(app.compose_scene(name)[0], "jets")]
    assert sorted(expected) == with_jets
    for name, old in expected.items():
        scene, _, solver = app.compose_scene(name)
        assert scene.jets == [JetTrack(**j) for j in old["jets"]], name
        flow = scene_classes(scene.kind)[1].flow_spec(scene, solver)
        assert flow.jets == [JetSpec(**j) for j in old["specs"]], name


def test_jet_entries_take_what_they_leave_unset_from_jet_defaults() -> None:
    from fluidrl.scenes.balance import BalanceConfig
    from fluidrl.scenes.jets import JetEntry, JetTrack, resolve_jets

    defaults = JetTrack(speed=11.0, model="inflow", track=[0.0, 3.0])
    jets, inherited = resolve_jets(defaults, [JetEntry(side="left"), JetEntry(side="right", speed=9.0),
                                              JetTrack(side="top")])
    assert jets == [JetTrack(side="left", speed=11.0, model="inflow", track=[0.0, 3.0]),
                    JetTrack(side="right", speed=9.0, model="inflow", track=[0.0, 3.0]), JetTrack(side="top")]
    assert "speed" in inherited[0] and "speed" not in inherited[1] and not inherited[2]
    assert jets[0].track is not jets[1].track is not defaults.track
    # typing a section completes the entries the same way
    cfg = app.configs.to_typed(BalanceConfig, {"jet_defaults": {"speed": 11.0}, "jets": [{}, {"speed": 9.0}]}, "scene")
    assert [j.speed for j in cfg.jets] == [11.0, 9.0] and all(isinstance(j, JetTrack) for j in cfg.jets)
    with pytest.raises(ConfigError, match=r"^scene\.jet_defaults\.speed \(of scene\.jets\[1\]\) must be >= 0 m/s"):
        app.configs.to_typed(BalanceConfig, {"jet_defaults": {"speed": -1.0}, "jets": [{"speed": 9.0}, {}]},
                             "scene").validate(5.0, 3.0)


@pytest.mark.parametrize("name", ["balance_smoke_cross", "balance_liquid_cross", "ballgame_winwin", "music",
                                  "shallow_water"])
def test_memory_estimate_covers_every_kind_of_scene(name: str) -> None:
    """app.SOLVER_BYTES_PER_CELL bounds the arrays a scene and its solver hold per cell and
    simulation (the heaviest of each kind, on the training grid, where the fixed arrays weigh more
    per cell; measured: 491, 357, 387, 355 bytes)."""
    import numpy as np

    from fluidrl.scenes import build_scene

    def nbytes(obj, seen) -> int:
        if id(obj) in seen:
            return 0
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            return obj.nbytes if obj.base is None else 0
        if isinstance(obj, dict):
            return sum(nbytes(v, seen) for v in obj.values())
        if isinstance(obj, (list, tuple)):
            return sum(nbytes(v, seen) for v in obj)
        return 0

    scene = build_scene(*app.compose_scene(name, ["solver.nx=80", "solver.ny=48", "solver.threads=1"]), batch=2)
    seen: set[int] = set()
    per_cell = (nbytes(vars(scene.sim), seen) + nbytes(vars(scene), seen)) / ((80 + 3) * (48 + 3) * 2)
    print(f"{name}: {per_cell:.0f} bytes per cell and simulation")
    assert per_cell <= app.SOLVER_BYTES_PER_CELL


@pytest.mark.parametrize("scene", sorted(p.name[:-5] for p in files("fluidrl.conf").joinpath("scene").iterdir()
                                         if p.name.endswith(".yaml")))
def test_fluidrl_train_of_every_scene_composes_and_passes_its_checks(scene: str) -> None:
    """``fluidrl train scene=<scene>`` with its recipe: the typed configs pass every up-front check
    (for example the policy's per-output initial values against the scene's action size)."""
    GlobalHydra.instance().clear()
    train, algo, policy, sc, reward, solver = app.compose_train([f"scene={scene}"])
    assert sc.name == scene and algo.iterations >= 1


def test_every_scene_kind_states_what_callers_look_up_on_its_class() -> None:
    """The scene protocol: each kind's class is a SceneBase and states its task metric (one of its
    episode metrics), the metric's direction, its 0/1 metrics, its field's channels, whether it
    draws frames and, from a config alone, its action's size; no caller keeps a table by kind."""
    from fluidrl.scenes import SCENE_KINDS, scene_classes
    from fluidrl.scenes.protocol import SceneBase

    shipped = {app.compose_scene(name)[0].kind: app.compose_scene(name)[0] for name in app.scene.scene_files()}
    assert set(shipped) == set(SCENE_KINDS)
    for kind, config in shipped.items():
        scene_class = scene_classes(kind)[1]
        assert issubclass(scene_class, SceneBase) and not scene_class.__abstractmethods__
        assert isinstance(scene_class.task_metric, str) and isinstance(scene_class.lower_is_better, bool)
        assert all(isinstance(m, str) for m in scene_class.binary_metrics)
        assert scene_class.field_channels >= 1 and scene_class.n_agents in (1, 2)
        actions = scene_class.actions(config)
        assert actions.size == (config.sources if kind == "shallow_water" else 3) and actions.meaning
        assert "" in scene_class.evaluation_configs(config)


def test_a_scene_class_that_leaves_a_class_entry_unset_fails_where_it_is_defined() -> None:
    from fluidrl.scenes.base import Scene

    with pytest.raises(TypeError, match=r"^scene class \S+\.Forgetful must set task_metric, lower_is_better, binary_metrics "):
        class Forgetful(Scene):
            reward_kind = "balance"

    class Base(Scene, abstract=True):   # a base for other scenes may leave them to its subclasses
        pass


def test_checking_a_scene_config_runs_the_scene_and_solver_rules_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """``scene_job`` (what each command's pre-check runs) checks the scene's rules and its solver's
    once each; the reward a controller is scored on is typed from its file alone."""
    from fluidrl.scenes.protocol import SceneBase
    from fluidrl.solver import BatchSolver

    calls = {"scene": 0, "solver": 0}
    scene_rules, solver_rules = SceneBase.check_scene.__func__, BatchSolver.check

    def scene_counted(cls, *args):
        calls["scene"] += 1
        return scene_rules(cls, *args)

    def solver_counted(*args):
        calls["solver"] += 1
        return solver_rules(*args)

    monkeypatch.setattr(SceneBase, "check_scene", classmethod(scene_counted))
    monkeypatch.setattr(BatchSolver, "check", staticmethod(solver_counted))
    app.compose_scene("balance_liquid_ball")
    assert calls == {"scene": 1, "solver": 1}
    app.scene.scene_common_reward.cache_clear()
    assert app.scene.scene_common_reward("balance_liquid_ball").kind == "balance"
    assert calls == {"scene": 1, "solver": 1}
