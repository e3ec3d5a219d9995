"""The scripted music player: a privileged-state planner for ``fluidrl.scenes.music``.

It reads the ball, the jet and the sheet directly (the reference a learned controller is measured against)
and plays each note in three phases, per batch member:

- carry: hold the ball at ``hold_height`` on the jet (fire while a height-and-speed law says
  the ball is low) and push it under the target pad by tilting the jet towards it;
- launch: from ``rise_time`` s before t*, once the ball is under the pad, fire without a break
  (still steering in x), so the ball rises to the pad and arrives near t*;
- recover: after the ball touches a pad (or when the note it was launched for is over), the jet
  stays off until the ball has left the pad and falls, then carrying resumes (the carry law
  fires at once on a fast fall, braking it).

Distances in x are periodic (the domain is the side of a cylinder): the planner carries the
ball to the target pad the short way round, across the seam where that is shorter, and the jet
follows it there (its track wraps, ``fluidrl.scenes.jets``).

Steering in x (measured in this scene, 18 m/s jet): a jet column hitting the ball off its
centre pushes it away from the column, |dv_x| ~ G |offset| per bounce with G ~ 13 1/s for
offsets under 0.1 m, so a ball centred on the column is unstable and the offset is the control.
The liquid at the ball's height left the spout ~h / U earlier, so the spout aims ``lead`` s ahead
of the ball. At the start of each firing pulse the planner picks the offset that takes the
ball's x velocity a share ``alpha`` of the way to v_x* = clip(-k_p e_x, +-v_max) (e_x: ball x
minus the pad's), keeps it through the pulse, and the spout follows ball + offset with a PD law.
The jet stays upright (tilt 0): a tilted column misses a ball that moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CARRY, LAUNCH, RECOVER = 0, 1, 2


@dataclass
class MusicGains:
    """The planner's constants (tuned on a random search over single carries and seeds 0-19 of
    ``conf/scene/music.yaml`` with pads at 2.8 m, then re-tuned by hand on seeds 0-7 for the
    lower pads, 3 s note spacing and 80 m/s^2 spout; rise_time, k_p, v_max, wn_x, rescue_height)."""

    hold_height: float = 1.19
    """Ball height held while carrying, m."""
    rise_time: float = 0.6
    """Launch this long before t*, s (the measured rise from the hold height to the pads)."""
    launch_tolerance: float = 0.2
    """Launch only with the ball this close to the pad's x, m ..."""
    launch_speed: float = 0.8
    """... and slower than this in x, m/s (else carry on: a late hit in the window still pays)."""
    k_y: float = 1.25
    """Carry firing law: fire when k_y (y_hold - y) - k_vy v_y > 0 (1/s, m and m/s)."""
    k_vy: float = 0.45
    k_p: float = 1.5
    """v_x* = clip(-k_p e_x, +-v_max): 1/s, m/s."""
    v_max: float = 2.5
    alpha: float = 0.97
    """Share of the x velocity error one bounce removes."""
    push_gain: float = 13.0
    """G: |dv_x| per m of offset per bounce, 1/s (measured)."""
    offset_max: float = 0.1
    """|offset| of the spout from the ball, m."""
    lead: float = 1.45
    """The spout aims at the ball's x this far ahead: lead y / U s, a multiple of the liquid's
    rise time to the ball's height y at the jet speed U (0.096 s at the hold height)."""
    launch_gain: float = 0.03
    """During a launch (one long pulse) the offset follows the x velocity error every step,
    m per m/s."""
    wn_x: float = 30.0
    """Jet position PD: natural frequency rad/s, damping ratio."""
    zeta_x: float = 0.9
    rescue_height: float = 0.95
    """Below this ball height, m, the planner stops steering (offset 0): a column far off the
    ball's centre only pushes it sideways, and a low ball needs all of the lift."""


class MusicPlanner:
    """The planner's per-member phase over a :class:`~fluidrl.scenes.music.MusicScene`."""

    def __init__(self, scene, gains: MusicGains | None = None):
        self.scene = scene
        self.gains = gains or MusicGains()
        B = scene.batch
        self.phase = np.full(B, CARRY, dtype=np.int64)
        self.launched_note = np.full(B, -1, dtype=np.int64)
        self.offset = np.zeros(B)
        self.was_firing = np.zeros(B, dtype=bool)
        jet = scene.config.jets[0]
        self.accel_max = jet.accel_max
        self.jet_speed = jet.speed
        self.track = jet.track
        self.wrap = bool(scene.limits.wrap[0])
        self.width = scene.width

    def _periodic(self, d: np.ndarray) -> np.ndarray:
        """A difference in x as the shortest signed distance on the periodic domain (plain if the track is clamped)."""
        if not self.wrap:
            return d
        return np.mod(d + 0.5 * self.width, self.width) - 0.5 * self.width

    def reset(self, idx) -> None:
        self.phase[idx] = CARRY
        self.launched_note[idx] = -1
        self.offset[idx] = 0.0
        self.was_firing[idx] = False

    def act(self) -> np.ndarray:
        """(B, 3) action of the scripted player."""
        sc, g = self.scene, self.gains
        st = sc.sim.body_state
        x, y, vx, vy = st[:, 0], st[:, 1], st[:, 3], st[:, 4]
        target, t_star = sc.current_note()
        t = sc.time
        playing = target >= 0
        goal_x = np.where(playing, sc.pad_x[np.maximum(target, 0)], 0.5 * sc.width)
        touched_pad = sc.sim.contact_touched[:, sc._pad_cols].any(axis=1)

        e_x = self._periodic(x - goal_x)
        # phase changes
        aligned = (np.abs(e_x) < g.launch_tolerance) & (np.abs(vx) < g.launch_speed)
        start = (self.phase == CARRY) & playing & (t >= t_star - g.rise_time) & aligned
        self.phase[start] = LAUNCH
        self.launched_note[start] = sc.note[start]
        over = (self.phase == LAUNCH) & (touched_pad | (sc.note != self.launched_note))
        self.phase[over] = RECOVER
        back = (self.phase == RECOVER) & (vy < 0.0) & ~touched_pad
        self.phase[back] = CARRY

        # fire: the carry law, always during a launch, never while recovering
        hover = g.k_y * (g.hold_height - y) - g.k_vy * vy > 0.0
        fire = np.where(self.phase == LAUNCH, True, np.where(self.phase == RECOVER, False, hover))

        # steer in x; a new offset at each pulse's start
        choose = (fire & ~self.was_firing) | ~fire
        vx_star = np.clip(-g.k_p * e_x, -g.v_max, g.v_max)
        pulse = g.alpha * (vx - vx_star) / g.push_gain
        launch = g.launch_gain * (vx - vx_star)
        self.offset = np.clip(np.where(self.phase == LAUNCH, launch, np.where(choose, pulse, self.offset)),
                              -g.offset_max, g.offset_max)
        self.offset = np.where(y < g.rescue_height, 0.0, self.offset)
        self.was_firing = fire
        # the column meets the ball where it is during a launch, near the hold height otherwise
        meet = np.where(self.phase == LAUNCH, np.maximum(y, 0.0), np.minimum(np.maximum(y, 0.0), g.hold_height))
        lead = g.lead * meet / self.jet_speed
        xj_d = x + lead * vx + self.offset
        js = sc.jet_state[:, 0]
        if self.wrap:
            err = self._periodic(xj_d - js[:, 0])
        else:
            err = np.clip(xj_d, *self.track) - js[:, 0]
        acc = g.wn_x**2 * err + 2.0 * g.zeta_x * g.wn_x * (vx - js[:, 1])
        out = np.empty((sc.batch, 3))
        out[:, 0] = np.clip(acc / self.accel_max, -1.0, 1.0)
        # hold the tilt at 0: brake any tilt rate (the jet starts upright)
        out[:, 1] = np.clip(-js[:, 3] / (self.scene.dt * np.radians(sc.config.jets[0].tilt_accel_max)) - js[:, 2], -1.0, 1.0)
        out[:, 2] = np.where(fire, 1.0, -1.0)
        return out
