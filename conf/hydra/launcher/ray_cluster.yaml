# @package hydra.launcher
# Hydra's Ray launcher on an existing Ray cluster (the `ray` extra): each job a Ray task.
#   fluidrl sweep hydra/launcher=ray_cluster hydra.launcher.ray.init.address=ray://<head>:10001
# Without an address (null) it starts a local Ray.
defaults:
  - ray
  - _self_

ray:
  init:
    address: null
  remote:
    num_cpus: 1             # one core a job; set solver.threads=1 torch_threads=1 to match
