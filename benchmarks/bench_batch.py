"""Per-evaluation overhead of the batch-solver adapter on a trivial solver.

The solver is ``cp input.txt out.txt``: it takes no time of its own, so what is
left is the cost of one evaluation around it. Two loops run in the same process,
interleaved in rounds so that the machine's other load hits both alike:

1. **bare**: ``subprocess.run(["cp", "input.txt", "out.txt"])`` in one folder,
   the input written once (the floor: starting a process);
2. **adapter**: ``BatchModel.evaluate`` of one design at a time: a fresh work
   folder in the study folder, the template rendered, the solver started in a
   session of its own with its output to files, the process group swept, the
   log searched for an error pattern, the ``key = value`` output parsed, the
   index computed, the work folder removed.

It prints the wall and CPU time per evaluation of each, and the adapter's
overhead (adapter - bare) per evaluation, which the issue bounds at 20 ms; then
how long a solver that hangs (``sleep 60``) takes to come back as a timeout
with a time limit of 2 s.
CPU time is this process's (``time.process_time``) plus its finished children's
(``os.times``).

Usage::

    PYTHONPATH=src python benchmarks/bench_batch.py --n 200 --rounds 5
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from chassisopt.simulate.base import Index
from chassisopt.simulate.batch import BatchModel, OutputFile
from chassisopt.simulate.external import ExternalCondition
from chassisopt.simulate.signals import SignalIndex
from chassisopt.space import DesignSpace, Variable


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def bare_loop(folder: Path, n: int, cp: str) -> tuple[float, float]:
    (folder / "input.txt").write_text("spring_stiffness = 24130.0\n")
    wall, cpu = time.perf_counter(), _cpu()
    for _ in range(n):
        subprocess.run([cp, "input.txt", "out.txt"], cwd=folder, check=True)
    return time.perf_counter() - wall, _cpu() - cpu


def adapter_loop(model: BatchModel, X: np.ndarray) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), _cpu()
    for i in range(X.shape[0]):
        ev = model.evaluate(X[i:i + 1], condition="static")
        if not ev.ok.all():
            raise RuntimeError(ev.message[0])
    return time.perf_counter() - wall, _cpu() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200, help="evaluations per loop and round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    cp = shutil.which("cp")
    if cp is None:
        raise SystemExit("cp not found")
    with tempfile.TemporaryDirectory() as tmp:
        study = Path(tmp)
        (study / "input.tpl").write_text("spring_stiffness = {{ spring_stiffness }}\n")
        space = DesignSpace((Variable("spring_stiffness", 10.0, 45.0, 24.13, "N/mm"),))
        index = SignalIndex(Index("spring_stiffness_echo", "N/m"), "spring_stiffness", "value")
        model = BatchModel(["cp", "input.txt", "out.txt"], space, [ExternalCondition("static", (index,))],
                           [OutputFile("out.txt", "key_value")], folder=study, templates={"input.txt": "input.tpl"},
                           links={}, error_patterns=[r"ERROR"], timeout=10.0, keep="failed")
        X = np.linspace(10.0, 45.0, args.n)[:, None]
        bare_dir = study / "bare"
        bare_dir.mkdir()
        # one warm-up of each
        bare_loop(bare_dir, 5, cp)
        adapter_loop(model, X[:5])
        bare = np.zeros((args.rounds, 2))
        adapter = np.zeros((args.rounds, 2))
        for r in range(args.rounds):
            bare[r] = bare_loop(bare_dir, args.n, cp)
            adapter[r] = adapter_loop(model, X)
        n = args.n
        b_wall, b_cpu = np.median(bare, axis=0) / n * 1e3
        a_wall, a_cpu = np.median(adapter, axis=0) / n * 1e3
        print(f"{args.rounds} rounds x {n} evaluations, medians per evaluation:")
        print(f"  bare subprocess.run:  wall {b_wall:7.2f} ms   cpu {b_cpu:7.2f} ms")
        print(f"  BatchModel.evaluate:  wall {a_wall:7.2f} ms   cpu {a_cpu:7.2f} ms")
        print(f"  adapter overhead:     wall {a_wall - b_wall:7.2f} ms   cpu {a_cpu - b_cpu:7.2f} ms   "
              f"(ratio adapter/bare wall {a_wall / b_wall:.2f})")
        left = list((study / "runs" / "static").iterdir())
        print(f"  work folders left behind: {len(left)}")
        hung = BatchModel(["sleep", "60"], space, [ExternalCondition("static", (index,))],
                          [OutputFile("out.txt", "key_value")], folder=study, links={}, timeout=2.0, keep="failed")
        start = time.perf_counter()
        ev = hung.evaluate(X[:1], condition="static")
        print(f"  a solver that hangs, time limit 2 s: status {ev.status[0]}, back after "
              f"{time.perf_counter() - start:.2f} s")


if __name__ == "__main__":
    main()
