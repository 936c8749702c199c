"""One-at-a-time sweep of the design variables: does every variable move an index?

Each variable is set to its lower and then its upper bound with every other at
the reference; the largest relative change of each index against the reference
design is recorded. A variable that moves no index by at least a threshold
(1 % by default) is *inert* for the model's conditions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["VariableSweep", "variable_sweep"]


@dataclass(frozen=True)
class VariableSweep:
    """Result of :func:`variable_sweep`.

    Attributes
    ----------
    variables : tuple of str
    indexes : tuple of str
        Full index names ``condition.index``.
    reference : ndarray of shape (n_indexes,)
        Index values of the reference design.
    change : ndarray of shape (n_variables, n_indexes), -
        Largest |relative change| over the two bounds.
    """

    variables: tuple[str, ...]
    indexes: tuple[str, ...]
    reference: np.ndarray
    change: np.ndarray

    def largest(self) -> tuple[np.ndarray, list[str]]:
        """Per variable: its largest relative change (-) and the index it moves most."""
        j = np.nanargmax(self.change, axis=1)
        return self.change[np.arange(len(self.variables)), j], [self.indexes[k] for k in j]

    def inert(self, threshold: float = 0.01) -> list[str]:
        """Variables that move no index by at least *threshold* (relative)."""
        best, _ = self.largest()
        return [v for v, b in zip(self.variables, best) if not b >= threshold]

    def markdown(self, threshold: float = 0.01) -> str:
        """The sweep as a Markdown table: variable, largest change, the index, and whether it passes."""
        best, where = self.largest()
        lines = ["| variable | largest change of an index | index | ≥ {:g} % |".format(100 * threshold),
                 "|---|---:|---|:-:|"]
        for v, b, w in zip(self.variables, best, where):
            lines.append(f"| `{v}` | {100 * b:.2f} % | `{w}` | {'yes' if b >= threshold else 'no'} |")
        return "\n".join(lines)


def variable_sweep(model, *, conditions: Sequence[str] | None = None,
                   variables: Sequence[str] | None = None) -> VariableSweep:
    """Sweep every variable of *model* (or those named) to both bounds, one at a time.

    Parameters
    ----------
    model : Model
        Any vectorised model (one batch of ``2 n_swept + 1`` designs per condition).
    conditions : sequence of str, optional
        Default: all of the model's conditions.
    variables : sequence of str, optional
        Variables to sweep (default: all); the others stay at the reference.

    Returns
    -------
    VariableSweep

    Raises
    ------
    chassisopt.errors.SimulationError
        If a sweep design fails (the sweep needs every value).
    """
    from ...errors import ConfigError, SimulationError, suggest

    space = model.space
    ref = space.reference[0]
    swept = list(space.names) if variables is None else list(variables)
    unknown = [v for v in swept if v not in space.names]
    if unknown:
        raise ConfigError(f"variable_sweep: {unknown[0]!r} is not a variable of {model.name}"
                          f"{suggest(unknown[0], list(space.names))}")
    X = np.repeat(ref[None, :], 2 * len(swept) + 1, axis=0)
    for k, name in enumerate(swept):
        j = list(space.names).index(name)
        X[1 + 2 * k, j] = space.lower[j]
        X[2 + 2 * k, j] = space.upper[j]
    names = [c.name for c in model.conditions] if conditions is None else list(conditions)
    columns, index_names = [], []
    for c in names:
        ev = model.evaluate(X, condition=c)
        if ev.n_failed:
            i = int(np.flatnonzero(~ev.ok)[0])
            raise SimulationError(f"variable_sweep: design {i} failed: {ev.message[i]}")
        columns.append(ev.Y)
        index_names += list(model.condition(c).index_names)
    Y = np.concatenate(columns, axis=1)
    base = Y[0]
    rel = np.abs(Y[1:] - base) / np.where(np.abs(base) > 0, np.abs(base), 1.0)
    change = np.maximum(rel[0::2], rel[1::2])
    return VariableSweep(tuple(swept), tuple(index_names), base, change)
