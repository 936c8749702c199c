"""The minimum-sensitivity robustness check: gradients, bounds, Monte Carlo, robust levels."""

from __future__ import annotations

import io

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.problems import LinearQuarterCar
from chassisopt.robust import (
    MonteCarloCheck,
    Robustness,
    auto_level,
    check_front,
    monte_carlo_check,
    robust_levels,
    robustness,
    sensitivity,
)
from chassisopt.space import DesignSpace, Variable


def smooth(X):
    x0, x1 = X[:, 0], X[:, 1]
    return np.column_stack([np.sin(x0) * x1**2, np.exp(0.3 * x0 * x1), x0 + 2 * x1])


def smooth_gradient(X):
    x0, x1 = X[:, 0], X[:, 1]
    e = np.exp(0.3 * x0 * x1)
    return np.stack([
        np.column_stack([np.cos(x0) * x1**2, 2 * np.sin(x0) * x1]),
        np.column_stack([0.3 * x1 * e, 0.3 * x0 * e]),
        np.column_stack([np.ones_like(x0), 2 * np.ones_like(x0)]),
    ], axis=1)  # (n, k, d)


class Counting:
    def __init__(self, f):
        self.f, self.shapes, self.rows = f, [], []

    def __call__(self, X):
        self.shapes.append(X.shape)
        self.rows.append(X.copy())
        return self.f(X)


SPACE = DesignSpace((Variable("a", 0.0, 2.0, 1.0), Variable("b", -1.0, 3.0, 0.0)))


def test_gradients_of_a_known_function():
    X = np.random.default_rng(0).uniform([0.2, -0.5], [1.8, 2.5], size=(20, 2))
    tol = np.array([0.01, 0.05])
    r = sensitivity(smooth, X, tol, bounds=SPACE)
    assert isinstance(r, Robustness)
    assert r.gradients.shape == (20, 3, 2) and r.deviation.shape == (20, 3)
    assert r.index.shape == (20,) and r.robust.shape == (20,) and r.robust.dtype == bool
    np.testing.assert_allclose(r.gradients, smooth_gradient(X), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(r.deviation, (np.abs(smooth_gradient(X)) * tol).sum(axis=2), rtol=1e-6)
    np.testing.assert_allclose(r.first_order_std,
                               np.sqrt(((smooth_gradient(X) * tol) ** 2).sum(axis=2) / 3), rtol=1e-6)
    # without bounds: central differences everywhere, same answer
    np.testing.assert_allclose(sensitivity(smooth, X, tol).gradients, smooth_gradient(X), rtol=1e-6, atol=1e-8)


def test_one_batched_predict_call():
    X = np.random.default_rng(1).uniform([0, -1], [2, 3], size=(7, 2))
    f = Counting(smooth)
    sensitivity(f, X, 0.01, bounds=SPACE, reference=smooth(X))
    assert f.shapes == [(7 * 2 * 2, 2)]
    f = Counting(smooth)
    sensitivity(f, X, 0.01, bounds=SPACE)  # the spread needs f(X): one more call with X
    assert f.shapes == [(28, 2), (7, 2)]


def test_bounds_give_one_sided_differences():
    quad = Counting(lambda X: X**2)
    X = np.array([[2.0, -1.0], [0.0, 3.0], [1.0, 1.0]])  # corners and the centre
    h = 0.01
    r = sensitivity(quad, X, 0.1, bounds=SPACE, step=h, reference=[[0, 0], [1, 1]])
    P = quad.rows[0]
    assert (P >= SPACE.lower).all() and (P <= SPACE.upper).all()
    g = r.gradients[:, [0, 1], [0, 1]]  # d(x_i^2)/dx_i
    # on an upper bound (x_i - h, x_i): 2 x - h; on a lower bound (x_i, x_i + h): 2 x + h; inside: exact 2 x
    np.testing.assert_allclose(g, [[2 * 2.0 - h, 2 * -1.0 + h], [0.0 + h, 2 * 3.0 - h], [2.0, 2.0]], rtol=1e-9)
    assert (r.gradients[:, 0, 1] == 0).all() and (r.gradients[:, 1, 0] == 0).all()
    # a linear function is exact on the bounds too
    lin = sensitivity(lambda X: X @ np.array([[1.5], [-2.0]]), X, 0.1, bounds=SPACE, normalise="value")
    np.testing.assert_allclose(lin.gradients[:, 0, :], np.broadcast_to([1.5, -2.0], (3, 2)), rtol=1e-10)
    # a step larger than the range still works (clipped to the whole range)
    big = sensitivity(lambda X: X @ np.array([[1.5], [-2.0]]), X, 0.1, bounds=SPACE, step=10.0,
                      normalise="value")
    np.testing.assert_allclose(big.gradients[:, 0, :], lin.gradients[:, 0, :], rtol=1e-12)


def test_relative_tolerance_and_normalisation():
    X = np.array([[0.5, 0.0], [1.5, 2.0]])
    A = np.array([[1.0, 0.5], [-2.0, 1.0]])  # f = X @ A: gradients A.T
    f = lambda X: X @ A
    r = sensitivity(f, X, [0.05, 0.01], bounds=SPACE, relative=True)
    tol = np.array([0.05 * 2.0, 0.01 * 4.0])
    np.testing.assert_allclose(r.tolerance, tol)
    dev = np.abs(A.T) @ tol
    np.testing.assert_allclose(r.deviation, np.broadcast_to(dev, (2, 2)), rtol=1e-9)
    spread = np.abs(f(X)[1] - f(X)[0])
    np.testing.assert_allclose(r.normalised, np.broadcast_to(dev / spread, (2, 2)), rtol=1e-9)
    np.testing.assert_allclose(r.index, (dev / spread).max(), rtol=1e-9)
    mean = sensitivity(f, X, [0.05, 0.01], bounds=SPACE, relative=True, aggregate="mean")
    np.testing.assert_allclose(mean.index, (dev / spread).mean(), rtol=1e-9)
    value = sensitivity(f, X, [0.05, 0.01], bounds=SPACE, relative=True, normalise="value")
    np.testing.assert_allclose(value.normalised, dev / np.abs(f(X)), rtol=1e-9)
    # the robust flag follows the level
    level = float(value.index.mean())
    flagged = sensitivity(f, X, [0.05, 0.01], bounds=SPACE, relative=True, normalise="value", level=level)
    np.testing.assert_array_equal(flagged.robust, value.index <= level)
    assert flagged.n_robust == 1
    # an exact variable (zero tolerance) adds nothing
    exact = sensitivity(f, X, [0.05, 0.0], bounds=SPACE, relative=True)
    np.testing.assert_allclose(exact.deviation, np.broadcast_to(np.abs(A.T)[:, 0] * 0.1, (2, 2)), rtol=1e-9)


def test_nan_predictions_are_not_robust():
    f = lambda X: np.where(X[:, :1] > 1.5, np.nan, X[:, :1])
    r = sensitivity(f, [[0.5, 0.0], [1.9, 0.0]], 0.01, bounds=SPACE, reference=[[0.0], [1.0]])
    assert r.robust.tolist() == [True, False] and np.isnan(r.index[1])


def test_monte_carlo_linear_worst_case_and_std():
    A = np.array([[1.0, -0.5], [2.0, 0.25]])  # two indexes
    f = lambda X: X @ A
    X = np.array([[1.0, 1.0], [0.5, 0.0]])
    tol = np.array([0.02, 0.1])
    r = sensitivity(f, X, tol, bounds=SPACE, normalise="value")
    mc = monte_carlo_check(f, X, tol, n_samples=40_000, rng=3, bounds=SPACE)
    assert isinstance(mc, MonteCarloCheck) and mc.std.shape == (2, 2) and mc.n_samples == 40_000
    # the first-order worst case is the exact bound for a linear predictor: MC reaches it from below
    assert (mc.max_deviation <= r.deviation * (1 + 1e-12)).all()
    np.testing.assert_allclose(mc.max_deviation, r.deviation, rtol=0.02)
    np.testing.assert_allclose(mc.std, r.first_order_std, rtol=0.02)
    np.testing.assert_allclose(mc.mean_shift, 0.0, atol=0.02 * r.deviation.max())
    # seeded: reproducible
    again = monte_carlo_check(f, X, tol, n_samples=40_000, rng=3, bounds=SPACE)
    np.testing.assert_array_equal(again.std, mc.std)


def test_monte_carlo_quadratic_std_matches_gradient_estimate():
    Q = np.array([[2.0, 0.6], [0.6, 1.0]])
    f = lambda X: np.einsum("ni,ij,nj->n", X, Q, X)[:, None] + X[:, :1]
    X = np.array([[1.0, 1.0], [1.5, 2.0], [0.3, -0.7]])
    tol = np.array([0.02, 0.03])
    r = sensitivity(f, X, tol, bounds=SPACE, normalise="value")
    np.testing.assert_allclose(r.gradients[:, 0, :], 2 * X @ Q + [1.0, 0.0], rtol=1e-7)
    mc = monte_carlo_check(f, X, tol, n_samples=20_000, rng=np.random.default_rng(5), bounds=SPACE)
    # second-order terms are O(tol²): the std agrees within sampling (1 %) plus a little
    np.testing.assert_allclose(mc.std, r.first_order_std, rtol=0.03)
    assert (mc.max_deviation <= r.deviation * 1.05).all()


def test_robust_levels_restrict_the_front():
    F = np.array([[1.0, 5.0], [2.0, 3.0], [3.0, 2.0], [5.0, 1.0]])  # a front
    index = np.array([0.01, 0.2, 0.05, 0.5])
    masks = robust_levels(F, index, [0.0, 0.05, 0.3, 1.0])
    assert masks.shape == (4, 4)
    assert masks.tolist() == [
        [False, False, False, False],
        [True, False, True, False],
        [True, True, True, False],
        [True, True, True, True],
    ]
    # on a larger candidate set: a design dominated only by non-robust ones joins the robust front
    G = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    masks = robust_levels(G, np.array([0.9, 0.01, 0.01]), [0.1, 1.0])
    assert masks.tolist() == [[False, True, False], [True, False, False]]
    # a Robustness object works as well
    r = sensitivity(lambda X: X, [[0.5, 0.0], [1.5, 2.0]], 0.01, bounds=SPACE)
    assert robust_levels(r.deviation, r, 1.0).shape == (1, 2)


def test_on_the_linear_quarter_car_front():
    car = LinearQuarterCar()
    X, F = car.exact_front(41)
    r = sensitivity(car.rms, X, [0.02, 0.02], bounds=car.space, relative=True, reference=F)
    # travel = sqrt(W M / (2 c)): d travel / d c = -travel / (2 c), independent of the spring
    exact = -F[:, 2] / (2 * X[:, 1])
    inside = (X[:, 1] > 500.0) & (X[:, 1] < 6000.0)
    np.testing.assert_allclose(r.gradients[inside, 2, 1], exact[inside], rtol=1e-6)  # central: O(h²)
    np.testing.assert_allclose(r.gradients[~inside, 2, 1], exact[~inside], rtol=2e-3)  # one-sided: O(h)
    np.testing.assert_allclose(r.gradients[:, 2, 0], 0.0, atol=1e-12)
    tol_c = 0.02 * 5500.0
    np.testing.assert_allclose(r.deviation[inside, 2], -exact[inside] * tol_c, rtol=1e-6)
    levels = robust_levels(F, r, [0.02, 0.05, 0.1])
    assert (levels[0] <= levels[1]).all() and (levels[1] <= levels[2]).all()  # nested
    # Monte Carlo: for the travel (monotone in c) the first-order worst case holds to second order
    # (inside the range: at a bound the samples are clipped to one side)
    small = sensitivity(car.rms, X, [0.005, 0.005], bounds=car.space, relative=True, reference=F)
    mc = monte_carlo_check(car.rms, X[inside], [0.005, 0.005], n_samples=2000, rng=0, bounds=car.space,
                           relative=True)
    ratio = mc.max_deviation[:, 2] / small.deviation[inside, 2]
    eps = 0.005 * 5500.0 / X[inside, 1]
    # travel ∝ c^-1/2: the true worst case is (1 - ε)^-1/2 - 1 ≈ (ε/2)(1 + 3ε/4), ε = tol_c / c
    assert (ratio < 1 + 0.75 * eps + 2e-3).all() and ratio.min() > 0.9


@pytest.mark.parametrize("kwargs, match", [
    ({"tolerance": [0.1, 0.1, 0.1]}, r"tolerance must have shape \(2,\) \(one per variable\).*got shape \(3,\)"),
    ({"tolerance": [-0.1, 0.1]}, r"tolerance must be finite and >= 0, got \[-0.1, 0.1\]"),
    ({"relative": True, "bounds": None}, "relative=True needs bounds"),
    ({"X": [[2.5, 0.0]]}, r"X\[0, 0\] = 2.5 is outside its bounds \[0, 2\]"),
    ({"X": [1.0, 0.0]}, r"X must have shape \(n_designs, n_vars\), got shape \(2,\)"),
    ({"normalise": "range"}, "normalise must be 'spread' or 'value', got 'range'"),
    ({"level": -1.0}, "level must be a number >= 0, got -1.0"),
    ({"step": 0.0}, "step must be > 0"),
    ({"predict": lambda X: X[:3]}, r"predict returned shape \(3, 2\) for 8 designs"),
    ({"reference": np.zeros((0, 2))}, r"reference must have shape \(n_ref >= 1, 2\)"),
])
def test_errors_name_the_parameter(kwargs, match):
    args = {"predict": lambda X: X, "X": [[1.0, 0.0], [0.5, 1.0]], "tolerance": 0.1, "bounds": SPACE}
    args.update(kwargs)
    with pytest.raises(ConfigError, match=match):
        sensitivity(args.pop("predict"), args.pop("X"), args.pop("tolerance"), **args)


def test_single_design_and_study_call():
    # one design: no spread, so each index is normalised by its own value
    r = sensitivity(lambda X: X + 1.0, [[1.0, 0.0]], 0.1, bounds=SPACE)
    np.testing.assert_allclose(r.scale, [[2.0, 1.0]])
    np.testing.assert_allclose(r.normalised, [[0.05, 0.1]], rtol=1e-9)
    empty = sensitivity(lambda X: X, np.zeros((0, 2)), 0.1, bounds=SPACE)
    assert empty.index.shape == (0,) and empty.robust.shape == (0,)
    # the study's spelling: bounds as lower/upper arrays
    X = np.array([[0.5, 0.0], [1.5, 2.0]])
    a = robustness(smooth, X, [0.02, 0.04], lower=SPACE.lower, upper=SPACE.upper, level=0.1)
    b = sensitivity(smooth, X, [0.02, 0.04], bounds=SPACE, level=0.1)
    np.testing.assert_array_equal(a.index, b.index)
    with pytest.raises(ConfigError, match="both lower and upper"):
        robustness(smooth, X, 0.1, lower=SPACE.lower)


def test_monte_carlo_and_levels_errors():
    with pytest.raises(ConfigError, match="n_samples must be an integer >= 2, got 1"):
        monte_carlo_check(lambda X: X, [[1.0, 0.0]], 0.1, n_samples=1)
    with pytest.raises(ConfigError, match=r"sensitivity must have shape \(2,\)"):
        robust_levels([[1.0, 2.0], [2.0, 1.0]], [0.1, 0.2, 0.3], 0.5)


# ----------------------------------------------------------------------------- the study's stage
def _stage_front(n: int = 300):
    """A linear two-objective problem on [0, 1]^3 whose front designs differ in sensitivity."""
    def f(X: np.ndarray) -> np.ndarray:
        # the second objective grows steeper in x2 as x0 grows: sensitivity varies over the front
        return np.c_[X[:, 0], 1.0 - X[:, 0] + (0.2 + 2.0 * X[:, 0]) * X[:, 2] + 0.1 * X[:, 1]]

    X = np.random.default_rng(3).uniform(0.0, 1.0, (n, 3))
    return f, X, f(X)


def test_check_front_auto_level_makes_the_share_informative():
    f, X, F = _stage_front()
    lower, upper = np.zeros(3), np.ones(3)
    rec = check_front(f, X, F, tolerance=0.02, level="auto", lower=lower, upper=upper, rng=0)
    assert rec.level_rule == "auto"
    assert rec.level == auto_level(rec.index)
    # the less sensitive half of the front (designs tied at the median all count)
    assert (rec.index < rec.level).sum() <= rec.n_front // 2 <= rec.n_robust < rec.n_front
    np.testing.assert_array_equal(rec.robust, rec.index <= rec.level)
    # the curve: ascending levels, counts that never fall, every design robust at the top, the level on it
    levels = [float(k) for k in rec.front_per_level]
    counts = list(rec.front_per_level.values())
    assert levels == sorted(levels) and counts == sorted(counts)
    assert counts[-1] == rec.n_front and len(levels) >= 20
    assert rec.front_per_level[f"{rec.level:g}"] == rec.n_robust
    # a level from the study file is used as given
    fixed = check_front(f, X, F, tolerance=0.02, level=0.05, lower=lower, upper=upper, rng=0)
    assert fixed.level == 0.05 and fixed.level_rule == "study file"
    assert fixed.n_robust == int((fixed.index <= 0.05).sum())
    with pytest.raises(ConfigError, match="robust.level: must be a number > 0 or 'auto', got 'median'"):
        check_front(f, X, F, tolerance=0.02, level="median", lower=lower, upper=upper)


def test_check_front_in_chunks_equals_one_call(monkeypatch):
    """The front is differenced in chunks, normalised by the whole front's spread: same index as in one call."""
    import chassisopt.robust as robust_module

    f, X, F = _stage_front(250)
    lower, upper = np.zeros(3), np.ones(3)
    whole = check_front(f, X, F, tolerance=0.02, lower=lower, upper=upper, rng=0)
    monkeypatch.setattr(robust_module, "_FRONT_CHUNK", 64)
    chunked = check_front(f, X, F, tolerance=0.02, lower=lower, upper=upper, rng=0)
    np.testing.assert_allclose(chunked.index, whole.index, rtol=1e-12)
    one_call = robustness(f, X, 0.02 * (upper - lower), lower=lower, upper=upper)
    np.testing.assert_allclose(whole.index, one_call.index, rtol=1e-12)


def test_check_front_reports_progress():
    from chassisopt.progress import Reporter

    f, X, F = _stage_front(50)
    out = io.StringIO()
    with Reporter(out, rich=False, interval=0.0):
        check_front(f, X, F, tolerance=0.02, lower=np.zeros(3), upper=np.ones(3), rng=0)
    assert out.getvalue().strip().splitlines()[-1].startswith("robust: 50/50 designs (100 %), done in ")


def test_a_given_gradient_replaces_the_differences():
    X = np.random.default_rng(3).uniform([0.2, -0.5], [1.8, 2.5], size=(12, 2))
    tol = np.array([0.01, 0.05])
    counted = Counting(smooth)
    given = sensitivity(counted, X, tol, bounds=SPACE, gradient=smooth_gradient)
    assert all(shape[0] == len(X) for shape in counted.shapes)  # no perturbed designs predicted
    differenced = sensitivity(smooth, X, tol, bounds=SPACE)
    np.testing.assert_allclose(given.gradients, differenced.gradients, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(given.index, differenced.index, rtol=1e-6)
    with pytest.raises(ConfigError, match="gradient"):
        sensitivity(smooth, X, tol, bounds=SPACE, gradient=lambda X: np.zeros((len(X), 3)))
