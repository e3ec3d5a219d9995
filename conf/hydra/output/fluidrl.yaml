# @package hydra
# Where runs write: one directory per run under outputs/, named by date, time to the microsecond and
# job (e.g. outputs/2026-11-01/14-03-12.482913-bench), so two runs started in the same second get
# two directories; sweeps under outputs/multirun/, one subdirectory per job.
# Selected from a primary config with `- override hydra/output: fluidrl`, which also brings the
# run keys of every command to the top level (fluidrl.app.configs.RunConfig, stored as run_keys):
#   overwrite: false   # true: run into a directory holding a finished run's results, replacing them
defaults:
  - /run_keys@_global_

run:
  dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S.%f}-${hydra.job.name}
sweep:
  dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S.%f}-${hydra.job.name}
  subdir: ${hydra.job.num}
