"""Force laws of the suspension components: springs, bump stops, bushings, dampers, friction.

Every function is a plain, vectorised force law: all array arguments broadcast
against each other with the NumPy rules, so one call evaluates a whole batch of
designs (``x`` of shape ``(n_designs,)`` with per-design parameters of shape
``(n_designs,)``; for a time history of shape ``(n_designs, n_samples)`` pass the
parameters as ``(n_designs, 1)``). Scalars broadcast. Everything is SI
(m, m/s, N, N/m, N·s/m); convert N/mm at the user interface, never here.

Each function checks its arguments and then evaluates the same law as
:mod:`chassisopt.vehicle.laws`, the unchecked versions the models call. The
equations are in docs/physics.md §1.1 (elastic law, Kelvin–Voigt rubber, the
hydro-bush), §1.2 (bilinear damper) and §1.3 (friction).

Sign convention: a force law returns the *element force* ``F`` in the same sense
as its deflection or velocity (a spring compressed by ``x > 0`` pushes with
``F > 0``; a damper extending at ``v > 0`` resists with ``F > 0``). The model
that assembles the elements applies ``-F`` to the moving end.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from . import laws
from .laws import FloatArray

__all__ = [
    "progressive_spring_force",
    "progressive_spring_stiffness",
    "damper_force",
    "damper_damping",
    "dahl_friction_rate",
    "regularised_coulomb",
    "rubber_damping_coefficient",
    "hydro_bush_time_constant",
    "hydro_bush_dynamic_stiffness",
]


def _as_float(where: str, name: str, value: ArrayLike) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{where}: {name} must be finite, got {_first_bad(arr, ~np.isfinite(arr))}")
    return arr


def _first_bad(arr: FloatArray, bad: NDArray[np.bool_]) -> float:
    return float(np.broadcast_to(arr, np.shape(bad))[bad].ravel()[0])


def _require(where: str, name: str, ok: ArrayLike, expected: str, value: ArrayLike) -> None:
    """Raise ConfigError naming the parameter, what was expected and the first bad value."""
    ok = np.asarray(ok, dtype=bool)
    if not np.all(ok):
        received = _first_bad(np.asarray(value, dtype=float), ~ok)
        raise ConfigError(f"{where}: {name} must be {expected}, got {received!r}")


def _full(state: FloatArray, *others: FloatArray) -> FloatArray:
    """*state* broadcast (read-only view) to the shape of all the arguments: the kernels' contract."""
    shape = np.broadcast_shapes(state.shape, *(np.shape(a) for a in others))
    return state if state.shape == shape else np.broadcast_to(state, shape)


# --------------------------------------------------------------------------- kernels
#
# Each public law below validates its arguments (STYLE principle 3), then calls
# the unchecked law of :mod:`.laws` that the models' right-hand sides call: one
# implementation per law. The module-level names bind those laws, so that each
# wrapper looks its law up here.

_softplus_ramp = laws.softplus_ramp
_ramp = laws.smooth_ramp
_progressive_spring_force = laws.spring_force
_progressive_spring_stiffness = laws.spring_stiffness
_damper_force = laws.damper_force
_damper_damping = laws.damper_damping
_dahl_friction_rate = laws.dahl_rate
_regularised_coulomb = laws.coulomb_force
_rubber_damping_coefficient = laws.rubber_damping


# --------------------------------------------------------------------------- springs


def _spring_parts(
    where: str,
    x: ArrayLike,
    stiffness: ArrayLike,
    engagement: ArrayLike,
    exponent: ArrayLike,
    max_force: ArrayLike,
    max_deflection: ArrayLike,
    smoothing: ArrayLike,
    beyond_max_stiffness: ArrayLike | None,
) -> tuple[FloatArray, ...]:
    x = _as_float(where, "x", x)
    k = _as_float(where, "stiffness", stiffness)
    x_it = _as_float(where, "engagement", engagement)
    i = _as_float(where, "exponent", exponent)
    f_max = _as_float(where, "max_force", max_force)
    x_max = _as_float(where, "max_deflection", max_deflection)
    s = _as_float(where, "smoothing", smoothing)
    k_b = _as_float(where, "beyond_max_stiffness", 0.0 if beyond_max_stiffness is None else beyond_max_stiffness)
    _require(where, "stiffness", k >= 0, ">= 0 N/m", k)
    _require(where, "engagement", x_it >= 0, ">= 0 m", x_it)
    # i < 1 has an infinite slope at the engagement point and makes the ODE stiff (docs/physics.md §1.1).
    _require(where, "exponent", i >= 1, ">= 1 (i < 1 gives an infinite slope at engagement)", i)
    _require(where, "max_force", f_max >= 0, ">= 0 N", f_max)
    gap = np.broadcast_arrays(x_max, x_it)
    _require(
        where,
        "max_deflection",
        gap[0] > gap[1],
        "greater than engagement (did you pass mm instead of m, or swap them?)",
        gap[0],
    )
    _require(where, "smoothing", s >= 0, ">= 0 m", s)
    _require(where, "beyond_max_stiffness", k_b >= 0, ">= 0 N/m or None", k_b)
    return x, k, x_it, i, f_max, x_max, s, k_b


def progressive_spring_force(
    x: ArrayLike,
    stiffness: ArrayLike,
    engagement: ArrayLike,
    exponent: ArrayLike,
    max_force: ArrayLike,
    max_deflection: ArrayLike,
    *,
    smoothing: ArrayLike = 0.0,
    beyond_max_stiffness: ArrayLike | None = None,
) -> FloatArray:
    """Force of the progressive elastic law (spring + bump stop, or rubber bushing).

    The seed paper's eq. 2 made odd in ``x`` (docs/physics.md §1.1)::

        e(x) = max(0, (|x| - X_it) / (X_max - X_it))
        F(x) = K x + sign(x) F_max g(e)

    with ``g(e) = e**i`` for ``e <= 1``. Beyond ``X_max`` (``e > 1``) the power
    law is replaced by its tangent, ``g(e) = 1 + i (e - 1)``, plus an optional
    steep linear term ``beyond_max_stiffness * (|x| - X_max)``, so that pothole
    cases stay bounded instead of growing as ``|x|**i``.

    Parameters
    ----------
    x : array_like of shape (n_designs, ...), m
        Deflection from the design position. The law is odd, so the sign
        convention (compression positive or negative) is the caller's.
    stiffness : array_like, N/m
        Linear stiffness ``K`` (>= 0).
    engagement : array_like, m
        Deflection ``X_it`` where the progressive part starts (>= 0).
    exponent : array_like, -
        Exponent ``i`` (>= 1; ``i > 1`` gives a C1 junction at ``X_it``).
    max_force : array_like, N
        Progressive force ``F_max`` added at ``X_max`` (>= 0). Fixed model data,
        not a design variable.
    max_deflection : array_like, m
        Deflection ``X_max`` at full progressive compression (> ``engagement``).
    smoothing : array_like, m, optional
        If > 0, ``max(0, t)`` at both junctions (``X_it`` and ``X_max``) is replaced
        by ``smoothing * softplus(t / smoothing)`` so the force is C∞ for explicit
        integrators; the deviation from the exact law decays like
        ``exp(-distance / smoothing)`` away from the junctions. 0 (default) is exact.
    beyond_max_stiffness : array_like or None, N/m, optional
        Extra stiffness added beyond ``X_max`` (>= 0); ``None`` adds none. With
        ``smoothing > 0`` this term adds about ``beyond_max_stiffness * smoothing * ln 2``
        at ``X_max`` itself, so keep ``smoothing`` small when it is steep.

    Returns
    -------
    ndarray of the broadcast shape, N
        Element force, same sign as ``x``.

    Raises
    ------
    chassisopt.errors.ConfigError
        (a ``ValueError``) if a parameter is out of range.

    Examples
    --------
    >>> progressive_spring_force(0.070, 24e3, 0.060, 3.0, 8000.0, 0.085)  # docs/physics.md §1.1
    array(2192.)
    """
    x, k, x_it, i, f_max, x_max, s, k_b = _spring_parts(
        "progressive_spring_force",
        x, stiffness, engagement, exponent, max_force, max_deflection, smoothing, beyond_max_stiffness,
    )
    x = _full(x, k, x_it, i, f_max, x_max, s, k_b)
    return np.asarray(_progressive_spring_force(x, k, x_it, i, f_max, x_max, s, k_b), dtype=float)


def progressive_spring_stiffness(
    x: ArrayLike,
    stiffness: ArrayLike,
    engagement: ArrayLike,
    exponent: ArrayLike,
    max_force: ArrayLike,
    max_deflection: ArrayLike,
    *,
    smoothing: ArrayLike = 0.0,
    beyond_max_stiffness: ArrayLike | None = None,
) -> FloatArray:
    """Tangent stiffness ``dF/dx`` of :func:`progressive_spring_force`, for linearisation.

    Parameters
    ----------
    x, stiffness, engagement, exponent, max_force, max_deflection, smoothing, beyond_max_stiffness
        As in :func:`progressive_spring_force` (m, N/m, m, -, N, m, m, N/m).

    Returns
    -------
    ndarray of the broadcast shape, N/m
        ``K + F_max g'(e) de/d|x| + beyond_max_stiffness * step(|x| - X_max)``;
        even in ``x``. With ``smoothing = 0`` the one-sided value above each
        junction is not used: at exactly ``|x| = X_it`` the slope below it is returned.
    """
    x, k, x_it, i, f_max, x_max, s, k_b = _spring_parts(
        "progressive_spring_stiffness",
        x, stiffness, engagement, exponent, max_force, max_deflection, smoothing, beyond_max_stiffness,
    )
    x = _full(x, k, x_it, i, f_max, x_max, s, k_b)
    return np.asarray(_progressive_spring_stiffness(x, k, x_it, i, f_max, x_max, s, k_b), dtype=float)


# --------------------------------------------------------------------------- dampers


def _damper_parts(
    where: str,
    velocity: ArrayLike,
    bump_low_speed: ArrayLike,
    rebound_low_speed: ArrayLike,
    high_speed_ratio: ArrayLike,
    knee_speed: ArrayLike,
    knee_smoothing: ArrayLike,
    sign_smoothing: ArrayLike,
) -> tuple[FloatArray, ...]:
    v = _as_float(where, "velocity", velocity)
    c_b = _as_float(where, "bump_low_speed", bump_low_speed)
    c_r = _as_float(where, "rebound_low_speed", rebound_low_speed)
    r_h = _as_float(where, "high_speed_ratio", high_speed_ratio)
    v0 = _as_float(where, "knee_speed", knee_speed)
    eps = _as_float(where, "knee_smoothing", knee_smoothing)
    v_eps = _as_float(where, "sign_smoothing", sign_smoothing)
    _require(where, "bump_low_speed", c_b >= 0, ">= 0 N·s/m", c_b)
    _require(where, "rebound_low_speed", c_r >= 0, ">= 0 N·s/m", c_r)
    _require(where, "high_speed_ratio", r_h >= 0, ">= 0 (high-speed slope / low-speed slope)", r_h)
    _require(where, "knee_speed", v0 > 0, "> 0 m/s", v0)
    _require(where, "knee_smoothing", eps >= 0, ">= 0 m/s", eps)
    _require(where, "sign_smoothing", v_eps >= 0, ">= 0 m/s", v_eps)
    return v, c_b, c_r, r_h, v0, eps, v_eps


def damper_force(
    velocity: ArrayLike,
    bump_low_speed: ArrayLike,
    rebound_low_speed: ArrayLike,
    high_speed_ratio: ArrayLike,
    knee_speed: ArrayLike,
    *,
    knee_smoothing: ArrayLike = 0.0,
    sign_smoothing: ArrayLike = 0.0,
) -> FloatArray:
    """Force of the bilinear damper with a fixed knee speed (docs/physics.md §1.2).

    ::

        c_lo = c_rl (v > 0, rebound)  or  c_bl (v < 0, bump)
        F    = c_lo v                                   |v| <= V0
        F    = sign(v) c_lo (V0 + r_h (|v| - V0))       |v| >  V0

    computed as ``F = c_lo (v - sign(v) (1 - r_h) max(0, |v| - V0))``, which keeps
    the low-speed part exactly linear when the knee and sign are smoothed.

    Parameters
    ----------
    velocity : array_like of shape (n_designs, ...), m/s
        Damper (or wheel) velocity; ``v > 0`` is rebound (extension), ``v < 0`` bump.
    bump_low_speed : array_like, N·s/m
        Low-speed bump slope ``c_bl`` (>= 0).
    rebound_low_speed : array_like, N·s/m
        Low-speed rebound slope ``c_rl`` (>= 0).
    high_speed_ratio : array_like, -
        ``r_h``, high-speed slope over low-speed slope (>= 0), same both ways.
    knee_speed : array_like, m/s
        Knee speed ``V0`` (> 0); fixed model data, typically 0.1–0.2 m/s.
    knee_smoothing : array_like, m/s, optional
        ``ε``: if > 0, ``max(0, |v| - V0)`` becomes ``ε softplus((|v| - V0)/ε)``
        (docs/physics.md §1.2 suggests 0.01 m/s). 0 (default) is exact.
    sign_smoothing : array_like, m/s, optional
        ``v_ε``: if > 0, the switch between rebound and bump (and ``sign(v)``)
        becomes ``tanh(v/v_ε)`` (docs/physics.md §1.2 suggests 1e-3 m/s), so the slope at
        ``v = 0`` is the mean ``(c_rl + c_bl)/2`` instead of a jump. 0 is exact.

    Returns
    -------
    ndarray of the broadcast shape, N
        Element force, same sign as ``velocity``.

    Examples
    --------
    >>> damper_force(0.52, 1200.0, 3000.0, 0.35, 0.13)  # docs/physics.md §1.2
    array(799.5)
    """
    v, c_b, c_r, r_h, v0, eps, v_eps = _damper_parts(
        "damper_force", velocity, bump_low_speed, rebound_low_speed, high_speed_ratio,
        knee_speed, knee_smoothing, sign_smoothing,
    )
    v = _full(v, c_b, c_r, r_h, v0, eps, v_eps)
    return np.asarray(_damper_force(v, c_b, c_r, r_h, v0, eps, v_eps), dtype=float)


def damper_damping(
    velocity: ArrayLike,
    bump_low_speed: ArrayLike,
    rebound_low_speed: ArrayLike,
    high_speed_ratio: ArrayLike,
    knee_speed: ArrayLike,
    *,
    knee_smoothing: ArrayLike = 0.0,
    sign_smoothing: ArrayLike = 0.0,
) -> FloatArray:
    """Tangent damping ``dF/dv`` of :func:`damper_force`, for linearisation.

    Parameters
    ----------
    velocity, bump_low_speed, rebound_low_speed, high_speed_ratio, knee_speed, knee_smoothing, sign_smoothing
        As in :func:`damper_force` (m/s, N·s/m, N·s/m, -, m/s, m/s, m/s).

    Returns
    -------
    ndarray of the broadcast shape, N·s/m
        The local slope. For the exact law at ``v = 0`` (where the slope jumps
        from ``c_bl`` to ``c_rl``) the mean ``(c_rl + c_bl)/2`` is returned: it is
        the equivalent linear damping of a small symmetric oscillation.
    """
    v, c_b, c_r, r_h, v0, eps, v_eps = _damper_parts(
        "damper_damping", velocity, bump_low_speed, rebound_low_speed, high_speed_ratio,
        knee_speed, knee_smoothing, sign_smoothing,
    )
    v = _full(v, c_b, c_r, r_h, v0, eps, v_eps)
    return np.asarray(_damper_damping(v, c_b, c_r, r_h, v0, eps, v_eps), dtype=float)


# --------------------------------------------------------------------------- friction


def dahl_friction_rate(
    friction_force: ArrayLike,
    velocity: ArrayLike,
    coulomb_force: ArrayLike,
    presliding_stiffness: ArrayLike,
) -> FloatArray:
    """Time derivative of the Dahl (elasto-plastic) friction force (docs/physics.md §1.3, model 2).

    ::

        dF_f/dt = k0 v (1 - (F_f / F_c) sign(v))

    For small motions about a reversal ``F_f ≈ k0 x`` (the pre-sliding "stick"
    stiffness that raises body and wheel frequencies on smooth roads); in steady
    sliding ``F_f -> F_c sign(v)``. One extra state per friction element.

    Stiffness of the ODE: linearised in ``F_f`` at constant ``v`` the time constant
    is ``tau = F_c / (k0 |v|)``. With ``k0 = 100 N/mm``, ``F_c = 100 N`` and
    ``|v| = 1 m/s``, ``tau = 1 ms``: an explicit integrator needs ``dt`` below about
    ``tau`` (RK4: ``dt < 2.8 tau``), or use an implicit/exponential update for this state.

    Parameters
    ----------
    friction_force : array_like of shape (n_designs, ...), N
        Current friction state ``F_f`` (same sign convention as the element force:
        positive with positive ``velocity``).
    velocity : array_like, m/s
        Relative sliding velocity ``v`` across the friction element.
    coulomb_force : array_like, N
        Sliding (Coulomb) force level ``F_c`` (> 0).
    presliding_stiffness : array_like, N/m
        Pre-sliding stiffness ``k0`` (> 0); docs/physics.md §1.3 [E]: 50–300 N/mm = 5e4–3e5 N/m.

    Returns
    -------
    ndarray of the broadcast shape, N/s
        ``dF_f/dt``.
    """
    where = "dahl_friction_rate"
    f = _as_float(where, "friction_force", friction_force)
    v = _as_float(where, "velocity", velocity)
    f_c = _as_float(where, "coulomb_force", coulomb_force)
    k0 = _as_float(where, "presliding_stiffness", presliding_stiffness)
    _require(where, "coulomb_force", f_c > 0, "> 0 N", f_c)
    _require(where, "presliding_stiffness", k0 > 0, "> 0 N/m", k0)
    v = _full(v, f, f_c, k0)
    return np.asarray(_dahl_friction_rate(f, v, f_c, k0), dtype=float)


def regularised_coulomb(
    velocity: ArrayLike,
    coulomb_force: ArrayLike,
    velocity_scale: ArrayLike,
) -> FloatArray:
    """Regularised Coulomb friction ``F_f = F_c tanh(v / v_ε)`` (docs/physics.md §1.3, model 1).

    Cheap and stateless, but it has no stick stiffness: near ``v = 0`` it acts as
    a viscous damper of coefficient ``F_c / v_ε``.

    Parameters
    ----------
    velocity : array_like of shape (n_designs, ...), m/s
        Relative sliding velocity.
    coulomb_force : array_like, N
        Sliding force level ``F_c`` (>= 0).
    velocity_scale : array_like, m/s
        ``v_ε`` (> 0), typically 0.002–0.01 m/s.

    Returns
    -------
    ndarray of the broadcast shape, N
        Element force, same sign as ``velocity``.
    """
    where = "regularised_coulomb"
    v = _as_float(where, "velocity", velocity)
    f_c = _as_float(where, "coulomb_force", coulomb_force)
    v_eps = _as_float(where, "velocity_scale", velocity_scale)
    _require(where, "coulomb_force", f_c >= 0, ">= 0 N", f_c)
    _require(where, "velocity_scale", v_eps > 0, "> 0 m/s", v_eps)
    return np.asarray(_regularised_coulomb(v, f_c, v_eps), dtype=float)


# --------------------------------------------------------------------------- rubber


def rubber_damping_coefficient(
    stiffness: ArrayLike,
    loss_factor: ArrayLike,
    reference_frequency: ArrayLike = 15.0,
) -> FloatArray:
    """Kelvin–Voigt damping that matches a rubber loss factor at one frequency.

    ``c = η K / ω_ref`` with ``ω_ref = 2π f_ref`` (docs/physics.md §1.1): the parallel
    damper then dissipates like the hysteretic element at ``f_ref``; adequate over
    0–30 Hz for ``f_ref ≈ 15 Hz``.

    Parameters
    ----------
    stiffness : array_like of shape (n_designs, ...), N/m
        (Dynamic) stiffness ``K`` (>= 0); docs/physics.md §1.1: ``K_dyn = (1.2–2) K_static``.
    loss_factor : array_like, -
        ``η`` (>= 0), typically 0.05–0.15.
    reference_frequency : array_like, Hz, optional
        ``f_ref`` (> 0), default 15 Hz.

    Returns
    -------
    ndarray of the broadcast shape, N·s/m
    """
    where = "rubber_damping_coefficient"
    k = _as_float(where, "stiffness", stiffness)
    eta = _as_float(where, "loss_factor", loss_factor)
    f_ref = _as_float(where, "reference_frequency", reference_frequency)
    _require(where, "stiffness", k >= 0, ">= 0 N/m", k)
    _require(where, "loss_factor", eta >= 0, ">= 0", eta)
    _require(where, "reference_frequency", f_ref > 0, "> 0 Hz", f_ref)
    return np.asarray(_rubber_damping_coefficient(k, eta, f_ref), dtype=float)


# --------------------------------------------------------------------------- hydro-bush


def hydro_bush_time_constant(stiffening: ArrayLike, peak_frequency: ArrayLike) -> FloatArray:
    """Relaxation time ``τ = c_h / k_h`` (s) of a hydro-bush's fluid branch.

    The hydro-bush (docs/physics.md §1.1) is the rubber's rate ``K`` in parallel
    with a fluid branch, a spring ``k_h = (κ - 1) K`` in series with a damper
    ``c_h``. Its loss angle peaks at ``ω_p = 1 / (τ √κ)``, so
    ``τ = 1 / (2π f_p √κ)``.

    Parameters
    ----------
    stiffening : array_like, -
        ``κ = K_∞ / K`` (> 1), the high-frequency over the static rate.
    peak_frequency : array_like, Hz
        ``f_p`` (> 0), where the loss angle is largest.

    Returns
    -------
    ndarray of the broadcast shape, s
    """
    where = "hydro_bush_time_constant"
    kappa = _as_float(where, "stiffening", stiffening)
    f_p = _as_float(where, "peak_frequency", peak_frequency)
    _require(where, "stiffening", kappa > 1, "> 1 (1 is a plain rubber bushing)", kappa)
    _require(where, "peak_frequency", f_p > 0, "> 0 Hz", f_p)
    return np.asarray(laws.hydro_bush_time_constant(kappa, f_p), dtype=float)


def hydro_bush_dynamic_stiffness(stiffness: ArrayLike, stiffening: ArrayLike, peak_frequency: ArrayLike,
                                 frequency: ArrayLike) -> NDArray[np.complex128]:
    """Complex dynamic stiffness ``K*(ω)`` (N/m) of the linear hydro-bush, without the rubber's own damping.

    ``K* = K + k_h jωτ / (1 + jωτ)`` with ``k_h = (κ - 1) K`` and ``τ`` of
    :func:`hydro_bush_time_constant`: ``K`` at rest, ``κ K`` at high frequency, and a
    loss angle ``arg K*`` that peaks at ``f_p`` with ``tan δ_max = (κ - 1) / (2 √κ)``.

    Parameters
    ----------
    stiffness : array_like, N/m
        Static (rubber) rate ``K`` (>= 0).
    stiffening, peak_frequency : array_like
        As in :func:`hydro_bush_time_constant`.
    frequency : array_like, Hz
        Excitation frequency (>= 0).

    Returns
    -------
    complex ndarray of the broadcast shape, N/m
    """
    where = "hydro_bush_dynamic_stiffness"
    k = _as_float(where, "stiffness", stiffness)
    f = _as_float(where, "frequency", frequency)
    _require(where, "stiffness", k >= 0, ">= 0 N/m", k)
    _require(where, "frequency", f >= 0, ">= 0 Hz", f)
    hydro_bush_time_constant(stiffening, peak_frequency)  # checks stiffening and peak_frequency
    return np.asarray(laws.hydro_bush_dynamic_stiffness(k, stiffening, peak_frequency, f))
