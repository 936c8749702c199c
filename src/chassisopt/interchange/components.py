"""The suspension components of one design, as laws a property file can carry.

A design of a built-in vehicle model is a row of design variables; a simulator
wants springs, dampers, bump stops and bushings. :func:`design_components`
turns one design into those components, each a frozen value object in SI
holding every parameter of its force law (the design variables and the fixed
model data it needs), and each evaluating that law through the public laws of
:mod:`chassisopt.vehicle.components` (``progressive_spring_force``,
``damper_force``), so an exported curve is the model's own law.

Models with components: the body-suspension family (``full_car``,
``full_car_ride``, ``handling``: 36 variables, two springs, two dampers, two
bump stops, four bushings of two directions each) and the ``quarter_car``
(one of each but bushings). The laws are wheel-equivalent, as in the models:
travel is wheel travel, force is force at the wheel.

Sign conventions (those of the models): spring and bump-stop deflection is
compression (jounce) positive, force compressive positive; damper velocity is
extension (rebound) positive, force resisting it positive; bushing deflection
and force share their sign along each direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from ..vehicle.components import damper_force, progressive_spring_force, rubber_damping_coefficient

__all__ = [
    "SpringLaw",
    "BumpStopLaw",
    "DamperLaw",
    "BushingDirection",
    "BushingLaw",
    "Components",
    "design_components",
    "component_model",
    "BUSHING_PARTS",
]

#: The four physical bushings of the body-suspension car and the directions the model gives them.
BUSHING_PARTS = {
    "lca_front_bushing": ("x", "y"),
    "lca_rear_bushing": ("x", "y"),
    "subframe_front_mount": ("x", "z"),
    "subframe_rear_mount": ("x", "z"),
}


def _positive(where: str, **values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
            raise ConfigError(f"{where}: {name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class BumpStopLaw:
    """Bump stop (seed eq. 2 without its linear term): ``F = F_max e**i`` past the engagement.

    Parameters
    ----------
    engagement : float, m
        Free jounce travel ``X_it`` from the design position to the stop.
    exponent : float, -
        ``i`` (>= 1).
    max_force : float, N
        ``F_max`` at full compression.
    stop_range : float, m
        ``X_max - X_it``: bumper compression at ``F_max``; beyond it the law goes on along its tangent.
    beyond_max_stiffness : float, N/m
        Extra stiffness past full compression (the quarter car's ``bump_stop_beyond_max_stiffness``; 0: none).
    """

    engagement: float
    exponent: float
    max_force: float
    stop_range: float
    beyond_max_stiffness: float = 0.0

    def __post_init__(self) -> None:
        _positive("BumpStopLaw", engagement=self.engagement, max_force=self.max_force, stop_range=self.stop_range)
        if not self.exponent >= 1:
            raise ConfigError(f"BumpStopLaw: exponent must be >= 1, got {self.exponent!r}")

    def force(self, penetration: ArrayLike) -> NDArray[np.float64]:
        """Force (N) at bumper compression ``penetration`` (m, >= 0: past the engagement)."""
        p = np.maximum(np.asarray(penetration, dtype=float), 0.0)
        return progressive_spring_force(p, 0.0, 0.0, self.exponent, self.max_force, self.stop_range,
                                        beyond_max_stiffness=self.beyond_max_stiffness)

    @property
    def curve_range(self) -> tuple[float, float]:
        """Penetration span (m) a property file covers: the stop and a fifth of its range past full compression."""
        return 0.0, 1.2 * self.stop_range


@dataclass(frozen=True)
class SpringLaw:
    """Suspension spring with its bump stop: ``F = K d + bump stop`` at deflection ``d`` from free length.

    Parameters
    ----------
    stiffness : float, N/m
        Wheel rate ``K``.
    preload : float, N
        Spring force at the design position (fixed model data); the design
        position lies at ``d = preload / K``.
    bump_stop : BumpStopLaw
        Engages at jounce ``bump_stop.engagement`` from the design position.
    rebound_travel : float, m
        Jounce (negative) down to the rebound stop: the curve starts there.
    """

    stiffness: float
    preload: float
    bump_stop: BumpStopLaw
    rebound_travel: float

    def __post_init__(self) -> None:
        _positive("SpringLaw", stiffness=self.stiffness, preload=self.preload, rebound_travel=self.rebound_travel)

    @property
    def design_deflection(self) -> float:
        """Deflection from free length (m) at the design position, ``preload / K``."""
        return self.preload / self.stiffness

    def force(self, deflection: ArrayLike) -> NDArray[np.float64]:
        """Spring force (N) at ``deflection`` (m) from the free length, compression positive."""
        d = np.asarray(deflection, dtype=float)
        jounce = d - self.design_deflection
        b = self.bump_stop
        bump = progressive_spring_force(np.maximum(jounce, 0.0), 0.0, b.engagement, b.exponent, b.max_force,
                                        b.engagement + b.stop_range, beyond_max_stiffness=b.beyond_max_stiffness)
        return self.stiffness * d + bump

    @property
    def curve_range(self) -> tuple[float, float]:
        """Deflection span (m): from the rebound stop to a fifth of the bump-stop range past full compression."""
        d0 = self.design_deflection
        b = self.bump_stop
        return d0 - self.rebound_travel, d0 + b.engagement + 1.2 * b.stop_range


@dataclass(frozen=True)
class DamperLaw:
    """The three-parameter bilinear damper of :func:`chassisopt.vehicle.components.damper_force`.

    Parameters
    ----------
    bump_low_speed : float, N·s/m
        ``c_bl``.
    rebound_low_speed : float, N·s/m
        ``c_rl``.
    high_speed_ratio : float, -
        ``r_h``.
    knee_speed : float, m/s
        ``V0`` (fixed model data).
    knee_smoothing, sign_smoothing : float, m/s
        The model's regularisation widths (fixed model data).
    max_speed : float, m/s
        Largest speed a property file covers, both ways.
    """

    bump_low_speed: float
    rebound_low_speed: float
    high_speed_ratio: float
    knee_speed: float
    knee_smoothing: float = 0.0
    sign_smoothing: float = 0.0
    max_speed: float = 1.5

    def __post_init__(self) -> None:
        _positive("DamperLaw", bump_low_speed=self.bump_low_speed, rebound_low_speed=self.rebound_low_speed,
                  high_speed_ratio=self.high_speed_ratio, knee_speed=self.knee_speed, max_speed=self.max_speed)

    def force(self, velocity: ArrayLike) -> NDArray[np.float64]:
        """Damper force (N) at ``velocity`` (m/s, extension positive)."""
        return damper_force(velocity, self.bump_low_speed, self.rebound_low_speed, self.high_speed_ratio,
                            self.knee_speed, knee_smoothing=self.knee_smoothing, sign_smoothing=self.sign_smoothing)

    @property
    def curve_range(self) -> tuple[float, float]:
        """Velocity span (m/s)."""
        return -self.max_speed, self.max_speed


@dataclass(frozen=True)
class BushingDirection:
    """One direction of a rubber bushing: linear zone then the progressive law (seed eq. 2, odd).

    Parameters
    ----------
    stiffness : float, N/m
        ``K``.
    linear_limit : float, m
        ``X_it``: end of the linear zone.
    exponent : float, -
        ``i``.
    max_force : float, N
        Progressive ``F_max`` (fixed model data).
    progressive_range : float, m
        ``X_max - X_it`` (fixed model data).
    damping : float, N·s/m
        Kelvin–Voigt damping of the direction (from the loss factor; 0: none).
    """

    stiffness: float
    linear_limit: float
    exponent: float
    max_force: float
    progressive_range: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        _positive("BushingDirection", stiffness=self.stiffness, linear_limit=self.linear_limit,
                  max_force=self.max_force, progressive_range=self.progressive_range)
        if not self.exponent >= 1:
            raise ConfigError(f"BushingDirection: exponent must be >= 1, got {self.exponent!r}")

    def force(self, deflection: ArrayLike) -> NDArray[np.float64]:
        """Elastic force (N) at ``deflection`` (m), odd."""
        return progressive_spring_force(deflection, self.stiffness, self.linear_limit, self.exponent,
                                        self.max_force, self.linear_limit + self.progressive_range)

    @property
    def curve_range(self) -> tuple[float, float]:
        """Deflection span (m), symmetric: a fifth of the progressive range past full compression."""
        top = self.linear_limit + 1.2 * self.progressive_range
        return -top, top


@dataclass(frozen=True)
class BushingLaw:
    """A bushing: its modelled directions (``"x"``, ``"y"``, ``"z"``) by name."""

    directions: dict[str, BushingDirection]

    def __post_init__(self) -> None:
        bad = [d for d in self.directions if d not in ("x", "y", "z")]
        if bad or not self.directions:
            raise ConfigError(f"BushingLaw: directions must be some of x, y, z, got {sorted(self.directions)}")


@dataclass(frozen=True)
class Components:
    """The components of one design, by position name.

    Attributes
    ----------
    springs, dampers, bump_stops : dict of str to law
        By corner: ``"front"``, ``"rear"`` (the quarter car: ``"front"``).
    bushings : dict of str to BushingLaw
        By :data:`BUSHING_PARTS` name.
    """

    springs: dict[str, SpringLaw] = field(default_factory=dict)
    dampers: dict[str, DamperLaw] = field(default_factory=dict)
    bump_stops: dict[str, BumpStopLaw] = field(default_factory=dict)
    bushings: dict[str, BushingLaw] = field(default_factory=dict)


def component_model(model: object) -> tuple[str, object]:
    """``(family, parameters)`` of a built-in vehicle model: ``"body"`` and its :class:`ReferenceCar`,
    or ``"quarter"`` and its :class:`QuarterCarParameters`.

    A study's restricted model is looked through to the model it restricts.

    Raises
    ------
    ConfigError
        For a model without suspension components (an FMU, an engine suspension, a test problem).
    """
    from ..simulate.base import Restricted
    from ..vehicle.body_suspension import FullCar
    from ..vehicle.full_car import FullCarRide
    from ..vehicle.handling import Handling
    from ..vehicle.quarter_car import QuarterCar

    inner = model.model if isinstance(model, Restricted) else model
    if isinstance(inner, FullCar):
        return "body", inner.ride.car
    if isinstance(inner, FullCarRide):
        return "body", inner.car
    if isinstance(inner, Handling):
        return "body", inner.parameter_set.vehicle()
    if isinstance(inner, QuarterCar):
        return "quarter", inner.parameter_set
    raise ConfigError(f"model {getattr(inner, 'name', type(inner).__name__)!r} has no spring, damper or bushing "
                      "laws to export; property files are written for full_car, full_car_ride, handling and "
                      "quarter_car (an FMU study: --to fmu)")


def design_components(model: object, values: dict[str, float]) -> Components:
    """The components of the design *values* (every variable of *model*, in the variables' units).

    Parameters
    ----------
    model : Model
        A built-in vehicle model (see :func:`component_model`), or a study's restriction of one.
    values : dict of str to float
        Variable name -> value in the variable's unit (N/mm, mm, -), as a design file holds them.

    Returns
    -------
    Components

    Raises
    ------
    ConfigError
        A model without components, or a variable of the model missing from *values*.
    """
    from ..simulate.base import Restricted

    family, params = component_model(model)
    space = (model.model if isinstance(model, Restricted) else model).space
    missing = [n for n in space.names if n not in values]
    if missing:
        raise ConfigError(f"design: no value for {', '.join(missing[:3])} (the design names every variable "
                          f"of the model)")
    si = {v.name: float(values[v.name]) * v.scale for v in space}
    if family == "quarter":
        return _quarter_components(params, si)
    return _body_components(params, si)


def _quarter_components(p, si: dict[str, float]) -> Components:
    stop = BumpStopLaw(si["bump_stop_engagement"], si["bump_stop_exponent"], p.bump_stop_max_force,
                       p.bump_stop_range, p.bump_stop_beyond_max_stiffness)
    spring = SpringLaw(si["spring_stiffness"], p.spring_preload, stop, p.rebound_stop_engagement)
    damper = DamperLaw(si["damper_bump_low_speed_ratio"] * p.damper_bump_low_speed,
                       si["damper_rebound_low_speed_ratio"] * p.damper_rebound_low_speed,
                       si["damper_high_speed_ratio"] * p.damper_high_speed_ratio,
                       p.damper_knee_speed, p.damper_knee_smoothing, p.damper_sign_smoothing)
    return Components(springs={"front": spring}, dampers={"front": damper}, bump_stops={"front": stop})


def _body_components(car, si: dict[str, float]) -> Components:
    from ..vehicle.full_car import assemble

    preload = assemble(car).preload  # FL, FR, RL, RR
    out = Components()
    for k, axle in ((0, "front"), (2, "rear")):
        stop = BumpStopLaw(si[f"{axle}_bump_stop_engagement"], si[f"{axle}_bump_stop_exponent"],
                           car.bump_stop_max_force, car.bump_stop_range)
        out.bump_stops[axle] = stop
        out.springs[axle] = SpringLaw(si[f"{axle}_spring_stiffness"], float(preload[k]), stop,
                                      car.rebound_stop_engagement)
        out.dampers[axle] = DamperLaw(
            si[f"{axle}_damper_bump_low_speed_ratio"] * getattr(car, f"{axle}_damper_bump_low_speed"),
            si[f"{axle}_damper_rebound_low_speed_ratio"] * getattr(car, f"{axle}_damper_rebound_low_speed"),
            si[f"{axle}_damper_high_speed_ratio"] * getattr(car, f"{axle}_damper_high_speed_ratio"),
            car.damper_knee_speed, car.damper_knee_smoothing, car.damper_sign_smoothing)
    for part, axes in BUSHING_PARTS.items():
        directions = {}
        for axis in axes:
            name = f"{part}_{axis}"
            k = si[f"{name}_stiffness"]
            directions[axis] = BushingDirection(
                k, si[f"{name}_linear_limit"], si[f"{name}_exponent"], car.bushing(name)[1],
                car.bushing_progressive_range,
                float(rubber_damping_coefficient(k, car.bushing_loss_factor, car.bushing_reference_frequency)))
        out.bushings[part] = BushingLaw(directions)
    return out
