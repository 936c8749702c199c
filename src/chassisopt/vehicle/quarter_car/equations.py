"""Equations of the quarter car: per-design data, road table, batched right-hand side, statics.

The state of each design row is ``y = [z_body, v_body, z_wheel, v_wheel,
friction_force]`` (docs/physics.md §2.6–2.7); the laws come from
:mod:`chassisopt.vehicle.laws`. :class:`QuarterCarRHS` evaluates ``dy/dt`` for a
whole batch of designs at once; :class:`QuarterCarProblem` bundles it with what
:func:`~chassisopt.vehicle.integrate.integrate` needs.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..components import progressive_spring_force, progressive_spring_stiffness
from ..laws import dahl_rate, damper_force, spring_force, tyre_contact_force
from ..parameter import DesignArrays
from .parameters import QuarterCarParameters

__all__ = ["Designs", "RoadTable", "QuarterCarRHS", "QuarterCarProblem", "elastic_force", "static_travel"]


@dataclass(frozen=True)
class Designs(DesignArrays):
    """Per-design SI arrays of shape (n_designs,)."""

    stiffness: np.ndarray
    bump_engagement: np.ndarray
    bump_exponent: np.ndarray
    bump_low_speed: np.ndarray
    rebound_low_speed: np.ndarray
    high_speed_ratio: np.ndarray


@dataclass(frozen=True)
class RoadTable:
    """Effective road on a time grid of spacing ``h`` (half a time step): w, dw/dt, cos β.

    ``segments[i]`` holds ``(w_i, w_i+1 - w_i, ẇ_i, ẇ_i+1 - ẇ_i, cos_i, cos_i+1 - cos_i)``
    for the linear interpolation on ``[i h, (i+1) h]``: one list lookup a call.
    """

    h: float
    height: list[float]
    rate: list[float]
    cos_beta: list[float]
    duration: float
    speed: float

    def __post_init__(self) -> None:
        w, r, c = self.height, self.rate, self.cos_beta
        segments = [(w[i], w[i + 1] - w[i], r[i], r[i + 1] - r[i], c[i], c[i + 1] - c[i]) for i in range(len(w) - 1)]
        object.__setattr__(self, "segments", segments)

    def __getstate__(self) -> dict:
        # the segments are derived: rebuilt on unpickling rather than shipped to workers
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()


class QuarterCarRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of one condition for a batch of designs.

    After every call, ``tyre_force`` (N, shape (n_designs,)) holds the vertical
    tyre force of that call's state, which the output callback reads.

    The parameters were checked when the model and the designs were set up, so
    the force laws are called through their unchecked kernels. Nothing here
    raises on a diverging row: a NaN or huge state gives NaN or huge derivatives
    in that row only, and the integrator flags and freezes it after the step.
    """

    def __init__(self, p: QuarterCarParameters, d: Designs, static_travel: np.ndarray, road: RoadTable) -> None:
        self.road = road
        self.n = d.n
        self.x_static = static_travel
        self.x_static_zero = not static_travel.any()  # the default: every design rests at its design position
        self.k = d.stiffness
        self.bump_engagement = d.bump_engagement
        # per-design bump-stop data as rows, gathered in one go for the engaged rows
        self.bump_table = np.stack([d.bump_engagement, d.bump_exponent, d.bump_engagement + p.bump_stop_range],
                                   axis=1)
        self.bump_max_force = p.bump_stop_max_force
        self.bump_kb = p.bump_stop_beyond_max_stiffness
        self.bump_threshold = float(d.bump_engagement.min(initial=np.inf))
        self.rebound = (p.rebound_stop_engagement, p.rebound_stop_exponent, p.rebound_stop_max_force,
                        p.rebound_stop_engagement + p.rebound_stop_range)
        self.rebound_threshold = -p.rebound_stop_engagement
        self.damper = (d.bump_low_speed, d.rebound_low_speed, d.high_speed_ratio, p.damper_knee_speed,
                       p.damper_knee_smoothing, p.damper_sign_smoothing)
        self.f_c = p.damper_friction_force
        self.k0 = p.damper_presliding_stiffness
        self.preload = p.spring_preload
        self.inv_ms = 1.0 / p.sprung_mass
        self.inv_mu = 1.0 / p.unsprung_mass
        self.g = p.gravity
        self.c_z = p.tyre.vertical_stiffness
        self.d_z = p.tyre.vertical_damping
        self.rho_static = p.static_tyre_load / p.tyre.vertical_stiffness
        self.rho_bottom = p.tyre.unloaded_radius - p.rim_radius - p.bottoming_offset
        self.k_bottom = p.bottoming_stiffness
        self.inv_h = 1.0 / road.h
        self.last = len(road.height) - 1
        self.tyre_force = np.zeros(self.n)
        self._road_t = np.nan  # one-entry cache: RK4 asks for t + h/2 twice
        self._road_now = (0.0, 0.0, 1.0)
        # fmax/fmin ignore NaN, so a diverging row cannot hide the others from a test
        # on the whole batch (a reduction of 0 designs has no value: the lambdas stand in).
        self._largest = np.fmax.reduce if self.n else (lambda a: -np.inf)
        self._smallest = np.fmin.reduce if self.n else (lambda a: np.inf)

    def elastic_force(self, x: np.ndarray) -> np.ndarray:
        """Spring + stops, N, for jounce ``x`` from the design position (m)."""
        force = self.k * x
        # A stop law is exactly 0 up to its engagement (no smoothing here), so it is
        # evaluated on the engaged rows only: usually a handful, and a row's force
        # does not depend on which other rows are in the batch.
        if self._largest(x) > self.bump_threshold:
            rows = (x > self.bump_engagement).nonzero()[0]
            engagement, exponent, max_deflection = self.bump_table[rows].T
            force[rows] += spring_force(x[rows], 0.0, engagement, exponent, self.bump_max_force,
                                          max_deflection, 0.0, self.bump_kb)
        if self._smallest(x) < self.rebound_threshold:
            rows = (x < self.rebound_threshold).nonzero()[0]
            force[rows] += spring_force(x[rows], 0.0, *self.rebound, 0.0, 0.0)
        return force

    def road_at(self, t: float) -> tuple[float, float, float]:
        """Effective road height (m), its rate (m/s) and cos β at time ``t`` (s)."""
        if t == self._road_t:
            return self._road_now
        s = t * self.inv_h
        i = int(s)
        if i >= self.last:
            r = self.road
            now = r.height[-1], r.rate[-1], r.cos_beta[-1]
        elif i < 0:
            r = self.road
            now = r.height[0], r.rate[0], r.cos_beta[0]
        else:
            f = s - i
            w, dw, w_dot, dw_dot, cos_beta, dcos_beta = self.road.segments[i]
            now = w + f * dw, w_dot + f * dw_dot, cos_beta + f * dcos_beta
        self._road_t, self._road_now = t, now
        return now

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        z_b = y[:, 0]
        v_b = y[:, 1]
        z_w = y[:, 2]
        v_w = y[:, 3]
        f_f = y[:, 4]
        x = z_w - z_b
        if not self.x_static_zero:
            x += self.x_static
        v = v_b - v_w
        w, w_dot, cos_beta = self.road_at(t)

        f_susp = self.elastic_force(x)
        f_susp += self.preload
        f_susp -= damper_force(v, *self.damper)
        f_susp -= f_f

        rho = (self.rho_static + w) - z_w
        f_tyre = tyre_contact_force(rho, w_dot - v_w, self.c_z, self.d_z)
        if cos_beta != 1.0:  # 1 on a flat road
            f_tyre *= cos_beta
        if self._largest(rho) > self.rho_bottom:
            f_tyre += self.k_bottom * np.maximum(rho - self.rho_bottom, 0.0)
        self.tyre_force = f_tyre

        dy = np.empty_like(y)
        dy[:, 0:3:2] = y[:, 1:4:2]  # dz/dt = v, body and wheel
        acc = dy[:, 1]
        np.multiply(f_susp, self.inv_ms, acc)
        acc -= self.g
        acc = dy[:, 3]
        np.subtract(f_tyre, f_susp, acc)
        acc *= self.inv_mu
        acc -= self.g
        dahl_rate(f_f, v, self.f_c, self.k0, dy[:, 4])
        return dy


@dataclass
class QuarterCarProblem:
    """One condition set up for a batch of designs: what :func:`integrate` needs.

    Attributes
    ----------
    rhs : callable
        Batched ``rhs(t, y) -> dy``, ``y`` of shape (n_designs, 5); after each call
        ``rhs.tyre_force`` is the vertical tyre force (N) of that state.
    y0 : ndarray of shape (n_designs, 5)
        Static equilibrium (zeros: states are measured from it).
    duration : float, s
    time_step : float, s
    state_bound : ndarray of shape (5,)
    static_travel : ndarray of shape (n_designs,), m
        Static jounce from the design position.
    static_tyre_load : float, N
    ok : ndarray of shape (n_designs,) of bool
        False where no static equilibrium was found.
    """

    rhs: QuarterCarRHS
    parameter_set: QuarterCarParameters
    designs: Designs
    y0: np.ndarray
    duration: float
    time_step: float
    state_bound: np.ndarray
    static_travel: np.ndarray
    static_tyre_load: float
    ok: np.ndarray

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.time_step))

    def design_rhs(self, i: int):
        """Right-hand side of design ``i`` alone, ``f(t, y) -> dy`` with ``y`` of shape (5,).

        The batched right-hand side on a batch of that one design, wrapped for
        ``scipy.integrate.solve_ivp``: the same equations, never a second copy.
        After each call ``f.batch.tyre_force[0]`` is the tyre force (N).
        """
        one = QuarterCarRHS(self.parameter_set, self.designs.take(i), self.static_travel[i:i + 1], self.rhs.road)

        def f(t: float, y: np.ndarray) -> np.ndarray:
            return one(t, np.asarray(y, dtype=float).reshape(1, -1))[0]

        f.batch = one  # type: ignore[attr-defined]
        return f

    def signals(self, t: float, y: np.ndarray, dy: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Body acceleration (m/s²), dynamic tyre force (N) and travel (m) at state ``y``.

        Usable as the ``outputs`` callback of :func:`integrate`: with ``dy`` given it
        trusts that ``rhs(t, y)`` was the last call (the integrator's contract);
        without, it calls ``rhs`` itself.
        """
        if dy is None:
            dy = self.rhs(t, y)
        return {"body_acc": dy[:, 1].copy(), "tyre_force": self.rhs.tyre_force - self.static_tyre_load,
                "travel": y[:, 2] - y[:, 0]}


def elastic_force(p: QuarterCarParameters, d: Designs, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elastic force (N) and tangent stiffness (N/m) of spring and stops at jounce ``x`` (m).

    The checked laws of :mod:`~chassisopt.vehicle.components`: this runs at set-up, not in the
    right-hand side.

    Parameters
    ----------
    p : QuarterCarParameters
    d : Designs
    x : ndarray of shape (n_designs,), m
        Jounce from the design position.

    Returns
    -------
    force : ndarray of shape (n_designs,), N
    stiffness : ndarray of shape (n_designs,), N/m
    """
    bump = (d.bump_engagement, d.bump_exponent, p.bump_stop_max_force, d.bump_engagement + p.bump_stop_range)
    rebound = (p.rebound_stop_engagement, p.rebound_stop_exponent, p.rebound_stop_max_force,
               p.rebound_stop_engagement + p.rebound_stop_range)
    kb = p.bump_stop_beyond_max_stiffness
    up, down = np.maximum(x, 0.0), np.minimum(x, 0.0)
    force = (d.stiffness * x + progressive_spring_force(up, 0.0, *bump, beyond_max_stiffness=kb)
             + progressive_spring_force(down, 0.0, *rebound))
    stiffness = (d.stiffness + np.where(x > 0, progressive_spring_stiffness(up, 0.0, *bump, beyond_max_stiffness=kb), 0.0)
                 + np.where(x < 0, progressive_spring_stiffness(down, 0.0, *rebound), 0.0))
    return force, stiffness


def static_travel(p: QuarterCarParameters, d: Designs) -> tuple[np.ndarray, np.ndarray]:
    """Static jounce from the design position (m) by a row-wise Newton solve.

    The elastic law is increasing, convex in jounce and concave in rebound,
    so Newton from the linear solution converges monotonically. A row stops
    iterating once converged, so its result does not depend on the batch.

    Returns
    -------
    travel : ndarray of shape (n_designs,), m
        Static jounce from the design position.
    converged : ndarray of shape (n_designs,) of bool
    """
    target = p.sprung_mass * p.gravity - p.spring_preload
    x = np.full(d.n, target) / d.stiffness
    tol = 1e-10 * max(p.sprung_mass * p.gravity, 1.0)
    done = np.zeros(d.n, dtype=bool)
    for _ in range(100):
        force, stiffness = elastic_force(p, d, x)
        residual = force - target
        done |= np.abs(residual) <= tol
        if done.all():
            break
        x = np.where(done, x, x - residual / stiffness)
    return x, done
