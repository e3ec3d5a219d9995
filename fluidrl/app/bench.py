"""``fluidrl bench``: the typed configs of the benchmark, the recipes of its training cases, and
the run (``fluidrl.bench.solver_bench.run``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from omegaconf import DictConfig

from fluidrl.app.configs import (bench_config, check_dump_dir, estimate_memory, first_line, refuse_unknown_sections,
                                 run_config, solver_config)
from fluidrl.app.runs import Results, check_run_dir, dumps_into, recorded, run_directory
from fluidrl.bench.config import BenchConfig
from fluidrl.solver.config import ConfigError, SolverConfig, check_stability

RESULTS = Results()


def bench_job(cfg: DictConfig) -> tuple[BenchConfig, SolverConfig]:
    """Build every typed object the ``bench`` job needs from the composed ``bench`` config.

    Raises:
        ConfigError: Any section is invalid, or there is a top-level key besides bench and solver.
    """
    refuse_unknown_sections(cfg, ("bench", "solver"))
    bench, solver = bench_config(cfg.bench), solver_config(cfg.solver)   # BenchConfig checks its bodies
    run_config(cfg)
    check_dump_dir(solver)
    from fluidrl.bench import cases

    # The solver's dt and grid drive the smoke jet, coupled-body and liquid cases, each at the
    # cases' jet speed; the other cases pick their own dt from a CFL number.
    check_stability(solver, cases.smoke_jet_flow().jets[0].speed, "the bench cases' jets")
    starts = ((0.5 * solver.width, cases.DROP_HEIGHT), cases.BODY_START)
    for key, (x, y) in ((key, start) for key in ("ball", "cross") for start in starts):
        r = getattr(bench, key).bounding_radius
        if not (r < x < solver.width - r and r < y < solver.height - r):
            raise ConfigError(f"bench.{key}: a body of bounding radius {r:g} m does not fit the {solver.width:g} x "
                              f"{solver.height:g} m domain at its start ({x:g}, {y:g}) m")
    estimate_memory(solver, {"bench.batch": bench.batch})
    if "train" in bench.cases:
        bench_trainings(bench)
    if "learn" in bench.cases:
        learn_recipe(bench, bench.learn_seeds[0])
    return bench, solver


def check_bench(cfg: DictConfig, directory: Path, key: str = "hydra.run.dir") -> tuple[BenchConfig, SolverConfig]:
    """Everything ``fluidrl bench`` checks before it runs: :func:`bench_job` and the run directory."""
    job = bench_job(cfg)
    check_run_dir(key, directory, RESULTS, run_config(cfg).overwrite)
    return job


def learn_recipe(bench: BenchConfig, seed: int):
    """The ``learn`` case's training recipe for one seed: typed configs of ``fluidrl train
    scene=<bench.learn_scene> seed=<seed> <bench.learn_overrides>``, refused in one line naming the key."""
    from hydra.errors import HydraException

    from fluidrl.app.train import compose_train

    try:
        return compose_train([f"scene={bench.learn_scene}", f"seed={seed}", *bench.learn_overrides])
    except HydraException as exc:
        raise ConfigError(f"bench.learn_overrides: {first_line(exc)}") from None


def learn_runner(bench: BenchConfig):
    """``(train_seed, metric, lower_is_better, score)`` of the ``learn`` case: ``train_seed(seed,
    run_dir)`` runs (or resumes, or reads back) one ``fluidrl train`` of the recipe in ``run_dir``;
    ``score(name)`` plays a named controller on the recipe's test episodes (scene, grid and common
    reward of the training's evaluations)."""
    from fluidrl.app.play import make_controller
    from fluidrl.app.scene import scene_common_reward
    from fluidrl.app.train import run
    from fluidrl.scenes import build_scene, scene_classes
    from fluidrl.scenes.evaluate import evaluate

    def train_seed(seed: int, run_dir: Path) -> Path:
        train, algo, policy, scene, reward, solver = learn_recipe(bench, seed)
        if (run_dir / "train.json").exists():
            return run_dir
        if (run_dir / "trainer.pt").exists():
            train = dataclasses.replace(train, resume=str(run_dir))
        train = dataclasses.replace(train, progress=False)
        run(train=train, algo=algo, policy=policy, scene=scene, reward=reward, solver=dumps_into(solver, run_dir),
            output_dir=run_dir, eval_reward=scene_common_reward(scene.name) or reward)
        return run_dir

    def score(name: str) -> dict:
        train, _, _, scene, reward, solver = learn_recipe(bench, bench.learn_seeds[0])
        if not train.test_episodes:
            return {}
        out: dict = {}
        # as the trainer's test: each of the scene's evaluation configs, its metrics under its prefix
        for prefix, config in scene_classes(scene.kind)[1].evaluation_configs(scene).items():
            sc = build_scene(config, scene_common_reward(scene.name) or reward, solver, batch=train.test_episodes)
            players = [make_controller(name, sc, train.test_seed)] * sc.n_agents
            out.update({prefix + k: list(v) for k, v in evaluate(sc, players, seed=train.test_seed).summary.items()})
        return out

    scene_class = scene_classes(learn_recipe(bench, bench.learn_seeds[0])[3].kind)[1]
    return train_seed, scene_class.task_metric, scene_class.lower_is_better, score


def bench_trainings(bench: BenchConfig) -> dict:
    """The ``train`` case's recipes: network name -> typed training configs (``fluidrl train
    scene=<bench.train_scene> policy=<name>``), each refused in one line naming bench.train_policies."""
    from hydra.errors import HydraException

    from fluidrl.app.train import compose_train

    out = {}
    for k, name in enumerate(bench.train_policies):
        try:
            out[name] = compose_train([f"scene={bench.train_scene}", f"policy={name}"])
        except HydraException as exc:
            raise ConfigError(f"bench.train_policies[{k}]={name}: not a training network of conf/policy/ "
                              f"({first_line(exc)})") from None
    return out


def run_bench(cfg: DictConfig, output_dir: str | Path) -> dict:
    """Run the solver benchmark described by a composed ``bench`` config.

    Args:
        cfg: The composed primary config ``bench`` (sections ``bench`` and ``solver``).
        output_dir: The run's directory; the benchmark writes its JSON, PNG and recording there.

    Returns:
        The benchmark's summary, as returned by ``fluidrl.bench.solver_bench.run``.
    """
    out = Path(output_dir)
    bench, solver = check_bench(cfg, out)
    solver = dumps_into(solver, out)
    # Imported here so that checking a config (and `fluidrl --help`) does not load numba kernels.
    from fluidrl.app.scene import compose_scene
    from fluidrl.bench.solver_bench import run

    scenes = {name: compose_scene(name) for name in bench.scenes} if "scenes" in bench.cases else {}
    if "shallow_water" in bench.cases:
        sw_scene, sw_reward, sw_solver = compose_scene("shallow_water")
        # its blow-ups are dumped where the bench's own are
        scenes["shallow_water"] = (sw_scene, sw_reward, dataclasses.replace(sw_solver, blowup=solver.blowup))
    if "viscosity" in bench.cases and "balance_smoke_ball" not in scenes:
        scenes["balance_smoke_ball"] = compose_scene("balance_smoke_ball")
    if "profile" in bench.cases and "music" not in scenes:
        scenes["music"] = compose_scene("music")
    trainings = bench_trainings(bench) if "train" in bench.cases else None
    learn = learn_runner(bench) if "learn" in bench.cases else None
    with run_directory(out), recorded("bench", cfg, out) as result:
        result.value = run(bench=bench, solver=solver, output_dir=out, scenes=scenes, trainings=trainings, learn=learn)
    return result.value
