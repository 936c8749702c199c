"""The model contract: indexes, running conditions, evaluations.

A model is vectorised: ``evaluate(X, condition=...)`` takes designs as rows of
``X`` (shape ``(n_designs, n_vars)``, in the variables' units) and returns an
:class:`Evaluation` holding ``Y`` (shape ``(n_designs, n_indexes)``) for one
running condition, with a status and a message per row. A row that diverges,
raises or returns NaN/inf is *failed*, never a number: failure is data.

Subclassing
-----------
Implement ``_evaluate(X, condition)``; it receives validated designs and the
:class:`Condition` object and returns either an ndarray ``Y`` or an
:class:`Evaluation`. The public :meth:`Model.evaluate` checks the shape, turns
non-finite rows into failed rows and never lets a NaN through as ``ok``.
"""

from __future__ import annotations

import hashlib
import json
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..errors import ConfigError, SimulationError, suggest
from ..space import DesignSpace, is_identifier

__all__ = [
    "Index",
    "Condition",
    "Evaluation",
    "Model",
    "Restricted",
    "OK",
    "FAILED",
    "TIMEOUT",
    "INVALID",
    "STATUSES",
    "full_index_names",
]

OK = "ok"
FAILED = "failed"  # raised, diverged, or the physics rejected the design
TIMEOUT = "timeout"  # did not finish within the executor's time limit
INVALID = "invalid"  # returned NaN, inf or a wrong shape
STATUSES = (OK, FAILED, TIMEOUT, INVALID)

Sense = Literal["min", "max", "target"]


@dataclass(frozen=True)
class Index:
    """A performance index produced by a running condition.

    Parameters
    ----------
    name : str
        Identifier, e.g. ``body_acc_pp``.
    unit : str
        Unit of the value as stored (SI unless stated, e.g. ``"m/s^2"``).
    sense : {"min", "max", "target"}
        Which way is better by default; a study may override it.
    description : str
        One line for tables and reports.
    """

    name: str
    unit: str = "-"
    sense: Sense = "min"
    description: str = ""

    def __post_init__(self) -> None:
        if not is_identifier(self.name):
            raise ConfigError(f"Index: name {self.name!r} must be an identifier")
        if self.sense not in ("min", "max", "target"):
            raise ConfigError(f"Index {self.name}: sense must be 'min', 'max' or 'target', got {self.sense!r}")


@dataclass(frozen=True)
class Condition:
    """A running condition (e.g. cleat at 30 km/h) and the indexes it yields.

    The full name of an index is ``"<condition>.<index>"``, e.g.
    ``cleat_30.body_acc_pp``; a model with a single unnamed condition (``name=""``)
    uses the bare index names.
    """

    name: str
    indexes: tuple[Index, ...]
    description: str = ""
    parameters: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        if self.name and not is_identifier(self.name):
            raise ConfigError(f"Condition: name {self.name!r} must be an identifier")
        object.__setattr__(self, "indexes", tuple(self.indexes))
        if not self.indexes:
            raise ConfigError(f"Condition {self.name!r}: at least one index is needed")
        names = [i.name for i in self.indexes]
        if len(set(names)) != len(names):
            raise ConfigError(f"Condition {self.name!r}: index names must be unique, got {names}")

    @property
    def index_names(self) -> tuple[str, ...]:
        """Full names ``condition.index`` of this condition's indexes."""
        return tuple(f"{self.name}.{i.name}" if self.name else i.name for i in self.indexes)


def full_index_names(conditions: Sequence[Condition]) -> tuple[str, ...]:
    """Full index names of *conditions*, in order."""
    return tuple(n for c in conditions for n in c.index_names)


@dataclass
class Evaluation:
    """Values, a status and a message per design row.

    Attributes
    ----------
    Y : ndarray of shape (n_designs, n_indexes)
        Index values; NaN on every row whose status is not ``"ok"``.
    status : ndarray of shape (n_designs,) of str
        One of ``"ok"``, ``"failed"``, ``"timeout"``, ``"invalid"``.
    message : list of str, length n_designs
        Empty for ``ok`` rows; why the row failed otherwise.
    """

    Y: np.ndarray
    status: np.ndarray
    message: list[str]

    def __post_init__(self) -> None:
        self.Y = np.asarray(self.Y, dtype=float)
        self.status = np.asarray(self.status, dtype=object)
        self.message = list(self.message)
        n = self.Y.shape[0]
        if self.Y.ndim != 2 or self.status.shape != (n,) or len(self.message) != n:
            raise SimulationError(
                f"Evaluation: inconsistent shapes Y {self.Y.shape}, status {self.status.shape}, "
                f"{len(self.message)} messages"
            )
        # a failed row never carries numbers
        self.Y[self.status != OK] = np.nan

    @property
    def ok(self) -> np.ndarray:
        """ndarray of shape (n_designs,) of bool: rows that succeeded."""
        return self.status == OK

    @property
    def n_failed(self) -> int:
        return int((~self.ok).sum())

    @classmethod
    def failed(cls, n: int, n_indexes: int, status: str, message: str) -> "Evaluation":
        """Every row of a batch failed with the same status and message."""
        return cls(np.full((n, n_indexes), np.nan), np.full(n, status, dtype=object), [message] * n)

    @classmethod
    def concatenate(cls, parts: Sequence["Evaluation"], axis: int = 0) -> "Evaluation":
        """Stack evaluations over designs (``axis=0``) or over indexes (``axis=1``).

        Over indexes, a row is ok only if it is ok in every part; the first
        failure's status and message are kept.
        """
        if axis == 0:
            return cls(
                np.concatenate([p.Y for p in parts], axis=0),
                np.concatenate([p.status for p in parts]),
                [m for p in parts for m in p.message],
            )
        Y = np.concatenate([p.Y for p in parts], axis=1)
        n = Y.shape[0]
        status = np.full(n, OK, dtype=object)
        message = [""] * n
        for p in parts:
            for i in np.flatnonzero((status == OK) & ~p.ok):
                status[i] = p.status[i]
                message[i] = p.message[i]
        return cls(Y, status, message)


class Model(ABC):
    """A vectorised physical model with running conditions.

    Attributes
    ----------
    name : str
        Short identifier of the model (``quarter_car``, ``python:pkg.mod:fun``).
    space : DesignSpace
        The design variables the model accepts.
    conditions : tuple of Condition
        The running conditions it simulates.
    """

    name: str = "model"
    space: DesignSpace
    conditions: tuple[Condition, ...]
    #: designs per call that amortise the model's per-call overhead (vectorised models: hundreds)
    preferred_batch_size: int = 64

    # -- books ---------------------------------------------------------------------
    @property
    def index_names(self) -> tuple[str, ...]:
        return full_index_names(self.conditions)

    @property
    def indexes(self) -> tuple[tuple[str, Index], ...]:
        """Pairs ``(full name, Index)`` over every condition."""
        return tuple((f, i) for c in self.conditions for f, i in zip(c.index_names, c.indexes))

    def condition(self, name: str) -> Condition:
        for c in self.conditions:
            if c.name == name:
                return c
        names = [c.name for c in self.conditions]
        raise ConfigError(f"{self.name}: no running condition {name!r}{suggest(name, names)}; "
                          f"conditions are {', '.join(names)}")

    def parameters(self) -> dict:
        """Fixed (non-design) parameters as JSON-serialisable data; part of the fingerprint."""
        return {}

    def cost(self, condition: str) -> float:
        """Relative cost of one design in *condition*; the engine starts the heaviest work first."""
        return 1.0

    def call_overhead(self, condition: str) -> float:
        """Work of one call in *condition* whatever its number of designs, in designs' worth of :meth:`cost`.

        A model vectorised over designs pays its interpreter's work per time step once per call
        (a batch of 8 full-car designs costs about a third of what 256 do), so the engine splits a
        condition's designs over the workers only where that shortens the run; 0 (the default)
        splits every condition over every worker.
        """
        return 0.0

    def targets(self) -> dict[str, float]:
        """Default goal-programming targets (full index name -> value) of indexes whose sense is ``"target"``.

        A study uses them for those indexes unless its ``[objectives]`` give
        another target; an index of sense ``"target"`` without one is minimised.
        None by default.
        """
        return {}

    def fingerprint(self) -> str:
        """A digest of everything but the design that changes the results.

        Two models with the same fingerprint give the same ``Y`` for the same
        design and condition; the store keys evaluations by it.
        """
        payload = {
            "name": self.name,
            "variables": [(v.name, v.scale) for v in self.space],
            "conditions": [(c.name, [i.name for i in c.indexes], c.parameters) for c in self.conditions],
            "parameters": self.parameters(),
        }
        text = json.dumps(payload, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    # -- evaluation ----------------------------------------------------------------
    def evaluate(self, X: np.ndarray, *, condition: str) -> Evaluation:
        """Simulate designs in one running condition.

        Parameters
        ----------
        X : ndarray of shape (n_designs, n_vars)
            Designs in the variables' units, inside their ranges.
        condition : str
            Name of the running condition.

        Returns
        -------
        Evaluation
            ``Y`` of shape (n_designs, n_indexes of the condition).
        """
        X = self.space.validate(X)
        cond = self.condition(condition)
        out = self._evaluate(X, cond)
        return as_evaluation(out, X.shape[0], len(cond.indexes), cond.index_names, where=self.name)

    def evaluate_all(self, X: np.ndarray) -> Evaluation:
        """Simulate designs in every running condition; columns follow :attr:`index_names`."""
        return Evaluation.concatenate([self.evaluate(X, condition=c.name) for c in self.conditions], axis=1)

    @abstractmethod
    def _evaluate(self, X: np.ndarray, condition: Condition) -> np.ndarray | Evaluation:
        """Compute ``Y`` (or an :class:`Evaluation`) for validated designs."""


def as_evaluation(out: object, n: int, k: int, names: Sequence[str], *, where: str) -> Evaluation:
    """Check a model's raw output and turn bad rows into ``invalid`` rows."""
    if isinstance(out, Evaluation):
        ev = out
        if ev.Y.shape != (n, k):
            raise SimulationError(f"{where}: returned Y of shape {ev.Y.shape}, expected ({n}, {k})")
    else:
        try:
            raw = np.asarray(out)
            if np.iscomplexobj(raw):
                # casting would drop the imaginary part without a word: complex indexes are a model error
                raise SimulationError(f"{where}: returned complex values ({raw.dtype}), expected real numbers")
            Y = raw.astype(float)
        except (TypeError, ValueError) as exc:
            raise SimulationError(f"{where}: returned {type(out).__name__}, expected numbers ({exc})") from None
        if Y.ndim == 1 and k == 1 and Y.shape[0] == n:
            Y = Y[:, None]
        if Y.shape != (n, k):
            raise SimulationError(f"{where}: returned shape {Y.shape}, expected ({n}, {k}) for indexes "
                                  f"{', '.join(names)}")
        ev = Evaluation(Y, np.full(n, OK, dtype=object), [""] * n)  # astype made it our own copy
    bad = ev.ok & ~np.isfinite(ev.Y).all(axis=1)
    for i in np.flatnonzero(bad):
        j = int(np.flatnonzero(~np.isfinite(ev.Y[i]))[0])
        ev.status[i] = INVALID
        ev.message[i] = f"{where}: {names[j]} is {float(ev.Y[i, j])!r}"
    ev.Y[~ev.ok] = np.nan
    return ev


class Restricted(Model):
    """A model seen through a study's design space.

    The study chooses which of the model's variables it varies (and narrows
    their ranges); the others stay fixed at given values (by default the
    reference).

    Parameters
    ----------
    model : Model
        The full model.
    space : DesignSpace
        The study's variables: a subset of ``model.space`` by name, each range
        inside the model's admissible range.
    fixed : dict of str to float, optional
        Values of the variables not in ``space``; default: their reference.
    conditions : sequence of str, optional
        The running conditions to keep; default: all.
    """

    def __init__(self, model: Model, space: DesignSpace, fixed: dict[str, float] | None = None,
                 conditions: Sequence[str] | None = None) -> None:
        self.model = model
        self.space = space
        self.name = model.name
        for var in space:
            full = model.space[var.name]
            if var.lower < full.lower or var.upper > full.upper:
                raise ConfigError(
                    f"{model.name}: range of {var.name} [{var.lower:g}, {var.upper:g}] {var.unit} "
                    f"leaves the admissible range [{full.lower:g}, {full.upper:g}] {full.unit}"
                )
        fixed = dict(fixed or {})
        for name in fixed:
            model.space[name]
        self._full = model.space.reference[0].copy()
        for name, value in fixed.items():
            self._full[model.space.index(name)] = value
        self._columns = np.array([model.space.index(v.name) for v in space])
        self.conditions = tuple(model.condition(c) for c in conditions) if conditions else model.conditions

    @property
    def preferred_batch_size(self) -> int:  # type: ignore[override]
        return self.model.preferred_batch_size

    def cost(self, condition: str) -> float:
        return self.model.cost(condition)

    def call_overhead(self, condition: str) -> float:
        return self.model.call_overhead(condition)

    def targets(self) -> dict[str, float]:
        names = set(self.index_names)
        return {k: v for k, v in self.model.targets().items() if k in names}

    def expand(self, X: np.ndarray) -> np.ndarray:
        """Designs of the study space as designs of the full model."""
        full = np.repeat(self._full[None, :], X.shape[0], axis=0)
        full[:, self._columns] = X
        return full

    def parameters(self) -> dict:
        return {"model": self.model.fingerprint(),
                "fixed": {n: float(v) for n, v in zip(self.model.space.names, self._full)
                          if n not in self.space.names}}

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        return self.model.evaluate(self.expand(X), condition=condition.name)
