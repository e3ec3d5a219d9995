"""Typed configs of the controller network (``conf/policy``), the training algorithm
(``conf/algo``) and the training run (the top-level keys of ``conf/train.yaml``).

Values the paper gives are marked with their table; the others say "not in the paper" in the YAML
files, with the value chosen and why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fluidrl.solver.config import _check

ENCODERS = ("small", "paper", "none")
ACTIVATIONS = ("tanh", "relu", "elu")


@dataclass
class PolicyConfig:
    """The controller of Section 4.1 (Fig. 6): an encoder of the velocity field, whose features are
    concatenated with the rigid, jet and task features into an MLP giving a Gaussian's mean."""

    encoder: str = "small"
    """small: the CPU default (an average-pooled field, two strided convolutions, fc0);
    paper: Fig. 6's five convolutions and fc0 on the full field; none: the MLP alone (Fig. 13b)."""
    pool: int = 4
    """small only: the field is average-pooled by this factor before the convolutions."""
    channels: list[int] = field(default_factory=lambda: [16, 32])
    """small only: filters of the two 3 x 3, stride-2 convolutions."""
    conv: list[list[int]] = field(default_factory=lambda: [[7, 64, 2], [7, 64, 2], [5, 128, 2], [5, 128, 1], [5, 128, 1]])
    """paper only: (kernel, filters, stride) per convolution, "same" padding (Fig. 6)."""
    features: int = 32
    """fc0: the encoder's feature size (Fig. 6: 128)."""
    hidden: list[int] = field(default_factory=lambda: [128, 64, 64, 32])
    """MLP widths fc1..fc4 (Fig. 6)."""
    activation: str = "tanh"
    log_std_init: list[float] = field(default_factory=lambda: [-1.2, -1.2, -0.5])
    """Initial log standard deviation of the state-independent Gaussian (actions live in [-1, 1]):
    one value for every action output, or one per output. The default is a jet's (track, tilt,
    on/off: ``conf/policy/default.yaml`` says why); another action size sets its own."""
    mean_init: list[float] = field(default_factory=list)
    """Initial mean of the Gaussian per action output (the MLP's last bias); empty: zeros. For a
    jet (track, tilt, on/off) a positive third value starts the jet mostly on."""
    value_hidden: list[int] = field(default_factory=lambda: [64, 64])
    """Widths of the value network's MLP."""

    def validate(self) -> None:
        _check(self.encoder in ENCODERS, "policy.encoder", f"one of {ENCODERS}", self.encoder)
        _check(self.activation in ACTIVATIONS, "policy.activation", f"one of {ACTIVATIONS}", self.activation)
        _check(1 <= self.pool <= 16, "policy.pool", "in [1, 16]", self.pool)
        _check(1 <= len(self.channels) <= 8 and all(1 <= c <= 512 for c in self.channels), "policy.channels",
               "a list of 1 to 8 filter counts in [1, 512]", self.channels)
        _check(1 <= len(self.conv) <= 8 and all(len(c) == 3 and c[0] % 2 == 1 and 1 <= c[0] <= 15 and 1 <= c[1] <= 512
                                                and c[2] in (1, 2) for c in self.conv),
               "policy.conv", "a list of 1 to 8 [odd kernel in [1, 15], filters in [1, 512], stride 1 or 2]", self.conv)
        _check(1 <= self.features <= 4096, "policy.features", "in [1, 4096]", self.features)
        _check(1 <= len(self.hidden) <= 8 and all(1 <= h <= 4096 for h in self.hidden), "policy.hidden",
               "a list of 1 to 8 widths in [1, 4096]", self.hidden)
        _check(1 <= len(self.value_hidden) <= 8 and all(1 <= h <= 4096 for h in self.value_hidden), "policy.value_hidden",
               "a list of 1 to 8 widths in [1, 4096]", self.value_hidden)
        _check(len(self.log_std_init) >= 1 and all(-5.0 <= x <= 2.0 for x in self.log_std_init), "policy.log_std_init",
               "one value in [-5, 2], or one per action output", self.log_std_init)
        _check(all(-1.0 <= m <= 1.0 for m in self.mean_init), "policy.mean_init",
               "empty or one value in [-1, 1] per action output", self.mean_init)


@dataclass
class AlgoConfig:
    """TRPO (Schulman et al. 2015) interleaved with autoencoder updates: Algorithm 1."""

    iterations: int = 100
    """K, iterations of Algorithm 1 (Table 2: 2000)."""
    trajectories: int = 16
    """T, trajectories sampled per iteration, stepped together in one batched solver (Table 2: 32)."""
    horizon: int = 0
    """N, steps per trajectory and iteration; 0: the scene's episode length (Table 2: 500)."""
    gamma: float = 0.99
    gae_lambda: float = 0.97
    delta: float = 0.01
    """KL bound epsilon of the trust region (its initial value where adaptive_kl)."""
    adaptive_kl: bool = False
    """Adapt delta by the ratio rho of actual to predicted surrogate improvement (Algorithm 1 lines
    9-10, Nocedal & Wright Algorithm 4.1), both measured on held-out trajectories; false keeps it fixed."""
    holdout: float = 0.25
    """adaptive_kl: share of the trajectories the step is not fitted on, on which rho is measured."""
    delta_min: float = 1.0e-3
    delta_max: float = 0.05
    cg_iters: int = 10
    cg_damping: float = 0.1
    fisher_subsample: float = 0.25
    """Share of the batch on which Fisher-vector products are taken."""
    line_search_steps: int = 10
    line_search_shrink: float = 0.8
    normalize_advantage: bool = True
    value_lr: float = 1.0e-3
    value_epochs: int = 5
    value_minibatch: int = 512
    update_encoder: bool = False
    """TRPO updates theta = (theta_E, theta_MLP); false updates theta_MLP alone (Section 5.5)."""
    ae_steps: int = 100
    """Adam steps on Eq. 3 per iteration (Algorithm 1 line 5: 10,000)."""
    ae_warmup_steps: int = 1000
    """Adam steps on Eq. 3 in the first iteration, while the policy's head barely reads the encoder."""
    max_drift: float = 0.002
    """KL bound of the policy TRPO starts from to the one that sampled the batch: where the
    autoencoder's step (with the normalisers' update) moves it further, the encoder's step is
    scaled back until it is inside (0: no bound)."""
    ae_batch: int = 64
    ae_lr: float = 1.0e-3
    ae_window: int = 3
    """Iterations of sampled fields Eq. 3's dataset holds: this one and the ae_window - 1 before it
    (kept in memory and in ``trainer.pt``, ~0.25 GB an iteration at 16 x 500 x 80 x 48)."""
    reward_scale: bool = True
    """Divide rewards by a running standard deviation of the discounted return."""
    obs_clip: float = 10.0
    """Normalised features are clipped to +- this."""

    def validate(self) -> None:
        _check(1 <= self.iterations <= 10**6, "algo.iterations", "in [1, 1e6]", self.iterations)
        _check(1 <= self.trajectories <= 1024, "algo.trajectories", "in [1, 1024]", self.trajectories)
        _check(0 <= self.horizon <= 10**5, "algo.horizon", "in [0, 1e5] (0: the episode length)", self.horizon)
        _check(0.0 < self.gamma <= 1.0, "algo.gamma", "in (0, 1]", self.gamma)
        _check(0.0 <= self.gae_lambda <= 1.0, "algo.gae_lambda", "in [0, 1]", self.gae_lambda)
        _check(0.0 < self.holdout < 1.0, "algo.holdout", "in (0, 1)", self.holdout)
        _check(0 <= self.ae_warmup_steps <= 10**6, "algo.ae_warmup_steps", "in [0, 1e6]", self.ae_warmup_steps)
        _check(0.0 <= self.max_drift <= 10.0, "algo.max_drift", "in [0, 10] (0: no bound)", self.max_drift)
        _check(0.0 < self.delta_min <= self.delta <= self.delta_max <= 10.0, "algo.delta",
               "with 0 < algo.delta_min <= algo.delta <= algo.delta_max <= 10", [self.delta_min, self.delta, self.delta_max])
        _check(1 <= self.cg_iters <= 1000, "algo.cg_iters", "in [1, 1000]", self.cg_iters)
        _check(0.0 <= self.cg_damping <= 10.0, "algo.cg_damping", "in [0, 10]", self.cg_damping)
        _check(0.0 < self.fisher_subsample <= 1.0, "algo.fisher_subsample", "in (0, 1]", self.fisher_subsample)
        _check(1 <= self.line_search_steps <= 100, "algo.line_search_steps", "in [1, 100]", self.line_search_steps)
        _check(0.0 < self.line_search_shrink < 1.0, "algo.line_search_shrink", "in (0, 1)", self.line_search_shrink)
        _check(0.0 < self.value_lr <= 1.0, "algo.value_lr", "in (0, 1]", self.value_lr)
        _check(0 <= self.value_epochs <= 1000, "algo.value_epochs", "in [0, 1000]", self.value_epochs)
        _check(1 <= self.value_minibatch <= 10**6, "algo.value_minibatch", "in [1, 1e6]", self.value_minibatch)
        _check(0 <= self.ae_steps <= 10**6, "algo.ae_steps", "in [0, 1e6]", self.ae_steps)
        _check(1 <= self.ae_batch <= 10**5, "algo.ae_batch", "in [1, 1e5]", self.ae_batch)
        _check(0.0 < self.ae_lr <= 1.0, "algo.ae_lr", "in (0, 1]", self.ae_lr)
        _check(1 <= self.ae_window <= 100, "algo.ae_window", "in [1, 100]", self.ae_window)
        _check(self.obs_clip > 0.0, "algo.obs_clip", "> 0", self.obs_clip)


@dataclass
class TrainConfig:
    """``fluidrl train``'s own keys (the top level of ``conf/train.yaml``)."""

    seed: int = 0
    """Seeds the networks' initialisation, the action noise and the training episodes."""
    eval_every: int = 10
    """Evaluate every k iterations (and after the last)."""
    eval_episodes: int = 20
    eval_seed: int = 0
    """Validation episode k starts from seed eval_seed + k (training seeds are >= 2^31: disjoint).
    The validation evaluations choose ``best.pt``, so their score of it is optimistic."""
    test_episodes: int = 20
    """Episodes the kept controller (``best.pt``, in its mode) is scored on once, when the run
    ends: the test set, never used for a choice (0: no test)."""
    test_seed: int = 1000000
    """Test episode k starts from seed test_seed + k: disjoint from the validation episodes."""
    record_every: int = 5
    """Steps between frames of the evaluation episode recorded with its fields."""
    torch_threads: int = 1
    """Threads of torch's pool (0: all cores); solver.threads sets the solver's. One by default: the
    networks are small, and torch's spinning second thread slowed the solver's threads beside it by
    ~2x (``fluidrl bench bench.cases=[train]``, docs/training.md)."""
    save_fields: bool = False
    """Write every sampled velocity field (the autoencoder's data) to fields.h5."""
    pretrain: str = ""
    """An HDF5 file of fields (from save_fields) to pre-train the autoencoder on before iteration 0."""
    pretrain_steps: int = 1000
    resume: str = ""
    """A run directory whose checkpoint the run continues (the same overrides as that run)."""
    progress: bool = True
    """A progress bar on the terminal."""
    ray_workers: int = 0
    """Sample the T trajectories of an iteration on this many Ray actors (``fluidrl.rl.distributed``);
    0: local batched sampling, in this process."""
    ray_address: str = ""
    """The Ray cluster to sample on (``ray://host:10001`` or ``auto``); empty: a local Ray of
    ray_workers CPUs."""

    def validate(self) -> None:
        _check(0 <= self.seed < 2**31, "seed", "in [0, 2^31)", self.seed)
        _check(1 <= self.eval_every <= 10**6, "eval_every", "in [1, 1e6]", self.eval_every)
        _check(1 <= self.eval_episodes <= 256, "eval_episodes", "in [1, 256]", self.eval_episodes)
        _check(0 <= self.eval_seed <= 2**31 - 1 - self.eval_episodes, "eval_seed", "in [0, 2^31 - eval_episodes)", self.eval_seed)
        _check(0 <= self.test_episodes <= 256, "test_episodes", "in [0, 256] (0: no test)", self.test_episodes)
        _check(self.eval_seed + self.eval_episodes <= self.test_seed <= 2**31 - 1 - self.test_episodes, "test_seed",
               f"in [eval_seed + eval_episodes, 2^31 - test_episodes) = [{self.eval_seed + self.eval_episodes}, "
               f"{2**31 - 1 - self.test_episodes}] (disjoint from the validation episodes)", self.test_seed)
        _check(self.record_every >= 1, "record_every", ">= 1", self.record_every)
        _check(0 <= self.torch_threads <= 256, "torch_threads", "in [0, 256]", self.torch_threads)
        _check(0 <= self.pretrain_steps <= 10**7, "pretrain_steps", "in [0, 1e7]", self.pretrain_steps)
        _check(0 <= self.ray_workers <= 1024, "ray_workers", "in [0, 1024] (0: local sampling)", self.ray_workers)
        _check(not self.ray_address or self.ray_workers > 0, "ray_address", "empty unless ray_workers > 0",
               self.ray_address)
