"""Steady manoeuvres (seed Tab. 3, docs/physics.md §4.3): ``K_static q = F`` at the CG.

Inertial loads are ``-m a`` at the CG, on top of gravity:

===================  ===============================================================
``gravity``          F_z = -m g
``braking``          a_x = -d g:  F_x = +m d g
``cornering_right``  a_y = -c g (turning right): F_y = +m c g
``cornering_left``   a_y = +c g:  F_y = -m c g
``third_gear``       M_y = -T_e i_3 i_final η (drive-shaft reaction), F_x = -m a_x
===================  ===============================================================

The sign of ``M_y`` makes forward drive rotate the engine top rearwards
(θ_y < 0 moves a point above the CG towards -x), as docs/physics.md §4.3 asks.
"""

from __future__ import annotations

import numpy as np

from .assembly import mount_transforms
from .parameters import EngineSuspensionParameters, Layout

__all__ = ["STEADY_MANOEUVRES", "steady_loads", "static_response", "mount_deflections"]

#: The steady manoeuvres of Tab. 3, in the order the model lists them.
STEADY_MANOEUVRES = ("braking", "cornering_right", "cornering_left", "third_gear")


def steady_loads(parameters: EngineSuspensionParameters) -> dict[str, np.ndarray]:
    """Generalised load at the CG of every steady case, ``[F_x, F_y, F_z, M_x, M_y, M_z]`` (N, N·m).

    Returns
    -------
    dict of str to ndarray of shape (6,)
        ``gravity`` and the four :data:`STEADY_MANOEUVRES`, each including gravity.
    """
    p = parameters
    pt = p.powertrain
    m, g = pt.mass, p.gravity
    weight = np.array([0.0, 0.0, -m * g, 0.0, 0.0, 0.0])
    loads = {"gravity": weight}
    loads["braking"] = weight + [m * p.braking_deceleration * g, 0, 0, 0, 0, 0]
    loads["cornering_right"] = weight + [0, m * p.cornering_acceleration * g, 0, 0, 0, 0]
    loads["cornering_left"] = weight + [0, -m * p.cornering_acceleration * g, 0, 0, 0, 0]
    loads["third_gear"] = weight + [-m * p.third_gear_acceleration, 0, 0, 0, -pt.third_gear_axle_torque, 0]
    return loads


def static_response(K: np.ndarray, load: np.ndarray) -> np.ndarray:
    """Static displacement ``q = K^-1 F`` of every design.

    Parameters
    ----------
    K : ndarray of shape (n_designs, 6, 6)
        Static stiffness matrices.
    load : ndarray of shape (6,) or (n_designs, 6)

    Returns
    -------
    ndarray of shape (n_designs, 6), m and rad
    """
    F = np.broadcast_to(np.asarray(load, dtype=float), (K.shape[0], 6))
    return np.linalg.solve(K, F[..., None])[..., 0]


def mount_deflections(layout: Layout, q: np.ndarray) -> np.ndarray:
    """Deflection of every mount in its local axes, ``R_i^T T_i q``.

    Parameters
    ----------
    q : ndarray of shape (n_designs, 6)

    Returns
    -------
    ndarray of shape (n_designs, n_mounts, 3), m
        A rod's axial deflection is component 0.
    """
    T = mount_transforms(layout)
    R = layout.rotations
    d = np.einsum("mij,nj->nmi", T, q)
    return np.einsum("mji,nmj->nmi", R, d)
