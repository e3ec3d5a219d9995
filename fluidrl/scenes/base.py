"""What every 2D scene shares (the protocol of every scene is ``fluidrl.scenes.protocol``): the
config schema, batched episodes over one BatchSolver, the jets' kinematics, contact events,
observations (with the mirrored view of a second player) and task metrics.

A :class:`Scene` steps B simulations of one task together. Data flows one way: the typed scene
and reward configs build the :class:`~fluidrl.solver.spec.FlowSpec`, the solver steps it, and the
scene reads its state back into observations, reward terms, events and metrics. Subclasses (one
file per task) add the geometry, the reward, the termination rules and the metrics.

Frames and units: world metres, x right, y up, angles radians counter-clockwise (configs give
degrees). Actions are per jet, (B, J, 3) in [-1, 1]: track acceleration, tilt acceleration and
on/off (see ``fluidrl.scenes.jets``); a player's action is in its own (possibly mirrored) frame.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from fluidrl.scenes.jets import JetEntry, JetLimits, JetTrack, advance_jets, resolve_jets
from fluidrl.scenes.protocol import MAX_STEPS, UNSEEDED_TAG, Actions, SceneBase, StepResult
from fluidrl.solver import BatchSolver, SolverConfig, step_kernel_cached
from fluidrl.solver.config import ConfigError, _check, check_stability
from fluidrl.solver.spec import SIDES, BodySpec, Boundary, Box, FlowSpec, LiquidSpec

__all__ = ["MAX_STEPS", "UNSEEDED_TAG", "Scene", "SceneConfig", "StepResult", "TwoPlayerScene"]

FLUIDS = ("smoke", "liquid")
OBSERVATIONS = ("field", "low_dim")
JET_ACTIONS = Actions(3, "track, tilt, on/off")
"""A player's action in a 2D scene: track acceleration, tilt acceleration, on/off (> 0)."""


@dataclass
class SceneConfig:
    """Fields every scene has; ``conf/scene/*.yaml`` set them (task fields are in the subclasses)."""

    kind: str = "balance"
    """balance | winwin | zerosum | music: which scene class reads this config."""
    name: str = "scene"
    """Names the scene in logs, dumps and error messages."""
    fluid: str = "smoke"
    """smoke (the domain is full of one fluid) or liquid (a free surface under air)."""
    body: BodySpec = field(default_factory=BodySpec)
    jet_defaults: JetTrack = field(default_factory=JetTrack)
    """What the jets share: the value of every field a ``jets`` entry leaves unset."""
    jets: list[JetEntry] = field(default_factory=lambda: [JetEntry()])
    """One entry per jet, naming only what differs from ``jet_defaults`` (a complete
    :class:`JetTrack` is taken as it is); construction completes them, so that after it every
    item is a :class:`JetTrack`."""
    steps: int = 500
    """N, steps per trajectory (paper Table 2: 500); an episode is truncated after it."""
    left: str = "wall"
    right: str = "wall"
    bottom: str = "wall"
    top: str = "wall"
    """Kinds of the domain sides: wall | open | periodic."""
    liquid_depth: float = 0.3
    """Liquid only: initial pool depth, m."""
    drains: list[Box] = field(default_factory=list)
    """Liquid only: regions emptied every step, so the jets cannot fill the tank."""
    max_liquid_volume: float = 0.0
    """Liquid only: the volume (m^2) at which the jets' spouts close until it falls (0: never);
    ``LiquidSpec.max_volume``."""
    init_box: list[float] = field(default_factory=lambda: [2.5, 2.5, 1.5, 1.5])
    """[x0, x1, y0, y1]: the body's initial centre is uniform in this box, m."""
    init_speed: float = 0.0
    """The body's initial speed is uniform in [0, init_speed] m/s, in a uniform direction."""
    init_angle: float = 0.0
    """The body's initial angle is uniform in [-init_angle, init_angle] degrees."""
    jet_jitter: float = 0.0
    """Each jet starts uniform in start +- jet_jitter m (clamped to its track)."""
    observation: str = "field"
    """field: the velocity field and the features (Section 4.1); low_dim: the features alone."""

    def __post_init__(self) -> None:
        self.jets, self._jets_inherited = resolve_jets(self.jet_defaults, self.jets)

    def validate(self, width: float, height: float) -> None:
        # first: the rules below read the body's size
        self.body.validate("scene.body")
        _check(self.fluid in FLUIDS, "scene.fluid", f"one of {FLUIDS}", self.fluid)
        _check(self.observation in OBSERVATIONS, "scene.observation", f"one of {OBSERVATIONS}", self.observation)
        _check(1 <= self.steps <= MAX_STEPS, "scene.steps", "in [1, 1e5]", self.steps)
        _check(1 <= len(self.jets) <= 8, "scene.jets", "one to 8 jets", len(self.jets))
        for k, (jet, inherited) in enumerate(zip(self.jets, self._jets_inherited)):
            key = f"scene.jets[{k}]"
            try:
                jet.validate(key, width if jet.side in ("bottom", "top") else height)
            except ConfigError as exc:
                # a value the jet took from jet_defaults is changed there, not in the entry
                name = str(exc).partition(" ")[0].removeprefix(f"{key}.")
                if name not in inherited:
                    raise
                raise ConfigError(f"scene.jet_defaults.{name} (of {key}){str(exc)[len(key) + len(name) + 1:]}") from None
        b = self.init_box
        rb = self.body.bounding_radius
        _check(len(b) == 4 and b[0] <= b[1] and b[2] <= b[3], "scene.init_box", "[x0, x1, y0, y1] with x0 <= x1, y0 <= y1", b)
        _check(rb <= b[0] and b[1] <= width - rb and rb <= b[2] and b[3] <= height - rb, "scene.init_box",
               f"inside the domain by the body's bounding radius {rb:.3g} m", b)
        _check(self.init_speed >= 0.0, "scene.init_speed", ">= 0 m/s", self.init_speed)
        _check(0.0 <= self.init_angle <= 180.0, "scene.init_angle", "in [0, 180] degrees", self.init_angle)
        _check(self.jet_jitter >= 0.0, "scene.jet_jitter", ">= 0 m", self.jet_jitter)
        if self.fluid == "liquid":
            _check(0.0 < self.liquid_depth < height, "scene.liquid_depth", f"in (0, {height:g}) m", self.liquid_depth)


class Scene(SceneBase, abstract=True):
    """B episodes of one task on one batched solver.

    Args:
        config: the scene (a subclass of :class:`SceneConfig` matching the scene class).
        reward: the reward weights (``fluidrl.scenes.rewards``).
        solver: grid and numerics (a liquid scene needs ``conf/solver/liquid.yaml``).
        batch: B.

    Per-member state (arrays over B): ``jet_state`` (B, J, 4) and ``jet_on`` (B, J), the solver's
    own arrays (``BatchSolver.jet_state``, ``BatchSolver.jet_on``: the solver steps with what F_I
    writes into them, in place), ``step_index`` (B,), the episode's metric accumulators; the solver
    holds the fluid and the body.
    """

    field_channels = 2
    """The field observation is (field_channels, ny, nx): the cell-centred velocity (u, v)."""
    draws_frames = True

    def __init__(self, config: SceneConfig, reward, solver: SolverConfig, batch: int = 1):
        # the solver's own rules are its constructor's
        self.flow = self.check_scene(config, reward, solver)
        self.config, self.reward_weights, self.solver_config = config, reward, solver
        self.batch = batch
        self.action_size = self.actions(config).size
        self.width, self.height, self.dt = solver.width, solver.height, solver.dt
        self.sim = BatchSolver(solver, self.flow, batch)
        periodic = {"bottom": self.width, "top": self.width} if config.left == "periodic" else {}
        self.limits = JetLimits.of(config.jets, periodic)
        self.step_index = np.zeros(batch, dtype=np.int64)
        # Tagged seeds: a member that is never given a seed cannot replay an evaluation episode,
        # which starts from default_rng(<int>) (``fluidrl.scenes.evaluate``).
        self.rngs = [np.random.default_rng([UNSEEDED_TAG, k]) for k in range(batch)]
        self.episode_seeds = np.full(batch, -1, dtype=np.int64)
        """(B,) the seed each member's episode started from (-1: continued its generator)."""
        self._touched = np.zeros_like(self.sim.contact_touched)
        self.targets = self.flow.contact_targets
        self.done = np.zeros(batch, dtype=bool)
        self.last_terms: dict[str, np.ndarray] = {}
        self.episode_return = np.zeros((batch, self.n_agents))
        self._jet_on_steps = np.zeros(batch)

    @property
    def jet_state(self) -> np.ndarray:
        """(B, J, 4) position along the side (m), its rate (m/s), tilt (rad), its rate (rad/s):
        the solver's ``jet_state``, which F_I writes in place."""
        return self.sim.jet_state

    @property
    def jet_on(self) -> np.ndarray:
        """(B, J) 0/1: the solver's ``jet_on``."""
        return self.sim.jet_on

    @classmethod
    def solver_spec(cls, config: SceneConfig, solver: SolverConfig) -> FlowSpec:
        """The scene's flow, its fastest jet or initial body speed within the stability limit."""
        flow = cls.flow_spec(config, solver)
        speeds = [(f"scene.jets[{k}].speed", jet.speed) for k, jet in enumerate(config.jets)]
        speeds.append(("scene.init_speed", config.init_speed))
        source, speed = max(speeds, key=lambda s: s[1])
        check_stability(solver, speed, source)
        return flow

    @classmethod
    def check_solver(cls, solver: SolverConfig, spec: FlowSpec) -> None:
        BatchSolver.check(solver, spec)

    @classmethod
    def actions(cls, config: SceneConfig) -> Actions:
        return JET_ACTIONS

    @classmethod
    def kernels_cached(cls, config: SceneConfig) -> bool:
        return step_kernel_cached(config.fluid == "liquid")

    # ------------------------------------------------------------------------------------------
    # geometry: subclasses add obstacles and task state
    # ------------------------------------------------------------------------------------------
    @classmethod
    def flow_spec(cls, config: SceneConfig, solver: SolverConfig) -> FlowSpec:
        """Boundaries, jets, body, liquid and the obstacles of :meth:`obstacles`."""
        c = config
        sides = {s: Boundary(kind=getattr(c, s)) for s in SIDES}
        liquid = (LiquidSpec(depth=c.liquid_depth, drains=list(c.drains), max_volume=c.max_liquid_volume)
                  if c.fluid == "liquid" else None)
        return FlowSpec(**sides, obstacles=cls.obstacles(config, solver.width), jets=[j.spec() for j in c.jets],
                        body=dataclasses.replace(c.body), liquid=liquid, name=c.name)

    @classmethod
    def obstacles(cls, config: SceneConfig, width: float) -> list:
        """The scene's static solids in a domain ``width`` m wide."""
        return []

    # ------------------------------------------------------------------------------------------
    # episodes
    # ------------------------------------------------------------------------------------------
    def reset(self, members=None, seeds=None) -> None:
        """Start new episodes in ``members`` (default all), each from its own seed.

        Args:
            members: indices into the batch.
            seeds: one int (or None: continue that member's generator) per member.
        """
        idx = np.arange(self.batch) if members is None else np.atleast_1d(np.asarray(members, dtype=np.int64))
        seeds = [None] * len(idx) if seeds is None else list(seeds)
        c = self.config
        body = np.zeros((len(idx), 6))
        start = np.zeros((len(idx), len(c.jets)))
        for n, b in enumerate(idx):
            if seeds[n] is not None:
                self.rngs[b] = np.random.default_rng(seeds[n])
            self.episode_seeds[b] = -1 if seeds[n] is None else seeds[n]
            rng = self.rngs[b]
            x0, x1, y0, y1 = c.init_box
            body[n, 0], body[n, 1] = rng.uniform(x0, x1), rng.uniform(y0, y1)
            body[n, 2] = np.radians(rng.uniform(-c.init_angle, c.init_angle))
            speed, heading = rng.uniform(0.0, c.init_speed), rng.uniform(0.0, 2.0 * np.pi)
            body[n, 3:5] = speed * np.cos(heading), speed * np.sin(heading)
            for k, jet in enumerate(c.jets):
                start[n, k] = np.clip(jet.start + rng.uniform(-c.jet_jitter, c.jet_jitter), *jet.track)
        self.sim.reset_members(idx, body_state=body)
        self.step_index[idx] = 0
        self._touched[idx] = 0.0
        self.done[idx] = False
        self.episode_return[idx] = 0.0
        self._jet_on_steps[idx] = 0.0
        self.reset_task(idx)
        # last: every reset of a solver member (reset_task may reset one again, from a moved body)
        # puts its jet arrays back to their construction values
        self.jet_state[idx] = 0.0
        self.jet_state[idx, :, 0] = start
        self.jet_on[idx] = 0.0

    def reset_task(self, idx: np.ndarray) -> None:
        """Task state and metric accumulators of new episodes (after the body is placed; the jets
        are placed after it)."""

    def step(self, action: np.ndarray) -> StepResult:
        """Advance every member one step with per-jet world-frame actions (B, J, 3)."""
        action = np.asarray(action, dtype=np.float64).reshape(self.jet_state.shape[0], -1, 3)
        self.jet_state[...], self.jet_on[...] = advance_jets(self.jet_state, action, self.limits, self.dt)
        self.sim.step()
        self.step_index += 1
        self._jet_on_steps += self.jet_on.mean(axis=1)
        touched = self.sim.contact_touched
        onset = (touched > 0.0) & ~(self._touched > 0.0)
        self._touched = touched.copy()
        events = {f"touch_{name}": onset[:, k].astype(np.float64) for k, name in enumerate(self.targets)}
        terms, terminated = self.task_step(events)
        terms = {k: np.broadcast_to(v.reshape(self.batch, -1), (self.batch, self.n_agents)).astype(np.float64)
                 for k, v in terms.items()}
        reward = sum(terms.values())
        truncated = (self.step_index >= self.config.steps) & ~terminated
        self.episode_return += reward
        self.done = terminated | truncated
        self.last_terms = terms
        return StepResult(terms, reward, terminated, truncated, events)

    def task_step(self, events: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Reward terms ((B,) or (B, n_agents) each) and terminated (B,) after a solver step;
        updates the task state, the events dict (adds its own) and the metric accumulators."""
        raise NotImplementedError

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """The scripted baseline's (B, 3) action for a player, in its own frame."""
        raise NotImplementedError(f"scene kind {self.config.kind!r} has no scripted controller")

    def episode_metrics(self, b: int) -> dict[str, float]:
        """The task metrics of member b's episode so far (read when it ends); ``jet_on``: the share
        of its steps the jets fired (the mean over the jets)."""
        steps = float(self.step_index[b])
        return {"return": float(self.episode_return[b].mean()), "steps": steps,
                "jet_on": float(self._jet_on_steps[b] / max(steps, 1.0))}

    # ------------------------------------------------------------------------------------------
    # observations
    # ------------------------------------------------------------------------------------------
    def task_features(self, agent: int) -> np.ndarray:
        """(B, K) task features of a player (targets, note, ...); none by default."""
        return np.zeros((self.batch, 0))

    def own_jets(self, agent: int) -> list[int]:
        """Indices of the jets a player controls (and observes)."""
        return list(range(len(self.config.jets)))

    def feature_size(self) -> int:
        return 7 + 4 * len(self.own_jets(0)) + self.task_features(0).shape[1]

    def idle_action(self) -> np.ndarray:
        """(3,) a player's action that holds its jet still and off."""
        return np.array([0.0, 0.0, -1.0])

    def observe(self, agent: int = 0) -> dict[str, np.ndarray]:
        """A player's observation (paper Sections 3.1, 4.1) in its own frame.

        Returns:
            ``features``: (B, F) float32, the rigid state (c_x, c_y, v_x, v_y, omega, cos theta,
            sin theta), then per own jet (s, s_dot, beta, beta_dot) in SI units and radians,
            then the task features;
            ``field`` (observation "field" only): (B, 2, ny, nx) float32 cell-centred velocity,
            m/s, channels (u, v), row 0 at the floor; zero outside a liquid.
        """
        jets = self.jet_state[:, self.own_jets(agent)].reshape(self.batch, -1)
        obs = {}
        if self.config.observation == "field":
            obs["field"] = self.sim.observed_field()
        obs["features"] = np.concatenate([_rigid_features(self.sim.body_state), jets, self.task_features(agent)],
                                         axis=1).astype(np.float32)
        return obs

    def to_world_action(self, agent: int, action: np.ndarray) -> np.ndarray:
        """A player's (B, len(own_jets), 3) action in its frame, as world-frame per-jet actions."""
        return action

    def draw(self, log, member: int = 0) -> None:
        """The solver's frame, the static solids and the markers (``fluidrl.scenes.record``)."""
        from fluidrl.scenes.record import log_flow_frame

        log_flow_frame(log, self, member)


class TwoPlayerScene(Scene, abstract=True):
    """A ball game: player 0 (left) and player 1 (right) each control one jet; player 1 sees and
    acts in the scene mirrored about x = W / 2, so that one network serves both (Section 5.2).

    Mirroring maps x to W - x and flips the x velocity, the spin, the angle and every tilt (a
    counter-clockwise tilt becomes clockwise); a floor jet's position maps to W - s and its rate
    flips, a side-wall jet's height is kept. Player k's own jet is jet k, and jet 1 mirrored is
    where jet 0 would be.
    """

    n_agents = 2
    agent_names = ("left", "right")

    def own_jets(self, agent: int) -> list[int]:
        return [agent]

    def _along_sign(self, k: int) -> float:
        return -1.0 if self.config.jets[k].side in ("bottom", "top") else 1.0

    def mirror_jet_state(self, state: np.ndarray, k: int) -> np.ndarray:
        """(B, 4) state of jet k as seen in the mirrored frame."""
        out = state.copy()
        sgn = self._along_sign(k)
        if sgn < 0:
            out[:, 0] = self.width - state[:, 0]
        out[:, 1] = sgn * state[:, 1]
        out[:, 2:] = -state[:, 2:]
        return out

    def own_frame(self, agent: int) -> tuple[np.ndarray, np.ndarray]:
        """The body state (B, 6) and the player's own jet state (B, 4) in its own frame (player 1:
        mirrored about x = W/2, which maps it onto the left player's half)."""
        st = self.sim.body_state.copy()
        jet = self.jet_state[:, agent].copy()
        if agent == 1:
            st[:, 0] = self.width - st[:, 0]
            st[:, 2:4] = -st[:, 2:4]      # angle, v_x
            st[:, 5] = -st[:, 5]          # spin
            jet = self.mirror_jet_state(jet, 1)
        return st, jet

    def observe(self, agent: int = 0) -> dict[str, np.ndarray]:
        obs = super().observe(0)
        return obs if agent == 0 else self.mirrored(obs)

    def mirrored(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Player 1's observation from player 0's (``observe(0)``, not modified): the field
        flipped in x with u negated, the features in the mirrored frame."""
        obs = dict(obs)
        st, jet = self.own_frame(1)
        obs["features"] = np.concatenate([_rigid_features(st), jet, self.task_features(1)], axis=1).astype(np.float32)
        if "field" in obs:
            f = obs["field"][..., ::-1].copy()
            f[:, 0] *= -1.0
            obs["field"] = f
        return obs

    def to_world_action(self, agent: int, action: np.ndarray) -> np.ndarray:
        if agent == 0:
            return action
        out = np.array(action, dtype=np.float64, copy=True)
        out[..., 0] *= self._along_sign(1)
        out[..., 1] *= -1.0
        return out

    def joint_action(self, actions: list[np.ndarray]) -> np.ndarray:
        """World-frame (B, 2, 3) from each player's (B, 3) action in its own frame."""
        return np.stack([self.to_world_action(k, np.asarray(a, dtype=np.float64).reshape(self.batch, 3))
                         for k, a in enumerate(actions)], axis=1)


def _rigid_features(st: np.ndarray) -> np.ndarray:
    """(B, 7) c_x, c_y, v_x, v_y, omega, cos theta, sin theta from body states (B, 6)."""
    return np.stack([st[:, 0], st[:, 1], st[:, 3], st[:, 4], st[:, 5], np.cos(st[:, 2]), np.sin(st[:, 2])], axis=1)
