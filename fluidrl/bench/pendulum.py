"""TRPO on gymnasium's ``Pendulum-v1``, fluidrl's trainer beside sb3-contrib's TRPO at the same
settings, in one run: a check that the trainer is a correct TRPO on a task with a known answer.

Settings (both): 100k steps, 2 environments x 1024 steps per update, gamma 0.9, lambda 0.95, KL
bound 0.01 (fixed), CG 15 iterations with damping 0.1, Fisher products on the whole batch, line
search 10 x 0.8, critic Adam lr 1e-3 for 15 epochs of minibatches of 128, policy and value MLPs
(64, 64) tanh, initial log-std 0, no state-dependent exploration. Differences that remain:
fluidrl normalises observations by running statistics (sb3 does not by default) and acts in
[-1, 1] rescaled to the pendulum's [-2, 2] torque (sb3 clips its Gaussian to [-2, 2]).

Evaluation: 10 episodes per trained seed with the mean action, from seeds 0..9 (training episodes
start from seeds >= 2^31 in fluidrl). Run: ``python -m fluidrl.bench.pendulum [--seeds 5]
[--out DIR]``; sb3-contrib comes with the ``[compare]`` extra (skipped when missing).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from fluidrl.atomic import write_json_atomic

STEPS = 100_000
N_ENVS, N_STEPS = 2, 1024
EVAL_EPISODES = 10


def _env(seed_offset: int = 0):
    import gymnasium as gym
    from gymnasium import spaces

    env = gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), -1.0, 1.0)
    box = env.observation_space
    return gym.wrappers.TransformObservation(env, lambda o: {"features": np.asarray(o, np.float32)},
                                             spaces.Dict({"features": box}))


def _evaluate(act, seeds=range(EVAL_EPISODES)) -> float:
    returns = []
    for s in seeds:
        env = _env()
        obs, _ = env.reset(seed=int(s))
        total, done = 0.0, False
        while not done:
            a = act({k: v[None] for k, v in obs.items()})[0]
            obs, r, term, trunc, _ = env.step(a)
            total += float(r)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def train_fluidrl(seed: int, out: Path) -> tuple[float, float]:
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
    from fluidrl.rl.trainer import Trainer

    env = gym.vector.SyncVectorEnv([_env for _ in range(N_ENVS)], autoreset_mode=AutoresetMode.SAME_STEP)
    policy = PolicyConfig(encoder="none", hidden=[64, 64], value_hidden=[64, 64], log_std_init=[0.0])
    algo = AlgoConfig(iterations=round(STEPS / (N_ENVS * N_STEPS)), trajectories=N_ENVS, horizon=N_STEPS, gamma=0.9,
                      gae_lambda=0.95, delta=0.01, adaptive_kl=False, cg_iters=15, cg_damping=0.1, fisher_subsample=1.0,
                      line_search_steps=10, line_search_shrink=0.8, value_lr=1e-3, value_epochs=15, value_minibatch=128,
                      reward_scale=False)
    t0 = time.perf_counter()
    tr = Trainer(env, policy, algo, TrainConfig(seed=seed), out, horizon=N_STEPS)
    tr.run()
    wall = time.perf_counter() - t0
    return _evaluate(lambda o: tr.policy.act(o, deterministic=True)), wall


def train_sb3(seed: int) -> tuple[float, float]:
    import gymnasium as gym
    from sb3_contrib import TRPO
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env("Pendulum-v1", n_envs=N_ENVS, seed=seed)
    t0 = time.perf_counter()
    model = TRPO("MlpPolicy", env, n_steps=N_STEPS, batch_size=128, gamma=0.9, gae_lambda=0.95, target_kl=0.01,
                 cg_max_steps=15, cg_damping=0.1, n_critic_updates=15, learning_rate=1e-3, use_sde=False, seed=seed,
                 policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}}, device="cpu")
    model.learn(STEPS)
    wall = time.perf_counter() - t0
    returns = []
    for s in range(EVAL_EPISODES):
        e = gym.make("Pendulum-v1")
        obs, _ = e.reset(seed=s)
        total, done = 0.0, False
        while not done:
            a, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = e.step(a)
            total += float(r)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns)), wall


def main(argv=None) -> dict:
    import torch

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--out", type=Path, default=Path("outputs/bench_pendulum"))
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = {"fluidrl": [], "sb3-contrib": []}
    try:
        import sb3_contrib  # noqa: F401
        have_sb3 = True
    except ImportError:
        have_sb3 = False
    for seed in range(args.seeds):
        with tempfile.TemporaryDirectory() as d:
            ret, wall = train_fluidrl(seed, Path(d))
        rows["fluidrl"].append({"seed": seed, "eval_return": ret, "wall_s": wall})
        print(f"fluidrl     seed {seed}: eval return {ret:8.1f}  wall {wall:6.1f} s", flush=True)
        if have_sb3:
            ret, wall = train_sb3(seed)
            rows["sb3-contrib"].append({"seed": seed, "eval_return": ret, "wall_s": wall})
            print(f"sb3-contrib seed {seed}: eval return {ret:8.1f}  wall {wall:6.1f} s", flush=True)
    summary = {}
    for name, rs in rows.items():
        if rs:
            r = np.array([x["eval_return"] for x in rs])
            w = np.array([x["wall_s"] for x in rs])
            summary[name] = {"median_return": float(np.median(r)), "mean_return": float(r.mean()), "min_return": float(r.min()),
                             "max_return": float(r.max()), "median_wall_s": float(np.median(w)), "runs": rs}
            print(f"{name:12s} median {np.median(r):8.1f}  mean {r.mean():8.1f}  range [{r.min():.1f}, {r.max():.1f}]  "
                  f"median wall {np.median(w):.1f} s (1 torch thread)")
    out = {"settings": {"steps": STEPS, "n_envs": N_ENVS, "n_steps": N_STEPS, "eval_episodes": EVAL_EPISODES,
                        "torch_threads": 1}, "results": summary}
    write_json_atomic(args.out / "pendulum.json", out)
    return out


if __name__ == "__main__":
    main()
