# @package _global_
# Balance, liquid + cross (paper Section 5.1, Fig. 2a; Table 2). Shared values: conf/scene_base/balance.yaml.
defaults:
  - /scene_base/balance
  - override /body@scene.body: cross
  - override /solver: liquid
  - _self_

scene:
  name: balance_liquid_cross
  both_spins: true            # Table 2's two target spins, +-1 rad/s, in one task: + from an even episode seed, - from an
                              # odd one (one controller for both; the task features carry the episode's theta_dot*)
  fluid: liquid
  body:                       # not in the paper (it gives no cross geometry): a shorter, wider cross than
    arm_length: 0.3           # conf/body/cross.yaml (0.4 x 0.16 m) for the liquid only; the liquid jet lifts the
    arm_width: 0.24           # default cross only to ~1.2 m and the scripted controller misses c* by 0.50 m (0/10);
                              # this one (bar as wide as the jet) gets 0.30 m, 11/20 (docs/baselines.md); area 0.23 m^2, as the default
  drains:                     # liquid only; not in the paper: floor drains at the walls keep the tank from filling
    - {x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.07, name: drain_left}
    - {x0: 4.4, y0: 0.0, x1: 5.0, y1: 0.07, name: drain_right}

solver:
  liquid:
    extrapolation_layers: 10  # not in the paper: >= jet speed dt / dx + 1 = 13 * 0.02 * 32 + 1 = 9.3
