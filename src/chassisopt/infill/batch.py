"""What a round runs: the fit functions, the optimistic bound, the local steps and the batch choice."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

from ..errors import ConfigError
from ..objectives import Constraint, Objective, orient
from ..optimise import achievement, reference_directions, refine
from ..pareto import nondominated
from ..space import DesignSpace
from .state import (_EXACT_HV_MAX_OBJECTIVES, _REFERENCE, Aim, FitFunction, InfillState,
                    _normalised_hypervolume)


# ----------------------------------------------------------------------------- fitting
def kriging_fit(space: DesignSpace, **params: Any) -> FitFunction:
    """A fit function for :func:`infill`: kriging of every index, warm-started from the last fit.

    The first fit maximises the likelihood from the default start with
    ``n_restarts`` restarts; each later one starts from the last fit's length
    scales and nuggets without restarts (one L-BFGS-B run).

    The defaults suit the first rounds, where the runs are few for the variables:
    a linear trend, so that the prediction follows the runs' slopes to the box's
    boundary instead of falling back to their mean, and length scales of at most 3
    on the unit cube. With 64 runs in 12 variables the likelihood otherwise sets
    the length scales of most of DTLZ2's distance variables at their bound of 100,
    as if they did not matter, and the rounds do not move them toward the front.
    From twice as many runs as its ``2 d + 1`` terms the trend is pure quadratic
    (``trend="auto"``), so that each variable's curvature toward an optimum inside
    the box is part of the trend. ``benchmarks/bench_method.py`` measures in
    ``docs/guide/performance.md`` what each changed.

    Parameters
    ----------
    space : DesignSpace
        Its bounds scale the inputs.
    **params
        :class:`~chassisopt.surrogates.kriging.KrigingSurrogate` parameters
        (default ``hyperparameters="per_output"``, ``trend="auto"``,
        ``length_scale_bounds=(0.01, 3.0)``, ``random_state=0``).
    """
    from ..surrogates.kriging import KrigingSurrogate

    base = {"hyperparameters": "per_output", "trend": "auto", "length_scale_bounds": (1e-2, 3.0),
            "random_state": 0, **params}

    def fit(X: np.ndarray, Y: np.ndarray, warm: Mapping[str, Any] | None) -> tuple[Any, Mapping[str, Any]]:
        kw = dict(base)
        if kw["trend"] == "auto":
            kw["trend"] = "pure_quadratic" if len(X) >= 2 * (2 * len(space) + 1) else "linear"
        if warm is not None:
            kw.update(length_scale=np.asarray(warm["length_scale"]), n_restarts=0)
        sur = KrigingSurrogate(**kw).fit(X, Y, lower=space.lower, upper=space.upper)
        return sur, {"length_scale": sur.length_scales_.copy()}

    return fit


class _Optimistic:
    """Predicted indexes moved *kappa* standard deviations toward better for each objective."""

    def __init__(self, predictor: Any, index_names: Sequence[str], objectives: Sequence[Objective],
                 kappa: float) -> None:
        self.predictor = predictor
        self.kappa = kappa
        cols = {n: j for j, n in enumerate(index_names)}
        self.moves = [(cols[o.name], o) for o in objectives]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        mean, std = self.predictor.predict(X, return_std=True)
        Y = np.array(mean, dtype=float)
        for j, o in self.moves:
            step = self.kappa * std[:, j]
            if o.sense == "min":
                Y[:, j] = mean[:, j] - step
            elif o.sense == "max":
                Y[:, j] = mean[:, j] + step
            else:  # toward the target, not past it
                Y[:, j] = mean[:, j] - np.clip(mean[:, j] - o.target, -step, step)
        return Y


def _has_std(predictor: Any, X: np.ndarray) -> bool:
    try:
        predictor.predict(X[:1], return_std=True)
    except (ConfigError, TypeError, ValueError):
        return False
    return True


# ----------------------------------------------------------------------------- choosing the batch
def _trusted(U: np.ndarray, front_U: np.ndarray, radius: float, at_least: int) -> np.ndarray:
    """Rows of *U* within *radius* (every variable) of a row of *front_U*; the nearest *at_least* if fewer."""
    if radius >= 1.0 or len(front_U) == 0 or len(U) == 0:
        return np.arange(len(U))
    distance = np.abs(U[:, None, :] - front_U[None, :, :]).max(axis=2).min(axis=1)
    inside = np.flatnonzero(distance <= radius)
    if len(inside) >= min(at_least, len(U)):
        return inside
    return np.sort(np.argsort(distance, kind="stable")[:at_least])


def _choose(pool_U: np.ndarray, pool_N: np.ndarray, first: list[int], front_N: np.ndarray, run_U: np.ndarray,
            n: int, min_spacing: float, cover_N: np.ndarray | None = None) -> list[int]:
    """Greedy batch with design spacing: *first*, then the designs that add the most to the verified front.

    Without *cover_N*, "the most" is the hypervolume added to the verified front and
    the batch. With *cover_N* (points of the predicted front), it is the fall in the
    mean distance from the points of the front that *cover_N* and the verified front
    make together (their non-dominated set) to the nearest of the verified front and
    the batch: an IGD against that front, with the objectives scaled by its ranges.
    The batch fills the front's largest gaps.
    """
    M = pool_N.shape[1]
    chosen: list[int] = []
    placed_U = [run_U]
    placed_N = [front_N]

    def spaced(i: int) -> bool:
        U = np.vstack(placed_U)
        return bool(np.min(np.linalg.norm(U - pool_U[i], axis=1)) >= min_spacing) if len(U) else True

    def place(i: int) -> None:
        chosen.append(i)
        placed_U.append(pool_U[i][None])
        placed_N.append(pool_N[i][None])

    for i in first:
        if len(chosen) < n and spaced(i):
            place(i)
    candidates = np.array([i for i in range(len(pool_U)) if i not in chosen], dtype=int)
    if cover_N is not None and len(cover_N):
        # the front to cover: the predicted and the verified front, the predicted points behind it left out
        R = np.vstack([cover_N, front_N])
        R = R[nondominated(R)]
        lo, hi = R.min(axis=0), R.max(axis=0)
        scale = np.where(hi > lo, hi - lo, 1.0)
        R = (R - lo) / scale
        D = cdist(R, (pool_N - lo) / scale)  # (reference point, pool design)
        current = np.vstack(placed_N)
        gap = cdist(R, (current - lo) / scale).min(axis=1) if len(current) else np.full(len(R), np.inf)
        while len(chosen) < n and candidates.size:
            candidates = candidates[np.array([spaced(i) for i in candidates], bool)]
            if not candidates.size:
                break
            t = int(np.argmin(np.minimum(gap[:, None], D[:, candidates]).mean(axis=0)))
            i = int(candidates[t])
            place(i)
            gap = np.minimum(gap, D[:, i])
            candidates = np.delete(candidates, t)
        return chosen
    while len(chosen) < n and candidates.size:
        current = np.vstack(placed_N)
        ok = np.array([spaced(i) for i in candidates], bool)
        candidates = candidates[ok]
        if not candidates.size:
            break
        score = np.zeros(candidates.size)
        if M <= _EXACT_HV_MAX_OBJECTIVES:
            # only designs no current point dominates can add volume
            P = pool_N[candidates]
            dominated = np.zeros(candidates.size, bool)
            for row in current:
                dominated |= (P >= row).all(axis=1)
            base = _normalised_hypervolume(current) if len(current) else 0.0
            for t in np.flatnonzero(~dominated & (P < _REFERENCE).all(axis=1)):
                score[t] = _normalised_hypervolume(np.vstack([current, P[t][None]])) - base
        if not (score > 0).any():  # spread: the farthest from what is placed, in the objectives
            score = np.min(np.linalg.norm(pool_N[candidates][:, None, :] - current[None, :, :], axis=2), axis=1) \
                if len(current) else np.ones(candidates.size)
        t = int(np.argmax(score))
        place(int(candidates[t]))
        candidates = np.delete(candidates, t)
    return chosen


def _local_share(source_gain: tuple[float, float] | None, per_round: int) -> int:
    """Designs of the batch for the local steps: in proportion to each source's recent gain, a quarter at least."""
    if per_round < 2:
        return per_round
    share = 0.5
    if source_gain is not None and sum(source_gain) > 0:
        share = min(max(source_gain[0] / sum(source_gain), 0.25), 0.75)
    return round(share * per_round)


def _smoothed(previous: tuple[float, float] | None, own: np.ndarray, is_local: np.ndarray) -> tuple[float, float]:
    """Mean own gain per design of each source, exponentially smoothed over the rounds (factor 1/2)."""
    now = [float(own[is_local].mean()) if is_local.any() else None,
           float(own[~is_local].mean()) if (~is_local).any() else None]
    if previous is None:
        return tuple(v if v is not None else 0.0 for v in now)  # type: ignore[return-value]
    return tuple(p if v is None else 0.5 * p + 0.5 * v for p, v in zip(previous, now))  # type: ignore[return-value]


def _local_steps(mean: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
                 objectives: Sequence[Objective], constraints: Sequence[Constraint], state: InfillState,
                 rows: np.ndarray, n: int, radius: float, seed: int) -> np.ndarray:
    """One refinement per direction: from the verified design best toward it, within *radius* of it."""
    if n == 0 or rows.size == 0:
        return np.empty((0, len(space)))
    F = orient(state.Y[rows], index_names, objectives)
    lo, hi = F.min(axis=0), F.max(axis=0)
    scale = np.where(hi > lo, hi - lo, 1.0)
    M = F.shape[1]
    gen = np.random.default_rng(seed)
    W = reference_directions(M, max(M, 8 * n), rng=gen)
    picked = gen.choice(len(W), size=min(n, len(W)), replace=False)
    out = []
    for k in picked:
        # Chebyshev weights 1/w reach the front where it meets the direction w from the ideal point
        w = 1.0 / np.maximum(W[k], 1e-3)
        start = rows[int(np.argmin(achievement(F, lo, scale, w)))]
        r = refine(mean, space, index_names, objectives, constraints, X0=state.X[start][None], reference=lo,
                   scale=scale, weights=w, radius=radius)
        out.append(r.X[0])
    return np.array(out)




def _aimed(bound: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
           objectives: Sequence[Objective], constraints: Sequence[Constraint], state: InfillState,
           rows: np.ndarray, predicted_X: np.ndarray, predicted_F: np.ndarray, n: int, aim: Aim,
           radius: float) -> np.ndarray:
    """Designs where the decision would land: its achievement function minimised on *bound*.

    One start is the predicted front's design best by the aim (moved over the whole
    box); the others are the verified designs best by it, each moved at most
    *radius* (unit cube) in every variable. Constraints hold on the predictor.
    """
    if n == 0:
        return np.empty((0, len(space)))
    starts, radii = [], []
    if len(predicted_X):
        starts.append(predicted_X[int(np.argmin(achievement(predicted_F, aim.reference, aim.scale, aim.weights,
                                                            aim.augment)))])
        radii.append(None)
    if rows.size:
        F = orient(state.Y[rows], index_names, objectives)
        order = rows[np.argsort(achievement(F, aim.reference, aim.scale, aim.weights, aim.augment), kind="stable")]
        for r in order[: n - len(starts)]:
            starts.append(state.X[r])
            radii.append(radius)
    out = []
    for x0, rad in zip(starts, radii):
        r = refine(bound, space, index_names, objectives, constraints, X0=x0[None], reference=aim.reference,
                   scale=aim.scale, weights=aim.weights, radius=rad, augment=aim.augment)
        out.append(r.X[0])
    return np.array(out).reshape(-1, len(space))
