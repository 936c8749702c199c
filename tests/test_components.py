"""Known answers and properties of the component force laws (docs/physics.md §1.1–1.3)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from chassisopt.vehicle import components
from chassisopt.vehicle.components import (
    dahl_friction_rate,
    damper_damping,
    damper_force,
    progressive_spring_force,
    progressive_spring_stiffness,
    regularised_coulomb,
    rubber_damping_coefficient,
)

# docs/physics.md §1.1 test set: K = 24 N/mm, X_it = 60 mm, X_max = 85 mm, F_max = 8000 N, i = 3 (SI here).
SPRING = dict(stiffness=24e3, engagement=0.060, exponent=3.0, max_force=8000.0, max_deflection=0.085)
# docs/physics.md §1.2 test set: c_rl = 3000, c_bl = 1200 N·s/m, r_h = 0.35, V0 = 0.13 m/s.
DAMPER = dict(bump_low_speed=1200.0, rebound_low_speed=3000.0, high_speed_ratio=0.35, knee_speed=0.13)


# --------------------------------------------------------------------------- spring


def test_spring_physics_values() -> None:
    force = progressive_spring_force(np.array([0.050, 0.070, 0.085]), **SPRING)
    np.testing.assert_allclose(force, [1200.0, 2192.0, 10040.0], rtol=1e-12)


def test_spring_is_odd() -> None:
    x = np.random.default_rng(0).uniform(-0.2, 0.2, 1000)
    for kwargs in ({}, {"smoothing": 1e-3, "beyond_max_stiffness": 1e6}):
        f = progressive_spring_force(x, **SPRING, **kwargs)
        np.testing.assert_allclose(progressive_spring_force(-x, **SPRING, **kwargs), -f, rtol=0, atol=1e-9)
        k = progressive_spring_stiffness(x, **SPRING, **kwargs)
        np.testing.assert_allclose(progressive_spring_stiffness(-x, **SPRING, **kwargs), k, rtol=1e-12)


@pytest.mark.parametrize("beyond", [None, 2e6])
def test_spring_continuous_and_monotonic_beyond_max(beyond: float | None) -> None:
    dx = 1e-6
    x = np.arange(0.0, 0.25, dx)
    f = progressive_spring_force(x, **SPRING, beyond_max_stiffness=beyond)
    df = np.diff(f)
    assert np.all(df > 0)
    # No jump: every step is bounded by the largest tangent stiffness times dx.
    k_max = progressive_spring_stiffness(x, **SPRING, beyond_max_stiffness=beyond).max()
    assert df.max() <= k_max * dx * (1 + 1e-6)
    # Beyond X_max the power law is replaced by its tangent: linear growth, not |x|^3.
    slope_at_max = 24e3 + 8000.0 * 3.0 / 0.025 + (beyond or 0.0)
    np.testing.assert_allclose(
        progressive_spring_force(0.2, **SPRING, beyond_max_stiffness=beyond),
        10040.0 + slope_at_max * (0.2 - 0.085),
        rtol=1e-12,
    )


def test_spring_stiffness_is_continuous_at_max_deflection() -> None:
    k = progressive_spring_stiffness(np.array([0.085 - 1e-9, 0.085 + 1e-9]), **SPRING)
    np.testing.assert_allclose(k, 24e3 + 3 * 8000.0 / 0.025, rtol=1e-6)


def test_spring_smoothed_is_close_to_exact_away_from_junctions() -> None:
    x = np.linspace(-0.15, 0.15, 30001)
    u = np.abs(x)
    away = (np.abs(u - 0.060) > 0.005) & (np.abs(u - 0.085) > 0.005)
    exact = progressive_spring_force(x, **SPRING, beyond_max_stiffness=1e5)
    smooth = progressive_spring_force(x, **SPRING, beyond_max_stiffness=1e5, smoothing=1e-3)
    np.testing.assert_allclose(smooth[away], exact[away], rtol=2e-3, atol=1.0)
    # And everywhere within what the smoothing scale allows.
    assert np.max(np.abs(smooth - exact)) < 200.0


@pytest.mark.parametrize("smoothing", [0.0, 1e-3])
def test_spring_stiffness_matches_finite_differences(smoothing: float) -> None:
    x = np.linspace(-0.14, 0.14, 2801) + 1.234e-6  # off the junctions for the exact law
    h = 1e-7
    kwargs = dict(SPRING, smoothing=smoothing, beyond_max_stiffness=5e5)
    fd = (progressive_spring_force(x + h, **kwargs) - progressive_spring_force(x - h, **kwargs)) / (2 * h)
    k = progressive_spring_stiffness(x, **kwargs)
    near_kink = (np.abs(np.abs(x) - 0.060) < 2 * h) | (np.abs(np.abs(x) - 0.085) < 2 * h)
    np.testing.assert_allclose(k[~near_kink], fd[~near_kink], rtol=1e-5, atol=1e-2)


def test_spring_vectorised_over_designs() -> None:
    stiffness = np.array([20e3, 24e3, 28e3])
    x = np.array([0.07, 0.07, 0.07])
    f = progressive_spring_force(x, stiffness, 0.060, 3.0, 8000.0, 0.085)
    np.testing.assert_allclose(f, stiffness * 0.07 + 512.0)
    # Time histories: parameters as (n_designs, 1).
    xt = np.tile(np.linspace(0, 0.09, 7), (3, 1))
    ft = progressive_spring_force(xt, stiffness[:, None], 0.060, 3.0, 8000.0, 0.085)
    assert ft.shape == (3, 7)
    np.testing.assert_allclose(ft[1], progressive_spring_force(xt[1], **SPRING))


@pytest.mark.parametrize(
    ("override", "name"),
    [
        ({"exponent": 0.5}, "exponent"),
        ({"max_deflection": 0.05}, "max_deflection"),
        ({"stiffness": -1.0}, "stiffness"),
        ({"max_force": np.nan}, "max_force"),
    ],
)
def test_spring_rejects_bad_parameters(override: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        progressive_spring_force(0.07, **{**SPRING, **override})


@settings(max_examples=60, derandomize=True, deadline=None)
@given(
    k=st.floats(0.0, 1e5),
    x_it=st.floats(0.0, 0.1),
    span=st.floats(1e-3, 0.05),
    i=st.floats(1.0, 4.0),
    f_max=st.floats(0.0, 2e4),
)
def test_spring_property_odd_monotonic(k: float, x_it: float, span: float, i: float, f_max: float) -> None:
    x = np.linspace(0.0, x_it + 3 * span, 2001)
    f = progressive_spring_force(x, k, x_it, i, f_max, x_it + span, smoothing=1e-4)
    assert np.all(np.diff(f) >= -1e-9)
    np.testing.assert_allclose(progressive_spring_force(-x, k, x_it, i, f_max, x_it + span, smoothing=1e-4), -f)


# --------------------------------------------------------------------------- damper


def test_damper_physics_values() -> None:
    f = damper_force(np.array([0.10, 0.52, -0.52, 1.0]), **DAMPER)
    np.testing.assert_allclose(f, [300.0, 799.5, -319.8, 1303.5], rtol=1e-12)
    assert damper_force(0.0, **DAMPER) == 0.0


def test_damper_smoothed_is_close() -> None:
    v = np.array([0.10, 0.52, -0.52, 1.0, -0.05, 0.3])
    exact = damper_force(v, **DAMPER)
    smooth = damper_force(v, **DAMPER, knee_smoothing=0.01, sign_smoothing=1e-3)
    np.testing.assert_allclose(smooth, exact, rtol=5e-3)
    # Far from the knee and from 0 the smoothing is invisible.
    np.testing.assert_allclose(smooth[1:4], exact[1:4], rtol=1e-9)


@pytest.mark.parametrize("smooth", [False, True])
def test_damper_damping_matches_finite_differences(smooth: bool) -> None:
    kwargs = dict(DAMPER, knee_smoothing=0.01, sign_smoothing=1e-3) if smooth else DAMPER
    v = np.linspace(-1.2, 1.2, 2401) + 3.21e-5  # off 0 and the knees for the exact law
    h = 1e-7
    fd = (damper_force(v + h, **kwargs) - damper_force(v - h, **kwargs)) / (2 * h)
    c = damper_damping(v, **kwargs)
    np.testing.assert_allclose(c, fd, rtol=1e-5, atol=1e-3)


def test_damper_damping_at_rest_is_mean_of_slopes() -> None:
    for kwargs in ({}, {"knee_smoothing": 0.01, "sign_smoothing": 1e-3}):
        # Smoothed: the softplus knee leaves ~1e-5 of the slope at v = 0.
        np.testing.assert_allclose(damper_damping(0.0, **DAMPER, **kwargs), 2100.0, rtol=1e-4)
    np.testing.assert_allclose(damper_damping(np.array([-0.05, 0.05, 0.5]), **DAMPER), [1200.0, 3000.0, 1050.0])


def test_damper_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError, match="knee_speed"):
        damper_force(0.1, **{**DAMPER, "knee_speed": 0.0})
    with pytest.raises(ValueError, match="bump_low_speed"):
        damper_force(0.1, **{**DAMPER, "bump_low_speed": np.array([1000.0, -5.0])})


# --------------------------------------------------------------------------- friction


def test_dahl_steady_sliding_tends_to_coulomb() -> None:
    f_c, k0 = 100.0, 1e5
    for v in (0.05, -0.05):
        sol = solve_ivp(
            lambda t, f: dahl_friction_rate(f, v, f_c, k0), (0.0, 0.05), [0.0], rtol=1e-10, atol=1e-10
        )
        # Analytic: F = F_c sign(v) (1 - exp(-k0 |v| t / F_c)), tau = 20 ms here.
        expected = np.sign(v) * f_c * (1 - np.exp(-k0 * abs(v) * 0.05 / f_c))
        np.testing.assert_allclose(sol.y[0, -1], expected, rtol=1e-6)
    long_run = solve_ivp(lambda t, f: dahl_friction_rate(f, 0.1, f_c, k0), (0.0, 1.0), [0.0], rtol=1e-9)
    np.testing.assert_allclose(long_run.y[0, -1], f_c, rtol=1e-6)


def test_dahl_small_amplitude_is_a_spring() -> None:
    f_c, k0 = 100.0, 1e5
    amplitude = 1e-3 * f_c / k0  # 1 µm: deep in pre-sliding
    omega = 2 * np.pi * 5.0

    def rate(t: float, f: np.ndarray) -> np.ndarray:
        return dahl_friction_rate(f, amplitude * omega * np.cos(omega * t), f_c, k0)

    t = np.linspace(0, 0.4, 401)
    sol = solve_ivp(rate, (0, 0.4), [0.0], t_eval=t, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(sol.y[0], k0 * amplitude * np.sin(omega * t), rtol=0, atol=2e-3 * k0 * amplitude)


def test_dahl_batch_and_validation() -> None:
    rate = dahl_friction_rate(np.array([0.0, 50.0, -100.0]), np.array([0.1, 0.1, -0.1]), 100.0, 1e5)
    np.testing.assert_allclose(rate, [1e4, 5e3, 0.0])
    with pytest.raises(ValueError, match="coulomb_force"):
        dahl_friction_rate(0.0, 0.1, 0.0, 1e5)


def test_regularised_coulomb() -> None:
    v = np.array([-1.0, -0.005, 0.0, 0.005, 1.0])
    f = regularised_coulomb(v, 80.0, 0.005)
    np.testing.assert_allclose(f, 80.0 * np.tanh(v / 0.005))
    np.testing.assert_allclose(f[[0, -1]], [-80.0, 80.0])
    with pytest.raises(ValueError, match="velocity_scale"):
        regularised_coulomb(v, 80.0, 0.0)


def test_rubber_damping_coefficient() -> None:
    c = rubber_damping_coefficient(np.array([1e6, 2e6]), 0.1)
    np.testing.assert_allclose(c, 0.1 * np.array([1e6, 2e6]) / (2 * np.pi * 15.0))
    np.testing.assert_allclose(rubber_damping_coefficient(1e6, 0.1, 30.0), c[0] / 2)
    with pytest.raises(ValueError, match="reference_frequency"):
        rubber_damping_coefficient(1e6, 0.1, 0.0)


# --------------------------------------------------------------------------- kernels

# (public law, its kernel's name, arguments): the public function checks, the kernel computes.
LAWS = [
    (progressive_spring_force, "_progressive_spring_force",
     (np.array([-0.1, 0.05, 0.07, 0.2]), 24e3, 0.060, 3.0, 8000.0, 0.085),
     {"smoothing": 1e-3, "beyond_max_stiffness": 1e5}),
    (progressive_spring_stiffness, "_progressive_spring_stiffness",
     (np.array([-0.1, 0.05, 0.07, 0.2]), 24e3, 0.060, 3.0, 8000.0, 0.085), {"smoothing": 1e-3}),
    (damper_force, "_damper_force", (np.array([-0.5, -1e-3, 0.0, 0.1, 0.52]), 1200.0, 3000.0, 0.35, 0.13),
     {"knee_smoothing": 0.01, "sign_smoothing": 1e-3}),
    (damper_damping, "_damper_damping", (np.array([-0.5, -1e-3, 0.0, 0.1, 0.52]), 1200.0, 3000.0, 0.35, 0.13),
     {"knee_smoothing": 0.01, "sign_smoothing": 1e-3}),
    (dahl_friction_rate, "_dahl_friction_rate",
     (np.array([0.0, 50.0, -100.0]), np.array([0.1, 0.1, -0.1]), 100.0, 1e5), {}),
    (regularised_coulomb, "_regularised_coulomb", (np.array([-1.0, 0.0, 0.004]), 80.0, 0.005), {}),
    (rubber_damping_coefficient, "_rubber_damping_coefficient", (np.array([1e6, 2e6]), 0.1, 15.0), {}),
]


@pytest.mark.parametrize(("law", "kernel", "args", "kwargs"), LAWS, ids=[k for _, k, _, _ in LAWS])
def test_public_law_validates_then_calls_its_kernel(monkeypatch, law, kernel, args, kwargs) -> None:
    # One implementation per law: the public function is the kernel behind the checks.
    expected = law(*args, **kwargs)
    original = getattr(components, kernel)
    calls = []

    def spy(*a, **k):
        calls.append(a)
        return original(*a, **k)

    monkeypatch.setattr(components, kernel, spy)
    np.testing.assert_array_equal(law(*args, **kwargs), expected)
    assert len(calls) == 1


def test_kernels_pass_nan_through_without_raising() -> None:
    v = np.array([0.3, np.nan, -0.2, np.inf])
    with np.errstate(all="ignore"):
        results = {
            "spring": components._progressive_spring_force(v, 24e3, 0.06, 3.0, 8000.0, 0.085, 0.0, 0.0),
            "spring_smooth": components._progressive_spring_force(v, 24e3, 0.06, 3.0, 8000.0, 0.085, 1e-3, 1e5),
            "stiffness": components._progressive_spring_stiffness(v, 24e3, 0.06, 3.0, 8000.0, 0.085, 0.0, 0.0),
            "damper": components._damper_force(v, 1200.0, 3000.0, 0.35, 0.13, 0.01, 1e-3),
            "damper_exact": components._damper_force(v, 1200.0, 3000.0, 0.35, 0.13, 0.0, 0.0),
            "dahl": components._dahl_friction_rate(np.array([10.0, 10.0, np.nan, 10.0]), v, 80.0, 5e4),
        }
    for name, r in results.items():
        assert np.isnan(r[1]), name  # NaN in, NaN out: the integrator sees the row diverge
        assert np.isfinite(r[0]), name
    assert np.isnan(results["dahl"][2])
    # the other rows are the public law's values
    np.testing.assert_array_equal(results["damper"][[0, 2]], damper_force(v[[0, 2]], **DAMPER, knee_smoothing=0.01,
                                                                         sign_smoothing=1e-3))


def test_kernel_smoothing_matches_softplus_and_zero_skips_it(monkeypatch) -> None:
    t = np.linspace(-0.5, 0.5, 2001)
    for scale in (1e-3, 0.01, 0.1):
        np.testing.assert_allclose(components._ramp(t, scale), scale * np.logaddexp(0.0, t / scale),
                                   rtol=1e-14, atol=1e-18)
    # mixed per-element scales: the exact ramp where the scale is 0
    scale = np.where(t > 0, 0.01, 0.0)
    np.testing.assert_allclose(components._ramp(t, scale),
                               np.where(t > 0, 0.01 * np.logaddexp(0.0, t / 0.01), np.maximum(t, 0.0)), rtol=1e-14)

    def refuse(*args: object) -> None:
        raise AssertionError("softplus evaluated with zero smoothing")

    monkeypatch.setattr(components, "_softplus_ramp", refuse)
    np.testing.assert_array_equal(components._ramp(t, 0.0), np.maximum(t, 0.0))
    np.testing.assert_allclose(damper_force(np.array([0.10, 0.52, -0.52, 1.0]), **DAMPER),
                               [300.0, 799.5, -319.8, 1303.5], rtol=1e-12)
    np.testing.assert_allclose(progressive_spring_force(np.array([0.050, 0.070, 0.085]), **SPRING),
                               [1200.0, 2192.0, 10040.0], rtol=1e-12)


def test_public_laws_keep_scalar_and_broadcast_shapes() -> None:
    assert damper_force(0.52, **DAMPER).shape == ()
    # velocity (3, 1) against per-design parameters (4,): a (3, 4) result, as before
    v = np.array([[-0.5], [0.1], [0.52]])
    c_b = np.array([900.0, 1200.0, 1500.0, 1800.0])
    f = damper_force(v, c_b, 3000.0, 0.35, 0.13, knee_smoothing=0.01, sign_smoothing=1e-3)
    assert f.shape == (3, 4)
    np.testing.assert_array_equal(f[:, 1], damper_force(v[:, 0], **DAMPER, knee_smoothing=0.01,
                                                        sign_smoothing=1e-3))
    rate = dahl_friction_rate(np.array([[0.0, 40.0]]), 0.1, np.array([[80.0], [100.0]]), 1e5)
    np.testing.assert_allclose(rate, 1e4 * (1.0 - np.array([[0.0, 0.5], [0.0, 0.4]])))


# --------------------------------------------------------------------------- hydro-bush


def _hydro_branch_response(k: float, kappa: float, f_peak: float, f: float) -> complex:
    """Complex stiffness of the hydro-bush from a time integration of its branch: rubber rate ``k`` plus a
    spring ``k_h = (κ - 1) k`` in series with a damper that relaxes as ``τ u̇ = δ - u``, under
    ``δ = sin ωt``; the steady cycle's force projected on ``e^{jωt}``."""
    from chassisopt.vehicle.laws import hydro_bush_time_constant

    tau = float(hydro_bush_time_constant(kappa, f_peak))
    k_h = (kappa - 1.0) * k
    w = 2 * np.pi * f
    t_end = 10.0 * tau + 20.0 / f
    sol = solve_ivp(lambda t, u: (np.sin(w * t) - u) / tau, (0.0, t_end), [0.0], rtol=1e-10, atol=1e-13,
                    dense_output=True)
    t = np.linspace(t_end - 10.0 / f, t_end, 20001)
    delta = np.sin(w * t)
    force = k * delta + k_h * (delta - sol.sol(t)[0])
    # F = Re(K* e^{jωt}) sin-phase: F = K' sin ωt + K'' cos ωt
    k_storage = 2 * np.trapezoid(force * np.sin(w * t), t) / (t[-1] - t[0])
    k_loss = 2 * np.trapezoid(force * np.cos(w * t), t) / (t[-1] - t[0])
    return complex(k_storage, k_loss)


@pytest.mark.parametrize("f", [2.0, 10.0, 18.0, 40.0])
def test_hydro_bush_time_response_is_its_closed_form_dynamic_stiffness(f: float) -> None:
    """docs/physics.md §1.1: the branch integrated in time has the complex stiffness of the closed form."""
    k, kappa, f_peak = 5e5, 3.0, 18.0
    expected = complex(components.hydro_bush_dynamic_stiffness(k, kappa, f_peak, f))
    got = _hydro_branch_response(k, kappa, f_peak, f)
    assert got.real == pytest.approx(expected.real, rel=2e-3)
    assert got.imag == pytest.approx(expected.imag, rel=2e-3)


def test_hydro_bush_limits_and_loss_angle_peak() -> None:
    """K at rest, κ K at high frequency, loss angle largest at f_p with tan δ = (κ - 1) / (2 √κ)."""
    k, kappa, f_peak = 5e5, 3.0, 18.0
    f = np.linspace(0.0, 200.0, 200001)
    kd = components.hydro_bush_dynamic_stiffness(k, kappa, f_peak, f)
    assert kd[0] == pytest.approx(k)
    assert abs(components.hydro_bush_dynamic_stiffness(k, kappa, f_peak, 1e6)) == pytest.approx(kappa * k, rel=1e-6)
    loss = kd.imag / kd.real
    assert f[np.argmax(loss)] == pytest.approx(f_peak, abs=2e-3)
    assert loss.max() == pytest.approx((kappa - 1) / (2 * np.sqrt(kappa)), rel=1e-9)
    assert np.degrees(np.arctan(loss.max())) == pytest.approx(30.0, abs=1e-6)  # κ = 3
    assert np.all(np.diff(kd.real) >= 0)  # storage stiffness rises with frequency


def test_hydro_bush_rejects_a_stiffening_of_one_or_less() -> None:
    with pytest.raises(Exception, match="stiffening"):
        components.hydro_bush_time_constant(1.0, 18.0)
    with pytest.raises(Exception, match="peak_frequency"):
        components.hydro_bush_dynamic_stiffness(5e5, 3.0, 0.0, 10.0)
