"""The component laws every vehicle model shares: springs and stops, bushings, dampers, friction, tyre contact.

These are the force laws as the models' right-hand sides call them: plain,
vectorised functions that only compute. Their parameters were checked once, when
a model and its designs were set up; the checking versions for a user, with the
same equations, are in :mod:`chassisopt.vehicle.components` (and
:func:`chassisopt.vehicle.tyre.point_contact_force`), which validate their
arguments and then call the functions here. The equations are in
docs/physics.md §1.1 (elastic law, Kelvin–Voigt rubber), §1.2 (damper),
§1.3 (friction) and §1.6 (tyre contact).

Contract of every law here:

* Arguments are float arrays or scalars, SI (m, m/s, N, N/m, N·s/m), in range;
  all broadcast with the NumPy rules, so one call evaluates a batch of designs.
* The first (state) argument already has the broadcast shape of them all: the
  laws update their own temporaries in place.
* A law never raises and never hides a NaN: NaN in gives NaN out, so a
  diverging design row stays visible to the integrator, which flags it.
* A smoothing of 0 is the exact law and skips the softplus / tanh / logistic
  work altogether.

Sign convention: a law returns the *element force* ``F`` in the same sense as
its deflection or velocity (a spring compressed by ``x > 0`` pushes with
``F > 0``; a damper extending at ``v > 0`` resists with ``F > 0``). The model
that assembles the elements applies ``-F`` to the moving end.

================================  ==============================================
Law                               Used for
================================  ==============================================
:func:`spring_force`              coil spring + bump/rebound stop, rubber bushing, mount
:func:`spring_stiffness`          its tangent, for linearised modes
:func:`spring_deflection`         its inverse (quasi-static compliances)
:func:`damper_force`              three-parameter bilinear damper
:func:`damper_damping`            its tangent, for linearised modes
:func:`dahl_rate`                 Dahl (elasto-plastic) friction state
:func:`coulomb_force`             regularised Coulomb friction
:func:`rubber_damping`            Kelvin–Voigt damping of a rubber element
:func:`dynamic_stiffness_factor`  complex stiffness ratio of rubber (engine mounts)
:func:`tyre_contact_force`        radial tyre spring and damper with lift-off
================================  ==============================================
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import expit

__all__ = [
    "softplus_ramp",
    "smooth_ramp",
    "smooth_ramp_slope",
    "smooth_sign",
    "smooth_sign_slope",
    "spring_force",
    "spring_stiffness",
    "spring_deflection",
    "damper_force",
    "damper_damping",
    "dahl_rate",
    "coulomb_force",
    "rubber_damping",
    "hydro_bush_time_constant",
    "hydro_bush_dynamic_stiffness",
    "dynamic_stiffness_factor",
    "tyre_contact_force",
]

# the type of the laws' arrays, shared by the vehicle modules
FloatArray = NDArray[np.float64]


def _is_zero(value: object) -> bool:
    """True for a scalar (or 0-d array) equal to 0: a term it multiplies can be skipped."""
    return not (isinstance(value, np.ndarray) and value.ndim) and value == 0


# --------------------------------------------------------------------------- smoothing


def softplus_ramp(t: FloatArray, scale: FloatArray | float) -> FloatArray:
    """``scale · softplus(t / scale) = max(t, 0) + scale · log1p(exp(-|t| / scale))`` for scale > 0.

    The same function as ``scale * np.logaddexp(0, t / scale)`` (to rounding), at
    half the cost: ``exp`` and ``log1p`` are vectorised in NumPy, ``logaddexp`` is not.

    Parameters
    ----------
    t : ndarray
        Argument of the ramp (a deflection or speed past a junction), m or m/s.
    scale : ndarray or float, > 0
        Smoothing length in the unit of ``t``.

    Returns
    -------
    ndarray of the broadcast shape
        Smooth ramp, ``-> max(t, 0)`` more than a few ``scale`` from 0.
    """
    soft = np.abs(t)
    soft /= -scale
    soft = np.log1p(np.exp(soft))
    soft *= scale
    soft += np.maximum(t, 0.0)
    return soft


def smooth_ramp(t: FloatArray, scale: FloatArray | float) -> FloatArray:
    """``max(0, t)``, or ``scale · softplus(t / scale)`` where ``scale > 0`` (smooth, -> t far above 0).

    Parameters
    ----------
    t : ndarray
        Argument of the ramp.
    scale : ndarray or float, >= 0
        Smoothing length (per element or one for all); 0 is the exact ramp.

    Returns
    -------
    ndarray of the broadcast shape
    """
    if not (isinstance(scale, np.ndarray) and scale.ndim):
        # `not <= 0` rather than `> 0`, so that a NaN scale gives NaN, not the exact ramp
        return softplus_ramp(t, scale) if not scale <= 0 else np.maximum(t, 0.0)
    smooth = scale > 0
    if not smooth.any():
        return np.maximum(t, 0.0)
    soft = softplus_ramp(t, np.where(smooth, scale, 1.0))
    return soft if smooth.all() else np.where(smooth, soft, np.maximum(t, 0.0))


def smooth_ramp_slope(t: FloatArray, scale: FloatArray | float) -> FloatArray:
    """d/dt of :func:`smooth_ramp`: a unit step (0 at t = 0), or the logistic sigmoid where scale > 0.

    Parameters
    ----------
    t, scale
        As in :func:`smooth_ramp`.

    Returns
    -------
    ndarray of the broadcast shape, -
    """
    if not (isinstance(scale, np.ndarray) and scale.ndim):
        return expit(t / scale) if not scale <= 0 else np.heaviside(t, 0.0)
    smooth = scale > 0
    safe = np.where(smooth, scale, 1.0)
    return np.where(smooth, expit(t / safe), np.heaviside(t, 0.0))


def smooth_sign(v: FloatArray, v_eps: FloatArray | float) -> FloatArray:
    """``sign(v)``, or ``tanh(v / v_eps)`` where ``v_eps > 0``.

    Parameters
    ----------
    v : ndarray
        Velocity (or any signed quantity).
    v_eps : ndarray or float, >= 0
        Smoothing scale in the unit of ``v``; 0 is the exact sign.

    Returns
    -------
    ndarray of the broadcast shape, in [-1, 1]
    """
    if not (isinstance(v_eps, np.ndarray) and v_eps.ndim):
        return np.tanh(v / v_eps) if not v_eps <= 0 else np.sign(v)
    smooth = v_eps > 0
    return np.where(smooth, np.tanh(v / np.where(smooth, v_eps, 1.0)), np.sign(v))


def smooth_sign_slope(v: FloatArray, v_eps: FloatArray | float) -> FloatArray:
    """d/dv of :func:`smooth_sign`: 0 (exact sign), or ``sech²(v / v_eps) / v_eps`` where ``v_eps > 0``.

    Parameters
    ----------
    v, v_eps
        As in :func:`smooth_sign`.

    Returns
    -------
    ndarray of the broadcast shape, 1/(unit of v)
    """
    smooth = np.asarray(v_eps) > 0
    safe = np.where(smooth, v_eps, 1.0)
    t = np.tanh(v / safe)
    return np.where(smooth, (1.0 - t * t) / safe, 0.0 * v)


# --------------------------------------------------------------------------- springs, stops, bushings


def spring_force(
    x: FloatArray,
    k: FloatArray | float,
    x_it: FloatArray | float,
    i: FloatArray | float,
    f_max: FloatArray | float,
    x_max: FloatArray | float,
    s: FloatArray | float,
    k_b: FloatArray | float,
) -> FloatArray:
    """Force of the progressive elastic law: spring + bump stop, rubber bushing, subframe mount.

    The seed paper's eq. 2 made odd in ``x`` (docs/physics.md §1.1)::

        e(x) = max(0, (|x| - X_it) / (X_max - X_it))
        F(x) = K x + sign(x) F_max g(e),   g(e) = min(e, 1)**i + i max(e - 1, 0)
               + k_b max(0, |x| - X_max) sign(x)

    Beyond ``X_max`` the power law is continued by its tangent (C1 at ``e = 1``),
    plus the optional steep term ``k_b``, so potholes stay bounded.

    Parameters
    ----------
    x : ndarray of shape (n_designs, ...), m
        Deflection from the design position, of the broadcast shape of all arguments.
    k : ndarray or float, N/m
        Linear stiffness ``K`` (>= 0).
    x_it : ndarray or float, m
        Engagement deflection ``X_it`` of the progressive part (>= 0).
    i : ndarray or float, -
        Exponent (>= 1).
    f_max : ndarray or float, N
        Progressive force added at ``X_max``.
    x_max : ndarray or float, m
        Deflection at full progressive compression (> ``x_it``).
    s : ndarray or float, m
        Smoothing of both junctions (softplus); 0 is exact.
    k_b : ndarray or float, N/m
        Stiffness added beyond ``X_max``; 0 for none.

    Returns
    -------
    ndarray of the broadcast shape, N
        Element force, same sign as ``x``.
    """
    u = np.abs(x)
    e = smooth_ramp(u - x_it, s)
    e /= x_max - x_it
    # min(e,1)**i + i*max(e-1,0): the power law, then its tangent line (C1 at e = 1).
    progressive = np.minimum(e, 1.0) ** i
    progressive += i * np.maximum(e - 1.0, 0.0)
    progressive *= f_max
    if not _is_zero(k_b):  # the term is exactly 0 otherwise (for finite x)
        progressive += k_b * smooth_ramp(u - x_max, s)
    progressive *= np.sign(x)
    if _is_zero(k):  # a stop alone: k x would only add zeros
        return progressive
    force = k * x
    force += progressive
    return force


def spring_stiffness(
    x: FloatArray,
    k: FloatArray | float,
    x_it: FloatArray | float,
    i: FloatArray | float,
    f_max: FloatArray | float,
    x_max: FloatArray | float,
    s: FloatArray | float,
    k_b: FloatArray | float,
) -> FloatArray:
    """Tangent stiffness ``dF/dx`` of :func:`spring_force`, for linearised modes.

    Parameters
    ----------
    x, k, x_it, i, f_max, x_max, s, k_b
        As in :func:`spring_force` (m, N/m, m, -, N, m, m, N/m).

    Returns
    -------
    ndarray of the broadcast shape, N/m
        ``K + F_max g'(e) de/d|x| + k_b step(|x| - X_max)``; even in ``x``. With
        ``s = 0``, at exactly a junction the slope below it is returned.
    """
    u = np.abs(x)
    span = x_max - x_it
    e = smooth_ramp(u - x_it, s) / span
    # d/du [sign(x) P(|x|)] = P'(|x|): the stiffness is even.
    dg_de = i * np.minimum(e, 1.0) ** (i - 1.0)
    de_du = smooth_ramp_slope(u - x_it, s) / span
    return k + f_max * dg_de * de_du + k_b * smooth_ramp_slope(u - x_max, s)


def spring_deflection(force: np.ndarray, law: tuple, f_max: float, span: float, iterations: int = 6,
                      other: tuple | None = None, other_f_max: float = 0.0, lever: float = 1.0) -> np.ndarray:
    """Deflection u with ``lever · (F(u) + F_other(u)) = force`` for exact progressive laws.

    The inverse of :func:`spring_force` (no smoothing, no ``k_b``), for one
    law or two in parallel behind a lever (a subframe yawing on its mounts).
    Where the linear solution ``force / (lever (K + K_other))`` stays inside the
    linear zone it is the answer; elsewhere Newton starts from it, which lies
    above the root for these convex laws, so the steps decrease monotonically.
    Only the engaged elements are iterated, and each alone, so the result does
    not depend on the batch.

    Parameters
    ----------
    force : ndarray of shape (n_designs,), N
        Force to carry (any sign; the laws are odd).
    law : tuple of (K, X_it, i)
        Stiffness (N/m), engagement (m) and exponent of the first law, each a
        float or an array broadcasting to ``force``.
    f_max : float, N
        Progressive force of the first law at ``X_it + span``.
    span : float, m
        ``X_max - X_it`` of both laws.
    iterations : int, optional
        Newton steps (6 reach machine precision up to 7 mm past a 0.5 mm limit).
    other : tuple of (K, X_it, i) or None, optional
        A second law in parallel; None for one law.
    other_f_max : float, N, optional
        Progressive force of the second law.
    lever : float, optional
        Ratio of the force's arm to the laws' arm, -.

    Returns
    -------
    ndarray of the shape of ``force``, m
        Deflection, same sign as ``force``.
    """
    laws = [law] if other is None else [law, other]
    shape = np.shape(force)
    laws = [tuple(np.broadcast_to(c, shape) for c in lw) for lw in laws]
    f_maxes = [f_max, other_f_max]
    target = np.abs(force)
    k_lin = sum(lw[0] for lw in laws)
    u = target / (lever * k_lin)
    engaged = np.zeros(shape, dtype=bool)
    for lw in laws:
        engaged |= u > lw[1]
    if not engaged.any():
        return np.sign(force) * u
    ue, te = u[engaged], target[engaged]
    parts = [tuple(c[engaged] for c in lw) for lw in laws]
    # spans as spring_force computes them, (X_it + span) - X_it, so each step is bit for bit the
    # Newton step on spring_force and spring_stiffness (their s = 0, k_b = 0 case, written out once)
    spans = [(x_it + span) - x_it for _, x_it, _ in parts]
    for _ in range(iterations):
        f = df = 0.0
        for (k, x_it, expo), fm, width in zip(parts, f_maxes, spans):
            d = ue - x_it
            e = np.maximum(d, 0.0)
            e /= width
            em = np.minimum(e, 1.0)
            g = em ** expo  # the power law, then its tangent line beyond X_max
            g += expo * np.maximum(e - 1.0, 0.0)
            g *= fm
            f = f + (k * ue + g)
            df = df + (k + fm * (expo * em ** (expo - 1.0)) * (np.heaviside(d, 0.0) / width))
        ue = ue - (lever * f - te) / (lever * df)
    u[engaged] = ue
    return np.sign(force) * u


# --------------------------------------------------------------------------- dampers


def damper_force(
    v: FloatArray,
    c_bl: FloatArray | float,
    c_rl: FloatArray | float,
    r_h: FloatArray | float,
    v0: FloatArray | float,
    eps: FloatArray | float,
    v_eps: FloatArray | float,
) -> FloatArray:
    """Force of the three-parameter bilinear damper with a fixed knee speed (docs/physics.md §1.2).

    ::

        c_lo = c_rl (v > 0, rebound)  or  c_bl (v < 0, bump)
        F    = c_lo (v - sign(v) (1 - r_h) max(0, |v| - V0))

    which keeps the low-speed part exactly linear when knee and sign are smoothed.

    Parameters
    ----------
    v : ndarray of shape (n_designs, ...), m/s
        Damper velocity, ``v > 0`` rebound (extension); of the broadcast shape.
    c_bl : ndarray or float, N·s/m
        Low-speed bump slope.
    c_rl : ndarray or float, N·s/m
        Low-speed rebound slope.
    r_h : ndarray or float, -
        High-speed slope over low-speed slope.
    v0 : ndarray or float, m/s
        Knee speed (> 0).
    eps : ndarray or float, m/s
        Knee smoothing (softplus); 0 is exact.
    v_eps : ndarray or float, m/s
        Sign smoothing (tanh); 0 is exact.

    Returns
    -------
    ndarray of the broadcast shape, N
        Element force, same sign as ``v``.
    """
    sgn = smooth_sign(v, v_eps)
    # c_lo = c_bl + (c_rl - c_bl) w with the rebound weight w = (1 + sgn)/2: 1 for
    # v > 0, 0 for v < 0 (1/2 at v = 0, where F = 0 anyway).
    c_lo = sgn + 1.0
    c_lo *= 0.5
    c_lo *= c_rl - c_bl
    c_lo += c_bl
    knee = np.abs(v)
    knee -= v0
    knee = smooth_ramp(knee, eps)
    # F = c_lo (v - sgn (1 - r_h) knee)
    sgn *= 1.0 - r_h
    sgn *= knee
    force = v - sgn
    force *= c_lo
    return force


def damper_damping(
    v: FloatArray,
    c_b: FloatArray | float,
    c_r: FloatArray | float,
    r_h: FloatArray | float,
    v0: FloatArray | float,
    eps: FloatArray | float,
    v_eps: FloatArray | float,
) -> FloatArray:
    """Tangent damping ``dF/dv`` of :func:`damper_force`, for linearised modes.

    Parameters
    ----------
    v, c_b, c_r, r_h, v0, eps, v_eps
        As in :func:`damper_force` (m/s, N·s/m, N·s/m, -, m/s, m/s, m/s).

    Returns
    -------
    ndarray of the broadcast shape, N·s/m
        The local slope; for the exact law at ``v = 0`` the mean ``(c_rl + c_bl)/2``.
    """
    sgn = smooth_sign(v, v_eps)
    dsgn = smooth_sign_slope(v, v_eps)
    c_lo = c_b + (c_r - c_b) * 0.5 * (1.0 + sgn)
    dc_lo = (c_r - c_b) * 0.5 * dsgn
    a = np.abs(v)
    knee = smooth_ramp(a - v0, eps)
    dknee = smooth_ramp_slope(a - v0, eps)
    # d/dv [sgn * knee(|v|)] = dsgn*knee + sgn*sign(v)*knee' = dsgn*knee + |sgn|*knee'.
    inner = v - sgn * (1.0 - r_h) * knee
    dinner = 1.0 - (1.0 - r_h) * (dsgn * knee + np.abs(sgn) * dknee)
    return dc_lo * inner + c_lo * dinner


# --------------------------------------------------------------------------- friction


def dahl_rate(
    f: FloatArray,
    v: FloatArray,
    f_c: FloatArray | float,
    k0: FloatArray | float,
    out: FloatArray | None = None,
) -> FloatArray:
    """Time derivative of the Dahl friction force, ``k0 v (1 - (F_f / F_c) sign v)`` (docs/physics.md §1.3).

    Parameters
    ----------
    f : ndarray of shape (n_designs, ...), N
        Friction state ``F_f``.
    v : ndarray, m/s
        Sliding velocity, of the broadcast shape.
    f_c : ndarray or float, N
        Coulomb level ``F_c`` (> 0).
    k0 : ndarray or float, N/m
        Pre-sliding stiffness (> 0).
    out : ndarray or None, optional
        Receives the result (a column of the caller's state derivative, say).

    Returns
    -------
    ndarray of the broadcast shape, N/s
    """
    # k0 v (1 - (F_f / F_c) sign v)
    slip = np.sign(v)
    slip *= f / f_c
    slip = 1.0 - slip
    return np.multiply(k0 * v, slip, out)


def coulomb_force(v: FloatArray, f_c: FloatArray | float, v_eps: FloatArray | float) -> FloatArray:
    """Regularised Coulomb friction ``F_c tanh(v / v_ε)`` (docs/physics.md §1.3).

    Parameters
    ----------
    v : ndarray, m/s
        Sliding velocity.
    f_c : ndarray or float, N
        Sliding force level (>= 0).
    v_eps : ndarray or float, m/s
        Velocity scale (> 0).

    Returns
    -------
    ndarray of the broadcast shape, N
    """
    return f_c * np.tanh(v / v_eps)


# --------------------------------------------------------------------------- rubber


def rubber_damping(k: FloatArray | float, eta: FloatArray | float, f_ref: FloatArray | float) -> FloatArray:
    """Kelvin–Voigt damping ``η K / (2π f_ref)`` matching a rubber loss factor at ``f_ref`` (docs/physics.md §1.1).

    Parameters
    ----------
    k : ndarray or float, N/m
        (Dynamic) stiffness.
    eta : ndarray or float, -
        Loss factor.
    f_ref : ndarray or float, Hz
        Frequency where the dissipation matches.

    Returns
    -------
    ndarray or float, N·s/m
    """
    return eta * k / (2.0 * np.pi * f_ref)


def hydro_bush_time_constant(kappa: FloatArray | float, f_peak: FloatArray | float) -> FloatArray:
    """Relaxation time ``τ = 1 / (2π f_p √κ)`` (s) of a hydro-bush's fluid branch (docs/physics.md §1.1).

    Parameters
    ----------
    kappa : ndarray or float, -
        High-frequency over static rate, > 1.
    f_peak : ndarray or float, Hz
        Frequency of the loss-angle peak.

    Returns
    -------
    ndarray or float, s
    """
    return 1.0 / (2.0 * np.pi * f_peak * np.sqrt(kappa))


def hydro_bush_dynamic_stiffness(k: FloatArray | float, kappa: FloatArray | float, f_peak: FloatArray | float,
                                 f: FloatArray | float) -> np.ndarray:
    """``K*(ω) = K + (κ - 1) K jωτ / (1 + jωτ)`` (N/m, complex) of the hydro-bush (docs/physics.md §1.1).

    Parameters
    ----------
    k : ndarray or float, N/m
        Static rate.
    kappa, f_peak : ndarray or float
        As in :func:`hydro_bush_time_constant`.
    f : ndarray or float, Hz
        Frequency.

    Returns
    -------
    complex ndarray of the broadcast shape
    """
    jwt = 1j * 2.0 * np.pi * np.asarray(f, dtype=float) * hydro_bush_time_constant(kappa, f_peak)
    return k + (np.asarray(kappa, dtype=float) - 1.0) * k * jwt / (1.0 + jwt)


def dynamic_stiffness_factor(dynamic_factor: float, loss_factor: float) -> complex:
    """Ratio ``K* / K_static = κ_d (1 + jη)`` of a rubber element in the frequency domain (docs/physics.md §4.1).

    The frequency-domain counterpart of :func:`rubber_damping`: the engine-suspension
    models multiply the static stiffness of every mount by it.

    Parameters
    ----------
    dynamic_factor : float, -
        ``κ_d = K_dyn / K_static`` (1.2–2 for rubber).
    loss_factor : float, -
        ``η`` (0.05–0.15 for rubber).

    Returns
    -------
    complex, -
    """
    return dynamic_factor * (1 + 1j * loss_factor)


# --------------------------------------------------------------------------- tyre


def tyre_contact_force(
    rho: FloatArray,
    rho_dot: FloatArray,
    c_z: FloatArray | float,
    d_z: FloatArray | float,
) -> FloatArray:
    """Radial tyre force with lift-off, ``max(0, C_z ρ + c_z ρ̇)`` and 0 for ``ρ <= 0`` (docs/physics.md §1.6).

    Parameters
    ----------
    rho : ndarray of shape (n_designs, ...), m
        Tyre deflection (positive compressed), of the broadcast shape of all four
        (the result is built in place on it).
    rho_dot : ndarray, m/s
        Deflection rate.
    c_z : ndarray or float, N/m
        Vertical stiffness.
    d_z : ndarray or float, N·s/m
        Vertical damping.

    Returns
    -------
    ndarray of the broadcast shape, N
        Compressive contact force (>= 0; NaN where the state is NaN).
    """
    force = c_z * rho
    force += d_z * rho_dot
    force = np.maximum(force, 0.0)
    # Lift-off: 0 where rho <= 0. Multiplying by the mask (not np.where) keeps a NaN a NaN.
    force *= rho > 0
    return force
