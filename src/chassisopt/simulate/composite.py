"""One model from several: the same car in more running conditions.

The body-suspension study evaluates one design with a ride model (cleat,
potholes, rough road) and a handling model (J-turn). Both take the same design
variables, so a design is one car in both; :class:`Combined` puts their running
conditions side by side and sends each condition to the model that owns it.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import zip_longest

import numpy as np

from ..errors import ConfigError
from .base import Condition, Evaluation, Model

__all__ = ["Combined"]


class Combined(Model):
    """The running conditions of several models over one design space.

    Parameters
    ----------
    models : sequence of Model
        Models with the same design variables (names, units and admissible
        ranges) and distinct running-condition names.
    name : str
        The combined model's name.

    Raises
    ------
    ConfigError
        Fewer than one model, design spaces that differ, or a condition name
        used by two models.
    """

    def __init__(self, models: Sequence[Model], *, name: str) -> None:
        models = tuple(models)
        if not models:
            raise ConfigError(f"{name}: at least one model is needed")
        first = models[0]
        signature = [(v.name, v.unit, v.lower, v.upper, v.scale) for v in first.space]
        for m in models[1:]:
            other = [(v.name, v.unit, v.lower, v.upper, v.scale) for v in m.space]
            if other != signature:
                ours, theirs = next((a, b) for a, b in zip_longest(signature, other) if a != b)
                raise ConfigError(f"{name}: {m.name} has other design variables than {first.name}: "
                                  f"{theirs} where {first.name} has {ours}")
        self.name = name
        self.models = models
        self.space = first.space
        owner: dict[str, Model] = {}
        for m in models:
            for c in m.conditions:
                if c.name in owner:
                    raise ConfigError(f"{name}: running condition {c.name!r} is in both "
                                      f"{owner[c.name].name} and {m.name}")
                owner[c.name] = m
        self._owner = owner
        self.conditions = tuple(c for m in models for c in m.conditions)

    @property
    def preferred_batch_size(self) -> int:  # type: ignore[override]
        return min(m.preferred_batch_size for m in self.models)

    def owner(self, condition: str) -> Model:
        """The model that simulates *condition*."""
        self.condition(condition)  # a clear error for an unknown name
        return self._owner[condition]

    def cost(self, condition: str) -> float:
        return self.owner(condition).cost(condition)

    def call_overhead(self, condition: str) -> float:
        return self.owner(condition).call_overhead(condition)

    def parameters(self) -> dict:
        return {"models": [m.fingerprint() for m in self.models]}

    def targets(self) -> dict[str, float]:
        return {name: value for m in self.models for name, value in m.targets().items()}

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        return self.owner(condition.name).evaluate(X, condition=condition.name)
