"""TRPO on gymnasium's Pendulum-v1 (fluidrl.bench.pendulum): the trainer solves a task with a known
answer. sb3-contrib's TRPO at the same settings reaches about -160 +- 10 on this kind of machine
(100k steps, 2 x 1024 samples an update, gamma 0.9, lambda 0.95, KL 0.01, CG 15, damping 0.1, an
initial exploration of 1 N m)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest


@pytest.mark.slow
def test_trpo_balances_the_pendulum() -> None:
    import torch

    from fluidrl.bench.pendulum import train_fluidrl

    torch.set_num_threads(1)
    returns = []
    for seed in range(5):
        with tempfile.TemporaryDirectory() as d:
            returns.append(float(np.mean(train_fluidrl(seed, Path(d))[0])))   # 1 N m of initial exploration
    # every seed swings up and holds from each of the 10 starts: one failed swing-up (about -1,490
    # for that episode) puts a seed's mean below -250; a random policy scores about -1200
    assert min(returns) >= -250, returns
    assert np.median(returns) >= -176, returns   # within 10 % of sb3-contrib's median, about -160
