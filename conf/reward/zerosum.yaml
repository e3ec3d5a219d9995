# Eq. 7 of the paper (the competitive ball game): +1 to the winner, -1 to the loser of the point.
# No weights (the sum is zero by construction); fluidrl.scenes.rewards.ZeroSumReward.
defaults:
  - /zerosum_reward_schema@_here_
  - _self_

kind: zerosum
