"""The ``sweep`` section of a ``fluidrl sweep`` config (``conf/sweep/*.yaml``)."""

from __future__ import annotations

from dataclasses import dataclass

from fluidrl.solver.config import _check


@dataclass
class SweepConfig:
    """How a sweep is named and how its controllers are ranked (paper Section 5.5: the controller
    that does best on one common rescaled reward is kept)."""

    name: str = ""
    """The sweep's directory, ``outputs/sweeps/<name>``; empty: the grid file's name and a hash of
    the sweep's overrides and grid, so the same sweep run again finds its jobs."""
    eval_episodes: int = 20
    """Episodes every finished controller is evaluated on (the same seeded ones for all)."""
    eval_seed: int = 0
    """Episode k of that evaluation starts from seed eval_seed + k (training seeds are >= 2^31)."""
    top: int = 3
    """Settings whose best controller is evaluated again on fresh episodes."""
    fresh_episodes: int = 20
    fresh_seed: int = 500000
    """Fresh episodes start from this seed: disjoint from the ranking's while
    fresh_seed >= eval_seed + eval_episodes, and from the jobs' test episodes (``test_seed``,
    10^6 by default), which the selected job's score is reported on."""

    def validate(self) -> None:
        _check(self.name == "" or ("/" not in self.name and self.name not in (".", "..")), "sweep.name",
               "a directory name without '/'", self.name)
        _check(1 <= self.eval_episodes <= 256, "sweep.eval_episodes", "in [1, 256]", self.eval_episodes)
        _check(1 <= self.fresh_episodes <= 256, "sweep.fresh_episodes", "in [1, 256]", self.fresh_episodes)
        _check(1 <= self.top <= 100, "sweep.top", "in [1, 100]", self.top)
        _check(0 <= self.eval_seed < 2**31 - 256, "sweep.eval_seed", "in [0, 2^31 - 256)", self.eval_seed)
        _check(self.eval_seed + self.eval_episodes <= self.fresh_seed < 2**31 - 256, "sweep.fresh_seed",
               "in [sweep.eval_seed + sweep.eval_episodes, 2^31 - 256) (fresh episodes)", self.fresh_seed)
