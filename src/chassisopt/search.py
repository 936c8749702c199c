"""The Pareto search on the surrogates (seed §6.2).

10^5–10^7 Sobol candidates are generated chunk by chunk, evaluated on a
vectorised predictor (the chosen surrogates), filtered by the constraints on
indexes and on design variables, oriented into objectives to minimise, and fed
to a streaming non-dominated filter: each chunk keeps only its own front, and the
chunk fronts are merged whenever they pile up. Memory holds one chunk and the
fronts, never the candidate set.
"""

from __future__ import annotations

import copy
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from .errors import ConfigError, suggest
from .objectives import Constraint, Objective, orient
from .pareto import nondominated
from .space import DesignSpace

__all__ = ["SearchResult", "InfeasibleError", "search", "candidates", "Infeasibility", "CLOUD"]

#: candidates kept, evenly spaced in the sequence, as the search's uniform sample ("cloud")
CLOUD = 20_000


@dataclass(frozen=True)
class Infeasibility:
    """Why no candidate met every constraint.

    Attributes
    ----------
    names : tuple of str
        The constraints.
    violated_fraction : ndarray of shape (n_constraints,)
        Share of the candidates that violate each constraint.
    relax_alone : ndarray of shape (n_constraints,)
        How much each constraint would have to relax (in its index's unit) for one
        candidate that meets all the others to meet it; inf where no candidate
        meets all the others.
    closest_violation : ndarray of shape (n_constraints,)
        Violation of each constraint by the candidate closest to feasibility
        (smallest largest violation relative to each constraint's spread):
        relaxing every constraint by these amounts together admits it.
    units : tuple of str
        Unit of each constraint's index or variable (for the message); may be empty.
    n_candidates : int
        Candidates searched (0: unknown).
    """

    names: tuple[str, ...]
    violated_fraction: np.ndarray
    relax_alone: np.ndarray
    closest_violation: np.ndarray
    units: tuple[str, ...] = ()
    n_candidates: int = 0
    #: constraints listed one by one in the message; the rest are counted
    max_listed: int = 12

    def _amount(self, j: int, value: float) -> str:
        unit = self.units[j] if j < len(self.units) and self.units[j] not in ("", "-") else ""
        return f"{value:.4g}" + (f" {unit}" if unit else "")

    def message(self) -> str:
        """Which constraints bind, by how much, and how much each would need to relax."""
        binding = np.flatnonzero(self.closest_violation > 0)
        binding = binding[np.argsort(-self.violated_fraction[binding], kind="stable")]
        others = np.flatnonzero((self.closest_violation <= 0) & (self.violated_fraction > 0))
        others = others[np.argsort(-self.violated_fraction[others], kind="stable")]
        of = f" of the {self.n_candidates:,}" if self.n_candidates else ""
        head = f"no candidate{of} meets every constraint"
        if binding.size:
            head += (f"; the closest candidate misses {binding.size}: "
                     + ", ".join(f"{self.names[j]} by {self._amount(j, self.closest_violation[j])}" for j in binding)
                     + (" (relaxing these together by those amounts admits it)"))
        parts = []
        for j in np.concatenate([binding, others])[: self.max_listed]:
            relax = self.relax_alone[j]
            how = f"relax by {self._amount(j, relax)} to admit a candidate" if np.isfinite(relax) else \
                "relaxing it alone is not enough"
            share = f"{self.names[j]} violated by {100 * self.violated_fraction[j]:.1f} % of the candidates"
            if self.closest_violation[j] > 0:
                parts.append(f"{share} ({how}; the closest candidate misses it by "
                             f"{self._amount(j, self.closest_violation[j])})")
            else:
                parts.append(f"{share} (not binding: the closest candidate meets it)")
        rest = binding.size + others.size - self.max_listed
        if rest > 0:
            parts.append(f"{rest} more constraints violated by fewer candidates")
        return head + ". Per constraint: " + "; ".join(parts)


class InfeasibleError(ConfigError):
    """The constraints admit no candidate; :attr:`infeasibility` says which bind and by how much."""

    def __init__(self, infeasibility: Infeasibility) -> None:
        self.infeasibility = infeasibility
        super().__init__(infeasibility.message())


@dataclass(frozen=True)
class SearchResult:
    """The surrogate Pareto set.

    Attributes
    ----------
    X : ndarray of shape (n_front, n_vars)
        Pareto-optimal candidate designs.
    Y : ndarray of shape (n_front, n_indexes)
        Their predicted indexes.
    F : ndarray of shape (n_front, n_objectives)
        Their oriented objectives (smaller is better).
    ids : ndarray of shape (n_front,)
        Their positions in the candidate sequence.
    n_candidates, n_feasible : int
    objective_names : tuple of str
    cloud_X, cloud_Y : ndarray
        A uniform sample of the evaluated candidates (for figures).
    seconds : float
    """

    X: np.ndarray
    Y: np.ndarray
    F: np.ndarray
    ids: np.ndarray
    n_candidates: int
    n_feasible: int
    objective_names: tuple[str, ...]
    cloud_X: np.ndarray = field(repr=False)
    cloud_Y: np.ndarray = field(repr=False)
    seconds: float = 0.0


def candidates(space: DesignSpace, n: int, chunk: int, rng: int | np.random.Generator | None):
    """The search's Sobol candidates, chunk by chunk: yields ``(first id, X of shape (m, n_vars))``.

    :func:`search` draws exactly these for the same *n*, *chunk* and *rng* (the search
    record keeps its ``candidate_seed`` and ``chunk``), so a reader can draw them again.
    """
    engine = qmc.Sobol(len(space), scramble=True, rng=np.random.default_rng(rng))
    done = 0
    while done < n:
        m = min(chunk, n - done)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            U = engine.random(m)
        yield done, space.from_unit(U)
        done += m


def _consolidate(parts):
    """One non-dominated filter over the chunk fronts, in stream order (so ties keep the first copy)."""
    F = np.concatenate([p[0] for p in parts])
    keep = nondominated(F)
    return (F[keep], *(np.concatenate([p[i] for p in parts])[keep] for i in (1, 2, 3)))


def _checked(Y: np.ndarray, X: np.ndarray, index_names: Sequence[str]) -> np.ndarray:
    Y = np.asarray(Y, dtype=float)
    if Y.shape != (X.shape[0], len(index_names)):
        raise ConfigError(f"search: predictor returned shape {Y.shape}, expected ({X.shape[0]}, "
                          f"{len(index_names)})")
    return Y


class _Staged:
    """A chunk's indexes predicted group by group, each candidate only while it meets every constraint so far."""

    def __init__(self, predict, n_indexes: int, stages, constraints, columns) -> None:
        self.predict, self.n_indexes = predict, n_indexes
        groups = [[int(c) for c in group] for group in stages]
        listed = [c for group in groups for c in group]
        if len(set(listed)) != len(listed) or any(not 0 <= c < n_indexes for c in listed):
            raise ConfigError(f"search.stages: must name each of the {n_indexes} index columns at most once, "
                              f"got {groups!r}")
        rest = [c for c in range(n_indexes) if c not in set(listed)]
        on_index = {col for kind, col in columns if kind == "index"}
        # groups that a constraint reads first, in the given order; the others once, for the survivors
        self.groups = [g for g in groups if on_index & set(g)] + \
            [[c for g in groups if not on_index & set(g) for c in g] + rest]
        self.groups = [g for g in self.groups if g]
        self.checks = [[(c, col) for c, (kind, col) in zip(constraints, columns) if kind == "index" and col in g]
                       for g in self.groups]
        self.on_variables = [(c, col) for c, (kind, col) in zip(constraints, columns) if kind == "variable"]

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = X.shape[0]
        Y = np.full((m, self.n_indexes), np.nan)
        alive = np.ones(m, dtype=bool)
        for c, col in self.on_variables:
            alive &= c.violation(X[:, col]) <= 0
        for group, checks in zip(self.groups, self.checks):
            rows = np.flatnonzero(alive)
            if not rows.size:
                break
            part = np.asarray(self.predict(X[rows], outputs=group), dtype=float)
            if part.shape != (rows.size, len(group)):
                raise ConfigError(f"search: predictor returned shape {part.shape} for outputs {group}, "
                                  f"expected ({rows.size}, {len(group)})")
            Y[np.ix_(rows, group)] = part
            keep = np.isfinite(part).all(axis=1)
            for c, col in checks:
                keep &= c.violation(Y[rows, col]) <= 0
            alive[rows] = keep
        return Y, alive


def search(predict: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
           objectives: Sequence[Objective], constraints: Sequence[Constraint] = (), *,
           n: int = 1_000_000, chunk: int = 65_536, cloud: int = CLOUD,
           rng: int | np.random.Generator | None = None, units: dict[str, str] | None = None,
           stages: Sequence[Sequence[int]] | None = None,
           on_chunk: Callable[[int], None] | None = None) -> SearchResult:
    """Search *n* Sobol candidates for the constrained Pareto set on a predictor.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y`` with ``X`` of shape (m, n_vars) and ``Y`` of shape
        (m, n_indexes), columns named by *index_names*.
    space : DesignSpace
    objectives : sequence of Objective
        What to minimise (after orientation).
    constraints : sequence of Constraint
        On index names or on design-variable names.
    n : int
        Number of candidates (10^5–10^7).
    chunk : int
        Candidates per chunk; memory is about ``chunk × (n_vars + n_indexes) × 8`` bytes
        plus the archive.
    cloud : int
        Size of the uniform sample of candidates kept for figures.
    rng : None, int or Generator, keyword-only
    units : dict of str to str, optional, keyword-only
        Unit of each index or variable, for the infeasibility message.
    stages : sequence of sequences of int, optional, keyword-only
        Groups of index columns that ``predict(X, outputs=columns)`` computes apart,
        cheapest first (:meth:`~chassisopt.surrogates.SurrogateSet.output_stages`). The
        search then predicts a chunk's candidates group by group, drops a candidate as
        soon as it misses a constraint, and predicts the indexes that only objectives use
        for the survivors alone: the same feasible candidates and front (their values equal
        to rounding: a kriging prediction depends in its last digits on the rows predicted
        with it), for a fraction of the predictions when the constraints cut hard. Without
        it every index of every candidate is predicted.
    on_chunk : callable, optional, keyword-only
        Called with the number of candidates of each chunk once it is searched (progress).

    Raises
    ------
    InfeasibleError
        No candidate meets every constraint; the message says which bind and by how much.
    """
    start = time.perf_counter()
    index_names = tuple(index_names)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"search.n: must be a positive integer, got {n!r}")
    if chunk < 1:
        raise ConfigError(f"search.chunk: must be a positive integer, got {chunk!r}")
    columns = []
    for c in constraints:
        if c.name in index_names:
            columns.append(("index", index_names.index(c.name)))
        elif c.name in space.names:
            columns.append(("variable", space.index(c.name)))
        else:
            raise ConfigError(f"constraints: {c.name!r} is neither an index nor a design variable"
                              f"{suggest(c.name, index_names + space.names)}")
    first_rng = copy.deepcopy(rng)  # the full pass behind an infeasibility message draws the same candidates
    rng = np.random.default_rng(rng)
    # chunk fronts are merged only when they pile up: with many objectives most feasible
    # candidates are Pareto-optimal, and one large filter is far cheaper than one per chunk
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    held = 0
    consolidate_at = 4 * chunk
    n_feasible = 0
    n_con = len(constraints)
    violated = np.zeros(n_con)
    relax_alone = np.full(n_con, np.inf)
    closest = (np.inf, np.zeros(n_con))
    scale = np.ones(n_con)
    cloud_every = max(1, n // max(cloud, 1))
    cloud_X, cloud_Y = [], []
    staged = None if stages is None else _Staged(predict, len(index_names), stages, constraints, columns)
    for offset, X in candidates(space, n, chunk, rng):
        take = np.arange((-offset) % cloud_every, X.shape[0], cloud_every)
        if staged is not None:
            Y, ok = staged(X)
            cloud_X.append(X[take])
            cloud_Y.append(_checked(predict(X[take]), X[take], index_names))
        else:
            Y = _checked(predict(X), X, index_names)
            cloud_X.append(X[take])
            cloud_Y.append(Y[take])
            ok = np.isfinite(Y).all(axis=1)
        if n_con and staged is None:
            V = np.empty((X.shape[0], n_con))
            for j, (c, (kind, col)) in enumerate(zip(constraints, columns)):
                V[:, j] = c.violation(Y[:, col] if kind == "index" else X[:, col])
            meets = V <= 0
            violated += (~meets).sum(axis=0)
            all_ok = meets.all(axis=1)
            ok &= all_ok
            if offset == 0:
                spread = np.nanpercentile(np.where(np.isfinite(V), V, np.nan), 90, axis=0)
                scale = np.where(spread > 0, spread, 1.0)
            for j in range(n_con):
                others = np.delete(meets, j, axis=1).all(axis=1) if n_con > 1 else np.ones(len(X), bool)
                if others.any():
                    relax_alone[j] = min(relax_alone[j], float(V[others, j].min()))
            worst = np.max(V / scale, axis=1)
            i = int(np.argmin(worst))
            if worst[i] < closest[0]:
                closest = (float(worst[i]), V[i].copy())
        if on_chunk is not None:
            on_chunk(X.shape[0])
        n_feasible += int(ok.sum())
        if not ok.any():
            continue
        F = orient(Y[ok], index_names, objectives)
        # a design dominated inside its chunk is dominated overall: keep only the chunk's front
        keep = nondominated(F)
        parts.append((F[keep], X[ok][keep], Y[ok][keep], offset + np.flatnonzero(ok)[keep]))
        held += int(keep.sum())
        if held > consolidate_at:
            parts = [_consolidate(parts)]
            held = len(parts[0][0])
            consolidate_at = max(consolidate_at, 2 * held)
    if n_feasible == 0 and not n_con:
        raise ConfigError(f"search: the surrogates predicted no finite value for any of the {n:,} candidates")
    if n_feasible == 0 and staged is not None:
        # the staged pass skipped what the message needs (every constraint of every candidate)
        return search(predict, space, index_names, objectives, constraints, n=n, chunk=chunk, cloud=cloud,
                      rng=first_rng, units=units)
    if n_feasible == 0:
        units = units or {}
        raise InfeasibleError(Infeasibility(tuple(c.name for c in constraints), violated / n, relax_alone,
                                            closest[1], tuple(units.get(c.name, "") for c in constraints), n))
    F, front_X, front_Y, front_ids = _consolidate(parts)
    return SearchResult(
        X=front_X, Y=front_Y, F=F, ids=front_ids, n_candidates=n, n_feasible=n_feasible,
        objective_names=tuple(o.name for o in objectives),
        cloud_X=np.concatenate(cloud_X), cloud_Y=np.concatenate(cloud_Y),
        seconds=time.perf_counter() - start)
