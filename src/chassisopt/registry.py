"""The built-in models, by the name a study file uses.

Each entry builds a :class:`~chassisopt.simulate.Model` from the
``[model.parameters]`` overrides of a study file. Models are imported lazily,
so listing them is cheap.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass

from .errors import ConfigError, suggest
from .simulate.base import Model

__all__ = ["BuiltinModel", "BUILTIN_MODELS", "builtin_model", "build_builtin"]


@dataclass(frozen=True)
class BuiltinModel:
    """A built-in model: its name, one line, and where its class and parameters live."""

    name: str
    description: str
    module: str
    model_class: str
    parameters_class: str | None = None
    doe_n: int = 256
    validation: int = 100
    #: ``chassisopt init`` writes ranges of ± this share around the reference (inside the admissible
    #: range); None writes the admissible range itself (known-answer problems, whose fronts refer to it)
    study_range: float | None = 0.3

    def build(self, overrides: dict | None = None) -> Model:
        """The model with its reference parameters, changed by *overrides* (field -> value)."""
        module = importlib.import_module(self.module)
        overrides = dict(overrides or {})
        if self.parameters_class is None:
            # a problem configured by keyword options
            import inspect

            cls = getattr(module, self.model_class)
            allowed = [p for p in inspect.signature(cls).parameters]
            for key in overrides:
                if key not in allowed:
                    raise ConfigError(f"model.parameters.{key}: not an option of {self.name}"
                                      f"{suggest(key, allowed)}; options are {', '.join(allowed)}")
            return cls(**overrides)
        params_cls = getattr(module, self.parameters_class)
        if hasattr(params_cls, "from_overrides"):
            # parameters of several models, routed by the class itself
            return getattr(module, self.model_class)(params_cls.from_overrides(overrides))
        fields = {f.name: f for f in dataclasses.fields(params_cls)}
        for key, value in overrides.items():
            if key not in fields:
                from .vehicle.reference_car import vehicle_parameter_hint

                hint = vehicle_parameter_hint(key) if "car_file" in fields else ""
                raise ConfigError(f"model.parameters.{key}: not a parameter of {self.name}"
                                  f"{hint or suggest(key, fields)}")
        params = params_cls()
        try:
            params = dataclasses.replace(params, **overrides)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"model.parameters: {exc}") from None
        return getattr(module, self.model_class)(params)

    def parameters(self) -> object:
        if self.parameters_class is None:
            return None
        module = importlib.import_module(self.module)
        return getattr(module, self.parameters_class)()


BUILTIN_MODELS: dict[str, BuiltinModel] = {
    m.name: m
    for m in (
        BuiltinModel(
            "quarter_car",
            "Quarter car (front corner of a C-segment car): 6 variables, cleat, potholes, ISO 8608 road",
            "chassisopt.vehicle.quarter_car", "QuarterCar", "QuarterCarParameters",
        ),
        BuiltinModel(
            "full_car_ride",
            "Full-car ride model (C-segment car): 36 body-suspension variables, cleat, potholes, ISO 8608 road",
            "chassisopt.vehicle.full_car", "FullCarRide", "FullCarParameters", doe_n=512,
        ),
        BuiltinModel(
            "handling",
            "Handling: ISO 7401 J-turn at 100 km/h of the C-segment car (36 body-suspension variables, MF tyres)",
            "chassisopt.vehicle.handling", "Handling", "HandlingParameters",
        ),
        BuiltinModel(
            "full_car",
            "Body-suspension study (seed section 7): full-car ride in 11 conditions and the J-turn, 36 variables",
            "chassisopt.vehicle.body_suspension", "FullCar", "BodySuspensionParameters", doe_n=1024,
        ),
        BuiltinModel(
            "linear_quarter_car",
            "Known answer: linear quarter car on white road velocity, exact RMS indexes and Pareto front",
            "chassisopt.problems", "LinearQuarterCar", validation=50, study_range=None,
        ),
        BuiltinModel(
            "engine_three_mounts",
            "Engine suspension, three mounts: 9 stiffnesses, steady manoeuvres, uneven road, 2nd-order run-up noise",
            "chassisopt.vehicle.powertrain.model", "EngineThreeMounts", "EngineSuspensionParameters",
            doe_n=1024, validation=150, study_range=0.5,
        ),
        BuiltinModel(
            "engine_two_mounts_rod",
            "Engine suspension, two mounts + torque rod: 7 stiffnesses, steady manoeuvres, uneven road, run-up noise",
            "chassisopt.vehicle.powertrain.model", "EngineTwoMountsRod", "EngineSuspensionParameters",
            doe_n=1024, validation=150, study_range=0.5,
        ),
        BuiltinModel(
            "engine_three_mounts_rod",
            "Engine suspension, three mounts + torque rod: 10 stiffnesses, steady manoeuvres, uneven road, run-up noise",
            "chassisopt.vehicle.powertrain.model", "EngineThreeMountsRod", "EngineSuspensionParameters",
            doe_n=1024, validation=150, study_range=0.5,
        ),
        BuiltinModel("zdt1", "Known answer: ZDT1, 2 objectives, front f2 = 1 - sqrt(f1)",
                     "chassisopt.problems", "ZDT1", validation=50, study_range=None),
        BuiltinModel("dtlz2", "Known answer: DTLZ2, 3 objectives, front the unit sphere octant",
                     "chassisopt.problems", "DTLZ2", validation=50, study_range=None),
    )
}


def builtin_model(name: str) -> BuiltinModel:
    """The registry entry for *name*, or a ConfigError listing the valid names."""
    try:
        return BUILTIN_MODELS[name]
    except KeyError:
        raise ConfigError(f"unknown model {name!r}{suggest(name, BUILTIN_MODELS)}; built-in models are "
                          f"{', '.join(BUILTIN_MODELS)}, or 'python:module:function'") from None


def build_builtin(name: str, overrides: dict | None = None) -> Model:
    """The built-in model *name*, built with its defaults changed by *overrides*.

    Parameters
    ----------
    name : str
        A name of :data:`BUILTIN_MODELS` (``chassisopt models`` lists them).
    overrides : dict, optional
        Parameter name -> value, as a study file's ``[model.parameters]`` gives them.

    Returns
    -------
    Model

    Raises
    ------
    ConfigError
        For an unknown name, with a suggestion and the valid names.

    Examples
    --------
    >>> model = build_builtin("quarter_car")
    >>> len(model.space), model.space.names[0]
    (6, 'spring_stiffness')
    """
    return builtin_model(name).build(overrides)


Factory = Callable[[dict], Model]
