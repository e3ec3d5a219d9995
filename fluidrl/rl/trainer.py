"""Algorithm 1: sample T trajectories, update the autoencoder on Eq. 3, update theta by TRPO,
adapt the trust region; evaluate, log and checkpoint.

The trainer sees the scene only through gymnasium's vector-env API and an ``evaluate`` callable
(the scene's protocol, built by ``fluidrl.app``), so it trains on any such environment.
"""

from __future__ import annotations

import copy
import csv
import io
import math
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from fluidrl.atomic import write_text_atomic
from fluidrl.rl.checkpoint import check_meta, load, save_atomic
from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
from fluidrl.rl.networks import Policy, RunningNorm
from fluidrl.rl.rollout import Rollout, collect
from fluidrl.rl.trpo import TrpoBatch, TrpoSettings, gae, gaussian_kl, trpo_step

TRAIN_SEED_OFFSET = 2**31
"""Training episodes start from seeds >= 2^31; evaluation seeds are below (disjoint)."""

class TrainingDiverged(RuntimeError):
    """The policy or the KL of its step is no longer finite: training cannot go on."""


Evaluator = Callable[[Callable[[dict], np.ndarray], int, str, str], dict]
"""``evaluate(act, iteration, mode, split)`` -> {metric: (mean, low, high)}: the scene's protocol
with the controller ``act(obs) -> (B, A)`` on the episodes of ``split`` (one of :data:`SPLITS`);
``mode`` (one of :data:`EVAL_MODES`) names it in recordings."""

SPLITS = ("validation", "test")
"""The evaluation episodes: ``validation`` (from ``eval_seed``, every ``eval_every`` iterations,
what chooses ``best.pt``) and ``test`` (from ``test_seed``, once, the kept controller only)."""

EVAL_MODES = {"sampled": "eval", "mean": "eval_mean"}
"""The evaluated controllers and their metric groups: the sampled policy that TRPO optimises
(Gaussian actions, noise from its own seeded stream) and its mean action."""

EVAL_NOISE_SEED = 2**40
"""The sampled evaluation's noise stream: the same in every evaluation (common random numbers),
disjoint from the training noise (seeded by the run's seed)."""

ACTION_NAMES = ("track", "tilt", "onoff")
"""A 2D jet's action outputs, for per-output logs (other action sizes log by index)."""


def episode_seeds(seed: int, iteration: int, n: int) -> list[int]:
    """The training episodes of an iteration: a pure function of (seed, iteration), so a resumed
    run samples the same episodes as an uninterrupted one."""
    state = np.random.SeedSequence([seed, iteration]).generate_state(n, dtype=np.uint32)
    return [TRAIN_SEED_OFFSET + int(s >> 1) for s in state]


def controller(policy: Policy, mode: str, seed: int) -> Callable[[dict], np.ndarray]:
    """``act(obs) -> (B, A)`` of a policy acting in ``mode`` on episodes from ``seed``: the sampled
    policy, its noise stream seeded from the episodes' first seed (every evaluation of the same
    episodes draws the same noise: training's, ``fluidrl play``'s, a sweep's), or the mean action."""
    if mode == "sampled":
        noise = torch.Generator().manual_seed(EVAL_NOISE_SEED + seed)
        return lambda o: policy.act(o, deterministic=False, generator=noise)
    return lambda o: policy.act(o, deterministic=True)


def policy_meta(policy_cfg: PolicyConfig, obs_shapes: dict, extra: dict) -> dict:
    return {"policy": asdict(policy_cfg), "obs_shapes": {k: list(v) for k, v in obs_shapes.items()}, **extra}


def policy_file(path: str | Path) -> Path:
    """The controller of a run directory: its ``best.pt`` (the best evaluation so far), else its
    ``policy.pt`` (the latest); or ``path`` itself where it is a policy file (``policies/policy_<k>.pt``)."""
    path = Path(path)
    if path.suffix == ".pt" and not path.is_dir():
        return path
    return path / "best.pt" if (path / "best.pt").is_file() else path / "policy.pt"


def policy_mode(meta: dict) -> str:
    """How a policy file's controller acts: ``sampled`` (Gaussian actions, as trained) or ``mean``
    (its mean action); a file from before modes were recorded was evaluated by its mean action."""
    return meta.get("mode", "mean")


def load_policy(run_dir: Path, expected: dict | None = None) -> tuple[Policy, dict]:
    """The trained policy of a run directory (``policy.pt``) or of a policy file, as data; refused
    in one line if it does not fit ``expected`` meta entries."""
    data = load(policy_file(run_dir), "controller")
    meta = data["meta"]
    if expected:
        check_meta(meta, expected, "controller")
    # the action's size is the weights' (one log-std per output): 3 for a jet, 5 for the shallow-water sources
    policy = Policy(PolicyConfig(**meta["policy"]), {k: tuple(v) for k, v in meta["obs_shapes"].items()},
                    action_dim=int(data["state_dict"]["log_std"].shape[0]), obs_clip=float(meta.get("obs_clip", 10.0)))
    policy.load_state_dict(data["state_dict"])
    policy.eval()
    return policy, meta


@dataclass
class Timer:
    """Wall time per named phase of an iteration, summed over its spans."""

    totals: dict[str, float]

    @contextmanager
    def __call__(self, name: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.totals[name] = self.totals.get(name, 0.0) + time.perf_counter() - t0


class Trainer:
    """Trains ``Policy`` on a vector env by Algorithm 1.

    Args:
        env: a gymnasium VectorEnv (SAME_STEP autoreset) with T = ``algo.trajectories`` members.
        policy_cfg, algo, train: the typed configs.
        output_dir: the run directory (``policy.pt``, ``trainer.pt``, ``metrics.csv``,
            ``learning_curve.png``, Rerun recordings).
        horizon: N, steps per trajectory and iteration.
        evaluate: the evaluation protocol (see :data:`Evaluator`); None skips evaluation.
        meta: entries saved with the policy and checked on resume (scene, grid, ...).
        logger: a ``fluidrl.log.rerun_log.RerunLogger`` or None.
        sample: ``sample(policy, N, seeds, generator, keep_fields=...) -> Rollout``, the T trajectories of an
            iteration; None: :func:`fluidrl.rl.rollout.collect` on ``env`` (local batched
            sampling); ``fluidrl.rl.distributed.RaySampler`` samples them on Ray workers.
    """

    def __init__(self, env, policy_cfg: PolicyConfig, algo: AlgoConfig, train: TrainConfig, output_dir: Path,
                 horizon: int, evaluate: Evaluator | None = None, meta: dict | None = None, logger=None,
                 field_writer=None, sample: Callable | None = None, task_metric: str = "return",
                 lower_is_better: bool = False):
        self.sample = sample
        self.task_metric, self.lower_is_better = task_metric, lower_is_better
        self.env, self.algo, self.train, self.out = env, algo, train, Path(output_dir)
        self.horizon, self.evaluate, self.logger, self.field_writer = horizon, evaluate, logger, field_writer
        torch.manual_seed(train.seed)
        space = env.single_observation_space
        self.obs_shapes = {k: tuple(space[k].shape) for k in space.spaces}
        self.policy = Policy(policy_cfg, self.obs_shapes, env.single_action_space.shape[0], obs_clip=algo.obs_clip)
        self.meta = policy_meta(policy_cfg, self.obs_shapes, {**(meta or {}), "obs_clip": algo.obs_clip,
                                                              "update_encoder": algo.update_encoder})
        self.generator = torch.Generator().manual_seed(train.seed)
        # foreach: one kernel per operation over all tensors (the networks are many small tensors)
        self.value_opt = torch.optim.Adam(self.policy.value.parameters(), lr=algo.value_lr, foreach=True)
        self.ae_opt = (torch.optim.Adam([*self.policy.autoencoder.parameters()], lr=algo.ae_lr, foreach=True)
                       if self.policy.uses_field else None)
        self.return_norm = RunningNorm((1,), center=False, clip=math.inf)
        self.delta = algo.delta
        self.iteration = 0
        self.history: list[dict[str, float]] = []
        self.ae_buffer: list[torch.Tensor] = []
        """The sampled fields of the ae_window - 1 iterations before this one (compressed, float32)."""
        self.best: dict | None = None
        """The best validation evaluation so far: iteration, mode, score (``best.pt`` holds its policy)."""
        self.test_result: dict | None = None
        """The kept controller's score on the test episodes (:meth:`test`), once the run has ended."""

    # ------------------------------------------------------------------------------------------
    # state
    # ------------------------------------------------------------------------------------------
    def state(self) -> dict:
        return {"meta": self.meta, "iteration": self.iteration, "delta": self.delta,
                "policy": self.policy.state_dict(), "value_opt": self.value_opt.state_dict(),
                "ae_opt": self.ae_opt.state_dict() if self.ae_opt else None,
                "return_norm": self.return_norm.state_dict(), "generator": self.generator.get_state(),
                "history": self.history, "ae_buffer": self.ae_buffer, "best": self.best, "test": self.test_result}

    def save(self) -> None:
        self.save_policy(self.out / "policy.pt")
        save_atomic(self.state(), self.out / "trainer.pt")

    def save_policy(self, path: Path) -> None:
        """The policy as it is now, as a policy file that acts as trained (sampled actions)."""
        save_atomic({"meta": {**self.meta, "mode": "sampled", "iteration": self.iteration},
                     "state_dict": self.policy.state_dict()}, path)

    def restore(self, run_dir: Path) -> None:
        """Continue from ``run_dir/trainer.pt``; refused in one line if it does not fit this config."""
        data = load(Path(run_dir) / "trainer.pt", "resume")
        check_meta(data["meta"], self.meta, "resume")
        self.policy.load_state_dict(data["policy"])
        self.value_opt.load_state_dict(data["value_opt"])
        if self.ae_opt is not None:
            self.ae_opt.load_state_dict(data["ae_opt"])
        self.return_norm.load_state_dict(data["return_norm"])
        self.generator.set_state(data["generator"])
        self.iteration, self.delta, self.history = int(data["iteration"]), float(data["delta"]), list(data["history"])
        self.ae_buffer = list(data.get("ae_buffer", []))
        self.best = data.get("best")
        self.test_result = data.get("test")

    # ------------------------------------------------------------------------------------------
    # Algorithm 1
    # ------------------------------------------------------------------------------------------
    def run(self, on_iteration: Callable[[dict], None] | None = None) -> list[dict[str, float]]:
        """Iterate to ``algo.iterations``, then score the kept controller on the test episodes
        (once: a resumed run that finished its iterations runs only the test it lacks)."""
        algo = self.algo
        while self.iteration < algo.iterations:
            row = self.iterate()
            if on_iteration is not None:
                on_iteration(row)
        if self.test_result is None and self.evaluate is not None and self.train.test_episodes > 0 and self.history:
            self.test()
        return self.history

    def test(self) -> dict:
        """Score the controller ``fluidrl play controller=<run>`` plays (``best.pt`` in its mode, else
        the last policy sampled) on the test episodes; its metrics join the last row of the history
        as ``test/<metric>`` (and ``metrics.csv``), the whole record is :attr:`test_result`."""
        kept = self.out / "best.pt"
        policy = copy.deepcopy(self.policy)
        if self.best is not None and kept.is_file():
            policy.load_state_dict(load(kept, "test")["state_dict"])
            source = {"file": "best.pt", "iteration": self.best["iteration"], "mode": self.best["mode"]}
        else:
            source = {"file": "policy.pt", "iteration": self.iteration, "mode": "sampled"}
        policy.eval()
        t0 = time.perf_counter()
        summary = self.evaluate(controller(policy, source["mode"], self.train.test_seed), source["iteration"],
                                source["mode"], "test")
        row = self.history[-1]
        for k, (mean, lo, hi) in summary.items():
            row[f"test/{k}"], row[f"test/{k}_low"], row[f"test/{k}_high"] = mean, lo, hi
        row["time/test"] = time.perf_counter() - t0
        self.test_result = {**source, "episodes": self.train.test_episodes, "seed": self.train.test_seed,
                            "metrics": {k: list(v) for k, v in summary.items()}}
        self.save()
        self.write_logs(row)
        return self.test_result


    def iterate(self) -> dict[str, float]:
        algo, policy = self.algo, self.policy
        timer = Timer({})
        i = self.iteration
        T = self.env.num_envs

        # line 3: T trajectories of N steps from this iteration's seeds
        with timer("time/sample"):
            seeds = episode_seeds(self.train.seed, i, T)
            keep = self.field_writer is not None
            ro = (self.sample(policy, self.horizon, seeds, self.generator, keep_fields=keep) if self.sample is not None
                  else collect(self.env, policy, self.horizon, seeds, self.generator, keep_fields=keep))
        if self.sample is None:
            # the local rollout's time, split: inside the environment (simulation, rewards,
            # observations) and the policy's; remote sampling keeps one figure
            timer.totals["time/simulate"] = ro.env_seconds
            timer.totals["time/policy"] = timer.totals.pop("time/sample") - ro.env_seconds
        with timer("time/log"):
            if self.field_writer is not None:
                self.field_writer.append(ro.fields.reshape(-1, *self.obs_shapes["field"]))
        with timer("time/update_normalizers"):
            # the observations as the networks read them (the field pooled), flat over the batch
            obs = {k: torch.from_numpy(v.reshape(-1, *v.shape[2:])) for k, v in ro.obs.items()}
            policy.feature_norm.update(obs["features"])
            if policy.uses_field:
                policy.field_norm.update(obs["field"])
            rewards = self._scaled_rewards(ro)
            adv = gae(rewards, ro.values, ro.next_values, ro.terminated, ro.ended, algo.gamma, algo.gae_lambda)
            returns = torch.from_numpy((adv + ro.values).reshape(-1)).float()
            adv_t = torch.from_numpy(adv.reshape(-1)).float()
            if algo.normalize_advantage:
                adv_t = (adv_t - adv_t.mean()) / (adv_t.std() + 1e-8)
            batch = TrpoBatch(torch.from_numpy(ro.actions.reshape(-1, ro.actions.shape[-1])), adv_t,
                              torch.from_numpy(ro.mean.reshape(-1, ro.mean.shape[-1])),
                              torch.from_numpy(ro.log_std.reshape(-1, ro.log_std.shape[-1])))
            n = batch.actions.shape[0]
            # the drift is measured on a fixed subsample: the sampling distribution against the policy now
            probe = torch.randperm(n, generator=self.generator)[:min(n, 2048)]

        # line 5: the autoencoder on Eq. 3 (Adam), on the sampled fields of the last ae_window
        # iterations, its encoder step scaled back where it moves the policy beyond max_drift
        with timer("time/autoencoder"):
            ae_loss, drift_free, scale = float("nan"), self._drift(obs, batch, probe), 1.0
            drift = drift_free
            if policy.uses_field:
                data = torch.cat([*self.ae_buffer, obs["field"]]) if self.ae_buffer else obs["field"]
                before = [p.detach().clone() for p in policy.encoder_parameters()]
                ae_loss = self.fit_autoencoder(data, algo.ae_warmup_steps if i == 0 else algo.ae_steps)
                drift_free = self._drift(obs, batch, probe)
                drift, scale = drift_free, 1.0
                if algo.max_drift > 0.0 and drift > algo.max_drift:
                    drift, scale = self._gate_encoder(before, obs, batch, probe)
                keep = algo.ae_window - 1
                self.ae_buffer = [*self.ae_buffer, obs["field"]][-keep:] if keep else []

        # lines 7-10: theta by TRPO under the KL bound (and, adaptive, the new bound)
        with timer("time/trpo"):
            params = policy.policy_parameters(algo.update_encoder)
            # with theta_E fixed, one encoder pass serves the step and the value fit after it
            latent = None if algo.update_encoder else self._latents(obs)
            if algo.update_encoder:
                def dist(index):
                    sub = obs if index is None else {k: v[index] for k, v in obs.items()}
                    return policy.head(policy.latent_of_compressed(sub))
            else:
                def dist(index):
                    return policy.head(latent if index is None else latent[index])
            holdout = None
            if algo.adaptive_kl:
                # rho is measured on trajectories the step is not fitted on
                held = torch.zeros(T, dtype=torch.bool)
                held[torch.randperm(T, generator=self.generator)[:max(1, round(algo.holdout * T))]] = True
                holdout = held.repeat(ro.rewards.shape[0])   # time-major: sample t * T + b is member b
            fit = torch.arange(n) if holdout is None else torch.nonzero(~holdout).flatten()
            m = max(1, int(round(algo.fisher_subsample * len(fit))))
            fisher_index = fit[torch.randperm(len(fit), generator=self.generator)[:m]]
            st = trpo_step(dist, params, batch, self.delta, TrpoSettings.of(algo), fisher_index=fisher_index,
                           holdout=holdout)
            self.delta = st.next_delta
            if not (math.isfinite(st.kl_before) and all(bool(torch.isfinite(p).all()) for p in params)):
                raise TrainingDiverged(f"iteration {i + 1}: the KL of the policy to the sampling one is {st.kl_before} "
                                       "or a parameter is not finite; the last finite state is in trainer.pt")

        # the value network on the returns (its own Adam; the encoder is detached in it)
        with timer("time/value"):
            values = torch.from_numpy(ro.values.reshape(-1)).float()
            explained = 1.0 - float(torch.var(returns - values) / (torch.var(returns) + 1e-12))
            value_loss = self.fit_value(self._latents(obs) if latent is None else latent, returns)

        self.iteration = i + 1
        self.test_result = None   # a test scored the controller kept before this iteration
        row: dict[str, float] = {"iteration": float(self.iteration), "samples": float(self.iteration * ro.size)}
        eps = ro.episodes
        row["rollout/return"] = float(np.mean([e["return"] for e in eps])) if eps else float("nan")
        row["rollout/episodes"] = float(len(eps))
        row["rollout/reward_per_step"] = float(ro.rewards.mean())
        for key in sorted({k for e in eps for k in e} - {"return"}):
            row[f"rollout/{key}"] = float(np.mean([e[key] for e in eps if key in e]))
        for name, v in ro.terms.items():
            row[f"reward/{name}"] = float(v.sum(0).mean())
        row.update({"train/kl": st.kl, "train/kl_before_step": st.kl_before, "train/delta": st.delta,
                    "train/next_delta": st.next_delta, "train/accepted": float(st.accepted),
                    "train/backtracks": float(st.backtracks), "train/rho": st.rho,
                    "train/surrogate_gain": st.surrogate_after - st.surrogate_before,
                    "train/predicted_gain": st.predicted_improvement, "train/entropy": st.entropy,
                    "train/step_norm": st.step_norm, "train/value_loss": value_loss,
                    "train/explained_variance": explained, "train/autoencoder_loss": ae_loss,
                    "train/drift": drift, "train/drift_ungated": drift_free, "train/encoder_step_scale": scale,
                    "train/return_scale": float(self._return_std())})
        A = ro.actions.shape[-1]
        names = ACTION_NAMES if A == len(ACTION_NAMES) else tuple(str(k) for k in range(A))
        stds = policy.log_std.detach().exp()
        for k, name in enumerate(names):
            row[f"train/std_{name}"] = float(stds[k])
            row[f"train/mean_{name}"] = float(ro.mean[..., k].mean())
        if A == len(ACTION_NAMES):   # a 2D jet fires where its on/off output is positive
            row["rollout/jet_on"] = float((np.clip(ro.actions[..., 2], -1.0, 1.0) > 0.0).mean())

        if self.evaluate is not None and (self.iteration % self.train.eval_every == 0 or self.iteration == algo.iterations):
            with timer("time/eval"):
                self._evaluate(row)
        row.update(timer.totals)
        with timer("time/checkpoint"):
            self.history.append(row)
            self.save()
            self.write_logs(row)
        row["time/checkpoint"] = timer.totals["time/checkpoint"]
        return row

    def _evaluate(self, row: dict) -> None:
        """Both evaluated controllers into ``row``; ``best.pt`` where one beats the best so far on
        the task metric (the rule ``fluidrl play controller=<run>`` follows: it plays ``best.pt`` in
        the mode it was evaluated in)."""
        for mode, group in EVAL_MODES.items():
            act = controller(self.policy, mode, self.train.eval_seed)
            summary = self.evaluate(act, self.iteration, mode, "validation")
            for k, (mean, lo, hi) in summary.items():
                row[f"{group}/{k}"], row[f"{group}/{k}_low"], row[f"{group}/{k}_high"] = mean, lo, hi
            score = row.get(f"{group}/{self.task_metric}")
            if score is None or not math.isfinite(score):
                continue
            better = self.best is None or (score < self.best["score"] if self.lower_is_better else score > self.best["score"])
            if better:
                self.best = {"iteration": self.iteration, "mode": mode, "score": float(score), "metric": self.task_metric}
                save_atomic({"meta": {**self.meta, **self.best}, "state_dict": self.policy.state_dict()}, self.out / "best.pt")
        if self.best is not None:
            row["best/iteration"], row["best/score"] = float(self.best["iteration"]), self.best["score"]
            row["best/sampled"] = float(self.best["mode"] == "sampled")

    @torch.no_grad()
    def _drift(self, obs: dict[str, torch.Tensor], batch: TrpoBatch, probe: torch.Tensor) -> float:
        """KL(the sampling distribution || the policy now), mean over the probe samples."""
        mean, log_std = self.policy.head(self.policy.latent_of_compressed({k: v[probe] for k, v in obs.items()}))
        return float(gaussian_kl(batch.old_mean[probe], batch.old_log_std[probe], mean, log_std).mean())

    def _gate_encoder(self, before: list[torch.Tensor], obs, batch: TrpoBatch, probe: torch.Tensor) -> tuple[float, float]:
        """Scale the encoder's step back (bisection on the step's share) until the drift is within
        max_drift; returns (drift, share kept). The normalisers' share of the drift stays."""
        params = self.policy.encoder_parameters()
        after = [p.detach().clone() for p in params]

        def place(share: float) -> float:
            with torch.no_grad():
                for p, b, a in zip(params, before, after, strict=True):
                    p.copy_(b + share * (a - b))
            return self._drift(obs, batch, probe)

        lo, hi = 0.0, 1.0
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            if place(mid) <= self.algo.max_drift:
                lo = mid
            else:
                hi = mid
        return place(lo), lo

    # ------------------------------------------------------------------------------------------
    # pieces
    # ------------------------------------------------------------------------------------------
    def _return_std(self) -> float:
        return float(torch.sqrt(self.return_norm.var + 1e-8)[0])

    def _scaled_rewards(self, ro: Rollout) -> np.ndarray:
        """Rewards divided by the running std of the discounted return (updated with this batch)."""
        if not self.algo.reward_scale:
            return ro.rewards
        ret = np.zeros(ro.rewards.shape[1])
        returns = np.empty_like(ro.rewards)
        for t in range(ro.rewards.shape[0]):
            ret = ret * self.algo.gamma + ro.rewards[t]
            returns[t] = ret
            ret = ret * (1.0 - ro.ended[t])
        self.return_norm.update(torch.from_numpy(returns.reshape(-1, 1)))
        return ro.rewards / self._return_std()

    def _latents(self, obs: dict[str, torch.Tensor], chunk: int = 4096) -> torch.Tensor:
        """s-bar of compressed observations, without gradients."""
        n = obs["features"].shape[0]
        with torch.no_grad():
            return torch.cat([self.policy.latent_of_compressed({k: v[s:s + chunk] for k, v in obs.items()})
                              for s in range(0, n, chunk)])

    def fit_autoencoder(self, fields: torch.Tensor, steps: int) -> float:
        """Adam on Eq. 3 over minibatches of ``fields`` (compressed, normalised here); the last loss."""
        policy, algo = self.policy, self.algo
        loss = torch.tensor(float("nan"))
        n = fields.shape[0]
        for _ in range(steps):
            idx = torch.randint(n, (min(algo.ae_batch, n),), generator=self.generator)
            loss = policy.autoencoder.loss(policy.normalized_field(fields[idx]))
            self.ae_opt.zero_grad()
            loss.backward()
            self.ae_opt.step()
        return float(loss.detach())

    def fit_value(self, latent: torch.Tensor, returns: torch.Tensor) -> float:
        """The value network on the returns by Adam over minibatches of the latents (B, n_in); the
        mean squared error over the fit's minibatches."""
        algo = self.algo
        n = latent.shape[0]
        total, count = 0.0, 0
        for _ in range(algo.value_epochs):
            perm = torch.randperm(n, generator=self.generator)
            for s in range(0, n, algo.value_minibatch):
                idx = perm[s:s + algo.value_minibatch]
                loss = ((self.policy.value_of_latent(latent[idx]) - returns[idx]) ** 2).mean()
                self.value_opt.zero_grad()
                loss.backward()
                self.value_opt.step()
                total, count = total + float(loss.detach()) * len(idx), count + len(idx)
        return total / count if count else float("nan")

    def pretrain_autoencoder(self, fields: np.ndarray, steps: int, chunk: int = 4096) -> float:
        """Eq. 3 on raw fields (N, 2, ny, nx) of a file before training."""
        with torch.no_grad():
            f = torch.cat([self.policy.autoencoder.compress(torch.from_numpy(np.asarray(fields[s:s + chunk], np.float32)))
                           for s in range(0, len(fields), chunk)])
        self.policy.field_norm.update(f)   # the field normaliser learns from the file first
        return self.fit_autoencoder(f, steps)

    # ------------------------------------------------------------------------------------------
    # logs
    # ------------------------------------------------------------------------------------------
    def write_logs(self, row: dict[str, float]) -> None:
        if self.logger is not None:
            self.logger.set_step(int(row["iteration"]))
            for k, v in row.items():
                if k not in ("iteration",) and np.isfinite(v):
                    self.logger.scalar(k, v)
        keys: list[str] = []
        for r in self.history:
            keys += [k for k in r if k not in keys]
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys, restval="")
        w.writeheader()
        for r in self.history:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
        write_text_atomic(self.out / "metrics.csv", buf.getvalue())

