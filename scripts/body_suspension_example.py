"""Write the body-suspension study file (examples/body_suspension.toml) with the seed paper's set-up.

The study is ``chassisopt init full_car`` (36 variables, 9 ride conditions and
the J-turn, ride indexes minimised, J-turn indexes as goal-programming targets
at the reference car's values) with the seed's sizes (1024 Sobol runs, 100
validation runs, 10^6 candidates, 200 verified) and constraints in the seed's
way: with 40 objectives almost every candidate is non-dominated, so every ride
index may be worse than the reference car's by at most ``--ride-slack`` and
every J-turn index may leave its target by at most ``--jturn-slack``. The
reference car's ride indexes are simulated here (exact model, one design, all
nine conditions).

Run::

    python scripts/body_suspension_example.py                      # the example
    python scripts/body_suspension_example.py --n 128 --validation 32 --candidates 100000 \\
        --verify 30 --output studies/body-small/study.toml           # a reduced study
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from chassisopt.templates import study_template
from chassisopt.vehicle.body_suspension import FullCar

ROOT = Path(__file__).resolve().parents[1]


def _num(value: float) -> str:
    return f"{value:.6g}"


def constraint_lines(model: FullCar, ride_slack: float, jturn_slack: float) -> list[str]:
    """``[constraints]`` lines: ride indexes at most (1 + ride_slack) x reference, J-turn within ± jturn_slack."""
    ride = model.ride
    lines = [f"# The seed's way with ~40 objectives: no ride index worse than the reference car's by more than "
             f"{100 * ride_slack:g} %,",
             f"# no J-turn index further than {100 * jturn_slack:g} % from its target (the reference car's value).",
             "# Reference values: exact simulation of the reference design "
             "(python scripts/body_suspension_example.py)."]
    for c in ride.conditions:
        ev = ride.evaluate(ride.space.reference, condition=c.name)
        if not ev.ok[0]:
            raise RuntimeError(ev.message[0])
        for index, value in zip(c.indexes, ev.Y[0]):
            lines.append(f'"{c.name}.{index.name}" = {{ max = {_num((1 + ride_slack) * value)} }}'
                         f'   # {index.unit}, reference {_num(value)}')
    for name, target in model.targets().items():
        low, high = sorted((target * (1 - jturn_slack), target * (1 + jturn_slack)))
        lines.append(f'"{name}" = {{ min = {_num(low)}, max = {_num(high)} }}   # target {_num(target)}')
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=1024, help="training designs (Sobol)")
    parser.add_argument("--validation", type=int, default=100, help="validation designs")
    parser.add_argument("--candidates", type=int, default=1_000_000, help="candidates searched on the surrogates")
    parser.add_argument("--verify", type=int, default=200, help="Pareto designs verified with the exact model")
    parser.add_argument("--ride-slack", type=float, default=0.05, help="share a ride index may worsen")
    parser.add_argument("--jturn-slack", type=float, default=0.05, help="share a J-turn index may leave its target")
    parser.add_argument("--name", default="body-suspension")
    parser.add_argument("--output", type=Path, default=ROOT / "examples" / "body_suspension.toml")
    args = parser.parse_args()
    start = time.perf_counter()
    model = FullCar()
    text = study_template("full_car", name=args.name, n=args.n, validation=args.validation,
                          candidates=args.candidates, verify=args.verify)
    head, tail = text.split("[constraints]\n", 1)
    tail = tail.split("\n\n", 1)[1]  # the template's commented example
    body = "\n".join(constraint_lines(model, args.ride_slack, args.jturn_slack))
    text = f"{head}[constraints]\n{body}\n\n{tail}"
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text, encoding="utf-8")
    print(f"wrote {args.output} ({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
