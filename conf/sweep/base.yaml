# @package _global_
# The sweep section alone, no grid: `fluidrl sweep sweep=base reward.w_v=0,1,2 seed=0,1` sweeps
# what the command line gives. Keys of `sweep` equal the fields of fluidrl.sweep.config.SweepConfig.
defaults:
  - /sweep_schema@sweep
  - _self_

sweep:
  name: ""                  # outputs/sweeps/<name>; empty: the grid file's name and a hash of the sweep's overrides
  eval_episodes: 20         # every finished controller on the same 20 seeded episodes (the training's protocol)
  eval_seed: 0
  top: 3                    # the best controller of the 3 best settings again on fresh episodes
  fresh_episodes: 20
  fresh_seed: 500000        # after the ranking's episodes, before the jobs' test episodes (test_seed: 10^6)

hydra:
  sweep:
    subdir: ${hydra.job.num}  # the same sweep numbers its jobs the same way each run: a job finds its directory
