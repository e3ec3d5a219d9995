# @package _global_
# How fluidrl train trains the cooperative ball game (Section 5.2): one network for both players, each
# on its own mirrored observations (fluidrl.scenes.env.SelfPlayVectorEnv: the T trajectories are both
# players of T / 2 games). Composed after the groups when this scene is chosen
# (conf/train.yaml: recipe=${scene}); command-line overrides still win. Budget: docs/games.md.
reward:
  w_e: 0.0                  # training weight, not Table 3's (0.05): with 0.05 both jets were off in every step from
                            # iteration 13 (the effort term at its 0.05 x 500 maximum, the ball dropped within 33 steps;
                            # docs/games.md); evaluations score on Table 3's weights (conf/reward/winwin.yaml)
  hit: floor                # not in the paper (Eq. 6 also pays -1 for a board touch): in training a touch of the board is
                            # free; with it paid the crossings of the first iterations died out (0.03 an episode to 0 by
                            # iteration 19) and the pair kept the ball away from the board (docs/games.md, the 40-iteration study)
algo:
  trajectories: 16          # T (Table 2: 32): both players of 8 games; not the paper's, as the balance recipe
  iterations: 150           # K (Table 2: 2000); not the paper's: ~80-90 min on 2 cores at 80 x 48 (docs/games.md)
policy:
  mean_init: [0.0, 0.0, 0.5]  # not in the paper: the jet starts on in ~80 % of steps, as the balance recipe
