"""The music ball player (paper Section 5.3, Eq. 8, Table 4): the note rules on synthetic events,
the sheet, contact events from the solver, determinism, the gymnasium view and the scripted
baseline."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fluidrl.app import make_env, make_scene
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.music import PADS, draw_sheet, judge_notes
from fluidrl.scenes.rewards import MusicReward
from fluidrl.scenes.scripted import scripted_controller

W = MusicReward()  # Table 4: w_fall -10, w_err -1, w_hit 3, w_t 1
T_AC = 1.0
FAST = ["solver.threads=1"]


def judge(pad_hit, target, err, fell=0, remaining=3):
    """judge_notes on one episode; returns (total reward, outcome)."""
    out = judge_notes(W, np.array([pad_hit]), np.array([target]), np.array([err], dtype=float),
                      np.array([bool(fell)]), np.array([remaining]), T_AC)
    return float(sum(v[0] for v in out.terms.values())), out


# ------------------------------------------------------------------------------------------------
# Eq. 8 on constructed states
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("err", [-0.7, -0.2, 0.0, 0.4, 0.99])
def test_correct_pad_in_window_pays_w_hit_less_timing(err):
    r, out = judge(pad_hit=2, target=2, err=err)
    assert r == pytest.approx(W.w_hit - W.w_t * abs(err))
    assert out.hit[0] and not out.missed[0] and not out.wrong[0]


def test_correct_pad_before_window_costs_w_fall_and_the_note_stays():
    r, out = judge(pad_hit=4, target=4, err=-1.5)
    assert r == W.w_fall
    assert not out.hit[0] and not out.missed[0] and out.early[0]


def test_correct_pad_as_the_window_closes_is_one_miss():
    r, out = judge(pad_hit=4, target=4, err=1.0)  # |t - t*| >= t_ac: outside
    assert r == W.w_fall
    assert out.missed[0] and not out.hit[0]


def test_wrong_pad_costs_w_err_and_the_note_stays():
    r, out = judge(pad_hit=1, target=5, err=0.1)
    assert r == W.w_err
    assert out.wrong[0] and not out.hit[0] and not out.missed[0]


def test_window_closing_without_a_hit_is_a_miss():
    r, out = judge(pad_hit=-1, target=3, err=1.0)
    assert r == W.w_fall and out.missed[0]
    r, out = judge(pad_hit=-1, target=3, err=0.98)
    assert r == 0.0 and not out.missed[0]


def test_fall_costs_w_fall_and_the_notes_left():
    r, _ = judge(pad_hit=-1, target=3, err=-0.5, fell=1, remaining=3)
    assert r == W.w_fall * (1 + 3)
    # the current note missed on the same step is counted once
    r, out = judge(pad_hit=-1, target=3, err=1.0, fell=1, remaining=3)
    assert out.missed[0] and r == W.w_fall * (1 + 3)


def test_nothing_happens_on_a_quiet_step_or_after_the_sheet():
    assert judge(pad_hit=-1, target=3, err=-0.3)[0] == 0.0
    assert judge(pad_hit=2, target=-1, err=0.0, remaining=0)[0] == 0.0


def test_scene_advances_notes_on_synthetic_events():
    """task_step with events written by hand: hit, wrong pad, miss, then the sheet ends."""
    sc = make_scene("music", FAST + ["scene.notes=3"], batch=1)
    sc.reset([0], [0])
    sc.sheet_pad[0] = [2, 5, 1]
    sc.sheet_time[0] = [2.0, 4.0, 6.0]
    quiet = {f"touch_{n}": np.zeros(1) for n in sc.targets}

    def at(t, pad=None):
        sc.step_index[0] = round(t / sc.dt)
        ev = dict(quiet)
        if pad is not None:
            ev[f"touch_pad{pad + 1}"] = np.ones(1)
        terms, term = sc.task_step(ev)
        return float(sum(v[0] for v in terms.values())), bool(term[0]), ev

    assert at(1.5, pad=2)[0] == pytest.approx(W.w_hit - 0.5)
    assert sc.note[0] == 1
    assert sc.task_features(0)[0, 5] == 1.0 and sc.task_features(0)[0, PADS] == pytest.approx(4.0 - 1.5)
    r, _, ev = at(3.6, pad=3)
    assert r == W.w_err and sc.note[0] == 1 and ev["wrong_pad"][0] == 1.0
    r, _, ev = at(5.0)
    assert r == W.w_fall and sc.note[0] == 2 and ev["note_missed"][0] == 1.0
    r, done, _ = at(6.2, pad=1)
    assert r == pytest.approx(W.w_hit - 0.2) and done
    assert not sc.task_features(0).any()
    m = sc.episode_metrics(0)
    assert m["hit_share"] == pytest.approx(2 / 3) and m["timing_error"] == pytest.approx(0.35)
    assert m["wrong_pads"] == 1.0 and m["fell"] == 0.0


# ------------------------------------------------------------------------------------------------
# the sheet
# ------------------------------------------------------------------------------------------------
def test_sheet_never_repeats_the_previous_pad_and_keeps_its_times():
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(200):
        pads, times = draw_sheet(rng, 6, [1.5, 2.0], [2.0, 2.3])
        assert (np.diff(pads) != 0).all() and ((0 <= pads) & (pads < PADS)).all()
        assert 1.5 <= times[0] <= 2.0 and ((2.0 <= np.diff(times)) & (np.diff(times) <= 2.3)).all()
        seen.update(pads.tolist())
    assert seen == set(range(PADS))


def test_fixed_sheet_is_common_to_all_seeds_otherwise_seeds_differ():
    sc = make_scene("music", FAST + ["scene.fixed_sheet=true", "scene.sheet_seed=3"], batch=3)
    sc.reset(np.arange(3), [0, 1, 2])
    assert (sc.sheet_pad == sc.sheet_pad[0]).all() and (sc.sheet_time == sc.sheet_time[0]).all()
    sc = make_scene("music", FAST, batch=3)
    sc.reset(np.arange(3), [0, 1, 2])
    assert len({tuple(p) for p in sc.sheet_pad}) > 1 or len({tuple(t) for t in sc.sheet_time}) == 3
    first = sc.sheet_time.copy()
    sc.reset(np.arange(3), [0, 1, 2])
    assert (sc.sheet_time == first).all()


def test_a_fixed_set_of_sheets_is_played_each_from_the_set():
    """With scene.sheets = 3 every episode plays one of the three sheets drawn from sheet_seed, and
    20 seeded episodes play each of them; the set does not depend on the episode seeds."""
    sc = make_scene("music", FAST + ["scene.fixed_sheet=true", "scene.sheet_seed=3", "scene.sheets=3"], batch=20)
    sc.reset(np.arange(20), list(range(20)))
    fixed = {tuple(p) + tuple(t) for p, t in sc.fixed}
    played = {tuple(p) + tuple(t) for p, t in zip(sc.sheet_pad, sc.sheet_time)}
    assert len(fixed) == 3 and played == fixed
    again = make_scene("music", FAST + ["scene.fixed_sheet=true", "scene.sheet_seed=3", "scene.sheets=3"], batch=1)
    assert {tuple(p) + tuple(t) for p, t in again.fixed} == fixed


# ------------------------------------------------------------------------------------------------
# events from the solver, determinism, gymnasium
# ------------------------------------------------------------------------------------------------
def test_ball_thrown_at_a_pad_registers_a_hit_of_that_pad():
    sc = make_scene("music", FAST, batch=1)
    sc.reset([0], [0])
    sc.sheet_pad[0, 0], sc.sheet_time[0, 0] = 4, 0.1
    x = sc.pad_x[4]
    gap = 0.05  # m between the ball's top and the pad
    y = sc.config.pad_y[0] - sc.config.body.radius - gap
    sc.sim.reset_members([0], body_state=np.array([[x, y, 0.0, 0.0, 3.0, 0.0]]))
    off = np.zeros((1, 1, 3))
    off[..., 2] = -1.0
    for i in range(1, 6):
        res = sc.step(off)
        if res.events["touch_pad5"][0]:
            break
    assert res.events["touch_pad5"][0] == 1.0 and res.events["note_hit"][0] == 1.0
    assert i <= 2  # 0.05 m at ~3 m/s: within the first two steps of 0.02 s
    assert sum(res.events[f"touch_pad{k}"][0] for k in range(1, 8)) == 1.0
    assert res.terms["hit"][0, 0] == pytest.approx(W.w_hit - W.w_t * abs(i * sc.dt - 0.1))


def test_seeded_runs_are_identical():
    def run():
        sc = make_scene("music", FAST, batch=2)
        sc.reset(np.arange(2), [5, 6])
        rng = np.random.default_rng(0)
        total = np.zeros(2)
        for _ in range(40):
            total += sc.step(rng.uniform(-1, 1, (2, 1, 3))).reward[:, 0]
        return sc.sim.body_state.copy(), total, sc.sheet_time.copy()

    a, b = run(), run()
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_check_env():
    env = make_env("music", FAST + ["scene.steps=20", "scene.notes=1", "scene.first_time=[0.1,0.15]", "scene.t_ac=0.2"])
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs["features"].shape == (7 + 4 + PADS + 1,)


# ------------------------------------------------------------------------------------------------
# the scripted baseline
# ------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_scripted_baseline_plays():
    """8 seeded episodes (~40 s on 2 cores): the planner hits notes where a random controller
    hits none (docs/results.md: 20 episodes)."""
    sc = make_scene("music", FAST, batch=8)
    ev = evaluate(sc, [scripted_controller(sc)], seed=0)
    hit_share = ev.summary["hit_share"][0]
    assert hit_share >= HIT_BAR, ev.line()


HIT_BAR = 0.06
"""The scripted baseline's threshold, about half of what it measures: mean share of notes hit in their
window over seeds 0-7 at 160 x 96 (measured 0.125 = 3 of 24 notes; seeds 0-19 at 80 x 48: 0.15,
docs/games.md; a random controller: 0, it drops the ball within ~0.6 s)."""
