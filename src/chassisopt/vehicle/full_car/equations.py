"""Equations of motion of the full-car ride model, batched over designs.

State of one design (64 columns, column-major batches as :func:`~chassisopt.vehicle.integrate.integrate` keeps them)::

    0-21   q        generalised coordinates (assembly.COORDINATES), m / rad
    22-23  ψ_arm    yaw of the massless lower control arms, rad (first order)
    24-45  q̇        velocities
    46-49  ω        wheel-spin deviation from free rolling V / r_e0, rad/s (FL, FR, RL, RR)
    50-53  F_x      relaxed longitudinal slip force, N
    54-57  F_y      relaxed lateral (cornering) force, N
    58-61  F_f      Dahl friction of the dampers, N (extension sense)
    62-63  u_h      deflection of the hydro-bushes' fluid dampers, LCA rear y, left and right, m

Element forces ``f`` (compression or deflection sense, 38 of them in the rows of
``B``) give the generalised forces ``Q = -f B``; accelerations are
``(Q + G) / m`` with the shared diagonal mass ``m`` and gravity ``G``:

- suspension: preload + K δ + bump stop (δ > X_it) + rebound stop, the bilinear
  damper on the extension speed ``-δ̇`` (docs/physics.md §1.2) and Dahl friction (§1.3);
- the 16 design bushings: progressive law (§1.1, ``X_max = X_it + range``) plus a
  Kelvin–Voigt damper ``c = η K / ω_ref``; the arm pivots: linear plus Kelvin–Voigt;
- hydro-bush (``ReferenceCar.lca_rear_bushing_y_hydro_stiffening`` κ > 1): the LCA rear
  bushings' y rows add a fluid branch ``f_h = k_h (δ - u_h)``, ``k_h = (κ - 1) K``, whose
  damper relaxes as ``τ u̇_h = δ - u_h`` (:func:`~chassisopt.vehicle.laws.hydro_bush_time_constant`);
  at rest ``u_h = δ`` and the branch carries nothing (:func:`relax_hydro_bushes`);
- anti-roll bars, front and rear: linear, ``f = K_arb / t² u`` on the left-minus-right
  wheel-equivalent jounce ``u = δ_left - δ_right`` of the axle's suspension rows, i.e. a roll
  moment ``K_arb`` (N·m/rad, ``ReferenceCar.front_anti_roll_bar``) per radian of relative roll
  ``u / t``; it reacts where the springs react and carries no load on a level car;
- LCA yaw: the massless arm's moment balance ``Σ ∂δ/∂ψ (F_el + c δ̇) = 0`` solved for ψ̇;
- tyres: ``F_n = max(0, C_z ρ + c_z ρ̇)`` with lift-off and rim contact, on the
  effective road plane (tandem cams): ``F_z = F_n cos β``, ``F_x,env = -F_n sin β``;
  relaxed slip ``σ_κ Ḟ_x + V F_x = V D_x tanh(C_κ κ / D_x)`` with ``κ = -V_sx / V``,
  ``V_sx = ẋ_wc - r_e0 ω + V Δρ / (3 r_e0)`` (rolling radius ``R0 - ρ/3``, the term zero
  while the tyre is off the road), the slip stiffness ``C_κ(F_n)`` and the friction limit
  ``D_x = μ_x(F_n) F_n`` from the Magic Formula set's longitudinal coefficients
  (:func:`longitudinal_tyre_data`); the force on the wheel is ``F_x`` clipped to ``±D_x``,
  so a wheel in the air (``F_n = 0``) carries none; spin ``I_w ω̇ = -r_l F_x - T_b + I_w a / r_e0``;
  cornering ``σ_α Ḟ_y + V F_y = -C_α (ẏ_wc - V ψ_body)``, zero on the wheel while it is in the air;
- braking (:class:`Braking`): the events run in a frame that decelerates with the car at
  ``a`` while the road passes at ``V(t) = V0 - a t`` (:meth:`RoadTable.speed_at`, in every
  slip and relaxation term), so every mass carries the d'Alembert force ``m a`` forward, each wheel the brake
  torque ``T_b`` of the car's front/rear split (reacted on the McPherson knuckle about its
  strut top and on the trailing arm), reduced linearly to zero between the braking slips
  ``slip_limit`` and ``slip_release`` (an ideal anti-lock limit instead of a locked wheel).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np


from ...errors import ConfigError
from ..laws import dahl_rate, damper_force, hydro_bush_time_constant, spring_force
from ..magic_formula import MagicFormulaTyre
from ..reference_car import ReferenceCar
from ..sparse import SparseProduct
from .assembly import ANTI_ROLL_BAR, BUSHING, N_Q, PIVOT, SUSPENSION, TYRE_X, TYRE_Y, TYRE_Z, Assembly

__all__ = ["Designs", "RoadTable", "Braking", "FullCarRHS", "STATE_NAMES", "N_STATES", "static_equilibrium",
           "static_residual", "braking_equilibrium", "longitudinal_tyre_data", "relax_hydro_bushes"]

N_POS = N_Q + 2
V0 = N_POS  # first velocity column
OMEGA = slice(46, 50)
FX = slice(50, 54)
FY = slice(54, 58)
FF = slice(58, 62)
HB = slice(62, 64)
N_STATES = 64


def _state_names() -> tuple[str, ...]:
    from .assembly import COORDINATES, WHEELS

    return (COORDINATES + ("lca_yaw_left", "lca_yaw_right") + tuple(f"{c}_rate" for c in COORDINATES)
            + tuple(f"{w}_spin" for w in WHEELS) + tuple(f"{w}_slip_force" for w in WHEELS)
            + tuple(f"{w}_cornering_force" for w in WHEELS) + tuple(f"{w}_damper_friction" for w in WHEELS)
            + ("lca_rear_hydro_left", "lca_rear_hydro_right"))


STATE_NAMES = _state_names()


@dataclass(frozen=True)
class Designs:
    """Per-design SI parameters, arrays of shape (n_designs, n_elements).

    ``spring_*``, ``bump_*``, ``damper_*`` are (n, 4) in wheel order FL, FR, RL, RR;
    ``bushing_*`` are (n, 16): the eight design bushings, left then right.
    """

    spring_stiffness: np.ndarray
    bump_engagement: np.ndarray
    bump_exponent: np.ndarray
    damper_bump_low_speed: np.ndarray
    damper_rebound_low_speed: np.ndarray
    damper_high_speed_ratio: np.ndarray
    bushing_stiffness: np.ndarray
    bushing_linear_limit: np.ndarray
    bushing_exponent: np.ndarray

    @property
    def n(self) -> int:
        return self.spring_stiffness.shape[0]

    def take(self, rows: slice | np.ndarray | int) -> "Designs":
        """The designs of *rows* (an int gives a batch of one)."""
        if isinstance(rows, (int, np.integer)):
            rows = slice(int(rows), int(rows) + 1)
        return Designs(*(np.ascontiguousarray(getattr(self, f.name)[rows]) for f in fields(self)))


@dataclass(frozen=True)
class RoadTable:
    """Effective road of the four wheels on a uniform time grid of spacing ``h`` (s).

    ``values`` has shape (n_t, 16): effective height w (m), its rate ẇ (m/s),
    cos β and sin β of the effective slope, four wheels each. The car runs at
    ``speed`` (m/s) at ``t = 0`` and slows at ``deceleration`` (m/s², 0: constant speed).
    """

    h: float
    values: np.ndarray
    duration: float
    speed: float
    deceleration: float = 0.0

    def speed_at(self, t: float) -> float:
        """Road speed V(t) = V0 - a t (m/s)."""
        return self.speed - self.deceleration * t

    def at(self, t: float) -> np.ndarray:
        """Row of ``values`` at time ``t`` (s), linear between grid points, end values beyond."""
        s = t / self.h
        i = int(s)
        last = self.values.shape[0] - 1
        if i >= last:
            return self.values[last]
        if i < 0:
            return self.values[0]
        f = s - i
        row = self.values[i]
        if f == 0.0:
            return row
        return row + f * (self.values[i + 1] - row)


@lru_cache(maxsize=1)
def longitudinal_tyre_data() -> MagicFormulaTyre:
    """The Magic Formula set whose longitudinal coefficients give ``C_κ(F_z)`` and ``μ_x(F_z)``.

    The shipped Pacejka (2006) set (:meth:`MagicFormulaTyre.shipped`): ``K_xκ = F_z (pKx1 +
    pKx2 dfz) exp(pKx3 dfz)`` (86 kN at its nominal 4 kN) and ``μ_x = pDx1 + pDx2 dfz``
    (1.21 at 4 kN). The ride model scales ``K_xκ`` so that it equals the car's
    ``longitudinal_slip_stiffness`` at the set's nominal load.
    """
    return MagicFormulaTyre.shipped()


@dataclass(frozen=True)
class Braking:
    """Steady braking of an event: deceleration and the anti-lock slip limit.

    Parameters
    ----------
    deceleration : float, m/s²
        ``a`` of the car (> 0).
    slip_limit : float, -
        Braking slip ``V_sx / V`` up to which the full brake torque acts.
    slip_release : float, -
        Braking slip at which the torque has fallen (linearly) to zero; above ``slip_limit``.
    """

    deceleration: float
    slip_limit: float = 0.10
    slip_release: float = 0.15

    def __post_init__(self) -> None:
        for name in ("deceleration", "slip_limit", "slip_release"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not np.isfinite(value) or value <= 0:
                raise ConfigError(f"Braking: {name} must be a finite number > 0, got {value!r}")
        if self.slip_release <= self.slip_limit:
            raise ConfigError(f"Braking: slip_release ({self.slip_release!r}) must exceed slip_limit "
                              f"({self.slip_limit!r})")


class FullCarRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of one event for a batch of designs.

    Inside, every quantity is element-major, shape ``(n_elements, n_designs)``:
    ``y`` arrives column-major (n_designs, 64), so ``y.T`` is row-major and each
    state or element group is a contiguous block of rows (a strided column
    slice of a row-major array costs 5-20 times more per operation).

    After every call the attributes ``element_force`` (38, n, N, deflection
    sense), ``vertical_tyre_force`` (4, n, N) and ``normal_tyre_force`` (4, n, N)
    hold that call's values, for the output callback.

    With *braking*, ``brake_torque`` (4, 1, N·m) is the torque of each wheel in steady
    braking and ``steady_slip_force`` (4, 1, N) its longitudinal tyre force then.

    The parameters were checked when the car and designs were set up, so the
    force laws are called through their unchecked kernels; a diverging row gives
    NaN or huge values in that row only, which the integrator flags.
    """

    def __init__(self, car: ReferenceCar, asm: Assembly, d: Designs, road: RoadTable,
                 braking: Braking | None = None) -> None:
        from ..reference_car import BUSHINGS

        self.n = d.n
        self.road = road
        self.V = road.speed  # at t = 0; the right-hand side takes road.speed_at(t)
        B = asm.B
        # Sparse products (140 non-zeros of 912): a compressed-row product sums each output in the
        # same order whatever the number of designs, so a design alone gives bit for bit what it
        # gives in a batch; a BLAS matrix product does not (its kernels depend on the batch width).
        # SparseProduct is that product without scipy.sparse's per-call dispatch (chassisopt.vehicle.sparse).
        self.B = SparseProduct(B)  # (38, 24)
        self.B_vel = SparseProduct(B[:, :N_Q])  # (38, 22)
        self.B_qT = SparseProduct(B[:, :N_Q].T)  # (22, 38)
        self.arm = SparseProduct(asm.arm_yaw)  # (16, 2)
        self.armT = SparseProduct(asm.arm_yaw.T)  # (2, 16)
        self.inv_m = 1.0 / asm.mass
        self._inv_m = self.inv_m[:, None]
        self._G = asm.gravity_force[:, None]
        self.preload = asm.preload[:, None]
        T = lambda a: np.ascontiguousarray(np.asarray(a, dtype=float).T)  # noqa: E731
        # suspension, (4, n)
        self.k_s = T(d.spring_stiffness)
        self.bump_x = T(d.bump_engagement)
        self.bump_i = T(d.bump_exponent)
        self.bump_max = car.bump_stop_max_force
        self.bump_range = car.bump_stop_range
        self.bump_threshold = float(d.bump_engagement.min(initial=np.inf))
        self.rebound = (car.rebound_stop_engagement, car.rebound_stop_exponent, car.rebound_stop_max_force,
                        car.rebound_stop_engagement + car.rebound_stop_range)
        self.damper = (T(d.damper_bump_low_speed), T(d.damper_rebound_low_speed), T(d.damper_high_speed_ratio),
                       car.damper_knee_speed, car.damper_knee_smoothing, car.damper_sign_smoothing)
        self.f_c = np.array([car.front_damper_friction] * 2 + [car.rear_damper_friction] * 2)[:, None]
        self.k0 = car.damper_presliding_stiffness
        # bushings, (16, n)
        omega_ref = 2.0 * np.pi * car.bushing_reference_frequency
        self.k_b = T(d.bushing_stiffness)
        self.c_b = car.bushing_loss_factor * self.k_b / omega_ref
        self.x_b = T(d.bushing_linear_limit)
        self.i_b = T(d.bushing_exponent)
        self.fmax_b = np.tile([car.bushing(b)[1] for b in BUSHINGS], 2)
        self.range_b = car.bushing_progressive_range
        self.b_threshold = float(d.bushing_linear_limit.min(initial=np.inf))
        # yaw damping of the massless arms: Σ c (∂δ/∂ψ)², (2, n)
        self.arm_damping = np.ascontiguousarray(np.einsum("ea,en->an", asm.arm_yaw**2, self.c_b))
        if not np.all(self.arm_damping > 0):
            raise ConfigError("FullCarRHS: the massless LCA's yaw needs Kelvin-Voigt damping in its bushings: "
                              f"bushing_loss_factor must be > 0, got {car.bushing_loss_factor!r}")
        # hydro-bush: the fluid branch of the LCA rear bushings' y rows (left, right), (2, n)
        j = BUSHINGS.index("lca_rear_bushing_y")
        self.hydro_rows = np.array([j, j + len(BUSHINGS)])
        self.hydro_elements = self.hydro_rows + BUSHING.start
        self.B_hydro = self.B[self.hydro_elements]  # (2, 24): the hydro-bushes' deflections
        kappa = self.hydro_kappa = car.lca_rear_bushing_y_hydro_stiffening
        self.hydro_peak = car.lca_rear_bushing_y_hydro_peak_frequency
        self.hydro = kappa > 1.0
        self.k_h = (kappa - 1.0) * self.k_b[self.hydro_rows]
        self.hydro_tau = float(hydro_bush_time_constant(kappa, self.hydro_peak)) if self.hydro else np.inf
        k_p = np.array([car.rear_arm_pivot_x_stiffness, car.rear_arm_pivot_z_stiffness] * 2)
        self.k_p = k_p[:, None]
        self.c_p = (car.bushing_loss_factor * k_p / omega_ref)[:, None]
        # anti-roll bars, (2, 1): N per metre of left-minus-right jounce, K_arb / t²
        self.k_arb = np.array([car.front_anti_roll_bar / car.front_track ** 2,
                               car.rear_anti_roll_bar / car.rear_track ** 2])[:, None]
        # tyres, per wheel (4, 1)
        tyre = car.tyre
        self.c_z = tyre.vertical_stiffness
        self.d_z = tyre.vertical_damping
        self.rho_s = asm.static_tyre_deflection[:, None]
        self.rho_bottom = tyre.unloaded_radius - car.rim_radius - car.bottoming_offset
        self.k_bottom = car.bottoming_stiffness
        self.r_e0 = tyre.unloaded_radius - self.rho_s / 3.0
        self.r_l = tyre.unloaded_radius - self.rho_s
        self.inv_iw = 1.0 / car.wheel_spin_inertia
        mf = self.mf = longitudinal_tyre_data()
        self.c_kappa_scale = car.longitudinal_slip_stiffness / float(mf.longitudinal_slip_stiffness(mf.nominal_load))
        self.sigma_x = car.longitudinal_relaxation_length
        self.c_alpha = car.cornering_stiffness
        self.sigma_y = car.lateral_relaxation_length
        self.braking = braking
        if braking is not None:
            a = braking.deceleration
            # d'Alembert force of the decelerating frame: m a forward on every x coordinate
            self._G = self._G + (asm.mass * a * asm.longitudinal)[:, None]
            share = car.front_brake_torque_share
            shares = np.array([share / 2, share / 2, (1 - share) / 2, (1 - share) / 2])[:, None]
            # Σ F_x = -m a with F_x = -(T_b - I_w a / r_e0) / r_l at steady spin: the torque total
            iw = car.wheel_spin_inertia
            total = (car.total_mass * a + np.sum(iw * a / (self.r_e0 * self.r_l))) / np.sum(shares / self.r_l)
            self.brake_torque = shares * total
            self.steady_slip_force = -(self.brake_torque - iw * a / self.r_e0) / self.r_l
            self.spin_deceleration = a / self.r_e0  # ω̇ of free rolling falls by this: the deviation gains it
            self.brake_reaction = SparseProduct(asm.brake_reaction)  # (22, 4)
            self.slip_gain = 1.0 / (braking.slip_release - braking.slip_limit)
        self.element_force = np.zeros((B.shape[0], self.n))
        self.vertical_tyre_force = np.zeros((4, self.n))
        self.normal_tyre_force = np.zeros((4, self.n))
        self._largest = np.fmax.reduce if self.n else (lambda a, axis=None: -np.inf)

    # -- pieces ------------------------------------------------------------------------
    def suspension_elastic(self, x: np.ndarray) -> np.ndarray:
        """Spring, bump and rebound stops (N, wheel-equivalent, with preload) at jounce ``x`` (m), (4, n)."""
        force = self.k_s * x
        force += self.preload
        if self._largest(x, axis=None) > self.bump_threshold:
            rows, cols = np.nonzero(x > self.bump_x)
            xit = self.bump_x[rows, cols]
            force[rows, cols] += spring_force(x[rows, cols], 0.0, xit, self.bump_i[rows, cols],
                                                           self.bump_max, xit + self.bump_range, 0.0, 0.0)
        if -self._largest(-x, axis=None) < -self.rebound[0]:
            rows, cols = np.nonzero(x < -self.rebound[0])
            force[rows, cols] += spring_force(x[rows, cols], 0.0, *self.rebound, 0.0, 0.0)
        return force

    def bushing_elastic(self, x: np.ndarray) -> np.ndarray:
        """Elastic force (N) of the 16 design bushings at deflection ``x`` (m), (16, n)."""
        force = self.k_b * x
        u = np.abs(x)
        if self._largest(u, axis=None) > self.b_threshold:
            rows, cols = np.nonzero(u > self.x_b)
            xit = self.x_b[rows, cols]
            force[rows, cols] += spring_force(x[rows, cols], 0.0, xit, self.i_b[rows, cols],
                                                           self.fmax_b[rows], xit + self.range_b, 0.0, 0.0)
        return force

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        if not y.flags.f_contiguous:
            y = np.asfortranarray(y)
        yt = y.T  # (64, n), row-major: every state a contiguous row
        delta = self.B @ yt[:N_POS]  # (38, n)
        rate = self.B_vel @ yt[V0:V0 + N_Q]
        road = self.road.at(t)
        V = self.road.speed_at(t)
        w, w_dot, cos_b, sin_b = road[0:4, None], road[4:8, None], road[8:12, None], road[12:16, None]

        f = self.element_force = np.empty_like(delta)
        # massless LCA yaw: moment balance of elastic + Kelvin-Voigt forces gives ψ̇
        fb = self.bushing_elastic(delta[BUSHING])
        if self.hydro:
            stretch = delta[self.hydro_elements] - yt[HB]  # (2, n)
            fb[self.hydro_rows] += self.k_h * stretch
        rb = rate[BUSHING]
        moment = self.armT @ (fb + self.c_b * rb)  # (2, n)
        psi_dot = moment / self.arm_damping
        psi_dot *= -1.0
        rb += self.arm @ psi_dot
        rb *= self.c_b
        fb += rb
        f[BUSHING] = fb
        fp = f[PIVOT]
        np.multiply(self.k_p, delta[PIVOT], out=fp)
        fp += self.c_p * rate[PIVOT]
        np.multiply(self.k_arb, delta[ANTI_ROLL_BAR], out=f[ANTI_ROLL_BAR])
        # suspension: compression-sense force = elastic - damper(extension speed) - friction
        v_ext = -rate[SUSPENSION]
        fs = self.suspension_elastic(delta[SUSPENSION])
        fs -= damper_force(v_ext, *self.damper)
        fs -= yt[FF]
        f[SUSPENSION] = fs
        # tyres
        rho = w - delta[TYRE_Z]
        rho += self.rho_s
        f_n = self.c_z * rho
        f_n += self.d_z * (w_dot - rate[TYRE_Z])
        np.maximum(f_n, 0.0, out=f_n)
        f_n *= rho > 0
        if self._largest(rho, axis=None) > self.rho_bottom:
            f_n += self.k_bottom * np.maximum(rho - self.rho_bottom, 0.0)
        self.normal_tyre_force = f_n
        on_road = f_n > 0.0
        f_z = f_n * cos_b
        self.vertical_tyre_force = f_z
        np.negative(f_z, out=f[TYRE_Z])
        # longitudinal: slip stiffness and friction limit at the instantaneous load; the force
        # on the wheel is the relaxed force within the friction limit (none off the road)
        limit = self.mf.longitudinal_friction_unchecked(f_n)
        limit *= f_n
        fx_state = yt[FX]
        fx = np.minimum(np.maximum(fx_state, -limit), limit)
        np.multiply(f_n, sin_b, out=f[TYRE_X])
        f[TYRE_X] -= fx
        np.multiply(yt[FY], -1.0, out=f[TYRE_Y])
        f[TYRE_Y] *= on_road
        # slip velocity V_sx (m/s): the rolling-radius term only while the tyre is on the road
        slip = rho - self.rho_s
        slip *= on_road
        slip *= V / 3.0 / self.r_e0
        slip += rate[TYRE_X]
        slip -= self.r_e0 * yt[OMEGA]

        dy = np.empty_like(y)
        dyt = dy.T
        dyt[:N_Q] = yt[V0:V0 + N_Q]
        dyt[N_Q:N_POS] = psi_dot
        acc = dyt[V0:V0 + N_Q]
        acc[...] = self.B_qT @ f
        acc *= -1.0
        acc += self._G
        spin = dyt[OMEGA]
        np.multiply(fx, -self.inv_iw * self.r_l, out=spin)
        if self.braking is not None:
            # anti-lock limit: full torque up to slip_limit, none from slip_release (braking slip V_sx / V)
            gain = self.braking.slip_release - slip / V
            gain *= self.slip_gain
            np.clip(gain, 0.0, 1.0, out=gain)
            torque = gain * self.brake_torque
            acc += self.brake_reaction @ torque
            spin -= self.inv_iw * torque
            spin += self.spin_deceleration
        acc *= self._inv_m
        # relaxed slip force towards D_x tanh(C_κ κ / D_x), κ = -V_sx / V
        stiffness = self.mf.longitudinal_slip_stiffness_unchecked(f_n)
        stiffness *= self.c_kappa_scale
        scale = np.maximum(limit, 1.0)
        target = stiffness * slip
        target /= -V * scale
        np.tanh(target, out=target)
        target *= scale
        target -= fx_state
        np.multiply(target, V / self.sigma_x, out=dyt[FX])
        lateral = rate[TYRE_Y] - V * yt[5]
        lateral *= self.c_alpha
        lateral += V * yt[FY]
        np.multiply(lateral, -1.0 / self.sigma_y, out=dyt[FY])
        dahl_rate(yt[FF], v_ext, self.f_c, self.k0, dyt[FF])
        if self.hydro:
            np.multiply(stretch, 1.0 / self.hydro_tau, out=dyt[HB])
        else:
            dyt[HB] = 0.0
        return dy


#: Coordinates solved in the static equilibrium: every one but body x, y and yaw, which
#: have no static stiffness (the car may stand anywhere on the plane), plus the arm yaws.
STATIC_UNKNOWNS = np.array([j for j in range(N_POS) if j not in (0, 1, 5)])


def relax_hydro_bushes(rhs: FullCarRHS, y: np.ndarray) -> np.ndarray:
    """Set the hydro-bushes' damper states of ``y`` (n, 64) to their bushings' deflections, in place.

    The fluid branch of a hydro-bush at rest carries no force, so the car's statics
    see the rubber rate alone; returns ``y``.
    """
    y[:, HB] = (rhs.B_hydro @ y[:, :N_POS].T).T
    return y


def static_residual(rhs: FullCarRHS, pos: np.ndarray, unknowns: np.ndarray = STATIC_UNKNOWNS,
                    base: np.ndarray | None = None, *, relax: bool = True) -> np.ndarray:
    """Generalised force (N, N·m) on the *unknowns* at positions ``pos`` (n, 24), at rest.

    *base* (n, 64), if given, holds the other states (the tyre forces of steady braking); the
    hydro-bushes' states are those of rest (:func:`relax_hydro_bushes`) unless *relax* is false,
    when they keep *base*'s values (their dampers locked).
    """
    y = np.zeros((pos.shape[0], N_STATES)) if base is None else np.array(base, dtype=float)
    y[:, :N_POS] = pos
    if relax:
        relax_hydro_bushes(rhs, y)
    dy = rhs(0.0, y)
    q_rows = unknowns[unknowns < N_Q]
    r = np.empty((pos.shape[0], q_rows.size + int(np.sum(unknowns >= N_Q))))
    r[:, :q_rows.size] = dy[:, V0 + q_rows] / rhs.inv_m[q_rows]
    # ψ̇ = -moment / damping, so this is the generalised force on the arm yaws
    r[:, q_rows.size:] = (dy[:, N_Q:N_POS] * rhs.arm_damping.T)[:, unknowns[unknowns >= N_Q] - N_Q]
    return r


def static_equilibrium(rhs: FullCarRHS, *, tol: float = 1e-6, max_iter: int = 40,
                       base: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Static equilibrium under gravity of every design by a row-wise Newton solve.

    The residual is the generalised force at rest on a flat road (``rhs`` at
    ``t = 0``, where every event's road is flat), its Jacobian by forward
    differences of the batched right-hand side (one call per unknown). A row
    stops once its largest residual is below ``tol``, so its result does not
    depend on the other rows.

    Parameters
    ----------
    rhs : FullCarRHS
    tol : float, N
    max_iter : int
    base : ndarray of shape (n_designs, 64), optional
        The states other than the positions, held fixed (default zero: at rest).

    Returns
    -------
    pos : ndarray of shape (n_designs, 24)
        Equilibrium coordinates and arm yaws.
    ok : ndarray of shape (n_designs,) of bool
        False where the solve did not converge.
    """
    n = rhs.n
    pos = np.zeros((n, N_POS))
    done = np.zeros(n, dtype=bool)
    k = STATIC_UNKNOWNS.size
    step = 1e-7
    for _ in range(max_iter):
        r = static_residual(rhs, pos, base=base)
        done |= np.all(np.abs(r) < tol, axis=1)
        done &= np.isfinite(r).all(axis=1)
        if done.all():
            break
        J = np.empty((n, k, k))
        for j, c in enumerate(STATIC_UNKNOWNS):
            shifted = pos.copy()
            shifted[:, c] += step
            J[:, :, j] = (static_residual(rhs, shifted, base=base) - r) / step
        todo = ~done
        with np.errstate(all="ignore"):
            try:
                dx = np.linalg.solve(J[todo], -r[todo][:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:
                break
        update = pos[todo]
        update[:, STATIC_UNKNOWNS] += dx
        pos[todo] = update
    r = static_residual(rhs, pos, base=base)
    done = np.all(np.abs(r) < tol, axis=1) & np.isfinite(pos).all(axis=1)
    return pos, done


def braking_equilibrium(rhs: FullCarRHS, *, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Steady braking of every design on a flat road: the initial state of a braking event.

    Each tyre carries ``rhs.steady_slip_force`` (its share of ``-m a`` after the wheel's own
    spin deceleration), the positions balance it with the d'Alembert forces and the brake
    reactions (:func:`static_equilibrium` with those tyre forces held), and each wheel spins
    at the slip that keeps its relaxed force steady: ``κ = (D_x / C_κ) artanh(F_x / D_x)``.

    Returns
    -------
    y0 : ndarray of shape (n_designs, 64)
    ok : ndarray of shape (n_designs,) of bool
        False where no equilibrium was found or a tyre would need more than its friction limit.
    """
    if rhs.braking is None:
        raise ConfigError("braking_equilibrium: the right-hand side has no braking (FullCarRHS(..., braking=))")
    y = np.zeros((rhs.n, N_STATES))
    y[:, FX] = rhs.steady_slip_force.T
    pos, ok = static_equilibrium(rhs, tol=tol, base=y)
    y[:, :N_POS] = np.where(ok[:, None], pos, 0.0)
    relax_hydro_bushes(rhs, y)
    rhs(0.0, y)
    f_n = rhs.normal_tyre_force  # (4, n)
    limit = rhs.mf.longitudinal_friction_unchecked(f_n) * f_n
    stiffness = rhs.mf.longitudinal_slip_stiffness_unchecked(f_n) * rhs.c_kappa_scale
    force = np.broadcast_to(rhs.steady_slip_force, f_n.shape)
    with np.errstate(all="ignore"):
        ratio = force / np.maximum(limit, 1.0)
        kappa = np.maximum(limit, 1.0) / stiffness * np.arctanh(ratio)
    ok &= np.all(np.abs(ratio) < 1.0, axis=0) & np.all(np.isfinite(kappa), axis=0)
    delta = rhs.B @ y[:, :N_POS].T
    rho = -delta[TYRE_Z] + rhs.rho_s  # flat road: w = 0
    rolling = (rho - rhs.rho_s) * (rho > 0) * rhs.V / 3.0 / rhs.r_e0
    # V_sx = rolling - r_e0 ω = -κ V at rest in the decelerating frame
    omega = (rolling + kappa * rhs.V) / rhs.r_e0
    y[:, OMEGA] = np.where(ok[None, :], omega, 0.0).T
    return y, ok
