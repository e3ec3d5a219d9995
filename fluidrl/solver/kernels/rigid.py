"""A rigid body two-way coupled with the fluid (Batty, Bertails & Bridson 2007, in the SPD form
of Robinson-Mosher et al. 2008), its contacts with walls and static obstacles, and its motion.

One body per simulation. Its state is ``state`` (6,) = (cx, cy, theta, vx, vy, omega) in m, rad,
m/s, rad/s; its constants are ``param`` (NPARAM,), indexed by the P_* names below.

Coupling, per projection:

- The body's *inside* fraction of every face near it, from its signed distance at the face's two
  end nodes (exact for a straight edge through the face), limited to the static open fraction:
  ``sx``, ``sy`` (shapes of ``wx``, ``wy``); the fluid weight is ``w = w_static - s``.
- J, the rigid flux out of each fluid cell per unit (vx, vy, omega): Jx = s_right - s_left,
  Jy = s_top - s_bottom, Jw = rx Jy - ry Jx with (rx, ry) the cell centre relative to the body
  centre. Stored as a list of the cells where it is non-zero: ``jcell`` (K, 2) padded (j, i),
  ``jval`` (K, 3).
- Effective masses in fluid-cell units from the same fractions (Batty et al. 2007, per axis, so
  that a hydrostatic pressure balances exactly): Mx = ratio sum_x s, My = ratio sum_y s,
  I = ratio (sum_x s ry^2 + sum_y s rx^2) (m^2), ratio = rho_body / rho_fluid, with the arms
  (rx, ry) measured from the centroid of the fractions (ox from the y-faces, oy from the x-faces)
  so that a hydrostatic pressure exerts no discrete torque either. ``mass`` (6,) holds
  (Mx, My, I, ox, oy, |J^T 1|).
- The pressure system gains the rank-3 term J M^-1 J^T (applied matrix-free inside CG by
  :func:`fluidrl.solver.kernels.pressure.lowrank_apply`), the right-hand side the rigid flux J V*, and after the solve
  V = V* + M^-1 J^T q.

Contacts: sequential impulses with accumulated clamping (restitution from the approach speed,
Coulomb friction), then a position projection, repeated on the contacts found afresh until none is
deeper than the slop; the motion is sub-stepped so that a sub-step never moves any point of the
body by more than half the thinnest body part or obstacle.
Contact targets are numbered 0..3 for the sides (left, right, bottom, top; every non-periodic side
stops the body, an open one too) and 4 + k for static obstacle k.
"""

import math

import numpy as np
from numba import njit

from fluidrl.solver.kernels import FASTMATH
from fluidrl.solver.kernels.pressure import coarsen_weights, inverse_diagonal, mic0_factor

SHAPE_BALL = 0
SHAPE_CROSS = 1

P_SHAPE = 0          # SHAPE_BALL or SHAPE_CROSS
P_RADIUS = 1         # ball radius, m
P_HALF_LENGTH = 2    # cross: centre to bar tip, m
P_HALF_WIDTH = 3     # cross: half the bar width, m
P_RATIO = 4          # density ratio rho_body / rho_fluid
P_RESTITUTION = 5
P_FRICTION = 6
P_REST_SPEED = 7     # approach speeds below this are inelastic (resting contact), m/s
P_I_OVER_M = 8       # moment of inertia per mass of the exact shape, m^2
P_BOUND = 9          # bounding radius, m
P_THICK = 10         # half the thinnest body part or obstacle, m (sub-step length bound)
P_GRAVITY_STEP = 11  # vertical velocity change per step from gravity and buoyancy, m/s
P_SLOP = 12          # allowed penetration, m
P_MARGIN = 13        # contacts are kept from this separation on, m
P_AREA = 14          # exact area, m^2
NPARAM = 15

OBSTACLE_BOX = 0
OBSTACLE_DISK = 1

MAX_CONTACTS = 128


# ----------------------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------------------

@njit(cache=True, fastmath=FASTMATH)
def _box_sdf(x, y, hx, hy):
    qx = abs(x) - hx
    qy = abs(y) - hy
    ox = max(qx, 0.0)
    oy = max(qy, 0.0)
    return math.sqrt(ox * ox + oy * oy) + min(max(qx, qy), 0.0)


@njit(cache=True, fastmath=FASTMATH)
def body_sdf(px, py, param, cth, sth):
    """Signed distance (m, < 0 inside) of the body at (px, py) relative to its centre."""
    if param[P_SHAPE] == SHAPE_BALL:
        return math.sqrt(px * px + py * py) - param[P_RADIUS]
    bx = cth * px + sth * py
    by = -sth * px + cth * py
    hl = param[P_HALF_LENGTH]
    hw = param[P_HALF_WIDTH]
    return min(_box_sdf(bx, by, hl, hw), _box_sdf(bx, by, hw, hl))


@njit(cache=True, fastmath=FASTMATH)
def _inside_fraction(pa, pb):
    """Fraction of the segment between two nodes inside the body (signed distances pa, pb)."""
    if pa < 0.0 and pb < 0.0:
        return 1.0
    if pa >= 0.0 and pb >= 0.0:
        return 0.0
    if pa < 0.0:
        return -pa / (pb - pa)
    return -pb / (pa - pb)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _split_face(s, ws):
    """(body share, fluid weight) of a face with inside fraction s and static open fraction ws:
    the body cannot displace a wall, and a fluid sliver under 1e-3 joins the body."""
    s = min(s, ws)
    w = ws - s
    if w < 1e-3:
        return ws, 0.0
    return s, w


@njit(cache=True, fastmath=FASTMATH)
def _min_image(d, length, periodic):
    if periodic:
        d -= length * math.floor(d / length + 0.5)
    return d


@njit(cache=True, fastmath=FASTMATH)
def body_box(state, param, dx, nx, ny, periodic_x, periodic_y, bbox):
    """Padded cell index range (ia, ib, ja, jb) that holds the body plus one cell (unwrapped on a
    periodic axis, clamped to the interior otherwise)."""
    rb = param[P_BOUND]
    ia = math.floor((state[0] - rb) / dx)
    ib = math.floor((state[0] + rb) / dx) + 2
    ja = math.floor((state[1] - rb) / dx)
    jb = math.floor((state[1] + rb) / dx) + 2
    if not periodic_x:
        ia = max(ia, 1)
        ib = min(ib, nx)
    if not periodic_y:
        ja = max(ja, 1)
        jb = min(jb, ny)
    bbox[0] = ia
    bbox[1] = ib
    bbox[2] = ja
    bbox[3] = jb


@njit(cache=True, fastmath=FASTMATH)
def clear_body(sx, sy, wx, wy, wxs, wys, us_u, us_v, bbox, nx, ny, periodic_x, periodic_y):
    """Give the faces of the last footprint back to the static geometry."""
    ia, ib, ja, jb = bbox[0], bbox[1], bbox[2], bbox[3]
    if ib < ia:
        return
    for jj in range(ja, jb + 2):
        j = (jj - 1) % ny + 1 if periodic_y else jj
        for ii in range(ia, ib + 2):
            i = (ii - 1) % nx + 1 if periodic_x else ii
            if 0 <= j <= ny + 1 and 0 <= i <= nx + 1:
                if sx[j, i] != 0.0:
                    sx[j, i] = 0.0
                    wx[j, i] = wxs[j, i]
                    us_u[j, i] = 0.0
                if sy[j, i] != 0.0:
                    sy[j, i] = 0.0
                    wy[j, i] = wys[j, i]
                    us_v[j, i] = 0.0
    if periodic_x:
        for j in range(ny + 2):
            sx[j, nx + 1] = sx[j, 1]
            wx[j, nx + 1] = wx[j, 1]
            us_u[j, nx + 1] = us_u[j, 1]
    if periodic_y:
        for i in range(nx + 2):
            sy[ny + 1, i] = sy[1, i]
            wy[ny + 1, i] = wy[1, i]
            us_v[ny + 1, i] = us_v[1, i]
    bbox[1] = bbox[0] - 1


@njit(cache=True, fastmath=FASTMATH)
def rasterise_body(state, param, sx, sy, wx, wy, wxs, wys, bbox, mass, dx, nx, ny, periodic_x, periodic_y):
    """Body fractions and fluid weights of the faces in the body's box; mass = (Mx, My, I).

    The inside fraction is limited to the static open fraction (the body cannot displace a wall),
    and a fluid sliver under 1e-3 of a face joins the body, so w + s = w_static on every face.
    Call :func:`clear_body` with the previous box first.
    """
    body_box(state, param, dx, nx, ny, periodic_x, periodic_y, bbox)
    ia, ib, ja, jb = bbox[0], bbox[1], bbox[2], bbox[3]
    cx = state[0]
    cy = state[1]
    cth = math.cos(state[2])
    sth = math.sin(state[2])
    ratio = param[P_RATIO]
    mx = 0.0
    my = 0.0
    mx_ry = 0.0
    mx_ry2 = 0.0
    my_rx = 0.0
    my_rx2 = 0.0
    # x-faces: rows ja..jb, columns ia..ib + 1; face (j, i) at x = (i - 1) dx spanning y in [(j - 1) dx, j dx]
    for jj in range(ja, jb + 1):
        j = (jj - 1) % ny + 1 if periodic_y else jj
        y0 = (jj - 1) * dx - cy
        y1 = y0 + dx
        ry = y0 + 0.5 * dx
        for ii in range(ia, ib + 2):
            if periodic_x:
                i = (ii - 1) % nx + 1
            else:
                i = ii
                if i > nx + 1:
                    continue
            xf = (ii - 1) * dx - cx
            s = _inside_fraction(body_sdf(xf, y0, param, cth, sth), body_sdf(xf, y1, param, cth, sth))
            if s <= 0.0:
                continue
            s, w = _split_face(s, wxs[j, i])
            if s <= 0.0:
                continue
            sx[j, i] = s
            wx[j, i] = w
            mx += s
            mx_ry += s * ry
            mx_ry2 += s * ry * ry
    # y-faces: rows ja..jb + 1, columns ia..ib; face (j, i) at y = (j - 1) dx spanning x in [(i - 1) dx, i dx]
    for jj in range(ja, jb + 2):
        if periodic_y:
            j = (jj - 1) % ny + 1
        else:
            j = jj
            if j > ny + 1:
                continue
        yf = (jj - 1) * dx - cy
        for ii in range(ia, ib + 1):
            i = (ii - 1) % nx + 1 if periodic_x else ii
            x0 = (ii - 1) * dx - cx
            s = _inside_fraction(body_sdf(x0, yf, param, cth, sth), body_sdf(x0 + dx, yf, param, cth, sth))
            if s <= 0.0:
                continue
            s, w = _split_face(s, wys[j, i])
            if s <= 0.0:
                continue
            rx = x0 + 0.5 * dx
            sy[j, i] = s
            wy[j, i] = w
            my += s
            my_rx += s * rx
            my_rx2 += s * rx * rx
    if periodic_x:
        for j in range(ny + 2):
            sx[j, nx + 1] = sx[j, 1]
            wx[j, nx + 1] = wx[j, 1]
    if periodic_y:
        for i in range(nx + 2):
            sy[ny + 1, i] = sy[1, i]
            wy[ny + 1, i] = wy[1, i]
    # a body (almost) outside the fluid keeps the exact shape's mass, so M^-1 stays finite
    area = param[P_AREA] / (dx * dx)
    # the rotation arm is measured from the centroid of the same fractions (ox from the y-faces,
    # oy from the x-faces), so a hydrostatic pressure exerts no discrete torque
    ox = my_rx / my if my > 0.0 else 0.0
    oy = mx_ry / mx if mx > 0.0 else 0.0
    inertia = (mx_ry2 - mx * oy * oy) + (my_rx2 - my * ox * ox)
    mass[0] = ratio * max(mx, 1e-3 * area)
    mass[1] = ratio * max(my, 1e-3 * area)
    mass[2] = ratio * max(inertia, 1e-3 * area * param[P_I_OVER_M])
    mass[3] = ox
    mass[4] = oy


@njit(cache=True, fastmath=FASTMATH)
def body_face_velocity(state, mass, sx, sy, wx, wy, us_u, us_v, bbox, dx, nx, ny, periodic_x, periodic_y):
    """Solid velocity of the body's faces: us = s / (1 - w) * rigid velocity at the face centre
    (rotation about the fractions' centroid, mass[3:5] from the centre), so that the solid flux
    (1 - w) us of the projection is the body's share s * rigid = (J V) per cell."""
    ia, ib, ja, jb = bbox[0], bbox[1], bbox[2], bbox[3]
    cx = state[0] + mass[3]
    cy = state[1] + mass[4]
    vx = state[3]
    vy = state[4]
    om = state[5]
    for jj in range(ja, jb + 1):
        j = (jj - 1) % ny + 1 if periodic_y else jj
        ry = (jj - 0.5) * dx - cy
        for ii in range(ia, ib + 2):
            if periodic_x:
                i = (ii - 1) % nx + 1
            else:
                i = ii
                if i > nx + 1:
                    continue
            s = sx[j, i]
            if s > 0.0:
                us_u[j, i] = s / (1.0 - wx[j, i]) * (vx - om * ry)
    for jj in range(ja, jb + 2):
        if periodic_y:
            j = (jj - 1) % ny + 1
        else:
            j = jj
            if j > ny + 1:
                continue
        for ii in range(ia, ib + 1):
            i = (ii - 1) % nx + 1 if periodic_x else ii
            s = sy[j, i]
            if s > 0.0:
                rx = (ii - 0.5) * dx - cx
                us_v[j, i] = s / (1.0 - wy[j, i]) * (vy + om * rx)
    if periodic_x:
        for j in range(ny + 2):
            us_u[j, nx + 1] = us_u[j, 1]
    if periodic_y:
        for i in range(nx + 2):
            us_v[ny + 1, i] = us_v[1, i]


@njit(cache=True, fastmath=FASTMATH)
def body_jacobian(state, mass, sx, sy, dinv, bbox, jcell, jval, dx, nx, ny, periodic_x, periodic_y):
    """Fill the J list over the fluid cells (dinv > 0) of the body's box; returns its length.
    The rotation column uses arms from the fractions' centroid (mass[3:5] from the centre).

    mass[5] is set to |J^T 1|: zero for a body surrounded by fluid (the sums telescope), non-zero
    when the body seals cells against a wall or obstacle (their wall-side boundary carries no
    fluid flux). A closed domain's pressure system is then no longer singular: uniform pressure
    pushes such a body, and the solver must not project the constant out."""
    ia, ib, ja, jb = bbox[0], bbox[1], bbox[2], bbox[3]
    cx = state[0] + mass[3]
    cy = state[1] + mass[4]
    k = 0
    kmax = jcell.shape[0]
    sx_ = 0.0
    sy_ = 0.0
    sw_ = 0.0
    for jj in range(ja, jb + 1):
        j = (jj - 1) % ny + 1 if periodic_y else jj
        ry = (jj - 0.5) * dx - cy
        for ii in range(ia, ib + 1):
            i = (ii - 1) % nx + 1 if periodic_x else ii
            if dinv[j, i] == 0.0:
                continue
            jx = sx[j, i + 1] - sx[j, i]
            jy = sy[j + 1, i] - sy[j, i]
            if jx == 0.0 and jy == 0.0:
                continue
            if k >= kmax:
                return -1
            rx = (ii - 0.5) * dx - cx
            jcell[k, 0] = j
            jcell[k, 1] = i
            jval[k, 0] = jx
            jval[k, 1] = jy
            jval[k, 2] = rx * jy - ry * jx
            sx_ += jx
            sy_ += jy
            sw_ += rx * jy - ry * jx
            k += 1
    mass[5] = abs(sx_) + abs(sy_) + abs(sw_) / max(dx, 1e-300)
    return k


@njit(cache=True, fastmath=FASTMATH)
def jacobian_transpose(q, jcell, jval, nj, out):
    """out = J^T q: the pressure impulse on (x, y, rotation) in fluid-cell units."""
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    for k in range(nj):
        qv = q[jcell[k, 0], jcell[k, 1]]
        out[0] += jval[k, 0] * qv
        out[1] += jval[k, 1] * qv
        out[2] += jval[k, 2] * qv


@njit(cache=True)
def rebuild_levels(wx, wy, dinv, lvl_wx, lvl_wy, lvl_dinv, lnx, lny, use_mg):
    """Refresh the level-0 inverse diagonal and the multigrid hierarchy from moved face weights;
    returns the number of pressure unknowns. The coarsest level's dense inverse is kept from the
    static geometry: the V-cycle stays symmetric positive (semi)definite, only slightly weaker."""
    nx = lnx[0]
    ny = lny[0]
    inverse_diagonal(wx, wy, dinv, nx, ny)
    n_active = 0
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            if dinv[j, i] > 0.0:
                n_active += 1
    if use_mg:
        lw = lvl_wx[0]
        lv = lvl_wy[0]
        for j in range(ny + 2):
            for i in range(nx + 2):
                lw[j, i] = wx[j, i]
                lv[j, i] = wy[j, i]
        inverse_diagonal(lw, lv, lvl_dinv[0], nx, ny)
        for level in range(1, lnx.shape[0]):
            coarsen_weights(lvl_wx[level - 1], lvl_wy[level - 1], lnx[level - 1], lny[level - 1],
                            lvl_wx[level], lvl_wy[level], lnx[level], lny[level])
            inverse_diagonal(lvl_wx[level], lvl_wy[level], lvl_dinv[level], lnx[level], lny[level])
    return max(n_active, 1)


@njit(cache=True, fastmath=FASTMATH)
def place_body(state, param, sx, sy, wx, wy, wxs, wys, us_u, us_v, bbox, mass, dx, nx, ny, periodic_x, periodic_y):
    """The body's fractions, fluid weights, masses and solid face velocities at its current
    position and predicted velocity (the previous footprint is given back first)."""
    clear_body(sx, sy, wx, wy, wxs, wys, us_u, us_v, bbox, nx, ny, periodic_x, periodic_y)
    rasterise_body(state, param, sx, sy, wx, wy, wxs, wys, bbox, mass, dx, nx, ny, periodic_x, periodic_y)
    body_face_velocity(state, mass, sx, sy, wx, wy, us_u, us_v, bbox, dx, nx, ny, periodic_x, periodic_y)


@njit(cache=True, fastmath=FASTMATH)
def couple_body(state, mass, minv, sx, sy, dinv, bbox, jcell, jval, dx, nx, ny, periodic_x, periodic_y):
    """Inverse masses and the J list over the pressure unknowns (dinv > 0); returns its length."""
    for a in range(3):
        minv[a] = 1.0 / mass[a]
    return body_jacobian(state, mass, sx, sy, dinv, bbox, jcell, jval, dx, nx, ny, periodic_x, periodic_y)


@njit(cache=True, fastmath=FASTMATH)
def prepare_body(state, param, sx, sy, wx, wy, wxs, wys, us_u, us_v, bbox, mass, minv, dinv,
                 lvl_wx, lvl_wy, lvl_dinv, lnx, lny, method, prec, mic_tau, jcell, jval, dx, nx, ny,
                 periodic_x, periodic_y):
    """Everything the coupled solve of a single-phase fluid needs at the body's current position
    and predicted velocity: fractions, weights, solid face velocities, masses, preconditioner
    data and the J list. Returns (J list length, number of pressure unknowns)."""
    place_body(state, param, sx, sy, wx, wy, wxs, wys, us_u, us_v, bbox, mass, dx, nx, ny, periodic_x, periodic_y)
    n_active = rebuild_levels(wx, wy, dinv, lvl_wx, lvl_wy, lvl_dinv, lnx, lny, method == 0)
    if method == 1:
        mic0_factor(wx, wy, dinv, prec, nx, ny, mic_tau)
    nj = couple_body(state, mass, minv, sx, sy, dinv, bbox, jcell, jval, dx, nx, ny, periodic_x, periodic_y)
    return nj, n_active


@njit(cache=True, fastmath=FASTMATH)
def finish_body(state, q, jcell, jval, nj, minv, mass, force, dv_pressure, sx, sy, wx, wy, us_u, us_v, bbox,
                buoyancy_y, dx, dt, nx, ny, periodic_x, periodic_y):
    """After the solve: V = V* + M^-1 J^T q (dv_pressure = M^-1 J^T q); force = (Fx, Fy, torque) of the pressure on the body
    in N/m (per m of depth, unit fluid density), buoyancy_y (N/m) added back when the hydrostatic
    pressure was taken out analytically; the solid face velocities follow the new V."""
    t = np.empty(3)
    jacobian_transpose(q, jcell, jval, nj, t)
    for a in range(3):
        dv_pressure[a] = minv[a] * t[a]
        state[3 + a] += dv_pressure[a]
    scale = dx * dx / dt
    force[0] = scale * t[0]
    force[1] = scale * t[1] + buoyancy_y
    force[2] = scale * t[2]
    body_face_velocity(state, mass, sx, sy, wx, wy, us_u, us_v, bbox, dx, nx, ny, periodic_x, periodic_y)


# ----------------------------------------------------------------------------------------------
# contacts
# ----------------------------------------------------------------------------------------------

@njit(cache=True, fastmath=FASTMATH)
def _add_contact(cpts, nc, rx, ry, nx_, ny_, depth, target):
    if nc >= cpts.shape[0]:
        return nc
    cpts[nc, 0] = rx
    cpts[nc, 1] = ry
    cpts[nc, 2] = nx_
    cpts[nc, 3] = ny_
    cpts[nc, 4] = depth
    cpts[nc, 5] = target
    return nc + 1


@njit(cache=True, fastmath=FASTMATH)
def _sdf_gradient(px, py, param, cth, sth):
    eps = 1e-5
    gx = body_sdf(px + eps, py, param, cth, sth) - body_sdf(px - eps, py, param, cth, sth)
    gy = body_sdf(px, py + eps, param, cth, sth) - body_sdf(px, py - eps, param, cth, sth)
    n = math.sqrt(gx * gx + gy * gy)
    if n == 0.0:
        return 0.0, 1.0
    return gx / n, gy / n


@njit(cache=True, fastmath=FASTMATH)
def find_contacts(state, param, obs_kind, obs_geo, kinds, width, height, cpts):
    """Contact points of the body at its state, closer than the margin: rows of cpts are
    (rx, ry) point relative to the centre, (nx, ny) unit normal that pushes the body away,
    depth (> 0 penetrating), target id. Returns the count."""
    cx = state[0]
    cy = state[1]
    cth = math.cos(state[2])
    sth = math.sin(state[2])
    margin = param[P_MARGIN]
    px = kinds[0] == 2
    py = kinds[2] == 2
    nc = 0
    ball = param[P_SHAPE] == SHAPE_BALL
    r = param[P_RADIUS]
    hl = param[P_HALF_LENGTH]
    hw = param[P_HALF_WIDTH]
    # the cross's outer corners in world orientation (relative to the centre)
    corners = np.empty((8, 2))
    if not ball:
        k = 0
        for a, b in ((hl, hw), (hw, hl)):
            for sa in (-1.0, 1.0):
                for sb in (-1.0, 1.0):
                    bx = sa * a
                    by = sb * b
                    corners[k, 0] = cth * bx - sth * by
                    corners[k, 1] = sth * bx + cth * by
                    k += 1
    # domain sides
    for side in range(4):
        if kinds[side] == 2:
            continue
        if side == 0:
            nnx, nny, dist0 = 1.0, 0.0, cx
        elif side == 1:
            nnx, nny, dist0 = -1.0, 0.0, width - cx
        elif side == 2:
            nnx, nny, dist0 = 0.0, 1.0, cy
        else:
            nnx, nny, dist0 = 0.0, -1.0, height - cy
        if ball:
            depth = r - dist0
            if depth > -margin:
                nc = _add_contact(cpts, nc, -nnx * r, -nny * r, nnx, nny, depth, side)
        else:
            for k in range(8):
                depth = -(dist0 + corners[k, 0] * nnx + corners[k, 1] * nny)
                if depth > -margin:
                    nc = _add_contact(cpts, nc, corners[k, 0], corners[k, 1], nnx, nny, depth, side)
    # static obstacles
    for o in range(obs_kind.shape[0]):
        target = 4 + o
        if obs_kind[o] == OBSTACLE_BOX:
            bcx = 0.5 * (obs_geo[o, 0] + obs_geo[o, 2])
            bcy = 0.5 * (obs_geo[o, 1] + obs_geo[o, 3])
            hx = 0.5 * abs(obs_geo[o, 2] - obs_geo[o, 0])
            hy = 0.5 * abs(obs_geo[o, 3] - obs_geo[o, 1])
            dcx = _min_image(cx - bcx, width, px)   # body centre relative to the box centre
            dcy = _min_image(cy - bcy, height, py)
            if ball:
                qx = min(max(dcx, -hx), hx)
                qy = min(max(dcy, -hy), hy)
                ex = dcx - qx
                ey = dcy - qy
                dist = math.sqrt(ex * ex + ey * ey)
                if dist > 1e-12:
                    depth = r - dist
                    if depth > -margin:
                        nc = _add_contact(cpts, nc, -ex / dist * r, -ey / dist * r, ex / dist, ey / dist, depth, target)
                else:
                    # centre inside the box: leave along the shallower axis
                    pxo = hx - abs(dcx)
                    pyo = hy - abs(dcy)
                    if pxo < pyo:
                        sgn = 1.0 if dcx >= 0.0 else -1.0
                        nc = _add_contact(cpts, nc, -sgn * r, 0.0, sgn, 0.0, r + pxo, target)
                    else:
                        sgn = 1.0 if dcy >= 0.0 else -1.0
                        nc = _add_contact(cpts, nc, 0.0, -sgn * r, 0.0, sgn, r + pyo, target)
            else:
                for k in range(8):
                    qx = dcx + corners[k, 0]
                    qy = dcy + corners[k, 1]
                    ex = hx - abs(qx)
                    ey = hy - abs(qy)
                    if ex > -margin and ey > -margin:
                        if ex < ey:
                            nc = _add_contact(cpts, nc, corners[k, 0], corners[k, 1],
                                              1.0 if qx >= 0.0 else -1.0, 0.0, ex, target)
                        else:
                            nc = _add_contact(cpts, nc, corners[k, 0], corners[k, 1],
                                              0.0, 1.0 if qy >= 0.0 else -1.0, ey, target)
                for sa in (-1.0, 1.0):
                    for sb in (-1.0, 1.0):
                        # box corner relative to the body centre
                        qx = sa * hx - dcx
                        qy = sb * hy - dcy
                        phi = body_sdf(qx, qy, param, cth, sth)
                        if phi < margin:
                            gx, gy = _sdf_gradient(qx, qy, param, cth, sth)
                            nc = _add_contact(cpts, nc, qx, qy, -gx, -gy, -phi, target)
        else:
            dcx = _min_image(obs_geo[o, 0] - cx, width, px)   # disk centre relative to the body
            dcy = _min_image(obs_geo[o, 1] - cy, height, py)
            rd = obs_geo[o, 2]
            phi = body_sdf(dcx, dcy, param, cth, sth)
            if phi - rd < margin:
                gx, gy = _sdf_gradient(dcx, dcy, param, cth, sth)
                nc = _add_contact(cpts, nc, dcx - gx * phi, dcy - gy * phi, -gx, -gy, rd - phi, target)
    return nc


@njit(cache=True, fastmath=FASTMATH)
def resolve_impulses(state, param, cpts, nc, mirror, impulse, approach, touched):
    """Sequential impulses with accumulated clamping on the contacts in cpts (passes until no
    impulse changes by more than 1e-13 m/s, at most 100).

    Restitution applies to the approach speed at the first pass (full reflection on a ``mirror``
    target, none below the rest speed); friction is Coulomb. impulse[t] accumulates the normal
    impulse per unit body mass on target t (m/s), approach[t] the largest approach speed, and
    touched[t] is set for every target in contact.
    """
    if nc == 0:
        return
    iom = 1.0 / param[P_I_OVER_M]
    e_body = param[P_RESTITUTION]
    mu_body = param[P_FRICTION]
    rest = param[P_REST_SPEED]
    targ = np.zeros(nc)
    acc_n = np.zeros(nc)
    acc_t = np.zeros(nc)
    for k in range(nc):
        t = int(cpts[k, 5])
        touched[t] = 1.0
        rx, ry, nx_, ny_ = cpts[k, 0], cpts[k, 1], cpts[k, 2], cpts[k, 3]
        vn = (state[3] - state[5] * ry) * nx_ + (state[4] + state[5] * rx) * ny_
        if vn < 0.0:
            approach[t] = max(approach[t], -vn)
            if mirror[t] > 0.0:
                targ[k] = -vn
            elif -vn > rest:
                targ[k] = -e_body * vn
    # Gauss-Seidel until the impulses settle: several contacts (a bar end flat on the floor)
    # couple through the rotation, and a residual spin would walk a resting body away
    for _ in range(100):
        change = 0.0
        for k in range(nc):
            t = int(cpts[k, 5])
            rx, ry, nx_, ny_ = cpts[k, 0], cpts[k, 1], cpts[k, 2], cpts[k, 3]
            vpx = state[3] - state[5] * ry
            vpy = state[4] + state[5] * rx
            vn = vpx * nx_ + vpy * ny_
            rn = rx * ny_ - ry * nx_
            dj = (targ[k] - vn) / (1.0 + rn * rn * iom)
            new = max(acc_n[k] + dj, 0.0)
            dj = new - acc_n[k]
            acc_n[k] = new
            change = max(change, abs(dj))
            state[3] += dj * nx_
            state[4] += dj * ny_
            state[5] += rn * dj * iom
            impulse[t] += dj
            mu = 0.0 if mirror[t] > 0.0 else mu_body
            if mu > 0.0:
                tx = -ny_
                ty = nx_
                vpx = state[3] - state[5] * ry
                vpy = state[4] + state[5] * rx
                vt = vpx * tx + vpy * ty
                rt = rx * ty - ry * tx
                djt = -vt / (1.0 + rt * rt * iom)
                lim = mu * acc_n[k]
                newt = min(max(acc_t[k] + djt, -lim), lim)
                djt = newt - acc_t[k]
                acc_t[k] = newt
                change = max(change, abs(djt))
                state[3] += djt * tx
                state[4] += djt * ty
                state[5] += rt * djt * iom
        if change <= 1e-13:
            break


PROJECT_ROUNDS = 8    # position projections (contacts found afresh after each), at most
PROJECT_TOL = 1e-6    # depth beyond the slop a projection leaves, in units of the slop


@njit(cache=True, fastmath=FASTMATH)
def _project_positions(state, param, obs_kind, obs_geo, kinds, width, height, cpts, nc):
    """Translate the body out of penetration deeper than the slop (m).

    Each round shifts the body so that no contact in cpts is deeper than the slop (to PROJECT_TOL
    of it) in the contacts' linearisation, then finds the contacts again at the moved position;
    the rounds end once none of those is deeper either (or after PROJECT_ROUNDS, or where no
    translation clears the contacts)."""
    slop = param[P_SLOP]
    tol = PROJECT_TOL * slop
    for _ in range(PROJECT_ROUNDS):
        # four Gauss-Seidel passes settle resting contacts, whose normals are parallel or
        # orthogonal
        shx = 0.0
        shy = 0.0
        for _ in range(4):
            for k in range(nc):
                d = cpts[k, 4] - (shx * cpts[k, 2] + shy * cpts[k, 3])
                if d > slop:
                    shx += (d - slop) * cpts[k, 2]
                    shy += (d - slop) * cpts[k, 3]
        excess = 0.0
        for k in range(nc):
            excess = max(excess, cpts[k, 4] - (shx * cpts[k, 2] + shy * cpts[k, 3]) - slop)
        if excess > tol:
            # They leave a corner against a corner (a cross's tip in a box's corner) deeper than the
            # slop: its two contacts' normals are up to 180 degrees apart, and each pass leaves
            # cos^2 of that angle of the excess. The shortest shift that clears every contact
            # instead: in 2D one or two contacts hold it exactly, so try every one and every pair.
            best = np.inf
            bx = 0.0
            by = 0.0
            for j in range(nc):
                njx = cpts[j, 2]
                njy = cpts[j, 3]
                bj = cpts[j, 4] - slop
                for k in range(j, nc):
                    nkx = cpts[k, 2]
                    nky = cpts[k, 3]
                    bk = cpts[k, 4] - slop
                    if k == j:
                        sx = bj * njx
                        sy = bj * njy
                    else:
                        det = njx * nky - njy * nkx
                        if abs(det) < 1e-9:
                            continue
                        sx = (bj * nky - bk * njy) / det
                        sy = (njx * bk - nkx * bj) / det
                    norm = sx * sx + sy * sy
                    if norm >= best:
                        continue
                    feasible = True
                    for i in range(nc):
                        if cpts[i, 4] - (sx * cpts[i, 2] + sy * cpts[i, 3]) > slop + tol:
                            feasible = False
                            break
                    if feasible:
                        best = norm
                        bx = sx
                        by = sy
            if best == np.inf:
                # no translation clears them all (the body is jammed): the passes' compromise
                state[0] += shx
                state[1] += shy
                return
            shx = bx
            shy = by
        if shx == 0.0 and shy == 0.0:
            return
        state[0] += shx
        state[1] += shy
        # the shift is exact only for the linearisation at the old position: a box's nearer face,
        # the body's nearest edge and which points are within the margin change with it
        nc = find_contacts(state, param, obs_kind, obs_geo, kinds, width, height, cpts)
        deepest = 0.0
        for k in range(nc):
            deepest = max(deepest, cpts[k, 4])
        if deepest <= slop + tol:
            return


@njit(cache=True, fastmath=FASTMATH)
def contact_velocities(state, param, obs_kind, obs_geo, kinds, mirror, width, height, cpts,
                       impulse, approach, touched, expected):
    """Contact impulses at the current position (no motion), on the predicted velocity plus
    ``expected`` (3,), the velocity change the coming pressure solve is likely to add (the last
    step's): keeps gravity from pressing the body into what it rests on, without the solve's
    buoyancy then lifting it off. The expected change is taken away again afterwards."""
    for a in range(3):
        state[3 + a] += expected[a]
    nc = find_contacts(state, param, obs_kind, obs_geo, kinds, width, height, cpts)
    resolve_impulses(state, param, cpts, nc, mirror, impulse, approach, touched)
    for a in range(3):
        state[3 + a] -= expected[a]


@njit(cache=True, fastmath=FASTMATH)
def advance_body(state, param, obs_kind, obs_geo, kinds, mirror, width, height, dt, drift, cpts,
                 impulse, approach, touched):
    """Move the body over dt in sub-steps, resolving contacts after each; returns the sub-step count.

    The position moves with the velocity plus ``drift`` (3,) = (V_start - V_end) / 2 of the step's
    velocity change, i.e. with the mean of the velocities at the start and end of the step
    (trapezoidal: a body in free flight follows the exact parabola); contact impulses change both."""
    # the position moves with V + drift: bound the sub-step by the faster of that and V
    mvx = state[3] + drift[0]
    mvy = state[4] + drift[1]
    speed = max(math.sqrt(state[3] * state[3] + state[4] * state[4]) + abs(state[5]) * param[P_BOUND],
                math.sqrt(mvx * mvx + mvy * mvy) + abs(state[5] + drift[2]) * param[P_BOUND])
    if not math.isfinite(speed):
        return 0
    n_sub = math.ceil(speed * dt / (0.5 * param[P_THICK]))
    n_sub = min(max(n_sub, 1), 256)
    h = dt / n_sub
    for _ in range(n_sub):
        state[0] += (state[3] + drift[0]) * h
        state[1] += (state[4] + drift[1]) * h
        state[2] += (state[5] + drift[2]) * h
        nc = find_contacts(state, param, obs_kind, obs_geo, kinds, width, height, cpts)
        if nc > 0:
            resolve_impulses(state, param, cpts, nc, mirror, impulse, approach, touched)
            _project_positions(state, param, obs_kind, obs_geo, kinds, width, height, cpts, nc)
    if kinds[0] == 2:
        state[0] -= width * math.floor(state[0] / width)
    if kinds[2] == 2:
        state[1] -= height * math.floor(state[1] / height)
    return n_sub
