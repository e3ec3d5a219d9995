# @package _global_
# Paper Section 5.5's selection on balance (smoke, ball) at 90 iterations a job: one training
# weight fixed to 1 (w_c), w_v at Table 2's ratio to it (2 / 10), w_e on a grid of 0.01 (six
# points), two seeds a point: 12 jobs of 90 iterations. Ranked on Eq. 5 with
# Table 2's weights (conf/reward/balance.yaml), the rescaled reward the paper reports; each job's
# best.pt is chosen on the validation episodes and the sweep's controller on its fresh ones, and
# its job's test episodes score it. Run time: docs/sweep.md (68 minutes on 2 cores with
# hydra/launcher=joblib). Widen it on the command line: reward.w_v=0,0.2,1 seed=0,1,2 ...
defaults:
  - base
  - _self_

algo:
  iterations: 90            # 720k samples a job (the recipe itself trains 150)

hydra:
  sweeper:
    params:
      reward.w_c: 1.0       # fixed to 1 (Section 5.5)
      reward.w_v: 0.2       # Table 2's w_v / w_c
      reward.w_e: 0,0.01,0.02,0.03,0.04,0.05
      seed: 0,5
