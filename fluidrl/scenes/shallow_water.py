"""The 3D shallow-water scene (paper Section 5.4, Fig. 11, Eq. 9, Table 5): a floating ball steered
over a high hill to a target by the water depth imposed at 5 source regions on the left wall.

Frame: x along the tank (W = 2.5 m, from the sources at x = 0 towards the target), y across it
(H = 1.5 m), z up; the solver's fields are (ny, nx) = (n_H, n_W), row 0 at y = 0. Eq. 9 is written
in the paper with y the crossing axis and x the distance axis; here they are our x and y: the
reward is paid on the step the ball's x passes the target's x*, and is 1 / (|y - y*| + 0.1).

Geometry: a flat floor, a ridge of height ``hill_height`` across the whole width at x = W / 2
(a cos^2 profile ``hill_width`` m wide at its base, not in the paper), water at rest
``initial_depth`` deep (0.37 m < 0.6 m: the crest is dry), the ball at rest at its floating
draft in the left basin. The tank's walls are ``tank_depth`` high (the water is refused above
them: a blow-up).

Sources: the left wall is split into ``sources`` equal regions across y; each imposes a water
depth (the ghost cells of the wall hold that depth and copy the discharge next to them, so water
flows in where the imposed depth is higher than the basin's and out where it is lower). The
action sets the 5 depths directly, a_k in [-1, 1] -> d_min + (a_k + 1) / 2 (d_max - d_min), held
for the env step (not in the paper: the depths themselves rather than their rates, since a depth
acts on the ball only through a wave that takes ~1 s to reach it, and a rate would add a second
integrator in front of that delay).

Ball: a sphere of radius R and density ratio d_r / d_f (Table 5: 0.1), forces per unit fluid
density: buoyancy g V_sub from the submerged cap under the local surface, quadratic drag 0.5 C_d A |u_w - u_b| (u_w - u_b)
from the velocity relative to the depth-averaged flow (A: the submerged cross-section; in z,
the waterline area against the ball's own vertical speed), gravity, an added mass C_a V_sub (Morison: the flow's acceleration -g grad w acts on (1 + C_a)
V_sub; without it a ball of ratio 0.1 would accelerate 10 times faster than the water), and on
the bed a contact
that keeps the ball above it with the bed slope's push and Coulomb friction. The water does not
feel the ball (one-way coupling; the size of the neglected effect is in docs/shallow_water.md).

Task: a target (x*, y*, z*) in the right basin, z* the rest surface there; the episode ends when
the ball's x passes x* (success if |y - y*| <= ``success_tolerance``), or after N steps.
``fixed_targets`` draws every episode's target from ``target_seed`` (the paper's targets drawn
in the first iteration and then fixed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from fluidrl.scenes.protocol import MAX_STEPS, UNSEEDED_TAG, Actions, SceneBase, StepResult
from fluidrl.scenes.rewards import shallow_water_terms
from fluidrl.solver.config import ConfigError, SolverConfig, _check
from fluidrl.solver.shallow import ShallowGeometry, ShallowNumerics, ShallowWaterSolver

OBSERVATIONS = ("field", "low_dim")


@dataclass
class FloatingBall:
    radius: float = 0.1
    """R, m (not in the paper)."""
    density_ratio: float = 0.1
    """d_r / d_f (Table 5)."""
    drag_coefficient: float = 0.5
    """C_d of a sphere (not in the paper: the subcritical value for a smooth sphere)."""
    added_mass: float = 0.5
    """C_a, the added-mass coefficient of a sphere (potential flow), on the submerged volume."""
    friction: float = 0.3
    """Coulomb coefficient on the bed (not in the paper)."""
    substep: float = 0.002
    """The ball's explicit time step, s (not in the paper: 1/15 of its bobbing period at R = 0.1 m)."""

    def validate(self, key: str = "scene.ball") -> None:
        _check(self.radius > 0.0, f"{key}.radius", "> 0 m", self.radius)
        _check(0.0 < self.density_ratio < 1.0, f"{key}.density_ratio", "in (0, 1) (a floating ball)",
               self.density_ratio)
        _check(self.drag_coefficient >= 0.0, f"{key}.drag_coefficient", ">= 0", self.drag_coefficient)
        _check(self.added_mass >= 0.0, f"{key}.added_mass", ">= 0", self.added_mass)
        _check(self.friction >= 0.0, f"{key}.friction", ">= 0", self.friction)
        _check(self.substep > 0.0, f"{key}.substep", "> 0 s", self.substep)

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    def equilibrium_draft(self) -> float:
        """The draft d of the floating sphere: pi d^2 (3R - d) / 3 = ratio V."""
        from scipy.optimize import brentq

        R, V = self.radius, self.volume
        return brentq(lambda d: math.pi * d * d * (3 * R - d) / 3 - self.density_ratio * V, 0.0, 2 * R, xtol=1e-15)


@dataclass
class ShallowWaterConfig:
    """``conf/scene/shallow_water.yaml``; the grid, the env step dt and g are the solver section's
    (set by the same file)."""

    kind: str = "shallow_water"
    name: str = "shallow_water"
    steps: int = 500
    """N (Table 5)."""
    observation: str = "field"
    """field: depth and velocity fields plus the features; low_dim: the features alone."""
    tank_depth: float = 1.0
    """D, m (Table 5)."""
    hill_height: float = 0.6
    """H_hill, m (Table 5)."""
    hill_width: float = 0.8
    """Base width of the cos^2 ridge, m (not in the paper)."""
    initial_depth: float = 0.37
    """D_init, m (Table 5)."""
    sources: int = 5
    """Source regions on the left wall (Section 5.4)."""
    source_max: float = 0.75
    """D_src, the largest imposed depth, m (Table 5)."""
    source_min: float = 0.2
    """The smallest imposed depth, m (not in the paper)."""
    ball: FloatingBall = field(default_factory=FloatingBall)
    init_box: list[float] = field(default_factory=lambda: [0.3, 0.6, 0.4, 1.1])
    """[x0, x1, y0, y1]: the ball's start is uniform in it, m (not in the paper)."""
    target_box: list[float] = field(default_factory=lambda: [1.9, 2.2, 0.3, 1.2])
    """[x0, x1, y0, y1]: the target (x*, y*) is uniform in it, m (not in the paper)."""
    success_tolerance: float = 0.15
    """A crossing within this distance of y* is a success, m (not in the paper)."""
    fixed_targets: bool = False
    """Common random numbers: every episode's target drawn from target_seed and the member index."""
    target_seed: int = 0
    numerics: ShallowNumerics = field(default_factory=ShallowNumerics)

    def validate(self, width: float, height: float) -> None:
        _check(self.observation in OBSERVATIONS, "scene.observation", f"one of {OBSERVATIONS}", self.observation)
        _check(1 <= self.steps <= MAX_STEPS, "scene.steps", "in [1, 1e5]", self.steps)
        _check(self.tank_depth > 0.0, "scene.tank_depth", "> 0 m", self.tank_depth)
        _check(0.0 <= self.hill_height < self.tank_depth, "scene.hill_height", f"in [0, {self.tank_depth:g}) m",
               self.hill_height)
        _check(0.0 < self.hill_width < width, "scene.hill_width", f"in (0, {width:g}) m", self.hill_width)
        _check(0.0 < self.initial_depth < self.tank_depth, "scene.initial_depth", f"in (0, {self.tank_depth:g}) m",
               self.initial_depth)
        _check(1 <= self.sources <= 64, "scene.sources", "in [1, 64]", self.sources)
        _check(0.0 <= self.source_min <= self.source_max < self.tank_depth, "scene.source_max",
               f"in [source_min, tank_depth) = [{self.source_min:g}, {self.tank_depth:g}) m", self.source_max)
        _check(self.source_min >= 0.0, "scene.source_min", ">= 0 m", self.source_min)
        self.ball.validate()
        R = self.ball.radius
        for key, box in (("init_box", self.init_box), ("target_box", self.target_box)):
            ok = len(box) == 4 and R <= box[0] <= box[1] <= width - R and R <= box[2] <= box[3] <= height - R
            _check(ok, f"scene.{key}", f"[x0, x1, y0, y1], x0 <= x1, y0 <= y1, inside the {width:g} x {height:g} m "
                   f"tank by the ball radius {R:g} m", box)
        _check(self.init_box[1] < 0.5 * (width - self.hill_width), "scene.init_box", "in the left basin (x1 < the "
               f"hill's foot {0.5 * (width - self.hill_width):g} m)", self.init_box)
        _check(self.target_box[0] > 0.5 * (width + self.hill_width), "scene.target_box", "in the right basin (x0 > "
               f"the hill's foot {0.5 * (width + self.hill_width):g} m)", self.target_box)
        _check(self.success_tolerance > 0.0, "scene.success_tolerance", "> 0 m", self.success_tolerance)
        # the numerics are checked as the scheme gets them, with the solver section's g
        # (ShallowWaterScene.check_solver)


def bed_profile(x: np.ndarray, width: float, hill_height: float, hill_width: float) -> np.ndarray:
    """Bed elevation (m) of the ridge across the tank at along-tank positions x (m)."""
    s = np.clip((x - 0.5 * width) / (0.5 * hill_width), -1.0, 1.0)
    return hill_height * np.cos(0.5 * np.pi * s) ** 2


def build_geometry(config: ShallowWaterConfig, solver: SolverConfig) -> ShallowGeometry:
    nx, ny = solver.nx, solver.ny
    xc = np.linspace(0.0, solver.width, nx + 1)
    bed = np.repeat(bed_profile(xc, solver.width, config.hill_height, config.hill_width)[None, :], ny + 1, axis=0)
    yc = (np.arange(ny) + 0.5) * solver.height / ny
    region = np.minimum((yc / solver.height * config.sources).astype(np.int64), config.sources - 1)
    return ShallowGeometry(nx, ny, solver.width, solver.height, bed, region, config.sources)


class ShallowWaterScene(SceneBase):
    """B episodes of the shallow-water task (module docstring), behind the scene protocol
    (``fluidrl.scenes.protocol``) as the 2D scenes are: reset, step, observe, reward terms and
    events, metrics.

    Per-member state: ``ball_state`` (B, 6) position (x, y, z) and velocity, m and m/s;
    ``target`` (B, 3) (x*, y*, z*), m; the solver holds the water and the source depths.
    """

    reward_kind = "shallow_water"
    task_metric = "success"
    """Crossed x* within success_tolerance of y* (0/1)."""
    lower_is_better = False
    binary_metrics = ("success",)
    field_channels = 3
    """The field observation is (field_channels, ny, nx): the depth h and the velocity (u, v)."""
    draws_frames = False
    """It draws in 3D, into a recording only (:meth:`draw`)."""

    def __init__(self, config: ShallowWaterConfig, reward, solver: SolverConfig, batch: int = 1):
        # the scheme's own rules are the solver's constructor's
        numerics = self.check_scene(config, reward, solver)
        self.config, self.reward_weights, self.solver_config = config, reward, solver
        self.batch = batch
        self.width, self.height, self.dt = solver.width, solver.height, solver.dt
        self.action_size = self.actions(config).size
        self.geometry = build_geometry(config, solver)
        self.sim = ShallowWaterSolver(self.geometry, numerics, batch, name=config.name, dump_dir=solver.blowup.dump_dir)
        self.g = solver.gravity
        self.draft = config.ball.equilibrium_draft()
        self.ball_state = np.zeros((batch, 6))
        self.target = np.zeros((batch, 3))
        self.step_index = np.zeros(batch, dtype=np.int64)
        self.rngs = [np.random.default_rng([UNSEEDED_TAG, k]) for k in range(batch)]
        self.done = np.zeros(batch, dtype=bool)
        self.last_terms: dict[str, np.ndarray] = {}
        self.episode_return = np.zeros((batch, 1))
        self.substeps = np.zeros(batch, dtype=np.int64)
        """(B,) solver sub-steps of the last env step."""
        self.spilled = np.zeros(batch)
        """(B,) water spilled over the walls this episode, m^3."""
        self._crossed = np.zeros(batch, dtype=bool)
        self._cross_distance = np.full(batch, np.nan)
        self._max_x = np.zeros(batch)
        bed = self.sim.bed
        self._bed_grad = np.gradient(bed, self.sim.dy, self.sim.dx)   # (d/dy, d/dx), (ny, nx) each
        self._planner_state = None

    @classmethod
    def solver_spec(cls, config: ShallowWaterConfig, solver: SolverConfig) -> ShallowNumerics:
        """The scheme's numerics, once the grid holds the sources, the hill and the ball and g > 0."""
        _check(solver.nx >= 8 and solver.ny >= 8, "solver.nx", ">= 8 cells on each side (solver.ny too)", solver.nx)
        _check(solver.ny >= config.sources, "solver.ny", f">= scene.sources={config.sources} (a row per source)",
               solver.ny)
        if solver.width <= config.hill_width or solver.height <= 2 * config.ball.radius:
            raise ConfigError(f"solver.width x solver.height = {solver.width:g} x {solver.height:g} m cannot hold the "
                              f"hill (scene.hill_width={config.hill_width:g}) and the ball (scene=shallow_water sets "
                              "2.5 x 1.5 m)")
        # the solver's gravity is the scheme's, named by the key that sets it
        _check(solver.gravity > 0.0, "solver.gravity", "> 0 m/s^2 for shallow water (the waves' speed is sqrt(g h))",
               solver.gravity)
        return cls.numerics(config, solver)

    @classmethod
    def check_solver(cls, solver: SolverConfig, spec: ShallowNumerics) -> None:
        ShallowWaterSolver.check(spec, solver.nx)

    @classmethod
    def evaluation_configs(cls, config: ShallowWaterConfig) -> dict:
        """Trained on fixed targets (Section 5.4), the scene is scored on fresh ones, and on the
        training targets under ``targets_`` (evaluation member b has training member b's target)."""
        if not config.fixed_targets:
            return {"": config}
        return {"": replace(config, fixed_targets=False), "targets_": config}

    @classmethod
    def actions(cls, config: ShallowWaterConfig) -> Actions:
        return Actions(config.sources, "source depths")

    @classmethod
    def kernels_cached(cls, config: ShallowWaterConfig) -> bool:
        """True: the shallow-water kernels are not among those a command announces compiling
        (``fluidrl.solver.step_kernel_cached`` knows the 2D step kernels)."""
        return True

    @staticmethod
    def numerics(config: ShallowWaterConfig, solver: SolverConfig) -> ShallowNumerics:
        """The scheme's numerics: the scene's, with the solver section's g."""
        return ShallowNumerics(**{**vars(config.numerics), "gravity": solver.gravity})

    # ------------------------------------------------------------------------------------------
    # episodes
    # ------------------------------------------------------------------------------------------
    def reset(self, members=None, seeds=None) -> None:
        idx = np.arange(self.batch) if members is None else np.atleast_1d(np.asarray(members, dtype=np.int64))
        seeds = [None] * len(idx) if seeds is None else list(seeds)
        c = self.config
        self.sim.set_still(idx, c.initial_depth)
        for n, b in enumerate(idx):
            if seeds[n] is not None:
                self.rngs[b] = np.random.default_rng(seeds[n])
            rng = self.rngs[b]
            x0, x1, y0, y1 = c.init_box
            self.ball_state[b] = (rng.uniform(x0, x1), rng.uniform(y0, y1),
                                  c.initial_depth + c.ball.radius - self.draft, 0.0, 0.0, 0.0)
            trng = np.random.default_rng([c.target_seed, int(b)]) if c.fixed_targets else rng
            tx0, tx1, ty0, ty1 = c.target_box
            self.target[b] = (trng.uniform(tx0, tx1), trng.uniform(ty0, ty1), c.initial_depth)
        self.sim.source_depth[idx] = c.initial_depth
        self.step_index[idx] = 0
        self.done[idx] = False
        self.episode_return[idx] = 0.0
        self._crossed[idx] = False
        self.spilled[idx] = 0.0
        self._cross_distance[idx] = np.nan
        self._max_x[idx] = self.ball_state[idx, 0]

    def depths_of(self, action: np.ndarray) -> np.ndarray:
        """Imposed depths (B, K), m, of actions (B, K) in [-1, 1]."""
        c = self.config
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(self.batch, -1), -1.0, 1.0)
        return c.source_min + 0.5 * (a + 1.0) * (c.source_max - c.source_min)

    def idle_action(self) -> np.ndarray:
        """(K,) the action that imposes the rest depth (the sources neither fill nor drain)."""
        c = self.config
        a = 2.0 * (c.initial_depth - c.source_min) / max(c.source_max - c.source_min, 1e-12) - 1.0
        return np.full(c.sources, np.clip(a, -1.0, 1.0))

    def step(self, action: np.ndarray) -> StepResult:
        """Advance every member one env step with actions (B, 1, K) or (B, K)."""
        self.sim.source_depth[:] = self.depths_of(action)
        x_before = self.ball_state[:, 0].copy()
        self.substeps = self.sim.step(self.dt).copy()
        # water that runs up above the walls spills over them (measured: the flood over the crest runs up
        # the right wall to ~0.95 m at the source depth's maximum, 0.75 m)
        spill = np.maximum(self.sim.surface - self.config.tank_depth, 0.0)
        self.spilled += spill.sum(axis=(1, 2)) * self.sim.dx * self.sim.dy
        self.sim.surface[:] -= spill
        advance_ball(self, self.dt)
        self.step_index += 1
        x_star = self.target[:, 0]
        crossed = ~self._crossed & (x_before < x_star) & (self.ball_state[:, 0] >= x_star)
        distance = self.ball_state[:, 1] - self.target[:, 1]
        self._cross_distance = np.where(crossed, np.abs(distance), self._cross_distance)
        self._crossed |= crossed
        self._max_x = np.maximum(self._max_x, self.ball_state[:, 0])
        terms = shallow_water_terms(self.reward_weights, crossed, distance)
        terms = {k: v.reshape(self.batch, 1).astype(np.float64) for k, v in terms.items()}
        reward = sum(terms.values())
        terminated = crossed.copy()
        truncated = (self.step_index >= self.config.steps) & ~terminated
        self.episode_return += reward
        self.done = terminated | truncated
        self.last_terms = terms
        events = {"cross": crossed * 1.0}
        return StepResult(terms, reward, terminated, truncated, events)

    def episode_metrics(self, b: int) -> dict[str, float]:
        """return, steps; success (0/1): crossed x* within success_tolerance of y*; crossed (0/1);
        cross_distance |y - y*| at the crossing, m (absent without one); progress: the furthest x
        reached, m."""
        m = {"return": float(self.episode_return[b, 0]), "steps": float(self.step_index[b])}
        crossed = bool(self._crossed[b])
        m["success"] = float(crossed and self._cross_distance[b] <= self.config.success_tolerance)
        m["crossed"] = float(crossed)
        if crossed:
            m["cross_distance"] = float(self._cross_distance[b])
        m["progress"] = float(self._max_x[b])
        return m

    # ------------------------------------------------------------------------------------------
    # observation
    # ------------------------------------------------------------------------------------------
    def feature_size(self) -> int:
        return 6 + self.config.sources + 3

    def observe(self, agent: int = 0) -> dict[str, np.ndarray]:
        """``features``: (B, 14) float32: the ball's (x, y, z, v_x, v_y, v_z), m and m/s, the K
        imposed depths, m, the target (x*, y*, z*), m; ``field`` (observation "field"): (B, 3, ny,
        nx) float32 depth h (m) and velocity (u, v) (m/s) at cell centres, row 0 at y = 0."""
        obs = {}
        if self.config.observation == "field":
            u, v = self.sim.velocity()
            obs["field"] = np.ascontiguousarray(np.stack([self.sim.depth, u, v], axis=1), dtype=np.float32)
        obs["features"] = np.concatenate([self.ball_state, self.sim.source_depth, self.target],
                                         axis=1).astype(np.float32)
        return obs

    def markers(self, b: int) -> dict[str, np.ndarray]:
        return {"target": self.target[b:b + 1, :2]}

    def draw(self, log, member: int = 0) -> None:
        """The terrain, the water, the ball, the sources and the target in 3D (``fluidrl.scenes.record``)."""
        from fluidrl.scenes.record import log_shallow_frame

        log_shallow_frame(log, self, member)

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """The scripted baseline of ``fluidrl.scenes.scripted_shallow``."""
        from fluidrl.scenes.scripted_shallow import scripted_sources

        return scripted_sources(self)


def advance_ball(scene: ShallowWaterScene, dt: float) -> None:
    """Move every member's ball through one env step of dt s on the water now in the solver
    (explicit sub-steps of ``ball.substep``; forces in the module docstring)."""
    ball = scene.config.ball
    R, ratio, cd, mu, g = ball.radius, ball.density_ratio, ball.drag_coefficient, ball.friction, scene.g
    ca = ball.added_mass
    m = ratio * ball.volume              # mass per unit fluid density, m^3
    n = max(1, math.ceil(dt / ball.substep - 1e-9))
    h_dt = dt / n
    st = scene.ball_state
    sim = scene.sim
    W, H = scene.width, scene.height
    gy, gx = scene._bed_grad
    for _ in range(n):
        s = sim.sample(st[:, :3])          # h, w, u, v, dw/dx, dw/dy
        h, w = s[:, 0], s[:, 1]
        wet = h > 1e-6
        i = np.clip((st[:, 0] / sim.dx).astype(np.int64), 0, sim.nx - 1)
        j = np.clip((st[:, 1] / sim.dy).astype(np.int64), 0, sim.ny - 1)
        bed = w - h
        bottom = st[:, 2] - R
        d = np.clip(np.where(wet, w - bottom, 0.0), 0.0, 2 * R)
        v_sub = np.pi * d * d * (3 * R - d) / 3.0
        # submerged cross-section (circular segment of depth d) and waterline area
        c = np.clip((R - d) / R, -1.0, 1.0)
        a_side = R * R * (np.arccos(c) - c * np.sqrt(1.0 - c * c))
        a_top = np.pi * np.clip(2 * R * d - d * d, 0.0, None)
        du, dv = s[:, 2] - st[:, 3], s[:, 3] - st[:, 4]
        rel = np.hypot(du, dv)
        # Morison: the flow's acceleration -g grad w acts on the displaced water and its added mass
        fx = -(1.0 + ca) * g * v_sub * s[:, 4] + 0.5 * cd * a_side * rel * du
        fy = -(1.0 + ca) * g * v_sub * s[:, 5] + 0.5 * cd * a_side * rel * dv
        fz = g * v_sub - m * g - 0.5 * cd * a_top * np.abs(st[:, 5]) * st[:, 5]
        # on the bed: the bed's normal force (weight less buoyancy) pushes down its slope; friction
        on_bed = bottom <= bed + 1e-9
        normal = np.where(on_bed, np.maximum(m * g - g * v_sub, 0.0), 0.0)
        fx -= normal * gx[j, i]
        fy -= normal * gy[j, i]
        inertia = m + ca * v_sub
        st[:, 3] += h_dt * fx / inertia
        st[:, 4] += h_dt * fy / inertia
        st[:, 5] += h_dt * fz / inertia
        speed = np.hypot(st[:, 3], st[:, 4])
        slow = np.where(speed > 0.0, np.maximum(0.0, 1.0 - mu * normal / m * h_dt / np.maximum(speed, 1e-12)), 1.0)
        st[:, 3:5] *= slow[:, None]
        st[:, :3] += h_dt * st[:, 3:]
        # the bed and the walls
        s2 = sim.sample(st[:, :3])
        floor = s2[:, 1] - s2[:, 0] + R
        low = st[:, 2] < floor
        st[low, 2] = floor[low]
        st[low, 5] = np.maximum(st[low, 5], 0.0)
        for k, lim in ((0, W), (1, H)):
            lo, hi = st[:, k] < R, st[:, k] > lim - R
            st[lo, k], st[hi, k] = R, lim - R
            st[lo, 3 + k] = np.maximum(st[lo, 3 + k], 0.0)
            st[hi, 3 + k] = np.minimum(st[hi, 3 + k], 0.0)
