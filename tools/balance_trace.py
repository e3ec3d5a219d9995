"""Where a balance controller holds the body: per test episode, over the last half (the task
metric's window), the mean and spread of the body's offset from c* in x and y, its speed, the
jet's position, tilt and duty (share of steps on) and how often it switches.

``python tools/balance_trace.py <run dir or policy file> [--episodes 6] [--out trace.json]`` plays
the controller as ``fluidrl play`` does (its mode, its training grid) on the first test episodes
(seeds from 10^6); the JSON holds every figure printed, with the machine and date.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def trace(run: Path, episodes: int, seed: int = 1000000) -> dict:
    from fluidrl.app import make_env
    from fluidrl.rl.trainer import controller, load_policy, policy_mode

    policy, meta = load_policy(run)
    nx, ny = meta["grid"]
    env = make_env(meta["scene"], ["solver.threads=1", f"solver.nx={nx}", f"solver.ny={ny}"], num_envs=episodes)
    sc = env.scene
    act = controller(policy, policy_mode(meta), seed)
    obs, _ = env.reset(seed=seed)
    body, jet, on = [], [], []
    for _ in range(sc.config.steps):
        obs, *_ = env.step(act(obs))
        body.append(sc.sim.body_state[:, :5].copy())
        jet.append(np.array(sc.jet_state[:, 0]))
        on.append(np.array(sc.jet_on[:, 0]))
    late = slice(sc.config.steps // 2, None)
    body, jet, on = np.array(body)[late], np.array(jet)[late], np.array(on)[late]
    dx, dy = body[..., 0] - sc.target[0], body[..., 1] - sc.target[1]

    def per(a):
        return [round(float(v), 4) for v in a]

    return {"run": str(run), "scene": meta["scene"], "grid": meta["grid"], "mode": policy_mode(meta),
            "iteration": meta.get("iteration"), "seeds": [seed + k for k in range(episodes)],
            "distance": per(np.hypot(dx, dy).mean(0)), "mean_dx": per(dx.mean(0)), "std_dx": per(dx.std(0)),
            "mean_dy": per(dy.mean(0)), "std_dy": per(dy.std(0)),
            "speed": per(np.hypot(body[..., 3], body[..., 4]).mean(0)),
            "jet_x": per(jet[..., 0].mean(0)), "jet_tilt_deg": per(np.degrees(jet[..., 2]).mean(0)),
            "jet_on": per(on.mean(0)),
            "switches_per_s": per((np.diff(on, axis=0) != 0).sum(0) / (len(on) * sc.dt))}


def main(argv=None) -> None:
    from fluidrl.runtime import machine

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--episodes", type=int, default=6)
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    out = {"machine": machine(), "window": "the last half of each episode", "traces": []}
    for run in args.runs:
        t = trace(run, args.episodes)
        out["traces"].append(t)
        print(f"{run}: {t['mode']} @ {t['iteration']}: distance {np.mean(t['distance']):.3f} m; mean dx "
              f"{t['mean_dx']} (std {t['std_dx']}); mean dy {t['mean_dy']}; jet x {t['jet_x']}, tilt "
              f"{t['jet_tilt_deg']} deg, on {t['jet_on']}, {np.mean(t['switches_per_s']):.1f} switches/s")
    if args.out:
        args.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
