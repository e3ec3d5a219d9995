# @package _global_
# Music ball player (paper Section 5.3, Fig. 9, Eq. 8; Table 4, and Table 2 for what Table 4
# omits). Keys of `scene` equal the fields of fluidrl.scenes.music.MusicConfig. Values marked
# "not in the paper" are ours, with the reason.
defaults:
  - /music_scene_schema@scene
  - /body@scene.body: ball
  - override /reward: music
  - override /solver: liquid
  - _self_

scene:
  kind: music
  name: music
  fluid: liquid               # "liquid jet" (Section 5.3)
  left: periodic              # periodic in x: the domain is the side of a cylinder (Section 5.3, Fig. 9b)
  right: periodic
  steps: 500                  # N (Table 4)
  t_ac: 1.0                   # accepted time window, s (Table 4)
  body:
    density_ratio: 1.2        # d_r / d_f (Table 4)
  notes: 3                    # K notes per sheet; not in the paper: one note every ~3 s (the scripted planner needs
                              # ~2-3 s to carry the ball across up to 4.3 m between pads); 3 windows fit in 10 s
  first_time: [1.5, 2.0]      # t*_1 ~ U[lo, hi], s; not in the paper: time to catch the ball and carry it under the first pad
  spacing: [3.0, 3.3]         # t*_{k+1} - t*_k ~ U[lo, hi], s; not in the paper: >= 2 t_ac so windows do not overlap,
                              # long enough to carry the ball between far pads (with 2.0-2.3 s the scripted planner
                              # missed most notes for lack of time), and the last window (<= 8.6 + 1 s) closes within 10 s
  fixed_sheet: false          # common random numbers (the paper fixes the sheet after the first iteration): the
                              # trainer sets true; false here so that seeded evaluations play different sheets
  sheet_seed: 0               # seed of the fixed sheet
  melody: ""                  # not in the paper: a melody every episode plays instead of random sheets, e.g.
                              # "do re mi" or "C:1 D:1/2 E:2" (names do..ti, so, si or C..B; :beats, 1 if left out;
                              # docs/games.md); the first note at first_time's lower bound
  tempo: 0.0                  # the melody's beats per minute; 0: the fastest the jet can serve, its shortest note
                              # lasting 3 s (2 t_ac, and the 3 s of `spacing` to carry the ball between far pads)
  pad_y: [2.6, 3.0]           # [bottom, top] of the pads, m; not in the paper: boxes on the 3 m ceiling, 0.4 m (~6 cells
                              # at 80 x 48) thick so the solver resolves them; the inflow jet at 14 m/s lifts the ball
                              # to a ball centre of 2.65 m, above the pads' underside less the ball's radius (2.35 m)
  pad_gap: 0.1                # m between pads; not in the paper: narrower than the ball (0.5 m), so the pads are a ceiling
  liquid_depth: 0.3           # initial pool, m; not in the paper: as in the liquid balance scenes
  drains:                     # not in the paper: a band under the pads takes the liquid the jet throws at them; none on
                              # the floor, where the wrapping jet would pass under it and lose its liquid (a spout under
                              # a drain blew up); the jet always on: 2.7-11 m^2 over 10 s, of the 13.3 m^2 the pads leave
    - {x0: 0.0, y0: 2.5, x1: 5.0, y1: 2.6, name: under_pads}
  max_liquid_volume: 10.0     # m^2; not in the paper: the spout closes while the liquid holds this much (a float valve),
                              # 3.3 m^2 short of the 13.3 the pads leave: the jet held on under the ball for 10 s can
                              # bring 11 m^2 the drains do not take, and a tank with no air left cannot take an inflow
                              # (an evaluation at 12.4 m^2 diverged, kinetic energy 8e14)
  jet_defaults:               # the jet's values
    side: bottom
    track: [0.0, 5.0]         # [a_jet, b_jet] = [0, W] (Table 2); not in the paper: the position wraps at the seam
                              # (F_1 clamps it), since on the cylinder the seam is no wall
    start: 2.5
    tilt_max: 60.0            # beta_max, degrees (Table 2)
    radius: 0.12              # r_jet, m (Table 2)
    model: inflow             # not in the paper: the spout's boundary faces carry the jet velocity, so the liquid leaves at the
                              # configured speed (the wind template's column left at ~0.6-0.9 U; bench case jet_delivery)
    speed: 14.0               # m/s; not in the paper: the slowest of 10-16 m/s whose jet, on under the ball, lifted it
                              # to the pads at the ceiling on 4 of 4 seeded starts (12 m/s: 2 of 4)
    accel_max: 80.0           # m/s^2 at action 1; not in the paper: the jet pushes the ball away from its axis
                              # (~13 m/s per m of offset per bounce), so steering needs the spout placed to ~1 cm
                              # while the ball moves at 1-2 m/s; at 20 m/s^2 the spout lagged and the ball drifted
    tilt_accel_max: 1200.0    # degrees/s^2 at action 1; not in the paper: as in the balance scenes
  jets:
    - {}                      # the one jet: every value is jet_defaults'
  init_box: [2.0, 3.0, 1.2, 1.6]  # not in the paper: the ball starts in the air above the jet (on the floor it would
                                  # start fallen: a jet under it cannot lift it)
  jet_jitter: 0.3             # m; not in the paper: the jet starts near, not exactly under, the ball

solver:
  liquid:
    extrapolation_layers: 10  # >= jet speed dt / dx + 1 = 14 * 0.02 * 32 + 1 = 10.0
