"""The music ball player (paper Section 5.3, Eq. 8, Table 4): the note rules on synthetic events,
the sheet, a melody (its notation, its times, its drawing), contact events from the solver,
determinism, the gymnasium view and the scripted baseline."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fluidrl.app import make_env, make_scene
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.music import (LIGHT_TIME, MIN_NOTE_GAP, NOTE_NAMES, PADS, MusicConfig, MusicScene, draw_sheet,
                                  judge_notes, melody_sheet, parse_melody)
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


def test_without_a_melody_the_sheets_are_drawn_as_before():
    """The random and the fixed sheets come from draw_sheet on the member's generator and on
    sheet_seed's, with K = scene.notes; the length rule and the evaluations are the sheets'."""
    sc = make_scene("music", FAST, batch=2)
    assert sc.config.melody == "" and sc.config.melody_sheet() is None and sc.notes == sc.config.notes == 3
    c = sc.config
    sc.rngs = [np.random.default_rng(s) for s in (4, 9)]
    sc.reset_task(np.arange(2))
    for b, s in enumerate((4, 9)):
        pads, times = draw_sheet(np.random.default_rng(s), 3, c.first_time, c.spacing)
        np.testing.assert_array_equal(sc.sheet_pad[b], pads)
        np.testing.assert_array_equal(sc.sheet_time[b], times)
    assert c.latest_close() == c.first_time[1] + 2 * c.spacing[1] + c.t_ac
    fixed = replace(c, fixed_sheet=True)
    assert set(MusicScene.evaluation_configs(fixed)) == {"", "sheet_"}


# ------------------------------------------------------------------------------------------------
# a melody
# ------------------------------------------------------------------------------------------------
def test_melody_names_and_their_aliases_are_the_pads():
    pads, beats = parse_melody("do re mi fa sol la ti")
    assert pads.tolist() == list(range(PADS)) and beats == (1,) * PADS
    assert parse_melody("C D E F G A B")[0].tolist() == list(range(PADS))
    assert parse_melody("c d e f g a b")[0].tolist() == list(range(PADS))
    assert parse_melody("Do RE so SOL si Ti")[0].tolist() == [0, 1, 4, 4, 6, 6]
    assert [NOTE_NAMES[k] for k in parse_melody("C E G")[0]] == ["do", "mi", "sol"]


def test_beats_default_to_one_and_take_fractions_and_decimals():
    _, beats = parse_melody("do:2 re:1/2 mi:1.5 fa  sol:3/4\tla:0.25")
    assert beats == (2, Fraction(1, 2), Fraction(3, 2), 1, Fraction(3, 4), Fraction(1, 4))


def test_melody_times_are_its_beats_at_the_tempo():
    """t*_1 = first, t*_{k+1} = t*_k + b_k 60 / tempo; tempo 0: the shortest b_k (k < K) lasts the
    minimum gap; the last note's beats set no time."""
    pads, times = melody_sheet("do:1 re:1/2 mi:3/2 fa:2 sol:7", 60.0, 1.5, 3.0)
    assert pads.tolist() == [0, 1, 2, 3, 4]
    np.testing.assert_allclose(times, 1.5 + np.array([0.0, 1.0, 1.5, 3.0, 5.0]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(melody_sheet("do:1 re:1/2 mi:3/2 fa:2 sol:7", 30.0, 1.5, 3.0)[1],
                               1.5 + 2.0 * np.array([0.0, 1.0, 1.5, 3.0, 5.0]), rtol=0, atol=1e-12)
    # tempo 0: 1/2 beat is 3 s, so a beat is 6 s (10 beats per minute)
    np.testing.assert_allclose(melody_sheet("do:1 re:1/2 mi:3/2 fa:2 sol:1/8", 0.0, 1.5, 3.0)[1],
                               1.5 + 6.0 * np.array([0.0, 1.0, 1.5, 3.0, 5.0]), rtol=0, atol=1e-12)
    # thirds sum exactly: the third note is one beat after the first
    assert melody_sheet("do:1/3 re:2/3 mi", 20.0, 2.0, 3.0)[1][2] == 5.0
    assert melody_sheet("la:4", 0.0, 1.5, 3.0)[1].tolist() == [1.5]


def test_a_melody_config_starts_at_first_time_and_keeps_the_windows_apart():
    c = MusicConfig(melody="do re mi", t_ac=2.0, first_time=[2.0, 2.5])
    assert c.min_note_gap() == 4.0          # 2 t_ac, above the 3 s the jet needs
    pads, times = c.melody_sheet()
    assert pads.tolist() == [0, 1, 2] and times.tolist() == [2.0, 6.0, 10.0]
    assert c.latest_close() == 12.0 and c.sheet_notes() == 3
    assert MusicConfig(melody="do re", tempo=12.0).melody_sheet()[1].tolist() == [1.5, 6.5]
    assert MusicConfig(melody="do re").min_note_gap() == MIN_NOTE_GAP
    # a melody is its own evaluation, with or without the training recipe's fixed sheets
    assert set(MusicScene.evaluation_configs(replace(c, fixed_sheet=True))) == {""}


MELODY = ["scene.melody=do re Mi:2 C", "scene.steps=750"]
"""Four notes at 1.5, 4.5, 7.5 and 13.5 s (the fastest tempo: a beat is 3 s); the last window
closes at 14.5 s, within 750 steps of 0.02 s."""


@pytest.mark.parametrize("extra", [[], ["scene.fixed_sheet=true", "scene.sheets=8"]], ids=["random", "recipe"])
def test_a_melody_scene_plays_the_melody_in_every_member_and_episode(extra):
    sc = make_scene("music", FAST + MELODY + extra, batch=3)
    pads, times = sc.config.melody_sheet()
    assert pads.tolist() == [0, 1, 2, 0] and times.tolist() == [1.5, 4.5, 7.5, 13.5] and sc.notes == 4
    for seeds in ([0, 1, 2], [7, 8, 9], [None, None, None]):
        sc.reset(np.arange(3), seeds)
        assert (sc.sheet_pad == pads).all() and (sc.sheet_time == times).all()
    sc.reset([1], [123])
    assert (sc.sheet_pad == pads).all() and (sc.sheet_time == times).all()


def _play_at(sc, t, pad=None):
    """task_step of member 0 at time t with a contact onset of pad (index) or none."""
    sc.step_index[0] = round(t / sc.dt)
    ev = {f"touch_{n}": np.zeros(1) for n in sc.targets}
    if pad is not None:
        ev[f"touch_pad{pad + 1}"] = np.ones(1)
    terms, done = sc.task_step(ev)
    return float(sum(v[0] for v in terms.values())), bool(done[0])


def test_a_melody_hit_lights_its_pad_and_the_sheet_marks_it(tmp_path):
    """On synthetic events: the right pad in its window lights "good", a wrong one "bad", the light
    goes out after LIGHT_TIME; the sheet marks hits, misses and the current note; the frame and
    the recording draw both; hit_share is over the melody's notes."""
    from fluidrl.scenes.record import RerunLogger, caption_markdown
    from fluidrl.scenes.render import CAPTION_ROWS, FRAME_SCALE, STATE_COLOURS, caption_strip, frame

    sc = make_scene("music", FAST + MELODY, batch=1)
    sc.reset([0], [0])
    assert sc.lit_solids(0) == {} and sc.caption(0) == [("do", "current"), ("re", ""), ("mi", ""), ("do", "")]
    assert _play_at(sc, 1.7, pad=0)[0] == pytest.approx(W.w_hit - 0.2)
    assert sc.lit_solids(0) == {"pad1": "good"}
    assert sc.caption(0) == [("do", "good"), ("re", "current"), ("mi", ""), ("do", "")]
    img = frame(sc, 0)
    dx = sc.sim.dx
    assert img.shape == (CAPTION_ROWS + FRAME_SCALE * sc.sim.ny, FRAME_SCALE * sc.sim.nx, 3)
    row = CAPTION_ROWS + int((sc.height - 2.8) / dx * FRAME_SCALE)      # the pads' middle
    assert tuple(img[row, int(sc.pad_x[0] / dx * FRAME_SCALE)]) == STATE_COLOURS["good"]
    assert tuple(img[row, int(sc.pad_x[3] / dx * FRAME_SCALE)]) == (150, 150, 150)
    strip = img[:CAPTION_ROWS].astype(int)
    assert ((strip[..., 0] > 128) & (strip[..., 2] < 100)).any()       # "[re]" in yellow, the one warm colour

    _play_at(sc, 1.7 + LIGHT_TIME - 0.1)
    assert sc.lit_solids(0) == {"pad1": "good"}
    _play_at(sc, 1.7 + LIGHT_TIME + 0.1)
    assert sc.lit_solids(0) == {}
    assert _play_at(sc, 5.5)[0] == W.w_fall           # re's window closes unplayed
    assert _play_at(sc, 6.0, pad=5)[0] == W.w_err     # a wrong pad while mi is current
    assert sc.lit_solids(0) == {"pad6": "bad"}
    assert sc.caption(0) == [("do", "good"), ("re", "bad"), ("mi", "current"), ("do", "")]
    assert caption_markdown(sc.caption(0)) == "do\u2713 ~~re~~ **[mi]** do"

    calls = []

    class Recorder:
        def __getattr__(self, name):
            return lambda *args, **kwargs: calls.append((name, args, kwargs))

    sc.draw(Recorder(), 0)
    lit = [c for c in calls if c[0] == "lines" and c[1][0] == "fluid/speed/lit"]
    assert len(lit) == 1 and lit[0][2]["colors"] == [STATE_COLOURS["bad"]] and len(lit[0][1][1]) == 1
    assert ("text", ("caption", "do\u2713 ~~re~~ **[mi]** do"), {}) in calls
    with RerunLogger(tmp_path / "music.rrd") as log:
        sc.draw(log, 0)
    assert (tmp_path / "music.rrd").stat().st_size > 0

    _play_at(sc, 7.3, pad=2)
    assert _play_at(sc, 13.4, pad=0)[1]
    assert sc.episode_metrics(0)["hit_share"] == pytest.approx(3 / 4)
    # a long sheet gives way at its start, never past the current note
    words = [("sol", "good")] * 40 + [("la", "current")] + [("ti", "")] * 3
    assert caption_strip(words, 320).shape == (CAPTION_ROWS, 320, 3)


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


# ------------------------------------------------------------------------------------------------
# long episodes of the liquid
# ------------------------------------------------------------------------------------------------
def test_the_jet_held_on_under_the_ball_for_long_keeps_the_tank_from_filling():
    """The jet on in every step and kept under the ball, 2 members for 800 steps (16 s, longer than
    an episode's 10 s, without the episode's end): what the drains under the pads do not take
    brings the liquid to the float valve (``scene.max_liquid_volume``), the spout closes there
    and the run stays finite. Without the valve such a member stayed near 12.3 of the 13.3 m^2
    the pads leave until its solve diverged (an evaluation of a trained policy, the ball sunk
    onto the spout). ~15 s at 80 x 48."""
    sc = make_scene("music", FAST + ["solver.nx=80", "solver.ny=48"], batch=2)
    sim, cap = sc.sim, sc.config.max_liquid_volume
    rng = np.random.default_rng(0)
    volumes = []
    for k in range(800):
        sim.jet_position[:, 0] = (sim.body_state[:, 0] + rng.normal(0.0, 0.05, 2)) % sc.width
        sim.jet_tilt[:, 0] = 0.3 * np.sin(0.01 * k + np.arange(2))
        sim.jet_on[:] = 1.0
        sim.step(1)   # a blow-up raises BlowUpError
        volumes.append(sim.liquid_volume().copy())
    volumes = np.array(volumes)
    jet = sc.flow.jets[0]
    print(f"largest volume per member {volumes.max(axis=0).round(3)} m^2 (valve {cap} m^2), "
          f"at the valve in {(volumes >= cap).sum(axis=0)} steps")
    assert cap > 0.0
    assert (volumes >= cap).any()
    assert volumes.max() <= cap + 1.5 * 2 * jet.radius * jet.speed * sim.dt
