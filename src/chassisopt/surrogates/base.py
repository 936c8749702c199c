"""The :class:`Surrogate` contract, its registry and its file format.

A surrogate replaces the physical model during the search: it is fitted on the
simulated designs ``X`` (design units) and their indexes ``Y`` and predicts
``Y`` for millions of candidates. Every kind follows the scikit-learn estimator
contract:

- ``__init__`` only stores its keyword arguments (its hyper-parameters);
- ``fit(X, Y)`` learns and returns ``self``; what it learned ends with ``_``;
- ``predict(X)`` returns an array of shape ``(n_designs, n_outputs)``.

The public methods check and keep the books (shapes, finiteness, fitted state,
scaling of the inputs to the unit cube and standardisation of the outputs); a
private hook (``_fit``, ``_predict``) computes on the scaled arrays.

A fitted surrogate is saved as two files in a folder: ``surrogate.npz`` (its
arrays, read with ``allow_pickle=False``) and ``surrogate.json`` (kind,
hyper-parameters, shapes, versions). Nothing is ever pickled, so a study folder
can be shared and opened safely; a loaded surrogate predicts bitwise the same
numbers as the one that was saved.

Subclassing
-----------
Set the class attributes ``kind`` (the registry name) and ``supports_std``;
write an ``__init__`` with keyword-only arguments that stores each one under
its own name; implement

- ``_fit(U, Z)``: ``U`` of shape ``(n, d)`` in the unit cube, ``Z`` of shape
  ``(n, k)`` standardised per column; set the learned attributes;
- ``_predict(U, return_std)``: return ``(mean, std)`` in standardised units,
  ``std`` ``None`` unless requested;
- ``_get_state()`` / ``_set_state(arrays, info)``: the learned arrays (a dict
  of ndarrays) and JSON-able scalars (``info``) that ``save`` writes;
- optionally ``_minimum_runs(d)`` (classmethod) and ``_cv_params()``.
"""

from __future__ import annotations

import importlib
import inspect
import json
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..errors import ConfigError, NotFittedError, suggest

__all__ = [
    "Surrogate",
    "KINDS",
    "make_surrogate",
    "surrogate_class",
    "minimum_runs",
    "load_surrogate",
    "FORMAT_VERSION",
]

#: Version of the ``surrogate.json`` / ``surrogate.npz`` layout.
FORMAT_VERSION = 1

#: Registry name -> (module, class). Modules are imported on first use.
_KIND_CLASSES: dict[str, tuple[str, str]] = {
    "linear": ("chassisopt.surrogates.linear", "LinearSurrogate"),
    "quadratic": ("chassisopt.surrogates.quadratic", "QuadraticSurrogate"),
    "kriging": ("chassisopt.surrogates.kriging", "KrigingSurrogate"),
    "neural": ("chassisopt.surrogates.neural", "NeuralSurrogate"),
}

#: The surrogate kinds, in the order of the seed paper's Tab. 9.
KINDS: tuple[str, ...] = tuple(_KIND_CLASSES)

_JSON_NAME = "surrogate.json"
_NPZ_NAME = "surrogate.npz"
_FORMAT_TAG = "chassisopt.surrogate"


def read_header(path: Path, where: str, tag: str, version: object, what: str, writer: str) -> dict:
    """The JSON header of a saved surrogate (or set), checked for its format tag and version."""
    if not path.is_file():
        raise ConfigError(f"{where}: {path.name} not found; expected a folder written by {writer}")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where}: {path.name} is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != tag:
        raise ConfigError(f"{where}: {path.name} is not a chassisopt {what}")
    if meta.get("format_version") != version:
        raise ConfigError(f"{where}: format_version {meta.get('format_version')!r} is not supported; "
                          f"expected {version}")
    return meta


def _package_version() -> str:
    from .._version import __version__

    return __version__


# --------------------------------------------------------------------------- checks
def _as_2d(where: str, name: str, A: Any, *, columns: str, allow_1d: bool = False) -> np.ndarray:
    """``A`` as a C-contiguous float64 array of shape (n, m); 1-D only for Y."""
    try:
        arr = np.asarray(A, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: {name} must be a numeric array of shape (n_designs, {columns}), "
                          f"got {type(A).__name__}") from None
    if arr.ndim == 1 and allow_1d:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ConfigError(f"{where}: {name} must be a 2-D array of shape (n_designs, {columns}), "
                          f"got shape {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ConfigError(f"{where}: {name} must have at least one row and one column, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def _check_finite(where: str, name: str, arr: np.ndarray, *, fix: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        rows, cols = np.nonzero(bad)
        value = arr[rows[0], cols[0]]
        n_rows = np.unique(rows).size
        more = f" ({n_rows} rows affected, first ones: {', '.join(map(str, np.unique(rows)[:8]))})" \
            if n_rows > 1 else ""
        raise ConfigError(f"{where}: {name} has {value} at row {rows[0]}, column {cols[0]}{more}; "
                          f"expected finite numbers; {fix}")


def _check_bounds(where: str, name: str, value: Any, d: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(d, float(arr))
    if arr.shape != (d,):
        raise ConfigError(f"{where}: {name} must have shape ({d},) like the columns of X, got shape {arr.shape}")
    _check_finite(where, name, arr[None, :], fix="give finite bounds of the design variables")
    return arr


# --------------------------------------------------------------------------- base class
class Surrogate(ABC):
    """A fitted approximation ``Y ~ f(X)`` of a model's indexes.

    Parameters are keyword-only and stored as given; :meth:`fit` learns.

    Attributes
    ----------
    n_features_in_ : int
        Number of design variables seen by :meth:`fit`.
    n_outputs_ : int
        Number of outputs (indexes) seen by :meth:`fit`.
    n_samples_fit_ : int
        Number of training runs.
    lower_, upper_ : ndarray of shape (n_features_in_,)
        Bounds, in design units, that map the inputs to the unit cube.
    y_mean_, y_scale_ : ndarray of shape (n_outputs_,)
        Mean and standard deviation used to standardise each output (a
        constant output has scale 0 and is predicted as its mean, exactly).
    """

    #: Name in the registry (``make_surrogate(kind)``).
    kind: ClassVar[str] = ""
    #: Whether ``predict(..., return_std=True)`` is available.
    supports_std: ClassVar[bool] = False
    #: Whether :meth:`gradient` is analytic (else central differences of the prediction).
    analytic_gradient: ClassVar[bool] = False
    #: Rows predicted at once; bounds the memory of :meth:`predict`.
    predict_chunk_size: ClassVar[int] = 65536
    #: Rank of the cost of a prediction per design among the kinds (0: cheapest); a search that
    #: drops candidates as constraints fail predicts the cheaper kinds' outputs first.
    prediction_cost: ClassVar[int] = 0

    # ---------------------------------------------------------------- parameters
    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        return [p.name for p in sig.parameters.values()
                if p.name != "self" and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]

    def get_params(self) -> dict[str, Any]:
        """The hyper-parameters, as passed to ``__init__``."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> Surrogate:
        """Change hyper-parameters (before the next :meth:`fit`); returns ``self``."""
        names = self._param_names()
        for key, value in params.items():
            if key not in names:
                raise ConfigError(f"{type(self).__name__}.set_params: no parameter {key!r}{suggest(key, names)}; "
                                  f"parameters: {', '.join(names)}")
            setattr(self, key, value)
        return self

    def clone(self, **changes: Any) -> Surrogate:
        """A new, unfitted surrogate with the same hyper-parameters (and *changes*)."""
        params = self.get_params()
        params.update(changes)
        return type(self)(**params)

    def __repr__(self) -> str:
        sig = inspect.signature(type(self).__init__)
        shown = []
        for name, value in self.get_params().items():
            default = sig.parameters[name].default
            try:
                same = bool(np.all(value == default)) if default is not inspect.Parameter.empty else False
            except (TypeError, ValueError):  # values that do not compare (arrays of other shapes)
                same = False
            if not same:
                shown.append(f"{name}={value!r}")
        return f"{type(self).__name__}({', '.join(shown)})"

    # ---------------------------------------------------------------- hooks
    @classmethod
    def _minimum_runs(cls, d: int) -> int:
        """Fewest training runs the kind accepts for *d* design variables."""
        return 2

    @abstractmethod
    def _fit(self, U: np.ndarray, Z: np.ndarray) -> None:
        """Learn from ``U`` (n, d) in the unit cube and ``Z`` (n, k) standardised."""

    @abstractmethod
    def _predict(self, U: np.ndarray, return_std: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Standardised mean (m, k) and, if asked, standardised std (m, k)."""

    @abstractmethod
    def _get_state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Learned arrays and JSON-able learned scalars, for :meth:`save`."""

    @abstractmethod
    def _set_state(self, arrays: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        """Restore what :meth:`_get_state` returned."""

    def _predict_outputs(self, U: np.ndarray, return_std: bool, outputs: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`_predict` of the outputs at positions *outputs* only; kinds that can skip the others override it."""
        m, s = self._predict(U, return_std)
        return m[:, outputs], (None if s is None else s[:, outputs])

    def _gradient(self, U: np.ndarray) -> np.ndarray:
        """Standardised ``∂z/∂u`` (m, k, d) in the unit cube: central differences of :meth:`_predict`.

        Kinds with an analytic gradient override it and set ``analytic_gradient``.
        """
        m, d = U.shape
        h = 1e-4
        P = np.repeat(U[:, None, :], 2 * d, axis=1)
        rows = np.arange(d)
        P[:, 2 * rows, rows] += h
        P[:, 2 * rows + 1, rows] -= h
        Z, _ = self._predict(P.reshape(m * 2 * d, d), False)
        Z = Z.reshape(m, d, 2, -1)
        return np.transpose((Z[:, :, 0, :] - Z[:, :, 1, :]) / (2 * h), (0, 2, 1))

    def _cv_params(self) -> dict[str, Any]:
        """Hyper-parameter changes for the refits of a cross-validation.

        Kinds whose fit tunes hyper-parameters (kriging) may freeze them at the
        fitted values, so that a k-fold CoP costs k cheap refits.
        """
        return {}

    # ---------------------------------------------------------------- public API
    @property
    def is_fitted(self) -> bool:
        return hasattr(self, "n_features_in_")

    def _check_fitted(self, method: str) -> None:
        if not self.is_fitted:
            raise NotFittedError(f"{type(self).__name__} is not fitted yet: call fit(X, Y) before {method}()")

    def fit(self, X: Any, Y: Any, *, lower: Any = None, upper: Any = None) -> Surrogate:
        """Learn the surrogate from simulated designs.

        Parameters
        ----------
        X : array-like of shape (n_designs, n_vars)
            Training designs, in the variables' units. Only successful runs:
            a failed run is a status, never a number.
        Y : array-like of shape (n_designs, n_outputs) or (n_designs,)
            Indexes of each design (1-D means one output).
        lower, upper : array-like of shape (n_vars,), optional
            Bounds of the design variables (the design space); the inputs are
            scaled to the unit cube with them. Default: column min/max of ``X``.

        Returns
        -------
        self : Surrogate
        """
        where = f"{type(self).__name__}.fit"
        X = _as_2d(where, "X", X, columns="n_vars")
        Y = _as_2d(where, "Y", Y, columns="n_outputs", allow_1d=True)
        n, d = X.shape
        if Y.shape[0] != n:
            raise ConfigError(f"{where}: X and Y must have the same number of rows (designs), "
                              f"got X {X.shape} and Y {Y.shape}")
        fix = "remove the failed runs (rows) before fitting"
        _check_finite(where, "X", X, fix=fix)
        _check_finite(where, "Y", Y, fix=fix)
        lo = X.min(axis=0) if lower is None else _check_bounds(where, "lower", lower, d)
        hi = X.max(axis=0) if upper is None else _check_bounds(where, "upper", upper, d)
        bad = np.nonzero(~(lo < hi))[0]
        if bad.size:
            j = bad[0]
            if lower is None and upper is None:
                raise ConfigError(f"{where}: column {j} of X is constant ({lo[j]:g}); expected a varying "
                                  f"design variable; drop it or pass lower/upper")
            raise ConfigError(f"{where}: lower[{j}] ({lo[j]:g}) must be below upper[{j}] ({hi[j]:g})"
                              + (" - did you swap the bounds?" if lo[j] > hi[j] else ""))
        need = self._minimum_runs(d)
        if n < need:
            raise ConfigError(_too_few_message(self.kind, d, need, n))
        y_mean = Y.mean(axis=0)
        y_scale = Y.std(axis=0)
        y_scale[~(y_scale > 0)] = 0.0
        # forget what an earlier fit learned before learning again
        for attr in [a for a in vars(self) if a.endswith("_") and not a.startswith("__")]:
            delattr(self, attr)
        self.lower_, self.upper_ = lo.copy(), hi.copy()
        self.y_mean_, self.y_scale_ = y_mean, y_scale
        U = (X - self.lower_) / (self.upper_ - self.lower_)
        # a constant output is standardised to zeros and predicted as its mean (scale 0)
        Z = (Y - self.y_mean_) / np.where(self.y_scale_ > 0, self.y_scale_, 1.0)
        self._fit(U, Z)
        self.n_samples_fit_ = n
        self.n_outputs_ = Y.shape[1]
        self.n_features_in_ = d  # set last: marks the surrogate as fitted
        return self

    def predict(self, X: Any, return_std: bool = False, *, outputs: Sequence[int] | None = None
                ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Predict the outputs of designs.

        Parameters
        ----------
        X : array-like of shape (n_designs, n_vars)
            Designs in the variables' units (outside ``[lower_, upper_]`` is
            extrapolation: allowed, but not to be trusted).
        return_std : bool
            Also return the predictive standard deviation (kinds with
            ``supports_std``: kriging; neural with an ensemble).
        outputs : sequence of int, optional, keyword-only
            Only these outputs (by position), in this order; kinds whose outputs
            are computed separately (kriging's hyper-parameter groups, see
            :meth:`output_groups`) then compute only those.

        Returns
        -------
        Y : ndarray of shape (n_designs, n_outputs)
            Or (n_designs, len(outputs)).
        std : ndarray of shape (n_designs, n_outputs)
            Only with ``return_std=True``; in the outputs' units.

        Notes
        -----
        Rows are predicted in chunks of ``predict_chunk_size``, so memory stays
        bounded whatever ``n_designs`` is.
        """
        where = f"{type(self).__name__}.predict"
        self._check_fitted("predict")
        if return_std and not self._std_available():
            raise ConfigError(f"{where}: return_std=True is not available for {self._std_unavailable_reason()}; "
                              f"expected return_std=False")
        X = _as_2d(where, "X", X, columns="n_vars")
        if X.shape[1] != self.n_features_in_:
            raise ConfigError(f"{where}: X has {X.shape[1]} columns (design variables), expected "
                              f"{self.n_features_in_} as in fit")
        _check_finite(where, "X", X, fix="predict only finite designs")
        cols = np.arange(self.n_outputs_) if outputs is None else self._output_positions(where, outputs)
        n = X.shape[0]
        mean = np.empty((n, len(cols)))
        std = np.empty((n, len(cols))) if return_std else None
        span = self.upper_ - self.lower_
        step = max(1, int(self.predict_chunk_size))
        y_scale, y_mean = self.y_scale_[cols], self.y_mean_[cols]
        for start in range(0, n, step):
            stop = min(n, start + step)
            U = (X[start:stop] - self.lower_) / span
            m, s = self._predict(U, return_std) if outputs is None else self._predict_outputs(U, return_std, cols)
            mean[start:stop] = m * y_scale + y_mean
            if std is not None:
                std[start:stop] = s * y_scale
        return (mean, std) if return_std else mean

    def _output_positions(self, where: str, outputs: Sequence[int]) -> np.ndarray:
        cols = np.asarray(outputs)
        if cols.ndim != 1 or not np.issubdtype(cols.dtype, np.integer) or \
                (cols.size and not (0 <= cols.min() and cols.max() < self.n_outputs_)):
            raise ConfigError(f"{where}: outputs must be positions among the {self.n_outputs_} outputs, "
                              f"got {list(outputs)!r}")
        return cols.astype(np.intp)

    def output_groups(self) -> list[list[int]]:
        """Outputs (by position) computed together: :meth:`predict` with ``outputs`` costs about
        the same for any subset of one group. One group of all outputs unless a kind says otherwise."""
        self._check_fitted("output_groups")
        return [list(range(self.n_outputs_))]

    def gradient(self, X: Any) -> np.ndarray:
        """The gradient of the predicted mean with respect to the design variables.

        Parameters
        ----------
        X : array-like of shape (n_designs, n_vars)
            Designs in the variables' units.

        Returns
        -------
        ndarray of shape (n_designs, n_outputs, n_vars)
            ``∂y_j/∂x_i`` in output units per variable unit: analytic for the linear, quadratic
            and kriging kinds, central differences of the prediction (step 10^-4 of each range)
            for the others.
        """
        where = f"{type(self).__name__}.gradient"
        self._check_fitted("gradient")
        X = _as_2d(where, "X", X, columns="n_vars")
        if X.shape[1] != self.n_features_in_:
            raise ConfigError(f"{where}: X has {X.shape[1]} columns (design variables), expected "
                              f"{self.n_features_in_} as in fit")
        _check_finite(where, "X", X, fix="take gradients at finite designs only")
        n, d = X.shape
        span = self.upper_ - self.lower_
        out = np.empty((n, self.n_outputs_, d))
        # differences predict 2 d rows per design
        step = max(1, int(self.predict_chunk_size) // (1 if self.analytic_gradient else 2 * d))
        for start in range(0, n, step):
            stop = min(n, start + step)
            G = self._gradient((X[start:stop] - self.lower_) / span)
            out[start:stop] = G * self.y_scale_[None, :, None] / span[None, None, :]
        return out

    def _std_available(self) -> bool:
        return type(self).supports_std

    def _std_unavailable_reason(self) -> str:
        return f"kind {self.kind!r} (kinds with a std: kriging, neural with n_ensemble >= 2)"

    # ---------------------------------------------------------------- files
    def save(self, directory: str | Path) -> Path:
        """Write ``surrogate.npz`` and ``surrogate.json`` into *directory* (created).

        Returns
        -------
        directory : pathlib.Path
        """
        self._check_fitted("save")
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        arrays, info = self._get_state()
        base = {"lower_": self.lower_, "upper_": self.upper_, "y_mean_": self.y_mean_, "y_scale_": self.y_scale_}
        clash = set(base) & set(arrays)
        if clash:  # a subclass bug, not user input
            raise RuntimeError(f"{type(self).__name__}._get_state: reserved array names {sorted(clash)}")
        arrays = {**base, **arrays}
        meta = {
            "format": _FORMAT_TAG,
            "format_version": FORMAT_VERSION,
            "chassisopt_version": _package_version(),
            "kind": self.kind,
            "class": f"{type(self).__module__}.{type(self).__qualname__}",
            "params": _to_json(self.get_params()),
            "n_features_in": int(self.n_features_in_),
            "n_outputs": int(self.n_outputs_),
            "n_samples_fit": int(self.n_samples_fit_),
            "info": _to_json(dict(info)),
            "arrays": {k: list(np.shape(v)) for k, v in arrays.items()},
        }
        with open(folder / _NPZ_NAME, "wb") as fh:
            np.savez(fh, **{k: np.asarray(v) for k, v in arrays.items()})
        (folder / _JSON_NAME).write_text(json.dumps(meta, indent=2, allow_nan=False) + "\n")
        return folder

    @classmethod
    def load(cls, directory: str | Path) -> Surrogate:
        """Read a surrogate written by :meth:`save`.

        ``Surrogate.load(d)`` returns whichever kind is stored;
        ``KrigingSurrogate.load(d)`` also checks that it is a kriging.
        """
        folder = Path(directory)
        where = f"{cls.__name__}.load({str(folder)!r})"
        json_path, npz_path = folder / _JSON_NAME, folder / _NPZ_NAME
        meta = read_header(json_path, where, _FORMAT_TAG, FORMAT_VERSION, "surrogate file", "Surrogate.save")
        if not npz_path.is_file():
            raise ConfigError(f"{where}: {npz_path.name} not found; expected a folder written by Surrogate.save")
        klass = surrogate_class(meta.get("kind"), where=where)
        if cls is not Surrogate and not issubclass(klass, cls):
            raise ConfigError(f"{where}: the folder holds a {meta['kind']!r} surrogate, expected {cls.kind!r}")
        params = _from_json(meta["params"])
        obj = klass(**params)
        with np.load(npz_path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        obj.lower_, obj.upper_ = arrays.pop("lower_"), arrays.pop("upper_")
        obj.y_mean_, obj.y_scale_ = arrays.pop("y_mean_"), arrays.pop("y_scale_")
        obj._set_state(arrays, _from_json(meta.get("info", {})))
        obj.n_samples_fit_ = int(meta["n_samples_fit"])
        obj.n_outputs_ = int(meta["n_outputs"])
        obj.n_features_in_ = int(meta["n_features_in"])
        return obj


# --------------------------------------------------------------------------- JSON
def _to_json(value: Any) -> Any:
    """Hyper-parameters and scalars as JSON (tuples -> lists, numpy -> Python)."""
    if isinstance(value, Mapping):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return _to_json(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return {"__float__": repr(v)}
        return v
    if value is None or isinstance(value, str):
        return value
    raise ConfigError(f"surrogate parameters: {value!r} ({type(value).__name__}) cannot be saved as JSON; "
                      f"expected numbers, strings, None or sequences of them")


def _from_json(value: Any) -> Any:
    """Inverse of :func:`_to_json`; JSON arrays come back as tuples."""
    if isinstance(value, dict):
        if set(value) == {"__float__"}:
            return float(value["__float__"])
        return {k: _from_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return tuple(_from_json(v) for v in value)
    return value


# --------------------------------------------------------------------------- registry
def surrogate_class(kind: Any, *, where: str = "make_surrogate") -> type[Surrogate]:
    """The class registered under *kind* (``"linear"``, ``"quadratic"``, ``"kriging"``, ``"neural"``)."""
    if not isinstance(kind, str) or kind not in _KIND_CLASSES:
        hint = suggest(kind, KINDS) if isinstance(kind, str) else ""
        raise ConfigError(f"{where}: kind {kind!r} is not one of {', '.join(KINDS)}{hint}")
    module, name = _KIND_CLASSES[kind]
    return getattr(importlib.import_module(module), name)


def make_surrogate(kind: str, **params: Any) -> Surrogate:
    """A new, unfitted surrogate of *kind* with hyper-parameters *params*.

    Examples
    --------
    >>> make_surrogate("kriging", kernel="matern52", nugget=1e-8)
    KrigingSurrogate(nugget=1e-08)
    """
    klass = surrogate_class(kind)
    names = klass._param_names()
    for key in params:
        if key not in names:
            raise ConfigError(f"make_surrogate: kind {kind!r} has no parameter {key!r}{suggest(key, names)}; "
                              f"parameters: {', '.join(names)}")
    return klass(**params)


def minimum_runs(kind: str, d: int) -> int:
    """Fewest training runs a *kind* accepts for *d* design variables.

    ``linear``: d + 1; ``quadratic``: (d + 1)(d + 2)/2 (703 for d = 36);
    ``kriging``: d + 1; ``neural``: 10.
    """
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 1:
        raise ConfigError(f"minimum_runs: d must be a positive integer (number of design variables), got {d!r}")
    return int(surrogate_class(kind, where="minimum_runs")._minimum_runs(int(d)))


def _too_few_message(kind: str, d: int, need: int, got: int) -> str:
    others = ", ".join(k for k in KINDS if k != kind and surrogate_class(k)._minimum_runs(d) <= got)
    fix = f"run more designs or use {others}" if others else "run more designs"
    return (f"too few runs for a {kind} fit: d={d} variables need at least {need} runs, got {got}; {fix}")


def load_surrogate(directory: str | Path) -> Surrogate:
    """Read a surrogate of any kind written by :meth:`Surrogate.save`."""
    return Surrogate.load(directory)
