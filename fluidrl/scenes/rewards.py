"""The paper's reward functions (Eqs. 5-8) as pure functions of the state, one term per entry.

Each function takes arrays over a batch of B simulations and returns a dict of terms, each (B,)
(or (B, 2) for the two players of a ball game), whose sum is the reward. The weights are dataclasses
mapped one-to-one onto ``conf/reward/*.yaml`` (paper Tables 2-4 as defaults). Where the paper's
text can be read more than one way, the reading chosen is argued in the function's docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fluidrl.solver.config import _check


@dataclass
class BalanceReward:
    """Eq. 5 and the cross's spin term (paper Table 2)."""

    kind: str = "balance"
    w_c: float = 10.0
    w_v: float = 2.0
    w_e: float = 1.0
    w_theta_dot: float = 5.0
    """Weight of the spin term; used only when the body is a cross."""
    def validate(self) -> None:
        for k in ("w_c", "w_v", "w_e", "w_theta_dot"):
            _check(np.isfinite(getattr(self, k)), f"reward.{k}", "a finite number", getattr(self, k))


WINWIN_SIDE_TERMS = ("crossing", "every_step")
WINWIN_HITS = ("floor_and_board", "floor")


@dataclass
class WinWinReward:
    """Eq. 6 (paper Table 3, win-win)."""

    kind: str = "winwin"
    w_side: float = 5.0
    w_hit: float = -1.0
    w_e: float = 0.05
    side: str = "crossing"
    """How the first term is paid (``winwin_terms``): ``crossing``, on the step the ball crosses the
    board, w_side (1 - exp(-|v_x|)); ``every_step``, Eq. 6 as printed, w_side exp(|v_x|) on every step."""
    hit: str = "floor_and_board"
    """What delta_hit counts: ``floor_and_board`` (Eq. 6: "hits the ground or the guard-board"), or
    ``floor`` (a training option: a touch of the board is free)."""

    w_shape: float = 0.0
    """Not in the paper (a training option): potential-based shaping (Ng, Harada & Russell 1999),
    w_shape (phi(s') - phi(s)) with phi = -(the ball centre's distance to the point above the
    board's top where a crossing passes), m; an episode's shaping sums to phi(end) - phi(start)."""

    def validate(self) -> None:
        _check(self.w_side >= 0.0, "reward.w_side", ">= 0 (it rewards a crossing)", self.w_side)
        _check(self.w_shape >= 0.0, "reward.w_shape", ">= 0 (a weight on the approach to the board's top)", self.w_shape)
        _check(self.w_hit <= 0.0, "reward.w_hit", "<= 0 (it penalises a fall or a board hit)", self.w_hit)
        _check(self.side in WINWIN_SIDE_TERMS, "reward.side", f"one of {WINWIN_SIDE_TERMS}", self.side)
        _check(self.hit in WINWIN_HITS, "reward.hit", f"one of {WINWIN_HITS}", self.hit)


@dataclass
class ZeroSumReward:
    """Eq. 7: +1 to the winner, -1 to the loser; nothing to weigh (the sum is always zero)."""

    kind: str = "zerosum"

    def validate(self) -> None:
        pass


@dataclass
class MusicReward:
    """Eq. 8 (paper Table 4)."""

    kind: str = "music"
    w_fall: float = -10.0
    w_err: float = -1.0
    w_hit: float = 3.0
    w_t: float = 1.0

    def validate(self) -> None:
        _check(self.w_fall <= 0.0, "reward.w_fall", "<= 0 (a fall or a miss is penalised)", self.w_fall)
        _check(self.w_err <= 0.0, "reward.w_err", "<= 0 (a wrong pad is penalised)", self.w_err)
        _check(self.w_hit > 0.0, "reward.w_hit", "> 0", self.w_hit)
        _check(self.w_t >= 0.0, "reward.w_t", ">= 0", self.w_t)


@dataclass
class ShallowWaterReward:
    """Eq. 9 (Section 5.4): r = delta_cross / (|x - x*| + offset)."""

    kind: str = "shallow_water"
    offset: float = 0.1
    """The 0.1 m of Eq. 9: bounds the reward of a perfect crossing at 1 / offset."""

    def validate(self) -> None:
        _check(self.offset > 0.0, "reward.offset", "> 0 m", self.offset)


def shallow_water_terms(w: ShallowWaterReward, crossed: np.ndarray, distance: np.ndarray) -> dict[str, np.ndarray]:
    """Eq. 9 on B simulations. ``crossed`` (B,) is delta_cross: 1 on the step the ball moves past
    the target along the crossing axis (paid once: the episode ends there), ``distance`` (B,) the
    distance to the target along the other horizontal axis at that step, m."""
    return {"cross": np.where(crossed, 1.0 / (np.abs(distance) + w.offset), 0.0)}


REWARDS = {"balance": BalanceReward, "winwin": WinWinReward, "zerosum": ZeroSumReward, "music": MusicReward,
           "shallow_water": ShallowWaterReward}


def balance_terms(w: BalanceReward, centre: np.ndarray, velocity: np.ndarray, jet_on: np.ndarray, target: np.ndarray,
                  spin: np.ndarray | None = None, target_spin: float | np.ndarray = 0.0) -> dict[str, np.ndarray]:
    """Eq. 5, w_c exp(-|c - c*|^2) + w_v exp(-|v|^2) + w_e (1 - delta_jet), and for the cross
    w_theta_dot exp(-|theta_dot - theta_dot*|^2).

    Args:
        centre: (B, 2) body centre c, m. velocity: (B, 2) v, m/s. jet_on: (B,) delta_jet in {0, 1}.
        target: (2,) c*, m. spin: (B,) theta_dot in rad/s, or None for a ball (no spin term).
        target_spin: theta_dot*, rad/s: one for all, or (B,) one per member.
    """
    terms = {"position": w.w_c * np.exp(-((centre - target) ** 2).sum(axis=1)),
             "velocity": w.w_v * np.exp(-(velocity**2).sum(axis=1)),
             "effort": w.w_e * (1.0 - jet_on)}
    if spin is not None:
        terms["spin"] = w.w_theta_dot * np.exp(-((spin - target_spin) ** 2))
    return terms


def winwin_terms(w: WinWinReward, crossed: np.ndarray, vx: np.ndarray, hit: np.ndarray,
                 jet_on: np.ndarray, approach: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Eq. 6 for both players: (B, 2) per term, column 0 the left player.

    Reading of the first term. Literally w_side exp(|e0^T v|) pays at least w_side on every step
    whatever the ball does (exp >= 1), and grows without bound with the horizontal speed: a
    reward for existing, not for the rally the text describes ("whether the ball is flying across
    the guard-board with a high horizontal speed, in which case we reward both controllers").
    Read as that sentence says: the term is paid on the step the ball's centre crosses the
    board's plane x = W/2 above it (``crossed``), and grows with the crossing speed but stays
    bounded, w_side (1 - exp(-|e0^T v|)); a slow crossing earns little, a fast one up to w_side.
    delta_hit is the onset of a contact with the floor or the board (one penalty per impact).
    ``w.side == "every_step"`` pays the term as printed instead (a training option: every step the
    ball is in play earns at least w_side, so keeping it up is paid as well as moving it across).

    Args:
        crossed: (B,) 1 on a crossing step. vx: (B,) e0^T v, m/s. hit: (B,) delta_hit in {0, 1}.
        jet_on: (B, 2) each player's delta_jet.
        approach: (B,) phi(s') - phi(s) of ``w.w_shape``'s potential, m (None: no shaping term).
    """
    if w.side == "every_step":
        side = w.w_side * np.exp(np.abs(vx))
    else:
        side = w.w_side * crossed * (1.0 - np.exp(-np.abs(vx)))
    terms = {"side": np.repeat(side[:, None], 2, axis=1),
             "hit": np.repeat((w.w_hit * hit)[:, None], 2, axis=1),
             "effort": w.w_e * (1.0 - jet_on)}
    if w.w_shape and approach is not None:
        terms["shape"] = np.repeat((w.w_shape * approach)[:, None], 2, axis=1)
    return terms


def zerosum_terms(loser: np.ndarray) -> dict[str, np.ndarray]:
    """Eq. 7, delta_win - delta_lose, (B, 2).

    Args:
        loser: (B,) -1 while the rally goes on, else the index (0 left, 1 right) of the player
            on whose side the ball touched the floor, its side wall or the board.
    """
    r = np.zeros((loser.shape[0], 2))
    done = loser >= 0
    r[done, loser[done]] = -1.0
    r[done, 1 - loser[done]] = 1.0
    return {"outcome": r}


def music_terms(w: MusicReward, pad_hit: np.ndarray, target_pad: np.ndarray, time_error: np.ndarray,
                fell: np.ndarray, missed: np.ndarray, t_ac: float) -> dict[str, np.ndarray]:
    """Eq. 8 as an event reward.

    Reading. Taken literally, the first case (|i dt - t*| >= t_ac) holds on every step outside the
    window, so every step away from a note would cost w_fall = -10 whether or not anything
    happened, and the second ("otherwise") would pay w_err on the remaining steps. The text says
    what each case is for: w_fall "if the ball falls to the bottom of domain or the hitting time is
    outside the time window", w_err "if the ball hits a wrong pad", w_hit - w_t |i dt - t*| "when
    it hits a correct pad". So the reward is paid at events, zero on the other steps:

    - a fall (the ball touches the floor): w_fall;
    - a note missed (its window closes without a correct hit), or the correct pad hit outside
      its window: w_fall;
    - a wrong pad hit: w_err;
    - the correct pad hit inside the window: w_hit - w_t |i dt - t*|.

    Args:
        pad_hit: (B,) index 0..6 of the pad whose contact started this step, or -1.
        target_pad: (B,) l* - 1 of the current note, or -1 when the sheet is finished.
        time_error: (B,) i dt - t* of the current note, s.
        fell: (B,) 1 on the step the ball touches the floor. missed: (B,) 1 when the window closed.
    """
    hit = pad_hit >= 0
    correct = hit & (pad_hit == target_pad)
    in_window = np.abs(time_error) < t_ac
    return {"fall": w.w_fall * (fell.astype(bool) | missed.astype(bool) | (correct & ~in_window)),
            "wrong_pad": w.w_err * (hit & ~correct),
            "hit": np.where(correct & in_window, w.w_hit - w.w_t * np.abs(time_error), 0.0)}
