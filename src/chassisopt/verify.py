"""Verification of the surrogate Pareto set by the exact model (seed §8, Fig. 7).

:func:`select_for_verification` picks up to N designs that cover the front;
:func:`compare_verified` puts the predicted and exact values side by side and
tells how many predicted-Pareto designs stay non-dominated among the verified
ones. The exact runs themselves go through :func:`chassisopt.simulate.simulate`
like every other exact run, so they are stored, resumable and failure-tolerant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .objectives import Constraint, feasible
from .pareto import nondominated
from .records import VerificationErrors, VerifyRecord
from .surrogates.metrics import choose_measures

__all__ = ["select_for_verification", "Verification", "compare_verified", "percent_error", "verify_front",
           "front_sentence", "constraint_misses", "constraint_sentence"]


def select_for_verification(F: np.ndarray, max_designs: int, *, preferred: np.ndarray | None = None,
                            share: float = 0.5) -> np.ndarray:
    """Rows of a front to verify: all of them, or *max_designs* spread over it.

    Farthest-point sampling in objectives normalised to [0, 1]: it starts with
    the best design of every objective (the front's extremes) and then keeps
    adding the design farthest from those already chosen. Deterministic.

    Parameters
    ----------
    F : ndarray of shape (n_front, n_objectives)
    max_designs : int
    preferred : ndarray of shape (n_front,) of bool, optional
        Designs to spend a *share* of the budget on first (e.g. those predicted
        to improve on the reference in every objective), spread over
        themselves; the rest covers the whole front.
    share : float
        Part of the budget for the preferred designs, in [0, 1].

    Returns
    -------
    rows : ndarray of int, sorted
    """
    F = np.asarray(F, dtype=float)
    n = F.shape[0]
    if max_designs < 1:
        raise ConfigError(f"verify.max_designs: must be a positive integer, got {max_designs!r}")
    if n <= max_designs:
        return np.arange(n)
    n_first = int(round(share * max_designs))
    if preferred is not None and preferred.any() and not preferred.all() and n_first > 0:
        inner = np.flatnonzero(preferred)
        first = inner[select_for_verification(F[inner], n_first)]
        if len(first) >= max_designs:
            return np.sort(first)
        rest = np.setdiff1d(np.arange(n), first)
        second = rest[select_for_verification(F[rest], max_designs - len(first))]
        return np.sort(np.concatenate([first, second]))
    lo, hi = F.min(axis=0), F.max(axis=0)
    N = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    chosen: list[int] = []
    for j in range(F.shape[1]):
        i = int(np.argmin(N[:, j]))
        if i not in chosen:
            chosen.append(i)
        if len(chosen) == max_designs:
            return np.sort(np.array(chosen))
    dist = np.full(n, np.inf)
    for i in chosen:
        dist = np.minimum(dist, np.sqrt(((N - N[i]) ** 2).sum(axis=1)))
    while len(chosen) < max_designs:
        i = int(np.argmax(dist))
        chosen.append(i)
        dist = np.minimum(dist, np.sqrt(((N - N[i]) ** 2).sum(axis=1)))
    return np.sort(np.array(chosen))


def percent_error(predicted: np.ndarray, exact: np.ndarray, *, scale: np.ndarray | None = None) -> np.ndarray:
    """|predicted − exact| in % of |exact|, or of *scale* (per column) where given."""
    denom = np.abs(exact) if scale is None else np.broadcast_to(scale, exact.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 100.0 * np.abs(predicted - exact) / denom


@dataclass(frozen=True)
class Verification(VerificationErrors):
    """Predicted against exact values of the verified designs.

    Attributes
    ----------
    names : tuple of str
        Index names (columns).
    mean_error, max_error : ndarray of shape (n_indexes,)
        Mean and max |%err| per index over the verified designs that succeeded.
    ok : ndarray of shape (n_designs,) of bool
        Exact run succeeded.
    still_nondominated : float
        Fraction of the verified (ok) designs that are non-dominated among the
        verified designs on their exact objectives.
    front : ndarray of shape (n_designs,) of bool
        The verified front: ok and non-dominated on exact objectives.
    """

    names: tuple[str, ...]
    mean_error: np.ndarray
    max_error: np.ndarray
    ok: np.ndarray
    still_nondominated: float
    front: np.ndarray

    def to_text(self) -> str:
        lines = [f"verified {int(self.ok.sum())} designs: mean |%err| {self.overall_mean_error:.2f} %, "
                 f"max {self.overall_max_error:.2f} %; {100 * self.still_nondominated:.0f} % stay non-dominated "
                 f"on the exact values ({int(self.front.sum())} on the verified front)"]
        for n, m, x in zip(self.names, self.mean_error, self.max_error):
            lines.append(f"  {n:<40s} mean {m:6.2f} %   max {x:6.2f} %")
        return "\n".join(lines)


def compare_verified(Y_pred: np.ndarray, Y_exact: np.ndarray, ok: np.ndarray, names: Sequence[str],
                     F_exact: np.ndarray, *, scale: np.ndarray | None = None) -> Verification:
    """Agreement of predictions with exact runs.

    Parameters
    ----------
    Y_pred, Y_exact : ndarray of shape (n_designs, n_indexes)
    ok : ndarray of shape (n_designs,) of bool
    F_exact : ndarray of shape (n_designs, n_objectives)
        Oriented exact objectives of the same designs.
    scale : ndarray of shape (n_indexes,), optional
        Per-index denominators for a range-normalised error (indexes near zero).
    """
    ok = np.asarray(ok, dtype=bool)
    err = percent_error(Y_pred[ok], Y_exact[ok], scale=scale)
    mean = np.nanmean(err, axis=0) if ok.any() else np.full(len(names), np.nan)
    mx = np.nanmax(err, axis=0) if ok.any() else np.full(len(names), np.nan)
    front = _nondominated_among(F_exact, ok)
    frac = float(front.sum() / ok.sum()) if ok.any() else 0.0
    return Verification(tuple(names), mean, mx, ok, frac, front)


def _nondominated_among(F: np.ndarray, among: np.ndarray) -> np.ndarray:
    """Rows of *F* non-dominated among the rows *among* marks (a mask), False elsewhere."""
    front = np.zeros(len(among), dtype=bool)
    if among.any():
        front[np.flatnonzero(among)] = nondominated(F[among], keep_duplicates=True)
    return front


def constraint_misses(constraints: Sequence[Constraint], X: np.ndarray, Y: np.ndarray, names: Sequence[str],
                      variables: Sequence[str], ok: np.ndarray) -> dict[str, dict[str, float]]:
    """The constraints the exact values of the designs that ran miss: per constraint, how many designs
    miss it and by how much at worst (in the index's unit and in % of its threshold), most missed first."""
    out = {}
    for c in constraints:
        col = Y[:, list(names).index(c.name)] if c.name in names else X[:, list(variables).index(c.name)]
        v = c.violation(col[ok])
        missed = v > 0
        if missed.any():
            limit = c.max if c.max is not None and (c.min is None or np.nanmax(col[ok]) > c.max) else c.min
            worst = float(v[missed].max())
            out[c.name] = {"designs": int(missed.sum()), "worst": worst,
                           "worst_pct": 100.0 * worst / abs(limit) if limit else float("nan")}
    return dict(sorted(out.items(), key=lambda kv: -kv[1]["designs"]))


def constraint_sentence(record: VerifyRecord) -> str:
    """The verification's constraint check in one sentence: how many meet every constraint, which miss most."""
    if record.n_feasible is None:
        return "the constraints were not checked on the exact values (a study verified by an earlier version)"
    text = (f"{record.n_feasible} of {record.n_ok} verified designs that ran meet every constraint on their "
            "exact values")
    if record.constraint_misses:
        worst = [f"{name} ({m['designs']} design{'s' if m['designs'] != 1 else ''}, worst by {m['worst']:.3g}"
                 + (f" = {m['worst_pct']:.1f} % of its threshold)" if m["worst_pct"] == m["worst_pct"] else ")")
                 for name, m in list(record.constraint_misses.items())[:5]]
        text += "; missed most: " + ", ".join(worst)
    return text


def front_sentence(record: VerifyRecord) -> str:
    """How the verified designs stand on their exact values: non-dominated, and on the verified front."""
    text = (f"{100 * record.still_nondominated:.0f} % stay non-dominated on their exact values, constraints "
            f"aside; {record.n_front} on the verified front")
    if record.n_feasible is not None and record.n_feasible < record.n_ok:
        text += f" (non-dominated among the {record.n_feasible} that meet every constraint)"
    return text


def verify_front(rows: np.ndarray, X: np.ndarray, Y_pred: np.ndarray, Y_exact: np.ndarray, ok: np.ndarray,
                 names: Sequence[str], F_exact: np.ndarray, Y_train: np.ndarray,
                 failures: Sequence[str] = (), constraints: Sequence[Constraint] = (),
                 variables: Sequence[str] = ()) -> VerifyRecord:
    """The ``verify`` stage: predicted against exact values of the verified front designs.

    Errors are in % of the exact value, except for an index that approaches zero on the
    verified designs (``min |y| < 1 %`` of its spread over the training runs), whose
    errors are in % of that spread: the validation's own rule
    (:func:`chassisopt.surrogates.metrics.choose_measures`).

    Parameters
    ----------
    rows : ndarray of shape (n,)
        Rows of the search front that were verified.
    X : ndarray of shape (n, n_vars)
    Y_pred, Y_exact : ndarray of shape (n, len(names))
    ok : ndarray of shape (n,), bool
        Exact runs that succeeded.
    F_exact : ndarray of shape (n, n_objectives)
        Oriented objectives of the exact values.
    Y_train : ndarray of shape (n_train, len(names))
        The training runs, for the spread of each index.
    failures : sequence of str
        Messages of the failed exact runs (the first 20 are kept).
    constraints, variables : sequence
        The study's constraints and the names of the columns of *X*: the record counts
        the verified designs that meet every constraint on their exact values and names
        the constraints missed (:func:`constraint_misses`).
    """
    spread = Y_train.max(axis=0) - Y_train.min(axis=0) if len(Y_train) else np.ones(len(names))
    near_zero = np.array([m == "range" for m in choose_measures(Y_exact[ok], spread)]) if ok.any() \
        else np.zeros(len(names), bool)
    scale = np.where(near_zero, spread, np.abs(Y_exact))[ok] if near_zero.any() else None
    ver = compare_verified(Y_pred, Y_exact, ok, names, F_exact, scale=scale)
    meets = feasible(constraints, X, Y_exact, names, variables, ok)
    # the verified front: non-dominated among the designs that meet every constraint, as the infill
    # rounds and the decision take it (a design that misses one is on no front an engineer chooses from)
    front = _nondominated_among(F_exact, meets)
    return VerifyRecord(outputs=list(names), n_verified=int(len(rows)), n_ok=int(ok.sum()),
                        mean_error=ver.mean_error.tolist(), max_error=ver.max_error.tolist(),
                        still_nondominated=ver.still_nondominated, n_front=int(front.sum()),
                        failures=list(failures)[:20],
                        n_feasible=int(meets.sum()),
                        constraint_misses=constraint_misses(constraints, X, Y_exact, names, variables, ok),
                        rows=rows, X=X, Y_pred=Y_pred, Y_exact=Y_exact, ok=ok, front=front)
