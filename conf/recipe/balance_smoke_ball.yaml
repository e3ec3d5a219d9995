# @package _global_
# How fluidrl train trains balance (smoke, ball): composed after the groups when this scene is
# chosen (conf/train.yaml: recipe=${scene}); command-line overrides still win. Evaluations score on
# the scene's own reward file (Table 2's weights), whatever the training weights.
reward:
  w_e: 0.0                  # training weight, not Table 2's (1): the paper trains on weights from a grid
                            # search (Section 5.5, w_e on a grid of 0.01 with one weight fixed to 1) and
                            # reports the rescaled reward; with w_e = 1 two seeds in three settle with the
                            # jet off and the ball on the floor (docs/training.md)
policy:
  mean_init: [0.0, 0.0, 0.5]  # not in the paper: the jet starts on in ~80 % of steps (std 0.6) instead of 50 %
