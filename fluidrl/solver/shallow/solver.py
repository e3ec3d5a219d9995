"""The batched shallow-water solver: B independent simulations of one basin, stepped by the
hydrostatic-reconstruction kernels of ``fluidrl.solver.shallow.kernels`` (Audusse et al. 2004 with
the central-upwind flux of Kurganov & Petrova 2007) or, for reference, by the plain KP07 kernels of
``fluidrl.solver.shallow.kernels_kp07`` (``ShallowNumerics.scheme``).

Frame and units: x along the ``nx`` columns (``width`` m), y along the ``ny`` rows (``height``
m), z up; SI units. Cell-centred fields are (B, ny, nx), row 0 at y = 0. The left wall (x = 0)
may carry source regions that impose a water depth (an inflow/outflow boundary); every other wall
reflects.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from fluidrl.solver.config import _check
from fluidrl.solver.shallow import kernels as kk
from fluidrl.solver.shallow import kernels_kp07 as kp07

_POOLS: dict[int, ThreadPoolExecutor] = {}


def _pool(threads: int) -> ThreadPoolExecutor:
    """The process's pool of ``threads`` worker threads (made on first use, shared by solvers)."""
    if threads not in _POOLS:
        _POOLS[threads] = ThreadPoolExecutor(threads, thread_name_prefix="shallow")
    return _POOLS[threads]


SCHEMES = ("hydrostatic", "kp07")
"""hydrostatic: Audusse et al.'s reconstruction at every face (exactly well-balanced, shorelines
included); kp07: the plain KP07 scheme (well-balanced only where fully wet), the reference."""


@dataclass
class ShallowNumerics:
    """The numerics of the scheme (defaults as in KP07 and metno/gpu-ocean)."""

    scheme: str = "hydrostatic"
    """hydrostatic (Audusse et al. 2004 at the faces, central-upwind fluxes) or kp07 (the plain KP07
    scheme, kept as the reference)."""
    gravity: float = 9.81
    """g, m/s^2."""
    theta: float = 1.3
    """Generalised minmod parameter in [1, 2] (1: plain minmod; gpu-ocean's KP07 uses 1.3)."""
    kappa: float = 1e-3
    """Desingularisation depth, m: velocities of layers thinner than ~kappa are damped to 0
    (hydrostatic: u = 2 h (hu) / (h^2 + max(h^2, kappa^2)); kp07: its Eq. 2.17)."""
    cfl: float = 0.5
    """The Courant number of a sub-step, dt (a_x / dx + a_y / dy) <= cfl with a_x, a_y the largest
    face speeds; positivity holds for cfl <= 1/2 (module docstring of ``kernels``). The kp07
    reference takes its own form, dt = cfl / 2 min(dx / a_x, dy / a_y) (KP07's 1/4 at 0.5)."""
    max_substeps: int = 20000
    """A member needing more sub-steps than this in one call is reported as blown up."""

    def validate(self, key: str = "scene.numerics") -> None:
        _check(self.gravity > 0.0, f"{key}.gravity", "> 0 m/s^2", self.gravity)
        _check(1.0 <= self.theta <= 2.0, f"{key}.theta", "in [1, 2]", self.theta)
        _check(self.kappa >= 1e-12, f"{key}.kappa", ">= 1e-12 m (thinner, the desingularisation's kappa^4 products underflow)",
               self.kappa)
        _check(self.scheme in SCHEMES, f"{key}.scheme", f"one of {SCHEMES}", self.scheme)
        _check(0.0 < self.cfl <= 0.5, f"{key}.cfl", "in (0, 0.5] (the positivity bound dt (a_x/dx + a_y/dy) <= 1/2)",
               self.cfl)
        _check(self.max_substeps >= 1, f"{key}.max_substeps", ">= 1", self.max_substeps)


@dataclass
class ShallowGeometry:
    """A basin: the grid, the bed at cell corners and the left wall's source regions."""

    nx: int
    ny: int
    width: float
    """Extent in x, m."""
    height: float
    """Extent in y, m."""
    bed_corners: np.ndarray
    """(ny + 1, nx + 1) bed elevation at the cell corners, m (continuous, bilinear in a cell)."""
    source_region: np.ndarray = field(default=None)
    """(ny,) int: per row of the left wall, the index of the source region there, or -1 (wall)."""
    sources: int = 0
    """K, the number of source regions."""

    def __post_init__(self):
        if self.source_region is None:
            self.source_region = -np.ones(self.ny, dtype=np.int64)
        self.source_region = np.ascontiguousarray(self.source_region, dtype=np.int64)
        if self.bed_corners.shape != (self.ny + 1, self.nx + 1):
            raise ValueError(f"bed_corners must have shape {(self.ny + 1, self.nx + 1)}, got {self.bed_corners.shape}")

    @property
    def dx(self) -> float:
        return self.width / self.nx

    @property
    def dy(self) -> float:
        return self.height / self.ny

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(x (nx,), y (ny,)) of the cell centres, m."""
        return (np.arange(self.nx) + 0.5) * self.dx, (np.arange(self.ny) + 0.5) * self.dy


class BlowUp(RuntimeError):
    """A member's state became non-finite or it needed more sub-steps than allowed."""

    def __init__(self, message: str, step: int, scene: str, dump_path: Path | None):
        super().__init__(message)
        self.step, self.scene, self.dump_path = step, scene, dump_path


class ShallowWaterSolver:
    """B shallow-water simulations over one bed.

    Args:
        geometry: the basin.
        numerics: the scheme's parameters.
        batch: B.
        name: names the simulation in blow-up messages and dumps.
        dump_dir: where a blow-up's state is dumped (``blowup_<name>_step<k>.npz``; the scenes pass
            ``solver.blowup.dump_dir``), or None to dump nothing (a problem rebuilt from its
            arguments, as the validation cases are).

    State: ``q`` (B, 3, ny + 4, nx + 4) the cell averages (w, hu, hv) with 2 ghost layers
    (``fluidrl.solver.shallow.kernels``); ``source_depth`` (B, K) the depth each source region
    imposes, m, read at every sub-step (set it before :meth:`step`). The scratch arrays are those
    of ``numerics.scheme`` only.
    """

    @staticmethod
    def check(numerics: ShallowNumerics, nx: int) -> None:
        """Every rule on the numerics and the grid that the constructor enforces, without allocating
        anything (so a command can refuse a config before it builds a solver).

        Raises:
            ConfigError: One line naming the key to change.
        """
        numerics.validate()
        if numerics.scheme == "hydrostatic":
            _check(nx <= kk.MAX_NX, "solver.nx", f"<= {kk.MAX_NX} (the row buffers of the hydrostatic kernels)", nx)

    def __init__(self, geometry: ShallowGeometry, numerics: ShallowNumerics, batch: int = 1, name: str = "shallow",
                 dump_dir: str | Path | None = "."):
        self.check(numerics, geometry.nx)
        self.geometry, self.numerics, self.batch, self.name = geometry, numerics, batch, name
        self.dump_dir = None if dump_dir is None else Path(dump_dir)
        g = geometry
        self.nx, self.ny, self.dx, self.dy = g.nx, g.ny, g.dx, g.dy
        corners = np.pad(np.asarray(g.bed_corners, dtype=np.float64), 2, mode="reflect")   # (ny + 5, nx + 5)
        self.b_cell = 0.25 * (corners[:-1, :-1] + corners[1:, :-1] + corners[:-1, 1:] + corners[1:, 1:])
        P, Q = g.ny + 4, g.nx + 4
        self.q = np.zeros((batch, 3, P, Q))
        self.q[:, 0] = self.b_cell
        self._q1 = np.zeros_like(self.q)
        if numerics.scheme == "hydrostatic":
            self._q2 = np.zeros_like(self.q)                         # every other sub-step's state
            self._depth = np.zeros((batch, P, Q))                    # h of a stage's state
            self._res = np.zeros((batch, 3, g.ny, g.nx))             # its residual L(q)
            self._buf = np.zeros((batch, kk.NB * kk.QP))              # row buffers (slopes, fluxes)
        else:
            self.b_face_x = np.ascontiguousarray(0.5 * (corners[:-1, :] + corners[1:, :]))  # (P, Q + 1)
            self.b_face_y = np.ascontiguousarray(0.5 * (corners[:, :-1] + corners[:, 1:]))  # (P + 1, Q)
            self._fx = np.zeros((batch, 3, g.ny, g.nx + 1))
            self._fy = np.zeros((batch, 3, g.ny + 1, g.nx))
        self._prof = np.zeros((batch, kk.NT), dtype=np.int64)
        self.source_depth = np.zeros((batch, max(g.sources, 1)))
        self.substeps = np.zeros(batch, dtype=np.int64)
        """(B,) sub-steps the last :meth:`step` took."""
        self.depth_added = np.zeros(batch)
        """(B,) depth the positivity clamp added in the last step (round-off only), m summed over cells."""
        self.step_count = 0
        self.time = 0.0
        cfl = numerics.cfl if numerics.scheme == "hydrostatic" else 0.5 * numerics.cfl
        self._numerics = (g.dx, g.dy, numerics.gravity, numerics.theta, numerics.kappa, cfl)

    # ------------------------------------------------------------------------------------------
    def set_still(self, members, level: float) -> None:
        """Still water of surface elevation ``level`` m (dry where the bed is higher)."""
        idx = np.atleast_1d(members)
        self.q[idx, 0] = np.maximum(level, self.b_cell)
        self.q[idx, 1:] = 0.0

    def set_depth(self, members, h: np.ndarray, hu: np.ndarray | None = None, hv: np.ndarray | None = None) -> None:
        """Interior depth (ny, nx) (and discharges) of the members; ghosts are filled by step."""
        idx = np.atleast_1d(members)
        s = np.s_[2:self.ny + 2, 2:self.nx + 2]
        self.q[idx, 0, s[0], s[1]] = self.b_cell[s] + np.maximum(h, 0.0)
        self.q[idx, 1, s[0], s[1]] = 0.0 if hu is None else hu
        self.q[idx, 2, s[0], s[1]] = 0.0 if hv is None else hv

    def step(self, t_end: float) -> np.ndarray:
        """Advance every member by t_end seconds (as many CFL-bounded sub-steps as each needs).

        Returns:
            (B,) sub-steps taken.

        Raises:
            BlowUp: a member's state is not finite or it ran out of sub-steps; the state is dumped.
        """
        if self.numerics.scheme == "hydrostatic":
            # the members on threads (the kernel releases the GIL), as many as numba's thread count
            t_end = float(t_end)
            threads = min(numba.get_num_threads(), self.batch)
            if threads == 1:
                for b in range(self.batch):
                    self._advance_member(b, t_end)
            else:
                list(_pool(threads).map(lambda b: self._advance_member(b, t_end), range(self.batch)))
        else:
            kp07.advance_kp07(self.q, self._q1, self._fx, self._fy, self.b_cell, self.b_face_x, self.b_face_y,
                              self.geometry.source_region, self.source_depth, self._numerics, float(t_end),
                              self.numerics.max_substeps, self.substeps, self.depth_added)
        self.step_count += 1
        self.time += t_end
        self._check(t_end)
        return self.substeps

    def _advance_member(self, b: int, t_end: float) -> None:
        n, added = kk.advance_hydrostatic(self.q[b], self._q1[b], self._q2[b], self._depth[b], self._res[b], self._buf[b],
                                          self.b_cell, self.geometry.source_region, self.source_depth[b],
                                          self._numerics, t_end, self.numerics.max_substeps, self._prof[b])
        self.substeps[b] = n
        self.depth_added[b] = added

    def reset_stage_seconds(self) -> None:
        """Zero the per-stage timers (the hydrostatic scheme's; the kp07 reference has none)."""
        self._prof[:] = 0

    def stage_seconds(self) -> dict[str, np.ndarray]:
        """Seconds per stage of the advance since the last reset, (B,) each: ``advance`` (all of a
        member's sub-steps), ``fluxes``, ``update`` (``fluidrl.solver.shallow.kernels``). Zeros for
        the kp07 reference."""
        return {name: self._prof[:, k] * 1e-9 for k, name in enumerate(kk.STAGE_NAMES)}

    def _check(self, t_end: float) -> None:
        finite = np.isfinite(self.q).reshape(self.batch, -1).all(axis=1)
        short = self.substeps >= self.numerics.max_substeps
        bad = np.flatnonzero(~finite | short)
        if bad.size == 0:
            return
        b = int(bad[0])
        what = "non-finite fields" if not finite[b] else (
            f"{self.substeps[b]} sub-steps did not reach dt = {t_end:g} s (scene.numerics.max_substeps)")
        where = f"blow-up in scene '{self.name}' at step {self.step_count} (t = {self.time:.4g} s, batch member {b})"
        if self.dump_dir is None:
            raise BlowUp(f"{where}: {what}; state not dumped", self.step_count, self.name, None)
        path = self.dump_dir / f"blowup_{self.name}_step{self.step_count}.npz"
        try:
            np.savez(path, q=self.q, source_depth=self.source_depth, b_cell=self.b_cell, substeps=self.substeps)
        except OSError as exc:
            # the blow-up is the news; a dump that could not be written must not hide it
            raise BlowUp(f"{where}: {what}; the state could not be dumped ({exc})", self.step_count, self.name,
                         None) from None
        raise BlowUp(f"{where}: {what}; state dumped to {path}", self.step_count, self.name, path)

    # ------------------------------------------------------------------------------------------
    # fields (B, ny, nx), m and m/s
    # ------------------------------------------------------------------------------------------
    def _interior(self, k: int) -> np.ndarray:
        return self.q[:, k, 2:self.ny + 2, 2:self.nx + 2]

    @property
    def surface(self) -> np.ndarray:
        """w = h + B, m."""
        return self._interior(0)

    @property
    def bed(self) -> np.ndarray:
        """(ny, nx) B at cell centres, m."""
        return self.b_cell[2:self.ny + 2, 2:self.nx + 2]

    @property
    def depth(self) -> np.ndarray:
        return np.maximum(self.surface - self.bed, 0.0)

    @property
    def hu(self) -> np.ndarray:
        return self._interior(1)

    @property
    def hv(self) -> np.ndarray:
        return self._interior(2)

    def velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """Desingularised cell velocities (u, v), each (B, ny, nx), m/s, as the scheme's kernels
        form them: hydrostatic u = 2 h (hu) / (h^2 + max(h^2, kappa^2)) (``kernels.
        desingularised_velocity``), kp07 u = sqrt(2) h (hu) / sqrt(h^4 + max(h^4, kappa^4))."""
        h = self.depth
        if self.numerics.scheme == "hydrostatic":
            den = h * h + np.maximum(h * h, self.numerics.kappa**2)
            return 2.0 * h * self.hu / den, 2.0 * h * self.hv / den
        h4 = h**4
        den = np.sqrt(h4 + np.maximum(h4, self.numerics.kappa**4))
        return np.sqrt(2.0) * h * self.hu / den, np.sqrt(2.0) * h * self.hv / den

    def volume(self) -> np.ndarray:
        """(B,) water volume, m^3."""
        return self.depth.sum(axis=(1, 2)) * self.dx * self.dy

    def sample(self, points: np.ndarray) -> np.ndarray:
        """(B, 6) bilinear (h, w, u, v, dw/dx, dw/dy) at one point (x, y, .) per member (B, 3); the
        velocities desingularised as :meth:`velocity` does."""
        out = np.zeros((self.batch, 6))
        kernels = kk if self.numerics.scheme == "hydrostatic" else kp07
        kernels.sample_surface(self.q, self.b_cell, np.ascontiguousarray(points, dtype=np.float64), self.dx, self.dy,
                          self.numerics.kappa, out)
        return out
