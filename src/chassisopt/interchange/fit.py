"""Fitting the component laws to a curve read from a file (:func:`scipy.optimize.least_squares`).

A curve written by chassisopt is its law sampled, so the fit recovers the law's
parameters to rounding; a measured curve (an engineer's damper on a test rig)
gets the nearest law and its error. The error of a fit is reported as the RMS
and the largest deviation over the curve's rows, both in percent of the largest
force of the curve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import ConfigError
from ..vehicle.components import damper_force, progressive_spring_force

__all__ = ["FitResult", "fit_damper", "fit_progressive"]


@dataclass(frozen=True)
class FitResult:
    """Fitted parameters and the fit's error.

    Attributes
    ----------
    parameters : dict of str to float
        SI values by law parameter name.
    rms_error_pct, max_error_pct : float
        RMS and largest |fitted - curve| over the rows, % of the curve's largest |force|.
    """

    parameters: dict[str, float]
    rms_error_pct: float
    max_error_pct: float


def _errors(residual: np.ndarray, force: np.ndarray) -> tuple[float, float]:
    peak = float(np.max(np.abs(force)))
    return 100.0 * float(np.sqrt(np.mean(residual ** 2))) / peak, 100.0 * float(np.max(np.abs(residual))) / peak


def fit_damper(velocity: np.ndarray, force: np.ndarray, *, knee_speed: float, knee_smoothing: float = 0.0,
               sign_smoothing: float = 0.0, where: str = "damper curve") -> FitResult:
    """Fit the three-parameter damper law (``c_bl``, ``c_rl``, ``r_h``) at a fixed knee speed.

    Parameters
    ----------
    velocity : ndarray of shape (n_rows,), m/s
        Extension positive; the curve must hold both directions beyond the knee.
    force : ndarray of shape (n_rows,), N
    knee_speed, knee_smoothing, sign_smoothing : float, m/s
        The model's fixed ``V0`` and regularisation widths.
    where : str
        Prefix of an error message (the file).

    Returns
    -------
    FitResult
        ``parameters``: ``bump_low_speed``, ``rebound_low_speed`` (N·s/m), ``high_speed_ratio`` (-).

    Raises
    ------
    ConfigError
        The curve does not reach past the knee speed both ways, so the law's three parameters
        are not all determined.
    """
    v = np.asarray(velocity, dtype=float)
    f = np.asarray(force, dtype=float)
    if not (v.min() < -knee_speed and v.max() > knee_speed):
        raise ConfigError(f"{where}: the curve spans {v.min():g} to {v.max():g} m/s; the three-parameter law "
                          f"needs both directions beyond the knee speed {knee_speed:g} m/s")

    def slope(mask: np.ndarray, fallback: float) -> float:
        return float(np.sum(f[mask] * v[mask]) / np.sum(v[mask] ** 2)) if mask.sum() >= 2 else fallback

    c_r0 = max(slope((v > 0) & (v <= knee_speed), 1.0), 1.0)
    c_b0 = max(slope((v < 0) & (v >= -knee_speed), 1.0), 1.0)
    hi = v > knee_speed
    r0 = float(np.clip(np.polyfit(v[hi], f[hi], 1)[0] / c_r0, 0.05, 5.0)) if hi.sum() >= 2 else 0.5

    def residual(p: np.ndarray) -> np.ndarray:
        return damper_force(v, p[0], p[1], p[2], knee_speed, knee_smoothing=knee_smoothing,
                            sign_smoothing=sign_smoothing) - f

    sol = least_squares(residual, [c_b0, c_r0, r0], bounds=([0.0, 0.0, 0.0], [np.inf, np.inf, np.inf]),
                        x_scale=[c_b0, c_r0, 1.0], xtol=1e-12, ftol=1e-12, gtol=1e-12)
    rms, mx = _errors(sol.fun, f)
    return FitResult({"bump_low_speed": float(sol.x[0]), "rebound_low_speed": float(sol.x[1]),
                      "high_speed_ratio": float(sol.x[2])}, rms, mx)


def fit_progressive(x: np.ndarray, force: np.ndarray, *, linear: bool = True,
                    where: str = "curve") -> FitResult:
    """Fit ``F = K x + F_max g((x - X_it) / R)`` (seed eq. 2 past ``X_it``) on ``x >= 0``.

    Parameters
    ----------
    x : ndarray of shape (n_rows,), m
        Deflection (compression or the positive half of an odd bushing curve).
    force : ndarray of shape (n_rows,), N
    linear : bool
        Fit the linear stiffness ``K`` (a spring or bushing); False holds ``K = 0`` (a bump stop).
    where : str
        Prefix of an error message.

    Returns
    -------
    FitResult
        ``parameters``: ``stiffness`` (N/m), ``engagement`` (m), ``exponent`` (-), ``max_force`` (N),
        ``stop_range`` (m). A curve that is linear all along (no progressive part) gives
        ``max_force = 0`` and NaN for the other progressive parameters.

    Raises
    ------
    ConfigError
        Fewer than three rows at ``x >= 0``.
    """
    keep = np.asarray(x, dtype=float) >= 0
    x = np.asarray(x, dtype=float)[keep]
    f = np.asarray(force, dtype=float)[keep]
    if x.size < 3:
        raise ConfigError(f"{where}: a progressive law needs at least 3 rows at deflection >= 0, got {x.size}")
    peak = float(np.max(np.abs(f)))
    k0 = float((f[1] - f[0]) / (x[1] - x[0])) if linear else 0.0
    rest = f - (f[0] + k0 * (x - x[0]))
    past = np.nonzero(rest > 1e-4 * peak)[0]
    if past.size == 0:
        k = float(np.polyfit(x, f, 1)[0]) if linear else 0.0
        rms, mx = _errors(f - k * x, f)
        return FitResult({"stiffness": k, "engagement": float("nan"), "exponent": float("nan"), "max_force": 0.0,
                          "stop_range": float("nan")}, rms, mx)
    engage0 = float(x[max(past[0] - 1, 0)])
    span = float(x[-1] - engage0)

    def model(p: np.ndarray) -> np.ndarray:
        k, (x_it, i, f_max, r) = (p[0], p[1:]) if linear else (0.0, p)
        return progressive_spring_force(x, k, x_it, i, f_max, x_it + r)

    best = None
    for share in (1.0 / 1.2, 1.0, 0.6):
        for i0 in (2.0, 3.0, 4.0):
            r0 = max(share * span, 1e-6)
            f_max0 = max(float(np.interp(engage0 + r0, x, rest)), 1e-3 * peak)
            p0 = [max(k0, 0.0), engage0, i0, f_max0, r0]
            lo = [0.0, 0.0, 1.0, 0.0, 1e-9]
            hi = [np.inf, float(x[-1]), 20.0, np.inf, np.inf]
            scale = [max(abs(k0), 1.0), max(span, 1e-6), 1.0, max(f_max0, 1.0), max(span, 1e-6)]
            if not linear:
                p0, lo, hi, scale = p0[1:], lo[1:], hi[1:], scale[1:]
            sol = least_squares(lambda p: (model(p) - f) / peak, p0, bounds=(lo, hi), x_scale=scale,
                                xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=4000)
            if best is None or sol.cost < best.cost:
                best = sol
    fitted = list(best.x) if linear else [0.0, *best.x]
    k, x_it, i, f_max, r = (float(v) for v in fitted)
    rms, mx = _errors(best.fun * peak, f)
    return FitResult({"stiffness": k, "engagement": x_it, "exponent": i, "max_force": f_max,
                      "stop_range": r}, rms, mx)
