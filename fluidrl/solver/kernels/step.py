"""The time step of a batch of independent simulations: one kernel call over members lo..hi-1.

A whole time step of arrays shaped [B, ...] is :func:`step_smoke_batch` (a flow without a liquid)
or :func:`step_liquid_batch`: inside, each simulation runs its stages serially. The kernels hold
no GIL, so ``BatchSolver`` steps a batch on several threads by giving each a range of members:
one compiled kernel serves a serial and a threaded run, which therefore compute the same bits,
and a smoke run never compiles the liquid's stages.

The stage groups (:func:`advance_member`, the projections, :func:`move_body_member`) are inlined
into the step at numba's IR level: every numba function that calls another re-optimises the
callee's whole LLVM module when it is linked, so each layer of calls would add another pass over
the largest code (measured: a wrapper around a 28 s function costs 10 s more).
"""

import numpy as np
from numba import njit

from fluidrl.solver.kernels import FASTMATH
from fluidrl.solver.kernels.advection import advect_semi_lagrangian, maccormack_correct
from fluidrl.solver.kernels.boundary import fill_scalar_ghosts, fill_velocity_ghosts
from fluidrl.solver.kernels.jets import apply_jets
from fluidrl.solver.kernels.liquid import (
    LS_PINNED,
    LS_ROUNDS,
    LS_SURFACE,
    LS_VOLUME,
    Q_LAYERS,
    Q_MAX_OUTER,
    Q_MAX_VOLUME,
    Q_PUSH_ONLY,
    Q_THETA_MIN,
    classify,
    extrapolate_velocity,
    liquid_kinetic_energy,
    maintain_level_set,
    mask_rhs,
    open_area,
    push_only_solve,
    subtract_gradient_liquid,
)
from fluidrl.solver.kernels.pressure import (
    add_pressure_gradient,
    divergence_rhs,
    mic0_factor,
    pcg_solve,
    shift_wall_ghosts,
    subtract_gradient,
)
from fluidrl.solver.kernels.rigid import (
    P_GRAVITY_STEP,
    P_RATIO,
    P_REST_SPEED,
    advance_body,
    contact_velocities,
    couple_body,
    finish_body,
    place_body,
    prepare_body,
)
from fluidrl.solver.kernels.timing import (
    T_ADVECT_SCALAR,
    T_ADVECT_VELOCITY,
    T_BODY_ADVANCE,
    T_BODY_COUPLE,
    T_BODY_PREDICT,
    T_DIAGNOSTICS,
    T_EXTRAPOLATE,
    T_JETS,
    T_RHS,
    T_SOLVE,
    T_STEP,
    T_SURFACE,
    T_UPDATE,
    T_VISCOSITY,
    now_ns,
)
from fluidrl.solver.kernels.viscosity import diffuse_explicit, diffuse_implicit


@njit(inline="always", fastmath=FASTMATH)
def advance_member(b, fluid, pressure, jets, body, liquid, books, params, prof):
    """The stages of member b's step before its projection.

    Reads (u, v, c) and writes (u_new, v_new, c_new) (the caller swaps them). Stage order:
    density (or level-set) advection by the old velocity, velocity advection (with the
    trapezoidal split if do_split), jets, viscosity (explicit substeps or the implicit solve),
    gravity on the fluid (if fluid_gravity > 0, m/s per step), the rigid body's predicted velocity
    (gravity, contacts). A stage whose flag is off does nothing and its arrays may be (B, 1, 1)
    placeholders; visc_u / visc_v are (B, 4, ...) viscosity scratch shaped like u / v. The body
    arrays are described in :mod:`fluidrl.solver.kernels.rigid`. prof (B, NT) accumulates each
    member's ns per stage (:mod:`fluidrl.solver.kernels.timing`).

    Returns:
        (3,) the body's velocity at the start of the step (after a bounce), for its position update.
    """
    u = fluid.u
    v = fluid.v
    u_new = fluid.u_new
    v_new = fluid.v_new
    u_tilde = fluid.u_tilde
    v_tilde = fluid.v_tilde
    u_hat = fluid.u_hat
    v_hat = fluid.v_hat
    u_min = fluid.u_min
    u_max = fluid.u_max
    v_min = fluid.v_min
    v_max = fluid.v_max
    c = fluid.c
    c_new = fluid.c_new
    c_hat = fluid.c_hat
    c_min = fluid.c_min
    c_max = fluid.c_max
    us_u = fluid.us_u
    us_v = fluid.us_v
    tang = fluid.tang
    tmask = fluid.tmask
    tang_base = fluid.tang_base
    tmask_base = fluid.tmask_base
    kinds = fluid.kinds
    visc_u = fluid.visc_u
    visc_v = fluid.visc_v
    zero_u = fluid.zero_u
    zero_v = fluid.zero_v
    zero_tang = fluid.zero_tang
    wx = pressure.wx
    wy = pressure.wy
    q = pressure.q
    jet_side = jets.jet_side
    jet_radius = jets.jet_radius
    jet_speed = jets.jet_speed
    jet_model = jets.jet_model
    jet_depth = jets.jet_depth
    jet_tau = jets.jet_tau
    jet_emit = jets.jet_emit
    jet_pos = jets.jet_pos
    jet_tilt = jets.jet_tilt
    jet_on = jets.jet_on
    body_state = body.body_state
    body_param = body.body_param
    body_dv = body.body_dv
    obs_kind = body.obs_kind
    obs_geo = body.obs_geo
    mirror = body.mirror
    cpts = body.cpts
    c_impulse = body.c_impulse
    c_approach = body.c_approach
    c_touched = body.c_touched
    n_sub = body.n_sub
    src = liquid.src
    gx = liquid.gx
    gy = liquid.gy
    injected = books.injected
    p_iters = books.p_iters
    p_resid = books.p_resid
    v_iters = books.v_iters
    v_resid = books.v_resid
    kinetic = books.kinetic
    max_speed = books.max_speed
    finite = books.finite
    do_density = params.do_density
    do_split = params.do_split
    do_jets = params.do_jets
    do_viscosity = params.do_viscosity
    do_diagnostics = params.do_diagnostics
    scheme = params.scheme
    clamp = params.clamp
    visc_a = params.visc_a
    visc_theta = params.visc_theta
    visc_tol = params.visc_tol
    visc_max_iter = params.visc_max_iter
    visc_method = params.visc_method
    visc_substeps = params.visc_substeps
    dt = params.dt
    dx = params.dx
    nx = params.nx
    ny = params.ny
    nxu = params.nxu
    nyv = params.nyv
    do_body = params.do_body
    fluid_gravity = params.fluid_gravity
    do_liquid = params.do_liquid
    width = nx * dx
    height = ny * dx
    px = kinds[0] == 2
    py = kinds[2] == 2
    pr = prof[b]
    ub = u[b]
    vb = v[b]
    un = u_new[b]
    vn = v_new[b]
    # --- smoke density
    cur_c = c[b]
    t0 = now_ns()
    if do_density:
        cb = c[b]
        cn = c_new[b]
        fill_scalar_ghosts(cb, kinds, nx, ny)
        # a level set is always traced semi-Lagrangian: MacCormack on it (capped at the band,
        # reinitialised each step) made the dam-break front erratic (docs/solver.md)
        if scheme == 0 or do_liquid:
            advect_semi_lagrangian(cb, ub, vb, cn, c_min[b], c_max[b], 2, nx, ny, dt, dx, width, height,
                                   px, py, False)
        else:
            ch = c_hat[b]
            advect_semi_lagrangian(cb, ub, vb, ch, c_min[b], c_max[b], 2, nx, ny, dt, dx, width, height,
                                   px, py, True)
            fill_scalar_ghosts(ch, kinds, nx, ny)
            advect_semi_lagrangian(ch, ub, vb, cn, c_min[b], c_max[b], 2, nx, ny, -dt, dx, width, height,
                                   px, py, False)
            maccormack_correct(cb, ch, cn, c_min[b], c_max[b], cn, nx, ny, clamp)
        cur_c = cn
    t1 = now_ns()
    if do_density:
        pr[T_ADVECT_SCALAR] += t1 - t0
    t0 = t1
    # --- velocity: under the trapezoidal split the advected field is u - g/2, while the
    # advecting velocity stays the divergence-free u
    fu = ub
    fv = vb
    if do_split:
        fu = u_tilde[b]
        fv = v_tilde[b]
        # loops, not slice assignments: an array-to-array assignment compiles numba's broadcast checks
        for j in range(ub.shape[0]):
            for i in range(ub.shape[1]):
                fu[j, i] = ub[j, i]
        for j in range(vb.shape[0]):
            for i in range(vb.shape[1]):
                fv[j, i] = vb[j, i]
        add_pressure_gradient(fu, fv, q[b], wx[b], wy[b], -0.5, nx, ny, px, py)
        fill_velocity_ghosts(fu, fv, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
        shift_wall_ghosts(fu, fv, q[b], wx[b], wy[b], kinds, tmask[b], -0.5, nx, ny)
    if scheme == 0:
        advect_semi_lagrangian(fu, ub, vb, un, u_min[b], u_max[b], 0, nx + 1, ny, dt, dx, width, height,
                               px, py, False)
        advect_semi_lagrangian(fv, ub, vb, vn, v_min[b], v_max[b], 1, nx, ny + 1, dt, dx, width, height,
                               px, py, False)
    else:
        uh = u_hat[b]
        vh = v_hat[b]
        advect_semi_lagrangian(fu, ub, vb, uh, u_min[b], u_max[b], 0, nx + 1, ny, dt, dx, width, height,
                               px, py, True)
        advect_semi_lagrangian(fv, ub, vb, vh, v_min[b], v_max[b], 1, nx, ny + 1, dt, dx, width, height,
                               px, py, True)
        fill_velocity_ghosts(uh, vh, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
        advect_semi_lagrangian(uh, ub, vb, un, u_min[b], u_max[b], 0, nx + 1, ny, -dt, dx, width, height,
                               px, py, False)
        advect_semi_lagrangian(vh, ub, vb, vn, v_min[b], v_max[b], 1, nx, ny + 1, -dt, dx, width, height,
                               px, py, False)
        maccormack_correct(fu, uh, un, u_min[b], u_max[b], un, nx + 1, ny, clamp)
        maccormack_correct(fv, vh, vn, v_min[b], v_max[b], vn, nx, ny + 1, clamp)
    if do_split:
        add_pressure_gradient(un, vn, q[b], wx[b], wy[b], 0.5, nx, ny, px, py)
    t1 = now_ns()
    pr[T_ADVECT_VELOCITY] += t1 - t0
    t0 = t1
    # --- jets
    if do_jets:
        # a liquid jet's emission marks its source cells, which the liquid's maintenance fills
        emit_into = src[b] if do_liquid else cur_c
        on = jet_on[b]
        if do_liquid and liquid.lq[Q_MAX_VOLUME] > 0.0 and liquid.lstats[b, LS_VOLUME] >= liquid.lq[Q_MAX_VOLUME]:
            # the float valve: a tank left without air has nowhere to put an inflow (the solve diverges)
            on = np.zeros_like(on)
        injected[b] = apply_jets(un, vn, emit_into, do_density, us_u[b], us_v[b], tang[b],
                                 tmask[b],
                                 tang_base, tmask_base, wx[b], wy[b], jet_side, jet_radius, jet_speed, jet_model,
                                 jet_depth, jet_tau, jet_emit, jet_pos[b], jet_tilt[b], on,
                                 kinds, dt, dx, nx, ny)
    t1 = now_ns()
    if do_jets:
        pr[T_JETS] += t1 - t0
    t0 = t1
    # --- implicit viscosity
    if do_viscosity:
        fill_velocity_ghosts(un, vn, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
        su = visc_u[b]
        sv = visc_v[b]
        # a liquid's viscous faces are those of its last projection (the air's are held)
        vwx = gx[b] if do_liquid else wx[b]
        vwy = gy[b] if do_liquid else wy[b]
        if visc_method == 1:
            diffuse_explicit(un, vn, su[0], sv[0], us_u[b], us_v[b], kinds, tang[b], tmask[b], vwx, vwy, visc_a,
                             visc_substeps, nx, ny)
            v_iters[b] = visc_substeps
            v_resid[b] = 0.0
        else:
            it, res = diffuse_implicit(un, vn, su[0], sv[0], su[1], sv[1], su[2], sv[2], su[3], sv[3],
                                       zero_u, zero_v, kinds, tang[b], zero_tang, tmask[b], vwx, vwy,
                                       visc_a, visc_theta, visc_tol, visc_max_iter, nx, ny)
            v_iters[b] = it
            v_resid[b] = res
    t1 = now_ns()
    if do_viscosity:
        pr[T_VISCOSITY] += t1 - t0
    t0 = t1
    # --- gravity on the fluid (hydrostatic buoyancy mode)
    if fluid_gravity > 0.0:
        wyb = wy[b]
        for j in range(1, ny + 2):
            for i in range(1, nx + 1):
                if wyb[j, i] > 0.0:
                    vn[j, i] -= fluid_gravity
    # --- rigid body: predicted velocity (gravity net of buoyancy, contacts)
    v_start = np.empty(3)
    for a in range(3):
        v_start[a] = body_state[b, 3 + a]
    if do_body:
        st = body_state[b]
        c_impulse[b, :] = 0.0
        c_approach[b, :] = 0.0
        c_touched[b, :] = 0.0
        st[4] += body_param[P_GRAVITY_STEP]
        contact_velocities(st, body_param, obs_kind, obs_geo, kinds, mirror, width, height, cpts[b],
                           c_impulse[b], c_approach[b], c_touched[b], body_dv[b])
        # a bounce now belongs to the start of the step, so the trapezoidal position update
        # does not cancel it against the incoming velocity (a resting contact only cancels
        # this step's gravity, which never acted on the position)
        bounce = False
        for t in range(c_approach.shape[1]):
            if c_approach[b, t] > body_param[P_REST_SPEED]:
                bounce = True
        if bounce:
            for a in range(3):
                v_start[a] = st[3 + a]
    if do_body or fluid_gravity > 0.0:
        pr[T_BODY_PREDICT] += now_ns() - t0
    return v_start


@njit(inline="always", fastmath=FASTMATH)
def move_body_member(b, fluid, body, params, prof, v_start):
    """Member b's body moves with its sub-stepped contacts (its new fractions are rasterised at
    the next step's projection); v_start (3,) from :func:`advance_member`."""
    if not params.do_body:
        return
    t0 = now_ns()
    st = body.body_state[b]
    drift = np.empty(3)
    for a in range(3):
        drift[a] = 0.5 * (v_start[a] - st[3 + a])
    nx = params.nx
    ny = params.ny
    body.n_sub[b] = advance_body(st, body.body_param, body.obs_kind, body.obs_geo, fluid.kinds, body.mirror,
                                 nx * params.dx, ny * params.dx, params.dt, drift, body.cpts[b], body.c_impulse[b],
                                 body.c_approach[b], body.c_touched[b])
    prof[b, T_BODY_ADVANCE] += now_ns() - t0


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def step_smoke_batch(lo, hi, fluid, pressure, jets, body, liquid, books, params, prof):
    """One time step of members lo..hi-1 of a flow without a liquid (smoke, or one fluid).

    The arguments after (lo, hi) are the records of :mod:`fluidrl.solver.kernels.records`. The
    kernel holds no GIL, so threads stepping disjoint member ranges run in parallel.
    """
    for b in range(lo, hi):
        t_step = now_ns()
        v_start = advance_member(b, fluid, pressure, jets, body, liquid, books, params, prof)
        un = fluid.u_new[b]
        vn = fluid.v_new[b]
        it, res = project_smoke_member(b, un, vn, fluid, pressure, body, params, prof[b])
        books.p_iters[b] = it
        books.p_resid[b] = res
        move_body_member(b, fluid, body, params, prof, v_start)
        t0 = now_ns()
        if params.do_diagnostics:
            ke, vmax = kinetic_energy(un, vn, pressure.wx[b], pressure.wy[b], params.dx, params.nxu, params.nyv,
                                      params.nx)
            books.kinetic[b] = ke
            books.max_speed[b] = vmax
            books.finite[b] = np.isfinite(ke)
            prof[b, T_DIAGNOSTICS] += now_ns() - t0
        prof[b, T_STEP] += now_ns() - t_step


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def step_liquid_batch(lo, hi, fluid, pressure, jets, body, liquid, books, params, prof):
    """One time step of members lo..hi-1 of a liquid flow (the level set is the fluid record's c)."""
    for b in range(lo, hi):
        t_step = now_ns()
        v_start = advance_member(b, fluid, pressure, jets, body, liquid, books, params, prof)
        un = fluid.u_new[b]
        vn = fluid.v_new[b]
        it, res = project_liquid_member(b, un, vn, fluid, pressure, body, liquid, params, True, fluid.c_new, prof[b])
        books.p_iters[b] = it
        books.p_resid[b] = res
        move_body_member(b, fluid, body, params, prof, v_start)
        t0 = now_ns()
        if params.do_diagnostics:
            ke, vmax = liquid_kinetic_energy(un, vn, pressure.wx[b], pressure.wy[b], liquid.gx[b], liquid.gy[b],
                                             params.nxu, params.nyv, params.nx, params.dx)
            books.kinetic[b] = ke
            books.max_speed[b] = vmax
            books.finite[b] = np.isfinite(ke)
            prof[b, T_DIAGNOSTICS] += now_ns() - t0
        prof[b, T_STEP] += now_ns() - t_step


@njit(cache=True)
def fill_ghosts_batch(u, v, us_u, us_v, kinds, tang, tmask, nx, ny):
    """Fill velocity ghosts and wall-normal boundary faces of every simulation."""
    for b in range(u.shape[0]):
        fill_velocity_ghosts(u[b], v[b], us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)


@njit(cache=True, fastmath=FASTMATH)
def kinetic_energy(ub, vb, wxb, wyb, dx, nxu, nyv, nx):
    """(kinetic energy in the face-weight norm, J/m at unit density; max face speed) of one
    simulation; nxu / nyv count the distinct u columns / v rows (nx on a periodic axis, else nx + 1)."""
    ke = 0.0
    vmax = 0.0
    ny = ub.shape[0] - 2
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
    return 0.5 * ke * dx * dx, vmax


@njit(cache=True)
def diagnostics_batch(u, v, wx, wy, dx, nxu, nyv, nx, kinetic, max_speed, finite):
    """Kinetic energy, max face speed and the all-finite flag of every simulation of a flow
    without a liquid."""
    for b in range(u.shape[0]):
        ke, vmax = kinetic_energy(u[b], v[b], wx[b], wy[b], dx, nxu, nyv, nx)
        kinetic[b] = ke
        max_speed[b] = vmax
        finite[b] = np.isfinite(ke)


@njit(cache=True)
def liquid_diagnostics_batch(u, v, wx, wy, gx, gy, dx, nxu, nyv, nx, kinetic, max_speed, finite):
    """:func:`diagnostics_batch` of a liquid flow: over the faces touching the liquid."""
    for b in range(u.shape[0]):
        ke, vmax = liquid_kinetic_energy(u[b], v[b], wx[b], wy[b], gx[b], gy[b], nxu, nyv, nx, dx)
        kinetic[b] = ke
        max_speed[b] = vmax
        finite[b] = np.isfinite(ke)


@njit(cache=True)
def project_smoke_batch(fluid, pressure, body, params, iters, resid, prof):
    """Pressure projection of every simulation of a flow without a liquid (coupled with its body,
    which does not move); iters[b], resid[b] report the PCG solve."""
    for b in range(prof.shape[0]):
        it, res = project_smoke_member(b, fluid.u[b], fluid.v[b], fluid, pressure, body, params, prof[b])
        iters[b] = it
        resid[b] = res


@njit(cache=True)
def project_liquid_batch(fluid, pressure, body, liquid, params, iters, resid, prof):
    """Pressure projection of every simulation of a liquid flow (its level set is not maintained)."""
    for b in range(prof.shape[0]):
        it, res = project_liquid_member(b, fluid.u[b], fluid.v[b], fluid, pressure, body, liquid, params, False,
                                        fluid.c, prof[b])
        iters[b] = it
        resid[b] = res


@njit(inline="always", fastmath=FASTMATH)
def project_liquid_member(b, ub, vb, fluid, pressure, body, liquid, params, maintain, phi, prof):
    """The projection of batch member b of a liquid flow (velocity ub, vb; the other arrays
    batched), coupled with its body when do_body: the fluid is the liquid where phi[b] < 0
    (:mod:`fluidrl.solver.kernels.liquid`). When maintain, the level set's sources, drains,
    reinitialisation and volume correction come first (at the body's new footprint); then the
    ghost-fluid operator, the solve (push-only at the body when lq[Q_PUSH_ONLY]), the body's
    pressure force and velocity, the update and the extrapolation of the velocity into the air.
    prof (NT,) is the member's row of stage times (:mod:`fluidrl.solver.kernels.timing`).
    Returns (iterations, residual).
    """
    us_u = fluid.us_u
    us_v = fluid.us_v
    kinds = fluid.kinds
    tang = fluid.tang
    tmask = fluid.tmask
    wx = pressure.wx
    wy = pressure.wy
    dinv = pressure.dinv
    q = pressure.q
    rhs = pressure.rhs
    r = pressure.r
    z = pressure.z
    p = pressure.p
    ap = pressure.ap
    n_active = pressure.n_active
    lvl_b = pressure.lvl_b
    lvl_x = pressure.lvl_x
    lvl_t = pressure.lvl_t
    lvl_wx = pressure.lvl_wx
    lvl_wy = pressure.lvl_wy
    lvl_dinv = pressure.lvl_dinv
    lnx = pressure.lnx
    lny = pressure.lny
    coarse_inv = pressure.coarse_inv
    prec = pressure.prec
    body_state = body.body_state
    body_param = body.body_param
    sx = body.sx
    sy = body.sy
    wxs = body.wxs
    wys = body.wys
    bbox = body.bbox
    jcell = body.jcell
    jval = body.jval
    nj = body.nj
    body_mass = body.body_mass
    body_minv = body.body_minv
    body_force = body.body_force
    body_dv = body.body_dv
    src = liquid.src
    area_static = liquid.area_static
    area = liquid.area
    ox = liquid.ox
    oy = liquid.oy
    gx = liquid.gx
    gy = liquid.gy
    mark_u = liquid.mark_u
    mark_v = liquid.mark_v
    dist = liquid.dist
    fixed = liquid.fixed
    pin = liquid.pin
    jsave = liquid.jsave
    drains = liquid.drains
    lstats = liquid.lstats
    lq = liquid.lq
    method = params.method
    tol = params.tol
    max_iter = params.max_iter
    singular = params.singular
    omega = params.omega
    sweeps = params.sweeps
    nx = params.nx
    ny = params.ny
    dx = params.dx
    dt = params.dt
    do_body = params.do_body
    buoyancy_g = params.buoyancy_g
    mic_tau = params.mic_tau
    do_liquid = params.do_liquid
    px = kinds[0] == 2
    py = kinds[2] == 2
    sing = singular
    t0 = now_ns()
    phib = phi[b]
    if do_body:
        place_body(body_state[b], body_param, sx[b], sy[b], wx[b], wy[b], wxs, wys, us_u[b], us_v[b], bbox[b],
                   body_mass[b], dx, nx, ny, px, py)
    t1 = now_ns()
    if do_body:
        prof[T_BODY_COUPLE] += t1 - t0
    t0 = t1
    open_area(area_static, sx[b], sy[b], area[b], do_body, nx, ny)
    if maintain:
        maintain_level_set(phib, src[b], drains, area[b], dist[b], fixed[b], lstats[b], lq, kinds, ub, vb, us_u[b],
                           us_v[b], dx, dt, nx, ny)
    else:
        fill_scalar_ghosts(phib, kinds, nx, ny)
    n_act, n_surf, top = classify(phib, wx[b], wy[b], ox[b], oy[b], gx[b], gy[b], dinv[b], q[b],
                                  lq[Q_THETA_MIN], nx, ny)
    n_active[b] = max(n_act, 1)
    lstats[b, LS_SURFACE] = n_surf
    # the liquid fills the bottom rows: the solve's loops stop at the highest unknown, and
    # the row above it (read by the stencils) is cleared of the last step's CG vectors
    rows = np.empty(1, np.int64)
    rows[0] = min(top + 1, ny)
    for i in range(nx + 2):
        p[b, rows[0] + 1, i] = 0.0
        z[b, rows[0] + 1, i] = 0.0
    if method == 1:
        mic0_factor(ox[b], oy[b], dinv[b], prec[b], nx, rows[0], mic_tau)
    sing = singular and n_surf == 0
    t1 = now_ns()
    prof[T_SURFACE] += t1 - t0
    t0 = t1
    if do_body:
        nj[b] = couple_body(body_state[b], body_mass[b], body_minv[b], sx[b], sy[b], dinv[b], bbox[b], jcell[b],
                            jval[b], dx, nx, ny, px, py)
        sing = sing and body_mass[b, 5] < 1e-9
    t1 = now_ns()
    if do_body:
        prof[T_BODY_COUPLE] += t1 - t0
    t0 = t1
    divergence_rhs(ub, vb, us_u[b], us_v[b], wx[b], wy[b], rhs[b], nx, ny)
    mask_rhs(rhs[b], dinv[b], nx, ny)
    bsum = 0.0
    if sing:
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                bsum += rhs[b, j, i]
    t1 = now_ns()
    prof[T_RHS] += t1 - t0
    t0 = t1
    if do_body and lq[Q_PUSH_ONLY] > 0.0:
        it, res, rounds, npin = push_only_solve(q[b], rhs[b], r[b], z[b], p[b], ap[b], ox[b], oy[b], dinv[b],
                                                method, tol, max_iter, n_active[b], lvl_b[b], lvl_x[b], lvl_t[b],
                                                lvl_wx[b], lvl_wy[b], lvl_dinv[b], lnx, rows, coarse_inv[b], omega,
                                                sweeps, prec[b], mic_tau, px, py, jcell[b], jval[b], nj[b],
                                                body_minv[b], pin[b], jsave[b], int(lq[Q_MAX_OUTER]), prof)
        lstats[b, LS_ROUNDS] = rounds
        lstats[b, LS_PINNED] = npin
    else:
        it, res = pcg_solve(q[b], rhs[b], r[b], z[b], p[b], ap[b], ox[b], oy[b], dinv[b], method, tol, max_iter,
                            sing, n_active[b], bsum, lvl_b[b], lvl_x[b], lvl_t[b], lvl_wx[b], lvl_wy[b],
                            lvl_dinv[b], lnx, rows, coarse_inv[b], omega, sweeps, prec[b], px, py, jcell[b],
                            jval[b], nj[b], body_minv[b], prof)
    t1 = now_ns()
    prof[T_SOLVE] += t1 - t0
    t0 = t1
    if do_body:
        finish_body(body_state[b], q[b], jcell[b], jval[b], nj[b], body_minv[b], body_mass[b], body_force[b],
                    body_dv[b], sx[b], sy[b], wx[b], wy[b], us_u[b], us_v[b], bbox[b], 0.0, dx, dt, nx, ny,
                    px, py)
    subtract_gradient_liquid(ub, vb, q[b], us_u[b], us_v[b], wx[b], wy[b], gx[b], gy[b], nx, ny, px, py)
    t1 = now_ns()
    prof[T_UPDATE] += t1 - t0
    t0 = t1
    extrapolate_velocity(ub, vb, gx[b], gy[b], wx[b], wy[b], mark_u[b], mark_v[b], int(lq[Q_LAYERS]), nx, ny,
                         px)
    t1 = now_ns()
    prof[T_EXTRAPOLATE] += t1 - t0
    t0 = t1
    fill_velocity_ghosts(ub, vb, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
    prof[T_UPDATE] += now_ns() - t0
    return it, res


@njit(inline="always", fastmath=FASTMATH)
def project_smoke_member(b, ub, vb, fluid, pressure, body, params, prof):
    """The projection of batch member b of a flow without a liquid (velocity ub, vb; the other
    arrays batched), coupled with its body when do_body: the body's geometry at its current
    position and predicted velocity, the PCG solve, V = V* + M^-1 J^T q, then the fluid update.
    prof (NT,) is the member's row of stage times. Returns (iterations, residual).
    """
    us_u = fluid.us_u
    us_v = fluid.us_v
    kinds = fluid.kinds
    tang = fluid.tang
    tmask = fluid.tmask
    wx = pressure.wx
    wy = pressure.wy
    dinv = pressure.dinv
    q = pressure.q
    rhs = pressure.rhs
    r = pressure.r
    z = pressure.z
    p = pressure.p
    ap = pressure.ap
    n_active = pressure.n_active
    lvl_b = pressure.lvl_b
    lvl_x = pressure.lvl_x
    lvl_t = pressure.lvl_t
    lvl_wx = pressure.lvl_wx
    lvl_wy = pressure.lvl_wy
    lvl_dinv = pressure.lvl_dinv
    lnx = pressure.lnx
    lny = pressure.lny
    coarse_inv = pressure.coarse_inv
    prec = pressure.prec
    body_state = body.body_state
    body_param = body.body_param
    sx = body.sx
    sy = body.sy
    wxs = body.wxs
    wys = body.wys
    bbox = body.bbox
    jcell = body.jcell
    jval = body.jval
    nj = body.nj
    body_mass = body.body_mass
    body_minv = body.body_minv
    body_force = body.body_force
    body_dv = body.body_dv
    method = params.method
    tol = params.tol
    max_iter = params.max_iter
    singular = params.singular
    omega = params.omega
    sweeps = params.sweeps
    nx = params.nx
    ny = params.ny
    dx = params.dx
    dt = params.dt
    do_body = params.do_body
    buoyancy_g = params.buoyancy_g
    mic_tau = params.mic_tau
    px = kinds[0] == 2
    py = kinds[2] == 2
    sing = singular
    t0 = now_ns()
    if do_body:
        nj[b], n_act = prepare_body(body_state[b], body_param, sx[b], sy[b], wx[b], wy[b], wxs, wys, us_u[b],
                                    us_v[b], bbox[b], body_mass[b], body_minv[b], dinv[b], lvl_wx[b], lvl_wy[b],
                                    lvl_dinv[b], lnx, lny, method, prec[b], mic_tau, jcell[b], jval[b], dx, nx, ny,
                                    px, py)
        n_active[b] = n_act
        # a body sealing cells against a wall makes a closed box's system definite (J^T 1 != 0)
        sing = singular and body_mass[b, 5] < 1e-9
    t1 = now_ns()
    if do_body:
        prof[T_BODY_COUPLE] += t1 - t0
    t0 = t1
    bsum, _ = divergence_rhs(ub, vb, us_u[b], us_v[b], wx[b], wy[b], rhs[b], nx, ny)
    t1 = now_ns()
    prof[T_RHS] += t1 - t0
    t0 = t1
    it, res = pcg_solve(q[b], rhs[b], r[b], z[b], p[b], ap[b], wx[b], wy[b], dinv[b], method, tol, max_iter, sing,
                        n_active[b], bsum, lvl_b[b], lvl_x[b], lvl_t[b], lvl_wx[b], lvl_wy[b], lvl_dinv[b], lnx, lny,
                        coarse_inv[b], omega, sweeps, prec[b], px, py, jcell[b], jval[b], nj[b], body_minv[b], prof)
    t1 = now_ns()
    prof[T_SOLVE] += t1 - t0
    t0 = t1
    if do_body:
        finish_body(body_state[b], q[b], jcell[b], jval[b], nj[b], body_minv[b], body_mass[b], body_force[b],
                    body_dv[b], sx[b], sy[b], wx[b], wy[b], us_u[b], us_v[b], bbox[b],
                    buoyancy_g * dx * dx * body_mass[b, 1] / body_param[P_RATIO], dx, dt, nx, ny, px, py)
    subtract_gradient(ub, vb, q[b], us_u[b], us_v[b], wx[b], wy[b], nx, ny, px, py)
    fill_velocity_ghosts(ub, vb, us_u[b], us_v[b], kinds, tang[b], tmask[b], nx, ny)
    prof[T_UPDATE] += now_ns() - t0
    return it, res


@njit(cache=True, nogil=True)
def observe_velocity_batch(u, v, phi, liquid, out):
    """out (B, 2, ny, nx) float32 = the cell-centred velocity (u, v) of every simulation, m/s, row 0
    at the floor; with ``liquid``, zero where the level set phi (B, ny + 2, nx + 2) is >= 0 (outside
    the liquid)."""
    ny = out.shape[2]
    nx = out.shape[3]
    for b in range(out.shape[0]):
        ub = u[b]
        vb = v[b]
        for j in range(ny):
            for i in range(nx):
                inside = (not liquid) or phi[b, j + 1, i + 1] < 0.0
                out[b, 0, j, i] = 0.5 * (ub[j + 1, i + 1] + ub[j + 1, i + 2]) if inside else 0.0
                out[b, 1, j, i] = 0.5 * (vb[j + 1, i + 1] + vb[j + 2, i + 1]) if inside else 0.0
