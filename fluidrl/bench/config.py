"""Typed configuration of the solver benchmark (``fluidrl bench``).

``fluidrl.app`` registers :class:`BenchConfig` with Hydra's ConfigStore as the schema of the
``bench`` section, so an unknown key is refused by OmegaConf and a value of the wrong type fails to
convert; ``__post_init__`` then checks each range and raises
:class:`~fluidrl.solver.config.ConfigError` with one line naming ``bench.<key>``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fluidrl.solver.config import _check
from fluidrl.solver.spec import BodySpec

BENCH_MODES = ("quick", "full")
BENCH_CASES = ("taylor_green", "cavity_re100", "cavity_re400", "smoke_jet", "smoke_body", "viscosity", "liquid",
               "jet_delivery", "profile", "scenes", "train", "shallow_water", "learn")
DEFAULT_CASES = BENCH_CASES[:-2]
"""What ``fluidrl bench`` runs by default; shallow_water (minutes on one core at 160 x 96) and learn
(training runs: tens of minutes a seed) are asked for by name: ``fluidrl bench bench.cases=[learn]``."""
SCENES = ("balance_smoke_ball", "balance_smoke_cross", "balance_liquid_ball", "balance_liquid_cross", "ballgame_winwin",
          "ballgame_zerosum", "ballgame_winwin_smoke", "ballgame_zerosum_smoke", "music")
LEARN_SCENES = (*SCENES, "shallow_water")
"""The scenes the learn case trains: the 2D ones (the scenes bench's) and the shallow-water scene."""


@dataclass
class BenchConfig:
    """What the benchmark runs and what it writes (a table, a JSON file, a PNG, a Rerun recording)."""

    mode: str = "quick"
    """quick: small grids and short runs, under 2 minutes; full: the refinement study, under 30 minutes."""
    cases: list[str] = field(default_factory=lambda: list(DEFAULT_CASES))
    """Cases to run, in order; each one of BENCH_CASES."""
    warmup_steps: int = 20
    """Steps run before timing starts (numba compilation and caches happen here, not in the windows)."""
    windows: int = 5
    """Timing windows per measurement; the median window is reported."""
    window_steps: int = 50
    """Solver steps per timing window."""
    batch: int = 8
    """Simulations stepped together in the batched timing."""
    record: bool = True
    """Write a Rerun recording (.rrd) of the smoke jet scene into the output directory."""
    plot: bool = True
    """Write the run time against error plot (PNG) into the output directory."""
    scenes: list[str] = field(default_factory=lambda: list(SCENES))
    """conf/scene/ names of the ``scenes`` case."""
    scene_episodes: int = 20
    """Seeded episodes per controller in the scenes case's evaluation (full mode)."""
    train_scene: str = "balance_smoke_ball"
    """conf/scene/ name of the ``train`` case's recipe (``fluidrl train scene=<name>``)."""
    train_policies: list[str] = field(default_factory=lambda: ["default", "paper"])
    """conf/policy/ names of the networks the ``train`` case times."""
    train_iterations: int = 2
    """Iterations the ``train`` case runs per network; the last is reported (the first pays first-call costs)."""
    train_subsample: dict[str, float] = field(default_factory=lambda: {"paper": 0.1})
    """Per network, the fraction of the recipe's horizon and Adam steps it is timed on (the full
    iteration is extrapolated); a network not named runs at full size."""
    learn_scene: str = "balance_smoke_ball"
    """conf/scene/ name of the ``learn`` case's training recipe (``fluidrl train scene=<name>``)."""
    learn_seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    """Training seeds of the ``learn`` case, run in sequence."""
    learn_overrides: list[str] = field(default_factory=list)
    """``fluidrl train`` overrides of the ``learn`` case's recipe (its budget: ``algo.iterations=40``)."""
    ball: BodySpec = field(default_factory=lambda: BodySpec(shape="ball"))
    """The ball of the coupled case (conf/body/ball.yaml)."""
    cross: BodySpec = field(default_factory=lambda: BodySpec(shape="cross"))
    """The cross of the coupled case (conf/body/cross.yaml)."""

    def __post_init__(self) -> None:
        _check(self.mode in BENCH_MODES, "bench.mode", f"one of {BENCH_MODES}", self.mode)
        _check(len(self.cases) >= 1, "bench.cases", f"a non-empty list drawn from {BENCH_CASES}", self.cases)
        for k, case in enumerate(self.cases):
            _check(case in BENCH_CASES, f"bench.cases[{k}]", f"one of {BENCH_CASES}", case)
        _check(len(set(self.cases)) == len(self.cases), "bench.cases", "a list without repeats", self.cases)
        _check(self.warmup_steps >= 0, "bench.warmup_steps", ">= 0", self.warmup_steps)
        _check(1 <= self.windows <= 1000, "bench.windows", "in [1, 1000]", self.windows)
        _check(self.window_steps >= 1, "bench.window_steps", ">= 1", self.window_steps)
        _check(1 <= self.batch <= 4096, "bench.batch", "in [1, 4096]", self.batch)
        for k, name in enumerate(self.scenes):
            _check(name in SCENES, f"bench.scenes[{k}]", f"one of {SCENES}", name)
        _check(1 <= self.scene_episodes <= 256, "bench.scene_episodes", "in [1, 256]", self.scene_episodes)
        _check(self.train_scene in SCENES, "bench.train_scene", f"one of {SCENES}", self.train_scene)
        _check(self.learn_scene in LEARN_SCENES, "bench.learn_scene", f"one of {LEARN_SCENES}", self.learn_scene)
        _check(len(self.learn_seeds) >= 1 and all(0 <= s < 2**31 for s in self.learn_seeds), "bench.learn_seeds",
               "a non-empty list of seeds in [0, 2^31)", self.learn_seeds)
        _check(len(self.train_policies) >= 1, "bench.train_policies", "a non-empty list of conf/policy/ names",
               self.train_policies)
        _check(1 <= self.train_iterations <= 100, "bench.train_iterations", "in [1, 100]", self.train_iterations)
        for name, f in self.train_subsample.items():
            _check(0.0 < f <= 1.0, f"bench.train_subsample.{name}", "in (0, 1]", f)
        if isinstance(self.ball, dict):
            self.ball = BodySpec(**self.ball)
        if isinstance(self.cross, dict):
            self.cross = BodySpec(**self.cross)
        self.ball.validate("bench.ball")
        self.cross.validate("bench.cross")
