"""Tyre vertical force and enveloping of short obstacles (docs/physics.md §1.6).

Three pieces, in increasing fidelity:

* :func:`point_contact_force` — radial spring and damper with lift-off.
* :func:`fixed_footprint` — moving average of the road over the contact length
  (Captain, Boghani & Wormley 1979).
* :func:`tandem_cam` — the tandem elliptical cam "two-point follower" of
  Schmeitz (2004) behind MF-Swift and Adams 3D enveloping contact: two
  super-elliptical cams rest on the road a distance ``l_s`` apart; their mean
  height is the effective road height and their height difference over ``l_s``
  the effective road slope. :func:`enveloping_force` turns that into the normal
  force and its fore-aft component, the cleat's main longitudinal impulse.

Road profiles are given on a longitudinal grid ``x`` (m, increasing) as
``z_road`` of shape ``(..., n_x)`` — one profile, or one per design
``(n_designs, n_x)``; per-profile parameters have the profile batch shape
``z_road.shape[:-1]`` (or broadcast to it). Beyond the ends of the grid the
profile is continued at its end values, so leave at least ``a_e + l_s/2``
(about 0.4 m) of road before and after the region of interest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from .laws import tyre_contact_force

__all__ = [
    "point_contact_force",
    "contact_half_length",
    "fixed_footprint",
    "tandem_cam",
    "enveloping_force",
    "TyreVertical",
]

FloatArray = NDArray[np.float64]


def _require(where: str, name: str, value: ArrayLike, ok: NDArray[np.bool_], expected: str) -> None:
    ok = np.asarray(ok, dtype=bool)
    if not np.all(ok):
        bad = float(np.broadcast_to(np.asarray(value, dtype=float), ok.shape)[~ok].ravel()[0])
        raise ConfigError(f"{where}: {name} must be {expected}, got {bad!r}")


def _positive(where: str, name: str, value: ArrayLike, unit: str, *, allow_zero: bool = False) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    ok = np.isfinite(arr) & ((arr >= 0) if allow_zero else (arr > 0))
    _require(where, name, arr, ok, f"finite and {'>=' if allow_zero else '>'} 0 {unit}")
    return arr


# --------------------------------------------------------------------------- forces


def point_contact_force(
    deflection: ArrayLike,
    deflection_rate: ArrayLike,
    vertical_stiffness: ArrayLike,
    vertical_damping: ArrayLike,
) -> FloatArray:
    """Radial tyre force with lift-off, ``F = max(0, C_z ρ + c_z ρ̇)``, and 0 for ``ρ <= 0``.

    The ``max`` keeps the damper from pulling the wheel onto the road while it
    unloads; ``ρ <= 0`` means the tyre is off the road.

    Parameters
    ----------
    deflection : array_like of shape (n_designs, ...), m
        Tyre deflection ``ρ = R0 - (z_wc - z_road)`` (positive when compressed).
    deflection_rate : array_like, m/s
        ``dρ/dt``.
    vertical_stiffness : array_like, N/m
        ``C_z`` (> 0).
    vertical_damping : array_like, N·s/m
        ``c_z`` (>= 0).

    Returns
    -------
    ndarray of the broadcast shape, N
        Compressive contact force (>= 0).
    """
    where = "point_contact_force"
    rho = np.asarray(deflection, dtype=float)
    rho_dot = np.asarray(deflection_rate, dtype=float)
    c_z = _positive(where, "vertical_stiffness", vertical_stiffness, "N/m")
    d_z = _positive(where, "vertical_damping", vertical_damping, "N·s/m", allow_zero=True)
    shape = np.broadcast_shapes(rho.shape, rho_dot.shape, c_z.shape, d_z.shape)
    return np.asarray(_point_contact_force(np.broadcast_to(rho, shape), rho_dot, c_z, d_z), dtype=float)


# the unchecked law the wrapper above calls (the models call it from .laws directly)
_point_contact_force = tyre_contact_force


def enveloping_force(
    deflection: ArrayLike,
    deflection_rate: ArrayLike,
    effective_slope: ArrayLike,
    vertical_stiffness: ArrayLike,
    vertical_damping: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Vertical and fore-aft road force on the effective road plane (docs/physics.md §1.6, option 4).

    ``F_n = max(0, C_z ρ + c_z ρ̇)`` (with lift-off), then ``F_z = F_n cos β`` and
    ``F_x = -F_n sin β``, ``tan β`` the effective slope: climbing a cleat
    (``tan β > 0``) tilts the reaction backwards and decelerates the wheel centre.

    Parameters
    ----------
    deflection : array_like of shape (n_designs, ...), m
        ``ρ = R0 - (z_wc - w)`` with ``w`` the effective road height.
    deflection_rate : array_like, m/s
        ``dρ/dt``.
    effective_slope : array_like, -
        ``tan β`` of the effective road plane (positive: road rising ahead, +x).
    vertical_stiffness : array_like, N/m
        ``C_z`` (> 0).
    vertical_damping : array_like, N·s/m
        ``c_z`` (>= 0).

    Returns
    -------
    vertical_force : ndarray of the broadcast shape, N
        ``F_z`` (>= 0, up on the wheel).
    longitudinal_force : ndarray of the broadcast shape, N
        ``F_x,env`` (ISO 8855 x forward).
    """
    f_n = point_contact_force(deflection, deflection_rate, vertical_stiffness, vertical_damping)
    tan_beta = np.asarray(effective_slope, dtype=float)
    cos_beta = 1.0 / np.sqrt(1.0 + tan_beta * tan_beta)
    return (
        np.asarray(f_n * cos_beta, dtype=float),
        np.asarray(-f_n * tan_beta * cos_beta, dtype=float),
    )


def contact_half_length(
    vertical_load: ArrayLike,
    vertical_stiffness: ArrayLike,
    unloaded_radius: ArrayLike,
    q_ra1: ArrayLike = 0.60147,
    q_ra2: ArrayLike = 0.81974,
) -> FloatArray:
    """Contact patch half-length, MF-Swift form ``a = R0 (q_ra2 ρ_z/R0 + q_ra1 √(ρ_z/R0))``.

    ``ρ_z = F_z / C_z`` (0 for a lifted tyre). Defaults from the TNO-style MF6.1
    example property file (docs/physics.md §1.6 [S]). At ``F_z = 4 kN`` and
    ``R0 = 0.316 m``: ``2a = 128 / 118 / 109 mm`` for ``C_z = 200 / 230 / 260 kN/m``.

    Parameters
    ----------
    vertical_load : array_like of shape (n_designs, ...), N
        ``F_z``; negative values count as 0.
    vertical_stiffness : array_like, N/m
        ``C_z`` (> 0).
    unloaded_radius : array_like, m
        ``R0`` (> 0).
    q_ra1 : array_like, -
        Square-root term coefficient (``Q_RA1``, >= 0).
    q_ra2 : array_like, -
        Linear term coefficient (``Q_RA2``, >= 0).

    Returns
    -------
    ndarray of the broadcast shape, m
        Half-length ``a``.
    """
    where = "contact_half_length"
    f_z = np.asarray(vertical_load, dtype=float)
    c_z = _positive(where, "vertical_stiffness", vertical_stiffness, "N/m")
    r0 = _positive(where, "unloaded_radius", unloaded_radius, "m")
    q1 = _positive(where, "q_ra1", q_ra1, "", allow_zero=True)
    q2 = _positive(where, "q_ra2", q_ra2, "", allow_zero=True)
    ratio = np.maximum(f_z, 0.0) / c_z / r0
    return np.asarray(r0 * (q2 * ratio + q1 * np.sqrt(ratio)), dtype=float)


# --------------------------------------------------------------------------- road filters


def _grid(where: str, x: ArrayLike, z_road: ArrayLike) -> tuple[FloatArray, FloatArray]:
    x = np.asarray(x, dtype=float)
    z = np.asarray(z_road, dtype=float)
    if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)):
        raise ConfigError(f"{where}: x must be a finite 1-D grid of at least 2 positions in m, got shape {x.shape}")
    if not np.all(np.diff(x) > 0):
        raise ConfigError(f"{where}: x must be strictly increasing, got a step of {float(np.diff(x).min())!r} m")
    if z.ndim == 0 or z.shape[-1] != x.size:
        raise ConfigError(
            f"{where}: z_road must have shape (..., {x.size}) to match x, got {z.shape}"
        )
    if not np.all(np.isfinite(z)):
        raise ConfigError(f"{where}: z_road must be finite")
    return x, z


def _per_profile(where: str, name: str, value: ArrayLike, batch: tuple[int, ...], unit: str) -> FloatArray:
    """A per-profile parameter as shape batch + (1,), ready to broadcast along x."""
    arr = _positive(where, name, value, unit)
    try:
        return np.broadcast_to(arr, batch)[..., None].astype(float)
    except ValueError:
        raise ConfigError(
            f"{where}: {name} must be a scalar or broadcast to the profile batch shape {batch}, got shape {arr.shape}"
        ) from None


def _gather(values: FloatArray, index: NDArray[np.intp]) -> FloatArray:
    shape = np.broadcast_shapes(values.shape[:-1] + (1,), index.shape)
    rows = np.broadcast_to(values, shape[:-1] + values.shape[-1:])
    return np.take_along_axis(rows, np.broadcast_to(index, shape), axis=-1)


def fixed_footprint(
    x: ArrayLike,
    z_road: ArrayLike,
    footprint_length: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Fixed-footprint effective road: moving average over the contact length.

    ``w(x) = (1/2a) ∫_{x-a}^{x+a} z(ξ) dξ`` and its exact slope
    ``tan β = dw/dx = (z(x+a) - z(x-a)) / 2a`` (docs/physics.md §1.6, option 2), with the
    profile linear between grid points and constant beyond the ends. Any
    increasing grid; ``2a`` need not be a multiple of the spacing.

    Parameters
    ----------
    x : array_like of shape (n_x,), m
        Positions along the track.
    z_road : array_like of shape (..., n_x), m
        Road profile(s), e.g. ``(n_designs, n_x)``.
    footprint_length : float or array_like of shape z_road.shape[:-1], m
        Contact length ``2a`` (> 0), one per profile or shared.

    Returns
    -------
    effective_height : ndarray of shape (..., n_x), m
        ``w`` at each ``x``.
    effective_slope : ndarray of shape (..., n_x), -
        ``tan β``.
    """
    where = "fixed_footprint"
    x, z = _grid(where, x, z_road)
    batch = z.shape[:-1]
    half = 0.5 * _per_profile(where, "footprint_length", footprint_length, batch, "m")
    dx = np.diff(x)
    # Exact integral of the piecewise-linear profile at the grid points.
    integral = np.concatenate(
        [np.zeros(batch + (1,)), np.cumsum(0.5 * (z[..., 1:] + z[..., :-1]) * dx, axis=-1)], axis=-1
    )

    def at(q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Profile and its running integral at positions q (shape batch + (n_x,))."""
        j = np.clip(np.searchsorted(x, q, side="right") - 1, 0, x.size - 2)
        x_j = x[j]
        h = x[j + 1] - x_j
        z_j, z_k, i_j = _gather(z, j), _gather(z, j + 1), _gather(integral, j)
        t = np.clip((q - x_j) / h, 0.0, 1.0)
        z_q = z_j + (z_k - z_j) * t
        i_q = i_j + h * t * (z_j + 0.5 * (z_k - z_j) * t)
        # Constant continuation outside the grid.
        below, above = q < x[0], q > x[-1]
        z_q = np.where(below, z[..., :1], np.where(above, z[..., -1:], z_q))
        i_q = np.where(below, z[..., :1] * (q - x[0]), i_q)
        i_q = np.where(above, integral[..., -1:] + z[..., -1:] * (q - x[-1]), i_q)
        return z_q, i_q

    z_front, i_front = at(x + half)
    z_rear, i_rear = at(x - half)
    return (
        np.asarray((i_front - i_rear) / (2 * half), dtype=float),
        np.asarray((z_front - z_rear) / (2 * half), dtype=float),
    )


def _cam_contour_array(u: FloatArray, a_e: FloatArray, b_e: FloatArray, c_e: FloatArray) -> FloatArray:
    """Height of the super-ellipse lower contour above its lowest point; inf outside |u| <= a_e."""
    r = np.minimum(np.abs(u) / a_e, 1.0)
    h = b_e * (1.0 - (1.0 - r**c_e) ** (1.0 / c_e))
    return np.where(np.abs(u) <= a_e, h, np.inf)


def _cam_height(
    z_padded: FloatArray,
    pad: int,
    n_x: int,
    dx: float,
    shift: FloatArray,
    a_e: FloatArray,
    b_e: FloatArray,
    c_e: FloatArray,
    z_range: FloatArray,
) -> FloatArray:
    """Lowest-point height of a cam centred at x + shift: max_k [z(x + k dx) - h(k dx - shift)].

    A grey-scale dilation, one vectorised pass per window offset k. The offset
    nearest the cam centre gives at least ``min z - h_min``; an offset can only
    beat it if ``h_k - h_min < max z - min z``, so the others are skipped. On a
    25 mm cleat that shrinks the window from ±a_e to about ±0.1 m, exactly.
    """
    lo = math.floor(float(np.min(shift - a_e)) / dx)
    hi = math.ceil(float(np.max(shift + a_e)) / dx)
    nearest = np.abs(shift / dx - np.round(shift / dx)) * dx
    h_min = _cam_contour_array(nearest, a_e, b_e, c_e)
    best = np.full(np.broadcast_shapes(z_padded.shape[:-1] + (1,), shift.shape)[:-1] + (n_x,), -np.inf)
    scratch = np.empty_like(best)
    for k in range(lo, hi + 1):
        h = _cam_contour_array(k * dx - shift, a_e, b_e, c_e)
        if not np.any((h - h_min < z_range) | (h <= h_min)):
            continue
        np.subtract(z_padded[..., pad + k : pad + k + n_x], h, out=scratch)
        np.maximum(best, scratch, out=best)
    return best


def tandem_cam(
    x: ArrayLike,
    z_road: ArrayLike,
    *,
    cam_half_length: ArrayLike,
    cam_half_height: ArrayLike,
    cam_order: ArrayLike = 1.8,
    cam_spacing: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Effective road height and slope by Schmeitz's tandem elliptical cams.

    Each cam is the super-ellipse ``(u/a_e)^c_e + (z/b_e)^c_e = 1``; its lower
    contour lies ``h(u) = b_e [1 - (1 - |u/a_e|^c_e)^(1/c_e)]`` above its lowest
    point. A cam centred at ``p`` resting on the road has its lowest point at
    ``w_cam(p) = max_{|ξ-p| <= a_e} [z(ξ) - h(ξ - p)]``. The cams sit at
    ``x ± l_s/2`` (docs/physics.md §1.6, option 4)::

        w     = (w_front + w_rear) / 2
        tan β = (w_front - w_rear) / l_s

    ``ξ`` runs over the grid points and each cam is evaluated at its own centre
    (no interpolation): the result is exact for the sampled profile when the
    obstacle edges are grid points. A sampled step is as long as its samples
    span, so the half-open 100 mm cleat at 1 mm spacing acts as 99 mm: ``w``
    then differs from the continuous cleat's by up to ``|dw/dx| dx`` (0.25 mm)
    on the flanks, its peak and the ``w > 1 mm`` length by less than 0.05 mm and 1 mm.

    Parameters
    ----------
    x : array_like of shape (n_x,), m
        Uniform increasing grid (1 mm or finer for sharp cleats).
    z_road : array_like of shape (..., n_x), m
        Road profile(s), e.g. ``(n_designs, n_x)``.
    cam_half_length : float or array_like of shape z_road.shape[:-1], m
        ``a_e`` (> 0); MF-Swift ``ELLIPS_LENGTH · R0``, about 0.316 m.
    cam_half_height : float or array_like, m
        ``b_e`` (> 0); ``ELLIPS_HEIGHT · R0``.
    cam_order : float or array_like, -
        ``c_e`` (>= 1, convex); ``ELLIPS_ORDER``, default 1.8.
    cam_spacing : float or array_like, m
        ``l_s`` (> 0) between the cam centres; ``ELLIPS_SHIFT · 2a`` in
        :class:`TyreVertical`.

    Returns
    -------
    effective_height : ndarray of shape (..., n_x), m
        ``w`` at each wheel-centre position ``x``.
    effective_slope : ndarray of shape (..., n_x), -
        ``tan β`` (positive: road rising ahead).

    Notes
    -----
    Cost is one vectorised pass per grid offset within the cam, skipping offsets
    where ``h`` exceeds the profile's height range: 50 m at 1 mm with a 25 mm
    cleat, or of class C road, takes about 0.03 s per profile.
    """
    where = "tandem_cam"
    x, z = _grid(where, x, z_road)
    dx = float(x[1] - x[0])
    if not np.allclose(np.diff(x), dx, rtol=1e-6, atol=0.0):
        raise ConfigError(f"{where}: x must be a uniform grid (resample the road with np.interp first)")
    batch = z.shape[:-1]
    a_e = _per_profile(where, "cam_half_length", cam_half_length, batch, "m")
    b_e = _per_profile(where, "cam_half_height", cam_half_height, batch, "m")
    c_e = _per_profile(where, "cam_order", cam_order, batch, "")
    _require(where, "cam_order", c_e, c_e >= 1, ">= 1 (a convex cam)")
    l_s = _per_profile(where, "cam_spacing", cam_spacing, batch, "m")

    reach = float(np.max(a_e + 0.5 * l_s))
    pad = math.ceil(reach / dx) + 2
    z_padded = np.pad(z, [(0, 0)] * len(batch) + [(pad, pad)], mode="edge")
    z_range = (np.max(z, axis=-1) - np.min(z, axis=-1))[..., None]
    w_front = _cam_height(z_padded, pad, x.size, dx, 0.5 * l_s, a_e, b_e, c_e, z_range)
    w_rear = _cam_height(z_padded, pad, x.size, dx, -0.5 * l_s, a_e, b_e, c_e, z_range)
    return (
        np.asarray(0.5 * (w_front + w_rear), dtype=float),
        np.asarray((w_front - w_rear) / l_s, dtype=float),
    )


# --------------------------------------------------------------------------- parameter set


@dataclass(frozen=True)
class TyreVertical:
    """Vertical and enveloping parameters of one tyre; defaults are a 205/55 R16.

    Parameters
    ----------
    unloaded_radius : float, m
        ``R0``. Default 0.316 = 0.2032 + 0.55·0.205 [C, docs/physics.md §1.6].
    vertical_stiffness : float, N/m
        ``C_z``. Default 230e3, middle of 200–260 kN/m at 2.2–2.5 bar [E, docs/physics.md §1.6].
    vertical_damping : float, N·s/m
        ``c_z``. Default 100, inside 50–200 [E, docs/physics.md §1.6].
    contact_sqrt_coefficient : float, -
        ``Q_RA1`` of the contact length. Default 0.60147 [S, MF6.1 example .tir].
    contact_linear_coefficient : float, -
        ``Q_RA2``. Default 0.81974 [S, MF6.1 example .tir].
    ellipse_length_factor : float, -
        ``ELLIPS_LENGTH``: ``a_e = factor · R0``. Default 1.0 [S, default file;
        the ``· R0`` scaling is an interpretation, M].
    ellipse_height_factor : float, -
        ``ELLIPS_HEIGHT``: ``b_e = factor · R0``. Default 1.0 [S; scaling M].
    ellipse_order : float, -
        ``ELLIPS_ORDER`` ``c_e`` (>= 1). Default 1.8 [S].
    ellipse_shift_factor : float, -
        ``ELLIPS_SHIFT``: ``l_s = factor · 2a(F_z)``. Default 0.8 [S; the ``· 2a``
        scaling is an interpretation, M].
    """

    unloaded_radius: float = 0.316
    vertical_stiffness: float = 230e3
    vertical_damping: float = 100.0
    contact_sqrt_coefficient: float = 0.60147
    contact_linear_coefficient: float = 0.81974
    ellipse_length_factor: float = 1.0
    ellipse_height_factor: float = 1.0
    ellipse_order: float = 1.8
    ellipse_shift_factor: float = 0.8

    def __post_init__(self) -> None:
        positive = (
            "unloaded_radius",
            "vertical_stiffness",
            "ellipse_length_factor",
            "ellipse_height_factor",
            "ellipse_shift_factor",
        )
        others = ("vertical_damping", "contact_sqrt_coefficient", "contact_linear_coefficient", "ellipse_order")
        for name in positive + others:
            value = getattr(self, name)
            numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
            if not numeric or not math.isfinite(value):
                raise ConfigError(f"TyreVertical: {name} must be a finite number, got {value!r}")
            if name in positive and value <= 0:
                raise ConfigError(f"TyreVertical: {name} must be > 0, got {value!r}")
            if value < 0:
                raise ConfigError(f"TyreVertical: {name} must be >= 0, got {value!r}")
        if self.ellipse_order < 1:
            raise ConfigError(f"TyreVertical: ellipse_order must be >= 1 (a convex cam), got {self.ellipse_order!r}")

    @property
    def cam_half_length(self) -> float:
        """``a_e`` in m."""
        return self.ellipse_length_factor * self.unloaded_radius

    @property
    def cam_half_height(self) -> float:
        """``b_e`` in m."""
        return self.ellipse_height_factor * self.unloaded_radius

    def contact_half_length(self, vertical_load: ArrayLike) -> FloatArray:
        """Contact half-length ``a`` in m at ``vertical_load`` (N); see :func:`contact_half_length`."""
        return contact_half_length(
            vertical_load,
            self.vertical_stiffness,
            self.unloaded_radius,
            self.contact_sqrt_coefficient,
            self.contact_linear_coefficient,
        )

    def cam_spacing(self, vertical_load: ArrayLike) -> FloatArray:
        """``l_s = ELLIPS_SHIFT · 2a`` in m at ``vertical_load`` (N, the static wheel load)."""
        return np.asarray(self.ellipse_shift_factor * 2.0 * self.contact_half_length(vertical_load), dtype=float)

    def effective_road(
        self, x: ArrayLike, z_road: ArrayLike, vertical_load: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Effective road height (m) and slope (-) by :func:`tandem_cam` with this tyre's cams.

        ``vertical_load`` (N) sets the cam spacing: the static wheel load,
        scalar or one per profile.
        """
        return tandem_cam(
            x,
            z_road,
            cam_half_length=self.cam_half_length,
            cam_half_height=self.cam_half_height,
            cam_order=self.ellipse_order,
            cam_spacing=self.cam_spacing(vertical_load),
        )
