"""Non-dominated filtering: chassisopt.pareto.nondominated against moocore, paretoset and pymoo.

Run from the repository root (the ``bench`` extra installs the peers)::

    python benchmarks/bench_pareto.py                          # n = 1e4..1e6, k = 2, 3, 5, 10
    python benchmarks/bench_pareto.py --sizes 1e4,1e5 --objectives 3,5 --repeat 3
    python benchmarks/bench_pareto.py --kinds front,shell --cap 20

Data (minimisation, n points, k objectives, seeded):

* ``uniform``: independent U(0, 1) objectives; small fronts.
* ``front``: a point of the unit simplex (Dirichlet(1)) plus U(0, ``--noise``)
  noise in every objective (default 0.3): front-like data, dense near the
  front, as in DESIGN.md's measurements (moocore ~0.25 s for k = 3 and ~1.3 s
  for k = 5 at n = 10^6 on the 2-core machine; at k = 10 a third of the rows,
  338 714, are on the front: moocore 23.3 s, ours 9.4 s, CPU time under load).
* ``shell``: the positive octant of the unit sphere with 10 % radial noise: a
  thin front where dominated points are only dominated by close neighbours
  (the hard case for any pre-filter).

Every library sees the same array in the same run, interleaved; times are the
best of ``--repeat`` runs (wall clock, or this process's CPU time with
``--clock cpu``, steadier on a shared machine; runs under 50 ms are repeated
up to about 0.5 s); ratios are to moocore. A peer that took more than
``--cap`` seconds at a smaller n (same data kind and k) is skipped at larger
n, and so is one whose time at the previous n, scaled linearly with n (a
lower bound), exceeds the cap. paretoset is warmed up first so numba's
compilation is not timed. Peers used:

* ``moocore.is_nondominated`` (keep-first duplicates, as ours);
* ``paretoset.paretoset(costs, distinct=True)`` (numba);
* ``pymoo_nds``: ``NonDominatedSorting().do(F, only_non_dominated_front=True)``;
  in pymoo >= 0.6.2 it ranks every front with ``moocore.pareto_rank``;
* ``pymoo_find``: ``pymoo.util.nds.non_dominated_sorting.find_non_dominated``,
  pymoo's fastest (a wrapper of moocore that keeps duplicates). pymoo's own
  compiled sorts (efficient / best-order) were 30-100x slower at n = 10^5.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable

import numpy as np


def uniform(n: int, k: int, rng: np.random.Generator, noise: float) -> np.ndarray:
    return rng.random((n, k))


def front(n: int, k: int, rng: np.random.Generator, noise: float) -> np.ndarray:
    return rng.dirichlet(np.ones(k), n) + noise * rng.random((n, k))


def shell(n: int, k: int, rng: np.random.Generator, noise: float) -> np.ndarray:
    d = np.abs(rng.standard_normal((n, k)))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * (1.0 + 0.1 * rng.random((n, 1)))


KINDS = {"uniform": uniform, "front": front, "shell": shell}


def _libraries(names: list[str]) -> dict[str, Callable[[np.ndarray], int]]:
    """name -> function returning the front size. Missing peers are reported and left out."""
    libs: dict[str, Callable[[np.ndarray], int]] = {}
    for name in names:
        try:
            if name == "ours":
                from chassisopt.pareto import nondominated
                libs[name] = lambda F: int(nondominated(F).sum())
            elif name == "moocore":
                import moocore
                libs[name] = lambda F: int(moocore.is_nondominated(F).sum())
            elif name == "paretoset":
                from paretoset import paretoset
                paretoset(np.random.default_rng(0).random((200, 3)))  # numba compilation, untimed
                libs[name] = lambda F: int(paretoset(F, distinct=True).sum())
            elif name == "pymoo_nds":
                from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
                nds = NonDominatedSorting()
                libs[name] = lambda F, nds=nds: len(nds.do(F, only_non_dominated_front=True))
            elif name == "pymoo_find":
                from pymoo.util.nds.non_dominated_sorting import find_non_dominated
                libs[name] = lambda F: len(find_non_dominated(F))
            else:
                sys.exit(f"bench_pareto: unknown library {name!r}; choose from "
                         "ours, moocore, paretoset, pymoo_nds, pymoo_find")
        except ImportError as exc:
            print(f"# {name}: not installed ({exc}); left out (pip install -e '.[bench]')")
    return libs


def _fmt(seconds: float) -> str:
    return f"{seconds * 1e3:7.2f} ms" if seconds < 1.0 else f"{seconds:7.3f} s "


def _numbers(text: str, kind: type) -> list:
    return [kind(float(v)) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sizes", default="1e4,1e5,1e6", help="comma-separated n (default 1e4,1e5,1e6)")
    p.add_argument("--max-n", type=float, default=None, help="drop sizes above this n")
    p.add_argument("--objectives", default="2,3,5,10", help="comma-separated k (default 2,3,5,10)")
    p.add_argument("--kinds", default="uniform,front", help=f"data kinds among {', '.join(KINDS)}")
    p.add_argument("--libs", default="ours,moocore,paretoset,pymoo_nds,pymoo_find")
    p.add_argument("--repeat", type=int, default=1, help="best of this many runs (default 1)")
    p.add_argument("--cap", type=float, default=10.0,
                   help="skip a peer at larger n once it took more than this many seconds (default 10)")
    p.add_argument("--cap-all", action="store_true", help="apply --cap to ours and moocore too")
    p.add_argument("--noise", type=float, default=0.3, help="noise of the 'front' data (default 0.3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                   help="wall-clock time (default) or this process's CPU time, steadier on a shared "
                        "machine (every library here computes on one thread)")
    a = p.parse_args(argv)

    sizes = sorted(_numbers(a.sizes, int))
    if a.max_n is not None:
        sizes = [n for n in sizes if n <= a.max_n]
    ks = _numbers(a.objectives, int)
    kinds = [s.strip() for s in a.kinds.split(",") if s.strip()]
    for kind in kinds:
        if kind not in KINDS:
            sys.exit(f"bench_pareto: unknown kind {kind!r}; choose from {', '.join(KINDS)}")
    libs = _libraries([s.strip() for s in a.libs.split(",") if s.strip()])
    names = list(libs)
    clock = time.perf_counter if a.clock == "wall" else time.process_time

    import moocore
    versions = [f"numpy {np.__version__}", f"moocore {getattr(moocore, '__version__', '?')}"]
    for mod in ("paretoset", "pymoo"):
        try:
            versions.append(f"{mod} {__import__(mod).__version__}")
        except ImportError:
            pass
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          + ", ".join(versions) + f"; {a.clock} clock, best of {a.repeat}")
    head = f"{'data':8s} {'k':>3s} {'n':>9s} {'front':>8s} " + " ".join(f"{nm:>30s}" for nm in names)
    print(head)
    print("-" * len(head))

    for kind in kinds:
        for k in ks:
            slow: dict[str, str] = {}            # library -> why it is skipped from now on
            last: dict[str, float] = {}          # times at the previous (smaller) n
            last_n = 0
            for n in sizes:
                if last_n:
                    for nm, dt in last.items():
                        guess = dt * n / last_n   # linear: a lower bound for these algorithms
                        if nm not in slow and guess > a.cap and (a.cap_all or nm not in ("ours", "moocore")):
                            slow[nm] = f"~{guess:.3g} s predicted"
                last_n = n
                rng = np.random.default_rng([a.seed, k, n, list(KINDS).index(kind)])
                F = KINDS[kind](n, k, rng, a.noise)
                times: dict[str, float] = {}
                fronts: dict[str, int] = {}
                spent = 0.0
                for r in range(50):
                    # at least --repeat runs; fast cases repeat up to ~0.5 s so timer noise does not decide
                    if r >= a.repeat and (spent > 0.5 or max(times.values(), default=0.0) > 0.05):
                        break
                    for nm in names:              # interleaved: load changes hit everyone alike
                        if nm in slow:
                            continue
                        t0 = clock()
                        fronts[nm] = libs[nm](F)
                        dt = clock() - t0
                        spent += dt
                        times[nm] = min(dt, times.get(nm, np.inf))
                for nm, dt in times.items():
                    if dt > a.cap and (a.cap_all or nm not in ("ours", "moocore")):
                        slow[nm] = f"> {a.cap:g} s at smaller n"
                last = dict(times)
                ref = times.get("moocore")
                size = fronts.get("ours", fronts.get("moocore", next(iter(fronts.values()), -1)))
                cells = []
                for nm in names:
                    if nm not in times:
                        cells.append(f"skipped ({slow[nm]})".rjust(30))
                        continue
                    ratio = f" ({times[nm] / ref:5.2f}x)" if ref else ""
                    mark = "" if fronts[nm] == size else f" [{fronts[nm]}]"
                    cells.append(f"{_fmt(times[nm])}{ratio}{mark}".rjust(30))
                print(f"{kind:8s} {k:3d} {n:9d} {size:8d} " + " ".join(cells), flush=True)
    print("# ratio: time / moocore time (lower is faster); [m]: that library's front size when it differs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
