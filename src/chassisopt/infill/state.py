"""The data of the infill rounds: their state, results, stop criterion, and the verified front."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..objectives import Constraint, Objective, orient
from ..pareto import hypervolume, nondominated
from ..space import DesignSpace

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

    Rounds stop when, over one round, the verified front improves by less than a
    set amount **and** the batch's verification error is below
    *verification_error* (% of each index's range over the exact runs). Up to 4
    objectives the improvement is the growth of the verified front's hypervolume,
    as a share of its value (*hypervolume_gain*). Beyond, where a hypervolume is
    too costly to compute and a Monte Carlo estimate of it is mostly zero, it is
    the fall of the front's two decision scores (:func:`front_scores`: what the
    balanced and the mean pick would reach), in shares of the initial front's
    range, or, when the rounds aim at a decision against the reference design, of
    what its pick reaches among the rounds' designs, in shares of the reference's
    values (*score_gain*).
    """

    hypervolume_gain: float = 0.005
    verification_error: float = 1.0
    score_gain: float = 0.005

    def __post_init__(self) -> None:
        for name in ("hypervolume_gain", "verification_error", "score_gain"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise ConfigError(f"infill.stop.{name}: must be a non-negative number, got {v!r}")


@dataclass(frozen=True)
class Aim:
    """Where the decision lands: the achievement function its pick minimises.

    :func:`chassisopt.optimise.achievement` of the oriented objectives with the
    aspiration point *reference*, the positive *scale* per objective and optional
    *weights*. The balanced pick of :func:`chassisopt.decide.choose_design` (the
    largest worst-case improvement over the reference design) is the aim whose
    reference is the reference design's oriented objectives and whose scale is
    their magnitude; an aspiration point is the aim of the ``reference`` pick. With
    *augment* 1 the sum of the scaled losses decides (the worst counted once more): the
    aim of the mean pick, the largest mean improvement over the reference design.
    """

    reference: np.ndarray
    scale: np.ndarray
    weights: np.ndarray | None = None
    augment: float = 1e-4
    #: the objectives the decision's improvements count (:func:`chassisopt.infill.pick_scores`); None: every
    #: objective that is not a target
    scored: np.ndarray | None = None

    def __post_init__(self) -> None:
        ref = np.asarray(self.reference, dtype=float).ravel()
        if self.scored is not None:
            mask = np.asarray(self.scored, dtype=bool).ravel()
            if mask.shape != ref.shape:
                raise ConfigError(f"infill.Aim: scored must be {ref.size} booleans, got {mask.tolist()}")
            object.__setattr__(self, "scored", mask)
        scale = np.asarray(self.scale, dtype=float).ravel()
        if ref.shape != scale.shape or not np.isfinite(ref).all() or not (np.isfinite(scale) & (scale > 0)).all():
            raise ConfigError(f"infill.Aim: reference ({ref.tolist()}) and scale ({scale.tolist()}) must be finite, "
                              "of one value per objective, the scale positive")
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float).ravel()
            if w.shape != ref.shape or not (np.isfinite(w) & (w > 0)).all():
                raise ConfigError(f"infill.Aim: weights must be {ref.size} positive numbers, got {w.tolist()}")
            object.__setattr__(self, "weights", w)
        if isinstance(self.augment, bool) or not isinstance(self.augment, (int, float, np.integer, np.floating)) \
                or not (np.isfinite(self.augment) and self.augment >= 0):
            raise ConfigError(f"infill.Aim: augment must be a number >= 0, got {self.augment!r}")
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "augment", float(self.augment))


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
        verified front (ideal, nadir), so that hypervolumes compare across rounds;
        from every successful run when that front has fewer designs than there are
        objectives (or fewer than two).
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
    balanced_score, mean_score : float
        Of the verified front after the round (:func:`front_scores`; lower is better), on the
        objectives normalised by the initial front; when the rounds aim at the decision, what its
        pick reaches among the rounds' designs (:func:`chassisopt.infill.pick_scores`: the
        losses against its aspiration point, the reference design, in shares of it).
    score_gain : float
        The larger fall of the two scores over the round (inf from a front with no design).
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
    balanced_score: float = float("nan")
    mean_score: float = float("nan")
    score_gain: float = float("nan")
    n_objectives: int = 0
    #: whether the scores are losses against the decision's aspiration point (else: the initial front's scales)
    scored_on_aim: bool = False

    @property
    def n_added(self) -> int:
        return int(self.X_added.shape[0])

    @property
    def hypervolume_estimated(self) -> bool:
        """Whether :attr:`hypervolume` is a Monte Carlo estimate (beyond 4 objectives)."""
        return self.n_objectives > _EXACT_HV_MAX_OBJECTIVES

    def to_text(self) -> str:
        if self.n_objectives > _EXACT_HV_MAX_OBJECTIVES:
            fall = f"{-100 * self.score_gain:+.2f} % over the round" if np.isfinite(self.score_gain) else "first"
            front = f"scores {self.balanced_score:+.4f} balanced, {self.mean_score:+.4f} mean ({fall})"
        else:
            front = f"verified-front hypervolume {self.hypervolume:.4f} ({100 * self.hypervolume_gain:+.2f} %)"
        return (f"round {self.round}: {self.n_added} designs run ({self.n_runs} in all), {front}, verification "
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
    """Hypervolume of normalised objectives at 1.1; a seeded Monte Carlo estimate beyond 4 objectives.

    The estimate samples one fixed box, from the initial front's ideal point (0) to the
    reference point, with the same points every time: a front that grows never loses volume
    (what lies beyond the initial ideal point is not counted).
    """
    if N.shape[0] == 0:
        return 0.0
    M = N.shape[1]
    if M <= _EXACT_HV_MAX_OBJECTIVES:
        return hypervolume(N, np.full(M, _REFERENCE))
    N = N[(N < _REFERENCE).all(axis=1)]
    if N.shape[0] == 0:
        return 0.0
    P = _REFERENCE * np.random.default_rng(0).random((_MC_POINTS, M))
    dominated = np.zeros(_MC_POINTS, bool)
    for row in N:
        dominated |= (P >= row).all(axis=1)
    return float(dominated.mean() * _REFERENCE ** M)


def front_scores(N: np.ndarray) -> tuple[float, float]:
    """What the decision would reach on a front, at any number of objectives.

    Parameters
    ----------
    N : ndarray of shape (n_designs, n_objectives)
        Oriented objectives normalised by the initial front (0 at its ideal point,
        1 at its nadir in every objective).

    Returns
    -------
    (balanced, mean) : (float, float)
        The least, over the designs, of their largest normalised objective (the
        achievement toward the ideal point that the balanced pick maximises, with
        the initial front's ranges as scales) and of their mean normalised
        objective (the mean pick's criterion). Lower is better; both can only fall
        as designs are added; inf for no design.
    """
    if N.shape[0] == 0:
        return float("inf"), float("inf")
    return float(N.max(axis=1).min()), float(N.mean(axis=1).min())


def _state_front(X, Y, ok, space, index_names, objectives, constraints, lower, upper) -> np.ndarray:
    """The verified front on the normalised objectives."""
    rows = verified_front(X, Y, ok, space, index_names, objectives, constraints)
    if rows.size == 0:
        return np.empty((0, len(objectives)))
    return (orient(Y[rows], index_names, objectives) - lower) / (upper - lower)


def _state_hypervolume(X, Y, ok, space, index_names, objectives, constraints, lower, upper) -> float:
    return _normalised_hypervolume(_state_front(X, Y, ok, space, index_names, objectives, constraints, lower,
                                                upper))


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
    if rows.size < max(2, len(objectives)):
        # no feasible run yet, or a few (often the reference design alone, when tight constraints hold
        # every index near it): a front of fewer designs than objectives gives most objectives a range
        # between two designs only, which can be any size; the successful runs span the design space
        rows = np.flatnonzero(ok)
    F = orient(Y[rows], index_names, objectives)
    lower, upper = F.min(axis=0), F.max(axis=0)
    span = np.where(upper > lower, upper - lower, np.maximum(np.abs(upper), 1.0))
    upper = lower + span
    hv = _state_hypervolume(X, Y, ok, space, index_names, objectives, constraints, lower, upper)
    return InfillState(X=X.copy(), Y=Y.copy(), ok=ok.copy(), rounds_done=0, n_initial=X.shape[0], lower=lower,
                       upper=upper, hypervolume=hv, seed=seed)


