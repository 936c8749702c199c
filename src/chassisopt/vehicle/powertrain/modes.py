"""Rigid-body modes, kinetic-energy decoupling and the torque-roll axis (docs/physics.md §4.2).

- Modes: ``K φ = ω² M φ`` with ``M = diag(m I3, I_CG)`` (batched over designs).
- Kinetic-energy distribution of mode k in coordinate j:
  ``KED_jk = φ_jk (M φ_k)_j / (φ_k^T M φ_k)`` (each column sums to 1).
- Torque-roll axis: a free rigid body under a torque about the crank axis
  ``e_T`` rotates about ``e_TRA ∝ I_CG^-1 e_T``.
- The share of each mode's kinetic energy in rotation about the TRA is the
  KED in coordinates ``[u_x, u_y, u_z, α_TRA, α_2, α_3]`` whose rotations are
  about an orthonormal basis led by ``e_TRA``: a well decoupled roll mode
  has 85-90 % or more there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["COORDINATES", "RigidBodyModes", "rigid_body_modes", "torque_roll_axis", "mode_table"]

#: Names of the 6 powertrain coordinates at the CG, vehicle axes.
COORDINATES = ("x", "y", "z", "rx", "ry", "rz")


def torque_roll_axis(inertia: np.ndarray, crank_axis: np.ndarray) -> np.ndarray:
    """Unit vector of the torque-roll axis, ``I^-1 e_T / |I^-1 e_T|``, oriented like *crank_axis*; shape (3,)."""
    e = np.linalg.solve(np.asarray(inertia, dtype=float), np.asarray(crank_axis, dtype=float))
    e /= np.linalg.norm(e)
    return e if e @ crank_axis >= 0 else -e


def _kinetic_energy_distribution(phi: np.ndarray, M: np.ndarray) -> np.ndarray:
    Mphi = M @ phi
    return phi * Mphi / np.sum(phi * Mphi, axis=-2, keepdims=True)


@dataclass(frozen=True)
class RigidBodyModes:
    """The six rigid-body modes of each design.

    Attributes
    ----------
    frequency : ndarray of shape (n_designs, 6), Hz
        Ascending.
    shapes : ndarray of shape (n_designs, 6, 6)
        Mass-normalised mode shapes, column k is mode k (coordinates :data:`COORDINATES`).
    ked : ndarray of shape (n_designs, 6, 6), -
        ``ked[n, j, k]``: share of mode k's kinetic energy in coordinate j.
    tra_share : ndarray of shape (n_designs, 6), -
        Share of each mode's kinetic energy in rotation about the torque-roll axis.
    tra : ndarray of shape (3,)
        Torque-roll axis direction.
    """

    frequency: np.ndarray
    shapes: np.ndarray
    ked: np.ndarray
    tra_share: np.ndarray
    tra: np.ndarray

    @property
    def dominant(self) -> np.ndarray:
        """Index into :data:`COORDINATES` of each mode's largest KED, shape (n_designs, 6)."""
        return self.ked.argmax(axis=1)

    @property
    def dominant_share(self) -> np.ndarray:
        """The largest KED of each mode (its decoupling), shape (n_designs, 6)."""
        return self.ked.max(axis=1)


def rigid_body_modes(K: np.ndarray, M: np.ndarray, inertia: np.ndarray, crank_axis: np.ndarray) -> RigidBodyModes:
    """Modes of the powertrain on its mounts for a batch of designs.

    Parameters
    ----------
    K : ndarray of shape (n_designs, 6, 6)
        Real symmetric stiffness (static or dynamic storage stiffness).
    M : ndarray of shape (6, 6)
        Mass matrix.
    inertia : ndarray of shape (3, 3), kg·m²
    crank_axis : ndarray of shape (3,)

    Returns
    -------
    RigidBodyModes
    """
    # generalised symmetric problem through the Cholesky factor of M (one M for every design)
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)
    A = Linv @ K @ Linv.T
    lam, Y = np.linalg.eigh(A)
    phi = Linv.T @ Y
    freq = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
    ked = _kinetic_energy_distribution(phi, M)
    tra = torque_roll_axis(inertia, crank_axis)
    # orthonormal rotation basis led by the TRA: q = B p
    helper = np.eye(3)[np.argmin(np.abs(tra))]
    e2 = np.cross(tra, helper)
    e2 /= np.linalg.norm(e2)
    e3 = np.cross(tra, e2)
    B = np.zeros((6, 6))
    B[:3, :3] = np.eye(3)
    B[3:, 3:] = np.column_stack([tra, e2, e3])
    p = B.T @ phi  # B is orthogonal
    tra_share = _kinetic_energy_distribution(p, B.T @ M @ B)[..., 3, :]
    return RigidBodyModes(freq, phi, ked, tra_share, tra)


def mode_table(modes: RigidBodyModes, design: int = 0):
    """The modes of one design as a table engineers read.

    Returns
    -------
    pandas.DataFrame
        One row per mode: ``frequency_hz``, ``dominant`` (coordinate name),
        ``decoupling_pct`` (its KED), ``ked_<coordinate>_pct`` for each of
        :data:`COORDINATES`, and ``tra_roll_pct`` (share in rotation about the TRA).
    """
    import pandas as pd

    ked = modes.ked[design]
    rows = []
    for k in range(6):
        row = {"mode": k + 1, "frequency_hz": float(modes.frequency[design, k]),
               "dominant": COORDINATES[int(ked[:, k].argmax())], "decoupling_pct": 100 * float(ked[:, k].max())}
        row.update({f"ked_{c}_pct": 100 * float(ked[j, k]) for j, c in enumerate(COORDINATES)})
        row["tra_roll_pct"] = 100 * float(modes.tra_share[design, k])
        rows.append(row)
    return pd.DataFrame(rows).set_index("mode")
