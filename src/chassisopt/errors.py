"""Exceptions raised by chassisopt.

The tree::

    ChassisoptError
    ├── ConfigError          bad input: a study file, a CLI argument, a design outside its range
    │   └── StudyFileError   a study file field, with the file, the field path and the value
    ├── SimulationError      a model could not be evaluated at all (not one failed row: those are data)
    ├── StoreError           the study database is missing, foreign or inconsistent
    │   └── StudyChangedError  the study file changed what the stored results depend on (also a ConfigError)
    └── NotFittedError       a fitted object was used before ``fit``

A failed *row* (a design that diverges, raises or returns NaN) is never an
exception: it is a status and a message in :class:`chassisopt.simulate.Evaluation`.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "ChassisoptError",
    "ConfigError",
    "StudyFileError",
    "SimulationError",
    "StoreError",
    "StudyChangedError",
    "NotFittedError",
    "suggest",
]


class ChassisoptError(Exception):
    """Base class of every error chassisopt raises on purpose."""


class ConfigError(ChassisoptError, ValueError):
    """Bad input from the user: the message names where, what was expected and what was received."""


class StudyFileError(ConfigError):
    """A study file field is wrong.

    Parameters
    ----------
    path : str
        The study file.
    field : str
        Dotted path of the field, e.g. ``variables.spring_stiffness.lower``.
    message : str
        What is wrong, with the received value.
    """

    def __init__(self, path: str, field: str, message: str) -> None:
        self.path = str(path)
        self.field = field
        self.detail = message
        where = f"{self.path}: {field}" if field else self.path
        super().__init__(f"{where}: {message}")


class SimulationError(ChassisoptError, RuntimeError):
    """A model cannot be evaluated at all (as opposed to a failed row)."""


class StoreError(ChassisoptError, RuntimeError):
    """The study database is missing, belongs to another study, or is inconsistent."""


class StudyChangedError(StoreError, ConfigError):
    """The study file changed the variables, the design of experiments, the seed or the model of stored results.

    Bad input as much as a database that cannot be used: the command line exits 2.
    """


class NotFittedError(ChassisoptError, RuntimeError):
    """An estimator was used before ``fit``."""


def suggest(name: str, choices: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest of *choices*, or ``""``."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
