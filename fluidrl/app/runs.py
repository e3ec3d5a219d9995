"""Run directories: where a job will run, whether it may run there, its lock while it runs, and
its record (``result.json``) when it ends.

:func:`check_run_dir` is the one rule on a directory: the command line's check runs it on the
directory Hydra is about to make, and every run again on the directory it holds. :func:`recorded`
writes the record, and a run that fails after it started leaves its traceback in ``error.txt``
beside it and ends in :class:`RunFailed`, whose one line the command prints.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from fluidrl.solver.config import ConfigError, SolverConfig


RESULT_FILES = ("trainer.pt", "play.json", "bench.json", "summary.json", "result.json")
"""The files that mark a directory as holding a command's results, whichever command made them: a
training run's checkpoint, ``fluidrl play``'s and ``fluidrl bench``'s results, a sweep's summary,
and the record every run writes when it ends, finished or not (:func:`recorded`)."""

SWEEP_ROOT_FILES = ("summary.json",)
"""The results a sweep's own directory holds (its jobs' are in its subdirectories)."""


@dataclass(frozen=True)
class Results:
    """How a command meets a directory holding results (RESULT_FILES): refused unless
    ``overwrite=true``, but for the files the command takes in hand itself."""

    own: tuple[str, ...] = ()
    """Results the command takes in hand instead of refusing them (a sweep's job skips, resumes or
    reruns its own: ``fluidrl.app.sweep.run_sweep_job``)."""
    continue_hint: str = ""
    """How to continue such a run instead of replacing it (``{dir}`` is the directory)."""


def planned_run_dir(cfg: DictConfig, multirun: bool) -> tuple[str, Path]:
    """The key that sets a job's run directory, and the directory Hydra will make for it, from a
    config composed with Hydra's own node.

    A default directory is named after the time, resolved here and again by Hydra a moment
    later; only a directory given by hand (which has no time in it) names the same place twice.
    """
    if multirun:
        return "hydra.sweep.dir", Path(cfg.hydra.sweep.dir) / str(cfg.hydra.sweep.subdir)
    value = cfg.hydra.run.dir
    if value in ("", None):
        raise ConfigError("hydra.run.dir is empty; give a directory ('.' for the working directory)")
    return "hydra.run.dir", Path(value)


def check_run_dir(key: str, directory: Path, results: Results, overwrite: bool) -> None:
    """Refuse a run directory that cannot be one, is in use, or holds a run's results.

    Args:
        key: What set the directory, for the message (``hydra.run.dir``; ``hydra.sweep.dir`` for a
            job of a multirun, whose sweep directory, the parent, is checked too: it may hold a
            sweep's summary, not a single run's results).
        directory: The run directory (it need not exist yet).
        results: How the command meets results there.
        overwrite: Whether results there may be replaced (``overwrite=true``, or a run that
            continues itself there).
    """
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"{key}={directory} is a file, not a directory")
    parent = next((p for p in (directory, *directory.parents) if p.exists()), Path("."))
    if not parent.is_dir():
        raise ConfigError(f"{key}={directory}: {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{key}={directory}: {parent} is not writable")
    check_not_in_use(key, directory)
    if overwrite:
        return
    if key == "hydra.sweep.dir":
        _check_results(key, directory.parent, SWEEP_ROOT_FILES, "")
    _check_results(key, directory, results.own, results.continue_hint.format(dir=directory))


def _check_results(key: str, directory: Path, own: tuple[str, ...], hint: str) -> None:
    done = [name for name in RESULT_FILES if name not in own and (directory / name).exists()]
    if done:
        training = "trainer.pt" in done
        holds = "a training run" if training else "a run's results"
        hint = hint if training else ""   # the hint continues a training run
        raise ConfigError(f"{key}={directory} already holds {holds} ({', '.join(done)}); give {hint}another directory, "
                          "or overwrite=true to replace it")


def check_not_in_use(key: str, directory: Path) -> None:
    """Refuse a directory that a live fluidrl run holds (:class:`~fluidrl.log.files.RunDirLock`)."""
    from fluidrl.log.files import RunDirLock

    pid = RunDirLock.held_by_other(directory)
    if pid is not None:
        raise ConfigError(f"{key}={directory} is in use by a running fluidrl job (pid {pid}); wait for it or give "
                          "another directory")


def dumps_into(solver: SolverConfig, run_dir: Path) -> SolverConfig:
    """The solver config whose blow-up dumps go into ``run_dir``: a dump directory of "." means the
    run's own directory, not the caller's working directory."""
    if solver.blowup.dump_dir != ".":
        return solver
    return dataclasses.replace(solver, blowup=dataclasses.replace(solver.blowup, dump_dir=str(run_dir)))


@contextlib.contextmanager
def run_directory(directory: Path) -> Iterator[list[str]]:
    """Hold a run directory for one run: its lock (a second run into it is refused), then the
    temporary files a killed run left there, taken in hand (``fluidrl.log.files``).

    Yields:
        What was done with the stale files, one line each.

    Raises:
        ConfigError: Another live process writes into the directory.
    """
    from fluidrl.log.files import RunDirLock, clean_stale_temporaries

    try:
        lock = RunDirLock(directory)
    except BlockingIOError:
        raise ConfigError(f"{directory} is in use by another run (pid {RunDirLock.held_by_other(directory)}); "
                          "give another hydra.run.dir") from None
    with lock:
        cleaned = clean_stale_temporaries(directory)
        for line in cleaned:
            print(f"{directory}: a stopped run's {line}")
        yield cleaned


# ----------------------------------------------------------------------------------------------
# result.json: one record per run (fluidrl.log.result)
# ----------------------------------------------------------------------------------------------
@dataclass
class Recording:
    """What a run fills in while :func:`recorded` holds its record."""

    record: Any
    value: Any = None
    metrics: dict | None = None
    objective: float = float("nan")
    going_on: Callable[[], str] | None = None
    """Asked when the run fails: what it kept and the command that goes on from there (a clause
    of :class:`RunFailed`'s line)."""


ERROR_FILE = "error.txt"
"""The traceback of a run that failed after it started, in its run directory."""


class RunFailed(RuntimeError):
    """A run stopped by an error after it started, once :func:`recorded` wrote its record and its
    traceback (``error.txt``): ``str()`` is one line saying what happened, what the run kept and
    how to go on; ``status`` is the record's (diverged, failed, refused); the error itself is the
    ``__cause__``."""

    def __init__(self, line: str, status: str):
        super().__init__(line)
        self.status = status


def job_overrides() -> list[str]:
    """The overrides of the Hydra job running now (none outside a Hydra job)."""
    from hydra.core.hydra_config import HydraConfig

    return list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []


def _divergence_types() -> tuple[type[BaseException], ...]:
    from fluidrl.rl.trainer import TrainingDiverged
    from fluidrl.solver.shallow.solver import BlowUp
    from fluidrl.solver.solver import BlowUpError

    return BlowUpError, BlowUp, TrainingDiverged


@contextlib.contextmanager
def recorded(command: str, cfg: DictConfig, run_dir: Path, reraise: bool = True) -> Iterator[Recording]:
    """Write ``run_dir/result.json`` when the block ends: finished, or the status and one line of
    the error. An error also leaves its traceback in ``run_dir/error.txt`` and then raises
    :class:`RunFailed` (with ``reraise`` False, a sweep's job, it prints its line and returns);
    Ctrl-C is re-raised as it is."""
    from datetime import datetime, timezone

    from fluidrl.log.result import RunResult, write_result

    def now() -> str:
        return datetime.now(timezone.utc).isoformat(timespec="microseconds")

    # Hydra's own node is left out unresolved (outside a Hydra run its ${hydra:...} cannot resolve)
    config = {k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k]
              for k in cfg if k != "hydra"}
    rec = Recording(RunResult(command, "finished", str(run_dir), job_overrides(), config, started=now()))
    t0 = time.perf_counter()
    try:
        yield rec
    except BaseException as exc:
        status = ("interrupted" if isinstance(exc, KeyboardInterrupt) else "refused" if isinstance(exc, ConfigError)
                  else "diverged" if isinstance(exc, _divergence_types()) else "failed")
        lines = str(exc).strip().splitlines()
        error = f"{type(exc).__name__}: {lines[0] if lines else ''}"
        rec.record.status, rec.record.error = status, error[:500]
        if isinstance(exc, KeyboardInterrupt):
            raise
        import traceback

        log = Path(run_dir) / ERROR_FILE
        log.write_text("".join(traceback.format_exception(exc)))
        if not reraise:
            print(f"{run_dir}: {status}: {rec.record.error}")
            return
        kept = rec.going_on() if rec.going_on is not None else ""
        raise RunFailed(f"{command} {status}: {error}; {kept + '; ' if kept else ''}the traceback is in {log}",
                        status) from exc
    finally:
        rec.record.metrics, rec.record.objective = rec.metrics or {}, rec.objective
        rec.record.wall_s, rec.record.ended = time.perf_counter() - t0, now()
        write_result(rec.record)
