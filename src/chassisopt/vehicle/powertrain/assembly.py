"""Stiffness of the powertrain on its mounts and rods (docs/physics.md §4.1).

The powertrain is a rigid body with ``q = [u_x, u_y, u_z, θ_x, θ_y, θ_z]`` at
its centre of gravity in vehicle axes (m, rad). Mount ``i`` at ``r_i`` from the
CG deflects by ``d_i = T_i q`` with ``T_i = [I3, -S(r_i)]`` (``S(r) θ = r × θ``,
so ``d = u + θ × r``); its local stiffness ``diag(k_i)`` along axes ``R_i`` is
``R_i diag(k_i) R_i^T`` in vehicle axes, and::

    K = Σ_i T_i^T R_i diag(k_i) R_i^T T_i          (6 x 6, N/m, N, N·m/rad)

The body side is rigid and fixed. Everything is batched over designs.
"""

from __future__ import annotations

import numpy as np

from .parameters import Layout

__all__ = ["skew", "mount_transforms", "local_stiffness", "mount_stiffness_vehicle", "stiffness_matrix"]


def skew(r: np.ndarray) -> np.ndarray:
    """Skew matrices ``S(r)`` with ``S(r) v = r × v``; r of shape (..., 3) -> (..., 3, 3)."""
    r = np.asarray(r, dtype=float)
    S = np.zeros(r.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -r[..., 2], r[..., 1]
    S[..., 1, 0], S[..., 1, 2] = r[..., 2], -r[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -r[..., 1], r[..., 0]
    return S


def mount_transforms(layout: Layout) -> np.ndarray:
    """``T_i = [I3, -S(r_i)]`` of every mount, ndarray of shape (n_mounts, 3, 6)."""
    r = layout.positions
    T = np.zeros((layout.n_mounts, 3, 6))
    T[:, :, :3] = np.eye(3)
    T[:, :, 3:] = -skew(r)
    return T


def local_stiffness(layout: Layout, X_si: np.ndarray) -> np.ndarray:
    """Local static stiffness of every mount for a batch of designs.

    Parameters
    ----------
    layout : Layout
    X_si : ndarray of shape (n_designs, n_vars), N/m
        Design stiffnesses in the order of ``layout.variable_names``.

    Returns
    -------
    ndarray of shape (n_designs, n_mounts, 3), N/m
        The layout's reference values (rod transverse and vertical stiffness)
        where no design variable sets them.
    """
    X_si = np.atleast_2d(np.asarray(X_si, dtype=float))
    k = np.repeat(layout.reference_stiffness[None] * 1e3, X_si.shape[0], axis=0)
    for col, (i, axis) in enumerate(layout.design_slots):
        k[:, i, axis] = X_si[:, col]
    return k


def mount_stiffness_vehicle(layout: Layout, k_local: np.ndarray) -> np.ndarray:
    """``R_i diag(k_i) R_i^T`` per design and mount, shape (n_designs, n_mounts, 3, 3), N/m."""
    R = layout.rotations
    return np.einsum("mij,nmj,mkj->nmik", R, k_local, R)


def stiffness_matrix(layout: Layout, k_local: np.ndarray) -> np.ndarray:
    """Stiffness matrix of the powertrain at its CG.

    Parameters
    ----------
    layout : Layout
    k_local : ndarray of shape (n_designs, n_mounts, 3), N/m
        Local stiffness of every mount (real: static; complex: dynamic).

    Returns
    -------
    ndarray of shape (n_designs, 6, 6)
        Symmetric, in N/m (translations), N/rad and N·m/rad (rotations).
    """
    T = mount_transforms(layout)
    Kv = mount_stiffness_vehicle(layout, k_local)
    return np.einsum("mia,nmij,mjb->nab", T, Kv, T)
