"""Infill rounds (chassisopt.infill): fit, search, choose a batch, run it exactly, measure."""

import itertools

import numpy as np
import pytest

from chassisopt.doe import design_of_experiments
from chassisopt.errors import ConfigError
from chassisopt.infill import (
    InfillState,
    RoundResult,
    StopCriterion,
    infill,
    infill_round,
    kriging_fit,
    start_infill,
    verified_front,
)
from chassisopt.objectives import Constraint, Objective, orient
from chassisopt.pareto import nondominated
from chassisopt.problems import ZDT1

MODEL = ZDT1(n_vars=3)
NAMES = MODEL.index_names
OBJECTIVES = (Objective("f1"), Objective("f2"))
#: small searches keep a round well under a second
FAST = {"n_candidates": 2048, "n_generations": 20, "pop_size": 40}


def evaluate(X):
    ev = MODEL.evaluate_all(X)
    return ev.Y, ev.ok


def _initial(n=16, seed=0):
    X = design_of_experiments(MODEL.space, n, rng=seed).train
    Y, ok = evaluate(X)
    return X, Y, ok


FIT = kriging_fit(MODEL.space, n_restarts=0)


def test_rounds_raise_the_verified_hypervolume():
    X, Y, ok = _initial()
    seen: list[RoundResult] = []
    res = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=12, per_round=4, stop=None,
                 on_round=seen.append, rng=1, **FAST)
    assert res.stopped == "budget" and [r.round for r in res.rounds] == [0, 1, 2] and seen == list(res.rounds)
    assert res.state.n_runs == 28 and res.state.rounds_done == 3
    start = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=1)
    hv = [start.hypervolume] + [r.hypervolume for r in res.rounds]
    assert all(b >= a for a, b in itertools.pairwise(hv)) and hv[-1] > 1.2 * hv[0]
    # the rounds found designs closer to the front (x2 = x3 = 0) than any of the Sobol designs
    front = verified_front(res.state.X, res.state.Y, res.state.ok, MODEL.space, NAMES, OBJECTIVES)
    assert np.abs(res.state.X[front, 1:]).sum(axis=1).min() < 0.2 * np.abs(X[:, 1:]).sum(axis=1).min()
    for r in res.rounds:
        assert r.n_added == 4 and np.isfinite(r.verification_error) and r.seconds > 0
        assert r.n_local <= 3
        np.testing.assert_array_equal(r.Y_added, MODEL.evaluate_all(r.X_added).Y)
    # local steps join the batch (a step that does not move from a run design is left out by the spacing)
    assert any(r.n_local >= 1 for r in res.rounds)


def test_stops_on_the_criterion():
    X, Y, ok = _initial()
    lenient = StopCriterion(hypervolume_gain=100.0, verification_error=1e6)
    res = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=40, per_round=4, stop=lenient,
                 rng=1, **FAST)
    assert res.stopped == "criterion" and len(res.rounds) == 1 and res.rounds[0].stop
    strict = StopCriterion(hypervolume_gain=0.0, verification_error=0.0)  # a gain is never below 0
    res = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=8, per_round=4, stop=strict,
                 rng=1, **FAST)
    assert res.stopped == "budget" and len(res.rounds) == 2 and not any(r.stop for r in res.rounds)


def test_the_last_round_takes_what_is_left_of_the_budget():
    X, Y, ok = _initial()
    res = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=6, per_round=4, stop=None,
                 rng=2, **FAST)
    assert [r.n_added for r in res.rounds] == [4, 2] and res.state.n_runs == 22


def test_same_seed_same_rounds_and_round_by_round_equals_the_loop():
    X, Y, ok = _initial()
    loop = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=8, per_round=4, stop=None,
                  rng=5, **FAST)
    again = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=8, per_round=4, stop=None,
                   rng=5, **FAST)
    np.testing.assert_array_equal(loop.state.X, again.state.X)
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=5)
    for _ in range(2):
        # a fresh state object with the same data: what a study restores from its store after a restart
        state = InfillState(**{k: getattr(state, k) for k in InfillState.__dataclass_fields__})
        result, state = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4,
                                     stop=StopCriterion(0.0, 0.0), **FAST)
    np.testing.assert_array_equal(state.X, loop.state.X)
    np.testing.assert_array_equal(result.X_added, loop.rounds[-1].X_added)
    assert result.hypervolume == loop.rounds[-1].hypervolume
    other = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=8, per_round=4, stop=None,
                   rng=6, **FAST)
    assert not np.array_equal(other.state.X, loop.state.X)


def test_failed_runs_are_kept_as_rows_and_never_fitted():
    X, _, _ = _initial()

    def fails_beyond_half(X):
        Y, ok = evaluate(X)
        bad = X[:, 0] > 0.5
        Y = Y.copy()
        Y[bad] = np.nan
        return Y, ok & ~bad

    Y0, ok0 = fails_beyond_half(X)
    assert (~ok0).any()
    res = infill(fails_beyond_half, X, Y0, ok0, FIT, MODEL.space, NAMES, OBJECTIVES, budget=8, per_round=4,
                 stop=None, rng=3, **FAST)
    st = res.state
    assert st.n_runs == 24 and np.isnan(st.Y[~st.ok]).all() and np.isfinite(st.Y[st.ok]).all()


def test_constraints_bound_the_verified_front():
    X, Y, ok = _initial()
    cons = (Constraint("f1", min=0.3),)
    res = infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, cons, budget=8, per_round=4, stop=None,
                 rng=4, **FAST)
    front = verified_front(res.state.X, res.state.Y, res.state.ok, MODEL.space, NAMES, OBJECTIVES, cons)
    assert front.size and (res.state.Y[front, 0] >= 0.3).all()
    # the surrogates' search kept to the constraint as well: most new designs meet it
    added = np.vstack([r.Y_added for r in res.rounds])
    assert (added[:, 0] >= 0.3 - 0.05).mean() >= 0.75


def test_kriging_fit_warm_starts_from_the_last_length_scales():
    X, Y, _ = _initial(32)
    first, warm = FIT(X, Y, None)
    assert warm["length_scale"].shape == (2, 3)  # per output
    second, _ = FIT(X, Y, warm)
    np.testing.assert_allclose(second.predict(X), Y, atol=1e-3 * np.ptp(Y))
    assert second.n_evaluations_ <= first.n_evaluations_


def test_bad_arguments_are_named():
    X, Y, ok = _initial()
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=0)
    with pytest.raises(ConfigError, match="per_round must be a positive integer, got 0"):
        infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=0)
    with pytest.raises(ConfigError, match="budget must be a positive integer"):
        infill(evaluate, X, Y, ok, FIT, MODEL.space, NAMES, OBJECTIVES, budget=0, per_round=4)
    with pytest.raises(ConfigError, match="no exact run succeeded"):
        start_infill(X, Y, np.zeros(len(X), bool), MODEL.space, NAMES, OBJECTIVES)
    with pytest.raises(ConfigError, match="hypervolume_gain"):
        StopCriterion(hypervolume_gain=-1.0)


def test_a_hypervolume_that_falls_is_never_taken_for_convergence():
    # with many objectives the Monte Carlo estimate of the verified front's hypervolume can come out
    # below the last one; the front only grows, so such a round must not stop the rounds
    import dataclasses

    X, Y, ok = _initial()
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=1)
    inflated = dataclasses.replace(state, hypervolume=1e9)
    loose = StopCriterion(hypervolume_gain=100.0, verification_error=1e9)
    result, _ = infill_round(inflated, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, stop=loose,
                             **FAST)
    assert result.hypervolume_gain < 0 and not result.stop
    # the same round from the true state stops on that loose criterion
    result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, stop=loose, **FAST)
    assert 0 <= result.hypervolume_gain < 100.0 and result.stop


#: 31 objectives of 3 variables, each the squared distance to its own point of the cube: a front at any size
CENTRES = np.random.default_rng(7).random((31, 3))
MANY_NAMES = tuple(f"d{k}" for k in range(31))
MANY_OBJECTIVES = tuple(Objective(n) for n in MANY_NAMES)


def evaluate_many(X):
    Y = ((X[:, None, :] - CENTRES[None, :, :]) ** 2).sum(axis=2)
    return Y, np.ones(len(X), bool)


def test_front_scores_are_what_the_balanced_and_the_mean_pick_reach():
    from chassisopt.infill import front_scores

    N = np.array([[0.0, 1.0, 0.5], [0.4, 0.4, 0.4], [0.9, 0.0, 0.0]])
    assert front_scores(N) == (pytest.approx(0.4), pytest.approx(0.3))
    assert front_scores(np.empty((0, 3))) == (np.inf, np.inf)


def test_at_31_objectives_the_rounds_stop_on_what_the_decision_reaches():
    X = design_of_experiments(MODEL.space, 32, rng=0).train
    Y, ok = evaluate_many(X)
    fast = dict(FAST, n_generations=5)
    fit = kriging_fit(MODEL.space, n_restarts=0, hyperparameters="shared")
    # no hypervolume can stop these rounds (a gain is never below 0): the decision's scores do
    lenient = StopCriterion(hypervolume_gain=0.0, verification_error=1e6, score_gain=1.0)
    res = infill(evaluate_many, X, Y, ok, fit, MODEL.space, MANY_NAMES, MANY_OBJECTIVES, budget=12, per_round=4,
                 stop=lenient, rng=1, **fast)
    first = res.rounds[0]
    assert res.stopped == "criterion" and len(res.rounds) == 1 and first.stop
    assert np.isfinite([first.balanced_score, first.mean_score]).all() and 0 <= first.score_gain < 1.0
    assert "balanced" in first.to_text() and "hypervolume" not in first.to_text()
    # so does the line `run` prints: no hypervolume estimate, which is 0 to its resolution at 31 objectives
    from chassisopt.report.text import round_line
    from chassisopt.study.rounds import _round_info

    assert first.hypervolume_estimated
    line = round_line(_round_info(first))
    assert "hypervolume" not in line and f"decision scores {first.balanced_score:+.4f} balanced" in line
    # the scores are those of the verified front, on the objectives normalised by the initial one
    from chassisopt.infill import front_scores

    st = res.state
    rows = verified_front(st.X, st.Y, st.ok, MODEL.space, MANY_NAMES, MANY_OBJECTIVES)
    N = (st.Y[rows] - st.lower) / (st.upper - st.lower)
    assert front_scores(N) == (first.balanced_score, first.mean_score)
    # with the decision's aim (a reference design's values as aspiration point and scales) the scores are
    # what the balanced and the mean pick reach among the rounds' designs: the least largest and least mean
    # loss against the reference, the negative of the decision's improvements / 100
    from chassisopt.decide import choose_design, improvements
    from chassisopt.infill import Aim

    z = orient(Y[:1], MANY_NAMES, MANY_OBJECTIVES)[0]
    aimed = infill(evaluate_many, X, Y, ok, fit, MODEL.space, MANY_NAMES, MANY_OBJECTIVES, budget=8, per_round=4,
                   stop=StopCriterion(verification_error=1e6, score_gain=0.0), rng=1, aim=Aim(z, np.abs(z)), **fast)
    st, r = aimed.state, aimed.rounds[-1]
    added = st.Y[st.n_initial:]
    imp = improvements(added, Y[0], MANY_NAMES, MANY_OBJECTIVES)
    for pick, score in (("balanced", r.balanced_score), ("mean", r.mean_score)):
        chosen = choose_design(added, orient(added, MANY_NAMES, MANY_OBJECTIVES), Y[0], MANY_NAMES, MANY_OBJECTIVES,
                               pick=pick)
        best = imp[chosen].min() if pick == "balanced" else imp[chosen].mean()
        assert r.scored_on_aim and score == pytest.approx(-best / 100, rel=1e-9)
    # the first round is measured from no design of a round: it cannot stop them, and its line says so
    first = aimed.rounds[0]
    assert first.score_gain == np.inf and not first.stop
    assert "the first round with such a design, so it cannot stop the rounds" in round_line(_round_info(first))
    # a score never rises, so a criterion of 0 spends the budget
    strict = StopCriterion(hypervolume_gain=1.0, verification_error=1e6, score_gain=0.0)
    res = infill(evaluate_many, X, Y, ok, fit, MODEL.space, MANY_NAMES, MANY_OBJECTIVES, budget=8, per_round=4,
                 stop=strict, rng=1, **fast)
    assert res.stopped == "budget" and len(res.rounds) == 2 and not any(r.stop for r in res.rounds)
    scores = [(r.balanced_score, r.mean_score) for r in res.rounds]
    assert all(b[0] <= a[0] and b[1] <= a[1] for a, b in itertools.pairwise(scores))


def test_a_share_of_the_batch_lands_where_the_decision_aims():
    from chassisopt.infill import Aim
    from chassisopt.optimise import achievement

    X, Y, ok = _initial()
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=1)
    # an aspiration on the exact front (f2 = 1 - sqrt(f1)) far from the Sobol designs' best
    aim = Aim(np.array([0.36, 0.4]), np.array([1.0, 1.0]))
    best_before = achievement(Y[ok], aim.reference, aim.scale).min()
    scores = {}
    for share in (0.0, 0.5):
        result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, aim=aim,
                                 aim_share=share, **FAST)
        scores[share] = achievement(result.Y_added, aim.reference, aim.scale).min()
    assert scores[0.5] < 0.05 and scores[0.5] < best_before - 0.1
    assert scores[0.5] < scores[0.0]
    with pytest.raises(ConfigError, match="aim_share must be in"):
        infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, aim_share=1.5)
    with pytest.raises(ConfigError, match="infill.Aim: reference"):
        Aim(np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    with pytest.raises(ConfigError, match="augment must be a number >= 0, got -1"):
        Aim(np.array([0.0, 1.0]), np.array([1.0, 1.0]), augment=-1)


def test_two_aims_share_the_aimed_designs():
    from chassisopt.infill import Aim
    from chassisopt.optimise import achievement

    X, Y, ok = _initial()
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=1)
    # two aspirations on the exact front (f2 = 1 - sqrt(f1)), each far from the Sobol designs' best
    aims = (Aim(np.array([0.36, 0.4]), np.array([1.0, 1.0])), Aim(np.array([0.04, 0.8]), np.array([1.0, 1.0])))
    before = [achievement(Y[ok], aim.reference, aim.scale).min() for aim in aims]
    result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=5, aim=aims,
                             aim_share=0.4, **FAST)
    best = [achievement(result.Y_added, aim.reference, aim.scale).min() for aim in aims]
    # one aimed design each lands near its aspiration, far nearer than the Sobol designs (0.46 and 0.35 here;
    # the aimed ones 0.011 and 0.097: at f1 = 0.04 the front's square root is steep for 16 runs' surrogates)
    for j in range(2):
        assert best[j] < 0.12 and best[j] < before[j] - 0.2


def test_a_front_of_one_design_does_not_scale_the_objectives():
    from chassisopt.objectives import Constraint

    X, Y, ok = _initial()
    best = int(np.argmin(Y[:, 0] + Y[:, 1]))
    # constraints only that design meets: the verified front is that design alone
    tight = (Constraint(NAMES[0], max=float(Y[best, 0])), Constraint(NAMES[1], max=float(Y[best, 1])))
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, tight, rng=1)
    np.testing.assert_allclose(state.lower, Y[ok].min(axis=0))
    np.testing.assert_allclose(state.upper, Y[ok].max(axis=0))


def test_a_front_of_fewer_designs_than_objectives_does_not_scale_them():
    from chassisopt.objectives import Constraint
    from chassisopt.problems import problem

    model = problem("dtlz2")
    names = list(model.index_names)
    objectives = [Objective(n) for n in names]
    X = design_of_experiments(model.space, 64, rng=3).train
    ev = model.evaluate_all(X)
    Y, ok = ev.Y, ev.ok
    order = np.argsort(Y.sum(axis=1))
    # constraints that two designs meet: two designs cannot give three objectives a range each
    limits = tuple(Constraint(n, max=float(Y[order[:2], j].max())) for j, n in enumerate(names))
    assert ((Y <= Y[order[:2]].max(axis=0)).all(axis=1)).sum() == 2
    state = start_infill(X, Y, ok, model.space, names, objectives, limits, rng=1)
    np.testing.assert_allclose(state.lower, Y[ok].min(axis=0))
    np.testing.assert_allclose(state.upper, Y[ok].max(axis=0))
    # with every design feasible, the front itself scales them
    state = start_infill(X, Y, ok, model.space, names, objectives, rng=1)
    front = Y[nondominated(Y)]
    np.testing.assert_allclose(state.lower, front.min(axis=0))


def test_a_constraint_margin_keeps_the_aimed_designs_inside_the_threshold():
    from chassisopt.infill import Aim
    from chassisopt.objectives import Constraint

    X, Y, ok = _initial()
    limit = (Constraint("f1", max=0.3),)
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, limit, rng=1)
    # an aspiration beyond the threshold: the aimed designs lean on f1 <= 0.3
    aim = Aim(np.array([0.5, 0.0]), np.array([1.0, 1.0]))
    f1 = {}
    for margin in (0.0, 0.2):
        result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, limit, per_round=4, aim=aim,
                                 aim_share=0.5, constraint_margin=margin, **FAST)
        aimed = slice(result.n_local, result.n_local + 2)
        f1[margin] = result.Y_predicted[aimed, 0]
    # a refinement that cannot reach the tighter threshold keeps its start (a verified design, inside 0.3)
    assert (f1[0.2] <= 0.3 * 0.8 + 1e-6).any() and (f1[0.2] <= 0.3 + 1e-6).all()
    assert f1[0.0].max() > 0.3 * 0.8  # without it they go up to the threshold itself
    with pytest.raises(ConfigError, match="constraint_margin must be in"):
        infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, limit, per_round=4, constraint_margin=1.5)


def test_the_global_designs_stay_within_the_trust_radius_of_the_verified_front():
    X, Y, ok = _initial()
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=2)
    front_U = MODEL.space.to_unit(X[verified_front(X, Y, ok, MODEL.space, NAMES, OBJECTIVES)])

    def farthest(radius):
        result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=6, aim_share=0.0,
                                 local_radius=0.05, trust_radius=radius, **FAST)
        U = MODEL.space.to_unit(result.X_added)
        return np.abs(U[:, None, :] - front_U[None]).max(axis=2).min(axis=1).max()

    # the Sobol designs' front has 2 designs here; 49 of the 117 designs of the predicted front lie within 0.2
    assert farthest(0.2) <= 0.2 + 1e-9
    assert farthest(1.0) > 0.3  # anywhere: the predicted front reaches beyond the runs
    with pytest.raises(ConfigError, match="trust_radius must be in"):
        infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, trust_radius=0.0)


def test_the_coverage_batch_fills_the_largest_gap_of_the_verified_front():
    # the verified front: ZDT1's own, f2 = 1 - sqrt(f1), every 0.05 in f2 from 1 to 0.6 and at 0.025 and 0;
    # one gap, between f1 = 0.16 and 0.9, about 0.9 long (the objectives span 0-1)
    f1 = np.concatenate([np.linspace(0.0, 0.4, 9) ** 2, [0.95**2, 1.0]])
    X_front = np.column_stack([f1, np.zeros((len(f1), 2))])
    X0, _, _ = _initial()
    X = np.vstack([X_front, X0])
    Y, ok = evaluate(X)
    state = start_infill(X, Y, ok, MODEL.space, NAMES, OBJECTIVES, rng=3)
    for batch in ("coverage", "volume"):
        result, _ = infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=3, aim_share=0.0,
                                 batch=batch, trust_radius=1.0, **FAST)
        added = result.Y_added[:, 0]
        if batch == "coverage":
            assert result.n_local == 0
            # the three designs in the gap, none on another
            assert ((added > 0.16) & (added < 0.9)).all() and np.diff(np.sort(added)).min() > 0.05, added
        else:
            assert result.n_local >= 1
    with pytest.raises(ConfigError, match="batch must be 'volume' or 'coverage'"):
        infill_round(state, evaluate, FIT, MODEL.space, NAMES, OBJECTIVES, per_round=4, batch="spread")


def test_pick_scores_count_what_the_decision_counts():
    from chassisopt.infill import Aim, pick_scores

    X = np.array([[0.1, 0.2, 0.3], [0.5, 0.5, 0.5], [0.9, 0.1, 0.4]])
    Y = np.array([[1.0, 2.0, 3.0], [0.5, 2.5, 2.0], [2.0, 1.0, 2.5]])
    names, objectives = ("a", "b", "c"), (Objective("a"), Objective("b"), Objective("c"))
    z, scale = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0])
    # rows 1: only the rounds' designs count, never the initial runs (here the reference, loss 0)
    loss = (Y[1:] - z) / scale
    assert pick_scores(Aim(z, scale), X, Y, np.ones(3, bool), 1, MODEL.space, names, objectives) == \
        (pytest.approx(loss.max(axis=1).min()), pytest.approx(loss.mean(axis=1).min()))
    # an objective the decision leaves out (a target, a reference value of 0) does not count
    kept = np.array([True, False, True])
    assert pick_scores(Aim(z, scale, scored=kept), X, Y, np.ones(3, bool), 1, MODEL.space, names, objectives)[0] == \
        pytest.approx(loss[:, kept].max(axis=1).min())


def test_a_round_stored_without_scores_still_prints():
    from chassisopt.report.text import round_line

    line = round_line({"round": 0, "n_added": 4, "n_ok": 4, "n_runs": 20, "hypervolume": 0.5, "hypervolume_gain": 0.1,
                       "hypervolume_estimated": True, "verification_error": 1.0, "stop": False, "seconds": 2.0})
    assert "verified-front hypervolume 0.5000" in line
