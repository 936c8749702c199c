"""ISO 2631-1 weightings against the analytic values of docs/physics.md §1.4."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from chassisopt.vehicle.comfort import (
    discomfort,
    vibration_dose_value,
    weighted_rms,
    weighted_signal,
    weighting_response,
    weighting_sos,
)

FREQ = np.array([0.5, 1, 2, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 31.5, 50, 80])
# docs/physics.md §1.4, analytic filter x 1000 [C].
WK = np.array([418.2, 482.5, 531.4, 967.2, 1038.8, 1054.4, 1036.4, 988.4, 902.3, 768.7, 635.9, 404.8, 245.8, 132.4])
WD = np.array([852.8, 1011.0, 890.2, 511.9, 409.1, 323.1, 253.1, 201.7, 160.9, 125.4, 100.2, 63.2, 38.8, 21.1])
# Nominal 1/3-octave band centres 0.5-80 Hz.
THIRD_OCTAVES = np.array(
    [0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80]
)


@pytest.mark.parametrize(("kind", "table"), [("Wk", WK), ("Wd", WD)])
def test_analytic_weighting_matches_table(kind: str, table: np.ndarray) -> None:
    np.testing.assert_allclose(np.abs(weighting_response(kind, FREQ)) * 1000, table, rtol=2e-3)


def test_known_pitfalls() -> None:
    # Not doubled by (f6/f5)^2: Wk(1 Hz) is 0.4825, not 0.964.
    np.testing.assert_allclose(abs(weighting_response("Wk", 1.0)), 0.4825, rtol=2e-4)
    # The printed Wd(10 Hz) = 0.212 is ~5 % off the exact filter's 0.2017 (flagged in docs/physics.md §1.4).
    assert abs(abs(weighting_response("Wd", 10.0)) / 0.212 - 1) > 0.04
    # Case-insensitive kind, any array shape.
    assert weighting_response("wk", np.ones((2, 3))).shape == (2, 3)


@pytest.mark.parametrize("kind", ["Wk", "Wd"])
def test_digital_filter_matches_analytic(kind: str) -> None:
    analytic = np.abs(weighting_response(kind, THIRD_OCTAVES))
    # fs = 2 kHz, the rate the ride models use: whole 0.5-80 Hz range within 2 % (measured 0.84 % at 80 Hz).
    _, h = signal.sosfreqz(weighting_sos(kind, 2000.0), worN=THIRD_OCTAVES, fs=2000.0)
    np.testing.assert_allclose(np.abs(h), analytic, rtol=0.02)
    # fs = 1 kHz, the lowest accepted: within 2 % up to 31.5 Hz (measured 0.34 %); -3.4 % at 80 Hz.
    _, h = signal.sosfreqz(weighting_sos(kind, 1000.0), worN=THIRD_OCTAVES, fs=1000.0)
    low = THIRD_OCTAVES <= 31.5
    np.testing.assert_allclose(np.abs(h[low]), analytic[low], rtol=0.02)


def test_unit_sine_at_5_hz() -> None:
    fs = 1000.0
    t = np.arange(0, 25.0, 1 / fs)
    a_w = weighted_rms(np.sin(2 * np.pi * 5 * t), fs, "Wk", discard=5.0)
    np.testing.assert_allclose(a_w, 1.0388 / np.sqrt(2), rtol=2e-3)  # 0.7346 m/s²


def test_batch_axis_and_combined_quantities() -> None:
    fs = 1000.0
    t = np.arange(0, 20.0, 1 / fs)
    acc = np.stack([np.sin(2 * np.pi * f * t) for f in (1.0, 5.0, 10.0)])  # (n_designs, n_samples)
    rms = weighted_rms(acc, fs, "Wd", discard=5.0)
    assert rms.shape == (3,)
    np.testing.assert_allclose(rms, np.abs(weighting_response("Wd", [1.0, 5.0, 10.0])) / np.sqrt(2), rtol=3e-3)
    np.testing.assert_allclose(weighted_rms(acc.T, fs, "Wd", axis=0, discard=5.0), rms, rtol=1e-12)
    np.testing.assert_allclose(weighted_signal(acc, fs, "Wd")[1], weighted_signal(acc[1], fs, "Wd"))

    # VDV of a steady sine of weighted amplitude A over T: (3 T / 8)^(1/4) A.
    vdv = vibration_dose_value(acc[1], fs, "Wk", discard=5.0)
    amplitude = abs(weighting_response("Wk", 5.0))
    np.testing.assert_allclose(vdv, (3 * 15.0 / 8) ** 0.25 * amplitude, rtol=3e-3)

    # D = (a_wx² + a_wz²)^½, Wd on x and Wk on z.
    d = discomfort(acc[:1], acc[1:2], fs, discard=5.0)
    expected = np.hypot(abs(weighting_response("Wd", 1.0)), abs(weighting_response("Wk", 5.0))) / np.sqrt(2)
    np.testing.assert_allclose(d, [expected], rtol=3e-3)


def test_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="fs"):
        weighting_sos("Wk", 500.0)
    with pytest.raises(ValueError, match="Wd"):
        weighting_sos("Wz", 2000.0)
    with pytest.raises(ValueError, match="discard"):
        weighted_rms(np.zeros(1000), 1000.0, "Wk", discard=2.0)
    with pytest.raises(ValueError, match="same shape"):
        discomfort(np.zeros((2, 1000)), np.zeros((3, 1000)), 1000.0)
