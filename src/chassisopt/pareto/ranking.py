"""Ranking inside a front: k-optimality, the compromise design, the knee, crowding distance."""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..errors import ConfigError
from .filter import _finite_rows, _points


# ----------------------------------------------------------------------------- ranking in a front
def _ranks(A: np.ndarray) -> np.ndarray:
    """Per-objective dense ranks (exact order and ties), in the smallest integer type."""
    n = A.shape[0]
    dtype = np.int16 if n < 2**15 else np.int32
    R = np.empty(A.shape, dtype=dtype)
    for j in range(A.shape[1]):
        R[:, j] = np.unique(A[:, j], return_inverse=True)[1]
    return R


def k_optimality(F: object, *, block: int = 256) -> np.ndarray:
    """Largest number of objectives that can be dropped with each design staying Pareto-optimal.

    Definition: design ``x`` is *k-optimal* when it stays non-dominated in
    every sub-problem obtained by deleting any ``k`` of the ``M`` objectives
    (the crisp "k-optimality" of the many-objective literature, in the line
    of Farina & Amato). Writing ``better(y, x)`` and ``worse(y, x)`` for the
    numbers of objectives where another design ``y`` is strictly better /
    strictly worse than ``x``, ``y`` dominates ``x`` after deleting some
    ``k`` objectives exactly when ``better(y, x) >= 1`` and
    ``worse(y, x) <= k`` (delete the objectives where ``y`` is worse). Hence

        k(x) = min(M, min over y with better(y, x) >= 1 of worse(y, x)) - 1

    This is *not* Farina & Amato's fuzzy k-dominance, where ``k`` in [0, 1]
    scales the threshold ``n_better >= (M - n_equal) / (k + 1)``.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Usually a front. Designs are compared with the other rows of ``F``
        only; NaN rows get -1 and are not compared.
    block : int, keyword-only
        Rows compared at once (memory: three ``block * n_designs`` byte arrays).

    Returns
    -------
    k : ndarray of shape (n_designs,), int
        -1 for a dominated design, 0 for one that is merely Pareto-optimal,
        up to ``M - 1`` for a design that is best (or tied best) in every
        objective. A larger ``k`` is a stronger design.

    Notes
    -----
    ``O(n^2 M)`` comparisons on integer ranks, vectorised over blocks of
    rows: about 1 s for 10^4 designs x 30 objectives (measured, 2 cores).
    """
    where = "pareto.k_optimality"
    A = _points(F, where)
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise ConfigError(f"{where}: block must be a positive integer, got {block!r}")
    n_all, M = A.shape
    out = np.full(n_all, -1, dtype=np.int64)
    ok = np.flatnonzero(_finite_rows(A))
    if ok.size == 0:
        return out
    R = _ranks(A[ok])
    Rt = np.ascontiguousarray(R.T)          # (M, n): row j is objective j over designs
    n = ok.size
    wdtype = np.uint8 if M < 255 else np.uint16
    res = np.empty(n, dtype=np.int64)
    for s in range(0, n, block):
        X = Rt[:, s:s + block]               # (M, b)
        b = X.shape[1]
        worse = np.zeros((b, n), dtype=wdtype)
        better = np.zeros((b, n), dtype=bool)
        tmp = np.empty((b, n), dtype=bool)
        for j in range(M):
            xj = X[j][:, None]
            np.greater(Rt[j][None, :], xj, out=tmp)   # y worse than x in objective j
            worse += tmp
            np.less(Rt[j][None, :], xj, out=tmp)      # y better than x
            better |= tmp
        worse[~better] = M                            # y never beats x anywhere: harmless
        res[s:s + b] = np.minimum(worse.min(axis=1).astype(np.int64), M) - 1
    out[ok] = res
    return out


def _normalised(A: np.ndarray) -> np.ndarray:
    lo, hi = A.min(axis=0), A.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (A - lo) / span


def _front_for_choice(F: object, where: str) -> tuple[np.ndarray, np.ndarray]:
    A = _points(F, where, allow_empty=False)
    ok = np.flatnonzero(np.isfinite(A).all(axis=1))
    if ok.size == 0:
        raise ConfigError(f"{where}: F holds no finite design to choose from")
    return A[ok], ok


def compromise(F: object, *, weights: object = None, reference: object = None,
               metric: Literal["l2", "chebyshev"] = "l2") -> int:
    """Row index of the design closest to the ideal point in normalised objectives.

    Every objective is scaled to [0, 1] over the finite designs of ``F``
    (ideal = column minimum -> 0, nadir = column maximum -> 1), so objectives
    in different units weigh alike; the distance is then taken to the ideal
    point (the origin), or to ``reference``.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Usually a front. Rows with NaN or inf are not candidates.
    weights : array_like of shape (n_objectives,), optional
        Non-negative importance of each objective (default: all 1).
    reference : array_like of shape (n_objectives,), optional
        Aspiration point in the objectives' units (default: the ideal point).
    metric : {"l2", "chebyshev"}, keyword-only
        Weighted Euclidean distance, or the weighted largest deviation
        (Chebyshev: the design whose worst normalised objective is best).

    Returns
    -------
    int
        Row of ``F``; ties go to the lowest row.
    """
    where = "pareto.compromise"
    A, ok = _front_for_choice(F, where)
    k = A.shape[1]
    w = np.ones(k) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (k,) or not np.isfinite(w).all() or (w < 0).any() or not (w > 0).any():
        raise ConfigError(f"{where}: weights must be {k} finite non-negative values, not all zero, "
                          f"got {np.asarray(weights).tolist()}")
    lo, hi = A.min(axis=0), A.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    N = (A - lo) / span
    if reference is not None:
        r = np.asarray(reference, dtype=np.float64)
        if r.shape != (k,) or not np.isfinite(r).all():
            raise ConfigError(f"{where}: reference must be {k} finite values, got {np.asarray(reference).tolist()}")
        N = N - (r - lo) / span
    D = np.abs(N) * w
    if metric == "l2":
        d = np.sqrt((D * D).sum(axis=1))
    elif metric == "chebyshev":
        d = D.max(axis=1)
    else:
        raise ConfigError(f"{where}: metric must be 'l2' or 'chebyshev', got {metric!r}")
    return int(ok[int(d.argmin())])


def knee_point(F: object) -> int:
    """Row index of the knee: the design farthest below the hyperplane through the extreme designs.

    In objectives normalised to [0, 1] over ``F`` (as in :func:`compromise`),
    the extreme design of objective ``j`` is the one best in ``j`` (ties: the
    smallest sum of the others). The knee is the design with the largest
    distance below the hyperplane through the ``M`` extremes (Das 1999;
    Deb & Gupta 2011): where a small gain in any objective costs a large loss
    in another. If the extremes do not span a hyperplane with a positive
    normal (degenerate fronts), the plane ``sum_j f_j = 1`` is used.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Usually a front; rows with NaN or inf are not candidates.

    Returns
    -------
    int
        Row of ``F``; ties go to the lowest row.
    """
    A, ok = _front_for_choice(F, "pareto.knee_point")
    N = _normalised(A)
    M = N.shape[1]
    if M == 1:
        return int(ok[int(N[:, 0].argmin())])
    extremes = []
    for j in range(M):
        others = N.sum(axis=1) - N[:, j]
        extremes.append(np.lexsort((others, N[:, j]))[0])
    E = N[extremes]
    normal = None
    try:
        # hyperplane {f : normal . f = 1} through the extremes
        normal = np.linalg.solve(E, np.ones(M))
        if not (np.isfinite(normal).all() and (normal > 0).all()):
            normal = None
    except np.linalg.LinAlgError:
        normal = None
    if normal is None:
        normal = np.ones(M)
    below = (1.0 - N @ normal) / np.linalg.norm(normal)
    return int(ok[int(below.argmax())])


def crowding_distance(F: object) -> np.ndarray:
    """NSGA-II crowding distance (Deb et al. 2002) of each design within ``F``.

    For each objective the designs are sorted; the two boundary designs get
    ``inf`` and an inner design adds the gap between its two neighbours,
    divided by the objective's range. Larger is lonelier (keep it to keep
    the front spread).

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Usually one front. NaN rows get NaN and are left out of the others'
        neighbourhoods; an objective with zero range adds nothing.

    Returns
    -------
    distance : ndarray of shape (n_designs,)
    """
    A = _points(F, "pareto.crowding_distance")
    out = np.full(A.shape[0], np.nan)
    ok = np.flatnonzero(_finite_rows(A))
    B = A[ok]
    n, M = B.shape
    if n == 0:
        return out
    d = np.zeros(n)
    if n <= 2:
        d[:] = np.inf
    else:
        for j in range(M):
            order = np.argsort(B[:, j], kind="stable")
            v = B[order, j]
            d[order[0]] = d[order[-1]] = np.inf
            span = v[-1] - v[0]
            if not np.isfinite(span) or span <= 0:
                continue
            d[order[1:-1]] += (v[2:] - v[:-2]) / span
    out[ok] = d
    return out
