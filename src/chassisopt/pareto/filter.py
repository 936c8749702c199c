"""Input checks and the non-dominated filter (see :mod:`chassisopt.pareto` for the method and its measured speed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from . import grouped

# moocore stores the number of objectives in a uint8
_MOOCORE_MAX_OBJECTIVES = 255


# ----------------------------------------------------------------------------- input checks
def _points(F: object, where: str, name: str = "F", *, allow_empty: bool = True) -> np.ndarray:
    """``F`` as a C-contiguous float64 array of shape (n, k), or a ConfigError naming *where*."""
    try:
        A = np.asarray(F)
    except Exception as exc:  # ragged lists and the like
        raise ConfigError(f"{where}: {name} must be an array of shape (n_designs, n_objectives); "
                          f"it could not be converted ({exc})") from exc
    if A.dtype.kind not in "biuf":
        raise ConfigError(f"{where}: {name} must hold real numbers, got dtype {A.dtype}")
    if A.ndim != 2:
        raise ConfigError(f"{where}: {name} must be 2-D of shape (n_designs, n_objectives), "
                          f"got shape {A.shape}" + (" (one design? use F[None, :])" if A.ndim == 1 else ""))
    if A.shape[1] < 1:
        raise ConfigError(f"{where}: {name} must have at least one objective (column), got shape {A.shape}")
    if not allow_empty and A.shape[0] == 0:
        raise ConfigError(f"{where}: {name} must hold at least one design (row), got shape {A.shape}")
    return np.ascontiguousarray(A, dtype=np.float64)


def _finite_rows(F: np.ndarray) -> np.ndarray:
    """Rows without NaN (infinities are kept: they are ordered values)."""
    return ~np.isnan(F).any(axis=1)


# ----------------------------------------------------------------------------- nondominated
@dataclass(frozen=True)
class _Prefilter:
    """Tuning of the pivot pre-filter (measured on 2 cores, see benchmarks/bench_pareto.py)."""

    min_rows: int           # below this many rows, moocore alone is faster
    sample_candidates: int  # rows sampled to find pivot candidates (their front)
    sample_eval: int        # rows sampled to score candidates (greedy cover)
    max_candidates: int     # candidates scored (a random subset of a larger sample front)
    max_pivots: int
    min_gain: float         # a pivot must newly cover this fraction of the eval sample
    apply_cover: float      # pivots are applied when they cover this fraction of the sample ...
    continue_cover: float   # ... and another round is tried when they cover this much
    max_front_fraction: float  # sample front larger than this: thin front, give up
    max_rounds: int


def _prefilter_config(k: int) -> _Prefilter:
    # moocore's cost per point grows steeply with k while a comparison pass grows with k only,
    # so the pre-filter starts earlier and accepts weaker rounds for more objectives
    if k <= 3:
        return _Prefilter(min_rows=50_000, sample_candidates=4096, sample_eval=1024, max_candidates=1024,
                          max_pivots=96, min_gain=0.005, apply_cover=0.3, continue_cover=0.3,
                          max_front_fraction=0.25, max_rounds=3)
    return _Prefilter(min_rows=200_000 if k == 4 else 100_000, sample_candidates=4096, sample_eval=2048,
                      max_candidates=2048, max_pivots=128, min_gain=0.002, apply_cover=0.1,
                      continue_cover=0.25, max_front_fraction=0.75, max_rounds=6)


def _strictly_beats(X: np.ndarray, Yt: np.ndarray, reverse: bool = False) -> np.ndarray:
    """D[x, y] = X[x] < Y[y] in every objective (``reverse``: X[x] > Y[y]); ``Yt`` is Y transposed."""
    op = np.greater if reverse else np.less
    D = op(X[:, 0, None], Yt[0][None, :])
    for j in range(1, X.shape[1]):
        D &= op(X[:, j, None], Yt[j][None, :])
    return D


def _sample(F: np.ndarray, rows: np.ndarray | None, size: int, rng: np.random.Generator) -> np.ndarray:
    m = F.shape[0] if rows is None else rows.size
    pick = rng.choice(m, min(size, m), replace=False)
    return F[pick] if rows is None else F[rows[pick]]


def _pick_pivots(F: np.ndarray, rows: np.ndarray | None, cfg: _Prefilter,
                 rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Pivots (p, k) and the fraction of a fresh sample of the rows that they remove."""
    import moocore

    cand = _sample(F, rows, cfg.sample_candidates, rng)
    # moocore crashes on infinities (0.3.2, even with 3 objectives); any real row may serve as a pivot
    cand = cand[np.isfinite(cand).all(axis=1)]
    if cand.shape[0] == 0:
        return cand, 0.0
    C = cand[moocore.is_nondominated(cand)]
    if C.shape[0] > cfg.max_front_fraction * cand.shape[0]:
        return C[:0], 0.0  # thin front: points are dominated only by close neighbours
    if C.shape[0] > cfg.max_candidates:
        C = C[rng.choice(C.shape[0], cfg.max_candidates, replace=False)]
    E = _sample(F, rows, cfg.sample_eval, rng)
    Ct = np.ascontiguousarray(C.T)
    # all candidates together bound what any choice of pivots can remove: check on a few rows first
    few = min(256, E.shape[0])
    if _strictly_beats(E[:few], Ct, reverse=True).any(axis=1).mean() < cfg.apply_cover:
        return C[:0], 0.0
    # beaten[e, c]: candidate c beats sample row e in every objective
    beaten = _strictly_beats(E, Ct, reverse=True)
    covered = np.zeros(E.shape[0], dtype=bool)
    gain = beaten.sum(axis=0)
    chosen: list[int] = []
    threshold = max(1, int(cfg.min_gain * E.shape[0]))
    while len(chosen) < cfg.max_pivots:
        best = int(gain.argmax())
        if gain[best] < threshold:
            break
        chosen.append(best)
        new = beaten[:, best] & ~covered
        covered |= new
        gain -= beaten[new].sum(axis=0)
    return C[chosen], float(covered.mean())


def _remove_beaten(F: np.ndarray, rows: np.ndarray | None, pivots: np.ndarray,
                   block: int = 8192) -> np.ndarray:
    """Mask over the rows (all rows if None): True where no pivot beats the row in every objective."""
    k = F.shape[1]
    m = F.shape[0] if rows is None else rows.size
    keep = np.empty(m, dtype=bool)
    cols = [np.ascontiguousarray(pivots[:, j, None]) for j in range(k)]
    for s in range(0, m, block):
        # a transposed copy per block stays in cache and makes every comparison contiguous
        X = np.ascontiguousarray((F[s:s + block] if rows is None else F[rows[s:s + block]]).T)
        beaten = cols[0] < X[0]
        for j in range(1, k):
            beaten &= cols[j] < X[j]
        keep[s:s + block] = ~beaten.any(axis=0)
    return keep


def _prefilter(F: np.ndarray, rows: np.ndarray | None) -> np.ndarray | None:
    """Subset of the rows (None: all rows) that still holds every non-dominated one, ascending."""
    cfg = _prefilter_config(F.shape[1])
    rng = np.random.default_rng(0x9A7E70)
    for _ in range(cfg.max_rounds):
        if (F.shape[0] if rows is None else rows.size) < cfg.min_rows:
            break
        pivots, cover = _pick_pivots(F, rows, cfg, rng)
        if cover < cfg.apply_cover:
            break
        keep = _remove_beaten(F, rows, pivots)
        rows = np.flatnonzero(keep) if rows is None else rows[keep]
        if cover < cfg.continue_cover:
            break
    return rows


def _rank_columns_with_inf(A: np.ndarray) -> np.ndarray:
    """Replace columns holding +-inf by their dense ranks (order and ties kept exactly).

    moocore 0.3.2 mishandles infinities (wrong answers with four or more
    objectives, a segmentation fault with three), so they never reach it.
    """
    if np.isfinite(A.min()) and np.isfinite(A.max()):
        return A
    bad = np.isinf(A).any(axis=0)
    A = A.copy()
    for j in np.flatnonzero(bad):
        A[:, j] = np.unique(A[:, j], return_inverse=True)[1]
    return A


def _nondominated_numpy(A: np.ndarray, keep_duplicates: bool) -> np.ndarray:
    """Plain ``O(n^2 k)`` filter, for more objectives than moocore supports."""
    n = A.shape[0]
    block = max(1, 2**24 // max(1, n * A.shape[1]))  # ~16 MB of temporaries
    keep = np.ones(n, dtype=bool)
    for s in range(0, n, block):
        X = A[s:s + block]
        le = np.all(A[None, :, :] <= X[:, None, :], axis=2)      # A[j] <= X[i]
        lt = np.any(A[None, :, :] < X[:, None, :], axis=2)
        dominated = (le & lt).any(axis=1)
        if not keep_duplicates:
            eq = le & ~lt
            first = eq.argmax(axis=1)                             # first equal row
            dominated |= first < np.arange(s, s + X.shape[0])
        keep[s:s + block] = ~dominated
    return keep


def _nondominated_rows(F: np.ndarray, rows: np.ndarray | None, keep_duplicates: bool,
                       may_have_inf: bool = True, settled: int = 0) -> np.ndarray:
    """Indices (ascending) of the non-dominated rows among ``F[rows]`` (None: all rows, NaN-free).

    ``settled``: with ``rows`` None, the first rows are known not to dominate
    each other (a hint that saves work, never changes the result).
    """
    import moocore

    k = F.shape[1]
    if rows is None and (F.shape[0] <= 1 or k == 1 or k > _MOOCORE_MAX_OBJECTIVES):
        rows = np.arange(F.shape[0])
    if rows is not None and rows.size <= 1:
        return rows
    if k == 1:
        col = F[rows, 0]
        hit = rows[col == col.min()]
        return hit if keep_duplicates else hit[:1]
    m = F.shape[0] if rows is None else rows.size
    if grouped._GROUPED_MIN_OBJECTIVES <= k <= grouped._GROUPED_MAX_OBJECTIVES and m >= grouped._GROUPED_MIN_ROWS:
        A = F if rows is None else F[rows]
        if may_have_inf:
            A = _rank_columns_with_inf(A)
        hit = grouped._nondominated_grouped(A, keep_duplicates, settled if rows is None else 0)
        return hit if rows is None else rows[hit]
    if k > _MOOCORE_MAX_OBJECTIVES:
        return rows[_nondominated_numpy(F[rows], keep_duplicates)]
    rows = _prefilter(F, rows)
    m = F.shape[0] if rows is None else rows.size
    if k >= 4 and m >= 10_000:
        # stable: copies share their first objective and keep their order, so "first" stays first
        order = np.argsort(F[:, 0] if rows is None else F[rows, 0], kind="stable")
        rows = order if rows is None else rows[order]
    A = F if rows is None else F[rows]
    if may_have_inf:
        A = _rank_columns_with_inf(A)
    mask = moocore.is_nondominated(A, keep_weakly=keep_duplicates)
    return np.flatnonzero(mask) if rows is None else np.sort(rows[mask])


def nondominated(F: object, *, keep_duplicates: bool = False) -> np.ndarray:
    """Mask of the Pareto-optimal (non-dominated) designs, all objectives minimised.

    Row ``i`` is non-dominated when no row ``j`` has ``F[j] <= F[i]`` in every
    objective and ``F[j] < F[i]`` in at least one.

    Parameters
    ----------
    F : array_like of shape (n_designs, n_objectives)
        Objective values, one row per design. Rows with a NaN are failed
        evaluations: never non-dominated and never dominating. ``+-inf`` are
        ordinary ordered values.
    keep_duplicates : bool, keyword-only
        Exact copies of a non-dominated row do not dominate each other. With
        ``False`` (default) only the first copy (lowest row index) is marked,
        so every objective vector appears once in the front; with ``True``
        every copy is marked.

    Returns
    -------
    mask : ndarray of shape (n_designs,), bool
        ``True`` for the non-dominated rows.

    Notes
    -----
    Exact for every input. Fast for large sets: up to five objectives (and
    beyond twelve) an exact pivot pre-filter removes most dominated rows with
    vectorised comparisons, then moocore's ``is_nondominated`` decides on the
    rest; from six to twelve objectives and from 10^5 rows on, a code-grouped
    numpy comparison does all of it (see the module docstring and
    ``benchmarks/bench_pareto.py``). More than 255 objectives fall back to a
    plain ``O(n^2 k)`` comparison.

    Examples
    --------
    >>> nondominated([[1, 2], [2, 1], [2, 2], [1, 2]])
    array([ True,  True, False, False])
    >>> nondominated([[1, 2], [2, 1], [2, 2], [1, 2]], keep_duplicates=True)
    array([ True,  True, False,  True])
    """
    A = _points(F, "pareto.nondominated")
    mask = np.zeros(A.shape[0], dtype=bool)
    if A.size == 0:
        return mask
    # np.min propagates NaN: two cheap passes tell whether rows must be left out or infinities handled
    lo, hi = A.min(), A.max()
    if np.isnan(lo):
        rows, may_have_inf = np.flatnonzero(_finite_rows(A)), True
    else:
        rows, may_have_inf = None, bool(np.isinf(lo) or np.isinf(hi))
    mask[_nondominated_rows(A, rows, bool(keep_duplicates), may_have_inf)] = True
    return mask


