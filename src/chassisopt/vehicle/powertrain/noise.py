"""Second-order run-up noise of an in-line 4 (seed eq. (1), docs/physics.md §4.5-4.6).

Excitation at engine speed ω (crank angle θ = ωt), 2nd order Ω = 2ω, complex
amplitudes of ``e^{jΩt}``:

- secondary shaking force along the cylinder axis at the crank centre,
  ``F₂ = 4 m_rec r ω² λ cos 2θ`` (λ = r/l; primary forces and couples cancel);
- torque on the block about the crank axis: the reaction of the 2nd-order
  reciprocating inertia torque ``T_i,2 = -2 m_rec r² ω² sin 2θ`` and of the
  full-load gas torque ``T_g,2 ≈ +c_g T_mean sin 2θ`` (anti-phase, §4.5).

Harmonic response with the dynamic stiffness ``K_din2 = κ_d2 K_stat (1 + jη)``
(the body side rigid; the same factor on every mount, so the modes of
``(K_stat, M)`` diagonalise it exactly)::

    (K*(Ω) - Ω² M) q̂ = [F₂ e_cyl ; r_crank × F₂ e_cyl + T̂ e_T]

Mount ``i`` passes ``F̂_i = K*_i Δ̂_i`` (vehicle axes, ``Δ̂_i = T_i q̂``) to the
body; the pressure at the driver's ear is ``p̂ = Σ_ij F̂_ij TFA_ij(Ω)`` and
``SPL = 20 log10(|p̂| / 20 µPa)`` when the TFA phases are known, else the RSS
``10 log10(Σ |F̂_ij TFA_ij|² / p_ref²)`` (docs/physics.md §4.6, §4.9).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ...errors import ConfigError
from ..laws import dynamic_stiffness_factor
from .assembly import mount_stiffness_vehicle, mount_transforms, stiffness_matrix
from .parameters import Layout, Powertrain

__all__ = ["REFERENCE_PRESSURE", "second_order_excitation", "AcousticTransfer", "load_acoustic_transfer",
           "RunUpResponse", "run_up_response"]

#: Reference sound pressure, Pa.
REFERENCE_PRESSURE = 20e-6
_AXES = ("x", "y", "z")


def second_order_excitation(powertrain: Powertrain, rpm: np.ndarray, *, gas: bool = True
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Second-order force and torque amplitudes of the in-line 4.

    Parameters
    ----------
    powertrain : Powertrain
    rpm : ndarray of shape (n_speeds,), rpm
    gas : bool, keyword-only
        Add the full-load gas torque to the reciprocating inertia torque.

    Returns
    -------
    force : ndarray of shape (n_speeds,), N
        ``F̂₂ = 4 m_rec r ω² λ`` (real: in phase with cos 2θ).
    torque : ndarray of shape (n_speeds,), complex, N·m
        Torque on the block about the crank axis: ``-(T̂_i + T̂_g)`` with
        ``T̂_i = 2j m_rec r² ω²`` (from ``-2 m_rec r² ω² sin 2θ``) and
        ``T̂_g = -j c_g T_mean``; ``|T̂_i|`` is the §4.5 table's ``T_i,2``.
    """
    pt = powertrain
    omega = np.asarray(rpm, dtype=float) * 2 * np.pi / 60.0
    lam = pt.crank_radius / pt.conrod_length
    force = 4 * pt.reciprocating_mass * pt.crank_radius * omega ** 2 * lam
    inertia_torque = 2j * pt.reciprocating_mass * pt.crank_radius ** 2 * omega ** 2
    gas_torque = -1j * pt.gas_torque_factor * pt.full_load_torque(rpm) if gas else 0.0
    return force, -(inertia_torque + gas_torque)


@dataclass(frozen=True)
class AcousticTransfer:
    """Acoustic transfer functions per body-side attachment and vehicle direction.

    Attributes
    ----------
    frequency : ndarray of shape (n_freq,), Hz
        Ascending.
    values : dict of str to ndarray of shape (n_freq,), complex, Pa/N
        Keyed ``<mount>_<x|y|z>``.
    coherent : bool
        Phases were given: contributions add as complex numbers; otherwise by RSS.
    source : str
    """

    frequency: np.ndarray
    values: dict
    coherent: bool
    source: str = ""

    def at(self, frequency: np.ndarray, layout: Layout) -> np.ndarray:
        """TFA of every mount and direction at *frequency*, shape (n_freq, n_mounts, 3), complex Pa/N.

        Raises
        ------
        ConfigError
            A mount or direction of the layout is missing, or *frequency* leaves the table.
        """
        f = np.asarray(frequency, dtype=float)
        if f.min() < self.frequency[0] - 1e-9 or f.max() > self.frequency[-1] + 1e-9:
            raise ConfigError(f"acoustic transfer functions {self.source}: cover {self.frequency[0]:g}-"
                              f"{self.frequency[-1]:g} Hz, the run-up needs {f.min():g}-{f.max():g} Hz")
        out = np.empty((len(f), layout.n_mounts, 3), dtype=complex)
        for i, mount in enumerate(layout.mounts):
            for j, axis in enumerate(_AXES):
                key = f"{mount.name}_{axis}"
                if key not in self.values:
                    raise ConfigError(f"acoustic transfer functions {self.source}: no column {key!r} for mount "
                                      f"{mount.name!r} of layout {layout.name!r}")
                v = self.values[key]
                out[:, i, j] = np.interp(f, self.frequency, v.real) + 1j * np.interp(f, self.frequency, v.imag)
        return out


def load_acoustic_transfer(path: str | Path | None = None) -> AcousticTransfer:
    """Read acoustic transfer functions from a CSV file (``#`` lines are comments).

    Columns: ``frequency_hz``, then ``<mount>_<x|y|z>`` magnitudes in Pa/N and,
    optionally, ``<mount>_<x|y|z>_phase_deg`` for every magnitude column.
    ``None`` reads the shipped ``data/engine_acoustic_transfer.csv`` [E].
    """
    if path is None or path == "":
        text = resources.files("chassisopt").joinpath("data/engine_acoustic_transfer.csv").read_text(encoding="utf-8")
        source = "data/engine_acoustic_transfer.csv"
    else:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"acoustic transfer file {path}: no such file") from None
        source = str(path)
    rows = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if len(rows) < 3:
        raise ConfigError(f"acoustic transfer file {source}: needs a header and at least two frequencies")
    header = [h.strip() for h in rows[0].split(",")]
    if header[0] != "frequency_hz":
        raise ConfigError(f"acoustic transfer file {source}: first column must be 'frequency_hz', got {header[0]!r}")
    try:
        table = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    except ValueError as exc:
        raise ConfigError(f"acoustic transfer file {source}: not a table of numbers ({exc})") from None
    if table.shape[1] != len(header):
        raise ConfigError(f"acoustic transfer file {source}: {len(header)} columns in the header, "
                          f"{table.shape[1]} in the rows")
    freq = table[:, 0]
    if not np.all(np.diff(freq) > 0):
        raise ConfigError(f"acoustic transfer file {source}: frequency_hz must increase")
    if not np.isfinite(table).all():
        raise ConfigError(f"acoustic transfer file {source}: every value must be finite")
    columns = dict(zip(header[1:], table[:, 1:].T))
    magnitudes = {k: v for k, v in columns.items() if not k.endswith("_phase_deg")}
    phases = {k[: -len("_phase_deg")]: v for k, v in columns.items() if k.endswith("_phase_deg")}
    for k, v in magnitudes.items():
        if (v < 0).any():
            raise ConfigError(f"acoustic transfer file {source}: {k} has a negative magnitude")
    coherent = bool(phases)
    if coherent and set(phases) != set(magnitudes):
        missing = sorted(set(magnitudes) - set(phases))
        raise ConfigError(f"acoustic transfer file {source}: phases given for some paths only; "
                          f"missing {', '.join(p + '_phase_deg' for p in missing)}")
    values = {k: v * (np.exp(1j * np.deg2rad(phases[k])) if coherent else 1.0 + 0j) for k, v in magnitudes.items()}
    return AcousticTransfer(freq, values, coherent, source)


@dataclass(frozen=True)
class RunUpResponse:
    """Run-up response of a batch of designs.

    Attributes
    ----------
    rpm : ndarray of shape (n_speeds,)
    frequency : ndarray of shape (n_speeds,), Hz
        2nd order, ``rpm / 30``.
    spl : ndarray of shape (n_designs, n_speeds), dB re 20 µPa
    mount_force : ndarray of shape (n_designs, n_speeds, n_mounts, 3), complex, N
        Force each mount passes to the body, vehicle axes.
    """

    rpm: np.ndarray
    frequency: np.ndarray
    spl: np.ndarray
    mount_force: np.ndarray


def run_up_response(layout: Layout, powertrain: Powertrain, k_local: np.ndarray, rpm: np.ndarray,
                    transfer: AcousticTransfer, *, dynamic_factor: float, loss_factor: float,
                    gas: bool = True) -> RunUpResponse:
    """2nd-order structure-borne SPL at the driver's ear over a run-up.

    Parameters
    ----------
    layout : Layout
    powertrain : Powertrain
    k_local : ndarray of shape (n_designs, n_mounts, 3), N/m
        Static local stiffness.
    rpm : ndarray of shape (n_speeds,)
    transfer : AcousticTransfer
    dynamic_factor : float, keyword-only
        κ_d2 = K_din2 / K_stat.
    loss_factor : float, keyword-only
        η.
    gas : bool, keyword-only
        Include the gas torque.

    Returns
    -------
    RunUpResponse
    """
    rpm = np.asarray(rpm, dtype=float)
    freq = rpm / 30.0
    Omega = 2 * np.pi * freq
    factor = dynamic_stiffness_factor(dynamic_factor, loss_factor)
    k_dyn = factor * k_local
    K = stiffness_matrix(layout, np.asarray(k_local, dtype=float))
    M = powertrain.mass_matrix
    force, torque = second_order_excitation(powertrain, rpm, gas=gas)
    e_cyl = np.asarray(powertrain.cylinder_axis)
    arm = np.cross(powertrain.crank_centre, e_cyl)
    f_hat = (force[:, None] * np.concatenate([e_cyl, arm])[None, :]
             + torque[:, None] * np.concatenate([np.zeros(3), powertrain.crank_axis])[None, :])
    # K* = κ_d2 (1 + jη) K_stat for every mount, so the undamped modes of (K_stat, M) diagonalise
    # K* - Ω² M exactly: q̂ = Φ diag(1 / (κ_d2 (1 + jη) λ_k - Ω²)) Φ^T f̂, one eigh per design
    L_inv = np.linalg.inv(np.linalg.cholesky(M))
    lam, Yv = np.linalg.eigh(L_inv @ K @ L_inv.T)
    phi = L_inv.T @ Yv  # mass-normalised, (n, 6, 6)
    g = np.einsum("nik,fi->nfk", phi, f_hat)
    g = g / (factor * lam[:, None, :] - (Omega ** 2)[None, :, None])
    q = np.einsum("nik,nfk->nfi", phi, g)
    T = mount_transforms(layout)
    d = np.einsum("mij,nfj->nfmi", T, q)
    Kv = mount_stiffness_vehicle(layout, k_dyn)
    F = np.einsum("nmij,nfmj->nfmi", Kv, d)
    contrib = F * transfer.at(freq, layout)[None]
    if transfer.coherent:
        p2 = np.abs(contrib.sum(axis=(2, 3))) ** 2
    else:
        p2 = (np.abs(contrib) ** 2).sum(axis=(2, 3))
    spl = 10 * np.log10(np.maximum(p2, 1e-300) / REFERENCE_PRESSURE ** 2)
    return RunUpResponse(rpm, freq, spl, F)
