"""The scripted baseline of the shallow-water scene: flood from the left to float the ball over
the crest, and tilt the inflow across the tank to steer it towards y*.

Every source imposes the largest depth, less a cut on the sources on the target's side of the
ball, proportional to the across-tank error y* - y: the inflow is stronger on the far side, so
the flow that carries the ball over the hill leans towards y*. The gain (``GAIN``) is not in the
paper; it reads the privileged state (the ball, the target) as the 2D baselines do.
"""

from __future__ import annotations

import numpy as np

GAIN = 4.0
"""Depth cut per m of across-tank error, as a share of the depth range."""


def scripted_sources(scene) -> np.ndarray:
    """(B, K) actions in [-1, 1]."""
    c = scene.config
    K = c.sources
    y_src = (np.arange(K) + 0.5) * scene.height / K
    y = scene.ball_state[:, 1:2]
    err = scene.target[:, 1:2] - y
    # sources on the target's side of the ball (where the ball should go) impose less depth
    side = np.clip(np.sign(err) * (y_src[None, :] - y) / scene.height, 0.0, None)
    cut = GAIN * np.abs(err) * side
    return np.clip(1.0 - 2.0 * cut, -1.0, 1.0)
