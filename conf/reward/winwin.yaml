# Eq. 6 of the paper (the cooperative ball game): weights of paper Table 3. Keys equal the fields
# of fluidrl.scenes.rewards.WinWinReward. The side term is paid on the step the ball crosses the
# board, w_side (1 - exp(-|v_x|)): the reading of Eq. 6 argued in winwin_terms' docstring.
defaults:
  - /winwin_reward_schema@_here_
  - _self_

kind: winwin
w_side: 5.0        # a crossing of the guard-board, growing with the horizontal speed
w_hit: -1.0        # each impact on the floor or the guard-board, both players
w_e: 0.05          # effort term w_e (1 - delta_jet), each player for its own jet
side: crossing     # crossing: as above; every_step: Eq. 6 as printed, w_side exp(|v_x|) on every step (a training option)
hit: floor_and_board  # what delta_hit counts; floor: a touch of the board is free (a training option)
w_shape: 0.0       # not in the paper: potential-based shaping towards the point above the board's top (a training option)
