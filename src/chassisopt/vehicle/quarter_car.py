"""The quarter car: the first built-in model (front corner of the C-segment car).

Two masses on a vertical line (PHYSICS §2.6–2.7):

- the sprung body (``m_s``, a quarter of the sprung mass, front) carried by the
  suspension: a linear spring with progressive bump and rebound stops (seed
  eq. 2, PHYSICS §1.1), a bilinear damper with a fixed knee speed (§1.2) and
  Dahl damper friction (§1.3, model 2) in parallel;
- the wheel (``m_u``) on the tyre: a radial spring and damper with lift-off on
  the effective road of Schmeitz's tandem elliptical cams (§1.6, option 4), with
  rim contact (bottoming) for deep potholes.

States (one row per design), displacements from static equilibrium, z up::

    y = [z_body, v_body, z_wheel, v_wheel, friction_force]

Suspension travel (jounce, compression positive) from the design position is
``x = x_static + z_wheel - z_body``; its extension velocity is
``v = v_body - v_wheel`` (``v > 0`` rebound, as the damper law expects)::

    F_susp = F_preload + F_elastic(x) - F_damper(v) - F_friction     (up on the body)
    m_s a_body  =  F_susp - m_s g
    m_u a_wheel = -F_susp + F_tyre - m_u g
    dF_friction/dt = k0 v (1 - F_friction/F_c sign v)

with ``F_tyre = cos β · max(0, C_z ρ + c_z ρ̇) + k_bottom max(0, ρ - ρ_bottom)``,
``ρ = ρ_static + w(V t) - z_wheel`` and ``w``, ``tan β`` the effective road
height and slope, precomputed once per condition on a grid of half time steps.

Ride height: ``spring_preload`` is the spring force at the design position. By
default it equals the sprung weight, i.e. the spring seat is set so that every
design rests at the design position with its test load (the usual assumption
when spring rates are optimised). A different preload (or mass) makes the car
settle elsewhere; the static travel is then solved per design with the
nonlinear law, bump stop included (vectorised Newton).

Random road: the same cams filter the ISO 8608 profile (left track); the
profile is faded in over the first metres so the run starts from rest, and the
start is discarded.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from ..errors import ConfigError
from ..simulate.base import FAILED, OK, Condition, Evaluation, Index, Model
from ..space import DesignSpace, Variable
from .comfort import weighted_rms
from .components import (
    _dahl_friction_rate,
    _damper_force,
    _progressive_spring_force,
    damper_damping,
    progressive_spring_force,
    progressive_spring_stiffness,
)
from .integrate import integrate
from .road import cleat, iso8608_profile, pothole
from .tyre import TyreVertical, _point_contact_force
from .parameter import parameter as _p

__all__ = ["QuarterCar", "QuarterCarParameters", "QuarterCarModes", "QuarterCarProblem", "STATE_NAMES"]

#: Bumped when the equations change, so a study store never mixes results of two versions.
EQUATIONS_VERSION = 1

STATE_NAMES = ("z_body", "v_body", "z_wheel", "v_wheel", "friction_force")



@dataclass(frozen=True)
class QuarterCarParameters:
    """Fixed (non-design) data of the quarter car; SI units throughout.

    Every field carries ``unit`` and ``source`` in its metadata
    (``dataclasses.fields(QuarterCarParameters)``); source tags follow PHYSICS.md:
    [S] cited source, [C] computed, [E] engineering estimate, [M] formula from memory.

    Parameters
    ----------
    sprung_mass : float, kg
        Front-corner sprung mass, 1180 kg × 0.60 / 2 [C/E, PHYSICS §2.6–2.7].
    unsprung_mass : float, kg
        Front unsprung mass per corner, 38–42 kg [S/E, §2.6].
    gravity : float, m/s²
        [S].
    tyre : TyreVertical
        205/55 R16: R0 0.316 m, C_z 230 kN/m, c_z 100 N·s/m, cam factors 1/1/1.8/0.8 [§1.6].
    rim_radius : float, m
        16 in / 2 = 0.2032 m [C].
    bottoming_offset : float, m
        Rim contact starts when the tyre deflection reaches R0 - rim_radius - offset
        (MF6.1 BOTTOM_OFFST) [S, §1.6].
    bottoming_stiffness : float, N/m
        MF6.1 BOTTOM_STIFF [S, §1.6].
    spring_preload : float, N
        Spring force at the design position; default the sprung weight
        354 × 9.81 N (design ride height at test load) [C].
    bump_stop_max_force : float, N
        ``F_max`` of the bump stop, 6–12 kN [E, §1.1].
    bump_stop_range : float, m
        ``X_max - X_it`` (full bumper compression), 20–30 mm [E, §1.1].
    bump_stop_beyond_max_stiffness : float, N/m
        Extra stiffness beyond ``X_max`` (the law continues along its tangent) [E].
    rebound_stop_engagement, rebound_stop_range, rebound_stop_max_force, rebound_stop_exponent
        Rebound (top-out) stop, same law on the extension side, fixed [E].
    damper_bump_low_speed, damper_rebound_low_speed : float, N·s/m
        Reference low-speed slopes c_bl, c_rl at the wheel (front: 900–1500, 2500–3500) [E, §1.2].
    damper_high_speed_ratio : float, -
        Reference r_h, 0.3–0.5 [E, §1.2].
    damper_knee_speed : float, m/s
        V0, 0.1–0.2 [E, §1.2].
    damper_knee_smoothing, damper_sign_smoothing : float, m/s
        Softplus and tanh regularisation of the knee and of the bump/rebound
        switch, 0.01 and 1e-3 [E, §1.2].
    damper_friction_force : float, N
        Coulomb level F_c of the strut (seal + guide), 60–100 N straight running [E, §1.3].
    damper_presliding_stiffness : float, N/m
        Dahl k0, 50–300 N/mm [E, §1.3]; the low end, 50 N/mm, keeps the explicit
        step stable with margin (see :class:`QuarterCar`).
    cleat_length, cleat_height : float, m
        100 × 25 mm [S, seed paper].
    pothole_length, pothole_depth : float, m
        0.5 m × 0.06 m [E, §2.3; geometry not given by the paper].
    road_class : str
        ISO 8608 class of ``rough_60``; "C" (see the class notes in :class:`QuarterCar`) [E].
    road_seed : int
        Seed of the random-road phases: the same road for every design.
    track_width : float, m
        Front track for the left/right coherence of the synthesis (left track used) [E, §2.6].
    road_fade_in : float, m
        Raised-cosine fade-in of the random profile [E].
    obstacle_lead_time : float, s
        Time from the start to the first cam contact with the obstacle [E].
    obstacle_duration : float, s
        Simulated time of an obstacle event (also its index window) [E].
    rough_road_duration : float, s
        Simulated time on the random road, discarded start included [E].
    rough_road_discard : float, s
        Start excluded from the rough-road indexes (fade-in and Wk filter transient) [E].
    time_step : float, s
        RK4 step [C: converged to < 1 %, see the tests].
    sample_rate : float, Hz
        Sampling of the rough-road body acceleration for the Wk filter (>= 1 kHz, §1.4).
    road_grid_spacing : float, m
        Grid of the tandem-cam filter (1 mm for sharp cleats) [C].
    position_bound, velocity_bound : float, m, m/s
        A state beyond these (from static) is a diverged run [E].
    friction_bound_factor : float, -
        A friction state beyond this times F_c is a diverged run (Dahl stays within F_c).
    """

    sprung_mass: float = _p(354.0, "kg", "C/E", "front-corner sprung mass")
    unsprung_mass: float = _p(40.0, "kg", "S/E", "front unsprung mass")
    gravity: float = _p(9.81, "m/s^2", "S", "gravitational acceleration")
    tyre: TyreVertical = _p(TyreVertical(), "-", "E/S", "205/55 R16 vertical and enveloping data")
    rim_radius: float = _p(0.2032, "m", "C", "rim radius, 16 in / 2")
    bottoming_offset: float = _p(0.01, "m", "S", "MF6.1 BOTTOM_OFFST")
    bottoming_stiffness: float = _p(2e6, "N/m", "S", "MF6.1 BOTTOM_STIFF")
    spring_preload: float = _p(354.0 * 9.81, "N", "C", "spring force at the design position")
    bump_stop_max_force: float = _p(8000.0, "N", "E", "bump stop F_max")
    bump_stop_range: float = _p(0.025, "m", "E", "bump stop X_max - X_it")
    bump_stop_beyond_max_stiffness: float = _p(0.0, "N/m", "E", "extra stiffness beyond X_max")
    rebound_stop_engagement: float = _p(0.080, "m", "E", "rebound travel to the rebound stop")
    rebound_stop_range: float = _p(0.025, "m", "E", "rebound stop X_max - X_it")
    rebound_stop_max_force: float = _p(8000.0, "N", "E", "rebound stop F_max")
    rebound_stop_exponent: float = _p(3.0, "-", "E", "rebound stop exponent")
    damper_bump_low_speed: float = _p(1200.0, "N*s/m", "E", "reference c_bl at the wheel")
    damper_rebound_low_speed: float = _p(3000.0, "N*s/m", "E", "reference c_rl at the wheel")
    damper_high_speed_ratio: float = _p(0.35, "-", "E", "reference r_h")
    damper_knee_speed: float = _p(0.13, "m/s", "E", "knee speed V0")
    damper_knee_smoothing: float = _p(0.01, "m/s", "E", "softplus width of the knee")
    damper_sign_smoothing: float = _p(1e-3, "m/s", "E", "tanh width of the bump/rebound switch")
    damper_friction_force: float = _p(80.0, "N", "E", "Coulomb friction F_c of the strut")
    damper_presliding_stiffness: float = _p(50e3, "N/m", "E", "Dahl pre-sliding stiffness k0")
    cleat_length: float = _p(0.100, "m", "S", "cleat length along the track")
    cleat_height: float = _p(0.025, "m", "S", "cleat height")
    pothole_length: float = _p(0.5, "m", "E", "pothole length along the track")
    pothole_depth: float = _p(0.06, "m", "E", "pothole depth")
    road_class: str = _p("C", "-", "E", "ISO 8608 class of the rough road")
    road_seed: int = _p(0, "-", "E", "seed of the random-road phases")
    track_width: float = _p(1.50, "m", "E", "front track")
    road_fade_in: float = _p(10.0, "m", "E", "fade-in length of the random profile")
    obstacle_lead_time: float = _p(0.05, "s", "E", "time before the first obstacle contact")
    obstacle_duration: float = _p(1.5, "s", "E", "simulated time of an obstacle event")
    rough_road_duration: float = _p(30.0, "s", "E", "simulated time on the rough road (500 m at 60 km/h)")
    rough_road_discard: float = _p(3.0, "s", "E", "start excluded from the rough-road indexes")
    time_step: float = _p(5e-4, "s", "C", "RK4 step")
    sample_rate: float = _p(1000.0, "Hz", "S", "rough-road acceleration sampling (ISO 2631 filter)")
    road_grid_spacing: float = _p(1e-3, "m", "C", "grid of the tandem-cam road filter")
    position_bound: float = _p(1.0, "m", "E", "divergence bound on displacements")
    velocity_bound: float = _p(100.0, "m/s", "E", "divergence bound on velocities")
    friction_bound_factor: float = _p(5.0, "-", "E", "divergence bound on the friction state / F_c")

    def __post_init__(self) -> None:
        where = "QuarterCarParameters"
        if not isinstance(self.tyre, TyreVertical):
            raise ConfigError(f"{where}: tyre must be a TyreVertical, got {type(self.tyre).__name__}")
        if not isinstance(self.road_class, str):
            raise ConfigError(f"{where}: road_class must be an ISO 8608 class letter, got {self.road_class!r}")
        if isinstance(self.road_seed, bool) or not isinstance(self.road_seed, (int, np.integer)):
            raise ConfigError(f"{where}: road_seed must be an integer, got {self.road_seed!r}")
        for f in fields(self):
            if f.name in ("tyre", "road_class", "road_seed"):
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{where}: {f.name} must be a number in {f.metadata['unit']}, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ConfigError(f"{where}: {f.name} must be finite and >= 0 {f.metadata['unit']}, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        positive = ("sprung_mass", "unsprung_mass", "time_step", "sample_rate", "road_grid_spacing",
                    "obstacle_duration", "rough_road_duration", "damper_knee_speed", "damper_friction_force",
                    "damper_presliding_stiffness", "bump_stop_range", "rebound_stop_range",
                    "position_bound", "velocity_bound", "friction_bound_factor", "cleat_length", "pothole_length")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(f"{where}: {name} must be > 0, got {getattr(self, name)!r}")
        if self.rebound_stop_exponent < 1:
            raise ConfigError(f"{where}: rebound_stop_exponent must be >= 1, got {self.rebound_stop_exponent!r}")
        if self.rough_road_discard >= self.rough_road_duration:
            raise ConfigError(f"{where}: rough_road_discard ({self.rough_road_discard:g} s) must be shorter than "
                              f"rough_road_duration ({self.rough_road_duration:g} s)")
        ratio = 1.0 / (self.sample_rate * self.time_step)
        if self.sample_rate < 1000.0 or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ConfigError(f"{where}: sample_rate must be >= 1000 Hz and 1/time_step ({1 / self.time_step:g} Hz) "
                              f"divided by an integer, got {self.sample_rate:g} Hz")

    def evolve(self, **changes: object) -> "QuarterCarParameters":
        """A copy with *changes* applied (and validated)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def to_dict(self) -> dict:
        """JSON-serialisable form (the tyre as a nested dict)."""
        return asdict(self)

    @property
    def static_tyre_load(self) -> float:
        """Static wheel load (m_s + m_u) g, N."""
        return (self.sprung_mass + self.unsprung_mass) * self.gravity


# ------------------------------------------------------------------------------ conditions

_OBSTACLE_INDEXES = (
    Index("body_acc_pp", "m/s^2", "min", "body vertical acceleration, peak to peak"),
    Index("tyre_force_rms", "N", "min", "RMS of the dynamic tyre force F_z - F_z,static (road holding)"),
    Index("travel_max", "m", "min", "maximum |suspension travel| from static (working space)"),
)
_ROUGH_INDEXES = (
    Index("body_acc_weighted_rms", "m/s^2", "min", "ISO 2631-1 Wk-weighted RMS body vertical acceleration"),
    Index("tyre_force_rms", "N", "min", "RMS of the dynamic tyre force F_z - F_z,static (road holding)"),
    Index("travel_max", "m", "min", "maximum |suspension travel| from static (working space)"),
)
_CONDITIONS = (
    ("cleat_30", "cleat", 30.0),
    ("cleat_50", "cleat", 50.0),
    ("pothole_40", "pothole", 40.0),
    ("pothole_80", "pothole", 80.0),
    ("pothole_120", "pothole", 120.0),
    ("rough_60", "rough", 60.0),
)


def _variables() -> tuple[Variable, ...]:
    return (
        Variable("spring_stiffness", 10.0, 45.0, 24.13, "N/mm", "spring wheel rate K", 1000.0),
        Variable("bump_stop_engagement", 30.0, 90.0, 60.0, "mm", "free travel to the bump stop X_it", 1e-3),
        Variable("bump_stop_exponent", 1.5, 4.0, 3.0, "-", "bump stop exponent i", 1.0),
        Variable("damper_bump_low_speed_ratio", 0.5, 2.0, 1.0, "-", "c_bl / reference c_bl", 1.0),
        Variable("damper_rebound_low_speed_ratio", 0.5, 2.0, 1.0, "-", "c_rl / reference c_rl", 1.0),
        Variable("damper_high_speed_ratio", 0.5, 2.0, 1.0, "-", "r_h / reference r_h", 1.0),
    )


# ------------------------------------------------------------------------------ designs

@dataclass(frozen=True)
class _Designs:
    """Per-design SI arrays of shape (n_designs,)."""

    stiffness: np.ndarray
    bump_engagement: np.ndarray
    bump_exponent: np.ndarray
    bump_low_speed: np.ndarray
    rebound_low_speed: np.ndarray
    high_speed_ratio: np.ndarray

    @property
    def n(self) -> int:
        return self.stiffness.shape[0]

    def take(self, i: int) -> "_Designs":
        """Design ``i`` as a batch of one."""
        return _Designs(*(np.asarray(getattr(self, f.name))[i:i + 1] for f in fields(self)))


@dataclass(frozen=True)
class QuarterCarModes:
    """Modes of the quarter car linearised about static equilibrium (friction left out).

    Attributes
    ----------
    undamped_frequency : ndarray of shape (n_designs, 2), Hz
        Columns: body (bounce), wheel (hop).
    damped_frequency : ndarray of shape (n_designs, 2), Hz
        ``|Im λ| / 2π`` of the 4x4 state matrix (0 for an overdamped mode).
    damping_ratio : ndarray of shape (n_designs, 2), -
        ``-(λ1 + λ2) / (2 sqrt(λ1 λ2))`` of each eigenvalue pair (``-Re λ/|λ|``
        for a complex pair).
    """

    undamped_frequency: np.ndarray
    damped_frequency: np.ndarray
    damping_ratio: np.ndarray
    modes: tuple[str, str] = ("body", "wheel")


@dataclass(frozen=True)
class _RoadTable:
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


class _QuarterCarRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of one condition for a batch of designs.

    After every call, ``tyre_force`` (N, shape (n_designs,)) holds the vertical
    tyre force of that call's state, which the output callback reads.

    The parameters were checked when the model and the designs were set up, so
    the force laws are called through their unchecked kernels. Nothing here
    raises on a diverging row: a NaN or huge state gives NaN or huge derivatives
    in that row only, and the integrator flags and freezes it after the step.
    """

    def __init__(self, p: QuarterCarParameters, d: _Designs, static_travel: np.ndarray, road: _RoadTable) -> None:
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
            force[rows] += _progressive_spring_force(x[rows], 0.0, engagement, exponent, self.bump_max_force,
                                                     max_deflection, 0.0, self.bump_kb)
        if self._smallest(x) < self.rebound_threshold:
            rows = (x < self.rebound_threshold).nonzero()[0]
            force[rows] += _progressive_spring_force(x[rows], 0.0, *self.rebound, 0.0, 0.0)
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
        f_susp -= _damper_force(v, *self.damper)
        f_susp -= f_f

        rho = (self.rho_static + w) - z_w
        f_tyre = _point_contact_force(rho, w_dot - v_w, self.c_z, self.d_z)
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
        _dahl_friction_rate(f_f, v, self.f_c, self.k0, dy[:, 4])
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

    rhs: _QuarterCarRHS
    parameter_set: QuarterCarParameters
    designs: _Designs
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
        one = _QuarterCarRHS(self.parameter_set, self.designs.take(i), self.static_travel[i:i + 1], self.rhs.road)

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


class QuarterCar(Model):
    """Quarter car of the front corner: 6 design variables, 6 running conditions.

    Parameters
    ----------
    parameters : QuarterCarParameters, optional
        Fixed data; default the C-segment front corner of PHYSICS §2.6.

    Notes
    -----
    Design variables (``space``): ``spring_stiffness`` (N/mm, wheel rate),
    ``bump_stop_engagement`` (mm, free jounce travel from the design position to
    the bump stop), ``bump_stop_exponent`` (-), and three ratios multiplying the
    reference damper curve: ``damper_bump_low_speed_ratio``,
    ``damper_rebound_low_speed_ratio``, ``damper_high_speed_ratio``.

    Running conditions: ``cleat_30``, ``cleat_50`` (100 × 25 mm cleat),
    ``pothole_40``, ``pothole_80``, ``pothole_120`` (0.5 m × 60 mm) with indexes
    ``body_acc_pp``, ``tyre_force_rms``, ``travel_max``; ``rough_60`` (ISO 8608)
    with ``body_acc_weighted_rms``, ``tyre_force_rms``, ``travel_max``. All
    indexes are minimised and in SI units.

    Road class: "C" by default. The paper does not give it (PHYSICS §2.3: B/C).
    On class C the body sees about 1 m/s² weighted, and the travel reaches the
    bump stop for short engagements, so the bump-stop variables act on the rough
    road too; class B (half the amplitude) is a smooth road where friction
    dominates the differences. Change it with ``road_class``.

    Time step: 0.5 ms. Halving it changes no index by more than 0.5 % over the
    design space (pothole_120 is the worst case). The stiffest state is the Dahl
    friction, which relaxes at ``k0 |v| / F_c``: RK4 is stable for a suspension
    speed ``|v| < 2.785 F_c / (k0 dt)`` = 8.9 m/s with the defaults, against at
    most 4 m/s seen in the design space (pothole_40). Raising ``k0`` or lowering
    ``F_c`` narrows that margin; a run that breaks it is a failed row ("diverged
    at t = ... (state bound exceeded: friction_force ...)"), never a number.
    Peak-to-peak values are taken over every step (2 kHz).
    """

    name = "quarter_car"
    #: Designs per call. The right-hand side is some 55 NumPy calls on arrays of n_designs, so
    #: the fixed cost of a call dominates below about a thousand designs: one call on 1000
    #: designs runs 1.6x the designs/s of 500 and 8x that of 64, on cleat_30 and rough_60
    #: alike (benchmarks/bench_simulate.py --batch-sizes). The engine caps the batch at
    #: the designs per worker anyway. Memory: rough_60 keeps 30 001 acceleration samples a
    #: design, 240 MB at 1000 designs.
    preferred_batch_size = 1000

    def __init__(self, parameters: QuarterCarParameters | None = None) -> None:
        if parameters is None:
            parameters = QuarterCarParameters()
        if not isinstance(parameters, QuarterCarParameters):
            raise ConfigError(f"QuarterCar: parameters must be QuarterCarParameters, got {type(parameters).__name__}")
        self.parameter_set = parameters
        self.space = DesignSpace(_variables())
        self.conditions = tuple(self._condition(name, kind, speed) for name, kind, speed in _CONDITIONS)
        self._roads: dict[str, _RoadTable] = {}

    def _condition(self, name: str, kind: str, speed: float) -> Condition:
        p = self.parameter_set
        if kind == "cleat":
            extra = {"length": p.cleat_length, "height": p.cleat_height, "duration": p.obstacle_duration}
            text = f"{p.cleat_length * 1e3:g} x {p.cleat_height * 1e3:g} mm cleat at {speed:g} km/h"
        elif kind == "pothole":
            extra = {"length": p.pothole_length, "depth": p.pothole_depth, "duration": p.obstacle_duration}
            text = f"{p.pothole_length:g} m x {p.pothole_depth * 1e3:g} mm pothole at {speed:g} km/h"
        else:
            extra = {"road_class": p.road_class, "road_seed": p.road_seed, "duration": p.rough_road_duration,
                     "discard": p.rough_road_discard}
            text = f"ISO 8608 class {p.road_class} road at {speed:g} km/h (seed {p.road_seed})"
        indexes = _ROUGH_INDEXES if kind == "rough" else _OBSTACLE_INDEXES
        return Condition(name, indexes, text, {"kind": kind, "speed_kmh": speed, **extra})

    def parameters(self) -> dict:
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict()}

    def cost(self, condition: str) -> float:
        """Relative CPU cost of one design in *condition*: the number of time steps it takes.

        Every step costs the same four right-hand-side calls, so the simulated time
        over the step ranks the conditions (with the defaults 3000 for an obstacle,
        60000 for ``rough_60``); the Wk filter of the rough road adds little.

        Raises
        ------
        chassisopt.errors.ConfigError
            If *condition* is not one of :attr:`conditions`.
        """
        duration = float(self.condition(condition).parameters["duration"])
        return float(round(duration / self.parameter_set.time_step))

    # -- designs -----------------------------------------------------------------------
    def _designs(self, X: np.ndarray) -> _Designs:
        si = self.space.to_si(X)
        p = self.parameter_set
        col = {name: np.ascontiguousarray(si[:, j]) for j, name in enumerate(self.space.names)}
        return _Designs(
            stiffness=col["spring_stiffness"],
            bump_engagement=col["bump_stop_engagement"],
            bump_exponent=col["bump_stop_exponent"],
            bump_low_speed=col["damper_bump_low_speed_ratio"] * p.damper_bump_low_speed,
            rebound_low_speed=col["damper_rebound_low_speed_ratio"] * p.damper_rebound_low_speed,
            high_speed_ratio=col["damper_high_speed_ratio"] * p.damper_high_speed_ratio,
        )

    def _elastic(self, d: _Designs, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elastic force (N) and tangent stiffness (N/m) at jounce ``x`` (m)."""
        p = self.parameter_set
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

    def _static_travel(self, d: _Designs) -> tuple[np.ndarray, np.ndarray]:
        """Static jounce from the design position (m) by a row-wise Newton solve.

        The elastic law is increasing, convex in jounce and concave in rebound,
        so Newton from the linear solution converges monotonically. A row stops
        iterating once converged, so its result does not depend on the batch.
        """
        p = self.parameter_set
        target = p.sprung_mass * p.gravity - p.spring_preload
        x = np.full(d.n, target) / d.stiffness
        tol = 1e-10 * max(p.sprung_mass * p.gravity, 1.0)
        done = np.zeros(d.n, dtype=bool)
        for _ in range(100):
            force, stiffness = self._elastic(d, x)
            residual = force - target
            done |= np.abs(residual) <= tol
            if done.all():
                break
            x = np.where(done, x, x - residual / stiffness)
        return x, done

    # -- linear analysis -----------------------------------------------------------------
    def linearised_modes(self, X: np.ndarray) -> QuarterCarModes:
        """Natural frequencies and damping of the model linearised about static equilibrium.

        Spring: tangent stiffness of the nonlinear law at the static travel; damper:
        its slope at rest (``(c_bl + c_rl)/2`` for the smoothed bilinear law, the
        equivalent damping of a small symmetric oscillation); tyre: ``C_z`` and
        ``c_z``. Damper friction is left out (linearised about rest, the Dahl
        element is a stiff pre-sliding spring; these are the sliding modes).

        Parameters
        ----------
        X : ndarray of shape (n_designs, 6)
            Designs in the variables' units.

        Returns
        -------
        QuarterCarModes
            Arrays of shape (n_designs, 2): body (bounce) then wheel (hop).
        """
        X = self.space.validate(X)
        p = self.parameter_set
        d = self._designs(X)
        x_s, _ = self._static_travel(d)
        _, k_s = self._elastic(d, x_s)
        c_s = damper_damping(np.zeros(d.n), d.bump_low_speed, d.rebound_low_speed, d.high_speed_ratio,
                             p.damper_knee_speed, knee_smoothing=p.damper_knee_smoothing,
                             sign_smoothing=p.damper_sign_smoothing)
        k_t, c_t = p.tyre.vertical_stiffness, p.tyre.vertical_damping
        m_s, m_u = p.sprung_mass, p.unsprung_mass
        n = d.n
        K = np.zeros((n, 2, 2))
        K[:, 0, 0], K[:, 0, 1], K[:, 1, 0], K[:, 1, 1] = k_s, -k_s, -k_s, k_s + k_t
        C = np.zeros((n, 2, 2))
        C[:, 0, 0], C[:, 0, 1], C[:, 1, 0], C[:, 1, 1] = c_s, -c_s, -c_s, c_s + c_t
        inv_m = np.array([1.0 / m_s, 1.0 / m_u])[None, :, None]
        A = np.zeros((n, 4, 4))
        A[:, 0:2, 2:4] = np.eye(2)
        A[:, 2:4, 0:2] = -inv_m * K
        A[:, 2:4, 2:4] = -inv_m * C
        # undamped: eigenvalues of M^-1 K (2x2, closed form)
        mk = inv_m * K
        tr = mk[:, 0, 0] + mk[:, 1, 1]
        det = mk[:, 0, 0] * mk[:, 1, 1] - mk[:, 0, 1] * mk[:, 1, 0]
        disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
        omega2 = np.stack([tr / 2 - disc, tr / 2 + disc], axis=1)
        undamped = np.sqrt(omega2) / (2 * np.pi)
        lam = np.linalg.eigvals(A)
        order = np.argsort(np.abs(lam), axis=1)
        lam = np.take_along_axis(lam, order, axis=1)
        pairs = lam.reshape(n, 2, 2)
        omega_n = np.sqrt(np.real(pairs[:, :, 0] * pairs[:, :, 1]))
        zeta = -np.real(pairs[:, :, 0] + pairs[:, :, 1]) / (2 * omega_n)
        damped = np.abs(np.imag(pairs[:, :, 0])) / (2 * np.pi)
        return QuarterCarModes(undamped, damped, zeta)

    # -- simulation --------------------------------------------------------------------
    def problem(self, X: np.ndarray, condition: str) -> QuarterCarProblem:
        """Set up the equations of *condition* for designs ``X`` (validated)."""
        X = self.space.validate(X)
        cond = self.condition(condition)
        return self._problem(self._designs(X), cond)

    def _problem(self, d: _Designs, cond: Condition) -> QuarterCarProblem:
        p = self.parameter_set
        road = self._road(cond)
        x_s, ok = self._static_travel(d)
        rhs = _QuarterCarRHS(p, d, x_s, road)
        bound = np.array([p.position_bound, p.velocity_bound, p.position_bound, p.velocity_bound,
                          p.friction_bound_factor * p.damper_friction_force])
        return QuarterCarProblem(rhs=rhs, parameter_set=p, designs=d, y0=np.zeros((d.n, 5)), duration=road.duration, time_step=p.time_step,
                                 state_bound=bound, static_travel=x_s, static_tyre_load=p.static_tyre_load, ok=ok)

    def _road(self, cond: Condition) -> _RoadTable:
        """Effective road of *cond* on the half-step time grid; computed once, then cached."""
        if cond.name in self._roads:
            return self._roads[cond.name]
        p = self.parameter_set
        kind = cond.parameters["kind"]
        speed = cond.parameters["speed_kmh"] / 3.6
        tyre = p.tyre
        spacing = float(tyre.cam_spacing(p.static_tyre_load))
        reach = tyre.cam_half_length + 0.5 * spacing
        duration = p.rough_road_duration if kind == "rough" else p.obstacle_duration
        dx = p.road_grid_spacing
        x_end = speed * duration + 2 * reach + 1.0
        x = np.arange(-(reach + 0.5), x_end, dx)
        if kind == "cleat":
            z = cleat(x, start=speed * p.obstacle_lead_time + reach, length=p.cleat_length, height=p.cleat_height)
        elif kind == "pothole":
            z = pothole(x, start=speed * p.obstacle_lead_time + reach, length=p.pothole_length, depth=p.pothole_depth)
        else:
            z, _ = iso8608_profile(x, p.road_class, track_width=p.track_width, rng=p.road_seed)
            fade = np.clip(x / p.road_fade_in, 0.0, 1.0) if p.road_fade_in > 0 else np.ones_like(x)
            z = z * 0.5 * (1.0 - np.cos(np.pi * fade))
        w, tan_beta = tyre.effective_road(x, z, p.static_tyre_load)
        # On the grid the cams' lowest points sit up to dx/2 off the grid points, which
        # lowers a flat road by h(dx/2) (~1e-7 m); remove that bias so that the start
        # is an exact static equilibrium.
        flat, _ = tyre.effective_road(x[:64], np.zeros(64), p.static_tyre_load)
        w = w - flat[32]
        dw_dx = np.gradient(w, dx)
        h = 0.5 * p.time_step
        t = np.arange(0.0, duration + 2 * h + 1e-12, h)
        xt = speed * t
        table = _RoadTable(
            h=h,
            height=np.interp(xt, x, w).tolist(),
            rate=(speed * np.interp(xt, x, dw_dx)).tolist(),
            cos_beta=(1.0 / np.sqrt(1.0 + np.interp(xt, x, tan_beta) ** 2)).tolist(),
            duration=duration,
            speed=speed,
        )
        self._roads[cond.name] = table
        return table

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        p = self.parameter_set
        d = self._designs(X)
        prob = self._problem(d, condition)
        rough = condition.parameters["kind"] == "rough"
        n = d.n
        rhs = prob.rhs
        f_static = prob.static_tyre_load
        acc_max = np.full(n, -np.inf)
        acc_min = np.full(n, np.inf)
        sumsq = np.zeros(n)
        travel_max = np.zeros(n)
        count = [0]
        start = p.rough_road_discard if rough else 0.0

        def reduce(t: float, y: np.ndarray, dy: np.ndarray) -> None:
            if t < start - 1e-12:
                return
            if not rough:  # the rough road's first index is the weighted RMS, from the history
                a = dy[:, 1]
                np.maximum(acc_max, a, out=acc_max)
                np.minimum(acc_min, a, out=acc_min)
            f = rhs.tyre_force - f_static
            f *= f
            np.add(sumsq, f, sumsq)
            travel = y[:, 2] - y[:, 0]
            np.abs(travel, travel)
            np.maximum(travel_max, travel, out=travel_max)
            count[0] += 1

        if rough:
            def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> dict[str, np.ndarray]:
                reduce(t, y, dy)
                return {"body_acc": dy[:, 1]}
            every = int(round(1.0 / (p.sample_rate * p.time_step)))
        else:
            def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> None:
                reduce(t, y, dy)
            every = 1

        res = integrate(rhs, prob.y0, dt=p.time_step, n_steps=prob.n_steps, outputs=outputs,
                        record_every=every, state_bound=prob.state_bound, state_names=STATE_NAMES)
        tyre_rms = np.sqrt(sumsq / max(count[0], 1))
        if rough:
            acc = res.outputs["body_acc"]
            first = np.empty((n, 1))
            for i in range(0, n, 256):  # row blocks bound the filter's temporaries
                block = np.nan_to_num(acc[i:i + 256])  # diverged rows are failed below
                first[i:i + 256, 0] = weighted_rms(block, p.sample_rate, "Wk", discard=p.rough_road_discard)
        else:
            first = (acc_max - acc_min)[:, None]
        Y = np.concatenate([first, tyre_rms[:, None], travel_max[:, None]], axis=1)

        status = np.full(n, OK, dtype=object)
        message = [""] * n
        where = f"{self.name}/{condition.name}"
        for i, text in enumerate(res.messages()):
            if not prob.ok[i]:
                status[i] = FAILED
                message[i] = f"{where}: no static equilibrium found (travel {prob.static_travel[i]:.4g} m)"
            elif text:
                status[i] = FAILED
                message[i] = f"{where}: {text}"
        return Evaluation(Y, status, message)
