"""The full-car ride model: 36 design variables, cleat, potholes and rough road (seed Tab. 5-7).

See the package docstring for the structure; this module holds the fixed
parameters (:class:`FullCarParameters`), the design variables, the running
conditions and the :class:`FullCarRide` model.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np
from scipy.integrate import solve_ivp

from ...errors import ConfigError
from ...simulate.base import FAILED, OK, Condition, Evaluation, Index, Model
from ...space import DesignSpace, Variable
from ..integrate import integrate
from ..reference_car import BUSHINGS, ReferenceCar
from ..road_cache import RoadTableCache
from .assembly import COORDINATES, WHEELS, Assembly, assemble
from .equations import (N_POS, N_STATES, STATE_NAMES, Braking, Designs, FullCarRHS, RoadTable, braking_equilibrium,
                        relax_hydro_bushes, static_equilibrium)
from .events import braking_start_speed, road_table
from .indexes import EventRecorder, NoiseTransferFunctions, load_noise_transfer_functions, noise_force_index
from ..parameter import parameter as _p

__all__ = ["FullCarRide", "FullCarParameters", "FullCarProblem", "variables", "CONDITIONS"]

#: Coordinates measured from the nominal straight path, with no stiffness to it.
_FREE = ("body_x", "body_y", "body_yaw", "fl_x", "fl_y", "fr_x", "fr_y", "rl_x", "rr_x", "subframe_x")

#: Bumped when the equations change, so a study store never mixes results of two versions.
EQUATIONS_VERSION = 5  # 2: front and rear anti-roll bars (ReferenceCar.front_anti_roll_bar); 3: load-dependent,
#                         friction-limited longitudinal tyre force, braking events, potholes per speed; 4: the
#                         braking events' subframe_mount_force_peak (the other indexes as in 3); 5: the lower arms'
#                         rear hydro-bushes (two states), braking events that slow down (V(t) = V0 - a t)



@dataclass(frozen=True)
class FullCarParameters:
    """Fixed (non-design) data of the ride model: the car, the events and the numerics.

    Every field carries ``unit`` and ``source`` metadata. ``car_file``, if set,
    replaces ``car`` by the vehicle read from that TOML file
    (:meth:`ReferenceCar.from_toml`), so a study file can point at a user's car.
    """

    car: ReferenceCar = _p(ReferenceCar(), "-", "E/S", "the vehicle (chassisopt.vehicle.reference_car)")
    car_file: str = _p("", "-", "-", "TOML vehicle file replacing `car` (empty: the reference car)")
    cleat_length: float = _p(0.100, "m", "S", "cleat length along the track (seed paper)")
    cleat_height: float = _p(0.025, "m", "S", "cleat height (seed paper)")
    pothole_length: float = _p(0.5, "m", "E", "pothole length at 40 km/h, braking pothole included (docs/physics.md "
                               "§2.3; not given by the paper)")
    pothole_length_80: float = _p(1.0, "m", "E", "pothole length at 80 km/h (docs/physics.md §2.3: long enough "
                                  "that the wheels drop into it)")
    pothole_length_120: float = _p(1.0, "m", "E", "pothole length at 120 km/h (docs/physics.md §2.3)")
    pothole_depth: float = _p(0.06, "m", "E", "pothole depth (docs/physics.md §2.3: 0.05-0.08)")
    one_sided_pothole_side: str = _p("left", "-", "E", "track of the one-sided pothole: left or right")
    road_class: str = _p("C", "-", "E", "ISO 8608 class of the rough road (docs/physics.md §2.3: B/C; paper: unknown)")
    road_seed: int = _p(0, "-", "E", "seed of the rough road's random phases, the same road for every design")
    road_fade_in: float = _p(10.0, "m", "E", "raised-cosine fade-in of the random profile")
    braking_deceleration: float = _p(3.924, "m/s^2", "E", "deceleration of the braking events, 0.4 g "
                                     "(docs/physics.md §2.3: 0.3-0.5 g)")
    brake_slip_limit: float = _p(0.10, "-", "E", "braking slip up to which the full brake torque acts (anti-lock)")
    brake_slip_release: float = _p(0.15, "-", "E", "braking slip at which the brake torque has fallen to zero")
    obstacle_lead_time: float = _p(0.2, "s", "E", "time before the front cams touch the obstacle")
    obstacle_duration: float = _p(2.0, "s", "E", "simulated time of an obstacle event (index window)")
    rough_road_duration: float = _p(30.0, "s", "E", "simulated time on the rough road (500 m at 60 km/h)")
    rough_road_discard: float = _p(3.0, "s", "E", "start left out of the rough-road indexes (fade-in, filters)")
    time_step: float = _p(5e-4, "s", "C", "RK4 step (convergence: see the tests)")
    braking_time_step: float = _p(2.5e-4, "s", "C", "RK4 step of the braking events: braking preloads the "
                                  "lower-arm bushings into their progressive zones, where the pothole's peaks "
                                  "need half the step (convergence: see the tests)")
    sample_rate: float = _p(1000.0, "Hz", "S", "sampling of the index signals (ISO 2631 filters need >= 1 kHz)")
    road_grid_spacing: float = _p(1e-3, "m", "C", "grid of the tandem-cam road filter")
    seat_lowpass_frequency: float = _p(30.0, "Hz", "S", "zero-phase Butterworth low-pass before peak-to-peak")
    seat_lowpass_order: int = _p(4, "-", "S", "order of that low-pass")
    max_lift_off_time: float = _p(0.2, "s", "E", "a wheel off the road longer than this fails the row")
    noise_transfer_functions: str = _p("", "-", "E", "JSON file of the 22 NTFs (empty: the packaged estimates)")
    noise_taper: float = _p(0.1, "-", "E", "share of the window tapered at its end before the FFT")
    position_bound: float = _p(0.5, "m or rad", "E", "a coordinate beyond this from static is divergence")
    velocity_bound: float = _p(50.0, "m/s or rad/s", "E", "a velocity beyond this is divergence")
    force_bound: float = _p(1e6, "N", "E", "a tyre-force state beyond this is divergence")

    def __post_init__(self) -> None:
        where = "FullCarParameters"
        if not isinstance(self.car, ReferenceCar):
            raise ConfigError(f"{where}: car must be a ReferenceCar, got {type(self.car).__name__}")
        for name in ("car_file", "noise_transfer_functions"):
            if not isinstance(getattr(self, name), str):
                raise ConfigError(f"{where}: {name} must be a file path string, got {getattr(self, name)!r}")
        if self.one_sided_pothole_side not in ("left", "right"):
            raise ConfigError(f"{where}: one_sided_pothole_side must be 'left' or 'right', "
                              f"got {self.one_sided_pothole_side!r}")
        if not isinstance(self.road_class, str):
            raise ConfigError(f"{where}: road_class must be an ISO 8608 class letter, got {self.road_class!r}")
        for name in ("road_seed", "seat_lowpass_order"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ConfigError(f"{where}: {name} must be an integer >= 0, got {value!r}")
        if self.seat_lowpass_order < 1:  # order 0 would be no filter at all, silently
            raise ConfigError(f"{where}: seat_lowpass_order must be >= 1 (the Butterworth low-pass's order), "
                              f"got {self.seat_lowpass_order!r}")
        skip = {"car", "car_file", "noise_transfer_functions", "one_sided_pothole_side", "road_class",
                "road_seed", "seat_lowpass_order"}
        for f in fields(self):
            if f.name in skip:
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{where}: {f.name} must be a number in {f.metadata['unit']}, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ConfigError(f"{where}: {f.name} must be finite and >= 0 {f.metadata['unit']}, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        for name in ("cleat_length", "pothole_length", "pothole_length_80", "pothole_length_120",
                     "braking_deceleration", "brake_slip_limit", "brake_slip_release", "obstacle_duration", "rough_road_duration", "time_step", "braking_time_step",
                     "road_grid_spacing", "seat_lowpass_frequency", "max_lift_off_time", "position_bound",
                     "velocity_bound", "force_bound"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{where}: {name} must be > 0, got {getattr(self, name)!r}")
        if self.brake_slip_release <= self.brake_slip_limit:
            raise ConfigError(f"{where}: brake_slip_release ({self.brake_slip_release:g}) must exceed "
                              f"brake_slip_limit ({self.brake_slip_limit:g})")
        if self.rough_road_discard >= self.rough_road_duration:
            raise ConfigError(f"{where}: rough_road_discard ({self.rough_road_discard:g} s) must be shorter "
                              f"than rough_road_duration ({self.rough_road_duration:g} s)")
        for name in ("time_step", "braking_time_step"):
            step = getattr(self, name)
            ratio = 1.0 / (self.sample_rate * step) if self.sample_rate > 0 else 0.0
            if self.sample_rate < 1000.0 or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise ConfigError(f"{where}: sample_rate must be >= 1000 Hz and 1/{name} ({1 / step:g} Hz) "
                                  f"divided by an integer, got {self.sample_rate:g} Hz")
        if self.seat_lowpass_frequency >= self.sample_rate / 2:
            raise ConfigError(f"{where}: seat_lowpass_frequency must be below half the sample_rate, "
                              f"got {self.seat_lowpass_frequency:g} Hz")

    def evolve(self, **changes: object) -> "FullCarParameters":
        """A copy with *changes* applied (and validated)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def vehicle(self) -> ReferenceCar:
        """The car simulated: ``car``, or the one read from ``car_file``."""
        return ReferenceCar.from_toml(self.car_file) if self.car_file else self.car

    def to_dict(self) -> dict:
        data = asdict(self)
        data["car"] = self.vehicle().to_dict()
        return data


# ------------------------------------------------------------------------------ variables

#: (bushing, stiffness range N/mm) of the seed's Tab. 5 (docs/variables.md).
_BUSHING_RANGES = {
    "lca_front_bushing_x": (500.0, 1500.0),
    "lca_front_bushing_y": (5000.0, 10000.0),
    "lca_rear_bushing_x": (300.0, 1000.0),
    "lca_rear_bushing_y": (1000.0, 3000.0),
    "subframe_front_mount_x": (500.0, 2000.0),
    "subframe_front_mount_z": (1000.0, 3000.0),
    "subframe_rear_mount_x": (500.0, 2000.0),
    "subframe_rear_mount_z": (1000.0, 3000.0),
}
#: Static (rubber) rate of the LCA rear bushing in y when it is a hydro-bush, N/mm [E]: softer at rest than the
#: rubber bushing it replaces, its fluid branch stiffening it with frequency (docs/physics.md §1.1, §2.6).
_HYDRO_STATIC_RANGE = (300.0, 1000.0)


def variables(car: ReferenceCar | None = None) -> tuple[Variable, ...]:
    """The 36 body-suspension design variables, references from *car* (default: the reference car).

    Names and ranges are shared with the handling model (docs/variables.md).
    """
    car = car or ReferenceCar()
    out = []
    # Bump-stop engagement: an engagement of 60/65 mm in 40-80/45-85 mm was the first choice, but the seed's
    # events then never reach the stop (the 40 km/h pothole, the hardest, peaks at 44 mm of
    # jounce front and 40 mm rear), which leaves engagement and exponent inert; the reference
    # car's jounce bumpers are touched at 35/32 mm instead, in ranges of 20-60 mm.
    for axle, k_range, e_range in (("front", (17.0, 32.0), (20.0, 60.0)), ("rear", (15.0, 28.0), (20.0, 60.0))):
        out += [
            Variable(f"{axle}_spring_stiffness", *k_range, getattr(car, f"{axle}_spring_stiffness") / 1e3, "N/mm",
                     f"{axle} spring wheel rate K", 1e3),
            Variable(f"{axle}_bump_stop_engagement", *e_range, getattr(car, f"{axle}_bump_stop_engagement") * 1e3,
                     "mm", f"{axle} free jounce travel to the bump stop X_it", 1e-3),
            Variable(f"{axle}_bump_stop_exponent", 2.0, 4.0, getattr(car, f"{axle}_bump_stop_exponent"), "-",
                     f"{axle} bump-stop exponent i", 1.0),
            Variable(f"{axle}_damper_bump_low_speed_ratio", 0.6, 1.6, 1.0, "-",
                     f"{axle} c_bl / reference c_bl", 1.0),
            Variable(f"{axle}_damper_rebound_low_speed_ratio", 0.6, 1.6, 1.0, "-",
                     f"{axle} c_rl / reference c_rl", 1.0),
            Variable(f"{axle}_damper_high_speed_ratio", 0.6, 1.6, 1.0, "-", f"{axle} r_h / reference r_h", 1.0),
        ]
    for name in BUSHINGS:
        lo, hi = _BUSHING_RANGES[name]
        text = name.replace("_", " ")
        what = f"{text} stiffness K"
        if name == "lca_rear_bushing_y" and car.lca_rear_bushing_y_hydro_stiffening > 1.0:
            lo, hi = _HYDRO_STATIC_RANGE
            what = f"{text} (hydro-bush) static rate K"
        out += [
            Variable(f"{name}_stiffness", lo, hi, car.bushing(name)[0] / 1e3, "N/mm", what, 1e3),
            Variable(f"{name}_linear_limit", 0.5, 3.0, car.bushing_linear_limit * 1e3, "mm",
                     f"{text} linear-zone limit X_it", 1e-3),
            Variable(f"{name}_exponent", 2.0, 3.0, car.bushing_exponent, "-", f"{text} progressive exponent i", 1.0),
        ]
    return tuple(out)


# ------------------------------------------------------------------------------ conditions

_WHEEL_FORCE = Index("wheel_force_rms_max", "N", "min",
                     "largest over the four wheels of the RMS dynamic vertical tyre force")
_SEAT_Z = Index("seat_vert_acc_pp", "m/s^2", "min", "seat vertical acceleration, peak to peak (30 Hz low-pass)")
CONDITIONS = (
    ("cleat_30", "cleat", 30.0),
    ("cleat_50", "cleat", 50.0),
    ("pothole_40", "pothole", 40.0),
    ("pothole_80", "pothole", 80.0),
    ("pothole_120", "pothole", 120.0),
    ("one_sided_pothole_40", "one_sided_pothole", 40.0),
    ("one_sided_pothole_80", "one_sided_pothole", 80.0),
    ("one_sided_pothole_120", "one_sided_pothole", 120.0),
    ("rough_60", "rough", 60.0),
    ("braking_pothole_40", "braking_pothole", 40.0),
    ("braking_cleat_50", "braking_cleat", 50.0),
)
_SEAT_X = Index("seat_long_acc_pp", "m/s^2", "min", "seat longitudinal acceleration with g*pitch, peak to peak (30 Hz)")
_WHEEL_X = Index("wheel_long_force_peak", "N", "min",
                 "largest longitudinal force at a wheel centre (tyre on wheel, steady braking included)")
_LCA = Index("lca_bushing_force_peak", "N", "min",
             "largest resultant (x, y) force in a lower-control-arm bushing, elastic and damping")
_SUBFRAME = Index("subframe_mount_force_peak", "N", "min",
                  "largest resultant (x, z) force in a rear-subframe mount, elastic and damping")
_INDEXES = {
    "cleat": (
        _SEAT_X,
        _WHEEL_FORCE,
        Index("interior_noise_force_rms", "N", "min", "interior-noise index: RMS of the NTF-weighted body "
              "attachment forces over the largest NTF level (a force, not a sound pressure; was "
              "interior_noise_rms in Pa)"),
    ),
    "pothole": (_SEAT_Z, _WHEEL_FORCE),
    "one_sided_pothole": (
        _SEAT_Z, _WHEEL_FORCE,
        Index("pitch_acc_pp", "rad/s^2", "min", "body pitch acceleration, peak to peak (30 Hz)"),
        Index("pitch_acc_rms", "rad/s^2", "min", "body pitch acceleration, RMS (30 Hz)"),
        Index("roll_acc_pp", "rad/s^2", "min", "body roll acceleration, peak to peak (30 Hz)"),
        Index("roll_acc_rms", "rad/s^2", "min", "body roll acceleration, RMS (30 Hz)"),
    ),
    "rough": (
        Index("discomfort", "m/s^2", "min", "ISO 2631-1 discomfort at the seat, (a_wx^2 + a_wz^2)^0.5, Wd/Wk"),
        _WHEEL_FORCE,
    ),
    "braking_pothole": (_SEAT_Z, _SEAT_X, _WHEEL_X, _LCA, _SUBFRAME),
    "braking_cleat": (_SEAT_X, _WHEEL_X, _LCA, _SUBFRAME),
}
#: The road of each event kind (a braking event runs over the obstacle of its constant-speed twin).
_ROAD_KIND = {"cleat": "cleat", "pothole": "pothole", "one_sided_pothole": "one_sided_pothole", "rough": "rough",
              "braking_pothole": "pothole", "braking_cleat": "cleat"}


@dataclass
class FullCarProblem:
    """One event set up for a batch of designs: what :func:`integrate` needs.

    Attributes
    ----------
    rhs : FullCarRHS
    y0 : ndarray of shape (n_designs, 64)
        Static equilibrium at rest.
    ok : ndarray of shape (n_designs,) of bool
        False where no static equilibrium was found.
    """

    rhs: FullCarRHS
    car: ReferenceCar
    assembly: Assembly
    designs: Designs
    road: RoadTable
    y0: np.ndarray
    ok: np.ndarray
    time_step: float
    state_bound: np.ndarray

    @property
    def n_steps(self) -> int:
        return int(round(self.road.duration / self.time_step))

    def design_rhs(self, i: int):
        """Right-hand side of design ``i`` alone for ``scipy.integrate.solve_ivp``: ``f(t, y) -> dy``, y (64,).

        The batched right-hand side on a batch of one: the same equations, never a
        second copy. ``f.batch`` is that batch right-hand side.
        """
        one = FullCarRHS(self.car, self.assembly, self.designs.take(i), self.road, self.rhs.braking)

        def f(t: float, y: np.ndarray) -> np.ndarray:
            return one(t, np.asarray(y, dtype=float).reshape(1, -1))[0]

        f.batch = one  # type: ignore[attr-defined]
        return f


class FullCarRide(Model):
    """Full-vehicle ride model: 36 design variables, 11 running conditions (seed Tab. 5-7, and braking).

    Parameters
    ----------
    parameters : FullCarParameters, optional
        Fixed data; default the reference C-segment car and the docs/physics.md §2.3 events.

    Notes
    -----
    Conditions: ``cleat_30``, ``cleat_50`` (100 × 25 mm cleat across both tracks:
    ``seat_long_acc_pp``, ``wheel_force_rms_max``, ``interior_noise_force_rms`` in N);
    ``pothole_40/80/120`` (60 mm deep across both tracks, 0.5 m long at 40 km/h and 1.0 m
    at 80 and 120: ``seat_vert_acc_pp``, ``wheel_force_rms_max``);
    ``one_sided_pothole_40/80/120`` (left track: the same plus ``pitch_acc_pp``,
    ``pitch_acc_rms``, ``roll_acc_pp``, ``roll_acc_rms``); ``rough_60`` (ISO 8608 class C,
    30 s: ``discomfort``, ``wheel_force_rms_max``); ``braking_pothole_40`` (braking at
    ``braking_deceleration`` over the 40 km/h pothole: ``seat_vert_acc_pp``,
    ``seat_long_acc_pp``, ``wheel_long_force_peak``, ``lca_bushing_force_peak``,
    ``subframe_mount_force_peak``) and ``braking_cleat_50`` (over the cleat: the last four). All minimised, SI units. A
    braking event starts in steady braking (pitched, bushings preloaded) and slows at
    ``braking_deceleration`` throughout, reaching the obstacle at the event's speed: it runs in a
    frame decelerating with the car, where the road passes at ``V(t) = V0 - a t``. A row fails (status ``failed``, a message naming
    the condition) when no static equilibrium is found, the integration diverges,
    or a wheel stays off the road longer than ``max_lift_off_time``.
    """

    name = "full_car_ride"
    #: Designs per call. The right-hand side is some 80 NumPy calls on (elements, designs) blocks and
    #: three small shared matrix products; its CPU time per design is lowest near 500 designs
    #: (0.61 µs a design and call at 500 against 0.70 at 250 and 0.73 at 1000: the working set of
    #: 1000 designs leaves the cache). Memory per 500 designs: 64 MB of obstacle histories and, on
    #: a cleat, 176 MB of float32 attachment forces (22 paths x 4001 samples).
    preferred_batch_size = 500

    def __init__(self, parameters: FullCarParameters | None = None) -> None:
        if parameters is None:
            parameters = FullCarParameters()
        if not isinstance(parameters, FullCarParameters):
            raise ConfigError(f"FullCarRide: parameters must be FullCarParameters, got {type(parameters).__name__}")
        self.parameter_set = parameters
        self.car = parameters.vehicle()
        self.assembly = assemble(self.car)
        self.space = DesignSpace(variables(self.car))
        self.ntf: NoiseTransferFunctions = load_noise_transfer_functions(parameters.noise_transfer_functions or None)
        self.conditions = tuple(self._condition(*c) for c in CONDITIONS)
        self._roads: RoadTableCache[RoadTable] = RoadTableCache()

    def _condition(self, name: str, kind: str, speed: float) -> Condition:
        p = self.parameter_set
        road = _ROAD_KIND[kind]
        if road == "cleat":
            extra = {"length": p.cleat_length, "height": p.cleat_height, "duration": p.obstacle_duration}
            text = f"{p.cleat_length * 1e3:g} x {p.cleat_height * 1e3:g} mm cleat at {speed:g} km/h"
        elif road in ("pothole", "one_sided_pothole"):
            length = self.pothole_length(speed)
            extra = {"length": length, "depth": p.pothole_depth, "duration": p.obstacle_duration}
            where = f"{p.one_sided_pothole_side} track" if kind == "one_sided_pothole" else "both tracks"
            text = f"{length:g} m x {p.pothole_depth * 1e3:g} mm pothole, {where}, at {speed:g} km/h"
            if kind == "one_sided_pothole":
                extra["side"] = p.one_sided_pothole_side
        else:
            extra = {"road_class": p.road_class, "road_seed": p.road_seed, "duration": p.rough_road_duration,
                     "discard": p.rough_road_discard}
            text = f"ISO 8608 class {p.road_class} road at {speed:g} km/h (seed {p.road_seed})"
        if kind.startswith("braking_"):
            braking_start_speed(speed, p.braking_deceleration, p.obstacle_lead_time, p.obstacle_duration)
            extra.update(deceleration=p.braking_deceleration, slip_limit=p.brake_slip_limit,
                         slip_release=p.brake_slip_release)
            text = (f"braking at {p.braking_deceleration / self.car.gravity:.2g} g over a "
                    + text.replace(f"at {speed:g} km/h", f"reached at {speed:g} km/h"))
        return Condition(name, _INDEXES[kind], text, {"kind": kind, "speed_kmh": speed, **extra})

    def pothole_length(self, speed_kmh: float) -> float:
        """Pothole length (m) of the events at *speed_kmh*: ``pothole_length_80`` / ``_120`` there, else
        ``pothole_length``."""
        p = self.parameter_set
        return {80.0: p.pothole_length_80, 120.0: p.pothole_length_120}.get(float(speed_kmh), p.pothole_length)

    def parameters(self) -> dict:
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict(), "ntf": self.ntf.digest()}

    def cost(self, condition: str) -> float:
        """Relative CPU cost of one design in *condition*: its number of time steps."""
        duration = float(self.condition(condition).parameters["duration"])
        return float(round(duration / self.time_step(condition)))

    def call_overhead(self, condition: str) -> float:
        """A call's own work, in designs' worth: 200.

        Each time step runs the same few hundred array operations whatever the batch width.
        Measured on one core (CPU time, best of 1-3 runs): ``cleat_30`` takes 2.7 s for 8 designs
        and 7.3 s for 256, ``braking_cleat_50`` 8.4 s and 16.4 s, ``rough_60`` 59.8 s and
        120.5 s: 140, 250 and 240 designs' worth.
        """
        self.condition(condition)
        return 200.0

    def time_step(self, condition: str) -> float:
        """RK4 step (s) of *condition*: ``braking_time_step`` for the braking events, else ``time_step``."""
        p = self.parameter_set
        return p.braking_time_step if self.condition(condition).name.startswith("braking_") else p.time_step

    # -- designs -----------------------------------------------------------------------
    def designs(self, X: np.ndarray) -> Designs:
        """Per-design SI parameter arrays of validated designs ``X`` (n_designs, 36)."""
        si = self.space.to_si(X)
        col = {name: si[:, j] for j, name in enumerate(self.space.names)}
        car = self.car

        def axles(name: str, front_ref: float = 1.0, rear_ref: float = 1.0) -> np.ndarray:
            f, r = col[f"front_{name}"] * front_ref, col[f"rear_{name}"] * rear_ref
            return np.ascontiguousarray(np.stack([f, f, r, r], axis=1))

        def bushings(what: str) -> np.ndarray:
            one = np.stack([col[f"{b}_{what}"] for b in BUSHINGS], axis=1)
            return np.ascontiguousarray(np.concatenate([one, one], axis=1))

        return Designs(
            spring_stiffness=axles("spring_stiffness"),
            bump_engagement=axles("bump_stop_engagement"),
            bump_exponent=axles("bump_stop_exponent"),
            damper_bump_low_speed=axles("damper_bump_low_speed_ratio", car.front_damper_bump_low_speed,
                                        car.rear_damper_bump_low_speed),
            damper_rebound_low_speed=axles("damper_rebound_low_speed_ratio", car.front_damper_rebound_low_speed,
                                           car.rear_damper_rebound_low_speed),
            damper_high_speed_ratio=axles("damper_high_speed_ratio", car.front_damper_high_speed_ratio,
                                          car.rear_damper_high_speed_ratio),
            bushing_stiffness=bushings("stiffness"),
            bushing_linear_limit=bushings("linear_limit"),
            bushing_exponent=bushings("exponent"),
        )

    def road(self, condition: str) -> RoadTable:
        """Effective road of *condition* (computed once per model, then cached)."""
        return self._roads.get(condition, lambda: self._build_road(condition))

    def _build_road(self, condition: str) -> RoadTable:
        cond = self.condition(condition)
        p = self.parameter_set
        c = cond.parameters
        return road_table(
            self.car, kind=_ROAD_KIND[c["kind"]], speed_kmh=c["speed_kmh"], duration=c["duration"],
            time_step=self.time_step(condition), grid_spacing=p.road_grid_spacing, lead_time=p.obstacle_lead_time,
            cleat_length=p.cleat_length, cleat_height=p.cleat_height,
            pothole_length=self.pothole_length(c["speed_kmh"]), pothole_depth=p.pothole_depth,
            side=p.one_sided_pothole_side, road_class=p.road_class, road_seed=p.road_seed, fade_in=p.road_fade_in,
            deceleration=c.get("deceleration", 0.0))

    def problem(self, X: np.ndarray, condition: str) -> FullCarProblem:
        """Set up *condition* for designs ``X``: right-hand side and static equilibrium."""
        X = self.space.validate(X)
        return self._problem(self.designs(X), self.condition(condition).name)

    def _problem(self, d: Designs, condition: str) -> FullCarProblem:
        p = self.parameter_set
        road = self.road(condition)
        c = self.condition(condition).parameters
        braking = (Braking(c["deceleration"], c["slip_limit"], c["slip_release"])
                   if c["kind"].startswith("braking_") else None)
        rhs = FullCarRHS(self.car, self.assembly, d, road, braking)
        if braking is None:
            pos, ok = static_equilibrium(rhs)
            y0 = np.zeros((d.n, N_STATES))
            y0[:, :N_POS] = np.where(ok[:, None], pos, 0.0)
            relax_hydro_bushes(rhs, y0)
        else:
            y0, ok = braking_equilibrium(rhs)
        bound = np.full(N_STATES, p.velocity_bound)
        bound[:N_POS] = p.position_bound
        # no stiffness holds the car's fore-aft and lateral position or its heading: a car that
        # loses 0.1 % of its speed on a rough road drifts metres behind the nominal position
        # without anything diverging, so those coordinates are bounded loosely
        bound[[COORDINATES.index(c) for c in _FREE]] = 1e3
        bound[46:50] = 20.0 * p.velocity_bound  # wheel-spin deviation, rad/s
        bound[50:58] = p.force_bound
        bound[58:62] = 5.0 * max(self.car.front_damper_friction, self.car.rear_damper_friction)
        bound[62:64] = p.position_bound  # the hydro-bushes' damper deflections, m
        return FullCarProblem(rhs=rhs, car=self.car, assembly=self.assembly, designs=d, road=road, y0=y0, ok=ok,
                              time_step=self.time_step(condition), state_bound=bound)

    def recorder(self, prob: FullCarProblem, condition: str) -> EventRecorder:
        """The index recorder of *condition* for the designs of *prob*."""
        p = self.parameter_set
        kind = self.condition(condition).parameters["kind"]
        every = int(round(1.0 / (p.sample_rate * prob.time_step)))
        n_records = prob.n_steps // every + 1
        # the static tyre loads follow from statics alone (60/40, left = right): the same for every design
        return EventRecorder(prob.designs.n, n_records, p.sample_rate, self.assembly.seat, self.car.gravity,
                             np.tile(self.assembly.static_wheel_load, (prob.designs.n, 1)),
                             rough=kind == "rough", noise=kind == "cleat", noise_paths=self.assembly.noise_paths,
                             discard=p.rough_road_discard if kind == "rough" else 0.0,
                             peaks=kind.startswith("braking_"))

    def reduce_indexes(self, rec: EventRecorder, condition: str) -> np.ndarray:
        """Index values (n_designs, n_indexes) of *condition* from a filled recorder."""
        p = self.parameter_set
        kind = self.condition(condition).parameters["kind"]
        wheel = rec.wheel_force_rms_max()
        if kind == "rough":
            return np.column_stack([rec.discomfort(), wheel])
        a_x, a_z, pitch, roll = rec.filtered(p.seat_lowpass_frequency, int(p.seat_lowpass_order))
        pp = lambda s: s.max(axis=1) - s.min(axis=1)  # noqa: E731
        rms = lambda s: np.sqrt(np.mean(s * s, axis=1))  # noqa: E731
        if kind == "cleat":
            noise = noise_force_index(rec.forces[:, :, :rec.k], p.sample_rate, self.ntf, taper=p.noise_taper)
            return np.column_stack([pp(a_x), wheel, noise])
        if kind == "pothole":
            return np.column_stack([pp(a_z), wheel])
        if kind == "braking_pothole":
            return np.column_stack([pp(a_z), pp(a_x), rec.peak_long_force, rec.peak_lca_force,
                                    rec.peak_subframe_force])
        if kind == "braking_cleat":
            return np.column_stack([pp(a_x), rec.peak_long_force, rec.peak_lca_force, rec.peak_subframe_force])
        return np.column_stack([pp(a_z), wheel, pp(pitch), rms(pitch), pp(roll), rms(roll)])

    # -- simulation --------------------------------------------------------------------
    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        return self._simulate(X, condition)[0]

    def simulate(self, X: np.ndarray, condition: str) -> tuple[Evaluation, EventRecorder]:
        """:meth:`evaluate` of designs ``X`` (n_designs, 36) in *condition*, with its filled recorder.

        The recorder holds what the indexes were reduced from, e.g. ``longest_airborne``
        (n_designs, 4), the longest time in s each wheel spent off the road.
        """
        X = self.space.validate(X)
        return self._simulate(X, self.condition(condition))

    def _simulate(self, X: np.ndarray, condition: Condition) -> tuple[Evaluation, EventRecorder]:
        p = self.parameter_set
        d = self.designs(X)
        prob = self._problem(d, condition.name)
        rec = self.recorder(prob, condition.name)
        rhs = prob.rhs
        every = int(round(1.0 / (p.sample_rate * prob.time_step)))

        def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> None:
            rec(t, y, dy, rhs)

        res = integrate(rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, outputs=outputs, record_every=every,
                        state_bound=prob.state_bound, check_every=10, state_names=STATE_NAMES)
        Y = self.reduce_indexes(rec, condition.name)
        return self._rows(Y, prob, rec, res.messages(), condition.name), rec

    def _rows(self, Y: np.ndarray, prob: FullCarProblem, rec: EventRecorder, messages: list[str],
              condition: str) -> Evaluation:
        n = Y.shape[0]
        status = np.full(n, OK, dtype=object)
        message = [""] * n
        where = f"{self.name}/{condition}"
        limit = self.parameter_set.max_lift_off_time
        for i in range(n):
            if not prob.ok[i]:
                status[i], message[i] = FAILED, f"{where}: no static equilibrium found"
            elif messages[i]:
                status[i], message[i] = FAILED, f"{where}: {messages[i]}"
            elif rec.longest_airborne[i].max() > limit:
                j = int(np.argmax(rec.longest_airborne[i]))
                status[i] = FAILED
                message[i] = (f"{where}: wheel {WHEELS[j]} off the road for {rec.longest_airborne[i, j]:.3f} s "
                              f"(limit {limit:g} s)")
        return Evaluation(Y, status, message)

    def reference_evaluate(self, X: np.ndarray, condition: str, *, rtol: float = 1e-6, atol: float = 1e-9,
                           method: str = "RK45", max_step: float = 2e-3) -> Evaluation:
        """The same indexes by a per-design adaptive integration (:func:`scipy.integrate.solve_ivp`).

        Each design is integrated alone at tolerance ``rtol``/``atol``; its dense
        output is sampled at the record times and passed through the same recorder,
        so only the integrator differs from :meth:`evaluate`. ``max_step`` (s) keeps
        the adaptive step from striding over an obstacle while the car is at rest.
        Slow (seconds per design and event): a reference for the batch integrator.
        """
        X = self.space.validate(X)
        cond = self.condition(condition)
        p = self.parameter_set
        d = self.designs(X)
        prob = self._problem(d, cond.name)
        every = int(round(1.0 / (p.sample_rate * prob.time_step)))
        t_end = prob.n_steps * prob.time_step
        times = np.arange(0, prob.n_steps + 1, every) * prob.time_step
        rows, messages, recs = [], [], []
        for i in range(d.n):
            f = prob.design_rhs(i)
            sol = solve_ivp(f, (0.0, t_end), prob.y0[i], method=method, rtol=rtol, atol=atol, dense_output=True,
                            max_step=max_step)
            one = FullCarProblem(rhs=f.batch, car=self.car, assembly=self.assembly, designs=d.take(i),
                                 road=prob.road, y0=prob.y0[i:i + 1], ok=prob.ok[i:i + 1],
                                 time_step=prob.time_step, state_bound=prob.state_bound)
            rec = self.recorder(one, cond.name)
            for t in times:
                y = sol.sol(t).reshape(1, -1)
                rec(t, y, f.batch(t, y), f.batch)
            rows.append(self.reduce_indexes(rec, cond.name)[0])
            messages.append("" if sol.success else f"solve_ivp: {sol.message}")
            recs.append(rec)
        Y = np.array(rows)
        ev = self._rows(Y, prob, _Stacked(recs), messages, cond.name)
        return ev


class _Stacked:
    """The lift-off records of several one-design recorders, as one."""

    def __init__(self, recs: list[EventRecorder]) -> None:
        self.longest_airborne = np.concatenate([r.longest_airborne for r in recs], axis=0)
