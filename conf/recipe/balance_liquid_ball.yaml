# @package _global_
# How fluidrl train trains balance_liquid_ball: balance_smoke_ball's recipe (its training weights from
# fluidrl sweep, the jet started mostly on); command-line overrides win. Evaluations score on the
# scene's own reward file (Table 2's weights).
defaults:
  - balance_smoke_ball
  - _self_
