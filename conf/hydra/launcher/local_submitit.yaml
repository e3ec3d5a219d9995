# @package hydra.launcher
# submitit's local executor (processes on this machine, as Slurm would run them): a dry run of the
# Slurm launcher. `fluidrl sweep hydra/launcher=local_submitit solver.threads=1 torch_threads=1`
defaults:
  - submitit_local
  - _self_

timeout_min: 60
cpus_per_task: 1
tasks_per_node: 1
nodes: 1
