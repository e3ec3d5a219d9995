# @package _global_
# The laptop grid of balance (smoke, ball): paper Section 5.5's procedure (one training weight
# fixed to 1, the others on a grid of step 1, 0.01 for w_e), cut to 3 x 2 settings x 2 seeds =
# 12 jobs of 12 iterations (an estimate from docs/training.md's 7-8 s an iteration on 2 cores at
# 80 x 48, and two evaluations: ~2 min each, ~25 min in all with the basic launcher; not measured
# here). Ranked on Eq. 5 with Table 2's weights (conf/reward/balance.yaml).
# Widen it on the command line (docs/sweep.md): reward.w_v=0,1,2,3 reward.w_e=0,0.01,0.02 seed=0,1,2
# algo.iterations=90 ...
defaults:
  - base
  - _self_

algo:
  iterations: 12            # each job capped at a few minutes (fluidrl train's recipe: 90)

hydra:
  sweeper:
    params:
      reward.w_c: 1.0       # fixed to 1 (Section 5.5)
      reward.w_v: 0,1,2
      reward.w_e: 0,0.01
      seed: 0,1
