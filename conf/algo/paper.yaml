# Algorithm 1 with Table 2's values: K = 2000 iterations of T = 32 trajectories of N = 500 steps,
# 10,000 Adam steps on Eq. 3 per iteration. Values Table 2 does not give are marked.
defaults:
  - trpo
  - _self_

iterations: 2000            # K (Table 2)
trajectories: 32            # T (Table 2)
horizon: 500                # N (Table 2)
ae_steps: 10000             # Algorithm 1 line 5
update_encoder: false       # as conf/algo/trpo.yaml; Section 5.5: updating theta_MLP alone in line 7 loses nothing; with Fig. 6's encoder
                            # the end-to-end step costs ~0.9 GFLOP a sample per pass on a CPU
