"""Indexes computed from output signals: the quantities a time history is judged by.

An external model (an FMU, a batch solver) hands back time histories; a
:class:`SignalIndex` turns one of them into one number, with the same
definitions the built-in models use:

==================  ===========================================================================
``pp``              peak to peak, ``max - min`` (docs/physics.md §2.4: cleat and pothole accelerations)
``rms``             root mean square ``sqrt(mean(y²))`` of the samples
``max``, ``min``    largest, smallest sample
``abs_max``         largest ``|y|`` (working space, e.g. ``travel_max``)
``mean``            mean of the samples
``weighted_rms``    ISO 2631-1 frequency-weighted RMS (Wk vertical, Wd horizontal), through
                    :func:`chassisopt.iso2631.weighted_rms` (docs/physics.md §1.4)
``steady``          steady-state value: the mean over the last ``window`` seconds (default
                    0.5 s, docs/physics.md §3.4)
``delay_50``        50 % delay D50 (docs/physics.md §3.4): from the time ``reference`` reaches 50 % of
                    its steady value (or from ``origin``) to the time the signal first reaches
                    50 % of its own, crossings interpolated linearly
``final``           the last sample
``value``           a scalar output as it is (a ``key = value`` result file)
==================  ===========================================================================

``start`` and ``end`` (s) restrict the window of every function except
``value``; ``weighted_rms`` filters from the first sample and drops the samples
before ``start`` afterwards, so its filter transient does not count (the
built-in rough-road index does the same).

The functions are vectorised over designs: ``y`` of shape ``(n_designs, n_samples)``
on a common ``time`` of shape ``(n_samples,)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, suggest
from .. import iso2631
from .base import Index, Sense

__all__ = [
    "FUNCTIONS",
    "SignalIndex",
    "peak_to_peak",
    "rms",
    "weighted_rms",
    "steady_value",
    "crossing_time",
    "delay_50",
    "signal_index_from_spec",
]

FUNCTIONS = ("pp", "rms", "max", "min", "abs_max", "mean", "weighted_rms", "steady", "delay_50", "final", "value")


def _window(y: np.ndarray, time: np.ndarray, start: float | None, end: float | None) -> np.ndarray:
    keep = np.ones(time.shape[0], dtype=bool)
    if start is not None:
        keep &= time >= start - 1e-12
    if end is not None:
        keep &= time <= end + 1e-12
    if not keep.any():
        raise ConfigError(f"signal window [{start}, {end}] s holds no sample of the series "
                          f"[{time[0]:g}, {time[-1]:g}] s")
    return y[..., keep]


def peak_to_peak(y: np.ndarray) -> np.ndarray:
    """``max - min`` along the last axis.

    Parameters
    ----------
    y : ndarray of shape (n_designs, n_samples)

    Returns
    -------
    ndarray of shape (n_designs,), unit of ``y``
    """
    y = np.asarray(y, dtype=float)
    return y.max(axis=-1) - y.min(axis=-1)


def rms(y: np.ndarray) -> np.ndarray:
    """Root mean square of the samples along the last axis, shape (n_designs,)."""
    y = np.asarray(y, dtype=float)
    return np.sqrt(np.mean(y * y, axis=-1))


def _uniform_rate(time: np.ndarray) -> float:
    """Sampling rate (Hz) of a uniform time axis; raises on an irregular one."""
    dt = np.diff(time)
    if dt.size == 0 or not np.all(dt > 0):
        raise ConfigError("weighted_rms: the time axis must increase strictly")
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-6 * step:
        raise ConfigError(f"weighted_rms: the signal must be sampled uniformly (steps from {dt.min():g} to "
                          f"{dt.max():g} s); set a fixed output interval")
    return 1.0 / step


def weighted_rms(y: np.ndarray, time: np.ndarray, weighting: str, *, start: float | None = None) -> np.ndarray:
    """ISO 2631-1 frequency-weighted RMS of accelerations sampled on ``time``.

    Parameters
    ----------
    y : ndarray of shape (n_designs, n_samples), m/s²
    time : ndarray of shape (n_samples,), s
        Uniform, at >= 1000 Hz (:data:`chassisopt.iso2631.MIN_SAMPLING_RATE`).
    weighting : {"Wk", "Wd"}
    start : float, s, optional
        Samples before it are dropped after filtering (filter transient, run-in).

    Returns
    -------
    ndarray of shape (n_designs,), m/s²
    """
    fs = _uniform_rate(time)
    discard = 0.0 if start is None else max(0.0, start - float(time[0]))
    return iso2631.weighted_rms(y, fs, weighting, discard=discard)


def steady_value(y: np.ndarray, time: np.ndarray, *, window: float = 0.5) -> np.ndarray:
    """Mean over the last ``window`` seconds, shape (n_designs,)."""
    keep = time >= time[-1] - window - 1e-12
    return np.mean(np.asarray(y, dtype=float)[..., keep], axis=-1)


def crossing_time(y: np.ndarray, time: np.ndarray, level: np.ndarray) -> np.ndarray:
    """First time each row reaches ``level`` (from its first sample's side), interpolated linearly.

    Parameters
    ----------
    y : ndarray of shape (n_designs, n_samples)
    time : ndarray of shape (n_samples,), s
    level : ndarray of shape (n_designs,)

    Returns
    -------
    ndarray of shape (n_designs,), s
        NaN for a row that never reaches its level.
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    level = np.broadcast_to(np.asarray(level, dtype=float), y.shape[:1])
    side = np.sign(level - y[:, :1])  # +1: the row rises to the level
    reached = (y - level[:, None]) * side >= 0
    out = np.full(y.shape[0], np.nan)
    for i in np.flatnonzero(reached.any(axis=1)):
        j = int(np.argmax(reached[i]))
        if j == 0:
            out[i] = time[0]
            continue
        y0, y1 = y[i, j - 1], y[i, j]
        out[i] = time[j - 1] + (level[i] - y0) / (y1 - y0) * (time[j] - time[j - 1])
    return out


def delay_50(y: np.ndarray, time: np.ndarray, *, reference: np.ndarray | None = None, origin: float = 0.0,
             window: float = 0.5, level: float = 0.5) -> np.ndarray:
    """50 % delay D50 of a step response (docs/physics.md §3.4).

    Parameters
    ----------
    y : ndarray of shape (n_designs, n_samples)
        The response (lateral acceleration, yaw rate, roll angle).
    time : ndarray of shape (n_samples,), s
    reference : ndarray of shape (n_designs, n_samples), optional
        The input (steering-wheel angle): the time origin is where it reaches
        ``level`` of its steady value. Without it the origin is ``origin``.
    origin : float, s
    window : float, s
        Averaging window of the steady values.
    level : float, -
        Share of the steady value, 0.5 for D50.

    Returns
    -------
    ndarray of shape (n_designs,), s
        NaN where a crossing is never reached or a signal shows no step.
    """
    def crossing(sig: np.ndarray) -> np.ndarray:
        initial = sig[:, 0]
        step = steady_value(sig, time, window=window) - initial
        out = crossing_time(sig, time, initial + level * step)
        out[step == 0] = np.nan  # no step, no delay
        return out

    t_response = crossing(np.atleast_2d(np.asarray(y, dtype=float)))
    if reference is None:
        return t_response - origin
    return t_response - crossing(np.atleast_2d(np.asarray(reference, dtype=float)))


@dataclass(frozen=True)
class SignalIndex:
    """One index of an external model: a function of one output signal.

    Parameters
    ----------
    index : Index
        Name, unit, sense and description as the study sees them.
    signal : str
        The output signal (an FMU variable, a column of a result table, a key of a
        ``key = value`` file).
    function : str
        One of :data:`FUNCTIONS` (see the module docstring).
    start, end : float, s, optional
        Window of the samples used.
    weighting : {"Wk", "Wd"}, optional
        For ``weighted_rms``.
    window : float, s
        Steady-state averaging window (``steady``, ``delay_50``).
    reference : str, optional
        ``delay_50``: the input signal whose 50 % crossing is the time origin.
    origin : float, s
        ``delay_50`` without a reference: the time origin.
    scale : float
        Factor applied to the result (unit change, e.g. 1000 for m -> mm).
    """

    index: Index
    signal: str
    function: str
    start: float | None = None
    end: float | None = None
    weighting: str | None = None
    window: float = 0.5
    reference: str | None = None
    origin: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        where = f"index {self.index.name}"
        if self.function not in FUNCTIONS:
            raise ConfigError(f"{where}: function {self.function!r} is not one of {', '.join(FUNCTIONS)}"
                              f"{suggest(self.function, FUNCTIONS)}")
        if self.function == "weighted_rms" and self.weighting not in ("Wk", "Wd"):
            raise ConfigError(f"{where}: weighted_rms needs weighting = 'Wk' (vertical) or 'Wd' "
                              f"(horizontal), got {self.weighting!r}")
        if self.function != "weighted_rms" and self.weighting is not None:
            raise ConfigError(f"{where}: weighting is only for function = 'weighted_rms'")
        if self.reference is not None and self.function != "delay_50":
            raise ConfigError(f"{where}: reference is only for function = 'delay_50'")
        if self.start is not None and self.end is not None and not self.start < self.end:
            raise ConfigError(f"{where}: start ({self.start:g} s) must be before end ({self.end:g} s)")
        if not (math.isfinite(self.window) and self.window > 0):
            raise ConfigError(f"{where}: window must be > 0 s, got {self.window!r}")

    @property
    def signals(self) -> tuple[str, ...]:
        """The signals this index reads."""
        return (self.signal,) if self.reference is None else (self.signal, self.reference)

    @property
    def needs_series(self) -> bool:
        return self.function != "value"

    def compute(self, outputs: Mapping[str, np.ndarray | float], time: np.ndarray | None) -> float:
        """The index of one design from its outputs.

        Parameters
        ----------
        outputs : mapping of str to ndarray of shape (n_samples,) or float
            Signals (and scalars) of one run.
        time : ndarray of shape (n_samples,), s, or None
            Sample times of the signals; None when only scalars came back.

        Raises
        ------
        ValueError
            A missing signal or a series that cannot give this index: the caller
            makes the row a failed one with this message.
        """
        where = f"index {self.index.name}"
        for name in self.signals:
            if name not in outputs:
                raise ValueError(f"{where}: no output {name!r} in the results{suggest(name, list(outputs))}"
                                 f"; outputs are {', '.join(sorted(outputs)) or 'none'}")
        value = outputs[self.signal]
        if self.function == "value":
            arr = np.asarray(value, dtype=float)
            if arr.size != 1:
                raise ValueError(f"{where}: {self.signal!r} is a series of {arr.size} samples, not one value; "
                                 "use a function such as 'max' or 'final'")
            return float(arr.reshape(())) * self.scale
        y = np.asarray(value, dtype=float).reshape(-1)
        if time is None:
            raise ValueError(f"{where}: {self.function} needs a time series, but {self.signal!r} came without "
                             "a time column")
        t = np.asarray(time, dtype=float).reshape(-1)
        if y.shape != t.shape:
            raise ValueError(f"{where}: {self.signal!r} has {y.size} samples for {t.size} times")
        if y.size == 0:
            raise ValueError(f"{where}: {self.signal!r} holds no sample")
        if not np.all(np.isfinite(y)):
            raise ValueError(f"{where}: {self.signal!r} is not finite at t = {t[~np.isfinite(y)][0]:g} s")
        f = self.function
        if f == "weighted_rms":
            keep = np.ones(t.shape, dtype=bool) if self.end is None else t <= self.end + 1e-12
            out = weighted_rms(y[None, keep], t[keep], self.weighting or "Wk", start=self.start)[0]
        elif f in ("steady", "delay_50"):
            tw = _window(t, t, self.start, self.end)
            yw = _window(y, t, self.start, self.end)
            if f == "steady":
                out = steady_value(yw[None, :], tw, window=self.window)[0]
            else:
                ref = None
                if self.reference is not None:
                    ref = _window(np.asarray(outputs[self.reference], dtype=float).reshape(-1), t, self.start,
                                  self.end)[None, :]
                out = delay_50(yw[None, :], tw, reference=ref, origin=self.origin, window=self.window)[0]
                if not np.isfinite(out):
                    raise ValueError(f"{where}: {self.signal!r} (or its reference) never reaches 50 % of its "
                                     "steady value, or shows no step")
        else:
            yw = _window(y, t, self.start, self.end)
            out = {"pp": lambda a: peak_to_peak(a[None, :])[0], "rms": lambda a: rms(a[None, :])[0],
                   "max": np.max, "min": np.min, "abs_max": lambda a: np.max(np.abs(a)), "mean": np.mean,
                   "final": lambda a: a[-1]}[f](yw)
        return float(out) * self.scale


def signal_index_from_spec(name: str, spec: object, *, start: float | None = None) -> SignalIndex:
    """A :class:`SignalIndex` from a study file's index table (``SignalIndexSpec``).

    ``start`` (s) is the condition's default window start, used when the index sets none.
    """
    sense: Sense = getattr(spec, "sense")
    own_start = getattr(spec, "start")
    return SignalIndex(
        Index(name, spec.unit, sense, spec.description),  # type: ignore[attr-defined]
        signal=spec.signal, function=spec.function, start=start if own_start is None else own_start,
        end=spec.end,  # type: ignore[attr-defined]
        weighting=spec.weighting, window=spec.window, reference=spec.reference,  # type: ignore[attr-defined]
        origin=spec.origin, scale=spec.scale)  # type: ignore[attr-defined]
