"""Fixed data of the quarter car: the front corner of the C-segment car (docs/physics.md §2.6).

:class:`QuarterCarParameters` holds every non-design quantity with its unit and
source; the design variables are in :mod:`.model`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from ...errors import ConfigError
from ..parameter import check_instance, check_positive, check_road_timing
from ..parameter import parameter as _p
from ..tyre import TyreVertical

__all__ = ["QuarterCarParameters", "EQUATIONS_VERSION", "STATE_NAMES"]

#: Bumped when the equations change, so a study store never mixes results of two versions.
EQUATIONS_VERSION = 1

STATE_NAMES = ("z_body", "v_body", "z_wheel", "v_wheel", "friction_force")



@dataclass(frozen=True)
class QuarterCarParameters:
    """Fixed (non-design) data of the quarter car; SI units throughout.

    Every field carries ``unit`` and ``source`` in its metadata
    (``dataclasses.fields(QuarterCarParameters)``); source tags follow docs/physics.md:
    [S] cited source, [C] computed, [E] engineering estimate, [M] formula from memory.

    Parameters
    ----------
    sprung_mass : float, kg
        Front-corner sprung mass, 1180 kg × 0.60 / 2 [C/E, docs/physics.md §2.6–2.7].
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
        check_instance(where, "tyre", self.tyre, TyreVertical, "a TyreVertical")
        if not isinstance(self.road_class, str):
            raise ConfigError(f"{where}: road_class must be an ISO 8608 class letter, got {self.road_class!r}")
        if isinstance(self.road_seed, bool) or not isinstance(self.road_seed, (int, np.integer)) or self.road_seed < 0:
            raise ConfigError(f"{where}: road_seed must be an integer >= 0, got {self.road_seed!r}")
        for f in fields(self):
            if f.name in ("tyre", "road_class", "road_seed"):
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{where}: {f.name} must be a number in {f.metadata['unit']}, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ConfigError(f"{where}: {f.name} must be finite and >= 0 {f.metadata['unit']}, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        check_positive(self, where, (
            "sprung_mass", "unsprung_mass", "time_step", "sample_rate", "road_grid_spacing", "obstacle_duration",
            "rough_road_duration", "damper_knee_speed", "damper_friction_force", "damper_presliding_stiffness",
            "bump_stop_range", "rebound_stop_range", "position_bound", "velocity_bound", "friction_bound_factor",
            "cleat_length", "pothole_length",
        ))
        if self.rebound_stop_exponent < 1:
            raise ConfigError(f"{where}: rebound_stop_exponent must be >= 1, got {self.rebound_stop_exponent!r}")
        check_road_timing(where, time_step=self.time_step, sample_rate=self.sample_rate,
                          rough_road_duration=self.rough_road_duration, rough_road_discard=self.rough_road_discard)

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
