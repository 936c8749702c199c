"""Pareto-optimal designs: filtering, streaming archive, quality indicators, ranking.

Everything here *minimises* and takes rows as points: ``F`` has shape
``(n_designs, n_objectives)``. Turn a maximised index into a minimised one
(negate it) before calling.

Dominance (the seed's definition (4)): design ``a`` dominates design ``b`` when
``a`` is no worse in every objective (``a_j <= b_j``) and strictly better in at
least one (``a_j < b_j``). A design is Pareto-optimal (non-dominated) when no
other design of the set dominates it.

Conventions shared by every function:

* a row holding a NaN is a failed evaluation: it is never non-dominated and
  never dominates anything (it is simply left out);
* ``+inf`` and ``-inf`` are ordinary, ordered values;
* exact duplicates of a non-dominated design do not dominate each other; by
  default only the *first* of them (lowest row index) is kept, so that the
  front holds each objective vector once. ``keep_duplicates=True`` keeps all.

Functions
---------
nondominated        mask of the Pareto-optimal rows (exact; fast for 10^6 rows)
ParetoArchive       the same, streamed chunk by chunk with bounded memory
hypervolume         dominated volume up to a reference point (moocore)
igd, igd_plus       inverted generational distance to a known front
k_optimality        ranking inside a many-objective front (objectives that may be dropped)
knee_point          the design farthest below the hyperplane through the extreme designs
compromise          the design closest to the ideal point in normalised objectives
crowding_distance   NSGA-II crowding distance

How :func:`nondominated` is fast
--------------------------------
Up to five objectives, and beyond twelve, the exact work is done by
moocore's ``is_nondominated`` (Kung et al.'s algorithm, ``O(n log n)`` for 2-3
objectives, ``O(n log^(k-2) n)`` beyond), which spends most of its time on points that are
dominated anyway. An exact, vectorised *pre-filter* removes most of those
first: a few "pivot" designs are picked from random samples of the data (the
greedy best cover of a sample by the sample's own front) and every row that a
pivot beats *strictly in every objective* is discarded (a pivot is a real row,
so those rows are dominated). Rounds repeat on the survivors while a sample
says a round pays for itself; on data where dominated points are only
dominated by close neighbours (a thin front) the first sample says so and the
pre-filter stops at a cost of a few per cent. For four or more objectives the
survivors reach moocore sorted by their first objective, which makes its
recursion cache-friendly (measured: 3-15 % faster from 10^5 to 10^6 points).
The sampling uses a fixed internal seed: the result never depends on it, only
the running time could.

From six to twelve objectives (and 10^5 rows), moocore's cost grows steeply
with the number of objectives and much of it is spent on the front itself (on the
benchmark's 10-objective data, 10^6 rows with a 338 714-row front, moocore
took 18.5 s on the front alone and 33.5 s on all rows, wall clock on a loaded
2-core machine), which no pre-filter removes, so the filter is our own:

1. rows are sorted by their sum (a dominating row never has a higher one)
   and exact copies are set aside, each behind its first row;
2. the front of the 1 000, then of the 10 000 lowest-sum rows serves as
   pivots: every row a pivot dominates is dropped (98 % of the dominated
   rows of that data);
3. every survivor is compared with the survivors, in groups: one bit per
   objective (below a quartile of the group's rows or not) gives each row a
   code, and a row can only dominate rows whose bits it all holds, so a group
   meets only the compatible groups; groups are split again until small,
   then compared by blocks of vectorised ``<=`` over all objectives, each
   block cut to the candidates of no higher sum and below the block's largest
   value in every objective.

Beyond twelve objectives nearly every row of such data is on the front and
moocore is faster again (see ``_GROUPED_MAX_OBJECTIVES``). The grouped filter
needs only numpy; the result is exactly moocore's (same mask, same rule for
copies, tested against it and against brute force). A :class:`ParetoArchive`
update takes the same path and compares its front, whose rows do not dominate
each other, only with the new rows.

Measured with ``benchmarks/bench_pareto.py --libs ours,moocore --clock cpu``
(CPU seconds on a loaded 2-core machine, ``front`` data, 10^6 rows): 0.050 vs
moocore's 0.26 at 3 objectives, 0.63 vs 1.34 at 5, 9.4 vs 23.3 at 10 (a
338 714-row front). Streaming the first 3 x 10^5 of those 10-objective rows
through a :class:`ParetoArchive` in chunks of 10^5: 5.5 s, against 7.8 s with
the pre-filter + moocore path.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import ConfigError

__all__ = [
    "nondominated",
    "ParetoArchive",
    "hypervolume",
    "igd",
    "igd_plus",
    "k_optimality",
    "knee_point",
    "compromise",
    "crowding_distance",
]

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
    if _GROUPED_MIN_OBJECTIVES <= k <= _GROUPED_MAX_OBJECTIVES and m >= _GROUPED_MIN_ROWS:
        A = F if rows is None else F[rows]
        if may_have_inf:
            A = _rank_columns_with_inf(A)
        hit = _nondominated_grouped(A, keep_duplicates, settled if rows is None else 0)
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


# ----------------------------------------------------------------------------- streaming archive
class ParetoArchive:
    """The non-dominated designs of a stream of chunks, with bounded memory.

    Memory holds the current front and one chunk, never the stream. After any
    sequence of :meth:`update` calls, :attr:`front` and :attr:`ids` equal a
    one-shot :func:`nondominated` over the concatenation of the chunks (same
    rows, in stream order, same duplicate rule).

    Parameters
    ----------
    keep_duplicates : bool, keyword-only
        As in :func:`nondominated`: keep only the first copy (default) or all
        copies of a non-dominated objective vector.

    Attributes
    ----------
    front : ndarray of shape (n_front, n_objectives)
    ids : ndarray of shape (n_front,)
        The id of each front row: what was passed to :meth:`update`, or by
        default the row's position in the stream (0, 1, ... over all chunks).
    n_seen : int
        Rows received so far (NaN rows included).

    Examples
    --------
    >>> archive = ParetoArchive()
    >>> archive.update([[3, 1], [2, 2]]).update([[1, 3], [2, 3]])
    ParetoArchive(n_objectives=2, n_front=3, n_seen=4)
    >>> archive.ids
    array([0, 1, 2])
    """

    def __init__(self, *, keep_duplicates: bool = False) -> None:
        self.keep_duplicates = keep_duplicates
        self._front: np.ndarray | None = None
        self._ids: np.ndarray | None = None
        self._n_seen = 0

    def __repr__(self) -> str:
        k = None if self._front is None else self._front.shape[1]
        return f"ParetoArchive(n_objectives={k}, n_front={len(self)}, n_seen={self._n_seen})"

    def __len__(self) -> int:
        return 0 if self._front is None else self._front.shape[0]

    @property
    def n_seen(self) -> int:
        return self._n_seen

    @property
    def front(self) -> np.ndarray:
        if self._front is None:
            return np.empty((0, 0))
        return self._front

    @property
    def ids(self) -> np.ndarray:
        if self._ids is None:
            return np.empty(0, dtype=np.int64)
        return self._ids

    def update(self, F_chunk: object, ids_chunk: Sequence[object] | np.ndarray | None = None) -> ParetoArchive:
        """Merge one chunk into the archive.

        Parameters
        ----------
        F_chunk : array_like of shape (n_chunk, n_objectives)
        ids_chunk : array_like of shape (n_chunk,), optional
            Identifiers of the chunk's rows (design ids). Default: their
            positions in the stream. Use the same kind for every chunk.

        Returns
        -------
        self : ParetoArchive
        """
        where = "ParetoArchive.update"
        C = _points(F_chunk, where, "F_chunk")
        n = C.shape[0]
        if self._front is not None and C.shape[1] != self._front.shape[1]:
            raise ConfigError(f"{where}: F_chunk has {C.shape[1]} objectives, the archive has "
                              f"{self._front.shape[1]} (from the earlier chunks)")
        if ids_chunk is None:
            ids = np.arange(self._n_seen, self._n_seen + n, dtype=np.int64)
        else:
            ids = np.asarray(ids_chunk)
            if ids.shape != (n,):
                raise ConfigError(f"{where}: ids_chunk must have shape ({n},) to match F_chunk, "
                                  f"got shape {ids.shape}")
        self._n_seen += n
        ok = _finite_rows(C)
        C, ids = C[ok], ids[ok]
        if self._front is None:
            A, A_ids = C, ids
        else:
            # archive rows first: they came earlier in the stream, so "first copy" stays right
            A = np.concatenate([self._front, C])
            A_ids = np.concatenate([self._ids, ids])
        keep = _nondominated_rows(A, None, bool(self.keep_duplicates), settled=len(self))
        self._front, self._ids = A[keep], A_ids[keep]
        self._front.flags.writeable = False  # the archive's state: read it, don't edit it
        self._ids.flags.writeable = False
        return self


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
