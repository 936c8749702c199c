"""Equations of the handling model: per-design data and the batched right-hand side of the J-turn.

The state of each design row is ``[v_y, r, φ, φ̇, δ_rw, α'_FL, α'_FR, α'_RL,
α'_RR]`` (docs/physics.md §3.1); the suspension laws come from
:mod:`chassisopt.vehicle.laws`, the tyre from
:class:`~chassisopt.vehicle.magic_formula.MagicFormulaTyre`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..laws import damper_force, spring_deflection, spring_force
from ..magic_formula import MagicFormulaTyre
from .parameters import HandlingParameters

__all__ = ["Designs", "HandlingRHS"]


@dataclass(frozen=True)
class Designs:
    """Per-design SI arrays: shape (n, 4) per wheel (FL, FR, RL, RR) or (n,) per part."""

    spring: np.ndarray
    bump_engagement: np.ndarray
    bump_exponent: np.ndarray
    bump_low_speed: np.ndarray
    rebound_low_speed: np.ndarray
    high_speed_ratio: np.ndarray
    lca_front_y: tuple[np.ndarray, np.ndarray, np.ndarray]   # stiffness, linear limit, exponent, each (n,)
    lca_rear_y: tuple[np.ndarray, np.ndarray, np.ndarray]
    subframe_front_x: tuple[np.ndarray, np.ndarray, np.ndarray]
    subframe_rear_x: tuple[np.ndarray, np.ndarray, np.ndarray]

    @property
    def n(self) -> int:
        return self.spring.shape[0]


class HandlingRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of the J-turn for a batch of designs.

    After every call, ``lateral_acc`` (m/s², shape (n,)) holds ``v̇_y + V r`` of
    that call, which the output callback reads.
    """

    def __init__(self, p: HandlingParameters, d: Designs, tyre: MagicFormulaTyre) -> None:
        self.p = p
        self.d = d
        self.tyre = tyre
        n = d.n
        a, b = p.cg_to_front_axle, p.cg_to_rear_axle
        self.x = np.array([a, a, -b, -b])
        self.y = np.array([p.front_track / 2, -p.front_track / 2, p.rear_track / 2, -p.rear_track / 2])
        self.track = np.array([p.front_track, p.front_track, p.rear_track, p.rear_track])
        self.mirror = np.array([-1.0, 1.0, -1.0, 1.0])  # -1 on the left, +1 on the mirrored right-hand tyres
        fz_f, fz_r = p.static_wheel_loads
        self.fz_static = np.array([fz_f, fz_f, fz_r, fz_r])
        self.arb = np.array([p.front_anti_roll_bar, p.front_anti_roll_bar, p.rear_anti_roll_bar, p.rear_anti_roll_bar])
        # ARB force on the body at each wheel per radian of roll: -y_i K / (t²/2)
        self.arb_gain = -self.y * self.arb / (self.track ** 2 / 2)
        self.h_rc = np.array([p.front_roll_centre_height, p.rear_roll_centre_height])
        self.m_u_axle = np.array([2 * p.front_unsprung_mass, 2 * p.rear_unsprung_mass])
        self.ms_hs = p.sprung_mass * p.roll_arm
        self.i_xr = p.sprung_roll_inertia + p.sprung_mass * p.roll_arm ** 2
        self.det = p.total_mass * self.i_xr - self.ms_hs ** 2
        self.i_z = p.yaw_inertia
        self.bump = (d.bump_engagement, d.bump_exponent, p.bump_stop_max_force, d.bump_engagement + p.bump_stop_range)
        self.rebound = (p.rebound_stop_engagement, p.rebound_stop_exponent, p.rebound_stop_max_force,
                        p.rebound_stop_engagement + p.rebound_stop_range)
        self.damper = (d.bump_low_speed, d.rebound_low_speed, d.high_speed_ratio, p.damper_knee_speed,
                       p.damper_knee_smoothing, p.damper_sign_smoothing)
        share = p.lca_front_bushing_load_share
        self.share = share
        # lateral stiffness at each wheel (lever rule on the arm's bushings; rear fixed) for the relaxation length
        k_lat_f = 1.0 / (share ** 2 / d.lca_front_y[0] + (1 - share) ** 2 / d.lca_rear_y[0])
        self.lateral_compliance = np.stack([1 / k_lat_f, 1 / k_lat_f, np.full(n, 1 / p.rear_lateral_stiffness),
                                            np.full(n, 1 / p.rear_lateral_stiffness)], axis=1)
        self.lateral_acc = np.zeros(n)
        self.wheel_loads = np.tile(self.fz_static, (n, 1))

    # -- pieces used by the tests and the model ---------------------------------------
    def handwheel(self, t: float) -> float:
        p = self.p
        return p.handwheel_angle * min(max((t - p.steering_start) / p.steering_rise_time, 0.0), 1.0)

    def front_toe_compliance(self, fy: np.ndarray) -> np.ndarray:
        """Toe change (rad, out of the turn) of the lower-arm bushings under wheel forces ``fy`` (n, 2)."""
        p, d = self.p, self.d
        span = p.bushing_progressive_range
        kf, xf, ef = (c[:, None] for c in d.lca_front_y)
        kr, xr, er = (c[:, None] for c in d.lca_rear_y)
        u_f = spring_deflection(self.share * fy, (kf, xf, ef), p.lca_front_bushing_y_max_force, span)
        u_r = spring_deflection((1 - self.share) * fy, (kr, xr, er), p.lca_rear_bushing_y_max_force, span)
        return u_f / p.lca_front_bushing_steer_lever + u_r / p.lca_rear_bushing_steer_lever

    def subframe_yaw(self, fy_rear: np.ndarray) -> np.ndarray:
        """Subframe yaw (rad) under the rear axle's lateral force ``fy_rear`` (n,)."""
        p, d = self.p, self.d
        ym = p.subframe_mount_half_spacing
        u = spring_deflection(p.subframe_steer_lever * fy_rear, d.subframe_front_x, p.subframe_front_mount_x_max_force,
                              p.bushing_progressive_range, other=d.subframe_rear_x,
                              other_f_max=p.subframe_rear_mount_x_max_force, lever=2.0 * ym)
        return u / ym

    def suspension_forces(self, phi: np.ndarray, phi_dot: np.ndarray) -> np.ndarray:
        """Force of spring, stops, damper and anti-roll bar on the body at each wheel (up), N, shape (n, 4)."""
        jounce = -self.y * phi[:, None]
        up, down = np.maximum(jounce, 0.0), np.minimum(jounce, 0.0)
        elastic = self.d.spring * jounce
        elastic += spring_force(up, 0.0, *self.bump, 0.0, 0.0)
        elastic += spring_force(down, 0.0, *self.rebound, 0.0, 0.0)
        damper = damper_force(self.y * phi_dot[:, None], *self.damper)
        return elastic - damper + self.arb_gain * phi[:, None]

    def _tyre_forces(self, slip: np.ndarray, fz: np.ndarray) -> np.ndarray:
        # vehicle convention: F_y = F_y0,ISO(-α) on the left; the right-hand tyres are mounted mirrored,
        # F_y = -F_y0,ISO(α), so that the car is left-right symmetric (the curvature E_y is not odd in α)
        return self.tyre.lateral_force_unchecked(self.mirror * slip, fz) * -self.mirror

    def __call__(self, t: float, s: np.ndarray) -> np.ndarray:
        p = self.p
        V = p.speed
        vy, r, phi, phi_dot, delta_rw = s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4]
        slip = s[:, 5:9]
        susp = self.suspension_forces(phi, phi_dot)
        fz = self.fz_static + susp
        # load transfer through the roll centres and the unsprung masses: one fixed-point pass on the
        # tyre forces (their load sensitivity changes the transfer by a few newtons)
        fy = self._tyre_forces(slip, fz)
        axle = np.stack([fy[:, 0] + fy[:, 1], fy[:, 2] + fy[:, 3]], axis=1)
        acc = axle.sum(axis=1) / p.total_mass
        moment = axle * self.h_rc + self.m_u_axle * acc[:, None] * p.wheel_centre_height
        transfer = np.repeat(moment, 2, axis=1) / self.track
        fz_all = fz - (2.0 * self.y / self.track) * transfer
        fy = self._tyre_forces(slip, fz_all)
        self.wheel_loads = fz_all
        # steer of each wheel: steering lag output, compliance and roll steer
        front = fy[:, 0:2]
        toe = self.front_toe_compliance(front)
        delta_f = (delta_rw - p.steering_compliance * (front[:, 0] + front[:, 1]) - p.front_roll_steer * phi)[:, None] - toe
        delta_r = -self.subframe_yaw(fy[:, 2] + fy[:, 3]) - p.rear_roll_steer * phi
        delta = np.concatenate([delta_f, np.repeat(delta_r[:, None], 2, axis=1)], axis=1)
        cos_d, sin_d = np.cos(delta), np.sin(delta)
        fy_v = fy * cos_d
        fx_v = -fy * sin_d
        # body: lateral and roll coupled through m_s h_s
        sum_fy = fy_v.sum(axis=1)
        m_roll = (self.y * susp).sum(axis=1) + self.ms_hs * p.gravity * np.sin(phi)
        acc = (self.i_xr * sum_fy + self.ms_hs * m_roll) / self.det
        phi_ddot = (p.total_mass * m_roll + self.ms_hs * sum_fy) / self.det
        r_dot = ((self.x * fy_v).sum(axis=1) - (self.y * fx_v).sum(axis=1)) / self.i_z
        # kinematic slip and relaxation
        vx_w = V - self.y * r[:, None]
        alpha = delta - np.arctan2(vy[:, None] + self.x * r[:, None], vx_w)
        tyre = self.tyre
        sigma = tyre.relaxation_length_unchecked(np.maximum(fz_all, 0.0)) \
            + np.abs(tyre.cornering_stiffness_unchecked(np.maximum(fz_all, 0.0), 0.0)) * self.lateral_compliance
        # a wheel about to lift has a vanishing relaxation length; 5 cm keeps V/σ within the RK4
        # step's stability (its force is small there anyway)
        sigma = np.maximum(sigma, 0.05)
        dy = np.empty_like(s)
        dy[:, 0] = acc - V * r
        dy[:, 1] = r_dot
        dy[:, 2] = phi_dot
        dy[:, 3] = phi_ddot
        dy[:, 4] = (self.handwheel(t) / p.steering_ratio - delta_rw) / p.steering_lag
        dy[:, 5:9] = vx_w / sigma * (alpha - slip)
        self.lateral_acc = acc
        return dy
