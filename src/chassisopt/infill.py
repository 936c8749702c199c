"""Infill rounds: spend the exact runs where the surrogates' front is wrong or uncertain.

The one-shot method fits the surrogates once and verifies a spread of their
front. Infill rounds instead repeat, until a budget of exact runs is spent or
the predicted and verified fronts agree (:class:`StopCriterion`):

1. fit the surrogates to every successful exact run so far (warm-started from
   the previous round's hyper-parameters where the fit allows it, see
   :func:`kriging_fit`);
2. local steps: for a few directions of the objective space, the verified
   design best toward that direction is moved by
   :func:`chassisopt.optimise.refine` (achievement function, SLSQP) on the
   predicted means, at most ``local_radius`` in every variable, since far from
   the runs the surrogates extrapolate and an optimiser on them chases the
   extrapolation errors to the corners of the box;
3. global search: the Sobol candidate front (:func:`chassisopt.search.search`),
   NSGA-III from it (:func:`chassisopt.optimise.optimise`) on the predicted
   means and, where the surrogates give a standard deviation, on an optimistic
   bound (each objective ``kappa`` standard deviations better), so designs where
   the surrogates are uncertain compete with those predicted good; the balanced
   pick of the predicted front refined toward its ideal point is where the
   decision would land, and goes into the batch;
4. the batch: the local steps and the pick, then greedily the global design
   that adds the most hypervolume to the verified front and the designs
   already picked, with the reference point 1.1 times what the pool and the
   front reach (so that the front's extremes count; farthest-point spread in
   the objectives beyond 4 objectives, where the hypervolume is too costly, or
   when nothing adds any), never closer
   than ``min_spacing`` on the unit cube to a design already run. The split of
   the batch between local steps and global search follows each source's
   recent hypervolume gain per design (between a quarter and three quarters);
5. run the batch exactly, add it, and measure the round: hypervolume of the
   verified front and the verification error of the batch (what the round's
   surrogates predicted for the designs it ran, against the exact values).

A round depends only on the data before it (:class:`InfillState`: arrays, the
normalisation fixed at the start, the seed, the warm-start values, the sources'
gains), so a study can store every state and restart at the next round:
:func:`infill_round` is one round, :func:`infill` the loop, and calling the
rounds one by one gives what the loop gives.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .errors import ConfigError
from .objectives import Constraint, Objective, orient
from .optimise import achievement, optimise, reference_directions, refine
from .pareto import compromise, hypervolume, nondominated
from .search import InfeasibleError, search
from .space import DesignSpace
from .verify import select_for_verification

__all__ = [
    "InfillResult",
    "InfillState",
    "RoundResult",
    "StopCriterion",
    "infill",
    "infill_round",
    "kriging_fit",
    "start_infill",
    "verified_front",
]

#: ``fit(X, Y, warm) -> (predictor, warm)``: ``predictor.predict(X)`` and, where it can,
#: ``predictor.predict(X, return_std=True)``; *warm* is what the next fit starts from (None at first)
FitFunction = Callable[[np.ndarray, np.ndarray, Mapping[str, Any] | None], tuple[Any, Mapping[str, Any] | None]]
#: ``evaluate(X) -> (Y, ok)``: the exact model; rows of ``Y`` where ``ok`` is False are ignored
EvaluateFunction = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

_REFERENCE = 1.1  # hypervolume reference point on objectives normalised to [0, 1] by the initial front
_EXACT_HV_MAX_OBJECTIVES = 4  # beyond: a seeded Monte Carlo estimate of the hypervolume
_MC_POINTS = 20_000
_POOL_PER_DESIGN = 16  # candidates kept per design to choose


@dataclass(frozen=True)
class StopCriterion:
    """When the predicted and verified fronts agree.

    Rounds stop when, over one round, the verified front's hypervolume grows
    by less than *hypervolume_gain* (a share of its value) **and** the batch's
    verification error is below *verification_error* (% of each index's range
    over the exact runs).
    """

    hypervolume_gain: float = 0.005
    verification_error: float = 1.0

    def __post_init__(self) -> None:
        for name in ("hypervolume_gain", "verification_error"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise ConfigError(f"infill.stop.{name}: must be a non-negative number, got {v!r}")


@dataclass(frozen=True)
class InfillState:
    """The data before a round: everything the next round depends on.

    Attributes
    ----------
    X : ndarray of shape (n_runs, n_vars)
        Every exact run so far, in the variables' units.
    Y : ndarray of shape (n_runs, n_indexes)
        Their indexes (NaN on failed rows).
    ok : ndarray of shape (n_runs,) of bool
    rounds_done : int
    n_initial : int
        Runs before the first round.
    lower, upper : ndarray of shape (n_objectives,)
        Normalisation of the oriented objectives, fixed from the initial
        verified front (ideal, nadir), so that hypervolumes compare across rounds.
    hypervolume : float
        Of the verified front on the normalised objectives (reference 1.1).
    seed : int
        Round ``r`` draws from ``default_rng([seed, r])``.
    warm : mapping, optional
        What the last fit returned for the next one to start from.
    source_gain : (float, float), optional
        Smoothed mean hypervolume gain per design of the local steps and of
        the global search in the rounds so far (None before the first round):
        it splits the next batch between them.
    """

    X: np.ndarray
    Y: np.ndarray
    ok: np.ndarray
    rounds_done: int
    n_initial: int
    lower: np.ndarray
    upper: np.ndarray
    hypervolume: float
    seed: int
    warm: Mapping[str, Any] | None = field(default=None, repr=False)
    source_gain: tuple[float, float] | None = None

    @property
    def n_runs(self) -> int:
        return int(self.X.shape[0])


@dataclass(frozen=True)
class RoundResult:
    """One infill round.

    Attributes
    ----------
    round : int
        0 for the first round.
    X_added : ndarray of shape (n_added, n_vars)
        Designs run exactly in this round.
    Y_added : ndarray of shape (n_added, n_indexes)
    ok_added : ndarray of shape (n_added,) of bool
    Y_predicted : ndarray of shape (n_added, n_indexes)
        What the round's surrogates predicted for them.
    n_runs : int
        Exact runs after the round, initial ones included.
    hypervolume : float
        Of the verified front after the round (normalised objectives, reference 1.1).
    hypervolume_gain : float
        Growth over the round as a share of the value before (inf from 0).
    verification_error : float
        Mean |predicted - exact| of the batch, in % of each index's range over the exact runs.
    stop : bool
        The stop criterion holds.
    n_local : int
        Designs of the batch that came from the local steps.
    seconds : float
    fit_seconds, search_seconds : float
        Parts of *seconds*.
    """

    round: int
    X_added: np.ndarray
    Y_added: np.ndarray
    ok_added: np.ndarray
    Y_predicted: np.ndarray
    n_runs: int
    hypervolume: float
    hypervolume_gain: float
    verification_error: float
    stop: bool
    n_local: int
    seconds: float
    fit_seconds: float = 0.0
    search_seconds: float = 0.0

    @property
    def n_added(self) -> int:
        return int(self.X_added.shape[0])

    def to_text(self) -> str:
        return (f"round {self.round}: {self.n_added} designs run ({self.n_runs} in all), verified-front "
                f"hypervolume {self.hypervolume:.4f} ({100 * self.hypervolume_gain:+.2f} %), verification "
                f"error {self.verification_error:.2f} %, {self.seconds:.1f} s")


@dataclass(frozen=True)
class InfillResult:
    """The rounds and the final state (:attr:`state` holds every exact run)."""

    rounds: tuple[RoundResult, ...]
    state: InfillState
    stopped: str  # "criterion" | "budget"


# ----------------------------------------------------------------------------- the verified front
def _feasible(X: np.ndarray, Y: np.ndarray, index_names: Sequence[str], space: DesignSpace,
              constraints: Sequence[Constraint]) -> np.ndarray:
    ok = np.isfinite(Y).all(axis=1)
    for c in constraints:
        if c.name in index_names:
            ok &= c.satisfied(Y[:, list(index_names).index(c.name)])
        elif c.name in space.names:
            ok &= c.satisfied(X[:, space.index(c.name)])
        else:
            raise ConfigError(f"infill: constraint {c.name!r} is neither an index nor a design variable")
    return ok


def verified_front(X: np.ndarray, Y: np.ndarray, ok: np.ndarray, space: DesignSpace, index_names: Sequence[str],
                   objectives: Sequence[Objective], constraints: Sequence[Constraint] = ()) -> np.ndarray:
    """Rows of exact runs that succeeded, meet every constraint and are non-dominated.

    Returns
    -------
    rows : ndarray of int
    """
    good = np.asarray(ok, bool) & _feasible(X, np.where(np.asarray(ok, bool)[:, None], Y, np.nan), index_names,
                                            space, constraints)
    rows = np.flatnonzero(good)
    if rows.size == 0:
        return rows
    F = orient(Y[rows], index_names, objectives)
    return rows[nondominated(F)]


def _normalised_hypervolume(N: np.ndarray) -> float:
    """Hypervolume of normalised objectives at 1.1; a seeded Monte Carlo estimate beyond 4 objectives."""
    if N.shape[0] == 0:
        return 0.0
    M = N.shape[1]
    if M <= _EXACT_HV_MAX_OBJECTIVES:
        return hypervolume(N, np.full(M, _REFERENCE))
    N = N[(N < _REFERENCE).all(axis=1)]
    if N.shape[0] == 0:
        return 0.0
    lo = np.minimum(N.min(axis=0), 0.0)
    P = lo + (_REFERENCE - lo) * np.random.default_rng(0).random((_MC_POINTS, M))
    dominated = np.zeros(_MC_POINTS, bool)
    for row in N:
        dominated |= (P >= row).all(axis=1)
    return float(dominated.mean() * np.prod(_REFERENCE - lo))


def _state_hypervolume(X, Y, ok, space, index_names, objectives, constraints, lower, upper) -> float:
    rows = verified_front(X, Y, ok, space, index_names, objectives, constraints)
    if rows.size == 0:
        return 0.0
    F = orient(Y[rows], index_names, objectives)
    return _normalised_hypervolume((F - lower) / (upper - lower))


def start_infill(X: np.ndarray, Y: np.ndarray, ok: np.ndarray, space: DesignSpace, index_names: Sequence[str],
                 objectives: Sequence[Objective], constraints: Sequence[Constraint] = (), *,
                 rng: int | np.random.Generator | None = None) -> InfillState:
    """The state before the first round, from the exact runs so far (a DOE).

    Parameters
    ----------
    X : ndarray of shape (n_runs, n_vars)
    Y : ndarray of shape (n_runs, n_indexes)
    ok : ndarray of shape (n_runs,) of bool
    space, index_names, objectives, constraints
        As for :func:`chassisopt.search.search`.
    rng : None, int or Generator, keyword-only
        Draws the seed of every round.

    Raises
    ------
    ConfigError
        Shapes disagree, or no run succeeded.
    """
    where = "infill.start_infill"
    X = space.validate(np.atleast_2d(np.asarray(X, dtype=float)), where=f"{where}: X")
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    ok = np.asarray(ok, dtype=bool).ravel()
    if Y.shape != (X.shape[0], len(index_names)) or ok.shape != (X.shape[0],):
        raise ConfigError(f"{where}: X {X.shape}, Y {Y.shape} and ok {ok.shape} must have the same rows, and Y "
                          f"one column per index ({len(index_names)})")
    if not ok.any():
        raise ConfigError(f"{where}: no exact run succeeded; a round needs successful runs to fit surrogates to")
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        seed = int(rng)
    else:
        seed = int(np.random.default_rng(rng).integers(0, 2**31 - 1))
    rows = verified_front(X, Y, ok, space, index_names, objectives, constraints)
    if rows.size == 0:  # no feasible run yet: normalise by the successful runs
        rows = np.flatnonzero(ok)
    F = orient(Y[rows], index_names, objectives)
    lower, upper = F.min(axis=0), F.max(axis=0)
    span = np.where(upper > lower, upper - lower, np.maximum(np.abs(upper), 1.0))
    upper = lower + span
    hv = _state_hypervolume(X, Y, ok, space, index_names, objectives, constraints, lower, upper)
    return InfillState(X=X.copy(), Y=Y.copy(), ok=ok.copy(), rounds_done=0, n_initial=X.shape[0], lower=lower,
                       upper=upper, hypervolume=hv, seed=seed)


# ----------------------------------------------------------------------------- fitting
def kriging_fit(space: DesignSpace, **params: Any) -> FitFunction:
    """A fit function for :func:`infill`: kriging of every index, warm-started from the last fit.

    The first fit maximises the likelihood from the default start with
    ``n_restarts`` restarts; each later one starts from the last fit's length
    scales and nuggets without restarts (one L-BFGS-B run).

    Parameters
    ----------
    space : DesignSpace
        Its bounds scale the inputs.
    **params
        :class:`~chassisopt.surrogates.kriging.KrigingSurrogate` parameters
        (default ``hyperparameters="per_output"``, ``random_state=0``).
    """
    from .surrogates.kriging import KrigingSurrogate

    base = {"hyperparameters": "per_output", "random_state": 0, **params}

    def fit(X: np.ndarray, Y: np.ndarray, warm: Mapping[str, Any] | None) -> tuple[Any, Mapping[str, Any]]:
        kw = dict(base)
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
def _choose(pool_U: np.ndarray, pool_N: np.ndarray, first: list[int], front_N: np.ndarray, run_U: np.ndarray,
            n: int, min_spacing: float) -> list[int]:
    """Greedy batch: the most hypervolume added to the verified front and the batch, with design spacing."""
    M = pool_N.shape[1]
    chosen: list[int] = []
    placed_U = [run_U]
    placed_N = [front_N]

    def spaced(i: int) -> bool:
        U = np.vstack(placed_U)
        return bool(np.min(np.linalg.norm(U - pool_U[i], axis=1)) >= min_spacing) if len(U) else True

    for i in first:
        if len(chosen) < n and spaced(i):
            chosen.append(i)
            placed_U.append(pool_U[i][None])
            placed_N.append(pool_N[i][None])
    candidates = np.array([i for i in range(len(pool_U)) if i not in chosen], dtype=int)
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
        i = int(candidates[t])
        chosen.append(i)
        placed_U.append(pool_U[i][None])
        placed_N.append(pool_N[i][None])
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


def infill_round(state: InfillState, evaluate: EvaluateFunction, fit: FitFunction, space: DesignSpace,
                 index_names: Sequence[str], objectives: Sequence[Objective],
                 constraints: Sequence[Constraint] = (), *, per_round: int,
                 stop: StopCriterion = StopCriterion(), kappa: float = 1.0, n_candidates: int = 2**16,
                 n_generations: int = 100, pop_size: int | None = None, min_spacing: float = 1e-3,
                 local_radius: float = 0.1,
                 weights: np.ndarray | None = None) -> tuple[RoundResult, InfillState]:
    """One infill round: fit, search, pick *per_round* designs, run them, measure.

    Parameters
    ----------
    state : InfillState
        From :func:`start_infill` or the previous round.
    evaluate : callable
        ``evaluate(X) -> (Y, ok)``, the exact model on ``X`` of shape
        (m, n_vars): ``Y`` of shape (m, n_indexes), ``ok`` of shape (m,).
    fit : callable
        ``fit(X, Y, warm) -> (predictor, warm)`` on the successful runs
        (see :func:`kriging_fit`); ``predictor.predict(X)`` gives the indexes.
    space, index_names, objectives, constraints
        As for :func:`chassisopt.search.search`.
    per_round : int, keyword-only
        Designs to run in this round.
    stop : StopCriterion, keyword-only
    kappa : float, keyword-only
        Standard deviations of the optimistic bound (0: means only).
    n_candidates : int, keyword-only
        Sobol candidates of the search that seeds the optimiser.
    n_generations, pop_size : keyword-only
        Of :func:`~chassisopt.optimise.optimise`.
    min_spacing : float, keyword-only
        Least distance on the unit cube between a new design and any design run.
    local_radius : float, keyword-only
        How far (unit cube, in every variable) a local step may move from
        the verified design it starts at.
    weights : ndarray of shape (n_objectives,), optional, keyword-only
        Of the balanced pick (:func:`chassisopt.pareto.compromise`).

    Returns
    -------
    (RoundResult, InfillState)
        The round and the state after it.
    """
    where = "infill.infill_round"
    if isinstance(per_round, bool) or not isinstance(per_round, (int, np.integer)) or per_round < 1:
        raise ConfigError(f"{where}: per_round must be a positive integer, got {per_round!r}")
    if not (np.isfinite(kappa) and kappa >= 0):
        raise ConfigError(f"{where}: kappa must be a non-negative number, got {kappa!r}")
    if not (np.isfinite(local_radius) and 0 < local_radius <= 1):
        raise ConfigError(f"{where}: local_radius must be in (0, 1] (unit cube), got {local_radius!r}")
    start = time.perf_counter()
    index_names = tuple(index_names)
    objectives = tuple(objectives)
    per_round = int(per_round)
    gen = np.random.default_rng([state.seed, state.rounds_done])
    search_seed, mean_seed, optimistic_seed, direction_seed = (int(s) for s in gen.integers(0, 2**31 - 1, size=4))
    to_norm = state.upper - state.lower

    Xok, Yok = state.X[state.ok], state.Y[state.ok]
    predictor, warm = fit(Xok, Yok, state.warm)
    fit_seconds = time.perf_counter() - start

    def mean(X: np.ndarray) -> np.ndarray:
        return np.asarray(predictor.predict(X), dtype=float)

    t_search = time.perf_counter()
    rows = verified_front(state.X, state.Y, state.ok, space, index_names, objectives, constraints)
    n_local = _local_share(state.source_gain, per_round)
    local_X = _local_steps(mean, space, index_names, objectives, constraints, state, rows, n_local,
                           local_radius, direction_seed)
    try:
        seeds = search(mean, space, index_names, objectives, constraints, n=int(n_candidates), rng=search_seed).X
    except InfeasibleError:
        seeds = None
    predicted = optimise(mean, space, index_names, objectives, constraints, seeds=seeds, pop_size=pop_size,
                         n_generations=n_generations, rng=mean_seed)
    pools_X = [local_X]
    first = list(range(len(local_X)))
    if predicted.n_feasible and len(predicted.X) and n_local < per_round:
        # where the decision would land: the balanced pick refined toward the front's ideal point
        lo, hi = predicted.F.min(axis=0), predicted.F.max(axis=0)
        pick = compromise(predicted.F, weights=weights)
        r = refine(mean, space, index_names, objectives, constraints, X0=predicted.X[pick][None],
                   reference=lo, scale=np.where(hi > lo, hi - lo, 1.0), weights=weights)
        pools_X.append(r.X)
        first.append(len(local_X))
    pools_X.append(predicted.X)
    if kappa > 0 and _has_std(predictor, Xok):
        bound = _Optimistic(predictor, index_names, objectives, kappa)
        hopeful = optimise(bound, space, index_names, objectives, constraints, seeds=predicted.X,
                           pop_size=pop_size, n_generations=n_generations, rng=optimistic_seed)
        pools_X.append(hopeful.X)
        pools_F_hopeful = hopeful.F
    else:
        pools_F_hopeful = np.empty((0, len(objectives)))
    search_seconds = time.perf_counter() - t_search

    # the local steps and the pick are scored on the means, the optimistic front on its bound
    pool_X = np.vstack(pools_X)
    n_mean = len(pool_X) - len(pools_F_hopeful)
    pool_F = np.vstack([orient(mean(pool_X[:n_mean]), index_names, objectives), pools_F_hopeful])
    pool_N = (pool_F - state.lower) / to_norm
    n_first = len(first)
    if len(pool_X) - n_first > _POOL_PER_DESIGN * per_round:
        # a spread subset keeps the greedy choice cheap (each step scores every candidate)
        keep = select_for_verification(pool_N[n_first:], _POOL_PER_DESIGN * per_round) + n_first
        keep = np.concatenate([np.arange(n_first), keep])
        pool_X, pool_N = pool_X[keep], pool_N[keep]
    front_N = (orient(state.Y[rows], index_names, objectives) - state.lower) / to_norm
    # the choice scores volume up to 1.1 times what the pool and the front reach, so that their extremes count
    reach = np.maximum(np.vstack([pool_N, front_N]).max(axis=0), 1.0)
    chosen = _choose(space.to_unit(pool_X), pool_N / reach, first, front_N / reach, space.to_unit(state.X),
                     per_round, float(min_spacing))
    is_local = np.array([i < len(local_X) for i in chosen], dtype=bool)
    X_new = pool_X[chosen]
    if len(X_new) < per_round:  # the pool ran out of spaced designs: fill with Sobol designs
        from scipy.stats import qmc

        U = qmc.Sobol(len(space), scramble=True, rng=gen).random(4 * per_round)
        X_new = np.vstack([X_new, space.from_unit(U)[: per_round - len(X_new)]])
        is_local = np.concatenate([is_local, np.zeros(per_round - len(is_local), bool)])
    Y_pred = mean(X_new)
    Y_new, ok_new = evaluate(X_new)
    Y_new = np.asarray(Y_new, dtype=float).reshape(len(X_new), len(index_names))
    ok_new = np.asarray(ok_new, dtype=bool).reshape(len(X_new)) & np.isfinite(Y_new).all(axis=1)

    X_all = np.vstack([state.X, X_new])
    Y_all = np.vstack([state.Y, np.where(ok_new[:, None], Y_new, np.nan)])
    ok_all = np.concatenate([state.ok, ok_new])
    span = np.ptp(Y_all[ok_all], axis=0)
    span = np.where(span > 0, span, 1.0)
    error = float(np.mean(np.abs(Y_pred[ok_new] - Y_new[ok_new]) / span) * 100.0) if ok_new.any() else np.inf
    hv = _state_hypervolume(X_all, Y_all, ok_all, space, index_names, objectives, constraints, state.lower,
                            state.upper)
    gain = (hv - state.hypervolume) / state.hypervolume if state.hypervolume > 0 else (np.inf if hv > 0 else 0.0)
    halt = bool(gain < stop.hypervolume_gain and error < stop.verification_error)
    # each design's own gain over the front before the round, for the next round's split of the batch
    feasible_new = ok_new & _feasible(X_new, np.where(ok_new[:, None], Y_new, np.nan), index_names, space,
                                      constraints)
    own = np.zeros(len(X_new))
    base = _normalised_hypervolume(front_N)
    F_new = orient(np.where(ok_new[:, None], Y_new, 0.0), index_names, objectives)
    for i in np.flatnonzero(feasible_new):
        own[i] = _normalised_hypervolume(np.vstack([front_N, ((F_new[i] - state.lower) / to_norm)[None]])) - base
    source_gain = _smoothed(state.source_gain, own, is_local)
    result = RoundResult(round=state.rounds_done, X_added=X_new, Y_added=Y_new, ok_added=ok_new,
                         Y_predicted=Y_pred, n_runs=X_all.shape[0], hypervolume=hv, hypervolume_gain=float(gain),
                         verification_error=error, stop=halt, n_local=int(is_local.sum()),
                         seconds=time.perf_counter() - start, fit_seconds=fit_seconds, search_seconds=search_seconds)
    new_state = replace(state, X=X_all, Y=Y_all, ok=ok_all, rounds_done=state.rounds_done + 1, hypervolume=hv,
                        warm=warm, source_gain=source_gain)
    return result, new_state


def infill(evaluate: EvaluateFunction, X: np.ndarray, Y: np.ndarray, ok: np.ndarray, fit: FitFunction,
           space: DesignSpace, index_names: Sequence[str], objectives: Sequence[Objective],
           constraints: Sequence[Constraint] = (), *, budget: int, per_round: int,
           stop: StopCriterion | None = StopCriterion(), on_round: Callable[[RoundResult], None] | None = None,
           rng: int | np.random.Generator | None = None, **round_options: Any) -> InfillResult:
    """Infill rounds until *budget* exact runs are spent or the stop criterion holds.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X) -> (Y, ok)``: the exact model.
    X, Y, ok : ndarray
        The exact runs so far (shapes as in :class:`InfillState`).
    fit : callable
        See :func:`infill_round`.
    space, index_names, objectives, constraints
    budget : int, keyword-only
        Exact runs the rounds may spend (beyond *X*).
    per_round : int, keyword-only
        Designs per round (the last round takes what is left of the budget).
    stop : StopCriterion or None, keyword-only
        None: spend the whole budget.
    on_round : callable, optional, keyword-only
        Called with each :class:`RoundResult` as it finishes.
    rng : None, int or Generator, keyword-only
    **round_options
        Passed to :func:`infill_round` (``kappa``, ``n_candidates``, ...).

    Returns
    -------
    InfillResult
    """
    where = "infill"
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ConfigError(f"{where}: budget must be a positive integer (exact runs), got {budget!r}")
    state = start_infill(X, Y, ok, space, index_names, objectives, constraints, rng=rng)
    criterion = stop if stop is not None else StopCriterion(0.0, 0.0)
    rounds: list[RoundResult] = []
    stopped = "budget"
    while state.n_runs - state.n_initial < budget:
        n = min(int(per_round), budget - (state.n_runs - state.n_initial))
        result, state = infill_round(state, evaluate, fit, space, index_names, objectives, constraints,
                                     per_round=n, stop=criterion, **round_options)
        rounds.append(result)
        if on_round is not None:
            on_round(result)
        if stop is not None and result.stop:
            stopped = "criterion"
            break
    return InfillResult(rounds=tuple(rounds), state=state, stopped=stopped)
