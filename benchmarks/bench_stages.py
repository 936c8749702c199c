"""Wall time of each stage of a study, end to end, on three studies: a table per study.

- ``quarter_car``: the quarter-car template as ``chassisopt init quarter_car`` writes it
  (256 + 100 runs in 6 conditions, 10^6 candidates, infill rounds);
- ``body``: the body-suspension study at the demo's reduced size (``chassisopt demo``:
  64 + 16 runs in 10 conditions, 50 000 candidates, 20 verified, 64 infill runs);
- ``python3``: a 3-variable, 2-output Python function model at the defaults of a study
  file that names only its variables and indexes (256 + 100 runs, every surrogate kind,
  10^6 candidates).

Each study runs in a fresh temporary folder through :meth:`chassisopt.study.Study.run`
with plain progress lines on stderr; the stage times are those the study stores
(:func:`chassisopt.study.stages.stage_times`, shown by ``chassisopt status``), and the
whole run's wall time and CPU time (this process and its workers) close each table.

    OMP_NUM_THREADS=1 python benchmarks/bench_stages.py [--only quarter_car,python3] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

from chassisopt import Study
from chassisopt.progress import Reporter, format_seconds
from chassisopt.study.stages import STAGES, stage_times
from chassisopt.templates import body_suspension_study, study_template

_MODEL = '''
import numpy as np


def evaluate(X):
    """Two smooth indexes of three variables on [0, 1]^3."""
    a, b, c = X[:, 0], X[:, 1], X[:, 2]
    return np.column_stack([(a - 0.3) ** 2 + 0.5 * b * c + 0.1 * np.sin(6 * c), (1 - a) ** 2 + (b - 0.6) ** 2 + 0.2 * c])
'''

_PYTHON3 = "\n".join([
    '[study]\nname = "python3"\nmodel = "python:three_model:evaluate"\nseed = 1',
    *(f"[variables.{v}]\nlower = 0.0\nupper = 1.0" for v in ("a", "b", "c")),
    '[indexes.f1]\nunit = "-"', '[indexes.f2]\nunit = "-"',
    '[run]\nexecutor = "processes"',
]) + "\n"


def _write(kind: str, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if kind == "quarter_car":
        text = study_template("quarter_car", name="bench-quarter-car")
    elif kind == "body":
        text = body_suspension_study(name="bench-body", n=64, validation=16, candidates=50_000, verify=20,
                                     infill=64, per_round=16)
    elif kind == "python3":
        (folder / "three_model.py").write_text(_MODEL, encoding="utf-8")
        text = _PYTHON3
    else:
        raise SystemExit(f"--only: {kind!r} is not one of quarter_car, body, python3")
    file = folder / "study.toml"
    file.write_text(text, encoding="utf-8")
    return file


def _cpu_seconds() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def bench(kind: str, root: Path, workers: int | None) -> list[tuple[str, float]]:
    """Run study *kind* end to end in *root*; returns ``(stage, seconds)`` rows and prints the table."""
    file = _write(kind, root / kind)
    study = Study.open(file)
    ex = study.executor(workers=workers)
    cpu0, t0 = _cpu_seconds(), time.perf_counter()
    with Reporter(sys.stderr, rich=False, interval=10.0):
        study.run(executor=ex)
    wall, cpu = time.perf_counter() - t0, _cpu_seconds() - cpu0
    with study.store(readonly=True) as store:
        times = stage_times(store)
    rows = [(n, times[n]["seconds"]) for n in STAGES if n in times]
    rows += [(n, t["seconds"]) for n, t in times.items() if n not in STAGES]
    print(f"\n{kind}: {file}")
    print(f"  {'stage':<22s} {'wall time':>12s}")
    for name, seconds in rows:
        print(f"  {name:<22s} {format_seconds(seconds):>12s}")
    print(f"  {'whole run':<22s} {format_seconds(wall):>12s}   ({cpu:.0f} CPU-seconds, {os.cpu_count()} cores)")
    return rows + [("whole run", wall)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="quarter_car,body,python3", help="comma-separated studies to run")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-stages-") as tmp:
        for kind in [k.strip() for k in args.only.split(",") if k.strip()]:
            bench(kind, Path(tmp), args.workers)


if __name__ == "__main__":
    main()
