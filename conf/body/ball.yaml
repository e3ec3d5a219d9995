# The ball of the paper's balance, ball-game and music scenes. Keys equal the fields of
# fluidrl.solver.spec.BodySpec (this group's schema, registered by fluidrl.app as body_schema).
# The paper gives the density ratio (Table 2: 1.5; Table 4, music: 1.2, set by that scene) but
# no ball radius: the values marked "not in the paper" are ours, with the reason.
defaults:
  - /body_schema@_here_
  - _self_

shape: ball
radius: 0.25          # m. Not in the paper: 8 cells at 160 x 96 (dx = 1/32 m), the resolution at which
                      # the Archimedes and added-mass checks hold to 2-3 % (docs/validation.md case 6 names
                      # R >= 8 dx); about two jet diameters (r_jet = 0.12 m), so one jet can hold it up
density_ratio: 1.5    # d_r / d_f, paper Table 2
restitution: 0.5      # not in the paper: a ball that bounces visibly but settles within a few hops
friction: 0.2         # not in the paper: Coulomb coefficient of wall and board contacts
rest_speed: 0.25      # m/s; not in the paper: impacts slower than ~ g dt are inelastic so a resting
                      # ball does not jitter
mirror_sides: []      # sides that reflect the normal velocity exactly (the competitive game sets [top])
