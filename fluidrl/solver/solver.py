"""The batched 2D incompressible solver: allocation, stage list, stepping, fields, blow-up checks.

A :class:`BatchSolver` steps B independent simulations of one shape (same grid, boundaries,
obstacles and jets; their jet states and fields differ). Eq. 1 of the paper without the rigid
part: semi-Lagrangian or MacCormack advection, optional implicit viscosity, jets, and a
variational pressure projection with face weights. Which stages run is decided once, from the
:class:`~fluidrl.solver.spec.FlowSpec` and the :class:`~fluidrl.solver.config.SolverConfig`.
"""

from __future__ import annotations

import copy
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from fluidrl.runtime import cores
from fluidrl.solver.config import ConfigError, SolverConfig
from fluidrl.solver.grid import cell_open_area, face_weights, signed_distance
from fluidrl.solver.kernels import BOUNDARY_OPEN, BOUNDARY_PERIODIC, BOUNDARY_WALL
from fluidrl.solver.kernels import advection as ak
from fluidrl.solver.kernels import boundary as bk
from fluidrl.solver.kernels import liquid as lk
from fluidrl.solver.kernels import pressure as pk
from fluidrl.solver.kernels import records as kr
from fluidrl.solver.kernels import rigid as rk
from fluidrl.solver.kernels import step as sk
from fluidrl.solver.kernels import timing as tk
from fluidrl.solver.spec import SIDES, Box, FlowSpec

_KIND_CODES = {"wall": BOUNDARY_WALL, "open": BOUNDARY_OPEN, "periodic": BOUNDARY_PERIODIC}
_SIDE_CODES = {name: k for k, name in enumerate(SIDES)}


class BlowUpError(RuntimeError):
    """Raised when a simulation's fields become non-finite or its kinetic energy exceeds the bound."""

    def __init__(self, message: str, step: int, scene: str, dump_path: Path | None):
        super().__init__(message)
        self.step = step
        self.scene = scene
        self.dump_path = dump_path


def _multigrid_levels(nx: int, ny: int, coarsest_cells: int, periodic_x: bool, periodic_y: bool):
    """Cells in x and in y of each multigrid level, finest first: halve (rounding up) until a
    level has at most ``coarsest_cells`` cells, a side is under 4, or a periodic side turns odd."""
    lnx, lny = [nx], [ny]
    while lnx[-1] * lny[-1] > coarsest_cells and min(lnx[-1], lny[-1]) >= 4:
        if (periodic_x and lnx[-1] % 2) or (periodic_y and lny[-1] % 2):
            break
        lnx.append((lnx[-1] + 1) // 2)
        lny.append((lny[-1] + 1) // 2)
    return lnx, lny


class BatchSolver:
    """B independent 2D simulations of one flow, stepped together.

    Args:
        config: grid, time step and numerical methods.
        flow: boundaries, static obstacles, jets, and whether a smoke density is carried.
        batch: number of simulations B.

    State (read through the properties, shapes without ghosts; SI units):
        ``u``: (B, ny, nx + 1) x-velocity on x-faces, ``u[b, j, i]`` at x = i dx, y = (j + 1/2) dx.
        ``v``: (B, ny + 1, nx) y-velocity on y-faces, ``v[b, j, i]`` at x = (i + 1/2) dx, y = j dx.
        ``density``: (B, ny, nx) smoke density at cell centres (only if ``flow.density``).
        ``pressure``: (B, ny, nx) kinematic pressure p / rho in m^2/s^2 at cell centres.
        Row index j grows with y (up); x grows with i (right).
        The properties are views of the current buffers, which ``step`` swaps: copy one to keep it.
    Jet state: ``jet_position`` (B, J) m along the side, ``jet_tilt`` (B, J) rad, ``jet_on`` (B, J) 0/1;
    ``jet_state`` (B, J, 4): (position m, its rate m/s, tilt rad, its rate rad/s), a view whose
    columns 0 and 2 are ``jet_position`` and ``jet_tilt``. The solver reads the position and the
    tilt only; the rates are there for whoever drives the jets (a scene's F_I), so that the jets'
    kinematics are one array with one owner, written in place.
    """

    def __init__(self, config: SolverConfig, flow: FlowSpec, batch: int = 1):
        self.check(config, flow)
        if batch < 1:
            raise ValueError(f"batch must be >= 1, got {batch}")
        self.config = config
        self.flow = flow
        self.batch = batch
        self.nx, self.ny, self.dx, self.dt = config.nx, config.ny, config.dx, config.dt
        self.dtype = np.dtype(config.precision)
        self.step_count = 0
        self.time = 0.0
        # threads stepping disjoint member ranges through the GIL-free step kernel: one compiled
        # kernel serves a serial and a threaded run, so both compute the same bits
        self.threads = max(1, min(config.threads or cores(), batch))
        bounds = np.linspace(0, batch, self.threads + 1).round().astype(int)
        self._ranges = [(int(lo), int(hi)) for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
        self._pool = (ThreadPoolExecutor(self.threads - 1, thread_name_prefix="fluidrl-step") if self.threads > 1
                      else None)
        self.kinds = np.array([_KIND_CODES[getattr(flow, s).kind] for s in SIDES], dtype=np.int64)
        self.periodic_x, self.periodic_y = flow.periodic_x, flow.periodic_y
        self.liquid = flow.liquid is not None
        self.stages = self._stage_list()
        self._scheme = 0 if config.advection == "semi_lagrangian" else 1
        self._allocate()
        self._build_pressure_operator()
        self._allocate_body()
        self._allocate_liquid()
        self._fill_ghosts()
        self._build_records()
        self._snapshot = self._batched_state(0)

    def _tie_jets(self, kinematics: np.ndarray) -> None:
        """Make ``jet_position``, ``jet_tilt`` and ``jet_state`` views of one (4, B, J) block, each
        quantity's (B, J) slice C-contiguous, as the kernels take it."""
        self.jet_position, self.jet_tilt = kinematics[0], kinematics[2]
        self.jet_state = np.moveaxis(kinematics, 0, -1)

    def __deepcopy__(self, memo: dict) -> BatchSolver:
        new = object.__new__(type(self))
        memo[id(self)] = new
        new.__dict__.update(copy.deepcopy(vars(self), memo))
        # numpy copies each view on its own: tie the copy's jet arrays to one block again, and
        # its kernels' record to them
        new._tie_jets(np.ascontiguousarray(np.moveaxis(new.jet_state, -1, 0)))
        new._jets = new._jets._replace(jet_pos=new.jet_position, jet_tilt=new.jet_tilt)
        return new

    # arrays whose first axis is not the batch (static geometry, parameters), never reset
    _STATIC = frozenset({"kinds", "_tang_base", "_tmask_base", "_jet_side", "_jet_radius", "_jet_speed", "_jet_model",
                         "_jet_depth", "_jet_tau", "_jet_emit", "_zero_u", "_zero_v", "_zero_tang", "_lnx", "_lny",
                         "_obs_kind", "_obs_geo", "_mirror", "_body_param", "_wxs", "_wys", "_lq", "_area_static",
                         "_drains", "_snapshot", "_prof"})

    def _batched_state(self, b: int) -> dict[str, np.ndarray]:
        """Copies of member b's slice of every per-simulation array (fields, scratch, body, jets, books)."""
        return {name: arr[b].copy() for name, arr in vars(self).items()
                if isinstance(arr, np.ndarray) and name not in self._STATIC and arr.ndim >= 1
                and arr.shape[0] == self.batch}

    def reset_members(self, members, body_state: np.ndarray | None = None) -> None:
        """Put simulations back to the state they had at construction (fluid at rest, the initial
        pool, zeroed books), each with its own initial body state.

        The other members are untouched, so a vector environment can restart finished episodes
        while the rest run on. ``step_count`` and ``time`` belong to the batch and keep counting.

        Args:
            members: indices (or a boolean mask of length B) of the simulations to reset.
            body_state: (len(members), 6) centre x, y (m), angle (rad), velocity x, y (m/s) and
                angular velocity (rad/s) to start from; None keeps the constructed state.
        """
        idx = np.arange(self.batch)[members] if np.asarray(members).dtype == bool else np.asarray(members, dtype=np.int64)
        idx = np.atleast_1d(idx)
        for name, init in self._snapshot.items():
            getattr(self, name)[idx] = init
        if body_state is not None:
            if self.flow.body is None:
                raise ValueError("body_state given, but this flow has no body")
            self.body_state[idx] = np.asarray(body_state, dtype=np.float64).reshape(len(idx), 6)
        if self.flow.body is not None and body_state is not None:
            self._rasterise_body(idx)
            if self.liquid:
                for b in idx:
                    self._start_liquid_books(int(b))
        for b in idx:
            bk.fill_velocity_ghosts(self._u[b], self._v[b], self._us_u[b], self._us_v[b], self.kinds, self._tang[b],
                                    self._tmask[b], self.nx, self.ny)

    # ------------------------------------------------------------------------------------------
    # set-up
    # ------------------------------------------------------------------------------------------
    @staticmethod
    def check(config: SolverConfig, flow: FlowSpec) -> None:
        """Every rule between a solver configuration and a flow that the constructor enforces,
        without allocating anything (so a command can refuse a config before it builds a solver).

        Raises:
            ConfigError: One line naming the key to change.
        """
        flow.validate(config.width, config.height)
        if flow.liquid is not None:
            # each is a real restriction of the liquid solver, not a preference: gravity must act
            # on the liquid, the trapezoidal split would move a pressure that lives on another
            # domain each step, and the active set refactors MIC(0) after each change. A scene's
            # liquid comes from its fluid, and the solver file that sets all three is the fix
            needs = (("solver.buoyancy", config.buoyancy, "hydrostatic"),
                     ("solver.pressure_split", config.pressure_split, "plain"),
                     ("solver.pressure.method", config.pressure.method, "mic0pcg"))
            for key, got, want in needs:
                if got != want:
                    raise ConfigError(f"scene.fluid=liquid needs solver=liquid (conf/solver/liquid.yaml): {key} must "
                                      f"be {want!r} for a liquid flow, got {got!r}")
        pcfg = config.pressure
        if pcfg.method == "mgpcg":
            lnx, lny = _multigrid_levels(config.nx, config.ny, pcfg.mg_coarsest_cells, flow.periodic_x, flow.periodic_y)
            if lnx[-1] * lny[-1] > 4 * max(pcfg.mg_coarsest_cells, 256):
                # a periodic axis of odd length (or a very thin domain) stops the coarsening early
                # and would leave a dense solve far too large for the coarsest level
                raise ConfigError(
                    f"solver.nx, solver.ny: multigrid can only coarsen {config.nx} x {config.ny} down to {lnx[-1]} x "
                    f"{lny[-1]} cells (a periodic axis must stay even while halving); use sizes with more factors "
                    "of 2 or solver.pressure.method=mic0pcg")
        body = flow.body
        if body is not None:
            span = 2.0 * body.bounding_radius / config.dx + 6.0
            if (flow.periodic_x and span > config.nx) or (flow.periodic_y and span > config.ny):
                raise ConfigError(f"scene.body: a body {2 * body.bounding_radius:g} m across does not fit a periodic "
                                  f"domain of {config.nx} x {config.ny} cells of {config.dx:g} m with room to spare")
            if config.buoyancy == "hydrostatic" and config.pressure_split != "plain":
                # the split moves half the pressure gradient through advection; a hydrostatic
                # gradient is large and ends at the body's faces, and advecting that step feeds a
                # slowly growing spurious flow (measured: 3e-7 -> 9e-3 m/s over 1000 steps)
                raise ConfigError("solver.pressure_split must be plain when solver.buoyancy is hydrostatic "
                                  f"and the flow has a body, got {config.pressure_split!r}")
            if flow.periodic_y and config.buoyancy == "hydrostatic":
                raise ConfigError("solver.buoyancy must be reduced_gravity when the domain is periodic in y "
                                  "(hydrostatic gravity needs a floor), got 'hydrostatic'")

    def _stage_list(self) -> list[str]:
        stages = []
        if self.liquid:
            stages.append("advect_level_set")
        if self.flow.density:
            stages.append("advect_density")
        if self.config.pressure_split == "trapezoidal":
            stages.append("pressure_gradient_before")
        stages.append("advect_velocity")
        if self.config.pressure_split == "trapezoidal":
            stages.append("pressure_gradient_after")
        if self.flow.jets:
            stages.append("jets")
        if self.config.viscosity.nu > 0.0:
            stages.append("viscosity")
        if self.liquid or (self.flow.body is not None and self.config.buoyancy == "hydrostatic"):
            stages.append("fluid_gravity")
        if self.flow.body is not None:
            stages.append("rigid_body_predict")
        if self.liquid:
            stages.append("maintain_level_set")
            stages.append("project_liquid_coupled" if self.flow.body is not None else "project_liquid")
        else:
            stages.append("project_coupled" if self.flow.body is not None else "project")
        if self.flow.body is not None:
            stages.append("rigid_body_advance")
        stages.append("diagnostics")
        return stages

    def _allocate(self) -> None:
        B, nx, ny, dt = self.batch, self.nx, self.ny, self.dtype
        shape_u, shape_v, shape_c = (B, ny + 2, nx + 3), (B, ny + 3, nx + 2), (B, ny + 2, nx + 2)
        self._u = np.zeros(shape_u, dt)
        self._v = np.zeros(shape_v, dt)
        self._u_new = np.zeros(shape_u, dt)
        self._v_new = np.zeros(shape_v, dt)
        maccormack = self.config.advection == "maccormack"
        # MacCormack needs the forward result and the clamp bounds; semi-Lagrangian passes dummies
        ext_u = shape_u if maccormack else (B, 1, 1)
        ext_v = shape_v if maccormack else (B, 1, 1)
        self._u_hat, self._u_min, self._u_max = (np.zeros(ext_u, dt) for _ in range(3))
        self._v_hat, self._v_min, self._v_max = (np.zeros(ext_v, dt) for _ in range(3))
        split = self.config.pressure_split == "trapezoidal"
        self._u_tilde = np.zeros(shape_u if split else (B, 1, 1), dt)
        self._v_tilde = np.zeros(shape_v if split else (B, 1, 1), dt)
        self._us_u = np.zeros(shape_u, dt)
        self._us_v = np.zeros(shape_v, dt)
        # one advected cell scalar: the smoke density, or the liquid's level set
        if self.flow.density or self.liquid:
            self._c = np.zeros(shape_c, dt)
            self._c_new = np.zeros(shape_c, dt)
            ext_c = shape_c if maccormack and self.flow.density else (B, 1, 1)   # a level set is traced SL
            self._c_hat, self._c_min, self._c_max = (np.zeros(ext_c, dt) for _ in range(3))
        else:
            self._c, self._c_new, self._c_hat, self._c_min, self._c_max = (np.zeros((B, 1, 1), dt) for _ in range(5))
        nmax = max(nx, ny) + 3
        self._tang_base = np.zeros((4, nmax))
        self._tmask_base = np.zeros((4, nmax))
        for k, side in enumerate(SIDES):
            bnd = getattr(self.flow, side)
            if bnd.kind == "wall" and not bnd.slip:
                self._tmask_base[k, :] = 1.0
                self._tang_base[k, :] = bnd.wall_speed
        self._tang = np.repeat(self._tang_base[None], B, axis=0).astype(dt)
        self._tmask = np.repeat(self._tmask_base[None], B, axis=0).astype(dt)
        self._tang_base = self._tang_base.astype(dt)
        self._tmask_base = self._tmask_base.astype(dt)
        # jets
        jets = self.flow.jets
        J = len(jets)
        self._tie_jets(np.zeros((4, B, J)))
        self.jet_on = np.zeros((B, J))
        for k, jet in enumerate(jets):
            along = self.config.width if jet.side in ("bottom", "top") else self.config.height
            self.jet_position[:, k] = 0.5 * along
        self._jet_side = np.array([_SIDE_CODES[j.side] for j in jets], dtype=np.int64)
        self._jet_radius = np.array([j.radius for j in jets], dtype=np.float64)
        self._jet_speed = np.array([j.speed for j in jets], dtype=np.float64)
        self._jet_model = np.array([0 if j.model == "force" else 1 for j in jets], dtype=np.int64)
        self._jet_depth = np.array([j.source_depth for j in jets], dtype=np.float64)
        self._jet_tau = np.array([j.force_tau for j in jets], dtype=np.float64)
        self._jet_emit = np.array([j.emit_density for j in jets], dtype=np.float64)
        self.injected_energy = np.zeros(B)
        # viscosity scratch
        viscous = "viscosity" in self.stages
        implicit = viscous and self.config.viscosity.method == "implicit"
        # explicit substeps need one Laplacian's scratch, the implicit solve four CG vectors
        slots = 4 if implicit else 1
        self._visc_u = np.zeros((B, slots, *shape_u[1:]) if viscous else (B, 1, 1, 1), dt)
        self._visc_v = np.zeros((B, slots, *shape_v[1:]) if viscous else (B, 1, 1, 1), dt)
        self._zero_u = np.zeros(shape_u[1:] if implicit else (1, 1), dt)
        self._zero_v = np.zeros(shape_v[1:] if implicit else (1, 1), dt)
        self._zero_tang = np.zeros((4, nmax), dt)
        # pressure
        self._q = np.zeros(shape_c)
        self._rhs, self._r, self._z, self._p, self._ap = (np.zeros(shape_c) for _ in range(5))
        # diagnostics
        self.pressure_iterations = np.zeros(B, dtype=np.int64)
        self.pressure_residual = np.zeros(B)
        self.viscosity_iterations = np.zeros(B, dtype=np.int64)
        self.viscosity_residual = np.zeros(B)
        self.kinetic_energy = np.zeros(B)
        self.max_speed = np.zeros(B)
        self._finite = np.ones(B, dtype=np.bool_)
        self._prof = np.zeros((B, tk.NT), dtype=np.int64)

    def _build_pressure_operator(self) -> None:
        """Face weights from the static geometry, then the preconditioner's data."""
        B, nx, ny = self.batch, self.nx, self.ny
        wx, wy = face_weights(self.flow, nx, ny, self.dx)
        self._wx = np.repeat(wx[None], B, axis=0)
        self._wy = np.repeat(wy[None], B, axis=0)
        self._singular = not self.flow.has_open_side
        pcfg = self.config.pressure
        self._method = 0 if pcfg.method == "mgpcg" else 1
        lnx, lny = ([nx], [ny]) if self._method != 0 else _multigrid_levels(
            nx, ny, pcfg.mg_coarsest_cells, self.periodic_x, self.periodic_y)
        self._lnx = np.array(lnx, dtype=np.int64)
        self._lny = np.array(lny, dtype=np.int64)
        L = len(lnx)
        assert L <= tk.MAX_LEVELS, "the stage timers hold fewer multigrid levels than this grid coarsens to"
        mg_shape = (B, L, ny + 3, nx + 3) if self._method == 0 else (B, 1, 1, 1)
        mdt = np.dtype(pcfg.mg_precision)
        self._lvl_b, self._lvl_x, self._lvl_t, self._lvl_wx, self._lvl_wy, self._lvl_dinv = (
            np.zeros(mg_shape, mdt) for _ in range(6))
        nc = lnx[-1] * lny[-1] if self._method == 0 else 1
        self._coarse_inv = np.zeros((B, nc, nc), mdt)
        self._prec = np.zeros((B, ny + 2, nx + 2) if self._method == 1 else (B, 1, 1))
        self._n_active = np.zeros(B)
        self._dinv = np.zeros((B, ny + 2, nx + 2))
        for b in range(B):
            self._setup_member(b)

    def _allocate_body(self) -> None:
        """Body state, coupling and contact arrays; (B, 1, ...) placeholders without a body."""
        B, nx, ny, dx = self.batch, self.nx, self.ny, self.dx
        body = self.flow.body
        obstacles = self.flow.obstacles
        self.contact_targets = self.flow.contact_targets
        nt = len(self.contact_targets)
        self.body_state = np.zeros((B, 6))
        """(B, 6): centre x, y (m), angle (rad), velocity x, y (m/s), angular velocity (rad/s)."""
        self.body_force = np.zeros((B, 3))
        """(B, 3): pressure force x, y and torque of the last solve, N/m and N (per m of depth, unit fluid density)."""
        self.body_mass = np.ones((B, 6))
        self.body_mass[:, 3:] = 0.0
        self._body_dv = np.zeros((B, 3))
        self.contact_touched = np.zeros((B, nt))
        """(B, targets): 1 where the body touched that target during the last step."""
        self.contact_impulse = np.zeros((B, nt))
        """(B, targets): normal contact impulse per unit body mass of the last step, m/s."""
        self.contact_approach = np.zeros((B, nt))
        """(B, targets): largest approach (normal) speed of the last step, m/s."""
        self.body_substeps = np.zeros(B, dtype=np.int64)
        self._obs_kind = np.array([rk.OBSTACLE_BOX if isinstance(o, Box) else rk.OBSTACLE_DISK for o in obstacles],
                                  dtype=np.int64)
        self._obs_geo = np.zeros((len(obstacles), 4))
        for k, o in enumerate(obstacles):
            self._obs_geo[k] = (o.x0, o.y0, o.x1, o.y1) if isinstance(o, Box) else (o.cx, o.cy, o.radius, 0.0)
        self._mirror = np.zeros(nt)
        self._body_param = np.zeros(rk.NPARAM)
        if body is None:
            self._sx = np.zeros((B, 1, 1))
            self._sy = np.zeros((B, 1, 1))
            self._wxs = np.zeros((1, 1))
            self._wys = np.zeros((1, 1))
            self._bbox = np.zeros((B, 4), dtype=np.int64)
            self._jcell = np.zeros((B, 1, 2), dtype=np.int64)
            self._jval = np.zeros((B, 1, 3))
            self._cpts = np.zeros((B, 1, 6))
        else:
            rb = body.bounding_radius
            thick = [body.half_thickness]
            for o in obstacles:
                thick.append(min(abs(o.x1 - o.x0), abs(o.y1 - o.y0)) / 2 if isinstance(o, Box) else o.radius)
            g, ratio, dt = self.config.gravity, body.density_ratio, self.dt
            hydro = self.config.buoyancy == "hydrostatic"
            P = self._body_param
            P[rk.P_SHAPE] = rk.SHAPE_BALL if body.shape == "ball" else rk.SHAPE_CROSS
            P[rk.P_RADIUS] = body.radius
            arm, width = body.bars
            P[rk.P_HALF_LENGTH] = arm
            P[rk.P_HALF_WIDTH] = 0.5 * width
            P[rk.P_RATIO] = ratio
            P[rk.P_RESTITUTION] = body.restitution
            P[rk.P_FRICTION] = body.friction
            P[rk.P_REST_SPEED] = body.rest_speed
            P[rk.P_I_OVER_M] = body.inertia_per_mass
            P[rk.P_BOUND] = rb
            P[rk.P_THICK] = max(min(thick), 0.25 * dx)
            P[rk.P_GRAVITY_STEP] = -g * dt if hydro else -g * dt * (1.0 - 1.0 / ratio)
            P[rk.P_SLOP] = 0.01 * dx
            P[rk.P_MARGIN] = 0.05 * dx
            P[rk.P_AREA] = body.area
            self._buoyancy_g = 0.0 if hydro else g
            # the first solve's expected lift: the buoyancy of the hydrostatic pressure (or none)
            self._body_dv[:, 1] = g * dt / ratio if hydro else 0.0
            for side in body.mirror_sides:
                self._mirror[SIDES.index(side)] = 1.0
            self._sx = np.zeros((B, ny + 2, nx + 2))
            self._sy = np.zeros((B, ny + 2, nx + 2))
            self._wxs = self._wx[0].copy()
            self._wys = self._wy[0].copy()
            self._bbox = np.zeros((B, 4), dtype=np.int64)
            self._bbox[:, 1] = -1
            side_cells = int(np.ceil(2.0 * rb / dx)) + 4
            self._jcell = np.zeros((B, side_cells * side_cells, 2), dtype=np.int64)
            self._jval = np.zeros((B, side_cells * side_cells, 3))
            self._cpts = np.zeros((B, rk.MAX_CONTACTS, 6))
            self.body_state[:, 0:2] = body.position
            self.body_state[:, 2] = body.angle
            self.body_state[:, 3:5] = body.velocity
            self.body_state[:, 5] = body.angular_velocity
        self._nj = np.zeros(B, dtype=np.int64)
        self._body_minv = np.ones((B, 3))
        if body is None:
            self._buoyancy_g = 0.0
        else:
            self._rasterise_body()

    def _rasterise_body(self, members=None) -> None:
        """Fractions, weights, masses and the J list at the current body state (each step does
        this itself; here so that weights, masses and energies are right before the first step)."""
        for b in range(self.batch) if members is None else members:
            nj, n_act = rk.prepare_body(self.body_state[b], self._body_param, self._sx[b], self._sy[b], self._wx[b],
                                        self._wy[b], self._wxs, self._wys, self._us_u[b], self._us_v[b], self._bbox[b],
                                        self.body_mass[b], self._body_minv[b], self._dinv[b], self._lvl_wx[b],
                                        self._lvl_wy[b], self._lvl_dinv[b], self._lnx, self._lny, self._method,
                                        self._prec[b], self.config.pressure.mic_tau, self._jcell[b], self._jval[b],
                                        self.dx, self.nx, self.ny, self.periodic_x, self.periodic_y)
            self._nj[b] = nj
            self._n_active[b] = n_act

    def _allocate_liquid(self) -> None:
        """Level set, ghost-fluid operator and push-only arrays; (B, 1, ...) placeholders without a liquid."""
        B, nx, ny, dx, dt = self.batch, self.nx, self.ny, self.dx, self.dtype
        liquid = self.flow.liquid
        lc = self.config.liquid
        self.liquid_stats = np.zeros((B, lk.NSTAT))
        """(B, NSTAT) per-simulation liquid figures, indexed by ``fluidrl.solver.kernels.liquid.LS_*``."""
        self._lq = np.zeros(lk.NQ)
        self._lq[lk.Q_THETA_MIN] = lc.theta_min
        self._lq[lk.Q_LAYERS] = lc.extrapolation_layers
        self._lq[lk.Q_BAND] = lc.band
        self._lq[lk.Q_VOLUME] = float(lc.volume_correction)
        self._lq[lk.Q_PUSH_ONLY] = float(lc.push_only)
        self._lq[lk.Q_MAX_OUTER] = lc.max_active_set_rounds
        self._lq[lk.Q_MAX_VOLUME] = liquid.max_volume if liquid is not None else 0.0
        if liquid is None:
            one = (B, 1, 1)
            self._src, self._area, self._ox, self._oy, self._gx, self._gy, self._dist, self._pin = (
                np.zeros(one, dt) if k == 0 else np.zeros(one) for k in range(8))
            self._area_static = np.zeros((1, 1))
            self._mark_u = np.zeros(one, np.int8)
            self._mark_v = np.zeros(one, np.int8)
            self._fixed = np.zeros(one, np.int32)
            self._jsave = np.zeros((B, 1, 2))
            self._drains = np.zeros((0, 4))
            return
        shape_c = (B, ny + 2, nx + 2)
        self._src = np.zeros(shape_c, dt)
        self._area = np.zeros(shape_c)
        self._area_static = cell_open_area(self.flow, nx, ny, dx)
        self._ox, self._oy, self._gx, self._gy = (np.zeros(shape_c) for _ in range(4))
        self._mark_u = np.zeros((B, ny + 2, nx + 3), np.int8)
        self._mark_v = np.zeros((B, ny + 3, nx + 2), np.int8)
        self._dist = np.zeros(shape_c)
        self._fixed = np.zeros(shape_c, np.int32)
        self._pin = np.zeros(shape_c)
        self._jsave = np.zeros((B, self._jcell.shape[1], 2))
        self._drains = np.array([[d.x0, d.y0, d.x1, d.y1] for d in liquid.drains], dtype=np.float64).reshape(-1, 4)
        # a liquid jet emits liquid into its source cells: full coverage marks a full cell
        self._jet_emit[:] = 1.0
        # the level set: signed distance to the pool and blocks (union), at cell centres
        x, y = self.cell_coordinates()
        phi = np.full(x.shape, np.inf)
        if liquid.depth > 0.0:
            phi = y - liquid.depth
        if liquid.blocks:
            phi = np.minimum(phi, signed_distance(liquid.blocks, x, y, self.config.width, self.config.height))
        self._c[:, 1:ny + 1, 1:nx + 1] = np.clip(phi, -lc.band, lc.band)
        for b in range(B):
            bk.fill_scalar_ghosts(self._c[b], self.kinds, nx, ny)
            self._start_liquid_books(b)

    def _start_liquid_books(self, b: int) -> None:
        """Open area, volume books and ghost-fluid operator of member b at its body's position."""
        nx, ny = self.nx, self.ny
        lk.open_area(self._area_static, self._sx[b], self._sy[b], self._area[b], self.flow.body is not None, nx, ny)
        vol, _ = lk.liquid_volume(self._c[b], self._area[b], self.dx, nx, ny)
        self.liquid_stats[b, :] = 0.0
        self.liquid_stats[b, lk.LS_VOLUME] = vol
        self.liquid_stats[b, lk.LS_TARGET] = vol
        lk.classify(self._c[b], self._wx[b], self._wy[b], self._ox[b], self._oy[b], self._gx[b], self._gy[b],
                    self._dinv[b], self._q[b], self.config.liquid.theta_min, nx, ny)

    def _setup_member(self, b: int) -> None:
        nx, ny = self.nx, self.ny
        pk.inverse_diagonal(self._wx[b], self._wy[b], self._dinv[b], nx, ny)
        self._n_active[b] = max(1.0, float(np.count_nonzero(self._dinv[b])))
        if self._method == 1:
            pk.mic0_factor(self._wx[b], self._wy[b], self._dinv[b], self._prec[b], nx, ny, self.config.pressure.mic_tau)
            return
        wx = np.zeros((ny + 3, nx + 3))
        wy = np.zeros((ny + 3, nx + 3))
        wx[: ny + 2, : nx + 2] = self._wx[b]
        wy[: ny + 2, : nx + 2] = self._wy[b]
        for level in range(len(self._lnx)):
            lx, ly = int(self._lnx[level]), int(self._lny[level])
            if level > 0:
                wxc = np.zeros_like(wx)
                wyc = np.zeros_like(wy)
                pk.coarsen_weights(wx, wy, int(self._lnx[level - 1]), int(self._lny[level - 1]), wxc, wyc, lx, ly)
                wx, wy = wxc, wyc
            dinv = np.zeros_like(wx)
            pk.inverse_diagonal(wx, wy, dinv, lx, ly)
            self._lvl_wx[b, level] = wx
            self._lvl_wy[b, level] = wy
            self._lvl_dinv[b, level] = dinv
        lx, ly = int(self._lnx[-1]), int(self._lny[-1])
        self._coarse_inv[b] = np.linalg.pinv(pk.coarsest_matrix(wx, wy, lx, ly, self.periodic_x, self.periodic_y))

    # ------------------------------------------------------------------------------------------
    # stepping
    # ------------------------------------------------------------------------------------------
    def _fill_ghosts(self) -> None:
        sk.fill_ghosts_batch(self._u, self._v, self._us_u, self._us_v, self.kinds, self._tang, self._tmask, self.nx,
                             self.ny)

    def step(self, n: int = 1) -> None:
        """Advance every simulation by n time steps of dt (one batched kernel call per step).

        Raises:
            BlowUpError: non-finite fields or kinetic energy above ``config.blowup.max_kinetic_energy``
                (the state is dumped to HDF5 first).
        """
        cfg = self.config
        # the flow's step (kernels/step.py): a smoke run never compiles the liquid's stages
        kernel = sk.step_liquid_batch if self.liquid else sk.step_smoke_batch
        carries_c = self._params.do_density
        for _ in range(n):
            check = (self.step_count + 1) % cfg.blowup.check_every == 0
            self._lq[lk.Q_REINIT] = float((self.step_count + 1) % cfg.liquid.reinit_every == 0)
            records = (self._fluid(), self._pressure, self._jets, self._body, self._liquid, self._books,
                       self._params_by_check[check], self._prof)
            if self._pool is None:
                kernel(0, self.batch, *records)
            else:
                others = [self._pool.submit(kernel, lo, hi, *records) for lo, hi in self._ranges[1:]]
                kernel(*self._ranges[0], *records)
                for job in others:
                    job.result()
            self._u, self._u_new = self._u_new, self._u
            self._v, self._v_new = self._v_new, self._v
            if carries_c:
                self._c, self._c_new = self._c_new, self._c
            self._swapped = not self._swapped
            self.step_count += 1
            self.time += self.dt
            if check:
                self._check_blowup()

    def _fluid(self) -> kr.Fluid:
        """The fluid record over the current buffers (``step`` swaps them; both records are built
        once, since a record costs more to build than the kernel call costs to dispatch)."""
        return self._fluid_records[self._swapped]

    def _fluid_record(self) -> kr.Fluid:
        return kr.Fluid(u=self._u, v=self._v, u_new=self._u_new, v_new=self._v_new, u_tilde=self._u_tilde,
                        v_tilde=self._v_tilde, u_hat=self._u_hat, v_hat=self._v_hat, u_min=self._u_min,
                        u_max=self._u_max, v_min=self._v_min, v_max=self._v_max, c=self._c, c_new=self._c_new,
                        c_hat=self._c_hat, c_min=self._c_min, c_max=self._c_max, us_u=self._us_u, us_v=self._us_v,
                        tang=self._tang, tmask=self._tmask, tang_base=self._tang_base, tmask_base=self._tmask_base,
                        kinds=self.kinds, visc_u=self._visc_u, visc_v=self._visc_v, zero_u=self._zero_u,
                        zero_v=self._zero_v, zero_tang=self._zero_tang)

    def _build_records(self) -> None:
        """The step kernels' records that do not change from step to step (kernels/records.py):
        every array in them is allocated once and only ever written in place."""
        cfg, pc, vc, st = self.config, self.config.pressure, self.config.viscosity, self.stages
        first = self._fluid_record()
        swapped = first._replace(u=first.u_new, u_new=first.u, v=first.v_new, v_new=first.v)
        if "advect_density" in st or self.liquid:
            swapped = swapped._replace(c=first.c_new, c_new=first.c)
        self._fluid_records = {False: first, True: swapped}
        self._swapped = False
        self._pressure = kr.Pressure(wx=self._wx, wy=self._wy, dinv=self._dinv, q=self._q, rhs=self._rhs, r=self._r,
                                     z=self._z, p=self._p, ap=self._ap, lvl_b=self._lvl_b, lvl_x=self._lvl_x,
                                     lvl_t=self._lvl_t, lvl_wx=self._lvl_wx, lvl_wy=self._lvl_wy,
                                     lvl_dinv=self._lvl_dinv, lnx=self._lnx, lny=self._lny, coarse_inv=self._coarse_inv,
                                     prec=self._prec, n_active=self._n_active)
        self._jets = kr.Jets(jet_side=self._jet_side, jet_radius=self._jet_radius, jet_speed=self._jet_speed,
                             jet_model=self._jet_model, jet_depth=self._jet_depth, jet_tau=self._jet_tau,
                             jet_emit=self._jet_emit, jet_pos=self.jet_position, jet_tilt=self.jet_tilt, jet_on=self.jet_on)
        self._body = kr.Body(body_state=self.body_state, body_param=self._body_param, sx=self._sx, sy=self._sy,
                             wxs=self._wxs, wys=self._wys, bbox=self._bbox, jcell=self._jcell, jval=self._jval, nj=self._nj,
                             body_mass=self.body_mass, body_minv=self._body_minv, body_force=self.body_force,
                             body_dv=self._body_dv, obs_kind=self._obs_kind, obs_geo=self._obs_geo, mirror=self._mirror,
                             cpts=self._cpts, c_impulse=self.contact_impulse, c_approach=self.contact_approach,
                             c_touched=self.contact_touched, n_sub=self.body_substeps)
        self._liquid = kr.Liquid(src=self._src, area_static=self._area_static, area=self._area, ox=self._ox, oy=self._oy,
                                 gx=self._gx, gy=self._gy, mark_u=self._mark_u, mark_v=self._mark_v, dist=self._dist,
                                 fixed=self._fixed, pin=self._pin, jsave=self._jsave, drains=self._drains,
                                 lstats=self.liquid_stats, lq=self._lq)
        self._books = kr.Books(injected=self.injected_energy, p_iters=self.pressure_iterations,
                               p_resid=self.pressure_residual, v_iters=self.viscosity_iterations,
                               v_resid=self.viscosity_residual, kinetic=self.kinetic_energy, max_speed=self.max_speed,
                               finite=self._finite)
        self._params = kr.Params(
            do_density="advect_density" in st or self.liquid, do_split="pressure_gradient_before" in st,
            do_jets="jets" in st, do_viscosity="viscosity" in st, do_diagnostics=True,
            do_body=self.flow.body is not None, do_liquid=self.liquid, scheme=self._scheme, clamp=cfg.maccormack_clamp,
            method=self._method, tol=pc.tol, max_iter=pc.max_iter, singular=self._singular, omega=pc.mg_omega,
            sweeps=pc.mg_sweeps, mic_tau=pc.mic_tau, visc_a=vc.nu * self.dt / self.dx**2,
            visc_method=int(vc.method == "explicit"), visc_substeps=vc.substeps(self.dt, self.dx), visc_theta=vc.theta,
            visc_tol=vc.tol, visc_max_iter=vc.max_iter,
            fluid_gravity=cfg.gravity * self.dt if "fluid_gravity" in st else 0.0, buoyancy_g=self._buoyancy_g,
            dt=self.dt, dx=self.dx, nx=self.nx, ny=self.ny, nxu=self.nx if self.periodic_x else self.nx + 1,
            nyv=self.ny if self.periodic_y else self.ny + 1)
        self._params_by_check = {True: self._params, False: self._params._replace(do_diagnostics=False)}

    def _project(self) -> None:
        if self.liquid:
            sk.project_liquid_batch(self._fluid(), self._pressure, self._body, self._liquid, self._params,
                                    self.pressure_iterations, self.pressure_residual, self._prof)
        else:
            sk.project_smoke_batch(self._fluid(), self._pressure, self._body, self._params, self.pressure_iterations,
                                   self.pressure_residual, self._prof)

    def project(self) -> None:
        """Make the current velocity divergence-free (one projection, no time advance).

        The pressure of such a projection is not the flow's pressure, so it is not kept: the
        trapezoidal split of the next step starts from zero, as after construction.
        """
        self._fill_ghosts()
        self._project()
        self._q[...] = 0.0

    def stage_seconds(self) -> dict[str, np.ndarray]:
        """Wall time spent in each stage of the step since construction (or the last
        :meth:`reset_stage_seconds`), per simulation: name -> (B,) seconds.

        The names are :data:`fluidrl.solver.kernels.timing.STAGE_NAMES` and ``level_<l>`` for each
        multigrid level's share of the V-cycles (0 the finest); ``solve`` includes
        ``precondition``, which includes the levels, and ``step`` is the whole step.
        """
        out = {name: self._prof[:, k] * 1e-9 for k, name in enumerate(tk.STAGE_NAMES)}
        if self._method == 0:
            for level in range(len(self._lnx)):
                out[f"level_{level}"] = self._prof[:, tk.T_LEVEL + level] * 1e-9
        return out

    def reset_stage_seconds(self) -> None:
        """Zero the stage timers of :meth:`stage_seconds`."""
        self._prof[...] = 0

    def diagnostics(self) -> None:
        """Refresh ``kinetic_energy``, ``max_speed`` (and the finite flags)."""
        nxu = self.nx if self.periodic_x else self.nx + 1
        nyv = self.ny if self.periodic_y else self.ny + 1
        if self.liquid:
            sk.liquid_diagnostics_batch(self._u, self._v, self._wx, self._wy, self._gx, self._gy, self.dx, nxu, nyv,
                                        self.nx, self.kinetic_energy, self.max_speed, self._finite)
        else:
            sk.diagnostics_batch(self._u, self._v, self._wx, self._wy, self.dx, nxu, nyv, self.nx, self.kinetic_energy,
                                 self.max_speed, self._finite)

    def _check_blowup(self) -> None:
        bound = self.config.blowup.max_kinetic_energy
        finite = self._finite & np.isfinite(self.body_state).all(axis=1)
        bad = np.flatnonzero(~finite | ~(self.kinetic_energy <= bound))
        if bad.size == 0:
            return
        b = int(bad[0])
        what = ("non-finite fields" if not finite[b]
                else f"kinetic energy {self.kinetic_energy[b]:.3e} above solver.blowup.max_kinetic_energy={bound:g}")
        where = f"blow-up in scene '{self.flow.name}' at step {self.step_count} (t = {self.time:.4g} s, batch member {b})"
        try:
            path = self.dump_state(Path(self.config.blowup.dump_dir) / f"blowup_{self.flow.name}_step{self.step_count}.h5",
                                   reason=what)
        except OSError as exc:
            # the blow-up is the news; a dump that could not be written must not hide it
            raise BlowUpError(f"{where}: {what}; the state could not be dumped ({exc})", self.step_count,
                              self.flow.name, None) from exc
        raise BlowUpError(f"{where}: {what}; state dumped to {path}", self.step_count, self.flow.name, path)

    def dump_state(self, path: Path, reason: str = "") -> Path:
        """Write every state array (with ghosts) and the configuration to an HDF5 file, atomically.

        One dataset per array and the scene, step, time, reason and configuration as root
        attributes; ``fluidrl.log.hdf5.read_h5`` (or plain h5py) reads it back."""
        arrays = {"u_face": self._u, "v_face": self._v, "pressure_q": self._q, "wx": self._wx, "wy": self._wy,
                  "jet_position": self.jet_position, "jet_tilt": self.jet_tilt, "jet_on": self.jet_on,
                  "kinetic_energy": self.kinetic_energy}
        if self.flow.density:
            arrays["density"] = self._c
        if self.liquid:
            arrays.update(level_set=self._c, liquid_stats=self.liquid_stats)
        if self.flow.body is not None:
            arrays.update(body_state=self.body_state, body_force=self.body_force, body_sx=self._sx, body_sy=self._sy)
        attrs = {"scene": self.flow.name, "step": self.step_count, "time": self.time, "reason": reason,
                 "config": repr(self.config), "flow": repr(self.flow)}
        return _write_h5_atomically(Path(path), arrays, attrs)

    # ------------------------------------------------------------------------------------------
    # fields
    # ------------------------------------------------------------------------------------------
    @property
    def u(self) -> np.ndarray:
        return self._u[:, 1:self.ny + 1, 1:self.nx + 2]

    @property
    def v(self) -> np.ndarray:
        return self._v[:, 1:self.ny + 2, 1:self.nx + 1]

    @property
    def density(self) -> np.ndarray:
        if not self.flow.density:
            raise AttributeError("this flow carries no density (FlowSpec.density is False)")
        return self._c[:, 1:self.ny + 1, 1:self.nx + 1]

    @property
    def level_set(self) -> np.ndarray:
        """(B, ny, nx) the liquid's level set at cell centres, m (signed distance, < 0 in the liquid)."""
        if not self.liquid:
            raise AttributeError("this flow has no liquid (FlowSpec.liquid is None)")
        return self._c[:, 1:self.ny + 1, 1:self.nx + 1]

    def liquid_fraction(self) -> np.ndarray:
        """(B, ny, nx) liquid share of each cell's open area, in [0, 1] (from the level set)."""
        return np.clip(0.5 - self.level_set / self.dx, 0.0, 1.0)

    def liquid_volume(self) -> np.ndarray:
        """(B,) liquid volume, m^2 per m of depth (the open area of each cell times its liquid fraction)."""
        area = self._area[:, 1:self.ny + 1, 1:self.nx + 1]
        return (self.liquid_fraction() * area).sum(axis=(1, 2)) * self.dx**2

    def observed_field(self, out: np.ndarray | None = None) -> np.ndarray:
        """(B, 2, ny, nx) float32 cell-centred velocity (u, v) as a controller sees it, row 0 at the
        floor: for a liquid, zero outside it (paper Section 4.1). Written into ``out`` if given."""
        if out is None:
            out = np.empty((self.batch, 2, self.ny, self.nx), np.float32)
        sk.observe_velocity_batch(self._u, self._v, self._c, self.liquid, out)
        return out

    def observed_velocity(self) -> np.ndarray:
        """(B, ny, nx, 2) cell-centred velocity as a controller sees it: for a liquid, zero
        outside it (paper Section 4.1); otherwise :meth:`cell_velocity`."""
        vel = self.cell_velocity()
        if self.liquid:
            vel *= (self.level_set < 0.0)[..., None]
        return vel

    @property
    def pressure(self) -> np.ndarray:
        return self._q[:, 1:self.ny + 1, 1:self.nx + 1] * (self.dx / self.dt)

    @property
    def face_weight_x(self) -> np.ndarray:
        return self._wx[:, 1:self.ny + 1, 1:self.nx + 2]

    @property
    def face_weight_y(self) -> np.ndarray:
        return self._wy[:, 1:self.ny + 2, 1:self.nx + 1]

    def face_coordinates(self):
        """((xu, yu), (xv, yv)): coordinates of u faces (ny, nx + 1) and v faces (ny + 1, nx), m."""
        dx = self.dx
        xu, yu = np.meshgrid(np.arange(self.nx + 1) * dx, (np.arange(self.ny) + 0.5) * dx)
        xv, yv = np.meshgrid((np.arange(self.nx) + 0.5) * dx, np.arange(self.ny + 1) * dx)
        return (xu, yu), (xv, yv)

    def cell_coordinates(self):
        """(x, y) of cell centres, each (ny, nx), m."""
        dx = self.dx
        return np.meshgrid((np.arange(self.nx) + 0.5) * dx, (np.arange(self.ny) + 0.5) * dx)

    def set_velocity(self, fu, fv, project: bool = False) -> None:
        """Set u = fu(x, y), v = fv(x, y) at the faces of every simulation (vectorised callables)."""
        (xu, yu), (xv, yv) = self.face_coordinates()
        self.u[...] = fu(xu, yu)
        self.v[...] = fv(xv, yv)
        self._q[...] = 0.0  # the last pressure belonged to another velocity field
        if self.periodic_x:
            self.u[:, :, -1] = self.u[:, :, 0]
        if self.periodic_y:
            self.v[:, -1, :] = self.v[:, 0, :]
        self._fill_ghosts()
        if project:
            self.project()

    def cell_velocity(self) -> np.ndarray:
        """Velocity averaged to cell centres, (B, ny, nx, 2), m/s."""
        u, v = self.u, self.v
        return np.stack([0.5 * (u[:, :, :-1] + u[:, :, 1:]), 0.5 * (v[:, :-1, :] + v[:, 1:, :])], axis=-1)

    def vorticity(self) -> np.ndarray:
        """dv/dx - du/dy at cell centres from the centred velocity, (B, ny, nx), 1/s."""
        c = self.cell_velocity()
        return np.gradient(c[..., 1], self.dx, axis=2) - np.gradient(c[..., 0], self.dx, axis=1)

    def divergence(self) -> np.ndarray:
        """Weighted discrete divergence per cell, (B, ny, nx), 1/s (what the projection removes)."""
        out = np.zeros((self.batch, self.ny + 2, self.nx + 2))
        for b in range(self.batch):
            pk.divergence_rhs(self._u[b], self._v[b], self._us_u[b], self._us_v[b], self._wx[b], self._wy[b],
                              out[b], self.nx, self.ny)
        return -out[:, 1:self.ny + 1, 1:self.nx + 1] / self.dx

    def weighted_kinetic_energy(self) -> np.ndarray:
        """Kinetic energy per simulation in the face-weight norm, (B,), J/m at unit density."""
        self.diagnostics()
        return self.kinetic_energy.copy()

    # ------------------------------------------------------------------------------------------
    # the rigid body
    # ------------------------------------------------------------------------------------------
    @property
    def body_position(self) -> np.ndarray:
        """(B, 2) body centre, m (a view: writing it moves the body before the next step)."""
        return self.body_state[:, 0:2]

    @property
    def body_angle(self) -> np.ndarray:
        return self.body_state[:, 2]

    @property
    def body_velocity(self) -> np.ndarray:
        """(B, 2) m/s (a view)."""
        return self.body_state[:, 3:5]

    @property
    def body_angular_velocity(self) -> np.ndarray:
        return self.body_state[:, 5]

    def body_momentum(self) -> np.ndarray:
        """(B, 2) body momentum with the per-axis effective masses of the last solve, in the units
        of :meth:`fluid_momentum` (kg m/s per m of depth at unit fluid density)."""
        return self.body_mass[:, 0:2] * self.body_state[:, 3:5] * self.dx**2

    def fluid_momentum(self) -> np.ndarray:
        """(B, 2) fluid momentum sum_f w_f u_f dx^2 over distinct faces (unit fluid density)."""
        nxu = self.nx if self.periodic_x else self.nx + 1
        nyv = self.ny if self.periodic_y else self.ny + 1
        px = (self.face_weight_x[:, :, :nxu] * self.u[:, :, :nxu]).sum(axis=(1, 2))
        py = (self.face_weight_y[:, :nyv, :] * self.v[:, :nyv, :]).sum(axis=(1, 2))
        return np.stack([px, py], axis=1) * self.dx**2

    def effective_body_energy(self) -> np.ndarray:
        """(B,) body energy in the masses the coupled solve uses (the per-axis effective masses
        of the last solve): kinetic plus the net weight's potential above y = 0, J per m of depth
        at unit fluid density. The energy that the coupled projection cannot increase."""
        body = self.flow.body
        if body is None:
            return np.zeros(self.batch)
        m, v = self.body_mass, self.body_state
        ke = 0.5 * (m[:, 0] * v[:, 3] ** 2 + m[:, 1] * v[:, 4] ** 2 + m[:, 2] * v[:, 5] ** 2)
        pe = m[:, 1] * (1.0 - 1.0 / body.density_ratio) * self.config.gravity * v[:, 1]
        return (ke + pe) * self.dx**2

    def body_outline(self, n: int = 64) -> np.ndarray:
        """(B, n + 1, 2) closed outline of the body in world metres (for drawing)."""
        body = self.flow.body
        if body is None:
            raise AttributeError("this flow has no body (FlowSpec.body is None)")
        if body.shape == "ball":
            t = np.linspace(0.0, 2.0 * np.pi, n + 1)
            local = body.radius * np.stack([np.cos(t), np.sin(t)], axis=1)
        else:
            a, w = body.bars
            w *= 0.5
            local = np.array([[a, -w], [a, w], [w, w], [w, a], [-w, a], [-w, w], [-a, w], [-a, -w],
                              [-w, -w], [-w, -a], [w, -a], [w, -w], [a, -w]])
        th = self.body_state[:, 2]
        c, s_ = np.cos(th)[:, None], np.sin(th)[:, None]
        x = c * local[None, :, 0] - s_ * local[None, :, 1] + self.body_state[:, 0:1]
        y = s_ * local[None, :, 0] + c * local[None, :, 1] + self.body_state[:, 1:2]
        return np.stack([x, y], axis=-1)

    def jet_geometry(self):
        """Spout centres (B, J, 2) and unit directions (B, J, 2) in world metres (for drawing)."""
        B, J = self.jet_position.shape
        origins = np.zeros((B, J, 2))
        dirs = np.zeros((B, J, 2))
        W, H = self.config.width, self.config.height
        for k, jet in enumerate(self.flow.jets):
            s = jet.side
            n = {"left": (1.0, 0.0), "right": (-1.0, 0.0), "bottom": (0.0, 1.0), "top": (0.0, -1.0)}[s]
            pos = self.jet_position[:, k]
            if s in ("bottom", "top"):
                origins[:, k, 0] = pos
                origins[:, k, 1] = 0.0 if s == "bottom" else H
            else:
                origins[:, k, 0] = 0.0 if s == "left" else W
                origins[:, k, 1] = pos
            th = self.jet_tilt[:, k]
            dirs[:, k, 0] = n[0] * np.cos(th) - n[1] * np.sin(th)
            dirs[:, k, 1] = n[0] * np.sin(th) + n[1] * np.cos(th)
        return origins, dirs


__all__ = ["BatchSolver", "BlowUpError", "advect_passive"]


def advect_passive(field: np.ndarray, u: np.ndarray, v: np.ndarray, dt: float, dx: float, steps: int,
                   scheme: str = "maccormack", clamp: bool = True, periodic: bool = False) -> np.ndarray:
    """Advect a cell-centred scalar by a fixed velocity field for ``steps`` steps of dt.

    Args:
        field: (ny, nx) values at cell centres.
        u: (ny, nx + 1) x-velocity on x-faces; v: (ny + 1, nx) y-velocity on y-faces, m/s.
        scheme: "semi_lagrangian" or "maccormack".
        periodic: wrap both axes (else zero-gradient sides).
    Returns:
        The advected field, (ny, nx).
    """
    ny, nx = field.shape
    c = np.zeros((ny + 2, nx + 2))
    c[1:-1, 1:-1] = field
    uu = np.zeros((ny + 2, nx + 3))
    vv = np.zeros((ny + 3, nx + 2))
    uu[1:-1, 1:-1] = u
    vv[1:-1, 1:-1] = v
    kinds = np.full(4, BOUNDARY_PERIODIC if periodic else BOUNDARY_OPEN, dtype=np.int64)
    tang = np.zeros((4, max(nx, ny) + 3))
    bk.fill_velocity_ghosts(uu, vv, np.zeros_like(uu), np.zeros_like(vv), kinds, tang, tang, nx, ny)
    c_new, c_hat, c_min, c_max = (np.zeros_like(c) for _ in range(4))
    args = (nx * dx, ny * dx, periodic, periodic)
    for _ in range(steps):
        bk.fill_scalar_ghosts(c, kinds, nx, ny)
        if scheme == "maccormack":
            ak.advect_semi_lagrangian(c, uu, vv, c_hat, c_min, c_max, 2, nx, ny, dt, dx, *args, True)
            bk.fill_scalar_ghosts(c_hat, kinds, nx, ny)
            ak.advect_semi_lagrangian(c_hat, uu, vv, c_new, c_min, c_max, 2, nx, ny, -dt, dx, *args, False)
            ak.maccormack_correct(c, c_hat, c_new, c_min, c_max, c_new, nx, ny, clamp)
        else:
            ak.advect_semi_lagrangian(c, uu, vv, c_new, c_min, c_max, 2, nx, ny, dt, dx, *args, False)
        c, c_new = c_new, c
    return c[1:-1, 1:-1].copy()


def _write_h5_atomically(path: Path, arrays: dict, attrs: dict) -> Path:
    """Write ``arrays`` (dataset name -> array) and root ``attrs`` to ``path`` atomically
    (:mod:`fluidrl.atomic`), so a crash leaves no half-written dump."""
    import h5py  # imported on first use: only a blow-up (or an explicit dump) needs it

    from fluidrl.atomic import atomic_path

    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for name, array in arrays.items():
            f.create_dataset(name, data=np.asarray(array))
        for name, value in attrs.items():
            f.attrs[name] = value
    return path
