"""NSGA-III on a predictor and the achievement-function refinement (chassisopt.optimise)."""

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.objectives import Constraint, Objective
from chassisopt.optimise import achievement, optimise, reference_directions, refine
from chassisopt.pareto import igd
from chassisopt.problems import DTLZ2, ZDT1


def _exact(model):
    return lambda X: model.evaluate_all(X).Y


def test_reaches_the_zdt1_front_on_the_box_boundary():
    model = ZDT1()
    res = optimise(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")],
                   n_generations=60, rng=0)
    # the Pareto set is x2 = ... = x6 = 0: the lower bound of five variables
    assert np.abs(res.X[:, 1:]).max() < 0.02
    assert igd(res.F, model.exact_front(200)[1]) < 0.01
    assert res.F[:, 0].min() < 0.01 and res.F[:, 0].max() > 0.99  # both ends of the front
    assert ((res.X >= model.space.lower) & (res.X <= model.space.upper)).all()


def test_constraints_on_indexes_and_variables_are_met():
    model = DTLZ2()
    cons = [Constraint("f1", max=0.5), Constraint("x3", min=0.6)]
    res = optimise(_exact(model), model.space, model.index_names, [Objective(n) for n in model.index_names],
                   cons, n_generations=40, rng=1)
    assert res.n_feasible > 0 and len(res.X) > 10
    assert (res.Y[:, 0] <= 0.5).all() and (res.X[:, 2] >= 0.6).all()
    # x3 is a distance variable whose best value 0.5 is cut off: the front presses against x3 = 0.6
    assert np.median(res.X[:, 2]) < 0.65  # a uniform x3 on [0.6, 1] would have the median 0.8


def test_a_target_objective_is_goal_programming():
    model = ZDT1()
    objectives = [Objective("f1", "target", 0.3), Objective("f2")]
    res = optimise(_exact(model), model.space, model.index_names, objectives, n_generations=60, rng=2)
    on_target = np.argmin(res.F[:, 0])
    assert res.F[on_target, 0] < 1e-3
    assert res.Y[on_target, 1] == pytest.approx(1 - np.sqrt(0.3), abs=0.02)


def test_same_seed_same_front():
    model = ZDT1(n_vars=3)
    run = lambda: optimise(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")],
                           n_generations=10, rng=7)
    a, b = run(), run()
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.F, b.F)


def test_seeds_start_the_population():
    model = ZDT1()
    seeds = model.exact_front(30)[0]
    res = optimise(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")],
                   seeds=seeds, n_generations=1, rng=0)
    # one generation cannot reach the front from Sobol designs: it is there because the seeds were
    assert igd(res.F, model.exact_front(200)[1]) < 0.05


def test_refinement_moves_toward_the_aspiration_point_within_the_radius():
    model = ZDT1()
    names = model.index_names
    objectives = [Objective("f1"), Objective("f2")]
    X0 = np.array([[0.4, 0.5, 0.5, 0.5, 0.5, 0.5]])
    z, s = np.array([0.25, 0.4]), np.ones(2)
    res = refine(_exact(model), model.space, names, objectives, X0=X0, reference=z, scale=s, radius=0.2)
    assert res.after[0] < res.before[0] - 0.5  # g falls from 3.25 toward 1
    assert np.abs(res.X - X0).max() <= 0.2 + 1e-12
    free = refine(_exact(model), model.space, names, objectives, X0=X0, reference=z, scale=s)
    # without the radius the distance variables reach their bound and f lands on the front
    assert np.abs(free.X[0, 1:]).max() < 1e-6
    assert free.F[0, 1] == pytest.approx(1 - np.sqrt(free.F[0, 0]), abs=1e-6)
    assert free.after[0] == pytest.approx(achievement(free.F, z, s)[0])


def test_refinement_keeps_the_constraints():
    model = ZDT1()
    cons = [Constraint("f1", min=0.5)]
    X0 = np.array([[0.6, 0.2, 0.2, 0.2, 0.2, 0.2]])
    res = refine(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")], cons, X0=X0,
                 reference=np.zeros(2), scale=np.ones(2))
    assert res.feasible[0] and res.Y[0, 0] >= 0.5 - 1e-6
    assert res.after[0] < res.before[0]


def test_refinement_errors_name_the_argument():
    model = ZDT1()
    with pytest.raises(ConfigError, match="reference must be 2 finite values"):
        refine(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")],
               X0=np.atleast_2d(model.space.reference), reference=[0.0], scale=[1.0, 1.0])
    with pytest.raises(ConfigError, match="radius"):
        refine(_exact(model), model.space, model.index_names, [Objective("f1"), Objective("f2")],
               X0=np.atleast_2d(model.space.reference), reference=[0.0, 0.0], scale=[1.0, 1.0], radius=-1.0)


def test_reference_directions_cover_the_simplex():
    W3 = reference_directions(3, 100)
    assert W3.shape == (91, 3)  # 12 divisions: the largest Das-Dennis lattice of at most 100 points
    np.testing.assert_allclose(W3.sum(axis=1), 1.0)
    W20 = reference_directions(20, 120, rng=0)
    assert W20.shape == (120, 20) and (W20 >= 0).all()
    np.testing.assert_allclose(W20.sum(axis=1), 1.0)
    np.testing.assert_array_equal(W20[:20], np.eye(20))  # every axis is a direction
    with pytest.raises(ConfigError, match="n_directions"):
        reference_directions(5, 3)


def test_many_objectives_run_and_stay_feasible():
    model = DTLZ2(n_vars=14, n_objectives=10)
    res = optimise(_exact(model), model.space, model.index_names, [Objective(n) for n in model.index_names],
                   [Constraint("f1", max=0.8)], n_generations=15, rng=3)
    assert len(res.X) > 0 and (res.Y[:, 0] <= 0.8).all()
    assert res.F.shape[1] == 10


def test_unknown_objective_and_constraint_names_are_reported():
    model = ZDT1()
    with pytest.raises(ConfigError, match="objective 'f3' is not an index"):
        optimise(_exact(model), model.space, model.index_names, [Objective("f3")], n_generations=1)
    with pytest.raises(ConfigError, match="neither an index nor a design variable"):
        optimise(_exact(model), model.space, model.index_names, [Objective("f1")], [Constraint("speed", max=1)],
                 n_generations=1)


def test_a_stalled_front_ends_the_search_early():
    model = ZDT1()
    objectives = [Objective("f1"), Objective("f2")]
    full = optimise(_exact(model), model.space, model.index_names, objectives, n_generations=150, pop_size=40,
                    archive=False, rng=0)
    early = optimise(_exact(model), model.space, model.index_names, objectives, n_generations=150, pop_size=40,
                     archive=False, stall_tolerance=0.01, stall_generations=10, rng=0)
    # predictions: a population of 40 per generation
    assert early.n_candidates < 0.8 * full.n_candidates
    assert igd(early.F, model.exact_front(200)[1]) < 0.02
    with pytest.raises(ConfigError, match="stall_tolerance must be a positive number"):
        optimise(_exact(model), model.space, model.index_names, objectives, n_generations=5, stall_tolerance=-1.0)
