"""Tyre vertical force and enveloping models (docs/physics.md §1.6)."""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.vehicle.road import cleat, iso8608_profile
from chassisopt.vehicle.tyre import (
    TyreVertical,
    contact_half_length,
    enveloping_force,
    fixed_footprint,
    point_contact_force,
    tandem_cam,
)

R0 = 0.316  # m, 205/55 R16
CLEAT_HEIGHT, CLEAT_LENGTH = 0.025, 0.100
# Cam spacing l_s = 0.8 · 2a. The cam regression values of docs/physics.md §1.6 (0.240, 0.40/0.44/0.35 m) are reproduced
# with 2a = 130 mm (l_s = 104 mm, the fixed-footprint test's length), not with 2a(4 kN, 230 kN/m) = 117.7 mm.
SPACING_PHYSICS = 0.8 * 0.130
SPACING_MF = 0.8 * 2 * float(contact_half_length(4000.0, 230e3, R0))


def _cleat_road(dx: float) -> tuple[np.ndarray, np.ndarray]:
    """The 100 x 25 mm cleat at x = 0 on an integer-indexed grid (no arange rounding at the edges)."""
    k = np.arange(-round(1.0 / dx), round(1.5 / dx))
    x = k * dx
    z = np.where((k >= 0) & (k < round(CLEAT_LENGTH / dx)), CLEAT_HEIGHT, 0.0)
    np.testing.assert_array_equal(z, cleat(x, start=-dx / 2, length=CLEAT_LENGTH))  # same samples
    return x, z


def _analytic_single_cam(p: np.ndarray, c_e: float, cleat_end: float = CLEAT_LENGTH) -> np.ndarray:
    """Lowest point of one cam centred at p over the continuous step cleat on [0, cleat_end]."""
    d = np.maximum(np.maximum(-p, p - cleat_end), 0.0)
    r = np.minimum(d / R0, 1.0)
    h = R0 * (1 - (1 - r**c_e) ** (1 / c_e))
    return np.maximum(CLEAT_HEIGHT - h, 0.0)


def _analytic_tandem(
    x: np.ndarray, c_e: float, spacing: float, cleat_end: float = CLEAT_LENGTH
) -> tuple[np.ndarray, np.ndarray]:
    w_f = _analytic_single_cam(x + spacing / 2, c_e, cleat_end)
    w_r = _analytic_single_cam(x - spacing / 2, c_e, cleat_end)
    return (w_f + w_r) / 2, (w_f - w_r) / spacing


def _cam(x: np.ndarray, z: np.ndarray, c_e: float = 1.8, spacing: float = SPACING_PHYSICS, **kw):
    return tandem_cam(x, z, cam_half_length=R0, cam_half_height=R0, cam_order=c_e, cam_spacing=spacing, **kw)


# --------------------------------------------------------------------------- forces


def test_contact_length_physics_values() -> None:
    two_a = 2 * contact_half_length(4000.0, np.array([200e3, 230e3, 260e3]), R0)
    np.testing.assert_allclose(two_a * 1e3, [128.0, 118.0, 109.0], atol=0.5)
    assert contact_half_length(-100.0, 230e3, R0) == 0.0  # lifted tyre


def test_point_contact_lift_off() -> None:
    f = point_contact_force(np.array([0.01, 0.01, 0.0, -0.01]), np.array([0.0, -50.0, 1.0, 1.0]), 230e3, 100.0)
    np.testing.assert_allclose(f, [2300.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="vertical_stiffness"):
        point_contact_force(0.01, 0.0, 0.0, 100.0)


def test_enveloping_force_tilts_backwards_when_climbing() -> None:
    slope = np.array([0.0, 0.24, -0.24])
    f_z, f_x = enveloping_force(0.02, 0.0, slope, 230e3, 100.0)
    np.testing.assert_allclose(np.hypot(f_z, f_x), 4600.0)
    np.testing.assert_allclose(f_x / f_z, -slope)
    assert f_x[1] < 0 < f_x[2]


# --------------------------------------------------------------------------- fixed footprint


@pytest.mark.parametrize("dx", [1e-3, 0.7e-3])
def test_fixed_footprint_cleat(dx: float) -> None:
    x, z = _cleat_road(dx)
    w, slope = fixed_footprint(x, z, 0.130)
    # docs/physics.md §1.6 [C]: 25 mm · 100/130 = 19.2 mm.
    np.testing.assert_allclose(w.max(), CLEAT_HEIGHT * CLEAT_LENGTH / 0.130, atol=0.05e-3)
    np.testing.assert_allclose(np.abs(slope).max(), CLEAT_HEIGHT / 0.130, rtol=1e-9)


def test_fixed_footprint_keeps_a_ramp_and_batches() -> None:
    x = np.sort(np.random.default_rng(1).uniform(0, 5, 3000))  # any grid
    ramp = 0.02 * x + 0.1
    w, slope = fixed_footprint(x, np.stack([ramp, 2 * ramp]), np.array([0.12, 0.2]))
    inside = (x > 0.2) & (x < 4.8)
    np.testing.assert_allclose(w[0, inside], ramp[inside], rtol=1e-12)
    np.testing.assert_allclose(w[1, inside], 2 * ramp[inside], rtol=1e-12)
    np.testing.assert_allclose(slope[0, inside], 0.02, rtol=1e-9)
    np.testing.assert_allclose(slope[1, inside], 0.04, rtol=1e-9)


# --------------------------------------------------------------------------- tandem cam


@pytest.mark.parametrize(("c_e", "region"), [(1.8, 0.40), (2.0, 0.44), (1.5, 0.35)])
def test_tandem_cam_physics_values(c_e: float, region: float) -> None:
    dx = 1e-3
    x, z = _cleat_road(dx)
    w, tan_beta = _cam(x, z, c_e=c_e, spacing=SPACING_PHYSICS)
    if c_e == 1.8:
        assert abs(w.max() - 0.0250) < 0.2e-3  # measured 24.97 mm
        np.testing.assert_allclose(np.abs(tan_beta).max(), 0.240, rtol=0.02)  # measured 0.2402
    assert abs(np.count_nonzero(w > 1e-3) * dx - region) < 0.01  # measured 0.404 / 0.440 / 0.346 m


def test_tandem_cam_with_mf_swift_spacing() -> None:
    # The brief's interpretation, l_s = 0.8 · 2a(4 kN, 230 kN/m) = 94.2 mm. Reference values are the
    # analytic cam over the continuous cleat (not docs/physics.md §1.6, which used l_s = 104 mm): 25.0 mm, 0.261, 0.394 m.
    dx = 1e-3
    x, z = _cleat_road(dx)
    w, tan_beta = _cam(x, z, spacing=SPACING_MF)
    fine = np.arange(-1.0, 1.5, 1e-5)
    w_ref, tan_ref = _analytic_tandem(fine, 1.8, SPACING_MF)
    assert abs(w.max() - 0.0250) < 0.2e-3
    np.testing.assert_allclose(np.abs(tan_beta).max(), np.abs(tan_ref).max(), rtol=0.02)
    np.testing.assert_allclose(np.abs(tan_ref).max(), 0.261, atol=1e-3)
    assert abs(np.count_nonzero(w > 1e-3) * dx - np.count_nonzero(w_ref > 1e-3) * 1e-5) < 0.01


@pytest.mark.parametrize("c_e", [1.5, 1.8, 2.0])
def test_tandem_cam_converges_with_grid_spacing(c_e: float) -> None:
    errors = []
    for dx in (4e-3, 2e-3, 1e-3, 0.5e-3):
        x, z = _cleat_road(dx)
        w, tan_beta = _cam(x, z, c_e=c_e)
        # The samples of the half-open grid cleat span [0, 0.1 - dx]; against that continuous cleat the
        # dilation is exact (its edges are grid points), so the only grid error is the dx-shorter cleat.
        w_sampled, tan_sampled = _analytic_tandem(x, c_e, SPACING_PHYSICS, cleat_end=CLEAT_LENGTH - dx)
        np.testing.assert_allclose(w, w_sampled, rtol=0, atol=1e-7)
        np.testing.assert_allclose(tan_beta, tan_sampled, rtol=0, atol=1e-6)
        w_true, _ = _analytic_tandem(x, c_e, SPACING_PHYSICS)
        errors.append(np.abs(w - w_true).max())
    assert errors[2] < 0.3e-3  # vs the continuous 100 mm cleat at 1 mm spacing (measured 0.22-0.25 mm)
    assert all(b < 0.6 * a for a, b in zip(errors, errors[1:]))  # first order in dx


def _brute_force_cam(x, z, a_e, b_e, c_e, spacing):
    """Dilation over the whole ±a_e window, no skipping: the definition."""
    dx = x[1] - x[0]
    pad = int(np.ceil((a_e + spacing) / dx)) + 2
    zp = np.pad(z, pad, mode="edge")
    heights = []
    for shift in (spacing / 2, -spacing / 2):
        best = np.full(x.size, -np.inf)
        for k in range(int(np.floor((shift - a_e) / dx)), int(np.ceil((shift + a_e) / dx)) + 1):
            u = k * dx - shift
            if abs(u) <= a_e:
                h = b_e * (1 - (1 - (abs(u) / a_e) ** c_e) ** (1 / c_e))
                best = np.maximum(best, zp[pad + k : pad + k + x.size] - h)
        heights.append(best)
    return (heights[0] + heights[1]) / 2, (heights[0] - heights[1]) / spacing


def test_tandem_cam_window_skipping_is_exact_and_batches() -> None:
    x = np.arange(0.0, 8.0, 2e-3)
    z_left, z_right = iso8608_profile(x, "D", track_width=1.5, rng=9, n_max=20.0)
    roads = np.stack([z_left + cleat(x, start=4.0), z_right])
    a_e = np.array([0.30, 0.33])
    w, tan_beta = tandem_cam(x, roads, cam_half_length=a_e, cam_half_height=R0, cam_order=1.8, cam_spacing=0.09)
    for row in range(2):
        w_ref, tan_ref = _brute_force_cam(x, roads[row], a_e[row], R0, 1.8, 0.09)
        np.testing.assert_allclose(w[row], w_ref, rtol=0, atol=1e-15)
        np.testing.assert_allclose(tan_beta[row], tan_ref, rtol=0, atol=1e-12)


def test_tandem_cam_on_flat_road_and_incline() -> None:
    x = np.arange(0.0, 3.0, 1e-3)
    w, tan_beta = _cam(x, np.full(x.size, 0.05))
    np.testing.assert_allclose(w, 0.05, atol=1e-6)
    np.testing.assert_allclose(tan_beta, 0.0, atol=1e-5)
    w, tan_beta = _cam(x, 0.03 * x)
    inside = (x > 0.5) & (x < 2.5)
    np.testing.assert_allclose(tan_beta[inside], 0.03, rtol=1e-3)


def test_tandem_cam_rejects_bad_input() -> None:
    x, z = _cleat_road(1e-3)
    with pytest.raises(ValueError, match="uniform"):
        jittered = np.sort(x + np.random.default_rng(0).uniform(0, 1e-4, x.size))
        tandem_cam(jittered, z, cam_half_length=R0, cam_half_height=R0, cam_spacing=0.1)
    with pytest.raises(ValueError, match="cam_order"):
        _cam(x, z, c_e=0.5)
    with pytest.raises(ValueError, match="z_road"):
        _cam(x, z[:-1])
    with pytest.raises(ValueError, match="cam_half_length"):
        tandem_cam(x, np.stack([z, z]), cam_half_length=np.ones(3) * R0, cam_half_height=R0, cam_spacing=0.1)


def test_tyre_vertical_defaults() -> None:
    tyre = TyreVertical()
    assert tyre.cam_half_length == R0 and tyre.cam_half_height == R0
    np.testing.assert_allclose(tyre.cam_spacing(4000.0), SPACING_MF)
    np.testing.assert_allclose(tyre.cam_spacing(4000.0), 0.0942, atol=1e-4)
    x, z = _cleat_road(1e-3)
    w, tan_beta = tyre.effective_road(x, z, 4000.0)
    w_ref, tan_ref = _cam(x, z, spacing=SPACING_MF)
    np.testing.assert_array_equal(w, w_ref)
    np.testing.assert_array_equal(tan_beta, tan_ref)
    with pytest.raises(ValueError, match="vertical_stiffness"):
        TyreVertical(vertical_stiffness=-1.0)
    with pytest.raises(ValueError, match="ellipse_order"):
        TyreVertical(ellipse_order=0.5)


def test_point_contact_force_wraps_its_unchecked_kernel(monkeypatch) -> None:
    from chassisopt.vehicle import tyre

    rho = np.array([0.01, 0.01, 0.0, -0.01, np.nan, 0.02])
    rate = np.array([0.0, -50.0, 1.0, 1.0, 0.0, np.nan])
    # The kernel: no checks, NaN in gives NaN out (the public law had 0 for a NaN deflection).
    with np.errstate(all="ignore"):
        f = tyre._point_contact_force(rho, rate, 230e3, 100.0)
    np.testing.assert_array_equal(f[:4], [2300.0, 0.0, 0.0, 0.0])
    assert np.isnan(f[4:]).all()
    # The public law checks, then calls that kernel: one implementation.
    calls = []
    kernel = tyre._point_contact_force
    monkeypatch.setattr(tyre, "_point_contact_force", lambda *a: calls.append(a) or kernel(*a))
    np.testing.assert_array_equal(point_contact_force(rho[:4], rate[:4], 230e3, 100.0), f[:4])
    assert len(calls) == 1
    assert point_contact_force(0.01, 0.0, 230e3, 100.0).shape == ()
    assert point_contact_force(np.full((2, 1), 0.01), np.zeros(3), 230e3, 100.0).shape == (2, 3)
