# @package _global_
# How fluidrl train trains balance_smoke_cross: balance_smoke_ball's recipe (its training weights from
# fluidrl sweep, the jet started mostly on) with the spin term at Table 2's ratio to the position
# term; command-line overrides win. Evaluations score on the scene's own reward file (Table 2's
# weights) and each target spin's episodes apart (scene.both_spins).
defaults:
  - balance_smoke_ball
  - _self_
reward:
  w_theta_dot: 0.5          # Table 2's w_theta_dot / w_c (5 / 10) at the recipe's w_c = 1
algo:
  iterations: 200           # K (Table 2: 2000); not the paper's: 1.6 M samples, 16 minutes of compute on 2 cores at 80 x 48
                            # (seed 2, the least shared); not enough: 0.39-0.71 m from c* on seeds 0-2 (docs/training.md)
