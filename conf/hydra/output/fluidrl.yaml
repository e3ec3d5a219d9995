# @package hydra
# Where runs write: one directory per run under outputs/, named by date, time and job
# (e.g. outputs/2026-11-01/14-03-12-bench); sweeps under outputs/multirun/, one subdirectory per job.
# Selected from a primary config with `- override hydra/output: fluidrl`.
run:
  dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${hydra.job.name}
sweep:
  dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${hydra.job.name}
  subdir: ${hydra.job.num}
