"""One way to declare a physical parameter: a dataclass field with its unit, source tag and meaning.

Every parameter set of the built-in models (the quarter car, the reference car, the full-car
ride model, the powertrain) declares its fields with :func:`parameter`, so tables, templates
and reports read the unit and the source (docs/physics.md tags [S], [C], [E], [M], calibration)
from the field's metadata in one format.

The helpers below are the other pieces every model's data shares: the type check of a
nested parameter object (:func:`check_instance`), a model's parameters or their defaults
(:func:`parameters_or_default`), and the per-design arrays a model's equations take
(:class:`DesignArrays`).
"""

from __future__ import annotations

from dataclasses import field, fields
from typing import Any, TypeVar

import numpy as np

from ..errors import ConfigError

__all__ = ["parameter", "check_instance", "parameters_or_default", "DesignArrays"]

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
