# @package _global_
# How fluidrl train trains the shallow-water scene (Section 5.4): composed after the groups when this
# scene is chosen (conf/train.yaml: recipe=${scene}); command-line overrides still win.
scene:
  fixed_targets: true       # the targets of the T trajectories are drawn once and fixed (Section 5.4)
solver:
  nx: 80                    # not in the paper (160 x 96): the training grid as for the 2D scenes (conf/train.yaml);
  ny: 48                    # a step costs ~1/8 of the paper grid's (4x fewer cells, 2x fewer CFL sub-steps)
algo:
  trajectories: 48          # T (Table 5)
  horizon: 100              # samples per trajectory an iteration; not in the paper (N = 500 is the episode's limit): an episode
                            # ends at the crossing, 23-34 steps in for the scripted and random controllers, so 100 steps hold
                            # ~3-4 episodes of each fixed target and an iteration costs ~1/5 of 500's (docs/shallow_water.md)
  iterations: 200           # K; not in the paper (Table 2's 2000): 960,000 samples (docs/shallow_water.md: at 120 the success
                            # on fresh targets was still rising)
policy:
  mean_init: []             # no bias: the action is the 5 source depths
  log_std_init: [-0.5]      # not in the paper: one std (0.6) for every source (the 2D scenes' per-output values are for their 3 outputs)
