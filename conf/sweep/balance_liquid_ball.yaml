# @package _global_
# The laptop grid of balance liquid ball (paper Section 5.5: one training weight fixed to 1, the
# others on a grid of step 1, 0.01 for w_e), cut to fit a laptop; ranked on Eq. 5 with Table 2's
# weights (conf/reward/balance.yaml). Widen it on the command line (docs/sweep.md).
defaults:
  - base
  - _self_

algo:
  iterations: 12            # each job capped at a few minutes; the liquid's steps cost more (docs/sweep.md)

hydra:
  sweeper:
    params:
      reward.w_c: 1.0       # fixed to 1 (Section 5.5)
      reward.w_v: 0,1,2
      reward.w_e: 0,0.01
      seed: 0,1
