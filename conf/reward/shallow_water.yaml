# Eq. 9 (Section 5.4): r = delta_cross / (|x - x*| + 0.1). Keys equal the fields of
# fluidrl.scenes.rewards.ShallowWaterReward.
defaults:
  - /shallow_water_reward_schema@_here_
  - _self_

kind: shallow_water
offset: 0.1                 # the 0.1 m of Eq. 9
