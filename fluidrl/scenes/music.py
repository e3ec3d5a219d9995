"""Music ball player (paper Section 5.3, Fig. 9, Eq. 8, Table 4): one liquid floor jet plays a
sheet of notes by bouncing a ball against seven pads (Do Re Mi Fa Sol La Ti) under the ceiling.

Geometry. The 5 m x 3 m domain is periodic in x (Section 5.3: the side of a cylinder), so the
ball can reach the last pad from the first one by crossing the seam. The jet moves over the whole
floor on the clamped track [0, W] of Table 2 (the paper's F_1 clamps it): the spout itself wraps
across the seam (the solver's jets do), so a jet at x = 0 and one at x = W are the same jet, but
the jet cannot drive through the seam. The seven pads are equal solid boxes ``pad1`` .. ``pad7``
(left to right), ``pad_gap`` apart with half a gap at each end of the width (so the layout is
periodic too), spanning ``pad_y`` in height; the gaps are narrower than the ball, so the pads
form the ceiling the ball can hit.

The sheet. Each episode plays K = ``notes`` notes: pad ids drawn as the paper says (the first
uniform over the seven, each next uniform over the six others) and target times t*_1 uniform in
``first_time``, t*_{k+1} - t*_k uniform in ``spacing``. With ``fixed_sheet`` every episode plays
one of ``sheets`` sheets drawn from ``sheet_seed`` (the paper's common random numbers: drawn in
the first iteration, then fixed); otherwise each episode draws its own from its seed.

A melody (not in the paper). With ``melody`` every episode plays that melody instead: its notes
in order, the first at ``first_time``'s lower bound, the next ones at its beats' spacing at
``tempo`` (:func:`parse_melody`, :func:`melody_sheet`; the notation is in docs/games.md). K is
then the melody's length, and ``notes``, ``spacing``, ``fixed_sheet``, ``sheets`` and
``sheet_seed`` are unused.

Rules (one note is current at a time; Eq. 8 read as an event reward, see
``fluidrl.scenes.rewards.music_terms``):

- a contact onset with pad l is a hit of l (if one step starts contacts with two pads, the one
  nearest the ball's centre counts);
- the correct pad inside the window |t - t*| < t_ac pays w_hit - w_t |t - t*|, and the note
  advances; the correct pad before the window opens costs w_fall and the note stays;
- a wrong pad costs w_err, and the note stays;
- the window closing (t - t* >= t_ac) without a correct hit costs w_fall (a miss), and the note
  advances;
- a contact onset with the floor is a fall ("the ball falls to the bottom of domain"), w_fall,
  and it ends the episode. The pool is shallower than the ball (0.3 m against 0.5 m across) and
  a ball of density ratio 1.2 sinks through it onto the floor, where it covers the spout: the jet
  cannot lift it again (measured: a 15-20 m/s jet under a ball on the floor leaves it there),
  and the contact chatters as it settles. The notes not yet played then count as missed, w_fall
  each (term ``unplayed``): without that, dropping the ball would cost one w_fall where missing
  the notes left costs one per note, and a policy behind the sheet would learn to drop it.
- the episode terminates when the last note is hit or missed, or at a fall; else it is
  truncated after N steps.

Time: the reward of step i (the solver state after i steps) is judged at t = i dt.

Task features (observation): the current target pad as a one-hot of 7, then t* - t in s
(all 0 once the sheet is finished). One-hot rather than the pad's x: the pads are categories
on a periodic axis, and x in [0, W) would put pad 7 far from pad 1, its neighbour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from fractions import Fraction
from itertools import accumulate

import numpy as np

from fluidrl.scenes.base import Scene, SceneConfig
from fluidrl.scenes.rewards import music_terms
from fluidrl.solver.config import _check
from fluidrl.solver.spec import Box, FlowSpec

PADS = 7
"""Pads on the ceiling, one per note Do Re Mi Fa Sol La Ti (Section 5.3)."""

NOTE_NAMES = ("do", "re", "mi", "fa", "sol", "la", "ti")
"""The notes' names, pad1 .. pad7 (left to right)."""

NOTE_ALIASES = {"so": 4, "si": 6, "c": 0, "d": 1, "e": 2, "f": 3, "g": 4, "a": 5, "b": 6}
"""Other names of the same notes: "so" (tonic sol-fa) and "si" (the Romance languages' ti), and
the letter names C D E F G A B of the C major scale, do being C."""

MELODY_NAMES = "do re mi fa sol la ti (so, si), or C D E F G A B"
"""The names a melody may use, as a refusal lists them (any case)."""

MIN_NOTE_GAP = 3.0
"""The shortest time between two notes of a melody, s: conf/scene/music.yaml's shortest random
spacing, because with 2.0-2.3 s between notes the scripted planner missed most of them for lack
of time: after a hit the ball falls back onto the jet, which then carries it under the next pad
(up to three pads, 2.1 m, the short way round the cylinder) before the 0.6 s rise to it."""

MAX_MELODY_BEATS = 1000
"""The longest note of a melody, in beats (the episode's length bounds the melody anyway)."""

HIT, MISSED = 1, 2
"""A note's outcome (``MusicScene.note_result``)."""

LIGHT_TIME = 0.5
"""How long a hit pad shows lit in a recording, s: a contact onset is one step, which a video at
25 frames a second (a frame every second step at dt 0.02 s) could skip, and half a second ends
before the next note is due (at least MIN_NOTE_GAP later)."""


@dataclass
class MusicConfig(SceneConfig):
    kind: str = "music"
    t_ac: float = 1.0
    """Accepted time window: a hit within [t* - t_ac, t* + t_ac] counts, s (Table 4: 1)."""
    notes: int = 4
    """K, notes per sheet."""
    first_time: list[float] = field(default_factory=lambda: [1.5, 2.0])
    """[lo, hi]: t*_1 is uniform in it, s."""
    spacing: list[float] = field(default_factory=lambda: [2.0, 2.3])
    """[lo, hi]: t*_{k+1} - t*_k is uniform in it, s."""
    fixed_sheet: bool = False
    """Common random numbers: every episode plays one of the ``sheets`` sheets drawn once from
    ``sheet_seed`` (the paper's Section 5.4 trains on a fixed set of 48 targets)."""
    sheet_seed: int = 0
    """Seed of the fixed sheets."""
    sheets: int = 1
    """With ``fixed_sheet``: how many fixed sheets; each episode plays one, uniform, from its own generator."""
    pad_y: list[float] = field(default_factory=lambda: [2.3, 3.0])
    """[bottom, top] of every pad, m."""
    pad_gap: float = 0.1
    """Gap between neighbouring pads, m (half a gap at x = 0 and at x = W)."""
    melody: str = ""
    """A melody every episode plays, e.g. ``"do re mi"`` or ``"C:1 D:1/2 E:2"`` (:func:`parse_melody`);
    empty: random sheets."""
    tempo: float = 0.0
    """The melody's beats per minute; 0: the fastest it can be played, its shortest note lasting
    :meth:`min_note_gap`."""

    def validate(self, width: float, height: float) -> None:
        super().validate(width, height)
        _check(self.t_ac > 0.0, "scene.t_ac", "> 0 s", self.t_ac)
        _check(1 <= self.notes <= 1000, "scene.notes", "in [1, 1000]", self.notes)
        # every sheet is drawn when the scene is built
        _check(1 <= self.sheets <= 10000, "scene.sheets", "in [1, 10000]", self.sheets)
        for key in ("first_time", "spacing"):
            r = getattr(self, key)
            _check(len(r) == 2 and 0.0 < r[0] <= r[1], f"scene.{key}", "[lo, hi] with 0 < lo <= hi, s", r)
        y0, y1 = self.pad_y if len(self.pad_y) == 2 else (0.0, -1.0)
        _check(len(self.pad_y) == 2 and 0.0 < y0 < y1 <= height, "scene.pad_y", f"[bottom, top] in (0, {height:g}] m",
               self.pad_y)
        _check(0.0 < self.pad_gap < 2.0 * self.body.radius, "scene.pad_gap",
               f"in (0, ball diameter {2 * self.body.radius:g}) m, so the ball cannot pass between pads", self.pad_gap)
        _check(self.init_box[3] + self.body.bounding_radius < y0, "scene.init_box",
               f"below the pads (top + body radius < pad bottom {y0:g} m)", self.init_box)
        self._validate_melody()

    def _validate_melody(self) -> None:
        _check(self.tempo >= 0.0, "scene.tempo", ">= 0 beats per minute (0: the fastest the melody can be played)",
               self.tempo)
        if not self.melody.strip():
            _check(self.tempo == 0.0, "scene.tempo", "0 without a scene.melody (the random sheets' times are "
                   "scene.first_time's and scene.spacing's)", self.tempo)
            return
        _, beats = parse_melody(self.melody)
        if self.tempo == 0.0 or len(beats) < 2:
            return
        shortest = min(beats[:-1])
        gap = self.min_note_gap()
        fastest = 60.0 * float(shortest) / gap
        _check(float(shortest) * 60.0 / self.tempo >= gap - 1e-9, "scene.tempo",
               f"<= {fastest:.4g} beats per minute for this melody (or 0, that fastest tempo): its shortest note "
               f"({shortest} beat{'s' if shortest > 1 else ''}) lasts at least {gap:g} s, the longer of "
               f"2 t_ac = {2 * self.t_ac:g} s, so that the notes' windows do not overlap, and the {MIN_NOTE_GAP:g} s "
               "the jet needs to carry the ball between far pads", self.tempo)

    def min_note_gap(self) -> float:
        """The shortest time between two notes of a melody, s: 2 t_ac (so that the accepted
        windows do not overlap) or MIN_NOTE_GAP (the time the jet needs), the longer."""
        return max(2.0 * self.t_ac, MIN_NOTE_GAP)

    def melody_sheet(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The melody as a sheet, (pad index 0..6 (K,), t* s (K,)); None without a melody."""
        if not self.melody.strip():
            return None
        return melody_sheet(self.melody, self.tempo, self.first_time[0], self.min_note_gap())

    def sheet_notes(self) -> int:
        """K: the melody's length, else ``notes``."""
        sheet = self.melody_sheet()
        return self.notes if sheet is None else len(sheet[0])

    def latest_close(self) -> float:
        """The latest time the last note's window can close, s."""
        sheet = self.melody_sheet()
        if sheet is not None:
            return float(sheet[1][-1]) + self.t_ac
        return self.first_time[1] + (self.notes - 1) * self.spacing[1] + self.t_ac


def parse_melody(text: str) -> tuple[np.ndarray, tuple[Fraction, ...]]:
    """A melody's notes and beats; pure.

    The melody is notes separated by spaces, each a name (:data:`NOTE_NAMES` or
    :data:`NOTE_ALIASES`, any case) with an optional ``:beats``: a positive number of beats, the
    time from this note to the next one (``do:2``, ``re:1/2``, ``mi:1.5``; 1 when left out). The
    last note's beats set no time: nothing follows it.

    Returns:
        (pad index 0..6 (K,) int64, beats (K,) as exact fractions).

    Raises:
        ConfigError: One line naming the note (counted from 1) and what is allowed.
    """
    notes = text.split()
    _check(1 <= len(notes) <= 1000, "scene.melody", "1 to 1000 notes separated by spaces", len(notes))
    pads, beats = [], []
    for k, note in enumerate(notes, start=1):
        name, colon, count = note.partition(":")
        low = name.lower()
        pad = NOTE_NAMES.index(low) if low in NOTE_NAMES else NOTE_ALIASES.get(low)
        _check(pad is not None, f"scene.melody (note {k})", f"a note name: {MELODY_NAMES}, with an optional "
               ":beats (do:2, re:1/2)", note)
        try:
            length = Fraction(count) if colon else Fraction(1)
        except (ValueError, ZeroDivisionError):
            length = None
        _check(length is not None and 0 < length <= MAX_MELODY_BEATS, f"scene.melody (note {k})",
               f"name:beats with beats a number in (0, {MAX_MELODY_BEATS}] (do:2, re:1/2, mi:1.5)", note)
        pads.append(pad)
        beats.append(length)
    return np.array(pads, dtype=np.int64), tuple(beats)


def melody_sheet(text: str, tempo: float, first: float, min_gap: float) -> tuple[np.ndarray, np.ndarray]:
    """A melody (:func:`parse_melody`) as a sheet: (pad index 0..6 (K,), t* s (K,)); pure.

    t*_1 = ``first`` and t*_{k+1} = t*_k + b_k 60 / tempo s for the beats b_k of note k; tempo 0
    plays the melody as fast as it may be played, the shortest of b_1 .. b_{K-1} lasting
    ``min_gap`` s.
    """
    pads, beats = parse_melody(text)
    # exact sums, so that a melody's times do not depend on how its beats are written (1/3 + 2/3 is 1)
    onsets = np.array([float(b) for b in accumulate(beats[:-1], initial=Fraction(0))])
    if tempo > 0.0:
        per_beat = 60.0 / tempo
    else:
        per_beat = min_gap / float(min(beats[:-1])) if len(beats) > 1 else min_gap
    return pads, first + per_beat * onsets


def pad_boxes(width: float, pad_y: list[float], gap: float) -> list[Box]:
    """The seven pads left to right, equal widths W/7 - gap, named pad1 .. pad7."""
    pitch = width / PADS
    return [Box(k * pitch + 0.5 * gap, pad_y[0], (k + 1) * pitch - 0.5 * gap, pad_y[1], name=f"pad{k + 1}")
            for k in range(PADS)]


def draw_sheet(rng: np.random.Generator, notes: int, first_time, spacing) -> tuple[np.ndarray, np.ndarray]:
    """A sheet of K notes: (pad index 0..6 (K,), target time t* in s (K,)).

    Pads as Section 5.3 says: the first uniform over the seven, each next one uniform over the
    six others (never the previous pad again); times t*_1 ~ U(first_time), gaps ~ U(spacing).
    """
    pads = np.empty(notes, dtype=np.int64)
    pads[0] = rng.integers(PADS)
    for k in range(1, notes):
        pads[k] = (pads[k - 1] + rng.integers(1, PADS)) % PADS
    gaps = rng.uniform(*spacing, size=notes - 1)
    times = rng.uniform(*first_time) + np.concatenate([[0.0], np.cumsum(gaps)])
    return pads, times


@dataclass
class NoteOutcome:
    """What one step did to the notes of B episodes (arrays (B,))."""

    terms: dict[str, np.ndarray]
    """The Eq. 8 terms (``music_terms``)."""
    hit: np.ndarray
    """The current note hit on the correct pad inside its window (bool)."""
    missed: np.ndarray
    """The current note's window closed without a correct hit (bool)."""
    wrong: np.ndarray
    """A wrong pad was hit (bool)."""
    early: np.ndarray
    """The correct pad was hit outside the window, before it opened (bool)."""
    time_error: np.ndarray
    """t - t* of the note that was current at this step, s."""


def judge_notes(w, pad_hit: np.ndarray, target_pad: np.ndarray, time_error: np.ndarray, fell: np.ndarray,
                remaining: np.ndarray, t_ac: float) -> NoteOutcome:
    """One step of the note rules (module docstring) on B episodes; pure.

    Args:
        w: the reward weights (``MusicReward``).
        pad_hit: (B,) index 0..6 of the pad hit this step, or -1.
        target_pad: (B,) index of the current note's pad, or -1 once the sheet is finished.
        time_error: (B,) t - t* of the current note, s (ignored where target_pad is -1).
        fell: (B,) the ball touched the floor this step (the episode ends).
        remaining: (B,) notes not yet played, the current one included.
        t_ac: the accepted window, s.

    Returns:
        The terms (Eq. 8's, plus ``unplayed``: w_fall per note a fall leaves unplayed) and the
        outcome; the caller advances a note where ``hit | missed``.
    """
    playing = target_pad >= 0
    hitting = pad_hit >= 0
    correct = hitting & playing & (pad_hit == target_pad)
    in_window = np.abs(time_error) < t_ac
    hit = correct & in_window
    missed = playing & ~hit & (time_error >= t_ac)
    terms = music_terms(w, pad_hit, target_pad, np.where(playing, time_error, 0.0), fell, missed, t_ac)
    # a hit after the sheet is finished is neither right nor wrong: there is nothing to play
    terms["wrong_pad"] = np.where(playing, terms["wrong_pad"], 0.0)
    # the current note counts here unless hit: music_terms pays a fall and a miss on one step once
    terms["unplayed"] = w.w_fall * np.where(fell, remaining - hit, 0)
    return NoteOutcome(terms=terms, hit=hit, missed=missed, wrong=hitting & playing & ~correct,
                       early=correct & ~in_window & ~missed, time_error=time_error)


class MusicScene(Scene):
    """B episodes of the music ball player (module docstring)."""

    reward_kind = "music"
    task_metric = "hit_share"
    """The share of the sheet's notes hit on their pad in their window."""
    lower_is_better = False
    binary_metrics = ("fell",)

    @classmethod
    def solver_spec(cls, config: MusicConfig, solver) -> FlowSpec:
        close = config.latest_close()
        if config.melody_sheet() is None:
            key, what, change = "scene.notes", "a sheet", "fewer notes, or earlier first_time / shorter spacing: latest"
        else:
            # a melody's times are given: the episode's length is the first thing to change
            steps = math.floor(close / solver.dt)
            while steps * solver.dt < close:   # the check's own arithmetic, so that the count given passes it
                steps += 1
            faster = "" if config.tempo == 0.0 else ", a faster scene.tempo"
            key, what, change = "scene.melody", "a melody", f"scene.steps >= {steps}{faster} or fewer notes: its last"
        _check(close <= config.steps * solver.dt, key,
               f"{what} whose last window closes within the episode ({config.steps} steps of {solver.dt:g} s); "
               f"{change} t* + t_ac", close)
        return super().solver_spec(config, solver)

    @classmethod
    def evaluation_configs(cls, config: MusicConfig) -> dict:
        """Trained on its fixed sheets (common random numbers), music is scored on fresh ones, and
        on the fixed ones under ``sheet_``; a melody, on the melody alone."""
        if not config.fixed_sheet or config.melody_sheet() is not None:
            return {"": config}
        return {"": replace(config, fixed_sheet=False), "sheet_": config}

    def __init__(self, config: MusicConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.pads = self.flow.obstacles
        self.pad_x = np.array([0.5 * (p.x0 + p.x1) for p in self.pads])
        """(7,) pad centres, m."""
        self._pad_cols = np.array([self.targets.index(p.name) for p in self.pads])
        self._floor_col = self.targets.index("bottom")
        melody = config.melody_sheet()
        self.notes = K = config.sheet_notes()
        """K, the notes of every sheet."""
        self.sheet_pad = np.zeros((batch, K), dtype=np.int64)
        """(B, K) each note's pad index 0..6 (pad id l* = index + 1)."""
        self.sheet_time = np.zeros((batch, K))
        """(B, K) each note's target time t*, s."""
        self.note = np.zeros(batch, dtype=np.int64)
        """(B,) index of the current note (K once the sheet is finished)."""
        if melody is not None:
            self.fixed = [melody]
        else:
            rng = np.random.default_rng(config.sheet_seed)
            self.fixed = [draw_sheet(rng, K, config.first_time, config.spacing)
                          for _ in range(config.sheets)] if config.fixed_sheet else None
        """The fixed sheets (pads (K,), times (K,)): the melody, or those drawn from ``sheet_seed``;
        None: each episode draws its own."""
        self.note_result = np.zeros((batch, K), dtype=np.int8)
        """(B, K) each note's outcome so far: 0 to come, HIT, MISSED (drawn beside the frame)."""
        self.lit_pad = np.full(batch, -1, dtype=np.int64)
        """(B,) index of the pad last hit while a note was current, -1 once its light is out."""
        self.lit_hit = np.zeros(batch, dtype=bool)
        """(B,) that hit was the current note's pad in its window."""
        self._lit_until = np.zeros(batch)
        self._hits = np.zeros(batch)
        self._timing_sum = np.zeros(batch)
        self._wrong = np.zeros(batch)
        self._early = np.zeros(batch)
        self._fell = np.zeros(batch, dtype=bool)
        self._planner = None

    @classmethod
    def obstacles(cls, config: MusicConfig, width: float) -> list:
        return pad_boxes(width, config.pad_y, config.pad_gap)

    # ------------------------------------------------------------------------------------------
    # episodes
    # ------------------------------------------------------------------------------------------
    def reset_task(self, idx: np.ndarray) -> None:
        c = self.config
        for b in idx:
            if self.fixed is not None:
                k = int(self.rngs[b].integers(len(self.fixed))) if len(self.fixed) > 1 else 0
                pads, times = self.fixed[k]
            else:
                pads, times = draw_sheet(self.rngs[b], c.notes, c.first_time, c.spacing)
            self.sheet_pad[b], self.sheet_time[b] = pads, times
        self.note[idx] = 0
        self.note_result[idx] = 0
        self.lit_pad[idx] = -1
        for acc in (self._hits, self._timing_sum, self._wrong, self._early):
            acc[idx] = 0.0
        self._fell[idx] = False
        if self._planner is not None:
            self._planner.reset(idx)

    @property
    def time(self) -> np.ndarray:
        """(B,) episode time t = i dt, s."""
        return self.step_index * self.dt

    def current_note(self) -> tuple[np.ndarray, np.ndarray]:
        """(target pad index (B,), -1 when finished; t* (B,) s, +inf when finished)."""
        K = self.notes
        playing = self.note < K
        k = np.minimum(self.note, K - 1)
        rows = np.arange(self.batch)
        return (np.where(playing, self.sheet_pad[rows, k], -1),
                np.where(playing, self.sheet_time[rows, k], np.inf))

    def pad_hits(self, events: dict[str, np.ndarray]) -> np.ndarray:
        """(B,) index of the pad whose contact started this step, or -1; of two at once, the one
        whose centre is nearest the ball's (periodic distance)."""
        onset = np.stack([events[f"touch_{p.name}"] for p in self.pads], axis=1) > 0.0
        d = np.abs(self.sim.body_state[:, 0:1] - self.pad_x[None, :])
        d = np.minimum(d, self.width - d)
        d = np.where(onset, d, np.inf)
        return np.where(onset.any(axis=1), d.argmin(axis=1), -1)

    def task_step(self, events):
        target, t_star = self.current_note()
        t = self.time
        pad_hit = self.pad_hits(events)
        fell = events["touch_bottom"] > 0.0
        out = judge_notes(self.reward_weights, pad_hit, target, t - t_star, fell, self.notes - self.note,
                          self.config.t_ac)
        played = np.flatnonzero(out.hit | out.missed)
        self.note_result[played, self.note[played]] = np.where(out.hit[played], HIT, MISSED)
        lit = (pad_hit >= 0) & (target >= 0)
        self.lit_pad = np.where(lit, pad_hit, np.where(t < self._lit_until, self.lit_pad, -1))
        self.lit_hit = np.where(lit, out.hit, self.lit_hit)
        self._lit_until = np.where(lit, t + LIGHT_TIME, self._lit_until)
        self.note += out.hit | out.missed
        self._hits += out.hit
        self._timing_sum += np.where(out.hit, np.abs(out.time_error), 0.0)
        self._wrong += out.wrong
        self._early += out.early
        self._fell |= fell
        events.update({"note_hit": out.hit * 1.0, "note_missed": out.missed * 1.0, "wrong_pad": out.wrong * 1.0,
                       "fall": fell * 1.0})
        return out.terms, fell | (self.note >= self.notes)

    def episode_metrics(self, b: int) -> dict[str, float]:
        """return, steps; hit_share: notes hit in their window / K; timing_error: mean |t - t*|
        of those hits, s (absent without a hit); wrong_pads, early_hits: counts; fell: 0/1."""
        m = super().episode_metrics(b)
        m["hit_share"] = float(self._hits[b] / self.notes)
        if self._hits[b] > 0:
            m["timing_error"] = float(self._timing_sum[b] / self._hits[b])
        m["wrong_pads"] = float(self._wrong[b])
        m["early_hits"] = float(self._early[b])
        m["fell"] = float(self._fell[b])
        return m

    # ------------------------------------------------------------------------------------------
    # observation, drawing, baseline
    # ------------------------------------------------------------------------------------------
    def task_features(self, agent: int) -> np.ndarray:
        """(B, 8): one-hot of the target pad (7), then t* - t in s; zeros once finished."""
        target, t_star = self.current_note()
        out = np.zeros((self.batch, PADS + 1))
        playing = target >= 0
        out[np.flatnonzero(playing), target[playing]] = 1.0
        out[playing, PADS] = t_star[playing] - self.time[playing]
        return out

    def markers(self, b: int) -> dict[str, np.ndarray]:
        """The centre of the target pad's underside (1, 2), m; none once the sheet is finished."""
        target, _ = self.current_note()
        if target[b] < 0:
            return {"target_pad": np.zeros((0, 2))}
        return {"target_pad": np.array([[self.pad_x[target[b]], self.config.pad_y[0]]])}

    def lit_solids(self, b: int) -> dict[str, str]:
        """The pad hit in the last LIGHT_TIME s: "good" if it was the current note's in its
        window, else "bad" (a wrong pad, or the right one out of its window)."""
        k = self.lit_pad[b]
        if k < 0:
            return {}
        return {self.pads[k].name: "good" if self.lit_hit[b] else "bad"}

    def caption(self, b: int) -> list[tuple[str, str]]:
        """The sheet: each note's name, "good" if hit, "bad" if missed, "current" for the current one."""
        states = {HIT: "good", MISSED: "bad"}
        return [(NOTE_NAMES[pad], "current" if k == self.note[b] else states.get(int(self.note_result[b, k]), ""))
                for k, pad in enumerate(self.sheet_pad[b])]

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """The planner of ``fluidrl.scenes.scripted_music``: carry the ball on the jet under the
        target pad, then fire it up to arrive near t*."""
        from fluidrl.scenes.scripted_music import MusicPlanner

        if self._planner is None:
            self._planner = MusicPlanner(self)
        return self._planner.act()
