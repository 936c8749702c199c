"""Magic Formula tyre against docs/physics.md §3.2's test values and its own structure."""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.vehicle.magic_formula import MagicFormulaTyre, relaxed_slip_rate


@pytest.fixture(scope="module")
def tyre() -> MagicFormulaTyre:
    return MagicFormulaTyre.shipped()


# docs/physics.md §3.2 [C]: F_z (N) -> K_yα (N/rad), F_y at α = 1, 2, 4, 6, 10 deg (ISO sign, shifts included)
LATERAL = {
    2000: (-26609.0, [-435.1, -854.7, -1478.7, -1798.1, -1986.7]),
    3000: (-37467.0, [-613.4, -1214.7, -2131.8, -2611.1, -2892.0]),
    4000: (-46009.0, [-752.7, -1504.9, -2693.0, -3341.8, -3732.1]),
    6000: (-56303.0, [-921.2, -1872.5, -3498.1, -4509.7, -5201.2]),
}


def test_lateral_force_reproduces_the_test_values(tyre):
    alpha = np.radians([1.0, 2.0, 4.0, 6.0, 10.0])
    for fz, (stiffness, forces) in LATERAL.items():
        np.testing.assert_allclose(tyre.cornering_stiffness(fz), stiffness, rtol=5e-3)
        np.testing.assert_allclose(tyre.lateral_force(alpha, fz), forces, rtol=5e-3)
        # and in fact to the printed digits
        np.testing.assert_allclose(tyre.lateral_force(alpha, fz), forces, rtol=0, atol=0.06)


def test_lateral_force_vectorised_over_loads_and_angles(tyre):
    alpha = np.radians([1.0, 2.0, 4.0, 6.0, 10.0])
    loads = np.array(list(LATERAL))[:, None]
    table = np.array([f for _, f in LATERAL.values()])
    np.testing.assert_allclose(tyre.lateral_force(alpha[None, :], loads), table, atol=0.06)


def test_without_shifts_peak_and_value(tyre):
    plain = tyre.without_lateral_shifts()
    np.testing.assert_allclose(plain.lateral_force(np.radians(2.0), 4000.0), -1560.7, atol=0.1)
    alpha = np.radians(np.linspace(0.0, 25.0, 25001))
    fy = plain.lateral_force(alpha, 4000.0)
    np.testing.assert_allclose(fy.min(), -3960.0, rtol=1e-4)          # D_y = μ_y F_z
    assert abs(np.degrees(alpha[fy.argmin()]) - 14.5) < 0.1
    # no shifts: zero at zero slip; odd in α once the curvature's asymmetry pEy3 is 0 too
    assert plain.lateral_force(0.0, 3500.0) == 0.0
    a = np.linspace(-0.3, 0.3, 61)
    sym = MagicFormulaTyre({**plain.coefficients, "PEY3": 0.0})
    np.testing.assert_allclose(sym.lateral_force(-a, 3500.0), -sym.lateral_force(a, 3500.0), atol=1e-9)
    assert not np.allclose(plain.lateral_force(-a, 3500.0), -plain.lateral_force(a, 3500.0))
    # the slope at zero is the cornering stiffness
    h = 1e-7
    slope = (plain.lateral_force(h, 3500.0) - plain.lateral_force(-h, 3500.0)) / (2 * h)
    np.testing.assert_allclose(slope, plain.cornering_stiffness(3500.0), rtol=1e-6)


def test_longitudinal_force_reproduces_the_test_values(tyre):
    np.testing.assert_allclose(tyre.longitudinal_slip_stiffness(4000.0), 86040.0, rtol=5e-3)
    np.testing.assert_allclose(tyre.longitudinal_force([0.01, 0.05, 0.10], 4000.0), [683.8, 3377.6, 4642.1],
                               rtol=5e-3)


def test_scaling_factors_act_as_defined(tyre):
    stiff = tyre.scaled(LKY=1.3)
    np.testing.assert_allclose(stiff.cornering_stiffness(4000.0), 1.3 * tyre.cornering_stiffness(4000.0))
    grip = tyre.without_lateral_shifts().scaled(LMUY=0.8)
    a = np.radians(np.linspace(0.0, 30.0, 3001))
    assert np.isclose(grip.lateral_force(a, 4000.0).min(), 0.8 * -3960.0, rtol=1e-4)
    # the slope at zero is unchanged by friction scaling (B_y compensates D_y)
    h = 1e-7
    np.testing.assert_allclose((grip.lateral_force(h, 4000.0) - grip.lateral_force(-h, 4000.0)) / (2 * h),
                               tyre.cornering_stiffness(4000.0), rtol=1e-6)
    with pytest.raises(ConfigError, match="'LKZ' is not a scaling factor"):
        tyre.scaled(LKZ=1.0)


def test_combined_slip_reduces_to_pure_slip_and_shares_grip(tyre):
    alpha = np.radians(np.linspace(-12, 12, 25))
    fx, fy = tyre.combined_forces(0.0, alpha, 4000.0)
    np.testing.assert_allclose(fy, tyre.lateral_force(alpha, 4000.0), rtol=1e-12)
    kappa = np.linspace(-0.2, 0.2, 21)
    fx, fy = tyre.combined_forces(kappa, 0.0, 4000.0)
    np.testing.assert_allclose(fx, tyre.longitudinal_force(kappa, 4000.0), rtol=1e-12)
    # braking or driving at 4 deg slip costs side force, and slip angle costs traction
    _, fy_k = tyre.combined_forces(np.array([0.0, 0.05, 0.1, 0.2]), np.radians(4.0), 4000.0)
    assert np.all(np.diff(np.abs(fy_k)) < 0)
    fx_a, _ = tyre.combined_forces(0.1, np.radians([0.0, 2.0, 4.0, 8.0]), 4000.0)
    assert np.all(np.diff(fx_a) < 0)


def test_no_load_no_force(tyre):
    assert tyre.lateral_force(0.1, 0.0) == 0.0
    assert tyre.lateral_force(0.1, -50.0) == 0.0
    assert tyre.longitudinal_force(0.1, 0.0) == 0.0
    assert tyre.cornering_stiffness(0.0) == 0.0


def test_relaxation_length_and_first_order_lag(tyre):
    # MF5.2: σ = pTy1 sin(2 atan(Fz/(pTy2 Fz0))) R0 -> 2.1 · 0.8 · 0.313 m at the nominal load
    np.testing.assert_allclose(tyre.relaxation_length(4000.0), 2.1 * 0.8 * 0.313, rtol=1e-12)
    assert tyre.scaled(LSGAL=0.5).relaxation_length(4000.0) == pytest.approx(0.5 * 2.1 * 0.8 * 0.313)
    # the relaxed slip of a step follows 1 - exp(-V t / σ): RK4 on the rate
    sigma, speed, dt = 0.45, 27.78, 1e-4
    a, t = 0.0, 0.0
    for _ in range(300):
        k1 = relaxed_slip_rate(a, 0.01, speed, sigma)
        k2 = relaxed_slip_rate(a + dt / 2 * k1, 0.01, speed, sigma)
        k3 = relaxed_slip_rate(a + dt / 2 * k2, 0.01, speed, sigma)
        k4 = relaxed_slip_rate(a + dt * k3, 0.01, speed, sigma)
        a, t = a + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
    np.testing.assert_allclose(a, 0.01 * (1 - np.exp(-speed * t / sigma)), rtol=1e-9)
    with pytest.raises(ConfigError, match="relaxation_length must be > 0 m, got 0.0"):
        relaxed_slip_rate(0.0, 0.01, speed, 0.0)


def test_bad_input_is_named(tyre):
    with pytest.raises(ConfigError, match="lateral_force: vertical_load must be finite, got nan"):
        tyre.lateral_force(0.01, np.nan)
    with pytest.raises(ConfigError, match="FNOMIN must be > 0"):
        MagicFormulaTyre({"FNOMIN": 0.0, "UNLOADED_RADIUS": 0.3})
    with pytest.raises(ConfigError, match="PCY1 must be a finite number"):
        MagicFormulaTyre({"FNOMIN": 4000.0, "UNLOADED_RADIUS": 0.3, "PCY1": "x"})
