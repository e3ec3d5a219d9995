# @package _global_
# The laptop grid of the music player (paper Section 5.3, Eq. 8): w_hit fixed, the fall and
# wrong-pad penalties on a grid of step 1, 2 seeds; ranked on Eq. 8 with Table 4's weights
# (conf/reward/music.yaml) and the hit rate. Widen it on the command line (docs/sweep.md).
defaults:
  - base
  - _self_

algo:
  iterations: 12

hydra:
  sweeper:
    params:
      reward.w_hit: 3.0
      reward.w_fall: -10,-5
      reward.w_err: -1,0
      seed: 0,1
