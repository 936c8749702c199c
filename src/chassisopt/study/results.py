"""What a run did and what a study holds: the run's and the stages' results, the database read as tables.

Nothing here writes; these are the read-only views behind ``chassisopt status`` and
``chassisopt export`` and the :meth:`Study.dataframe` of a notebook.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..doe import Design
from ..errors import ConfigError
from ..simulate.engine import SimulationSummary

if TYPE_CHECKING:
    from .study import Study

__all__ = ["StudyStatus", "StageResult", "RunReport", "study_status", "design_frame", "export_results", "funnel",
           "EvaluationTable", "plural", "validated_line"]

#: ``(roles, keys, X, Y, status, message)`` as :meth:`chassisopt.store.Store.table` returns it
EvaluationTable = tuple


@dataclass
class StudyStatus:
    """What is in a study's database."""

    stages: dict[str, str]
    designs: dict[str, int]
    counts: dict[str, int]
    expected: int
    last_failure: tuple[str, str, str, str] | None

    @property
    def finished(self) -> int:
        return sum(self.counts.values())

    @property
    def pending(self) -> int:
        return max(self.expected - self.finished, 0)


@dataclass(frozen=True)
class StageResult:
    """What a stage after ``simulate`` left in the store.

    Attributes
    ----------
    name : str
    info : dict
        The stored summary (JSON data: tables as text, counts, errors, choices).
    value : StageRecord or None
        The stage's typed record (:mod:`chassisopt.records`) when the stage ran in this
        call; None when its stored result was reused (:meth:`Study.record` reads it).
    computed : bool
    """

    name: str
    info: dict
    value: object = None
    computed: bool = False


@dataclass
class RunReport:
    """What :meth:`Study.run` did."""

    design: Design
    summary: SimulationSummary
    skipped: int
    seconds: float
    index_names: tuple[str, ...] = field(default_factory=tuple)
    stages: dict[str, object] = field(default_factory=dict)


def plural(n: int, noun: str) -> str:
    """``1 running condition``, ``2 running conditions``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def validated_line(study: "Study") -> str:
    """What ``chassisopt validate`` prints for a study file that checks out."""
    return (f"{study.path}: ok - model {study.model.name}, {len(study.space)} variables, "
            f"{plural(len(study.model.conditions), 'running condition')}, {len(study.model.index_names)} indexes, "
            f"{study.spec.doe.n} + {study.spec.doe.validation} designs")


def study_status(study: "Study") -> StudyStatus:
    """Stages, designs per role, run counts and the last failure of *study*'s database."""
    with study.store(readonly=True) as store:
        roles, keys, _ = store.designs()
        per_role: dict[str, int] = {}
        for r in roles:
            per_role[r] = per_role.get(r, 0) + 1
        conditions = {c.name for c in study.model.conditions}
        return StudyStatus(store.stages(), per_role, store.status_counts(), len(set(keys)) * len(conditions),
                           store.last_failure())


def design_frame(roles: Sequence[str], keys: Sequence[str], X: np.ndarray, Y: np.ndarray,
                 status: Sequence[str], message: Sequence[str], variable_names: Sequence[str],
                 index_names: Sequence[str]) -> pd.DataFrame:
    """Exact runs as one row per design: role, position in its role, key, status, message, variables, indexes."""
    positions: dict[str, int] = {}
    pos = []
    for role in roles:
        pos.append(positions.get(role, 0))
        positions[role] = pos[-1] + 1
    frame = pd.DataFrame({"role": list(roles), "position": pos, "key": list(keys), "status": list(status),
                          "message": list(message)})
    if len(keys):
        values = {name: X[:, j] for j, name in enumerate(variable_names)}
        values.update({name: Y[:, j] for j, name in enumerate(index_names)})
        frame = pd.concat([frame, pd.DataFrame(values)], axis=1)
    return frame


def funnel(study: "Study") -> list[tuple[str, str]]:
    """The procedure's numbers, stage by stage (the seed's Fig. 7), as ``(step, count)`` in words.

    Exact runs (ok / failed) -> indexes kept by the reduction -> candidates -> feasible ->
    Pareto-optimal -> robust -> verified (ran) -> meeting every constraint on exact values
    -> chosen; a step whose stage has not finished is left out.
    """
    from ..records import DecisionRecord, ReductionRecord, RobustRecord, SearchRecord, VerifyRecord

    out: list[tuple[str, str]] = []
    with study.store(readonly=True) as store:
        counts = store.status_counts()
        if counts:
            failed = sum(v for k, v in counts.items() if k != "ok")
            out.append(("exact runs", f"{sum(counts.values()):,} evaluations ({counts.get('ok', 0):,} ok, "
                                      f"{failed:,} failed)"))
        red = study.record("reduce", store=store)
        if isinstance(red, ReductionRecord):
            out.append(("reduction", f"{len(red.kept)} of {len(red.names)} objectives kept"))
        res = study.record("search", store=store)
        if isinstance(res, SearchRecord):
            out += [("candidates", f"{res.n_candidates:,}"), ("feasible", f"{res.n_feasible:,}"),
                    ("Pareto-optimal", f"{res.n_front:,}")]
        rob = study.record("robust", store=store)
        if isinstance(rob, RobustRecord):
            out.append(("robust", f"{rob.n_robust:,} at level {rob.level:g}"))
        ver = study.record("verify", store=store)
        robust = None  # robust flag of each verified design, where both stages finished on the same front
        if isinstance(ver, VerifyRecord):
            if isinstance(rob, RobustRecord) and len(ver.rows) and rob.robust.size > int(np.max(ver.rows)):
                robust = rob.robust.astype(bool)[np.asarray(ver.rows, dtype=int)]
            ran = f"{ver.n_ok:,} ran" + (f", {int(robust.sum()):,} of them robust" if robust is not None else "")
            out.append(("verified", f"{ver.n_verified:,} ({ran})"))
            if ver.n_feasible is not None:
                out.append(("meet every constraint", f"{ver.n_feasible:,} on their exact values"))
        dec = study.record("decide", store=store)
        if isinstance(dec, DecisionRecord):
            out.append(("chosen", _chosen_step(dec, robust)))
    return out


def _chosen_step(dec, robust: np.ndarray | None) -> str:
    """The funnel's last step: which exact design was chosen, among which, and whether it is robust."""
    among = ""
    if dec.n_designs is not None and dec.n_verified is not None and dec.n_designs > dec.n_verified:
        among = (f" among {dec.n_designs:,} exact designs ({dec.n_verified:,} verified, "
                 f"{dec.n_designs - dec.n_verified:,} of the infill rounds; {dec.n_designs_feasible:,} meet every "
                 "constraint)")
    what = dec.source(dec.chosen_row)
    if dec.from_infill:
        what += ", not checked for robustness (robustness is computed on the search front)"
    elif robust is not None and dec.chosen_row < len(robust):
        what += ", robust" if robust[dec.chosen_row] else ", not robust at the robustness level"
    text = f"1 ({dec.pick}){among}: {what}" + (f"; {dec.summary}" if dec.summary else "")
    if dec.chosen_at_bounds:
        text += "; at an end of its range: " + ", ".join(f"{n} ({e})" for n, e in dec.chosen_at_bounds.items())
    return text


def export_results(study: "Study", fmt: str, output: str | Path | None = None) -> Path:
    """Write *study*'s results table as ``results.csv`` or ``results.parquet``; returns the path."""
    if fmt not in ("csv", "parquet"):
        raise ConfigError(f"--format: {fmt!r} is not one of csv, parquet")
    out = Path(output) if output else study.folder / f"results.{fmt}"
    frame = study.dataframe()
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "csv":
        frame.to_csv(out, index=False)
    else:
        frame.to_parquet(out, index=False)
    return out
