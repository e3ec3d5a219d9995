"""The shallow-water solver (Audusse et al. 2004's hydrostatic reconstruction with the central-
upwind flux of Kurganov & Petrova 2007; the plain KP07 scheme as the reference) and the 3D
floating-ball scene.

Validation cases (the project's validation suite, shallow water; ``fluidrl.bench.shallow_cases``):
- lake at rest over a smooth bump, fully wet and with the bump emerged (wet/dry): the
  hydrostatic reconstruction keeps both exactly (its face states of a rest state are equal on
  both sides, and a dry cell's reconstructed surface is at or above the lake, so a shoreline face
  carries no flux); plain KP07 is exact only where fully wet (Bollermann, Chertock & Kurganov
  2013, Commun. Comput. Phys. 13:1004);
- Ritter's dry-bed dam break (Ritter 1892; Delestre et al. 2013, "SWASHES", Int. J. Numer. Meth.
  Fluids 72:269, Section 4.1.2), and the same on a bed of constant slope (Mangeney, Heinrich &
  Roche 2000, Pure Appl. Geophys. 157:1081: Ritter's solution in the frame falling with the bed's
  acceleration); a first-order-accurate front limits the L1 order to ~1 (SWASHES' reference
  solvers show ~0.6-1 for this case), hence the suite's bound of 0.7;
- Thacker's planar surface in a paraboloid (Thacker 1981, J. Fluid Mech. 107:499; SWASHES Section
  4.2.2): a periodic run-up and draw-down over a curved bed with a moving shoreline, the same
  first-order front.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from conftest import installed_executable

from fluidrl.bench import shallow_cases as cases
from fluidrl.solver.config import ConfigError
from fluidrl.solver.shallow import BlowUp, ShallowGeometry, ShallowNumerics, ShallowWaterSolver


@pytest.fixture(autouse=True)
def _dumps_in_tmp(tmp_path, monkeypatch):
    """A blow-up in any test here dumps into that test's own directory: the scenes' dump directory
    (solver.blowup.dump_dir) is ".", and the checkout is no place for state dumps."""
    monkeypatch.chdir(tmp_path)


def test_lake_at_rest_wet_is_exact():
    """10^4 sub-steps over a submerged bump (0.4 m bump, 0.6 m lake, 16 x 16): |w - w0|, |hu|, |hv|
    <= 1e-12 (the suite's bound; every residual term of a rest state is an exact 0 here)."""
    r = cases.lake_at_rest("hydrostatic", level=0.6, substeps=10_000)
    assert r["substeps"] >= 10_000
    assert max(r["dw"], r["dhu"], r["dhv"]) <= 1e-12, r


def test_lake_at_rest_emerged_is_exact():
    """The bump's crest 0.15 m above a 0.25 m lake, 10^4 sub-steps: |w - w0|, |hu|, |hv| <= 1e-10.
    Audusse et al. (2004) Section 2: at a shoreline face the wet side's hydrostatic depth is
    max(0, w - max(B_L, B_R)) = 0 (the dry cell's reconstructed surface is at or above the lake for
    theta <= 2), so the face carries no flux, and the flux correction g/2 h^2 balances the wet
    cell's centred bed source exactly."""
    r = cases.lake_at_rest("hydrostatic", level=0.25, substeps=10_000)
    assert r["substeps"] >= 10_000
    assert max(r["dw"], r["dhu"], r["dhv"]) <= 1e-10, r


def test_kp07_reference_still_runs_and_is_exact_when_wet():
    """The plain KP07 reference kept for the benchmark (scene.numerics.scheme=kp07): still
    exactly well-balanced where fully wet (KP07 Section 3.1), <= 1e-12 over 10^4 sub-steps."""
    r = cases.lake_at_rest("kp07", level=0.6, substeps=10_000)
    assert max(r["dw"], r["dhu"], r["dhv"]) <= 1e-12, r


@pytest.mark.parametrize("slope", [0.0, 0.05])
def test_dam_break_dry_bed_n400(slope):
    """Ritter's dam break (slope 0: h_l = 0.005 m, 10 m, t = 6 s) and its inclined-bed form (slope
    0.05: h_l = 0.01 m, dam at 4 m, t = 3 s, Mangeney et al. 2000) at N = 400: L1(h) relative error
    <= 1 % (the suite's bound for Ritter; the inclined case is Ritter's solution in a falling
    frame); the front, the 1 % h_l contour, within 3 dx of the exact one; no negative depth; mass
    to round-off with closed walls."""
    r = cases.dam_break(400, "hydrostatic", slope=slope)
    assert r["l1"] <= 0.01, r
    assert abs(r["front_error_dx"]) <= 3.0, r
    assert r["h_min"] >= 0.0, r
    assert abs(r["mass_error"]) <= 1e-13, r


@pytest.mark.parametrize("slope", [0.0, 0.05])
def test_dam_break_order(slope):
    """Observed L1 order over N = 100..800 >= 0.7 (the suite's bound: a first-order front)."""
    ns = [100, 200, 400, 800]
    errs = [cases.dam_break(n, "hydrostatic", slope=slope)["l1"] for n in ns]
    assert cases.observed_order(ns, errs) >= 0.7, errs


def test_thacker_paraboloid():
    """Thacker's planar surface in a paraboloid after one period, N = 25, 50, 100: the L1 error of
    the depth falls with N at an observed order >= 0.7 (a first-order moving shoreline, as for
    Ritter), the water's mean velocity converges to the exact uniform one, no negative depth, mass
    to round-off with closed walls."""
    rows = [cases.thacker(n, "hydrostatic") for n in (25, 50, 100)]
    l1 = [r["l1"] for r in rows]
    vel = [r["velocity_error"] for r in rows]
    assert l1[0] > l1[1] > l1[2] and vel[0] > vel[1] > vel[2], rows
    assert cases.observed_order([25, 50, 100], l1) >= 0.7, l1
    assert min(r["h_min"] for r in rows) >= 0.0
    assert max(abs(r["mass_error"]) for r in rows) <= 1e-13, rows


def test_mass_conserved_closed_walls():
    """A wet/dry sloshing basin with closed walls, 2 s: volume to round-off (<= 1e-13), no depth
    below the bed."""
    r = cases.sloshing_mass("hydrostatic")
    assert r["mass_error"] <= 1e-13 and r["h_min"] >= 0.0, r


def test_stage_timers_cover_the_advance():
    """The per-stage timers (fluxes, update) are inside the advance and add up to most of it."""
    sim = ShallowWaterSolver(cases.bump_basin(16, 0.4), ShallowNumerics(), batch=2)
    sim.set_still([0, 1], 0.25)
    sim.reset_stage_seconds()
    sim.step(0.5)
    st = sim.stage_seconds()
    inner = st["fluxes"] + st["update"]
    assert np.all(inner <= st["advance"]) and np.all(inner >= 0.5 * st["advance"]), st


def test_blow_up_is_dumped_into_the_dump_dir(tmp_path):
    """A member that runs out of sub-steps (max_substeps = 2 for a 1 s call) raises BlowUp naming the
    scene, step and key; the state goes to dump_dir (the scenes pass solver.blowup.dump_dir), or
    nowhere with dump_dir=None (the validation cases)."""
    for dump_dir in (tmp_path / "dumps", None):
        if dump_dir is not None:
            dump_dir.mkdir()
        sim = ShallowWaterSolver(cases.bump_basin(16, 0.4), ShallowNumerics(max_substeps=2), name="swtest",
                                 dump_dir=dump_dir)
        sim.set_still(0, 0.6)
        tail = "state dumped to" if dump_dir is not None else "state not dumped"
        pattern = rf"^blow-up in scene 'swtest' at step 1 .*scene\.numerics\.max_substeps\); {tail}"
        with pytest.raises(BlowUp, match=pattern) as info:
            sim.step(1.0)
        if dump_dir is None:
            assert info.value.dump_path is None
        else:
            assert info.value.dump_path == dump_dir / "blowup_swtest_step1.npz" and info.value.dump_path.is_file()
    assert not any(tmp_path.glob("*.npz"))


def test_grid_too_wide_is_refused():
    """The hydrostatic kernels' row buffers bound the width: one line naming solver.nx."""
    from fluidrl.solver.shallow import kernels

    n = kernels.MAX_NX + 1
    with pytest.raises(ConfigError, match=r"^solver\.nx"):
        ShallowWaterSolver(ShallowGeometry(n, 2, 1.0, 1.0, np.zeros((3, n + 1))), ShallowNumerics())


def test_random_sources_keep_depth_non_negative():
    """Random source depths (0 to 0.75 m, each region redrawn every 0.02 s) over a basin with an
    emerged ridge: depths never go negative, the fields stay finite."""
    n = 32
    x = np.linspace(0.0, 2.0, n + 1)
    bed = np.repeat((0.5 * np.exp(-((x - 1.0) ** 2) / 0.05))[None, :], n // 2 + 1, axis=0)
    region = np.minimum(np.arange(n // 2) * 4 // (n // 2), 3)
    geo = ShallowGeometry(n, n // 2, 2.0, 1.0, bed, region, 4)
    sim = ShallowWaterSolver(geo, ShallowNumerics(kappa=0.01), batch=3)
    sim.set_still([0, 1, 2], 0.3)
    rng = np.random.default_rng(0)
    for _ in range(60):
        sim.source_depth[:] = rng.uniform(0.0, 0.75, sim.source_depth.shape)
        sim.step(0.02)
        assert (sim.surface - sim.bed).min() >= 0.0
    assert np.isfinite(sim.q).all()
    assert sim.volume().min() > 0.0


# ----------------------------------------------------------------------------------------------
# the scene
# ----------------------------------------------------------------------------------------------
SMALL = ["solver.nx=40", "solver.ny=24", "scene.steps=60"]


@pytest.fixture(scope="module")
def scene2():
    from fluidrl.app import make_scene

    return make_scene("shallow_water", SMALL, batch=2)


def test_ball_stays_at_equilibrium_draft():
    """The scene at rest (the hill's crest dry above the 0.37 m water, an exact rest state of the
    hydrostatic reconstruction, see above), sources at the rest depth: the water does not move,
    the ball floats at its draft (pi d^2 (3R - d) / 3 = 0.1 V) and does not move."""
    from fluidrl.app import make_scene

    sc = make_scene("shallow_water", SMALL, batch=2)
    sc.reset([0, 1], [0, 1])
    start = sc.ball_state.copy()
    w0 = sc.sim.surface.copy()
    R = sc.config.ball.radius
    d = sc.draft
    assert abs(np.pi * d * d * (3 * R - d) / 3 - 0.1 * sc.config.ball.volume) <= 1e-15
    for _ in range(25):
        sc.step(np.tile(sc.idle_action(), (2, 1)))
    assert np.abs(sc.sim.surface - w0).max() <= 1e-10 and np.abs(sc.sim.hu).max() <= 1e-10
    assert np.abs(sc.ball_state - start).max() <= 1e-9
    assert np.abs(sc.ball_state[:, 2] - (sc.config.initial_depth + R - d)).max() <= 1e-9


def test_scene_reward_events_and_observation(scene2):
    """The flood carries the ball over the crest: one Eq. 9 reward on the crossing step, the
    episode ends there, the observation has the documented shapes."""
    sc = scene2
    sc.reset([0, 1], [3, 4])
    obs = sc.observe(0)
    assert obs["field"].shape == (2, 3, 24, 40) and obs["features"].shape == (2, 14)
    total = np.zeros(2)
    for _ in range(60):
        res = sc.step(sc.scripted_action())
        total += res.reward[:, 0]
        if res.terminated.any() or res.truncated.all():
            break
    b = int(np.flatnonzero(res.terminated | res.truncated)[0])
    m = sc.episode_metrics(b)
    assert m["crossed"] == 1.0
    assert total[b] == pytest.approx(1.0 / (m["cross_distance"] + 0.1))


def test_gymnasium_views():
    """check_env on the single view; the vector view steps 5 source depths."""
    from gymnasium.utils.env_checker import check_env

    from fluidrl.app import make_env

    env = make_env("shallow_water", SMALL + ["scene.observation=low_dim"])
    check_env(env, skip_render_check=True)
    venv = make_env("shallow_water", SMALL + ["scene.observation=low_dim"], num_envs=2)
    obs, _ = venv.reset(seed=0)
    assert venv.single_action_space.shape == (5,)
    obs, r, term, trunc, info = venv.step(np.zeros((2, 5)))
    assert obs["features"].shape == (2, 14)


def test_fixed_targets():
    """fixed_targets: member b's target is the same in every episode and every seed."""
    from fluidrl.app import make_scene

    sc = make_scene("shallow_water", SMALL + ["scene.fixed_targets=true"], batch=2)
    sc.reset([0, 1], [0, 1])
    first = sc.target.copy()
    sc.reset([0, 1], [7, 8])
    assert np.array_equal(first, sc.target) and not np.array_equal(first[0], first[1])


def test_trained_on_fixed_targets_it_is_scored_on_fresh_ones_and_on_its_own():
    """A scene trained on fixed targets (the recipe) is evaluated on fresh targets (drawn from each
    episode's seed) and under ``targets_`` on the training targets: evaluation member b gets
    training member b's target, whatever the seed."""
    from fluidrl.app import make_scene
    from fluidrl.scenes.shallow_water import ShallowWaterScene

    train = make_scene("shallow_water", SMALL + ["scene.fixed_targets=true"], batch=3)
    train.reset([0, 1, 2], [2**31, 2**31 + 1, 2**31 + 2])
    configs = ShallowWaterScene.evaluation_configs(train.config)
    assert set(configs) == {"", "targets_"}
    assert not configs[""].fixed_targets and configs["targets_"].fixed_targets
    fresh = ShallowWaterScene(configs[""], train.reward_weights, train.solver_config, batch=3)
    own = ShallowWaterScene(configs["targets_"], train.reward_weights, train.solver_config, batch=3)
    fresh.reset([0, 1, 2], [1000000, 1000001, 1000002])
    own.reset([0, 1, 2], [1000000, 1000001, 1000002])
    assert np.array_equal(own.target, train.target)
    assert not np.isclose(fresh.target[:, :2], train.target[:, :2]).any()
    untrained = make_scene("shallow_water", SMALL, batch=1).config
    assert set(ShallowWaterScene.evaluation_configs(untrained)) == {""}


def test_kappa_study_floods_and_drains_the_crest_without_a_runaway_at_any_depth():
    """The bench's kappa study, cut to 15 + 15 env steps: at every desingularisation depth and both
    grids the flood over the dry crest and its drain stay finite and slower than twice the dam-break
    front's 2 sqrt(g D_src) (Ritter; the KP07 scheme's thin layers ran away to 2000 m/s at 1e-4 m)."""
    from fluidrl.app.scene import compose_scene
    from fluidrl.bench.shallow_bench import KAPPAS, _kappa

    cfgs = compose_scene("shallow_water", ["solver.threads=1"])
    res = _kappa(cfgs, episodes=1, flood_steps=15, drain_steps=15)
    front = 2.0 * np.sqrt(9.81 * cfgs[0].source_max)
    assert set(res["grids"]) == {"80x48", "160x96"}
    for rows in res["grids"].values():
        assert [r["kappa"] for r in rows] == list(KAPPAS)
        for r in rows:
            assert "blew_up" not in r, r
            assert 0.0 < r["max_speed"] < 2.0 * front, r
    assert all("scripted_success" in r for r in res["grids"]["80x48"])


def test_kp07_reference_scene_steps():
    """The scene on the kp07 reference (its own kernels, velocities desingularised by its Eq. 2.17
    in the observation and at the ball): a flood of 5 env steps stays finite."""
    from fluidrl.app import make_scene

    sc = make_scene("shallow_water", SMALL + ["scene.numerics.scheme=kp07"], batch=2)
    sc.reset([0, 1], [0, 1])
    for _ in range(5):
        sc.step(sc.scripted_action())
    obs = sc.observe(0)
    assert np.isfinite(obs["field"]).all() and np.isfinite(obs["features"]).all()
    assert np.isfinite(sc.ball_state).all()


def test_config_refusals():
    """Bad keys are refused in one line naming them."""
    from fluidrl.app import compose_scene
    from fluidrl.solver.config import ConfigError

    for override, key in (("scene.source_max=1.5", "scene.source_max"), ("scene.numerics.cfl=0.6", "scene.numerics.cfl"),
                          ("scene.numerics.scheme=roe", "scene.numerics.scheme"),
                          ("scene.ball.density_ratio=1.2", "scene.ball.density_ratio"),
                          ("scene.init_box=[1.5,1.6,0.4,1.0]", "scene.init_box")):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            compose_scene("shallow_water", [override])


def test_rerun_frame(tmp_path, scene2):
    """The 3D frame: terrain and water meshes, the ball, sources and target in a valid recording."""
    from fluidrl.scenes.record import RerunLogger, log_scene_frame

    sc = scene2
    sc.reset([0, 1], [0, 1])
    log = RerunLogger(tmp_path / "sw.rrd")
    for i in range(2):
        res = sc.step(sc.scripted_action())
        log.set_step(i, i * sc.dt)
        log_scene_frame(log, sc, res, 0)
    path = log.close()
    verify = subprocess.run([installed_executable("rerun"), "rrd", "verify", str(path)], check=False,
                            capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0 and "1 file verified" in (verify.stdout + verify.stderr), verify.stdout + verify.stderr
