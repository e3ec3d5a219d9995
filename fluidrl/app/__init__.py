"""The application: the one package of the library that reads a Hydra/OmegaConf config, builds
typed objects from it and runs the commands.

Everything below it takes typed arguments (the dataclasses of ``fluidrl.solver.config``,
``fluidrl.bench.config``, ...) and an output directory; only ``cli/`` and this package touch
``DictConfig``. Its rooms:

- :mod:`~fluidrl.app.configs`: schema registration, one section to one typed object, memory;
- :mod:`~fluidrl.app.runs`: run directories (where, whether, the lock) and ``result.json``;
- :mod:`~fluidrl.app.scene`: typed scene configs, named scenes, gymnasium and PettingZoo envs;
- :mod:`~fluidrl.app.bench`, :mod:`~fluidrl.app.play`, :mod:`~fluidrl.app.train`,
  :mod:`~fluidrl.app.sweep`: one module per command.

Each command module has a ``<command>_job(cfg)`` that types and checks the config without
building anything, a ``check_<command>(cfg, directory, key)`` that adds the run directory (what
the command line checks before Hydra makes the directory, and the run checks again), and a
``run_<command>(cfg, output_dir)`` that the Hydra task calls. Every problem surfaces as
:class:`~fluidrl.solver.config.ConfigError` with one line naming the key, before a run directory
exists.
"""

from fluidrl.app.bench import bench_job, check_bench, run_bench
from fluidrl.app.configs import (CONFIG_MODULE, SOLVER_BYTES_PER_CELL, RunConfig, bench_config, estimate_memory,
                                 run_config, solver_config)
from fluidrl.app.play import check_play, play_job, play_overrides, run_play
from fluidrl.app.scene import compose_scene, make_env, make_parallel_env, make_scene, scene_job
from fluidrl.app.sweep import check_sweep, job_key, run_sweep_job, run_sweep_summary, sweep_job
from fluidrl.app.train import check_train, compose_train, run_train, train_job

__all__ = ["CONFIG_MODULE", "SOLVER_BYTES_PER_CELL", "RunConfig", "bench_config", "bench_job",
           "check_bench", "check_play", "check_sweep", "check_train", "compose_scene", "compose_train",
           "estimate_memory", "job_key", "make_env", "make_parallel_env", "make_scene", "play_job", "play_overrides",
           "run_bench", "run_config", "run_play", "run_sweep_job", "run_sweep_summary", "run_train", "scene_job",
           "solver_config", "sweep_job", "train_job"]
