# @package _global_
# An adaptive search of the same weights with Optuna's TPE sampler (hydra-optuna-sweeper, the
# `sweep` extra): each trial's config is checked when it starts (a refused trial is recorded,
# not run). `fluidrl sweep sweep=balance_smoke_ball_optuna`.
defaults:
  - base
  - override /hydra/sweeper: optuna
  - _self_

algo:
  iterations: 12

hydra:
  sweeper:
    direction: maximize     # the last evaluation's mean return on the scene's common reward
    n_trials: 12
    n_jobs: 1               # trials launched together
    max_failure_rate: 1.0   # a failed or refused trial is recorded (result.json) and the search goes on
    sampler:
      seed: 0
    params:
      reward.w_c: 1.0
      reward.w_v: interval(0, 3)
      reward.w_e: choice(0, 0.01, 0.02)
      seed: choice(0, 1)
