"""Full-car ride model: 1000 designs x 9 ride conditions, and the batch RK4 against solve_ivp.

What it prints:

1. the wall time (and designs/s) of ``--n`` Sobol designs x every condition through
   the study engine (:func:`chassisopt.simulate.simulate`) on ``--workers`` local
   processes, as a study runs it; the CPU time of each condition's batches;
2. the same events for the first ``--n-ivp`` designs through a per-design
   reference integration (:meth:`FullCarRide.reference_evaluate`: scipy
   ``solve_ivp`` RK45 at ``--rtol``, dense output sampled at the record times,
   the same right-hand side and post-processing); per index the largest
   relative difference from the batch result (the target: within 1 %), and the
   CPU seconds per design and condition of both, with their ratio;
3. with ``--sweep-doc PATH``: the one-at-a-time sweep of the 36 variables written
   as a Markdown table (``docs/full_car_sweep.md``).

CPU times are ``time.process_time()`` of this process (the reference) and, for
the engine run, the CPU time of this process plus its worker processes
(``getrusage``): on a shared machine wall time also counts the other load, so
both are printed, with the wall time the CPU time would take on idle cores.

Usage::

    PYTHONPATH=src python benchmarks/bench_full_car.py --n 1000 --n-ivp 3
    PYTHONPATH=src python benchmarks/bench_full_car.py --n 0 --n-ivp 0 --sweep-doc docs/full_car_sweep.md
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

import numpy as np
from scipy.stats import qmc

from chassisopt.simulate import simulate
from chassisopt.simulate.executors import ProcessExecutor, SerialExecutor
from chassisopt.vehicle.full_car import FullCarRide
from chassisopt.vehicle.full_car.sweep import variable_sweep


def sobol_designs(model: FullCarRide, n: int, seed: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # balance warning when n is not a power of 2
        unit = qmc.Sobol(d=len(model.space), scramble=True, seed=seed).random(n)
    return model.space.from_unit(unit)


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its finished child processes (the engine's workers)."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


def full_run(model: FullCarRide, X: np.ndarray, workers: int) -> dict[str, np.ndarray]:
    """Every condition for every design through the engine; returns Y per condition (NaN where failed)."""
    keys = [str(i) for i in range(X.shape[0])]
    results = {c.name: np.full((X.shape[0], len(c.indexes)), np.nan) for c in model.conditions}
    cpu = {c.name: 0.0 for c in model.conditions}
    failed: dict[str, list[str]] = {}

    def on_batch(rec) -> None:
        rows = [int(k) for k in rec.keys]
        results[rec.condition][rows] = rec.evaluation.Y
        cpu[rec.condition] += rec.seconds
        for i in np.flatnonzero(~rec.evaluation.ok):
            failed.setdefault(rec.condition, []).append(rec.evaluation.message[i])

    executor = ProcessExecutor(workers) if workers > 1 else SerialExecutor()
    w0 = time.perf_counter()
    c0 = _cpu_seconds()
    summary = simulate(model, X, keys, executor=executor, on_batch=on_batch)
    wall = time.perf_counter() - w0
    cpu_total = _cpu_seconds() - c0
    n_runs = X.shape[0] * len(model.conditions)
    print(f"engine        : {X.shape[0]} designs x {len(model.conditions)} conditions on {workers} worker(s): "
          f"{wall:.1f} s wall ({wall / 60:.2f} min), {X.shape[0] / wall:.2f} designs/s "
          f"(all conditions), {n_runs / wall:.1f} design-conditions/s; {summary.failed} failed rows")
    print(f"  CPU time of this process and its workers: {cpu_total:.1f} s ({cpu_total / n_runs * 1e3:.1f} ms per "
          f"design-condition), i.e. {cpu_total / workers:.1f} s ({cpu_total / workers / 60:.2f} min) of wall time "
          f"on {workers} otherwise idle cores")
    for name, seconds in cpu.items():
        print(f"  {name:24s} {seconds:8.1f} s wall in batches ({seconds / X.shape[0] * 1e3:.1f} ms a design)")
    for name, messages in failed.items():
        print(f"  failed in {name}: {len(messages)}, e.g. {messages[0]}")
    return results


def reference_check(model: FullCarRide, X: np.ndarray, batch: dict[str, np.ndarray] | None, rtol: float,
                    max_step: float, conditions: list[str]) -> None:
    """solve_ivp design by design against the batch on the same designs."""
    worst = 0.0
    t_ivp = t_batch = 0.0
    for name in conditions:
        model.evaluate(X[:1], condition=name)  # road table cached
        t0 = time.process_time()
        ev_b = model.evaluate(X, condition=name)
        t_batch += time.process_time() - t0
        if batch is not None:  # the engine's numbers must be the same as this call's
            assert np.allclose(batch[name][: X.shape[0]], ev_b.Y, rtol=1e-12, equal_nan=True), name
        t0 = time.process_time()
        ev_r = model.reference_evaluate(X, name, rtol=rtol, max_step=max_step)
        t_ivp += time.process_time() - t0
        rel = np.abs(ev_b.Y - ev_r.Y) / np.abs(ev_r.Y)
        worst = max(worst, float(np.nanmax(rel)))
        for j, index in enumerate(model.condition(name).index_names):
            print(f"  {index:40s} batch {ev_b.Y[0, j]:11.5g}  solve_ivp {ev_r.Y[0, j]:11.5g}  "
                  f"max |rel. diff| over {X.shape[0]} designs {100 * np.nanmax(rel[:, j]):6.3f} %")
    n = X.shape[0] * len(conditions)
    print(f"reference     : solve_ivp RK45 rtol {rtol:g}, max_step {max_step * 1e3:g} ms: {t_ivp / n:.2f} s CPU per "
          f"design-condition; the batch of only {X.shape[0]} designs in one call {t_batch / n:.3f} s "
          f"({t_ivp / t_batch:.0f}x; at 1000 designs compare with the engine's CPU per design-condition); "
          f"largest difference {100 * worst:.3f} % ({'within' if worst <= 0.01 else 'NOT within'} 1 %)")


def bushing_deflections(model: FullCarRide) -> list[tuple[str, float, str]]:
    """Largest deflection from static (m) of each design bushing of the reference design, and where."""
    from chassisopt.vehicle.full_car.assembly import BUSHING, ELEMENTS
    from chassisopt.vehicle.integrate import integrate
    from chassisopt.vehicle.reference_car import BUSHINGS

    X = model.space.reference
    best = np.zeros(len(BUSHINGS))
    where = [""] * len(BUSHINGS)
    for cond in model.conditions:
        prob = model.problem(X, cond.name)
        d0 = (prob.rhs.B @ prob.y0.T[:24])[BUSHING, 0]
        peak = np.zeros(16)

        def out(t, y, dy, prob=prob, d0=d0, peak=peak):
            np.maximum(peak, np.abs((prob.rhs.B @ y.T[:24])[BUSHING, 0] - d0), out=peak)

        integrate(prob.rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, outputs=out, record_every=2)
        both = np.maximum(peak[:8], peak[8:])
        for j in np.flatnonzero(both > best):
            best[j], where[j] = both[j], cond.name
    assert [e[:-5] for e in ELEMENTS[BUSHING][:8]] == list(BUSHINGS)
    return [(b, float(v), w) for b, v, w in zip(BUSHINGS, best, where)]


def _inert_explanation(model: FullCarRide) -> list[str]:
    """Markdown lines on where the bushings deflect, measured on the reference design."""
    return [
        "## Where the bushings deflect (why the inert variables are inert)",
        "",
        "A linear limit or an exponent can only act where a bushing deflects beyond its linear",
        "zone (0.5-3 mm, reference 1.5 mm). The largest deflection from static of each bushing of",
        "the reference design over the nine events (either side):",
        "",
        "| bushing | largest deflection | event |",
        "|---|---:|---|",
        *[f"| `{b}` | {1e3 * v:.2f} mm | `{w}` |" for b, v, w in bushing_deflections(model)],
        "",
        "Where the deflection passes the linear limit (the longitudinal LCA and subframe",
        "directions, about 2 mm in the potholes), the progressive force adds to a bushing that is",
        "stiff against the springs and tyres in series with it, so the body-level indexes move by",
        "well under 1 %; the stiff radial directions (LCA front y, subframe z) stay inside their",
        "linear zone in every ride event. The subframe z mounts carry only the arms' pivot loads, in",
        "series with the much softer springs and tyres: their stiffness moves the indexes by 0.5-0.7 %.",
        "",
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=1000, help="designs of the engine run (default 1000; 0 skips)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--n-ivp", type=int, default=3, help="designs of the solve_ivp reference (default 3)")
    parser.add_argument("--ivp-conditions", default="", help="comma-separated conditions (default: all)")
    parser.add_argument("--rtol", type=float, default=1e-6, help="solve_ivp rtol (default 1e-6)")
    parser.add_argument("--max-step", type=float, default=2e-3,
                        help="solve_ivp max_step in s, so RK45 cannot step over an obstacle from rest")
    parser.add_argument("--seed", type=int, default=7, help="Sobol seed")
    parser.add_argument("--sweep-doc", default="", help="write the variable sweep table to this Markdown file")
    args = parser.parse_args()

    model = FullCarRide()
    p = model.parameter_set
    print(f"full_car_ride: 62 states a design, RK4 dt = {p.time_step * 1e3:g} ms, "
          f"obstacles {p.obstacle_duration:g} s, rough road {p.rough_road_duration:g} s")
    X = sobol_designs(model, max(args.n, args.n_ivp, 1), args.seed)
    X[0] = model.space.reference[0]
    batch = full_run(model, X[: args.n], args.workers) if args.n else None
    if args.n_ivp:
        conditions = args.ivp_conditions.split(",") if args.ivp_conditions else [c.name for c in model.conditions]
        reference_check(model, X[: args.n_ivp], batch, args.rtol, args.max_step, conditions)
    if args.sweep_doc:
        t0 = time.perf_counter()
        sweep = variable_sweep(model)
        seconds = time.perf_counter() - t0
        inert = sweep.inert(0.01)
        text = "\n".join([
            "# Full-car ride model: one-at-a-time sweep of the 36 design variables",
            "",
            "Each of the 36 design variables is set to its lower and to its upper bound with every other",
            "variable at the reference (73 designs x 9 ride conditions); the table gives the largest relative",
            "change of any of the 32 indexes against the reference design, and which index it is.",
            "A variable is inert if it moves no index by 1 % or more.",
            "",
            "Made with `PYTHONPATH=src python benchmarks/bench_full_car.py --n 0 --n-ivp 0 --sweep-doc "
            f"docs/full_car_sweep.md` ({seconds:.0f} s wall on a shared 2-core machine);",
            "the slow test `tests/test_full_car_slow.py::test_sweep_matches_the_documented_table` checks the inert set.",
            "",
            sweep.markdown(0.01),
            "",
            f"Inert variables: {', '.join(inert) if inert else 'none'}.",
            "",
            *(_inert_explanation(model) if inert else []),
            "## The reference design's indexes",
            "",
            "| index | unit | value |",
            "|---|---|---:|",
            *[f"| `{name}` | {unit} | {value:.4g} |" for name, unit, value in zip(
                sweep.indexes, [i.unit for _, i in model.indexes], sweep.reference)],
            "",
        ])
        with open(args.sweep_doc, "w", encoding="utf-8") as fh:
            fh.write(text)
        print(f"sweep         : {seconds:.0f} s; inert: {inert or 'none'}; written to {args.sweep_doc}")


if __name__ == "__main__":
    main()
