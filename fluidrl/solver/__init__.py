"""fluidrl.solver: a batched numba solver for 2D incompressible flow on a MAC grid.

Quick use (a lid-driven cavity of your own)::

    from fluidrl.solver import BatchSolver, SolverConfig, FlowSpec, Boundary, ViscosityConfig
    cfg = SolverConfig(nx=64, ny=64, width=1.0, height=1.0, dt=0.005,
                       viscosity=ViscosityConfig(nu=0.01))
    flow = FlowSpec(top=Boundary(kind="wall", slip=False, wall_speed=1.0),
                    left=Boundary(slip=False), right=Boundary(slip=False), bottom=Boundary(slip=False))
    sim = BatchSolver(cfg, flow, batch=1)
    sim.step(1000)
    u, v = sim.u, sim.v            # (B, ny, nx+1) on x-faces, (B, ny+1, nx) on y-faces, m/s

Jets: ``FlowSpec(jets=[JetSpec(side="bottom", radius=0.12, speed=5.0)])``, then set
``sim.jet_position[b, k]`` (m along the side), ``sim.jet_tilt[b, k]`` (rad, counter-clockwise from
the inward normal) and ``sim.jet_on[b, k]`` (0/1) before each ``sim.step()`` (``sim.jet_state``,
(B, J, 4): the position and tilt with their rates, a view of the same arrays).
See :class:`BatchSolver` for the fields, their shapes and staggering.
"""

import hashlib
import os
from pathlib import Path

import fluidrl.runtime  # noqa: F401,E402  (the process's OpenMP wait policy, set before numba loads a runtime)


def _kernel_cache_dir() -> str:
    # numba's on-disk cache checks only the timestamp of the file holding the jitted function,
    # not of the kernels it calls from other modules; keying the directory by a hash of every
    # kernel source makes a stale compiled kernel impossible.
    digest = hashlib.sha256()
    for path in sorted((Path(__file__).parent / "kernels").glob("*.py")):
        digest.update(path.read_bytes())
    base = os.environ.get("FLUIDRL_CACHE_DIR", str(Path.home() / ".cache" / "fluidrl"))
    return str(Path(base) / f"numba-{digest.hexdigest()[:16]}")


import numba

if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _kernel_cache_dir()

def step_kernel_cached(liquid: bool) -> bool:
    """Whether the kernel cache holds the step kernel of a flow kind (a liquid's or the other's):
    where it does not, the first step compiles it (a minute or two on 2 cores, once per machine
    and kernel source; the cache lives under ``FLUIDRL_CACHE_DIR``, default ``~/.cache/fluidrl``)."""
    import sys

    from fluidrl.solver.kernels import step

    kernel = step.step_liquid_batch if liquid else step.step_smoke_batch
    # numba offers no call that asks its cache for a kernel without compiling it. What it makes
    # public is the dispatcher's cache directory (``stats.cache_path``) and, in its caching notes,
    # that the directory holds one index file (.nbi) per function; the index is named after the
    # function, its line and the Python version (<module>.<name>-<line>.py<XY>.nbi)
    version = f"py{sys.version_info.major}{sys.version_info.minor}"
    return any(Path(kernel.stats.cache_path).glob(f"*.{kernel.__name__}-*.{version}*.nbi"))


from fluidrl.solver.config import (
    BlowupConfig,
    ConfigError,
    PressureConfig,
    SolverConfig,
    ViscosityConfig,
)
from fluidrl.solver.solver import BatchSolver, BlowUpError, advect_passive
from fluidrl.solver.spec import BodySpec, Boundary, Box, Disk, FlowSpec, JetSpec

__all__ = [
    "BatchSolver",
    "BlowUpError",
    "BlowupConfig",
    "BodySpec",
    "Boundary",
    "Box",
    "ConfigError",
    "Disk",
    "FlowSpec",
    "JetSpec",
    "PressureConfig",
    "SolverConfig",
    "ViscosityConfig",
    "advect_passive",
    "step_kernel_cached",
]
