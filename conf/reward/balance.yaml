# Eq. 5 of the paper, with the cross's spin term: weights of paper Table 2. Keys equal the fields
# of fluidrl.scenes.rewards.BalanceReward (this file's schema).
defaults:
  - /balance_reward_schema@_here_
  - _self_

kind: balance
w_c: 10.0          # position term w_c exp(-|c - c*|^2)
w_theta_dot: 5.0   # spin term w_theta_dot exp(-|theta_dot - theta_dot*|^2), the cross only
w_v: 2.0           # velocity term w_v exp(-|v|^2)
w_e: 1.0           # effort term w_e (1 - delta_jet)
