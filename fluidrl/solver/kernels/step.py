"""Batched stage kernels: one parallel loop over the batch of independent simulations.

Each stage is one call over arrays shaped [B, ...]; inside, a simulation runs serially (a
parallel region per solver iteration would cost more than the iteration, see the brief). Every
kernel exists twice, compiled serial (one simulation, or one thread) and parallel over the batch;
:func:`batch_kernel` builds both from the same Python source.
"""

import types

import numpy as np
from numba import njit, prange

from fluidrl.solver.kernels import FASTMATH
from fluidrl.solver.kernels.advection import advect_semi_lagrangian, maccormack_correct
from fluidrl.solver.kernels.boundary import fill_scalar_ghosts, fill_velocity_ghosts
from fluidrl.solver.kernels.jets import apply_jets
from fluidrl.solver.kernels.pressure import (
    add_pressure_gradient,
    divergence_rhs,
    pcg_solve,
    shift_wall_ghosts,
    subtract_gradient,
)
from fluidrl.solver.kernels.viscosity import diffuse_implicit


class BatchKernel:
    """A stage kernel compiled serially and in parallel over the batch (lazily, cached on disk)."""

    def __init__(self, fn):
        self.serial = njit(cache=True, fastmath=FASTMATH)(fn)
        # numba's cache index is named after the function's qualname and line, not its flags: the
        # parallel build must be a differently named copy or it would load the serial machine code
        twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_parallel", fn.__defaults__, fn.__closure__)
        twin.__qualname__ = fn.__qualname__ + "_parallel"
        self.parallel = njit(cache=True, fastmath=FASTMATH, parallel=True)(twin)
        self.__doc__ = fn.__doc__
        self.__name__ = fn.__name__


def batch_kernel(fn):
    return BatchKernel(fn)


@batch_kernel
def fill_ghosts_batch(u, v, us_u, us_v, kinds, tang, tmask, nx, ny):
    """Fill velocity ghosts and wall-normal boundary faces of every simulation."""
    for b in prange(u.shape[0]):
        fill_velocity_ghosts(u[b], v[b], us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)


@batch_kernel
def pressure_gradient_batch(u, v, out_u, out_v, q, wx, wy, factor, shift_ghosts, us_u, us_v, kinds, tang,
                            tmask, nx, ny):
    """out = u + factor grad q on open faces of every simulation (out may alias u), ghosts refilled
    (shift_ghosts: for a shifted field that is not itself a velocity, see shift_wall_ghosts)."""
    px = kinds[0] == 2
    py = kinds[2] == 2
    for b in prange(u.shape[0]):
        if out_u.shape[1] > 1:
            out_u[b][:, :] = u[b]
            out_v[b][:, :] = v[b]
        add_pressure_gradient(out_u[b], out_v[b], q[b], wx[b], wy[b], factor, nx, ny, px, py)
        fill_velocity_ghosts(out_u[b], out_v[b], us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
        if shift_ghosts:
            shift_wall_ghosts(out_u[b], out_v[b], q[b], wx[b], wy[b], kinds, tmask[b], factor, nx, ny)


@batch_kernel
def advect_velocity_batch(fu, fv, u, v, u_new, v_new, u_hat, v_hat, u_min, u_max, v_min, v_max,
                          us_u, us_v, kinds, tang, tmask, scheme, clamp, dt, dx, nx, ny):
    """Advect the face field (fu, fv) by the velocity (u, v) into (u_new, v_new); scheme 0
    semi-Lagrangian, 1 MacCormack. (fu, fv) is (u, v) itself, or u minus half the last pressure
    impulse for the trapezoidal split. Ghosts of both must be filled on entry.
    """
    width = nx * dx
    height = ny * dx
    px = kinds[0] == 2
    py = kinds[2] == 2
    for b in prange(u.shape[0]):
        ub = u[b]
        vb = v[b]
        if scheme == 0:
            advect_semi_lagrangian(fu[b], ub, vb, u_new[b], u_min[b], u_max[b], 0, nx + 1, ny,
                                   dt, dx, width, height, px, py, False)
            advect_semi_lagrangian(fv[b], ub, vb, v_new[b], v_min[b], v_max[b], 1, nx, ny + 1,
                                   dt, dx, width, height, px, py, False)
        else:
            uh = u_hat[b]
            vh = v_hat[b]
            advect_semi_lagrangian(fu[b], ub, vb, uh, u_min[b], u_max[b], 0, nx + 1, ny,
                                   dt, dx, width, height, px, py, True)
            advect_semi_lagrangian(fv[b], ub, vb, vh, v_min[b], v_max[b], 1, nx, ny + 1,
                                   dt, dx, width, height, px, py, True)
            fill_velocity_ghosts(uh, vh, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
            advect_semi_lagrangian(uh, ub, vb, u_new[b], u_min[b], u_max[b], 0, nx + 1, ny,
                                   -dt, dx, width, height, px, py, False)
            advect_semi_lagrangian(vh, ub, vb, v_new[b], v_min[b], v_max[b], 1, nx, ny + 1,
                                   -dt, dx, width, height, px, py, False)
            maccormack_correct(fu[b], uh, u_new[b], u_min[b], u_max[b], u_new[b], nx + 1, ny, clamp)
            maccormack_correct(fv[b], vh, v_new[b], v_min[b], v_max[b], v_new[b], nx, ny + 1, clamp)


@batch_kernel
def advect_scalar_batch(c, c_new, c_hat, c_min, c_max, u, v, kinds, scheme, clamp, dt, dx, nx, ny):
    """Advect a cell-centred scalar (smoke density) by (u, v) into c_new."""
    width = nx * dx
    height = ny * dx
    px = kinds[0] == 2
    py = kinds[2] == 2
    for b in prange(c.shape[0]):
        cb = c[b]
        fill_scalar_ghosts(cb, kinds, nx, ny)
        if scheme == 0:
            advect_semi_lagrangian(cb, u[b], v[b], c_new[b], c_min[b], c_max[b], 2, nx, ny,
                                   dt, dx, width, height, px, py, False)
        else:
            ch = c_hat[b]
            advect_semi_lagrangian(cb, u[b], v[b], ch, c_min[b], c_max[b], 2, nx, ny,
                                   dt, dx, width, height, px, py, True)
            fill_scalar_ghosts(ch, kinds, nx, ny)
            advect_semi_lagrangian(ch, u[b], v[b], c_new[b], c_min[b], c_max[b], 2, nx, ny,
                                   -dt, dx, width, height, px, py, False)
            maccormack_correct(cb, ch, c_new[b], c_min[b], c_max[b], c_new[b], nx, ny, clamp)


@batch_kernel
def jets_batch(u, v, c, has_density, us_u, us_v, tang, tmask, tang_base, tmask_base, side, radius,
               speed, model, depth, tau, emit, pos, tilt, on, injected, dt, dx, nx, ny):
    """Apply every simulation's jets; injected[b] receives the kinetic energy they added."""
    for b in prange(u.shape[0]):
        injected[b] = apply_jets(u[b], v[b], c[b], has_density, us_u[b], us_v[b], tang[b], tmask[b],
                                 tang_base, tmask_base, side, radius, speed, model, depth, tau,
                                 emit, pos[b], tilt[b], on[b], dt, dx, nx, ny)


@batch_kernel
def viscosity_batch(u, v, s1u, s1v, s2u, s2v, s3u, s3v, s4u, s4v, zero_u, zero_v, us_u, us_v,
                    kinds, tang, zero_tang, tmask, wx, wy, a, theta, tol, max_iter, iters, resid,
                    nx, ny):
    """Implicit viscosity for every simulation (ghosts are refilled first)."""
    for b in prange(u.shape[0]):
        fill_velocity_ghosts(u[b], v[b], us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
        it, res = diffuse_implicit(u[b], v[b], s1u[b], s1v[b], s2u[b], s2v[b], s3u[b], s3v[b],
                                   s4u[b], s4v[b], zero_u, zero_v, kinds, tang[b], zero_tang,
                                   tmask[b], wx[b], wy[b], a, theta, tol, max_iter, nx, ny)
        iters[b] = it
        resid[b] = res


@batch_kernel
def project_batch(u, v, us_u, us_v, wx, wy, dinv, q, rhs, r, z, p, ap, method, tol, max_iter, singular,
                  n_active, lvl_b, lvl_x, lvl_t, lvl_wx, lvl_wy, lvl_dinv, lnx, lny, coarse_inv,
                  omega, sweeps, prec, kinds, tang, tmask, iters, resid, nx, ny):
    """Pressure projection of every simulation; iters[b], resid[b] report the PCG solve."""
    px = kinds[0] == 2
    py = kinds[2] == 2
    for b in prange(u.shape[0]):
        bsum, _ = divergence_rhs(u[b], v[b], us_u[b], us_v[b], wx[b], wy[b], rhs[b], nx, ny)
        it, res = pcg_solve(q[b], rhs[b], r[b], z[b], p[b], ap[b], wx[b], wy[b], dinv[b], method, tol,
                            max_iter, singular, n_active[b], bsum, lvl_b[b], lvl_x[b], lvl_t[b],
                            lvl_wx[b], lvl_wy[b], lvl_dinv[b], lnx, lny, coarse_inv[b], omega,
                            sweeps, prec[b], px, py)
        iters[b] = it
        resid[b] = res
        subtract_gradient(u[b], v[b], q[b], us_u[b], us_v[b], wx[b], wy[b], nx, ny, px, py)
        fill_velocity_ghosts(u[b], v[b], us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)


@batch_kernel
def diagnostics_batch(u, v, wx, wy, dx, nxu, nyv, nx, ny, kinetic, max_speed, finite):
    """Kinetic energy (face-weight norm, J/m at unit density), max face speed, all-finite flag.

    nxu / nyv: the number of distinct u columns / v rows (nx on a periodic axis, else nx + 1).
    """
    area = dx * dx
    for b in prange(u.shape[0]):
        ub = u[b]
        vb = v[b]
        wxb = wx[b]
        wyb = wy[b]
        ke = 0.0
        vmax = 0.0
        for j in range(1, ny + 1):
            for i in range(1, nxu + 1):
                val = ub[j, i]
                ke += wxb[j, i] * val * val
                vmax = max(vmax, abs(val))
        for j in range(1, nyv + 1):
            for i in range(1, nx + 1):
                val = vb[j, i]
                ke += wyb[j, i] * val * val
                vmax = max(vmax, abs(val))
        kinetic[b] = 0.5 * ke * area
        max_speed[b] = vmax
        finite[b] = np.isfinite(ke)


@batch_kernel
def swap_in_batch(dst, src):
    """dst[...] = src[...] (used where a buffer swap would break aliasing)."""
    for b in prange(dst.shape[0]):
        dst[b][:, :] = src[b]
