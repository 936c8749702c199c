"""How the engine cuts designs into batches: every worker busy, no call paid for nothing, same results."""

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.simulate.base import Condition, Index, Model
from chassisopt.simulate.engine import batches_per_condition, simulate
from chassisopt.simulate.executors import SerialExecutor
from chassisopt.space import DesignSpace, Variable

SPACE = DesignSpace((Variable("a", 0.0, 1.0, 0.5), Variable("b", 1.0, 2.0, 1.5)))


class Stepped(Model):
    """A model vectorised over designs: each call pays *overhead* designs' worth of work."""

    name = "stepped"
    space = SPACE
    conditions = tuple(Condition(name, (Index("y"),)) for name in ("short", "medium", "long"))
    preferred_batch_size = 500

    def __init__(self, overhead: float = 0.0) -> None:
        self.overhead = overhead
        self.calls: list[tuple[str, int]] = []

    def cost(self, condition: str) -> float:
        return {"short": 1.0, "medium": 2.0, "long": 10.0}[condition]

    def call_overhead(self, condition: str) -> float:
        return self.overhead

    def _evaluate(self, X, condition):
        self.calls.append((condition.name, len(X)))
        return X[:, 0] * self.cost(condition.name) + X[:, 1]


class TwoWorkers(SerialExecutor):
    """Serial, but cut as for two workers."""

    @property
    def workers(self) -> int:
        return 2


def test_without_a_call_overhead_every_condition_is_cut_over_every_worker():
    model = Stepped()
    counts = {"short": 10, "medium": 10, "long": 3}
    assert batches_per_condition(model, counts, 4, 500) == {"short": 4, "medium": 4, "long": 3}
    # the largest batch size still holds: 1200 designs in batches of at most 500
    assert batches_per_condition(model, {"short": 1200}, 2, 500) == {"short": 3}


def test_with_a_large_call_overhead_a_small_round_keeps_each_condition_whole():
    model = Stepped(overhead=200.0)
    assert batches_per_condition(model, {"short": 16, "medium": 16, "long": 16}, 2, 500) == \
        {"short": 1, "medium": 1, "long": 1}
    # one condition alone is still shared, since the second worker would otherwise wait
    assert batches_per_condition(model, {"long": 16}, 2, 500) == {"long": 2}
    # many designs amortise the overhead: cut again over the workers
    assert batches_per_condition(model, {"short": 1000, "medium": 1000, "long": 1000}, 2, 500) == \
        {"short": 2, "medium": 2, "long": 2}


@pytest.mark.parametrize("overhead", [0.0, 200.0])
def test_the_cut_changes_the_calls_not_the_results(overhead):
    model = Stepped(overhead)
    rng = np.random.default_rng(4)
    X = SPACE.from_unit(rng.random((16, 2)))
    keys = [f"d{i}" for i in range(16)]
    values = {}

    def keep(record):
        for k, y in zip(record.keys, record.evaluation.Y[:, 0]):
            values[(k, record.condition)] = y

    summary = simulate(model, X, keys, executor=TwoWorkers(), on_batch=keep)
    assert summary.ok == 48 and summary.failed == 0
    sizes = sorted(n for _, n in model.calls)
    assert sizes == ([8] * 6 if overhead == 0 else [16] * 3)
    for (k, condition), y in values.items():
        x = X[keys.index(k)]
        assert y == x[0] * model.cost(condition) + x[1]


def test_an_unusable_overhead_or_batch_size_is_said_not_planned_around():
    for bad in (float("nan"), float("inf"), -1.0):
        with pytest.raises(ConfigError, match=r"stepped: call_overhead\('short'\) must be a finite number >= 0"):
            batches_per_condition(Stepped(bad), {"short": 16}, 2, 500)
    # a model that prefers batches of 0 designs still gets batches of one at least; an empty condition none
    assert batches_per_condition(Stepped(), {"short": 3, "long": 0}, 2, 0) == {"short": 3}
