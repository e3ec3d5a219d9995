"""Fast solver tests: stage lists, exact linear algebra, projection invariants, jets, blow-up."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fluidrl.log.hdf5 import read_h5
from fluidrl.solver import (
    BatchSolver,
    BlowUpError,
    BodySpec,
    Boundary,
    ConfigError,
    Disk,
    FlowSpec,
    JetSpec,
    PressureConfig,
    SolverConfig,
    ViscosityConfig,
)
from fluidrl.solver.kernels import pressure as pk
from fluidrl.solver.kernels import timing as tk

PER = Boundary(kind="periodic")


def _flow(kind: str, obstacles=()):
    obstacles = list(obstacles)
    if kind == "closed":
        return FlowSpec(obstacles=obstacles)
    if kind == "open":
        return FlowSpec(obstacles=obstacles, top=Boundary(kind="open"), right=Boundary(kind="open"))
    return FlowSpec(obstacles=obstacles, left=PER, right=PER, bottom=PER, top=PER)


def _small(n=32, **kw):
    return SolverConfig(nx=n, ny=n, width=1.0, height=1.0, dt=0.01, **kw)


# ----------------------------------------------------------------------------------------------
# stage list: features are declared, not assumed
# ----------------------------------------------------------------------------------------------
def test_stage_list_follows_the_features():
    smoke = FlowSpec(jets=[JetSpec()], density=True, top=Boundary(kind="open"))
    sim = BatchSolver(SolverConfig(), smoke, 1)
    assert sim.stages == ["advect_density", "pressure_gradient_before", "advect_velocity",
                          "pressure_gradient_after", "jets", "project", "diagnostics"]
    bare = BatchSolver(SolverConfig(pressure_split="plain"), FlowSpec(), 1)
    assert bare.stages == ["advect_velocity", "project", "diagnostics"]
    # what is not needed is not allocated either
    assert bare._c.shape == (1, 1, 1)
    assert bare._u_hat.shape == (1, 1, 1)  # semi-Lagrangian: no MacCormack buffers
    assert bare._u_tilde.shape == (1, 1, 1) and bare._visc_u.shape[2:] == (1, 1)
    viscous = BatchSolver(_small(viscosity=ViscosityConfig(nu=1e-3)), FlowSpec(), 1)
    assert "viscosity" in viscous.stages
    mic = BatchSolver(_small(pressure=PressureConfig(method="mic0pcg")), FlowSpec(), 1)
    assert mic._lvl_x.shape == (1, 1, 1, 1) and mic._prec.shape == (1, 34, 34)


def test_inflow_jet_needs_an_open_side():
    with pytest.raises(ConfigError, match="open side"):
        BatchSolver(SolverConfig(), FlowSpec(jets=[JetSpec(model="inflow")]), 1)


def test_bad_config_values_name_the_key():
    with pytest.raises(ConfigError, match=r"solver\.dt must be > 0 s"):
        SolverConfig(dt=-1.0)
    with pytest.raises(ConfigError, match=r"solver\.height"):
        SolverConfig(height=2.0)
    with pytest.raises(ConfigError, match=r"scene\.jets\[0\]\.side"):
        FlowSpec(jets=[JetSpec(side="diagonal")]).validate()


# ----------------------------------------------------------------------------------------------
# exact linear algebra
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("body", [False, True])
@pytest.mark.parametrize("method", ["mgpcg", "mic0pcg"])
@pytest.mark.parametrize("kind", ["closed", "open", "periodic"])
def test_pcg_recovers_a_known_solution(method, kind, body):
    """b = A q_true for a random q_true (mean-free where A is singular); PCG must return q_true.
    A = L, or with a coupled body L + J M^-1 J^T (its rank-3 term applied matrix-free)."""
    flow = _flow(kind, [Disk(0.5, 0.45, 0.2)])
    if body:
        flow.body = BodySpec(shape="cross", arm_length=0.15, arm_width=0.08, density_ratio=0.7,
                             position=[0.26, 0.77], angle=0.3)
    sim = BatchSolver(_small(24, pressure=PressureConfig(method=method, tol=1e-13, max_iter=2000)), flow, 1)
    nj = int(sim._nj[0])
    assert (nj > 0) == body
    n = sim.nx
    rng = np.random.default_rng(3)
    q_true = np.zeros((n + 2, n + 2))
    active = sim._dinv[0] > 0
    q_true[active] = rng.standard_normal(active.sum())
    if sim._singular:
        q_true[active] -= q_true[active].mean()
    pk.wrap_cell_ghosts(q_true, sim.periodic_x, sim.periodic_y, n, n)
    b = np.zeros_like(q_true)
    pk._laplacian_dot(q_true, b, sim._wx[0], sim._wy[0], n, n)
    pk.lowrank_apply(q_true, b, sim._jcell[0], sim._jval[0], nj, sim._body_minv[0])
    b[~active] = 0.0
    q = np.zeros_like(q_true)
    work = [np.zeros_like(q_true) for _ in range(4)]
    its, res = pk.pcg_solve(q, b.copy(), *work, sim._wx[0], sim._wy[0], sim._dinv[0], sim._method, 1e-13, 2000,
                            sim._singular, sim._n_active[0], float(b.sum()), sim._lvl_b[0], sim._lvl_x[0],
                            sim._lvl_t[0], sim._lvl_wx[0], sim._lvl_wy[0], sim._lvl_dinv[0], sim._lnx, sim._lny,
                            sim._coarse_inv[0], 0.8, 3, sim._prec[0], sim.periodic_x, sim.periodic_y,
                            sim._jcell[0], sim._jval[0], nj, sim._body_minv[0], np.zeros(tk.NT, np.int64))
    assert res <= 1e-13
    err = np.abs(q[active] - (q[active].mean() if sim._singular else 0.0) - q_true[active]).max()
    assert err <= 1e-8 * np.abs(q_true).max(), (its, err)


def test_pcg_on_odd_grid_sizes():
    """Odd sizes leave coarse cells half outside the fine grid (weight 0 there): still a valid,
    convergent preconditioner."""
    cfg = SolverConfig(nx=27, ny=19, width=27.0, height=19.0, dt=0.1, pressure=PressureConfig(tol=1e-10, mg_coarsest_cells=8))
    sim = BatchSolver(cfg, FlowSpec(top=Boundary(kind="open"), obstacles=[Disk(13.0, 9.0, 4.0)]), 1)
    assert len(sim._lnx) >= 3
    for level in range(len(sim._lnx)):  # the open top stays Dirichlet on every coarse level
        lx, ly = sim._lnx[level], sim._lny[level]
        assert sim._lvl_wy[0, level, ly + 1, 1:lx + 1].sum() > 0.25 * lx
    rng = np.random.default_rng(5)
    sim.set_velocity(lambda x, y: rng.standard_normal(x.shape), lambda x, y: rng.standard_normal(x.shape))
    div0 = np.abs(sim.divergence()).max()
    sim.project()
    assert sim.pressure_residual[0] <= 1e-10 and sim.pressure_iterations[0] < 60
    assert np.abs(sim.divergence()).max() <= 1e-8 * div0


def test_multigrid_refuses_a_periodic_axis_it_cannot_coarsen():
    cfg = SolverConfig(nx=81, ny=49, width=81.0, height=49.0, dt=0.1)
    with pytest.raises(ConfigError, match="multigrid can only coarsen"):
        BatchSolver(cfg, _flow("periodic"), 1)
    mic = dataclasses.replace(cfg, pressure=PressureConfig(method="mic0pcg"))
    assert BatchSolver(mic, _flow("periodic"), 1).stages[-1] == "diagnostics"


@pytest.mark.parametrize("precision,rtol", [("float64", 1e-12), ("float32", 1e-5)])
@pytest.mark.parametrize("kind", ["open", "periodic"])
def test_multigrid_preconditioner_is_symmetric(precision, rtol, kind):
    """CG needs <M r1, r2> = <r1, M r2> (symmetric V-cycle: same Jacobi sweeps before and after);
    float32 level arrays are symmetric to their round-off."""
    sim = BatchSolver(_small(32, pressure=PressureConfig(mg_precision=precision)), _flow(kind, [Disk(0.5, 0.5, 0.2)]), 1)
    rng = np.random.default_rng(0)
    shape = sim._q[0].shape
    r1, r2 = (np.pad(rng.standard_normal((32, 32)), 1) * (sim._dinv[0] > 0) for _ in range(2))
    if sim._singular:
        r1[sim._dinv[0] > 0] -= r1[sim._dinv[0] > 0].mean()
        r2[sim._dinv[0] > 0] -= r2[sim._dinv[0] > 0].mean()
    z1, z2 = np.zeros(shape), np.zeros(shape)
    args = (sim._lvl_b[0], sim._lvl_x[0], sim._lvl_t[0], sim._lvl_wx[0], sim._lvl_wy[0], sim._lvl_dinv[0],
            sim._lnx, sim._lny, sim._coarse_inv[0], 0.8, 3, sim.periodic_x, sim.periodic_y, sim._singular,
            sim._n_active[0], np.zeros(tk.NT, np.int64))
    pk._apply_mg(r1, z1, *args)
    pk._apply_mg(r2, z2, *args)
    a, b = float(np.sum(z1 * r2)), float(np.sum(r1 * z2))
    assert abs(a - b) <= rtol * float(np.sqrt(np.sum(z1 * r1) * np.sum(z2 * r2)))
    assert float(np.sum(z1 * r1)) > 0.0  # positive definite on this vector


# ----------------------------------------------------------------------------------------------
# validation case 2: projection with solids
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["mgpcg", "mic0pcg"])
@pytest.mark.parametrize("kind", ["closed", "open", "periodic"])
def test_projection_removes_divergence_and_energy(method, kind):
    """docs/validation.md case 2: a random divergent field around a cut-cell disk. Bounds:
    max |div u| <= 10 tol max |div u*| (tol 1e-8), a second projection changes u by <= 1e-10
    relative (for that, the first must converge further: tol 1e-12), energy never increases."""
    for tol, check in ((1e-8, "divergence"), (1e-12, "idempotent")):
        sim = BatchSolver(_small(48, pressure=PressureConfig(method=method, tol=tol, max_iter=3000)),
                          _flow(kind, [Disk(0.5, 0.45, 0.2)]), 2)
        rng = np.random.default_rng(7)
        sim.set_velocity(lambda x, y, rng=rng: rng.standard_normal((2, *x.shape)),
                         lambda x, y, rng=rng: rng.standard_normal((2, *x.shape)))
        div0 = np.abs(sim.divergence()).max()
        ke0 = sim.weighted_kinetic_energy()
        sim.project()
        assert np.all(sim.pressure_residual <= tol)
        assert np.all(sim.weighted_kinetic_energy() <= ke0)
        if check == "divergence":
            assert np.abs(sim.divergence()).max() <= 10 * tol * div0
        else:
            u1, v1 = sim.u.copy(), sim.v.copy()
            sim.project()
            change = max(np.abs(sim.u - u1).max(), np.abs(sim.v - v1).max())
            assert change <= 1e-10 * max(np.abs(u1).max(), np.abs(v1).max())


# ----------------------------------------------------------------------------------------------
# jets, batches, blow-up
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["force", "inflow"])
def test_floor_jet_blows_up_and_tilts_counter_clockwise(model):
    cfg = SolverConfig(nx=80, ny=48, width=5.0, height=3.0, dt=0.02)
    sim = BatchSolver(cfg, FlowSpec(top=Boundary(kind="open"), jets=[JetSpec(model=model, speed=4.0)], density=True), 2)
    sim.jet_position[:] = 2.5
    sim.jet_on[:] = 1.0
    sim.jet_tilt[0, 0] = 0.0
    sim.jet_tilt[1, 0] = np.deg2rad(40.0)   # counter-clockwise from +y: leans towards -x
    sim.step(15)
    vel = sim.cell_velocity()
    core = slice(38, 42)                                      # the spout: x in [2.38, 2.62] m
    assert vel[0, 2:8, core, 1].mean() > 0.5 * 4.0            # straight jet: strong upward flow
    assert abs(vel[0, 2:8, core, 0].mean()) < 0.05 * vel[0, 2:8, core, 1].mean()
    # tilted jet pushes fluid towards -x: at least a fifth of U sin(tilt) on average near the spout
    assert vel[1, 0:6, 34:46, 0].mean() < -0.2 * 4.0 * np.sin(np.deg2rad(40.0))
    assert sim.density[0, 2:6, 38:42].mean() > 0.5            # smoke is emitted at the spout
    assert np.all(sim.injected_energy > 0.0)


def test_batch_members_are_independent_and_parallel_matches_serial():
    flow = FlowSpec(top=Boundary(kind="open"), jets=[JetSpec()], density=True)
    cfg = SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02)
    single = BatchSolver(cfg, flow, 1)
    batch = BatchSolver(cfg, flow, 3)
    serial = BatchSolver(dataclasses.replace(cfg, threads=1), flow, 3)
    for sim in (single, batch, serial):
        sim.jet_on[:] = 1.0
        sim.jet_position[:, 0] = 1.5
    batch.jet_position[1, 0] = 2.5
    serial.jet_position[1, 0] = 2.5
    for _ in range(10):
        for sim in (single, batch, serial):
            sim.step(1)
    assert batch.threads > 1 and serial.threads == 1
    np.testing.assert_array_equal(batch.u, serial.u)
    np.testing.assert_array_equal(batch.u[0], single.u[0])
    np.testing.assert_array_equal(batch.u[2], single.u[0])
    assert np.abs(batch.u[1] - batch.u[0]).max() > 0.1


def test_blow_up_is_reported_with_step_scene_and_dump(tmp_path):
    cfg = SolverConfig(nx=32, ny=32, width=1.0, height=1.0, dt=0.01,
                       blowup=dataclasses.replace(SolverConfig().blowup, max_kinetic_energy=10.0, dump_dir=str(tmp_path)))
    sim = BatchSolver(cfg, FlowSpec(name="blowtest"), 1)
    sim.step(2)
    sim.set_velocity(lambda x, y: 100.0 * np.sin(np.pi * y), lambda x, y: 0.0 * x)
    with pytest.raises(BlowUpError, match=r"blow-up in scene 'blowtest' at step 3") as info:
        sim.step(5)
    assert info.value.step == 3 and info.value.dump_path.exists()
    arrays, attrs = read_h5(info.value.dump_path)
    assert arrays["u_face"].shape == sim._u.shape and attrs["step"] == 3

    sim.set_velocity(lambda x, y: np.full_like(x, np.nan), lambda x, y: 0.0 * x)
    with pytest.raises(BlowUpError, match="non-finite"):
        sim.step(1)


def test_blow_up_is_reported_when_the_dump_cannot_be_written(tmp_path):
    """The blow-up is the news: a dump directory that is a file does not hide it."""
    (tmp_path / "a_file").write_text("")
    cfg = SolverConfig(nx=32, ny=32, width=1.0, height=1.0, dt=0.01,
                       blowup=dataclasses.replace(SolverConfig().blowup, max_kinetic_energy=10.0,
                                                  dump_dir=str(tmp_path / "a_file")))
    sim = BatchSolver(cfg, FlowSpec(name="blowtest"), 1)
    sim.set_velocity(lambda x, y: 100.0 * np.sin(np.pi * y), lambda x, y: 0.0 * x)
    with pytest.raises(BlowUpError, match=r"blow-up in scene 'blowtest' at step 1 .*could not be dumped") as info:
        sim.step(1)
    assert info.value.dump_path is None


def test_seeded_runs_are_identical():
    flow = FlowSpec(top=Boundary(kind="open"), jets=[JetSpec()], density=True)
    cfg = SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02, advection="maccormack")
    runs = []
    for _ in range(2):
        sim = BatchSolver(cfg, flow, 1)
        rng = np.random.default_rng(11)
        for _ in range(20):
            sim.jet_on[:] = 1.0
            sim.jet_position[:, 0] = rng.uniform(1.0, 3.0)
            sim.step(1)
        runs.append(sim.u.copy())
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.slow   # compiles the float32 variant of every kernel (~2 min cold), an opt-in precision
def test_float32_fields_run_and_project():
    """The float32 option: same scene, fields in float32 (CG vectors stay float64)."""
    flow = FlowSpec(top=Boundary(kind="open"), jets=[JetSpec()], density=True)
    runs = {}
    for precision in ("float64", "float32"):
        cfg = SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02, precision=precision)
        sim = BatchSolver(cfg, flow, 1)
        sim.jet_on[:] = 1.0
        sim.step(20)
        assert sim.u.dtype == np.dtype(precision)
        assert np.all(sim.pressure_residual <= cfg.pressure.tol)
        runs[precision] = sim.cell_velocity()[0]
    # float32 round-off (~1e-7 relative) stays far below the discretisation error of the scene
    diff = np.linalg.norm(runs["float32"] - runs["float64"]) / np.linalg.norm(runs["float64"])
    assert diff < 1e-3


def test_a_jet_on_every_side_blows_inwards_alike():
    """A square closed box is symmetric under quarter turns: the same jet on each side must give
    the same inward flow at its spout (to round-off), and a strong one (above half the jet speed)."""
    cfg = SolverConfig(nx=48, ny=48, width=3.0, height=3.0, dt=0.02)
    inward = {}
    for side, normal in (("left", (1, 0)), ("right", (-1, 0)), ("bottom", (0, 1)), ("top", (0, -1))):
        sim = BatchSolver(cfg, FlowSpec(jets=[JetSpec(side=side, speed=4.0)]), 1)  # force model: no outlet needed
        sim.jet_on[:] = 1.0
        sim.jet_position[:] = 1.5
        sim.step(8)
        vel = sim.cell_velocity()[0]
        core = slice(22, 26)  # the spout: [1.38, 1.62] m
        near = {"left": vel[core, 1:5], "right": vel[core, -5:-1], "bottom": vel[1:5, core],
                "top": vel[-5:-1, core]}[side]
        inward[side] = float((near[..., 0] * normal[0] + near[..., 1] * normal[1]).mean())
    assert inward["bottom"] > 0.5 * 4.0
    assert max(inward.values()) - min(inward.values()) <= 1e-9 * inward["bottom"], inward


@pytest.mark.parametrize("split", ["trapezoidal", "plain"])
@pytest.mark.parametrize("offset", [0.0, 0.1, -0.1])
def test_a_floor_jet_wraps_across_a_periodic_seam(offset, split):
    """Periodic x (the music scene's cylinder): a spout across x = 0 blows on both sides of the seam,
    exactly as one mid-domain does (shifted by half the period), to round-off. With the spout's
    edge near the seam (offset 0.1 m) the trapezoidal split once broke this by 4.7e-3 m/s: the
    shifted wall rows' periodic ghosts were stale."""
    per = Boundary(kind="periodic")
    cfg = SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02, pressure_split=split,
                       pressure=PressureConfig(tol=1e-12))
    sims = []
    for pos in (0.0, 2.0):
        sim = BatchSolver(cfg, FlowSpec(left=per, right=per, top=Boundary(kind="open"), jets=[JetSpec(speed=4.0)]), 1)
        sim.jet_on[:] = 1.0
        sim.jet_position[:] = (pos + offset) % cfg.width
        sim.step(10)
        sims.append(sim.cell_velocity()[0])
    seam, middle = sims
    np.testing.assert_allclose(np.roll(seam, 32, axis=1), middle, rtol=0, atol=1e-10)
    if offset == 0.0:
        assert seam[2:6, [0, -1], 1].min() > 1.0


@pytest.mark.parametrize("offset", [0.2, -0.2, 0.0])
def test_a_spout_just_inside_a_periodic_seam_keeps_the_seam_face_consistent(offset):
    """A spout whose edge lies within half a cell of the seam must force both copies of the seam
    face alike, or the projection sees two different fluxes through one face."""
    per = Boundary(kind="periodic")
    cfg = SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02, pressure=PressureConfig(tol=1e-10))
    jet = JetSpec(speed=4.0)
    for pos in (jet.radius + offset * cfg.dx, cfg.width - jet.radius - offset * cfg.dx):
        sim = BatchSolver(cfg, FlowSpec(left=per, right=per, top=Boundary(kind="open"), jets=[jet]), 1)
        sim.jet_on[:] = 1.0
        sim.jet_position[:] = pos
        sim.step(3)
        np.testing.assert_array_equal(sim.u[0][:, 0], sim.u[0][:, -1])
        assert np.abs(sim.divergence()).max() <= 1e-8 * np.abs(sim.v).max() / cfg.dx


def test_periodic_wrap_of_a_runaway_position_stays_an_index():
    from fluidrl.solver.kernels.advection import _wrap_or_clamp

    length = 2.0 * np.pi
    for x in (np.inf, -np.inf, np.nan, 1e20, 3e17, -7.5):
        y = _wrap_or_clamp(x, length, True)
        assert 0.0 <= y <= length


def test_stage_timers_account_for_the_step():
    """The step times its own stages: every slot is non-negative, the stages that run take time
    and those that do not take none, the parts nest (levels within the preconditioner, within
    the solve) and add up to no more than the step; a reset starts them again from zero."""
    flow = FlowSpec(top=Boundary(kind="open"), jets=[JetSpec()], density=True,
                    body=BodySpec(shape="ball", radius=0.25, position=[2.0, 1.0]))
    sim = BatchSolver(SolverConfig(nx=64, ny=32, width=4.0, height=2.0, dt=0.02), flow, 2)
    sim.jet_on[:] = 1.0
    sim.step(5)
    st = sim.stage_seconds()
    assert set(st) == {*tk.STAGE_NAMES, *(f"level_{k}" for k in range(len(sim._lnx)))}
    assert all((v >= 0.0).all() and v.shape == (2,) for v in st.values())
    for name in ("step", "advect_scalar", "advect_velocity", "body_couple", "solve", "precondition", "level_0"):
        assert (st[name] > 0.0).all(), name
    for name in ("viscosity", "surface", "extrapolate"):
        assert (st[name] == 0.0).all(), name
    top = sum(st[k] for k in tk.STAGE_NAMES if k not in ("step", "precondition"))
    assert (top <= st["step"]).all() and (top >= 0.5 * st["step"]).all()
    assert (st["precondition"] <= st["solve"]).all()
    assert (sum(st[f"level_{k}"] for k in range(len(sim._lnx))) <= st["precondition"]).all()
    sim.reset_stage_seconds()
    assert all((v == 0.0).all() for v in sim.stage_seconds().values())
    sim.step(1)
    before = sim.stage_seconds()["step"]
    assert (before > 0.0).all()
    sim.reset_members([0])   # restarting an episode leaves the timers alone
    np.testing.assert_array_equal(sim.stage_seconds()["step"], before)


def test_the_kernel_cache_is_seen_once_the_step_kernels_are_compiled() -> None:
    """``step_kernel_cached`` (which decides whether a command says it is compiling) finds both
    step kernels once this test process warmed them (the ``warm_kernels`` fixture), and reads
    the cache directory that numba's dispatcher reports."""
    from pathlib import Path

    from fluidrl.solver import step_kernel_cached
    from fluidrl.solver.kernels import step

    assert step_kernel_cached(False) and step_kernel_cached(True)
    for kernel in (step.step_smoke_batch, step.step_liquid_batch):
        assert Path(kernel.stats.cache_path).is_dir()
