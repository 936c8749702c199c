"""Floor transmissibility on an uneven road (docs/physics.md §4.4, seed Tab. 3 "uneven road").

A linearised vehicle in the vertical plane, six degrees of freedom::

    [z_b, θ_b, z_p, θ_p, z_uf, z_ur]

body heave and pitch (without the powertrain), powertrain heave and pitch on
its mounts, front and rear unsprung masses (per axle). Pitch is positive nose
down (ISO 8855), so a point at ``x`` ahead of a CG moves by ``z - x θ``. Tyres
are springs; suspensions springs and viscous dampers; the powertrain mounts
carry the dynamic stiffness ``κ_d1 K_stat (1 + jη)`` reduced to the heave and
pitch coordinates of the powertrain (the ``[u_z, θ_y]`` block of the 6x6
mount stiffness, the other four coordinates held: the torque rod's pitch
stiffness is kept). Input: the front contact-patch displacement; output: the
floor at the driver's feet ``z_feet = z_b - x_feet θ_b``. Index: the peak of
``|z_feet / z_road|`` over 5-20 Hz, where the powertrain acts as a tuned
absorber near wheel hop (engine shake).
"""

from __future__ import annotations

import numpy as np

from .parameters import LinearVehicle

__all__ = ["feet_transmissibility"]


def feet_transmissibility(vehicle: LinearVehicle, powertrain_mass: float, powertrain_pitch_inertia: float,
                          mount_heave_pitch: np.ndarray, frequency: np.ndarray) -> np.ndarray:
    """``|z_feet / z_road,front|`` for a batch of designs.

    Parameters
    ----------
    vehicle : LinearVehicle
    powertrain_mass : float, kg
    powertrain_pitch_inertia : float, kg·m²
    mount_heave_pitch : ndarray of shape (n_designs, 2, 2), complex
        Dynamic mount stiffness on ``[u_z, θ_y]`` of the powertrain relative to
        the body (N/m, N/rad, N·m/rad), loss included.
    frequency : ndarray of shape (n_freq,), Hz

    Returns
    -------
    ndarray of shape (n_designs, n_freq), -
    """
    v = vehicle
    a, b, xp = v.front_axle_distance, v.rear_axle_distance, v.powertrain_x
    # spring-like elements between coordinates: (coupling vector, stiffness, damping)
    K = np.zeros((6, 6))
    C = np.zeros((6, 6))
    for vec, k, c in (([1, -a, 0, 0, -1, 0], v.front_spring_stiffness, v.front_damping),
                      ([1, b, 0, 0, 0, -1], v.rear_spring_stiffness, v.rear_damping)):
        e = np.array(vec, dtype=float)
        K += k * np.outer(e, e)
        C += c * np.outer(e, e)
    K[4, 4] += v.front_tyre_stiffness
    K[5, 5] += v.rear_tyre_stiffness
    M = np.diag([v.body_mass, v.body_pitch_inertia, powertrain_mass, powertrain_pitch_inertia,
                 v.front_unsprung_mass, v.rear_unsprung_mass])
    # powertrain relative motion [u_z, θ_y] = G [z_b, θ_b, z_p, θ_p, ...]: body point at xp moves z_b - xp θ_b
    G = np.array([[-1.0, xp, 1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 1.0, 0.0, 0.0]])
    w = 2 * np.pi * np.asarray(frequency, dtype=float)
    # the vehicle without the mounts is the same for every design: solve it once per frequency and add
    # the design's rank-2 mount stiffness by the Woodbury identity,
    #   (Z0 + G^T Km G)^-1 = Z0^-1 - Z0^-1 G^T (I + Km S0)^-1 Km G Z0^-1,   S0 = G Z0^-1 G^T
    Z0 = K[None] + 1j * w[:, None, None] * C[None] - (w ** 2)[:, None, None] * M[None]
    F = np.zeros(6, dtype=complex)
    F[4] = v.front_tyre_stiffness
    rhs = np.concatenate([F[:, None], G.T.astype(complex)], axis=1)  # (6, 3)
    sol = np.linalg.solve(Z0, np.broadcast_to(rhs, (len(w), 6, 3)))  # [Z0^-1 F, Z0^-1 G^T]
    a, B = sol[:, :, 0], sol[:, :, 1:]
    out_row = np.array([1.0, -v.feet_x, 0.0, 0.0, 0.0, 0.0])
    ca = a @ out_row  # (n_freq,)
    cB = np.einsum("i,fij->fj", out_row, B)  # (n_freq, 2)
    Ga = a @ G.T  # (n_freq, 2)
    S0 = np.einsum("ai,fib->fab", G, B)  # (n_freq, 2, 2)
    Km = mount_heave_pitch.astype(complex)
    A = np.eye(2)[None, None] + np.einsum("nab,fbc->nfac", Km, S0)  # (n, n_freq, 2, 2)
    rhs2 = np.einsum("nab,fb->nfa", Km, Ga)
    # 2x2 systems in closed form
    det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    y0 = (A[..., 1, 1] * rhs2[..., 0] - A[..., 0, 1] * rhs2[..., 1]) / det
    y1 = (A[..., 0, 0] * rhs2[..., 1] - A[..., 1, 0] * rhs2[..., 0]) / det
    feet = ca[None] - (cB[None, :, 0] * y0 + cB[None, :, 1] * y1)
    return np.abs(feet)
