"""Distributed rollouts: the T trajectories of an iteration sampled on two local Ray actors equal
local batched sampling for the same seeds and the same action noise (fluidrl.rl.distributed)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch

from fluidrl.app import make_env
from fluidrl.rl.config import PolicyConfig
from fluidrl.rl.networks import Policy
from fluidrl.rl.rollout import collect

TINY = ["solver.threads=1", "solver.nx=40", "solver.ny=24", "scene.steps=6"]


def _env(batch: int):
    return make_env("balance_smoke_ball", TINY, num_envs=batch)


def test_joining_member_ranges_gives_the_batch_in_local_order() -> None:
    """join() of the rollouts of members [0, 2) and [2, 3) is the rollout of [0, 3), episodes too
    (the members of one batch step independently, so local parts are an exact reference)."""
    from fluidrl.rl.distributed import join

    torch.manual_seed(0)
    env = _env(3)
    policy = Policy(PolicyConfig(), {k: tuple(v.shape) for k, v in env.single_observation_space.items()}, 3)
    noise = np.random.default_rng(0).standard_normal((10, 3, 3)).astype(np.float32)
    seeds = [11, 12, 13]
    whole = collect(env, policy, 10, seeds, None, noise=noise)
    parts = [collect(_env(2), policy, 10, seeds[:2], None, noise=noise[:, :2]),
             collect(_env(1), policy, 10, seeds[2:], None, noise=noise[:, 2:])]
    joined = join(parts, [2, 1])
    assert len(whole.episodes) == 3 and joined.episode_ends == whole.episode_ends
    for name in ("actions", "rewards", "values", "next_values", "terminated", "ended"):
        np.testing.assert_allclose(getattr(joined, name), getattr(whole, name), rtol=1e-5, atol=1e-6, err_msg=name)
    np.testing.assert_allclose(joined.obs["features"], whole.obs["features"], rtol=1e-5, atol=1e-6)


@pytest.mark.slow
def test_ray_rollouts_equal_local_rollouts_for_fixed_seeds() -> None:
    ray = pytest.importorskip("ray")
    from fluidrl.rl.distributed import RaySampler

    torch.manual_seed(0)
    T, N = 4, 10
    env = _env(T)
    policy = Policy(PolicyConfig(), {k: tuple(v.shape) for k, v in env.single_observation_space.items()}, 3)
    seeds = [2**31 + k for k in range(T)]
    local = collect(env, policy, N, seeds, torch.Generator().manual_seed(7))
    # a factory the actors can import (this test module is not on their path)
    sampler = RaySampler(functools.partial(make_env, "balance_smoke_ball", TINY), T, workers=2)
    try:
        remote = sampler(policy, N, seeds, torch.Generator().manual_seed(7))
    finally:
        sampler.close()
        ray.shutdown()
    np.testing.assert_array_equal(remote.terminated, local.terminated)
    assert remote.episode_ends == local.episode_ends
    for name in ("actions", "mean", "rewards", "values", "next_values"):
        a, b = getattr(remote, name), getattr(local, name)
        print(name, float(np.abs(a - b).max()))
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6, err_msg=name)
    for k in local.obs:
        np.testing.assert_allclose(remote.obs[k], local.obs[k], rtol=1e-5, atol=1e-6, err_msg=k)
