# @package _global_
# How fluidrl train trains the music ball player (Section 5.3): composed after the groups when this
# scene is chosen (conf/train.yaml: recipe=${scene}); command-line overrides still win. Budget:
# docs/games.md. Evaluations play fresh sheets (MusicScene.evaluation_configs: scene.fixed_sheet off), and the
# training sheets as well (eval/sheet_*).
scene:
  fixed_sheet: true         # Section 5.3's common random numbers: a fixed set of sheets (pads and times) ...
  sheets: 8                 # ... not in the paper: 8 of them, each episode one (Section 5.4 trains on a fixed set of 48 targets),
                            # so the policy learns to read the sheet rather than one sheet's timing
  sheet_seed: ${seed}       # ... drawn from the training seed (the paper draws it in the first iteration)
algo:
  trajectories: 16          # T (Table 2: 32); not the paper's, as the balance recipe
  iterations: 150           # K (Table 2: 2000); not the paper's: ~80-90 min on 2 cores at 80 x 48 (docs/games.md)
policy:
  mean_init: [0.0, 0.0, 0.5]  # not in the paper: the jet starts on in ~80 % of steps, as the balance recipe
