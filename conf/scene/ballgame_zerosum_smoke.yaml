# @package _global_
# The competitive ball game in smoke: not in the paper (Section 5.2 plays it with water jets,
# scene=ballgame_zerosum). Everything else is conf/scene/ballgame_zerosum.yaml's.
defaults:
  - ballgame_zerosum
  - override /solver: default
  - _self_

scene:
  name: ballgame_zerosum_smoke
  fluid: smoke
  jets:
    - side: left              # x^1_jet = 0 (Table 3)
      track: [0.0, 3.0]       # [a_jet, b_jet] = [0, H] (Table 3)
      start: 1.5
      tilt_max: 60.0          # beta_max, degrees (Table 2)
      radius: 0.12            # r_jet, m (Table 2)
      speed: 11.0             # m/s; not in the paper: the slowest smoke jet that holds the ball near 1.5 m (the balance scenes); 16-20 m/s lift it above the board but still do not lob it over
      accel_max: 20.0         # m/s^2 at action 1; not in the paper: as the balance scene
      tilt_accel_max: 1200.0  # degrees/s^2 at action 1; not in the paper: as the balance scene
    - side: right             # x^2_jet = W (Table 3)
      track: [0.0, 3.0]
      start: 1.5
      tilt_max: 60.0
      radius: 0.12
      speed: 11.0
      accel_max: 20.0
      tilt_accel_max: 1200.0
