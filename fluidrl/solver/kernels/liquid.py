"""Liquid with a free surface: a level set, ghost-fluid pressure, velocity extrapolation, sources
and drains, and the push-only (wall-separating) coupling with a rigid body.

The liquid is where the level set ``phi`` (cell centres, m, signed distance, < 0 in the liquid)
is negative. Per projection, :func:`classify` turns it into the pressure operator:

- a face between two liquid cells keeps its weight, ``o = w``, and its gradient factor ``g = 1``;
- a face between a liquid cell and an air cell is a ghost-fluid face (Gibou et al. 2002): with
  theta = phi_l / (phi_l - phi_a) the liquid's share of the distance to the surface (clamped
  below by ``theta_min``, Batty's 0.01), ``o = w / theta`` and ``g = 1 / theta``, so that p = 0
  holds at the surface itself, not at the air cell's centre;
- a face between two air cells has ``o = g = 0``; air cells are not unknowns (dinv = 0, q = 0).

The system ``sum_f o_f (q_c - q_n) = b_c`` is then the one of :mod:`.pressure`, solved only over
liquid cells; the update is ``u_f -= g_f (q_+ - q_-)``. A flat surface at any height makes a
hydrostatic pressure linear in depth the exact discrete solution.

Liquid fraction of a cell: ``clamp(1/2 - phi / dx, 0, 1)`` (exact for a flat surface across the
cell), times its open area fraction ``area`` (static solids and the body taken out). Volumes are
m^2 (per m of depth).

Push-only coupling (Batty et al. 2007, Section 5): at the cells of the body's J list (the liquid
cells next to the body) q >= 0, solved as the complementarity problem
``0 <= q_C  _|_  (A q - b)_C >= 0`` by an active set warm-started from the last step: pinned
cells are Dirichlet q = 0, released when their multiplier (the divergence the solve leaves there,
liquid separating from the body) turns negative. The residual reported is the natural residual
``|| [b - A q on free cells; min(q, A q - b) on C] || / ||b||``.
"""

import math

import numpy as np
from numba import njit

from fluidrl.solver.kernels import FASTMATH
from fluidrl.solver.kernels.boundary import fill_scalar_ghosts
from fluidrl.solver.kernels.pressure import mic0_factor, pcg_solve, wrap_seam_faces
from fluidrl.solver.kernels.rigid import jacobian_transpose

# per-simulation liquid statistics, ``stats`` (NSTAT,): volumes in m^2 (per m of depth)
LS_VOLUME = 0        # liquid volume after this step's maintenance
LS_TARGET = 1        # initial volume + injected - drained: what the volume should be
LS_INJECTED = 2      # volume the jets injected, in all
LS_DRAINED = 3       # volume the drains removed, in all
LS_CORRECTION = 4    # sum of (volume before the correction - target): the level set's own drift
LS_ROUNDS = 5        # active-set rounds of the last push-only solve
LS_PINNED = 6        # cells held at q = 0 by the push-only condition in the last solve
LS_SURFACE = 7       # ghost-fluid (surface) faces in the last solve
NSTAT = 8

# liquid parameters, ``lq`` (NQ,)
Q_THETA_MIN = 0      # smallest ghost-fluid fraction theta
Q_LAYERS = 1         # velocity / level-set extrapolation depth, faces or cells
Q_BAND = 2           # |phi| cap after reinitialisation, m
Q_REINIT = 3         # 1: reinitialise in this step's maintenance
Q_VOLUME = 4         # 1: correct the volume to the target
Q_PUSH_ONLY = 5      # 1: the push-only (wall-separating) condition at the body
Q_MAX_OUTER = 6      # active-set rounds at most
Q_MAX_VOLUME = 7     # liquid volume at which the jets' spouts close, m^2 (0: never)
NQ = 8


@njit(cache=True, inline="always")
def _fraction(phi, dx):
    f = 0.5 - phi / dx
    return min(max(f, 0.0), 1.0)


@njit(cache=True, fastmath=FASTMATH)
def open_area(area_static, sx, sy, area, has_body, nx, ny):
    """area = static open area fraction of each cell minus the body's share (the mean of its
    four faces' body fractions), clamped to [0, 1]."""
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            a = area_static[j, i]
            if has_body:
                a -= 0.25 * (sx[j, i] + sx[j, i + 1] + sy[j, i] + sy[j + 1, i])
            area[j, i] = min(max(a, 0.0), 1.0)


@njit(cache=True, fastmath=FASTMATH)
def liquid_volume(phi, area, dx, nx, ny):
    """(volume, surface length) of the liquid: sum of fraction x open area x dx^2, and
    dx x the open area of the cells cut by the surface (the volume's rate of change per unit
    shift of phi)."""
    vol = 0.0
    length = 0.0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            a = area[j, i]
            f = 0.5 - phi[j, i] / dx
            if f >= 1.0:
                vol += a
            elif f > 0.0:
                vol += f * a
                length += a
    return vol * dx * dx, length * dx


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _ghost_fluid_face(w, pa, pb, theta_min):
    # (operator weight, gradient factor) of a face of open weight w between cells of level set
    # pa and pb: w and 1 inside the liquid, w / theta and 1 / theta across the surface, 0 in air
    if w <= 0.0:
        return 0.0, 0.0
    if pa < 0.0 and pb < 0.0:
        return w, 1.0
    if pa < 0.0 or pb < 0.0:
        pl = min(pa, pb)
        g = 1.0 / max(pl / (pl - max(pa, pb)), theta_min)
        return w * g, g
    return 0.0, 0.0


@njit(cache=True, fastmath=FASTMATH)
def classify(phi, wx, wy, ox, oy, gx, gy, dinv, q, theta_min, nx, ny):
    """Ghost-fluid operator weights (ox, oy), gradient factors (gx, gy) and the unknowns' inverse
    diagonal from the level set (its ghosts filled) and the open face weights; q is zeroed
    outside the unknowns. Returns (unknowns, surface faces, the highest row holding an unknown):
    the solve runs over rows 1..top only, all above is air at q = 0."""
    n_surface = 0
    for j in range(1, ny + 1):
        for i in range(1, nx + 2):
            o, g = _ghost_fluid_face(wx[j, i], phi[j, i - 1], phi[j, i], theta_min)
            ox[j, i] = o
            gx[j, i] = g
            if g > 0.0 and (phi[j, i - 1] < 0.0) != (phi[j, i] < 0.0):
                n_surface += 1
    for j in range(1, ny + 2):
        for i in range(1, nx + 1):
            o, g = _ghost_fluid_face(wy[j, i], phi[j - 1, i], phi[j, i], theta_min)
            oy[j, i] = o
            gy[j, i] = g
            if g > 0.0 and (phi[j - 1, i] < 0.0) != (phi[j, i] < 0.0):
                n_surface += 1
    n_active = 0
    top = 1
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            d = 0.0
            if phi[j, i] < 0.0:
                d = ox[j, i] + ox[j, i + 1] + oy[j, i] + oy[j + 1, i]
            if d > 0.0:
                dinv[j, i] = 1.0 / d
                n_active += 1
                top = j
            else:
                dinv[j, i] = 0.0
                q[j, i] = 0.0
    return n_active, n_surface, top


@njit(cache=True, fastmath=FASTMATH)
def mask_rhs(b, dinv, nx, ny):
    """Zero the right-hand side outside the unknowns (air cells)."""
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            if dinv[j, i] == 0.0:
                b[j, i] = 0.0


@njit(cache=True, fastmath=FASTMATH)
def subtract_gradient_liquid(u_face, v_face, q, us_u, us_v, wx, wy, gx, gy, nx, ny, periodic_x, periodic_y):
    """u_f -= g_f (q_+ - q_-) on faces touching the liquid; solid faces take the solid velocity;
    faces between two air cells are left to :func:`extrapolate_velocity`."""
    for j in range(1, ny + 1):
        for i in range(1, nx + 2):
            if wx[j, i] > 0.0:
                g = gx[j, i]
                if g > 0.0:
                    u_face[j, i] -= g * (q[j, i] - q[j, i - 1])
            else:
                u_face[j, i] = us_u[j, i]
    for j in range(1, ny + 2):
        for i in range(1, nx + 1):
            if wy[j, i] > 0.0:
                g = gy[j, i]
                if g > 0.0:
                    v_face[j, i] -= g * (q[j, i] - q[j - 1, i])
            else:
                v_face[j, i] = us_v[j, i]
    wrap_seam_faces(u_face, v_face, nx, ny, periodic_x, periodic_y)


@njit(cache=True, fastmath=FASTMATH)
def _wrap_columns(f, mark, nx, staggered):
    # periodic x: ghost columns (and a u-field's duplicate seam column) follow the interior
    for j in range(f.shape[0]):
        f[j, 0] = f[j, nx]
        mark[j, 0] = mark[j, nx]
        if staggered:
            f[j, nx + 1] = f[j, 1]
            mark[j, nx + 1] = mark[j, 1]
            f[j, nx + 2] = f[j, 2]
            mark[j, nx + 2] = mark[j, 2]
        else:
            f[j, nx + 1] = f[j, 1]
            mark[j, nx + 1] = mark[j, 1]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _queue_neighbours(j, i, w, mark, queue, nq, n_j, n_i, nx, periodic_x):
    # open, unmarked faces next to (j, i) join the next layer's queue (mark -1 while queued)
    for k in range(4):
        jj = j + (1 if k == 3 else (-1 if k == 2 else 0))
        ii = i + (1 if k == 1 else (-1 if k == 0 else 0))
        if periodic_x:
            if ii < 1:
                ii = nx
            elif ii > nx:
                ii = 1
        if jj < 1 or jj > n_j or ii < 1 or ii > n_i:
            continue
        if mark[jj, ii] == 0 and w[jj, ii] != 0.0:
            mark[jj, ii] = -1
            queue[nq] = jj * mark.shape[1] + ii
            nq += 1
    return nq


@njit(cache=True, fastmath=FASTMATH)
def _extrapolate_component(f, g, w, mark, layers, n_j, n_i, nx, periodic_x, staggered):
    # mark: 1 on faces touching the liquid, k on faces filled in layer k, 0 elsewhere. A face of
    # layer k is the mean of its neighbours of layers < k, so a layer is independent of the order
    # its faces are visited in: only the queue of faces next to the last layer is visited, not
    # the whole grid once per layer.
    for j in range(mark.shape[0]):
        for i in range(mark.shape[1]):
            mark[j, i] = 0
    for j in range(1, n_j + 1):
        for i in range(1, n_i + 1):
            if g[j, i] > 0.0:
                mark[j, i] = 1
    if periodic_x:
        n_i = nx
    # a face is queued at most once (queued and marked faces are not queued again): n_j n_i
    # entries of flat indices j * stride + i suffice
    stride = mark.shape[1]
    cur = np.empty(n_j * n_i + 1, np.int32)
    nxt = np.empty(n_j * n_i + 1, np.int32)
    n_cur = 0
    for j in range(1, n_j + 1):
        for i in range(1, n_i + 1):
            if mark[j, i] == 1:
                n_cur = _queue_neighbours(j, i, w, mark, cur, n_cur, n_j, n_i, nx, periodic_x)
    for layer in range(2, layers + 2):
        for q in range(n_cur):
            j = cur[q] // stride
            i = cur[q] - j * stride
            il = i - 1
            ir = i + 1
            if periodic_x:
                if il < 1:
                    il = nx
                if ir > nx:
                    ir = 1
            s = 0.0
            n = 0
            m = mark[j, il]
            if 0 < m < layer:
                s += f[j, il]
                n += 1
            m = mark[j, ir]
            if 0 < m < layer:
                s += f[j, ir]
                n += 1
            m = mark[j - 1, i]
            if 0 < m < layer:
                s += f[j - 1, i]
                n += 1
            m = mark[j + 1, i]
            if 0 < m < layer:
                s += f[j + 1, i]
                n += 1
            f[j, i] = s / n
        # marked only after the whole layer is computed: a face of this layer must not read another
        for q in range(n_cur):
            j = cur[q] // stride
            mark[j, cur[q] - j * stride] = layer
        n_next = 0
        if layer < layers + 1:
            for q in range(n_cur):
                j = cur[q] // stride
                n_next = _queue_neighbours(j, cur[q] - j * stride, w, mark, nxt, n_next, n_j, n_i, nx, periodic_x)
        cur, nxt = nxt, cur
        n_cur = n_next
    if periodic_x:
        _wrap_columns(f, mark, nx, staggered)
    # beyond the extrapolated band the air is at rest: no stale velocity survives there
    for j in range(1, n_j + 1):
        for i in range(1, n_i + 1):
            if mark[j, i] == 0 and w[j, i] > 0.0:
                f[j, i] = 0.0


@njit(cache=True, fastmath=FASTMATH)
def extrapolate_velocity(u_face, v_face, gx, gy, wx, wy, mark_u, mark_v, layers, nx, ny, periodic_x):
    """Extend the liquid's velocity into the air, `layers` faces deep (each new face the mean of
    its already-known neighbours), so that advection near the surface reads liquid velocities;
    faces further out are set to 0. Solid faces (w = 0) are left alone. mark_u / mark_v are int
    scratch arrays shaped like u_face / v_face."""
    _extrapolate_component(u_face, gx, wx, mark_u, layers, ny, nx + 1, nx, periodic_x, True)
    _extrapolate_component(v_face, gy, wy, mark_v, layers, ny + 1, nx, nx, periodic_x, False)


@njit(cache=True, fastmath=FASTMATH)
def sources_and_drains(phi, src, drains, area, dx, nx, ny):
    """Fill the jets' source cells with liquid (src = their coverage in [0, 1], as the jets'
    emission writes it; reset to 0 here) and empty the drains' cells (drains (D, 4): x0, y0, x1,
    y1 in m; a cell whose centre lies inside is emptied). Returns (injected, drained) volume, m^2."""
    inj = 0.0
    drn = 0.0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            s = src[j, i]
            if s > 0.0:
                f0 = _fraction(phi[j, i], dx)
                cap = (0.5 - s) * dx
                phi[j, i] = min(phi[j, i], cap)
                inj += (_fraction(phi[j, i], dx) - f0) * area[j, i]
                src[j, i] = 0.0
    for d in range(drains.shape[0]):
        i0 = max(1, math.ceil(drains[d, 0] / dx - 0.5) + 1)
        i1 = min(nx, math.floor(drains[d, 2] / dx - 0.5) + 1)
        j0 = max(1, math.ceil(drains[d, 1] / dx - 0.5) + 1)
        j1 = min(ny, math.floor(drains[d, 3] / dx - 0.5) + 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                f0 = _fraction(phi[j, i], dx)
                if f0 > 0.0:
                    drn += f0 * area[j, i]
                    phi[j, i] = 0.5 * dx
    return inj * dx * dx, drn * dx * dx


@njit(cache=True, fastmath=FASTMATH)
def _eikonal(a, b, h):
    if abs(a - b) >= h:
        return min(a, b) + h
    return 0.5 * (a + b + math.sqrt(2.0 * h * h - (a - b) * (a - b)))


@njit(cache=True, fastmath=FASTMATH)
def reinitialise(phi, dist, fixed, area, layers, band, dx, nx, ny, periodic_x):
    """Make phi a signed distance again without moving its zero level (ghosts filled on entry).

    1. Cells inside solids (open area 0) take the mean of their open neighbours, `layers` deep,
       so the surface meets a solid at a right angle and a moving body uncovers sensible values.
    2. Cells with a neighbour of the other sign keep phi / |grad phi| (exact for a straight
       surface); every other distance comes from fast sweeping (Zhao 2005, four orderings).
    3. |phi| is capped at band (m). dist (float) and fixed (int) are cell-shaped scratch.
    """
    big = 1e30
    # 1. into the solids: a cell of layer k takes the mean of its neighbours of layers < k, so
    # only the solid cells are visited, in grid order, once per layer
    n_solid = 0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            if area[j, i] > 0.0:
                fixed[j, i] = 1
            else:
                fixed[j, i] = 0
                n_solid += 1
    solid = np.empty(n_solid, np.int32)
    n_solid = 0
    stride = phi.shape[1]
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            if fixed[j, i] == 0:
                solid[n_solid] = j * stride + i
                n_solid += 1
    for layer in range(2, layers + 2):
        for c in range(n_solid):
            j = solid[c] // stride
            i = solid[c] - j * stride
            if fixed[j, i] != 0:
                continue
            s = 0.0
            n = 0
            for k in range(4):
                jj = j + (1 if k == 0 else (-1 if k == 1 else 0))
                ii = i + (1 if k == 2 else (-1 if k == 3 else 0))
                if periodic_x:
                    if ii < 1:
                        ii = nx
                    elif ii > nx:
                        ii = 1
                if jj < 1 or jj > ny or ii < 1 or ii > nx:
                    continue
                m = fixed[jj, ii]
                if 0 < m < layer:
                    s += phi[jj, ii]
                    n += 1
            if n > 0:
                phi[j, i] = s / n
                fixed[j, i] = layer
    # 2a. cells at the surface (and the box around them that can be within band of it)
    ja = ny + 1
    jb = 0
    ia = nx + 1
    ib = 0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            p = phi[j, i]
            neg = p < 0.0
            il = i - 1
            ir = i + 1
            if periodic_x:
                if il < 1:
                    il = nx
                if ir > nx:
                    ir = 1
            pl = phi[j, il] if il >= 1 else p
            pr = phi[j, ir] if ir <= nx else p
            pb = phi[j - 1, i] if j > 1 else p
            pt = phi[j + 1, i] if j < ny else p
            cut = ((pl < 0.0) != neg) or ((pr < 0.0) != neg) or ((pb < 0.0) != neg) or ((pt < 0.0) != neg)
            if cut:
                # one-sided across a boundary (the missing neighbour reads p), central otherwise
                gxv = (pr - pl) / (dx * ((1.0 if ir <= nx else 0.0) + (1.0 if il >= 1 else 0.0)))
                gyv = (pt - pb) / (dx * ((1.0 if j < ny else 0.0) + (1.0 if j > 1 else 0.0)))
                gn = math.sqrt(gxv * gxv + gyv * gyv)
                d = abs(p) / gn if gn > 0.5 else abs(p)
                dist[j, i] = min(d, dx)
                fixed[j, i] = 1
                ja = min(ja, j)
                jb = max(jb, j)
                ia = min(ia, i)
                ib = max(ib, i)
            else:
                dist[j, i] = big
                fixed[j, i] = 0
    # 2b. fast sweeping for |phi| (on a periodic axis distances must also cross the seam, which
    # the four orderings starting at column 1 do not do in one round)
    reach = int(band / dx) + 2
    ja = max(ja - reach, 1)
    jb = min(jb + reach, ny)
    ia = max(ia - reach, 1)
    ib = min(ib + reach, nx)
    if periodic_x:
        ia = 1
        ib = nx
    n_j = max(jb - ja + 1, 0)
    n_i = max(ib - ia + 1, 0)
    for sweep in range(8 if periodic_x else 4):
        jstep = 1 if sweep % 4 < 2 else -1
        istep = 1 if sweep % 2 == 0 else -1
        for jn in range(n_j):
            j = ja + jn if jstep > 0 else jb - jn
            for in_ in range(n_i):
                i = ia + in_ if istep > 0 else ib - in_
                if fixed[j, i] == 1:
                    continue
                il = i - 1
                ir = i + 1
                if periodic_x:
                    if il < 1:
                        il = nx
                    if ir > nx:
                        ir = 1
                a = big
                if il >= 1:
                    a = dist[j, il]
                if ir <= nx:
                    a = min(a, dist[j, ir])
                b = big
                if j > 1:
                    b = dist[j - 1, i]
                if j < ny:
                    b = min(b, dist[j + 1, i])
                if a >= big and b >= big:
                    continue
                d = _eikonal(a, b, dx)
                dist[j, i] = min(dist[j, i], d)
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            d = min(dist[j, i], band)
            phi[j, i] = -d if phi[j, i] < 0.0 else d


@njit(cache=True, fastmath=FASTMATH)
def correct_volume(phi, area, target, dx, nx, ny):
    """Shift phi so the liquid volume equals target (Newton steps on the uniform shift: two, and
    up to six where the surface's length changes across the shift, until within 1e-12 of the
    target, relative); returns the volume before the shift minus target, m^2 (the level set's own
    loss or gain)."""
    vol, length = liquid_volume(phi, area, dx, nx, ny)
    err0 = vol - target
    for k in range(6):
        if length <= 0.0 or (k >= 2 and abs(vol - target) <= 1e-12 * abs(target)):
            break
        shift = (vol - target) / length
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                phi[j, i] += shift
        vol, length = liquid_volume(phi, area, dx, nx, ny)
    return err0


@njit(cache=True, fastmath=FASTMATH)
def liquid_kinetic_energy(ub, vb, wx, wy, gx, gy, nxu, nyv, nx, dx):
    """(kinetic energy over the faces touching the liquid, J/m at unit density; max speed there)."""
    ke = 0.0
    vmax = 0.0
    ny = ub.shape[0] - 2
    for j in range(1, ny + 1):
        for i in range(1, nxu + 1):
            if gx[j, i] > 0.0:
                val = ub[j, i]
                ke += wx[j, i] * val * val
                vmax = max(vmax, abs(val))
    for j in range(1, nyv + 1):
        for i in range(1, nx + 1):
            if gy[j, i] > 0.0:
                val = vb[j, i]
                ke += wy[j, i] * val * val
                vmax = max(vmax, abs(val))
    return 0.5 * ke * dx * dx, vmax


@njit(cache=True, fastmath=FASTMATH)
def push_only_solve(q, b, r, z, p, ap, ox, oy, dinv, method, tol, max_iter, n_active, lvl_b, lvl_x, lvl_t,
                    lvl_wx, lvl_wy, lvl_dinv, lnx, lny, coarse_inv, omega, sweeps, prec, mic_tau, px, py,
                    jcell, jval, nj, minv, pin, jsave, max_outer, prof):
    """The pressure solve with q >= 0 at the body's liquid cells (the J list), by an active set
    warm-started from ``pin`` (cells pinned at the last step; rewritten here). Returns
    (CG iterations in all, natural residual, active-set rounds, pinned cells).

    Only MIC(0)-PCG (method 1) is supported: the factor is redone after each change of the set.
    jsave is (K, 2) scratch (the cells' inverse diagonal and right-hand side).
    """
    nx = lnx[0]
    ny = lny[0]
    bfull2 = 0.0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            bfull2 += b[j, i] * b[j, i]
    npin = 0
    for k in range(nj):
        j = jcell[k, 0]
        i = jcell[k, 1]
        jsave[k, 0] = dinv[j, i]
        jsave[k, 1] = b[j, i]
        if dinv[j, i] > 0.0 and pin[j, i] > 0.0:
            dinv[j, i] = 0.0
            q[j, i] = 0.0
            b[j, i] = 0.0
            npin += 1
    pin[:, :] = 0.0
    if npin > 0:
        mic0_factor(ox, oy, dinv, prec, nx, ny, mic_tau)
    total_it = 0
    rel = 0.0
    rounds = 0
    t = np.empty(3)
    while rounds < max_outer:
        rounds += 1
        n_act = 0
        for k in range(nj):
            if jsave[k, 0] > 0.0 and dinv[jcell[k, 0], jcell[k, 1]] == 0.0:
                n_act += 1
        it, _ = pcg_solve(q, b, r, z, p, ap, ox, oy, dinv, method, tol, max_iter, False, max(n_active - n_act, 1),
                            0.0, lvl_b, lvl_x, lvl_t, lvl_wx, lvl_wy, lvl_dinv, lnx, lny, coarse_inv, omega, sweeps,
                            prec, px, py, jcell, jval, nj, minv, prof)
        total_it += it
        # the free cells' residual is in r; replace the J cells' part by the natural residual
        rn2 = 0.0
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                if dinv[j, i] > 0.0:
                    rn2 += r[j, i] * r[j, i]
        jacobian_transpose(q, jcell, jval, nj, t)
        a0 = minv[0] * t[0]
        a1 = minv[1] * t[1]
        a2 = minv[2] * t[2]
        # first the residual (the KKT conditions at the J cells), then, if not yet converged, the
        # new active set: free cells with q < 0 are pinned, pinned cells with a negative
        # multiplier are released
        changed = 0
        for apply in range(2):
            for k in range(nj):
                if jsave[k, 0] == 0.0:
                    continue
                j = jcell[k, 0]
                i = jcell[k, 1]
                qc = q[j, i]
                aq = (ox[j, i] * (qc - q[j, i - 1]) + ox[j, i + 1] * (qc - q[j, i + 1])
                      + oy[j, i] * (qc - q[j - 1, i]) + oy[j + 1, i] * (qc - q[j + 1, i])
                      + jval[k, 0] * a0 + jval[k, 1] * a1 + jval[k, 2] * a2)
                g = aq - jsave[k, 1]
                free = dinv[j, i] > 0.0
                if apply == 0:
                    if free:
                        nat = min(qc, g)
                        rn2 += nat * nat - r[j, i] * r[j, i]
                    elif g < 0.0:
                        rn2 += g * g
                elif free and qc < 0.0:
                    dinv[j, i] = 0.0
                    q[j, i] = 0.0
                    b[j, i] = 0.0
                    changed += 1
                elif not free and g < 0.0:
                    dinv[j, i] = jsave[k, 0]
                    b[j, i] = jsave[k, 1]
                    changed += 1
            if apply == 0:
                rel = math.sqrt(max(rn2, 0.0) / bfull2) if bfull2 > 1e-300 else 0.0
                if rel <= tol:
                    break
        if rel <= tol or changed == 0:
            break
        mic0_factor(ox, oy, dinv, prec, nx, ny, mic_tau)
    npin = 0
    for k in range(nj):
        j = jcell[k, 0]
        i = jcell[k, 1]
        if jsave[k, 0] > 0.0 and dinv[j, i] == 0.0:
            pin[j, i] = 1.0
            npin += 1
    return total_it, rel, rounds, npin


@njit(cache=True, fastmath=FASTMATH)
def boundary_flux(u_face, v_face, us_u, us_v, phi, kinds, dx, dt, nx, ny):
    """(inflow, outflow) volume of liquid through the domain sides this step, m^2: a wall's
    boundary faces carry its solid velocity (an inflow jet), an open side's the fluid's; only
    faces next to a liquid cell count."""
    fin = 0.0
    fout = 0.0
    for side in range(4):
        if kinds[side] == 2:
            continue
        wall = kinds[side] == 0
        n_along = ny if side <= 1 else nx
        for m in range(1, n_along + 1):
            if side == 0:
                val = us_u[m, 1] if wall else u_face[m, 1]
                liquid = phi[m, 1] < 0.0
            elif side == 1:
                val = -(us_u[m, nx + 1] if wall else u_face[m, nx + 1])
                liquid = phi[m, nx] < 0.0
            elif side == 2:
                val = us_v[1, m] if wall else v_face[1, m]
                liquid = phi[1, m] < 0.0
            else:
                val = -(us_v[ny + 1, m] if wall else v_face[ny + 1, m])
                liquid = phi[ny, m] < 0.0
            if liquid or (wall and val > 0.0):
                if val > 0.0:
                    fin += val
                else:
                    fout -= val
    return fin * dx * dt, fout * dx * dt


@njit(cache=True, fastmath=FASTMATH)
def maintain_level_set(phi, src, drains, area, dist, fixed, stats, lq, kinds, u_face, v_face, us_u, us_v, dx, dt,
                       nx, ny):
    """Once per step, before the projection: jets' sources and drains, the liquid crossing the
    sides, reinitialisation (when lq[Q_REINIT]) and the volume correction (when lq[Q_VOLUME]);
    ghosts filled on return."""
    inj, drn = sources_and_drains(phi, src, drains, area, dx, nx, ny)
    fin, fout = boundary_flux(u_face, v_face, us_u, us_v, phi, kinds, dx, dt, nx, ny)
    inj += fin
    drn += fout
    stats[LS_INJECTED] += inj
    stats[LS_DRAINED] += drn
    stats[LS_TARGET] += inj - drn
    if lq[Q_REINIT] > 0.0:
        fill_scalar_ghosts(phi, kinds, nx, ny)
        reinitialise(phi, dist, fixed, area, int(lq[Q_LAYERS]), lq[Q_BAND], dx, nx, ny, kinds[0] == 2)
    if lq[Q_VOLUME] > 0.0:
        stats[LS_CORRECTION] += correct_volume(phi, area, stats[LS_TARGET], dx, nx, ny)
    stats[LS_VOLUME] = liquid_volume(phi, area, dx, nx, ny)[0]
    fill_scalar_ghosts(phi, kinds, nx, ny)
