"""TRPO on gymnasium's ``Pendulum-v1``, fluidrl's trainer beside sb3-contrib's TRPO at the same
settings, in one run: a check that the trainer is a correct TRPO on a task with a known answer.

Settings (both): 100k steps, 2 environments x 1024 steps per update, gamma 0.9, lambda 0.95, KL
bound 0.01 (fixed), CG 15 iterations with damping 0.1, Fisher products on the whole batch, line
search 10 x 0.8, critic Adam lr 1e-3 for 15 epochs of minibatches of 128, policy and value MLPs
(64, 64) tanh, no state-dependent exploration. The initial exploration is set in torque, the
same for both: a standard deviation of 1 N m (sb3's log-std 0 on the torque itself; fluidrl's
log-std -ln 2 on its [-1, 1] action, which the bench rescales to the [-2, 2] N m torque) and, as
a second arm, 2 N m (sb3's log-std ln 2, fluidrl's 0). Differences that remain: fluidrl
normalises observations by running statistics (sb3 does not by default), clips its Gaussian to
[-1, 1] before the rescaling (sb3 clips it to [-2, 2]), and bounds KL(pi_old || pi_new) in its
line search (sb3-contrib KL(pi_new || pi_old)).

Evaluation: 10 episodes per trained seed with the mean action, from seeds 0..9 (training episodes
start from seeds >= 2^31 in fluidrl); each episode's return is kept, so a seed's failed
swing-ups (an episode near -1,490) show. Run: ``python -m fluidrl.bench.pendulum [--seeds 5]
[--std 1,2] [--out DIR]``; sb3-contrib comes with the ``[compare]`` extra (skipped when missing).
"""

from __future__ import annotations

import argparse
import math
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


def _evaluate(act, seeds=range(EVAL_EPISODES)) -> list[float]:
    """Each episode's return under ``act`` from each seed."""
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
    return returns


def train_fluidrl(seed: int, out: Path, std: float = 1.0) -> tuple[list[float], float]:
    """Train one seed with the initial exploration ``std`` N m; (evaluation returns, wall s)."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
    from fluidrl.rl.trainer import Trainer

    env = gym.vector.SyncVectorEnv([_env for _ in range(N_ENVS)], autoreset_mode=AutoresetMode.SAME_STEP)
    # the Gaussian lives on [-1, 1], which RescaleAction maps to the [-2, 2] N m torque
    policy = PolicyConfig(encoder="none", hidden=[64, 64], value_hidden=[64, 64], log_std_init=[math.log(std / 2.0)])
    algo = AlgoConfig(iterations=round(STEPS / (N_ENVS * N_STEPS)), trajectories=N_ENVS, horizon=N_STEPS, gamma=0.9,
                      gae_lambda=0.95, delta=0.01, adaptive_kl=False, cg_iters=15, cg_damping=0.1, fisher_subsample=1.0,
                      line_search_steps=10, line_search_shrink=0.8, value_lr=1e-3, value_epochs=15, value_minibatch=128,
                      reward_scale=False)
    t0 = time.perf_counter()
    tr = Trainer(env, policy, algo, TrainConfig(seed=seed), out, horizon=N_STEPS)
    tr.run()
    wall = time.perf_counter() - t0
    return _evaluate(lambda o: tr.policy.act(o, deterministic=True)), wall


def train_sb3(seed: int, std: float = 1.0) -> tuple[list[float], float]:
    """sb3-contrib's TRPO on one seed with the initial exploration ``std`` N m."""
    import gymnasium as gym
    from sb3_contrib import TRPO
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env("Pendulum-v1", n_envs=N_ENVS, seed=seed)
    t0 = time.perf_counter()
    model = TRPO("MlpPolicy", env, n_steps=N_STEPS, batch_size=128, gamma=0.9, gae_lambda=0.95, target_kl=0.01,
                 cg_max_steps=15, cg_damping=0.1, n_critic_updates=15, learning_rate=1e-3, use_sde=False, seed=seed,
                 policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}, "log_std_init": math.log(std)}, device="cpu")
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
    return returns, wall


def main(argv=None) -> dict:
    import torch

    from fluidrl.runtime import machine

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--std", default="1,2", help="initial exploration arms, N m, comma-separated")
    p.add_argument("--out", type=Path, default=Path("outputs/bench_pendulum"))
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        import sb3_contrib  # noqa: F401
        trainers = {"fluidrl": train_fluidrl, "sb3-contrib": train_sb3}
    except ImportError:
        trainers = {"fluidrl": train_fluidrl}
    arms = {}
    for std in (float(x) for x in args.std.split(",")):
        rows = {name: [] for name in trainers}
        for seed in range(args.seeds):
            for name, train in trainers.items():
                if name == "fluidrl":
                    with tempfile.TemporaryDirectory() as d:
                        returns, wall = train(seed, Path(d), std)
                else:
                    returns, wall = train(seed, std)
                rows[name].append({"seed": seed, "eval_return": float(np.mean(returns)), "worst_episode": float(min(returns)),
                                   "episode_returns": returns, "wall_s": wall})
                print(f"std {std:g} N m  {name:11s} seed {seed}: eval return {np.mean(returns):8.1f} (worst episode "
                      f"{min(returns):7.1f})  wall {wall:6.1f} s", flush=True)
        summary = {}
        for name, rs in rows.items():
            r = np.array([x["eval_return"] for x in rs])
            w = np.array([x["wall_s"] for x in rs])
            summary[name] = {"median_return": float(np.median(r)), "mean_return": float(r.mean()), "min_return": float(r.min()),
                             "max_return": float(r.max()), "seeds_below_minus_250": int((r < -250).sum()),
                             "median_wall_s": float(np.median(w)), "runs": rs}
            print(f"std {std:g} N m  {name:11s} median {np.median(r):8.1f}  mean {r.mean():8.1f}  range [{r.min():.1f}, "
                  f"{r.max():.1f}]  below -250: {int((r < -250).sum())}  median wall {np.median(w):.1f} s (1 torch thread)")
        arms[f"{std:g}"] = summary
    out = {"settings": {"steps": STEPS, "n_envs": N_ENVS, "n_steps": N_STEPS, "eval_episodes": EVAL_EPISODES,
                        "torch_threads": 1, "initial_std_newton_metres": [float(x) for x in args.std.split(",")]},
           "machine": machine(), "arms": arms}
    write_json_atomic(args.out / "pendulum.json", out)
    return out


if __name__ == "__main__":
    main()
