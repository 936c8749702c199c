"""Compare surrogate kinds on a validation set, choose one per output, keep the chosen set.

:func:`compare_surrogates` fits each kind on the training runs, measures it on
designs it did not see (the seed paper's Tab. 9: mean and standard deviation
of the absolute percentage error, here also per output, with the maximum, R²
and a cross-validated coefficient of prognosis) and returns a frozen
:class:`SurrogateComparison`. Its :meth:`~SurrogateComparison.choose_per_output`
picks the kind with the lowest mean validation error for each output, and
:meth:`~SurrogateComparison.surrogate_set` wraps the choice in a
:class:`SurrogateSet`, which predicts every output from its chosen surrogate in
chunks (bounded memory) and saves as ``.npz`` + ``.json``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ConfigError, NotFittedError, suggest
from ..progress import track
from .base import KINDS, Surrogate, _as_2d, _check_finite, load_surrogate, make_surrogate, read_header, surrogate_class
from .metrics import kfold_predictions, r2_score, validation_errors

__all__ = ["compare_surrogates", "SurrogateComparison", "SurrogateSet", "KIND_LABELS"]

#: Row labels of the validation table (the seed paper's Tab. 9 wording).
KIND_LABELS = {"linear": "Linear", "quadratic": "Quadratic LS", "kriging": "Kriging", "neural": "Neural net"}

_SUMMARY_COLUMNS = ["mean_abs_err", "std_abs_err", "max_abs_err", "r2", "cop", "fit_time_s"]
_PER_OUTPUT_COLUMNS = ["measure", "mean_abs_err", "std_abs_err", "max_abs_err", "r2", "cop"]


@dataclass(frozen=True, eq=False)  # holds DataFrames and arrays: compared by identity
class SurrogateComparison:
    """Validation of several surrogate kinds on the same runs.

    Errors are absolute and in percent: of each value (``"relative"``) or of
    the output's training range (``"range"``), per output as in ``measures``.

    Attributes
    ----------
    kinds : tuple of str
        Kinds that were fitted (a kind that could not be fitted is in ``failed``).
    output_names : tuple of str
    measures : tuple of str
        Error measure of each output, ``"relative"`` or ``"range"``.
    summary : pandas.DataFrame
        One row per kind: ``mean_abs_err``, ``std_abs_err``, ``max_abs_err``
        (pooled over every validation design and output), ``r2`` and ``cop``
        (means over the outputs), ``fit_time_s``.
    per_output : pandas.DataFrame
        Index (output, kind); columns ``measure``, ``mean_abs_err``,
        ``std_abs_err``, ``max_abs_err``, ``r2``, ``cop``.
    errors : Mapping of str to ndarray of shape (n_validation, n_outputs)
        Absolute errors (percent) of each kind.
    surrogates : Mapping of str to Surrogate
        Each kind fitted on all training runs.
    failed : Mapping of str to str
        Kind -> why it could not be fitted (e.g. too few runs for a quadratic).
    notes : Mapping of str to str
        Kind -> why its CoP is missing, where it is.
    n_train, n_validation, cv_folds : int
    """

    kinds: tuple[str, ...]
    output_names: tuple[str, ...]
    measures: tuple[str, ...]
    summary: pd.DataFrame
    per_output: pd.DataFrame
    errors: Mapping[str, np.ndarray]
    surrogates: Mapping[str, Surrogate]
    failed: Mapping[str, str] = field(default_factory=dict)
    notes: Mapping[str, str] = field(default_factory=dict)
    n_train: int = 0
    n_validation: int = 0
    cv_folds: int = 0

    def choose_per_output(self) -> tuple[str, ...]:
        """The kind with the lowest mean validation error for each output.

        Ties go to the kind listed first (the simpler one in the default order).

        Returns
        -------
        kinds : tuple of str of length n_outputs
        """
        if not self.kinds:
            raise ConfigError("SurrogateComparison.choose_per_output: no kind could be fitted: "
                              + "; ".join(f"{k}: {m}" for k, m in self.failed.items()))
        means = np.array([self.errors[k].mean(axis=0) for k in self.kinds])  # (n_kinds, n_outputs)
        means = np.where(np.isfinite(means), means, np.inf)
        return tuple(self.kinds[i] for i in np.argmin(means, axis=0))

    def surrogate_set(self, choice: Sequence[str] | None = None) -> SurrogateSet:
        """A :class:`SurrogateSet` of *choice* (default :meth:`choose_per_output`)."""
        choice = self.choose_per_output() if choice is None else tuple(choice)
        if len(choice) != len(self.output_names):
            raise ConfigError(f"SurrogateComparison.surrogate_set: choice must name one kind per output "
                              f"({len(self.output_names)}), got {len(choice)}")
        for kind in choice:
            if kind not in self.surrogates:
                raise ConfigError(f"SurrogateComparison.surrogate_set: kind {kind!r} was not fitted; "
                                  f"fitted: {', '.join(self.kinds)}")
        return SurrogateSet.from_choice(self.surrogates, choice, names=self.output_names)

    def to_text(self, *, per_output: bool = True) -> str:
        """The validation table, laid out like the seed paper's Tab. 9 (and per output)."""
        lines = [f"Validation on {self.n_validation} designs not used in training "
                 f"({self.n_train} training runs, {len(self.output_names)} outputs); "
                 f"absolute errors in %, pooled over all outputs"]
        n_range = sum(m == "range" for m in self.measures)
        if n_range:
            lines.append(f"({n_range} output(s) near zero measured in % of their training range, "
                         f"the others in % of each value)")
        cop_head = f"CoP ({self.cv_folds}-fold)" if self.cv_folds else "CoP"
        width = max([len(KIND_LABELS.get(k, k)) for k in (*self.kinds, *self.failed)] + [14])
        lines.append("")
        lines.append(f"{'':<{width}}  {'Mean ABS Err.':>13}  {'Std ABS Err.':>12}  {'Max ABS Err.':>12}  "
                     f"{'R²':>6}  {cop_head:>12}  {'Fit [s]':>8}")
        for kind in self.kinds:
            row = self.summary.loc[kind]
            lines.append(f"{KIND_LABELS.get(kind, kind):<{width}}  {_pct(row.mean_abs_err):>13}  "
                         f"{_pct(row.std_abs_err):>12}  {_pct(row.max_abs_err):>12}  {_num(row.r2):>6}  "
                         f"{_num(row.cop):>12}  {row.fit_time_s:>8.2f}")
        for kind, msg in self.failed.items():
            lines.append(f"{KIND_LABELS.get(kind, kind):<{width}}  not fitted: {msg}")
        if per_output and self.kinds:
            chosen = self.choose_per_output()
            name_w = max([len(n) for n in self.output_names] + [6])
            col_w = max([len(KIND_LABELS.get(k, k)) for k in self.kinds] + [8])
            lines.append("")
            lines.append("Mean ABS Err. per output (* lowest, the chosen kind)")
            lines.append(f"{'Output':<{name_w}}  {'Measure':<8}  "
                         + "  ".join(f"{KIND_LABELS.get(k, k):>{col_w}}" for k in self.kinds))
            for j, name in enumerate(self.output_names):
                cells = []
                for kind in self.kinds:
                    text = _pct(self.errors[kind][:, j].mean()) + ("*" if kind == chosen[j] else " ")
                    cells.append(f"{text:>{col_w}}")
                lines.append(f"{name:<{name_w}}  {self.measures[j]:<8}  " + "  ".join(cells))
            chosen_err = np.concatenate([self.errors[kind][:, j] for j, kind in enumerate(chosen)])
            lines.append(f"Chosen kind per output: mean ABS err {_pct(chosen_err.mean())}, "
                         f"std {_pct(chosen_err.std())}, max {_pct(chosen_err.max())}")
        for kind, msg in self.notes.items():
            lines.append(f"note: {KIND_LABELS.get(kind, kind)}: {msg}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()


def _pct(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.1f}%" if v >= 10 else f"{v:.2f}%"


def _num(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.3f}"


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.flags.writeable = False
    return a


def compare_surrogates(X_train: Any, Y_train: Any, X_val: Any, Y_val: Any, *,
                       kinds: Sequence[str] = KINDS, params: Mapping[str, Mapping[str, Any]] | None = None,
                       names: Sequence[str] | None = None, lower: Any = None, upper: Any = None,
                       measure: str | Sequence[str] = "auto", threshold: float = 0.01, cv_folds: int = 5,
                       rng: int | np.random.Generator | None = None) -> SurrogateComparison:
    """Fit each surrogate kind and validate it on designs it did not see.

    Parameters
    ----------
    X_train : array-like of shape (n_train, n_vars)
        Training designs (successful runs only), in the variables' units.
    Y_train : array-like of shape (n_train, n_outputs)
    X_val : array-like of shape (n_validation, n_vars)
        Validation designs, not in the training set (the paper used 100).
    Y_val : array-like of shape (n_validation, n_outputs)
    kinds : sequence of str
        Kinds to compare, default all: linear, quadratic, kriging, neural.
    params : mapping of kind to mapping, optional
        Hyper-parameters per kind, e.g. ``{"neural": {"n_ensemble": 5}}``.
    names : sequence of str, optional
        Output names (default ``y0``, ``y1``, ...).
    lower, upper : array-like of shape (n_vars,), optional
        Design-space bounds (default: min/max of ``X_train``).
    measure : {"auto", "relative", "range"} or sequence of them
        Error measure; ``"auto"`` uses the range-normalised error for outputs
        whose ``min |y|`` on the validation set is below ``threshold`` times
        their training range (see :mod:`chassisopt.surrogates.metrics`).
    threshold : float
        See ``measure``.
    cv_folds : int
        Folds of the cross-validation behind the CoP (0: no CoP). Kriging
        folds reuse the hyper-parameters of the full fit.
    rng : None, int or numpy.random.Generator, keyword-only
        Seeds the kinds' ``random_state`` (where ``params`` gives none) and
        the folds.

    Returns
    -------
    SurrogateComparison
        A kind that cannot be fitted (too few runs for a quadratic, ...) is
        recorded in ``failed``; it does not stop the comparison.
    """
    where = "compare_surrogates"
    X_train = _as_2d(where, "X_train", X_train, columns="n_vars")
    X_val = _as_2d(where, "X_val", X_val, columns="n_vars")
    Y_train = _as_2d(where, "Y_train", Y_train, columns="n_outputs", allow_1d=True)
    Y_val = _as_2d(where, "Y_val", Y_val, columns="n_outputs", allow_1d=True)
    if X_train.shape[0] != Y_train.shape[0] or X_val.shape[0] != Y_val.shape[0]:
        raise ConfigError(f"{where}: X and Y must have the same rows; got X_train {X_train.shape}, "
                          f"Y_train {Y_train.shape}, X_val {X_val.shape}, Y_val {Y_val.shape}")
    if X_val.shape[1] != X_train.shape[1] or Y_val.shape[1] != Y_train.shape[1]:
        raise ConfigError(f"{where}: validation columns must match training columns; got X_train "
                          f"{X_train.shape}, X_val {X_val.shape}, Y_train {Y_train.shape}, Y_val {Y_val.shape}")
    for name, arr in (("X_train", X_train), ("Y_train", Y_train), ("X_val", X_val), ("Y_val", Y_val)):
        _check_finite(where, name, arr, fix="remove the failed runs (rows)")
    k = Y_train.shape[1]
    if names is None:
        names = tuple(f"y{j}" for j in range(k))
    names = tuple(str(n) for n in names)
    if len(names) != k:
        raise ConfigError(f"{where}: names must give one name per output ({k}), got {len(names)}")
    kinds = tuple(kinds)
    if not kinds:
        raise ConfigError(f"{where}: kinds must name at least one of {', '.join(KINDS)}")
    for kind in kinds:
        surrogate_class(kind, where=f"{where}: kinds")
    params = dict(params or {})
    for kind in params:
        if kind not in kinds:
            raise ConfigError(f"{where}: params names kind {kind!r}, which is not in kinds "
                              f"({', '.join(kinds)}){suggest(kind, kinds)}")
    if isinstance(cv_folds, bool) or not isinstance(cv_folds, (int, np.integer)) or cv_folds < 0 or cv_folds == 1:
        raise ConfigError(f"{where}: cv_folds must be 0 (no CoP) or an integer >= 2, got {cv_folds!r}")

    gen = np.random.default_rng(rng)
    seeds = {kind: int(s) for kind, s in zip(kinds, gen.integers(0, 2**31 - 1, size=len(kinds)))}
    fold_seed = int(gen.integers(0, 2**31 - 1))
    lo = X_train.min(axis=0) if lower is None else lower
    hi = X_train.max(axis=0) if upper is None else upper
    y_range = Y_train.max(axis=0) - Y_train.min(axis=0)

    fitted: dict[str, Surrogate] = {}
    errors: dict[str, np.ndarray] = {}
    failed: dict[str, str] = {}
    notes: dict[str, str] = {}
    summary_rows, per_rows = [], []
    measures: tuple[str, ...] | None = None
    for kind in track("fit", kinds, unit="surrogate kinds"):
        kw = dict(params.get(kind, {}))
        klass = surrogate_class(kind)
        if "random_state" in klass._param_names() and kw.get("random_state") is None:
            kw["random_state"] = seeds[kind]
        try:
            sur = make_surrogate(kind, **kw)
            t0 = time.perf_counter()
            sur.fit(X_train, Y_train, lower=lo, upper=hi)
            fit_time = time.perf_counter() - t0
        except ConfigError as exc:
            failed[kind] = str(exc)
            continue
        pred = sur.predict(X_val)
        err, measures = validation_errors(Y_val, pred, y_range=y_range, measure=measure, threshold=threshold)
        r2 = r2_score(Y_val, pred)
        cop = np.full(k, np.nan)
        if cv_folds:
            try:
                Y_cv = kfold_predictions(sur, X_train, Y_train, n_folds=int(cv_folds), lower=lo, upper=hi,
                                         rng=fold_seed)
                cop = r2_score(Y_train, Y_cv)
            except ConfigError as exc:
                notes[kind] = f"no CoP: {exc}"
        fitted[kind] = sur
        errors[kind] = _readonly(err)
        summary_rows.append({"kind": kind, "mean_abs_err": float(err.mean()), "std_abs_err": float(err.std()),
                             "max_abs_err": float(err.max()), "r2": float(np.nanmean(r2)) if np.isfinite(r2).any()
                             else np.nan, "cop": float(np.nanmean(cop)) if np.isfinite(cop).any() else np.nan,
                             "fit_time_s": fit_time})
        for j, name in enumerate(names):
            per_rows.append({"output": name, "kind": kind, "measure": measures[j],
                             "mean_abs_err": float(err[:, j].mean()), "std_abs_err": float(err[:, j].std()),
                             "max_abs_err": float(err[:, j].max()), "r2": float(r2[j]), "cop": float(cop[j])})
    if measures is None:  # nothing fitted: still say which measure each output would have used
        _, measures = validation_errors(Y_val, Y_val, y_range=np.where(y_range > 0, y_range, 1.0),
                                        measure=measure, threshold=threshold)
    summary = pd.DataFrame(summary_rows, columns=["kind", *_SUMMARY_COLUMNS]).set_index("kind")
    per_output = pd.DataFrame(per_rows, columns=["output", "kind", *_PER_OUTPUT_COLUMNS])
    per_output = per_output.set_index(["output", "kind"])
    return SurrogateComparison(
        kinds=tuple(fitted), output_names=names, measures=tuple(measures), summary=summary,
        per_output=per_output, errors=MappingProxyType(errors), surrogates=MappingProxyType(fitted),
        failed=MappingProxyType(failed), notes=MappingProxyType(notes), n_train=X_train.shape[0],
        n_validation=X_val.shape[0], cv_folds=int(cv_folds))


# --------------------------------------------------------------------------- the chosen set
_SET_JSON = "surrogate_set.json"
_SET_FORMAT = "chassisopt.surrogate_set"
_SET_VERSION = 1


class SurrogateSet:
    """The surrogate chosen for each output, behind one ``predict``.

    Holds one fitted surrogate per kind (each predicting all its outputs) and
    a column map: output ``j`` is column ``columns[j][1]`` of the surrogate
    ``columns[j][0]``.

    Parameters
    ----------
    surrogates : mapping of str to Surrogate
        Fitted surrogates by key (usually the kind); all on the same variables.
    columns : sequence of (str, int)
        For each output, the key of its surrogate and the column in it.
    names : sequence of str, optional
        Output names.

    Attributes
    ----------
    n_features_in_ : int
    n_outputs_ : int
    """

    def __init__(self, surrogates: Mapping[str, Surrogate], columns: Sequence[tuple[str, int]], *,
                 names: Sequence[str] | None = None) -> None:
        where = "SurrogateSet"
        columns = [(str(key), int(col)) for key, col in columns]
        if not columns:
            raise ConfigError(f"{where}: columns must map at least one output, got none")
        used = {key for key, _ in columns}
        for key in used:
            if key not in surrogates:
                raise ConfigError(f"{where}: columns name surrogate {key!r}, which is not in surrogates "
                                  f"({', '.join(surrogates)}){suggest(key, surrogates)}")
        members = {key: surrogates[key] for key in surrogates if key in used}
        d = None
        for key, sur in members.items():
            if not isinstance(sur, Surrogate):
                raise ConfigError(f"{where}: surrogates[{key!r}] must be a Surrogate, got {type(sur).__name__}")
            if not sur.is_fitted:
                raise NotFittedError(f"{where}: surrogates[{key!r}] ({type(sur).__name__}) is not fitted yet")
            if d is None:
                d = sur.n_features_in_
            elif sur.n_features_in_ != d:
                raise ConfigError(f"{where}: surrogates[{key!r}] has {sur.n_features_in_} design variables, "
                                  f"expected {d} like the others")
        for j, (key, col) in enumerate(columns):
            if not 0 <= col < members[key].n_outputs_:
                raise ConfigError(f"{where}: columns[{j}] = ({key!r}, {col}) is outside the "
                                  f"{members[key].n_outputs_} outputs of that surrogate")
        names = tuple(f"y{j}" for j in range(len(columns))) if names is None else tuple(map(str, names))
        if len(names) != len(columns):
            raise ConfigError(f"{where}: names must give one name per output ({len(columns)}), got {len(names)}")
        self.surrogates: Mapping[str, Surrogate] = MappingProxyType(members)
        self.columns: tuple[tuple[str, int], ...] = tuple(columns)
        self.names: tuple[str, ...] = names
        self.n_features_in_ = int(d)
        self.n_outputs_ = len(columns)

    @classmethod
    def from_choice(cls, surrogates: Mapping[str, Surrogate], choice: Sequence[str], *,
                    names: Sequence[str] | None = None) -> SurrogateSet:
        """Output ``j`` from column ``j`` of ``surrogates[choice[j]]`` (surrogates fitted on the same outputs)."""
        return cls(surrogates, [(kind, j) for j, kind in enumerate(choice)], names=names)

    @property
    def choice(self) -> tuple[str, ...]:
        """Key of the surrogate behind each output."""
        return tuple(key for key, _ in self.columns)

    def __repr__(self) -> str:
        counts = {key: self.choice.count(key) for key in self.surrogates}
        return f"SurrogateSet({self.n_outputs_} outputs: " + ", ".join(f"{k} x{c}" for k, c in counts.items()) + ")"

    def predict(self, X: Any, *, chunk_size: int = 65536, return_std: bool = False,
                outputs: Sequence[int] | None = None) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Predict every output (or those at positions *outputs*, in that order) from its chosen surrogate.

        Parameters
        ----------
        X : array-like of shape (n_designs, n_vars)
            Candidates in the variables' units.
        chunk_size : int
            Designs predicted at once; memory stays bounded for 10^6..10^7
            candidates.
        return_std : bool
            Also return the predictive std (every chosen surrogate must have one).
        outputs : sequence of int, optional
            Positions of the outputs to predict; the surrogates behind the others
            are not called (see :meth:`output_stages`).

        Returns
        -------
        Y : ndarray of shape (n_designs, n_outputs)
            Or (n_designs, len(outputs)).
        std : ndarray of shape (n_designs, n_outputs), only with ``return_std``
        """
        where = "SurrogateSet.predict"
        X = _as_2d(where, "X", X, columns="n_vars")
        if X.shape[1] != self.n_features_in_:
            raise ConfigError(f"{where}: X has {X.shape[1]} columns (design variables), expected {self.n_features_in_}")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
            raise ConfigError(f"{where}: chunk_size must be a positive integer, got {chunk_size!r}")
        if return_std:
            for key, sur in self.surrogates.items():
                if not sur._std_available():
                    raise ConfigError(f"{where}: return_std=True, but surrogate {key!r} has no std "
                                      f"({sur._std_unavailable_reason()})")
        wanted = self._positions(where, outputs)
        n = X.shape[0]
        out = np.empty((n, len(wanted)))
        std = np.empty((n, len(wanted))) if return_std else None
        plan = []
        for key, sur in self.surrogates.items():
            targets = np.array([t for t, j in enumerate(wanted) if self.columns[j][0] == key], dtype=np.intp)
            if targets.size:
                sources = np.array([self.columns[wanted[t]][1] for t in targets], dtype=np.intp)
                # all of a surrogate's outputs at once unless only some are asked for
                whole = outputs is None and len(sources) == sur.n_outputs_ and (sources == np.arange(len(sources))).all()
                plan.append((sur, targets, None if whole else sources))
        for start in range(0, n, int(chunk_size)):
            stop = min(n, start + int(chunk_size))
            for sur, targets, sources in plan:
                if return_std:
                    m, s = sur.predict(X[start:stop], return_std=True, outputs=sources)
                    std[start:stop, targets] = s
                else:
                    m = sur.predict(X[start:stop], outputs=sources)
                out[start:stop, targets] = m
        return (out, std) if return_std else out

    def _positions(self, where: str, outputs: Sequence[int] | None) -> list[int]:
        if outputs is None:
            return list(range(self.n_outputs_))
        wanted = [int(j) for j in outputs]
        for j in wanted:
            if not 0 <= j < self.n_outputs_:
                raise ConfigError(f"{where}: outputs holds {j}, outside the {self.n_outputs_} outputs")
        return wanted

    def output_stages(self) -> list[list[int]]:
        """The outputs (by position) in groups that :meth:`predict` computes apart, cheapest first.

        One group per surrogate, or per hyper-parameter group of a kriging; ordered by
        the kinds' ``prediction_cost``. A search that drops candidates as soon as a
        constraint fails predicts the groups in this order.
        """
        stages = []
        for rank, (key, sur) in enumerate(self.surrogates.items()):
            for group in sur.output_groups():
                members = [j for j, (k, c) in enumerate(self.columns) if k == key and c in group]
                if members:
                    stages.append((type(sur).prediction_cost, rank, members))
        return [members for _, _, members in sorted(stages, key=lambda t: (t[0], t[1]))]

    def gradient(self, X: Any, *, outputs: Sequence[int] | None = None) -> np.ndarray:
        """``∂y_j/∂x_i`` of every output (or of *outputs*, by position) from its chosen surrogate.

        Returns
        -------
        ndarray of shape (n_designs, n_outputs, n_vars)
            See :meth:`Surrogate.gradient`.
        """
        where = "SurrogateSet.gradient"
        X = _as_2d(where, "X", X, columns="n_vars")
        if X.shape[1] != self.n_features_in_:
            raise ConfigError(f"{where}: X has {X.shape[1]} columns (design variables), expected {self.n_features_in_}")
        wanted = self._positions(where, outputs)
        out = np.empty((X.shape[0], len(wanted), X.shape[1]))
        for key, sur in self.surrogates.items():
            targets = [t for t, j in enumerate(wanted) if self.columns[j][0] == key]
            if targets:
                sources = [self.columns[wanted[t]][1] for t in targets]
                out[:, targets, :] = sur.gradient(X)[:, sources, :]
        return out

    def save(self, directory: str | Path) -> Path:
        """Write ``surrogate_set.json`` and one sub-folder (``.npz`` + ``.json``) per surrogate."""
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        members = {}
        for i, (key, sur) in enumerate(self.surrogates.items()):
            sub = f"{i:02d}_{key}" if key.isidentifier() else f"{i:02d}"
            sur.save(folder / sub)
            members[key] = sub
        meta = {"format": _SET_FORMAT, "format_version": _SET_VERSION, "names": list(self.names),
                "columns": [[k, c] for k, c in self.columns], "members": members,
                "n_features_in": self.n_features_in_}
        (folder / _SET_JSON).write_text(json.dumps(meta, indent=2) + "\n")
        return folder

    @classmethod
    def load(cls, directory: str | Path) -> SurrogateSet:
        """Read a set written by :meth:`save`."""
        folder = Path(directory)
        where = f"SurrogateSet.load({str(folder)!r})"
        meta = read_header(folder / _SET_JSON, where, _SET_FORMAT, _SET_VERSION, "surrogate set", "SurrogateSet.save")
        members = {key: load_surrogate(folder / sub) for key, sub in meta["members"].items()}
        return cls(members, [tuple(c) for c in meta["columns"]], names=meta["names"])

