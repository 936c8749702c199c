"""Search of 10^6 candidates on surrogates, then the optimiser: evaluation, constraints, Pareto filtering.

A multi-output MLP is fitted on 512 runs of a smooth 36-variable test function
with 12 outputs (10 objectives, 2 constrained); or, with ``--study``, the surrogates,
objectives and constraints of a study whose search has run (the body-suspension example:
28 variables, 40 kept objectives, 49 constraints). ``search`` evaluates the Sobol candidates in
chunks, applies the constraints and keeps the Pareto set in the streaming archive; with
``--optimise`` (the default), NSGA-III then runs from that front and the designs nearest
the ideal point are refined (:func:`chassisopt.front.optimise_front`), as the search stage's
``method = "optimise"`` does. Prints the wall time of each part and the peak memory (the process's
maximum resident set size; nothing is traced, as tracing slows the optimiser's Python several-fold).

    python benchmarks/bench_search.py [--n 1000000] [--objectives 10] [--study examples-run/body]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from chassisopt import DesignSpace, Variable, design_of_experiments
from chassisopt.objectives import Constraint, Objective
from chassisopt.front import optimise_front
from chassisopt.search import search
from chassisopt.surrogates import make_surrogate


def test_function(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    d = X.shape[1]
    A = rng.normal(size=(d, k))
    B = rng.normal(size=(d, k)) / d
    U = (X - 0.5) * 2
    return 3 + U @ A / np.sqrt(d) + (U ** 2) @ B + 0.3 * np.sin(U[:, :k] * 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--objectives", type=int, default=10)
    ap.add_argument("--runs", type=int, default=512)
    ap.add_argument("--vars", type=int, default=36)
    ap.add_argument("--study", help="a study folder whose fit has run: its surrogates, objectives, constraints")
    ap.add_argument("--generations", type=int, default=200, help="NSGA-III generations (0: the search alone)")
    args = ap.parse_args()
    if args.study:
        return study_bench(args)
    k = args.objectives + 2
    space = DesignSpace(tuple(Variable(f"x{i}", 0.0, 1.0, 0.5) for i in range(args.vars)))
    d = design_of_experiments(space, args.runs, rng=0)
    Y = test_function(d.train, k, np.random.default_rng(1))
    t0 = time.perf_counter()
    nn = make_surrogate("neural", random_state=0).fit(d.train, Y, lower=space.lower, upper=space.upper)
    t_fit = time.perf_counter() - t0
    X = d.train[:4096] if args.runs >= 4096 else np.random.default_rng(2).random((65536, args.vars))
    t0 = time.perf_counter()
    nn.predict(X)
    per = (time.perf_counter() - t0) / len(X)
    names = [f"y{j}" for j in range(k)]
    objectives = [Objective(n) for n in names[: args.objectives]]
    # constraints that cut about a third of the candidates each
    cand = nn.predict(np.random.default_rng(3).random((20000, args.vars)))
    constraints = [Constraint(names[-2], max=float(np.quantile(cand[:, -2], 0.67))),
                   Constraint(names[-1], min=float(np.quantile(cand[:, -1], 0.33)))]
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    res = search(nn.predict, space, names, objectives, constraints, n=args.n, rng=4)
    t_search = time.perf_counter() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"surrogate: MLP fitted on {args.runs} runs x {args.vars} variables x {k} outputs in {t_fit:.1f} s; "
          f"prediction {1e6 * per:.2f} us/design")
    print(f"search: {args.n:,} candidates, {args.objectives} objectives, 2 constraints: {res.n_feasible:,} feasible, "
          f"{len(res.ids):,} Pareto-optimal")
    print(f"wall time {t_search:.1f} s (prediction alone about {per * args.n:.1f} s); "
          f"process max RSS {max(rss0, rss1) / 1024:.0f} MiB")
    if args.generations:
        _optimise(nn.predict, space, names, objectives, constraints, res, args.generations, t_search)


def _optimise(predict, space, names, objectives, constraints, res, generations: int, t_search: float) -> None:
    # not traced: tracemalloc slows the optimiser's many small Python objects about 3-fold
    t0 = time.perf_counter()
    found = optimise_front(predict, space, names, objectives, constraints, res, n_generations=generations, rng=5)
    t_opt = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"optimiser: NSGA-III {generations} generations from the front + refinement of {len(found.refined)} "
          f"designs: {found.n_predictions:,} predictions, front {len(found.ids):,} designs "
          f"({found.n_optimised:,} found by the optimiser) in {t_opt:.1f} s")
    print(f"search + optimiser: {t_search + t_opt:.1f} s wall; process max RSS {rss / 1024:.0f} MiB")


def study_bench(args) -> None:
    """The search and the optimiser on a study's own surrogates, objectives and constraints."""
    from chassisopt.study import Study

    study = Study.open(args.study, execute=False)
    with study.store(readonly=True) as store:
        names = list(study.surrogate_outputs(store))
        objectives = list(study.kept_objectives(store))
    constraints = list(study.constraints())
    sset = study.surrogates()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    res = search(sset.predict, study.space, names, objectives, constraints, n=args.n, rng=4,
                 stages=sset.output_stages())
    t_search = time.perf_counter() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"study {study.spec.study.name}: {len(study.space)} variables, {len(objectives)} objectives, "
          f"{len(constraints)} constraints, surrogates {sset!r}")
    print(f"search: {args.n:,} candidates: {res.n_feasible:,} feasible, {len(res.ids):,} Pareto-optimal in "
          f"{t_search:.1f} s; process max RSS {max(rss0, rss1) / 1024:.0f} MiB")
    if args.generations:
        _optimise(sset.predict, study.space, names, objectives, constraints, res, args.generations, t_search)


if __name__ == "__main__":
    main()
