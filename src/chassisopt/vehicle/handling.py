"""Handling model: the ISO 7401 J-turn (step steer) of the C-segment car (PHYSICS §3).

A nonlinear lateral-yaw-roll model at constant forward speed ``V``, four wheels
with per-wheel load transfer and Magic Formula tyres with first-order
relaxation, driven by the ride model's 36 body-suspension design variables
(:func:`chassisopt.vehicle.full_car.variables`) on the ride model's vehicle
(:class:`~chassisopt.vehicle.reference_car.ReferenceCar`), so that one design is
one car in both.

States (one row per design), ISO 8855 axes (x forward, y left, z up; roll
positive when the left side goes up)::

    y = [v_y, r, φ, φ̇, δ_rw, α'_FL, α'_FR, α'_RL, α'_RR]

Equations (PHYSICS §3.1), with ``A = v̇_y + V r`` the lateral acceleration of
the centre of gravity, ``m_s``, ``h_s`` the sprung mass and its height above
the roll axis, ``I_xr = I_xs + m_s h_s²``::

    m A - m_s h_s φ̈          = Σ F_y,i cos δ_i
    I_xr φ̈ - m_s h_s A       = M_susp(φ, φ̇) + m_s g h_s sin φ
    I_z ṙ                    = Σ x_i F_y,i cos δ_i + y_i F_y,i sin δ_i
    τ_s δ̇_rw + δ_rw          = δ_H(t) / i_s                             (steering lag)
    σ_i α̇'_i + V_x,i α'_i    = V_x,i α_i                                (tyre relaxation)
    α_i = δ_i - atan((v_y + x_i r) / (V - y_i r))

Suspension, per wheel at ``y_i = ±t/2``: the jounce ``-y_i φ`` loads the spring
with its bump and rebound stops (seed eq. 2, PHYSICS §1.1), the extension speed
``y_i φ̇`` the bilinear damper (§1.2), and the car's anti-roll bar
(``ReferenceCar.front_anti_roll_bar``, ``rear_anti_roll_bar``, the same bars as in
the ride model) adds ``-y_i K_arb φ / (t²/2)``; their sum ``F_susp,i`` gives the roll moment
``M_susp = Σ y_i F_susp,i`` and the wheel load

    F_z,i = F_z,static,i + F_susp,i - (2 y_i / t) (F_y,axle h_rc + m_u,axle A h_wc) / t

(roll-centre and unsprung-mass load transfer; the outer wheel gains), with
``F_y,axle`` and ``A ≈ Σ F_y / m`` from the tyre forces at the loads without it
(one fixed-point pass: the load sensitivity changes the transfer by a few
newtons). The tyre force is ``F_y,i = F_y0,ISO(-α'_i, F_z,i)`` on the left and
``-F_y0,ISO(α'_i, F_z,i)`` on the mirrored right-hand tyres, with the
conicity/ply-steer shifts left out (PHYSICS §3.2), so that the car is
left-right symmetric; its relaxation length
``σ_i = σ_α(F_z,i) + |K_yα(F_z,i)| / k_y,i`` adds the suspension's lateral
compliance ``1/k_y`` at the wheel (§3.3).

Elastokinematics (§3.3):

- front: ``δ_i = δ_rw - c_s (F_y,FL + F_y,FR) - u_F,i / l_F - u_R,i / l_R - ε_f φ``:
  steering-system compliance under the axle's aligning torque, plus the toe
  change of the lower arm, whose front and rear bushings (design variables
  ``lca_front_bushing_y_*``, ``lca_rear_bushing_y_*``, progressive law) take the
  shares ``s_F`` and ``1 - s_F`` of the wheel's lateral force and deflect by
  ``u_F,i``, ``u_R,i``; ``l_F``, ``l_R`` are the compliance-steer lever arms;
- rear: ``δ_r = -ψ_sf - ε_r φ``: the rear axle's lateral force acts ``e_r``
  behind the elastic centre of the rear subframe, whose yaw ``ψ_sf`` the four
  mounts' x laws (``subframe_front_mount_x_*``, ``subframe_rear_mount_x_*``, at
  ``±y_m``) resist: ``2 y_m (F_x,front(ψ y_m) + F_x,rear(ψ y_m)) = e_r F_y,rear``;
- roll steer ``ε_f``, ``ε_r`` (positive ε_f, negative ε_r understeer).

The nonlinear laws are inverted by a fixed number of Newton steps from the
linear solution (monotone for these convex laws), so a row's result does not
depend on the batch.

The J-turn (``jturn_100``): 100 km/h, a ramp of the handwheel from 0 to 90° in
``steering_rise_time``; the time origin is the instant the handwheel reaches
50 % (ISO 7401). Indexes (:func:`step_response_metrics`): the steady state is
the mean over the last ``steady_window`` seconds, once the run has settled
(every signal within ``settle_tolerance`` of it over the last
``settle_window``); D50 and the 90 % response time are linearly interpolated
crossings. A run that does not settle (limit cycle, slow drift), spins
(|β| beyond ``spin_sideslip_limit``) or diverges is a failed row saying so.

Variables that change nothing here (``lca_*_bushing_x_*``, ``subframe_*_mount_z_*``)
are kept in the space, so that the handling and ride models share one design.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from ..errors import ConfigError
from ..simulate.base import FAILED, OK, Condition, Evaluation, Index, Model
from ..space import DesignSpace
from .components import _damper_force, _progressive_spring_force, _progressive_spring_stiffness
from .integrate import integrate
from .magic_formula import SHIPPED_TYRE, MagicFormulaTyre
from .quarter_car import _p
from .reference_car import ReferenceCar
from .full_car.model import variables

__all__ = [
    "Handling",
    "HandlingParameters",
    "JTurnResponse",
    "LinearGains",
    "step_response_metrics",
    "STATE_NAMES",
    "JTURN_INDEXES",
]

#: Bumped when the equations change, so a study store never mixes results of two versions.
EQUATIONS_VERSION = 1

STATE_NAMES = ("lateral_velocity", "yaw_rate", "roll_angle", "roll_rate", "road_wheel_angle",
               "relaxed_slip_FL", "relaxed_slip_FR", "relaxed_slip_RL", "relaxed_slip_RR")

def _from_car(name: str) -> property:
    """A read-only attribute that is the vehicle's field *name* (one source of truth, no copy)."""

    def get(self: "HandlingParameters") -> float:
        return getattr(self.vehicle(), name)

    unit = {f.name: f.metadata["unit"] for f in fields(ReferenceCar)}[name]
    return property(get, doc=f"ReferenceCar.{name}, {unit}")


#: HandlingParameters fields that are not numbers
_NOT_NUMBERS = ("tyre_file", "car", "car_file")


@dataclass(frozen=True)
class HandlingParameters:
    """Fixed (non-design) data of the handling model; SI units throughout.

    Every field carries ``unit`` and ``source`` in its metadata
    (``dataclasses.fields(HandlingParameters)``): [S] cited source, [C]
    computed, [E] engineering estimate, [M] formula from memory, ``calibration``
    fitted to the seed's Tab. 4 by ``scripts/calibrate_handling.py``.

    The vehicle data shared with the ride model are not copied here: they are
    read-only attributes of the same names that return the fields of the car
    (``total_mass``, ``wheelbase``, ``cg_to_front_axle``, ``cg_height``,
    ``front_track``, ``rear_track``, ``front_unsprung_mass``,
    ``rear_unsprung_mass``, ``front_anti_roll_bar`` and ``rear_anti_roll_bar``
    (N·m/rad of roll at the wheels; the front bar is calibrated to the seed's
    Tab. 4 roll angle), the damper curves and knee, the bump- and
    rebound-stop data, ``bushing_progressive_range`` and the bushings'
    ``*_max_force``; ``sprung_roll_inertia`` / ``sprung_yaw_inertia`` are the
    car's ``body_roll_inertia`` / ``body_yaw_inertia``,
    ``subframe_mount_half_spacing`` its ``subframe_mount_lateral``,
    ``tyre_unloaded_radius`` / ``tyre_vertical_stiffness`` its tyre's).

    Parameters
    ----------
    car : ReferenceCar
        The vehicle, shared with the ride model (``chassisopt.vehicle.reference_car``).
    car_file : str
        TOML vehicle file (:meth:`ReferenceCar.from_toml`) replacing ``car``; empty keeps ``car``.
    tyre_file : str
        Magic Formula property file: the shipped Pacejka (2006) 205/60R15 set,
        or the path of a user's ``.tir`` (absolute, or relative to the working
        directory) [S, §3.2]. Its conicity and ply-steer shifts are dropped and
        the right-hand tyres are mirrored, so the car is left-right symmetric.
    tyre_cornering_stiffness_scale : float, -
        λ_Ky: the 1990s 60-series set is softer than a modern 205/55R16; 1.1-1.5 [E, §3.2, §3.5].
    tyre_friction_scale, tyre_relaxation_scale : float, -
        λ_μy, λ_σα [E].
    steering_ratio : float, -
        Handwheel to road wheel, 15-18 for a C-segment car with power steering [E, §3.5].
    steering_lag : float, s
        τ_s of the handwheel-to-road-wheel lag (column, power steering, rack) [calibration, §3.5].
    steering_compliance : float, rad/N
        c_s: road-wheel steer per newton of front axle lateral force through the
        steering system (aligning torque) [calibration, §3.3].
    front_roll_centre_height, rear_roll_centre_height : float, m
        0.08 / 0.12 [E, §3.5].
    front_roll_steer, rear_roll_steer : float, rad/rad
        ε_f, ε_r [E / calibration, §3.3, §3.5].
    lca_front_bushing_load_share : float, -
        Share s_F of the wheel's lateral force taken by the lower arm's front bushing [E].
    lca_front_bushing_steer_lever, lca_rear_bushing_steer_lever : float, m
        l_F, l_R: lateral deflection of each bushing per radian of toe-out [E].
    subframe_mount_half_spacing : float, m
        y_m, lateral offset of the subframe mounts from the centre line [E].
    subframe_steer_lever : float, m
        e_r, distance of the rear axle's lateral force behind the subframe's
        elastic centre; it makes the rear axle steer out of the turn [E].
    rear_lateral_stiffness : float, N/m
        Lateral stiffness of the rear suspension at the wheel (trailing arm and subframe) [E].
    speed : float, m/s
        100 km/h [S, seed Tab. 6].
    handwheel_angle : float, rad
        90° [S, seed Tab. 4]; positive turns left, negative right.
    steering_start, steering_rise_time : float, s
        Start and duration (0 to 100 %) of the handwheel ramp; ISO 7401 asks
        "as fast as possible" [E, §3.4].
    duration : float, s
        Simulated time: 5 s, so that slowly settling corners of the design
        space (soft front springs with soft rebound damping: a sideslip time
        constant of about 0.6 s) are settled; at 4 s such a design varied by
        2.2 % over the last second [C, benchmarks/bench_handling.py, seed 3].
    time_step : float, s
        RK4 step [C: converged, see the tests].
    steady_window, settle_window, settle_tolerance : float
        Steady state: the mean over the last 0.5 s; settled when every signal
        stays within 2 % of it over the last 1.0 s [E, §3.4].
    spin_sideslip_limit : float, rad
        |β| beyond which the car spins [E].
    """

    car: ReferenceCar = _p(ReferenceCar(), "-", "E/S", "the vehicle (chassisopt.vehicle.reference_car), shared "
                           "with the ride model")
    car_file: str = _p("", "-", "E", "TOML vehicle file replacing `car` (empty: the reference car)")
    tyre_file: str = _p(SHIPPED_TYRE, "-", "S", "Magic Formula property file (.tir)")
    tyre_cornering_stiffness_scale: float = _p(1.3, "-", "E", "λ_Ky")
    tyre_friction_scale: float = _p(1.0, "-", "E", "λ_μy")
    tyre_relaxation_scale: float = _p(1.0, "-", "E", "λ_σα")
    steering_ratio: float = _p(17.0, "-", "E", "overall steering ratio i_s")
    steering_lag: float = _p(0.04623, "s", "calibration", "handwheel-to-road-wheel lag τ_s")
    steering_compliance: float = _p(8.662e-6, "rad/N", "calibration", "steering-system compliance c_s")
    front_roll_centre_height: float = _p(0.08, "m", "E", "front roll-centre height")
    rear_roll_centre_height: float = _p(0.12, "m", "E", "rear roll-centre height")
    front_roll_steer: float = _p(0.06, "rad/rad", "E", "front roll steer ε_f")
    rear_roll_steer: float = _p(-0.1216, "rad/rad", "calibration", "rear roll steer ε_r")
    lca_front_bushing_load_share: float = _p(0.5, "-", "E", "share of the lateral force on the front bushing")
    lca_front_bushing_steer_lever: float = _p(0.10, "m", "E", "toe lever of the front bushing's deflection")
    lca_rear_bushing_steer_lever: float = _p(0.10, "m", "E", "toe lever of the rear bushing's deflection")
    subframe_steer_lever: float = _p(0.40, "m", "E", "lever of the rear lateral force about the subframe")
    rear_lateral_stiffness: float = _p(5e6, "N/m", "E", "rear suspension lateral stiffness at the wheel")
    speed: float = _p(100.0 / 3.6, "m/s", "S", "forward speed")
    handwheel_angle: float = _p(math.radians(90.0), "rad", "S", "handwheel step")
    steering_start: float = _p(0.1, "s", "E", "start of the handwheel ramp")
    steering_rise_time: float = _p(0.2, "s", "E", "duration of the handwheel ramp, 0 to 100 %")
    duration: float = _p(5.0, "s", "C", "simulated time (every Sobol design of the 36-variable space settles)")
    time_step: float = _p(2e-3, "s", "C", "RK4 step")
    steady_window: float = _p(0.5, "s", "E", "averaging window of the steady state")
    settle_window: float = _p(1.0, "s", "E", "window of the settling check")
    settle_tolerance: float = _p(0.02, "-", "E", "settling band, share of the steady state")
    spin_sideslip_limit: float = _p(math.radians(15.0), "rad", "E", "sideslip of a spinning car")

    def __post_init__(self) -> None:
        where = "HandlingParameters"
        if not isinstance(self.tyre_file, str) or not self.tyre_file:
            raise ConfigError(f"{where}: tyre_file must be the path of a .tir file, got {self.tyre_file!r}")
        if not isinstance(self.car, ReferenceCar):
            raise ConfigError(f"{where}: car must be a ReferenceCar, got {type(self.car).__name__}")
        if not isinstance(self.car_file, str):
            raise ConfigError(f"{where}: car_file must be a file path string, got {self.car_file!r}")
        # the vehicle is read once: every shared datum below comes from it
        object.__setattr__(self, "_vehicle", ReferenceCar.from_toml(self.car_file) if self.car_file else self.car)
        for f in fields(self):
            if f.name in _NOT_NUMBERS:
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{where}: {f.name} must be a number in {f.metadata['unit']}, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"{where}: {f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        signed = ("front_roll_steer", "rear_roll_steer", "subframe_steer_lever", "steering_compliance",
                  "front_roll_centre_height",
                  "rear_roll_centre_height", "steering_start", "handwheel_angle", "lca_front_bushing_load_share")
        for f in fields(self):
            if f.name in signed or f.name in _NOT_NUMBERS:
                continue
            if getattr(self, f.name) <= 0:
                raise ConfigError(f"{where}: {f.name} must be > 0 {f.metadata['unit']}, got {getattr(self, f.name)!r}")
        if not 0 < self.cg_to_front_axle < self.wheelbase:
            raise ConfigError(f"{where}: cg_to_front_axle ({self.cg_to_front_axle:g} m) must lie between the "
                              f"axles (0 to wheelbase {self.wheelbase:g} m)")
        if self.sprung_mass <= 0:
            raise ConfigError(f"{where}: total_mass ({self.total_mass:g} kg) must exceed the unsprung masses")
        if not 0 <= self.lca_front_bushing_load_share <= 1:
            raise ConfigError(f"{where}: lca_front_bushing_load_share must lie in [0, 1], "
                              f"got {self.lca_front_bushing_load_share!r}")
        if self.handwheel_angle == 0:
            raise ConfigError(f"{where}: handwheel_angle must not be 0 rad (> 0 turns left, < 0 right)")
        if self.steering_start < 0:
            raise ConfigError(f"{where}: steering_start must be >= 0 s, got {self.steering_start!r}")
        end = self.steering_start + self.steering_rise_time
        if self.duration - end < max(self.settle_window, self.steady_window) + 0.5:
            raise ConfigError(f"{where}: duration ({self.duration:g} s) must leave at least "
                              f"{max(self.settle_window, self.steady_window) + 0.5:g} s after the steering ramp "
                              f"ends at {end:g} s")
        if self.steady_window > self.settle_window:
            raise ConfigError(f"{where}: steady_window ({self.steady_window:g} s) must not exceed "
                              f"settle_window ({self.settle_window:g} s)")
        steps = self.duration / self.time_step
        if abs(steps - round(steps)) > 1e-6:
            raise ConfigError(f"{where}: duration ({self.duration:g} s) must be a whole number of time steps "
                              f"({self.time_step:g} s)")

    def evolve(self, **changes: object) -> "HandlingParameters":
        """A copy with *changes* applied (and validated)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def vehicle(self) -> ReferenceCar:
        """The car simulated: ``car``, or the one read from ``car_file``."""
        return self._vehicle  # type: ignore[attr-defined]

    def to_dict(self) -> dict:
        data = asdict(self)
        data["car"] = self.vehicle().to_dict()
        return data

    # -- the vehicle data shared with the ride model (ReferenceCar) --------------------
    total_mass = _from_car("total_mass")
    wheelbase = _from_car("wheelbase")
    cg_to_front_axle = _from_car("cg_to_front_axle")
    cg_height = _from_car("cg_height")
    front_track = _from_car("front_track")
    rear_track = _from_car("rear_track")
    front_unsprung_mass = _from_car("front_unsprung_mass")
    rear_unsprung_mass = _from_car("rear_unsprung_mass")
    front_anti_roll_bar = _from_car("front_anti_roll_bar")
    rear_anti_roll_bar = _from_car("rear_anti_roll_bar")
    #: the subframe is part of the sprung mass; its own roll and yaw inertias (a few kg·m²) are left out
    sprung_roll_inertia = _from_car("body_roll_inertia")
    sprung_yaw_inertia = _from_car("body_yaw_inertia")
    gravity = _from_car("gravity")
    front_damper_bump_low_speed = _from_car("front_damper_bump_low_speed")
    front_damper_rebound_low_speed = _from_car("front_damper_rebound_low_speed")
    front_damper_high_speed_ratio = _from_car("front_damper_high_speed_ratio")
    rear_damper_bump_low_speed = _from_car("rear_damper_bump_low_speed")
    rear_damper_rebound_low_speed = _from_car("rear_damper_rebound_low_speed")
    rear_damper_high_speed_ratio = _from_car("rear_damper_high_speed_ratio")
    damper_knee_speed = _from_car("damper_knee_speed")
    damper_knee_smoothing = _from_car("damper_knee_smoothing")
    damper_sign_smoothing = _from_car("damper_sign_smoothing")
    bump_stop_max_force = _from_car("bump_stop_max_force")
    bump_stop_range = _from_car("bump_stop_range")
    rebound_stop_engagement = _from_car("rebound_stop_engagement")
    rebound_stop_range = _from_car("rebound_stop_range")
    rebound_stop_max_force = _from_car("rebound_stop_max_force")
    rebound_stop_exponent = _from_car("rebound_stop_exponent")
    bushing_progressive_range = _from_car("bushing_progressive_range")
    lca_front_bushing_y_max_force = _from_car("lca_front_bushing_y_max_force")
    lca_rear_bushing_y_max_force = _from_car("lca_rear_bushing_y_max_force")
    subframe_front_mount_x_max_force = _from_car("subframe_front_mount_x_max_force")
    subframe_rear_mount_x_max_force = _from_car("subframe_rear_mount_x_max_force")
    subframe_mount_half_spacing = _from_car("subframe_mount_lateral")

    @property
    def tyre_unloaded_radius(self) -> float:
        """R0 of the car's tyre, m."""
        return self.vehicle().tyre.unloaded_radius

    @property
    def tyre_vertical_stiffness(self) -> float:
        """C_z of the car's tyre, N/m."""
        return self.vehicle().tyre.vertical_stiffness

    # -- derived data [C] ------------------------------------------------------------
    @property
    def cg_to_rear_axle(self) -> float:
        """b = L - a, m."""
        return self.wheelbase - self.cg_to_front_axle

    @property
    def unsprung_mass(self) -> float:
        """Total unsprung mass, kg."""
        return 2.0 * (self.front_unsprung_mass + self.rear_unsprung_mass)

    @property
    def sprung_mass(self) -> float:
        """m_s, kg."""
        return self.total_mass - self.unsprung_mass

    @property
    def wheel_centre_height(self) -> float:
        """Loaded wheel-centre height (unsprung centres of gravity), R0 - F_z,front/C_z, m."""
        return self.tyre_unloaded_radius - self.static_wheel_loads[0] / self.tyre_vertical_stiffness

    @property
    def sprung_cg_to_front_axle(self) -> float:
        """x position of the sprung centre of gravity behind the front axle, m."""
        return (self.total_mass * self.cg_to_front_axle
                - 2.0 * self.rear_unsprung_mass * self.wheelbase) / self.sprung_mass

    @property
    def sprung_cg_height(self) -> float:
        """Height of the sprung centre of gravity above the ground, m."""
        return (self.total_mass * self.cg_height - self.unsprung_mass * self.wheel_centre_height) / self.sprung_mass

    @property
    def roll_axis_height(self) -> float:
        """Height of the roll axis below the sprung centre of gravity's x position, m."""
        share = self.sprung_cg_to_front_axle / self.wheelbase
        return self.front_roll_centre_height + share * (self.rear_roll_centre_height - self.front_roll_centre_height)

    @property
    def roll_arm(self) -> float:
        """h_s, sprung centre of gravity above the roll axis, m."""
        return self.sprung_cg_height - self.roll_axis_height

    @property
    def yaw_inertia(self) -> float:
        """I_z of the whole car about its centre of gravity: sprung part plus unsprung point masses, kg·m²."""
        a, b = self.cg_to_front_axle, self.cg_to_rear_axle
        ds = self.sprung_cg_to_front_axle - a
        return (self.sprung_yaw_inertia + self.sprung_mass * ds * ds
                + 2.0 * self.front_unsprung_mass * (a * a + self.front_track ** 2 / 4)
                + 2.0 * self.rear_unsprung_mass * (b * b + self.rear_track ** 2 / 4))

    @property
    def static_wheel_loads(self) -> tuple[float, float]:
        """Static load of one front and one rear wheel, N."""
        w = self.total_mass * self.gravity / (2.0 * self.wheelbase)
        return w * self.cg_to_rear_axle, w * self.cg_to_front_axle

    def tyre(self) -> MagicFormulaTyre:
        """The Magic Formula tyre of the car: the file, scaled, without the lateral shifts."""
        tyre = MagicFormulaTyre.shipped() if self.tyre_file == SHIPPED_TYRE else MagicFormulaTyre.from_tir(self.tyre_file)
        return tyre.without_lateral_shifts().scaled(LKY=tyre["LKY"] * self.tyre_cornering_stiffness_scale,
                                                    LMUY=tyre["LMUY"] * self.tyre_friction_scale,
                                                    LSGAL=tyre["LSGAL"] * self.tyre_relaxation_scale)


# ------------------------------------------------------------------------------ indexes

JTURN_INDEXES = (
    Index("lateral_acc", "m/s^2", "target", "steady-state lateral acceleration (seed Acc-y)"),
    Index("sideslip_angle", "deg", "target", "steady-state sideslip at the centre of gravity (seed β; ISO sign, < 0)"),
    Index("roll_angle", "deg", "target", "steady-state roll angle (seed θ)"),
    Index("lateral_acc_delay", "s", "target", "D50 of lateral acceleration after 50 % of the handwheel input"),
    Index("yaw_rate_delay", "s", "target", "D50 of yaw rate after 50 % of the handwheel input"),
    Index("roll_angle_delay", "s", "target", "D50 of roll angle after 50 % of the handwheel input"),
    Index("yaw_rate_overshoot", "-", "target", "yaw-rate overshoot (peak - steady)/steady"),
    Index("yaw_rate_response_time", "s", "target", "ISO 7401 response time of yaw rate (90 %)"),
)


# ------------------------------------------------------------------------------ metrics

def _first_crossing(t: np.ndarray, s: np.ndarray, level: np.ndarray, start: int) -> np.ndarray:
    """Linearly interpolated first time ``s`` reaches ``level`` (per row) from sample *start* on; NaN if never."""
    above = s[:, start:] >= level[:, None]
    k = np.argmax(above, axis=1) + start
    found = above.any(axis=1) & (k > start)
    k = np.where(found, k, start + 1)
    rows = np.arange(s.shape[0])
    s0, s1 = s[rows, k - 1], s[rows, k]
    frac = np.where(s1 > s0, (level - s0) / np.where(s1 > s0, s1 - s0, 1.0), 0.0)
    out = t[k - 1] + frac * (t[k] - t[k - 1])
    return np.where(found, out, np.nan)


def step_response_metrics(t: np.ndarray, y: np.ndarray, *, origin: float, start: float,
                          steady_window: float, settle_window: float, settle_tolerance: float,
                          settle_floor: float = 0.0) -> dict[str, np.ndarray]:
    """Steady state, D50, 90 % response time and overshoot of step responses (ISO 7401, PHYSICS §3.4).

    Parameters
    ----------
    t : ndarray of shape (n_samples,), s
        Sample times, increasing.
    y : ndarray of shape (n_designs, n_samples)
        One response per row.
    origin : float, s
        Time origin: the instant the input reaches 50 % of its final value.
    start : float, s
        Start of the input; crossings are searched from there on.
    steady_window : float, s
        The steady state is the mean over the last *steady_window*.
    settle_window : float, s
        The response is settled when it stays within the band over the last *settle_window*.
    settle_tolerance : float, -
        Half-width of the band as a share of ``|steady|``.
    settle_floor : float, optional
        Smallest half-width of the band, in the unit of ``y`` (for responses near 0).

    Returns
    -------
    dict of str to ndarray of shape (n_designs,)
        ``steady``; ``delay`` (D50: first interpolated crossing of 50 % of the
        steady state, minus *origin*); ``response_time`` (the same at 90 %);
        ``overshoot`` ((peak - steady)/steady after *origin*, 0 without
        overshoot); ``variation`` (largest deviation from the steady state over
        the settle window, share of ``|steady|``); ``settled`` (bool).
        Crossings are NaN where the level is never reached.
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    end = t[-1]
    steady = y[:, t >= end - steady_window - 1e-12].mean(axis=1)
    tail = y[:, t >= end - settle_window - 1e-12]
    deviation = np.abs(tail - steady[:, None]).max(axis=1)
    band = np.maximum(settle_tolerance * np.abs(steady), settle_floor)
    scale = np.where(np.abs(steady) > 0, np.abs(steady), 1.0)
    sign = np.where(steady < 0, -1.0, 1.0)
    s = y * sign[:, None]  # every response made positive-going
    k0 = int(np.searchsorted(t, start, side="left"))
    k0 = min(max(k0, 0), t.size - 2)
    level50 = 0.5 * np.abs(steady)
    level90 = 0.9 * np.abs(steady)
    after = t >= origin
    peak = s[:, after].max(axis=1)
    return {
        "steady": steady,
        "delay": _first_crossing(t, s, level50, k0) - origin,
        "response_time": _first_crossing(t, s, level90, k0) - origin,
        "overshoot": np.maximum(peak - np.abs(steady), 0.0) / scale,
        "variation": deviation / scale,
        "settled": deviation <= band,
    }


# ------------------------------------------------------------------------------ designs

@dataclass(frozen=True)
class _Designs:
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


@dataclass(frozen=True)
class LinearGains:
    """Steady-state gains of the linear bicycle model built from the model's own parameters.

    Attributes (each an ndarray of shape (n_designs,))
    ----------
    yaw_rate : 1/s
        r / δ_H (per radian of handwheel).
    lateral_acc : m/s² per rad
        a_y / δ_H.
    sideslip : -
        β / δ_H.
    roll : s²/m
        φ / a_y (roll gradient, rad per m/s²).
    understeer_gradient : rad/(m/s²)
        K in ``δ_rw = L r/V + K a_y``.
    front_cornering_stiffness, rear_cornering_stiffness : N/rad
        Axle cornering stiffness at the static loads.
    front_compliance, rear_compliance : rad/N
        Steer per newton of axle lateral force.
    """

    yaw_rate: np.ndarray
    lateral_acc: np.ndarray
    sideslip: np.ndarray
    roll: np.ndarray
    understeer_gradient: np.ndarray
    front_cornering_stiffness: np.ndarray
    rear_cornering_stiffness: np.ndarray
    front_compliance: np.ndarray
    rear_compliance: np.ndarray


@dataclass
class JTurnResponse:
    """Time histories and indexes of a J-turn for a batch of designs.

    Attributes
    ----------
    t : ndarray of shape (n_samples,), s
    handwheel, lateral_acc, yaw_rate, sideslip, roll : ndarray of shape (n_designs, n_samples)
        Handwheel angle (rad), lateral acceleration of the centre of gravity
        ``v̇_y + V r`` (m/s²), yaw rate (rad/s), sideslip ``atan(v_y/V)`` (rad),
        roll angle (rad).
    metrics : dict of str to dict of str to ndarray of shape (n_designs,)
        :func:`step_response_metrics` of ``lateral_acc``, ``yaw_rate``, ``roll``, ``sideslip``.
    Y : ndarray of shape (n_designs, 8)
        The indexes of :data:`JTURN_INDEXES` in their units (deg, s, ...).
    status : ndarray of shape (n_designs,) of str
    message : list of str
    """

    t: np.ndarray
    handwheel: np.ndarray
    lateral_acc: np.ndarray
    yaw_rate: np.ndarray
    sideslip: np.ndarray
    roll: np.ndarray
    metrics: dict
    Y: np.ndarray
    status: np.ndarray
    message: list


# ------------------------------------------------------------------------------ right-hand side

def _invert_progressive(force: np.ndarray, law: tuple, f_max: float, span: float, iterations: int = 6,
                        other: tuple | None = None, other_f_max: float = 0.0, lever: float = 1.0) -> np.ndarray:
    """Deflection u with ``lever · (F(u) + F_other(u)) = force`` for progressive laws (odd, convex for u > 0).

    Where the linear solution ``force / (lever (K + K_other))`` stays inside the
    linear zone it is the answer; elsewhere Newton starts from it, which lies
    above the root for these convex laws, so the steps decrease monotonically.
    Only the engaged elements are iterated, and each alone, so the result does
    not depend on the batch.
    """
    laws = [law] if other is None else [law, other]
    shape = np.shape(force)
    laws = [tuple(np.broadcast_to(c, shape) for c in lw) for lw in laws]
    f_maxes = [f_max, other_f_max]
    target = np.abs(force)
    k_lin = sum(lw[0] for lw in laws)
    u = target / (lever * k_lin)
    engaged = np.zeros(shape, dtype=bool)
    for lw in laws:
        engaged |= u > lw[1]
    if not engaged.any():
        return np.sign(force) * u
    ue, te = u[engaged], target[engaged]
    parts = [tuple(c[engaged] for c in lw) for lw in laws]
    for _ in range(iterations):
        f = np.zeros_like(ue)
        df = np.zeros_like(ue)
        for (k, x_it, expo), fm in zip(parts, f_maxes):
            f += _progressive_spring_force(ue, k, x_it, expo, fm, x_it + span, 0.0, 0.0)
            df += _progressive_spring_stiffness(ue, k, x_it, expo, fm, x_it + span, 0.0, 0.0)
        ue = ue - (lever * f - te) / (lever * df)
    u[engaged] = ue
    return np.sign(force) * u


class _HandlingRHS:
    """Batched right-hand side ``rhs(t, y) -> dy`` of the J-turn for a batch of designs.

    After every call, ``lateral_acc`` (m/s², shape (n,)) holds ``v̇_y + V r`` of
    that call, which the output callback reads.
    """

    def __init__(self, p: HandlingParameters, d: _Designs, tyre: MagicFormulaTyre) -> None:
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
        u_f = _invert_progressive(self.share * fy, (kf, xf, ef), p.lca_front_bushing_y_max_force, span)
        u_r = _invert_progressive((1 - self.share) * fy, (kr, xr, er), p.lca_rear_bushing_y_max_force, span)
        return u_f / p.lca_front_bushing_steer_lever + u_r / p.lca_rear_bushing_steer_lever

    def subframe_yaw(self, fy_rear: np.ndarray) -> np.ndarray:
        """Subframe yaw (rad) under the rear axle's lateral force ``fy_rear`` (n,)."""
        p, d = self.p, self.d
        ym = p.subframe_mount_half_spacing
        u = _invert_progressive(p.subframe_steer_lever * fy_rear, d.subframe_front_x, p.subframe_front_mount_x_max_force,
                                p.bushing_progressive_range, other=d.subframe_rear_x,
                                other_f_max=p.subframe_rear_mount_x_max_force, lever=2.0 * ym)
        return u / ym

    def suspension_forces(self, phi: np.ndarray, phi_dot: np.ndarray) -> np.ndarray:
        """Force of spring, stops, damper and anti-roll bar on the body at each wheel (up), N, shape (n, 4)."""
        jounce = -self.y * phi[:, None]
        up, down = np.maximum(jounce, 0.0), np.minimum(jounce, 0.0)
        elastic = self.d.spring * jounce
        elastic += _progressive_spring_force(up, 0.0, *self.bump, 0.0, 0.0)
        elastic += _progressive_spring_force(down, 0.0, *self.rebound, 0.0, 0.0)
        damper = _damper_force(self.y * phi_dot[:, None], *self.damper)
        return elastic - damper + self.arb_gain * phi[:, None]

    def _tyre_forces(self, slip: np.ndarray, fz: np.ndarray) -> np.ndarray:
        # vehicle convention: F_y = F_y0,ISO(-α) on the left; the right-hand tyres are mounted mirrored,
        # F_y = -F_y0,ISO(α), so that the car is left-right symmetric (the curvature E_y is not odd in α)
        return self.tyre._lateral(self.mirror * slip, fz)[0] * -self.mirror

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
        sigma = tyre._relaxation_length(np.maximum(fz_all, 0.0)) \
            + np.abs(tyre._cornering_stiffness(np.maximum(fz_all, 0.0), 0.0)) * self.lateral_compliance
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


# ------------------------------------------------------------------------------ model

class Handling(Model):
    """The ISO 7401 J-turn of the C-segment car at 100 km/h (one condition, ``jturn_100``).

    Parameters
    ----------
    parameters : HandlingParameters, optional
        Fixed data; default the reference car (calibrated to the seed's Tab. 4).

    Notes
    -----
    Numerics: RK4 at 2 ms; halving the step changes no index by more than
    0.2 % (``tests/test_handling.py``), and ``benchmarks/bench_handling.py``
    compares the indexes with a per-design ``solve_ivp`` (RK45, rtol 1e-8). One
    design costs 2500 steps of four right-hand-side calls of some 300 NumPy
    operations on (n, 4) arrays, so the cost per design falls steeply with the
    batch size.
    """

    name = "handling"
    preferred_batch_size = 512

    def __init__(self, parameters: HandlingParameters | None = None) -> None:
        if parameters is None:
            parameters = HandlingParameters()
        if not isinstance(parameters, HandlingParameters):
            raise ConfigError(f"Handling: parameters must be HandlingParameters, got {type(parameters).__name__}")
        self._setup(parameters, parameters.tyre())

    def _setup(self, parameters: HandlingParameters, tyre: MagicFormulaTyre) -> None:
        self.parameter_set = parameters
        self.tyre = tyre
        self.space = DesignSpace(variables(parameters.vehicle()))
        p = parameters
        text = (f"ISO 7401 J-turn at {p.speed * 3.6:g} km/h, {math.degrees(p.handwheel_angle):g} deg handwheel "
                f"in {p.steering_rise_time:g} s")
        self.conditions = (Condition("jturn_100", JTURN_INDEXES, text,
                                     {"speed_kmh": p.speed * 3.6, "handwheel_deg": math.degrees(p.handwheel_angle),
                                      "rise_time": p.steering_rise_time}),)
        self._targets: dict[str, float] | None = None

    def parameters(self) -> dict:
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict(), "tyre": self.tyre.to_dict()}

    def cost(self, condition: str) -> float:
        """Relative cost of one design: the number of time steps."""
        self.condition(condition)
        return float(round(self.parameter_set.duration / self.parameter_set.time_step))

    def targets(self) -> dict[str, float]:
        """Goal-programming targets: the reference car's J-turn indexes (computed once, then kept)."""
        if self._targets is None:
            ev = self.evaluate(self.space.reference, condition="jturn_100")
            if not ev.ok[0]:
                raise ConfigError(f"{self.name}: the reference car fails the J-turn ({ev.message[0]}); "
                                  "no default targets")
            names = self.condition("jturn_100").index_names
            self._targets = {n: float(v) for n, v in zip(names, ev.Y[0])}
        return dict(self._targets)

    def __getstate__(self) -> dict:
        # the tyre travels as coefficients: a worker need not see the user's .tir file
        return {"parameter_set": self.parameter_set, "tyre": self.tyre}

    def __setstate__(self, state: dict) -> None:
        self._setup(state["parameter_set"], state["tyre"])

    # -- designs ----------------------------------------------------------------------
    def _designs(self, X: np.ndarray) -> _Designs:
        si = self.space.to_si(X)
        p = self.parameter_set
        col = {name: np.ascontiguousarray(si[:, j]) for j, name in enumerate(self.space.names)}

        def wheels(front: np.ndarray, rear: np.ndarray) -> np.ndarray:
            return np.stack([front, front, rear, rear], axis=1)

        def axle(name: str) -> np.ndarray:
            return wheels(col[f"front_{name}"], col[f"rear_{name}"])

        def law(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return col[f"{name}_stiffness"], col[f"{name}_linear_limit"], col[f"{name}_exponent"]

        return _Designs(
            spring=axle("spring_stiffness"),
            bump_engagement=axle("bump_stop_engagement"),
            bump_exponent=axle("bump_stop_exponent"),
            bump_low_speed=wheels(col["front_damper_bump_low_speed_ratio"] * p.front_damper_bump_low_speed,
                                  col["rear_damper_bump_low_speed_ratio"] * p.rear_damper_bump_low_speed),
            rebound_low_speed=wheels(col["front_damper_rebound_low_speed_ratio"] * p.front_damper_rebound_low_speed,
                                     col["rear_damper_rebound_low_speed_ratio"] * p.rear_damper_rebound_low_speed),
            high_speed_ratio=wheels(col["front_damper_high_speed_ratio"] * p.front_damper_high_speed_ratio,
                                    col["rear_damper_high_speed_ratio"] * p.rear_damper_high_speed_ratio),
            lca_front_y=law("lca_front_bushing_y"),
            lca_rear_y=law("lca_rear_bushing_y"),
            subframe_front_x=law("subframe_front_mount_x"),
            subframe_rear_x=law("subframe_rear_mount_x"),
        )

    def right_hand_side(self, X: np.ndarray) -> _HandlingRHS:
        """The batched equations of the J-turn for designs ``X`` (validated), for tests and studies of the model."""
        return _HandlingRHS(self.parameter_set, self._designs(self.space.validate(X)), self.tyre)

    # -- linear analysis ------------------------------------------------------------------
    def linear_gains(self, X: np.ndarray) -> LinearGains:
        """Steady-state gains of the linear bicycle model with this model's parameters.

        Axle cornering stiffness ``2 |K_yα|`` at the static wheel loads; front
        compliance ``c_s + (s_F/(K_F l_F) + (1 - s_F)/(K_R l_R))/2`` (each wheel
        carries half the axle force), rear ``e_r / (2 y_m² (K_x,front + K_x,rear))``;
        roll gradient ``m_s h_s / (K_φ - m_s g h_s)`` with
        ``K_φ = Σ K_spring t²/2 + K_arb``. With ``F_f = m a_y b/L``, ``F_r = m a_y a/L``::

            δ_rw = L r/V + K a_y,   K = m b/L (1/C_f + c_f) - m a/L (1/C_r + c_r) + (ε_f - ε_r) G_φ
            β    = b r/V - ε_r G_φ a_y - m a/L (1/C_r + c_r) a_y

        Parameters
        ----------
        X : ndarray of shape (n_designs, 36)

        Returns
        -------
        LinearGains
        """
        p = self.parameter_set
        d = self._designs(self.space.validate(X))
        m, a, b, L, V = p.total_mass, p.cg_to_front_axle, p.cg_to_rear_axle, p.wheelbase, p.speed
        fz_f, fz_r = p.static_wheel_loads
        c_f_axle = 2.0 * abs(float(self.tyre.cornering_stiffness(fz_f)))
        c_r_axle = 2.0 * abs(float(self.tyre.cornering_stiffness(fz_r)))
        s = p.lca_front_bushing_load_share
        wheel = s / (d.lca_front_y[0] * p.lca_front_bushing_steer_lever) \
            + (1 - s) / (d.lca_rear_y[0] * p.lca_rear_bushing_steer_lever)
        comp_f = p.steering_compliance + wheel / 2.0
        k_psi = 2.0 * p.subframe_mount_half_spacing ** 2 * (d.subframe_front_x[0] + d.subframe_rear_x[0])
        comp_r = p.subframe_steer_lever / k_psi
        k_phi = (d.spring[:, 0] * p.front_track ** 2 / 2 + d.spring[:, 2] * p.rear_track ** 2 / 2
                 + p.front_anti_roll_bar + p.rear_anti_roll_bar)
        ms_hs = p.sprung_mass * p.roll_arm
        roll = ms_hs / (k_phi - ms_hs * p.gravity)
        rear = m * a / L * (1.0 / c_r_axle + comp_r)
        k_us = m * b / L * (1.0 / c_f_axle + comp_f) - rear + (p.front_roll_steer - p.rear_roll_steer) * roll
        yaw = (V / L) / (1.0 + k_us * V * V / L) / p.steering_ratio
        lat = V * yaw
        sideslip = b * yaw / V - (p.rear_roll_steer * roll + rear) * lat
        n = d.n
        return LinearGains(yaw, lat, sideslip, roll, k_us, np.full(n, c_f_axle), np.full(n, c_r_axle), comp_f, comp_r)

    # -- simulation ----------------------------------------------------------------------
    def simulate(self, X: np.ndarray) -> JTurnResponse:
        """Run the J-turn for designs ``X`` and keep the time histories.

        Parameters
        ----------
        X : ndarray of shape (n_designs, 36)
            Designs in the variables' units.

        Returns
        -------
        JTurnResponse
        """
        X = self.space.validate(X)
        p = self.parameter_set
        rhs = self.right_hand_side(X)
        n = X.shape[0]
        V = p.speed

        def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> dict[str, np.ndarray]:
            return {"lateral_acc": rhs.lateral_acc.copy(), "yaw_rate": y[:, 1].copy(),
                    "sideslip": np.arctan2(y[:, 0], V), "roll": y[:, 2].copy()}

        n_steps = int(round(p.duration / p.time_step))
        bound = np.array([V, 10.0, 1.0, 50.0, 1.0, 2.0, 2.0, 2.0, 2.0])
        res = integrate(rhs, np.zeros((n, len(STATE_NAMES))), dt=p.time_step, n_steps=n_steps, outputs=outputs,
                        state_bound=bound, state_names=STATE_NAMES)
        t = res.t
        o = res.outputs
        handwheel = np.array([rhs.handwheel(float(ti)) for ti in t])
        origin = p.steering_start + 0.5 * p.steering_rise_time
        common = dict(origin=origin, start=p.steering_start, steady_window=p.steady_window,
                      settle_window=p.settle_window, settle_tolerance=p.settle_tolerance)
        with np.errstate(invalid="ignore"):
            metrics = {
                "lateral_acc": step_response_metrics(t, o["lateral_acc"], **common, settle_floor=0.005),
                "yaw_rate": step_response_metrics(t, o["yaw_rate"], **common, settle_floor=1e-4),
                "roll": step_response_metrics(t, o["roll"], **common, settle_floor=1e-4),
                "sideslip": step_response_metrics(t, o["sideslip"], **common, settle_floor=2e-4),
            }
        ay, yaw, roll, beta = (metrics[k] for k in ("lateral_acc", "yaw_rate", "roll", "sideslip"))
        Y = np.stack([ay["steady"], np.degrees(beta["steady"]), np.degrees(roll["steady"]), ay["delay"],
                      yaw["delay"], roll["delay"], yaw["overshoot"], yaw["response_time"]], axis=1)
        status = np.full(n, OK, dtype=object)
        message = [""] * n
        where = f"{self.name}/jturn_100"
        diverged = res.messages()
        max_beta = np.nanmax(np.abs(o["sideslip"]), axis=1, initial=0.0)
        turn = 1.0 if p.handwheel_angle > 0 else -1.0
        for i in range(n):
            reason = ""
            if diverged[i]:
                reason = diverged[i]
            elif max_beta[i] > p.spin_sideslip_limit:
                k = int(np.argmax(np.abs(o["sideslip"][i]) > p.spin_sideslip_limit))
                reason = (f"spins: sideslip reached {math.degrees(p.spin_sideslip_limit):g} deg at "
                          f"t = {t[k]:.3f} s")
            elif not (turn * yaw["steady"][i] > 0 and turn * ay["steady"][i] > 0):
                reason = (f"turns the wrong way: steady yaw rate {math.degrees(yaw['steady'][i]):.3g} deg/s, "
                          f"lateral acceleration {ay['steady'][i]:.3g} m/s^2 for a handwheel step of "
                          f"{math.degrees(p.handwheel_angle):g} deg")
            else:
                unsettled = [name for name, m in metrics.items() if not m["settled"][i]]
                if unsettled:
                    worst = max(unsettled, key=lambda k: metrics[k]["variation"][i])
                    reason = (f"does not settle (limit cycle or slow drift): {worst} varies by "
                              f"{100 * metrics[worst]['variation'][i]:.3g} % of its mean over the last "
                              f"{p.settle_window:g} s")
                elif not np.isfinite(Y[i]).all():
                    reason = "a response never crosses 50 % or 90 % of its steady state"
            if reason:
                status[i] = FAILED
                message[i] = f"{where}: {reason}"
        Y[status != OK] = np.nan
        return JTurnResponse(t, np.broadcast_to(handwheel, (n, t.size)), o["lateral_acc"], o["yaw_rate"],
                             o["sideslip"], o["roll"], metrics, Y, status, message)

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        res = self.simulate(X)
        return Evaluation(res.Y, res.status, res.message)
