"""The study database: ``table()`` by indexed queries against a full scan, and what a checkpoint costs.

The store: 10^4 train designs (8 variables) and 10^3 validation designs, 10 running conditions of 3
indexes each, 1 % failed rows, written in batches of 100 rows per condition. Timed, best of
``--repeat``:

* ``table()`` of every design and of the validation role alone: the SQLite store's indexed queries
  (one primary-key lookup per design and condition, one JSON parse per condition) against the
  generic join of :class:`~chassisopt.store.base.BaseStore` (every evaluation read and parsed in
  Python, as the store did before its queries were indexed); the results must be equal;
* ``failures()``, ``last_failure()``, ``status_counts()`` (the status index);
* writing the whole store with the passive WAL checkpoint after every batch against the same
  writes without it.

Run:  python benchmarks/bench_store.py  [--designs 10000] [--conditions 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from chassisopt.store import Store
from chassisopt.store.base import join_table


def _write(path: Path, n: int, n_val: int, conditions: int, *, checkpoint: bool) -> float:
    rng = np.random.default_rng(0)
    keys = [f"{i:024x}" for i in range(n + n_val)]
    start = time.perf_counter()
    with Store(path) as store:
        if not checkpoint:
            store._checkpoint = lambda: None  # type: ignore[method-assign]  # the cost measured here
        store.put_designs("train", rng.random((n, 8)), keys[:n])
        store.put_designs("validation", rng.random((n_val, 8)), keys[n:])
        for c in range(conditions):
            for b in range(0, len(keys), 100):
                batch = keys[b:b + 100]
                failed = rng.random(len(batch)) < 0.01
                Y = rng.random((len(batch), 3))
                Y[failed] = np.nan
                store.put_evaluations(f"condition{c}", batch, Y, np.where(failed, "failed", "ok"),
                                      np.where(failed, "diverged at 1.25 s", ""), 0.5)
    return time.perf_counter() - start


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _same(a, b) -> bool:
    return (a.keys == b.keys and a.status == b.status and a.message == b.message
            and np.array_equal(a.X, b.X) and np.array_equal(a.Y, b.Y, equal_nan=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=10_000)
    ap.add_argument("--conditions", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, n_val, nc = args.designs, args.designs // 10, args.conditions
    layout = [(f"condition{c}", 3) for c in range(nc)]
    with tempfile.TemporaryDirectory() as tmp:
        bare = _write(Path(tmp) / "bare.db", n, n_val, nc, checkpoint=False)
        with_ckpt = _write(Path(tmp) / "study.db", n, n_val, nc, checkpoint=True)
        path = Path(tmp) / "study.db"
        size = path.stat().st_size
        print(f"store: {n} + {n_val} designs x {nc} conditions = {(n + n_val) * nc:,} evaluations, "
              f"{size / 1e6:.1f} MB")
        print(f"write in batches of 100: {with_ckpt:.2f} s with a checkpoint after each batch, {bare:.2f} s "
              f"without ({with_ckpt / bare:.2f}x)")
        with Store(path, readonly=True) as store:
            for role in (None, "validation"):
                t_new, new = _best(lambda role=role: store.table(layout, role), args.repeat)
                t_old, old = _best(lambda role=role: join_table(store.designs(role), store.evaluations(), layout),
                                   args.repeat)
                assert _same(new, old), f"table({role}) differs from the generic join"
                print(f"table(role={role!r:12}) {len(new.keys):6d} designs: indexed {t_new * 1e3:8.1f} ms, "
                      f"full scan {t_old * 1e3:8.1f} ms ({t_old / t_new:.1f}x)")
            for name in ("failures", "last_failure", "status_counts"):
                t, _ = _best(getattr(store, name), args.repeat)
                print(f"{name + '()':16s} {t * 1e3:8.2f} ms")


if __name__ == "__main__":
    main()
