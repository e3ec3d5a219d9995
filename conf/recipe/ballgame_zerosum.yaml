# @package _global_
# How fluidrl train trains the competitive ball game (Section 5.2): one network for both players, each
# on its own mirrored observations (fluidrl.scenes.env.SelfPlayVectorEnv: the T trajectories are both
# players of T / 2 games, so the network plays itself: self-play). Composed after the groups when this scene is chosen
# (conf/train.yaml: recipe=${scene}); command-line overrides still win. Budget: docs/games.md.
algo:
  trajectories: 16          # T (Table 2: 32): both players of 8 games; not the paper's, as the balance recipe
  iterations: 150           # K (Table 2: 2000); not the paper's: ~80-90 min on 2 cores at 80 x 48 (docs/games.md)
policy:
  mean_init: [0.0, 0.0, 0.5]  # not in the paper: the jet starts on in ~80 % of steps, as the balance recipe
