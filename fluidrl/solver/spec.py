"""What a simulation contains: boundaries, static solids and jets (the scene's side of the contract).

A scene (or a user script, or a benchmark case) describes the flow with a :class:`FlowSpec`; the
solver decides its stage list and allocations from it. Everything is SI; angles are radians here
(configs give degrees and ``fluidrl.app`` converts).

Jet tilt convention: 0 points along the inward normal of the jet's side, positive tilt turns the
jet counter-clockwise (for a floor jet, tilt > 0 leans it towards -x). The jet *position* is the
coordinate along its side (x for bottom/top, y for left/right) of the spout centre.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fluidrl.solver.config import BOUNDARY_KINDS, JET_MODELS, SIDES, ConfigError, _check


@dataclass
class Boundary:
    """One side of the domain."""

    kind: str = "wall"
    """wall (solid), open (p = 0, fluid may leave and enter) or periodic (both sides of an axis)."""
    slip: bool = True
    """For walls: free-slip (True) or no-slip (False)."""
    wall_speed: float = 0.0
    """For no-slip walls: tangential wall speed in m/s (+x along bottom/top, +y along left/right)."""

    def validate(self, key: str) -> None:
        _check(self.kind in BOUNDARY_KINDS, f"{key}.kind", f"one of {BOUNDARY_KINDS}", self.kind)
        if self.wall_speed != 0.0:
            _check(self.kind == "wall" and not self.slip, f"{key}.wall_speed", "0 unless the side is a no-slip wall", self.wall_speed)


@dataclass
class Box:
    """Axis-aligned static solid rectangle (e.g. the guard-board, the ceiling pads), metres."""

    x0: float
    y0: float
    x1: float
    y1: float
    name: str = ""
    """Names the obstacle in contact events ("board", "pad3"); default "obstacle<k>"."""


@dataclass
class Disk:
    """Static solid disk, metres."""

    cx: float
    cy: float
    radius: float
    name: str = ""
    """Names the obstacle in contact events; default "obstacle<k>"."""


BODY_SHAPES = ("ball", "cross", "box")


@dataclass
class BodySpec:
    """A free rigid body moved only by the fluid's pressure, gravity and its contacts.

    Size and density are the scene's (``conf/body/*.yaml`` documents the chosen values); the
    initial state is run-time state of the solver (``BatchSolver.body_state``), set from
    ``position`` etc. at construction.
    """

    shape: str = "ball"
    """ball, cross (two perpendicular bars of equal length) or box (a square; the validation
    cases' floating box)."""
    radius: float = 0.25
    """Ball radius R, m."""
    side: float = 0.5
    """Box side length, m."""
    arm_length: float = 0.4
    """Cross: distance from the centre to a bar's tip, m."""
    arm_width: float = 0.16
    """Cross: full width of a bar, m."""
    density_ratio: float = 1.5
    """d_r / d_f (paper Table 2: 1.5; Table 4: 1.2)."""
    restitution: float = 0.5
    """Normal velocity kept (reversed) after an impact faster than rest_speed."""
    friction: float = 0.2
    """Coulomb friction coefficient of contacts."""
    rest_speed: float = 0.25
    """Impacts slower than this (m/s) are inelastic, so a resting body does not jitter."""
    mirror_sides: list[str] = field(default_factory=list)
    """Sides whose contact reflects the normal velocity exactly, without friction (the
    competitive game's ceiling)."""
    position: list[float] = field(default_factory=lambda: [2.5, 1.5])
    """Initial centre (x, y), m."""
    angle: float = 0.0
    """Initial angle, rad (counter-clockwise)."""
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """Initial velocity, m/s."""
    angular_velocity: float = 0.0
    """Initial angular velocity, rad/s (counter-clockwise)."""

    def validate(self, key: str = "scene.body") -> None:
        _check(self.shape in BODY_SHAPES, f"{key}.shape", f"one of {BODY_SHAPES}", self.shape)
        _check(self.radius > 0.0, f"{key}.radius", "> 0 m", self.radius)
        _check(self.side > 0.0, f"{key}.side", "> 0 m", self.side)
        _check(self.arm_length > 0.0, f"{key}.arm_length", "> 0 m", self.arm_length)
        _check(0.0 < self.arm_width < 2.0 * self.arm_length, f"{key}.arm_width",
               f"in (0, 2 arm_length = {2 * self.arm_length:g}) m", self.arm_width)
        _check(self.density_ratio > 0.0, f"{key}.density_ratio", "> 0", self.density_ratio)
        _check(0.0 <= self.restitution <= 1.0, f"{key}.restitution", "in [0, 1]", self.restitution)
        _check(self.friction >= 0.0, f"{key}.friction", ">= 0", self.friction)
        _check(self.rest_speed >= 0.0, f"{key}.rest_speed", ">= 0 m/s", self.rest_speed)
        for k, side in enumerate(self.mirror_sides):
            _check(side in SIDES, f"{key}.mirror_sides[{k}]", f"one of {SIDES}", side)
        _check(len(self.position) == 2, f"{key}.position", "a list [x, y] in m", self.position)
        _check(len(self.velocity) == 2, f"{key}.velocity", "a list [vx, vy] in m/s", self.velocity)

    @property
    def bars(self) -> tuple[float, float]:
        """(centre to bar tip, full bar width), m: the cross's bars; a box is the cross whose
        bars are both the square (the kernels draw both shapes the same way)."""
        if self.shape == "box":
            return 0.5 * self.side, self.side
        return self.arm_length, self.arm_width

    @property
    def bounding_radius(self) -> float:
        if self.shape == "ball":
            return self.radius
        a, w = self.bars
        return float(np.hypot(a, 0.5 * w))

    @property
    def half_thickness(self) -> float:
        return self.radius if self.shape == "ball" else 0.5 * self.bars[1]

    @property
    def area(self) -> float:
        """Exact area, m^2."""
        if self.shape == "ball":
            return float(np.pi * self.radius**2)
        a, w = self.bars
        L = 2.0 * a
        return 2.0 * L * w - w * w

    @property
    def inertia_per_mass(self) -> float:
        """Moment of inertia about the centre divided by the mass, m^2."""
        if self.shape == "ball":
            return 0.5 * self.radius**2
        a, w = self.bars
        L = 2.0 * a
        # two bars (each L x w, I = A (L^2 + w^2) / 12) minus the doubly counted centre square
        bar, sq = L * w, w * w
        inertia = 2.0 * bar * (L * L + w * w) / 12.0 - sq * (2.0 * w * w) / 12.0
        return inertia / self.area


@dataclass
class JetSpec:
    """A jet spout on a domain side.  Its position, tilt and on/off flag are run-time state."""

    side: str = "bottom"
    radius: float = 0.12
    """Spout radius r_jet in m (paper Table 2: 0.12)."""
    speed: float = 5.0
    """Jet speed in m/s when on."""
    model: str = "force"
    """force: the paper's wind template f(I) in a source region at the spout (Fig. 4), relaxing
    the fluid there towards the jet velocity with time constant ``force_tau``;
    inflow: the spout's boundary faces carry the jet velocity (needs an open side)."""
    source_depth: float = 0.24
    """Depth of the force model's source region into the domain, m."""
    force_tau: float = 0.02
    """Relaxation time of the force model in s (f = profile * (u_jet - u) / tau, integrated exactly per step)."""
    emit_density: float = 1.0
    """Smoke density the jet emits while on (0: none)."""

    def validate(self, key: str) -> None:
        _check(self.side in SIDES, f"{key}.side", f"one of {SIDES}", self.side)
        _check(self.radius > 0.0, f"{key}.radius", "> 0 m", self.radius)
        _check(self.speed >= 0.0, f"{key}.speed", ">= 0 m/s", self.speed)
        _check(self.model in JET_MODELS, f"{key}.model", f"one of {JET_MODELS}", self.model)
        _check(self.source_depth > 0.0, f"{key}.source_depth", "> 0 m", self.source_depth)
        _check(self.force_tau > 0.0, f"{key}.force_tau", "> 0 s", self.force_tau)
        _check(self.emit_density >= 0.0, f"{key}.emit_density", ">= 0", self.emit_density)


@dataclass
class LiquidSpec:
    """A liquid with a free surface under air (the air is a void at p = 0): where it starts,
    where it leaves. Jets of a liquid flow inject liquid with their velocity."""

    depth: float = 0.0
    """Initial pool depth above the floor, m (0: no pool)."""
    blocks: list = field(default_factory=list)
    """Initial liquid rectangles (Box), e.g. a dam-break column; united with the pool."""
    drains: list = field(default_factory=list)
    """Regions (Box, m) where liquid leaves the domain: every cell whose centre lies inside is
    emptied each step (a hole in the floor, say), so jets cannot fill the tank."""
    max_volume: float = 0.0
    """Liquid volume (m^2 of the 2D domain) at or above which the liquid jets' spouts close (a
    float valve; 0: never). Without it an inflow jet whose liquid the drains do not take fills the
    tank: with no air left the incompressible liquid has nowhere to put the inflow, and the
    pressure solve diverges."""

    def validate(self, width: float, height: float) -> None:
        _check(0.0 <= self.depth < height, "scene.liquid.depth", f"in [0, {height:g}) m", self.depth)
        for name in ("blocks", "drains"):
            for k, bx in enumerate(getattr(self, name)):
                if not isinstance(bx, Box):
                    raise ConfigError(f"scene.liquid.{name}[{k}] must be a Box, got {type(bx).__name__}")
                _check(bx.x1 > bx.x0 and bx.y1 > bx.y0, f"scene.liquid.{name}[{k}]",
                       "a box with x1 > x0 and y1 > y0", (bx.x0, bx.y0, bx.x1, bx.y1))
        _check(self.depth > 0.0 or bool(self.blocks), "scene.liquid", "a pool depth > 0 or at least one block",
               self.depth)
        _check(self.max_volume == 0.0 or self.depth * width < self.max_volume < width * height, "scene.max_liquid_volume",
               f"0 (no limit) or in ({self.depth * width:g}, {width * height:g}) m^2: above the initial pool, below "
               "the domain's area", self.max_volume)


@dataclass
class FlowSpec:
    """Boundaries, static solids, jets and the features the consumer needs."""

    left: Boundary = field(default_factory=Boundary)
    right: Boundary = field(default_factory=Boundary)
    bottom: Boundary = field(default_factory=Boundary)
    top: Boundary = field(default_factory=Boundary)
    obstacles: list = field(default_factory=list)
    """Static solids: a list of Box and Disk."""
    jets: list = field(default_factory=list)
    """A list of JetSpec."""
    body: BodySpec | None = None
    """The free rigid body, if any (two-way coupled)."""
    liquid: LiquidSpec | None = None
    """A liquid with a free surface (None: the domain is filled with one fluid, e.g. smoke)."""
    density: bool = False
    """Carry a passive smoke density (only when something reads it: a jet emits it, a logger shows it)."""
    name: str = "flow"
    """Named in error messages and dumps."""

    def validate(self, width: float | None = None, height: float | None = None) -> None:
        """Check every field; with the domain size (m) the liquid's geometry too."""
        for side in SIDES:
            getattr(self, side).validate(f"scene.{side}")
        for a, b in (("left", "right"), ("bottom", "top")):
            pa, pb = getattr(self, a).kind == "periodic", getattr(self, b).kind == "periodic"
            _check(pa == pb, f"scene.{b}.kind", f"periodic exactly when scene.{a}.kind is periodic", getattr(self, b).kind)
        for k, jet in enumerate(self.jets):
            jet.validate(f"scene.jets[{k}]")
            _check(getattr(self, jet.side).kind == "wall", f"scene.jets[{k}].side", "a wall side", jet.side)
        if any(j.model == "inflow" for j in self.jets) and not self.has_open_side and self.liquid is None:
            raise ConfigError(
                    "scene.jets: an inflow jet needs at least one open side (a closed box fed by inflow has no "
                    "divergence-free solution); set scene.<side>.kind=open or use jet model 'force'"
                )
        for k, ob in enumerate(self.obstacles):
            if not isinstance(ob, (Box, Disk)):
                raise ConfigError(f"scene.obstacles[{k}] must be a Box or a Disk, got {type(ob).__name__}")
        if self.body is not None:
            self.body.validate()
        if self.liquid is not None:
            _check(not self.density, "scene.density", "false for a liquid flow (the liquid carries no smoke)",
                   self.density)
            _check(not self.periodic_y, "scene.bottom.kind", "a wall or open side for a liquid (gravity needs a floor)",
                   self.bottom.kind)
            if width is not None and height is not None:
                self.liquid.validate(width, height)

    @property
    def contact_targets(self) -> list[str]:
        """Names of what a body can touch, in the order of the contact event arrays."""
        return list(SIDES) + [ob.name or f"obstacle{k}" for k, ob in enumerate(self.obstacles)]

    @property
    def periodic_x(self) -> bool:
        return self.left.kind == "periodic"

    @property
    def periodic_y(self) -> bool:
        return self.bottom.kind == "periodic"

    @property
    def has_open_side(self) -> bool:
        return any(getattr(self, s).kind == "open" for s in SIDES)
