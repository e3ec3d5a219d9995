# @package _global_
# The cooperative ball game (paper Section 5.2, Eq. 6, Fig. 8a, Table 3). Keys equal the fields of
# fluidrl.scenes.ballgame.WinWinConfig. Values marked "not in the paper" are ours, with the reason.
# The fluid: water, as the paper plays it (Section 5.2); smoke is the variant scene=ballgame_winwin_smoke.
defaults:
  - /winwin_scene_schema@scene
  - /body@scene.body: ball          # d_r / d_f = 1.5 (Table 2)
  - override /reward: winwin
  - override /solver: liquid
  - _self_

scene:
  kind: winwin
  name: ballgame_winwin
  fluid: liquid               # Section 5.2: "The two water jets are located to the left and right of the wall"
  steps: 500                  # N (Table 2)
  board_height: 1.6666666666666667  # HB = W/3 (Table 3)
  board_thickness: 0.1        # m; not in the paper: about 3 cells, so the solver resolves the board
  serve_both_sides: true      # not in the paper: each player serves half of the episodes (init_box is the left half's)
  jet_defaults:               # what both players' jets share
    side: bottom
    tilt_max: 60.0            # beta_max, degrees (Table 2)
    radius: 0.12              # r_jet, m (Table 2)
    model: inflow             # not in the paper: the spout's boundary faces carry the jet velocity, so the liquid leaves at the
                              # configured speed (the wind template's column left at ~0.6-0.9 U; bench case jet_delivery)
    speed: 13.0               # m/s; not in the paper: the speed of the scripted pair's most crossings (10-13 m/s searched)
    accel_max: 20.0           # m/s^2 at action 1; not in the paper: as the balance scene (crosses its half in ~0.7 s)
    tilt_accel_max: 1200.0    # degrees/s^2 at action 1; not in the paper: as the balance scene
  jets:                       # the left player's, the right player's
    - track: [0.0, 2.3]       # [a^1, b^1] = [0, W/2] (Table 3) less the board's half-thickness, r_jet and 0.03 m, so the spout stays off the board
      start: 1.25
    - track: [2.7, 5.0]       # [a^2, b^2] = [W/2, W] (Table 3), the mirror image of the left track
      start: 3.75
  init_box: [0.8, 1.7, 2.0, 2.5]  # m; not in the paper: the ball is dropped at rest above the middle of one half, high enough for its jet to catch it
  init_speed: 0.0
  jet_jitter: 0.3             # m; not in the paper: the jets start near the middle of their halves, not at one spot
  liquid_depth: 0.2           # m, liquid only; not in the paper: a shallow pool the ball sinks through to the floor
  drains:                     # liquid only; not in the paper: two 13 m/s jets inject 6.2 m^2/s, which fills the 15 m^2
                              # tank in seconds (and a full closed tank fed by inflow has no divergence-free flow: it blew
                              # up); columns along the walls above the pool and a band under the ceiling take the liquid
                              # that runs down the walls and along the ceiling (both jets always on: 2.7-8.6 m^2 over 10 s).
                              # None on the floor: a spout under a drain loses its liquid at once (that also blew up)
    - {x0: 0.0, y0: 0.35, x1: 0.1, y1: 3.0, name: wall_left}
    - {x0: 4.9, y0: 0.35, x1: 5.0, y1: 3.0, name: wall_right}
    - {x0: 0.1, y0: 2.94, x1: 4.9, y1: 3.0, name: ceiling}

solver:
  liquid:
    extrapolation_layers: 10  # not in the paper: >= jet speed dt / dx + 1 = 13 * 0.02 * 32 + 1 = 9.3 (as the liquid balance scenes)
