"""Road inputs of the quarter car: cleat, pothole and ISO 8608 rough road (docs/physics.md §2.3).

Every event is filtered once by the tyre's tandem cams (docs/physics.md §1.6)
into a :class:`~.equations.RoadTable`; the model keeps the tables in a
:class:`~chassisopt.vehicle.road_cache.RoadTableCache`. The random road follows
the left track, faded in over its first metres so the run starts at rest.
"""

from __future__ import annotations

import numpy as np

from ...simulate.base import Condition
from ..road import cleat, iso8608_profile, pothole
from .equations import RoadTable
from .parameters import QuarterCarParameters

__all__ = ["road_table"]


def road_table(p: QuarterCarParameters, cond: Condition) -> RoadTable:
    """Effective road of condition *cond* on the half-step time grid of the integrator.

    Parameters
    ----------
    p : QuarterCarParameters
    cond : Condition
        A quarter-car condition; its ``parameters`` give ``kind`` ("cleat",
        "pothole" or "rough") and ``speed_kmh``.

    Returns
    -------
    RoadTable
        Height w (m), rate ẇ (m/s) and cos β of the tandem-cam effective road.
    """
    kind = cond.parameters["kind"]
    speed = cond.parameters["speed_kmh"] / 3.6
    tyre = p.tyre
    spacing = float(tyre.cam_spacing(p.static_tyre_load))
    reach = tyre.cam_half_length + 0.5 * spacing
    duration = p.rough_road_duration if kind == "rough" else p.obstacle_duration
    dx = p.road_grid_spacing
    x_end = speed * duration + 2 * reach + 1.0
    x = np.arange(-(reach + 0.5), x_end, dx)
    if kind == "cleat":
        z = cleat(x, start=speed * p.obstacle_lead_time + reach, length=p.cleat_length, height=p.cleat_height)
    elif kind == "pothole":
        z = pothole(x, start=speed * p.obstacle_lead_time + reach, length=p.pothole_length, depth=p.pothole_depth)
    else:
        z, _ = iso8608_profile(x, p.road_class, track_width=p.track_width, rng=p.road_seed)
        fade = np.clip(x / p.road_fade_in, 0.0, 1.0) if p.road_fade_in > 0 else np.ones_like(x)
        z = z * 0.5 * (1.0 - np.cos(np.pi * fade))
    w, tan_beta = tyre.effective_road(x, z, p.static_tyre_load)
    # On the grid the cams' lowest points sit up to dx/2 off the grid points, which
    # lowers a flat road by h(dx/2) (~1e-7 m); remove that bias so that the start
    # is an exact static equilibrium.
    flat, _ = tyre.effective_road(x[:64], np.zeros(64), p.static_tyre_load)
    w = w - flat[32]
    dw_dx = np.gradient(w, dx)
    h = 0.5 * p.time_step
    t = np.arange(0.0, duration + 2 * h + 1e-12, h)
    xt = speed * t
    table = RoadTable(
        h=h,
        height=np.interp(xt, x, w).tolist(),
        rate=(speed * np.interp(xt, x, dw_dx)).tolist(),
        cos_beta=(1.0 / np.sqrt(1.0 + np.interp(xt, x, tan_beta) ** 2)).tolist(),
        duration=duration,
        speed=speed,
    )
    return table
