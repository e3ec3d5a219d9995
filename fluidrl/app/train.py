"""``fluidrl train``: Algorithm 1 on a scene, with evaluation, logs and resumable checkpoints.

Builds the batched vector environment of the scene (T members), the evaluation protocol (20
seeded episodes from seed ``eval_seed``, disjoint from the training episodes, played twice: by the
sampled policy that TRPO optimises and by its mean action),
the Rerun recording and the progress bar, and hands them to :class:`fluidrl.rl.trainer.Trainer`.
A run directory holds ``policy.pt`` (the latest policy), ``best.pt`` (the best evaluation so far
on the task metric, in the mode it was evaluated in: what ``fluidrl play controller=<run dir>``
plays), ``trainer.pt``,
``metrics.csv``, ``learning_curve.png``, ``train.json``, ``train.rrd`` and one recorded
evaluation episode per evaluation under ``episodes/``.

The checkpoints, the metrics and the curve are replaced atomically after every iteration, so a run
killed at any moment resumes (``resume=<run dir>``) from the last finished iteration, losing at
most the one in progress. ``train.json`` appears when the run completes. A run stopped by Ctrl-C
or an error keeps its recordings as ``*.partial.rrd`` (``*.partial.h5`` for the fields).

:func:`check_train` is everything the command checks before it runs, :func:`run_train` runs it
from a composed config and :func:`run` from typed ones.
"""

from __future__ import annotations

import dataclasses
import gc
import json
import math
from dataclasses import asdict
from pathlib import Path

from omegaconf import DictConfig

from fluidrl.app.configs import check_installed, compose, estimate_memory, run_config, to_typed, top_level
from fluidrl.app.play import run_meta
from fluidrl.app.runs import (Results, check_not_in_use, check_run_dir, dumps_into, job_overrides, recorded,
                              run_directory)
from fluidrl.app.scene import announce_compilation, scene_common_reward, scene_job
from fluidrl.atomic import write_json_atomic
from fluidrl.log.files import Interrupted
from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
from fluidrl.runtime import ThreadPolicy, machine, set_threads
from fluidrl.scenes import scene_classes
from fluidrl.solver.config import ConfigError

TRAIN_KEYS = tuple(f.name for f in dataclasses.fields(TrainConfig))
RESULTS = Results(continue_hint="resume={dir} to continue it, ")


def run(train: TrainConfig, algo: AlgoConfig, policy: PolicyConfig, scene, reward, solver, output_dir: Path,
        eval_reward=None) -> dict:
    """Train into ``output_dir`` (into ``train.resume`` when it continues a run there); ``eval_reward``
    (default: ``reward``) scores the evaluations."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from fluidrl.log.rerun_log import RerunLogger
    from fluidrl.rl.curves import plot_learning_curve
    from fluidrl.rl.trainer import Trainer
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.env import FluidVectorEnv, SelfPlayVectorEnv

    threads = set_threads(ThreadPolicy(solver.threads, train.torch_threads))
    out = Path(train.resume) if train.resume else Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene_class = scene_classes(scene.kind)[1]
    two_player = scene_class.n_agents == 2
    announce_compilation(scene)
    # a ball game's T trajectories are both players of T / 2 games (one network, mirrored rows)
    env = (SelfPlayVectorEnv(build_scene(scene, reward, solver, batch=algo.trajectories // 2)) if two_player
           else FluidVectorEnv(build_scene(scene, reward, solver, batch=algo.trajectories)))
    horizon = algo.horizon or scene.steps
    metric = scene_class.task_metric
    start = _next_iteration(out) if train.resume else 0
    field_writer = _field_writer(train, algo, scene, solver, out, start) if train.save_fields else None
    rrd = "train.rrd" if not train.resume else f"train_from_{start:05d}.rrd"
    logger = RerunLogger(out / rrd, recording_id=f"{scene.name}-train-{train.seed}")
    sample = None
    if train.ray_workers:
        import functools

        from fluidrl.rl.distributed import RaySampler

        sample = RaySampler(functools.partial(_vector_env, scene, reward, solver), algo.trajectories, train.ray_workers,
                            train.ray_address, threads=max(1, solver.threads))
    trainer = Trainer(env, policy, algo, train, out, horizon, meta={**run_meta(scene, solver), "seed": train.seed},
                      logger=logger, field_writer=field_writer, sample=sample, task_metric=metric,
                      lower_is_better=scene_class.lower_is_better)
    # the evaluator keeps a ball game's evaluated policies through the trainer, so it comes second
    trainer.evaluate = _evaluator(train, scene, eval_reward or reward, solver, out, snapshot=trainer.save_policy)
    if train.resume:
        trainer.restore(out)
    elif train.pretrain:
        from fluidrl.log.hdf5 import read_h5

        arrays, _ = read_h5(train.pretrain)   # its shape is the grid's (train_job)
        trainer.pretrain_autoencoder(arrays["field"], train.pretrain_steps)

    title = (f"{scene.name}: policy encoder={policy.encoder}, T={algo.trajectories}, N={horizon}, seed {train.seed}, "
             f"grid {solver.nx}x{solver.ny}, threads numba {threads.numba_threads} / torch {threads.torch_threads}")
    progress = Progress(TextColumn("[bold]train[/] {task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[status]}"),
                        disable=not train.progress)

    try:
        with progress:
            task = progress.add_task(scene.name, total=algo.iterations, completed=trainer.iteration, status="")

            def on_iteration(row: dict) -> None:
                ret = row["rollout/return"]
                status = f"return {ret:.4g}" if ret == ret else f"reward/step {row['rollout/reward_per_step']:.3g}"
                if f"rollout/{metric}" in row:
                    status += f", {metric} {row[f'rollout/{metric}']:.3g}"
                if f"eval/{metric}" in row:
                    status += (f" | eval {metric} {row[f'eval/{metric}']:.3g} sampled, "
                               f"{row[f'eval_mean/{metric}']:.3g} mean action")
                progress.update(task, completed=int(row["iteration"]), status=status)
                if "eval/return" in row:
                    plot_learning_curve(trainer.history, out / "learning_curve.png", title, metric)
                    plotted[0] = int(row["iteration"])

            # Everything built so far (numba's type system, torch, Hydra: ~0.5M objects) lives for the
            # whole run; frozen, it leaves the collector's full passes, which cost up to seconds an
            # iteration when the rollouts' objects trigger them.
            gc.collect()
            gc.freeze()
            plotted = [-1]
            trainer.run(on_iteration)
    except BaseException as exc:
        kept = [str(logger.close(partial=True))]
        if field_writer is not None:
            kept.append(str(field_writer.close(partial=True)))
        if isinstance(exc, KeyboardInterrupt):
            done = trainer.iteration
            last = (f"{done} iterations checkpointed in {out / 'trainer.pt'}; resume={out} continues from there"
                    if done > 0 else "no iteration finished")
            raise Interrupted(f"train stopped in iteration {done + 1} of {algo.iterations}: {last}; kept "
                              f"{', '.join(kept)}") from None
        raise
    logger.close()
    if field_writer is not None:
        field_writer.close()
    if plotted[0] != trainer.iteration:   # the last iteration's evaluation drew it already
        plot_learning_curve(trainer.history, out / "learning_curve.png", title, metric)
    summary = _summary(trainer, train, scene, out, {"train": train, "threads": threads, "policy": policy, "algo": algo,
                                                      "reward": reward, "eval_reward": eval_reward or reward})
    write_json_atomic(out / "train.json", summary)
    ev = summary["eval"]
    line = ", ".join(f"{k} {ev[k]:.3g} [{ev[k + '_low']:.3g}, {ev[k + '_high']:.3g}]" for k in ev
                     if not k.endswith(("_low", "_high")))
    print(f"{scene.name}: {trainer.iteration} iterations, {summary['samples']} samples, {summary['wall_s']:.0f} s; "
          f"last validation ({train.eval_episodes} episodes from seed {train.eval_seed}, the sampled policy): {line}")
    if trainer.best is not None:
        b = trainer.best
        print(f"best.pt (what fluidrl play controller=<run> plays), chosen on the validation episodes: iteration "
              f"{b['iteration']}, {b['mode']} actions, {b['metric']} {b['score']:.3g} there")
    if trainer.test_result is not None:
        t = trainer.test_result
        line = ", ".join(f"{k} {m:.3g} [{lo:.3g}, {hi:.3g}]" for k, (m, lo, hi) in t["metrics"].items())
        print(f"test ({t['episodes']} episodes from seed {t['seed']}, never used for a choice; {t['file']}, "
              f"{t['mode']} actions): {line}")
    print(f"run: {out}  (fluidrl play controller={out} ...; rerun {out / rrd})")
    return summary


def _evaluator(train: TrainConfig, scene, eval_reward, solver, out: Path, snapshot):
    """The trainer's ``evaluate(act, iteration, mode, split)``: the protocol's episodes (validation:
    ``train.eval_episodes`` from ``train.eval_seed``; test: ``train.test_episodes`` from
    ``train.test_seed``) scored on ``eval_reward``, episode 0 recorded; a ball game also plays
    head to head against the scripted player and keeps each sampled-mode policy through
    ``snapshot(path)`` (``policies/policy_<k>.pt``, for ``fluidrl play opponent=...``: it plays
    as trained, sampled actions)."""
    from fluidrl.log.rerun_log import RerunLogger
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.evaluate import evaluate
    from fluidrl.scenes.record import log_scene_frame
    from fluidrl.scenes.scripted import scripted_controller

    scene_class = scene_classes(scene.kind)[1]
    two_player = scene_class.n_agents == 2
    eval_scenes: dict[int, dict[str, object]] = {}   # episodes -> prefix -> batched scene
    # "": what the evaluation reports and records (music: fresh sheets, its fixed ones under sheet_)
    configs = scene_class.evaluation_configs(scene)

    def recorded_evaluation(sc_eval, controllers, iteration: int, mode: str, split: str, seed: int):
        """The protocol's episodes, episode 0 recorded to episodes/eval_<k>_<mode>.rrd (the test's
        to episodes/test_<k>_<mode>.rrd)."""
        name = "eval" if split == "validation" else split
        rec = RerunLogger(out / "episodes" / f"{name}_{iteration:05d}_{mode}.rrd",
                          recording_id=f"{scene.name}-{name}-{iteration}-{mode}")
        ended = [False]

        def on_step(s, res):
            i = int(s.step_index[0])
            if not ended[0] and i % train.record_every == 0:
                rec.set_step(i, i * solver.dt)
                log_scene_frame(rec, s, res, 0)
            ended[0] = ended[0] or bool(res.terminated[0] or res.truncated[0])

        with rec:   # an interrupted evaluation keeps eval_<k>.partial.rrd
            return evaluate(sc_eval, controllers, seed=seed, on_step=on_step)

    def evaluator(act, iteration: int, mode: str, split: str = "validation") -> dict:
        episodes, seed = ((train.eval_episodes, train.eval_seed) if split == "validation"
                          else (train.test_episodes, train.test_seed))
        scenes = eval_scenes.setdefault(episodes, {})   # a batch is reset from each evaluation's seeds
        if not scenes:
            scenes.update({prefix: build_scene(config, eval_reward, solver, batch=episodes)
                           for prefix, config in configs.items()})
            if two_player:
                scenes["h2h_"] = build_scene(scene, eval_reward, solver, batch=episodes)
        if two_player and mode == "sampled" and split == "validation":
            # earlier policies, for head-to-head games (fluidrl play opponent=...)
            snapshot(out / "policies" / f"policy_{iteration:05d}.pt")

        def learned(obs, sc, agent):
            return act(obs)

        summary: dict = {}
        for prefix, sc_eval in scenes.items():
            # self-play in a ball game (both players the learned policy); h2h_: the learned left
            # player against the scripted right one; sheet_: music on its training sheets
            controllers = [learned, scripted_controller(sc_eval)] if prefix == "h2h_" else [learned] * sc_eval.n_agents
            result = (recorded_evaluation(sc_eval, controllers, iteration, mode, split, seed) if not prefix
                      else evaluate(sc_eval, controllers, seed=seed))
            summary.update({prefix + k: v for k, v in result.summary.items()})
        return summary

    return evaluator


def _field_writer(train: TrainConfig, algo: AlgoConfig, scene, solver, out: Path, start: int):
    """The HDF5 file the sampled fields are appended to (``save_fields=true``), with the config that made them."""
    from fluidrl.log.hdf5 import ArrayAppender

    name = "fields.h5" if not train.resume else f"fields_from_{start:05d}.h5"
    return ArrayAppender(out / name, "field", attrs={"scene": scene.name, "config": json.dumps(
        {"scene": asdict(scene), "solver": asdict(solver), "algo": asdict(algo), "train": asdict(train)}, default=str),
        "units": "m/s, cell-centred (u, v), row 0 at the floor, zero outside a liquid"})


def _summary(trainer, train: TrainConfig, scene, out: Path, configs: dict) -> dict:
    """``train.json``: the run's size and time, ``configs`` (name -> dataclass), the last evaluation
    (sampled and mean action) and the best one."""
    history = trainer.history
    last_eval = next((r for r in reversed(history) if "eval/return" in r), {})
    return {
        "scene": scene.name, "seed": train.seed, "iterations": trainer.iteration,
        "samples": int(history[-1]["samples"]) if history else 0,
        "wall_s": float(sum(v for r in history for k, v in r.items() if k.startswith("time/"))),
        **{name: asdict(config) for name, config in configs.items()},
        "eval": {k[5:]: v for k, v in last_eval.items() if k.startswith("eval/")},
        "eval_mean": {k[10:]: v for k, v in last_eval.items() if k.startswith("eval_mean/")},
        "best": trainer.best,
        "test": trainer.test_result,
        "machine": machine(),
        "run_dir": str(out),
    }


def _vector_env(scene, reward, solver, batch: int):
    """The vector env of B members of a scene (built on a Ray actor by ``RaySampler``)."""
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.env import FluidVectorEnv

    return FluidVectorEnv(build_scene(scene, reward, solver, batch=batch))


def _resume_line(out: Path) -> str:
    """Where a stopped run's last checkpoint is and the command that goes on from it (the run's own
    overrides, less where it ran)."""
    import shlex

    from fluidrl.rl.checkpoint import load

    if not (out / "trainer.pt").is_file():
        return "no iteration had finished, so there is no checkpoint to resume from"
    try:   # policy.pt is saved beside trainer.pt, and is the smaller file to read
        done = f" (iteration {int(load(out / 'policy.pt', 'resume')['meta']['iteration'])})"
    except (ConfigError, KeyError, TypeError, ValueError):
        done = ""
    same = [ov for ov in job_overrides()
            if not ov.lstrip("+~").startswith("hydra") and ov.partition("=")[0].lstrip("+~") not in ("resume", "overwrite")]
    command = shlex.join(["fluidrl", "train", f"resume={out}", *same])
    return f"the last checkpoint is {out / 'trainer.pt'}{done}; {command} goes on from it"


def _next_iteration(out: Path) -> int:
    from fluidrl.rl.checkpoint import load

    return int(load(out / "trainer.pt", "resume")["iteration"])


# ----------------------------------------------------------------------------------------------
# from a composed config
# ----------------------------------------------------------------------------------------------
def train_job(cfg: DictConfig):
    """Typed (train, algo, policy, scene, reward, solver) configs of ``fluidrl train``; the files
    the run reads (a resumed run's checkpoint, a ``pretrain`` file's header) and the optional
    dependencies it needs are checked against them here, before anything is built."""
    scene, reward, solver = scene_job(cfg, ("scene", "reward", "solver", "policy", "algo", *TRAIN_KEYS))
    train = top_level(TrainConfig, cfg)
    train.validate()
    policy = to_typed(PolicyConfig, cfg.policy, "policy")
    policy.validate()
    algo = to_typed(AlgoConfig, cfg.algo, "algo")
    algo.validate()
    scene_class = scene_classes(scene.kind)[1]
    if scene_class.n_agents == 2:
        # both players of T / 2 games are the T trajectories (fluidrl.scenes.env.SelfPlayVectorEnv)
        if algo.trajectories % 2:
            raise ConfigError(f"algo.trajectories: an even number for a ball game (both players of T / 2 games), "
                              f"got {algo.trajectories}")
        if train.ray_workers:
            raise ConfigError(f"ray_workers: 0 for a ball game (self-play samples locally), got {train.ray_workers}")
    actions = scene_class.actions(scene)
    if policy.mean_init and len(policy.mean_init) != actions.size:
        raise ConfigError(f"policy.mean_init: empty or {actions.size} values ({actions.meaning}), got "
                          f"{list(policy.mean_init)}")
    if len(policy.log_std_init) not in (1, actions.size):
        raise ConfigError(f"policy.log_std_init: one value or {actions.size} ({actions.meaning}), got "
                          f"{list(policy.log_std_init)}")
    if policy.encoder != "none" and scene.observation != "field":
        raise ConfigError(f"policy.encoder={policy.encoder} needs scene.observation=field (or policy=mlp)")
    if train.ray_workers:
        check_installed("ray", f"ray_workers={train.ray_workers}", "sample on Ray actors", "ray",
                        "ray_workers=0 samples in this process")
    # the sampled fields' shape: what the policy observes, and what fields.h5 holds
    field_shape = (scene_class.field_channels, solver.ny, solver.nx)
    if train.save_fields and scene.observation != "field":
        raise ConfigError(f"save_fields=true: scene.observation={scene.observation} samples no fields (set "
                          "scene.observation=field, or save_fields=false)")
    if train.pretrain:
        if policy.encoder == "none":
            raise ConfigError(f"pretrain: policy.encoder=none has no autoencoder to pre-train on {train.pretrain} (leave "
                              "pretrain empty, or give a policy with an encoder: policy=default)")
        _check_field_file(train.pretrain, field_shape)
    if train.resume:
        from fluidrl.rl.checkpoint import check_meta, check_resume_state, load

        path = Path(train.resume) / "trainer.pt"
        state = load(path, "resume")
        check_resume_state(state, path)
        check_meta(state["meta"], {"policy": dataclasses.asdict(policy), **run_meta(scene, solver), "seed": train.seed,
                                   "update_encoder": algo.update_encoder}, "resume")
    run_config(cfg)
    horizon = algo.horizon or scene.steps
    samples = horizon * algo.trajectories
    field = 4 * math.prod(field_shape) if scene.observation == "field" else 0
    # a rollout's sampled fields (float32, field_shape each) are held as an array and as a tensor,
    # and the autoencoder keeps ae_window - 1 iterations of them besides
    estimate_memory(solver, {"algo.trajectories": algo.trajectories, "eval_episodes": train.eval_episodes,
                             **({"test_episodes": train.test_episodes} if train.test_episodes != train.eval_episodes else {})},
                    {"algo.horizon": field * samples * (algo.ae_window + 1)})
    return train, algo, policy, scene, reward, solver


def _check_field_file(path: str, shape: tuple[int, int, int]) -> None:
    """Refuse a ``pretrain`` file that is not an HDF5 file of fields (``save_fields=true`` writes
    one) of ``shape`` each, the policy's field observation (channels, ny, nx); only its header is read."""
    import h5py

    if not Path(path).is_file():
        raise ConfigError(f"pretrain: no file {path}")
    try:
        with h5py.File(path, "r") as f:
            got = f["field"].shape if "field" in f and isinstance(f["field"], h5py.Dataset) else None
    except OSError as exc:
        raise ConfigError(f"pretrain: {path} is not an HDF5 file ({exc})") from None
    if got is None or len(got) != 4:
        raise ConfigError(f"pretrain: {path} holds no dataset 'field' of shape (samples, {shape[0]}, ny, nx)")
    if tuple(got[1:]) != shape:
        raise ConfigError(f"pretrain: {path} holds fields of shape {tuple(got[1:])}, this run observes {shape} "
                          f"(channels, solver.ny={shape[1]}, solver.nx={shape[2]}): pre-train on fields sampled on this "
                          "grid and scene")


def check_train(cfg: DictConfig, directory: Path, key: str = "hydra.run.dir"):
    """Everything ``fluidrl train`` checks before it runs: :func:`train_job`, the run directory
    (a resumed run continues in its own, whose checkpoint is what it goes on from) and the resumed
    run's directory."""
    job = train_job(cfg)
    resume = job[0].resume
    continues = bool(resume) and directory.resolve() == Path(resume).resolve()
    check_run_dir(key, directory, RESULTS, run_config(cfg).overwrite or continues)
    if resume:
        check_not_in_use("resume", Path(resume))
    return job


def compose_train(overrides: tuple[str, ...] | list[str] = ()):
    """Compose ``conf/train.yaml`` with the overrides (its recipe included) and return the typed
    (train, algo, policy, scene, reward, solver) configs of :func:`train_job`."""
    return train_job(compose("train", overrides))


def run_train(cfg: DictConfig, output_dir: str | Path, reraise: bool = True) -> dict | None:
    """Run ``fluidrl train``: Algorithm 1 on a scene (:func:`run`). With ``reraise=False``
    (a sweep's job) an error is recorded in ``result.json`` and None returned instead of raising."""
    # a resumed run writes into the run it continues
    out = Path(cfg.resume) if cfg.get("resume") else Path(output_dir)
    train, algo, policy, scene, reward, solver = check_train(cfg, out)
    # Evaluations score every run on one scale, the scene's own reward file (Tables 2-4's weights),
    # whatever weights it trained on: the paper's rescaled reward of Section 5.5.
    eval_reward = scene_common_reward(scene.name) or reward
    with run_directory(out), recorded("train", cfg, out, reraise=reraise) as result:
        result.going_on = lambda: _resume_line(out)
        result.value = run(train=train, algo=algo, policy=policy, scene=scene, reward=reward,
                           solver=dumps_into(solver, Path(output_dir)), output_dir=Path(output_dir),
                           eval_reward=eval_reward)
        ev = result.value["eval"]
        result.metrics = {k: [ev[k], ev[f"{k}_low"], ev[f"{k}_high"]] for k in ev if not k.endswith(("_low", "_high"))}
        test = result.value["test"]
        if test is not None:
            result.metrics.update({f"test/{k}": v for k, v in test["metrics"].items()})
        result.objective = float(ev.get("return", float("nan")))
    return result.value if result.record.status == "finished" else None
