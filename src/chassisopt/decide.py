"""Decision: improvements over the reference vehicle and the choice of a design (seed Tab. 10).

The improvement of a design on an index is ``Δ% = 100·(y − y_ref)/|y_ref|``;
for an index to minimise a negative Δ% is an improvement (the seed's Tab. 10
convention). Goal-programming indexes (a target value) are reported separately
as the variation from the target, ``100·(y − target)/|target|``, as the seed does
for the J-turn.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError, suggest
from .objectives import Constraint, Objective, feasible, orient
from .pareto import compromise, k_optimality, knee_point, nondominated
from .records import DecisionRecord, decision_labels

__all__ = ["AT_BOUND", "at_bounds", "ImprovementTable", "improvement_table", "complete_table", "improvements",
           "choose_design", "decide", "PICKS", "SIGN_CONVENTION"]

PICKS = ("mean", "balanced", "index", "weights", "reference")


def improvements(Y: np.ndarray, y_ref: np.ndarray, names: Sequence[str], objectives: Sequence[Objective]
                 ) -> np.ndarray:
    """Improvement in % per design and non-target objective (positive = better than the reference).

    Returns
    -------
    ndarray of shape (n_designs, n_objectives)
        NaN for target objectives (see :func:`improvement_table` for those).
    """
    cols = {n: j for j, n in enumerate(names)}
    out = np.full((Y.shape[0], len(objectives)), np.nan)
    for k, obj in enumerate(objectives):
        j = cols[obj.name]
        ref = y_ref[j]
        if obj.sense == "target" or not np.isfinite(ref) or ref == 0:
            continue
        delta = 100.0 * (Y[:, j] - ref) / abs(ref)
        out[:, k] = -delta if obj.sense == "min" else delta
    return out


#: the one sign convention of every improvement table, figure and export
SIGN_CONVENTION = ("Δ% = change against the reference (negative is better for an index to minimise, positive "
                   "for one to maximise); for a goal-programming target, the variation from the target")


@dataclass(frozen=True)
class ImprovementTable:
    """One design against the reference, per index (the seed's Tab. 10).

    Attributes
    ----------
    names : tuple of str
        Index names (``condition.index``).
    reference, design : ndarray of shape (n,)
        Values of the reference and of the design.
    delta : ndarray of shape (n,)
        Δ% against the reference (:data:`SIGN_CONVENTION`); for goal-programming
        indexes, the variation from the target.
    kind : tuple of str
        ``"min"``, ``"max"``, ``"target"``, ``"constraint"`` or ``"index"`` per row.
    units : tuple of str
    average_improvement : float
        Mean improvement in % over the rows to minimise or maximise, oriented so that
        positive is better (what the ``mean`` pick maximises); the text prints its
        negative, the mean oriented Δ%, in the table's own convention.
    label : str
    role : tuple of str
        What each row is: ``objective``, ``represented by NAME`` (dropped by the
        reduction), ``target``, ``constraint <= x``, ``index``. Empty for a table of
        objectives only.
    verdict : tuple of str
        ``better``, ``worse`` or ``same`` against the reference for an objective or a
        target; ``meets`` or ``misses`` for a constrained index; ``""`` otherwise.
    """

    names: tuple[str, ...]
    reference: np.ndarray
    design: np.ndarray
    delta: np.ndarray
    kind: tuple[str, ...]
    units: tuple[str, ...]
    average_improvement: float
    label: str = "chosen design"
    role: tuple[str, ...] = ()
    verdict: tuple[str, ...] = ()

    def target_variation(self) -> np.ndarray:
        """|Δ%| of the goal-programming rows from their targets (finite values only)."""
        v = np.abs(self.delta[[k == "target" for k in self.kind]])
        return v[np.isfinite(v)]

    def counts(self) -> tuple[int, int, int]:
        """``(better, worse, judged)``: rows better and worse than the reference, of those judged."""
        judged = [v for v in self.verdict if v in ("better", "worse", "same")]
        return judged.count("better"), judged.count("worse"), len(judged)

    def worst(self) -> tuple[str, float] | None:
        """The row worse than the reference by most (its name and Δ%), or None when none is worse."""
        worse = [(abs(d), n, d) for n, d, v in zip(self.names, self.delta, self.verdict) if v == "worse"]
        return (max(worse)[1], max(worse)[2]) if worse else None

    def misses(self) -> list[str]:
        """Constrained indexes the design misses."""
        return [n for n, v in zip(self.names, self.verdict) if v == "misses"]

    def summary(self) -> str:
        """One phrase for a caption: better/worse counts (computed), the mean oriented Δ%, misses."""
        if not any(k in ("min", "max") for k in self.kind):
            v = self.target_variation()
            return (f"goal-programming targets only: mean |variation| {v.mean():.2f} %" if v.size
                    else "no index to compare")
        parts = []
        better, worse, judged = self.counts()
        if judged:
            phrase = f"better than the reference in {better} of {judged} indexes"
            if worse:
                name, delta = self.worst()  # type: ignore[misc]
                phrase += f", worse in {worse} (worst {delta:+.2f} % in {name})"
            parts.append(phrase)
        parts.append(f"mean Δ% {-self.average_improvement:+.2f} % over the indexes to minimise or maximise "
                     "(negative is better)")
        if self.misses():
            parts.append(f"misses the constraint on {', '.join(self.misses())}")
        return "; ".join(parts)

    def to_rows(self) -> list[dict]:
        """One dict per row (``objective``, ``what``, ``unit``, ``kind``, ``reference``, ``design``,
        ``delta_pct``, ``verdict``): JSON data for the study's record."""
        role = self.role or tuple("target" if k == "target" else "objective" for k in self.kind)
        verdict = self.verdict or ("",) * len(self.names)
        return [{"objective": n, "what": w, "unit": u, "kind": k, "reference": float(r), "design": float(d),
                 "delta_pct": float(dl), "verdict": v}
                for n, w, u, k, r, d, dl, v in zip(self.names, role, self.units, self.kind, self.reference,
                                                   self.design, self.delta, verdict)]

    def to_text(self) -> str:
        role = self.role or tuple("target" if k == "target" else "objective" for k in self.kind)
        # the whole role: a cut one would print a constraint's threshold shortened
        wide = max([30, *(len(w) for w in role)])
        lines = [f"{self.label} against the reference: {SIGN_CONVENTION}",
                 f"{'condition':<16s} {'index':<26s} {'what':<{wide}s} {'unit':<8s} {'reference':>11s} "
                 f"{'design':>11s} {'Δ%':>8s}  verdict"]
        verdict = self.verdict or ("",) * len(self.names)
        goal_rows = []
        for n, r, d, dl, w, u, v, k in zip(self.names, self.reference, self.design, self.delta, role, self.units,
                                           verdict, self.kind):
            cond, _, idx = n.rpartition(".")
            mark = " <-" if v in ("worse", "misses") else ""
            # two decimals below 0.1 %, so that a small change never reads +0.0 % beside its verdict
            pct = f"{dl:+.1f}" if not np.isfinite(dl) or abs(dl) >= 0.095 else f"{dl:+.2f}"
            row = f"{cond:<16s} {idx:<26s} {w:<{wide}s} {u:<8s} {r:>11.4g} {d:>11.4g} {pct:>7s}%  {v}{mark}"
            (goal_rows if k == "target" else lines).append(row)
        if any(k in ("min", "max") for k in self.kind):
            lines.append(self.summary())
        else:
            lines.append("no index to minimise or maximise: every objective is a goal-programming target")
        if goal_rows:
            lines.append("Goal programming: variation with respect to the target")
            lines.extend(goal_rows)
            variation = self.target_variation()
            if variation.size:
                lines.append(f"mean |variation| over {variation.size} targets: {variation.mean():.1f} %, "
                             f"largest {variation.max():.1f} %")
        return "\n".join(lines)


def improvement_table(y: np.ndarray, y_ref: np.ndarray, names: Sequence[str], objectives: Sequence[Objective],
                      units: Mapping[str, str] | None = None, *, label: str = "chosen design") -> ImprovementTable:
    """The seed's Tab. 10 for one design (values of every index, in *names* order)."""
    cols = {n: j for j, n in enumerate(names)}
    units = units or {}
    imp = improvements(y[None, :], y_ref, names, objectives)[0]
    delta, ref_vals, design_vals = [], [], []
    for k, obj in enumerate(objectives):
        j = cols[obj.name]
        ref_vals.append(y_ref[j])
        design_vals.append(y[j])
        if obj.sense == "target":
            # relative to the target, or to the reference value for a target of zero
            scale = abs(obj.target) if obj.target else abs(y_ref[j])
            delta.append(100.0 * (y[j] - obj.target) / scale if scale else np.nan)
        else:
            delta.append(100.0 * (y[j] - y_ref[j]) / abs(y_ref[j]) if y_ref[j] else np.nan)
    finite = imp[np.isfinite(imp)]
    verdict = tuple(_verdict(o, y[cols[o.name]], y_ref[cols[o.name]]) for o in objectives)
    return ImprovementTable(
        tuple(o.name for o in objectives), np.array(ref_vals), np.array(design_vals), np.array(delta),
        tuple(o.sense for o in objectives), tuple(units.get(o.name, "") for o in objectives),
        float(finite.mean()) if finite.size else float("nan"), label, verdict=verdict)


#: share of a variable's range within which a design counts as at the range's end
AT_BOUND = 0.005


def at_bounds(x: Mapping[str, float], variables: Iterable[Any]) -> dict[str, str]:
    """The variables of design *x* within :data:`AT_BOUND` of an end of their range: name -> lower / upper.

    *variables* is an iterable of objects with ``name``, ``lower`` and ``upper`` (a
    :class:`~chassisopt.space.DesignSpace`).
    """
    out = {}
    for v in variables:
        span = v.upper - v.lower
        if v.name in x and span > 0:
            if x[v.name] - v.lower <= AT_BOUND * span:
                out[v.name] = "lower"
            elif v.upper - x[v.name] <= AT_BOUND * span:
                out[v.name] = "upper"
    return out


def _verdict(objective: Objective, y: float, y_ref: float) -> str:
    """better / worse / same than the reference on one objective (a target: closer to it or not)."""
    a, b = objective.oriented(np.array([y]))[0], objective.oriented(np.array([y_ref]))[0]
    if not (np.isfinite(a) and np.isfinite(b)):
        return ""
    scale = max(abs(y_ref), abs(objective.target or 0.0), 1e-300)
    if abs(a - b) <= 1e-9 * scale:
        return "same"
    return "better" if a < b else "worse"


def complete_table(y: np.ndarray, y_ref: np.ndarray, names: Sequence[str], objectives: Sequence[Objective],
                   represented_by: Mapping[str, str], constraints: Sequence[Constraint],
                   units: Mapping[str, str] | None = None, *, label: str = "chosen design") -> ImprovementTable:
    """The improvement table of one design over *every* index of the study, each row saying what it is.

    Every objective (those kept by the reduction and those it dropped, with the index
    that represents them), every constrained index (meets or misses its threshold on
    the design's value) and every other index of the model is a row, from exact
    values; the Δ% column follows :data:`SIGN_CONVENTION`. The mean improvement is
    taken over every objective to minimise or maximise, kept or dropped.

    Parameters
    ----------
    y, y_ref : ndarray of shape (len(names),)
        The design's and the reference's values of every index, in *names* order.
    objectives : sequence of Objective
        Every objective of the study (before the reduction).
    represented_by : mapping
        Dropped objective -> the kept one that represents it.
    """
    units = units or {}
    by_name = {o.name: o for o in objectives}
    limits = {c.name: c for c in constraints}
    rows = [n for n in names]
    delta, kind, role, verdict = [], [], [], []
    for j, n in enumerate(rows):
        o, c = by_name.get(n), limits.get(n)
        if o is not None and o.sense == "target":
            scale = abs(o.target) if o.target else abs(y_ref[j])
            delta.append(100.0 * (y[j] - o.target) / scale if scale else np.nan)
        else:
            delta.append(100.0 * (y[j] - y_ref[j]) / abs(y_ref[j]) if y_ref[j] else np.nan)
        what = []
        if o is not None:
            kind.append(o.sense)
            what.append("target" if o.sense == "target" else
                        f"represented by {represented_by[n]}" if n in represented_by else "objective")
            verdict.append(_verdict(o, y[j], y_ref[j]))
        else:
            kind.append("constraint" if c is not None else "index")
            what.append("index" if c is None else "")
            verdict.append("" if c is None else ("meets" if c.satisfied(np.array([y[j]]))[0] else "misses"))
        if c is not None:
            bound = " and ".join(f"{s} {v:g}" for s, v in ((">=", c.min), ("<=", c.max)) if v is not None)
            what.append(f"constraint {bound}")
            if o is not None and not c.satisfied(np.array([y[j]]))[0]:
                verdict[-1] = "misses"
        role.append("; ".join(w for w in what if w))
    imp = improvements(y[None, :], y_ref, rows, [by_name[n] for n in rows if n in by_name])[0]
    finite = imp[np.isfinite(imp)]
    return ImprovementTable(tuple(rows), np.asarray(y_ref, float), np.asarray(y, float), np.array(delta),
                            tuple(kind), tuple(units.get(n, "") for n in rows),
                            float(finite.mean()) if finite.size else float("nan"), label, tuple(role),
                            tuple(verdict))


def choose_design(Y: np.ndarray, F: np.ndarray, y_ref: np.ndarray, names: Sequence[str],
                  objectives: Sequence[Objective], *, pick: str = "mean", index: str | None = None,
                  weights: Mapping[str, float] | None = None, reference: Mapping[str, float] | None = None
                  ) -> int:
    """Row of the design an engineer would pick, by one of :data:`PICKS`.

    ``mean``: largest average improvement over the reference; ``balanced``: the
    largest worst-case improvement (no index left far behind); ``index``: best
    value of one objective; ``weights``: the compromise with weights per
    objective; ``reference``: closest to an aspiration point given per objective
    in its units (goal programming over the front).

    Parameters
    ----------
    Y : ndarray of shape (n, n_indexes)
    F : ndarray of shape (n, n_objectives)
        Oriented objectives of the same designs.
    """
    if Y.shape[0] == 0:
        raise ConfigError("decide: no design to choose from (no verified design succeeded)")
    obj_names = [o.name for o in objectives]
    imp = improvements(Y, y_ref, names, objectives)
    if pick in ("mean", "balanced"):
        with np.errstate(all="ignore"):
            score = np.nanmean(imp, axis=1) if pick == "mean" else np.nanmin(imp, axis=1)
        if not np.isfinite(score).any():
            return int(compromise(F))
        return int(np.nanargmax(score))
    if pick == "index":
        if index not in obj_names:
            raise ConfigError(f"decide.index: {index!r} is not an objective{suggest(str(index), obj_names)}")
        return int(np.nanargmin(F[:, obj_names.index(index)]))
    if pick == "weights":
        w = np.zeros(len(objectives))
        for n, v in (weights or {}).items():
            if n not in obj_names:
                raise ConfigError(f"decide.weights.{n}: not an objective{suggest(n, obj_names)}")
            w[obj_names.index(n)] = v
        return int(compromise(F, weights=w))
    if pick == "reference":
        r = F.min(axis=0).copy()
        for n, v in (reference or {}).items():
            if n not in obj_names:
                raise ConfigError(f"decide.reference.{n}: not an objective{suggest(n, obj_names)}")
            r[obj_names.index(n)] = objectives[obj_names.index(n)].oriented(np.array([v]))[0]
        return int(compromise(F, reference=r, metric="chebyshev"))
    raise ConfigError(f"decide.pick: {pick!r} is not one of {', '.join(PICKS)}")


def decide(X: np.ndarray, Y: np.ndarray, ok: np.ndarray, y_ref: np.ndarray, names: Sequence[str],
           variables: Sequence[str], objectives: Sequence[Objective], constraints: Sequence[Constraint] = (),
           units: Mapping[str, str] | None = None, *, pick: str = "mean", index: str | None = None,
           weights: Mapping[str, float] | None = None, reference: Mapping[str, float] | None = None,
           every: tuple[np.ndarray, np.ndarray, Sequence[str], Sequence[Objective], Mapping[str, str]] | None = None,
           where: str = "decide") -> DecisionRecord:
    """The ``decide`` stage: the design to pick among the verified ones, and how it compares.

    The pick is made among the verified designs that meet every constraint on their
    exact values and are non-dominated among themselves on the kept objectives (an
    infeasible design must not hide a feasible one), by the pick rule. With *every*, the
    aggregate rules (``mean``, ``balanced``) score every objective of the study, those the
    reduction dropped too, on their exact values, among the feasible designs non-dominated
    over all of them (a superset of the kept objectives' front): a representative ranks
    designs like the index it represents but does not carry its percentage, so a balanced
    pick scored on the kept objectives alone can leave its worst loss in a dropped index.
    The other rules (``index``, ``weights``, ``reference``) name kept objectives. Besides the pick,
    the record names the design of the other aggregate pick (``balanced`` when the
    pick is ``mean`` or any other rule, ``mean`` when it is ``balanced``), ranks the
    candidates by k-optimality (a design stays non-dominated when any k objectives are
    dropped) and names the knee of their front.

    Parameters
    ----------
    X : ndarray of shape (n, n_vars)
        The exact designs to choose from: in a study, the verified ones, then the infill
        rounds' (:func:`chassisopt.study.rounds.decision_designs`); the record's rows are rows of *X*.
    Y : ndarray of shape (n, len(names))
        Their exact values of the surrogate outputs.
    ok : ndarray of shape (n,), bool
    y_ref : ndarray of shape (len(names),)
        The reference design's exact values.
    names, variables : sequence of str
        Columns of *Y* and of *X*.
    every : tuple, optional
        ``(Y_all, y_ref_all, all_names, all_objectives, represented_by)``: the exact values
        of every index of the model for the verified designs and the reference, every
        objective before the reduction and whom each dropped one follows. With it, the
        tables of the two designs show every index (:func:`complete_table`).
    where : str
        Prefix of the error messages (the study file).

    Raises
    ------
    ConfigError
        Every verified design failed, or none meets every constraint on its exact values.
    """
    if not ok.any():
        raise ConfigError(f"{where}: every verified design failed in the exact model (see "
                          f"`chassisopt status {where}`); nothing to decide from")
    rows = np.flatnonzero(feasible(constraints, X, Y, names, variables, ok))
    if rows.size == 0:
        raise ConfigError(f"{where}: no verified design meets every constraint on its exact values; "
                          "relax the constraints or verify more designs (verify.max_designs)")
    feasible_rows = rows
    rows = feasible_rows[nondominated(orient(Y[feasible_rows], names, objectives), keep_duplicates=True)]
    F = orient(Y[rows], names, objectives)

    if every is not None:
        # the aggregate picks score every objective, kept or dropped (a dropped index has exact values
        # here), among the designs non-dominated over them all: a superset of the kept objectives' front
        Y_all, y_ref_all, all_names, all_objectives, _ = every
        among = feasible_rows[nondominated(orient(Y_all[feasible_rows], all_names, all_objectives),
                                           keep_duplicates=True)]
        F_among = orient(Y_all[among], all_names, all_objectives)

    def _choose(rule: str) -> int:
        if rule in ("mean", "balanced") and every is not None:
            return int(among[choose_design(Y_all[among], F_among, y_ref_all, all_names, all_objectives,
                                           pick=rule)])
        return int(rows[choose_design(Y[rows], F, y_ref, names, objectives, pick=rule, index=index,
                                      weights=weights, reference=reference)])

    i = _choose(pick)
    other = "mean" if pick == "balanced" else "balanced"
    j = _choose(other)
    kopt = k_optimality(F)
    knee = int(rows[knee_point(F)]) if len(rows) > 1 else int(rows[0])
    units = units or {}
    chosen_label, second_label = decision_labels(pick)
    kept = improvement_table(Y[i], y_ref, names, objectives, units, label=chosen_label)
    second_kept = improvement_table(Y[j], y_ref, names, objectives, units, label=second_label)
    if every is not None:
        Y_all, y_ref_all, all_names, all_objectives, represented_by = every
        chosen = complete_table(Y_all[i], y_ref_all, all_names, all_objectives, represented_by, constraints, units,
                                label=chosen_label)
        second = complete_table(Y_all[j], y_ref_all, all_names, all_objectives, represented_by, constraints, units,
                                label=second_label)
    else:
        chosen, second = kept, second_kept
    better, worse, judged = chosen.counts()
    worst = chosen.worst()
    return DecisionRecord(
        chosen_row=int(i), balanced_row=int(j), pick=pick,
        x_chosen=dict(zip(variables, map(float, X[i]))), x_balanced=dict(zip(variables, map(float, X[j]))),
        average_improvement=kept.average_improvement, balanced_average_improvement=second_kept.average_improvement,
        delta=dict(zip(chosen.names, map(float, chosen.delta))), table=chosen.to_text(),
        balanced_table=second.to_text(), k_optimality={str(int(r)): int(k) for r, k in zip(rows, kopt)},
        max_k_optimality=int(kopt.max()), knee_row=knee,
        chosen_k_optimality=int(kopt[list(rows).index(i)]) if i in rows else -1,
        better=better, worse=worse, judged=judged, worst_index=worst[0] if worst else None,
        worst_delta=float(worst[1]) if worst else None,
        regressions={n: float(d) for n, d, v in zip(chosen.names, chosen.delta, chosen.verdict) if v == "worse"},
        summary=chosen.summary(), all_average_improvement=chosen.average_improvement,
        rows=chosen.to_rows(), balanced_rows=second.to_rows(), balanced_summary=second.summary(),
        n_designs=len(X), n_designs_feasible=int(feasible_rows.size))
