"""The reference car: a C-segment FWD hatchback, McPherson front, trailing-arm rear on a subframe.

One frozen parameter set, SI units inside, every field with its unit and a
source tag in its metadata (docs/physics.md: [S] cited source, [C] computed,
[E] engineering estimate, [M] formula from memory, ``calibration`` fitted to the
seed paper by ``scripts/calibrate_handling.py``)::

    >>> from dataclasses import fields
    >>> f = {f.name: f for f in fields(ReferenceCar)}["front_spring_stiffness"]
    >>> f.metadata["unit"], f.metadata["source"]
    ('N/m', 'C')

The car is shared by the ride model (``chassisopt.vehicle.full_car``) and any
other model of the same vehicle (mass, inertias, CG, wheelbase, tracks, springs,
anti-roll bars, dampers, bushings), such as the handling model (``chassisopt.vehicle.handling``). A user describes their own car in a TOML file:
:meth:`ReferenceCar.to_toml` writes every field with its unit and source as a
comment, :meth:`ReferenceCar.from_toml` reads one back (fields left out keep the
reference value; unknown keys are an error naming the key). Values in the file
are SI, as the comment beside each says (N/m, not N/mm).

Coordinates of the hard points: x forward from the front axle, y to the left
from the centre line, z up from the ground (ISO 8855 axes), at design position.
Left and right are mirror images; the points are given for the left side.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from ..errors import ConfigError, suggest
from .tyre import TyreVertical
from .parameter import parameter as _p

__all__ = ["ReferenceCar", "BUSHINGS", "reference_car", "vehicle_parameter_hint"]

#: The eight bushings/mounts whose laws are design variables (seed paper Tab. 5), as
#: ``bushing_axis`` names; each has ``*_stiffness``, ``*_max_force`` fields here.
BUSHINGS = (
    "lca_front_bushing_x",
    "lca_front_bushing_y",
    "lca_rear_bushing_x",
    "lca_rear_bushing_y",
    "subframe_front_mount_x",
    "subframe_front_mount_z",
    "subframe_rear_mount_x",
    "subframe_rear_mount_z",
)


#: Hard-point offsets that may take any sign (a right-hand-drive seat, a strut top ahead of the axle).
_SIGNED = frozenset({
    "seat_behind_cg", "seat_lateral", "strut_top_behind_axle", "ball_joint_inboard", "lca_front_bushing_ahead",
    "lca_rear_bushing_behind", "subframe_rear_mount_ahead", "subframe_front_mount_ahead",
    "subframe_cg_ahead_of_rear_axle", "rear_arm_pivot_inboard", "strut_top_inboard",
    "lca_front_bushing_inboard", "lca_rear_bushing_inboard", "subframe_mount_lateral",
})



@dataclass(frozen=True)
class ReferenceCar:
    """Fixed data of the reference car (SI); see the module docstring for axes and tags.

    Every field's unit, source and meaning are in ``dataclasses.fields(ReferenceCar)``
    metadata and in the file :meth:`to_toml` writes. Design-variable fields (spring
    rates, bump stops, damper curves, bushing laws) hold the reference design.
    """

    # -- masses and inertias ------------------------------------------------------------
    total_mass: float = _p(1330.0, "kg", "E", "test mass, driver and instrumentation included (docs/physics.md §2.6)")
    front_unsprung_mass: float = _p(40.0, "kg", "S/E", "front unsprung mass per corner, knuckle, wheel, half strut and LCA")
    rear_unsprung_mass: float = _p(35.0, "kg", "S/E", "rear unsprung mass per corner, wheel and trailing arm")
    subframe_mass: float = _p(25.0, "kg", "E", "rear subframe (docs/physics.md §2.1: 20-35 kg)")
    subframe_pitch_inertia: float = _p(1.5, "kg*m^2", "E", "rear subframe pitch inertia about its CG (1-2)")
    subframe_roll_inertia: float = _p(2.5, "kg*m^2", "E", "rear subframe roll inertia about its CG, 25 kg over 1.1 m")
    body_roll_inertia: float = _p(420.0, "kg*m^2", "E", "sprung body I_xx about its CG (docs/physics.md §2.6: 400-450)")
    body_pitch_inertia: float = _p(1800.0, "kg*m^2", "S/C", "sprung body I_yy about its CG (index I_yy/(m a b) about 0.95)")
    body_yaw_inertia: float = _p(2000.0, "kg*m^2", "E", "sprung body I_zz about its CG (docs/physics.md §2.6: 1900-2100)")
    rear_arm_pitch_inertia: float = _p(0.6, "kg*m^2", "E", "trailing arm pitch inertia about the wheel centre, 8 kg over 0.45 m")
    wheel_spin_inertia: float = _p(0.9, "kg*m^2", "E", "spin inertia of a 16 in wheel and tyre (docs/physics.md §1.6: 0.8-1.0)")
    gravity: float = _p(9.81, "m/s^2", "S", "gravitational acceleration")

    # -- layout ---------------------------------------------------------------------------
    wheelbase: float = _p(2.60, "m", "S", "wheelbase (FIAT Stilo 2001)")
    cg_to_front_axle: float = _p(1.04, "m", "E", "total CG behind the front axle, 60/40 FWD")
    cg_height: float = _p(0.54, "m", "S/E", "total CG height above ground (Escort 0.558)")
    front_track: float = _p(1.50, "m", "E", "front track")
    rear_track: float = _p(1.48, "m", "E", "rear track")
    seat_behind_cg: float = _p(0.35, "m", "E", "driver's H-point behind the total CG (docs/physics.md §2.4: 0.30-0.40)")
    seat_lateral: float = _p(0.36, "m", "E", "H-point left of the centre line (left-hand drive)")
    seat_height: float = _p(0.50, "m", "E", "seat cushion height above ground (docs/physics.md §2.4)")

    # -- front McPherson ----------------------------------------------------------------------
    strut_top_height: float = _p(0.75, "m", "E", "strut top mount T height; the knuckle pivots about T in side and front view")
    strut_top_inboard: float = _p(0.13, "m", "E", "T inboard of the wheel centre")
    strut_top_behind_axle: float = _p(0.02, "m", "E", "T behind the front axle (caster offset)")
    ball_joint_height: float = _p(0.165, "m", "E", "lower ball joint L height; lever ratio (h_T - h_L)/(h_T - h_W) about 1.3")
    ball_joint_inboard: float = _p(0.05, "m", "E", "L inboard of the wheel centre")
    lca_front_bushing_inboard: float = _p(0.40, "m", "E", "LCA front bushing F inboard of the wheel centre")
    lca_front_bushing_ahead: float = _p(0.02, "m", "E", "F ahead of the front axle")
    lca_rear_bushing_inboard: float = _p(0.37, "m", "E", "LCA rear bushing R inboard of the wheel centre")
    lca_rear_bushing_behind: float = _p(0.28, "m", "E", "R behind the front axle (the L-arm's leg)")
    lca_bushing_height: float = _p(0.20, "m", "E", "LCA bushing height")

    # -- rear trailing arms on the subframe ------------------------------------------------
    rear_arm_length: float = _p(0.45, "m", "E", "pivot ahead of the rear wheel centre (docs/physics.md §2.1: 0.40-0.50)")
    rear_arm_pivot_inboard: float = _p(0.10, "m", "E", "arm pivot inboard of the wheel centre")
    rear_arm_pivot_height: float = _p(0.33, "m", "E", "arm pivot height")
    rear_spring_lever_ratio: float = _p(0.70, "-", "E", "spring and damper seat lever over arm length (motion "
                                        "ratio, 0.6-0.9)")
    rear_arm_pivot_x_stiffness: float = _p(0.53e6, "N/m", "E/C", "trailing-arm pivot bushing, longitudinal: "
                                           "a comfort (voided) bushing that puts the rear wheel-centre fore-aft "
                                           "modes at 17.7 / 19.7 Hz and leaves the subframe mounts' x rates "
                                           "a say in the ride (docs/physics.md §2.6)")
    rear_arm_pivot_z_stiffness: float = _p(5.0e6, "N/m", "E", "trailing-arm pivot bushing, vertical")
    subframe_cg_ahead_of_rear_axle: float = _p(0.45, "m", "E", "subframe CG ahead of the rear axle")
    subframe_cg_height: float = _p(0.33, "m", "E", "subframe CG height")
    subframe_front_mount_ahead: float = _p(0.75, "m", "E", "front mounts ahead of the rear axle")
    subframe_rear_mount_ahead: float = _p(0.15, "m", "E", "rear mounts ahead of the rear axle")
    subframe_mount_lateral: float = _p(0.45, "m", "E", "mounts left/right of the centre line")
    subframe_mount_height: float = _p(0.38, "m", "E", "mount height")

    # -- springs and stops (at the wheel) ------------------------------------------------------
    front_spring_stiffness: float = _p(24.1e3, "N/m", "C", "front wheel rate K, body 1.25 Hz (docs/physics.md §2.6)")
    rear_spring_stiffness: float = _p(21.4e3, "N/m", "C", "rear wheel rate K, body 1.45 Hz (docs/physics.md §2.6)")
    front_bump_stop_engagement: float = _p(0.035, "m", "E", "front free jounce travel to the jounce bumper X_it "
                                           "(touched in the 40 km/h pothole, see full_car.model.variables)")
    rear_bump_stop_engagement: float = _p(0.032, "m", "E", "rear free jounce travel to the jounce bumper X_it")
    front_bump_stop_exponent: float = _p(3.0, "-", "E", "front bump-stop exponent i")
    rear_bump_stop_exponent: float = _p(3.0, "-", "E", "rear bump-stop exponent i")
    bump_stop_max_force: float = _p(8000.0, "N", "E", "bump stop F_max at full compression (6-12 kN)")
    bump_stop_range: float = _p(0.025, "m", "E", "bump stop X_max - X_it (20-30 mm)")
    rebound_stop_engagement: float = _p(0.080, "m", "E", "rebound travel to the rebound stop")
    rebound_stop_range: float = _p(0.025, "m", "E", "rebound stop X_max - X_it")
    rebound_stop_max_force: float = _p(8000.0, "N", "E", "rebound stop F_max")
    rebound_stop_exponent: float = _p(3.0, "-", "E", "rebound stop exponent")

    # -- anti-roll bars (at the wheels, shared by the ride and handling models) --------------
    front_anti_roll_bar: float = _p(10440.0, "N*m/rad", "calibration",
                                    "front anti-roll bar: roll moment per radian of relative left/right wheel "
                                    "travel over the track, (z_left - z_right)/front_track, at the wheels "
                                    "(fitted to the seed's Tab. 4 roll angle by scripts/calibrate_handling.py)")
    rear_anti_roll_bar: float = _p(0.0, "N*m/rad", "E",
                                   "rear anti-roll bar: roll moment per radian of relative left/right wheel "
                                   "travel over the track, (z_left - z_right)/rear_track, at the wheels (0: none)")

    # -- dampers (at the wheel, docs/physics.md §1.2) and friction (1.3) -----------------------------------
    front_damper_bump_low_speed: float = _p(1200.0, "N*s/m", "E", "front reference c_bl")
    front_damper_rebound_low_speed: float = _p(3000.0, "N*s/m", "E", "front reference c_rl")
    front_damper_high_speed_ratio: float = _p(0.35, "-", "E", "front reference r_h")
    rear_damper_bump_low_speed: float = _p(950.0, "N*s/m", "E", "rear reference c_bl")
    rear_damper_rebound_low_speed: float = _p(2500.0, "N*s/m", "E", "rear reference c_rl")
    rear_damper_high_speed_ratio: float = _p(0.35, "-", "E", "rear reference r_h")
    damper_knee_speed: float = _p(0.13, "m/s", "E", "knee speed V0, fixed")
    damper_knee_smoothing: float = _p(0.01, "m/s", "E", "softplus width of the knee")
    damper_sign_smoothing: float = _p(1e-3, "m/s", "E", "tanh width of the bump/rebound switch")
    front_damper_friction: float = _p(80.0, "N", "E", "strut Coulomb friction F_c, straight running (50-150)")
    rear_damper_friction: float = _p(50.0, "N", "E", "rear damper Coulomb friction F_c (20-60)")
    damper_presliding_stiffness: float = _p(50e3, "N/m", "E", "Dahl pre-sliding stiffness k0 (50-300 N/mm)")

    # -- rubber bushings (seed Tab. 5): K, linear limit X_it, exponent i; X_max = X_it + range ---
    lca_front_bushing_x_stiffness: float = _p(0.5e6, "N/m", "E/C", "LCA front bushing, axial (x); the lower "
                                              "end of Tab. 5, for the front fore-aft mode (docs/physics.md §2.6)")
    lca_front_bushing_y_stiffness: float = _p(7.0e6, "N/m", "E", "LCA front bushing, radial (y)")
    lca_rear_bushing_x_stiffness: float = _p(0.3e6, "N/m", "E/C", "LCA rear (comfort) bushing, x; the lower end of "
                                             "Tab. 5, for the front fore-aft mode (docs/physics.md §2.6)")
    lca_rear_bushing_y_stiffness: float = _p(0.5e6, "N/m", "E/C", "LCA rear (comfort) bushing, y: a hydro-bush's "
                                             "static rate; the L-arm turns about its front bushing under a fore-aft "
                                             "wheel force, so this bushing sets most of the wheel's fore-aft "
                                             "compliance (docs/physics.md §2.6)")
    subframe_front_mount_x_stiffness: float = _p(1.0e6, "N/m", "E", "subframe front mount, x")
    subframe_front_mount_z_stiffness: float = _p(2.0e6, "N/m", "E", "subframe front mount, z")
    subframe_rear_mount_x_stiffness: float = _p(1.0e6, "N/m", "E", "subframe rear mount, x")
    subframe_rear_mount_z_stiffness: float = _p(2.0e6, "N/m", "E", "subframe rear mount, z")
    lca_front_bushing_x_max_force: float = _p(4000.0, "N", "E", "progressive F_max, LCA front x (3-10 kN)")
    lca_front_bushing_y_max_force: float = _p(6000.0, "N", "E", "progressive F_max, LCA front y")
    lca_rear_bushing_x_max_force: float = _p(4000.0, "N", "E", "progressive F_max, LCA rear x")
    lca_rear_bushing_y_max_force: float = _p(4000.0, "N", "E", "progressive F_max, LCA rear y")
    subframe_front_mount_x_max_force: float = _p(5000.0, "N", "E", "progressive F_max, subframe front x")
    subframe_front_mount_z_max_force: float = _p(6000.0, "N", "E", "progressive F_max, subframe front z")
    subframe_rear_mount_x_max_force: float = _p(5000.0, "N", "E", "progressive F_max, subframe rear x")
    subframe_rear_mount_z_max_force: float = _p(6000.0, "N", "E", "progressive F_max, subframe rear z")
    bushing_linear_limit: float = _p(1.5e-3, "m", "E", "reference linear-zone limit X_it of every bushing (0.5-3 mm)")
    bushing_exponent: float = _p(2.5, "-", "E", "reference progressive exponent i of every bushing (2-3)")
    bushing_progressive_range: float = _p(3e-3, "m", "E", "X_max - X_it of every bushing (3-6 mm)")
    bushing_loss_factor: float = _p(0.10, "-", "E", "rubber loss factor eta (0.05-0.15), Kelvin-Voigt damping")
    bushing_reference_frequency: float = _p(15.0, "Hz", "E", "frequency at which the Kelvin-Voigt damping matches eta")
    lca_rear_bushing_y_hydro_stiffening: float = _p(3.0, "-", "E", "hydro-bush in the LCA rear bushing, y: "
                                                    "high-frequency over static rate K_inf / K, 3: a 30 deg loss-angle "
                                                    "peak (1: a rubber bushing; docs/physics.md §1.1)")
    lca_rear_bushing_y_hydro_peak_frequency: float = _p(18.0, "Hz", "E", "hydro-bush in the LCA rear bushing, y: "
                                                        "frequency of the loss-angle peak, tuned to the front "
                                                        "fore-aft mode (docs/physics.md §2.6)")

    # -- tyres 205/55 R16 -----------------------------------------------------------------------
    tyre: TyreVertical = _p(TyreVertical(), "-", "S/E", "vertical and enveloping data (docs/physics.md §1.6)")
    rim_radius: float = _p(0.2032, "m", "C", "rim radius, 16 in / 2")
    bottoming_offset: float = _p(0.01, "m", "S", "MF6.1 BOTTOM_OFFST")
    bottoming_stiffness: float = _p(2e6, "N/m", "S", "MF6.1 BOTTOM_STIFF, rim contact")
    longitudinal_slip_stiffness: float = _p(86.0e3, "N", "C", "C_kappa at 4 kN, Pacejka 2006 set (the ride "
                                            "model's load dependence and friction limit: that set's PKX and PDX)")
    longitudinal_relaxation_length: float = _p(0.25, "m", "E", "sigma_kappa (0.2-0.3)")
    cornering_stiffness: float = _p(60.0e3, "N/rad", "E", "C_alpha per tyre, straight running")
    lateral_relaxation_length: float = _p(0.40, "m", "E", "sigma_alpha")

    # -- brakes -----------------------------------------------------------------------------------
    front_brake_torque_share: float = _p(0.70, "-", "E", "front axle's share of the brake torque, fixed "
                                         "distribution (0.65-0.75; above the ideal (l_r + z h)/L = 0.68 at 0.4 g, "
                                         "so the front axle locks first)")

    def __post_init__(self) -> None:
        where = "ReferenceCar"
        if not isinstance(self.tyre, TyreVertical):
            raise ConfigError(f"{where}: tyre must be a TyreVertical, got {type(self.tyre).__name__}")
        for f in fields(self):
            if f.name == "tyre":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{where}: {f.name} must be a number in {f.metadata['unit']}, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"{where}: {f.name} must be a finite number in {f.metadata['unit']}, got {value!r}")
            if value < 0 and f.name not in _SIGNED:
                raise ConfigError(f"{where}: {f.name} must be finite and >= 0 {f.metadata['unit']}, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        zero_allowed = {"damper_knee_smoothing", "damper_sign_smoothing", "bushing_loss_factor",
                        "front_anti_roll_bar", "rear_anti_roll_bar"}
        for f in fields(self):
            if f.name != "tyre" and f.name not in zero_allowed | _SIGNED and getattr(self, f.name) <= 0:
                raise ConfigError(f"{where}: {f.name} must be > 0 {f.metadata['unit']}, got {getattr(self, f.name)!r}")
        if not 0 < self.cg_to_front_axle < self.wheelbase:
            raise ConfigError(f"{where}: cg_to_front_axle must lie inside the wheelbase ({self.wheelbase:g} m), "
                              f"got {self.cg_to_front_axle!r}")
        w_height = self.tyre.unloaded_radius
        if not self.ball_joint_height < w_height < self.strut_top_height:
            raise ConfigError(f"{where}: the wheel centre ({w_height:g} m) must lie between ball_joint_height "
                              f"({self.ball_joint_height:g}) and strut_top_height ({self.strut_top_height:g})")
        if not 0 < self.front_brake_torque_share <= 1.0:
            raise ConfigError(f"{where}: front_brake_torque_share must be in (0, 1], "
                              f"got {self.front_brake_torque_share!r}")
        if not 0 < self.rear_spring_lever_ratio <= 1.0:
            raise ConfigError(f"{where}: rear_spring_lever_ratio must be in (0, 1], got {self.rear_spring_lever_ratio!r}")
        if self.unsprung_total + self.subframe_mass >= self.total_mass:
            raise ConfigError(f"{where}: total_mass ({self.total_mass:g} kg) must exceed the unsprung and subframe "
                              f"masses ({self.unsprung_total + self.subframe_mass:g} kg)")
        if self.lca_rear_bushing_y_hydro_stiffening < 1:
            raise ConfigError(f"{where}: lca_rear_bushing_y_hydro_stiffening must be >= 1 (1: a rubber bushing, no "
                              f"fluid branch), got {self.lca_rear_bushing_y_hydro_stiffening!r}")
        for name in ("front_bump_stop_exponent", "rear_bump_stop_exponent", "rebound_stop_exponent",
                     "bushing_exponent"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{where}: {name} must be >= 1 (an exponent below 1 has an infinite slope), "
                                  f"got {getattr(self, name)!r}")

    # -- derived quantities ------------------------------------------------------------------
    @property
    def unsprung_total(self) -> float:
        """All four unsprung masses, kg."""
        return 2.0 * (self.front_unsprung_mass + self.rear_unsprung_mass)

    @property
    def body_mass(self) -> float:
        """Sprung body without the subframe, kg."""
        return self.total_mass - self.unsprung_total - self.subframe_mass

    @property
    def sprung_mass(self) -> float:
        """Body plus subframe (what the springs carry), kg."""
        return self.body_mass + self.subframe_mass

    @property
    def front_static_wheel_load(self) -> float:
        """Static vertical tyre load per front wheel, N (moment balance about the rear axle)."""
        return 0.5 * self.total_mass * self.gravity * (self.wheelbase - self.cg_to_front_axle) / self.wheelbase

    @property
    def rear_static_wheel_load(self) -> float:
        """Static vertical tyre load per rear wheel, N."""
        return 0.5 * self.total_mass * self.gravity * self.cg_to_front_axle / self.wheelbase

    def bushing(self, name: str) -> tuple[float, float]:
        """(stiffness N/m, progressive F_max N) of bushing *name* (one of :data:`BUSHINGS`)."""
        if name not in BUSHINGS:
            raise ConfigError(f"ReferenceCar.bushing: no bushing {name!r}{suggest(name, BUSHINGS)}")
        return getattr(self, f"{name}_stiffness"), getattr(self, f"{name}_max_force")

    # -- value-object helpers ---------------------------------------------------------------
    def evolve(self, **changes: object) -> "ReferenceCar":
        """A copy with *changes* applied (and validated)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def to_dict(self) -> dict:
        """JSON-serialisable form (the tyre as a nested dict)."""
        return asdict(self)

    def to_toml(self, path: str | Path | None = None) -> str:
        """The car as TOML text (and written to *path* if given), each value with its unit and source.

        Returns
        -------
        str
            The file's text; :meth:`from_toml` reads it back to an equal car.
        """
        lines = ["# chassisopt vehicle description (SI units; each comment gives unit, [source tag] and meaning).",
                 "# Source tags: S cited source, C computed, E engineering estimate, M formula from memory,",
                 "# calibration fitted to the seed paper by scripts/calibrate_handling.py.",
                 "# A key left out keeps the reference value.", ""]
        for f in fields(self):
            if f.name == "tyre":
                continue
            lines.append(f"{f.name} = {_toml_number(getattr(self, f.name))}"
                         f"  # {f.metadata['unit']} [{f.metadata['source']}] {f.metadata['doc']}")
        lines += ["", "[tyre]  # TyreVertical (chassisopt.vehicle.tyre): R0 m, C_z N/m, c_z N*s/m, cam factors -"]
        for name, value in asdict(self.tyre).items():
            lines.append(f"{name} = {_toml_number(value)}")
        text = "\n".join(lines) + "\n"
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_toml(cls, path: str | Path) -> "ReferenceCar":
        """Read a car from a TOML file written by :meth:`to_toml` or by hand.

        Raises
        ------
        chassisopt.errors.ConfigError
            For a missing or unreadable file, an unknown key (with the nearest
            valid name) or a bad value (naming the field).
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such vehicle file") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: not valid TOML ({exc})") from None
        return cls.from_dict(data, where=str(path))

    @classmethod
    def from_dict(cls, data: dict, *, where: str = "ReferenceCar") -> "ReferenceCar":
        """A car from a mapping of field names to SI values (``tyre`` a nested mapping)."""
        names = [f.name for f in fields(cls)]
        for key in data:
            if key not in names:
                raise ConfigError(f"{where}: {key!r} is not a vehicle parameter{suggest(key, names)}")
        values = dict(data)
        if "tyre" in values:
            tyre_data = values["tyre"]
            if not isinstance(tyre_data, dict):
                raise ConfigError(f"{where}: tyre must be a table of TyreVertical fields, got {tyre_data!r}")
            tyre_names = [f.name for f in fields(TyreVertical)]
            for key in tyre_data:
                if key not in tyre_names:
                    raise ConfigError(f"{where}: tyre.{key} is not a tyre parameter{suggest(key, tyre_names)}")
            values["tyre"] = TyreVertical(**tyre_data)
        try:
            return cls(**values)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None


def _toml_number(value: float) -> str:
    text = repr(float(value))
    return text if ("." in text or "e" in text or "inf" in text or "nan" in text) else text + ".0"


def reference_car() -> ReferenceCar:
    """The frozen reference car (the defaults of :class:`ReferenceCar`)."""
    return ReferenceCar()


def vehicle_parameter_hint(key: str) -> str:
    """The end of an error for a model parameter *key* that is a field of the car, else ``""``.

    A study sets the vehicle (the anti-roll bars, the masses, ...) in a car file, not under
    ``[model.parameters]``, so that every model of the study simulates the same car.
    """
    if key in {f.name for f in fields(ReferenceCar)}:
        return (f"; {key} is a vehicle parameter (ReferenceCar): set it in the car file that "
                f"model.parameters.car_file names (ReferenceCar().to_toml(path) writes one)")
    return ""
