"""Surrogates: exact recovery, interpolation, accuracy, files, conformance, validation table."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from scipy.stats import qmc

from chassisopt import surrogates
from chassisopt.errors import ConfigError, NotFittedError
from chassisopt.surrogates import (
    KINDS,
    KrigingSurrogate,
    LinearSurrogate,
    NeuralSurrogate,
    QuadraticSurrogate,
    Surrogate,
    SurrogateSet,
    check_surrogate,
    compare_surrogates,
    load_surrogate,
    make_surrogate,
    minimum_runs,
)
from chassisopt.surrogates.metrics import choose_measures, coefficient_of_prognosis

try:  # one BLAS thread: the fits here are small, and OpenBLAS threads that spin on a busy
    # machine make this file ~10x slower (7 s -> 2 min measured on a shared 2-core box)
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - threadpoolctl is optional
    threadpool_limits = None


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    if threadpool_limits is None:
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# fast hyper-parameters for the stochastic kinds (the defaults are exercised by the benchmark)
FAST = {
    "linear": {},
    "quadratic": {},
    "kriging": {"n_restarts": 0},
    "neural": {"hidden_layer_sizes": (16,), "alpha": 1e-3, "max_iter": 200, "random_state": 0},
}


def sobol(n: int, lower, upper, seed: int) -> np.ndarray:
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # n need not be a power of two here
        U = qmc.Sobol(len(lower), rng=np.random.default_rng(seed)).random(n)
    return lower + U * (upper - lower)


# --------------------------------------------------------------------------- polynomial kinds
def test_linear_recovers_exact_linear_function():
    lower, upper = [100.0, -2.0, 0.0, 1e3, 0.01], [300.0, 2.0, 1.0, 5e3, 0.05]
    X = sobol(32, lower, upper, 1)
    coef = np.array([[0.02, -1.0], [3.0, 0.5], [-7.0, 2.0], [1e-3, 0.0], [40.0, -100.0]])
    f = lambda X: X @ coef + np.array([5.0, -3.0])
    model = LinearSurrogate().fit(X, f(X), lower=lower, upper=upper)
    Xt = sobol(50, lower, upper, 2)
    np.testing.assert_allclose(model.predict(Xt), f(Xt), rtol=0, atol=1e-8)
    assert model.coef_.shape == (6, 2) and model.powers_.shape == (6, 5)


def test_quadratic_recovers_exact_quadratic_function():
    d = 4
    lower, upper = np.array([10.0, -1.0, 0.0, 200.0]), np.array([30.0, 1.0, 0.5, 800.0])
    rng = np.random.default_rng(3)
    A = rng.standard_normal((d, d))
    A = A + A.T
    b = rng.standard_normal(d)

    def f(X):
        V = (X - lower) / (upper - lower) * 4.0 - 1.0  # any affine change of variables
        return (2.5 + V @ b + np.einsum("ij,jk,ik->i", V, A, V))[:, None]

    X = sobol(64, lower, upper, 4)
    model = QuadraticSurrogate().fit(X, f(X), lower=lower, upper=upper)
    assert model.coef_.shape == (15, 1)  # (d + 1)(d + 2) / 2 terms
    Xt = sobol(100, lower - 0.1 * (upper - lower), upper, 5)  # a little extrapolation too
    np.testing.assert_allclose(model.predict(Xt), f(Xt), rtol=0, atol=1e-8)


def test_quadratic_too_few_runs_message():
    X = sobol(20, np.zeros(6), np.ones(6), 6)
    with pytest.raises(ConfigError, match="too few runs for a quadratic fit: d=6 variables need at least 28 runs, "
                                          "got 20"):
        QuadraticSurrogate().fit(X, X.sum(axis=1))
    assert minimum_runs("quadratic", 6) == 28
    assert minimum_runs("quadratic", 36) == 703
    assert minimum_runs("linear", 36) == 37


def test_quadratic_ridge_option_runs():
    X = sobol(40, np.zeros(3), np.ones(3), 7)
    y = 1 + X[:, 0] ** 2
    a = QuadraticSurrogate().fit(X, y).predict(X)
    b = QuadraticSurrogate(ridge=1e-10).fit(X, y).predict(X)
    np.testing.assert_allclose(a, b, atol=1e-6)
    with pytest.raises(ConfigError, match="ridge"):
        QuadraticSurrogate(ridge=-1.0).fit(X, y)


# --------------------------------------------------------------------------- kriging
def test_kriging_interpolates_training_data_and_std_is_zero_there():
    lower, upper = np.array([0.0, 100.0]), np.array([2.0, 300.0])
    f = lambda X: np.column_stack([np.sin(2 * X[:, 0]) + (X[:, 1] / 100) ** 2,
                                   np.cos(X[:, 0] * X[:, 1] / 200)])
    X = sobol(32, lower, upper, 8)
    Y = f(X)
    model = KrigingSurrogate(nugget=1e-10, random_state=0).fit(X, Y, lower=lower, upper=upper)
    mean, std = model.predict(X, return_std=True)
    # the mean misses each run by nugget * alpha_i only (~1e-5 std here)
    assert np.all(np.abs(mean - Y) < 1e-4 * Y.std(axis=0))
    assert np.all(std < 1e-3 * Y.std(axis=0))
    # away from the runs: between the Sobol points and outside the box
    Xa = np.array([[1.0, 200.0], [2.5, 350.0], [-0.5, 50.0]])
    _, std_away = model.predict(Xa, return_std=True)
    assert np.all(std_away > 5 * std.max(axis=0))
    assert np.all(std_away[1:] > 1e-2 * Y.std(axis=0))
    assert model.length_scales_.shape == (1, 2) and model.nuggets_[0] == 1e-10


def test_kriging_per_output_and_kernels():
    X = sobol(40, np.zeros(3), np.ones(3), 9)
    Y = np.column_stack([np.sin(3 * X[:, 0]), X[:, 1] ** 2 + X[:, 2]])
    for kw in ({"hyperparameters": "per_output"}, {"kernel": "squared_exponential", "trend": "linear"},
               {"trend": "zero", "nugget": 1e-8}):
        model = KrigingSurrogate(random_state=0, **kw).fit(X, Y)
        Xt = sobol(30, np.zeros(3), np.ones(3), 10)
        Yt = np.column_stack([np.sin(3 * Xt[:, 0]), Xt[:, 1] ** 2 + Xt[:, 2]])
        assert np.max(np.abs(model.predict(Xt) - Yt)) < 0.05, kw
    assert KrigingSurrogate(hyperparameters="per_output", random_state=0).fit(X, Y).length_scales_.shape == (2, 3)
    with pytest.raises(ConfigError, match="kernel must be one of matern52, squared_exponential, got 'gauss'"):
        KrigingSurrogate(kernel="gauss").fit(X, Y)


def test_kriging_pure_quadratic_trend_carries_a_curvature_beyond_the_runs():
    # an optimum inside the box, curved in each variable: the runs cover the box's middle only
    f = lambda X: 1.0 + ((X - [0.3, 0.6, 0.5]) ** 2 * [4.0, 2.0, 1.0]).sum(axis=1)
    X = sobol(40, np.full(3, 0.25), np.full(3, 0.75), 15)
    Xt = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 0.5], [1.0, 0.0, 0.0]])
    errors = {}
    for trend in ("linear", "pure_quadratic"):
        model = KrigingSurrogate(trend=trend, random_state=0).fit(X, f(X), lower=np.zeros(3), upper=np.ones(3))
        errors[trend] = np.abs(model.predict(Xt)[:, 0] - f(Xt)).max()
    # the linear trend misses by 3.5 % of the range there (it falls back toward the runs' slopes)
    assert errors["pure_quadratic"] < 1e-3 * np.ptp(f(Xt)) < 0.02 * np.ptp(f(Xt)) < errors["linear"], errors
    with pytest.raises(ConfigError, match="trend 'pure_quadratic' has 7 terms in 3 variables and needs more runs "
                                          "than terms, got 6"):
        KrigingSurrogate(trend="pure_quadratic").fit(X[:6], f(X[:6]))


# --------------------------------------------------------------------------- neural
def test_neural_fits_smooth_2d_function_to_a_few_percent():
    f = lambda X: 3.0 + np.sin(2 * X[:, 0]) * np.cos(1.5 * X[:, 1]) + 0.3 * X[:, 0] * X[:, 1]
    X = sobol(128, [-2.0, -2.0], [2.0, 2.0], 11)
    model = NeuralSurrogate(hidden_layer_sizes=(32,), max_iter=300, random_state=0).fit(X, f(X))
    Xt = np.random.default_rng(12).uniform(-1.8, 1.8, (300, 2))
    err = 100 * np.abs(model.predict(Xt)[:, 0] - f(Xt)) / np.abs(f(Xt))
    assert err.mean() < 2.0, err.mean()
    assert model.coefs_[0][0].shape == (2, 32) and model.alpha_.shape == (1,)


def test_neural_ensemble_std_and_single_network_refuses_std():
    X = sobol(64, [0.0, 0.0], [1.0, 1.0], 13)
    y = np.sin(3 * X[:, 0]) + X[:, 1]
    ens = NeuralSurrogate(hidden_layer_sizes=(8,), alpha=1e-3, max_iter=50, n_ensemble=3, random_state=1).fit(X, y)
    mean, std = ens.predict(X, return_std=True)
    assert mean.shape == std.shape == (64, 1) and np.all(std > 0)
    single = NeuralSurrogate(hidden_layer_sizes=(8,), alpha=1e-3, max_iter=50, random_state=1).fit(X, y)
    with pytest.raises(ConfigError, match="n_ensemble >= 2"):
        single.predict(X, return_std=True)


# --------------------------------------------------------------------------- contract
@pytest.mark.parametrize("kind", KINDS)
def test_check_surrogate_passes_for_every_kind(kind):
    passed = check_surrogate(make_surrogate(kind, **FAST[kind]))
    assert "check_save_load_roundtrip" in passed and "check_rejects_non_finite" in passed


def test_check_surrogate_passes_for_other_settings():
    check_surrogate(KrigingSurrogate(hyperparameters="per_output", trend="linear", n_restarts=1))
    check_surrogate(KrigingSurrogate(trend="pure_quadratic", n_restarts=1))
    check_surrogate(NeuralSurrogate(hidden_layer_sizes=(8,), alpha=1e-3, max_iter=50, n_ensemble=2))


@pytest.mark.parametrize("kind", KINDS)
def test_save_load_round_trip_is_bitwise_identical(kind, tmp_path):
    lower, upper = np.array([0.0, 10.0, -5.0]), np.array([1.0, 20.0, 5.0])
    X = sobol(64, lower, upper, 14)
    Y = np.column_stack([np.sin(3 * X[:, 0]) + X[:, 1] / 10, X[:, 2] ** 2, X[:, 0] * X[:, 2]])
    params = dict(FAST[kind])
    if kind == "neural":
        params["n_ensemble"] = 2
    model = make_surrogate(kind, **params).fit(X, Y, lower=lower, upper=upper)
    folder = model.save(tmp_path / kind)
    assert sorted(p.name for p in folder.iterdir()) == ["surrogate.json", "surrogate.npz"]
    meta = json.loads((folder / "surrogate.json").read_text())
    assert meta["kind"] == kind and meta["n_features_in"] == 3 and meta["n_outputs"] == 3
    assert "format_version" in meta and "chassisopt_version" in meta
    with np.load(folder / "surrogate.npz", allow_pickle=False) as npz:  # no object arrays
        assert all(npz[k].dtype != object for k in npz.files)
    loaded = load_surrogate(folder)
    assert type(loaded) is type(model)
    Xt = sobol(1000, lower, upper, 15)
    assert np.array_equal(loaded.predict(Xt), model.predict(Xt))
    if model._std_available():
        assert np.array_equal(loaded.predict(Xt, return_std=True)[1], model.predict(Xt, return_std=True)[1])


def test_load_checks_kind_and_files(tmp_path):
    X = sobol(16, [0, 0], [1, 1], 16)
    LinearSurrogate().fit(X, X[:, 0]).save(tmp_path / "lin")
    with pytest.raises(ConfigError, match="holds a 'linear' surrogate, expected 'kriging'"):
        KrigingSurrogate.load(tmp_path / "lin")
    with pytest.raises(ConfigError, match="surrogate.json not found"):
        Surrogate.load(tmp_path / "missing")


@pytest.mark.parametrize("which", ["X", "Y"])
def test_nan_rejected_naming_row_and_column(which):
    X = sobol(40, [0, 0, 0], [1, 1, 1], 17)
    Y = np.column_stack([X.sum(axis=1), X[:, 0]])
    (X if which == "X" else Y)[7, 1] = np.nan
    with pytest.raises(ConfigError, match=rf"LinearSurrogate.fit: {which} has nan at row 7, column 1.*failed runs"):
        LinearSurrogate().fit(X, Y)


def test_unfitted_and_shape_errors():
    model = KrigingSurrogate()
    with pytest.raises(NotFittedError, match="KrigingSurrogate is not fitted yet"):
        model.predict(np.zeros((2, 3)))
    X = sobol(16, [0, 0], [1, 1], 18)
    fitted = LinearSurrogate().fit(X, X[:, 0])
    with pytest.raises(ConfigError, match="X has 3 columns .*expected 2"):
        fitted.predict(np.zeros((2, 3)))
    with pytest.raises(ConfigError, match="return_std=True is not available for kind 'linear'"):
        fitted.predict(X, return_std=True)
    with pytest.raises(ConfigError, match=r"lower\[1\] \(2\) must be below upper\[1\] \(1\) - did you swap"):
        LinearSurrogate().fit(X, X[:, 0], lower=[0, 2], upper=[1, 1])


def test_registry_errors_name_valid_choices():
    with pytest.raises(ConfigError, match="kind 'kriginq' is not one of linear, quadratic, kriging, neural "
                                          r"\(did you mean 'kriging'\?\)"):
        make_surrogate("kriginq")
    with pytest.raises(ConfigError, match=r"no parameter 'nuget' \(did you mean 'nugget'\?\)"):
        make_surrogate("kriging", nuget=1e-8)


def test_public_names_exist():
    for name in surrogates.__all__:
        assert hasattr(surrogates, name), name


# --------------------------------------------------------------------------- validation table
def test_validation_table_recomputed_by_hand():
    # 1 variable, 6 training runs, 2 outputs; only the linear kind, leave-one-out CoP
    X = np.array([[0.0], [1.0], [2.0], [3.0], [4.0], [5.0]])
    Y = np.column_stack([10 + 2 * X[:, 0] + np.array([0.1, -0.2, 0.0, 0.3, -0.1, 0.2]),
                         X[:, 0] - 2.5 + np.array([0.2, 0.0, -0.1, 0.1, 0.0, -0.2])])  # crosses zero
    Xv = np.array([[0.5], [2.5], [4.5]])
    Yv = np.column_stack([10 + 2 * Xv[:, 0], Xv[:, 0] - 2.5])  # Yv[1, 1] = 0: range measure
    cmp = compare_surrogates(X, Y, Xv, Yv, kinds=["linear"], names=["roll", "pitch"], cv_folds=6, rng=0)

    # by hand: least squares line per output, relative error for 'roll', range error for 'pitch'
    err = np.empty((3, 2))
    r2 = np.empty(2)
    cop = np.empty(2)
    for j in range(2):
        slope, icpt = np.polyfit(X[:, 0], Y[:, j], 1)
        pred = icpt + slope * Xv[:, 0]
        if j == 0:
            err[:, j] = 100 * np.abs(pred - Yv[:, j]) / np.abs(Yv[:, j])
        else:
            err[:, j] = 100 * np.abs(pred - Yv[:, j]) / (Y[:, j].max() - Y[:, j].min())
        r2[j] = 1 - np.sum((pred - Yv[:, j]) ** 2) / np.sum((Yv[:, j] - Yv[:, j].mean()) ** 2)
        loo = np.empty(6)
        for i in range(6):
            keep = np.arange(6) != i
            s, c = np.polyfit(X[keep, 0], Y[keep, j], 1)
            loo[i] = c + s * X[i, 0]
        cop[j] = 1 - np.sum((loo - Y[:, j]) ** 2) / np.sum((Y[:, j] - Y[:, j].mean()) ** 2)

    assert cmp.measures == ("relative", "range")
    row = cmp.summary.loc["linear"]
    assert row.mean_abs_err == pytest.approx(err.mean(), rel=1e-9)
    assert row.std_abs_err == pytest.approx(err.std(), rel=1e-9)
    assert row.max_abs_err == pytest.approx(err.max(), rel=1e-9)
    assert row.r2 == pytest.approx(r2.mean(), rel=1e-9)
    assert row.cop == pytest.approx(cop.mean(), rel=1e-9)
    for j, name in enumerate(["roll", "pitch"]):
        po = cmp.per_output.loc[(name, "linear")]
        assert po.mean_abs_err == pytest.approx(err[:, j].mean(), rel=1e-9)
        assert po.std_abs_err == pytest.approx(err[:, j].std(), rel=1e-9)
        assert po.cop == pytest.approx(cop[j], rel=1e-9)
    text = cmp.to_text()
    assert "Mean ABS Err." in text and "Std ABS Err." in text and "Linear" in text
    assert f"{err.mean():.2f}%" in text and "pitch" in text and "range" in text


def test_auto_measure_threshold():
    Y = np.array([[10.0, 0.05, -3.0], [20.0, 10.0, 3.0]])
    assert choose_measures(Y, np.array([10.0, 10.0, 6.0])) == ("relative", "range", "relative")


@pytest.mark.parametrize("kind,params", [("linear", {}), ("quadratic", {}), ("neural", {"random_state": 0}),
                                         ("kriging", {"n_restarts": 0}),
                                         ("kriging", {"n_restarts": 0, "hyperparameters": "per_output"})])
def test_predicting_some_outputs_gives_those_columns_of_the_whole_prediction(kind, params):
    rng = np.random.default_rng(4)
    X = rng.random((40, 3))
    Y = np.column_stack([X @ [1.0, -2.0, 0.5], np.sin(3 * X[:, 0]) + X[:, 2] ** 2, X[:, 1] * X[:, 2]])
    sur = make_surrogate(kind, **params).fit(X, Y, lower=np.zeros(3), upper=np.ones(3))
    Xc = rng.random((300, 3))
    whole = sur.predict(Xc)
    for outputs in ([2], [2, 0], [1, 2, 0]):
        np.testing.assert_array_equal(sur.predict(Xc, outputs=outputs), whole[:, outputs])
    if sur._std_available():
        m, s = sur.predict(Xc, return_std=True)
        m2, s2 = sur.predict(Xc, return_std=True, outputs=[2, 0])
        np.testing.assert_array_equal(m2, m[:, [2, 0]])
        np.testing.assert_array_equal(s2, s[:, [2, 0]])
    groups = sur.output_groups()
    assert sorted(sum(groups, [])) == [0, 1, 2]
    assert len(groups) == (3 if params.get("hyperparameters") == "per_output" else 1)
    with pytest.raises(ConfigError, match="outputs must be positions among the 3 outputs"):
        sur.predict(Xc, outputs=[3])


def test_compare_choose_and_surrogate_set(tmp_path):
    lower, upper = np.zeros(3), np.ones(3)
    f = lambda X: np.column_stack([5 + X @ [1.0, 2.0, -1.0],
                                   5 + np.sin(4 * X[:, 0]) * X[:, 1] + X[:, 2] ** 2])  # nonlinear
    X, Xv = sobol(64, lower, upper, 19), sobol(32, lower, upper, 20)
    cmp = compare_surrogates(X, f(X), Xv, f(Xv), kinds=["linear", "quadratic", "kriging"],
                             params={"kriging": {"n_restarts": 0}}, names=["a", "b"], cv_folds=3, rng=1)
    assert cmp.kinds == ("linear", "quadratic", "kriging") and not cmp.failed
    choice = cmp.choose_per_output()
    assert choice[1] == "kriging"
    means = cmp.per_output["mean_abs_err"].unstack("kind")
    assert all(means.loc[name, choice[j]] == means.loc[name].min() for j, name in enumerate(["a", "b"]))
    with pytest.raises(AttributeError):
        cmp.kinds = ()  # frozen
    sset = cmp.surrogate_set()
    Xc = sobol(1000, lower, upper, 21)
    full = sset.predict(Xc)
    expected = np.column_stack([cmp.surrogates[choice[j]].predict(Xc)[:, j] for j in range(2)])
    np.testing.assert_allclose(full, expected, rtol=1e-12, atol=1e-12)
    # other chunks change the order of the sums in the kernel products: equal to rounding, not bitwise
    np.testing.assert_allclose(sset.predict(Xc, chunk_size=77), full, rtol=1e-7)
    sset.save(tmp_path / "set")
    loaded = SurrogateSet.load(tmp_path / "set")
    assert loaded.names == ("a", "b") and loaded.choice == sset.choice
    assert np.array_equal(loaded.predict(Xc), full)


def test_compare_records_a_kind_that_cannot_be_fitted():
    X, Xv = sobol(16, np.zeros(6), np.ones(6), 22), sobol(8, np.zeros(6), np.ones(6), 23)
    cmp = compare_surrogates(X, X.sum(axis=1) + 1, Xv, Xv.sum(axis=1) + 1, kinds=["linear", "quadratic"],
                             cv_folds=0)
    assert cmp.kinds == ("linear",)
    assert "need at least 28 runs, got 16" in cmp.failed["quadratic"]
    assert "not fitted" in cmp.to_text()


def test_coefficient_of_prognosis_of_exact_model_is_one():
    X = sobol(32, np.zeros(2), np.ones(2), 24)
    y = 1 + X[:, 0] - 2 * X[:, 1]
    cop = coefficient_of_prognosis(LinearSurrogate(), X, y, n_folds=4, rng=0)
    np.testing.assert_allclose(cop, 1.0, atol=1e-12)


# --------------------------------------------------------------------------- gradients
_GRADIENT_SETTINGS = [
    ("linear", {}), ("quadratic", {}), ("kriging", {}),
    ("kriging", {"kernel": "squared_exponential", "hyperparameters": "per_output", "trend": "linear"}),
    ("kriging", {"trend": "zero"}), ("kriging", {"trend": "pure_quadratic"}), ("neural", {}),
]


@pytest.mark.parametrize("kind,params", _GRADIENT_SETTINGS)
def test_gradient_equals_differences_of_the_prediction(kind, params):
    lower, upper = np.array([0.0, 10.0, -1.0]), np.array([1.0, 20.0, 1.0])
    X = sobol(48, lower, upper, 31)
    Y = np.column_stack([np.sin(3 * X[:, 0]) + X[:, 1] ** 2 / 100, X[:, 0] * X[:, 2] + 0.1 * X[:, 1]])
    model = make_surrogate(kind, **{**FAST[kind], **params}).fit(X, Y, lower=lower, upper=upper)
    Xt = sobol(9, lower, upper, 32)
    G = model.gradient(Xt)
    assert G.shape == (9, 2, 3)
    h = 1e-4 * (upper - lower)
    D = np.empty_like(G)
    for i in range(3):
        step = np.zeros(3)
        step[i] = h[i]
        D[:, :, i] = (model.predict(Xt + step) - model.predict(Xt - step)) / (2 * h[i])
    # in output units per variable unit: the 10-wide variable's slopes are a tenth of the unit one's scale
    # (the differences carry rounding of order 1e-6 of the largest slope)
    np.testing.assert_allclose(G, D, rtol=1e-5, atol=1e-5 * np.abs(D).max())


def test_surrogate_set_gradient_takes_each_output_from_its_kind():
    lower, upper = np.zeros(3), np.ones(3)
    f = lambda X: np.column_stack([5 + X @ [1.0, 2.0, -1.0], 5 + np.sin(4 * X[:, 0]) * X[:, 1] + X[:, 2] ** 2])
    X = sobol(40, lower, upper, 33)
    lin = make_surrogate("linear").fit(X, f(X), lower=lower, upper=upper)
    kri = make_surrogate("kriging", n_restarts=0).fit(X, f(X), lower=lower, upper=upper)
    sset = SurrogateSet.from_choice({"linear": lin, "kriging": kri}, ["linear", "kriging"])
    Xt = sobol(5, lower, upper, 34)
    G = sset.gradient(Xt)
    np.testing.assert_allclose(G[:, 0, :], np.broadcast_to([1.0, 2.0, -1.0], (5, 3)), rtol=1e-10)
    np.testing.assert_allclose(G[:, 1, :], kri.gradient(Xt)[:, 1, :], rtol=1e-12)
    np.testing.assert_allclose(sset.gradient(Xt, outputs=[1])[:, 0, :], G[:, 1, :], rtol=1e-12)
    with pytest.raises(ConfigError, match="outputs holds 2"):
        sset.gradient(Xt, outputs=[2])
