"""Indexes of the ride events (seed Tab. 7) and the interior-noise synthesis.

Signals are sampled at ``fs`` (1 kHz by default) while the batch integrates:

- seat accelerations at the driver's H-point, body-fixed (docs/physics.md §2.4)::

      a_x = ẍ_b + θ̈ z_S - ψ̈ y_S + g θ      (a tilted accelerometer sees g θ)
      a_z = z̈_b + φ̈ y_S - θ̈ x_S            (x_S, y_S, z_S from the body CG)

  low-passed at 30 Hz (Butterworth, zero phase) before taking peak-to-peak;
- body pitch and roll accelerations, same filter, peak-to-peak and RMS;
- the dynamic vertical tyre force ``F_z - F_z,static`` of each wheel: RMS over
  the event window, the largest of the four wheels reported;
- the interior-noise index by transfer-path synthesis ``p = Σ_j NTF_j * F_j`` of
  the 22 body attachment forces (:data:`~.assembly.NOISE_PATHS`), RMS, divided by the
  set's reference level (its largest flat level, Pa/N): a weighted attachment force in N
  (:func:`noise_force_index`), not a sound pressure. The rigid-body model judges the
  attachment forces up to about 30 Hz (its fore-aft modes, 27-31 Hz, are the highest it
  resolves; it has no body flexibility and no tyre-belt modes), so the index ranks designs
  by their force input below that band and predicts no dB; the anti-roll bars' body reactions
  are not a noise path;
- rough road: ISO 2631-1 discomfort ``(a_wx² + a_wz²)^½`` (Wd on x, Wk on z),
  filtered chunk by chunk while integrating, so 30 s of 1000 designs need no
  stored history.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from scipy import signal

from ...errors import ConfigError
from ..comfort import weighting_sos
from ..sparse import SparseProduct
from .assembly import BUSHING, NOISE_PATHS, TYRE_X

__all__ = ["NoiseTransferFunctions", "load_noise_transfer_functions", "sound_pressure", "noise_force_index",
           "lowpass_sos", "EventRecorder"]


@dataclass(frozen=True)
class NoiseTransferFunctions:
    """Noise transfer functions of the 22 paths, Pa/N.

    Each path: a flat ``level`` (Pa/N) times ``1 + Σ_k gain_k H_k(f)`` with the
    resonance ``H_k = 2jζr / (1 - r² + 2jζr)``, ``r = f / f_k`` (1 at ``f_k``),
    times an optional Butterworth high-pass shared by all paths.

    Attributes
    ----------
    levels : ndarray of shape (22,), Pa/N
    modes : tuple of 22 tuples of (frequency Hz, damping ratio -, gain -)
    source : str
        Where the data came from (file path or ``"packaged"``).
    """

    levels: np.ndarray
    modes: tuple
    source: str
    highpass_frequency: float = 0.0
    highpass_order: int = 0

    def response(self, frequency: np.ndarray) -> np.ndarray:
        """Complex NTF of every path at *frequency* (Hz): shape (22, n_f), Pa/N."""
        f = np.asarray(frequency, dtype=float)
        out = np.empty((len(self.levels), f.size), dtype=complex)
        for j, (level, modes) in enumerate(zip(self.levels, self.modes)):
            h = np.ones(f.size, dtype=complex)
            for f_k, zeta, gain in modes:
                r = f / f_k
                h += gain * (2j * zeta * r) / (1.0 - r * r + 2j * zeta * r)
            out[j] = level * h
        if self.highpass_order > 0:
            b, a = signal.butter(self.highpass_order, 2 * np.pi * self.highpass_frequency, "highpass", analog=True)
            out *= signal.freqs(b, a, 2 * np.pi * f)[1][None, :]
        return out

    @property
    def reference_level(self) -> float:
        """The largest flat level of the paths, Pa/N: the divisor of :func:`noise_force_index`."""
        return float(np.max(self.levels))

    def digest(self) -> dict:
        return {"levels": [float(v) for v in self.levels], "modes": [list(map(list, m)) for m in self.modes],
                "highpass": [self.highpass_frequency, self.highpass_order]}


def load_noise_transfer_functions(path: str | Path | None = None) -> NoiseTransferFunctions:
    """Read the noise transfer functions from a JSON file (default: the packaged reference data).

    The file holds ``{"paths": {name: {"level": Pa/N, "modes": [{"frequency": Hz,
    "damping": -, "gain": -}, ...]}}}`` with one entry per name of
    :data:`~.assembly.NOISE_PATHS`, and optionally ``"highpass": {"frequency": Hz,
    "order": int}`` applied to every path.

    Raises
    ------
    chassisopt.errors.ConfigError
        For a missing file, bad JSON, a missing or unknown path or a bad value.
    """
    if path:
        where = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"{where}: no such noise transfer function file") from None
    else:
        where = "packaged full_car_ntf.json"
        text = resources.files("chassisopt").joinpath("data/full_car_ntf.json").read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where}: not valid JSON ({exc})") from None
    paths = data.get("paths") if isinstance(data, dict) else None
    if not isinstance(paths, dict):
        raise ConfigError(f"{where}: expected an object with a 'paths' table")
    unknown = sorted(set(paths) - set(NOISE_PATHS))
    missing = [p for p in NOISE_PATHS if p not in paths]
    if unknown or missing:
        raise ConfigError(f"{where}: paths must be exactly {', '.join(NOISE_PATHS)}; "
                          f"unknown {unknown}, missing {missing}")
    levels, modes = [], []
    for name in NOISE_PATHS:
        entry = paths[name]
        level = entry.get("level") if isinstance(entry, dict) else None
        if not isinstance(level, (int, float)) or not np.isfinite(level) or level < 0:
            raise ConfigError(f"{where}: paths.{name}.level must be a number >= 0 Pa/N, got {level!r}")
        these = []
        for k, m in enumerate(entry.get("modes", [])):
            try:
                f_k, zeta, gain = float(m["frequency"]), float(m["damping"]), float(m["gain"])
            except (KeyError, TypeError, ValueError):
                raise ConfigError(f"{where}: paths.{name}.modes[{k}] needs numbers frequency, damping, gain, "
                                  f"got {m!r}") from None
            if not (f_k > 0 and zeta > 0 and gain >= 0):
                raise ConfigError(f"{where}: paths.{name}.modes[{k}]: frequency and damping must be > 0 and "
                                  f"gain >= 0, got {m!r}")
            these.append((f_k, zeta, gain))
        levels.append(float(level))
        modes.append(tuple(these))
    hp = data.get("highpass", {"frequency": 0.0, "order": 0})
    try:
        hp_f, hp_order = float(hp["frequency"]), int(hp["order"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"{where}: highpass must be {{\"frequency\": Hz, \"order\": int}}, got {hp!r}") from None
    if hp_order < 0 or (hp_order > 0 and not hp_f > 0):
        raise ConfigError(f"{where}: highpass needs order >= 0 and a frequency > 0 Hz, got {hp!r}")
    return NoiseTransferFunctions(np.array(levels), tuple(modes), str(path) if path else "packaged", hp_f, hp_order)


def sound_pressure(forces: np.ndarray, fs: float, ntf: NoiseTransferFunctions, *, taper: float = 0.1,
                   block: int = 64) -> np.ndarray:
    """RMS interior sound pressure from body attachment force histories.

    Each force is taken relative to its first sample (the static load), Tukey-tapered
    at the end (``taper`` share; the start is at rest anyway), zero-padded to
    twice its length so the convolution does not wrap, multiplied by its NTF in
    the frequency domain and summed over paths; the RMS is over the event window.

    Parameters
    ----------
    forces : ndarray of shape (n_designs, 22, n_samples), N
    fs : float, Hz
    ntf : NoiseTransferFunctions
    taper : float, -
    block : int
        Designs transformed at a time (bounds the complex temporaries).

    Returns
    -------
    ndarray of shape (n_designs,), Pa
    """
    n, n_paths, n_t = forces.shape
    n_fft = 1 << int(np.ceil(np.log2(2 * n_t)))
    freq = np.fft.rfftfreq(n_fft, 1.0 / fs)
    H = ntf.response(freq)  # (22, n_f)
    window = signal.windows.tukey(n_t, alpha=2 * taper)
    window[: n_t // 2] = 1.0  # taper the end only
    out = np.empty(n)
    for i in range(0, n, block):
        f = np.asarray(forces[i:i + block], dtype=float)
        f = (f - f[:, :, :1]) * window
        spectrum = np.einsum("dpf,pf->df", np.fft.rfft(f, n=n_fft, axis=-1), H)
        p = np.fft.irfft(spectrum, n=n_fft, axis=-1)[:, :n_t]
        out[i:i + block] = np.sqrt(np.mean(p * p, axis=-1))
    return out


def noise_force_index(forces: np.ndarray, fs: float, ntf: NoiseTransferFunctions, *, taper: float = 0.1
                      ) -> np.ndarray:
    """Interior-noise index in N: :func:`sound_pressure` over ``ntf.reference_level``.

    The RMS of ``Σ_j (NTF_j / NTF_ref) F_j``: an attachment force weighted by each path's
    transfer function relative to the most sensitive path's flat level. It keeps the
    ranking of the synthesised pressure and makes no claim to be one: the NTFs are
    estimates and the rigid-body forces are meaningful up to about 30 Hz only.

    The parameters are those of :func:`sound_pressure`; the result has shape (n_designs,), in N.
    """
    return sound_pressure(forces, fs, ntf, taper=taper) / ntf.reference_level


def lowpass_sos(cutoff: float, fs: float, order: int) -> np.ndarray:
    """Butterworth low-pass as second-order sections (applied forward and backward: zero phase)."""
    return signal.butter(order, cutoff, fs=fs, output="sos")


class EventRecorder:
    """Collects the signals of one event at the record times and reduces them to indexes.

    Called as the integrator's ``outputs(t, y, dy)`` (with the right-hand side's
    last-call attributes), or by a reference integration sample by sample, so both
    give their indexes through the same code.

    Parameters
    ----------
    n : int
        Designs.
    n_records : int
        Record times of the event.
    fs : float, Hz
        Sampling rate of the records.
    seat : ndarray of shape (3,), m
        Seat point relative to the body CG.
    gravity : float, m/s²
    static_wheel_load : ndarray of shape (n_designs, 4), N
    rough : bool
        Rough road: Wd/Wk filtered on the fly after ``discard``; otherwise histories kept.
    noise : bool
        Keep the 22 body attachment forces (cleats).
    noise_paths : ndarray of shape (38, 22)
        Attachment forces as combinations of the element forces.
    discard : float, s
        Start left out of the RMS values (rough road).
    peaks : bool
        Keep the peak longitudinal wheel-centre force and the peak resultant force of the
        lower-control-arm bushings (braking events).
    chunk : int
        Samples filtered at a time on the rough road.

    Calls take ``(t, y, dy, rhs)``: the state, its derivative and the right-hand
    side whose last call was at that state (its element and tyre forces are read).
    """

    def __init__(self, n: int, n_records: int, fs: float, seat: np.ndarray, gravity: float,
                 static_wheel_load: np.ndarray, *, rough: bool, noise: bool, noise_paths: np.ndarray,
                 discard: float = 0.0, peaks: bool = False, chunk: int = 1000) -> None:
        self.n, self.fs, self.g = n, fs, gravity
        self.x_s, self.y_s, self.z_s = (float(v) for v in seat)
        self.f_static = static_wheel_load
        self.rough = rough
        self.k = 0
        self.dt = 1.0 / fs
        self.discard_records = int(round(discard * fs))
        self.sumsq = np.zeros((n, 4))
        self.count = 0
        self.airborne = np.zeros((n, 4))
        self.longest_airborne = np.zeros((n, 4))
        self.noise_paths = noise_paths
        self.noise_paths_T = SparseProduct(noise_paths.T)  # batch-width-independent sums (see FullCarRHS)
        if rough:
            self.chunk = chunk
            self.buf = np.empty((2, n, chunk))
            self.fill = 0
            self.sos = (weighting_sos("Wd", fs), weighting_sos("Wk", fs))
            self.zi = [np.zeros((s.shape[0], n, 2)) for s in self.sos]
            self.weighted_sumsq = np.zeros((2, n))
            self.weighted_count = 0
            self.chunk_start = 0
        else:
            self.history = np.empty((4, n, n_records))  # a_x, a_z, pitch acc, roll acc
        self.forces = np.empty((n, noise_paths.shape[1], n_records), dtype=np.float32) if noise else None
        self.peaks = peaks
        self.peak_long_force = np.zeros(n)
        self.peak_lca_force = np.zeros(n)
        self.peak_subframe_force = np.zeros(n)

    def __call__(self, t: float, y: np.ndarray, dy: np.ndarray, rhs) -> None:
        acc = dy[:, 24:46]
        a_x = acc[:, 0] + acc[:, 4] * self.z_s - acc[:, 5] * self.y_s + self.g * y[:, 4]
        a_z = acc[:, 2] + acc[:, 3] * self.y_s - acc[:, 4] * self.x_s
        k = self.k
        if self.rough:
            self.buf[0, :, self.fill] = a_x
            self.buf[1, :, self.fill] = a_z
            self.fill += 1
            if self.fill == self.chunk:
                self._flush()
        else:
            h = self.history
            h[0, :, k], h[1, :, k], h[2, :, k], h[3, :, k] = a_x, a_z, acc[:, 4], acc[:, 3]
        if self.forces is not None:
            self.forces[:, :, k] = (self.noise_paths_T @ rhs.element_force).T
        if k >= self.discard_records:
            df = rhs.vertical_tyre_force.T - self.f_static
            self.sumsq += df * df
            self.count += 1
        if self.peaks:
            f = rhs.element_force
            np.maximum(self.peak_long_force, np.abs(f[TYRE_X]).max(axis=0), out=self.peak_long_force)
            b = f[BUSHING]
            # the LCA bushings, x and y rows of the front and rear bushing, left then right
            lca = np.hypot(b[[0, 2, 8, 10]], b[[1, 3, 9, 11]])
            np.maximum(self.peak_lca_force, lca.max(axis=0), out=self.peak_lca_force)
            # the rear-subframe mounts, x and z rows of the front and rear mount, left then right
            mount = np.hypot(b[[4, 6, 12, 14]], b[[5, 7, 13, 15]])
            np.maximum(self.peak_subframe_force, mount.max(axis=0), out=self.peak_subframe_force)
        off = rhs.normal_tyre_force.T <= 0.0
        self.airborne = np.where(off, self.airborne + self.dt, 0.0)
        np.maximum(self.longest_airborne, self.airborne, out=self.longest_airborne)
        self.k += 1

    def _flush(self) -> None:
        if self.fill == 0:
            return
        block = np.nan_to_num(self.buf[:, :, :self.fill])
        skip = max(0, self.discard_records - self.chunk_start)
        for a in range(2):
            out, self.zi[a] = signal.sosfilt(self.sos[a], block[a], axis=-1, zi=self.zi[a])
            kept = out[:, skip:]
            self.weighted_sumsq[a] += np.sum(kept * kept, axis=-1)
        self.weighted_count += max(0, self.fill - skip)
        self.chunk_start += self.fill
        self.fill = 0

    # -- reductions ---------------------------------------------------------------------
    def wheel_force_rms_max(self) -> np.ndarray:
        """Largest RMS dynamic vertical tyre force over the four wheels, N, shape (n,)."""
        return np.sqrt(self.sumsq / max(self.count, 1)).max(axis=1)

    def discomfort(self) -> np.ndarray:
        """ISO 2631-1 discomfort (a_wx² + a_wz²)^½, m/s², shape (n,)."""
        self._flush()
        rms = np.sqrt(self.weighted_sumsq / max(self.weighted_count, 1))
        return np.hypot(rms[0], rms[1])

    def filtered(self, cutoff: float, order: int) -> np.ndarray:
        """The four obstacle histories low-passed, zero phase: shape (4, n, n_records)."""
        sos = lowpass_sos(cutoff, self.fs, order)
        return signal.sosfiltfilt(sos, np.nan_to_num(self.history[:, :, :self.k]), axis=-1)
