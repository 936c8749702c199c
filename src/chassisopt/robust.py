"""Robustness of Pareto-optimal designs: the minimum-sensitivity check (seed §6.3).

A design is robust when small deviations of its design variables (production
tolerances, wear, ageing) change its performance indexes little. Following the
minimum-sensitivity method, no probability distribution is needed: each
variable ``x_i`` gets a tolerance ``tol_i`` and every index ``f_j`` is bounded
to first order by the worst case over the tolerance box::

    Δf_j = Σ_i |∂f_j/∂x_i| tol_i

The derivatives are central finite differences of a vectorised predictor
``predict(X) -> Y`` (in practice the surrogate, as for the front itself), or the
predictor's own gradient where it has one: the study's stage takes them from
:meth:`chassisopt.surrogates.SurrogateSet.gradient`, analytic for the linear,
quadratic and kriging kinds (on the quarter-car template's 330 187-design front the
stage fell from 76 s to 14 s on one core, the indexes agreeing with the
differences' to 1.6e-5).

Functions
---------
sensitivity        gradients, worst-case deviations, a normalised index and a robust flag per design
robustness         the same with the bounds as ``lower``/``upper`` arrays (what the study calls)
robust_levels      the Pareto set restricted to the designs robust at each of several levels
monte_carlo_check  sampled deviations under uniform perturbations, to check the first-order estimate
check_front        the study's stage: every front design, the default level, the share robust per level

The normalised sensitivity index
--------------------------------
``index = aggregate_j (Δf_j / s_j)`` where the scale ``s_j`` is, with
``normalise="spread"`` (default), the spread ``max - min`` of ``f_j`` over the
reference set (by default the analysed designs themselves, typically the
front): an index of 0.05 means that the tolerances can move the design by at
most 5 % of the front's extent in its worst index, i.e. the design keeps its
place in the trade-off. With ``normalise="value"``, ``s_j = |f_j(x)|``
(relative change of the index itself). ``aggregate`` is ``"max"`` (default,
the worst index) or ``"mean"``. A design is robust when ``index <= level``.

Limits of the first-order estimate
----------------------------------
Where an index is stationary in a variable (the tyre force at its optimal
spring rate, the acceleration at its optimal damping) ``∂f/∂x ≈ 0`` and the
true deviation is second order, ``½ |f''| tol²``, which the estimate misses
(on the linear quarter car front, Monte Carlo finds up to 1.6 × the first-order
bound there with 0.5 % tolerances, 3.6 × with 2 %). Large tolerances on a
strongly curved index do the same. :func:`monte_carlo_check` shows both; use
it on the designs that matter.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import ConfigError
from .records import RobustRecord
from .space import DesignSpace

__all__ = ["MonteCarloCheck", "Robustness", "monte_carlo_check", "robust_levels", "robustness", "sensitivity",
           "check_front", "auto_level", "share_curve"]

Predictor = Callable[[np.ndarray], np.ndarray]
Bounds = DesignSpace | tuple[Sequence[float], Sequence[float]] | None


@dataclass(frozen=True, eq=False)
class Robustness:
    """Result of :func:`sensitivity`, one row per design.

    Attributes
    ----------
    gradients : ndarray of shape (n_designs, n_indexes, n_vars)
        ``∂f_j/∂x_i`` in index units per variable unit (finite differences).
    deviation : ndarray of shape (n_designs, n_indexes)
        First-order worst case ``Δf_j = Σ_i |∂f_j/∂x_i| tol_i``, index units.
    first_order_std : ndarray of shape (n_designs, n_indexes)
        First-order standard deviation of ``f_j`` if every ``x_i`` were uniform
        and independent on ``±tol_i``: ``√(Σ_i (∂f_j/∂x_i tol_i)² / 3)``.
    normalised : ndarray of shape (n_designs, n_indexes)
        ``Δf_j / scale_j`` (see ``scale``).
    index : ndarray of shape (n_designs,)
        The normalised sensitivity index: ``normalised`` aggregated over indexes.
    robust : ndarray of shape (n_designs,), bool
        ``index <= level`` (False where the index is NaN).
    tolerance : ndarray of shape (n_vars,)
        Absolute tolerances used, in the variables' units.
    scale : ndarray of shape (n_designs, n_indexes)
        The normalisers ``s_j`` (spread over the reference set, or ``|f_j(x)|``).
    level : float
        The robustness level.
    normalise, aggregate : str
        How ``index`` was formed.
    """

    gradients: np.ndarray
    deviation: np.ndarray
    first_order_std: np.ndarray
    normalised: np.ndarray
    index: np.ndarray
    robust: np.ndarray
    tolerance: np.ndarray
    scale: np.ndarray
    level: float
    normalise: str
    aggregate: str

    @property
    def n_robust(self) -> int:
        return int(self.robust.sum())


@dataclass(frozen=True, eq=False)
class MonteCarloCheck:
    """Result of :func:`monte_carlo_check`, one row per design.

    Attributes
    ----------
    std : ndarray of shape (n_designs, n_indexes)
        Sample standard deviation of ``f_j(x + δ)``.
    max_deviation : ndarray of shape (n_designs, n_indexes)
        Largest ``|f_j(x + δ) - f_j(x)|`` over the samples (a lower bound of the
        true worst case, which the first-order ``deviation`` estimates).
    mean_shift : ndarray of shape (n_designs, n_indexes)
        Sample mean of ``f_j(x + δ) - f_j(x)`` (zero to first order).
    n_samples : int
    """

    std: np.ndarray
    max_deviation: np.ndarray
    mean_shift: np.ndarray
    n_samples: int


# ----------------------------------------------------------------------------- input checks
def _designs(X: object, where: str) -> np.ndarray:
    try:
        A = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: X must be numbers of shape (n_designs, n_vars), got "
                          f"{type(X).__name__} ({exc})") from None
    if A.ndim != 2 or A.shape[1] == 0:
        raise ConfigError(f"{where}: X must have shape (n_designs, n_vars), got shape {A.shape}")
    if not np.isfinite(A).all():
        i, j = np.argwhere(~np.isfinite(A))[0]
        raise ConfigError(f"{where}: X[{i}, {j}] is {A[i, j]!r}; designs must be finite")
    return A


def _bounds(bounds: Bounds, d: int, where: str) -> tuple[np.ndarray, np.ndarray] | None:
    if bounds is None:
        return None
    if isinstance(bounds, DesignSpace):
        lower, upper = bounds.lower, bounds.upper
    else:
        try:
            lower, upper = (np.asarray(b, dtype=float) for b in bounds)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: bounds must be a DesignSpace or a pair (lower, upper) of arrays of "
                              f"shape ({d},), got {type(bounds).__name__}") from None
    lower = np.broadcast_to(lower, (d,)) if np.ndim(lower) == 0 else lower
    upper = np.broadcast_to(upper, (d,)) if np.ndim(upper) == 0 else upper
    if lower.shape != (d,) or upper.shape != (d,):
        raise ConfigError(f"{where}: bounds must have shape ({d},) each (one per variable), got "
                          f"{lower.shape} and {upper.shape}")
    if not (np.isfinite(lower).all() and np.isfinite(upper).all() and (lower < upper).all()):
        raise ConfigError(f"{where}: bounds must be finite with lower < upper, got lower {lower.tolist()}, "
                          f"upper {upper.tolist()}")
    return np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)


def _inside(X: np.ndarray, box: tuple[np.ndarray, np.ndarray] | None, where: str) -> None:
    if box is None:
        return
    lower, upper = box
    tol = 1e-12 * (upper - lower)
    bad = (X < lower - tol) | (X > upper + tol)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ConfigError(f"{where}: X[{i}, {j}] = {X[i, j]:g} is outside its bounds "
                          f"[{lower[j]:g}, {upper[j]:g}]")


def _tolerance(tolerance: object, d: int, box: tuple[np.ndarray, np.ndarray] | None, relative: bool,
               where: str) -> np.ndarray:
    try:
        tol = np.asarray(tolerance, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: tolerance must be a number or an array of shape ({d},), got "
                          f"{tolerance!r}") from None
    if tol.ndim == 0:
        tol = np.full(d, float(tol))
    if tol.shape != (d,):
        raise ConfigError(f"{where}: tolerance must have shape ({d},) (one per variable) or be a scalar, "
                          f"got shape {tol.shape}")
    if not np.isfinite(tol).all() or (tol < 0).any():
        raise ConfigError(f"{where}: tolerance must be finite and >= 0, got {tol.tolist()}")
    if relative:
        if box is None:
            raise ConfigError(f"{where}: relative=True needs bounds (the tolerance is a fraction of each "
                              f"variable's range); pass bounds=space")
        tol = tol * (box[1] - box[0])
    return tol


def _predict(predict: Predictor, P: np.ndarray, n_rows: int, where: str) -> np.ndarray:
    if not callable(predict):
        raise ConfigError(f"{where}: predict must be callable as predict(X) -> Y, got {type(predict).__name__}")
    Y = np.asarray(predict(P), dtype=float)
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.ndim != 2 or Y.shape[0] != n_rows:
        raise ConfigError(f"{where}: predict returned shape {Y.shape} for {n_rows} designs; expected "
                          f"({n_rows}, n_indexes)")
    return Y


# ----------------------------------------------------------------------------- sensitivity
def sensitivity(predict: Predictor, X: object, tolerance: object, *, bounds: Bounds = None,
                relative: bool = False, step: object = None, gradient: Predictor | None = None,
                normalise: Literal["spread", "value"] = "spread", reference: object = None,
                aggregate: Literal["max", "mean"] = "max", level: float = 0.05) -> Robustness:
    """First-order sensitivity of every index to the tolerances of the design variables.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y``, vectorised: ``X`` of shape (m, n_vars) in the
        variables' units, ``Y`` of shape (m, n_indexes) (or (m,)). Called once
        with every perturbed design, shape (n_designs * 2 * n_vars, n_vars), and
        once more with ``X`` when the normaliser needs ``f(X)``.
    X : array_like of shape (n_designs, n_vars)
        The designs to check (typically the Pareto set), inside ``bounds``.
    tolerance : float or array_like of shape (n_vars,)
        Half-width of each variable's tolerance band, in the variables' units,
        or, with ``relative=True``, as a fraction of its range. Zero marks an
        exact variable (its gradient is still computed).
    bounds : DesignSpace or (lower, upper), optional, keyword-only
        The admissible ranges. Perturbed points are clipped to them, so a
        design on a bound gets a one-sided difference. Without bounds every
        difference is central.
    relative : bool, keyword-only
        ``tolerance`` is a fraction of ``upper - lower`` (needs ``bounds``).
    step : float or array_like of shape (n_vars,), optional, keyword-only
        Finite-difference step in the variables' units; default ``1e-4`` times
        the range with bounds, else ``1e-4 × max(|x_i|, 1)`` per design. A
        surrogate with small wiggles may want a step near the tolerance.
    gradient : callable, optional, keyword-only
        ``gradient(X) -> G`` of shape (n_designs, n_indexes, n_vars), the predictor's own
        derivatives (:meth:`chassisopt.surrogates.SurrogateSet.gradient`, analytic for
        kriging): used instead of the differences, at one pass over the designs instead of
        ``2 n_vars``; ``step`` is then unused.
    normalise : {"spread", "value"}, keyword-only
        The scale ``s_j`` of the normalised index (module docstring):
        the spread of ``f_j`` over ``reference`` or ``|f_j(x)|``. An index
        with no spread (a single design, a constant index) falls back to
        ``|f_j(x)|``.
    reference : array_like of shape (n_ref, n_indexes), optional, keyword-only
        The set whose spread normalises (e.g. the whole front when only a few of
        its designs are checked); default ``predict(X)``.
    aggregate : {"max", "mean"}, keyword-only
        How the normalised deviations of the indexes make the index.
    level : float, keyword-only
        Robust when ``index <= level``; default 0.05.

    Returns
    -------
    Robustness

    Raises
    ------
    ConfigError
        Wrong shapes, negative tolerances, designs outside the bounds.

    Notes
    -----
    The difference for variable ``i`` uses ``x⁺ = min(x + h_i, upper_i)`` and
    ``x⁻ = max(x - h_i, lower_i)``: ``∂f/∂x_i ≈ (f(x⁺) - f(x⁻)) / (x⁺ - x⁻)``,
    central inside the box (error ``O(h²)``), one-sided with step ``h_i`` on a
    bound (error ``O(h)``); exact for a quadratic in the interior.

    Examples
    --------
    >>> r = sensitivity(lambda X: X ** 2, [[1.0], [2.0]], 0.1, level=0.5)
    >>> r.gradients[:, 0, 0].round(6).tolist(), r.deviation[:, 0].round(6).tolist()
    ([2.0, 4.0], [0.2, 0.4])
    """
    where = "robust.sensitivity"
    X = _designs(X, where)
    n, d = X.shape
    box = _bounds(bounds, d, where)
    _inside(X, box, where)
    tol = _tolerance(tolerance, d, box, relative, where)
    if normalise not in ("spread", "value"):
        raise ConfigError(f"{where}: normalise must be 'spread' or 'value', got {normalise!r}")
    if aggregate not in ("max", "mean"):
        raise ConfigError(f"{where}: aggregate must be 'max' or 'mean', got {aggregate!r}")
    if isinstance(level, bool) or not isinstance(level, (int, float, np.integer, np.floating)) \
            or not np.isfinite(level) or level < 0:
        raise ConfigError(f"{where}: level must be a number >= 0, got {level!r}")

    if n == 0:
        empty = np.zeros((0, 0))
        return Robustness(np.zeros((0, 0, d)), empty, empty, empty, np.zeros(0), np.zeros(0, dtype=bool), tol,
                          empty, float(level), normalise, aggregate)

    # steps, shape (n, d)
    if step is None:
        h = np.broadcast_to(1e-4 * (box[1] - box[0]), (n, d)) if box else 1e-4 * np.maximum(np.abs(X), 1.0)
    else:
        try:
            h = np.asarray(step, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: step must be a number or an array of shape ({d},), got {step!r}") from None
        if h.ndim == 0:
            h = np.full(d, float(h))
        if h.shape != (d,) or not np.isfinite(h).all() or (h <= 0).any():
            raise ConfigError(f"{where}: step must be > 0 with shape ({d},) or a scalar, got {np.asarray(step).tolist()}")
        h = np.broadcast_to(h, (n, d))

    gradients = _gradients(gradient, X, where) if gradient is not None else _differences(predict, X, h, box, where)
    k = gradients.shape[1]
    scaled = np.abs(gradients) * tol  # (n, k, d)
    deviation = scaled.sum(axis=2)
    first_order_std = np.sqrt((scaled**2).sum(axis=2) / 3.0)

    F = _predict(predict, X, n, where) if (normalise == "value" or reference is None) else None
    if normalise == "value":
        scale = np.abs(F)
    else:
        R = F if reference is None else np.asarray(reference, dtype=float)
        if R.ndim == 1 and k == 1:
            R = R[:, None]
        if R.ndim != 2 or R.shape[1] != k or R.shape[0] == 0:
            raise ConfigError(f"{where}: reference must have shape (n_ref >= 1, {k}) (one column per index), "
                              f"got {R.shape}")
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column: spread NaN, handled below
            spread = np.nanmax(R, axis=0) - np.nanmin(R, axis=0)
        scale = np.broadcast_to(spread, (n, k)).copy()
        flat = ~(spread > 0)
        if flat.any():
            # a single design, or an index constant over the set: no spread to compare with, use |f_j(x)|
            if F is None:
                F = _predict(predict, X, n, where)
            scale[:, flat] = np.abs(F[:, flat])
    with np.errstate(divide="ignore", invalid="ignore"):
        normalised = np.where(deviation == 0, 0.0, deviation / scale)
    index = normalised.max(axis=1) if aggregate == "max" else normalised.mean(axis=1)
    with np.errstate(invalid="ignore"):
        robust = index <= level
    return Robustness(gradients, deviation, first_order_std, normalised, index, robust, tol,
                      np.array(scale), float(level), normalise, aggregate)


def _differences(predict: Predictor, X: np.ndarray, h: np.ndarray, box: tuple[np.ndarray, np.ndarray] | None,
                 where: str) -> np.ndarray:
    """``∂f/∂x`` (n, k, d) by differences clipped to the box (see :func:`sensitivity`'s notes)."""
    n, d = X.shape
    # perturbed designs: block (design a, variable i, side s) -> row (a * d + i) * 2 + s
    eye = np.eye(d)
    plus = X[:, None, :] + h[:, :, None] * eye[None]   # (n, d, d): row i moves variable i
    minus = X[:, None, :] - h[:, :, None] * eye[None]
    if box is not None:
        plus = np.clip(plus, box[0], box[1])
        minus = np.clip(minus, box[0], box[1])
    P = np.stack([plus, minus], axis=2).reshape(n * d * 2, d)
    Y = _predict(predict, P, n * 2 * d, where)
    k = Y.shape[1]
    Y = Y.reshape(n, d, 2, k)
    width = np.einsum("aii->ai", plus) - np.einsum("aii->ai", minus)  # (n, d), > 0
    return np.transpose((Y[:, :, 0, :] - Y[:, :, 1, :]) / width[:, :, None], (0, 2, 1))


def _gradients(gradient: Predictor, X: np.ndarray, where: str) -> np.ndarray:
    n, d = X.shape
    try:
        G = np.asarray(gradient(X), dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: gradient(X) must return a numeric array; {exc}") from None
    if G.ndim != 3 or G.shape[0] != n or G.shape[2] != d:
        raise ConfigError(f"{where}: gradient(X) must return shape ({n}, n_indexes, {d}), got {G.shape}")
    return G


def robustness(predict: Predictor, X: object, tolerance: object, *, lower: object = None, upper: object = None,
               level: float = 0.05, **options: object) -> Robustness:
    """:func:`sensitivity` with the bounds given as ``lower`` and ``upper`` arrays (the study's call).

    Parameters
    ----------
    lower, upper : array_like of shape (n_vars,), optional, keyword-only
        Bounds in the variables' units; both or neither.
    **options
        Any other keyword of :func:`sensitivity` (``relative``, ``step``,
        ``normalise``, ``reference``, ``aggregate``).
    """
    if (lower is None) != (upper is None):
        raise ConfigError("robust.robustness: give both lower and upper, or neither")
    bounds = None if lower is None else (lower, upper)
    return sensitivity(predict, X, tolerance, bounds=bounds, level=level, **options)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- levels
def robust_levels(front_F: object, sensitivity: Robustness | object, levels: object) -> np.ndarray:
    """The Pareto set restricted to the designs robust at each level.

    Parameters
    ----------
    front_F : array_like of shape (n_designs, n_objectives)
        Objective values (minimised) of the checked designs: the front, or a
        larger candidate set.
    sensitivity : Robustness or array_like of shape (n_designs,)
        The normalised sensitivity index of each design (``Robustness.index``).
    levels : float or array_like of shape (n_levels,)
        Robustness levels.

    Returns
    -------
    ndarray of shape (n_levels, n_designs), bool
        Row ``l``: the designs with ``index <= levels[l]`` that no other such
        design dominates. When ``front_F`` is already a front this is just the
        robust part of it; on a larger set a design dominated only by
        non-robust designs joins the robust front.
    """
    from .pareto import nondominated

    where = "robust.robust_levels"
    try:
        F = np.asarray(front_F, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: front_F must be numbers of shape (n_designs, n_objectives)") from None
    if F.ndim != 2:
        raise ConfigError(f"{where}: front_F must have shape (n_designs, n_objectives), got {F.shape}")
    index = sensitivity.index if isinstance(sensitivity, Robustness) else np.asarray(sensitivity, dtype=float)
    if index.shape != (F.shape[0],):
        raise ConfigError(f"{where}: sensitivity must have shape ({F.shape[0]},) (one per design of front_F), "
                          f"got {index.shape}")
    lv = np.atleast_1d(np.asarray(levels, dtype=float))
    if lv.ndim != 1 or not np.isfinite(lv).all():
        raise ConfigError(f"{where}: levels must be finite numbers, got {levels!r}")
    out = np.zeros((lv.size, F.shape[0]), dtype=bool)
    for l, level in enumerate(lv):
        with np.errstate(invalid="ignore"):
            rows = np.flatnonzero(index <= level)
        if rows.size:
            out[l, rows[nondominated(F[rows], keep_duplicates=True)]] = True
    return out


# ----------------------------------------------------------------------------- Monte Carlo
def monte_carlo_check(predict: Predictor, X: object, tolerance: object, *, n_samples: int = 1000,
                      rng: None | int | np.random.Generator = None, bounds: Bounds = None,
                      relative: bool = False) -> MonteCarloCheck:
    """Deviations of the indexes under uniform perturbations within ``±tolerance``.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y`` as in :func:`sensitivity`; called once with
        ``n_designs * (n_samples + 1)`` rows.
    X : array_like of shape (n_designs, n_vars)
    tolerance : float or array_like of shape (n_vars,)
        As in :func:`sensitivity`.
    n_samples : int, keyword-only
        Perturbations per design.
    rng : None, int or numpy.random.Generator, keyword-only
    bounds : DesignSpace or (lower, upper), optional, keyword-only
        Perturbed designs are clipped to them (needed with ``relative``).
    relative : bool, keyword-only

    Returns
    -------
    MonteCarloCheck
        Compare ``std`` with :attr:`Robustness.first_order_std` and
        ``max_deviation`` with :attr:`Robustness.deviation` (which it
        approaches from below for a linear predictor as ``n_samples`` grows).
    """
    where = "robust.monte_carlo_check"
    X = _designs(X, where)
    n, d = X.shape
    box = _bounds(bounds, d, where)
    _inside(X, box, where)
    tol = _tolerance(tolerance, d, box, relative, where)
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 2:
        raise ConfigError(f"{where}: n_samples must be an integer >= 2, got {n_samples!r}")
    gen = np.random.default_rng(rng)
    delta = gen.uniform(-1.0, 1.0, size=(n, n_samples, d)) * tol
    P = X[:, None, :] + delta
    if box is not None:
        P = np.clip(P, box[0], box[1])
    rows = np.concatenate([X, P.reshape(n * n_samples, d)])
    Y = _predict(predict, rows, n * (n_samples + 1), where)
    k = Y.shape[1]
    F0, Fs = Y[:n], Y[n:].reshape(n, n_samples, k)
    diff = Fs - F0[:, None, :]
    return MonteCarloCheck(std=Fs.std(axis=1, ddof=1), max_deviation=np.abs(diff).max(axis=1),
                           mean_shift=diff.mean(axis=1), n_samples=int(n_samples))


#: designs whose finite differences are predicted in one call (bounded memory, one progress step each)
_FRONT_CHUNK = 4096
#: levels of the share curve between the least and the most sensitive front design
_CURVE_POINTS = 24


def auto_level(index: np.ndarray) -> float:
    """The default robustness level: the front's median sensitivity index.

    A fixed level means different things on different studies (the index grows with the
    number of variables and objectives and shrinks with the front's extent: 0 of 252
    front designs at 0.05 on a body-suspension demo, every one of 11 210 on a quarter-car
    study), so by default the robust designs are the less sensitive half of the front,
    and the level says how much the tolerances move them.
    """
    finite = index[np.isfinite(index)]
    return float(np.median(finite)) if finite.size else float("nan")


def share_curve(index: np.ndarray, levels: Sequence[float] = ()) -> dict[str, int]:
    """Front designs robust at each level: ``{f"{level:g}": count}``, levels ascending.

    The levels are :data:`_CURVE_POINTS` from the least to the most sensitive design (so the
    curve shows where the count changes) and *levels* (the study's and its multiples).
    """
    finite = np.sort(index[np.isfinite(index)])
    grid = list(levels)
    if finite.size:
        lo, hi = float(finite[0]), float(finite[-1])
        grid += [float(f"{v:.3g}") for v in np.linspace(lo, hi, _CURVE_POINTS)] if hi > lo else [lo]
    out: dict[str, int] = {}
    for level in sorted(set(grid)):
        if np.isfinite(level):
            out[f"{level:g}"] = int(np.searchsorted(finite, level, side="right"))
    return out


def check_front(predict: Predictor, X: np.ndarray, F: np.ndarray, *, tolerance: float, level: float | str = "auto",
                lower: np.ndarray, upper: np.ndarray, n_check: int = 20, n_samples: int = 200,
                rng: int | np.random.Generator | None = None, gradient: Predictor | None = None) -> RobustRecord:
    """The ``robust`` stage: minimum sensitivity of every front design, and its Monte Carlo check.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y`` of shape (n, n_objectives): the objectives only (a constrained
        index far inside its limit would set every design's normalised sensitivity
        through its tiny spread).
    X : ndarray of shape (n_front, n_vars)
    F : ndarray of shape (n_front, n_objectives)
        The front's oriented objectives, to spread the Monte Carlo designs over it.
    tolerance : float
        Each variable's tolerance as a share of its range.
    level : float or "auto"
        A design is robust when its normalised sensitivity index is at most *level*;
        ``"auto"``: the front's median index (:func:`auto_level`).
    lower, upper : ndarray of shape (n_vars,)
    n_check, n_samples : int
        Designs checked by Monte Carlo (spread over the front) and samples per design.
    gradient : callable, optional
        The predictor's own derivatives (see :func:`sensitivity`); default: differences.

    Returns
    -------
    RobustRecord
        With the number of front designs robust at each level of :func:`share_curve`
        (the level, its quarter, half and double among them) and the sampled worst case
        over the first-order bound (<= 1 for a linear response).

    Notes
    -----
    Without *gradient* the finite differences cost ``2 n_vars`` predictions per front design; they are made
    :data:`_FRONT_CHUNK` designs at a time (memory stays bounded on a large front) and
    reported as progress of the ``robust`` task. The spread that normalises the index is
    the whole front's, whichever chunk a design is in.
    """
    from .progress import task
    from .verify import select_for_verification

    if isinstance(level, str) and level != "auto":
        raise ConfigError(f"robust.level: must be a number > 0 or 'auto', got {level!r}")
    X = _designs(X, "robust.check_front")
    tol = tolerance * (upper - lower)
    n = len(X)
    F_front = _predict(predict, X, n, "robust.check_front") if n else np.zeros((0, 0))
    parts: list[Robustness] = []
    with task("robust", n, unit="designs") as progress:
        for a in range(0, n, _FRONT_CHUNK):
            rows = slice(a, min(a + _FRONT_CHUNK, n))
            parts.append(robustness(predict, X[rows], tol, lower=lower, upper=upper, reference=F_front,
                                    level=0.0, gradient=gradient))
            progress.advance(len(X[rows]))
    index = np.concatenate([p.index for p in parts]) if parts else np.zeros(0)
    deviation = np.concatenate([p.deviation for p in parts]) if parts else np.zeros((0, 0))
    used = auto_level(index) if level == "auto" else float(level)
    with np.errstate(invalid="ignore"):
        robust = index <= used
    levels = share_curve(index, (used / 4, used / 2, used, 2 * used) if np.isfinite(used) else ())
    check = select_for_verification(F, n_check)
    mc = monte_carlo_check(predict, X[check], tol, n_samples=n_samples, rng=rng, bounds=(lower, upper))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = mc.max_deviation / deviation[check]
    ratio = ratio[np.isfinite(ratio)]
    return RobustRecord(n_robust=int(robust.sum()), n_front=int(n), tolerance=tolerance, level=used,
                        front_per_level=levels, monte_carlo_designs=int(len(check)),
                        monte_carlo_ratio_median=float(np.median(ratio)) if ratio.size else float("nan"),
                        monte_carlo_ratio_max=float(ratio.max()) if ratio.size else float("nan"),
                        level_rule="auto" if level == "auto" else "study file",
                        index=index, robust=robust, deviation=deviation)
