# The grid and env step of the 3D shallow-water scene (paper Table 5). The incompressible
# solver's keys (pressure, viscosity, liquid, ...) are unused by it; its numerics are
# scene.numerics (fluidrl.solver.shallow.ShallowNumerics).
defaults:
  - default
  - _self_

width: 2.5                  # W, m (Table 5), along the tank: from the sources to the target
height: 1.5                 # H, m (Table 5), across the tank
nx: 160                     # n_W (Table 5)
ny: 96                      # n_H (Table 5)
dt: 0.02                    # env step, s; not in the paper (Table 5 gives none): N = 500 steps are 10 s, time for
                            # the water to flood the crest and carry the ball over; the solver sub-steps inside it
