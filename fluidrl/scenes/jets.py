"""Jet kinematics F_I of the paper's Section 5.1: how an action moves a jet along its track.

The jet state I of one jet is (position along its side s, its rate s_dot, tilt beta, its rate
beta_dot); the action is (track acceleration, tilt acceleration, on/off), each in [-1, 1] as the
policy emits it and scaled here to the configured limits.

Integration: semi-implicit (symplectic) Euler, s_dot' = s_dot + s_ddot dt, s' = s + s_dot' dt,
which is the paper's s + s_dot dt + s_ddot dt^2 written out (the same expression, not the
Taylor form with dt^2 / 2). The position is clamped to the track and the tilt to
[-beta_max, beta_max]; at a bound the rate that points out of the range is zeroed, so pushing
against a stop does not wind up a velocity that would hold the jet there afterwards. A jet whose
track spans a whole periodic side (the music scene's floor, periodic in x) wraps instead: the
paper's F_1 clamps the position, but on the side of a cylinder the seam is no stop, and a clamped
jet could not follow the ball across it (not in the paper).

delta_jet (on/off) is the third action output thresholded at 0: on when > 0. A Gaussian policy
thus keeps a continuous action space, and its mean sets the probability of firing.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

import numpy as np

from fluidrl.solver.config import _check
from fluidrl.solver.spec import JetSpec


@dataclass
class JetTrack:
    """One controlled jet: its spout (``JetSpec``'s fields) and the track it moves on.

    Angles are degrees here, as in ``conf/scene/*.yaml``; :meth:`spec` and the arrays of
    :class:`JetState` use radians.
    """

    side: str = "bottom"
    """Domain side carrying the jet (bottom: moves in x; left/right: moves in y)."""
    track: list[float] = field(default_factory=lambda: [0.0, 5.0])
    """[a_jet, b_jet]: range of the position along the side, m (paper Table 2: [0, W])."""
    start: float = 2.5
    """Initial position along the side, m."""
    tilt_max: float = 60.0
    """beta_max, degrees (paper Table 2: 60)."""
    accel_max: float = 20.0
    """|s_ddot| at action +-1, m/s^2."""
    tilt_accel_max: float = 1200.0
    """|beta_ddot| at action +-1, degrees/s^2."""
    radius: float = 0.12
    """Spout radius r_jet, m (paper Table 2: 0.12)."""
    speed: float = 5.0
    """Jet speed when on, m/s."""
    model: str = "force"
    """force (the wind template f(I) of Fig. 4) or inflow; see ``fluidrl.solver.spec.JetSpec``."""
    source_depth: float = 0.24
    force_tau: float = 0.02
    emit_density: float = 1.0

    def validate(self, key: str, along: float) -> None:
        """``along``: the side's length (W for bottom/top, H for left/right), m."""
        # the spout's rules (its side among them, which ``along`` depends on) first, then the track's
        self.spec().validate(key)
        _check(len(self.track) == 2 and 0.0 <= self.track[0] < self.track[1] <= along, f"{key}.track",
               f"[a, b] with 0 <= a < b <= {along:g} m", self.track)
        _check(self.track[0] <= self.start <= self.track[1], f"{key}.start", f"in the track {self.track} m", self.start)
        _check(0.0 <= self.tilt_max < 90.0, f"{key}.tilt_max", "in [0, 90) degrees", self.tilt_max)
        _check(self.accel_max > 0.0, f"{key}.accel_max", "> 0 m/s^2", self.accel_max)
        _check(self.tilt_accel_max > 0.0, f"{key}.tilt_accel_max", "> 0 degrees/s^2", self.tilt_accel_max)

    def spec(self) -> JetSpec:
        """The solver's view of the spout."""
        return JetSpec(side=self.side, radius=self.radius, speed=self.speed, model=self.model,
                       source_depth=self.source_depth, force_tau=self.force_tau, emit_density=self.emit_density)


_HINTS = typing.get_type_hints(JetTrack)
# generated, so that a field added to JetTrack is a field of an entry without a second list of them
JetEntry = dataclasses.make_dataclass(
    "JetEntry", [(f.name, typing.Optional[_HINTS[f.name]], None) for f in dataclasses.fields(JetTrack)])
JetEntry.__module__ = __name__
JetEntry.__doc__ = """One entry of a scene's ``jets``: :class:`JetTrack`'s fields, each None (unset) by default.

A scene states what its jets share once (``scene.jet_defaults``, a :class:`JetTrack`) and in each
entry only what differs; :func:`resolve_jets` completes the entries."""


def resolve_jets(defaults: JetTrack, entries: list) -> tuple[list[JetTrack], list[frozenset[str]]]:
    """Complete jet entries from the scene's shared jet values.

    Args:
        defaults: ``scene.jet_defaults``: the value of every field an entry leaves unset.
        entries: :class:`JetEntry` (its None fields taken from ``defaults``) or complete
            :class:`JetTrack` (kept as they are), one per jet.

    Returns:
        (the jets, and per jet the names of the fields it took from ``defaults``).
    """
    jets, inherited = [], []
    for entry in entries:
        if isinstance(entry, JetTrack):
            jets.append(entry)
            inherited.append(frozenset())
            continue
        own = {k: v for k, v in dataclasses.asdict(entry).items() if v is not None}
        jets.append(JetTrack(**{**dataclasses.asdict(defaults), **own}))
        inherited.append(frozenset(f.name for f in dataclasses.fields(JetTrack)) - own.keys())
    return jets, inherited


@dataclass
class JetLimits:
    """The tracks of J jets as arrays (J,), SI and radians: what :func:`advance_jets` needs."""

    lo: np.ndarray
    hi: np.ndarray
    tilt_max: np.ndarray
    accel_max: np.ndarray
    tilt_accel_max: np.ndarray
    wrap: np.ndarray
    """(J,) bool: the track spans a periodic side, and the position wraps at its ends."""

    @classmethod
    def of(cls, tracks: list[JetTrack], periodic_length: dict[str, float] | None = None) -> JetLimits:
        """``periodic_length``: side -> its length, m, for the sides whose own axis is periodic
        (bottom/top with periodic x); a track spanning such a side wraps."""
        per = periodic_length or {}
        wrap = [t.side in per and t.track[0] == 0.0 and t.track[1] == per[t.side] for t in tracks]
        return cls(lo=np.array([t.track[0] for t in tracks], dtype=np.float64),
                   hi=np.array([t.track[1] for t in tracks], dtype=np.float64),
                   tilt_max=np.radians([t.tilt_max for t in tracks]).astype(np.float64),
                   accel_max=np.array([t.accel_max for t in tracks], dtype=np.float64),
                   tilt_accel_max=np.radians([t.tilt_accel_max for t in tracks]).astype(np.float64),
                   wrap=np.array(wrap, dtype=bool))


def advance_jets(state: np.ndarray, action: np.ndarray, limits: JetLimits, dt: float) -> np.ndarray:
    """F_I: the jet states one step on.

    Args:
        state: (B, J, 4) position s (m), rate (m/s), tilt beta (rad), tilt rate (rad/s).
        action: (B, J, 3) track acceleration, tilt acceleration, on/off, each in [-1, 1]
            (accelerations are clipped to it, then scaled by the limits).
        limits: the jets' tracks.
        dt: the time step, s.

    Returns:
        (new state (B, J, 4), on (B, J) as 0.0/1.0).
    """
    a = np.clip(action[..., 0], -1.0, 1.0) * limits.accel_max
    b = np.clip(action[..., 1], -1.0, 1.0) * limits.tilt_accel_max
    out = np.empty_like(state)
    for k, (acc, lo, hi, col) in enumerate(((a, limits.lo, limits.hi, 0), (b, -limits.tilt_max, limits.tilt_max, 2))):
        rate = state[..., col + 1] + acc * dt
        raw = state[..., col] + rate * dt
        below, above = raw <= lo, raw >= hi
        stop = (below & (rate < 0.0)) | (above & (rate > 0.0))
        pos = np.clip(raw, lo, hi)
        if col == 0 and limits.wrap.any():
            pos = np.where(limits.wrap, lo + np.mod(raw - lo, hi - lo), pos)
            stop &= ~limits.wrap
        out[..., col] = pos
        # the rate into a stop is dropped; a rate away from it is kept
        out[..., col + 1] = np.where(stop, 0.0, rate)
    on = (action[..., 2] > 0.0).astype(np.float64)
    return out, on
