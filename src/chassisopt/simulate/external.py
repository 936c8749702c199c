"""What the user's own simulators have in common: one run per design, indexes from signals.

An *external* model (:class:`~chassisopt.simulate.fmu.FmuModel`,
:class:`~chassisopt.simulate.batch.BatchModel`) runs one simulation per design
and running condition in a separate process, reads back time histories (or
scalars) and turns them into indexes with :class:`~chassisopt.simulate.signals.SignalIndex`.
This module holds the shared part: how a design variable reaches the simulator
(:class:`VariableLink`: the simulator's name for it and a unit factor), the
running conditions (:class:`ExternalCondition`: fixed parameters and the
indexes), and the loop over designs that makes every failed run a failed row
with a message that says which condition and why.
"""

from __future__ import annotations

import hashlib
import math
import re
from abc import abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..space import DesignSpace
from .base import FAILED, OK, STATUSES, Condition, Evaluation, Model
from .signals import SignalIndex

__all__ = ["VariableLink", "ExternalCondition", "RunResult", "ExternalModel", "format_number", "SAFE_VALUE"]

#: A string value that may reach a simulator's input file or argument list: no shell
#: metacharacter, no path separator, no leading dot or dash (hidden file, option).
SAFE_VALUE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+\-]*$")


def format_number(value: float, spec: str = "") -> str:
    """A number as written into a simulator's input: the shortest text that reads back exactly.

    Parameters
    ----------
    value : float
    spec : str, optional
        A format specification (``".6f"``, ``"e"``, ``"d"`` for an integer);
        default the shortest round-trip representation (``repr``).

    Raises
    ------
    ConfigError
        A non-finite value, or ``"d"`` for a value that is not a whole number.
    """
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"format_number: {value!r} is not a finite number")
    if not spec:
        return repr(value)
    if spec == "d":
        if value != round(value):
            raise ConfigError(f"format_number: {value!r} is not a whole number for format 'd'")
        return str(int(round(value)))
    return format(value, spec)


@dataclass(frozen=True)
class VariableLink:
    """How a design variable reaches the simulator.

    Parameters
    ----------
    target : str
        The simulator's name for it (an FMU parameter, a template placeholder).
    scale : float
        Factor from the variable's unit to the simulator's (1000 for N/mm given to
        a model in N/m).
    """

    target: str
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.scale) and self.scale != 0):
            raise ConfigError(f"variable link {self.target!r}: scale must be a finite non-zero number, "
                              f"got {self.scale!r}")


@dataclass(frozen=True)
class ExternalCondition:
    """A running condition of an external model.

    Parameters
    ----------
    name : str
        The condition's identifier, e.g. ``cleat_30``: the prefix of its indexes' full
        names (``cleat_30.body_acc_pp``); empty for a model's single unnamed condition.
    indexes : sequence of SignalIndex
        What is computed from the run's outputs, in column order.
    parameters : mapping of str to float, int, str or bool
        Fixed values of this condition handed to the simulator (FMU start values,
        template placeholders), e.g. ``speed_kmh = 30``.
    description : str
        One line for tables and reports.
    stop_time : float, s, optional
        End of the simulated time (FMU models).
    inputs : ndarray, optional
        FMU input signals: a structured array with a ``time`` field first.
    """

    name: str
    indexes: tuple[SignalIndex, ...]
    parameters: Mapping[str, float | int | str | bool] = field(default_factory=dict)
    description: str = ""
    stop_time: float | None = None
    inputs: np.ndarray | None = field(default=None, compare=False)

    def condition(self) -> Condition:
        """The :class:`Condition` the model contract knows."""
        params: dict = {str(k): v for k, v in self.parameters.items()}
        if self.stop_time is not None:
            params["stop_time"] = self.stop_time
        if self.inputs is not None:
            # the inputs change the results: their digest enters the model's fingerprint
            params["inputs_sha256"] = hashlib.sha256(np.ascontiguousarray(self.inputs).tobytes()).hexdigest()[:16]
        return Condition(self.name, tuple(i.index for i in self.indexes), self.description, params)


@dataclass
class RunResult:
    """What one simulator run gave back.

    Attributes
    ----------
    status : str
        ``"ok"`` when the run finished normally; otherwise ``"failed"`` or ``"timeout"``.
    message : str
        Why it did not (empty when ok).
    outputs : dict of str to ndarray or float
        Signals (of shape (n_samples,)) and scalars by name.
    time : ndarray of shape (n_samples,) or None, s
    """

    status: str
    message: str = ""
    outputs: dict = field(default_factory=dict)
    time: np.ndarray | None = None


class ExternalModel(Model):
    """Base of the models that run one external simulation per design.

    Parameters
    ----------
    space : DesignSpace
        The study's design variables.
    conditions : sequence of ExternalCondition
    links : mapping of str to VariableLink, optional
        Per variable name; a variable without one reaches the simulator under its
        own name, unscaled.
    name : str

    Subclassing
    -----------
    Implement ``_run(values, condition) -> RunResult`` for one design:
    ``values`` maps the simulator's names to numbers (design variables already
    scaled). It must not raise for a failed run; an exception is a failed row
    all the same.
    """

    #: one design is one process run: batches of one spread the work evenly over the workers
    preferred_batch_size = 1

    def __init__(self, space: DesignSpace, conditions: Sequence[ExternalCondition], *,
                 links: Mapping[str, VariableLink] | None = None, name: str = "external") -> None:
        self.space = space
        self.name = name
        links = dict(links or {})
        for var in links:
            if var not in space.names:
                raise ConfigError(f"{name}: link for {var!r}, which is not a design variable "
                                  f"(variables are {', '.join(space.names)})")
        self.links = {v: links.get(v, VariableLink(v)) for v in space.names}
        targets = [link.target for link in self.links.values()]
        if len(set(targets)) != len(targets):
            dup = next(t for t in targets if targets.count(t) > 1)
            raise ConfigError(f"{name}: two design variables reach the simulator as {dup!r}")
        if not conditions:
            raise ConfigError(f"{name}: at least one running condition is needed")
        self.external_conditions = {c.name: c for c in conditions}
        self.conditions = tuple(c.condition() for c in conditions)

    def simulator_values(self, x: np.ndarray) -> dict[str, float]:
        """The simulator's values of one design ``x`` (shape (n_vars,), the variables' units)."""
        return {self.links[v].target: float(x[j]) * self.links[v].scale for j, v in enumerate(self.space.names)}

    def parameters(self) -> dict:
        return {"links": {v: [link.target, link.scale] for v, link in self.links.items()},
                "indexes": {c.name: [(i.index.name, i.signal, i.function, i.start, i.end, i.weighting, i.window,
                                      i.reference, i.origin, i.scale) for i in c.indexes]
                            for c in self.external_conditions.values()}}

    @abstractmethod
    def _run(self, values: dict[str, float], condition: ExternalCondition) -> RunResult:
        """Run the simulator once."""

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        cond = self.external_conditions[condition.name]
        where = f"{self.name}/{condition.name}"
        n, k = X.shape[0], len(cond.indexes)
        Y = np.full((n, k), np.nan)
        status = np.full(n, OK, dtype=object)
        message = [""] * n
        for i in range(n):
            try:
                run = self._run(self.simulator_values(X[i]), cond)
            except Exception as exc:  # the simulator's trouble is one failed row, never the batch's
                run = RunResult(FAILED, f"{type(exc).__name__}: {exc}")
            if run.status not in STATUSES:
                run = RunResult(FAILED, f"unknown run status {run.status!r}")
            if run.status != OK:
                status[i], message[i] = run.status, f"{where}: {run.message}"
                continue
            try:
                Y[i] = [ix.compute(run.outputs, run.time) for ix in cond.indexes]
            except (ValueError, ConfigError) as exc:
                status[i], message[i] = FAILED, f"{where}: {exc}"
        return Evaluation(Y, status, message)
