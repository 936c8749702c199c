"""Optimisation on the surrogates: a many-objective evolutionary search, then a local refinement.

Sampling 10^6 candidates (:func:`chassisopt.search.search`) leaves every
constrained optimum between the samples and never reaches a front that lies on
the boundary of the box (ZDT1's ``x_2 = ... = x_n = 0``). :func:`optimise` runs
on the surrogates instead (predictions are cheap): NSGA-III (Deb & Jain 2014,
pymoo's implementation), whose reference directions keep the population spread
over 20-40 objectives where crowding distance no longer ranks anything, seeded
from the candidate front; constraints stay constraints (feasibility first, then
the total normalised violation), goal-programming targets are objectives (their
deviation, as :func:`chassisopt.objectives.orient` defines it), the variables'
bounds are the box. :func:`refine` then moves the designs a decision would pick
toward an aspiration point by minimising an achievement scalarising function
(Wierzbicki 1980) within the bounds and the constraints (SLSQP on the epigraph
form, gradients by one batched finite-difference prediction per step).

Both are plain functions of a predictor, the space and the specs, like
:func:`~chassisopt.search.search`, and return a
:class:`~chassisopt.search.SearchResult`.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize as sp_optimize
from scipy.stats import qmc

from .doe import simplex_lattice
from .errors import ConfigError, suggest
from .objectives import Constraint, Objective, orient
from .pareto import nondominated
from .search import SearchResult
from .space import DesignSpace
from .verify import select_for_verification

__all__ = ["Refinement", "achievement", "optimise", "reference_directions", "refine"]

#: the augmentation of the achievement function: keeps its minimisers Pareto-optimal, not only weakly
_AUGMENT = 1e-4
#: constraint margin of the refinement, in units of each constraint's spread
_MARGIN = 1e-7


# ----------------------------------------------------------------------------- the problem as arrays
class _Problem:
    """Objectives and signed, normalised constraint values of unit-cube designs on a predictor."""

    def __init__(self, predict: Callable[[np.ndarray], np.ndarray], space: DesignSpace,
                 index_names: Sequence[str], objectives: Sequence[Objective],
                 constraints: Sequence[Constraint], where: str) -> None:
        self.predict = predict
        self.space = space
        self.index_names = tuple(index_names)
        self.objectives = tuple(objectives)
        self.constraints = tuple(constraints)
        self.where = where
        if not self.objectives:
            raise ConfigError(f"{where}: objectives must name at least one index, got none")
        for o in self.objectives:
            if o.name not in self.index_names:
                raise ConfigError(f"{where}: objective {o.name!r} is not an index"
                                  f"{suggest(o.name, self.index_names)}")
        self.columns = []
        for c in self.constraints:
            if c.name in self.index_names:
                self.columns.append(("index", self.index_names.index(c.name)))
            elif c.name in space.names:
                self.columns.append(("variable", space.index(c.name)))
            else:
                raise ConfigError(f"{where}: constraint {c.name!r} is neither an index nor a design variable"
                                  f"{suggest(c.name, self.index_names + space.names)}")
        self.scale = np.ones(len(self.constraints))
        self.n_predictions = 0

    def set_scale(self, G_raw: np.ndarray) -> None:
        """Each constraint in units of the spread of its values (so that no unit dominates the violation)."""
        if G_raw.size:
            spread = np.nanpercentile(np.abs(np.where(np.isfinite(G_raw), G_raw, np.nan)), 90, axis=0)
            self.scale = np.where(np.isfinite(spread) & (spread > 0), spread, 1.0)

    def evaluate(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``X`` (variables' units), ``Y`` (predicted indexes), ``F`` (oriented), ``G`` (<= 0 is met)."""
        X = self.space.from_unit(np.clip(U, 0.0, 1.0))
        Y = np.asarray(self.predict(X), dtype=float)
        if Y.shape != (X.shape[0], len(self.index_names)):
            raise ConfigError(f"{self.where}: predictor returned shape {Y.shape}, expected ({X.shape[0]}, "
                              f"{len(self.index_names)})")
        self.n_predictions += X.shape[0]
        F = orient(Y, self.index_names, self.objectives)
        G = self.raw_constraints(X, Y) / self.scale
        bad = ~np.isfinite(F).all(axis=1)
        F[bad] = np.inf
        G[~np.isfinite(G)] = np.inf
        return X, Y, F, G

    def raw_constraints(self, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """Signed constraint values in their units: negative inside, 0 on the threshold, positive outside."""
        G = np.empty((X.shape[0], len(self.constraints)))
        for j, (c, (kind, col)) in enumerate(zip(self.constraints, self.columns)):
            v = Y[:, col] if kind == "index" else X[:, col]
            g = np.full(v.shape, -np.inf)
            if c.max is not None:
                g = np.maximum(g, v - c.max)
            if c.min is not None:
                g = np.maximum(g, c.min - v)
            G[:, j] = np.where(np.isfinite(v), g, np.inf)
        return G


# ----------------------------------------------------------------------------- reference directions
def reference_directions(n_objectives: int, n_directions: int, *,
                         rng: int | np.random.Generator | None = None) -> np.ndarray:
    """Reference directions on the unit simplex for NSGA-III.

    Up to 6 objectives: the Das-Dennis lattice with the most divisions that
    gives at most *n_directions* points (deterministic). Beyond, a lattice has
    either the axes only or far too many points, so the directions are the
    axes, the centre and farthest-point-thinned uniform samples of the simplex
    (drawn from *rng*).

    Parameters
    ----------
    n_objectives : int
    n_directions : int
        Upper bound on the number of directions (>= n_objectives).
    rng : None, int or Generator, keyword-only

    Returns
    -------
    W : ndarray of shape (n_dirs, n_objectives)
        Non-negative rows summing to 1.
    """

    M = int(n_objectives)
    if M < 1:
        raise ConfigError(f"optimise.reference_directions: n_objectives must be >= 1, got {n_objectives!r}")
    if n_directions < M:
        raise ConfigError(f"optimise.reference_directions: n_directions ({n_directions}) must be at least "
                          f"the number of objectives ({M})")
    if M == 1:
        return np.ones((1, 1))
    if M <= 6:
        H = 1
        while math.comb(H + 1 + M - 1, M - 1) <= n_directions:
            H += 1
        return simplex_lattice(M, H)
    gen = np.random.default_rng(rng)
    pool = np.vstack([np.eye(M), np.full((1, M), 1.0 / M), gen.dirichlet(np.ones(M), size=30 * n_directions)])
    chosen = list(range(M + 1))
    dist = np.full(len(pool), np.inf)
    for i in chosen:
        dist = np.minimum(dist, np.linalg.norm(pool - pool[i], axis=1))
    while len(chosen) < n_directions:
        i = int(np.argmax(dist))
        chosen.append(i)
        dist = np.minimum(dist, np.linalg.norm(pool - pool[i], axis=1))
    return pool[np.array(chosen)]


# ----------------------------------------------------------------------------- achievement function
def achievement(F: np.ndarray, reference: np.ndarray, scale: np.ndarray, weights: np.ndarray | None = None,
                augment: float = _AUGMENT) -> np.ndarray:
    """Augmented achievement scalarising function of oriented objectives (smaller is better).

    ``s(f) = max_j w_j (f_j - z_j) / s_j + ρ Σ_j w_j (f_j - z_j) / s_j`` with the
    aspiration point ``z``, per-objective scales ``s`` (ideal to nadir) and
    ``ρ = augment`` (default 1e-4: the worst objective decides; 1: the sum does, the worst
    counted once more). Negative where every objective beats the aspiration point.

    Parameters
    ----------
    F : ndarray of shape (n, n_objectives)
    reference : ndarray of shape (n_objectives,)
        Aspiration point ``z`` in the oriented objectives' units.
    scale : ndarray of shape (n_objectives,)
        Positive.
    weights : ndarray of shape (n_objectives,), optional
        Positive (default: all 1).
    augment : float
        ``ρ``, at least 0.

    Returns
    -------
    ndarray of shape (n,)
    """
    w = np.ones(F.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    D = w * (F - reference) / scale
    return D.max(axis=1) + augment * D.sum(axis=1)


@dataclass(frozen=True)
class Refinement:
    """Designs moved toward an aspiration point by :func:`refine`.

    Attributes
    ----------
    X : ndarray of shape (n, n_vars)
        Refined designs (the start where the refinement found nothing better).
    Y : ndarray of shape (n, n_indexes)
        Their predicted indexes.
    F : ndarray of shape (n, n_objectives)
        Their oriented objectives.
    before, after : ndarray of shape (n,)
        The achievement function at the start and at the result.
    feasible : ndarray of shape (n,) of bool
        The result meets every constraint on the predictor.
    n_predictions : int
    seconds : float
    """

    X: np.ndarray
    Y: np.ndarray
    F: np.ndarray
    before: np.ndarray
    after: np.ndarray
    feasible: np.ndarray
    n_predictions: int
    seconds: float


def _check_vector(where: str, name: str, value: object, k: int, *, positive: bool = False) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (k,) or not np.isfinite(arr).all() or (positive and (arr <= 0).any()):
        what = "positive " if positive else ""
        raise ConfigError(f"{where}: {name} must be {k} finite {what}values (one per objective), got "
                          f"{np.asarray(value).tolist()}")
    return arr


def _refine_one(prob: _Problem, u0: np.ndarray, z: np.ndarray, scale: np.ndarray, w: np.ndarray,
                max_iter: int, step: float, radius: float | None, augment: float = _AUGMENT) -> np.ndarray:
    """SLSQP on ``min t  s.t.  w_j (f_j(u) - z_j)/s_j <= t,  g(u) <= 0,  0 <= u <= 1`` (``|u - u0| <= radius``)."""
    d = u0.size
    m = z.size
    cache: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def values(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        key = u.tobytes()
        if key not in cache:
            # the point and its d forward steps in one batched prediction (steps go inward at an upper bound)
            h = np.where(u + step <= 1.0, step, -step)
            P = np.vstack([u, u + np.diag(h)])
            _, _, F, G = prob.evaluate(P)
            D = w * (F - z) / scale
            cache.clear()
            cache[key] = (D[0], G[0], (D[1:] - D[0]).T / h, (G[1:] - G[0]).T / h)
        return cache[key]

    def fun(v: np.ndarray) -> float:
        return float(v[-1])

    def fun_jac(v: np.ndarray) -> np.ndarray:
        g = np.zeros(d + 1)
        g[-1] = 1.0
        return g

    def cons(v: np.ndarray) -> np.ndarray:
        D, G, _, _ = values(v[:-1])
        # ρ Σ D joins every row so that the epigraph is the augmented achievement function
        # the margin keeps SLSQP's tolerated violations (1e-10..1e-8) on the feasible side
        return np.concatenate([v[-1] - D - augment * D.sum(), -G - _MARGIN])

    def cons_jac(v: np.ndarray) -> np.ndarray:
        _, _, JD, JG = values(v[:-1])
        top = np.hstack([-(JD + augment * JD.sum(axis=0)), np.ones((m, 1))])
        bottom = np.hstack([-JG, np.zeros((JG.shape[0], 1))])
        return np.vstack([top, bottom])

    D0, _, _, _ = values(u0)
    v0 = np.append(u0, float(D0.max() + augment * D0.sum()))
    lo, hi = (np.zeros(d), np.ones(d)) if radius is None else \
        (np.maximum(u0 - radius, 0.0), np.minimum(u0 + radius, 1.0))
    bounds = list(zip(lo.tolist(), hi.tolist())) + [(None, None)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sp_optimize.minimize(fun, v0, jac=fun_jac, method="SLSQP", bounds=bounds,
                                   constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                                   options={"maxiter": int(max_iter), "ftol": 1e-9})
    return np.clip(res.x[:-1], 0.0, 1.0)


def refine(predict: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
           objectives: Sequence[Objective], constraints: Sequence[Constraint] = (), *, X0: np.ndarray,
           reference: np.ndarray, scale: np.ndarray, weights: np.ndarray | None = None,
           radius: float | None = None, max_iter: int = 100, step: float = 1e-6,
           augment: float = _AUGMENT) -> Refinement:
    """Move designs toward an aspiration point on a predictor, within the bounds and constraints.

    Each start minimises :func:`achievement` by SLSQP; the result replaces the
    start only when it meets every constraint (on the predictor) and has a
    smaller achievement value, so a refinement never makes a design worse.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y``, shapes ``(m, n_vars) -> (m, n_indexes)``.
    space : DesignSpace
        The bounds of the refinement.
    index_names : sequence of str
    objectives, constraints : sequences of Objective and Constraint
    X0 : ndarray of shape (n, n_vars), keyword-only
        Starting designs in the variables' units.
    reference : ndarray of shape (n_objectives,), keyword-only
        Aspiration point in the oriented objectives' units (for a ``max``
        objective, minus the value aimed at).
    scale : ndarray of shape (n_objectives,), keyword-only
        Positive per-objective scale (e.g. the front's nadir minus its ideal).
    weights : ndarray of shape (n_objectives,), optional, keyword-only
    radius : float, optional, keyword-only
        A trust region: each design moves at most this far in every variable
        on the unit cube (None: the whole box).
    max_iter : int, keyword-only
        SLSQP iterations per start.
    step : float, keyword-only
        Finite-difference step on the unit cube.
    augment : float, keyword-only
        ``ρ`` of :func:`achievement`.

    Returns
    -------
    Refinement
    """
    start = time.perf_counter()
    where = "optimise.refine"
    prob = _Problem(predict, space, index_names, objectives, constraints, where)
    k = len(prob.objectives)
    z = _check_vector(where, "reference", reference, k)
    s = _check_vector(where, "scale", scale, k, positive=True)
    w = np.ones(k) if weights is None else _check_vector(where, "weights", weights, k, positive=True)
    X0 = space.validate(np.atleast_2d(np.asarray(X0, dtype=float)), where=f"{where}: X0")
    U0 = space.to_unit(X0)
    _, _, F0, G0 = prob.evaluate(U0)
    if radius is not None and not (np.isfinite(radius) and radius > 0):
        raise ConfigError(f"{where}: radius must be a positive number (unit cube) or None, got {radius!r}")
    if not (np.isfinite(augment) and augment >= 0):
        raise ConfigError(f"{where}: augment must be a number >= 0, got {augment!r}")
    before = achievement(F0, z, s, w, augment)
    U1 = np.array([_refine_one(prob, u, z, s, w, max_iter, step, radius, augment) for u in U0]) \
        if len(U0) else U0
    X1, Y1, F1, G1 = prob.evaluate(U1)
    after = achievement(F1, z, s, w, augment)
    feasible1 = (G1 <= 0).all(axis=1) & np.isfinite(F1).all(axis=1)
    better = feasible1 & (after < before)
    keep_start = ~better
    X, Y, F = X1.copy(), Y1.copy(), F1.copy()
    if keep_start.any():
        Xs, Ys, Fs, _ = prob.evaluate(U0[keep_start])
        X[keep_start], Y[keep_start], F[keep_start] = Xs, Ys, Fs
    feasible = np.where(better, True, (G0 <= 0).all(axis=1) & np.isfinite(F0).all(axis=1))
    return Refinement(X=X, Y=Y, F=F, before=before, after=np.where(better, after, before), feasible=feasible,
                      n_predictions=prob.n_predictions, seconds=time.perf_counter() - start)


# ----------------------------------------------------------------------------- the evolutionary search
def _pymoo_problem(prob: _Problem, n_vars: int):
    from pymoo.core.problem import Problem

    n_con = len(prob.constraints)

    class _OnSurrogates(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=n_vars, n_obj=len(prob.objectives), n_ieq_constr=n_con, xl=0.0, xu=1.0)

        def _evaluate(self, U, out, *args, **kwargs):
            _, _, F, G = prob.evaluate(U)
            out["F"] = np.where(np.isfinite(F), F, 1e300)
            if n_con:
                out["G"] = np.where(np.isfinite(G), G, 1e300)

    return _OnSurrogates()


def optimise(predict: Callable[[np.ndarray], np.ndarray], space: DesignSpace, index_names: Sequence[str],
             objectives: Sequence[Objective], constraints: Sequence[Constraint] = (), *,
             seeds: np.ndarray | None = None, pop_size: int | None = None, n_generations: int = 200,
             archive: bool | None = None, refine_toward: np.ndarray | None = None,
             weights: np.ndarray | None = None, n_refine: int = 8, stall_tolerance: float | None = None,
             stall_generations: int = 20, rng: int | np.random.Generator | None = None) -> SearchResult:
    """The constrained Pareto set of a predictor by NSGA-III, then a refinement toward the decision.

    Parameters
    ----------
    predict : callable
        ``predict(X) -> Y`` with ``X`` of shape (m, n_vars) and ``Y`` of shape
        (m, n_indexes), columns named by *index_names* (vectorised: a
        generation is one call).
    space : DesignSpace
        The variables' bounds are the search box.
    index_names : sequence of str
    objectives : sequence of Objective
        Minimised after orientation (``max`` negated, ``target`` as its deviation).
    constraints : sequence of Constraint
        On index names or design-variable names; handled as constraints
        (a feasible design beats an infeasible one; among infeasible ones the
        smaller total violation, each constraint in units of its spread, wins).
    seeds : ndarray of shape (n_seeds, n_vars), optional, keyword-only
        Starting designs (e.g. the candidate front of :func:`~chassisopt.search.search`):
        the first population is up to *pop_size* of them spread over their
        objectives, filled with Sobol designs.
    pop_size : int, optional, keyword-only
        Population (default: the number of reference directions, at least
        ``max(100, 4 × n_objectives)`` rounded to a multiple of 4).
    n_generations : int, keyword-only
    archive : bool, optional, keyword-only
        Return the non-dominated set of every feasible design seen, not only
        the last population (default: up to 3 objectives, where that set stays
        small; with many objectives nearly every design is non-dominated).
    refine_toward : ndarray of shape (n_objectives,), optional, keyword-only
        Aspiration point (oriented objectives' units). When given, the
        *n_refine* designs of the front nearest to it in the achievement
        function are refined by :func:`refine` and join the front.
    weights : ndarray of shape (n_objectives,), optional, keyword-only
        Weights of the achievement function.
    n_refine : int, keyword-only
    stall_tolerance : float, optional, keyword-only
        Stop before *n_generations* once the population's front has moved by less
        than this (pymoo's normalised ideal, nadir and front distances) over
        *stall_generations* generations; None: always run *n_generations*.
    stall_generations : int, keyword-only
    rng : None, int or Generator, keyword-only

    Returns
    -------
    SearchResult
        ``ids`` number the returned designs; ``n_candidates`` counts the
        predictions made, ``n_feasible`` the feasible ones; ``cloud_X`` and
        ``cloud_Y`` hold the last population.

    Notes
    -----
    When no design meets every constraint, the least-violating designs come
    back with ``n_feasible == 0``; the caller decides what to report.
    """
    from pymoo.algorithms.moo.nsga3 import NSGA3
    from pymoo.optimize import minimize

    start = time.perf_counter()
    where = "optimise"
    prob = _Problem(predict, space, index_names, objectives, constraints, where)
    M = len(prob.objectives)
    d = len(space)
    if isinstance(n_generations, bool) or not isinstance(n_generations, (int, np.integer)) or n_generations < 1:
        raise ConfigError(f"{where}.n_generations: must be a positive integer, got {n_generations!r}")
    gen = np.random.default_rng(rng)
    dir_seed, sobol_seed, ea_seed = (int(s) for s in gen.integers(0, 2**31 - 1, size=3))
    target = max(100, 4 * M) if pop_size is None else int(pop_size)
    if target < 4:
        raise ConfigError(f"{where}.pop_size: must be at least 4, got {pop_size!r}")
    W = reference_directions(M, max(target, M), rng=dir_seed)
    pop = int(4 * math.ceil(max(target, len(W)) / 4)) if pop_size is None else target

    # first population: the seeds spread over their objectives, then Sobol designs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        U_init = qmc.Sobol(d, scramble=True, rng=sobol_seed).random(pop)
    if seeds is not None and len(seeds):
        Us = space.to_unit(space.validate(np.atleast_2d(np.asarray(seeds, dtype=float)), where=f"{where}: seeds"))
        _, _, Fs, _ = prob.evaluate(Us)
        ok = np.isfinite(Fs).all(axis=1)
        Us, Fs = Us[ok], Fs[ok]
        if len(Us) > pop // 2:
            Us = Us[select_for_verification(Fs, pop // 2)]
        U_init = np.vstack([Us, U_init[: pop - len(Us)]])
    _, _, _, G_init = prob.evaluate(U_init)
    prob.set_scale(G_init * prob.scale)
    use_archive = M <= 3 if archive is None else bool(archive)

    held: list[np.ndarray] = []
    n_feasible = [0]

    def keep(algorithm) -> None:
        P = algorithm.off if algorithm.off is not None and len(algorithm.off) else algorithm.pop
        G = P.get("G") if prob.constraints else np.zeros((len(P), 0))
        feasible = (G <= 0).all(axis=1) if G.size else np.ones(len(P), bool)
        n_feasible[0] += int(feasible.sum())
        if use_archive and feasible.any():
            held.append(P.get("X")[feasible])

    algorithm = NSGA3(ref_dirs=W, pop_size=pop, sampling=U_init, eliminate_duplicates=True)
    termination: Any = ("n_gen", int(n_generations))
    if stall_tolerance is not None:
        from pymoo.termination.default import DefaultTermination
        from pymoo.termination.ftol import MultiObjectiveSpaceTermination
        from pymoo.termination.max_gen import MaximumGenerationTermination
        from pymoo.termination.robust import RobustTermination

        if not (np.isfinite(stall_tolerance) and stall_tolerance > 0) or stall_generations < 1:
            raise ConfigError(f"{where}: stall_tolerance must be a positive number and stall_generations a positive "
                              f"integer, got {stall_tolerance!r} and {stall_generations!r}")
        # only the objective-space movement ends the run early (pymoo's design-space and violation
        # criteria would end it on a population that stays feasible); the other slots count generations
        stall = RobustTermination(MultiObjectiveSpaceTermination(float(stall_tolerance), only_feas=True),
                                  int(stall_generations))
        termination = DefaultTermination(MaximumGenerationTermination(int(n_generations)),
                                         MaximumGenerationTermination(int(n_generations)), stall,
                                         n_max_gen=int(n_generations), n_max_evals=2**62)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(_pymoo_problem(prob, d), algorithm, termination, seed=ea_seed,
                       callback=keep, verbose=False, save_history=False)
    last = res.algorithm.pop
    U_last = last.get("X")
    parts = [U_last] + ([np.vstack(held)] if held else [])
    U_all = np.vstack(parts)
    X_all, Y_all, F_all, G_all = prob.evaluate(U_all)
    feasible = (G_all <= 0).all(axis=1) & np.isfinite(F_all).all(axis=1)
    if feasible.any():
        X_all, Y_all, F_all = X_all[feasible], Y_all[feasible], F_all[feasible]
    else:  # the least-violating designs: what the caller reports as infeasibility
        worst = np.max(G_all, axis=1)
        order = np.argsort(worst, kind="stable")[: max(1, min(len(worst), pop // 4))]
        X_all, Y_all, F_all = X_all[order], Y_all[order], F_all[order]
    front = nondominated(F_all)
    X_f, Y_f, F_f = X_all[front], Y_all[front], F_all[front]
    if refine_toward is not None and feasible.any() and n_refine > 0:
        z = _check_vector(where, "refine_toward", refine_toward, M)
        lo, hi = F_f.min(axis=0), F_f.max(axis=0)
        s = np.where(hi > lo, hi - lo, 1.0)
        w = None if weights is None else _check_vector(where, "weights", weights, M, positive=True)
        rows = np.argsort(achievement(F_f, z, s, w), kind="stable")[:n_refine]
        r = refine(predict, space, prob.index_names, prob.objectives, prob.constraints, X0=X_f[rows],
                   reference=z, scale=s, weights=w)
        prob.n_predictions += r.n_predictions
        good = r.feasible
        X_f = np.vstack([X_f, r.X[good]])
        Y_f = np.vstack([Y_f, r.Y[good]])
        F_f = np.vstack([F_f, r.F[good]])
        front = nondominated(F_f)
        X_f, Y_f, F_f = X_f[front], Y_f[front], F_f[front]
    X_last, Y_last, _, _ = prob.evaluate(U_last)
    return SearchResult(
        X=X_f, Y=Y_f, F=F_f, ids=np.arange(len(X_f)), n_candidates=prob.n_predictions,
        n_feasible=n_feasible[0] + int(((G_init <= 0).all(axis=1)).sum()),
        objective_names=tuple(o.name for o in prob.objectives), cloud_X=X_last, cloud_Y=Y_last,
        seconds=time.perf_counter() - start)

