"""Design variables and the design space.

A :class:`Variable` is a frozen value object: a name an engineer reads, a unit
shown at the edges, bounds and a reference value *in those units*. A
:class:`DesignSpace` is an ordered tuple of variables; rows of ``X`` are designs,
columns follow the variables' order, values are in the variables' units.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import ConfigError, suggest

__all__ = ["Variable", "DesignSpace", "is_identifier"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def is_identifier(name: str) -> bool:
    """Whether *name* is an identifier: an ASCII letter or underscore, then letters, digits, underscores.

    Design variables, indexes and running conditions are all named so.
    """
    return _NAME.match(name) is not None


@dataclass(frozen=True)
class Variable:
    """One design variable.

    Parameters
    ----------
    name : str
        Identifier, e.g. ``front_spring_stiffness``.
    lower, upper : float
        Range, in ``unit``; ``lower < upper``.
    reference : float
        Value of the reference vehicle, in ``unit``, inside the range.
    unit : str
        Engineering unit shown to the user, e.g. ``"N/mm"``.
    description : str
        One line for tables and reports.
    scale : float
        Factor from ``unit`` to SI used by models (``N/mm`` -> 1000.0).
    """

    name: str
    lower: float
    upper: float
    reference: float
    unit: str = "-"
    description: str = ""
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not is_identifier(self.name):
            raise ConfigError(
                f"Variable: name {self.name!r} must be an identifier (letters, digits, underscore)"
            )
        for attr in ("lower", "upper", "reference", "scale"):
            value = getattr(self, attr)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ConfigError(f"Variable {self.name}: {attr} must be a number, got {value!r}")
            if not math.isfinite(float(value)):
                raise ConfigError(f"Variable {self.name}: {attr} must be finite, got {value!r}")
            object.__setattr__(self, attr, float(value))
        if not self.lower < self.upper:
            raise ConfigError(
                f"Variable {self.name}: lower ({self.lower:g}) must be below upper ({self.upper:g})"
                + (" - did you swap the bounds?" if self.lower > self.upper else "")
            )
        if not self.lower <= self.reference <= self.upper:
            raise ConfigError(
                f"Variable {self.name}: reference ({self.reference:g}) must lie in "
                f"[{self.lower:g}, {self.upper:g}]"
            )

    def evolve(self, **changes: object) -> "Variable":
        """Return a copy with *changes* applied (and validated)."""
        return replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True)
class DesignSpace:
    """Ordered design variables.

    Parameters
    ----------
    variables : sequence of Variable
        Unique names.
    """

    variables: tuple[Variable, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        variables = tuple(self.variables)
        object.__setattr__(self, "variables", variables)
        seen: set[str] = set()
        for var in variables:
            if not isinstance(var, Variable):
                raise ConfigError(f"DesignSpace: expected Variable objects, got {type(var).__name__}")
            if var.name in seen:
                raise ConfigError(f"DesignSpace: variable {var.name!r} appears twice")
            seen.add(var.name)
        if not variables:
            raise ConfigError("DesignSpace: at least one variable is needed")

    # -- sequence-like -------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.variables)

    def __iter__(self):
        return iter(self.variables)

    def __getitem__(self, name: str) -> Variable:
        for var in self.variables:
            if var.name == name:
                return var
        raise ConfigError(f"DesignSpace: no variable {name!r}{suggest(name, self.names)}; "
                          f"variables are {', '.join(self.names)}")

    def __contains__(self, name: object) -> bool:
        return name in self.names

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def lower(self) -> np.ndarray:
        """ndarray of shape (n_vars,): lower bounds in the variables' units."""
        return np.array([v.lower for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        """ndarray of shape (n_vars,): upper bounds in the variables' units."""
        return np.array([v.upper for v in self.variables])

    @property
    def reference(self) -> np.ndarray:
        """ndarray of shape (1, n_vars): the reference design."""
        return np.array([[v.reference for v in self.variables]])

    @property
    def scale(self) -> np.ndarray:
        """ndarray of shape (n_vars,): factors from the variables' units to SI."""
        return np.array([v.scale for v in self.variables])

    def index(self, name: str) -> int:
        """Column of variable *name* in ``X``."""
        self[name]  # raises with a suggestion
        return self.names.index(name)

    # -- transforms ----------------------------------------------------------------
    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """Map points of the unit cube to designs.

        Parameters
        ----------
        U : ndarray of shape (n_designs, n_vars)
            Values in [0, 1].

        Returns
        -------
        X : ndarray of shape (n_designs, n_vars)
            Designs in the variables' units.
        """
        U = self._as_matrix(U, "U")
        return self.lower + U * (self.upper - self.lower)

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        """Map designs to the unit cube; the inverse of :meth:`from_unit`."""
        X = self._as_matrix(X, "X")
        return (X - self.lower) / (self.upper - self.lower)

    def to_si(self, X: np.ndarray) -> np.ndarray:
        """Designs in SI units (each column times its variable's ``scale``)."""
        return self._as_matrix(X, "X") * self.scale

    def validate(self, X: np.ndarray, *, where: str = "X") -> np.ndarray:
        """Check designs and return them as a float array.

        Raises
        ------
        ConfigError
            Wrong shape, a NaN/inf, or a value outside its variable's range; the
            message names the row, the variable and the value.
        """
        X = self._as_matrix(X, where)
        bad = ~np.isfinite(X)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ConfigError(f"{where}[{i}]: {self.names[j]} is {float(X[i, j])!r}; a design needs finite values")
        # a relative tolerance so that a round trip through the unit cube stays valid
        tol = 1e-12 * (self.upper - self.lower)
        low = X < self.lower - tol
        high = X > self.upper + tol
        if low.any() or high.any():
            i, j = np.argwhere(low | high)[0]
            v = self.variables[j]
            raise ConfigError(
                f"{where}[{i}]: {v.name} = {X[i, j]:g} {v.unit} is outside [{v.lower:g}, {v.upper:g}]"
            )
        return X

    def _as_matrix(self, X: np.ndarray, where: str) -> np.ndarray:
        try:
            X = np.asarray(X, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: expected numbers, got {type(X).__name__} ({exc})") from None
        if X.ndim == 1 and X.shape[0] == len(self):
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != len(self):
            raise ConfigError(
                f"{where}: expected shape (n_designs, {len(self)}) for variables "
                f"{', '.join(self.names)}; got {X.shape}"
            )
        return X

    # -- building ------------------------------------------------------------------
    def subset(self, names: Iterable[str]) -> "DesignSpace":
        """The space restricted to *names*, in the given order."""
        return DesignSpace(tuple(self[n] for n in names))

    def evolve(self, name: str, **changes: object) -> "DesignSpace":
        """A copy with variable *name* changed."""
        return DesignSpace(tuple(v.evolve(**changes) if v.name == name else v for v in self.variables))

    @classmethod
    def from_variables(cls, variables: Sequence[Variable]) -> "DesignSpace":
        return cls(tuple(variables))
