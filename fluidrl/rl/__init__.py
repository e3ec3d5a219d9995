"""The learned controller: the autoencoder policy of Section 4.1 trained by TRPO as in Algorithm 1.

- ``fluidrl.rl.config``: the typed configs of ``conf/policy``, ``conf/algo`` and ``fluidrl train``;
- ``fluidrl.rl.networks``: the field autoencoder, the Gaussian policy, the value network, the
  running normalisers;
- ``fluidrl.rl.trpo``: TRPO's math (GAE, Gaussian KL, CG, Fisher-vector products, the adaptive
  trust region) and the update;
- ``fluidrl.rl.rollout``: sampling T trajectories of N steps from a gymnasium vector env;
- ``fluidrl.rl.trainer``: Algorithm 1 with checkpoints, logs and resume.
"""
