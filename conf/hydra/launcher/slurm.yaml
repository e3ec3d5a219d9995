# @package hydra.launcher
# An example Slurm launcher for fluidrl sweep (hydra-submitit-launcher, the `slurm` extra):
#   fluidrl sweep hydra/launcher=slurm hydra.launcher.partition=<yours>
# One job a task with 2 CPUs: each job's solver.threads and torch_threads should match cpus_per_task.
defaults:
  - submitit_slurm
  - _self_

timeout_min: 60             # a job of the laptop grid takes minutes; the paper's budget (Table 2) takes far longer
cpus_per_task: 2
mem_gb: 8
tasks_per_node: 1
nodes: 1
array_parallelism: 32       # jobs of the sweep running at once
partition: null
