"""What is attainable: the mean improvement a long optimisation finds on a study's exact model.

    python scripts/headroom_exact.py STUDY [--evaluations 3264] [--population 64] [--workers 2] [--out FILE.json]
    python scripts/headroom_exact.py STUDY --local --start A.json [--start-study OTHER] [--out B.json]

The criterion is the one of the mean pick: the mean Δ% against the reference design over
the indexes to minimise (negative is better), on exact values, among designs that meet
every constraint of the study on their exact values. pymoo's genetic algorithm
(feasibility first, then the criterion) minimises it on the exact model, starting from the
reference design and Sobol designs, for *evaluations* exact runs: 10-20 times what the
method spends on the same study gives the value the method's own result is measured
against (``scripts/headroom_figure.py --attainable``). Each generation's best is written to the
JSON file as it is reached, so a long run that is stopped keeps what it found.

``--local`` runs a (1+λ) evolution strategy instead, with λ the population: each generation
perturbs the best design so far in every variable (normal steps of σ on the unit cube, from
0.05, grown 1.5× after a generation that improves and halved after one that does not) and
keeps the best design that meets every constraint. It starts from the best design of earlier
runs of this script (``--start``) and of a study's exact designs (``--start-study``, read-only):
what a long optimisation reaches from the best designs known.

Only studies of built-in models: this script runs the model, and it does not import a
study folder's own code.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from chassisopt.decide import improvements

_MODEL = None


def _start(path: str) -> None:
    global _MODEL
    from chassisopt.study import Study

    _MODEL = Study.open(path, execute=False).model


def _run(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ev = _MODEL.evaluate_all(X)
    return ev.Y, ev.ok


class ExactModel:
    """The study's model on *workers* processes: ``(Y, ok)`` for a batch of designs."""

    def __init__(self, path: Path, workers: int) -> None:
        self.pool = ProcessPoolExecutor(workers, initializer=_start, initargs=(str(path),))
        self.workers = workers
        self.n_runs = 0

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        parts = [p for p in np.array_split(X, self.workers) if len(p)]
        out = list(self.pool.map(_run, parts))
        self.n_runs += len(X)
        return np.vstack([y for y, _ in out]), np.concatenate([ok for _, ok in out])


def criterion(Y: np.ndarray, ok: np.ndarray, X: np.ndarray, study, y_ref: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and worst Δ% over the minimised indexes, and each constraint's violation (failed runs: inf)."""
    names = list(study.model.index_names)
    delta = -improvements(Y, y_ref, names, [o for o in study.objectives() if o.sense == "min"])
    G = np.empty((len(X), len(study.constraints())))
    for j, c in enumerate(study.constraints()):
        values = Y[:, names.index(c.name)] if c.name in names else X[:, study.space.index(c.name)]
        G[:, j] = c.violation(values)
    bad = ~ok | ~np.isfinite(Y).all(axis=1)
    G[bad] = np.inf
    mean = np.where(bad, np.inf, delta.mean(axis=1))
    return mean, np.where(bad, np.inf, delta.max(axis=1)), np.nan_to_num(G, nan=np.inf)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--evaluations", type=int, default=3264, help="exact runs of the optimisation")
    ap.add_argument("--population", type=int, default=64)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, help="JSON file (default: STUDY/headroom_exact.json)")
    ap.add_argument("--local", action="store_true", help="a (1+λ) evolution strategy from the best known design")
    ap.add_argument("--start", type=Path, nargs="*", default=[], help="JSON files of earlier runs (with --local)")
    ap.add_argument("--start-study", type=Path, nargs="*", default=[],
                    help="studies whose best exact design meeting every constraint is a start (with --local)")
    args = ap.parse_args()

    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from scipy.stats import qmc

    from chassisopt.study import Study

    study = Study.open(args.study, execute=False)
    if study.code() is not None:
        raise SystemExit(f"{args.study}: runs its own code ({study.code()}); this script runs built-in models only")
    out = args.out or (Path(study.folder) / "headroom_exact.json")
    space = study.space
    model = ExactModel(Path(study.path), args.workers)
    y_ref, ok_ref = model(space.reference)
    if not ok_ref[0]:
        raise SystemExit(f"{args.study}: the reference design failed on the exact model")
    y_ref = y_ref[0]
    history: list[dict] = []
    best = {"mean": np.inf}
    start = time.perf_counter()

    class Exact(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=len(space), n_obj=1, n_ieq_constr=len(study.constraints()),
                             xl=space.lower, xu=space.upper)

        def _evaluate(self, X, out_, *args_, **kwargs_):
            Y, ok = model(X)
            mean, worst, G = criterion(Y, ok, X, study, y_ref)
            out_["F"] = np.where(np.isfinite(mean), mean, 1e9)[:, None]
            out_["G"] = np.where(np.isfinite(G), G, 1e9)
            feasible = np.isfinite(mean) & (G <= 0).all(axis=1)
            if feasible.any():
                i = int(np.argmin(np.where(feasible, mean, np.inf)))
                if mean[i] < best["mean"]:
                    best.update(mean=float(mean[i]), worst=float(worst[i]), x=X[i].tolist(), y=Y[i].tolist(),
                                at_run=model.n_runs - len(X) + i + 1)

    class Record(Callback):
        def notify(self, algorithm):
            history.append({"runs": model.n_runs, "best_mean": best["mean"],
                            "seconds": round(time.perf_counter() - start, 1)})
            _write(out, args, study, history, best, y_ref)
            print(f"{model.n_runs:6d} exact runs: best mean Δ% {best['mean']:+.3f} "
                  f"({time.perf_counter() - start:.0f} s)", flush=True)

    budget = args.evaluations - 1  # the reference ran first
    if args.local:
        starts = _starts(args, space)
        if not starts:
            raise SystemExit("--local needs --start or --start-study with a design that meets every constraint")
        problem, record = Exact(), Record()
        X0 = np.array([x for x, _ in starts])
        Y0, ok0 = model(X0)
        mean0, worst0, G0 = criterion(Y0, ok0, X0, study, y_ref)
        feasible0 = np.isfinite(mean0) & (G0 <= 0).all(axis=1)
        if not feasible0.any():
            raise SystemExit("--local: no start meets every constraint on this study's exact model")
        i = int(np.argmin(np.where(feasible0, mean0, np.inf)))
        best.update(mean=float(mean0[i]), worst=float(worst0[i]), x=X0[i].tolist(), y=Y0[i].tolist(),
                    at_run=model.n_runs - len(X0) + i + 1)
        best["start"] = float(mean0[i])
        rng = np.random.default_rng(args.seed)
        sigma = 0.05
        while model.n_runs < args.evaluations:
            lam = min(args.population, args.evaluations - model.n_runs)
            u = space.to_unit(np.asarray(best["x"])[None])[0]
            X = space.from_unit(np.clip(u + sigma * rng.standard_normal((lam, len(space))), 0.0, 1.0))
            before = best["mean"]
            out_: dict = {}
            problem._evaluate(X, out_)
            sigma = min(0.2, 1.5 * sigma) if best["mean"] < before else max(1e-3, 0.5 * sigma)
            record.notify(None)
    else:
        U = qmc.Sobol(len(space), scramble=True, rng=np.random.default_rng(args.seed)).random(args.population - 1)
        initial = np.vstack([space.reference, space.from_unit(U)])
        algorithm = GA(pop_size=args.population, sampling=initial, eliminate_duplicates=True)
        minimize(Exact(), algorithm, ("n_eval", budget), seed=args.seed, callback=Record(), verbose=False)
    model.pool.shutdown()
    _write(out, args, study, history, best, y_ref)
    print(f"best mean Δ% over the minimised indexes: {best['mean']:+.3f} (worst index {best.get('worst', np.nan):+.2f} %)"
          f" after {model.n_runs} exact runs, found at run {best.get('at_run')}; written to {out}")


def _starts(args, space) -> list[tuple[np.ndarray, float]]:
    """The best designs of earlier runs and of studies' exact designs meeting every constraint."""
    out = []
    for path in args.start:
        data = json.loads(path.read_text())
        if "x" in data["best"]:
            out.append((np.asarray(data["best"]["x"]), float(data["best"]["mean"])))
    for path in args.start_study:
        import sys

        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from headroom_figure import best_design

        x = best_design(path)
        if x is not None:
            out.append((x, np.nan))
    for x, _ in out:
        if x.shape != (len(space),):
            raise SystemExit(f"a start has {x.shape[0]} variables, the study {len(space)}")
    return out


def _write(out: Path, args, study, history, best, y_ref) -> None:
    optimiser = (f"(1+{args.population}) evolution strategy from the best known design" if args.local else
                 f"pymoo GA, population {args.population}")
    out.write_text(json.dumps({
        "study": study.spec.study.name, "criterion": "mean delta % over the minimised indexes (negative is better)",
        "optimiser": f"{optimiser}, seed {args.seed}", "evaluations": args.evaluations,
        "variables": list(study.space.names), "reference_y": list(map(float, y_ref)),
        "index_names": list(study.model.index_names), "best": best, "history": history}, indent=1))


if __name__ == "__main__":
    main()
