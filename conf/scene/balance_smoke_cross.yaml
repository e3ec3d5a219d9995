# @package _global_
# Balance, smoke + cross (paper Section 5.1, Fig. 2a; Table 2). Shared values: conf/scene_base/balance.yaml.
defaults:
  - /scene_base/balance
  - override /body@scene.body: cross
  - _self_

scene:
  name: balance_smoke_cross
  both_spins: true            # Table 2's two target spins, +-1 rad/s, in one task: + from an even episode seed, - from an
                              # odd one (one controller for both; the task features carry the episode's theta_dot*)
  fluid: smoke
  jet_defaults:               # the rest of the jet is conf/scene_base/balance.yaml's
    speed: 14.0               # m/s; not in the paper: the smoke jet decays faster with height than the liquid one

solver:
  viscosity:
    nu: 0.05                  # m^2/s; NOT in the paper (its fluid is inviscid, nu = 0): without it the closed box's
                              # recirculation throws the ball sideways within ~2 s and no scripted controller tried
                              # (~40 configs) holds it; nu 0.02-0.03 gives 3/10, 0.05 gives 10/10 (docs/baselines.md)
    method: explicit          # substeps of diffusion number <= 0.2: 2 a step at 80 x 48, 6 at 160 x 96; 9-14x cheaper
                              # than Crank-Nicolson to 1e-10, its errors below the solver's truncation errors
                              # (fluidrl bench bench.cases=[viscosity], docs/solver.md)
