"""Trust region policy optimisation (Schulman et al. 2015, https://arxiv.org/abs/1502.05477) with
the paper's adaptive trust region (Algorithm 1 lines 7-10).

One update, :func:`trpo_step`, reads top to bottom: policy gradient of the surrogate of Eq. 4,
conjugate gradient on Fisher-vector products, the step sqrt(2 delta / s^T F s), a backtracking
line search that accepts only an improving step inside the KL bound, and, with the adaptive rule,
the new delta from the ratio of actual to predicted improvement (Nocedal & Wright 2006, Algorithm
4.1) measured on held-out samples: on the samples the step was fitted on, that ratio is ~1 for any
small step and the rule only ever grows delta. Its math lives in the small pure helpers above it,
each tested against a closed form.

The surrogate and the KL are taken against the distribution that sampled the data (its means and
log-stds are stored at sampling time), not against the current parameters: between sampling and
this step the autoencoder update (Algorithm 1 line 5) and the normalisers have moved theta_E.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
import torch

# ------------------------------------------------------------------------------------------------
# pure helpers
# ------------------------------------------------------------------------------------------------


def gae(rewards: np.ndarray, values: np.ndarray, next_values: np.ndarray, terminated: np.ndarray, ended: np.ndarray,
        gamma: float, lam: float) -> np.ndarray:
    """Generalised advantage estimates (Schulman et al. 2016), time-major arrays (N, T).

    Args:
        rewards: r_t.
        values: V(s_t).
        next_values: V of the state reached by step t: the true next state, also when the episode
            was truncated there (its final observation, not the autoreset one); the last row is the
            bootstrap after the rollout's last step.
        terminated: 1 where the task ended at step t (no value beyond it).
        ended: 1 where the episode ended at step t (terminated or truncated): no advantage flows
            back across it.

    Returns:
        (N, T) advantages A_t; the returns are A_t + V(s_t).
    """
    n = rewards.shape[0]
    adv = np.zeros_like(rewards, dtype=np.float64)
    last = np.zeros(rewards.shape[1:], dtype=np.float64)
    for t in reversed(range(n)):
        delta = rewards[t] + gamma * (1.0 - terminated[t]) * next_values[t] - values[t]
        last = delta + gamma * lam * (1.0 - ended[t]) * last
        adv[t] = last
    return adv


def gaussian_kl(mean0: torch.Tensor, log_std0: torch.Tensor, mean1: torch.Tensor, log_std1: torch.Tensor) -> torch.Tensor:
    """KL(N0 || N1) of diagonal Gaussians, summed over the action axis: (B,)."""
    var0, var1 = torch.exp(2 * log_std0), torch.exp(2 * log_std1)
    return (log_std1 - log_std0 + (var0 + (mean0 - mean1) ** 2) / (2 * var1) - 0.5).sum(-1)


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log N(a; mean, exp(log_std)^2), summed over the action axis: (B,)."""
    z = (actions - mean) * torch.exp(-log_std)
    return (-0.5 * z * z - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    return (log_std + 0.5 * math.log(2 * math.pi * math.e)).sum(-1)


def conjugate_gradient(matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int,
                       tol: float = 1e-10) -> torch.Tensor:
    """Solve A x = b for symmetric positive definite A given as ``matvec``, from x = 0; stops after
    ``iters`` iterations or when the squared residual norm is at most ``tol``."""
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = r @ r
    for _ in range(iters):
        if rr <= tol:
            break
        Ap = matvec(p)
        alpha = rr / (p @ Ap)
        x += alpha * p
        r -= alpha * Ap
        rr_new = r @ r
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def flat_grad(y: torch.Tensor, params: list[torch.Tensor], create_graph: bool = False,
              retain_graph: bool = False) -> torch.Tensor:
    grads = torch.autograd.grad(y, params, create_graph=create_graph, retain_graph=create_graph or retain_graph,
                                allow_unused=True)
    return torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1) for g, p in zip(grads, params, strict=True)])


def flat_params(params: list[torch.Tensor]) -> torch.Tensor:
    return torch.cat([p.detach().reshape(-1) for p in params])


def set_flat_params(params: list[torch.Tensor], flat: torch.Tensor) -> None:
    i = 0
    with torch.no_grad():
        for p in params:
            n = p.numel()
            p.copy_(flat[i:i + n].view_as(p))
            i += n


def fisher_vector_product(dist: Callable[[], tuple[torch.Tensor, torch.Tensor]], params: list[torch.Tensor],
                          v: torch.Tensor, damping: float) -> torch.Tensor:
    """(F + damping I) v, F the Fisher matrix of the Gaussian policy at the current parameters.

    F is the Hessian of KL(pi_current (fixed) || pi_theta) at theta = current: the analytic
    Gauss-Newton form J^T M J with M = diag(1 / sigma^2) for the mean and 2 for the log-std,
    obtained by double back-propagation of the KL.
    """
    mean, log_std = dist()
    kl = gaussian_kl(mean.detach(), log_std.detach(), mean, log_std).mean()
    g = flat_grad(kl, params, create_graph=True)
    return flat_grad(g @ v, params) + damping * v


def trust_region_update(delta: float, rho: float, at_boundary: bool, shrink: float = 0.25, grow: float = 2.0,
                        delta_min: float = 0.0, delta_max: float = math.inf) -> float:
    """Nocedal & Wright Algorithm 4.1 on the KL bound.

    The trust region's radius in the Fisher metric is r = sqrt(2 delta). Where the ratio rho of the
    actual to the predicted improvement is below 1/4 the radius shrinks by ``shrink``; above 3/4
    with the step on the boundary it grows by ``grow``; otherwise it stays. delta = r^2 / 2,
    clipped to [delta_min, delta_max].
    """
    r = math.sqrt(2.0 * delta)
    if rho < 0.25:
        r *= shrink
    elif rho > 0.75 and at_boundary:
        r *= grow
    return float(min(max(0.5 * r * r, delta_min), delta_max))


# ------------------------------------------------------------------------------------------------
# the update
# ------------------------------------------------------------------------------------------------


@dataclass
class TrpoBatch:
    """What the step needs, flat over the batch (B = T x N samples)."""

    actions: torch.Tensor
    """(B, A) the unclipped Gaussian samples."""
    advantages: torch.Tensor
    """(B,)"""
    old_mean: torch.Tensor
    """(B, A) the sampling distribution's mean."""
    old_log_std: torch.Tensor
    """(B, A)"""


@dataclass(frozen=True)
class TrpoSettings:
    """The step's numerics, named as in :class:`~fluidrl.rl.config.AlgoConfig` (:meth:`of` takes them from it)."""

    cg_iters: int
    """Conjugate-gradient iterations for the search direction F^-1 g."""
    cg_damping: float
    """lambda of the damped Fisher-vector products (F + lambda I) v."""
    line_search_steps: int
    """Backtracking steps at the most before the step is rejected."""
    line_search_shrink: float
    """The share of the step each backtrack keeps."""
    adaptive_kl: bool
    """Adapt delta by rho (:func:`trust_region_update`); false keeps it."""
    delta_min: float
    delta_max: float
    """The adapted delta's bounds."""

    @classmethod
    def of(cls, algo) -> TrpoSettings:
        """The settings of an ``AlgoConfig`` (or anything with these fields)."""
        return cls(**{f.name: getattr(algo, f.name) for f in fields(cls)})


@dataclass
class TrpoStats:
    surrogate_before: float
    surrogate_after: float
    predicted_improvement: float
    kl: float
    """KL(policy at the update's start || accepted parameters), mean over the batch: the trust region's measure."""
    kl_before: float
    """KL(sampling || policy at the update's start): what the autoencoder and normalisers moved since sampling."""
    accepted: bool
    backtracks: int
    delta: float
    """delta used by this step."""
    next_delta: float
    rho: float
    step_norm: float
    entropy: float


def trpo_step(dist: Callable[[torch.Tensor | None], tuple[torch.Tensor, torch.Tensor]], params: list[torch.Tensor],
              batch: TrpoBatch, delta: float, settings: TrpoSettings, *, fisher_index: torch.Tensor,
              holdout: torch.Tensor | None = None) -> TrpoStats:
    """One TRPO update of ``params`` in place.

    Args:
        dist: ``dist(index)`` -> (mean, log_std) of the current parameters on the samples
            ``index`` (None: all), with gradients.
        params: theta, the parameters updated.
        batch: samples, advantages and the sampling distribution.
        delta: the KL bound of this step.
        settings: conjugate gradient, line search and the trust region's adaptation.
        fisher_index: the samples on which Fisher-vector products are taken.
        holdout: (B,) bool, samples the step is not fitted on (its gradient and line search use
            the others); the adaptive rule's rho is measured on them. None: fit on all, and rho
            is the fitted surrogate's own gain over its linear prediction.
    """
    a, adv = batch.actions, batch.advantages
    old_logp = gaussian_log_prob(a, batch.old_mean, batch.old_log_std)
    fit = None if holdout is None else torch.nonzero(~holdout).flatten()
    held = None if holdout is None else torch.nonzero(holdout).flatten()
    # The surrogate's importance ratios are taken against the sampling distribution (the data's),
    # the trust region around the policy as the update finds it: the autoencoder and the
    # normalisers have moved it since sampling, and a region centred on the sampling distribution
    # could exclude the starting point itself, after which no step is ever accepted.
    with torch.no_grad():
        start_mean, start_log_std = (t.detach().clone() for t in dist(None))
        kl_before = float(gaussian_kl(batch.old_mean, batch.old_log_std, start_mean, start_log_std).mean())

    def surrogate(mean, log_std, index):
        if index is None:
            return (torch.exp(gaussian_log_prob(a, mean, log_std) - old_logp) * adv).mean()
        ratio = torch.exp(gaussian_log_prob(a[index], mean[index], log_std[index]) - old_logp[index])
        return (ratio * adv[index]).mean()

    def evaluate(with_grad: bool):
        """(fitted surrogate, KL to the start over all samples, held-out surrogate or None)."""
        with torch.set_grad_enabled(with_grad):
            mean, log_std = dist(None)
            kl = gaussian_kl(start_mean, start_log_std, mean, log_std).mean()
            return surrogate(mean, log_std, fit), kl, None if held is None else surrogate(mean, log_std, held)

    # 1. policy gradient of the surrogate (Eq. 4) at the current parameters
    surr0, kl0, hold0 = evaluate(True)
    g = flat_grad(surr0, params, retain_graph=hold0 is not None)
    # the held-out surrogate's gradient gives the step's linear prediction there
    g_hold = None if hold0 is None else flat_grad(hold0, params)
    surr0, kl0 = float(surr0.detach()), float(kl0.detach())
    hold0 = None if hold0 is None else float(hold0.detach())
    with torch.no_grad():
        entropy = float(gaussian_entropy(dist(fisher_index[:1])[1]).mean())

    # 2. search direction s = F^-1 g by conjugate gradient on Fisher-vector products
    def fvp(v: torch.Tensor) -> torch.Tensor:
        return fisher_vector_product(lambda: dist(fisher_index), params, v, settings.cg_damping)

    s = conjugate_gradient(fvp, g, settings.cg_iters)
    sFs = float(s @ fvp(s))
    theta0 = flat_params(params)
    if not np.isfinite(sFs) or sFs <= 0.0 or not torch.isfinite(g).all():
        return TrpoStats(surr0, surr0, 0.0, kl0, kl_before, False, 0, delta, delta, 0.0, 0.0, entropy)

    # 3. the largest step inside the trust region, then backtracking under the KL bound
    step = math.sqrt(2.0 * delta / sFs) * s
    predicted = float(g @ step)
    accepted, backtracks, surr, kl, hold = False, 0, surr0, kl0, hold0
    frac = 1.0
    for backtracks in range(settings.line_search_steps):
        set_flat_params(params, theta0 + frac * step)
        surr_t, kl_t, hold_t = evaluate(False)
        surr_t, kl_t = float(surr_t), float(kl_t)
        if np.isfinite(surr_t) and np.isfinite(kl_t) and kl_t <= delta and surr_t > surr0:
            accepted, surr, kl, hold = True, surr_t, kl_t, None if hold_t is None else float(hold_t)
            break
        frac *= settings.line_search_shrink
    if not accepted:
        set_flat_params(params, theta0)

    # 4. adapt delta (Algorithm 1 lines 9-10): actual against predicted improvement, on the
    # held-out samples where there are any
    if held is None:
        actual, linear = surr - surr0, frac * predicted
    else:
        actual, linear = (hold - hold0) if accepted else 0.0, frac * float(g_hold @ step)
    rho = actual / linear if (accepted and linear > 0.0) else 0.0
    next_delta = delta
    if settings.adaptive_kl:
        next_delta = trust_region_update(delta, rho, at_boundary=accepted and backtracks == 0,
                                         delta_min=settings.delta_min, delta_max=settings.delta_max)
    return TrpoStats(surr0, surr, predicted * (frac if accepted else 0.0), kl, kl_before, accepted, backtracks, delta,
                     next_delta, float(rho), float(frac * step.norm()) if accepted else 0.0, entropy)
