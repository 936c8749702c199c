"""Exact evaluations per second of the engine-suspension models: batched against a per-design loop.

For each layout (``engine_three_mounts``, ``engine_two_mounts_rod``,
``engine_three_mounts_rod``) it prints:

1. designs/s of one batched ``evaluate`` call per running condition over
   ``--n`` Sobol designs, and of ``evaluate_all`` (every condition: one full
   exact evaluation of a design);
2. designs/s of the same model called one design at a time over the first
   ``--n-loop`` designs (the naive loop), and the ratio;
3. the largest difference between the two (they must agree to round-off).

CPU times are ``time.process_time()`` of this single process; on a shared
machine they are the fair comparison, wall time also counts the other load.
The study executor spreads batches over its worker processes.

Usage::

    PYTHONPATH=src python benchmarks/bench_engine.py --n 1024 --n-loop 64
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from scipy.stats import qmc

from chassisopt.registry import build_builtin

LAYOUTS = ("engine_three_mounts", "engine_two_mounts_rod", "engine_three_mounts_rod")


def _timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1024, help="designs of the batched calls")
    parser.add_argument("--n-loop", type=int, default=64, help="designs of the per-design loop")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for name in LAYOUTS:
        model = build_builtin(name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            X = model.space.from_unit(qmc.Sobol(len(model.space), scramble=True, seed=args.seed).random(args.n))
        print(f"\n{name}: {len(model.space)} variables, {len(model.index_names)} indexes, {args.n} designs")
        for cond in model.conditions:
            _, cpu, wall = _timed(lambda: model.evaluate(X, condition=cond.name))
            print(f"  {cond.name:<16s} batched {args.n / cpu:10.0f} designs/s (CPU {cpu:.3f} s, wall {wall:.3f} s)")
        batch, cpu_b, wall_b = _timed(lambda: model.evaluate_all(X))
        loop, cpu_l, wall_l = _timed(lambda: [model.evaluate_all(x[None]) for x in X[: args.n_loop]])
        Y_loop = np.vstack([e.Y for e in loop])
        rate_b, rate_l = args.n / cpu_b, args.n_loop / cpu_l
        diff = np.nanmax(np.abs(Y_loop - batch.Y[: args.n_loop]))
        print(f"  every condition: batched {rate_b:8.0f} designs/s (CPU {cpu_b:.2f} s, wall {wall_b:.2f} s); "
              f"one design per call {rate_l:6.0f} designs/s (CPU {cpu_l:.2f} s); ratio {rate_b / rate_l:.1f}x; "
              f"max |difference| {diff:.2e}; failed rows {batch.n_failed}")


if __name__ == "__main__":
    main()
