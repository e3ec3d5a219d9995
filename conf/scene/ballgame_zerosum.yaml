# @package _global_
# The competitive ball game (paper Section 5.2, Eq. 7, Fig. 8b, Table 3). Keys equal the fields of
# fluidrl.scenes.ballgame.ZeroSumConfig. Values marked "not in the paper" are ours, with the reason.
# The fluid: water, as the paper plays it (Section 5.2); smoke is the variant scene=ballgame_zerosum_smoke.
defaults:
  - /zerosum_scene_schema@scene
  - /body@scene.body: ball          # d_r / d_f = 1.5 (Table 2)
  - override /reward: zerosum
  - override /solver: liquid
  - _self_

scene:
  kind: zerosum
  name: ballgame_zerosum
  fluid: liquid               # Section 5.2: "The two water jets are located to the left and right of the wall"
  steps: 500                  # N (Table 2)
  board_height: 2.0           # HB = 2W/5 (Table 3)
  board_thickness: 0.1        # m; not in the paper: about 3 cells, so the solver resolves the board
  serve_both_sides: true      # not in the paper: the players serve in turn (odd seeds: the right player; init_box and toss are the left's)
  body:
    mirror_sides: [top]       # the ceiling mirrors the ball's vertical velocity (Section 5.2)
  jet_defaults:               # what both players' jets share
    track: [0.0, 3.0]         # [a_jet, b_jet] = [0, H] (Table 3)
    start: 1.5
    tilt_max: 60.0            # beta_max, degrees (Table 2)
    radius: 0.12              # r_jet, m (Table 2)
    model: inflow             # not in the paper: the spout's boundary faces carry the jet velocity, so the liquid leaves at the
                              # configured speed (the wind template's column left at ~0.6-0.9 U; bench case jet_delivery)
    speed: 13.0               # m/s; not in the paper: the speed of the scripted pair's longest rallies (8-14 m/s searched)
    accel_max: 20.0           # m/s^2 at action 1; not in the paper: as the balance scene
    tilt_accel_max: 1200.0    # degrees/s^2 at action 1; not in the paper: as the balance scene
  jets:                       # the left player's, the right player's
    - side: left              # x^1_jet = 0 (Table 3)
    - side: right             # x^2_jet = W (Table 3)
  init_box: [0.8, 1.7, 0.9, 1.1]  # m; not in the paper: the serve is tossed from low on the server's half ...
  toss: [-0.2, 0.2, 4.8, 5.2]     # ... upwards at 4.8-5.2 m/s (not in the paper): it tops out at 2.1-2.5 m, over the
                                  # board, and stays in the air 1.1-1.2 s; a ball dropped at rest from over the board
                                  # reached the floor in 0.63-0.69 s, before the server's jet (0.4-0.6 s to reach it)
                                  # could lift it, so the receiver won every point whatever either player did
  init_speed: 0.0
  jet_jitter: 0.3             # m; not in the paper: the jets do not all start at one height
  liquid_depth: 0.2           # m, liquid only; not in the paper: a shallow pool the ball sinks through to the floor
  drains:                     # liquid only; not in the paper: two 13 m/s jets inject 6.2 m^2/s, which would fill the tank
                              # in seconds (a full closed tank fed by inflow has no divergence-free flow: it blew up);
                              # floor drains at the walls and beside the board's foot (kept 0.25 m off it: a drain at a
                              # solid's foot blew up) and a band under the ceiling (both jets always on: 3.2-5.4 m^2 over 10 s)
    - {x0: 0.0, y0: 0.0, x1: 0.4, y1: 0.07, name: drain_left}
    - {x0: 4.6, y0: 0.0, x1: 5.0, y1: 0.07, name: drain_right}
    - {x0: 0.5, y0: 0.0, x1: 2.2, y1: 0.07, name: floor_left}
    - {x0: 2.8, y0: 0.0, x1: 4.5, y1: 0.07, name: floor_right}
    - {x0: 0.5, y0: 2.94, x1: 4.5, y1: 3.0, name: ceiling}

solver:
  liquid:
    extrapolation_layers: 10  # not in the paper: >= jet speed dt / dx + 1 = 13 * 0.02 * 32 + 1 = 9.3 (as the liquid balance scenes)
