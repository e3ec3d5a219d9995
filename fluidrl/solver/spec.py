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


@dataclass
class Disk:
    """Static solid disk, metres."""

    cx: float
    cy: float
    radius: float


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
    density: bool = False
    """Carry a passive smoke density (only when something reads it: a jet emits it, a logger shows it)."""
    name: str = "flow"
    """Named in error messages and dumps."""

    def validate(self) -> None:
        for side in SIDES:
            getattr(self, side).validate(f"scene.{side}")
        for a, b in (("left", "right"), ("bottom", "top")):
            pa, pb = getattr(self, a).kind == "periodic", getattr(self, b).kind == "periodic"
            _check(pa == pb, f"scene.{b}.kind", f"periodic exactly when scene.{a}.kind is periodic", getattr(self, b).kind)
        for k, jet in enumerate(self.jets):
            jet.validate(f"scene.jets[{k}]")
            _check(getattr(self, jet.side).kind == "wall", f"scene.jets[{k}].side", "a wall side", jet.side)
        if any(j.model == "inflow" for j in self.jets) and not self.has_open_side:
            raise ConfigError(
                    "scene.jets: an inflow jet needs at least one open side (a closed box fed by inflow has no "
                    "divergence-free solution); set scene.<side>.kind=open or use jet model 'force'"
                )
        for k, ob in enumerate(self.obstacles):
            if not isinstance(ob, (Box, Disk)):
                raise ConfigError(f"scene.obstacles[{k}] must be a Box or a Disk, got {type(ob).__name__}")

    @property
    def periodic_x(self) -> bool:
        return self.left.kind == "periodic"

    @property
    def periodic_y(self) -> bool:
        return self.bottom.kind == "periodic"

    @property
    def has_open_side(self) -> bool:
        return any(getattr(self, s).kind == "open" for s in SIDES)
