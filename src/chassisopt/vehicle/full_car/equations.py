"""Equations of motion of the full-car ride model, batched over designs.

State of one design (62 columns, column-major batches as :func:`~chassisopt.vehicle.integrate.integrate` keeps them)::

    0-21   q        generalised coordinates (assembly.COORDINATES), m / rad
    22-23  ψ_arm    yaw of the massless lower control arms, rad (first order)
    24-45  q̇        velocities
    46-49  ω        wheel-spin deviation from free rolling V / r_e0, rad/s (FL, FR, RL, RR)
    50-53  F_x      relaxed longitudinal slip force, N
    54-57  F_y      relaxed lateral (cornering) force, N
    58-61  F_f      Dahl friction of the dampers, N (extension sense)

Element forces ``f`` (compression or deflection sense, 36 of them in the rows of
``B``) give the generalised forces ``Q = -f B``; accelerations are
``(Q + G) / m`` with the shared diagonal mass ``m`` and gravity ``G``:

- suspension: preload + K δ + bump stop (δ > X_it) + rebound stop, the bilinear
  damper on the extension speed ``-δ̇`` (PHYSICS §1.2) and Dahl friction (§1.3);
- the 16 design bushings: progressive law (§1.1, ``X_max = X_it + range``) plus a
  Kelvin–Voigt damper ``c = η K / ω_ref``; the arm pivots: linear plus Kelvin–Voigt;
- LCA yaw: the massless arm's moment balance ``Σ ∂δ/∂ψ (F_el + c δ̇) = 0`` solved for ψ̇;
- tyres: ``F_n = max(0, C_z ρ + c_z ρ̇)`` with lift-off and rim contact, on the
  effective road plane (tandem cams): ``F_z = F_n cos β``, ``F_x,env = -F_n sin β``;
  slip ``σ_κ Ḟ_x + V F_x = -C_κ V_sx`` with ``V_sx = ẋ_wc - r_e0 ω + V Δρ / (3 r_e0)``
  (rolling radius ``R0 - ρ/3``), spin ``I_w ω̇ = -r_l F_x``; cornering
  ``σ_α Ḟ_y + V F_y = -C_α (ẏ_wc - V ψ_body)``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..components import _dahl_friction_rate, _damper_force, _progressive_spring_force
from ..reference_car import ReferenceCar
from .assembly import BUSHING, N_Q, PIVOT, SUSPENSION, TYRE_X, TYRE_Y, TYRE_Z, Assembly

__all__ = ["Designs", "RoadTable", "FullCarRHS", "STATE_NAMES", "N_STATES", "static_equilibrium"]

N_POS = N_Q + 2
V0 = N_POS  # first velocity column
OMEGA = slice(46, 50)
FX = slice(50, 54)
FY = slice(54, 58)
FF = slice(58, 62)
N_STATES = 62


def _state_names() -> tuple[str, ...]:
    from .assembly import COORDINATES, WHEELS

    return (COORDINATES + ("lca_yaw_left", "lca_yaw_right") + tuple(f"{c}_rate" for c in COORDINATES)
            + tuple(f"{w}_spin" for w in WHEELS) + tuple(f"{w}_slip_force" for w in WHEELS)
            + tuple(f"{w}_cornering_force" for w in WHEELS) + tuple(f"{w}_damper_friction" for w in WHEELS))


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
    cos β and sin β of the effective slope, four wheels each.
    """

    h: float
    values: np.ndarray
    duration: float
    speed: float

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


class FullCarRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of one event for a batch of designs.

    After every call the attributes ``element_force`` (n, 36, N),
    ``vertical_tyre_force`` (n, 4, N) and ``normal_tyre_force`` (n, 4, N) hold that
    call's values, for the output callback.

    The parameters were checked when the car and designs were set up, so the
    force laws are called through their unchecked kernels; a diverging row gives
    NaN or huge values in that row only, which the integrator flags.
    """

    def __init__(self, car: ReferenceCar, asm: Assembly, d: Designs, road: RoadTable) -> None:
        self.n = d.n
        self.road = road
        self.V = road.speed
        B = asm.B
        self.BT = np.ascontiguousarray(B.T)  # (24, 36)
        self.BT_vel = np.ascontiguousarray(B[:, :N_Q].T)  # (22, 36)
        self.B_q = np.ascontiguousarray(B[:, :N_Q])  # (36, 22)
        self.arm = asm.arm_yaw  # (16, 2)
        self.armT = np.ascontiguousarray(asm.arm_yaw.T)
        self.inv_m = 1.0 / asm.mass
        self.G = asm.gravity_force
        self.preload = asm.preload
        # suspension
        self.k_s = d.spring_stiffness
        self.bump_x = d.bump_engagement
        self.bump_i = d.bump_exponent
        self.bump_max = car.bump_stop_max_force
        self.bump_range = car.bump_stop_range
        self.bump_threshold = float(d.bump_engagement.min(initial=np.inf))
        self.rebound = (car.rebound_stop_engagement, car.rebound_stop_exponent, car.rebound_stop_max_force,
                        car.rebound_stop_engagement + car.rebound_stop_range)
        self.damper = (d.damper_bump_low_speed, d.damper_rebound_low_speed, d.damper_high_speed_ratio,
                       car.damper_knee_speed, car.damper_knee_smoothing, car.damper_sign_smoothing)
        self.f_c = np.array([car.front_damper_friction] * 2 + [car.rear_damper_friction] * 2)
        self.k0 = car.damper_presliding_stiffness
        # bushings
        omega_ref = 2.0 * np.pi * car.bushing_reference_frequency
        self.k_b = d.bushing_stiffness
        self.c_b = car.bushing_loss_factor * d.bushing_stiffness / omega_ref
        self.x_b = d.bushing_linear_limit
        self.i_b = d.bushing_exponent
        from ..reference_car import BUSHINGS

        self.fmax_b = np.tile([car.bushing(b)[1] for b in BUSHINGS], 2)
        self.range_b = car.bushing_progressive_range
        self.b_threshold = float(d.bushing_linear_limit.min(initial=np.inf))
        # yaw damping of the massless arms: Σ c (∂δ/∂ψ)²
        self.arm_damping = self.c_b @ (self.arm**2)  # (n, 2)
        if not np.all(self.arm_damping > 0):
            raise ValueError("FullCarRHS: the LCA bushings need Kelvin-Voigt damping (bushing_loss_factor > 0)")
        k_p = np.array([car.rear_arm_pivot_x_stiffness, car.rear_arm_pivot_z_stiffness] * 2)
        self.k_p = k_p
        self.c_p = car.bushing_loss_factor * k_p / omega_ref
        # tyres
        tyre = car.tyre
        self.c_z = tyre.vertical_stiffness
        self.d_z = tyre.vertical_damping
        self.rho_s = asm.static_tyre_deflection
        self.rho_bottom = tyre.unloaded_radius - car.rim_radius - car.bottoming_offset
        self.k_bottom = car.bottoming_stiffness
        self.r_e0 = tyre.unloaded_radius - self.rho_s / 3.0
        self.r_l = tyre.unloaded_radius - self.rho_s
        self.inv_iw = 1.0 / car.wheel_spin_inertia
        self.c_kappa = car.longitudinal_slip_stiffness
        self.sigma_x = car.longitudinal_relaxation_length
        self.c_alpha = car.cornering_stiffness
        self.sigma_y = car.lateral_relaxation_length
        self.element_force = np.zeros((self.n, B.shape[0]))
        self.vertical_tyre_force = np.zeros((self.n, 4))
        self.normal_tyre_force = np.zeros((self.n, 4))
        self._largest = np.fmax.reduce if self.n else (lambda a, axis=None: -np.inf)

    # -- pieces ------------------------------------------------------------------------
    def suspension_elastic(self, x: np.ndarray) -> np.ndarray:
        """Spring, bump and rebound stops (N, wheel-equivalent) at jounce ``x`` (m), shape (n, 4)."""
        force = self.k_s * x
        force += self.preload
        if self._largest(x, axis=None) > self.bump_threshold:
            rows, cols = np.nonzero(x > self.bump_x)
            xit = self.bump_x[rows, cols]
            force[rows, cols] += _progressive_spring_force(x[rows, cols], 0.0, xit, self.bump_i[rows, cols],
                                                           self.bump_max, xit + self.bump_range, 0.0, 0.0)
        if -self._largest(-x, axis=None) < -self.rebound[0]:
            rows, cols = np.nonzero(x < -self.rebound[0])
            force[rows, cols] += _progressive_spring_force(x[rows, cols], 0.0, *self.rebound, 0.0, 0.0)
        return force

    def bushing_elastic(self, x: np.ndarray) -> np.ndarray:
        """Elastic force (N) of the 16 design bushings at deflection ``x`` (m), shape (n, 16)."""
        force = self.k_b * x
        u = np.abs(x)
        if self._largest(u, axis=None) > self.b_threshold:
            rows, cols = np.nonzero(u > self.x_b)
            xit = self.x_b[rows, cols]
            force[rows, cols] += _progressive_spring_force(x[rows, cols], 0.0, xit, self.i_b[rows, cols],
                                                           self.fmax_b[cols], xit + self.range_b, 0.0, 0.0)
        return force

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        n = y.shape[0]
        pos = y[:, :N_POS]
        vel = y[:, V0:V0 + N_Q]
        delta = pos @ self.BT  # (n, 36)
        rate = vel @ self.BT_vel
        road = self.road.at(t)
        w, w_dot, cos_b, sin_b = road[0:4], road[4:8], road[8:12], road[12:16]

        f = self.element_force = np.empty((n, delta.shape[1]))
        # massless LCA yaw: moment balance of elastic + Kelvin-Voigt forces gives ψ̇
        fb = self.bushing_elastic(delta[:, BUSHING])
        rb = rate[:, BUSHING]
        moment = (fb + self.c_b * rb) @ self.arm  # (n, 2)
        psi_dot = -moment / self.arm_damping
        rb += psi_dot @ self.armT
        fb += self.c_b * rb
        f[:, BUSHING] = fb
        f[:, PIVOT] = self.k_p * delta[:, PIVOT] + self.c_p * rate[:, PIVOT]
        # suspension: compression-sense force = elastic - damper(extension speed) - friction
        x_s = delta[:, SUSPENSION]
        v_ext = -rate[:, SUSPENSION]
        fs = self.suspension_elastic(x_s)
        fs -= _damper_force(v_ext, *self.damper)
        fs -= y[:, FF]
        f[:, SUSPENSION] = fs
        # tyres
        rho = self.rho_s + w - delta[:, TYRE_Z]
        rho_dot = w_dot - rate[:, TYRE_Z]
        f_n = self.c_z * rho
        f_n += self.d_z * rho_dot
        np.maximum(f_n, 0.0, out=f_n)
        f_n *= rho > 0
        if self._largest(rho, axis=None) > self.rho_bottom:
            f_n += self.k_bottom * np.maximum(rho - self.rho_bottom, 0.0)
        self.normal_tyre_force = f_n
        f_z = f_n * cos_b
        self.vertical_tyre_force = f_z
        f[:, TYRE_Z] = -f_z
        f[:, TYRE_X] = f_n * sin_b
        f[:, TYRE_X] -= y[:, FX]
        f[:, TYRE_Y] = -y[:, FY]

        dy = np.empty_like(y)
        dy[:, :N_Q] = vel
        dy[:, N_Q:N_POS] = psi_dot
        acc = -(f @ self.B_q)
        acc += self.G
        acc *= self.inv_m
        dy[:, V0:V0 + N_Q] = acc
        fx = y[:, FX]
        dy[:, OMEGA] = (-self.inv_iw * self.r_l) * fx
        slip_speed = rate[:, TYRE_X] - self.r_e0 * y[:, OMEGA]
        slip_speed += (self.V / 3.0) * (rho - self.rho_s) / self.r_e0
        dy[:, FX] = -(self.V * fx + self.c_kappa * slip_speed) / self.sigma_x
        lateral = rate[:, TYRE_Y] - self.V * y[:, 5:6]
        dy[:, FY] = -(self.V * y[:, FY] + self.c_alpha * lateral) / self.sigma_y
        _dahl_friction_rate(y[:, FF], v_ext, self.f_c, self.k0, dy[:, FF])
        return dy


#: Coordinates solved in the static equilibrium: every one but body x, y and yaw, which
#: have no static stiffness (the car may stand anywhere on the plane), plus the arm yaws.
STATIC_UNKNOWNS = np.array([j for j in range(N_POS) if j not in (0, 1, 5)])


def _static_residual(rhs: FullCarRHS, pos: np.ndarray) -> np.ndarray:
    """Force residual (N, N·m) of the static unknowns at positions ``pos`` (n, 24), at rest."""
    y = np.zeros((pos.shape[0], N_STATES))
    y[:, :N_POS] = pos
    dy = rhs(0.0, y)
    r = np.empty((pos.shape[0], STATIC_UNKNOWNS.size))
    q_rows = STATIC_UNKNOWNS[STATIC_UNKNOWNS < N_Q]
    r[:, :q_rows.size] = dy[:, V0 + q_rows] / rhs.inv_m[q_rows]
    r[:, q_rows.size:] = dy[:, N_Q:N_POS] * rhs.arm_damping  # the arms' moments (-)
    return r


def static_equilibrium(rhs: FullCarRHS, *, tol: float = 1e-6, max_iter: int = 40) -> tuple[np.ndarray, np.ndarray]:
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
        r = _static_residual(rhs, pos)
        done |= np.all(np.abs(r) < tol, axis=1)
        done &= np.isfinite(r).all(axis=1)
        if done.all():
            break
        J = np.empty((n, k, k))
        for j, c in enumerate(STATIC_UNKNOWNS):
            shifted = pos.copy()
            shifted[:, c] += step
            J[:, :, j] = (_static_residual(rhs, shifted) - r) / step
        todo = ~done
        with np.errstate(all="ignore"):
            try:
                dx = np.linalg.solve(J[todo], -r[todo][:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:
                break
        update = pos[todo]
        update[:, STATIC_UNKNOWNS] += dx
        pos[todo] = update
    r = _static_residual(rhs, pos)
    done = np.all(np.abs(r) < tol, axis=1) & np.isfinite(pos).all(axis=1)
    return pos, done
