"""Fixed data of the engine suspension: powertrain, mounting layouts, vehicle, excitation.

Every field carries ``unit`` and ``source`` in its metadata (source tags of
docs/physics.md: [S] cited source, [C] computed, [E] engineering estimate). The
reference powertrain is the in-line 4 transverse petrol engine + transaxle of
docs/physics.md §4.7 (165 kg illustrative set); the reference layouts live in the
package data file ``data/engine_layouts.toml``. Users describe their own car
with a powertrain file (TOML, one key per :class:`Powertrain` field) and a
layout file (TOML, a ``mount`` list), see :func:`load_powertrain` and
:func:`load_layout`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ...errors import ConfigError, suggest
from ..parameter import check_instance
from ..parameter import parameter as _p

__all__ = [
    "Mount",
    "Layout",
    "Powertrain",
    "LinearVehicle",
    "EngineSuspensionParameters",
    "LAYOUT_NAMES",
    "reference_layout",
    "load_layout",
    "load_powertrain",
    "load_vehicle",
    "euler_rotation",
]

#: Names of the reference layouts shipped in ``data/engine_layouts.toml``.
LAYOUT_NAMES = ("three_mounts", "two_mounts_rod", "three_mounts_rod")
_AXES = ("x", "y", "z")


def _in(unit: str) -> str:
    return "" if unit in ("-", "") else f" in {unit}"


def euler_rotation(angles_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices ``R = Rz Ry Rx`` from Euler angles.

    Parameters
    ----------
    angles_deg : ndarray of shape (..., 3), deg
        Rotations about x, y, z (applied x first).

    Returns
    -------
    ndarray of shape (..., 3, 3)
        Columns are the local axes in vehicle axes; a local stiffness
        ``diag(k)`` is ``R diag(k) R^T`` in vehicle axes.
    """
    a = np.deg2rad(np.asarray(angles_deg, dtype=float))
    cx, cy, cz = np.cos(a[..., 0]), np.cos(a[..., 1]), np.cos(a[..., 2])
    sx, sy, sz = np.sin(a[..., 0]), np.sin(a[..., 1]), np.sin(a[..., 2])
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = cz * cy
    R[..., 0, 1] = cz * sy * sx - sz * cx
    R[..., 0, 2] = cz * sy * cx + sz * sx
    R[..., 1, 0] = sz * cy
    R[..., 1, 1] = sz * sy * sx + cz * cx
    R[..., 1, 2] = sz * sy * cx - cz * sx
    R[..., 2, 0] = -sy
    R[..., 2, 1] = cy * sx
    R[..., 2, 2] = cy * cx
    return R


def _vector(value: object, where: str, n: int = 3) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected {n} numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise ConfigError(f"{where}: expected {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Mount:
    """One rubber mount or torque rod of a layout.

    Parameters
    ----------
    name : str
        Identifier, e.g. ``engine_mount``, ``torque_rod`` (names the design
        variables ``<name>_stiffness_<axis>`` and the indexes).
    position : tuple of 3 float, m
        Mount (elastic) centre from the powertrain centre of gravity, vehicle axes.
    stiffness : tuple of 3 float, N/mm
        Reference static stiffness along the local x, y, z axes. For a rod:
        axial (local x, the rod axis), transverse, vertical (the bushing
        pendulum, about 5 N/mm, docs/physics.md §4.1).
    orientation : tuple of 3 float, deg
        Euler angles of the local axes, ``R = Rz Ry Rx`` (docs/physics.md §4.9).
    kind : {"mount", "rod"}
        A mount has three design stiffnesses; a rod one (axial), and only its
        axial deflection is limited (its transverse motion is swing).
    source : str
        Where the data come from ([S]/[C]/[E] and the reference).
    """

    name: str
    position: tuple[float, float, float]
    stiffness: tuple[float, float, float]
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    kind: str = "mount"
    source: str = "E"

    def __post_init__(self) -> None:
        where = f"Mount {self.name!r}"
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ConfigError(f"Mount: name {self.name!r} must be an identifier")
        if self.kind not in ("mount", "rod"):
            raise ConfigError(f"{where}: kind must be 'mount' or 'rod', got {self.kind!r}")
        object.__setattr__(self, "position", _vector(self.position, f"{where}: position (m)"))
        object.__setattr__(self, "orientation", _vector(self.orientation, f"{where}: orientation (deg)"))
        k = _vector(self.stiffness, f"{where}: stiffness (N/mm)")
        if min(k) <= 0:
            raise ConfigError(f"{where}: stiffness must be > 0 N/mm along every local axis, got {list(k)}")
        object.__setattr__(self, "stiffness", k)

    @property
    def design_axes(self) -> tuple[str, ...]:
        """Local axes whose stiffness is a design variable: x, y, z for a mount, the axial x for a rod."""
        return _AXES if self.kind == "mount" else ("x",)

    def variable_name(self, axis: str) -> str:
        return f"{self.name}_axial_stiffness" if self.kind == "rod" else f"{self.name}_stiffness_{axis}"


@dataclass(frozen=True)
class Layout:
    """A powertrain mounting layout: its mounts and rods.

    Parameters
    ----------
    name : str
        The layout's name: its key in ``data/engine_layouts.toml`` (:data:`LAYOUT_NAMES`) or in
        a layout file, or the file's stem.
    mounts : tuple of Mount
        At least two; unique names.
    description : str
        One line that names the layout in the model's tables; empty: the name.
    source : str
        Where the layout's data come from (a source tag of docs/physics.md), default ``"E"``.
    """

    name: str
    mounts: tuple[Mount, ...]
    description: str = ""
    source: str = "E"

    def __post_init__(self) -> None:
        mounts = tuple(self.mounts)
        object.__setattr__(self, "mounts", mounts)
        if len(mounts) < 2:
            raise ConfigError(f"layout {self.name!r}: at least two mounts are needed, got {len(mounts)}")
        names = [m.name for m in mounts]
        if len(set(names)) != len(names):
            raise ConfigError(f"layout {self.name!r}: mount names must be unique, got {names}")

    @property
    def n_mounts(self) -> int:
        return len(self.mounts)

    @property
    def positions(self) -> np.ndarray:
        """ndarray of shape (n_mounts, 3), m."""
        return np.array([m.position for m in self.mounts])

    @property
    def rotations(self) -> np.ndarray:
        """ndarray of shape (n_mounts, 3, 3): local axes in vehicle axes."""
        return euler_rotation(np.array([m.orientation for m in self.mounts]))

    @property
    def reference_stiffness(self) -> np.ndarray:
        """ndarray of shape (n_mounts, 3), N/mm: the local static stiffness of the layout file."""
        return np.array([m.stiffness for m in self.mounts])

    @property
    def design_slots(self) -> tuple[tuple[int, int], ...]:
        """``(mount, local axis)`` of each design variable, in order."""
        return tuple((i, _AXES.index(a)) for i, m in enumerate(self.mounts) for a in m.design_axes)

    @property
    def variable_names(self) -> tuple[str, ...]:
        return tuple(m.variable_name(a) for m in self.mounts for a in m.design_axes)

    def to_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "source": self.source,
                "mount": [asdict(m) for m in self.mounts]}


def _layout_from_table(name: str, table: dict, where: str) -> Layout:
    allowed = {"name", "kind", "position", "orientation", "stiffness", "source"}
    mounts = []
    entries = table.get("mount")
    if not isinstance(entries, list) or not entries:
        raise ConfigError(f"{where}: a layout needs a list of mounts ([[mount]] tables)")
    for i, entry in enumerate(entries):
        for key in entry:
            if key not in allowed:
                raise ConfigError(f"{where}: mount {i + 1}: unknown key {key!r}{suggest(key, allowed)}")
        for key in ("name", "position", "stiffness"):
            if key not in entry:
                raise ConfigError(f"{where}: mount {i + 1}: {key} is missing")
        mounts.append(Mount(**entry))
    for key in table:
        if key not in ("mount", "description", "source", "name"):
            raise ConfigError(f"{where}: unknown layout key {key!r}")
    return Layout(table.get("name", name), tuple(mounts), table.get("description", ""), table.get("source", "E"))


def _read_toml(path: Path, what: str) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what} {path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} {path}: not valid TOML ({exc})") from None


def reference_layout(name: str) -> Layout:
    """One of the reference layouts shipped with chassisopt (:data:`LAYOUT_NAMES`)."""
    text = resources.files("chassisopt").joinpath("data/engine_layouts.toml").read_text(encoding="utf-8")
    layouts = tomllib.loads(text)["layout"]
    if name not in layouts:
        raise ConfigError(f"unknown engine layout {name!r}{suggest(name, layouts)}; layouts are "
                          f"{', '.join(layouts)}")
    return _layout_from_table(name, layouts[name], f"engine_layouts.toml: layout.{name}")


def load_layout(path: str | Path, name: str | None = None) -> Layout:
    """A layout from a TOML file: a top-level ``[[mount]]`` list, or ``[layout.NAME]`` tables.

    Each mount has ``name``, ``kind`` ("mount" or "rod"), ``position`` (m, from
    the powertrain CG), ``orientation`` (deg, R = Rz Ry Rx), ``stiffness``
    (N/mm, local x, y, z) and ``source``; see ``data/engine_layouts.toml``.
    """
    path = Path(path)
    data = _read_toml(path, "layout file")
    if "layout" in data:
        layouts = data["layout"]
        if name is None:
            if len(layouts) != 1:
                raise ConfigError(f"layout file {path}: holds layouts {', '.join(layouts)}; name one")
            name = next(iter(layouts))
        if name not in layouts:
            raise ConfigError(f"layout file {path}: no layout {name!r}{suggest(name, layouts)}")
        return _layout_from_table(name, layouts[name], f"{path}: layout.{name}")
    return _layout_from_table(name or path.stem, data, str(path))


@dataclass(frozen=True)
class Powertrain:
    """The rigid powertrain (engine + transaxle) and its excitation data; SI units.

    Parameters
    ----------
    mass : float, kg
        165 kg, C-segment I4 + transaxle [E, docs/physics.md §4.7].
    inertia : tuple of 3 tuples of 3 float, kg·m²
        Inertia tensor at the CG in vehicle axes, products as +∫xy dm
        (docs/physics.md §4.9) [E, §4.7 illustrative set].
    crank_axis : tuple of 3 float, -
        Direction of the crankshaft (the torque axis), y for a transverse engine [E].
    crank_centre : tuple of 3 float, m
        Middle of the crankshaft (where the secondary force acts) from the CG:
        the gearbox puts the CG towards the transaxle side [E].
    cylinder_axis : tuple of 3 float, -
        Direction of the cylinder bores (the secondary force), upright [E].
    reciprocating_mass : float, kg
        Piston + pin + rings + 1/3 con-rod per cylinder, 0.55 kg [C, §4.5].
    crank_radius, conrod_length : float, m
        39.2 mm and 129 mm (λ = 0.304) [C, §4.5].
    engine_max_torque : float, N·m
        145 N·m, FIAT 1.6 16v [S, §4.3].
    engine_max_torque_speed : float, rpm
        4000 rpm [S, §4.3].
    torque_curve_drop : float, -
        Full-load torque ``T(n) = T_max (1 - c ((n - n_max)/n_max)^2)`` [E].
    third_gear_ratio, final_drive_ratio : float, -
        1.38 and 4.0 [E, §4.3 ranges 1.3-1.5 and 3.8-4.1].
    driveline_efficiency : float, -
        0.975 [E]; with the two ratios it gives 780 N·m at the axle (§4.8).
    gas_torque_factor : float, -
        2nd-order gas torque amplitude over the mean torque at full load, 1.7
        [C, §4.5, order of magnitude]; in anti-phase with the inertia torque.
    source : str
    """

    mass: float = _p(165.0, "kg", "E", "powertrain mass")
    inertia: tuple = _p(((7.0, 0.3, -0.4), (0.3, 4.6, 0.3), (-0.4, 0.3, 6.0)), "kg*m^2", "E",
                        "inertia tensor at the CG, vehicle axes")
    crank_axis: tuple = _p((0.0, 1.0, 0.0), "-", "E", "crankshaft direction")
    crank_centre: tuple = _p((0.0, -0.10, -0.05), "m", "E", "crankshaft middle from the CG")
    cylinder_axis: tuple = _p((0.0, 0.0, 1.0), "-", "E", "cylinder bore direction")
    reciprocating_mass: float = _p(0.55, "kg", "C", "reciprocating mass per cylinder")
    crank_radius: float = _p(0.0392, "m", "C", "crank radius")
    conrod_length: float = _p(0.129, "m", "C", "con-rod length")
    engine_max_torque: float = _p(145.0, "N*m", "S", "maximum engine torque")
    engine_max_torque_speed: float = _p(4000.0, "rpm", "S", "speed of the maximum torque")
    torque_curve_drop: float = _p(0.5, "-", "E", "curvature of the full-load torque curve")
    third_gear_ratio: float = _p(1.38, "-", "E", "3rd-gear ratio")
    final_drive_ratio: float = _p(4.0, "-", "E", "final-drive ratio")
    driveline_efficiency: float = _p(0.975, "-", "E", "gearbox + final drive efficiency")
    gas_torque_factor: float = _p(1.7, "-", "C", "2nd-order gas torque / mean torque at full load")
    source: str = "E: docs/physics.md §4.5, 4.7 (C-segment I4 1.6 L + transaxle)"

    def __post_init__(self) -> None:
        where = "Powertrain"
        for name in ("crank_axis", "crank_centre", "cylinder_axis"):
            vec = _vector(getattr(self, name), f"{where}: {name}")
            if name != "crank_centre":
                norm = math.sqrt(sum(v * v for v in vec))
                if norm == 0:
                    raise ConfigError(f"{where}: {name} must not be the zero vector")
                vec = tuple(v / norm for v in vec)
            object.__setattr__(self, name, vec)
        try:
            inertia = np.asarray(self.inertia, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: inertia must be a 3x3 table in kg*m^2, got {self.inertia!r}") from None
        if inertia.shape != (3, 3) or not np.isfinite(inertia).all() or not np.allclose(inertia, inertia.T):
            raise ConfigError(f"{where}: inertia must be a finite symmetric 3x3 table in kg*m^2, "
                              f"got {self.inertia!r}")
        principal = np.linalg.eigvalsh(inertia)
        # a rigid body's principal moments are positive and obey the triangle inequality
        if principal[0] <= 0 or principal[0] + principal[1] < principal[2] * (1 - 1e-9):
            raise ConfigError(f"{where}: inertia has principal moments {np.round(principal, 4).tolist()} kg*m^2, "
                              "not a rigid body (check the sign of the products of inertia, docs/physics.md §4.9)")
        object.__setattr__(self, "inertia", tuple(tuple(float(v) for v in row) for row in inertia))
        for f in fields(self):
            if f.name in ("inertia", "crank_axis", "crank_centre", "cylinder_axis", "source"):
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(value) or value <= 0:
                raise ConfigError(f"{where}: {f.name} must be a positive number{_in(f.metadata['unit'])}, "
                                  f"got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.crank_radius >= self.conrod_length:
            raise ConfigError(f"{where}: crank_radius ({self.crank_radius:g} m) must be below conrod_length "
                              f"({self.conrod_length:g} m)")

    @property
    def inertia_matrix(self) -> np.ndarray:
        """ndarray of shape (3, 3), kg·m²."""
        return np.array(self.inertia)

    @property
    def mass_matrix(self) -> np.ndarray:
        """``M = diag(m I3, I_CG)``, ndarray of shape (6, 6), for q = [u_x, u_y, u_z, θ_x, θ_y, θ_z]."""
        M = np.zeros((6, 6))
        M[:3, :3] = self.mass * np.eye(3)
        M[3:, 3:] = self.inertia_matrix
        return M

    @property
    def third_gear_axle_torque(self) -> float:
        """``T_e i_3 i_final η`` at full load, N·m (docs/physics.md §4.3)."""
        return self.engine_max_torque * self.third_gear_ratio * self.final_drive_ratio * self.driveline_efficiency

    def full_load_torque(self, rpm: np.ndarray) -> np.ndarray:
        """Mean full-load engine torque at *rpm*, N·m, shape of *rpm*."""
        n = np.asarray(rpm, dtype=float)
        rel = (n - self.engine_max_torque_speed) / self.engine_max_torque_speed
        return self.engine_max_torque * np.maximum(1.0 - self.torque_curve_drop * rel ** 2, 0.0)

    def to_dict(self) -> dict:
        return asdict(self)


def _read_fields(path: Path, what: str, cls: type) -> dict:
    """The TOML file at *path* as keyword arguments of the dataclass *cls*: one key per field."""
    data = _read_toml(path, what)
    names = [f.name for f in fields(cls)]
    for key in data:
        if key not in names:
            raise ConfigError(f"{what} {path}: unknown key {key!r}{suggest(key, names)}")
    return data


def load_powertrain(path: str | Path) -> Powertrain:
    """A :class:`Powertrain` from a TOML file: one key per field (SI units, see the class)."""
    data = _read_fields(Path(path), "powertrain file", Powertrain)
    if "inertia" in data:
        data["inertia"] = tuple(tuple(row) for row in data["inertia"])
    return Powertrain(**data)


@dataclass(frozen=True)
class LinearVehicle:
    """Linearised vehicle for the floor transmissibility (docs/physics.md §4.4, §4.8); SI units.

    Degrees of freedom: body heave and pitch (without the powertrain),
    powertrain heave and pitch on its mounts, front and rear unsprung masses.
    The powertrain mass and pitch inertia come from :class:`Powertrain`.

    Parameters
    ----------
    body_mass : float, kg
        Sprung mass without the powertrain, 1015 kg [C, §4.8].
    body_pitch_inertia : float, kg·m²
        1630 kg·m² [C, §4.8].
    front_axle_distance, rear_axle_distance : float, m
        a = 1.04 m, b = 1.56 m from the body CG (L = 2.60 m, 60/40) [S/E, §2.6].
    powertrain_x : float, m
        Powertrain CG ahead of the body CG, 1.0 m [C, §4.8].
    front_unsprung_mass, rear_unsprung_mass : float, kg
        Per axle, 80 / 70 kg [C, §4.8].
    front_spring_stiffness, rear_spring_stiffness : float, N/m
        Per axle, 48.3 / 42.8 kN/m [C, §4.8].
    front_damping, rear_damping : float, N·s/m
        Per axle, 3600 / 3000 N·s/m [C, §4.8].
    front_tyre_stiffness, rear_tyre_stiffness : float, N/m
        Per axle, 460 kN/m [C, §4.8].
    feet_x : float, m
        Driver's feet ahead of the body CG, a − 0.6 m = 0.44 m [C, §4.4].
    """

    body_mass: float = _p(1015.0, "kg", "C", "sprung mass without the powertrain")
    body_pitch_inertia: float = _p(1630.0, "kg*m^2", "C", "body pitch inertia")
    front_axle_distance: float = _p(1.04, "m", "S/E", "body CG to front axle")
    rear_axle_distance: float = _p(1.56, "m", "S/E", "body CG to rear axle")
    powertrain_x: float = _p(1.0, "m", "C", "powertrain CG ahead of the body CG")
    front_unsprung_mass: float = _p(80.0, "kg", "C", "front unsprung mass per axle")
    rear_unsprung_mass: float = _p(70.0, "kg", "C", "rear unsprung mass per axle")
    front_spring_stiffness: float = _p(48.3e3, "N/m", "C", "front wheel rate per axle")
    rear_spring_stiffness: float = _p(42.8e3, "N/m", "C", "rear wheel rate per axle")
    front_damping: float = _p(3600.0, "N*s/m", "C", "front damping per axle")
    rear_damping: float = _p(3000.0, "N*s/m", "C", "rear damping per axle")
    front_tyre_stiffness: float = _p(460e3, "N/m", "C", "front tyre stiffness per axle")
    rear_tyre_stiffness: float = _p(460e3, "N/m", "C", "rear tyre stiffness per axle")
    feet_x: float = _p(0.44, "m", "C", "driver's feet ahead of the body CG")

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(value) or (value <= 0 and f.name not in ("powertrain_x", "feet_x",
                                                                                   "front_damping", "rear_damping")):
                raise ConfigError(f"LinearVehicle: {f.name} must be a positive number{_in(f.metadata['unit'])}, "
                                  f"got {value!r}")
            object.__setattr__(self, f.name, float(value))

    def to_dict(self) -> dict:
        return asdict(self)


def load_vehicle(path: str | Path) -> LinearVehicle:
    """A :class:`LinearVehicle` from a TOML file: one key per field (SI units, see the class)."""
    return LinearVehicle(**_read_fields(Path(path), "vehicle file", LinearVehicle))


@dataclass(frozen=True)
class EngineSuspensionParameters:
    """Everything an engine-suspension model holds fixed; SI inside, units per field.

    Parameters
    ----------
    powertrain : Powertrain
        Default: the reference I4 + transaxle of docs/physics.md §4.7.
    layout : Layout or None
        Default None: the reference layout of the model class.
    vehicle : LinearVehicle
        For the uneven-road transmissibility (docs/physics.md §4.8).
    powertrain_file, layout_file, vehicle_file : str
        A TOML file replacing ``powertrain`` / ``layout`` / ``vehicle`` (relative
        paths are read from the working directory); empty: not used.
    acoustic_transfer_file : str
        CSV of the acoustic transfer functions per mount and vehicle direction
        (see :func:`~chassisopt.vehicle.powertrain.noise.load_acoustic_transfer`);
        empty: the shipped ``data/engine_acoustic_transfer.csv`` [E].
    gravity : float, m/s²
    braking_deceleration : float, g
        Progressive braking, steady 1 g [E, docs/physics.md §4.3 (1 or 0.8 g)].
    cornering_acceleration : float, g
        Steady lateral acceleration, 1 g [E, §4.3].
    third_gear_acceleration : float, m/s²
        Vehicle acceleration at 3rd-gear full throttle, 2 m/s² [C, §4.8].
    dynamic_factor_ride : float, -
        K_din1 / K_stat for the ride (uneven road) case, 1.4 [E, §4.1: 1.2-2].
    dynamic_factor_noise : float, -
        K_din2 / K_stat for the 2nd-order noise, 1.8 [E, §4.1: 1.2-2].
    loss_factor : float, -
        η of the rubber, 0.1 [E, §4.1: 0.05-0.15].
    run_up_speed_min, run_up_speed_max : float, rpm
        Full-load run-up, 1500-6000 rpm: 2nd order 50-200 Hz [S, seed §4].
    run_up_points : int
        Engine speeds of the run-up spectrum (1 Hz steps of the 2nd order) [C].
    transmissibility_band_min, transmissibility_band_max : float, Hz
        5-20 Hz [S, seed §4].
    transmissibility_points : int
        Frequencies of the transmissibility, 0.025 Hz steps [C: the peak moves < 0.1 %].
    mount_displacement_limit : float, mm
        Default threshold of every mount deflection (study-file constraint), 10 mm
        [E, §4.3: 8-12 mm before the snubber].
    rod_displacement_limit : float, mm
        Default threshold of the rod's axial deflection, 10 mm [E].
    rotation_limit : float, deg
        Default threshold of |Rx|, |Ry|, |Rz| of the powertrain, 3 deg [E, §4.3: 2-5 deg].
    """

    powertrain: Powertrain = field(default_factory=Powertrain, metadata={"unit": "-", "source": "E"})
    layout: Layout | None = field(default=None, metadata={"unit": "-", "source": "E"})
    vehicle: LinearVehicle = field(default_factory=LinearVehicle, metadata={"unit": "-", "source": "C"})
    powertrain_file: str = _p("", "-", "-", "TOML file replacing the powertrain")
    layout_file: str = _p("", "-", "-", "TOML file replacing the layout")
    vehicle_file: str = _p("", "-", "-", "TOML file replacing the linearised vehicle")
    acoustic_transfer_file: str = _p("", "-", "-", "CSV of acoustic transfer functions")
    gravity: float = _p(9.81, "m/s^2", "S", "gravitational acceleration")
    braking_deceleration: float = _p(1.0, "g", "E", "steady braking deceleration")
    cornering_acceleration: float = _p(1.0, "g", "E", "steady lateral acceleration")
    third_gear_acceleration: float = _p(2.0, "m/s^2", "C", "vehicle acceleration in 3rd gear, full throttle")
    dynamic_factor_ride: float = _p(1.4, "-", "E", "K_din1 / K_stat")
    dynamic_factor_noise: float = _p(1.8, "-", "E", "K_din2 / K_stat")
    loss_factor: float = _p(0.1, "-", "E", "rubber loss factor")
    run_up_speed_min: float = _p(1500.0, "rpm", "S", "run-up start")
    run_up_speed_max: float = _p(6000.0, "rpm", "S", "run-up end")
    run_up_points: int = _p(151, "-", "C", "engine speeds of the run-up")
    transmissibility_band_min: float = _p(5.0, "Hz", "S", "transmissibility band start")
    transmissibility_band_max: float = _p(20.0, "Hz", "S", "transmissibility band end")
    transmissibility_points: int = _p(601, "-", "C", "frequencies of the transmissibility")
    mount_displacement_limit: float = _p(10.0, "mm", "E", "default limit of a mount deflection")
    rod_displacement_limit: float = _p(10.0, "mm", "E", "default limit of the rod axial deflection")
    rotation_limit: float = _p(3.0, "deg", "E", "default limit of a powertrain rotation")

    def __post_init__(self) -> None:
        where = "EngineSuspensionParameters"
        check_instance(where, "powertrain", self.powertrain, Powertrain, "a Powertrain")
        if self.layout is not None:
            check_instance(where, "layout", self.layout, Layout, "a Layout or None")
        check_instance(where, "vehicle", self.vehicle, LinearVehicle, "a LinearVehicle")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("powertrain", "layout", "vehicle"):
                continue
            if f.name.endswith("_file"):
                if not isinstance(value, str):
                    raise ConfigError(f"{where}: {f.name} must be a file path, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(value) or value < 0:
                raise ConfigError(f"{where}: {f.name} must be a number >= 0{_in(f.metadata['unit'])}, "
                                  f"got {value!r}")
            if f.name.endswith("_points"):
                if value != int(value) or value < 2:
                    raise ConfigError(f"{where}: {f.name} must be an integer >= 2, got {value!r}")
                object.__setattr__(self, f.name, int(value))
            else:
                object.__setattr__(self, f.name, float(value))
        for name in ("gravity", "dynamic_factor_ride", "dynamic_factor_noise", "run_up_speed_min",
                     "transmissibility_band_min", "mount_displacement_limit", "rod_displacement_limit",
                     "rotation_limit"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{where}: {name} must be > 0, got {getattr(self, name)!r}")
        for lo, hi in (("run_up_speed_min", "run_up_speed_max"),
                       ("transmissibility_band_min", "transmissibility_band_max")):
            if getattr(self, lo) >= getattr(self, hi):
                raise ConfigError(f"{where}: {lo} ({getattr(self, lo):g}) must be below {hi} ({getattr(self, hi):g})")

    def evolve(self, **changes: object) -> "EngineSuspensionParameters":
        return replace(self, **changes)  # type: ignore[arg-type]

    def resolved(self, default_layout: str) -> "EngineSuspensionParameters":
        """The parameters with the files read: ``powertrain`` and ``layout`` set."""
        def read(field_name: str, loader, default):
            path = getattr(self, field_name)
            if not path:
                return default
            try:
                return loader(path)
            except ConfigError as exc:
                # named after the study-file field that pointed at the file
                raise ConfigError(f"model.parameters.{field_name}: {exc}") from None

        powertrain = read("powertrain_file", load_powertrain, self.powertrain)
        layout = read("layout_file", load_layout,
                      self.layout if self.layout is not None else reference_layout(default_layout))
        vehicle = read("vehicle_file", load_vehicle, self.vehicle)
        return replace(self, powertrain=powertrain, layout=layout, vehicle=vehicle, powertrain_file="",
                       layout_file="", vehicle_file="")

    def to_dict(self) -> dict:
        out = asdict(self)
        if self.layout is not None:
            out["layout"] = self.layout.to_dict()
        return out
