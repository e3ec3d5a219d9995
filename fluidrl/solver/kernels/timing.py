"""Stage timers inside the step kernel: a monotonic clock callable in nopython mode.

Each simulation keeps a row of accumulated nanoseconds, one slot per stage of the step (the
``T_*`` indices below), filled by the step itself, so a profile times exactly the code that runs
in training, with no second driver to drift from it. A reading costs ~20 ns (the vDSO's
``clock_gettime``); a step reads the clock ~10 times plus twice per multigrid level per V-cycle,
a few microseconds against a step of 2-4 ms.

The clock is libc's ``clock_gettime`` declared by name, so the kernels stay cacheable (a ctypes
function pointer would be baked in as an address and disable numba's cache). Where libc has no
``clock_gettime`` (Windows) the clock reads 0 and the profile is empty.
"""

import sys

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

T_STEP = 0
"""The whole step of the simulation (the kernel body of one batch member)."""
T_ADVECT_SCALAR = 1
"""The smoke density's or the level set's advection (with its ghosts)."""
T_ADVECT_VELOCITY = 2
"""The velocity's advection, with the trapezoidal split's half gradients."""
T_JETS = 3
T_VISCOSITY = 4
T_BODY_PREDICT = 5
"""Gravity on the fluid, the body's gravity and contact velocities before the solve."""
T_SURFACE = 6
"""A liquid's open area, level-set maintenance (sources, drains, reinitialisation, volume), the
ghost-fluid classification and the MIC(0) factorisation."""
T_BODY_COUPLE = 7
"""The body's rasterisation at its position: fractions, face weights, masses, the J list, the
multigrid levels' weights (or the MIC(0) factor) of the new geometry."""
T_RHS = 8
"""The divergence right-hand side."""
T_SOLVE = 9
"""The PCG solve (push-only active-set rounds included), preconditioner included."""
T_PRECONDITION = 10
"""The preconditioner's applications inside the solve (V-cycles or the MIC(0) substitutions)."""
T_UPDATE = 11
"""The body's pressure force and velocity, the velocity update by the pressure gradient, ghosts."""
T_EXTRAPOLATE = 12
"""A liquid's velocity extrapolation into the air."""
T_BODY_ADVANCE = 13
"""The body's motion with its sub-stepped contacts."""
T_DIAGNOSTICS = 14
T_LEVEL = 15
"""T_LEVEL + l: the V-cycle's work on multigrid level l (smoothing, residual and restriction on the
way down, prolongation and smoothing on the way up; the coarsest level's dense solve)."""
MAX_LEVELS = 12
NT = T_LEVEL + MAX_LEVELS

STAGE_NAMES = ("step", "advect_scalar", "advect_velocity", "jets", "viscosity", "body_predict", "surface",
               "body_couple", "rhs", "solve", "precondition", "update", "extrapolate", "body_advance", "diagnostics")
"""Names of the slots T_STEP .. T_DIAGNOSTICS, in order (the levels are ``level_<l>``)."""

_CLOCK_MONOTONIC = 6 if sys.platform == "darwin" else 1
_HAS_CLOCK = sys.platform != "win32"


@intrinsic
def now_ns(typingctx):
    """Monotonic time in ns (int64), read in nopython mode; 0 where libc has no clock_gettime."""
    sig = types.int64()

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        if not _HAS_CLOCK:
            return ir.Constant(i64, 0)
        timespec = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(ir.IntType(32), [ir.IntType(32), timespec.as_pointer()])
        fn = builder.module.globals.get("clock_gettime")
        if fn is None:
            fn = ir.Function(builder.module, fnty, name="clock_gettime")
        ts = builder.alloca(timespec)
        builder.call(fn, [ir.Constant(ir.IntType(32), _CLOCK_MONOTONIC), ts])
        sec = builder.load(builder.gep(ts, [ir.Constant(ir.IntType(32), 0), ir.Constant(ir.IntType(32), 0)]))
        nsec = builder.load(builder.gep(ts, [ir.Constant(ir.IntType(32), 0), ir.Constant(ir.IntType(32), 1)]))
        return builder.add(builder.mul(sec, ir.Constant(i64, 1_000_000_000)), nsec)

    return sig, codegen
