"""Objectives and constraints of a study, as arrays the search can apply.

Every objective is oriented so that smaller is better: ``min`` keeps the index,
``max`` negates it, ``target`` (goal programming) takes the deviation
``max(|y - target| - tolerance, 0)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, suggest

__all__ = ["Objective", "Constraint", "orient", "feasible", "objectives_from_spec", "constraints_from_spec"]


@dataclass(frozen=True)
class Objective:
    """One objective: an index, which way is better, or a target value."""

    name: str
    sense: str = "min"  # "min" | "max" | "target"
    target: float | None = None
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        if self.sense not in ("min", "max", "target"):
            raise ConfigError(f"objective {self.name}: sense must be min, max or target, got {self.sense!r}")
        if self.sense == "target" and self.target is None:
            raise ConfigError(f"objective {self.name}: a target objective needs a target value")

    def oriented(self, y: np.ndarray) -> np.ndarray:
        """Values to minimise."""
        if self.sense == "min":
            return y
        if self.sense == "max":
            return -y
        return np.maximum(np.abs(y - self.target) - self.tolerance, 0.0)


@dataclass(frozen=True)
class Constraint:
    """A threshold on an index or a design variable: ``min <= value <= max``."""

    name: str
    max: float | None = None
    min: float | None = None

    def satisfied(self, values: np.ndarray) -> np.ndarray:
        ok = np.isfinite(values)
        if self.max is not None:
            ok &= values <= self.max
        if self.min is not None:
            ok &= values >= self.min
        return ok

    def violation(self, values: np.ndarray) -> np.ndarray:
        """How far each value is from meeting the constraint (0 when met), in the index's unit."""
        v = np.zeros_like(values, dtype=float)
        if self.max is not None:
            v = np.maximum(v, values - self.max)
        if self.min is not None:
            v = np.maximum(v, self.min - values)
        return np.where(np.isfinite(values), v, np.inf)


def feasible(constraints: Sequence[Constraint], X: np.ndarray, Y: np.ndarray, names: Sequence[str],
             variables: Sequence[str], ok: np.ndarray | None = None) -> np.ndarray:
    """Which designs meet every constraint: the one feasibility test of the study's readers and stages.

    Parameters
    ----------
    constraints : sequence of Constraint
        Each on an index (a column of *Y*, named in *names*) or on a design variable
        (a column of *X*, named in *variables*).
    X : ndarray of shape (n_designs, n_vars)
    Y : ndarray of shape (n_designs, len(names))
    names, variables : sequence of str
    ok : ndarray of shape (n_designs,), bool, optional
        Rows whose values exist (a failed exact run meets nothing).

    Returns
    -------
    ndarray of shape (n_designs,), bool
    """
    mask = np.ones(len(X), dtype=bool) if ok is None else np.asarray(ok, dtype=bool).copy()
    names, variables = list(names), list(variables)
    for c in constraints:
        if c.name in names:
            mask &= c.satisfied(Y[:, names.index(c.name)])
        else:
            mask &= c.satisfied(X[:, variables.index(c.name)])
    return mask


def orient(Y: np.ndarray, names: Sequence[str], objectives: Sequence[Objective]) -> np.ndarray:
    """Objective matrix to minimise.

    Parameters
    ----------
    Y : ndarray of shape (n, n_indexes)
        Index values, columns named by *names*.
    objectives : sequence of Objective

    Returns
    -------
    F : ndarray of shape (n, n_objectives)
    """
    cols = {n: j for j, n in enumerate(names)}
    out = np.empty((Y.shape[0], len(objectives)))
    for k, obj in enumerate(objectives):
        if obj.name not in cols:
            raise ConfigError(f"objective {obj.name!r} is not an index{suggest(obj.name, names)}")
        out[:, k] = obj.oriented(Y[:, cols[obj.name]])
    return out


def objectives_from_spec(index_names: Sequence[str], spec: Mapping, default_senses: Mapping[str, str],
                         default_targets: Mapping[str, float] | None = None) -> tuple[Objective, ...]:
    """Objectives of a study: the ``[objectives]`` entries, or every index with its default sense.

    An index listed with an empty table ``{}`` uses its default sense. An index
    whose default sense is ``"target"`` is goal programming toward its entry in
    *default_targets* (the model's reference values); without one it is minimised.
    """
    targets = dict(default_targets or {})

    def default(name: str) -> Objective:
        sense = default_senses.get(name, "min")
        if sense == "target":
            return Objective(name, "target", targets[name]) if name in targets else Objective(name, "min")
        return Objective(name, sense)

    if not spec:
        return tuple(default(n) for n in index_names)
    out = []
    for name, entry in spec.items():
        if entry.target is not None:
            out.append(Objective(name, "target", entry.target, entry.tolerance))
        elif entry.sense:
            out.append(Objective(name, entry.sense))
        else:
            out.append(default(name))
    return tuple(out)


def constraints_from_spec(spec: Mapping) -> tuple[Constraint, ...]:
    """The constraints of a study file's ``[constraints]`` table, one per entry, in its order.

    Parameters
    ----------
    spec : Mapping of str to an object with ``max`` and ``min`` attributes
        Index name -> threshold entry (``chassisopt.studyfile.ConstraintSpec``); either bound may be None.

    Returns
    -------
    tuple of Constraint

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> constraints_from_spec({"cleat_30.travel_max": SimpleNamespace(max=0.05, min=None)})
    (Constraint(name='cleat_30.travel_max', max=0.05, min=None),)
    """
    return tuple(Constraint(name, entry.max, entry.min) for name, entry in spec.items())
