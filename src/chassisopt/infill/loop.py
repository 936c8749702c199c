"""One infill round, and the rounds until the budget is spent or the fronts agree."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..objectives import Constraint, Objective, orient
from ..optimise import optimise
from ..pareto import nondominated
from ..search import InfeasibleError, search
from ..space import DesignSpace
from ..verify import select_for_verification
from .batch import _aimed, _choose, _has_std, _local_share, _local_steps, _Optimistic, _smoothed, _trusted
from .state import (_POOL_PER_DESIGN, Aim, EvaluateFunction, FitFunction, InfillResult, InfillState, RoundResult,
                    StopCriterion, _EXACT_HV_MAX_OBJECTIVES, _feasible, _normalised_hypervolume, _state_front,
                    front_scores, start_infill, verified_front)


#: points of the predicted front the coverage choice measures its distances from
_COVER_POINTS = 4096


def infill_round(state: InfillState, evaluate: EvaluateFunction, fit: FitFunction, space: DesignSpace,
                 index_names: Sequence[str], objectives: Sequence[Objective],
                 constraints: Sequence[Constraint] = (), *, per_round: int,
                 stop: StopCriterion = StopCriterion(), kappa: float = 0.0, n_candidates: int = 2**16,
                 n_generations: int = 100, pop_size: int | None = None, min_spacing: float = 1e-3,
                 local_radius: float = 0.1, aim: Aim | Sequence[Aim] | None = None, aim_share: float = 0.25,
                 aim_radius: float = 0.25, stall_tolerance: float | None = 0.0025,
                 weights: np.ndarray | None = None, constraint_margin: float = 0.0, trust_radius: float = 0.1,
                 batch: str = "volume") -> tuple[RoundResult, InfillState]:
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
        Standard deviations of an optimistic bound (0, the default: means only). Where
        the predictor gives a standard deviation, ``kappa > 0`` adds the front of
        ``mean - kappa * std`` (oriented) to the pool (within *trust_radius*, like the
        front of the means) and aims the decision's designs at it.
        ``benchmarks/bench_method.py`` measured the means alone ahead at every budget on
        DTLZ2 (hypervolume 0.839 against 0.790 at 256 runs, median of 3 seeds, before the
        trust radius) and level on ZDT1 and the linear quarter car: with batches of a few
        designs in 6-12 variables the bound spends them far from the front.
    n_candidates : int, keyword-only
        Sobol candidates of the search that seeds the optimiser.
    n_generations, pop_size : keyword-only
        Of :func:`~chassisopt.optimise.optimise`.
    stall_tolerance : float or None, keyword-only
        Each search stops before *n_generations* once its front moves by less than
        this over a fifth of them (10 at least); None: every generation runs.
    min_spacing : float, keyword-only
        Least distance on the unit cube between a new design and any design run.
    local_radius : float, keyword-only
        How far (unit cube, in every variable) a local step may move from
        the verified design it starts at.
    trust_radius : float, keyword-only
        How far (unit cube, in every variable) a design of the global search's
        front may lie from the nearest verified front design and still enter the
        batch (1: anywhere). The greedy choice favours the designs predicted to add
        the most volume, which far from the runs are mostly the surrogates' optimistic
        errors: on DTLZ2 without it half of each batch landed at a distance g of 0.1-0.8
        from the front. If fewer than *per_round* designs lie within it, the nearest
        *per_round* enter.
    batch : {"volume", "coverage"}, keyword-only
        How the batch is chosen. ``"volume"`` (the default): local steps from the
        verified front, then the global designs that add the most hypervolume.
        ``"coverage"``: no local steps; the global designs that most lower the mean
        distance from the predicted front (the Pareto-optimal Sobol candidates, which
        sample it as uniformly as they sample the design space) to the verified front,
        so that the verified front covers the predicted front evenly.
        ``benchmarks/bench_method.py`` (method ``coverage``) measures both.
    aim : Aim or sequence of Aim, optional, keyword-only
        The decision's own criterion (default: the achievement toward the initial
        front's ideal point with its ranges as scales, the balanced pick of
        :func:`front_scores`). With an aim the round's two scores are
        :func:`pick_scores` of the first: what the balanced and the mean pick reach
        among the rounds' designs. A share *aim_share* of the batch (one design at
        least) minimises it on the optimistic bound, with the constraints on the
        predicted means: from the predicted front's design best by it (over the
        whole box) and from the verified designs best by it (within *aim_radius*).
        Several aims (the balanced and the mean pick) share those designs, the
        first taking what does not divide evenly.
    aim_share : float, keyword-only
        Share of the batch aimed at the decision (0: none).
    aim_radius : float, keyword-only
        Unit-cube distance a verified start of the aim may move in every variable.
    weights : ndarray of shape (n_objectives,), optional, keyword-only
        Of the default aim.
    constraint_margin : float, keyword-only
        Share of each index threshold (of its magnitude) that the local steps and the
        aimed designs keep inside it on the predicted means, so that designs the
        refinement puts on a constraint's boundary meet it on their exact values despite
        the prediction error (0: the thresholds themselves).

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
    for name, value in (("local_radius", local_radius), ("aim_radius", aim_radius), ("trust_radius", trust_radius)):
        if not (np.isfinite(value) and 0 < value <= 1):
            raise ConfigError(f"{where}: {name} must be in (0, 1] (unit cube), got {value!r}")
    if not (np.isfinite(aim_share) and 0 <= aim_share <= 1):
        raise ConfigError(f"{where}: aim_share must be in [0, 1] (share of the batch), got {aim_share!r}")
    if batch not in ("volume", "coverage"):
        raise ConfigError(f"{where}: batch must be 'volume' or 'coverage', got {batch!r}")
    if not (np.isfinite(constraint_margin) and 0 <= constraint_margin < 1):
        raise ConfigError(f"{where}: constraint_margin must be in [0, 1) (share of each threshold), "
                          f"got {constraint_margin!r}")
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
    n_aim = min(max(round(aim_share * per_round), 1), per_round - 1) if per_round >= 2 and aim_share > 0 else 0
    n_local = _local_share(state.source_gain, per_round - n_aim) \
        if per_round - n_aim >= 2 and batch == "volume" else 0
    inner = _inside(constraints, index_names, constraint_margin)
    local_X = _local_steps(mean, space, index_names, objectives, inner, state, rows, n_local,
                           local_radius, direction_seed)
    try:
        # a SurrogateSet predicts its outputs group by group, dropping candidates as constraints fail
        staged = getattr(predictor, "output_stages", None)
        candidates = search(predictor.predict if staged else mean, space, index_names, objectives, constraints,
                            n=int(n_candidates), rng=search_seed, stages=staged() if staged else None)
        seeds, seeds_F = candidates.X, candidates.F
    except InfeasibleError:
        seeds, seeds_F = None, np.empty((0, len(objectives)))
    stall = {"stall_tolerance": stall_tolerance, "stall_generations": max(10, int(n_generations) // 5)}
    predicted = optimise(mean, space, index_names, objectives, constraints, seeds=seeds, pop_size=pop_size,
                         n_generations=n_generations, rng=mean_seed, **stall)
    optimistic = kappa > 0 and _has_std(predictor, Xok)
    bound = _Optimistic(predictor, index_names, objectives, kappa) if optimistic else mean
    # where the decision would land: its own criterion minimised on the optimistic bound
    targets = [Aim(state.lower, state.upper - state.lower, weights)] if aim is None else \
        ([aim] if isinstance(aim, Aim) else list(aim))
    feasible_front = predicted.n_feasible > 0 and len(predicted.X) > 0
    counts = [n_aim // len(targets) + (1 if t < n_aim % len(targets) else 0) for t in range(len(targets))]
    aimed_X = np.vstack([np.empty((0, len(space)))] + [
        _aimed(bound, space, index_names, objectives, inner, state, rows,
               predicted.X if feasible_front else np.empty((0, len(space))),
               predicted.F if feasible_front else np.empty((0, len(objectives))), count, target, aim_radius)
        for target, count in zip(targets, counts) if count])
    pools_X = [local_X, aimed_X]
    first = list(range(len(local_X) + len(aimed_X)))
    front_U = space.to_unit(state.X[rows])
    pools_X.append(predicted.X[_trusted(space.to_unit(predicted.X), front_U, trust_radius, per_round)])
    if optimistic:
        hopeful = optimise(bound, space, index_names, objectives, constraints, seeds=predicted.X,
                           pop_size=pop_size, n_generations=n_generations, rng=optimistic_seed, **stall)
        near = _trusted(space.to_unit(hopeful.X), front_U, trust_radius, per_round)
        pools_X.append(hopeful.X[near])
        pools_F_hopeful = hopeful.F[near]
    else:
        pools_F_hopeful = np.empty((0, len(objectives)))
    search_seconds = time.perf_counter() - t_search

    # the local steps and the aimed designs are scored on the means, the optimistic front on its bound
    pool_X = np.vstack(pools_X)
    n_mean = len(pool_X) - len(pools_F_hopeful)
    pool_F = np.vstack([orient(mean(pool_X[:n_mean]), index_names, objectives), pools_F_hopeful])
    pool_N = (pool_F - state.lower) / to_norm
    n_first = len(first)
    # the coverage choice scores a design by a distance, cheaply: it may choose among more
    per_design = _POOL_PER_DESIGN * (8 if batch == "coverage" else 1)
    if len(pool_X) - n_first > per_design * per_round:
        # a spread subset keeps the greedy choice cheap (each step scores every candidate)
        keep = select_for_verification(pool_N[n_first:], per_design * per_round) + n_first
        keep = np.concatenate([np.arange(n_first), keep])
        pool_X, pool_N = pool_X[keep], pool_N[keep]
    front_N = (orient(state.Y[rows], index_names, objectives) - state.lower) / to_norm
    # the choice scores volume up to 1.1 times what the pool and the front reach, so that their extremes count
    reach = np.maximum(np.vstack([pool_N, front_N]).max(axis=0), 1.0)
    cover_N = None
    if batch == "coverage":
        cover_F = _front_sample(seeds_F, predicted.F if feasible_front else np.empty((0, len(objectives))),
                                orient(state.Y[rows], index_names, objectives), pool_F)
        if len(cover_F) > _COVER_POINTS:
            cover_F = cover_F[np.sort(gen.choice(len(cover_F), _COVER_POINTS, replace=False))]
        cover_N = (cover_F - state.lower) / to_norm / reach
    chosen = _choose(space.to_unit(pool_X), pool_N / reach, first, front_N / reach, space.to_unit(state.X),
                     per_round, float(min_spacing), cover_N)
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
    after_N = _state_front(X_all, Y_all, ok_all, space, index_names, objectives, constraints, state.lower,
                           state.upper)
    hv = _normalised_hypervolume(after_N)
    gain = (hv - state.hypervolume) / state.hypervolume if state.hypervolume > 0 else (np.inf if hv > 0 else 0.0)
    if aim is None:
        scores, scores_before = front_scores(after_N), front_scores(front_N)
    else:  # what the pick reaches among the rounds' own designs, on the decision's scales
        scores, scores_before = (pick_scores(targets[0], X_all[:m], Y_all[:m], ok_all[:m], state.n_initial, space,
                                             index_names, objectives, constraints)
                                 for m in (len(X_all), state.n_runs))
    with np.errstate(invalid="ignore"):  # inf - inf: still no feasible design
        fall = np.nan_to_num(np.subtract(scores_before, scores), nan=0.0, posinf=np.inf)
    score_gain = float(fall.max())
    if len(objectives) <= _EXACT_HV_MAX_OBJECTIVES:
        # the verified front only grows, so its hypervolume cannot fall: a fall, or a front with no volume
        # inside the reference box, is a failed estimate, never convergence
        converged = hv > 0 and 0.0 <= gain < stop.hypervolume_gain
    else:  # a Monte Carlo hypervolume is mostly zero there: the decision's scores, which cannot rise
        converged = bool(np.isfinite(scores).all()) and score_gain < stop.score_gain
    halt = bool(converged and error < stop.verification_error)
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
                         seconds=time.perf_counter() - start, fit_seconds=fit_seconds, search_seconds=search_seconds,
                         balanced_score=scores[0], mean_score=scores[1], score_gain=score_gain,
                         n_objectives=len(objectives), scored_on_aim=aim is not None)
    new_state = replace(state, X=X_all, Y=Y_all, ok=ok_all, rounds_done=state.rounds_done + 1, hypervolume=hv,
                        warm=warm, source_gain=source_gain)
    return result, new_state


def _front_sample(candidates_F: np.ndarray, optimised_F: np.ndarray, verified_F: np.ndarray,
                  fallback_F: np.ndarray) -> np.ndarray:
    """The predicted front the coverage choice covers, as oriented objectives.

    The Pareto-optimal Sobol candidates sample it as evenly as they sample the design
    space; where the verified front leaves fewer of them than the optimiser's front has
    designs (a front on the box's boundary, which no candidate reaches), the
    optimiser's front joins them. Points behind the verified front are left out.
    """
    def ahead(F: np.ndarray) -> np.ndarray:
        both = np.vstack([F, verified_F])
        return F[nondominated(both)[: len(F)]]

    sample = ahead(candidates_F) if len(candidates_F) else candidates_F
    if len(sample) < len(optimised_F):
        joined = np.vstack([candidates_F, optimised_F])
        sample = ahead(joined[nondominated(joined)])
    return sample if len(sample) else fallback_F


def _inside(constraints: Sequence[Constraint], index_names: Sequence[str], margin: float) -> tuple[Constraint, ...]:
    """The index constraints moved *margin* of each threshold's magnitude inside (a band no narrower than a point)."""
    if margin == 0:
        return tuple(constraints)
    out = []
    for c in constraints:
        if c.name not in index_names:  # a design variable's bound is met exactly
            out.append(c)
            continue
        hi = None if c.max is None else c.max - margin * abs(c.max)
        lo = None if c.min is None else c.min + margin * abs(c.min)
        if hi is not None and lo is not None and lo > hi:
            lo = hi = 0.5 * (c.min + c.max)
        out.append(Constraint(c.name, max=hi, min=lo))
    return tuple(out)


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


def pick_scores(aim: Aim, X: np.ndarray, Y: np.ndarray, ok: np.ndarray, n_initial: int, space: DesignSpace,
                index_names: Sequence[str], objectives: Sequence[Objective],
                constraints: Sequence[Constraint] = ()) -> tuple[float, float]:
    """What the balanced and the mean pick reach among the infill rounds' designs, as losses.

    The decision chooses among the verified designs and the rounds' exact designs that meet
    every constraint, not among the initial runs (the reference design among them would always
    score 0). Over those of rows ``n_initial:`` and the objectives ``aim.scored`` (by default
    those that are not targets: the decision leaves a target's deviation to the constraints,
    and an index whose reference value is 0 out of its improvements), the loss of a design is
    ``(F - aim.reference) / aim.scale``: with the reference design's values as aspiration point
    and scales, its change against the reference in shares of it, the negative of the
    improvement table's Δ% / 100 for an index to minimise.

    Returns
    -------
    (balanced, mean) : (float, float)
        The least, over those designs, of their largest and of their mean loss (lower is
        better; ``(inf, inf)`` before any round's design meets every constraint).
    """
    rows = np.arange(n_initial, len(X))
    good = np.asarray(ok, bool)[rows]
    good &= _feasible(X[rows], np.where(good[:, None], Y[rows], np.nan), index_names, space, constraints)
    scored = np.array([o.sense != "target" for o in objectives]) if aim.scored is None else aim.scored.copy()
    if not scored.any():
        scored[:] = True
    F = orient(Y[rows[good]], index_names, objectives)
    return front_scores((F[:, scored] - aim.reference[scored]) / aim.scale[scored])
