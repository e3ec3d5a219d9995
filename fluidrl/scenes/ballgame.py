"""The two-player ball games (paper Section 5.2, Fig. 8, Table 3): a guard-board splits the
5 m x 3 m domain in two halves, one jet per half, one network for both players (player 1 sees
the scene mirrored about x = W / 2, ``TwoPlayerScene``).

- :class:`WinWinScene` (cooperative, Eq. 6): two floor jets, each on its half of the floor,
  push the ball back and forth over a board of height W / 3. Both players are paid for each
  crossing of the board (``rewards.winwin_terms``) and both pay for each impact on the floor or
  the board; the ball touching the floor ends the episode (a fall). Metrics: ``crossings``
  before the fall, ``fell`` (0/1), ``return`` (the players' mean; ``return_left`` and
  ``return_right`` each player's).
- :class:`ZeroSumScene` (competitive, Eq. 7): the jets move up and down the side walls, the
  board is 2 W / 5 high and the ceiling reflects the ball's vertical velocity exactly. A player
  loses the point when the ball touches the floor, its own side wall or the board on its own side
  (the side of the ball's centre, x < W / 2 or not); the episode ends at the lost point.
  Metrics: ``rally`` (steps until the point, the paper's Fig. 15), ``winner`` (0 left, 1 right,
  -1 no point within N steps), ``won`` / ``lost`` / ``draw`` (the left player's result, 0/1),
  ``crossings``.

The scripted baselines (``scripted_action``) read the privileged state in the player's own
frame, so the same law plays both sides: the laws are written for the left player and player 1
is given the mirrored state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fluidrl.scenes.base import SceneConfig, TwoPlayerScene
from fluidrl.scenes.jets import JetEntry
from fluidrl.scenes.rewards import winwin_terms, zerosum_terms
from fluidrl.solver.config import _check
from fluidrl.solver.spec import Box


@dataclass
class BallGameConfig(SceneConfig):
    """What both ball games add to a scene: the guard-board and a serve from either side."""

    board_height: float = 5.0 / 3.0
    """HB, the guard-board's height above the floor, m (Table 3: W/3 win-win, 2W/5 zero-sum)."""
    board_thickness: float = 0.1
    """The guard-board's thickness, m (not in the paper: about 3 cells, so the solver resolves it)."""
    serve_both_sides: bool = True
    """Each player serves half of the episodes: an episode starts from the mirror image of the
    drawn initial state (``init_box`` and ``toss`` describe the left player's serve) when its seed
    is odd (serves alternate over seeded episodes), or with probability 1/2 when it has no seed."""
    toss: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    """[vx_lo, vx_hi, vy_lo, vy_hi]: the serve's initial velocity is uniform in this box, m/s, in
    the left server's frame (added to ``init_speed``'s); zeros drop the ball at rest."""

    def validate(self, width: float, height: float) -> None:
        super().validate(width, height)
        _check(len(self.jets) == 2, "scene.jets", "two jets (left player's, right player's)", len(self.jets))
        _check(0.0 < self.board_height < height, "scene.board_height", f"in (0, {height:g}) m", self.board_height)
        _check(0.0 < self.board_thickness < 0.5 * width, "scene.board_thickness", f"in (0, {0.5 * width:g}) m",
               self.board_thickness)
        t = self.toss
        _check(len(t) == 4 and t[0] <= t[1] and t[2] <= t[3], "scene.toss",
               "[vx_lo, vx_hi, vy_lo, vy_hi] with lo <= hi, m/s", t)


def _floor_jets() -> list[JetEntry]:
    return [JetEntry(side="bottom", track=[0.0, 2.3], start=1.25), JetEntry(side="bottom", track=[2.7, 5.0], start=3.75)]


def _wall_jets() -> list[JetEntry]:
    return [JetEntry(side="left", track=[0.0, 3.0], start=1.5), JetEntry(side="right", track=[0.0, 3.0], start=1.5)]


@dataclass
class WinWinConfig(BallGameConfig):
    kind: str = "winwin"
    jets: list[JetEntry] = field(default_factory=_floor_jets)

    def validate(self, width: float, height: float) -> None:
        super().validate(width, height)
        mid, half = 0.5 * width, 0.5 * self.board_thickness
        for k, jet in enumerate(self.jets):
            _check(jet.side == "bottom", f"scene.jets[{k}].side", "bottom (the win-win jets move on the floor)", jet.side)
        a, b = self.jets[0].track, self.jets[1].track
        _check(a[1] + self.jets[0].radius <= mid - half, "scene.jets[0].track",
               f"on the left of the board (b + radius <= {mid - half:g} m)", a)
        _check(b[0] - self.jets[1].radius >= mid + half, "scene.jets[1].track",
               f"on the right of the board (a - radius >= {mid + half:g} m)", b)


@dataclass
class ZeroSumConfig(BallGameConfig):
    kind: str = "zerosum"
    board_height: float = 2.0
    jets: list[JetEntry] = field(default_factory=_wall_jets)

    def validate(self, width: float, height: float) -> None:
        super().validate(width, height)
        for k, side in enumerate(("left", "right")):
            _check(self.jets[k].side == side, f"scene.jets[{k}].side", f"{side} (the zero-sum jets move on the side walls)",
                   self.jets[k].side)
        _check("top" in self.body.mirror_sides, "scene.body.mirror_sides",
               "to contain top (the ceiling reflects the vertical velocity, Section 5.2)", self.body.mirror_sides)


# ----------------------------------------------------------------------------------------------
# the scripted players' gains (privileged state; the reference a learned controller is measured against)
# ----------------------------------------------------------------------------------------------
@dataclass
class WinWinScript:
    """The left player's law, a feedback on the ball's velocity: while the ball is on its half
    the jet stays under it with its axis through the ball, leans so as to drive the ball's
    horizontal velocity to ``vx_target`` (towards the board), and fires while the ball is below a
    height ramp that rises towards the board (so the ball arrives there high enough to pass over);
    it waits off at ``home`` while the ball is on the other half."""

    vx_target: float = 0.7
    """m/s: the ball's horizontal velocity the jet drives it to, towards the board."""
    x_target: float = 3.5
    """m: ... or, by k_x, towards this point (whichever is slower)."""
    k_x: float = 1.0
    """1/s: vx* = min(vx_target, k_x (x_target - x))."""
    k_v: float = -0.2
    """rad per m/s of horizontal velocity error (measured: leaning with the error, the axis ahead
    of the ball by c_v, holds the ball; leaning against it does not)."""
    c_v: float = 0.15
    """m per m/s: the axis passes the ball this far ahead of it per m/s of horizontal velocity
    error (a ball off the axis is pushed away from it, so the axis leads the ball)."""
    offset_lim: float = 0.2
    """m: the axis passes the ball at most this far from its centre."""
    tilt_lim: float = 0.6
    """rad: the lean at most."""
    y_low: float = 1.3
    """m: the height ramp y*(x) starts at this over the far wall ..."""
    y_slope: float = 0.5
    """... and rises by this per metre towards the board."""
    k_vy: float = 0.3
    """s: fire while y* - y - k_vy v_y > 0."""
    x_near: float = 1.9
    """m: once the ball's centre is this close to the board (in x) ..."""
    tilt_near: float = 0.2
    """rad: ... the jet leans this far towards the board and fires, so the flow that rises
    along the board lifts the ball and tips it over."""
    offset_near: float = 0.0
    """m: ... with its axis this far behind the ball (on the side away from the board)."""
    lead: float = 0.05
    """s: aim at the ball's position this far ahead."""
    home: float = 1.2
    """m: where the jet waits while the ball is on the other half."""
    wn: float = 12.0
    zeta: float = 0.9
    """Natural frequency (rad/s) and damping ratio of the jet's position and tilt PD."""


@dataclass
class ZeroSumScript:
    """The left player's law: the wall jet follows the ball's height, tilted up, and fires while
    the ball is on its half, pushing it up and over the board; otherwise it waits, off, between
    ``home`` and the ball's height (``k_ready``)."""

    tilt: float = 0.3
    """rad: the jet prefers to point this far above the horizontal (a push up and towards the board)."""
    aim_offset: float = -0.1
    """m: the axis passes this far below the ball's centre (a push upwards)."""
    lead: float = 0.1
    """s: aim at the ball's position this far ahead."""
    reach: float = 2.4
    """m: fire while the ball's centre is at most this far from the jet's wall (on its own half)."""
    home: float = 1.2
    """m: the height the jet waits at."""
    wn: float = 12.0
    zeta: float = 0.9
    y_lift: float = 0.0
    """m: below this height the ball is lifted rather than pushed over: the jet prefers the steeper
    ``tilt_lift`` and aims ``lift_offset`` below the ball's centre (0: no lift phase)."""
    tilt_lift: float = 0.8
    lift_offset: float = -0.2
    vy_fire: float = 100.0
    """m/s: fire only while the ball rises slower than this (a rising ball needs no push)."""
    k_ready: float = 0.0
    """While the ball is on the other half the jet waits at ``home + k_ready (y - home)``, following
    the ball's height so that it is under a returned ball sooner (0: it waits at ``home``)."""


# the water win-win game's gains: the best of a random search (30 draws over the gains and jet speeds
# 10-13 m/s, seeds 100-109, 80 x 48) for the inflow jet, at 13 m/s
WATER_WINWIN = WinWinScript(vx_target=0.478, y_low=1.419, y_slope=0.59, k_vy=0.343, x_near=1.617, tilt_near=0.172,
                            k_v=-0.126, c_v=0.047)

# the water zero-sum game's: a random search (50 draws over the gains and jet speeds 8-13 m/s, then
# 60 with the lift phase over 9-13 m/s, seeds 100-109) and a local one around its best (40 draws,
# seeds 200-209), at 13 m/s, for the inflow jet and the tossed serve; then 80 draws perturbing half
# of those gains by a factor e^N(0, 0.25) each, with k_ready uniform in [0, 1.3] (seeds 100-109), the
# best 8 re-measured on seeds 200-219 and the best of those kept
WATER_ZEROSUM = ZeroSumScript(tilt=0.109, aim_offset=-0.162, lead=0.019, reach=2.873, home=0.673, wn=13.043,
                              y_lift=1.032, tilt_lift=0.463, lift_offset=-0.257, vy_fire=2.824, k_ready=0.353)

SCRIPTS = {("winwin", "smoke"): WinWinScript(), ("winwin", "liquid"): WATER_WINWIN,
           ("zerosum", "smoke"): ZeroSumScript(), ("zerosum", "liquid"): WATER_ZEROSUM}


def _pd(target, pos, rate, wn, zeta, limit, target_rate=0.0):
    """A PD acceleration towards ``target`` scaled to the action range [-1, 1] by ``limit``."""
    acc = wn * wn * (target - pos) + 2.0 * zeta * wn * (target_rate - rate)
    return np.clip(acc / limit, -1.0, 1.0)


class BallGameScene(TwoPlayerScene, abstract=True):
    """What both games share: the board, the side of the ball, crossings, serving from either side."""

    def __init__(self, config: BallGameConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.mid = 0.5 * self.width
        self._prev_x = self.sim.body_state[:, 0].copy()
        self.crossings = np.zeros(batch, dtype=np.int64)
        self.server = np.zeros(batch, dtype=np.int64)
        """(B,) who served the episode: 0 left, 1 right."""
        self._serve_parity = np.full(batch, -1, dtype=np.int64)
        self.script = SCRIPTS[(config.kind, config.fluid)]

    @classmethod
    def obstacles(cls, config: BallGameConfig, width: float) -> list:
        half = 0.5 * config.board_thickness
        return [Box(0.5 * width - half, 0.0, 0.5 * width + half, config.board_height, name="board")]

    def reset(self, members=None, seeds=None) -> None:
        idx = np.arange(self.batch) if members is None else np.atleast_1d(np.asarray(members, dtype=np.int64))
        given = [None] * len(idx) if seeds is None else list(seeds)
        # the serving side of a seeded episode is its seed's parity, so seeds 0..n-1 alternate
        self._serve_parity[idx] = [-1 if sd is None else int(sd) % 2 for sd in given]
        super().reset(members, seeds)

    def reset_task(self, idx: np.ndarray) -> None:
        c = self.config
        vx0, vx1, vy0, vy1 = c.toss
        tossing = any(v != 0.0 for v in c.toss)
        for b in idx:
            st = self.sim.body_state[b].copy()
            if tossing:
                rng = self.rngs[b]
                st[3] += rng.uniform(vx0, vx1)
                st[4] += rng.uniform(vy0, vy1)
            parity = self._serve_parity[b]
            right = c.serve_both_sides and (parity == 1 if parity >= 0 else self.rngs[b].random() < 0.5)
            if right:
                st[0], st[2], st[3], st[5] = self.width - st[0], -st[2], -st[3], -st[5]
            self.server[b] = int(right)
            if tossing or right:
                # reset again from the new state: the solver's books depend on the body's place
                self.sim.reset_members([b], body_state=st[None])
        self._prev_x[idx] = self.sim.body_state[idx, 0]
        self.crossings[idx] = 0

    def _crossed(self) -> np.ndarray:
        """(B,) the ball's centre crossed x = W/2 this step (either way), above the board."""
        x, y = self.sim.body_state[:, 0], self.sim.body_state[:, 1]
        crossed = ((self._prev_x - self.mid) * (x - self.mid) < 0.0) & (y > self.config.board_height)
        self._prev_x = x.copy()
        self.crossings += crossed
        return crossed

    def own_track(self, agent: int) -> tuple[float, float]:
        """[a, b] of the player's own jet in its own frame, m."""
        a, b = self.config.jets[agent].track
        if agent == 1 and self._along_sign(1) < 0:
            return self.width - b, self.width - a
        return a, b

    def episode_metrics(self, b: int) -> dict[str, float]:
        m = super().episode_metrics(b)
        m["return_left"], m["return_right"] = (float(r) for r in self.episode_return[b])
        m["crossings"] = float(self.crossings[b])
        m["server"] = float(self.server[b])
        return m

    def markers(self, b: int) -> dict[str, np.ndarray]:
        return {}


class WinWinScene(BallGameScene):
    """The cooperative game, Eq. 6 (see the module docstring)."""

    reward_kind = "winwin"
    task_metric = "crossings"
    """Times the ball crossed the board in an episode."""
    lower_is_better = False
    binary_metrics = ("server", "fell")

    def __init__(self, config: WinWinConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.fell = np.zeros(batch, dtype=bool)
        self._phi = np.zeros(batch)
        """(B,) the shaping potential of the last step (``WinWinReward.w_shape``), m."""

    def potential(self) -> np.ndarray:
        """(B,) -(distance of the ball's centre to the crossing point above the board's top: x = W/2,
        y = board height + the body's bounding radius), m; 0 when the ball passes over the board."""
        x, y = self.sim.body_state[:, 0], self.sim.body_state[:, 1]
        top = self.config.board_height + self.config.body.bounding_radius
        return -np.hypot(x - self.mid, np.maximum(top - y, 0.0))

    def reset_task(self, idx: np.ndarray) -> None:
        super().reset_task(idx)
        self.fell[idx] = False
        self._phi[idx] = self.potential()[idx]

    def task_step(self, events):
        crossed = self._crossed()
        floor, board = events["touch_bottom"] > 0, events["touch_board"] > 0
        events["crossed"] = crossed.astype(np.float64)
        phi = self.potential()
        approach, self._phi = phi - self._phi, phi
        terms = winwin_terms(self.reward_weights, crossed.astype(np.float64), self.sim.body_state[:, 3],
                             (floor | (board & (self.reward_weights.hit != "floor"))).astype(np.float64), self.jet_on,
                             approach)
        self.fell |= floor
        return terms, floor

    def episode_metrics(self, b: int) -> dict[str, float]:
        m = super().episode_metrics(b)
        m["fell"] = float(self.fell[b])
        return m

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """(B, 3) in the player's own frame: see :class:`WinWinScript`."""
        p, lim = self.script, self.limits
        st, jet = self.own_frame(agent)
        x, y = st[:, 0] + p.lead * st[:, 3], np.maximum(st[:, 1] + p.lead * st[:, 4], 0.0)
        vx, vy = st[:, 3], st[:, 4]
        mine = st[:, 0] < self.mid
        # a floor jet of tilt beta (> 0 leans to -x, pushing the ball to -x) has its axis at
        # x_j - h tan(beta) at height h
        vx_star = np.minimum(p.vx_target, p.k_x * (p.x_target - x))
        tilt = np.clip(p.k_v * (vx - vx_star), -p.tilt_lim, p.tilt_lim)
        offset = np.clip(p.c_v * (vx - vx_star), -p.offset_lim, p.offset_lim)
        near = x > p.x_near
        tilt = np.where(near, -p.tilt_near, tilt)
        offset = np.where(near, -p.offset_near, offset)
        xj = np.clip(x + offset + y * np.tan(tilt), *self.own_track(agent))
        xj = np.where(mine, xj, p.home)
        tilt = np.where(mine, tilt, 0.0)
        fire = (p.y_low + p.y_slope * x - y - p.k_vy * vy > 0.0) | near
        out = np.empty((self.batch, 3))
        out[:, 0] = _pd(xj, jet[:, 0], jet[:, 1], p.wn, p.zeta, lim.accel_max[agent], np.where(mine, vx, 0.0))
        out[:, 1] = _pd(tilt, jet[:, 2], jet[:, 3], p.wn, p.zeta, lim.tilt_accel_max[agent])
        out[:, 2] = np.where(mine & fire, 1.0, -1.0)
        return out


class ZeroSumScene(BallGameScene):
    """The competitive game, Eq. 7 (see the module docstring)."""

    reward_kind = "zerosum"
    task_metric = "steps"
    """The rally's length in steps."""
    lower_is_better = False
    binary_metrics = ("server", "won", "lost", "draw", "server_won")

    def __init__(self, config: ZeroSumConfig, reward, solver, batch: int = 1):
        super().__init__(config, reward, solver, batch)
        self.winner = np.full(batch, -1, dtype=np.int64)

    def reset_task(self, idx: np.ndarray) -> None:
        super().reset_task(idx)
        self.winner[idx] = -1

    def loser(self, events: dict[str, np.ndarray]) -> np.ndarray:
        """(B,) who lost the point this step: 0 left, 1 right, -1 nobody. A side wall is its
        player's own; the floor and the board belong to the side of the ball's centre."""
        left_side = self.sim.body_state[:, 0] < self.mid
        own_side = np.where(left_side, 0, 1)
        out = np.full(self.batch, -1, dtype=np.int64)
        shared = (events["touch_bottom"] > 0) | (events["touch_board"] > 0)
        out[shared] = own_side[shared]
        out[events["touch_left"] > 0] = 0
        out[events["touch_right"] > 0] = 1
        return out

    def task_step(self, events):
        crossed = self._crossed()
        events["crossed"] = crossed.astype(np.float64)
        loser = self.loser(events)
        done = loser >= 0
        self.winner[done] = 1 - loser[done]
        return zerosum_terms(loser), done

    def episode_metrics(self, b: int) -> dict[str, float]:
        m = super().episode_metrics(b)
        m["rally"] = m["steps"]
        m["winner"] = float(self.winner[b])
        m["won"] = float(self.winner[b] == 0)
        m["lost"] = float(self.winner[b] == 1)
        m["draw"] = float(self.winner[b] == -1)
        m["server_won"] = float(self.winner[b] == self.server[b])
        return m

    def scripted_action(self, agent: int = 0) -> np.ndarray:
        """(B, 3) in the player's own frame: see :class:`ZeroSumScript`."""
        p, lim = self.script, self.limits
        st, jet = self.own_frame(agent)
        x, y, vy = st[:, 0] + p.lead * st[:, 3], st[:, 1] + p.lead * st[:, 4], st[:, 4]
        mine = x < self.mid
        # a left-wall jet of tilt beta (> 0 points up) has its axis at y_j + d tan(beta) at distance d:
        # the jet goes to where its preferred tilt would pass the ball, and points at the ball from
        # where it is (so it pushes while it travels)
        lift = y < p.y_lift
        prefer = np.where(lift, p.tilt_lift, p.tilt)
        offset = np.where(lift, p.lift_offset, p.aim_offset)
        target = np.where(mine, y - np.maximum(x, 0.0) * np.tan(prefer), p.home + p.k_ready * (y - p.home))
        target = np.clip(target, *self.own_track(agent))
        tilt = np.clip(np.arctan2(y + offset - jet[:, 0], np.maximum(x, 0.1)), -1.0, 1.0)
        tilt = np.where(mine, tilt, 0.0)
        out = np.empty((self.batch, 3))
        out[:, 0] = _pd(target, jet[:, 0], jet[:, 1], p.wn, p.zeta, lim.accel_max[agent], np.where(mine, vy, 0.0))
        out[:, 1] = _pd(tilt, jet[:, 2], jet[:, 3], p.wn, p.zeta, lim.tilt_accel_max[agent])
        out[:, 2] = np.where(mine & (st[:, 0] < p.reach) & (vy < p.vy_fire), 1.0, -1.0)
        return out
