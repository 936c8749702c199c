"""Road inputs of the ride events: cleat, symmetric and one-sided pothole, ISO 8608 rough road.

Each event is turned once into a :class:`~.equations.RoadTable`: the effective
road height, its rate and the effective slope (as cos β, sin β) of each of the
four wheels on a time grid of half a time step, by Schmeitz's tandem cams
(:meth:`~chassisopt.vehicle.tyre.TyreVertical.effective_road`, cam spacing from
each axle's static load). The road does not depend on the design: every design
of a batch, and every batch, sees the same road (common random numbers).

Track coordinates: the front wheels are at ``s(t) = V0 t - a t² / 2`` and the rear
wheels at ``s(t) - L``; a braking event slows at ``a`` from ``V0 = V + a t_lead``, so that it
reaches the obstacle at the event's speed ``V`` (``a = 0``: ``V0 = V``). Every event starts on a flat road, so the static equilibrium is
the initial state: an obstacle's leading edge lies where the front cams first
touch it at ``lead_time``; the random road is faded in (raised cosine) starting
beyond the cams' reach of the front wheel at ``t = 0``.
"""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ..reference_car import ReferenceCar
from ..road import cleat, iso8608_profile, pothole
from .equations import RoadTable

__all__ = ["EVENT_KINDS", "road_table", "braking_start_speed"]

EVENT_KINDS = ("cleat", "pothole", "one_sided_pothole", "rough")


def braking_start_speed(speed_kmh: float, deceleration: float, lead_time: float, duration: float) -> float:
    """Speed (m/s) at ``t = 0`` of an event that reaches its obstacle at *speed_kmh* after *lead_time* (s) of
    braking at *deceleration* (m/s², 0: constant speed).

    Raises ConfigError when the car would slow below a fifth of *speed_kmh* within *duration* (s): the
    event would end nearly at rest, far from the running condition it stands for.
    """
    if not np.isfinite(deceleration) or deceleration < 0:
        raise ConfigError(f"braking_deceleration must be finite and >= 0 m/s^2, got {deceleration!r}")
    speed = speed_kmh / 3.6
    v0 = speed + deceleration * lead_time
    end = v0 - deceleration * duration
    if end < 0.2 * speed:
        raise ConfigError(f"braking_deceleration: at {deceleration:g} m/s^2 the car slows from {v0 * 3.6:.4g} to "
                          f"{end * 3.6:.4g} km/h in obstacle_duration = {duration:g} s, below a fifth of the "
                          f"event's {speed_kmh:g} km/h: lower braking_deceleration or obstacle_duration")
    return v0


def road_table(car: ReferenceCar, *, kind: str, speed_kmh: float, duration: float, time_step: float,
               grid_spacing: float, lead_time: float = 0.2, cleat_length: float = 0.1, cleat_height: float = 0.025,
               pothole_length: float = 0.5, pothole_depth: float = 0.06, side: str = "left",
               road_class: str | float = "C", road_seed: int = 0, fade_in: float = 10.0,
               deceleration: float = 0.0) -> RoadTable:
    """Effective road of the four wheels for one event.

    Parameters
    ----------
    car : ReferenceCar
    kind : {"cleat", "pothole", "one_sided_pothole", "rough"}
    speed_kmh : float, km/h
        Speed at which the front cams reach an obstacle (a rough road: the speed at the start).
    duration : float, s
        Simulated time.
    time_step : float, s
        Integrator step; the table has a point every half step (the RK4 stages).
    grid_spacing : float, m
        Road grid of the cam filter (1 mm for sharp edges).
    lead_time : float, s
        Time from the start to the front cams' first contact with an obstacle.
    cleat_length, cleat_height, pothole_length, pothole_depth : float, m
    side : {"left", "right"}
        Track of the one-sided pothole.
    road_class : str or float
        ISO 8608 class letter or Gd(n0) in m³ (rough road).
    road_seed : int
        Seed of the rough road's random phases.
    fade_in : float, m
        Length of the rough road's raised-cosine fade-in.
    deceleration : float, m/s²
        The car's deceleration (>= 0); it must not slow below a fifth of the event's speed
        before the end.

    Returns
    -------
    RoadTable
        Columns: w (FL, FR, RL, RR), ẇ, cos β, sin β.
    """
    if kind not in EVENT_KINDS:
        raise ConfigError(f"road_table: kind must be one of {', '.join(EVENT_KINDS)}, got {kind!r}")
    if side not in ("left", "right"):
        raise ConfigError(f"road_table: side must be 'left' or 'right', got {side!r}")
    speed = speed_kmh / 3.6
    v0 = braking_start_speed(speed_kmh, deceleration, lead_time, duration)

    def travelled(t: np.ndarray | float) -> np.ndarray | float:
        return v0 * t - 0.5 * deceleration * t * t

    tyre = car.tyre
    loads = (car.front_static_wheel_load, car.rear_static_wheel_load)
    reach = max(tyre.cam_half_length + 0.5 * float(tyre.cam_spacing(f)) for f in loads)
    L = car.wheelbase
    dx = grid_spacing
    x = np.arange(-(L + reach + 0.5), travelled(duration) + reach + 0.5, dx)
    start = travelled(lead_time) + reach
    zero = np.zeros_like(x)
    if kind == "cleat":
        z = cleat(x, start=start, length=cleat_length, height=cleat_height)
        left, right = z, z
    elif kind == "pothole":
        z = pothole(x, start=start, length=pothole_length, depth=pothole_depth)
        left, right = z, z
    elif kind == "one_sided_pothole":
        z = pothole(x, start=start, length=pothole_length, depth=pothole_depth)
        left, right = (z, zero) if side == "left" else (zero, z)
    else:
        left, right = iso8608_profile(x, road_class, track_width=car.front_track, rng=road_seed)
        ramp = np.clip((x - (reach + 0.1)) / fade_in, 0.0, 1.0) if fade_in > 0 else (x > reach + 0.1) * 1.0
        fade = 0.5 * (1.0 - np.cos(np.pi * ramp))
        left, right = left * fade, right * fade

    h = 0.5 * time_step
    t = np.arange(0.0, duration + 2 * h + 1e-12, h)
    columns = [[], [], [], []]  # w, ẇ, cos, sin, each of four wheels
    for load, offset in ((loads[0], 0.0), (loads[1], -L)):
        # a flat road through the cams sits h(dx/2) below 0 on the grid: remove that bias
        flat, _ = tyre.effective_road(x[:64], np.zeros(64), load)
        bias = flat[32]
        for profile in (left, right):
            w, tan_beta = tyre.effective_road(x, profile, load)
            w = w - bias
            s = travelled(t) + offset
            w_t = np.interp(s, x, w)
            columns[0].append(w_t)
            columns[1].append((v0 - deceleration * t) * np.interp(s, x, np.gradient(w, dx)))
            tb = np.interp(s, x, tan_beta)
            cos_b = 1.0 / np.sqrt(1.0 + tb * tb)
            columns[2].append(cos_b)
            columns[3].append(tb * cos_b)
    values = np.column_stack([c for group in columns for c in group])
    return RoadTable(h=h, values=np.ascontiguousarray(values), duration=duration, speed=v0,
                     deceleration=float(deceleration))
