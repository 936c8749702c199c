"""chassisopt.pareto: exact filtering against brute force, streaming, indicators, ranking."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from chassisopt import pareto
from chassisopt.errors import ConfigError
from chassisopt.pareto import (
    ParetoArchive,
    compromise,
    crowding_distance,
    hypervolume,
    igd,
    igd_plus,
    k_optimality,
    knee_point,
    nondominated,
)

FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ----------------------------------------------------------------------------- references
def brute_nondominated(F: np.ndarray, keep_duplicates: bool = False) -> np.ndarray:
    """O(n^2) definition (4), NaN rows out, first copy of duplicates unless keep_duplicates."""
    F = np.asarray(F, dtype=float)
    n = F.shape[0]
    ok = ~np.isnan(F).any(axis=1)
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        if not ok[i]:
            continue
        le = (F <= F[i]).all(axis=1) & ok
        lt = (F < F[i]).any(axis=1)
        dominated = (le & lt).any()
        duplicate_before = (le & ~lt)[:i].any()
        out[i] = not dominated and (keep_duplicates or not duplicate_before)
    return out


def brute_k_optimality(F: np.ndarray) -> np.ndarray:
    """Drop every subset of objectives and check Pareto-optimality directly."""
    n, M = F.shape
    out = np.full(n, -1)
    for k in range(M):
        ok_all = np.ones(n, dtype=bool)
        for keep in itertools.combinations(range(M), M - k):
            ok_all &= brute_nondominated(F[:, keep], keep_duplicates=True)
        out[ok_all] = k
    return out


def union_volume(P: np.ndarray, ref: np.ndarray) -> float:
    """Inclusion-exclusion: the closed-form volume of a union of boxes [p, ref]."""
    P = P[(P < ref).all(axis=1)]
    total = 0.0
    for r in range(1, len(P) + 1):
        for S in itertools.combinations(range(len(P)), r):
            total += (-1) ** (r + 1) * np.prod(ref - P[list(S)].max(axis=0))
    return total


# integer-valued sets: many ties and exact duplicates; a few NaN and +-inf entries
def point_sets(max_k: int = 6, max_n: int = 40, specials: bool = True):
    values = st.integers(0, 3).map(float)
    if specials:
        values = st.one_of(values, values, values, values, values, values,
                           st.sampled_from([np.nan, np.inf, -np.inf, 1.7976931348623157e308]))
    return st.integers(1, max_k).flatmap(
        lambda k: hnp.arrays(np.float64, st.tuples(st.integers(0, max_n), st.just(k)), elements=values))


@pytest.fixture
def forced_prefilter(monkeypatch):
    """Run the pivot pre-filter even on tiny sets, so its exactness is tested on ties too."""
    original = pareto.filter._prefilter_config

    def tiny(k: int):
        return dataclasses.replace(original(k), min_rows=4, sample_candidates=8, sample_eval=8,
                                   apply_cover=0.0, continue_cover=0.0, max_front_fraction=1.0, min_gain=0.0)

    monkeypatch.setattr(pareto.filter, "_prefilter_config", tiny)


# ----------------------------------------------------------------------------- nondominated
@FAST
@given(F=point_sets(), keep=st.booleans())
def test_nondominated_equals_brute_force(F, keep):
    np.testing.assert_array_equal(nondominated(F, keep_duplicates=keep), brute_nondominated(F, keep))


@settings(FAST, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(F=point_sets(), keep=st.booleans())
def test_prefilter_is_exact_on_ties(forced_prefilter, F, keep):  # the patch holds for every example
    np.testing.assert_array_equal(nondominated(F, keep_duplicates=keep), brute_nondominated(F, keep))


@pytest.fixture
def forced_grouped(monkeypatch):
    """Take the many-objective path even on tiny sets, with tiny pivot stages, splits and chunks."""
    monkeypatch.setattr(pareto.grouped, "_GROUPED_MIN_ROWS", 2)
    monkeypatch.setattr(pareto.grouped, "_GROUPED_PIVOTS", (2, 5))
    monkeypatch.setattr(pareto.grouped, "_GROUPED_LEAF_PAIRS", 16)
    monkeypatch.setattr(pareto.grouped, "_GROUPED_CHUNK_PAIRS", 4)


def many_objective_sets(max_n: int = 60):
    """6-12 objectives, values 0-2 (many ties and copies) and a few NaN, +-inf and +-1.8e308."""
    values = st.one_of(*[st.integers(0, 2).map(float)] * 8,
                       st.sampled_from([np.nan, np.inf, -np.inf, 1.7976931348623157e308,
                                        -1.7976931348623157e308]))
    return st.integers(6, 12).flatmap(
        lambda k: hnp.arrays(np.float64, st.tuples(st.integers(0, max_n), st.just(k)), elements=values))


@settings(FAST, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(F=many_objective_sets(), keep=st.booleans())
def test_grouped_filter_equals_brute_force(forced_grouped, F, keep):
    np.testing.assert_array_equal(nondominated(F, keep_duplicates=keep), brute_nondominated(F, keep))


@settings(FAST, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(F=many_objective_sets(max_n=50), cuts=st.lists(st.integers(0, 50), max_size=4), keep=st.booleans())
def test_grouped_archive_equals_one_shot(forced_grouped, F, cuts, keep):
    archive = ParetoArchive(keep_duplicates=keep)
    bounds = [0, *sorted(c for c in cuts if c <= len(F)), len(F)]
    for a, b in itertools.pairwise(bounds):
        archive.update(F[a:b])
    np.testing.assert_array_equal(archive.ids, np.flatnonzero(brute_nondominated(F, keep)))


def test_grouped_filter_sums_that_overflow(forced_grouped):
    """Rows whose sums overflow to +-inf still sort in an order that dominance respects."""
    big = 1.7976931348623157e308
    F = np.array([[big, big, -big, -big, 0, 0], [big, big, -big, -big, 0, 1], [big, 0, 0, 0, 0, 0],
                  [0, big, -big, -big, 0, 0], [big, big, -big, -big, 0, 0], [-big, 0, 0, 0, 0, 5]])
    for keep in (False, True):
        np.testing.assert_array_equal(nondominated(F, keep_duplicates=keep), brute_nondominated(F, keep))


@pytest.mark.parametrize("k", [6, 9])
def test_many_objectives_match_moocore(k, monkeypatch):
    """30 000 front-like rows (default pivot stages and splits) with copies, NaN and inf."""
    import moocore

    monkeypatch.setattr(pareto.grouped, "_GROUPED_MIN_ROWS", 20_000)

    rng = np.random.default_rng(k)
    n = 30_000
    F = rng.dirichlet(np.ones(k), n) + 0.3 * rng.random((n, k))
    F[rng.integers(0, n, 300)] = F[rng.integers(0, n, 300)]                  # exact copies
    F[:2000] = np.round(F[:2000], 1)                                          # ties
    F[rng.integers(0, n, 20), rng.integers(0, k, 20)] = np.inf
    F[rng.integers(0, n, 20), rng.integers(0, k, 20)] = -np.inf
    F[rng.integers(0, n, 20), rng.integers(0, k, 20)] = np.nan
    ok = ~np.isnan(F).any(axis=1)
    ranked = np.column_stack([np.unique(c, return_inverse=True)[1] for c in F[ok].T]).astype(float)
    for keep in (False, True):
        expected = np.zeros(n, dtype=bool)
        expected[ok] = moocore.is_nondominated(ranked, keep_weakly=keep)
        got = nondominated(F, keep_duplicates=keep)
        assert got.sum() > 1000
        np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_large_sets_through_prefilter_match_moocore(k):
    """10^5 rows (pre-filter on) with ties, duplicates, NaN and inf rows."""
    import moocore

    rng = np.random.default_rng(k)
    F = rng.integers(0, 40, size=(120_000, k)).astype(float)
    F[rng.integers(0, len(F), 50), rng.integers(0, k, 50)] = np.inf
    F[rng.integers(0, len(F), 50), rng.integers(0, k, 50)] = -np.inf
    F[rng.integers(0, len(F), 50), rng.integers(0, k, 50)] = np.nan
    ok = ~np.isnan(F).any(axis=1)
    ranked = np.column_stack([np.unique(c, return_inverse=True)[1] for c in F[ok].T]).astype(float)
    for keep in (False, True):
        expected = np.zeros(len(F), dtype=bool)
        expected[ok] = moocore.is_nondominated(ranked, keep_weakly=keep)
        np.testing.assert_array_equal(nondominated(F, keep_duplicates=keep), expected)


def test_nondominated_front_like_data_matches_moocore():
    import moocore

    rng = np.random.default_rng(7)
    F = rng.dirichlet(np.ones(4), 150_000) + 0.3 * rng.random((150_000, 4))
    np.testing.assert_array_equal(nondominated(F), moocore.is_nondominated(F))


def test_duplicates_keep_first_by_default():
    F = [[1, 2], [2, 1], [1, 2], [3, 3], [2, 1]]
    np.testing.assert_array_equal(nondominated(F), [True, True, False, False, False])
    np.testing.assert_array_equal(nondominated(F, keep_duplicates=True), [True, True, True, False, True])


def test_nan_rows_are_excluded_and_never_dominate():
    F = np.array([[np.nan, 0.0], [1.0, 1.0], [0.0, np.nan], [2.0, 2.0]])
    np.testing.assert_array_equal(nondominated(F), [False, True, False, False])
    assert not nondominated(np.full((3, 2), np.nan)).any()


def test_infinities_are_ordered_values():
    inf = np.inf
    for k in (2, 3, 5):
        pad = [0.0] * (k - 2)
        F = np.array([[1, 1, *pad], [inf, -inf, *pad], [inf, 0, *pad], [-inf, 5, *pad], [inf, inf, *pad]])
        np.testing.assert_array_equal(nondominated(F), [True, True, False, True, False])


def test_single_objective_and_edge_shapes():
    np.testing.assert_array_equal(nondominated([[3], [1], [1], [2]]), [False, True, False, False])
    np.testing.assert_array_equal(nondominated([[3], [1], [1]], keep_duplicates=True), [False, True, True])
    assert nondominated(np.empty((0, 3))).shape == (0,)
    np.testing.assert_array_equal(nondominated([[5.0, 1.0]]), [True])


def test_more_objectives_than_moocore_supports():
    rng = np.random.default_rng(0)
    F = rng.integers(0, 3, size=(60, 260)).astype(float)
    F[5] = F[3]
    np.testing.assert_array_equal(nondominated(F), brute_nondominated(F))


@pytest.mark.parametrize("bad, match", [
    (np.zeros(3), "2-D"),
    (np.zeros((3, 0)), "at least one objective"),
    (np.array([["a", "b"]]), "real numbers"),
])
def test_nondominated_rejects_bad_input(bad, match):
    with pytest.raises(ConfigError, match=match):
        nondominated(bad)


# ----------------------------------------------------------------------------- archive
@FAST
@given(F=point_sets(max_k=5, max_n=60), cuts=st.lists(st.integers(0, 60), max_size=6), keep=st.booleans())
def test_archive_equals_one_shot(F, cuts, keep):
    bounds = [0, *sorted(c for c in cuts if c <= len(F)), len(F)]
    archive = ParetoArchive(keep_duplicates=keep)
    for a, b in itertools.pairwise(bounds):
        archive.update(F[a:b])
    expected = np.flatnonzero(brute_nondominated(F, keep))
    np.testing.assert_array_equal(archive.ids, expected)
    if len(expected):
        np.testing.assert_array_equal(archive.front, F[expected])
    assert archive.n_seen == len(F)


def test_archive_duplicates_across_chunks_and_custom_ids():
    archive = ParetoArchive()
    archive.update([[1, 2], [3, 3]], ids_chunk=["a", "b"])
    archive.update([[1, 2], [2, 1], [np.nan, 0]], ids_chunk=["c", "d", "e"])
    assert archive.ids.tolist() == ["a", "d"]
    np.testing.assert_array_equal(archive.front, [[1, 2], [2, 1]])
    keep_all = ParetoArchive(keep_duplicates=True).update([[1, 2]]).update([[1, 2], [0, 5]])
    assert keep_all.ids.tolist() == [0, 1, 2]


def test_archive_rejects_mismatched_chunks():
    archive = ParetoArchive().update([[1.0, 2.0]])
    with pytest.raises(ConfigError, match="3 objectives, the archive has 2"):
        archive.update([[1.0, 2.0, 3.0]])
    with pytest.raises(ConfigError, match="ids_chunk"):
        archive.update([[1.0, 2.0]], ids_chunk=[1, 2])


# ----------------------------------------------------------------------------- hypervolume
def test_hypervolume_known_2d_and_3d():
    # staircase (1,3),(2,2),(3,1) under (4,4): 1*1 + 1*2 + 1*3
    assert hypervolume([[1, 3], [2, 2], [3, 1]], [4, 4]) == pytest.approx(6.0)
    # two 3-D boxes under (2,2,2): 2*1*2 + 1*2*2 - overlap 1*1*2
    assert hypervolume([[0, 1, 0], [1, 0, 0]], [2, 2, 2]) == pytest.approx(6.0)
    # a single box, a dominated and a NaN row add nothing; a row beyond the reference is ignored
    assert hypervolume([[1, 1, 1], [1.5, 1.5, 1.5], [np.nan, 0, 0], [0, 0, 5]], [3, 3, 3]) == pytest.approx(8.0)
    assert hypervolume([[5, 5]], [4, 4]) == 0.0
    assert hypervolume([[1.0], [2.0]], [4.0]) == pytest.approx(3.0)


@FAST
@given(k=st.integers(2, 4), data=st.data())
def test_hypervolume_matches_inclusion_exclusion(k, data):
    P = data.draw(hnp.arrays(np.float64, (data.draw(st.integers(0, 6)), k),
                             elements=st.integers(0, 5).map(float)))
    ref = np.full(k, 5.0)
    assert hypervolume(P, ref) == pytest.approx(union_volume(P, ref), abs=1e-9)


def test_hypervolume_rejects_bad_reference():
    with pytest.raises(ConfigError, match="shape \\(2,\\)"):
        hypervolume([[1, 2]], [3, 3, 3])
    with pytest.raises(ConfigError, match="finite"):
        hypervolume([[1, 2]], [3, np.inf])


# ----------------------------------------------------------------------------- igd
def test_igd_known_values_and_moocore():
    import moocore

    dat = np.array([[3.5, 5.5], [3.6, 4.1], [4.1, 3.2], [5.5, 1.5]])
    ref = np.array([[1, 6], [2, 5], [3, 4], [4, 3], [5, 2], [6, 1]], dtype=float)
    assert igd(dat, ref) == pytest.approx(moocore.igd(dat, ref=ref))
    assert igd_plus(dat, ref) == pytest.approx(moocore.igd_plus(dat, ref=ref))
    assert igd(ref, ref) == 0.0 and igd_plus(ref, ref) == 0.0
    # IGD+ ignores where the approximation is better than the reference front
    assert igd_plus(ref - 1.0, ref) == 0.0


def test_normalised_igd_is_scale_free():
    rng = np.random.default_rng(3)
    A, Z = rng.random((30, 3)), rng.random((20, 3))
    scale, shift = np.array([1.0, 1e3, 1e-3]), np.array([5.0, -2.0, 0.0])
    for f in (igd, igd_plus):
        assert f(A * scale + shift, Z * scale + shift, normalise=True) == pytest.approx(f(A, Z, normalise=True))


# ----------------------------------------------------------------------------- ranking
def test_k_optimality_hand_made():
    F = np.array([
        [1, 1, 1],   # balanced: beaten only where two objectives are dropped -> 1
        [0, 2, 2],   # best in objective 0 only: beaten once one objective is dropped -> 0
        [2, 0, 2],
        [2, 2, 0],
        [3, 3, 3],   # dominated by the first -> -1
    ], dtype=float)
    np.testing.assert_array_equal(k_optimality(F), [1, 0, 0, 0, -1])
    np.testing.assert_array_equal(k_optimality([[1.0, 2.0, 3.0]]), [2])      # alone: M - 1
    np.testing.assert_array_equal(k_optimality([[1.0, 2.0], [1.0, 2.0]]), [1, 1])
    np.testing.assert_array_equal(k_optimality([[np.nan, 0.0], [0.0, 0.0]]), [-1, 1])


@FAST
@given(F=point_sets(max_k=4, max_n=12, specials=False))
def test_k_optimality_matches_dropping_objectives(F):
    np.testing.assert_array_equal(k_optimality(F, block=3), brute_k_optimality(F))


def test_compromise_and_knee():
    F = np.array([[0.0, 1.0], [0.1, 0.1], [0.5, 0.05], [1.0, 0.0], [0.05, 0.6]])
    assert compromise(F) == 1
    assert compromise(F, metric="chebyshev") == 1
    assert compromise(F, weights=[0.0, 1.0]) == 3
    assert compromise(F, reference=[0.0, 1.0]) == 0
    assert knee_point(F) == 1
    with pytest.raises(ConfigError, match="metric"):
        compromise(F, metric="l1")
    with pytest.raises(ConfigError, match="weights"):
        compromise(F, weights=[1.0, -1.0])


def test_crowding_distance():
    F = np.array([[0.0, 3.0], [1.0, 2.0], [2.0, 1.0], [3.0, 0.0], [np.nan, 1.0]])
    d = crowding_distance(F)
    assert np.isinf(d[[0, 3]]).all() and np.isnan(d[4])
    np.testing.assert_allclose(d[[1, 2]], [4 / 3, 4 / 3])


def test_public_surface():
    assert set(pareto.__all__) == {
        "nondominated", "ParetoArchive", "hypervolume", "igd", "igd_plus",
        "k_optimality", "knee_point", "compromise", "crowding_distance"}
