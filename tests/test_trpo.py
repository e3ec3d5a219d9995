"""TRPO's math against closed forms (sb3-contrib's and Schulman et al.'s definitions)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from fluidrl.rl.trpo import (
    TrpoBatch,
    TrpoSettings,
    conjugate_gradient,
    fisher_vector_product,
    gae,
    gaussian_kl,
    gaussian_log_prob,
    trpo_step,
    trust_region_update,
)


def test_conjugate_gradient_solves_a_known_spd_system() -> None:
    g = torch.Generator().manual_seed(0)
    m = torch.randn(12, 12, generator=g, dtype=torch.float64)
    a = m @ m.T + 12 * torch.eye(12, dtype=torch.float64)
    x = torch.randn(12, generator=g, dtype=torch.float64)
    got = conjugate_gradient(lambda v: a @ v, a @ x, iters=12, tol=1e-24)   # exact in n steps for n unknowns
    torch.testing.assert_close(got, x, rtol=1e-8, atol=1e-8)
    # the default stop (||r||^2 <= 1e-10) bounds the error by ||r|| / lambda_min(A) <= 1e-5 / 12
    early = conjugate_gradient(lambda v: a @ v, a @ x, iters=12)
    assert float((early - x).norm()) <= 1e-5 / 12


def test_gaussian_kl_matches_the_closed_form() -> None:
    # KL(N(0, 1) || N(1, 2^2)) = log 2 + (1 + 1) / 8 - 1/2 per axis
    mean0, ls0 = torch.zeros(1, 2), torch.zeros(1, 2)
    mean1, ls1 = torch.ones(1, 2), torch.full((1, 2), math.log(2.0))
    want = 2 * (math.log(2.0) + 2.0 / 8.0 - 0.5)
    assert float(gaussian_kl(mean0, ls0, mean1, ls1)) == pytest.approx(want, rel=1e-6)
    assert float(gaussian_kl(mean1, ls1, mean1, ls1)) == 0.0
    x = torch.tensor([[0.3, -1.2]])
    want_lp = sum(-0.5 * v * v - 0.5 * math.log(2 * math.pi) for v in (0.3, -1.2))
    assert float(gaussian_log_prob(x, torch.zeros(1, 2), torch.zeros(1, 2))) == pytest.approx(want_lp, rel=1e-6)


_X = torch.randn(7, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(7))


def _tiny_mean(flat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """A 3-5-2 tanh network and a log-std, all parameters in one flat vector (47 entries)."""
    w1, b1, w2, b2, ls = torch.split(flat, [15, 5, 10, 2, 2])
    mean = torch.tanh(_X @ w1.view(5, 3).T + b1) @ w2.view(2, 5).T + b2
    return mean, ls.expand_as(mean)


def _tiny_policy(seed: int = 0):
    flat = torch.nn.Parameter(0.5 * torch.randn(34, dtype=torch.float64, generator=torch.Generator().manual_seed(seed)))

    def dist(index=None):
        mean, ls = _tiny_mean(flat)
        return (mean, ls) if index is None else (mean[index], ls[index])

    return [flat], dist


def test_fisher_vector_product_equals_the_hessian_of_the_kl() -> None:
    params, dist = _tiny_policy()
    theta0 = params[0].detach().clone()
    with torch.no_grad():
        mean0, ls0 = (t.clone() for t in dist())

    def kl_of(flat: torch.Tensor) -> torch.Tensor:
        mean, ls = _tiny_mean(flat)
        return gaussian_kl(mean0, ls0, mean, ls).mean()

    hess = torch.autograd.functional.hessian(kl_of, theta0)
    v = torch.randn(theta0.numel(), dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(fisher_vector_product(dist, params, v, damping=0.0), hess @ v, rtol=1e-6, atol=1e-9)
    torch.testing.assert_close(fisher_vector_product(dist, params, v, damping=0.1), hess @ v + 0.1 * v, rtol=1e-6, atol=1e-9)


def test_gae_matches_a_hand_computation_with_truncation_and_termination() -> None:
    gamma, lam = 0.9, 0.8
    # two members over 3 steps: member 0 truncated at step 1 (its final state's value is 5), then a
    # new episode; member 1 terminated at step 1 (no value beyond), then a new episode.
    r = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    v = np.array([[0.5, 1.0], [1.5, 2.0], [2.5, 3.0]])
    nv = np.array([[1.5, 2.0], [5.0, 99.0], [7.0, 8.0]])   # next-state values; 99 must be ignored
    term = np.array([[0, 0], [0, 1], [0, 0]], dtype=float)
    ended = np.array([[0, 0], [1, 1], [0, 0]], dtype=float)
    adv = gae(r, v, nv, term, ended, gamma, lam)
    d = lambda rr, nvv, vv: rr + gamma * nvv - vv  # noqa: E731
    a2 = np.array([d(5.0, 7.0, 2.5), d(6.0, 8.0, 3.0)])
    a1 = np.array([d(3.0, 5.0, 1.5), 4.0 - 2.0])            # no flow back across the end
    a0 = np.array([d(1.0, 1.5, 0.5) + gamma * lam * a1[0], d(2.0, 2.0, 1.0) + gamma * lam * a1[1]])
    np.testing.assert_allclose(adv, np.stack([a0, a1, a2]), rtol=1e-12)


def _cubic_problem(delta_steps: int):
    """A policy whose mean is theta + 100 theta^3: the quadratic model at theta = 0 sees only the
    linear part, so the full TRPO step breaks the KL bound by far."""
    theta = torch.nn.Parameter(torch.zeros(1, dtype=torch.float64))
    n = 64
    actions = torch.full((n, 1), 1.0, dtype=torch.float64)
    old_mean = torch.zeros(n, 1, dtype=torch.float64)
    old_ls = torch.zeros(n, 1, dtype=torch.float64)
    batch = TrpoBatch(actions, torch.ones(n, dtype=torch.float64), old_mean, old_ls)

    def dist(index=None):
        m = (theta + 100 * theta**3).expand(n, 1)
        return m, old_ls
    return theta, dist, batch


def test_line_search_rejects_a_step_that_breaks_the_kl_bound() -> None:
    theta, dist, batch = _cubic_problem(1)
    st = trpo_step(dist, [theta], batch, 0.01, TrpoSettings(cg_iters=5, cg_damping=0.0, line_search_steps=1,
                   line_search_shrink=0.5, adaptive_kl=True, delta_min=1e-4, delta_max=1.0), fisher_index=torch.arange(64))
    assert not st.accepted and float(theta.detach()) == 0.0  # old parameters kept
    assert st.next_delta < 0.01                               # and the trust region shrinks
    theta, dist, batch = _cubic_problem(20)
    st = trpo_step(dist, [theta], batch, 0.01, TrpoSettings(cg_iters=5, cg_damping=0.0, line_search_steps=20,
                   line_search_shrink=0.5, adaptive_kl=False, delta_min=1e-4, delta_max=1.0), fisher_index=torch.arange(64))
    assert st.accepted and st.backtracks > 0 and st.kl <= 0.01 and float(theta.detach()) > 0.0
    mean = float((theta + 100 * theta**3).detach())
    assert st.kl == pytest.approx(0.5 * mean**2, rel=1e-9)   # KL of unit Gaussians is half the squared shift


def test_surrogate_is_taken_against_the_sampling_distribution_and_the_kl_from_the_update_start() -> None:
    params, dist = _tiny_policy(1)
    g = torch.Generator().manual_seed(3)
    with torch.no_grad():
        mean_s, ls_s = (t.clone() for t in dist())
        actions = mean_s + ls_s.exp() * torch.randn(mean_s.shape, generator=g, dtype=torch.float64)
        params[0][:15].add_(0.3)            # what an autoencoder step does to theta_E after sampling
        mean_c, ls_c = (t.clone() for t in dist())
    adv = torch.linspace(-1, 1, 7, dtype=torch.float64)
    batch = TrpoBatch(actions, adv, mean_s, ls_s)
    drift = float(gaussian_kl(mean_s, ls_s, mean_c, ls_c).mean())
    delta = drift / 4                       # the sampling distribution lies outside the trust region
    st = trpo_step(dist, params, batch, delta, TrpoSettings(cg_iters=10, cg_damping=0.1, line_search_steps=10,
                   line_search_shrink=0.8, adaptive_kl=False, delta_min=1e-4, delta_max=1.0), fisher_index=torch.arange(7))
    ratio = torch.exp(gaussian_log_prob(actions, mean_c, ls_c) - gaussian_log_prob(actions, mean_s, ls_s))
    assert drift > 1e-3 and st.kl_before == pytest.approx(drift, rel=1e-9)
    assert st.surrogate_before == pytest.approx(float((ratio * adv).mean()), rel=1e-9)
    assert st.surrogate_before != pytest.approx(float(adv.mean()), abs=1e-6)   # not the current policy's ratio of 1
    # a region around the sampling distribution would exclude the start itself and accept nothing;
    # around the start, the step is taken and its KL from the start is within the bound
    with torch.no_grad():
        mean_n, ls_n = dist()
    assert st.accepted and st.surrogate_after > st.surrogate_before
    assert st.kl == pytest.approx(float(gaussian_kl(mean_c, ls_c, mean_n, ls_n).mean()), rel=1e-9)
    assert 0.0 < st.kl <= delta


def test_trust_region_follows_nocedal_wright() -> None:
    d = 0.02   # radius r = 0.2
    assert trust_region_update(d, 0.1, True) == pytest.approx(0.5 * (0.2 * 0.25) ** 2)
    assert trust_region_update(d, 0.9, True) == pytest.approx(0.5 * (0.2 * 2.0) ** 2)
    assert trust_region_update(d, 0.9, False) == pytest.approx(d)
    assert trust_region_update(d, 0.5, True) == pytest.approx(d)
    assert trust_region_update(d, 0.9, True, delta_max=0.05) == 0.05
    assert trust_region_update(d, -1.0, False, delta_min=0.01) == 0.01


def _shift_problem(adv_held: float):
    """A unit Gaussian whose mean is theta for every sample, actions 1: the surrogate at theta is
    mean(A exp(theta - theta^2 / 2)), the KL 0.5 theta^2. Samples 4-7 are held out."""
    theta = torch.nn.Parameter(torch.zeros(1, dtype=torch.float64))
    n = 8
    ls = torch.zeros(n, 1, dtype=torch.float64)
    adv = torch.tensor([1.0] * 4 + [adv_held] * 4, dtype=torch.float64)
    batch = TrpoBatch(torch.ones(n, 1, dtype=torch.float64), adv, torch.zeros(n, 1, dtype=torch.float64), ls)
    held = torch.tensor([False] * 4 + [True] * 4)
    return theta, (lambda index=None: (theta.expand(n, 1), ls)), batch, held


@pytest.mark.parametrize("adv_held", [1.0, -1.0])
def test_rho_is_measured_on_the_held_out_samples_and_the_step_fitted_on_the_others(adv_held: float) -> None:
    delta = 0.01
    settings = TrpoSettings(cg_iters=5, cg_damping=0.0, line_search_steps=10, line_search_shrink=0.8, adaptive_kl=True,
                            delta_min=1e-4, delta_max=1.0)
    theta, dist, batch, held = _shift_problem(adv_held)
    st = trpo_step(dist, [theta], batch, delta, settings, fisher_index=torch.arange(4), holdout=held)
    # fitted on samples 0-3 alone: g = 1, F = 1, so the step is sqrt(2 delta) times the line search's share
    t = float(theta.detach())
    assert st.accepted and t == pytest.approx(math.sqrt(2 * delta) * 0.8 ** st.backtracks, rel=1e-9)
    # rho: the held-out surrogate's gain over its linear prediction adv_held * t; a step the
    # held-out samples predict to lose counts as rho = 0 and shrinks the bound
    expected = (math.exp(t - t * t / 2) - 1.0) / t if adv_held > 0 else 0.0
    assert st.rho == pytest.approx(expected, rel=1e-9)
    assert st.next_delta == trust_region_update(delta, expected, st.backtracks == 0, delta_min=1e-4, delta_max=1.0)
    assert (st.next_delta >= delta) if adv_held > 0 else (st.next_delta < delta)
    # without the holdout the two halves cancel (adv_held = -1) and no step is taken
    theta, dist, batch, _ = _shift_problem(adv_held)
    st = trpo_step(dist, [theta], batch, delta, settings, fisher_index=torch.arange(4))
    assert st.accepted == (adv_held > 0)


def test_the_step_settings_are_the_algo_configs_own() -> None:
    """``TrpoSettings.of`` copies AlgoConfig's fields of the same names, so a run steps with the
    numbers its config states."""
    from dataclasses import fields, replace

    from fluidrl.rl.config import AlgoConfig

    algo = replace(AlgoConfig(), cg_iters=7, cg_damping=0.3, line_search_steps=4, line_search_shrink=0.6,
                   adaptive_kl=True, delta_min=2e-3, delta_max=0.2)
    settings = TrpoSettings.of(algo)
    assert {f.name: getattr(settings, f.name) for f in fields(TrpoSettings)} == {
        "cg_iters": 7, "cg_damping": 0.3, "line_search_steps": 4, "line_search_shrink": 0.6, "adaptive_kl": True,
        "delta_min": 2e-3, "delta_max": 0.2}
