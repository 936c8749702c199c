"""One way to declare a physical parameter: a dataclass field with its unit, source tag and meaning.

Every parameter set of the built-in models (the quarter car, the reference car, the full-car
ride model, the powertrain) declares its fields with :func:`parameter`, so tables, templates
and reports read the unit and the source (docs/physics.md tags [S], [C], [E], [M], calibration)
from the field's metadata in one format.

The helpers below are the other pieces every model's data shares: the checks of a
parameter set's ``__post_init__`` (:func:`check_instance` for a nested parameter object,
:func:`check_positive` for the fields that must be > 0, :func:`check_road_timing` for the
time step, sampling and rough-road window), a model's parameters or their defaults
(:func:`parameters_or_default`), and the per-design arrays a model's equations take
(:class:`DesignArrays`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import field, fields
from typing import Any, TypeVar

import numpy as np

from ..errors import ConfigError
from ..iso2631 import MIN_SAMPLING_RATE

__all__ = [
    "parameter",
    "check_instance",
    "check_positive",
    "check_road_timing",
    "parameters_or_default",
    "DesignArrays",
]

_T = TypeVar("_T")
_D = TypeVar("_D", bound="DesignArrays")


def parameter(default: object, unit: str, source: str, doc: str = "") -> object:
    """A dataclass field carrying its unit, source tag and one line of meaning.

    A list or dict default is copied for every instance (a ``default_factory``).
    """
    metadata = {"unit": unit, "source": source, "doc": doc}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=metadata)
    return field(default=default, metadata=metadata)


def check_instance(where: str, name: str, value: object, cls: type, expected: str = "") -> None:
    """Raise unless *value* is an instance of *cls*: the check of a nested parameter object.

    Parameters
    ----------
    where : str
        The class or function checking, first word of the message.
    name : str
        The field or argument checked.
    value : object
        What was received.
    cls : type
        What is accepted.
    expected : str, optional
        How the message names what is accepted (``"a TyreVertical"``); default the class name.

    Raises
    ------
    chassisopt.errors.ConfigError
        ``"{where}: {name} must be {expected}, got {type of value}"``.
    """
    if not isinstance(value, cls):
        raise ConfigError(f"{where}: {name} must be {expected or cls.__name__}, got {type(value).__name__}")


def check_positive(data: Any, where: str, names: Iterable[str]) -> None:
    """Raise ConfigError naming the first of the fields *names* of *data* that is not > 0."""
    for name in names:
        if getattr(data, name) <= 0:
            raise ConfigError(f"{where}: {name} must be > 0, got {getattr(data, name)!r}")


def check_road_timing(
    where: str, *, time_step: float, sample_rate: float, rough_road_duration: float, rough_road_discard: float
) -> None:
    """Check the time grid and the rough-road window of a ride model.

    Parameters
    ----------
    where : str
        The parameter class, first word of the messages.
    time_step : float, s
        Integration step (> 0).
    sample_rate : float, Hz
        Sampling of the index signals: at least 1000 Hz (the ISO 2631 weighting filters'
        :data:`chassisopt.iso2631.MIN_SAMPLING_RATE`) and ``1 / time_step`` divided by an integer.
    rough_road_duration, rough_road_discard : float, s
        Simulated time on the rough road and its start left out of the indexes (shorter).

    Raises
    ------
    chassisopt.errors.ConfigError
        The discarded start is not shorter than the run, or the sampling rate does not fit.
    """
    if rough_road_discard >= rough_road_duration:
        raise ConfigError(f"{where}: rough_road_discard ({rough_road_discard:g} s) must be shorter than "
                          f"rough_road_duration ({rough_road_duration:g} s)")
    ratio = 1.0 / (sample_rate * time_step) if sample_rate > 0 else 0.0
    if sample_rate < MIN_SAMPLING_RATE or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ConfigError(f"{where}: sample_rate must be >= {MIN_SAMPLING_RATE:g} Hz and 1/time_step "
                          f"({1 / time_step:g} Hz) divided by an integer, got {sample_rate:g} Hz")


def parameters_or_default(where: str, parameters: _T | None, cls: type[_T]) -> _T:
    """A model's fixed data: *parameters*, or ``cls()`` when it is None.

    Parameters
    ----------
    where : str
        The model class, first word of the message.
    parameters : cls instance or None
        What the caller passed.
    cls : type
        The model's parameter class, built with its defaults when *parameters* is None.

    Returns
    -------
    cls instance

    Raises
    ------
    chassisopt.errors.ConfigError
        If *parameters* is neither None nor a *cls*.
    """
    if parameters is None:
        return cls()
    check_instance(where, "parameters", parameters, cls)
    return parameters


class DesignArrays:
    """Base of a model's per-design SI parameters: a frozen dataclass of arrays, one row a design.

    Subclassing
    -----------
    Declare the fields as arrays whose first axis is the design (``(n_designs,)`` or
    ``(n_designs, n_elements)``), in the order the constructor takes them, and decorate
    the subclass with ``@dataclass(frozen=True)``.
    """

    @property
    def n(self) -> int:
        """Number of designs: the length of the first field."""
        return int(np.shape(getattr(self, fields(self)[0].name))[0])  # type: ignore[arg-type]

    def take(self: _D, rows: Any) -> _D:
        """The designs of *rows* (a slice, an index array, or an int for a batch of one)."""
        if isinstance(rows, (int, np.integer)):
            rows = slice(int(rows), int(rows) + 1)
        names = [f.name for f in fields(self)]  # type: ignore[arg-type]
        return type(self)(*(np.ascontiguousarray(np.asarray(getattr(self, name))[rows]) for name in names))
