"""Run a model over many designs through an executor, with nothing lost.

:func:`simulate` cuts the pending (design, condition) pairs into batches,
hands them to an executor and gives every finished batch to a callback
(the study writes it to the store in one transaction). A batch that fails as
a whole (the model raised, returned a wrong shape, timed out, or its worker
died) is split in halves and retried until the failing designs are isolated;
each of those becomes a failed row with its message, and every other design
completes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .base import Evaluation, Model
from .executors import Batch, BatchFailure, Executor, SerialExecutor

__all__ = ["simulate", "SimulationSummary", "BatchRecord", "batches_per_condition"]


@dataclass
class BatchRecord:
    """A finished batch as handed to the ``on_batch`` callback."""

    condition: str
    keys: list[str]
    X: np.ndarray
    evaluation: Evaluation
    seconds: float


@dataclass
class SimulationSummary:
    """Counts of what :func:`simulate` did."""

    submitted: int = 0
    ok: int = 0
    failed: int = 0
    batches: int = 0
    retried_batches: int = 0
    by_status: dict[str, int] = field(default_factory=dict)


def simulate(model: Model, X: np.ndarray, keys: Sequence[str], *, executor: Executor | None = None,
             conditions: Iterable[str] | None = None, done: set[tuple[str, str]] | frozenset = frozenset(),
             batch_size: int | None = None, timeout: float | None = None,
             on_batch: Callable[[BatchRecord], None] | None = None) -> SimulationSummary:
    """Simulate every design in every condition that is not already *done*.

    Parameters
    ----------
    model : Model
    X : ndarray of shape (n_designs, n_vars)
        Designs, validated against ``model.space``.
    keys : sequence of str, length n_designs
        Store key of each design (duplicates are simulated once).
    executor : Executor, optional
        Default: in this process.
    conditions : iterable of str, optional
        Default: all of the model's conditions.
    done : set of (key, condition)
        Pairs already finished (ok or failed); they are skipped.
    batch_size : int, optional
        Designs per batch; default: at most the model's ``preferred_batch_size``,
        and the designs of a condition split over the workers where that shortens
        the run (:func:`batches_per_condition`).
    timeout : float, optional
        Time limit per batch, in seconds.
    on_batch : callable, optional
        Called with a :class:`BatchRecord` for every finished piece of work, in
        completion order.

    Returns
    -------
    SimulationSummary
    """
    X = model.space.validate(X)
    if len(keys) != X.shape[0]:
        raise ConfigError(f"simulate: {len(keys)} keys for {X.shape[0]} designs")
    if batch_size is not None and (isinstance(batch_size, bool) or batch_size < 1):
        raise ConfigError(f"run.batch_size: must be a positive integer, got {batch_size!r}")
    if timeout is not None and not timeout > 0:
        raise ConfigError(f"run.timeout: must be a positive number of seconds, got {timeout!r}")
    executor = executor or SerialExecutor()
    names = [c.name for c in model.conditions] if conditions is None else list(conditions)
    for name in names:
        model.condition(name)
    first: dict[str, int] = {}
    for i, k in enumerate(keys):
        first.setdefault(k, i)
    summary = SimulationSummary()
    todo = {c: [i for k, i in first.items() if (k, c) not in done] for c in names}
    todo = {c: rows for c, rows in todo.items() if rows}
    pieces = batches_per_condition(model, {c: len(rows) for c, rows in todo.items()}, executor.workers,
                                   batch_size or model.preferred_batch_size)
    batches: list[tuple[float, Batch]] = []
    for cond, rows_of in todo.items():
        chunks = ([rows_of[start:start + batch_size] for start in range(0, len(rows_of), batch_size)] if batch_size
                  else [list(part) for part in np.array_split(rows_of, pieces[cond])])
        for rows in chunks:
            work = model.cost(cond) * (model.call_overhead(cond) + len(rows))
            batches.append((work, Batch(cond, X[rows], [keys[i] for i in rows])))
            summary.submitted += len(rows)
    # heaviest first, so the last batches to finish are short ones (LPT scheduling)
    batches.sort(key=lambda item: -item[0])
    with executor.session(model, timeout=timeout) as session:
        for _, batch in batches:
            session.submit(batch)
        for result in session.as_completed():
            batch, outcome = result.batch, result.outcome
            if isinstance(outcome, BatchFailure):
                if len(batch.keys) > 1:
                    # isolate the culprit(s): the others deserve their numbers
                    half = len(batch.keys) // 2
                    for part in (slice(0, half), slice(half, None)):
                        session.submit(Batch(batch.condition, batch.X[part], batch.keys[part]))
                    summary.retried_batches += 1
                    continue
                k = len(model.condition(batch.condition).indexes)
                evaluation = Evaluation.failed(1, k, outcome.status, outcome.message)
            else:
                evaluation = outcome
            summary.batches += 1
            for s in evaluation.status:
                summary.by_status[s] = summary.by_status.get(s, 0) + 1
            n_ok = int(evaluation.ok.sum())
            summary.ok += n_ok
            summary.failed += len(batch.keys) - n_ok
            if on_batch is not None:
                on_batch(BatchRecord(batch.condition, batch.keys, batch.X, evaluation, result.seconds))
    return summary


def batches_per_condition(model: Model, counts: dict[str, int], workers: int, largest: int) -> dict[str, int]:
    """How many batches the designs of each condition are cut into.

    A batch of ``n`` designs in condition ``c`` is taken to cost
    ``cost(c) · (call_overhead(c) + n)``. From the fewest batches of at most *largest*
    designs, the condition with the largest batch is cut into one more while that does not
    lengthen the estimated wall time, ``max(all work / workers, largest batch)``, and at
    most into one batch per worker. Without a call overhead every condition ends cut over
    every worker; with a large one (a vectorised model and a small round of designs) each
    condition stays one batch and the workers share the conditions.

    Parameters
    ----------
    counts : dict
        Condition name -> number of designs to simulate (conditions with none are left out).
    workers : int
        Batches that run at once.
    largest : int
        Most designs in a batch.
    """
    counts = {c: int(n) for c, n in counts.items() if n > 0}
    largest = max(1, int(largest))
    per = {c: model.cost(c) for c in counts}
    fixed = {}
    for c in counts:
        overhead = model.call_overhead(c)
        if not (isinstance(overhead, (int, float)) and math.isfinite(overhead) and overhead >= 0):
            raise ConfigError(f"{model.name}: call_overhead({c!r}) must be a finite number >= 0 of designs' worth, "
                              f"got {overhead!r}")
        fixed[c] = per[c] * overhead
    k = {c: -(-n // largest) for c, n in counts.items()}
    most = {c: max(k[c], min(workers, n)) for c, n in counts.items()}

    def batch(c: str) -> float:
        return fixed[c] + per[c] * counts[c] / k[c]

    def wall() -> float:
        total = sum(k[c] * fixed[c] + per[c] * counts[c] for c in counts)
        return max(total / max(workers, 1), max(batch(c) for c in counts))

    while True:
        open_ = [c for c in counts if k[c] < most[c]]
        if not open_:
            return k
        c = max(open_, key=batch)
        before = wall()
        k[c] += 1
        if wall() > before * (1.0 + 1e-12):
            k[c] -= 1
            return k
