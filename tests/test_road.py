"""Road inputs: obstacles and ISO 8608 random profiles (docs/physics.md §1.5)."""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.vehicle.road import (
    ISO8608_CLASSES,
    SEED_EVENT_SPEEDS,
    Obstacle,
    cleat,
    cleat_event,
    event_conditions,
    isotropic_coherence,
    iso8608_band_variance,
    iso8608_profile,
    iso8608_psd,
    pothole,
    pothole_event,
    rough_road_event,
)

B = 1.5  # m, track width of the docs/physics.md §1.5 coherence table
# docs/physics.md §1.5, rounded to 3 decimals; the exact value at 0.05 is 0.84147, printed 0.842.
COHERENCE_TABLE = {0.02: 0.959, 0.05: 0.842, 0.1: 0.626, 0.2: 0.307, 0.5: 0.026, 1.0: 0.0003}
TABLE_TOLERANCE = 1e-3


def test_obstacles() -> None:
    x = np.arange(0.0, 2.0, 0.001)
    z = cleat(x, start=1.0)
    assert z.max() == 0.025 and np.count_nonzero(z) == 100  # 100 mm at 1 mm, half-open
    assert np.array_equal(Obstacle(1.0, 0.1, 0.025).profile(x), z)
    hole = pothole(x, start=0.5)
    assert hole.min() == -0.06 and np.count_nonzero(hole) == 500
    per_design = cleat(x, start=np.array([[0.5], [1.0]]))
    assert per_design.shape == (2, x.size) and np.array_equal(per_design[1], z)
    with pytest.raises(ValueError, match="length"):
        cleat(x, start=0.0, length=0.0)
    with pytest.raises(ValueError, match="length"):
        Obstacle(0.0, -1.0, 0.02)


def test_class_table_and_psd() -> None:
    means = [ISO8608_CLASSES[c].mean for c in "ABCDEFGH"]
    np.testing.assert_allclose(means, 16e-6 * 4.0 ** np.arange(8))
    assert ISO8608_CLASSES["B"].lower == 32e-6 and ISO8608_CLASSES["B"].upper == 128e-6
    assert ISO8608_CLASSES["A"].lower == 0 and ISO8608_CLASSES["H"].upper == np.inf
    np.testing.assert_allclose(iso8608_psd(0.1, "c"), 256e-6)
    np.testing.assert_allclose(iso8608_psd([0.05, 0.2], 64e-6), [256e-6, 16e-6])
    # Gd(Ω0 = 1 rad/m) column: Gd(Ω) = Gd(n)/2π at n = Ω/2π; class A mean ≈ 1e-6 m³.
    np.testing.assert_allclose(iso8608_psd(1 / (2 * np.pi), "A") / (2 * np.pi), 1e-6, rtol=0.01)
    with pytest.raises(ValueError, match="A, B, C, D, E, F, G, H"):
        iso8608_psd(0.1, "Z")
    with pytest.raises(ValueError, match="road_class"):
        iso8608_psd(0.1, -1.0)
    with pytest.raises(ValueError, match="n must be"):
        iso8608_psd(0.0, "A")


@pytest.mark.parametrize(("road_class", "sigma_mm"), [("A", 3.81), ("B", 7.61), ("C", 15.23), ("D", 30.45)])
def test_band_variance_physics_values(road_class: str, sigma_mm: float) -> None:
    sigma = np.sqrt(iso8608_band_variance(road_class, 0.011, 2.83))
    assert abs(sigma * 1e3 - sigma_mm) < 0.005


def test_profile_variance_is_the_band_variance() -> None:
    # 1000 m at 0.1 m holds exactly one period (L = N dx), n_max = 2.83 < Nyquist 5 cycles/m,
    # so the sample variance is Σ A_k²/2 = σ_z² by construction.
    x = np.arange(10_000) * 0.1
    target = iso8608_band_variance("C", 0.011, 2.83)
    z_left, z_right = iso8608_profile(x, "C", track_width=B, rng=3)
    np.testing.assert_allclose(np.var(z_left), target, rtol=1e-9)
    assert abs(np.var(z_left) / target - 1) < 0.03
    assert abs(np.mean(z_left)) < 1e-12
    # The right track has the same PSD in expectation only (its ψ mix is random per bin).
    assert abs(np.var(z_right) / target - 1) < 0.15
    # 500 m at 1 cm, the ride-model grid, is exact as well.
    z500, _ = iso8608_profile(np.arange(50_000) * 0.01, "B", track_width=B, rng=4)
    np.testing.assert_allclose(np.var(z500), iso8608_band_variance("B", 0.011, 2.83), rtol=1e-9)


def test_isotropic_coherence_values() -> None:
    n = np.array(list(COHERENCE_TABLE))
    np.testing.assert_allclose(isotropic_coherence(n, B), list(COHERENCE_TABLE.values()), atol=TABLE_TOLERANCE)
    np.testing.assert_allclose(isotropic_coherence(0.05, B), 0.84147, atol=1e-5)
    assert isotropic_coherence(0.0, B) == 1.0
    assert isotropic_coherence(0.3, 0.0) == 1.0
    far = isotropic_coherence(np.array([50.0, 1e4]), B)
    assert np.all(np.isfinite(far)) and np.all(far < 1e-100)


def _spectra(z: np.ndarray) -> np.ndarray:
    return np.fft.rfft(z) / z.size


def test_right_track_is_gamma_mix_of_left_exactly() -> None:
    # Same seed, same phases: with coherence 0 the right track is the independent part ψ alone,
    # so per frequency bin C_R = γ C_L + √(1-γ²) C_R0 and γ can be solved for exactly.
    length, dx = 100.0, 0.1
    x = np.arange(int(length / dx)) * dx
    z_l, z_r = iso8608_profile(x, "C", track_width=B, rng=11)
    _, z_r0 = iso8608_profile(x, "C", track_width=B, rng=11, coherence=lambda n, b: np.zeros_like(n))
    c_l, c_r, c_r0 = _spectra(z_l), _spectra(z_r), _spectra(z_r0)
    for n, expected in COHERENCE_TABLE.items():
        k = round(n * length)
        # Solve c_r = α c_l + β c_r0 for real α, β (two real equations).
        matrix = np.array([[c_l[k].real, c_r0[k].real], [c_l[k].imag, c_r0[k].imag]])
        alpha, beta = np.linalg.solve(matrix, [c_r[k].real, c_r[k].imag])
        assert abs(alpha - expected) < TABLE_TOLERANCE
        np.testing.assert_allclose(alpha, isotropic_coherence(n, B), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(beta, np.sqrt(1 - isotropic_coherence(n, B) ** 2), rtol=1e-9)
    # Coherence 1 gives identical tracks.
    z_same, z_same_r = iso8608_profile(x, "C", track_width=B, rng=11, coherence=lambda n, b: 1.0)
    np.testing.assert_allclose(z_same_r, z_same, atol=1e-15)
    np.testing.assert_allclose(z_same, z_l, atol=1e-15)


def test_sample_coherence_over_realisations() -> None:
    # Ensemble estimate Re Σ C_L* C_R / √(Σ|C_L|² Σ|C_R|²) per bin; its standard error is
    # √((1-γ²)/(2M)) for M realisations, so the tolerance is 4 standard errors (<= 0.09).
    length, dx, m = 100.0, 0.1, 1000
    x = np.arange(int(length / dx)) * dx
    bins = np.array([round(n * length) for n in COHERENCE_TABLE])
    cross = np.zeros(bins.size)
    auto_l = np.zeros(bins.size)
    auto_r = np.zeros(bins.size)
    rng = np.random.default_rng(2024)
    for _ in range(m):
        z_l, z_r = iso8608_profile(x, "B", track_width=B, rng=rng)
        c_l, c_r = _spectra(z_l)[bins], _spectra(z_r)[bins]
        cross += (np.conj(c_l) * c_r).real
        auto_l += np.abs(c_l) ** 2
        auto_r += np.abs(c_r) ** 2
    estimate = cross / np.sqrt(auto_l * auto_r)
    gamma = np.array(list(COHERENCE_TABLE.values()))
    tolerance = 4 * np.sqrt((1 - gamma**2) / (2 * m)) + TABLE_TOLERANCE
    np.testing.assert_array_less(np.abs(estimate - gamma), tolerance)
    np.testing.assert_allclose(auto_r / auto_l, 1.0, atol=0.15)


def test_rng_reproducibility() -> None:
    x = np.arange(2000) * 0.05
    a = iso8608_profile(x, "C", track_width=B, rng=7)
    b = iso8608_profile(x, "C", track_width=B, rng=np.random.default_rng(7))
    c = iso8608_profile(x, "C", track_width=B, rng=8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.allclose(a[0], c[0])
    assert iso8608_profile(x, "C", track_width=B)[0].shape == x.shape  # rng=None works


def test_direct_sum_matches_fft_on_a_non_uniform_grid() -> None:
    x = np.arange(5000) * 0.02
    z_l, z_r = iso8608_profile(x, "D", track_width=B, rng=5)
    keep = np.ones(x.size, bool)
    keep[1::7] = False  # non-uniform: forces the direct sum, same period and phases
    d_l, d_r = iso8608_profile(x[keep], "D", track_width=B, rng=5, period=100.0)
    np.testing.assert_allclose(d_l, z_l[keep], rtol=0, atol=1e-12)
    np.testing.assert_allclose(d_r, z_r[keep], rtol=0, atol=1e-12)


def test_profile_rejects_bad_input() -> None:
    x = np.arange(1000) * 0.1
    with pytest.raises(ValueError, match="n_max"):
        iso8608_profile(x, "A", track_width=B, rng=0, n_min=1.0, n_max=0.5)
    with pytest.raises(ValueError, match="track_width"):
        iso8608_profile(x, "A", track_width=-1.0, rng=0)
    with pytest.raises(ValueError, match="coherence"):
        iso8608_profile(x, "A", track_width=B, rng=0, coherence=lambda n, b: 2.0)
    with pytest.raises(ValueError, match="increasing"):
        iso8608_profile(x[::-1], "A", track_width=B, rng=0)
    with pytest.raises(ValueError, match="valid|A, B"):
        iso8608_profile(x, "class C", track_width=B, rng=0)


def test_seed_event_conditions() -> None:
    names, kinds, speeds = zip(*event_conditions(SEED_EVENT_SPEEDS))
    assert names == ("cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120", "rough_60")
    assert kinds == ("cleat",) * 2 + ("pothole",) * 3 + ("rough",)
    assert speeds == (30.0, 50.0, 40.0, 80.0, 120.0, 60.0)
    assert event_conditions([("one_sided_pothole", [40])]) == (("one_sided_pothole_40", "one_sided_pothole", 40.0),)


def test_road_event_parameters_and_descriptions() -> None:
    parameters, text = cleat_event(30.0, length=0.1, height=0.025, duration=1.5)
    assert parameters == {"length": 0.1, "height": 0.025, "duration": 1.5}
    assert text == "100 x 25 mm cleat at 30 km/h"
    assert pothole_event(80.0, length=0.5, depth=0.06, duration=2.0) == (
        {"length": 0.5, "depth": 0.06, "duration": 2.0}, "0.5 m x 60 mm pothole at 80 km/h")
    assert pothole_event(40.0, length=0.5, depth=0.06, duration=2.0, track="left track").description == \
        "0.5 m x 60 mm pothole, left track, at 40 km/h"
    rough = rough_road_event(60.0, road_class="C", road_seed=0, duration=30.0, discard=3.0)
    assert list(rough.parameters) == ["road_class", "road_seed", "duration", "discard"]
    assert rough.description == "ISO 8608 class C road at 60 km/h (seed 0)"
