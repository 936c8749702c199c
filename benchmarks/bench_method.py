"""The whole method against its peers at equal budgets of exact runs, on problems with known fronts.

Every method gets the same number B of exact model evaluations and is scored
on the non-dominated set of *everything it evaluated exactly*, in objectives
normalised by the exact front (ideal -> 0, nadir -> 1): the hypervolume at the
reference point 1.1 divided by the exact front's, and the IGD to the exact front.

Methods
-------
infill
    The default: a Sobol DOE of ``max(2 (n_vars + 1), B/4)`` runs, then infill
    rounds of ``max(4, B/16)`` designs (:func:`chassisopt.infill.infill` at its
    defaults: kriging warm-started each round, local steps from the verified
    front, NSGA-III on the predicted means with its designs run only near the
    verified front, a quarter of each batch minimising the balanced pick's
    achievement function) until B runs are spent.
coverage
    The rounds with ``batch="coverage"`` and no aimed designs, from the smallest
    design of experiments the kriging takes (``2 (n_vars + 1)`` runs): each round
    the designs that most lower the mean distance from the predicted front to the
    verified front, for a verified front spread evenly over the whole front.
coverage-exact
    The same rounds with the exact model in place of the kriging: what the choice
    itself reaches when the predicted front is the exact one, so that the gap
    between ``coverage`` and ``coverage-exact`` is what the surrogate costs.
one-shot
    The seed's procedure: B/2 Sobol training runs, B/8 validation runs, the
    reference design, the best of quadratic and kriging per index, 10^5
    candidates, the rest of B verifying a spread of the surrogate front.
NSGA-II
    pymoo, population ``max(8, B/8)``.
TPE, Optuna-NSGA-II
    Optuna's default multi-objective sampler and its NSGAIISampler.
qLogNEHVI
    BoTorch, where it is importable (it is never a dependency of the package): batches of
    ``max(4, B/16)`` after the same DOE as ours, each chosen one design at a time.

    python benchmarks/bench_method.py [--budgets 64 128 256 512] [--problems zdt1 dtlz2 linear_quarter_car]
        [--seeds 1 2 3] [--methods infill coverage coverage-exact one-shot nsga2 tpe optuna-nsga2 qlognehvi]

Linear algebra runs on one thread (set below before numpy loads): on a shared
machine a multi-threaded BLAS slows the kriging fits by an order of magnitude.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import time

import numpy as np

from chassisopt.doe import design_of_experiments
from chassisopt.infill import infill, kriging_fit
from chassisopt.objectives import Objective
from chassisopt.pareto import hypervolume, igd, nondominated
from chassisopt.problems import problem
from chassisopt.search import search
from chassisopt.surrogates import compare_surrogates
from chassisopt.verify import select_for_verification

METHODS = ("infill", "coverage", "coverage-exact", "one-shot", "nsga2", "tpe", "optuna-nsga2", "qlognehvi")


def _evaluate(model):
    def evaluate(X):
        ev = model.evaluate_all(X)
        return ev.Y, ev.ok

    return evaluate


def ours_infill(model, budget: int, seed: int, doe_share: float = 1 / 4, per_round: int | None = None,
                fit=None, **options) -> np.ndarray:
    d = len(model.space)
    names = model.index_names
    n0 = max(2 * (d + 1), int(budget * doe_share))
    X0 = design_of_experiments(model.space, n0, rng=seed).train
    evaluate = _evaluate(model)
    Y0, ok0 = evaluate(X0)
    res = infill(evaluate, X0, Y0, ok0, fit or kriging_fit(model.space), model.space, names,
                 [Objective(n) for n in names], budget=budget - n0, per_round=per_round or max(4, budget // 16),
                 stop=None, rng=seed, **options)
    assert res.state.n_runs == budget
    return res.state.Y[res.state.ok]


def ours_coverage(model, budget: int, seed: int) -> np.ndarray:
    return ours_infill(model, budget, seed, doe_share=0.0, batch="coverage", aim_share=0.0)


class _ExactPredictor:
    """The model itself as the rounds' predictor: no standard deviation, no fitting."""

    def __init__(self, model) -> None:
        self.model = model

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.model.evaluate_all(X).Y


def ours_coverage_exact(model, budget: int, seed: int) -> np.ndarray:
    def fit(X, Y, warm):
        return _ExactPredictor(model), {}

    return ours_infill(model, budget, seed, doe_share=0.0, fit=fit, batch="coverage", aim_share=0.0)


def ours_one_shot(model, budget: int, seed: int) -> np.ndarray:
    n_train, n_val = budget // 2, budget // 8
    n_verify = budget - n_train - n_val - 1  # the reference design is an exact run too
    d = design_of_experiments(model.space, n_train, validation=n_val, rng=seed)
    names = model.index_names
    ev_train, ev_val = model.evaluate_all(d.train), model.evaluate_all(d.validation)
    cmp = compare_surrogates(d.train, ev_train.Y, d.validation, ev_val.Y, kinds=("quadratic", "kriging"),
                             names=names, lower=model.space.lower, upper=model.space.upper, cv_folds=0, rng=seed)
    res = search(cmp.surrogate_set().predict, model.space, names, [Objective(n) for n in names], n=100_000,
                 rng=seed)
    Xv = res.X[select_for_verification(res.F, n_verify)]
    runs = [model.evaluate_all(X) for X in (np.atleast_2d(d.reference), d.train, d.validation, Xv)]
    assert sum(len(r.Y) for r in runs) <= budget
    return np.vstack([r.Y[r.ok] for r in runs])


def nsga2(model, budget: int, seed: int) -> np.ndarray:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    seen = []

    class P(Problem):
        def __init__(self):
            super().__init__(n_var=len(model.space), n_obj=len(model.index_names), xl=model.space.lower,
                             xu=model.space.upper)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = model.evaluate_all(X).Y
            seen.append(out["F"].copy())

    minimize(P(), NSGA2(pop_size=max(8, budget // 8)), ("n_evals", budget), seed=seed, verbose=False)
    return np.vstack(seen)[:budget]


def _optuna(model, budget: int, seed: int, sampler_name: str) -> np.ndarray:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = model.space
    sampler = (optuna.samplers.TPESampler(seed=seed) if sampler_name == "tpe"
               else optuna.samplers.NSGAIISampler(seed=seed))
    study = optuna.create_study(directions=["minimize"] * len(model.index_names), sampler=sampler)

    def objective(trial):
        x = np.array([[trial.suggest_float(v.name, v.lower, v.upper) for v in space]])
        return tuple(float(y) for y in model.evaluate_all(x).Y[0])

    study.optimize(objective, n_trials=budget)
    return np.array([t.values for t in study.trials if t.values is not None])


def qlognehvi(model, budget: int, seed: int) -> np.ndarray:
    import torch
    from botorch.acquisition.multi_objective.logei import (
        qLogNoisyExpectedHypervolumeImprovement,
    )
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from botorch.optim import optimize_acqf
    from gpytorch.mlls import ExactMarginalLogLikelihood

    torch.manual_seed(seed)
    d = len(model.space)
    n0 = max(2 * (d + 1), budget // 4)
    q = max(4, budget // 16)
    U = torch.tensor(model.space.to_unit(design_of_experiments(model.space, n0, rng=seed).train))
    Y = torch.tensor(model.evaluate_all(model.space.from_unit(U.numpy())).Y)
    bounds = torch.stack([torch.zeros(d), torch.ones(d)]).double()
    while len(U) < budget:
        gp = SingleTaskGP(U, -Y)
        fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
        ref = (-Y).min(dim=0).values - 0.1 * (Y.max(dim=0).values - Y.min(dim=0).values)
        acq = qLogNoisyExpectedHypervolumeImprovement(gp, ref_point=ref, X_baseline=U, prune_baseline=True)
        # the batch greedily, one design at a time given the earlier ones, as BoTorch's multi-objective
        # tutorial does: optimised jointly, its inclusion-exclusion runs over the 2^q - 1 subsets of the batch
        cand, _ = optimize_acqf(acq, bounds=bounds, q=min(q, budget - len(U)), num_restarts=4, raw_samples=128,
                                sequential=True, options={"batch_limit": 5, "maxiter": 200})
        U = torch.cat([U, cand])
        Y = torch.cat([Y, torch.tensor(model.evaluate_all(model.space.from_unit(cand.numpy())).Y)])
    return Y.numpy()


RUNNERS = {"infill": ours_infill, "coverage": ours_coverage, "coverage-exact": ours_coverage_exact,
           "one-shot": ours_one_shot, "nsga2": nsga2,
           "tpe": lambda m, b, s: _optuna(m, b, s, "tpe"),
           "optuna-nsga2": lambda m, b, s: _optuna(m, b, s, "nsga2"), "qlognehvi": qlognehvi}
LABELS = {"infill": "ours (infill)", "coverage": "ours (coverage)", "coverage-exact": "ours (cov., exact)",
          "one-shot": "ours (one-shot)",
          "nsga2": "pymoo NSGA-II", "tpe": "Optuna TPE", "optuna-nsga2": "Optuna NSGA-II", "qlognehvi": "BoTorch qLogNEHVI"}


def exact_front(model) -> np.ndarray:
    return model.exact_front()[1] if model.name == "linear_quarter_car" else model.exact_front(2000)[1]


def score(F: np.ndarray, true_front: np.ndarray) -> tuple[float, float]:
    """(hypervolume / the exact front's, IGD), both on objectives normalised by the exact front."""
    lo, hi = true_front.min(axis=0), true_front.max(axis=0)
    N = (F - lo) / (hi - lo)
    T = (true_front - lo) / (hi - lo)
    ref = np.full(N.shape[1], 1.1)
    front = N[nondominated(N)]
    return hypervolume(front, ref) / hypervolume(T, ref), igd(front, T)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budgets", type=int, nargs="+", default=[64, 128, 256, 512])
    ap.add_argument("--problems", nargs="+", default=["zdt1", "dtlz2", "linear_quarter_car"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    args = ap.parse_args()
    methods = list(args.methods)
    if "qlognehvi" in methods:
        try:
            import botorch  # noqa: F401
        except ImportError:
            print("BoTorch qLogNEHVI: not run (botorch is not installed; pip install -e '.[botorch]' to compare)")
            methods.remove("qlognehvi")
    print(f"median over seeds {args.seeds}; HV = hypervolume / the exact front's (reference 1.1 on objectives "
          f"normalised by the exact front), IGD on the same normalised objectives, t = wall time per run")
    print(f"{'problem':<20s} {'budget':>6s} {'method':<18s} {'HV':>7s} {'IGD':>8s} {'t':>8s}"
          + ("  HV / IGD of each seed" if len(args.seeds) > 1 else ""))
    for name in args.problems:
        model = problem(name)
        true_front = exact_front(model)
        for budget in args.budgets:
            for method in methods:
                hvs, igds, secs = [], [], []
                for seed in args.seeds:
                    t0 = time.perf_counter()
                    F = RUNNERS[method](model, budget, seed)
                    secs.append(time.perf_counter() - t0)
                    if len(F) > budget:
                        raise RuntimeError(f"{method} spent {len(F)} exact runs, more than the budget {budget}")
                    hv, d = score(F, true_front)
                    hvs.append(hv)
                    igds.append(d)
                print(f"{name:<20s} {budget:>6d} {LABELS[method]:<18s} {statistics.median(hvs):>7.4f} "
                      f"{statistics.median(igds):>8.5f} {statistics.median(secs):>7.1f}s"
                      + ("  " + " ".join(f"{v:.4f}/{g:.5f}" for v, g in zip(hvs, igds)) if len(hvs) > 1 else ""),
                      flush=True)


if __name__ == "__main__":
    main()
