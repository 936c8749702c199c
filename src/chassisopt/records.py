"""Typed stage records: what each stage of the method leaves in a study, and all that readers read.

A record is a frozen dataclass. Its scalar, list and table fields are JSON data kept
in the study database with the stage's status; its array fields (the names in
``ARRAYS``) are kept beside it in ``artifacts/<stage>.npz``. ``to_record()`` splits a
record into those two parts and ``from_record(info, arrays)`` joins them again, so a
record read back equals the one written (tested for every record kind).

The report, the dashboard, the layout comparison and the command line read these
records through :meth:`chassisopt.study.Study.record`; none of them parses a stage's
stored summary by hand.

========================  ======  =================================================
record                    stage   arrays
========================  ======  =================================================
:class:`ReductionRecord`  reduce  correlation
:class:`FitRecord`        fit     (the surrogates live in ``artifacts/surrogates``)
:class:`InfillRecord`     infill  (each round's state in ``artifacts/infill/``)
:class:`SearchRecord`     search  X, Y, F, ids, cloud_X, cloud_Y
:class:`RobustRecord`     robust  index, robust, deviation
:class:`VerifyRecord`     verify  rows, X, Y_pred, Y_exact, ok, front
:class:`DecisionRecord`   decide  --
========================  ======  =================================================
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np

from .errors import ConfigError

__all__ = ["StageRecord", "ReductionRecord", "FitRecord", "InfillRecord", "SearchRecord", "RobustRecord",
           "VerifyRecord", "DecisionRecord", "RECORDS", "record_class", "decision_labels", "VerificationErrors"]

R = TypeVar("R", bound="StageRecord")


@dataclass(frozen=True)
class StageRecord:
    """Base of the stage records: JSON fields plus the arrays named in ``ARRAYS``.

    Subclassing
    -----------
    Declare every field with a type and (for arrays) list its name in ``ARRAYS``;
    set ``stage`` to the stage's name. Array fields default to empty arrays so that a
    record can be read where the arrays are not needed.
    """

    stage: ClassVar[str] = ""
    ARRAYS: ClassVar[tuple[str, ...]] = ()

    def to_record(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """``(info, arrays)``: the JSON fields and the arrays, as the study stores them."""
        info: dict[str, Any] = {}
        arrays: dict[str, np.ndarray] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in self.ARRAYS:
                arrays[f.name] = np.asarray(value)
            else:
                info[f.name] = value
        return info, arrays

    @classmethod
    def from_record(cls: type[R], info: Mapping[str, Any], arrays: Mapping[str, Any] | None = None) -> R:
        """The record from a stored summary *info* (extra keys such as digests are ignored) and *arrays*."""
        values: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name in cls.ARRAYS:
                if arrays is not None and f.name in arrays:
                    values[f.name] = np.asarray(arrays[f.name])
            elif f.name in info:
                values[f.name] = info[f.name]
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{cls.stage} record: the stored summary has no {f.name!r}; the study was "
                                  f"written by another version: rerun the stage (`chassisopt {cls.stage} --force`)")
        return cls(**values)


def _empty() -> np.ndarray:
    return np.empty(0)


@dataclass(frozen=True)
class ReductionRecord(StageRecord):
    """Stage ``reduce``: the objectives kept by the Spearman reduction and whom each dropped one follows."""

    stage: ClassVar[str] = "reduce"
    ARRAYS: ClassVar[tuple[str, ...]] = ("correlation",)
    kept: list[str]
    represented_by: dict[str, str]
    conflicting: list[list[str]]
    names: list[str]
    threshold: float
    correlation: np.ndarray = field(default_factory=_empty)


@dataclass(frozen=True)
class FitRecord(StageRecord):
    """Stage ``fit``: the validation of every surrogate kind and the kind chosen per output."""

    stage: ClassVar[str] = "fit"
    outputs: list[str]
    choice: list[str]
    summary: dict[str, dict[str, float]]
    per_output: dict[str, dict[str, Any]]
    failed: dict[str, str]
    table: str
    n_train: int
    n_validation: int


@dataclass(frozen=True)
class InfillRecord(StageRecord):
    """Stage ``infill``: the rounds of exact runs added after the first fit.

    ``rounds`` holds one dict per round (``round``, ``n_added``, ``n_runs``, ``hypervolume``
    of the verified front on the objectives normalised by the initial front, reference
    1.1, ``hypervolume_gain``, ``verification_error`` in % of each index's range,
    ``stop``, ``seconds``); ``stopped`` is ``"budget"``, ``"criterion"`` or ``"off"`` (no
    rounds: ``[infill] budget = 0``). With rounds, the search and everything after it use
    the surrogates refitted on every exact run (``artifacts/infill/surrogates``).
    """

    stage: ClassVar[str] = "infill"
    budget: int
    per_round: int
    stopped: str
    n_rounds: int
    n_added: int
    rounds: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def stop_reason(self) -> str:
        """Why the rounds stopped, in words (the criterion may hold in the round that spends the budget)."""
        if self.stopped == "criterion":
            return ("the budget is spent, and the predicted and verified fronts agreed in its last round"
                    if self.n_added >= self.budget else "the predicted and verified fronts agree")
        return "the budget is spent"


@dataclass(frozen=True)
class SearchRecord(StageRecord):
    """Stage ``search``: the candidates' front on the surrogates.

    ``candidate_seed`` is the seed of the Sobol candidate sequence, so that a reader who
    needs the candidates again (the dashboard's cloud) draws the same ones:
    ``chassisopt.search.candidates(space, n_candidates, chunk, rng=candidate_seed)``.
    With ``method = "optimise"`` the front also holds designs the optimiser found
    (``n_optimised`` of them, ``ids`` from ``n_candidates`` on, beyond the sequence) and
    ``refined`` lists the rows refined toward the front's ideal point.
    """

    stage: ClassVar[str] = "search"
    ARRAYS: ClassVar[tuple[str, ...]] = ("X", "Y", "F", "ids", "cloud_X", "cloud_Y")
    outputs: list[str]
    objectives: list[str]
    n_candidates: int
    n_feasible: int
    n_front: int
    seconds: float
    candidate_seed: int | None = None
    chunk: int | None = None
    method: str = "sample"
    n_optimised: int = 0
    refined: list[int] = field(default_factory=list)
    X: np.ndarray = field(default_factory=_empty)
    Y: np.ndarray = field(default_factory=_empty)
    F: np.ndarray = field(default_factory=_empty)
    ids: np.ndarray = field(default_factory=_empty)
    cloud_X: np.ndarray = field(default_factory=_empty)
    cloud_Y: np.ndarray = field(default_factory=_empty)


@dataclass(frozen=True)
class RobustRecord(StageRecord):
    """Stage ``robust``: the minimum-sensitivity index of every front design and its Monte Carlo check."""

    stage: ClassVar[str] = "robust"
    ARRAYS: ClassVar[tuple[str, ...]] = ("index", "robust", "deviation")
    n_robust: int
    n_front: int
    tolerance: float
    level: float
    front_per_level: dict[str, int]
    monte_carlo_designs: int
    monte_carlo_ratio_median: float
    monte_carlo_ratio_max: float
    #: where ``level`` came from: "auto" (the front's median index) or "study file"
    level_rule: str = "study file"
    index: np.ndarray = field(default_factory=_empty)
    robust: np.ndarray = field(default_factory=_empty)
    deviation: np.ndarray = field(default_factory=_empty)


class VerificationErrors:
    """The overall errors of a verification, from its per-output ``mean_error`` and ``max_error``."""

    mean_error: Any
    max_error: Any

    @property
    def overall_mean_error(self) -> float:
        """Mean over the outputs of the mean |%err| of the prediction."""
        return float(np.nanmean(self.mean_error))

    @property
    def overall_max_error(self) -> float:
        """The largest |%err| of the prediction over outputs and verified designs."""
        return float(np.nanmax(self.max_error))


@dataclass(frozen=True)
class VerifyRecord(VerificationErrors, StageRecord):
    """Stage ``verify``: predicted against exact values of the verified designs (rows of the search front).

    ``n_feasible`` counts the verified designs that meet every constraint on their exact
    values; ``constraint_misses`` names each constraint the others miss, with how many
    designs and by how much at worst. ``front`` marks (and ``n_front`` counts) the verified
    front: the designs non-dominated on their exact objectives among those that meet every
    constraint; ``still_nondominated`` is the share of the designs that ran that stay
    non-dominated among all that ran, constraints aside (how well the surrogates ranked them).
    """

    stage: ClassVar[str] = "verify"
    ARRAYS: ClassVar[tuple[str, ...]] = ("rows", "X", "Y_pred", "Y_exact", "ok", "front")
    outputs: list[str]
    n_verified: int
    n_ok: int
    mean_error: list[float]
    max_error: list[float]
    still_nondominated: float
    n_front: int
    failures: list[str]
    n_feasible: int | None = None
    constraint_misses: dict[str, dict[str, float]] = field(default_factory=dict)
    rows: np.ndarray = field(default_factory=_empty)
    X: np.ndarray = field(default_factory=_empty)
    Y_pred: np.ndarray = field(default_factory=_empty)
    Y_exact: np.ndarray = field(default_factory=_empty)
    ok: np.ndarray = field(default_factory=_empty)
    front: np.ndarray = field(default_factory=_empty)


@dataclass(frozen=True)
class DecisionRecord(StageRecord):
    """Stage ``decide``: the chosen design and the second one (rows of the verified designs), their tables.

    ``table`` and ``balanced_table`` show every index of the study from exact values;
    ``better``, ``worse`` and ``judged`` count the chosen design's objectives and targets
    against the reference, ``regressions`` holds the Δ% of each one it is worse in, and
    ``summary`` says it in one line; ``rows`` and ``balanced_rows`` are the two tables, row by
    row (:meth:`chassisopt.decide.ImprovementTable.to_rows`). ``average_improvement`` is the mean
    improvement over the kept objectives (positive is better); ``all_average_improvement``
    the same over every objective, kept or dropped, which the ``mean`` pick maximises (the
    ``balanced`` pick maximises the smallest improvement over every objective).
    ``k_optimality`` ranks the designs non-dominated on the kept objectives;
    ``chosen_k_optimality`` is -1 when an aggregate pick over every objective is dominated
    on the kept ones alone. The rows number the exact designs the decision chose from: the
    ``n_verified`` verified designs first, then the infill rounds' own; ``chosen_source``,
    ``balanced_source`` and ``knee_source`` say in words which design a row is (``verified
    design 3``, ``infill round 1, design 2``; empty in a record of an earlier version);
    ``n_designs`` counts the designs it chose from, ``n_designs_feasible`` those that meet
    every constraint on their exact values. ``chosen_at_bounds`` names the design variables
    of the chosen design that lie within :data:`chassisopt.decide.AT_BOUND` of their range's ``lower`` or
    ``upper`` end: there the range, not the trade-off, stopped the design.
    """

    stage: ClassVar[str] = "decide"
    chosen_row: int
    balanced_row: int
    pick: str
    x_chosen: dict[str, float]
    x_balanced: dict[str, float]
    average_improvement: float
    balanced_average_improvement: float
    delta: dict[str, float]
    table: str
    balanced_table: str
    k_optimality: dict[str, int]
    max_k_optimality: int
    knee_row: int
    chosen_k_optimality: int
    better: int | None = None
    worse: int | None = None
    judged: int | None = None
    worst_index: str | None = None
    worst_delta: float | None = None
    regressions: dict[str, float] = field(default_factory=dict)
    summary: str = ""
    all_average_improvement: float | None = None
    rows: list[dict[str, Any]] = field(default_factory=list)
    balanced_rows: list[dict[str, Any]] = field(default_factory=list)
    balanced_summary: str = ""
    chosen_source: str = ""
    balanced_source: str = ""
    knee_source: str = ""
    n_verified: int | None = None
    n_designs: int | None = None
    n_designs_feasible: int | None = None
    chosen_at_bounds: dict[str, str] = field(default_factory=dict)

    def source(self, row: int) -> str:
        """Which exact design *row* is, in words."""
        stored = {self.knee_row: self.knee_source, self.balanced_row: self.balanced_source,
                  self.chosen_row: self.chosen_source}
        if stored.get(row):
            return stored[row]
        if self.n_verified is None:  # a record of an earlier version
            return f"exact design {row}"
        return f"verified design {row}" if row < self.n_verified else f"exact design {row} (an infill round's)"

    @property
    def from_infill(self) -> bool:
        """Whether the chosen design is one of the infill rounds' exact designs, not a verified one."""
        return self.n_verified is not None and self.chosen_row >= self.n_verified

    @property
    def chosen_label(self) -> str:
        """How tables name the chosen design."""
        return decision_labels(self.pick)[0]

    @property
    def balanced_label(self) -> str:
        """How tables name the second design: the best-balanced one, or the largest mean improvement."""
        return decision_labels(self.pick)[1]


def decision_labels(pick: str) -> tuple[str, str]:
    """How tables name the chosen design and the second one for a *pick* rule."""
    return (f"chosen design ({pick})",
            "design with the largest mean improvement" if pick == "balanced" else "best-balanced design")


#: stage name -> record class
RECORDS: dict[str, type[StageRecord]] = {c.stage: c for c in (ReductionRecord, FitRecord, InfillRecord,
                                                                SearchRecord, RobustRecord, VerifyRecord,
                                                                DecisionRecord)}


def record_class(stage: str) -> type[StageRecord]:
    """The record class of *stage*."""
    try:
        return RECORDS[stage]
    except KeyError:
        raise ConfigError(f"record: stage {stage!r} keeps no record; stages with records are "
                          f"{', '.join(RECORDS)}") from None
