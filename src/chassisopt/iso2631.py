"""ISO 2631-1 frequency weightings and the comfort quantities built on them.

A neutral module (it imports only :mod:`chassisopt.errors`), so that the signal
indexes of :mod:`chassisopt.simulate.signals` and the vehicle models of
:mod:`chassisopt.vehicle` share one implementation; :mod:`chassisopt.vehicle.comfort`
re-exports every public name.

The weightings Wk (vertical, z) and Wd (horizontal, x and y) are the analogue
filters of ISO 2631-1:1997 Annex A with the exact parameters tabulated in
ISO 8041 (docs/physics.md §1.4)::

    W = K · H_h · H_l · H_t · H_s        s = j 2π f,  ω_k = 2π f_k
    H_h = s² / (s² + ω1 s/Q1 + ω1²)                      high-pass band limit
    H_l = ω2² / (s² + ω2 s/Q2 + ω2²)                     low-pass band limit
    H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)          acceleration-velocity transition
    H_s = (s² + ω5 s/Q5 + ω5²) / (s² + ω6 s/Q6 + ω6²)    upward step (Wk only)

``H_s`` is used as printed: its low-frequency gain is ``(f5/f6)²`` and it is *not*
rescaled by ``(f6/f5)²`` (that classic slip doubles every Wk value).

The digital filters are the bilinear transform of each factor, one second-order
section per factor, applied with :func:`scipy.signal.sosfilt` along ``axis``, so
a batch of seat signals of shape ``(n_designs, n_samples)`` is filtered in one call.
Accelerations are in m/s², sampling rates in Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from .errors import ConfigError, suggest

__all__ = [
    "MIN_SAMPLING_RATE",
    "WeightingParameters",
    "WEIGHTINGS",
    "weighting_response",
    "weighting_sos",
    "weighted_signal",
    "weighted_rms",
    "vibration_dose_value",
    "discomfort",
]

FloatArray = NDArray[np.float64]

#: Lowest accepted sampling rate, Hz. The bilinear transform is within 0.03 dB of
#: the analogue filter up to 31.5 Hz at 1 kHz but already -1.3 dB at 80 Hz at
#: 500 Hz (docs/physics.md §1.4), so lower rates are refused rather than silently wrong.
MIN_SAMPLING_RATE = 1000.0


@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of one ISO 2631-1 / ISO 8041 weighting (frequencies in Hz).

    Attributes
    ----------
    f1, f2 : float, Hz
        High-pass and low-pass band-limit corner frequencies; ``q12`` their Q.
    f3, f4 : float, Hz
        Acceleration-velocity transition frequencies; ``q4`` the Q at ``f4``.
    f5, f6 : float or None, Hz
        Upward-step frequencies with Q ``q5``, ``q6``; ``None`` for no step (Wd).
    gain : float, -
        Overall gain ``K``.
    """

    f1: float
    f2: float
    q12: float
    f3: float
    f4: float
    q4: float
    f5: float | None
    q5: float | None
    f6: float | None
    q6: float | None
    gain: float = 1.0


#: The weightings, source ISO 8041 via docs/physics.md §1.4 [S].
WEIGHTINGS = MappingProxyType(
    {
        "Wk": WeightingParameters(0.4, 100.0, 1 / math.sqrt(2), 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
        "Wd": WeightingParameters(0.4, 100.0, 1 / math.sqrt(2), 2.0, 2.0, 0.63, None, None, None, None),
    }
)


def _parameters(where: str, kind: str) -> WeightingParameters:
    if isinstance(kind, str):
        for name, params in WEIGHTINGS.items():
            if kind.lower() == name.lower():
                return params
    raise ConfigError(
        f"{where}: kind must be one of {sorted(WEIGHTINGS)}, got {kind!r}"
        + (suggest(kind, WEIGHTINGS) if isinstance(kind, str) else "")
    )


def _analogue_factors(p: WeightingParameters) -> list[tuple[list[float], list[float]]]:
    """(b, a) polynomials in s, highest power first, one per factor of W."""
    w1, w2, w3, w4 = (2 * math.pi * f for f in (p.f1, p.f2, p.f3, p.f4))
    factors = [
        ([p.gain, 0.0, 0.0], [1.0, w1 / p.q12, w1**2]),
        ([w2**2], [1.0, w2 / p.q12, w2**2]),
        ([1.0 / w3, 1.0], [1.0 / w4**2, 1.0 / (p.q4 * w4), 1.0]),
    ]
    if p.f5 is not None and p.f6 is not None and p.q5 is not None and p.q6 is not None:
        w5, w6 = 2 * math.pi * p.f5, 2 * math.pi * p.f6
        factors.append(([1.0, w5 / p.q5, w5**2], [1.0, w6 / p.q6, w6**2]))
    return factors


def weighting_response(kind: str, frequency: ArrayLike) -> NDArray[np.complex128]:
    """Complex frequency response of the analogue ISO 2631-1 weighting.

    Parameters
    ----------
    kind : {"Wk", "Wd"}
        Wk for vertical (z) seat acceleration, Wd for horizontal (x, y).
        Case-insensitive.
    frequency : array_like of any shape, Hz
        Frequencies (>= 0).

    Returns
    -------
    ndarray of complex, same shape as ``frequency``, -
        ``W(j 2π f)``; ``abs`` of it is the weighting factor (e.g. Wk(5 Hz) = 1.0388).

    Examples
    --------
    >>> round(float(abs(weighting_response("Wk", 1.0))), 4)
    0.4825
    """
    where = "weighting_response"
    p = _parameters(where, kind)
    f = np.asarray(frequency, dtype=float)
    if not np.all(np.isfinite(f) & (f >= 0)):
        bad = f[~(np.isfinite(f) & (f >= 0))].ravel()[0]
        raise ConfigError(f"{where}: frequency must be finite and >= 0 Hz, got {bad!r}")
    s = 2j * np.pi * f
    response = np.ones_like(s)
    for b, a in _analogue_factors(p):
        response = response * np.polyval(b, s) / np.polyval(a, s)
    return response


def weighting_sos(kind: str, fs: float) -> FloatArray:
    """Digital ISO 2631-1 weighting as second-order sections (bilinear transform).

    Each analogue factor becomes one section, without pre-warping: the error
    against the analogue filter is below 0.03 dB up to 31.5 Hz at 1 kHz and below
    0.002 dB at 4 kHz; at 80 Hz it is -0.3 dB at 1 kHz (docs/physics.md §1.4). Use 2–4 kHz
    when the 50–80 Hz bands matter.

    Parameters
    ----------
    kind : {"Wk", "Wd"}
        Weighting, case-insensitive.
    fs : float, Hz
        Sampling rate, >= :data:`MIN_SAMPLING_RATE` (1000 Hz).

    Returns
    -------
    ndarray of shape (n_sections, 6)
        ``[b0, b1, b2, 1, a1, a2]`` rows for :func:`scipy.signal.sosfilt`
        (4 sections for Wk, 3 for Wd).
    """
    where = "weighting_sos"
    p = _parameters(where, kind)
    if isinstance(fs, bool) or not np.isscalar(fs) or not np.isfinite(fs) or fs < MIN_SAMPLING_RATE:
        raise ConfigError(
            f"{where}: fs must be a sampling rate >= {MIN_SAMPLING_RATE:g} Hz "
            f"(the bilinear weighting loses accuracy below it), got {fs!r}; resample the signal"
        )
    rows = []
    for b, a in _analogue_factors(p):
        bz, az = signal.bilinear(b, a, fs=float(fs))
        bz = np.pad(bz, (0, 3 - len(bz)))
        az = np.pad(az, (0, 3 - len(az)))
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.asarray(rows, dtype=float)


def _as_signal(where: str, name: str, acc: ArrayLike) -> FloatArray:
    arr = np.asarray(acc, dtype=float)
    if arr.ndim == 0:
        raise ConfigError(f"{where}: {name} must be an array of samples along axis, got a scalar {float(arr)!r}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{where}: {name} must be finite (a diverged run is a failed row, not a signal)")
    return arr


def weighted_signal(acc: ArrayLike, fs: float, kind: str, axis: int = -1) -> FloatArray:
    """Frequency-weighted acceleration ``a_w(t)``.

    Parameters
    ----------
    acc : array_like of shape (n_designs, n_samples), m/s²
        Unweighted acceleration; any shape, time along ``axis``.
    fs : float, Hz
        Sampling rate (>= 1000 Hz).
    kind : {"Wk", "Wd"}
        Weighting.
    axis : int, optional
        Time axis, default last.

    Returns
    -------
    ndarray, same shape as ``acc``, m/s²
        Filtered from rest: the first seconds carry the filter transient
        (the 0.4 Hz high-pass decays like ``exp(-1.8 t)``); see ``discard``.
    """
    arr = _as_signal("weighted_signal", "acc", acc)
    return np.asarray(signal.sosfilt(weighting_sos(kind, fs), arr, axis=axis), dtype=float)


def _kept(where: str, aw: FloatArray, fs: float, axis: int, discard: float) -> FloatArray:
    if not np.isfinite(discard) or discard < 0:
        raise ConfigError(f"{where}: discard must be >= 0 s, got {discard!r}")
    aw = np.moveaxis(aw, axis, -1)
    start = int(round(discard * fs))
    if start >= aw.shape[-1]:
        raise ConfigError(
            f"{where}: discard ({discard!r} s = {start} samples) must be shorter than the signal "
            f"({aw.shape[-1]} samples = {aw.shape[-1] / fs:g} s)"
        )
    return aw[..., start:]


def weighted_rms(acc: ArrayLike, fs: float, kind: str, axis: int = -1, discard: float = 0.0) -> FloatArray:
    """Frequency-weighted RMS acceleration ``a_w = [(1/T) ∫ a_w(t)² dt]^½`` (ISO 2631-1 §6).

    Parameters
    ----------
    acc, fs, kind, axis
        As in :func:`weighted_signal` (m/s², Hz, ``"Wk"`` or ``"Wd"``, the time axis);
        ``acc`` of shape (n_designs, n_samples).
    discard : float, s, optional
        Duration dropped at the start (after filtering) so the filter transient
        does not count; 3–5 s suffices for the 0.4 Hz band limit.

    Returns
    -------
    ndarray of shape (n_designs,), m/s²
        ``acc`` shape without ``axis``.
    """
    aw = _kept("weighted_rms", weighted_signal(acc, fs, kind, axis=axis), fs, axis, discard)
    return np.asarray(np.sqrt(np.mean(aw * aw, axis=-1)), dtype=float)


def vibration_dose_value(
    acc: ArrayLike, fs: float, kind: str, axis: int = -1, discard: float = 0.0
) -> FloatArray:
    """Vibration dose value ``VDV = [∫ a_w(t)⁴ dt]^¼`` (ISO 2631-1 §6.3.2).

    Use it (or peak-to-peak values) instead of RMS for shocks such as cleats and
    potholes, where the crest factor exceeds 9.

    Parameters
    ----------
    acc, fs, kind, axis, discard
        As in :func:`weighted_rms`.

    Returns
    -------
    ndarray of shape (n_designs,), m/s^1.75
    """
    aw = _kept("vibration_dose_value", weighted_signal(acc, fs, kind, axis=axis), fs, axis, discard)
    return np.asarray((np.sum(aw**4, axis=-1) / fs) ** 0.25, dtype=float)


def discomfort(
    acc_x: ArrayLike, acc_z: ArrayLike, fs: float, *, axis: int = -1, discard: float = 0.0
) -> FloatArray:
    """Seat discomfort index ``D = (a_wx² + a_wz²)^½`` (docs/physics.md §1.4).

    Wd on the longitudinal and Wk on the vertical seat acceleration, with the
    comfort multipliers ``k_x = k_z = 1`` (the 1.4 on x is for health, not comfort).

    Parameters
    ----------
    acc_x : array_like of shape (n_designs, n_samples), m/s²
        Longitudinal seat acceleration.
    acc_z : array_like of shape (n_designs, n_samples), m/s²
        Vertical seat acceleration; same shape as ``acc_x``.
    fs, axis, discard
        As in :func:`weighted_rms`.

    Returns
    -------
    ndarray of shape (n_designs,), m/s²
        Comfort guide [M]: < 0.315 not uncomfortable … > 2 extremely uncomfortable.
    """
    ax = _as_signal("discomfort", "acc_x", acc_x)
    az = _as_signal("discomfort", "acc_z", acc_z)
    if ax.shape != az.shape:
        raise ConfigError(f"discomfort: acc_x and acc_z must have the same shape, got {ax.shape} and {az.shape}")
    a_wx = weighted_rms(ax, fs, "Wd", axis=axis, discard=discard)
    a_wz = weighted_rms(az, fs, "Wk", axis=axis, discard=discard)
    return np.asarray(np.hypot(a_wx, a_wz), dtype=float)
