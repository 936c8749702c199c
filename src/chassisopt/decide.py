"""Decision: improvements over the reference vehicle and the choice of a design (seed Tab. 10).

The improvement of a design on an index is ``Δ% = 100·(y − y_ref)/|y_ref|``;
for an index to minimise a negative Δ% is an improvement (the seed's Tab. 10
convention). Goal-programming indexes (a target value) are reported separately
as the variation from the target, ``100·(y − target)/|target|``, as the seed does
for the J-turn.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, suggest
from .objectives import Constraint, Objective, feasible, orient
from .pareto import compromise, k_optimality, knee_point, nondominated
from .records import DecisionRecord, decision_labels

__all__ = ["ImprovementTable", "improvement_table", "improvements", "choose_design", "decide", "PICKS"]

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


@dataclass(frozen=True)
class ImprovementTable:
    """One design against the reference, per index.

    Attributes
    ----------
    names : tuple of str
        Objective index names (``condition.index``).
    reference, design : ndarray of shape (n,)
        Values of the reference and the chosen design.
    delta : ndarray of shape (n,)
        Δ% against the reference (minimised indexes: negative is better); for
        goal-programming indexes, the variation from the target.
    kind : tuple of str
        ``"min"``, ``"max"`` or ``"target"`` per row.
    units : tuple of str
    average_improvement : float
        Mean improvement (in %, positive = better) over the non-target rows.
    label : str
    """

    names: tuple[str, ...]
    reference: np.ndarray
    design: np.ndarray
    delta: np.ndarray
    kind: tuple[str, ...]
    units: tuple[str, ...]
    average_improvement: float
    label: str = "chosen design"

    def target_variation(self) -> np.ndarray:
        """|Δ%| of the goal-programming rows from their targets (finite values only)."""
        v = np.abs(self.delta[[k == "target" for k in self.kind]])
        return v[np.isfinite(v)]

    def summary(self) -> str:
        """One phrase for a caption: the average improvement, or the targets' mean variation."""
        if any(k != "target" for k in self.kind):
            return f"average improvement {self.average_improvement:.2f} %"
        v = self.target_variation()
        return (f"goal-programming targets only: mean |variation| {v.mean():.2f} %" if v.size
                else "no index to compare")

    def to_text(self) -> str:
        lines = [f"Improvement of the {self.label} with respect to the reference (Δ%; negative is better "
                 "for indexes to minimise)",
                 f"{'condition':<14s} {'index':<28s} {'unit':<8s} {'reference':>11s} {'design':>11s} {'Δ%':>8s}"]
        goal_rows = []
        for n, r, d, dl, k, u in zip(self.names, self.reference, self.design, self.delta, self.kind, self.units):
            cond, _, idx = n.rpartition(".")
            row = f"{cond:<14s} {idx:<28s} {u:<8s} {r:>11.4g} {d:>11.4g} {dl:>+7.1f}%"
            (goal_rows if k == "target" else lines).append(row)
        judged = sum(k != "target" for k in self.kind)
        if judged:
            lines.append(f"average improvement over {judged} indexes: {self.average_improvement:.1f} %")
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
    return ImprovementTable(
        tuple(o.name for o in objectives), np.array(ref_vals), np.array(design_vals), np.array(delta),
        tuple(o.sense for o in objectives), tuple(units.get(o.name, "") for o in objectives),
        float(finite.mean()) if finite.size else float("nan"), label)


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
           where: str = "decide") -> DecisionRecord:
    """The ``decide`` stage: the design to pick among the verified ones, and how it compares.

    The pick is made among the verified designs that meet every constraint on their
    exact values and are non-dominated among themselves (an infeasible design must not
    hide a feasible one). Besides the pick, the record names the design of the other
    aggregate pick (``balanced`` when the pick is ``mean`` or any other rule, ``mean``
    when it is ``balanced``), ranks the candidates by k-optimality (a design stays
    non-dominated when any k objectives are dropped) and names the knee of their front.

    Parameters
    ----------
    X : ndarray of shape (n, n_vars)
        The verified designs.
    Y : ndarray of shape (n, len(names))
        Their exact values.
    ok : ndarray of shape (n,), bool
    y_ref : ndarray of shape (len(names),)
        The reference design's exact values.
    names, variables : sequence of str
        Columns of *Y* and of *X*.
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
    rows = rows[nondominated(orient(Y[rows], names, objectives), keep_duplicates=True)]
    F = orient(Y[rows], names, objectives)
    i = rows[choose_design(Y[rows], F, y_ref, names, objectives, pick=pick, index=index, weights=weights,
                           reference=reference)]
    other = "mean" if pick == "balanced" else "balanced"
    j = rows[choose_design(Y[rows], F, y_ref, names, objectives, pick=other)]
    kopt = k_optimality(F)
    knee = int(rows[knee_point(F)]) if len(rows) > 1 else int(rows[0])
    units = units or {}
    chosen_label, second_label = decision_labels(pick)
    chosen = improvement_table(Y[i], y_ref, names, objectives, units, label=chosen_label)
    second = improvement_table(Y[j], y_ref, names, objectives, units, label=second_label)
    return DecisionRecord(
        chosen_row=int(i), balanced_row=int(j), pick=pick,
        x_chosen=dict(zip(variables, map(float, X[i]))), x_balanced=dict(zip(variables, map(float, X[j]))),
        average_improvement=chosen.average_improvement, balanced_average_improvement=second.average_improvement,
        delta=dict(zip(chosen.names, map(float, chosen.delta))), table=chosen.to_text(),
        balanced_table=second.to_text(), k_optimality={str(int(r)): int(k) for r, k in zip(rows, kopt)},
        max_k_optimality=int(kopt.max()), knee_row=knee, chosen_k_optimality=int(kopt[list(rows).index(i)]))
