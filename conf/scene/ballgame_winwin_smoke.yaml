# @package _global_
# The cooperative ball game in smoke: not in the paper (Section 5.2 plays it with water jets,
# scene=ballgame_winwin). Everything else is conf/scene/ballgame_winwin.yaml's.
defaults:
  - ballgame_winwin
  - override /solver: default
  - _self_

scene:
  name: ballgame_winwin_smoke
  fluid: smoke
  jets:
    - side: bottom
      track: [0.0, 2.3]       # [a^1, b^1] = [0, W/2] (Table 3) less the board's half-thickness, r_jet and 0.03 m, so the spout stays off the board
      start: 1.25
      tilt_max: 60.0          # beta_max, degrees (Table 2)
      radius: 0.12            # r_jet, m (Table 2)
      speed: 11.0             # m/s; not in the paper: the slowest smoke jet that holds the ball near 1.5 m (the balance scenes); 16-20 m/s lift it above the board but still do not lob it over
      accel_max: 20.0         # m/s^2 at action 1; not in the paper: as the balance scene (crosses its half in ~0.7 s)
      tilt_accel_max: 1200.0  # degrees/s^2 at action 1; not in the paper: as the balance scene
    - side: bottom
      track: [2.7, 5.0]       # [a^2, b^2] = [W/2, W] (Table 3), the mirror image of the left track
      start: 3.75
      tilt_max: 60.0
      radius: 0.12
      speed: 11.0
      accel_max: 20.0
      tilt_accel_max: 1200.0
