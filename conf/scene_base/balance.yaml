# @package _global_
# What the four balance variants share (paper Section 5.1, Table 2). Keys of `scene` equal the
# fields of fluidrl.scenes.balance.BalanceConfig; the variants in conf/scene/ pick the fluid and
# the body. Values marked "not in the paper" are ours, with the reason.
defaults:
  - /balance_scene_schema@scene
  - /body@scene.body: ball
  - override /reward: balance
  - _self_

scene:
  kind: balance
  target: [2.5, 1.5]          # c*, m (Table 2)
  target_spin: 1.0            # theta_dot*, rad/s (Table 2: +-1); the cross only
  both_spins: false           # the cross only: + target_spin from an even episode seed, - from an odd one
  steps: 500                  # N (Table 2)
  success_distance: 0.3       # m: an episode succeeds when its mean |c - c*| over the last half is below this (our metric)
  jet_defaults:               # the jet's values; a variant changes one with jet_defaults: {key: value}
    side: bottom
    track: [0.0, 5.0]         # [a_jet, b_jet] = [0, W] (Table 2)
    start: 2.5
    tilt_max: 60.0            # beta_max, degrees (Table 2)
    radius: 0.12              # r_jet, m (Table 2)
    speed: 13.0               # m/s; not in the paper: the liquid value (the smoke variants set 14); the lift
                              # that holds the ball near 1.3-1.5 m under the scripted controller
    accel_max: 50.0           # m/s^2 at action 1; not in the paper: 20 cannot track a body moving at 1-2 m/s
    tilt_accel_max: 1200.0    # degrees/s^2 at action 1; not in the paper: reaches 60 degrees in ~0.3 s
  jets:
    - {}                      # the one jet: every value is jet_defaults'
  init_box: [2.2, 2.8, 1.3, 1.7]  # m; not in the paper: the body starts at rest near c* (+-0.3, +-0.2 m), in the jet's reach
  jet_jitter: 0.3             # m; not in the paper: the jet starts near, not exactly under, the body
