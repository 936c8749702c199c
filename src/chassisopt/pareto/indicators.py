"""Quality indicators of a front: hypervolume, IGD, IGD+."""

from __future__ import annotations


import numpy as np

from ..errors import ConfigError
from .filter import _finite_rows, _points


# ----------------------------------------------------------------------------- quality indicators
def hypervolume(F: object, reference: object) -> float:
    """Volume dominated by the designs and bounded by a reference point.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Rows with a NaN and rows that do not dominate the reference strictly
        in every objective are ignored (they add no volume).
    reference : array_like of shape (n_objectives,)
        Finite reference (anti-ideal) point, worse than the designs of interest.

    Returns
    -------
    float
        In the product of the objectives' units. 0.0 when no design counts;
        ``inf`` when a counted design has a ``-inf`` objective.

    Notes
    -----
    moocore's exact algorithms: ``O(n log n)`` for 2-3 objectives, ``O(n^2)``
    for 4, exponential in the number of objectives beyond.
    """
    import moocore

    where = "pareto.hypervolume"
    A = _points(F, where)
    r = np.asarray(reference, dtype=np.float64) if np.asarray(reference).dtype.kind in "biuf" else None
    if r is None or r.shape != (A.shape[1],):
        got = np.asarray(reference)
        raise ConfigError(f"{where}: reference must be a real vector of shape ({A.shape[1]},), one value "
                          f"per objective, got shape {got.shape} and dtype {got.dtype}")
    if not np.isfinite(r).all():
        raise ConfigError(f"{where}: reference must be finite, got {r.tolist()}")
    A = A[_finite_rows(A) & (A < r).all(axis=1)]
    if A.shape[0] == 0:
        return 0.0
    if np.isneginf(A).any():
        return float("inf")
    if A.shape[1] == 1:
        return float(r[0] - A[:, 0].min())
    return float(moocore.hypervolume(A, ref=r))


def _front_pair(F: object, true_front: object, where: str, normalise: bool) -> tuple[np.ndarray, np.ndarray]:
    A = _points(F, where)
    Z = _points(true_front, where, "true_front", allow_empty=False)
    if A.shape[1] != Z.shape[1]:
        raise ConfigError(f"{where}: F has {A.shape[1]} objectives but true_front has {Z.shape[1]}")
    A = A[_finite_rows(A)]
    if A.shape[0] == 0:
        raise ConfigError(f"{where}: F holds no design without NaN; the distance is undefined")
    if not (np.isfinite(Z).all() and np.isfinite(A).all()):
        raise ConfigError(f"{where}: F and true_front must be finite (after dropping NaN rows of F)")
    if normalise:
        lo, hi = Z.min(axis=0), Z.max(axis=0)
        span = np.where(hi > lo, hi - lo, 1.0)  # a constant objective keeps its own scale
        A, Z = (A - lo) / span, (Z - lo) / span
    return A, Z


def _mean_min_distance(A: np.ndarray, Z: np.ndarray, plus: bool, block: int = 2048) -> float:
    """Mean over ``z`` of min over ``a`` of ||a - z|| (IGD) or ||max(a - z, 0)|| (IGD+)."""
    best = np.empty(Z.shape[0])
    for s in range(0, Z.shape[0], block):
        z = Z[s:s + block]
        D = A[None, :, :] - z[:, None, :]
        if plus:
            np.maximum(D, 0.0, out=D)
        best[s:s + block] = np.sqrt(np.einsum("zak,zak->za", D, D).min(axis=1))
    return float(best.mean())


def igd(F: object, true_front: object, *, normalise: bool = False) -> float:
    """Inverted generational distance: mean distance from each true-front point to ``F``.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Approximation; NaN rows are ignored.
    true_front : array_like of shape (n_true, n_objectives)
        The known (reference) front, finite.
    normalise : bool, keyword-only
        Scale every objective by the true front's range (ideal to nadir)
        first, so objectives in different units weigh alike.

    Returns
    -------
    float
        ``mean_z min_a ||a - z||_2``; 0 when ``F`` covers the true front.
        Not Pareto-compliant: prefer :func:`igd_plus` to rank fronts.
    """
    A, Z = _front_pair(F, true_front, "pareto.igd", normalise)
    return _mean_min_distance(A, Z, plus=False)


def igd_plus(F: object, true_front: object, *, normalise: bool = False) -> float:
    """IGD+ (Ishibuchi et al. 2015): IGD counting only where ``F`` is worse than the true front.

    Same parameters as :func:`igd`; the distance from a true-front point ``z``
    to a design ``a`` is ``||max(a - z, 0)||_2``. Weakly Pareto-compliant.
    """
    A, Z = _front_pair(F, true_front, "pareto.igd_plus", normalise)
    return _mean_min_distance(A, Z, plus=True)


