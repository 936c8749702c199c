"""Reduction, search, verification and decision stages as plain functions."""

import numpy as np
import pytest

from chassisopt import DesignSpace, Variable
from chassisopt.decide import choose_design, complete_table, decide, improvement_table
from chassisopt.errors import ConfigError
from chassisopt.objectives import Constraint, Objective, orient
from chassisopt.pareto import nondominated
from chassisopt.reduce import reduce_indexes
from chassisopt.search import InfeasibleError, search
from chassisopt.verify import compare_verified, select_for_verification


def test_reduction_keeps_a_conflicting_pair_and_drops_one_of_a_duplicated_pair():
    rng = np.random.default_rng(0)
    a = rng.random(300)
    F = np.column_stack([a, 1 - a, a ** 3 + 0.001 * rng.random(300), rng.random(300)])
    red = reduce_indexes(F, ["a", "conflict", "dup", "free"])
    assert "a" in red.kept and "conflict" in red.kept and "free" in red.kept
    assert "dup" not in red.kept and red.represented_by == {"dup": "a"}
    assert red.conflicting[0][:2] == ("a", "conflict") and red.conflicting[0][2] == pytest.approx(-1.0)


def test_reduction_never_drops_a_kept_name():
    a = np.linspace(0, 1, 50)
    red = reduce_indexes(np.column_stack([a, 2 * a]), ["x", "y"], keep=["y"])
    assert red.kept == ("y",) and red.represented_by == {"x": "y"}


def test_orientation():
    Y = np.array([[1.0, 2.0, 3.0]])
    F = orient(Y, ["a", "b", "c"], [Objective("a"), Objective("b", "max"), Objective("c", "target", 2.5, 0.1)])
    np.testing.assert_allclose(F, [[1.0, -2.0, 0.4]])


SPACE = DesignSpace((Variable("x", 0.0, 1.0, 0.5), Variable("y", 0.0, 1.0, 0.5)))


def _predict(X):
    return np.column_stack([X[:, 0], 1 - X[:, 0] ** 2 + X[:, 1], X[:, 1]])


def test_search_finds_the_analytic_front_and_applies_constraints():
    res = search(_predict, SPACE, ["f1", "f2", "g"], [Objective("f1"), Objective("f2")],
                 [Constraint("g", max=0.5), Constraint("x", min=0.1)], n=2 ** 14, chunk=4096, rng=1)
    # the front of (x, 1 - x^2 + y) is y = 0 over x in [0.1, 1]
    assert np.median(res.X[:, 1]) < 0.01 and res.X[:, 1].max() < 0.1
    assert res.X[:, 0].min() >= 0.1
    np.testing.assert_allclose(res.F[:, 1], 1 - res.X[:, 0] ** 2 + res.X[:, 1])
    assert nondominated(res.F).all()
    # the streamed archive equals a one-shot filter over the feasible candidates
    assert 0 < res.n_feasible < res.n_candidates
    assert res.cloud_X.shape[0] > 1000


def test_empty_feasible_set_says_which_constraints_bind_and_by_how_much():
    with pytest.raises(InfeasibleError) as info:
        search(_predict, SPACE, ["f1", "f2", "g"], [Objective("f1")],
               [Constraint("g", max=-0.2), Constraint("f1", max=0.5)], n=4096, rng=1)
    msg = str(info.value)
    assert "g violated by 100.0 % of the candidates" in msg
    inf = info.value.infeasibility
    # g >= 0 everywhere: it must relax by 0.2 (up to the sampling) to admit a candidate
    assert inf.relax_alone[0] == pytest.approx(0.2, abs=1e-3)
    assert inf.relax_alone[1] == np.inf


def _sets(seed=3):
    # a cheap linear surrogate for the constrained index and kriging with one length scale per output
    from chassisopt.surrogates import SurrogateSet, make_surrogate
    rng = np.random.default_rng(seed)
    X = rng.random((60, 2))
    Y = np.column_stack([X[:, 0], 1 - X[:, 0] ** 2 + X[:, 1], np.sin(3 * X[:, 1]) + X[:, 0], X[:, 1]])
    lin = make_surrogate("linear").fit(X, Y, lower=SPACE.lower, upper=SPACE.upper)
    kr = make_surrogate("kriging", hyperparameters="per_output", n_restarts=0).fit(
        X, Y, lower=SPACE.lower, upper=SPACE.upper)
    return SurrogateSet({"kriging": kr, "linear": lin}, [("kriging", 0), ("kriging", 1), ("kriging", 2),
                                                         ("linear", 3)], names=["f1", "f2", "h", "g"])


class _Counting:
    """A SurrogateSet's predict that counts the rows predicted for each output."""

    def __init__(self, sset):
        self.sset, self.rows = sset, np.zeros(sset.n_outputs_, int)

    def __call__(self, X, outputs=None):
        self.rows[list(range(self.sset.n_outputs_)) if outputs is None else list(outputs)] += len(X)
        return self.sset.predict(X, outputs=outputs)


def test_a_staged_search_finds_the_same_front_predicting_only_what_the_constraints_leave():
    sset = _sets()
    # the linear output first, then each kriging length-scale group
    assert sset.output_stages()[0] == [3] and sorted(sum(sset.output_stages(), [])) == [0, 1, 2, 3]
    args = (SPACE, list(sset.names), [Objective("f1"), Objective("f2")],
            [Constraint("g", max=0.3), Constraint("h", max=1.0), Constraint("x", min=0.1)])
    full, staged = _Counting(sset), _Counting(sset)
    a = search(full, *args, n=2 ** 13, chunk=2048, rng=1, cloud=64)
    b = search(staged, *args, n=2 ** 13, chunk=2048, rng=1, cloud=64, stages=sset.output_stages())
    assert a.n_feasible == b.n_feasible and 0 < b.n_feasible < b.n_candidates
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_allclose(b.Y, a.Y, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.cloud_Y, a.cloud_Y, rtol=1e-9, atol=1e-12)
    # g (max 0.3) is predicted for the candidates with x >= 0.1, h for those that also meet g,
    # and f1, f2 (objectives only) for the feasible ones and the cloud
    n_cloud = len(b.cloud_X)
    assert full.rows.tolist() == [2 ** 13] * 4
    assert n_cloud == 64
    assert staged.rows[3] < 0.95 * 2 ** 13 + n_cloud and staged.rows[2] < 0.4 * 2 ** 13 + n_cloud
    assert staged.rows[0] == staged.rows[1] == b.n_feasible + n_cloud


def test_a_staged_search_that_finds_nothing_feasible_says_the_same_as_a_full_one():
    sset = _sets()
    args = (SPACE, list(sset.names), [Objective("f1")], [Constraint("g", max=-0.2), Constraint("f1", max=0.5)])
    with pytest.raises(InfeasibleError) as full:
        search(sset.predict, *args, n=4096, rng=1)
    with pytest.raises(InfeasibleError) as staged:
        search(sset.predict, *args, n=4096, rng=np.random.default_rng(1), stages=sset.output_stages())
    with pytest.raises(InfeasibleError) as again:
        search(sset.predict, *args, n=4096, rng=1, stages=sset.output_stages())
    assert str(staged.value) == str(again.value) == str(full.value)


def test_unknown_constraint_name_suggests():
    with pytest.raises(ConfigError, match="did you mean 'f1'"):
        search(_predict, SPACE, ["f1", "f2", "g"], [Objective("f1")], [Constraint("f11", max=1)], n=16)


def test_selection_covers_the_front_and_keeps_extremes():
    t = np.linspace(0, 1, 1000)
    F = np.column_stack([t, 1 - np.sqrt(t)])
    rows = select_for_verification(F, 20)
    assert len(rows) == 20 and 0 in rows and 999 in rows
    gaps = np.diff(np.sort(F[rows, 0]))
    assert gaps.max() < 0.15
    np.testing.assert_array_equal(select_for_verification(F[:10], 20), np.arange(10))


def test_verification_metrics():
    Yp = np.array([[1.0, 2.0], [2.0, 1.0], [3.0, 3.0]])
    Ye = np.array([[1.1, 2.0], [2.0, 1.0], [np.nan, np.nan]])
    ver = compare_verified(Yp, Ye, np.array([True, True, False]), ["a", "b"], Ye)
    np.testing.assert_allclose(ver.mean_error, [100 * 0.1 / 1.1 / 2, 0.0])
    assert ver.still_nondominated == 1.0 and ver.front.tolist() == [True, True, False]


def test_improvement_table_and_choice():
    names = ["c.acc", "c.force", "j.roll"]
    objectives = [Objective("c.acc"), Objective("c.force"), Objective("j.roll", "target", 3.2)]
    y_ref = np.array([10.0, 100.0, 3.2])
    Y = np.array([[9.0, 101.0, 3.3], [7.0, 102.0, 3.2], [9.5, 95.0, 3.0]])
    table = improvement_table(Y[0], y_ref, names, objectives)
    np.testing.assert_allclose(table.delta, [-10.0, 1.0, 100 * 0.1 / 3.2])
    assert table.average_improvement == pytest.approx((10 - 1) / 2)
    F = orient(Y, names, objectives)
    assert choose_design(Y, F, y_ref, names, objectives, pick="mean") == 1      # mean improvements 4.5, 14, 5
    assert choose_design(Y, F, y_ref, names, objectives, pick="balanced") == 2  # worst improvements -1, -2, 5
    assert choose_design(Y, F, y_ref, names, objectives, pick="index", index="c.force") == 2
    text = table.to_text()
    assert "Goal programming" in text and "-10.0%" in text
    assert f"mean |variation| over 1 targets: {100 * 0.1 / 3.2:.1f} %" in text


def test_aggregate_picks_weigh_the_indexes_the_reduction_dropped():
    # kept: c.acc, c.force; dropped: p.acc (represented by c.acc), with exact values for every design
    kept = [Objective("c.acc"), Objective("c.force")]
    every_obj = [*kept, Objective("p.acc")]
    y_ref = np.array([10.0, 100.0, 20.0])
    Y_all = np.array([[9.0, 95.0, 21.0],    # best on the kept objectives (-10 %, -5 %), +5 % on p.acc
                      [9.5, 98.0, 19.0],    # dominated on the kept ones, but better everywhere (-5 %, -2 %, -5 %)
                      [8.0, 103.0, 19.6]])  # -20 %, +3 %, -2 %
    X = np.array([[0.1], [0.2], [0.3]])
    ok = np.ones(3, bool)
    args = (X, Y_all[:, :2], ok, y_ref[:2], ["c.acc", "c.force"], ["k"], kept)
    every = (Y_all, y_ref, ["c.acc", "c.force", "p.acc"], every_obj, {"p.acc": "c.acc"})
    # on the kept objectives alone design 1 is dominated and the balanced pick is design 0
    assert decide(*args, pick="balanced").chosen_row == 0
    dec = decide(*args, pick="balanced", every=every)
    assert dec.chosen_row == 1 and dec.worse == 0 and dec.worst_index is None
    assert dec.chosen_k_optimality == -1 and dec.max_k_optimality >= 0
    # the mean over every objective: design 2 (mean 6.33 %) against design 0's 3.33 % and design 1's 4.0 %
    assert decide(*args, pick="mean", every=every).chosen_row == 2
    assert decide(*args, pick="mean", every=every).balanced_row == 1


def test_the_printed_table_shows_every_threshold_whole_and_small_changes_unrounded():
    names = ["pothole_40.travel_max", "pothole_80.travel_max", "pothole_40.tyre_force_rms"]
    objectives = [Objective(n) for n in names]
    constraints = [Constraint("pothole_40.travel_max", max=0.0405), Constraint("pothole_80.travel_max", max=0.01775)]
    y_ref = np.array([0.04271, 0.01700, 1000.0])
    y = np.array([0.04006, 0.0170102, 990.0])
    table = complete_table(y, y_ref, names, objectives, {"pothole_80.travel_max": "pothole_40.tyre_force_rms"},
                           constraints, {n: "m" for n in names[:2]})
    text = table.to_text()
    row = next(line for line in text.splitlines() if line.startswith("pothole_80 "))
    assert "represented by pothole_40.tyre_force_rms; constraint <= 0.01775" in row
    assert "+0.06%" in row and row.rstrip().endswith("worse <-")  # 0.06 %, not +0.1 %
    assert "objective; constraint <= 0.0405 " in text


def test_improvement_table_of_targets_only_says_so():
    objectives = [Objective("j.roll", "target", 3.2), Objective("j.beta", "target", -1.4)]
    table = improvement_table(np.array([3.0, -1.5]), np.array([3.2, -1.4]), ["j.roll", "j.beta"], objectives)
    text = table.to_text()
    assert "nan" not in text
    assert "every objective is a goal-programming target" in text
    mean = (100 * 0.2 / 3.2 + 100 * 0.1 / 1.4) / 2
    assert f"mean |variation| over 2 targets: {mean:.1f} %, largest {100 * 0.1 / 1.4:.1f} %" in text
