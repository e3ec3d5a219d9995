"""Scripted (privileged-state) feedback controller for the balance task (paper Section 5.1).

It checks whether the task can be solved with the jet kinematics of :mod:`fluidrl.scenes.jets`.
It is a baseline, not the learned policy. It reads the body's true state (x, y, angle, vx, vy,
omega) and the jet state I = (x_jet, x_jet_dot, beta, beta_dot). It returns the paper's action
a = (x_jet_ddot, beta_ddot, delta_jet), each in [-1, 1]. ``advance_jets`` scales the action by
``accel_max`` and ``tilt_accel_max``. The gains below set those two limits as well, so the same
gains drive the same JetTrack.

Control law (evaluated per batch member; stateless except the optional integrals of
:class:`BalanceController`):

1. Prediction. The fluid needs roughly ``lead`` seconds to get from the spout to the body. The
   law therefore acts on the predicted position: x_p = x + lead vx and y_p = y + lead vy.
2. Lateral set-point (the jet's aim point at the body's height). A 2D jet pushes the body
   *away* from its axis: a jet that hits the body's left side pushes it to the right. The map
   in docs/baselines.md measures this. The aim point is therefore
       hit = tx + k_follow (x_p - tx) + clip(aim_offset_x (x_p - tx) + aim_offset_v vx, +-offset_lim).
   With k_follow = 1 the jet stays under the body. It is placed a few cm to the side the body
   must move away from, which gives a PD law on x with the jet as the actuator. With k_follow = 0
   the jet stays under the target instead.
3. Tilt set-point (optional, k_tilt_*):
       beta_d = clip(k_tilt_x (x_p - tx) + k_tilt_v vx, +-tilt_lim),
   with beta > 0 leaning the jet towards -x. The spout is moved so that the tilted axis still
   passes through the aim point at the body's height:
       x_jet_d = hit + aim_height y_p tan(beta_d).
4. Jet kinematics. A PD law with velocity feed-forward on the track makes the jet follow the
   moving set-point without lag:
       x_ddot = wn_x^2 (x_jet_d - x_jet) + 2 zeta_x wn_x (ff_v k_follow vx - x_jet_dot),
   and the same law (without feed-forward) drives the tilt. Both are divided by the limits and
   clipped to [-1, 1].
5. On/off. The jet is a hover thruster whose lift falls with distance from the spout. It fires
   when
       k_y (ty - y) - k_vy vy + bias > 0.
   This relay with velocity lead limit-cycles at 50 Hz around the height. A positive ``bias``
   offsets the mean height upwards.
6. Spin (cross, optional). The aim point is shifted by clip(k_spin (spin* - omega), +-spin_lim).
   An off-centre hit exerts a torque.

Tuned defaults per variant are in ``GAINS``. The scene parameters they were tuned with are jet
speed, force_tau, source_depth, pool and drains; they are in ``conf/scene/balance_*.yaml`` and
the measured success rates in ``docs/baselines.md``. The smoke variants are
solved only with a viscous fluid (solver.viscosity.nu = 0.05, not in the paper); the liquid cross
is not solved. Integral terms and per-member state: :class:`BalanceController`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


@dataclass
class BalanceGains:
    """Gains of :func:`balance_action` (SI, radians; ``tilt_accel_max`` in degrees/s^2 like JetTrack)."""

    # tilt set-point (rad, > 0 leans the floor jet towards -x)
    k_tilt_x: float = 0.0       # rad per m of predicted x error
    k_tilt_v: float = 0.0       # rad per m/s of vx
    tilt_lim: float = 0.6       # rad, |desired tilt| (<= JetTrack.tilt_max = 60 deg)
    aim_height: float = 1.0     # the tilted axis meets the aim point at aim_height * y_p
    # lateral aim point
    aim_offset_x: float = 0.04  # m of aim offset per m of x error
    aim_offset_v: float = 0.02  # m of aim offset per m/s of vx
    offset_lim: float = 0.06    # m, |aim offset|
    k_follow: float = 1.0       # 1: the jet follows the body; 0: it stays under the target
    lead: float = 0.15          # s, prediction horizon (fluid travel time spout -> body)
    # jet kinematics PD (natural frequency rad/s, damping ratio)
    wn_x: float = 20.0
    zeta_x: float = 0.9
    wn_t: float = 15.0
    zeta_t: float = 0.9
    ff_v: float = 1.0           # jet rate set-point = ff_v * k_follow * body vx
    accel_max: float = 50.0     # m/s^2 at action 1 (JetTrack.accel_max)
    tilt_accel_max: float = 1200.0  # deg/s^2 at action 1 (JetTrack.tilt_accel_max)
    # on/off relay: fire when k_y (ty - y) - k_vy vy + bias > 0
    k_y: float = 1.0
    k_vy: float = 0.4
    bias: float = 0.1
    # spin (cross): aim shift per rad/s of spin error
    k_spin: float = 0.0
    spin_lim: float = 0.05
    # integral action (used by BalanceController only; 0 = the stateless law)
    ki_y: float = 0.0           # fire-threshold shift per m s of integrated height error
    iy_lim: float = 0.3         # m, |ki_y * integral|
    ki_x: float = 0.0           # aim shift per m s of integrated x error (same sign as aim_offset_x)
    ix_lim: float = 0.03        # m, |ki_x * integral|


def balance_action(body_state, jet_state, target, target_spin, gains: BalanceGains, bias_y=0.0, aim_x=0.0) -> np.ndarray:
    """The action (B, 1, 3) in [-1, 1] for body states (B, 6) and jet states (B, 1, 4).

    Args:
        body_state: (B, 6) x, y (m), angle (rad), vx, vy (m/s), omega (rad/s).
        jet_state: (B, 1, 4) jet position (m), its rate, tilt (rad), its rate.
        target: (2,) the target centre c* (m).
        target_spin: target angular velocity (rad/s), or None for no spin control.
        gains: the controller's gains.
        bias_y: (B,) or scalar, added to the on/off threshold (the integral term of BalanceController).
        aim_x: (B,) or scalar, added to the aim offset before the clip (ditto).

    Returns:
        (B, 1, 3): track acceleration, tilt acceleration, on/off (+1 on, -1 off).
    """
    body_state = np.asarray(body_state, dtype=np.float64)
    jet_state = np.asarray(jet_state, dtype=np.float64)
    g = gains
    x, y, _ang, vx, vy, om = (body_state[:, k] for k in range(6))
    tx, ty = float(target[0]), float(target[1])
    xp = x + g.lead * vx
    yp = y + g.lead * vy
    ex = xp - tx
    tilt_d = np.clip(g.k_tilt_x * ex + g.k_tilt_v * vx, -g.tilt_lim, g.tilt_lim)
    hit = tx + g.k_follow * ex + np.clip(g.aim_offset_x * ex + g.aim_offset_v * vx + aim_x, -g.offset_lim, g.offset_lim)
    if target_spin is not None and g.k_spin != 0.0:
        hit = hit + np.clip(g.k_spin * (np.asarray(target_spin, dtype=np.float64) - om), -g.spin_lim, g.spin_lim)
    # the axis from (x_jet, 0) with tilt beta (towards -x) passes x = x_jet - h tan(beta) at height h
    xj_d = np.clip(hit + g.aim_height * np.maximum(yp, 0.0) * np.tan(tilt_d), 0.0, 5.0)
    xj, vj, bj, wj = (jet_state[:, 0, k] for k in range(4))
    acc = g.wn_x**2 * (xj_d - xj) + 2.0 * g.zeta_x * g.wn_x * (g.ff_v * g.k_follow * vx - vj)
    tacc = g.wn_t**2 * (tilt_d - bj) - 2.0 * g.zeta_t * g.wn_t * wj
    fire = g.k_y * (ty - y) - g.k_vy * vy + g.bias + bias_y
    out = np.empty((body_state.shape[0], 1, 3))
    out[:, 0, 0] = np.clip(acc / g.accel_max, -1.0, 1.0)
    out[:, 0, 1] = np.clip(tacc / np.radians(g.tilt_accel_max), -1.0, 1.0)
    out[:, 0, 2] = np.where(fire > 0.0, 1.0, -1.0)
    return out


class BalanceController:
    """:func:`balance_action` plus integral action on the height (a shift of the on/off threshold)
    and on x (a shift of the aim offset). The integrals are per batch member and restart with
    each episode (when the scene's ``step_index`` of that member is 0)."""

    def __init__(self, gains: BalanceGains, batch: int, dt: float = 0.02):
        self.gains, self.dt = gains, dt
        self.iy = np.zeros(batch)
        self.ix = np.zeros(batch)

    def __call__(self, body_state, jet_state, target, target_spin, step_index) -> np.ndarray:
        """(B, 1, 3) like :func:`balance_action`; ``step_index`` (B,) is the scene's step counter."""
        g = self.gains
        st = np.asarray(body_state, dtype=np.float64)
        fresh = np.asarray(step_index) == 0
        self.iy[fresh] = 0.0
        self.ix[fresh] = 0.0
        if g.ki_y:
            self.iy = np.clip(self.iy + self.dt * (float(target[1]) - st[:, 1]), -g.iy_lim / g.ki_y, g.iy_lim / g.ki_y)
        if g.ki_x:
            self.ix = np.clip(self.ix + self.dt * (st[:, 0] - float(target[0])), -g.ix_lim / g.ki_x, g.ix_lim / g.ki_x)
        return balance_action(st, jet_state, target, target_spin, g, bias_y=g.ki_y * self.iy, aim_x=g.ki_x * self.ix)


_LIQUID = BalanceGains(wn_x=30.0, zeta_x=0.8)
_SMOKE = dataclasses.replace(_LIQUID, wn_x=20.0, zeta_x=0.9, aim_offset_x=0.1, aim_offset_v=0.1, offset_lim=0.1, lead=0.1,
                             k_vy=0.5, bias=0.0)

GAINS = {
    # 18/20 of seeds 0..19 under 0.3 m, mean 0.252 m (the scene of conf/scene/balance_liquid_ball.yaml).
    # The tighter jet tracking (wn_x 30 instead of 20) is what lifted it from 13/20.
    "liquid_ball": _LIQUID,
    # 11/20, mean 0.299 m: a bare majority (hovers ~0.25 m low); with the shorter, wider cross of its YAML
    "liquid_cross": dataclasses.replace(_LIQUID, wn_x=40.0, aim_offset_x=0.15, aim_offset_v=0.15, offset_lim=0.2),
    # 20/20, mean 0.186 m, but only with solver.viscosity.nu = 0.05 (NOT in the paper; see the YAML).
    # Inviscid: 0/10 in every configuration tried
    "smoke_ball": _SMOKE,
    # 20/20, mean 0.149 m (nu = 0.05 as smoke_ball); the integral on x removes a steady lateral offset.
    # No spin control: spin error 1.0 rad/s (k_spin of either sign ruins the position)
    "smoke_cross": dataclasses.replace(_SMOKE, ki_x=0.1, ix_lim=0.08),
}
"""Tuned defaults per variant (``<fluid>_<shape>``); results in ``docs/baselines.md``."""
