"""Rigid body balancing (paper Section 5.1, Table 2): one floor jet holds a ball or a cross at c*.

Four variants, smoke|liquid x ball|cross (``conf/scene/balance_*.yaml``); the cross also has a
target spin theta_dot* of +1 or -1 rad/s. Reward: Eq. 5 (and the spin term for the cross). The
paper gives no failure rule, so an episode only ends by truncation after N steps: a body on the
floor can still be lifted again.

Metrics: the mean distance |c - c*| over the last half of the episode, whether it is under
``success_distance`` (the share of such episodes is the task's success rate), and for the cross
the mean |theta_dot - theta_dot*| over the same half.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fluidrl.scenes.base import Scene, SceneConfig
from fluidrl.scenes.rewards import balance_terms
from fluidrl.solver.config import _check


@dataclass
class BalanceConfig(SceneConfig):
    kind: str = "balance"
    target: list[float] = field(default_factory=lambda: [2.5, 1.5])
    """c*, m (paper Table 2: (2.5, 1.5))."""
    target_spin: float = 1.0
    """theta_dot*, rad/s (paper Table 2: +-1); the cross only."""
    both_spins: bool = False
    """The cross only: each episode targets +target_spin or -target_spin (Table 2's +-1), + from
    an even seed and - from an odd one (a continued generator draws it), so that one controller
    learns both and 20 evaluation episodes hold 10 of each; the task features carry the episode's."""
    success_distance: float = 0.3
    """An episode succeeds when its mean distance to c* over the last half is below this, m."""

    def validate(self, width: float, height: float) -> None:
        super().validate(width, height)
        _check(len(self.target) == 2 and 0.0 < self.target[0] < width and 0.0 < self.target[1] < height,
               "scene.target", f"[x, y] inside the {width:g} x {height:g} m domain", self.target)
        _check(self.success_distance > 0.0, "scene.success_distance", "> 0 m", self.success_distance)


class BalanceScene(Scene):
    reward_kind = "balance"
    task_metric = "distance"
    """The mean distance of the body to the target over the episode, m."""
    lower_is_better = True
    binary_metrics = ("success",)

    def __init__(self, config: BalanceConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.target = np.asarray(config.target, dtype=np.float64)
        self.spins = config.body.shape != "ball"
        self._dist_sum = np.zeros(batch)
        self._spin_sum = np.zeros(batch)
        self._count = np.zeros(batch)
        self.target_spin = np.full(batch, config.target_spin)
        """(B,) each member's theta_dot*, rad/s."""
        self._scripted = None  # the scripted controller (built on first use)

    def reset_task(self, idx: np.ndarray) -> None:
        self._dist_sum[idx] = 0.0
        self._spin_sum[idx] = 0.0
        self._count[idx] = 0.0
        if self.config.both_spins:
            for b in idx:
                seed = self.episode_seeds[b]
                odd = seed % 2 if seed >= 0 else self.rngs[b].integers(2)
                self.target_spin[b] = -self.config.target_spin if odd else self.config.target_spin

    def task_features(self, agent: int) -> np.ndarray:
        t = np.broadcast_to(self.target, (self.batch, 2))
        if not self.spins:
            return t
        return np.concatenate([t, self.target_spin[:, None]], axis=1)

    def task_step(self, events):
        st = self.sim.body_state
        terms = balance_terms(self.reward_weights, st[:, 0:2], st[:, 3:5], self.jet_on[:, 0], self.target,
                              st[:, 5] if self.spins else None, self.target_spin)
        late = self.step_index > self.config.steps // 2
        self._dist_sum += late * np.hypot(*(st[:, 0:2] - self.target).T)
        self._spin_sum += late * np.abs(st[:, 5] - self.target_spin)
        self._count += late
        return terms, np.zeros(self.batch, dtype=bool)

    def markers(self, b: int) -> dict[str, np.ndarray]:
        return {"target": self.target[None]}

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """A PD law that keeps the jet under the body and fires by the height error, with optional
        integral terms (``fluidrl.scenes.scripted_balance.BalanceController``; its state restarts
        with each member's episode)."""
        from fluidrl.scenes.scripted_balance import GAINS, BalanceController

        if self._scripted is None:
            gains = GAINS[f"{self.config.fluid}_{'ball' if self.config.body.shape == 'ball' else 'cross'}"]
            self._scripted = BalanceController(gains, self.batch, self.dt)
        return self._scripted(self.sim.body_state, self.jet_state, self.target,
                              self.target_spin if self.spins else None, self.step_index)[:, 0, :]

    def episode_metrics(self, b: int) -> dict[str, float]:
        m = super().episode_metrics(b)
        n = max(self._count[b], 1.0)
        m["distance"] = float(self._dist_sum[b] / n)
        m["success"] = float(m["distance"] < self.config.success_distance)
        if self.spins:
            m["spin_error"] = float(self._spin_sum[b] / n)
            if self.config.both_spins:   # each target spin's episodes apart (their own means and intervals)
                m["spin_error_plus" if self.target_spin[b] > 0 else "spin_error_minus"] = m["spin_error"]
                m["distance_plus" if self.target_spin[b] > 0 else "distance_minus"] = m["distance"]
        return m
