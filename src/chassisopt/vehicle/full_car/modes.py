"""Linear modal analysis of the full-car ride model, and an independent 7-DOF reference.

:func:`linearised_modes` linearises the model about each design's static
equilibrium, undamped, with the massless arms' yaw condensed statically, in one
of two independent ways:

- ``"jacobian"``: forward differences of the batched right-hand side's
  generalised forces (what the time integration uses);
- ``"assembled"``: ``K = Bᵀ diag(k) B`` from the connector list, each element's
  tangent stiffness at the static deflection (springs, bushings, pivots, anti-roll
  bars, tyres).

Both give ``K q = ω² M q`` with the diagonal mass; the body's x, y and yaw
have no stiffness (the tyres' longitudinal and lateral forces are relaxed
slip states, not springs) and come out as zero modes. A hydro-bush enters with
its storage stiffness at a given frequency (its rubber rate at rest);
:func:`hydro_mode` finds a mode at the storage stiffness of its own frequency.
:func:`roll_stiffness` is the static roll test of the same linearisation.
:func:`seven_dof_frequencies` is the textbook 7-DOF vertical car (docs/physics.md §2.7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ...errors import ConfigError
from ..components import progressive_spring_stiffness
from ..laws import hydro_bush_dynamic_stiffness
from ..reference_car import BUSHINGS
from .assembly import ANTI_ROLL_BAR, BUSHING, COORDINATES, N_Q, PIVOT, SUSPENSION, TYRE_Z
from .equations import N_POS, N_STATES, FullCarRHS, RoadTable, relax_hydro_bushes, static_residual, static_equilibrium

__all__ = ["FullCarModes", "linearised_modes", "hydro_mode", "roll_stiffness", "seven_dof_frequencies", "MODE_GROUPS"]

#: Coordinates held in the static roll test: the wheel centres' heights (the tyres are not part of the
#: suspension's roll stiffness) and the body's x, y and yaw, which have no stiffness at all.
ROLL_TEST_HELD = ("body_x", "body_y", "body_yaw", "fl_z", "fr_z", "rl_z", "rr_z")

#: Coordinates whose kinetic energy names a mode.
MODE_GROUPS = {
    "bounce": ("body_z",),
    "pitch": ("body_pitch",),
    "roll": ("body_roll",),
    "front_hop": ("fl_z", "fr_z"),
    "rear_hop": ("rl_z", "rr_z", "rl_pitch", "rr_pitch"),
    "front_fore_aft": ("fl_x", "fr_x"),
}


@dataclass(frozen=True)
class FullCarModes:
    """Undamped modes of the linearised car, per design.

    Attributes
    ----------
    frequency : ndarray of shape (n_designs, 22), Hz
        Ascending; the three free motions (body x, y, yaw) are near 0.
    energy : ndarray of shape (n_designs, 22, 22)
        ``energy[i, k, j]``: share of mode k's kinetic energy in coordinate j.
    """

    frequency: np.ndarray
    energy: np.ndarray

    def of(self, group: str) -> np.ndarray:
        """Frequency (Hz) of the mode with the largest energy share in :data:`MODE_GROUPS` [group], shape (n,)."""
        cols = [COORDINATES.index(c) for c in MODE_GROUPS[group]]
        share = self.energy[:, :, cols].sum(axis=2)
        k = np.argmax(share, axis=1)
        return self.frequency[np.arange(self.frequency.shape[0]), k]


def _flat_rhs(model, X: np.ndarray) -> FullCarRHS:
    d = model.designs(model.space.validate(X))
    flat = np.tile(np.r_[np.zeros(8), np.ones(4), np.zeros(4)], (2, 1))
    return FullCarRHS(model.car, model.assembly, d, RoadTable(h=1.0, values=flat, duration=1.0, speed=50 / 3.6))


def _jacobian_stiffness(rhs: FullCarRHS, pos: np.ndarray, step: float = 1e-7,
                        frequency: np.ndarray | None = None) -> np.ndarray:
    """-d(generalised force)/d(position) over all 24 positions, by forward differences: (n, 24, 24).

    Without *frequency* the hydro-bushes' fluid branches relax (their rest); with it
    (Hz, (n,)) their dampers are locked at rest and their rates are the storage stiffness
    there.
    """
    full = np.arange(N_POS)
    n = pos.shape[0]
    locked = frequency is not None and rhs.hydro
    base = relax_hydro_bushes(rhs, np.pad(pos, ((0, 0), (0, N_STATES - N_POS)))) if locked else None
    k_h = rhs.k_h
    if locked:
        rhs.k_h = _hydro_storage(rhs, frequency)

    def residual(p: np.ndarray) -> np.ndarray:
        return static_residual(rhs, p, full, base=base, relax=not locked)

    try:
        r0 = residual(pos)
        K = np.empty((n, N_POS, N_POS))
        for j in range(N_POS):
            shifted = pos.copy()
            shifted[:, j] += step
            K[:, :, j] = -(residual(shifted) - r0) / step
    finally:
        rhs.k_h = k_h
    return K


def _assembled_stiffness(model, rhs: FullCarRHS, pos: np.ndarray) -> np.ndarray:
    """Bᵀ diag(k) B with each element's tangent stiffness at the static deflection: (n, 24, 24)."""
    car = model.car
    B = model.assembly.B
    delta = B @ pos.T  # (38, n), element-major as in the right-hand side
    k = np.zeros_like(delta)
    x = delta[SUSPENSION]
    bump = progressive_spring_stiffness(np.maximum(x, 0.0), 0.0, rhs.bump_x, rhs.bump_i, car.bump_stop_max_force,
                                        rhs.bump_x + car.bump_stop_range)
    k[SUSPENSION] = rhs.k_s + np.where(x > rhs.bump_x, bump, 0.0)
    fmax = np.tile([car.bushing(b)[1] for b in BUSHINGS], 2)[:, None]
    k[BUSHING] = progressive_spring_stiffness(delta[BUSHING], rhs.k_b, rhs.x_b, rhs.i_b, fmax,
                                              rhs.x_b + car.bushing_progressive_range)
    k[PIVOT] = rhs.k_p
    k[ANTI_ROLL_BAR] = rhs.k_arb
    rho = rhs.rho_s - delta[TYRE_Z]
    k[TYRE_Z] = np.where(rho > 0, car.tyre.vertical_stiffness, 0.0)
    return np.einsum("ea,en,eb->nab", B, k, B)


def _condense(K: np.ndarray) -> np.ndarray:
    """Static condensation of the two massless arm yaws: K_qq - K_qψ K_ψψ⁻¹ K_ψq, (n, 22, 22)."""
    Kqq, Kqp, Kpq, Kpp = K[:, :N_Q, :N_Q], K[:, :N_Q, N_Q:], K[:, N_Q:, :N_Q], K[:, N_Q:, N_Q:]
    return Kqq - Kqp @ np.linalg.solve(Kpp, Kpq)


def _hydro_storage(rhs: FullCarRHS, frequency: np.ndarray) -> np.ndarray:
    """Storage stiffness (N/m) the hydro-bushes' fluid branches add at *frequency* (Hz, (n,)): (2, n).

    ``Re K*(ω) - K`` of :func:`~chassisopt.vehicle.laws.hydro_bush_dynamic_stiffness`, zero without a
    hydro-bush.
    """
    if not rhs.hydro:
        return np.zeros_like(rhs.k_h)
    k = rhs.k_b[rhs.hydro_rows]
    return hydro_bush_dynamic_stiffness(k, rhs.hydro_kappa, rhs.hydro_peak, frequency).real - k


def _stiffness(model, X: np.ndarray, method: str, where: str, frequency: np.ndarray | None = None) -> np.ndarray:
    """Stiffness (n, 24, 24) about each design's static equilibrium, by *method*.

    *frequency* (Hz, scalar or (n,)): the hydro-bushes at their storage stiffness there
    (default: at rest). Not symmetrised: the jacobian's arm-yaw rows are moment balances of
    the massless arms, which the static condensation needs as they are.
    """
    if method not in ("jacobian", "assembled"):
        raise ConfigError(f"{where}: method must be 'jacobian' or 'assembled', got {method!r}")
    rhs = _flat_rhs(model, X)
    pos, _ = static_equilibrium(rhs)
    if frequency is not None:
        frequency = np.broadcast_to(np.asarray(frequency, dtype=float), (rhs.n,))
        if not np.all(np.isfinite(frequency) & (frequency >= 0)):
            raise ConfigError(f"{where}: frequency must be finite and >= 0 Hz, got {frequency!r}")
    if method == "jacobian":
        return _jacobian_stiffness(rhs, pos, frequency=frequency)
    K = _assembled_stiffness(model, rhs, pos)
    if frequency is not None and rhs.hydro:
        rows = model.assembly.B[rhs.hydro_elements]  # (2, 24)
        K = K + np.einsum("ea,en,eb->nab", rows, _hydro_storage(rhs, frequency), rows)
    return K


def roll_stiffness(model, X: np.ndarray, *, method: str = "jacobian") -> np.ndarray:
    """Suspension roll stiffness of each design: a static roll test of the linearised model.

    The body roll moment per radian of body roll with the wheel centres held at
    their static height (:data:`ROLL_TEST_HELD`; tyres left out) and every other
    coordinate (body heave and pitch, subframe, trailing-arm pitch, lower-arm
    yaw) free: the Schur complement of the stiffness of :func:`linearised_modes`
    on ``body_roll``. With a rigid rear subframe and pivots it is the closed form
    ``Σ_axles K_spring t²/2 + front_anti_roll_bar + rear_anti_roll_bar``; the
    front bar adds exactly its own rate (its deflection is ``-t φ`` whatever the
    rest of the car does), the rear bar a little less than its own (it reacts on
    the trailing arms, which pivot in the compliant subframe).

    Parameters
    ----------
    model : FullCarRide
    X : ndarray of shape (n_designs, 36)
        Designs in the variables' units.
    method : {"jacobian", "assembled"}

    Returns
    -------
    ndarray of shape (n_designs,), N·m/rad
    """
    K = _stiffness(model, X, method, "roll_stiffness")
    roll = COORDINATES.index("body_roll")
    held = {COORDINATES.index(c) for c in ROLL_TEST_HELD}
    free = [j for j in range(N_POS) if j not in held and j != roll]
    k_rf, k_fr = K[:, roll, free], K[:, free, roll]
    return K[:, roll, roll] - np.einsum("nf,nf->n", k_rf,
                                        np.linalg.solve(K[:, free][:, :, free], k_fr[:, :, None])[:, :, 0])


def linearised_modes(model, X: np.ndarray, *, method: str = "jacobian",
                     frequency: float | np.ndarray | None = None) -> FullCarModes:
    """Undamped modes of the model linearised about each design's static equilibrium.

    Parameters
    ----------
    model : FullCarRide
    X : ndarray of shape (n_designs, 36)
        Designs in the variables' units.
    method : {"jacobian", "assembled"}
        How the stiffness is obtained (see the module docstring).
    frequency : float or ndarray of shape (n_designs,), Hz, optional
        Where a hydro-bush's storage stiffness is taken (default: at rest, its rubber rate).
        Without a hydro-bush it changes nothing.

    Returns
    -------
    FullCarModes
    """
    Kc = _condense(_stiffness(model, X, method, "linearised_modes", frequency))
    Kc = 0.5 * (Kc + np.transpose(Kc, (0, 2, 1)))
    m = model.assembly.mass
    n = Kc.shape[0]
    freq = np.empty((n, N_Q))
    energy = np.empty((n, N_Q, N_Q))
    for i in range(n):
        lam, vec = scipy.linalg.eigh(Kc[i], np.diag(m))
        freq[i] = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        e = (vec**2) * m[:, None]
        energy[i] = (e / e.sum(axis=0)).T
    return FullCarModes(freq, energy)


def hydro_mode(model, X: np.ndarray, group: str = "front_fore_aft", *, method: str = "jacobian",
               tol: float = 1e-6, max_iter: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """The mode of *group* with the hydro-bushes at the storage stiffness of that mode's own frequency.

    A fixed-point iteration ``f ← modes(hydro at f).of(group)`` from the mode at rest; the
    storage stiffness rises with frequency, so ``f`` rises monotonically to its limit.
    Without a hydro-bush it is :func:`linearised_modes`' mode.

    Parameters
    ----------
    model : FullCarRide
    X : ndarray of shape (n_designs, 36)
    group : str
        A key of :data:`MODE_GROUPS`.
    method : {"jacobian", "assembled"}
    tol : float, -
        Relative change of the frequency at which a design stops.
    max_iter : int

    Returns
    -------
    frequency : ndarray of shape (n_designs,), Hz
    loss_factor : ndarray of shape (n_designs,), -
        The hydro-bush's own loss factor ``Im K* / Re K*`` at that frequency (rubber damping
        aside); 0 without a hydro-bush.
    """
    if group not in MODE_GROUPS:
        raise ConfigError(f"hydro_mode: group must be one of {sorted(MODE_GROUPS)}, got {group!r}")
    f = linearised_modes(model, X, method=method).of(group)
    rhs = _flat_rhs(model, X)
    if not rhs.hydro:
        return f, np.zeros_like(f)
    for _ in range(max_iter):
        new = linearised_modes(model, X, method=method, frequency=f).of(group)
        done = np.abs(new - f) <= tol * f
        f = new
        if done.all():
            break
    kd = hydro_bush_dynamic_stiffness(rhs.k_b[rhs.hydro_rows[0]], rhs.hydro_kappa, rhs.hydro_peak, f)
    return f, kd.imag / kd.real


def seven_dof_frequencies(*, sprung_mass: float, roll_inertia: float, pitch_inertia: float, cg_to_front_axle: float,
                          wheelbase: float, front_track: float, rear_track: float, front_wheel_rate: float,
                          rear_wheel_rate: float, front_unsprung_mass: float, rear_unsprung_mass: float,
                          tyre_stiffness: float, front_anti_roll_bar: float = 0.0,
                          rear_anti_roll_bar: float = 0.0) -> dict[str, float]:
    """Undamped frequencies (Hz) of the 7-DOF vertical full car (body heave, pitch, roll, 4 wheels).

    Springs at the wheels (wheel rates), tyres as springs, anti-roll bars
    (N·m/rad, default none as in docs/physics.md §2.7) as a spring ``K_arb / t²`` on the
    left-minus-right spring deflection of the axle.
    Modes are named by their largest kinetic-energy share: ``bounce``, ``pitch``,
    ``roll``, ``front_hop``, ``rear_hop`` (the higher-energy one of each axle's pair).
    SI units: kg, kg·m², m, N/m.
    """
    a, b = cg_to_front_axle, wheelbase - cg_to_front_axle
    # wheels: (x from CG, y from CG, wheel rate, unsprung mass)
    wheels = [(a, front_track / 2, front_wheel_rate, front_unsprung_mass),
              (a, -front_track / 2, front_wheel_rate, front_unsprung_mass),
              (-b, rear_track / 2, rear_wheel_rate, rear_unsprung_mass),
              (-b, -rear_track / 2, rear_wheel_rate, rear_unsprung_mass)]
    K = np.zeros((7, 7))
    M = np.diag([sprung_mass, pitch_inertia, roll_inertia] + [w[3] for w in wheels])
    rows = []
    for j, (x, y, k, _) in enumerate(wheels):
        # body point: z + φ y - θ x (θ nose down); spring between it and wheel j
        r = np.zeros(7)
        r[0], r[1], r[2], r[3 + j] = 1.0, -x, y, -1.0
        K += k * np.outer(r, r)
        K[3 + j, 3 + j] += tyre_stiffness
        rows.append(r)
    for (left, right), k_arb, track in (((0, 1), front_anti_roll_bar, front_track),
                                        ((2, 3), rear_anti_roll_bar, rear_track)):
        u = rows[left] - rows[right]
        K += k_arb / track**2 * np.outer(u, u)
    lam, vec = scipy.linalg.eigh(K, M)
    f = np.sqrt(lam) / (2 * np.pi)
    e = vec**2 * np.diag(M)[:, None]
    e = e / e.sum(axis=0)
    pick = lambda rows: float(f[np.argmax(e[rows, :].sum(axis=0))])  # noqa: E731
    return {"bounce": pick([0]), "pitch": pick([1]), "roll": pick([2]), "front_hop": pick([3, 4]),
            "rear_hop": pick([5, 6])}
