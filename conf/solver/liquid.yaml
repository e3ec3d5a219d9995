# The solver for a liquid with a free surface: the defaults (Table 2's grid and dt) plus the three
# settings a liquid needs (each refused otherwise, with this file named in the message):
# gravity acts on the liquid itself, the plain advect-then-project split (the pressure lives on a
# domain that moves every step), and MIC(0)-PCG (the push-only active set refactors it per change).
defaults:
  - default
  - _self_

buoyancy: hydrostatic
pressure_split: plain
pressure:
  method: mic0pcg
