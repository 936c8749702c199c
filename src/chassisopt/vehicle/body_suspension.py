"""The body-suspension study of the seed paper (its section 7): one car in all twelve running conditions.

:class:`FullCar` is the ride model (:class:`~chassisopt.vehicle.full_car.FullCarRide`:
cleats, potholes, one-sided potholes, rough road, braking over a pothole and a cleat; 39 indexes,
all minimised)
and the handling model (:class:`~chassisopt.vehicle.handling.Handling`: the
ISO 7401 J-turn, 8 goal-programming indexes) side by side over the same 36
design variables (:func:`chassisopt.vehicle.full_car.variables`), built from one
vehicle (:class:`~chassisopt.vehicle.reference_car.ReferenceCar`), so that a
design is one car in both. The conditions are sent to the model that owns them
(:class:`chassisopt.simulate.Combined`); the J-turn targets are the reference
car's own J-turn indexes.

A study file changes fixed parameters under ``[model.parameters]`` by the field
name of either model (``steering_rise_time``, ``road_class``, ...); a name both
models have (``time_step``) takes the prefix ``ride_`` or ``handling_``;
``car_file`` sets the vehicle of both.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..errors import ConfigError, suggest
from ..simulate.composite import Combined
from .full_car.model import FullCarParameters, FullCarRide
from .handling import Handling, HandlingParameters
from .parameter import check_instance, parameters_or_default
from .reference_car import vehicle_parameter_hint

__all__ = ["FullCar", "BodySuspensionParameters", "reference_constraints"]

_PREFIXES = {"ride": FullCarParameters, "handling": HandlingParameters}


@dataclass(frozen=True)
class BodySuspensionParameters:
    """Fixed data of the body-suspension study: the ride model's and the handling model's parameters.

    Parameters
    ----------
    ride : FullCarParameters
        Events and numerics of the eleven ride conditions (and the car).
    handling : HandlingParameters
        The J-turn, the tyre and the handling-only data (and the car).
    car_file : str
        TOML vehicle file (:meth:`ReferenceCar.from_toml`) that replaces the car of
        both models; empty keeps theirs, which must then be the same car.

    Raises
    ------
    ConfigError
        When the two models would simulate different cars.
    """

    ride: FullCarParameters = field(default_factory=FullCarParameters,
                                    metadata={"unit": "-", "source": "-", "doc": "ride model parameters"})
    handling: HandlingParameters = field(default_factory=HandlingParameters,
                                         metadata={"unit": "-", "source": "-", "doc": "handling model parameters"})
    car_file: str = field(default="", metadata={"unit": "-", "source": "-",
                                                "doc": "TOML vehicle file for both models (empty: the reference car)"})

    def __post_init__(self) -> None:
        where = "BodySuspensionParameters"
        check_instance(where, "ride", self.ride, FullCarParameters)
        check_instance(where, "handling", self.handling, HandlingParameters)
        if not isinstance(self.car_file, str):
            raise ConfigError(f"{where}: car_file must be a file path string, got {self.car_file!r}")
        if self.car_file:
            object.__setattr__(self, "ride", self.ride.evolve(car_file=self.car_file))
            object.__setattr__(self, "handling", self.handling.evolve(car_file=self.car_file))
        if self.ride.vehicle() != self.handling.vehicle():
            differ = [f.name for f in dataclasses.fields(self.ride.vehicle())
                      if getattr(self.ride.vehicle(), f.name) != getattr(self.handling.vehicle(), f.name)]
            raise ConfigError(f"{where}: the ride and handling parameters describe different cars "
                              f"({', '.join(differ[:3])} differ); one design must be one car in both")

    @classmethod
    def from_overrides(cls, overrides: dict) -> "BodySuspensionParameters":
        """The reference parameters changed by flat ``[model.parameters]`` entries (see the module docstring)."""
        ride_names = {f.name for f in dataclasses.fields(FullCarParameters)} - {"car"}
        handling_names = {f.name for f in dataclasses.fields(HandlingParameters)} - {"car"}
        changes: dict[str, dict] = {"ride": {}, "handling": {}}
        car_file = ""
        for key, value in overrides.items():
            if key == "car_file":
                car_file = value
                continue
            prefix, _, rest = key.partition("_")
            if prefix in _PREFIXES and rest in (ride_names if prefix == "ride" else handling_names):
                changes[prefix][rest] = value
            elif key in ride_names and key in handling_names:
                raise ConfigError(f"model.parameters.{key}: both the ride and the handling model have it; "
                                  f"write ride_{key} or handling_{key}")
            elif key in ride_names:
                changes["ride"][key] = value
            elif key in handling_names:
                changes["handling"][key] = value
            else:
                hint = vehicle_parameter_hint(key) or suggest(key, sorted(ride_names | handling_names))
                raise ConfigError(f"model.parameters.{key}: not a parameter of full_car{hint}")
        try:
            return cls(ride=FullCarParameters(**changes["ride"]), handling=HandlingParameters(**changes["handling"]),
                       car_file=car_file)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"model.parameters: {exc}") from None


class FullCar(Combined):
    """The body-suspension study: 9 ride conditions and the J-turn, 36 variables, 40 indexes.

    Parameters
    ----------
    parameters : BodySuspensionParameters, optional
        Default: the reference car, the seed's events and the calibrated J-turn.

    Notes
    -----
    Conditions and indexes: those of :class:`FullCarRide` (``cleat_30`` ...
    ``rough_60``, 32 indexes, minimised) and of :class:`Handling`
    (``jturn_100``, 8 indexes of sense ``target``); :meth:`targets` gives the
    reference car's J-turn indexes.
    """

    def __init__(self, parameters: BodySuspensionParameters | None = None) -> None:
        self.parameter_set = parameters = parameters_or_default("FullCar", parameters, BodySuspensionParameters)
        super().__init__((FullCarRide(parameters.ride), Handling(parameters.handling)), name="full_car")

    @property
    def ride(self) -> FullCarRide:
        """The ride model."""
        return self.models[0]  # type: ignore[return-value]

    @property
    def handling(self) -> Handling:
        """The handling model."""
        return self.models[1]  # type: ignore[return-value]


def reference_constraints(model: FullCar, ride_slack: float = 0.05, jturn_slack: float = 0.05) -> list[str]:
    """``[constraints]`` lines in the seed's way, from the reference car's own indexes.

    With some 40 objectives almost every candidate is non-dominated; the seed
    keeps the candidates no worse than the reference car by more than a few
    percent. Every ride index gets ``max = (1 + ride_slack) x reference`` (the
    reference design simulated here with the exact ride model, all nine
    conditions) and every J-turn index ``min``/``max`` at ``± jturn_slack`` of
    its target.

    Raises
    ------
    SimulationError
        When the reference design fails a ride condition.
    """
    from ..errors import SimulationError

    ride = model.ride
    lines = [f"# The seed's way with ~40 objectives: no ride index worse than the reference car's by more than "
             f"{100 * ride_slack:g} %,",
             f"# no J-turn index further than {100 * jturn_slack:g} % from its target (the reference car's value).",
             "# Reference values: exact simulation of the reference design."]
    for c in ride.conditions:
        ev = ride.evaluate(ride.space.reference, condition=c.name)
        if not ev.ok[0]:
            raise SimulationError(f"reference design: {ev.message[0]}")
        for index, value in zip(c.indexes, ev.Y[0]):
            lines.append(f'"{c.name}.{index.name}" = {{ max = {(1 + ride_slack) * value:.6g} }}'
                         f"   # {index.unit}, reference {value:.6g}")
    for name, target in model.targets().items():
        low, high = sorted((target * (1 - jturn_slack), target * (1 + jturn_slack)))
        lines.append(f'"{name}" = {{ min = {low:.6g}, max = {high:.6g} }}   # target {target:.6g}')
    return lines
