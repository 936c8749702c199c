"""Linearised modes of the quarter car (docs/physics.md §2.7 test values)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..components import damper_damping
from .equations import Designs, elastic_force, static_travel
from .parameters import QuarterCarParameters

__all__ = ["QuarterCarModes", "linearised_modes"]


@dataclass(frozen=True)
class QuarterCarModes:
    """Modes of the quarter car linearised about static equilibrium (friction left out).

    Attributes
    ----------
    undamped_frequency : ndarray of shape (n_designs, 2), Hz
        Columns: body (bounce), wheel (hop).
    damped_frequency : ndarray of shape (n_designs, 2), Hz
        ``|Im λ| / 2π`` of the 4x4 state matrix (0 for an overdamped mode).
    damping_ratio : ndarray of shape (n_designs, 2), -
        ``-(λ1 + λ2) / (2 sqrt(λ1 λ2))`` of each eigenvalue pair (``-Re λ/|λ|``
        for a complex pair).
    """

    undamped_frequency: np.ndarray
    damped_frequency: np.ndarray
    damping_ratio: np.ndarray
    modes: tuple[str, str] = ("body", "wheel")


def linearised_modes(p: QuarterCarParameters, d: Designs) -> QuarterCarModes:
    """Natural frequencies and damping of the model linearised about static equilibrium.

    Spring: tangent stiffness of the nonlinear law at the static travel; damper:
    its slope at rest (``(c_bl + c_rl)/2`` for the smoothed bilinear law, the
    equivalent damping of a small symmetric oscillation); tyre: ``C_z`` and
    ``c_z``. Damper friction is left out (linearised about rest, the Dahl
    element is a stiff pre-sliding spring; these are the sliding modes).

    Parameters
    ----------
    p : QuarterCarParameters
    d : Designs
        Per-design SI data (:meth:`QuarterCar.linearised_modes` takes ``X``).

    Returns
    -------
    QuarterCarModes
        Arrays of shape (n_designs, 2): body (bounce) then wheel (hop).
    """
    x_s, _ = static_travel(p, d)
    _, k_s = elastic_force(p, d, x_s)
    c_s = damper_damping(np.zeros(d.n), d.bump_low_speed, d.rebound_low_speed, d.high_speed_ratio,
                         p.damper_knee_speed, knee_smoothing=p.damper_knee_smoothing,
                         sign_smoothing=p.damper_sign_smoothing)
    k_t, c_t = p.tyre.vertical_stiffness, p.tyre.vertical_damping
    m_s, m_u = p.sprung_mass, p.unsprung_mass
    n = d.n
    K = np.zeros((n, 2, 2))
    K[:, 0, 0], K[:, 0, 1], K[:, 1, 0], K[:, 1, 1] = k_s, -k_s, -k_s, k_s + k_t
    C = np.zeros((n, 2, 2))
    C[:, 0, 0], C[:, 0, 1], C[:, 1, 0], C[:, 1, 1] = c_s, -c_s, -c_s, c_s + c_t
    inv_m = np.array([1.0 / m_s, 1.0 / m_u])[None, :, None]
    A = np.zeros((n, 4, 4))
    A[:, 0:2, 2:4] = np.eye(2)
    A[:, 2:4, 0:2] = -inv_m * K
    A[:, 2:4, 2:4] = -inv_m * C
    # undamped: eigenvalues of M^-1 K (2x2, closed form)
    mk = inv_m * K
    tr = mk[:, 0, 0] + mk[:, 1, 1]
    det = mk[:, 0, 0] * mk[:, 1, 1] - mk[:, 0, 1] * mk[:, 1, 0]
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    omega2 = np.stack([tr / 2 - disc, tr / 2 + disc], axis=1)
    undamped = np.sqrt(omega2) / (2 * np.pi)
    lam = np.linalg.eigvals(A)
    order = np.argsort(np.abs(lam), axis=1)
    lam = np.take_along_axis(lam, order, axis=1)
    pairs = lam.reshape(n, 2, 2)
    omega_n = np.sqrt(np.real(pairs[:, :, 0] * pairs[:, :, 1]))
    zeta = -np.real(pairs[:, :, 0] + pairs[:, :, 1]) / (2 * omega_n)
    damped = np.abs(np.imag(pairs[:, :, 0])) / (2 * np.pi)
    return QuarterCarModes(undamped, damped, zeta)
