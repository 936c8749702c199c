"""Index functions of output signals against closed forms (p-p, RMS, ISO 2631 weighted RMS, D50)."""

import math

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.simulate.base import Index
from chassisopt.simulate.signals import SignalIndex, crossing_time, delay_50, peak_to_peak, rms, steady_value
from chassisopt.vehicle.comfort import weighted_rms as comfort_weighted_rms
from chassisopt.vehicle.comfort import weighting_response


def _ix(function, **kw):
    return SignalIndex(Index("x", "m/s^2"), kw.pop("signal", "a"), function, **kw)


def test_pp_and_rms_of_a_sine_over_whole_periods():
    t = np.arange(0, 2.0, 1e-4)
    a = 3.0 * np.sin(2 * np.pi * 5 * t)
    assert _ix("pp").compute({"a": a}, t) == pytest.approx(6.0, rel=1e-6)
    assert _ix("rms").compute({"a": a}, t) == pytest.approx(3.0 / math.sqrt(2), rel=1e-9)
    assert _ix("abs_max").compute({"a": -a}, t) == pytest.approx(3.0, rel=1e-6)
    assert _ix("max", start=0.5, end=0.55).compute({"a": a}, t) == pytest.approx(a[(t >= 0.5) & (t <= 0.55)].max())
    assert _ix("mean").compute({"a": a + 1}, t) == pytest.approx(1.0, abs=1e-9)
    assert _ix("final", scale=1000.0).compute({"a": t}, t) == pytest.approx(t[-1] * 1000)
    # vectorised forms, rows are designs
    np.testing.assert_allclose(peak_to_peak(np.stack([a, 2 * a])), [6.0, 12.0], rtol=1e-6)
    np.testing.assert_allclose(rms(np.stack([a, 2 * a])), [3 / math.sqrt(2), 6 / math.sqrt(2)], rtol=1e-9)


def test_weighted_rms_of_a_sine_is_the_weighting_gain_times_its_rms():
    fs = 2000.0
    t = np.arange(0, 20.0, 1 / fs)
    a = np.sin(2 * np.pi * 5 * t)
    got = _ix("weighted_rms", weighting="Wk", start=5.0).compute({"a": a}, t)
    gain = abs(weighting_response("Wk", 5.0))  # 1.0388 (ISO 2631-1 Table 3: 1.037 at 5 Hz)
    assert got == pytest.approx(gain / math.sqrt(2), rel=2e-3)
    # the same function the built-in models use, with the same discard
    assert got == pytest.approx(float(comfort_weighted_rms(a[None, :], fs, "Wk", discard=5.0)[0]), rel=1e-12)


def test_weighted_rms_needs_uniform_sampling():
    t = np.sort(np.random.default_rng(0).uniform(0, 5, 6000))
    with pytest.raises(ConfigError, match="sampled uniformly"):
        _ix("weighted_rms", weighting="Wk").compute({"a": np.sin(t)}, t)


def test_steady_value_and_50_percent_delay_of_a_first_order_step():
    tau = 0.15
    t = np.arange(0, 4.0, 1e-4)
    response = 2.0 * (1 - np.exp(-t / tau))
    steering = np.clip(t / 0.2, 0, 1) * 90.0  # 90 deg in 0.2 s: reaches 50 % at 0.1 s
    assert float(steady_value(response[None, :], t, window=0.5)[0]) == pytest.approx(2.0, rel=1e-9)
    assert float(crossing_time(response[None, :], t, np.array([1.0]))[0]) == pytest.approx(tau * math.log(2), abs=1e-7)
    got = _ix("delay_50", signal="ay", reference="steer").compute({"ay": response, "steer": steering}, t)
    assert got == pytest.approx(tau * math.log(2) - 0.1, abs=1e-7)
    assert _ix("delay_50", signal="ay", origin=0.05).compute({"ay": response}, t) == pytest.approx(
        tau * math.log(2) - 0.05, abs=1e-7)
    # a falling step is handled the same way
    assert float(delay_50(-response[None, :], t)[0]) == pytest.approx(tau * math.log(2), abs=1e-7)
    assert _ix("steady", signal="ay").compute({"ay": response}, t) == pytest.approx(2.0, rel=1e-9)


def test_a_signal_that_cannot_give_its_index_is_a_clear_error():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match=r"no output 'acc' in the results \(did you mean 'ac'\?\)"):
        _ix("pp", signal="acc").compute({"ac": t}, t)
    with pytest.raises(ValueError, match="not one value"):
        _ix("value").compute({"a": t}, t)
    with pytest.raises(ValueError, match="needs a time series"):
        _ix("rms").compute({"a": t}, None)
    with pytest.raises(ValueError, match="is not finite at t = 0.5 s"):
        _ix("rms").compute({"a": np.where(t == 0.5, np.nan, t)}, t)
    with pytest.raises(ValueError, match="never reaches 50 %"):
        _ix("delay_50").compute({"a": np.zeros(11)}, t)
    assert _ix("value").compute({"a": 2.5}, None) == 2.5


def test_index_definitions_are_checked():
    with pytest.raises(ConfigError, match=r"function 'p2p' is not one of .* \(did you mean 'pp'\?\)"):
        _ix("p2p")
    with pytest.raises(ConfigError, match="weighted_rms needs weighting"):
        _ix("weighted_rms")
    with pytest.raises(ConfigError, match="reference is only for function = 'delay_50'"):
        _ix("rms", reference="b")
    with pytest.raises(ConfigError, match="start .* must be before end"):
        _ix("rms", start=2.0, end=1.0)
