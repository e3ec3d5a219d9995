# @package _global_
# Balance, liquid + ball (paper Section 5.1, Fig. 2a; Table 2). Shared values: conf/scene_base/balance.yaml.
defaults:
  - /scene_base/balance
  - override /solver: liquid
  - _self_

scene:
  name: balance_liquid_ball
  fluid: liquid
  drains:                     # liquid only; not in the paper: floor drains at the walls keep the tank from filling
    - {x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.07, name: drain_left}
    - {x0: 4.4, y0: 0.0, x1: 5.0, y1: 0.07, name: drain_right}

solver:
  liquid:
    extrapolation_layers: 10  # not in the paper: >= jet speed dt / dx + 1 = 13 * 0.02 * 32 + 1 = 9.3
