"""Typed solver configuration.

These dataclasses are the one schema for the solver: ``fluidrl.app`` registers them with Hydra's
ConfigStore (so an unknown key is refused by OmegaConf), and ``__post_init__`` checks every range,
raising :class:`ConfigError` with one line that names the key and the allowed range. The solver
itself never sees Hydra: it takes these objects.

Units are SI (m, s). Angles in configs are degrees.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

ADVECTION_SCHEMES = ("semi_lagrangian", "maccormack")
PRESSURE_METHODS = ("mgpcg", "mic0pcg")
VISCOSITY_METHODS = ("explicit", "implicit")
PRECISIONS = ("float64", "float32")
PRESSURE_SPLITS = ("trapezoidal", "plain")
BOUNDARY_KINDS = ("wall", "open", "periodic")
SIDES = ("left", "right", "bottom", "top")
JET_MODELS = ("force", "inflow")
BUOYANCY_MODES = ("reduced_gravity", "hydrostatic")


class ConfigError(ValueError):
    """A configuration value outside its allowed range; the message is one line naming the key."""


def _check(ok: bool, key: str, allowed: str, got) -> None:
    # inf passes every one-sided range (and nan none, but say why): a range is of finite numbers
    infinite = isinstance(got, float) and not math.isfinite(got)
    if not ok or infinite:
        raise ConfigError(f"{key} must be {'a finite number, ' if infinite else ''}{allowed}, got {got!r}")


def check_finite(obj, key: str) -> None:
    """Refuse an infinite or NaN number anywhere in a config: the fields of a dataclass, at any
    depth, and the items of its lists (``scene.init_box[2]``).

    Args:
        obj: A dataclass instance, a list, or a value.
        key: Where ``obj`` lives in the full config (``"solver"``; ``""`` for the top level).

    Raises:
        ConfigError: One line naming the first non-finite value's key.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            check_finite(getattr(obj, f.name), f"{key}.{f.name}" if key else f.name)
    elif isinstance(obj, (list, tuple)):
        for k, item in enumerate(obj):
            check_finite(item, f"{key}[{k}]")
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise ConfigError(f"{key} must be a finite number, got {obj!r}")


SHIPPED_CFL = 14.0 * 0.02 / (5.0 / 160)
"""The largest advective CFL number u dt / dx a shipped scene runs at: the 14 m/s jets of music
and the smoke balance scenes at dt 0.02 s on 160 x 96 cells of 5/160 m (8.96).
``tests/test_configs.py`` recomputes it from conf/scene/."""

TESTED_CFL = 2.0 * 18.0 * 0.02 / (5.0 / 160)
"""The largest CFL number the 10^4-step stress tests of docs/validation.md case 9 run at (23.04,
an 18 m/s jet at dt 0.04 s), at least twice SHIPPED_CFL:
configurations whose fastest jet or body would move further a step are refused."""


def check_stability(config: SolverConfig, speed: float, source: str) -> None:
    """Refuse a time step that moves the fastest flow further a step than the stress tests cover.

    Args:
        config: The solver configuration (its dt and grid spacing).
        speed: The fastest speed the flow is driven at, m/s (a jet's, a body's initial speed).
        source: The key that sets ``speed``, for the message (``"scene.jets[0].speed"``).

    Raises:
        ConfigError: One line naming ``solver.dt``, the CFL number and the largest tested dt.
    """
    cfl = speed * config.dt / config.dx
    if cfl > TESTED_CFL:
        dt_max = TESTED_CFL * config.dx / speed
        raise ConfigError(
            f"solver.dt={config.dt:g} s moves the flow {cfl:.3g} cells a step ({source}: {speed:g} m/s, dx "
            f"{config.dx:.4g} m), beyond the {TESTED_CFL:.4g} the stability stress test covers (docs/validation.md "
            f"case 9): solver.dt <= {dt_max:.3g} s on this grid")


@dataclass
class PressureConfig:
    """Pressure projection (variational, Batty et al. 2007)."""

    method: str = "mgpcg"
    """mgpcg: CG preconditioned by a symmetric multigrid V-cycle; mic0pcg: modified incomplete Cholesky."""
    tol: float = 1e-6
    """Stop when ||r||_2 / ||b||_2 <= tol, b = -divergence of the intermediate velocity."""
    max_iter: int = 500
    """CG iterations at most per solve."""
    mg_sweeps: int = 3
    """Damped-Jacobi sweeps before and (the same number) after each coarse correction."""
    mg_omega: float = 0.8
    """Jacobi damping factor."""
    mg_coarsest_cells: int = 96
    """Coarsen until a level has at most this many cells; that level is solved by a dense pseudo-inverse."""
    mg_precision: str = "float32"
    """Precision of the V-cycle's level arrays. The CG vectors (and so the tolerance reached) stay
    float64; a float32 preconditioner halves the V-cycle's memory traffic."""
    mic_tau: float = 0.97
    """MIC(0) modification parameter (0: plain IC(0), 1: fully modified)."""

    def __post_init__(self) -> None:
        _check(self.method in PRESSURE_METHODS, "solver.pressure.method", f"one of {PRESSURE_METHODS}", self.method)
        _check(0.0 < self.tol < 1.0, "solver.pressure.tol", "in (0, 1)", self.tol)
        _check(self.max_iter >= 1, "solver.pressure.max_iter", ">= 1", self.max_iter)
        _check(1 <= self.mg_sweeps <= 32, "solver.pressure.mg_sweeps", "in [1, 32]", self.mg_sweeps)
        _check(0.0 < self.mg_omega <= 1.0, "solver.pressure.mg_omega", "in (0, 1]", self.mg_omega)
        _check(4 <= self.mg_coarsest_cells <= 1024, "solver.pressure.mg_coarsest_cells", "in [4, 1024]", self.mg_coarsest_cells)
        _check(self.mg_precision in PRECISIONS, "solver.pressure.mg_precision", f"one of {PRECISIONS}", self.mg_precision)
        _check(0.0 <= self.mic_tau <= 1.0, "solver.pressure.mic_tau", "in [0, 1]", self.mic_tau)


@dataclass
class ViscosityConfig:
    """Optional viscosity (off when nu == 0, as in the paper): explicit substeps or an implicit solve."""

    nu: float = 0.0
    """Kinematic viscosity, m^2/s."""
    method: str = "implicit"
    """explicit: forward-Euler substeps, as many as keep the diffusion number nu dt_sub / dx^2 at
    most ``max_diffusion_number``; implicit: the theta-scheme solved by Jacobi-PCG to ``tol``."""
    max_diffusion_number: float = 0.2
    """explicit: the largest nu dt_sub / dx^2 of a substep, in (0, 1/4] (the stability limit of
    forward Euler on the 5-point Laplacian is 1/4)."""
    theta: float = 0.5
    """implicit: time weighting, 1 backward Euler, 0.5 Crank-Nicolson (second order)."""
    tol: float = 1e-10
    """implicit: relative residual for the Jacobi-preconditioned CG of each velocity component."""
    max_iter: int = 500

    def __post_init__(self) -> None:
        _check(self.nu >= 0.0, "solver.viscosity.nu", ">= 0 m^2/s", self.nu)
        _check(self.method in VISCOSITY_METHODS, "solver.viscosity.method", f"one of {VISCOSITY_METHODS}", self.method)
        _check(0.0 < self.max_diffusion_number <= 0.25, "solver.viscosity.max_diffusion_number", "in (0, 0.25]",
               self.max_diffusion_number)
        _check(0.5 <= self.theta <= 1.0, "solver.viscosity.theta", "in [0.5, 1]", self.theta)
        _check(0.0 < self.tol < 1.0, "solver.viscosity.tol", "in (0, 1)", self.tol)
        _check(self.max_iter >= 1, "solver.viscosity.max_iter", ">= 1", self.max_iter)

    def substeps(self, dt: float, dx: float) -> int:
        """Explicit substeps of one step of dt on cells of dx: the fewest that keep the diffusion
        number at most ``max_diffusion_number``."""
        return max(1, math.ceil(self.nu * dt / dx**2 / self.max_diffusion_number - 1e-12))


@dataclass
class BlowupConfig:
    """Numerical blow-up detection."""

    max_kinetic_energy: float = 1e6
    """Kinetic energy (J per m depth at unit density) above which a step is declared blown up."""
    check_every: int = 1
    """Check every k steps (the check is a pass over the fields)."""
    dump_dir: str = "."
    """Where the HDF5 state dump of a blown-up simulation is written."""

    def __post_init__(self) -> None:
        _check(self.max_kinetic_energy > 0.0, "solver.blowup.max_kinetic_energy", "> 0", self.max_kinetic_energy)
        _check(self.check_every >= 1, "solver.blowup.check_every", ">= 1", self.check_every)


@dataclass
class LiquidConfig:
    """Numerics of a liquid's free surface (used only when the flow has a liquid)."""

    theta_min: float = 0.01
    """Smallest ghost-fluid fraction theta at the surface (Batty's code: 0.01), in (0, 1)."""
    extrapolation_layers: int = 4
    """How many faces (cells) deep the velocity (the level set into solids) is extended; at least
    the advective CFL number plus one, so advection near the surface reads liquid velocities."""
    reinit_every: int = 1
    """Reinitialise the level set to a signed distance every k steps."""
    band: float = 0.25
    """|phi| is capped at this distance after reinitialisation, m."""
    volume_correction: bool = True
    """Shift the level set each step so the volume equals initial + injected - drained (the
    level set's own loss, reported as LS_CORRECTION, is put back uniformly along the surface)."""
    push_only: bool = True
    """Wall-separating coupling (Batty et al. 2007): the liquid may push the body, never pull it
    (q >= 0 at the body's liquid cells, a complementarity problem solved by an active set)."""
    max_active_set_rounds: int = 8
    """Active-set rounds at most per push-only solve."""

    def __post_init__(self) -> None:
        _check(0.0 < self.theta_min < 1.0, "solver.liquid.theta_min", "in (0, 1)", self.theta_min)
        _check(1 <= self.extrapolation_layers <= 32, "solver.liquid.extrapolation_layers", "in [1, 32]",
               self.extrapolation_layers)
        _check(self.reinit_every >= 1, "solver.liquid.reinit_every", ">= 1", self.reinit_every)
        _check(self.band > 0.0, "solver.liquid.band", "> 0 m", self.band)
        _check(1 <= self.max_active_set_rounds <= 100, "solver.liquid.max_active_set_rounds", "in [1, 100]",
               self.max_active_set_rounds)


@dataclass
class SolverConfig:
    """Grid, time step and numerical methods (paper Table 2 defaults: 5 m x 3 m, 160 x 96, dt 0.02 s)."""

    nx: int = 160
    """Cells in x."""
    ny: int = 96
    """Cells in y."""
    width: float = 5.0
    """Domain width W in m; dx = width / nx must equal height / ny (square cells)."""
    height: float = 3.0
    """Domain height H in m."""
    dt: float = 0.02
    """Time step in s (one env step)."""
    advection: str = "semi_lagrangian"
    """semi_lagrangian (RK2 backtrace, bilinear) or maccormack (second order, with clamp)."""
    maccormack_clamp: bool = True
    """Clamp the MacCormack result to the values around the backtraced point (Selle et al. 2008)."""
    pressure_split: str = "trapezoidal"
    """How the pressure impulse meets advection: "trapezoidal" applies half the last step's pressure
    gradient before advecting and half after (second order in time); "plain" is the classic
    first-order advect-then-project splitting."""
    precision: str = "float64"
    """Field precision; CG vectors are always float64."""
    gravity: float = 9.81
    """m/s^2, acts on rigid bodies (smoke itself is passive)."""
    buoyancy: str = "reduced_gravity"
    """How gravity meets a fluid of uniform density. reduced_gravity: the hydrostatic pressure
    is taken out analytically, so a body feels g (1 - d_f / d_r) and the solved pressure is the
    dynamic part (what an open side's p = 0 means for an ambient atmosphere); hydrostatic: gravity
    acts on the fluid too and the solve carries the hydrostatic pressure (exact discrete balance
    through the per-axis masses; needs a wall floor)."""
    threads: int = 0
    """Threads for batched stepping (0: all cores)."""
    pressure: PressureConfig = field(default_factory=PressureConfig)
    viscosity: ViscosityConfig = field(default_factory=ViscosityConfig)
    blowup: BlowupConfig = field(default_factory=BlowupConfig)
    liquid: LiquidConfig = field(default_factory=LiquidConfig)

    def __post_init__(self) -> None:
        _check(8 <= self.nx <= 4096, "solver.nx", "in [8, 4096]", self.nx)
        _check(8 <= self.ny <= 4096, "solver.ny", "in [8, 4096]", self.ny)
        _check(self.width > 0.0, "solver.width", "> 0 m", self.width)
        _check(self.height > 0.0, "solver.height", "> 0 m", self.height)
        _check(self.dt > 0.0, "solver.dt", "> 0 s", self.dt)
        _check(self.advection in ADVECTION_SCHEMES, "solver.advection", f"one of {ADVECTION_SCHEMES}", self.advection)
        _check(self.pressure_split in PRESSURE_SPLITS, "solver.pressure_split", f"one of {PRESSURE_SPLITS}", self.pressure_split)
        _check(self.precision in PRECISIONS, "solver.precision", f"one of {PRECISIONS}", self.precision)
        _check(self.gravity >= 0.0, "solver.gravity", ">= 0 m/s^2", self.gravity)
        _check(self.buoyancy in BUOYANCY_MODES, "solver.buoyancy", f"one of {BUOYANCY_MODES}", self.buoyancy)
        _check(self.threads >= 0, "solver.threads", ">= 0", self.threads)
        dx, dy = self.width / self.nx, self.height / self.ny
        _check(abs(dx - dy) <= 1e-9 * dx, "solver.height", f"height/ny == width/nx (square cells, {self.ny * dx:g} m)", self.height)
        if isinstance(self.pressure, dict):
            self.pressure = PressureConfig(**self.pressure)
        if isinstance(self.viscosity, dict):
            self.viscosity = ViscosityConfig(**self.viscosity)
        if isinstance(self.blowup, dict):
            self.blowup = BlowupConfig(**self.blowup)
        if isinstance(self.liquid, dict):
            self.liquid = LiquidConfig(**self.liquid)

    @property
    def dx(self) -> float:
        return self.width / self.nx
