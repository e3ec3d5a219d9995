# @package _global_
# How fluidrl train trains balance (smoke, ball): composed after the groups when this scene is
# chosen (conf/train.yaml: recipe=${scene}); command-line overrides still win. Evaluations score on
# the scene's own reward file (Table 2's weights, the rescaled reward), whatever the training weights.
reward:
  w_c: 1.0                  # training weights chosen by fluidrl sweep (Section 5.5's selection: w_c fixed to 1,
  w_v: 0.2                  # w_v at Table 2's ratio, w_e on a 0.01 grid of six points, two seeds each; the best
  w_e: 0.03                 # on the rescaled reward: docs/sweep.md); Table 2 reports 10, 2, 1
algo:
  iterations: 150           # K (Table 2: 2000); not the paper's: 1.2 M samples, 8-13 minutes on 2 cores at 80 x 48; at 90,
                            # three of 10 seeds were still 0.18-0.25 m from c* (docs/training.md)
policy:
  mean_init: [0.0, 0.0, 0.5]  # not in the paper: the jet starts on in ~80 % of steps (std 0.6) instead of 50 %
