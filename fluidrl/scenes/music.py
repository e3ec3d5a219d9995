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

from dataclasses import dataclass, field, replace

import numpy as np

from fluidrl.scenes.base import Scene, SceneConfig
from fluidrl.scenes.rewards import music_terms
from fluidrl.solver.config import _check
from fluidrl.solver.spec import Box, FlowSpec

PADS = 7
"""Pads on the ceiling, one per note Do Re Mi Fa Sol La Ti (Section 5.3)."""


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

    def latest_close(self) -> float:
        """The latest time the last note's window can close, s."""
        return self.first_time[1] + (self.notes - 1) * self.spacing[1] + self.t_ac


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
        _check(config.latest_close() <= config.steps * solver.dt, "scene.notes",
               f"a sheet whose last window closes within the episode ({config.steps} steps of {solver.dt:g} s); "
               "fewer notes, or earlier first_time / shorter spacing: latest t* + t_ac", config.latest_close())
        return super().solver_spec(config, solver)

    @classmethod
    def evaluation_configs(cls, config: MusicConfig) -> dict:
        """Trained on its fixed sheets (common random numbers), music is scored on fresh ones, and
        on the fixed ones under ``sheet_``."""
        if not config.fixed_sheet:
            return {"": config}
        return {"": replace(config, fixed_sheet=False), "sheet_": config}

    def __init__(self, config: MusicConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.pads = self.flow.obstacles
        self.pad_x = np.array([0.5 * (p.x0 + p.x1) for p in self.pads])
        """(7,) pad centres, m."""
        self._pad_cols = np.array([self.targets.index(p.name) for p in self.pads])
        self._floor_col = self.targets.index("bottom")
        K = config.notes
        self.sheet_pad = np.zeros((batch, K), dtype=np.int64)
        """(B, K) each note's pad index 0..6 (pad id l* = index + 1)."""
        self.sheet_time = np.zeros((batch, K))
        """(B, K) each note's target time t*, s."""
        self.note = np.zeros(batch, dtype=np.int64)
        """(B,) index of the current note (K once the sheet is finished)."""
        rng = np.random.default_rng(config.sheet_seed)
        self.fixed = [draw_sheet(rng, K, config.first_time, config.spacing)
                      for _ in range(config.sheets)] if config.fixed_sheet else None
        """The fixed sheets (pads (K,), times (K,)), or None: each episode draws its own."""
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
        K = self.config.notes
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
        out = judge_notes(self.reward_weights, pad_hit, target, t - t_star, fell, self.config.notes - self.note,
                          self.config.t_ac)
        self.note += out.hit | out.missed
        self._hits += out.hit
        self._timing_sum += np.where(out.hit, np.abs(out.time_error), 0.0)
        self._wrong += out.wrong
        self._early += out.early
        self._fell |= fell
        events.update({"note_hit": out.hit * 1.0, "note_missed": out.missed * 1.0, "wrong_pad": out.wrong * 1.0,
                       "fall": fell * 1.0})
        return out.terms, fell | (self.note >= self.config.notes)

    def episode_metrics(self, b: int) -> dict[str, float]:
        """return, steps; hit_share: notes hit in their window / K; timing_error: mean |t - t*|
        of those hits, s (absent without a hit); wrong_pads, early_hits: counts; fell: 0/1."""
        m = super().episode_metrics(b)
        m["hit_share"] = float(self._hits[b] / self.config.notes)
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

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """The planner of ``fluidrl.scenes.scripted_music``: carry the ball on the jet under the
        target pad, then fire it up to arrive near t*."""
        from fluidrl.scenes.scripted_music import MusicPlanner

        if self._planner is None:
            self._planner = MusicPlanner(self)
        return self._planner.act()
