# @package _global_
# Paper Fig. 16: balance (liquid, ball) with twice the ball's radius and twice its density, its
# training weights searched on the grid of Section 5.5, the selected controller scored on Eq. 5
# with Table 2's weights (the scene's reward file) beside the default ball's (the same grid run on
# scene=balance_liquid_ball: `fluidrl sweep scene=balance_liquid_ball algo.iterations=90`).
# Long: 12 jobs of 90 iterations on the liquid solver (hours on 2 cores; docs/sweep.md).
#   fluidrl sweep sweep=fig16 hydra/launcher=joblib
defaults:
  - base
  - override /scene: balance_liquid_ball
  - _self_

scene:
  body:
    radius: 0.5             # 2 x conf/body/ball.yaml's 0.25 m
    density_ratio: 3.0      # 2 x Table 2's 1.5
  init_box: [2.0, 3.0, 1.3, 1.6]  # the larger ball's centre must start in reach of the jet and clear of the walls

algo:
  iterations: 90            # 720k samples a job, the budget of the comparison in docs/sweep.md

hydra:
  sweeper:
    params:
      reward.w_c: 1.0
      reward.w_v: 0,1,2
      reward.w_e: 0,0.01
      seed: 0,1
