"""The two-player ball games (paper Section 5.2): the PettingZoo and gymnasium views, the reward
rules on constructed states, the mirrored view of the right player, contact events, determinism
and the scripted baselines."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from fluidrl.app import make_env, make_parallel_env, make_scene
from fluidrl.scenes.env import random_controller
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.scripted import scripted_controller

GAMES = ["ballgame_winwin", "ballgame_zerosum"]
"""The paper's games: water jets (Section 5.2)."""
SMOKE = ["ballgame_winwin_smoke", "ballgame_zerosum_smoke"]
FAST = ["solver.threads=1", "scene.steps=60"]


@pytest.mark.parametrize("game", GAMES)
def test_parallel_api(game: str) -> None:
    from pettingzoo.test import parallel_api_test

    env = make_parallel_env(game, FAST)
    parallel_api_test(env, num_cycles=100)
    obs, _ = env.reset(seed=3)
    assert set(obs) == {"left", "right"} and env.agents == ["left", "right"]


@pytest.mark.parametrize("game", GAMES)
def test_check_env_single_agent_view(game: str) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(make_env(game, ["solver.threads=1", "scene.steps=40"]), skip_render_check=True)


def _scene(game: str, batch: int = 1, extra=()):
    sc = make_scene(game, ["solver.threads=1", "scene.serve_both_sides=false", *extra], batch=batch)
    sc.reset(seeds=list(range(batch)))
    return sc


def _no_events(sc) -> dict:
    return {f"touch_{t}": np.zeros(sc.batch) for t in sc.targets}


def test_winwin_crossing_is_rewarded_only_above_the_board() -> None:
    sc = _scene("ballgame_winwin", batch=2)
    sc._prev_x[:] = 2.4
    sc.sim.body_state[:, 0] = 2.6
    sc.sim.body_state[:, 1] = [2.2, 1.0]        # above the board (HB = 5/3 m), beside it
    sc.sim.body_state[:, 3] = 2.0
    terms, terminated = sc.task_step(_no_events(sc))
    w = sc.reward_weights
    np.testing.assert_allclose(terms["side"][0], w.w_side * (1 - np.exp(-2.0)))
    np.testing.assert_allclose(terms["side"][1], 0.0)
    assert not terminated.any() and list(sc.crossings) == [1, 0]


def test_winwin_board_hit_is_penalised_and_a_fall_ends_the_episode() -> None:
    sc = _scene("ballgame_winwin", batch=3)
    ev = _no_events(sc)
    ev["touch_board"][0] = 1.0
    ev["touch_bottom"][1] = 1.0
    sc.jet_on[:] = [[1, 0], [0, 0], [1, 1]]
    terms, terminated = sc.task_step(ev)
    w = sc.reward_weights
    np.testing.assert_allclose(terms["hit"], [[w.w_hit] * 2, [w.w_hit] * 2, [0, 0]])
    np.testing.assert_allclose(terms["effort"], w.w_e * (1 - sc.jet_on))
    assert list(terminated) == [False, True, False]
    assert sc.episode_metrics(1)["fell"] == 1.0 and sc.episode_metrics(0)["fell"] == 0.0


def test_winwin_training_options_pay_eq6_as_printed_free_the_board_and_shape_to_a_telescoping_sum() -> None:
    """The training options of Eq. 6 (conf/reward/winwin.yaml): ``side=every_step`` pays w_side
    exp(|v_x|) on every step whatever the crossing; ``hit=floor`` leaves a board touch unpaid and
    still pays the floor; ``w_shape`` pays w_shape (phi' - phi), whose sum over any path is
    w_shape (phi(end) - phi(start)) (Ng, Harada & Russell 1999), with phi 0 on the crossing point."""
    sc = _scene("ballgame_winwin", batch=2, extra=["reward.side=every_step", "reward.hit=floor"])
    ev = _no_events(sc)
    ev["touch_board"][0] = 1.0
    ev["touch_bottom"][1] = 1.0
    sc.sim.body_state[:, 3] = [1.5, -0.5]
    terms, terminated = sc.task_step(ev)
    w = sc.reward_weights
    np.testing.assert_allclose(terms["side"][:, 0], w.w_side * np.exp([1.5, 0.5]))
    np.testing.assert_allclose(terms["hit"][:, 0], [0.0, w.w_hit])
    assert list(terminated) == [False, True]

    sc = _scene("ballgame_winwin", batch=1, extra=["reward.w_shape=2.0"])
    phi0 = float(sc.potential()[0])
    path = [(1.0, 2.0), (1.8, 2.3), (2.5, 1.9), (2.5, 1.9), (3.1, 2.4)]
    total = 0.0
    for x, y in path:
        sc.sim.body_state[:, :2] = (x, y)
        total += float(sc.task_step(_no_events(sc))[0]["shape"][0, 0])
    np.testing.assert_allclose(total, 2.0 * (float(sc.potential()[0]) - phi0), rtol=1e-12)
    sc.sim.body_state[:, :2] = (2.5, 5 / 3 + sc.config.body.bounding_radius + 0.2)
    assert sc.potential()[0] == 0.0
    plain = _scene("ballgame_winwin")
    assert "shape" not in plain.task_step(_no_events(plain))[0]


@pytest.mark.parametrize(("target", "x", "loser"), [
    ("bottom", 1.0, 0), ("bottom", 4.0, 1), ("left", 0.3, 0), ("right", 4.7, 1),
    ("board", 2.3, 0), ("board", 2.7, 1), (None, 2.0, -1)])
def test_zerosum_loser_rules(target, x, loser) -> None:
    sc = _scene("ballgame_zerosum")
    sc.sim.body_state[0, 0] = x
    ev = _no_events(sc)
    if target:
        ev[f"touch_{target}"][0] = 1.0
    assert sc.loser(ev)[0] == loser
    terms, terminated = sc.task_step(ev)
    assert terminated[0] == (loser >= 0)
    expected = [0.0, 0.0] if loser < 0 else [-1.0 if k == loser else 1.0 for k in (0, 1)]
    np.testing.assert_allclose(terms["outcome"][0], expected)
    assert terms["outcome"].sum() == 0.0


@pytest.mark.parametrize("game", GAMES + SMOKE)
def test_right_player_sees_the_mirrored_scene(game: str) -> None:
    sc, mirrored = _scene(game), _scene(game)
    rng = np.random.default_rng(0)
    W, nx = sc.width, sc.sim.nx
    u, v = rng.normal(size=sc.sim.u.shape), rng.normal(size=sc.sim.v.shape)
    sc.sim.u[...], sc.sim.v[...] = u, v
    mirrored.sim.u[...] = -u[:, :, ::-1]        # u faces x_i = i dx map to x_{nx - i}
    mirrored.sim.v[...] = v[:, :, ::-1]         # v faces at cell centres map to cell nx - 1 - i
    assert mirrored.sim.u.shape[2] == nx + 1
    body = np.array([1.3, 1.9, 0.4, 0.7, -0.5, 1.1])
    sc.sim.body_state[0] = body
    mirrored.sim.body_state[0] = [W - body[0], body[1], -body[2], -body[3], body[4], -body[5]]
    sc.jet_state[0] = [[1.0, 0.3, 0.2, -0.4], [1.8 if game.endswith("zerosum") else 3.9, -0.6, -0.3, 0.5]]
    mirrored.jet_state[:, 0] = sc.mirror_jet_state(sc.jet_state[:, 1], 1)
    seen, reference = sc.observe(1), mirrored.observe(0)
    np.testing.assert_allclose(seen["features"], reference["features"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(seen["field"], reference["field"], rtol=1e-6, atol=1e-6)
    # the scripted law reads the same state: the same action in each player's own frame
    np.testing.assert_allclose(sc.scripted_action(1), mirrored.scripted_action(0), atol=1e-9)


def test_ball_dropped_on_the_floor_fires_touch_bottom_and_terminates() -> None:
    sc = _scene("ballgame_winwin")
    sc.sim.body_state[0] = [1.0, 0.4, 0.0, 0.0, -2.0, 0.0]
    off = np.zeros((1, 2, 3))
    off[..., 2] = -1.0
    for _ in range(20):
        res = sc.step(off)
        if res.terminated[0]:
            break
    assert res.events["touch_bottom"][0] == 1.0 and res.terminated[0]
    np.testing.assert_allclose(res.terms["hit"][0], [sc.reward_weights.w_hit] * 2)


@pytest.mark.parametrize("game", GAMES)
def test_seeded_runs_are_identical(game: str) -> None:
    runs = []
    for _ in range(2):
        sc = make_scene(game, ["solver.threads=1"], batch=2)
        sc.reset(seeds=[5, 6])
        ctl = random_controller(7)
        for _ in range(30):
            sc.step(sc.joint_action([ctl(None, sc, 0), ctl(None, sc, 1)]))
        runs.append((sc.sim.body_state.copy(), sc.jet_state.copy(), sc.episode_return.copy()))
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("game", GAMES)
def test_serve_alternates_sides_by_seed(game: str) -> None:
    """Even seeds: the left player serves; odd seeds: the right one, from the mirror image."""
    sc = make_scene(game, ["solver.threads=1"], batch=8)
    sc.reset(seeds=list(range(8)))
    left = sc.sim.body_state[:, 0] < sc.width / 2
    assert left.tolist() == [True, False] * 4
    assert sc.server.tolist() == [0, 1] * 4
    # unseeded episodes (the training env's resets) draw the side
    sc.reset(seeds=[None] * 8)
    assert set(sc.server.tolist()) <= {0, 1}


def test_zerosum_serve_is_tossed_up_from_the_servers_half() -> None:
    """The zero-sum serve leaves the server's half upwards inside the configured toss, mirrored
    for the right server, and stays in the air >= 1 s under no jets (free flight: y0 + vy t - g t^2 / 2)."""
    sc = make_scene("ballgame_zerosum", ["solver.threads=1"], batch=4)
    sc.reset(seeds=list(range(4)))
    vx0, vx1, vy0, vy1 = sc.config.toss
    st = sc.sim.body_state
    assert ((st[:, 4] >= vy0) & (st[:, 4] <= vy1)).all()
    sign = np.where(sc.server == 0, 1.0, -1.0)
    assert ((sign * st[:, 3] >= vx0 - 1e-12) & (sign * st[:, 3] <= vx1 + 1e-12)).all()
    y0, vy, g, r = st[:, 1], st[:, 4], 9.81, sc.config.body.radius
    t_floor = (vy + np.sqrt(vy * vy + 2.0 * g * (y0 - r))) / g
    assert (t_floor >= 1.0).all(), t_floor


@functools.cache
def _eval(game: str, who: str, batch: int = 8) -> dict:
    """The summary of 8 seeded episodes (seeds 0..7) of the scripted pair or of two random players
    (cached: each evaluation runs once per session)."""
    sc = make_scene(game, ["solver.threads=1"], batch=batch)
    ctl = [scripted_controller(sc)] * 2 if who == "scripted" else [random_controller(1), random_controller(2)]
    return evaluate(sc, ctl, seed=0).summary


# The bars are about half of what the scripted pair measured over seeds 0..7 in the smoke variant
# (11 m/s jets), where the scripted laws were tuned; seeds 0..19: win-win scripted steps 487
# [469, 506], fell 0.10, random steps 85.5, fell 1.0; zero-sum scripted rally 140 [109, 170],
# random 97.5 [89, 106]. The water games' baselines are measured in docs/games.md.
@pytest.mark.slow
def test_winwin_scripted_keeps_the_ball_up_longer_than_random() -> None:
    scripted, rand = _eval("ballgame_winwin_smoke", "scripted"), _eval("ballgame_winwin_smoke", "random")
    assert scripted["fell"][0] <= 0.5            # measured 0.0 (random: 1.0)
    assert scripted["steps"][0] >= 250.0         # measured 500 (random: 79.6)
    assert scripted["steps"][0] > 2 * rand["steps"][0]


@pytest.mark.slow
@pytest.mark.xfail(reason="the scripted win-win pair keeps the ball up but does not yet lob it over the board "
                          "(measured 0 crossings over seeds 0..19)", strict=True)
def test_winwin_scripted_crosses_the_board() -> None:
    assert _eval("ballgame_winwin_smoke", "scripted")["crossings"][0] >= 2.0


@pytest.mark.slow
def test_zerosum_scripted_rallies_last_longer_than_random() -> None:
    scripted, rand = _eval("ballgame_zerosum_smoke", "scripted"), _eval("ballgame_zerosum_smoke", "random")
    assert scripted["rally"][0] >= 70.0          # measured 141 [84, 198] (random: 97.1 [79, 116])
    assert scripted["rally"][0] > rand["rally"][0]


# The gates of the water games (docs/games.md, measured on the 80 x 48 training grid over seeds
# 0..19): the scripted players do each task before anything is trained on it.
GATE_GRID = ["solver.threads=2", "solver.nx=80", "solver.ny=48"]


@pytest.mark.slow
def test_winwin_water_gate_scripted_pair_crosses_the_board() -> None:
    """>= 0.5 crossings an episode with a lower bound > 0 (measured 1.00 [0.50, 1.50]; random and
    no jet: 0)."""
    sc = make_scene("ballgame_winwin", GATE_GRID, batch=20)
    mean, low, _ = evaluate(sc, [scripted_controller(sc)] * 2, seed=0).summary["crossings"]
    assert mean >= 0.5 and low > 0.0, (mean, low)


@pytest.mark.slow
def test_zerosum_water_gate_rally_and_server_points() -> None:
    """The scripted rally >= 1.5 x the rally with both jets off, and the server wins some points
    (measured 104.1 [87.4, 120.7] against 58.2 [57.6, 58.7], 1.45 crossings a point; server won 0.85)."""
    sc = make_scene("ballgame_zerosum", GATE_GRID, batch=20)
    scripted = evaluate(sc, [scripted_controller(sc)] * 2, seed=0).summary
    idle = [lambda obs, s, a: np.tile(s.idle_action(), (s.batch, 1))] * 2
    none = evaluate(make_scene("ballgame_zerosum", GATE_GRID, batch=20), idle, seed=0).summary
    assert scripted["rally"][0] >= 1.5 * none["rally"][0], (scripted["rally"], none["rally"])
    assert scripted["server_won"][0] > 0.0


# ----------------------------------------------------------------------------------------------
# self-play: both players as rows of one vector env
# ----------------------------------------------------------------------------------------------
COARSE = ["solver.threads=1", "solver.nx=80", "solver.ny=48", "scene.steps=25"]


@pytest.mark.parametrize("game", GAMES)
def test_self_play_rows_are_both_players_in_their_own_frames(game: str) -> None:
    """Rows b and B + b of the self-play view are the left and right players of game b: the
    observations are each player's own (the right one mirrored), the actions each player's own
    frame, the rewards and episode returns each player's; both rows end together, with the same
    metrics but their own return. The reference steps the same games with the right player's
    actions handed to the single-agent view as its opponent."""
    from fluidrl.scenes.env import FluidVectorEnv, SelfPlayVectorEnv

    B = 2
    env = SelfPlayVectorEnv(make_scene(game, COARSE, batch=B))
    ref_scene = make_scene(game, COARSE, batch=B)
    right = {}
    ref = FluidVectorEnv(ref_scene, opponent=lambda obs, sc, agent: right["a"])
    assert env.num_envs == 2 * B and env.single_action_space.shape == (3,)
    obs, _ = env.reset(seed=[11, 12, 99, 98])
    ref_obs, _ = ref.reset(seed=[11, 12])
    np.testing.assert_array_equal(obs["features"][:B], ref_obs["features"])
    np.testing.assert_array_equal(obs["features"][B:], ref_scene.observe(1)["features"])
    np.testing.assert_array_equal(obs["field"][B:], ref_scene.observe(1)["field"])
    rng = np.random.default_rng(4)
    finals = 0
    for _ in range(40):
        a = rng.uniform(-1.0, 1.0, (2 * B, 3))
        right["a"] = a[B:]
        obs, r, term, trunc, infos = env.step(a)
        ref_obs, ref_r, ref_term, ref_trunc, ref_infos = ref.step(a[:B])
        np.testing.assert_array_equal(obs["features"][:B], ref_obs["features"])
        np.testing.assert_array_equal(r[:B], ref_r)
        np.testing.assert_array_equal(term, np.tile(ref_term, 2))
        np.testing.assert_array_equal(trunc, np.tile(ref_trunc, 2))
        np.testing.assert_allclose(r[B:], sum(v[:, 1] for v in ref_scene.last_terms.values()))
        if "final_info" in infos:
            rows = np.flatnonzero(infos["_final_info"])
            games = set(rows % B)
            assert set(rows) == {g + k * B for g in games for k in (0, 1)}      # both players' rows end
            em = infos["final_info"]["episode_metrics"]
            for b in games:
                left, rgt = int(b), int(b) + B
                assert em["steps"][left] == em["steps"][rgt]
                ref_em = ref_infos["final_info"]["episode_metrics"]
                np.testing.assert_allclose(em["return"][left], ref_em["return"][b] * 2 - em["return"][rgt])
                finals += 1
    assert finals >= B          # every game ended at least once (25-step episodes)
