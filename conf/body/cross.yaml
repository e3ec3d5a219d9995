# The cross of the paper's balance scene (Section 5.1; Table 2: d_r/d_f = 1.5). Keys equal the
# fields of fluidrl.solver.spec.BodySpec. The paper gives no cross geometry: values marked "not in
# the paper" are ours, with the reason.
defaults:
  - /body_schema@_here_
  - _self_

shape: cross
arm_length: 0.4       # m, centre to bar tip. Not in the paper: 12.8 cells, so an arm reaches past a
                      # jet (diameter 0.24 m) placed off-centre and the jet's torque is resolved
arm_width: 0.16       # m, full bar width. Not in the paper: 5 cells across, so the pressure difference
                      # across a bar is resolved; area 0.23 m^2, close to the ball's 0.20 m^2, so the
                      # same jets can lift both
density_ratio: 1.5    # d_r / d_f, paper Table 2
restitution: 0.5      # not in the paper (as the ball)
friction: 0.2         # not in the paper (as the ball)
rest_speed: 0.25      # m/s; not in the paper (as the ball)
mirror_sides: []
