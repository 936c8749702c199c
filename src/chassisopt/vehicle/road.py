"""Road inputs on a longitudinal grid: discrete obstacles and ISO 8608 random profiles.

Positions ``x`` are distances along the track in m, profile heights in m (z up).
Discrete obstacles are sharp-edged and defined on the half-open interval
``start <= x < start + length``. Random roads follow ISO 8608 with waviness
``w = 2`` (docs/physics.md §1.5)::

    Gd(n) = Gd(n0) (n / n0)^-2,    n0 = 0.1 cycles/m         (one-sided, m³)

synthesised as a sum of sinusoids on the frequencies ``n_k = k / L`` of one
period ``L``, with a left/right coherence ``γ(n)`` (isotropic by default).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import k1e

from ..errors import ConfigError, suggest
from .laws import FloatArray

__all__ = [
    "Obstacle",
    "cleat",
    "pothole",
    "RoadClass",
    "ISO8608_CLASSES",
    "ISO8608_REFERENCE_FREQUENCY",
    "iso8608_psd",
    "iso8608_band_variance",
    "isotropic_coherence",
    "iso8608_profile",
    "RoadEvent",
    "SEED_EVENT_SPEEDS",
    "event_conditions",
    "cleat_event",
    "pothole_event",
    "rough_road_event",
]

#: Reference spatial frequency ``n0`` of ISO 8608, cycles/m.
ISO8608_REFERENCE_FREQUENCY = 0.1


# --------------------------------------------------------------------------- obstacles


@dataclass(frozen=True)
class Obstacle:
    """A sharp-edged rectangular obstacle on the road.

    Parameters
    ----------
    start : float, m
        Position of the leading edge along the track.
    length : float, m
        Length along the track (> 0).
    height : float, m
        Height of the obstacle top (> 0: cleat) or bottom (< 0: pothole) above
        the surrounding road.
    """

    start: float
    length: float
    height: float

    def __post_init__(self) -> None:
        for name in ("start", "length", "height"):
            value = getattr(self, name)
            numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
            if not numeric or not math.isfinite(value):
                raise ConfigError(f"Obstacle: {name} must be a finite number in m, got {value!r}")
        if self.length <= 0:
            raise ConfigError(f"Obstacle: length must be > 0 m, got {self.length!r}")

    def profile(self, x: ArrayLike) -> FloatArray:
        """Road height of the obstacle on the grid ``x``.

        Parameters
        ----------
        x : array_like of shape (n_x,), m
            Positions along the track.

        Returns
        -------
        ndarray of shape (n_x,), m
            ``height`` on ``start <= x < start + length``, 0 elsewhere.
        """
        return _step(x, self.start, self.length, self.height)


def _step(x: ArrayLike, start: ArrayLike, length: ArrayLike, height: ArrayLike) -> FloatArray:
    x = np.asarray(x, dtype=float)
    start = np.asarray(start, dtype=float)
    length = np.asarray(length, dtype=float)
    inside = (x >= start) & (x < start + length)
    return np.asarray(np.where(inside, height, 0.0), dtype=float)


def _check_positive(where: str, name: str, value: ArrayLike, unit: str, allow_zero: bool = False) -> None:
    arr = np.asarray(value, dtype=float)
    ok = np.isfinite(arr) & ((arr >= 0) if allow_zero else (arr > 0))
    if not np.all(ok):
        bad = float(np.broadcast_to(arr, ok.shape)[~ok].ravel()[0])
        raise ConfigError(f"{where}: {name} must be {'>=' if allow_zero else '>'} 0 {unit}, got {bad!r}")


def cleat(x: ArrayLike, *, start: ArrayLike, length: ArrayLike = 0.100, height: ArrayLike = 0.025) -> FloatArray:
    """Rectangular cleat (the seed paper's 100 × 25 mm bar by default).

    Parameters
    ----------
    x : array_like of shape (n_x,), m
        Positions along the track; ``start``, ``length`` and ``height`` broadcast
        against it (pass ``(n_designs, 1)`` arrays for one cleat per design).
    start : array_like, m
        Leading edge position.
    length : array_like, m, optional
        Length along the track (> 0), default 0.100 m.
    height : array_like, m, optional
        Height (>= 0), default 0.025 m.

    Returns
    -------
    ndarray of the broadcast shape, m
        ``height`` on ``start <= x < start + length``, 0 elsewhere.
    """
    _check_positive("cleat", "length", length, "m")
    _check_positive("cleat", "height", height, "m", allow_zero=True)
    return _step(x, start, length, height)


def pothole(x: ArrayLike, *, start: ArrayLike, length: ArrayLike = 0.5, depth: ArrayLike = 0.06) -> FloatArray:
    """Sharp-edged rectangular pothole.

    Parameters
    ----------
    x : array_like of shape (n_x,), m
        Positions along the track; the other arguments broadcast against it.
    start : array_like, m
        Leading edge position.
    length : array_like, m, optional
        Length along the track (> 0), default 0.5 m.
    depth : array_like, m, optional
        Depth (>= 0, given positive), default 0.06 m.

    Returns
    -------
    ndarray of the broadcast shape, m
        ``-depth`` on ``start <= x < start + length``, 0 elsewhere.
    """
    _check_positive("pothole", "length", length, "m")
    _check_positive("pothole", "depth", depth, "m", allow_zero=True)
    return _step(x, start, length, -np.asarray(depth, dtype=float))


# --------------------------------------------------------------------------- ISO 8608 classes


@dataclass(frozen=True)
class RoadClass:
    """One ISO 8608 roughness class, values of ``Gd(n0)`` at ``n0 = 0.1`` cycles/m.

    Attributes
    ----------
    name : str
        "A" (very good) … "H" (very poor).
    mean : float, m³
        Geometric mean of the class, the value a class letter stands for.
    lower, upper : float, m³
        Class limits (``0`` and ``inf`` for the open ends).
    """

    name: str
    mean: float
    lower: float
    upper: float


def _make_classes() -> MappingProxyType[str, RoadClass]:
    classes = {}
    for k, name in enumerate("ABCDEFGH"):
        # Means 16e-6 * 4^k m³; the limits are the means x/÷ 2 (ISO 8608 Table, docs/physics.md §1.5 [S]).
        mean = 16e-6 * 4.0**k
        lower = 0.0 if name == "A" else mean / 2
        upper = math.inf if name == "H" else mean * 2
        classes[name] = RoadClass(name, mean, lower, upper)
    return MappingProxyType(classes)


#: ISO 8608 class table, keyed by letter.
ISO8608_CLASSES = _make_classes()


def _class_value(where: str, road_class: str | float) -> float:
    """Gd(n0) in m³ from a class letter (case-insensitive) or a positive number."""
    if isinstance(road_class, str):
        key = road_class.strip().upper()
        if key in ISO8608_CLASSES:
            return ISO8608_CLASSES[key].mean
        raise ConfigError(
            f"{where}: road_class must be one of {', '.join(ISO8608_CLASSES)} (case-insensitive) "
            f"or Gd(n0) in m³, got {road_class!r}" + suggest(key, ISO8608_CLASSES)
        )
    if not isinstance(road_class, bool) and isinstance(road_class, (int, float, np.integer, np.floating)):
        value = float(road_class)
        if math.isfinite(value) and value > 0:
            return value
    raise ConfigError(
        f"{where}: road_class must be one of {', '.join(ISO8608_CLASSES)} (case-insensitive) "
        f"or a positive Gd(n0) in m³ (e.g. 256e-6 for class C), got {road_class!r}"
    )


def iso8608_psd(n: ArrayLike, road_class: str | float) -> FloatArray:
    """One-sided displacement PSD ``Gd(n) = Gd(n0) (n/n0)^-2`` of ISO 8608.

    Parameters
    ----------
    n : array_like of any shape, cycles/m
        Spatial frequencies (> 0).
    road_class : str or float
        Class letter "A".."H" (case-insensitive; the class geometric mean) or
        ``Gd(n0)`` itself in m³.

    Returns
    -------
    ndarray, same shape as ``n``, m³ (= m² per cycle/m)
        Divide by 2π for the PSD per rad/m.
    """
    where = "iso8608_psd"
    gd0 = _class_value(where, road_class)
    n = np.asarray(n, dtype=float)
    _check_positive(where, "n", n, "cycles/m")
    n0 = ISO8608_REFERENCE_FREQUENCY
    return np.asarray(gd0 * (n / n0) ** -2.0, dtype=float)


def _band_variance(gd0: float | FloatArray, n1: FloatArray | float, n2: FloatArray | float) -> FloatArray:
    n0 = ISO8608_REFERENCE_FREQUENCY
    return np.asarray(gd0 * n0**2 * (1.0 / np.asarray(n1) - 1.0 / np.asarray(n2)), dtype=float)


def iso8608_band_variance(road_class: str | float, n_min: ArrayLike, n_max: ArrayLike) -> FloatArray:
    """Profile variance in a band, closed form for ``w = 2``.

    ``σ_z² = ∫ Gd dn = Gd(n0) n0² (1/n_min - 1/n_max)`` (docs/physics.md §1.5).

    Parameters
    ----------
    road_class : str or float
        Class letter "A".."H" or ``Gd(n0)`` in m³.
    n_min, n_max : array_like, cycles/m
        Band limits, ``0 < n_min < n_max``; broadcast.

    Returns
    -------
    ndarray, m²
        Class C over 0.011–2.83 cycles/m gives (15.23 mm)².
    """
    where = "iso8608_band_variance"
    gd0 = _class_value(where, road_class)
    n1 = np.asarray(n_min, dtype=float)
    n2 = np.asarray(n_max, dtype=float)
    _check_positive(where, "n_min", n1, "cycles/m")
    ok = np.isfinite(n2) & (n2 > n1)
    if not np.all(ok):
        bad = float(np.broadcast_to(n2, ok.shape)[~ok].ravel()[0])
        raise ConfigError(f"{where}: n_max must be finite and > n_min ({n_min!r} cycles/m), got {bad!r}")
    return _band_variance(gd0, n1, n2)


def isotropic_coherence(n: ArrayLike, track_width: ArrayLike) -> FloatArray:
    """Left/right coherence of an isotropic ``w = 2`` surface, ``γ = (2πnB) K1(2πnB)``.

    Cross-spectrum over auto-spectrum of two parallel tracks a distance ``B``
    apart (docs/physics.md §1.5 [C]); ``γ(0) = 1``. With ``B = 1.5 m``: 0.959 at
    0.02 cycles/m, 0.626 at 0.1, 0.026 at 0.5. Measured roads are usually more
    coherent than this, so :func:`iso8608_profile` takes the function as a parameter.

    Parameters
    ----------
    n : array_like, cycles/m
        Spatial frequencies (>= 0).
    track_width : array_like, m
        Distance ``B`` between the wheel tracks (>= 0).

    Returns
    -------
    ndarray of the broadcast shape, -
        In [0, 1].
    """
    where = "isotropic_coherence"
    n = np.asarray(n, dtype=float)
    b = np.asarray(track_width, dtype=float)
    _check_positive(where, "n", n, "cycles/m", allow_zero=True)
    _check_positive(where, "track_width", b, "m", allow_zero=True)
    z = 2.0 * np.pi * n * b
    safe = np.where(z > 0, z, 1.0)
    # k1e(z) = K1(z) e^z avoids the 0 * inf of K1 underflow far out; z K1(z) -> 1 as z -> 0.
    return np.asarray(np.where(z > 0, safe * k1e(safe) * np.exp(-safe), 1.0), dtype=float)


# --------------------------------------------------------------------------- synthesis

# Largest (chunk x n_freq) complex block of the direct sum (16 MB), and the
# number of phasor products before an exact exp resets the rounding drift.
_DIRECT_SUM_ELEMENTS = 1_000_000
_PHASOR_BLOCK = 256


def iso8608_profile(
    x: ArrayLike,
    road_class: str | float,
    *,
    track_width: float,
    rng: None | int | np.random.Generator = None,
    n_min: float = 0.011,
    n_max: float = 2.83,
    coherence: Callable[[FloatArray, float], ArrayLike] = isotropic_coherence,
    period: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Left and right ISO 8608 random track profiles by a sum of sinusoids.

    ::

        z_L(x) = Σ_k A_k cos(2π n_k x + φ_k)
        z_R(x) = Σ_k A_k [γ_k cos(2π n_k x + φ_k) + √(1 - γ_k²) cos(2π n_k x + ψ_k)]

    with ``n_k = k / L`` (``L`` the period), ``φ_k`` and ``ψ_k`` independent and
    uniform on [0, 2π), ``γ_k = coherence(n_k, track_width)`` (docs/physics.md §1.5, after
    Loprencipe & Zoccali 2017). The amplitudes are ``A_k = √(2 Ḡ_k Δn)``,
    ``Δn = 1/L``, where ``Ḡ_k`` is the mean of ``Gd`` over the frequency bin
    ``[n_k - Δn/2, n_k + Δn/2]`` clipped to ``[n_min, n_max]``. In the interior this
    equals the usual ``Gd(n_k)`` to ``O((Δn/n_k)²)``; it makes the variance over
    one period exactly the band variance ``σ_z²`` of
    :func:`iso8608_band_variance` (with ``Gd(n_k) Δn`` the bins next to ``n_min``
    would overshoot it by about ``Δn / (2 n_min)``, 5 % for 1 km).

    Parameters
    ----------
    x : array_like of shape (n_x,), m
        Increasing positions along the track. A uniform grid uses an FFT
        (500 m at 1 cm in milliseconds); any other grid a chunked direct sum.
    road_class : str or float
        Class letter "A".."H" (case-insensitive; the class geometric mean) or
        ``Gd(n0)`` in m³.
    track_width : float, m
        Distance ``B`` between the left and right wheel tracks (>= 0).
    rng : None, int or numpy.random.Generator, optional
        Source of the random phases (:func:`numpy.random.default_rng`); the same
        seed gives the same road.
    n_min, n_max : float, cycles/m, optional
        Band of the synthesised spectrum. Defaults 0.011 and 2.83 cycles/m:
        ``n_max = 2.83`` covers 0–30 Hz at up to 38 km/h and 0–47 Hz at 60 km/h
        with margin over the 1.8 cycles/m minimum of docs/physics.md §2.3; below ``n_min`` (waves
        over 90 m) a car responds quasi-statically. Frequencies below ``1/L``
        cannot be represented: the lowest bin is ``k = 1``. Keep ``n_max`` below the
        grid's Nyquist frequency ``1/(2 dx)`` or the samples alias.
    coherence : callable, optional
        ``coherence(n, track_width) -> γ`` in [0, 1] for an array ``n`` in
        cycles/m; default :func:`isotropic_coherence`. ``lambda n, b: 1.0``
        gives identical tracks, ``0.0`` independent ones.
    period : float, m, optional
        Period ``L``; default the grid span plus one mean spacing, so a uniform
        grid holds exactly one period (and its variance is exactly ``σ_z²``).

    Returns
    -------
    z_left, z_right : ndarray of shape (n_x,), m
        Profile heights of the two tracks, zero mean.

    Raises
    ------
    chassisopt.errors.ConfigError
        (a ``ValueError``) for a bad class, band, grid or coherence.
    """
    where = "iso8608_profile"
    gd0 = _class_value(where, road_class)
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)):
        raise ConfigError(f"{where}: x must be a finite 1-D grid of at least 2 positions in m, got shape {x.shape}")
    steps = np.diff(x)
    if not np.all(steps > 0):
        raise ConfigError(f"{where}: x must be strictly increasing, got a step of {float(steps.min())!r} m")
    _check_positive(where, "track_width", track_width, "m", allow_zero=True)
    _check_positive(where, "n_min", n_min, "cycles/m")
    if not (math.isfinite(n_max) and n_max > n_min):
        raise ConfigError(f"{where}: n_max must be finite and > n_min ({n_min!r} cycles/m), got {n_max!r}")
    span = float(x[-1] - x[0])
    length = span * x.size / (x.size - 1) if period is None else float(period)
    if not (math.isfinite(length) and length > 0):
        raise ConfigError(f"{where}: period must be > 0 m, got {period!r}")

    dn = 1.0 / length
    k = np.arange(max(1, round(n_min * length)), math.floor(n_max * length + 0.5) + 1)
    if k.size == 0:
        raise ConfigError(
            f"{where}: the band {n_min!r}–{n_max!r} cycles/m holds no frequency k/L for L = {length:g} m; "
            "lengthen the profile or widen the band"
        )
    n = k * dn
    # Bin integral of Gd (closed form for w = 2), clipped to the band.
    lo = np.clip(n - dn / 2, n_min, n_max)
    hi = np.clip(n + dn / 2, n_min, n_max)
    amplitude = np.sqrt(2.0 * _band_variance(gd0, lo, hi))

    gamma = np.broadcast_to(np.asarray(coherence(n, track_width), dtype=float), n.shape)
    if not np.all(np.isfinite(gamma) & (gamma >= 0) & (gamma <= 1)):
        bad = float(gamma[~(np.isfinite(gamma) & (gamma >= 0) & (gamma <= 1))][0])
        raise ConfigError(f"{where}: coherence(n, track_width) must return values in [0, 1], got {bad!r}")

    generator = np.random.default_rng(rng)
    phi = generator.uniform(0.0, 2.0 * np.pi, n.size)
    psi = generator.uniform(0.0, 2.0 * np.pi, n.size)
    # Complex amplitudes: z = Re Σ c_k exp(i 2π n_k x); right = γ·left + √(1-γ²)·independent.
    c_left = amplitude * np.exp(1j * phi)
    c_right = amplitude * (gamma * np.exp(1j * phi) + np.sqrt(1.0 - gamma**2) * np.exp(1j * psi))
    coefficients = np.stack([c_left, c_right], axis=-1)  # (n_freq, 2)

    samples_per_period = length / float(np.mean(steps))
    uniform = np.allclose(steps, steps[0], rtol=1e-9, atol=0.0)
    m = round(samples_per_period)
    if uniform and abs(samples_per_period - m) < 1e-6 * max(1.0, samples_per_period) and m >= x.size:
        z = _sum_fft(x[0], x.size, m, k, coefficients, dn)
    else:
        z = _sum_direct(x, k, coefficients, dn)
    return z[:, 0].copy(), z[:, 1].copy()


def _sum_fft(x0: float, n_x: int, m: int, k: NDArray[np.int64], c: NDArray[np.complex128], dn: float) -> FloatArray:
    """Σ Re c_k exp(i2π k (x0 + j dx)/L) on a uniform grid with L = m dx, by one inverse FFT."""
    spectrum = np.zeros((m, c.shape[1]), dtype=complex)
    shifted = c * np.exp(2j * np.pi * (k * dn * x0))[:, None]
    # Bins beyond m wrap: exp(i2π k j/m) is periodic in k, so the samples stay exact.
    np.add.at(spectrum, k % m, shifted)
    return np.asarray(np.fft.ifft(spectrum, axis=0).real[:n_x] * m, dtype=float)


def _sum_direct(x: FloatArray, k: NDArray[np.int64], c: NDArray[np.complex128], dn: float) -> FloatArray:
    """Σ Re c_k exp(i2π k dn x) for any grid, in chunks of about 16 MB.

    The k are consecutive, so each phasor is the previous one times exp(i2π dn x):
    one complex product per term instead of a cos and a sin (7x faster), with an
    exact exp every ``_PHASOR_BLOCK`` terms so rounding stays near 1e-13.
    """
    out = np.empty((x.size, c.shape[1]))
    chunk = max(1, _DIRECT_SUM_ELEMENTS // k.size)
    for start in range(0, x.size, chunk):
        xc = x[start : start + chunk]
        step = np.exp(2j * np.pi * dn * xc)[:, None]
        phasor = np.empty((xc.size, k.size), dtype=complex)
        for j0 in range(0, k.size, _PHASOR_BLOCK):
            j1 = min(j0 + _PHASOR_BLOCK, k.size)
            block = phasor[:, j0:j1]
            block[:, 0] = np.exp(2j * np.pi * dn * k[j0] * xc)
            block[:, 1:] = step
            np.cumprod(block, axis=1, out=block)
        out[start : start + chunk] = (phasor @ c).real
    return out


# --------------------------------------------------------------------------- running conditions on the road


#: The seed paper's road events and their speeds, km/h: the cleat at 30 and 50,
#: the pothole at 40, 80 and 120, the rough road at 60.
SEED_EVENT_SPEEDS: tuple[tuple[str, tuple[float, ...]], ...] = (
    ("cleat", (30.0, 50.0)),
    ("pothole", (40.0, 80.0, 120.0)),
    ("rough", (60.0,)),
)


def event_conditions(events: Sequence[tuple[str, Sequence[float]]]) -> tuple[tuple[str, str, float], ...]:
    """``(name, kind, speed)`` of every running condition of *events*, named ``{kind}_{speed}``.

    Parameters
    ----------
    events : sequence of (str, sequence of float)
        Each event kind with its speeds in km/h, e.g. :data:`SEED_EVENT_SPEEDS`.

    Returns
    -------
    tuple of (str, str, float)
        In the order of *events* and of their speeds, e.g. ``("cleat_30", "cleat", 30.0)``.
    """
    return tuple((f"{kind}_{speed:g}", kind, float(speed)) for kind, speeds in events for speed in speeds)


class RoadEvent(NamedTuple):
    """What a running condition on the road records: its parameters and one line for people.

    Attributes
    ----------
    parameters : dict
        The event's data in SI units (m, s) and its ``duration``, s.
    description : str
        E.g. ``"100 x 25 mm cleat at 30 km/h"``.
    """

    parameters: dict[str, object]
    description: str


def cleat_event(speed_kmh: float, *, length: float, height: float, duration: float) -> RoadEvent:
    """The cleat event at *speed_kmh*: *length* and *height* in m, simulated for *duration* s."""
    return RoadEvent(
        {"length": length, "height": height, "duration": duration},
        f"{length * 1e3:g} x {height * 1e3:g} mm cleat at {speed_kmh:g} km/h",
    )


def pothole_event(
    speed_kmh: float, *, length: float, depth: float, duration: float, track: str = ""
) -> RoadEvent:
    """The pothole event at *speed_kmh*: *length* and *depth* in m, simulated for *duration* s.

    *track* (e.g. ``"left track"``), when given, is named in the description.
    """
    where = f", {track}," if track else ""
    return RoadEvent(
        {"length": length, "depth": depth, "duration": duration},
        f"{length:g} m x {depth * 1e3:g} mm pothole{where} at {speed_kmh:g} km/h",
    )


def rough_road_event(
    speed_kmh: float, *, road_class: str, road_seed: int, duration: float, discard: float
) -> RoadEvent:
    """The ISO 8608 rough road at *speed_kmh*: simulated for *duration* s, the first *discard* s left out."""
    return RoadEvent(
        {"road_class": road_class, "road_seed": road_seed, "duration": duration, "discard": discard},
        f"ISO 8608 class {road_class} road at {speed_kmh:g} km/h (seed {road_seed})",
    )
