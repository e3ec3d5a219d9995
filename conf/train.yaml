# fluidrl train: Algorithm 1 on a scene. The top-level keys besides the groups equal the fields of
# fluidrl.rl.config.TrainConfig: `fluidrl train scene=balance_smoke_cross policy=mlp seed=1`.
# With no overrides: balance (smoke, ball) with the field policy on a budget that ended within
# 13-19 minutes of compute on one core each for seeds 0-2 (docs/training.md).
defaults:
  - solver: default
  - reward: balance
  - scene: balance_smoke_ball   # a scene sets its reward (and solver=liquid for a liquid) itself
  - policy: default
  - algo: trpo
  - _self_
  - optional recipe: ${scene}   # conf/recipe/<scene>.yaml: the scene's training settings, where it has them
  - override hydra/output: fluidrl

solver:
  nx: 80                    # not in the paper (160 x 96): the training grid, dx = 1/16 m; a step costs ~1/5 of the
  ny: 48                    # paper grid's, and the scripted balance baseline holds the ball on it as on the paper's
                            # (mean distance 0.18 m, 8/8 episodes); solver.nx=160 solver.ny=96 trains on Table 2's grid

algo:
  iterations: 90            # 16 x 500 samples an iteration at 80 x 48: ~7.5 s on one core beside a second run (2026-12-22; docs/training.md)

seed: 0                     # networks, action noise and training episodes
eval_every: 10              # evaluate every k iterations (and after the last)
eval_episodes: 20           # the evaluation protocol: 20 seeded episodes, each of the sampled policy and its mean action
eval_seed: 0                # validation episode k starts from seed eval_seed + k (training seeds are >= 2^31);
                            # the validation evaluations choose best.pt
test_episodes: 20           # the kept controller (best.pt, its mode) scored once at the end on episodes no choice saw (0: none)
test_seed: 1000000          # test episode k starts from seed test_seed + k (after the validation episodes)
record_every: 5             # steps between recorded frames of the evaluation episode (episodes/eval_<k>.rrd)
torch_threads: 1            # torch's threads (0: all cores); solver.threads sets the solver's. One: the networks are small and
                            # torch's spinning second thread slowed the solver's threads ~2x (docs/training.md)
save_fields: false          # write the sampled fields (the autoencoder's data) to fields.h5
pretrain: ""                # an HDF5 file of fields (save_fields=true) to pre-train the autoencoder on
pretrain_steps: 1000
resume: ""                  # a run directory to continue (give the same overrides as that run)
progress: true
ray_workers: 0              # sample the T trajectories on this many Ray actors (0: local batched sampling; needs the ray extra)
ray_address: ""             # a Ray cluster (ray://host:10001, auto); empty: a local Ray of ray_workers CPUs

hydra:
  job:
    name: train
