"""Comparing layouts (or any studies) by their verified Pareto fronts (seed Fig. 8).

Each study contributes its *verified* designs (stage ``verify``: exact-model
values) that meet every constraint of that study; they are projected onto two
common indexes (by default noise, Mean(Spl), against engine bounce, Peak(Zp))
and filtered to their own non-dominated set. The metrics:

- hypervolume of each front at a common reference point (the worst value of
  every axis over the fronts and the reference designs, pushed out by 5 % of
  the range), larger is better;
- exclusive hypervolume: the part of the union's hypervolume that only this
  study's front covers (what would be lost without it);
- the share of each front dominated by each other front;
- where each study wins: the stretches of the x axis over which its points
  make up the union's front.

Both axes are compared in the sense the study minimises (a ``max`` objective
is negated, a target uses its deviation); the figure shows the raw values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError, suggest
from .objectives import Objective
from .objectives import feasible as meets_constraints
from .records import VerifyRecord
from .pareto import hypervolume, nondominated

__all__ = ["StudyFront", "LayoutComparison", "verified_front", "compare_fronts", "compare_studies",
           "plot_comparison", "DEFAULT_AXES"]

#: Default axes of ``chassisopt compare``: engine bounce (x) and noise (y), as in the seed's Fig. 8.
DEFAULT_AXES = ("uneven_road.feet_transmissibility_peak", "run_up.spl_mean")


@dataclass(frozen=True)
class StudyFront:
    """One study's verified designs on two axes.

    Attributes
    ----------
    name : str
        The study's name.
    model : str
    axes : tuple of 2 str
        Index names of the x and y axes.
    units : tuple of 2 str
    values : ndarray of shape (n_verified, 2)
        Exact values of the verified designs that meet every constraint.
    oriented : ndarray of shape (n_verified, 2)
        The same, oriented so that smaller is better.
    front : ndarray of shape (n_verified,) of bool
        Non-dominated among ``oriented``.
    X : ndarray of shape (n_verified, n_vars)
        Their designs.
    reference : ndarray of shape (2,)
        Exact values of the study's reference design (NaN if it failed).
    reference_oriented : ndarray of shape (2,)
    n_verified : int
        Verified designs that succeeded (before the constraint filter).
    """

    name: str
    model: str
    axes: tuple[str, str]
    units: tuple[str, str]
    values: np.ndarray
    oriented: np.ndarray
    front: np.ndarray
    X: np.ndarray
    reference: np.ndarray
    reference_oriented: np.ndarray
    n_verified: int

    @property
    def front_values(self) -> np.ndarray:
        """ndarray of shape (n_front, 2): the front, sorted by x."""
        v = self.values[self.front]
        return v[np.argsort(v[:, 0], kind="stable")]


def _objective(study, name: str) -> Objective:
    for o in study.objectives():
        if o.name == name:
            return o
    senses = dict((f, i.sense) for f, i in study.model.indexes)
    return Objective(name, senses.get(name, "min") if senses.get(name) in ("min", "max") else "min")


def verified_front(study, axes: Sequence[str] = DEFAULT_AXES) -> StudyFront:
    """The verified, feasible designs of *study* on two indexes.

    Parameters
    ----------
    study : Study
        A study whose ``verify`` stage is finished.
    axes : sequence of 2 str
        Index names, ``condition.index``.

    Raises
    ------
    ConfigError
        An axis is not an index of the study's model, or the study is not verified.
    """
    axes = tuple(axes)
    if len(axes) != 2:
        raise ConfigError(f"compare: two axes are needed, got {list(axes)}")
    names = study.model.index_names
    for a in axes:
        if a not in names:
            raise ConfigError(f"compare: {study.path}: {a!r} is not an index of model {study.model.name}"
                              f"{suggest(a, names)}")
    ver = study.record("verify")
    if not isinstance(ver, VerifyRecord) or not len(ver.X):
        raise ConfigError(f"compare: {study.path}: no verified designs yet: run `chassisopt run {study.path}`")
    X, ok = ver.X, ver.ok.astype(bool)
    roles, keys, Xs, Ys, status, _ = study.results("verify")
    # the store holds every index of the verified designs: take their exact values by design
    by_design = {np.asarray(x, dtype=float).tobytes(): (x, y, s) for x, y, s in zip(Xs, Ys, status)}
    rows = [by_design.get(np.asarray(x, dtype=float).tobytes()) for x in X]
    good = np.array([r is not None and r[2] == "ok" for r in rows], dtype=bool) & ok
    Y = np.array([r[1] for r, g in zip(rows, good) if g]).reshape(-1, len(names))
    Xg = X[good]
    feasible = meets_constraints(study.constraints(), Xg, Y, names, study.space.names)
    cols = [names.index(a) for a in axes]
    values = Y[feasible][:, cols]
    objectives = [_objective(study, a) for a in axes]
    oriented = np.column_stack([o.oriented(values[:, j]) for j, o in enumerate(objectives)]) if len(values) \
        else np.empty((0, 2))
    front = np.zeros(len(values), dtype=bool)
    if len(values):
        front[nondominated(oriented)] = True
    _, _, _, Y_ref, st_ref, _ = study.results("reference")
    ref = Y_ref[0, cols] if len(st_ref) and st_ref[0] == "ok" else np.full(2, np.nan)
    ref_oriented = np.array([o.oriented(np.array([r]))[0] for o, r in zip(objectives, ref)])
    units = dict((f, i.unit) for f, i in study.model.indexes)
    return StudyFront(study.spec.study.name, study.model.name, axes, (units[axes[0]], units[axes[1]]), values,
                      oriented, front, Xg[feasible], ref, ref_oriented, int(good.sum()))


@dataclass(frozen=True)
class LayoutComparison:
    """Verified fronts of several studies on common axes, and who wins where.

    Attributes
    ----------
    fronts : tuple of StudyFront
    reference_point : ndarray of shape (2,)
        Common hypervolume reference point (oriented values).
    hypervolume : ndarray of shape (n_studies,)
        In the product of the two axes' units.
    exclusive_hypervolume : ndarray of shape (n_studies,)
        Union hypervolume minus the union without this study.
    dominated_share : ndarray of shape (n_studies, n_studies)
        ``[a, b]``: share of front a's points dominated by a point of front b
        (the diagonal is 0).
    wins : list of (float, float, str)
        ``(x_from, x_to, study)``: stretches of the x axis (raw values) where
        that study's points make up the union front.
    """

    fronts: tuple[StudyFront, ...]
    reference_point: np.ndarray
    hypervolume: np.ndarray
    exclusive_hypervolume: np.ndarray
    dominated_share: np.ndarray
    wins: list

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fronts)

    def to_text(self) -> str:
        f0 = self.fronts[0]
        lines = [f"Layout comparison on {f0.axes[0]} [{f0.units[0]}] (x) and {f0.axes[1]} [{f0.units[1]}] (y); "
                 f"hypervolume reference point ({self.reference_point[0]:.4g}, {self.reference_point[1]:.4g})"]
        width = max(len(n) for n in self.names) + 2
        lines.append(f"{'study':<{width}s}{'model':<26s}{'verified':>9s}{'feasible':>9s}{'front':>7s}"
                     f"{'hypervolume':>13s}{'exclusive':>11s}   reference (x, y)")
        for k, f in enumerate(self.fronts):
            lines.append(f"{f.name:<{width}s}{f.model:<26s}{f.n_verified:>9d}{len(f.values):>9d}"
                         f"{int(f.front.sum()):>7d}{self.hypervolume[k]:>13.4g}{self.exclusive_hypervolume[k]:>11.4g}"
                         f"   ({f.reference[0]:.4g}, {f.reference[1]:.4g})")
        for a, fa in enumerate(self.fronts):
            for b, fb in enumerate(self.fronts):
                if a != b:
                    lines.append(f"{100 * self.dominated_share[a, b]:5.1f} % of the {fa.name} front is dominated "
                                 f"by the {fb.name} front")
        for lo, hi, name in self.wins:
            lines.append(f"best front for {f0.axes[0]} in [{lo:.4g}, {hi:.4g}]: {name}")
        return "\n".join(lines)


def _dominated_by(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Rows of A dominated by some row of B (<= everywhere, < somewhere)."""
    if len(A) == 0 or len(B) == 0:
        return np.zeros(len(A), dtype=bool)
    le = (B[None, :, :] <= A[:, None, :]).all(axis=2)
    lt = (B[None, :, :] < A[:, None, :]).any(axis=2)
    return (le & lt).any(axis=1)


def compare_fronts(fronts: Sequence[StudyFront], *, reference_point: Sequence[float] | None = None
                   ) -> LayoutComparison:
    """Hypervolumes, mutual dominance and winning stretches of several verified fronts.

    Parameters
    ----------
    fronts : sequence of StudyFront
        On the same axes.
    reference_point : sequence of 2 float, optional
        Oriented values; default: the worst over the fronts and the reference
        designs, plus 5 % of the range on each axis.
    """
    fronts = tuple(fronts)
    if len(fronts) < 2:
        raise ConfigError(f"compare: at least two studies are needed, got {len(fronts)}")
    axes = fronts[0].axes
    for f in fronts[1:]:
        if f.axes != axes:
            raise ConfigError(f"compare: study {f.name} is on axes {f.axes}, not {axes}")
    for f in fronts:
        if not f.front.any():
            raise ConfigError(f"compare: study {f.name} has no verified design that meets its constraints")
    P = [f.oriented[f.front] for f in fronts]
    every = np.concatenate(P + [f.reference_oriented[None] for f in fronts
                                if np.isfinite(f.reference_oriented).all()])
    if reference_point is None:
        lo, hi = every.min(axis=0), every.max(axis=0)
        r = hi + 0.05 * np.where(hi > lo, hi - lo, np.maximum(np.abs(hi), 1.0))
    else:
        r = np.asarray(reference_point, dtype=float)
        if r.shape != (2,) or not np.isfinite(r).all():
            raise ConfigError(f"compare: the reference point must be two finite numbers, got {reference_point!r}")
    hv = np.array([hypervolume(p, r) for p in P])
    union = np.concatenate(P)
    hv_all = hypervolume(union, r)
    excl = np.array([hv_all - hypervolume(np.concatenate([p for j, p in enumerate(P) if j != k]), r)
                     for k in range(len(P))])
    share = np.zeros((len(P), len(P)))
    for a in range(len(P)):
        for b in range(len(P)):
            if a != b:
                share[a, b] = float(_dominated_by(P[a], P[b]).mean())
    # who makes up the union front, along x
    owner = np.concatenate([np.full(len(p), k) for k, p in enumerate(P)])
    raw = np.concatenate([f.values[f.front] for f in fronts])
    keep = nondominated(union)
    order = np.argsort(raw[keep, 0], kind="stable")
    xs, who = raw[keep, 0][order], owner[keep][order]
    wins = []
    start = 0
    for i in range(1, len(xs) + 1):
        if i == len(xs) or who[i] != who[start]:
            wins.append((float(xs[start]), float(xs[i - 1]), fronts[int(who[start])].name))
            start = i
    return LayoutComparison(fronts, r, hv, excl, share, wins)


def compare_studies(paths: Sequence[str | Path], *, axes: Sequence[str] | None = None,
                    reference_point: Sequence[float] | None = None) -> LayoutComparison:
    """Open verified studies and compare their fronts (see :func:`compare_fronts`)."""
    from .study import Study

    studies = [Study.open(p, execute=False) for p in paths]
    if axes is None:
        missing = [a for a in DEFAULT_AXES if a not in studies[0].model.index_names]
        if missing:
            raise ConfigError(f"compare: model {studies[0].model.name} has no index {missing[0]!r}; "
                              "name the axes with --x and --y")
        axes = DEFAULT_AXES
    return compare_fronts([verified_front(s, axes) for s in studies], reference_point=reference_point)


def plot_comparison(comparison: LayoutComparison, *, title: str | None = None):
    """The verified fronts on common axes, with the reference designs marked (seed Fig. 8).

    Returns
    -------
    matplotlib.figure.Figure
        Save it with ``fig.savefig("comparison.png")`` or ``.pdf``.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    markers = "osD^vP"
    for k, f in enumerate(comparison.fronts):
        color = f"C{k}"
        ax.scatter(f.values[~f.front, 0], f.values[~f.front, 1], s=10, color=color, alpha=0.25,
                   label=f"{f.name}: verified, feasible")
        fv = f.front_values
        ax.plot(fv[:, 0], fv[:, 1], marker=markers[k % len(markers)], ms=4, lw=1.2, color=color,
                drawstyle="steps-post", label=f"{f.name}: verified front (HV {comparison.hypervolume[k]:.3g})")
        if np.isfinite(f.reference).all():
            ax.scatter([f.reference[0]], [f.reference[1]], marker="*", s=180, color=color, edgecolor="black",
                       zorder=5, label=f"{f.name}: reference design")
    f0 = comparison.fronts[0]
    ax.set_xlabel(f"{f0.axes[0]} [{f0.units[0]}]")
    ax.set_ylabel(f"{f0.axes[1]} [{f0.units[1]}]")
    ax.set_title(title or "Verified Pareto fronts: " + " vs ".join(comparison.names))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig
