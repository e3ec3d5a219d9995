"""``fluidrl sweep``: the grid file and directory of a sweep, the typed configs and the run of one
of its jobs (a ``fluidrl train`` that records its end instead of stopping the sweep), and the
selection across its finished jobs (``fluidrl.sweep``)."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from fluidrl.app.configs import CONFIG_MODULE, override_value, run_config, to_typed
from fluidrl.app.runs import Results, check_run_dir, job_overrides, recorded
from fluidrl.app.scene import scene_common_reward
from fluidrl.app.train import run_train, train_job
from fluidrl.runtime import machine
from fluidrl.scenes import scene_classes
from fluidrl.solver.config import ConfigError
from fluidrl.sweep.config import SweepConfig

SWEEP_ROOT = "outputs/sweeps"
"""Where a sweep's directory goes (``outputs/sweeps/<sweep.name>``) unless hydra.sweep.dir is given."""

RESULTS = Results(own=("result.json", "trainer.pt"))
"""A job's directory holding its own result is skipped or run again, one holding its checkpoint
resumed (:func:`run_sweep_job`); another command's results there are refused."""

SWEEP_KEYS_NOT_IN_NAME = ("solver.threads", "torch_threads", "progress", "hydra.sweep.dir", "hydra/launcher",
                          "hydra.launcher", "sweep.name", "sweep.top", "sweep.eval_episodes", "sweep.eval_seed",
                          "sweep.fresh_episodes", "sweep.fresh_seed")
"""Overrides that leave a sweep the same sweep (how it runs, how it is ranked): they are kept out
of its derived name and of the comparison of a job with the job found in its directory."""


def job_key(overrides: list[str]) -> tuple[str, ...]:
    """What identifies a sweep's job: its overrides, less SWEEP_KEYS_NOT_IN_NAME, sorted."""
    def key_of(ov: str) -> str:
        return ov.split("=", 1)[0].lstrip("+~")

    return tuple(sorted(ov for ov in overrides
                        if not any(key_of(ov) == k or key_of(ov).startswith(f"{k}.") for k in SWEEP_KEYS_NOT_IN_NAME)))


def grid_overrides(overrides: list[str]) -> tuple[list[str], str]:
    """The command line with its grid file placed (``+sweep=<grid>``), and the grid's name: the one
    ``sweep=`` gives, else the scene's default grid (``conf/sweep/<scene>.yaml``)."""
    from importlib.resources import files

    grid = override_value(overrides, "sweep")
    overrides = [ov for ov in overrides if ov.partition("=")[0].lstrip("+") != "sweep"]
    if grid is None:
        scene = override_value(overrides, "scene") or "balance_smoke_ball"
        if not (files(CONFIG_MODULE) / "sweep" / f"{scene}.yaml").is_file():
            raise ConfigError(f"scene={scene} has no default grid (conf/sweep/{scene}.yaml); give sweep=<name> or "
                              "sweep=base with the grid on the command line (key=a,b,c)")
        grid = scene
    return [f"+sweep={grid}", *overrides], grid


def sweep_dir_name(base: DictConfig, grid: str, overrides: list[str]) -> str:
    """A sweep's directory name: ``sweep.name`` if given, else the grid file's name and a hash of
    what makes its jobs (the config without how they run or are ranked, the grid's parameters and
    the command line's overrides), so the same command line finds the same directory again.

    Args:
        base: The config every job shares, composed with Hydra's own node.
        grid: The grid file's name.
        overrides: The command line, the grid file placed.
    """
    if "sweep" not in base:
        raise ConfigError(f"sweep={grid}: conf/sweep/{grid}.yaml has no sweep section (its defaults must include 'base')")
    if str(base.sweep.name):
        return str(base.sweep.name)
    config = OmegaConf.to_container(base, resolve=False)
    params = config["hydra"]["sweeper"].get("params") or {}
    for key in ("hydra", "progress", "torch_threads", "sweep"):
        config.pop(key, None)
    config["solver"].pop("threads", None)
    ident = json.dumps([job_key(overrides), params, config], sort_keys=True, default=str)
    return f"{grid}-{hashlib.sha1(ident.encode()).hexdigest()[:10]}"


def plan(base: DictConfig, grid: str, overrides: list[str]) -> tuple[list[str], Path, int]:
    """What a sweep's command line adds: its directory (given, or named by :func:`sweep_dir_name`
    under SWEEP_ROOT), a quiet progress bar, and under joblib the jobs run at once and each job's
    share of the cores, so that the machine is not oversubscribed.

    Returns:
        (overrides, sweep directory, jobs run at once).
    """
    from fluidrl.runtime import cores

    name = sweep_dir_name(base, grid, overrides)
    given_dir = override_value(overrides, "hydra.sweep.dir")
    sweep_dir = Path(given_dir) if given_dir else Path(SWEEP_ROOT) / name
    extra = [] if given_dir else [f"hydra.sweep.dir={sweep_dir}"]
    if override_value(overrides, "progress") is None:
        extra.append("progress=false")
    launcher = base.hydra.launcher
    parallel = 1
    if "joblib" in str(launcher.get("_target_", "")):
        n = int(launcher.get("n_jobs", -1))
        parallel = cores() if n < 0 else max(1, n)
        extra.append(f"hydra.launcher.n_jobs={parallel}")
        share = max(1, cores() // parallel)
        for key in ("solver.threads", "torch_threads"):
            if override_value(overrides, key) is None:
                extra.append(f"{key}={share}")
    return [*overrides, *extra], sweep_dir, parallel


def _without_sweep(cfg: DictConfig) -> DictConfig:
    """The train job's config: the composed config less its ``sweep`` section."""
    out = cfg.copy()
    with contextlib.suppress(Exception):
        OmegaConf.set_struct(out, False)
    out.pop("sweep", None)
    return out


def sweep_job(cfg: DictConfig):
    """Typed (sweep, train, algo, policy, scene, reward, solver) configs of one job of
    ``fluidrl sweep``: the ``sweep`` section and the train job it runs."""
    if "sweep" not in cfg:
        raise ConfigError("fluidrl sweep needs a grid file: sweep=<name> (conf/sweep/<name>.yaml)")
    sweep = to_typed(SweepConfig, cfg.sweep, "sweep")
    sweep.validate()
    job = train_job(_without_sweep(cfg))
    train = job[0]
    test = (train.test_seed, train.test_seed + train.test_episodes)
    for key, start, n in (("sweep.eval_seed", sweep.eval_seed, sweep.eval_episodes),
                          ("sweep.fresh_seed", sweep.fresh_seed, sweep.fresh_episodes)):
        if train.test_episodes and start < test[1] and test[0] < start + n:
            raise ConfigError(f"{key}: its {n} episodes from {start} overlap the jobs' test episodes "
                              f"[{test[0]}, {test[1]}) (test_seed, test_episodes), which no choice may see")
    return (sweep, *job)


def check_sweep(cfg: DictConfig, directory: Path, key: str = "hydra.sweep.dir"):
    """Everything a job of ``fluidrl sweep`` checks before it runs: :func:`sweep_job` and its directory."""
    job = sweep_job(cfg)
    check_run_dir(key, directory, RESULTS, run_config(cfg).overwrite)
    return job


def finished_job(job_dir: Path, overrides: list[str]):
    """The finished result of this job in ``job_dir``, or None (no result, or not finished).

    Raises:
        ConfigError: The directory holds another job's finished result.
    """
    from fluidrl.log.result import read_result

    previous = read_result(job_dir)
    if previous is None or previous.status != "finished":
        return None
    if job_key(previous.overrides) != job_key(overrides):
        raise ConfigError(f"{job_dir} holds another sweep's job ({' '.join(job_key(previous.overrides))}); "
                          "give another sweep.name")
    return previous


def run_sweep_job(cfg: DictConfig, output_dir: str | Path) -> float:
    """One job of ``fluidrl sweep``: a train job that records its end in ``result.json`` instead
    of stopping the sweep; returns the objective (an adaptive sweeper's value; NaN if none).

    A directory holding this job's finished result is skipped; one holding a killed run's
    checkpoint (no result) resumes it; one holding a failed result, or a ``result.json`` that is no
    result record (said in one line), runs again, the old file kept as ``result.<n>.json``. A
    finished result of another job there is refused.
    """
    import os

    from fluidrl.log.result import RESULT_FILE, read_result

    out = Path(output_dir)
    previous = finished_job(out, job_overrides())
    if previous is not None:
        print(f"{out}: finished before, skipped")
        return previous.objective
    job = _without_sweep(cfg)
    if (out / RESULT_FILE).is_file():
        unreadable = read_result(out) is None
        n = sum(1 for _ in out.glob("result.*.json"))
        os.replace(out / RESULT_FILE, out / f"result.{n}.json")
        if unreadable:
            print(f"{out}: its result.json is no result record (kept as result.{n}.json): the job counts as "
                  "unfinished and runs again")
        job.overwrite = True
    elif (out / "trainer.pt").exists():
        print(f"{out}: a stopped run's checkpoint, resumed")
        job.resume = str(out)
    try:
        sweep_job(cfg)
    except ConfigError as exc:   # an adaptive sweeper's trial: refused here, before it starts
        with recorded("train", cfg, out, reraise=False):
            raise exc
    else:
        run_train(job, out, reraise=False)
    result = read_result(out)
    objective = result.objective if result is not None else float("nan")
    from hydra.core.hydra_config import HydraConfig

    if objective != objective and HydraConfig.initialized() and not str(HydraConfig.get().sweeper._target_).endswith(
            "BasicSweeper"):
        # an adaptive sweeper takes a trial that raised as failed, and goes on (hydra-optuna-sweeper
        # refuses a NaN value instead); a grid's job returns, so that the launcher runs the others
        raise RuntimeError(f"{out}: {result.status if result else 'no result'}: {result.error if result else ''}")
    return objective


def run_sweep_summary(sweep_dir: str | Path, cfg_sweep: Any = None) -> dict:
    """Select across the jobs of a sweep directory and write its summary (``fluidrl.sweep``),
    ranked as ``cfg_sweep`` (a ``sweep`` section) says; without it, as the directory's last grid
    sweep did (Hydra's ``multirun.yaml``), else by the defaults."""
    from fluidrl.log.result import read_result
    from fluidrl.sweep.select import Candidate, select
    from fluidrl.sweep.summary import write_summary

    sweep_dir = Path(sweep_dir)
    results = []
    for d in sorted((p for p in sweep_dir.iterdir() if p.is_dir() and not p.is_symlink()),
                    key=lambda p: (len(p.name), p.name)):
        r = read_result(d)
        if r is not None:
            results.append((d, r))
        elif (d / ".hydra").is_dir():
            results.append((d, None))
    keys = [dict(ov.lstrip("+").split("=", 1) for ov in job_key(r.overrides) if "=" in ov) if r else {} for _, r in results]
    varying = sorted({k for kv in keys for k in kv if len({kv2.get(k) for kv2 in keys if kv2}) > 1} - {"seed"})
    jobs, candidates = [], []
    for (d, r), kv in zip(results, keys, strict=True):
        setting = " ".join(f"{k}={kv.get(k, '')}" for k in varying) or "(one setting)"
        row = {"job": d.name, "setting": setting, "seed": int(kv.get("seed", (r.config.get("seed", 0) if r else 0))),
               "status": r.status if r else "missing", "error": r.error if r else "no result (still running or killed)",
               "run_dir": str(d), "objective": r.objective if r else float("nan")}
        jobs.append(row)
        if r is None or r.status != "finished":
            continue
        train, algo, policy, scene, reward, solver = train_job(_without_sweep(OmegaConf.create(r.config)))
        # evaluated here with all cores, and a blow-up dumped into the job's own directory
        solver = dataclasses.replace(solver, threads=0, blowup=dataclasses.replace(solver.blowup, dump_dir=str(d)))
        candidates.append(Candidate(d.name, d, setting, train.seed, scene, scene_common_reward(scene.name) or reward,
                                    solver, scene_classes(scene.kind)[1].task_metric))
        row["seed"] = train.seed
    # the sweep section of the last multirun into this directory (Hydra writes multirun.yaml)
    sweep = SweepConfig()
    if cfg_sweep is not None:
        sweep = to_typed(SweepConfig, cfg_sweep, "sweep")
    elif (sweep_dir / "multirun.yaml").is_file():
        saved = OmegaConf.load(sweep_dir / "multirun.yaml")
        if "sweep" in saved:
            sweep = to_typed(SweepConfig, saved.sweep, "sweep")
    summary = select(candidates, sweep, on_progress=print)
    summary["eval"] = (f"{sweep.eval_episodes} episodes from seed {sweep.eval_seed}, each job's best.pt in its mode; "
                       f"fresh: {sweep.fresh_episodes} from seed {sweep.fresh_seed}")
    if summary["best"] is not None:
        chosen = read_result(sweep_dir / summary["best"]["job"])
        summary["best_test"] = {k[5:]: v for k, v in chosen.metrics.items() if k.startswith("test/")}
    summary["sweep_dir"] = str(sweep_dir)
    summary["machine"] = machine()
    files = write_summary(sweep_dir, summary, jobs, f"sweep {sweep_dir.name}: {len(candidates)} of {len(jobs)} jobs finished")
    print((sweep_dir / "summary.md").read_text())
    print("files: " + ", ".join(str(p) for p in files.values()))
    return summary
