"""The search stage's ``optimise`` method: the Sobol candidates' front, improved by optimisation.

:func:`optimise_front` starts NSGA-III (:func:`chassisopt.optimise.optimise`) from the front
of the Sobol candidates (:func:`chassisopt.search.search`), refines the designs nearest the
front's ideal point by the achievement function within the variables' bounds
(:func:`chassisopt.optimise.refine`: where an aggregate pick lands), and keeps the
non-dominated set of all three. Candidates keep their ids in the Sobol sequence; designs
the optimiser found are numbered from ``n_candidates`` on.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .objectives import Constraint, Objective
from .optimise import achievement, optimise, refine
from .pareto import nondominated
from .search import SearchResult
from .space import DesignSpace
from .threads import one_blas_thread

__all__ = ["OptimisedFront", "optimise_front"]


@dataclass(frozen=True)
class OptimisedFront:
    """The merged front of :func:`optimise_front`.

    Attributes
    ----------
    X, Y, F : ndarray
        Designs, predicted indexes and oriented objectives of the front, one row per design.
    ids : ndarray of shape (n,)
        Position in the Sobol candidate sequence, or ``n_candidates + k`` for the k-th design
        the optimiser found.
    n_optimised : int
        Front designs found by the optimiser (not among the candidates).
    refined : list of int
        Rows of the front that the refinement toward the ideal point produced.
    n_predictions : int
        Surrogate predictions the optimisation made (beyond the candidates').
    seconds : float
    """

    X: np.ndarray
    Y: np.ndarray
    F: np.ndarray
    ids: np.ndarray
    n_optimised: int
    refined: list[int]
    n_predictions: int
    seconds: float


def optimise_front(predict: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
                   objectives: Sequence[Objective], constraints: Sequence[Constraint], candidates: SearchResult, *,
                   n_generations: int = 200, pop_size: int | None = None, n_refine: int = 8,
                   rng: int | np.random.Generator | None = None) -> OptimisedFront:
    """NSGA-III from the candidates' front, the refinement of its designs nearest the ideal point, merged.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y`` on the surrogates, shapes ``(m, n_vars) -> (m, len(index_names))``.
    candidates : SearchResult
        The Sobol candidates' constrained front (:func:`chassisopt.search.search`): the seeds.
    n_generations, pop_size : int
        Of the NSGA-III run.
    n_refine : int
        Front designs refined toward the ideal point (0: none).
    rng : None, int or Generator, keyword-only
    """
    with one_blas_thread():  # populations of tens to hundreds of designs
        return _optimise_front(predict, space, index_names, objectives, constraints, candidates,
                               n_generations=n_generations, pop_size=pop_size, n_refine=n_refine, rng=rng)


def _optimise_front(predict, space, index_names, objectives, constraints, candidates, *, n_generations, pop_size,
                    n_refine, rng) -> OptimisedFront:
    start = time.perf_counter()
    gen = np.random.default_rng(rng)
    opt = optimise(predict, space, index_names, objectives, constraints, seeds=candidates.X, pop_size=pop_size,
                   n_generations=n_generations, rng=int(gen.integers(0, 2**31 - 1)))
    n_predictions = opt.n_candidates
    X = np.vstack([candidates.X, opt.X])
    Y = np.vstack([candidates.Y, opt.Y])
    F = np.vstack([candidates.F, opt.F])
    ids = np.concatenate([candidates.ids.astype(np.int64),
                          candidates.n_candidates + np.arange(len(opt.X), dtype=np.int64)])
    source = np.concatenate([np.zeros(len(candidates.X), np.int8), np.ones(len(opt.X), np.int8)])
    if n_refine > 0 and len(X):
        keep = np.flatnonzero(nondominated(F))
        lo, hi = F[keep].min(axis=0), F[keep].max(axis=0)
        scale = np.where(hi > lo, hi - lo, 1.0)
        rows = keep[np.argsort(achievement(F[keep], lo, scale), kind="stable")[:n_refine]]
        r = refine(predict, space, index_names, objectives, constraints, X0=X[rows], reference=lo, scale=scale)
        n_predictions += r.n_predictions
        good = r.feasible
        X = np.vstack([X, r.X[good]])
        Y = np.vstack([Y, r.Y[good]])
        F = np.vstack([F, r.F[good]])
        ids = np.concatenate([ids, ids.max(initial=candidates.n_candidates - 1) + 1
                              + np.arange(int(good.sum()), dtype=np.int64)])
        source = np.concatenate([source, np.full(int(good.sum()), 2, np.int8)])
    keep = nondominated(F)
    return OptimisedFront(X=X[keep], Y=Y[keep], F=F[keep], ids=ids[keep], n_optimised=int((source[keep] > 0).sum()),
                          refined=[int(i) for i in np.flatnonzero(source[keep] == 2)], n_predictions=n_predictions,
                          seconds=time.perf_counter() - start)
