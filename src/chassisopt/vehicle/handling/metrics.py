"""Indexes of the J-turn and the ISO 7401 step-response metrics (docs/physics.md §3.4)."""

from __future__ import annotations

import numpy as np

from ...simulate.base import Index

__all__ = ["JTURN_INDEXES", "step_response_metrics"]

JTURN_INDEXES = (
    Index("lateral_acc", "m/s^2", "target", "steady-state lateral acceleration (seed Acc-y)"),
    Index("sideslip_angle", "deg", "target", "steady-state sideslip at the centre of gravity (seed β; ISO sign, < 0)"),
    Index("roll_angle", "deg", "target", "steady-state roll angle (seed θ)"),
    Index("lateral_acc_delay", "s", "target", "D50 of lateral acceleration after 50 % of the handwheel input"),
    Index("yaw_rate_delay", "s", "target", "D50 of yaw rate after 50 % of the handwheel input"),
    Index("roll_angle_delay", "s", "target", "D50 of roll angle after 50 % of the handwheel input"),
    Index("yaw_rate_overshoot", "-", "target", "yaw-rate overshoot (peak - steady)/steady"),
    Index("yaw_rate_response_time", "s", "target", "ISO 7401 response time of yaw rate (90 %)"),
)


def _first_crossing(t: np.ndarray, s: np.ndarray, level: np.ndarray, start: int) -> np.ndarray:
    """Linearly interpolated first time ``s`` reaches ``level`` (per row) from sample *start* on; NaN if never."""
    above = s[:, start:] >= level[:, None]
    k = np.argmax(above, axis=1) + start
    found = above.any(axis=1) & (k > start)
    k = np.where(found, k, start + 1)
    rows = np.arange(s.shape[0])
    s0, s1 = s[rows, k - 1], s[rows, k]
    frac = np.where(s1 > s0, (level - s0) / np.where(s1 > s0, s1 - s0, 1.0), 0.0)
    out = t[k - 1] + frac * (t[k] - t[k - 1])
    return np.where(found, out, np.nan)


def step_response_metrics(t: np.ndarray, y: np.ndarray, *, origin: float, start: float,
                          steady_window: float, settle_window: float, settle_tolerance: float,
                          settle_floor: float = 0.0) -> dict[str, np.ndarray]:
    """Steady state, D50, 90 % response time and overshoot of step responses (ISO 7401, docs/physics.md §3.4).

    Parameters
    ----------
    t : ndarray of shape (n_samples,), s
        Sample times, increasing.
    y : ndarray of shape (n_designs, n_samples)
        One response per row.
    origin : float, s
        Time origin: the instant the input reaches 50 % of its final value.
    start : float, s
        Start of the input; crossings are searched from there on.
    steady_window : float, s
        The steady state is the mean over the last *steady_window*.
    settle_window : float, s
        The response is settled when it stays within the band over the last *settle_window*.
    settle_tolerance : float, -
        Half-width of the band as a share of ``|steady|``.
    settle_floor : float, optional
        Smallest half-width of the band, in the unit of ``y`` (for responses near 0).

    Returns
    -------
    dict of str to ndarray of shape (n_designs,)
        ``steady``; ``delay`` (D50: first interpolated crossing of 50 % of the
        steady state, minus *origin*); ``response_time`` (the same at 90 %);
        ``overshoot`` ((peak - steady)/steady after *origin*, 0 without
        overshoot); ``variation`` (largest deviation from the steady state over
        the settle window, share of ``|steady|``); ``settled`` (bool).
        Crossings are NaN where the level is never reached.
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    end = t[-1]
    steady = y[:, t >= end - steady_window - 1e-12].mean(axis=1)
    tail = y[:, t >= end - settle_window - 1e-12]
    deviation = np.abs(tail - steady[:, None]).max(axis=1)
    band = np.maximum(settle_tolerance * np.abs(steady), settle_floor)
    scale = np.where(np.abs(steady) > 0, np.abs(steady), 1.0)
    sign = np.where(steady < 0, -1.0, 1.0)
    s = y * sign[:, None]  # every response made positive-going
    k0 = int(np.searchsorted(t, start, side="left"))
    k0 = min(max(k0, 0), t.size - 2)
    level50 = 0.5 * np.abs(steady)
    level90 = 0.9 * np.abs(steady)
    after = t >= origin
    peak = s[:, after].max(axis=1)
    return {
        "steady": steady,
        "delay": _first_crossing(t, s, level50, k0) - origin,
        "response_time": _first_crossing(t, s, level90, k0) - origin,
        "overshoot": np.maximum(peak - np.abs(steady), 0.0) / scale,
        "variation": deviation / scale,
        "settled": deviation <= band,
    }
