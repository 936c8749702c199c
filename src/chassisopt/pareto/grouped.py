"""The exact non-dominated filter for 6 to 12 objectives on large sets: sum order, pivot pre-filter,
grouped block comparisons (see :mod:`chassisopt.pareto`)."""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator

import numpy as np



# ----------------------------------------------------------------------------- many objectives
# From this many objectives (and rows) on, the code-grouped comparison below replaces the pivot
# pre-filter + moocore. CPU seconds on 10^6 rows of the benchmark's front data (loaded 2-core
# machine): k = 5: 2.09 grouped, 0.66 pre-filter + moocore, 1.26 moocore alone; k = 6: 1.67,
# 1.86, 2.70; k = 8: 3.75, 8.20, 9.80.
_GROUPED_MIN_OBJECTIVES = 6
# beyond this many objectives nearly every row of such data is on the front, where moocore is
# faster (CPU s, front data, ours / moocore: k = 12: 1.65 / 1.77 at 10^5 rows, 5.77 / 8.20 at
# 3 x 10^5; k = 16: 3.02 / 2.47 and 13.7 / 13.4; k = 20: 4.31 / 3.04 at 10^5, a 99 % front)
_GROUPED_MAX_OBJECTIVES = 12
# below this many rows the older path is as fast or faster (CPU s, same data, 5 x 10^4 rows:
# k = 6: 0.088 grouped vs 0.102; k = 10: 0.49 vs 0.40; at 10^5 rows, k = 10: 1.12 vs moocore 1.21)
_GROUPED_MIN_ROWS = 100_000
_GROUPED_CODE_BITS = 10        # at most 2**10 groups per split
_GROUPED_LEAF_PAIRS = 1 << 20  # a group of fewer (target, candidate) pairs is compared directly
_GROUPED_MIN_GAIN = 0.05       # an objective's bit must save this fraction of the pairs
_GROUPED_PIVOTS = (1_000, 10_000)  # pre-filter stages: the front of this many lowest-sum rows
_GROUPED_CHUNK_PAIRS = 1 << 18  # (target, candidate) pairs per vectorised step: ~256 kB of booleans


@functools.lru_cache(maxsize=None)
def _supersets(bits: int) -> tuple[np.ndarray, ...]:
    """For every code ``c`` in ``[0, 2**bits)``: the codes that hold every bit of ``c``."""
    codes = np.arange(1 << bits)
    return tuple(codes[(codes & c) == c] for c in range(1 << bits))


@contextlib.contextmanager
def _ufunc_buffer(size: int) -> Iterator[None]:
    """numpy's ufunc buffer size (elements) inside the block, restored on exit.

    Broadcast comparisons of a column against a row shorter than the buffer
    take a buffered path that is about 5x slower (numpy 2.4, measured: 7.4
    against 1.6 ns CPU per pair over 10 objectives, rows of 1 300, buffers of
    8 192 and 512); a buffer no longer than the row keeps the fast loop.
    """
    old = np.setbufsize(size)
    try:
        yield
    finally:
        np.setbufsize(old)


def _dominated_among(T: np.ndarray, t_score: np.ndarray, t_id: np.ndarray,
                     Ct: np.ndarray, c_score: np.ndarray, c_id: np.ndarray) -> np.ndarray:
    """Mask over the target rows ``T`` (r, k): True where some candidate dominates the row.

    The candidates are the columns of ``Ct`` (k, m). Rows are distinct (no
    two equal objective vectors share an id), ``*_id`` name them (a row never
    dominates itself), and ``*_score`` is a score that never increases under
    dominance (see :func:`_monotone_score`); the targets come in ascending
    score order, the candidates in any order.

    Split: every row gets a code, one bit per chosen objective ``j`` (value
    below a threshold ``tau_j`` or not). A candidate can only dominate a
    target whose bits it all holds (``t_j < tau_j`` forces ``c_j <= t_j <
    tau_j``), so each group of targets meets only the candidates of the
    compatible groups; groups are split again the same way, with thresholds
    from their own targets, until they are small enough for
    :func:`_compare_block`.
    """
    out = np.zeros(T.shape[0], dtype=bool)
    if T.shape[0] == 0:
        return out
    k = T.shape[1]
    # a candidate above every target in some objective, or with a higher score, dominates none
    top = T.max(axis=0)
    near = c_score <= t_score[-1]
    for j in range(k):
        near &= Ct[j] <= top[j]
    if not near.any():
        return out
    if not near.all():
        Ct, c_score, c_id = Ct[:, near], c_score[near], c_id[near]
    pairs = T.shape[0] * Ct.shape[1]
    # as many bits as keep a group's expected work worth a step (a bit keeps ~1/2 of the
    # targets and ~3/4 of the candidates)
    bits = min(k, _GROUPED_CODE_BITS)
    while bits and pairs * 0.375 ** bits < _GROUPED_CHUNK_PAIRS:
        bits -= 1
    if bits == 0 or pairs <= _GROUPED_LEAF_PAIRS:
        return _compare_block(T, t_score, t_id, Ct, c_score, c_id)
    # per objective, the threshold (a quartile of the targets) that best separates: a fraction
    # alpha of the targets below it meets only the fraction beta of the candidates below it
    Ts = T[:: T.shape[0] // 4096 + 1]
    Cs = Ct[:, :: Ct.shape[1] // 4096 + 1]
    levels = np.quantile(Ts, [0.25, 0.5, 0.75], axis=0)                 # (3, k)
    alpha = (Ts[None, :, :] < levels[:, None, :]).mean(axis=1)          # (3, k)
    beta = (Cs[None, :, :] < levels[:, :, None]).mean(axis=2)
    gain = alpha * (1.0 - beta)                                         # pairs saved by the bit
    best = gain.argmax(axis=0)
    gain = gain[best, np.arange(k)]
    objectives = np.argsort(-gain, kind="stable")[:bits]
    objectives = objectives[gain[objectives] > _GROUPED_MIN_GAIN]
    if objectives.size == 0:
        return _compare_block(T, t_score, t_id, Ct, c_score, c_id)
    bits = objectives.size
    tau = levels[best[objectives], objectives]
    cand_code = np.zeros(Ct.shape[1], dtype=np.intp)
    target_code = np.zeros(T.shape[0], dtype=np.intp)
    for b, (j, t) in enumerate(zip(objectives.tolist(), tau.tolist())):
        cand_code |= (Ct[j] < t).astype(np.intp) << b
        target_code |= (T[:, j] < t).astype(np.intp) << b
    # candidates in code order: a group's compatible candidates are a few contiguous slices
    cand_order = np.argsort(cand_code)
    cand_bounds = np.searchsorted(cand_code[cand_order], np.arange((1 << bits) + 1))
    Ct, c_score, c_id = _take_columns(Ct, cand_order), c_score[cand_order], c_id[cand_order]
    # stable: inside each group the targets stay in ascending score order
    target_order = np.argsort(target_code, kind="stable")
    target_bounds = np.searchsorted(target_code[target_order], np.arange((1 << bits) + 1))
    supersets = _supersets(bits)
    for code in np.flatnonzero(np.diff(target_bounds)):
        groups = supersets[code]
        starts, stops = cand_bounds[groups], cand_bounds[groups + 1]
        full = np.flatnonzero(stops > starts)
        if full.size == 0:
            continue
        slices = [slice(a, b) for a, b in zip(starts[full].tolist(), stops[full].tolist())]
        members = target_order[target_bounds[code]:target_bounds[code + 1]]
        out[members] = _dominated_among(T[members], t_score[members], t_id[members],
                                        np.concatenate([Ct[:, s] for s in slices], axis=1),
                                        np.concatenate([c_score[s] for s in slices]),
                                        np.concatenate([c_id[s] for s in slices]))
    return out


def _take_columns(Ct: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``Ct[:, index]`` as a C-contiguous array, one contiguous gather per row (faster)."""
    out = np.empty((Ct.shape[0], index.size), dtype=Ct.dtype)
    for j in range(Ct.shape[0]):
        np.take(Ct[j], index, out=out[j])
    return out


def _compare_block(T: np.ndarray, t_score: np.ndarray, t_id: np.ndarray,
                   Ct: np.ndarray, c_score: np.ndarray, c_id: np.ndarray) -> np.ndarray:
    """:func:`_dominated_among` by direct comparison, a chunk of targets at a time.

    A chunk meets only the candidates below its highest score and below its
    largest value in every objective, and compares all objectives at once.
    """
    out = np.zeros(T.shape[0], dtype=bool)
    chunk = int(np.clip(_GROUPED_CHUNK_PAIRS // Ct.shape[1], 8, 1024))
    le = np.empty(min(chunk, T.shape[0]) * Ct.shape[1], dtype=bool)
    tmp = np.empty_like(le)
    for s in range(0, T.shape[0], chunk):
        Tc = T[s:s + chunk]
        ids = t_id[s:s + chunk]
        top = Tc.max(axis=0)
        near = c_score <= t_score[min(s + chunk, T.shape[0]) - 1]
        for j in range(T.shape[1]):
            near &= Ct[j] <= top[j]
        near = np.flatnonzero(near)
        if near.size == 0:
            continue
        L = _weakly_below(_take_columns(Ct, near), Tc.T, le, tmp)
        # a row is <= itself everywhere: clear that one pair (targets are in ascending id order)
        cand = c_id[near]
        at = np.minimum(np.searchsorted(ids, cand), ids.size - 1)
        self_pair = np.flatnonzero(ids[at] == cand)
        L[self_pair, at[self_pair]] = False
        out[s:s + chunk] = L.any(axis=0)
    return out


def _weakly_below(C: np.ndarray, T: np.ndarray, le: np.ndarray, tmp: np.ndarray) -> np.ndarray:
    """``L[c, t]``: column ``c`` of ``C`` (k, m) is <= column ``t`` of ``T`` (k, r) everywhere.

    ``le`` and ``tmp`` are work buffers of at least ``m * r`` booleans. The
    longer side runs along the rows of the comparisons (numpy's fast loop).
    """
    k, m = C.shape
    r = T.shape[1]
    if m >= r:
        a, b, inner = C, T, m
        L, W = le[:r * m].reshape(r, m), tmp[:r * m].reshape(r, m)
    else:
        a, b, inner = np.ascontiguousarray(T), C, r
        L, W = le[:r * m].reshape(m, r), tmp[:r * m].reshape(m, r)
    with _ufunc_buffer(min(max(1 << max(inner.bit_length() - 2, 0), 256), 8192)):
        if m >= r:
            np.less_equal(a[0, None, :], b[0, :, None], out=L)
            for j in range(1, k):
                np.less_equal(a[j, None, :], b[j, :, None], out=W)
                np.logical_and(L, W, out=L)
            return L.T
        np.greater_equal(a[0, None, :], b[0, :, None], out=L)
        for j in range(1, k):
            np.greater_equal(a[j, None, :], b[j, :, None], out=W)
            np.logical_and(L, W, out=L)
        return L


def _monotone_score(A: np.ndarray) -> np.ndarray:
    """Row sums, added column by column: never higher for a dominating row.

    Rounding is monotone and every row is added up in the same order, so a
    row that is no worse in every objective never gets a higher floating-point
    sum. Overflow only gives ``+-inf`` (a partial sum of finite values never
    meets an infinity of the other sign), which keeps the order.
    """
    with np.errstate(over="ignore"):
        return _column_sum(A)


def _column_sum(A: np.ndarray) -> np.ndarray:
    """Row sums added column by column: the same order of additions for every row."""
    s = A[:, 0].copy()
    for j in range(1, A.shape[1]):
        s += A[:, j]
    return s


def _dominated_within(X: np.ndarray, score: np.ndarray, targets: np.ndarray,
                      candidates: np.ndarray) -> np.ndarray:
    """:func:`_dominated_among` for rows of ``X`` named by ascending indices (their ids)."""
    return _dominated_among(X[targets], score[targets], targets,
                            np.ascontiguousarray(X[candidates].T), score[candidates], candidates)


def _nondominated_grouped(A: np.ndarray, keep_duplicates: bool, settled: int = 0) -> np.ndarray:
    """Indices (ascending) of the non-dominated rows of a finite ``A``, for many objectives.

    Rows are sorted by their sum (a dominating row never has a higher one),
    exact copies are merged into their first row, the front of the lowest-sum
    rows (stages of ``_GROUPED_PIVOTS`` rows) removes every row it dominates
    (on the benchmark's 10-objective data, 10^6 rows: 647 241 of the 661 286
    dominated rows), and every survivor is compared with the survivors of no higher sum
    by :func:`_dominated_among`. A row removed by the pre-filter is dominated
    by a pivot, which survives its stage (pivots are each other's front), so
    through a chain of pivots every removed row's dominators leave one that
    survives: no row is kept that a removed row dominated.

    The first ``settled`` rows may be known not to dominate each other (the
    front so far of a stream): they are then compared with the other
    survivors only, and those with every survivor.
    """
    n = A.shape[0]
    score = _monotone_score(A)
    order = np.argsort(score, kind="stable")  # copies share a sum and keep their row order
    score = score[order]
    X = A[order]
    rep = None                                # rep[i]: the first copy of row i
    tie = np.flatnonzero(score[1:] == score[:-1])
    if tie.size:
        # copies have equal sums: only rows in runs of equal sums need a closer look
        runs = np.unique(np.concatenate([tie, tie + 1]))
        _, firsts, inverse = np.unique(X[runs], axis=0, return_index=True, return_inverse=True)
        rep = np.arange(n)
        rep[runs] = runs[firsts[inverse.reshape(-1)]]
    rows = np.arange(n) if rep is None else np.flatnonzero(rep == np.arange(n))
    old = order < settled                     # settled rows, by sorted position
    for size in _GROUPED_PIVOTS:
        if rows.size <= 2 * size:
            break
        pivots = rows[:size]
        pivots = pivots[~_dominated_within(X, score, pivots, pivots)]
        # settled rows can only be dominated by new ones: the comparison below finds those
        drop = ~old[rows]
        drop[drop] = _dominated_within(X, score, rows[drop], pivots)
        rows = rows[~drop]
    if settled:
        # a settled row dominated by a new row that is itself dominated is also dominated by
        # that row's dominator, which is new (settled rows do not dominate each other)
        fresh = rows[~old[rows]]
        fresh = fresh[~_dominated_within(X, score, fresh, rows)]
        kept = rows[old[rows]]
        front = np.union1d(kept[~_dominated_within(X, score, kept, fresh)], fresh)
    else:
        front = rows[~_dominated_within(X, score, rows, rows)]
    if keep_duplicates and rep is not None:
        front = np.flatnonzero(np.isin(rep, front))
    return np.sort(order[front])


