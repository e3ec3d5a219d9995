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
"""

from __future__ import annotations

import gc
import json
from dataclasses import asdict, replace
from pathlib import Path

from fluidrl.log.files import Interrupted, write_json_atomic
from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
from fluidrl.runtime import ThreadPolicy, set_threads
from fluidrl.solver.config import ConfigError

TASK_METRIC = {"balance": "distance", "music": "hit_share", "winwin": "crossings", "zerosum": "steps",
               "shallow_water": "success"}
"""The metric the progress bar and the curve show, and ``best.pt`` is chosen by, per scene kind."""
LOWER_IS_BETTER = {"distance"}


def run_meta(scene, solver) -> dict:
    """What a checkpoint must agree with: the scene, its observation and the grid."""
    return {"scene": scene.name, "observation": scene.observation, "grid": [solver.nx, solver.ny]}


def run(train: TrainConfig, algo: AlgoConfig, policy: PolicyConfig, scene, reward, solver, output_dir: Path,
        eval_reward=None, overwrite: bool = False) -> dict:
    """Train; ``eval_reward`` (default: ``reward``) scores the evaluations. A directory that holds a
    training run is refused unless ``train.resume`` continues it or ``overwrite`` replaces it."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from fluidrl.log.rerun_log import RerunLogger
    from fluidrl.rl.curves import plot_learning_curve
    from fluidrl.rl.trainer import Trainer
    from fluidrl.scenes import TWO_PLAYER_KINDS, build_scene
    from fluidrl.rl.checkpoint import save_atomic
    from fluidrl.scenes.env import FluidVectorEnv, SelfPlayVectorEnv
    from fluidrl.scenes.evaluate import evaluate
    from fluidrl.scenes.scripted import scripted_controller
    from fluidrl.scenes.record import log_scene_frame

    threads = set_threads(ThreadPolicy(solver.threads, train.torch_threads))
    out = Path(train.resume) if train.resume else Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not train.resume and not overwrite and (out / "trainer.pt").exists():
        raise ConfigError(f"{out} already holds a training run; give resume={out} to continue it, another directory, "
                          "or overwrite=true to replace it")
    two_player = scene.kind in TWO_PLAYER_KINDS
    from fluidrl.play import announce_compilation

    announce_compilation(scene)
    # a ball game's T trajectories are both players of T / 2 games (one network, mirrored rows)
    env = (SelfPlayVectorEnv(build_scene(scene, reward, solver, batch=algo.trajectories // 2)) if two_player
           else FluidVectorEnv(build_scene(scene, reward, solver, batch=algo.trajectories)))
    horizon = algo.horizon or scene.steps
    metric = TASK_METRIC.get(scene.kind, "return")
    eval_scenes: dict[str, object] = {}
    # music trains on its fixed sheets of common random numbers and is scored on fresh sheets
    fresh = replace(scene, fixed_sheet=False) if getattr(scene, "fixed_sheet", False) else scene

    def recorded_evaluation(sc_eval, controllers, iteration: int, mode: str):
        """The protocol's episodes, episode 0 recorded to episodes/eval_<k>_<mode>.rrd."""
        rec = RerunLogger(out / "episodes" / f"eval_{iteration:05d}_{mode}.rrd",
                          recording_id=f"{scene.name}-eval-{iteration}-{mode}")
        ended = [False]

        def on_step(s, res):
            i = int(s.step_index[0])
            if not ended[0] and i % train.record_every == 0:
                rec.set_step(i, i * solver.dt)
                log_scene_frame(rec, s, res, 0)
            ended[0] = ended[0] or bool(res.terminated[0] or res.truncated[0])

        with rec:   # an interrupted evaluation keeps eval_<k>.partial.rrd
            return evaluate(sc_eval, controllers, seed=train.eval_seed, on_step=on_step)

    def evaluator(act, iteration: int, mode: str) -> dict:
        if not eval_scenes:
            eval_scenes[""] = build_scene(fresh, eval_reward or reward, solver, batch=train.eval_episodes)
            if fresh is not scene:
                eval_scenes["sheet_"] = build_scene(scene, eval_reward or reward, solver, batch=train.eval_episodes)
            if two_player:
                eval_scenes["h2h_"] = build_scene(scene, eval_reward or reward, solver, batch=train.eval_episodes)
        if two_player and mode == "sampled":   # earlier policies, for head-to-head games (fluidrl play opponent=...)
            trainer_policy_copy(out / "policies" / f"policy_{iteration:05d}.pt")

        def learned(obs, sc, agent):
            return act(obs)

        summary: dict = {}
        for prefix, sc_eval in eval_scenes.items():
            # self-play in a ball game (both players the learned policy); h2h_: the learned left
            # player against the scripted right one; sheet_: music on its training sheets
            controllers = [learned, scripted_controller(sc_eval)] if prefix == "h2h_" else [learned] * sc_eval.n_agents
            result = (recorded_evaluation(sc_eval, controllers, iteration, mode) if not prefix
                      else evaluate(sc_eval, controllers, seed=train.eval_seed))
            summary.update({prefix + k: v for k, v in result.summary.items()})
        return summary

    start = _next_iteration(out) if train.resume else 0
    field_writer = None
    if train.save_fields:
        from fluidrl.log.hdf5 import ArrayAppender

        name = "fields.h5" if not train.resume else f"fields_from_{start:05d}.h5"
        field_writer = ArrayAppender(out / name, "field", attrs={"scene": scene.name, "config": json.dumps(
            {"scene": asdict(scene), "solver": asdict(solver), "algo": asdict(algo), "train": asdict(train)}, default=str),
            "units": "m/s, cell-centred (u, v), row 0 at the floor, zero outside a liquid"})
    rrd = "train.rrd" if not train.resume else f"train_from_{start:05d}.rrd"
    logger = RerunLogger(out / rrd, recording_id=f"{scene.name}-train-{train.seed}")
    sample = None
    if train.ray_workers:
        import functools

        from fluidrl.rl.distributed import RaySampler

        sample = RaySampler(functools.partial(_vector_env, scene, reward, solver), algo.trajectories, train.ray_workers,
                            train.ray_address, threads=max(1, solver.threads))
    trainer = Trainer(env, policy, algo, train, out, horizon, evaluate=evaluator,
                      meta={**run_meta(scene, solver), "seed": train.seed}, logger=logger, field_writer=field_writer,
                      sample=sample, task_metric=metric, lower_is_better=metric in LOWER_IS_BETTER)

    def trainer_policy_copy(path: Path) -> None:
        save_atomic({"meta": trainer.meta, "state_dict": trainer.policy.state_dict()}, path)
    if train.resume:
        trainer.restore(out)
    elif train.pretrain:
        from fluidrl.log.hdf5 import read_h5

        arrays, _ = read_h5(train.pretrain)
        if "field" not in arrays or arrays["field"].shape[1:] != trainer.obs_shapes.get("field"):
            raise ConfigError(f"pretrain: {train.pretrain} holds no field of shape {trainer.obs_shapes.get('field')}")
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
    history = trainer.history
    if plotted[0] != trainer.iteration:   # the last iteration's evaluation drew it already
        plot_learning_curve(history, out / "learning_curve.png", title, metric)
    last_eval = next((r for r in reversed(history) if "eval/return" in r), {})
    summary = {
        "scene": scene.name, "seed": train.seed, "iterations": trainer.iteration,
        "samples": int(history[-1]["samples"]) if history else 0,
        "wall_s": float(sum(v for r in history for k, v in r.items() if k.startswith("time/"))),
        "threads": asdict(threads), "policy": asdict(policy), "algo": asdict(algo),
        "reward": asdict(reward), "eval_reward": asdict(eval_reward or reward),
        "eval": {k[5:]: v for k, v in last_eval.items() if k.startswith("eval/")},
        "eval_mean": {k[10:]: v for k, v in last_eval.items() if k.startswith("eval_mean/")},
        "best": trainer.best,
        "run_dir": str(out),
    }
    write_json_atomic(out / "train.json", summary)
    ev = summary["eval"]
    line = ", ".join(f"{k} {ev[k]:.3g} [{ev[k + '_low']:.3g}, {ev[k + '_high']:.3g}]" for k in ev
                     if not k.endswith(("_low", "_high")))
    print(f"{scene.name}: {trainer.iteration} iterations, {summary['samples']} samples, {summary['wall_s']:.0f} s; "
          f"evaluation ({train.eval_episodes} episodes from seed {train.eval_seed}, the sampled policy): {line}")
    if trainer.best is not None:
        b = trainer.best
        print(f"best.pt (what fluidrl play controller=<run> plays): iteration {b['iteration']}, {b['mode']} actions, "
              f"{b['metric']} {b['score']:.3g}")
    print(f"run: {out}  (fluidrl play controller={out} ...; rerun {out / rrd})")
    return summary


def _vector_env(scene, reward, solver, batch: int):
    """The vector env of B members of a scene (built on a Ray actor by ``RaySampler``)."""
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.env import FluidVectorEnv

    return FluidVectorEnv(build_scene(scene, reward, solver, batch=batch))


def _next_iteration(out: Path) -> int:
    from fluidrl.rl.checkpoint import load

    return int(load(out / "trainer.pt", "resume")["iteration"])


def check_controller(run_dir: str, scene, solver, key: str = "controller") -> None:
    """Refuse, in one line, a run directory whose policy was trained on another scene or grid."""
    from fluidrl.rl.checkpoint import load
    from fluidrl.rl.trainer import policy_file

    data = load(policy_file(run_dir), key)
    meta = data["meta"]
    want = run_meta(scene, solver)
    for entry, value in want.items():
        if meta.get(entry) != value:
            saved = meta.get(entry)
            hint = f"solver.nx={saved[0]} solver.ny={saved[1]}" if entry == "grid" and saved else f"{entry}={saved}"
            raise ConfigError(f"{key}: {run_dir} was trained with {entry}={saved!r}, this config gives {value!r} "
                              f"(add {hint})")
    # build the network and load its weights now, so a file that is not a policy is refused here
    from fluidrl.rl.trainer import load_policy

    try:
        load_policy(Path(run_dir))
    except Exception as exc:    # a checkpoint of something else: missing entries, other shapes
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if isinstance(exc, KeyError):
            first = f"no entry {exc}"
        raise ConfigError(f"{key}: {policy_file(run_dir)} is not a fluidrl policy ({first[:160]})") from None
