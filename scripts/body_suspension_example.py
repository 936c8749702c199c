"""Write the body-suspension study file (examples/body_suspension.toml) with the seed paper's budget.

The study is ``chassisopt init full_car`` (36 variables, 11 ride conditions and
the J-turn, the 8 variables screening found inert left at the reference, ride indexes minimised,
J-turn indexes as goal-programming targets at the reference car's values) with the seed's
number of exact runs (1024 Sobol runs, 100 validation runs and 200 verified: 1324) spent the
recommended way: 512 Sobol runs, 100 validation runs, 512 in 8 infill rounds of 64 and 200 verified,
with the optimising search on 10^6 candidates (``--infill 0 --n 1024 --method
sample`` writes the seed's one-shot procedure), and constraints in the seed's
way: with 49 objectives almost every candidate is non-dominated, so every ride
index may be worse than the reference car's by at most ``--ride-slack`` and
every J-turn index may leave its target by at most ``--jturn-slack``. The
reference car's ride indexes are simulated here (exact model, one design, all
conditions).

Run::

    python scripts/body_suspension_example.py                      # the example
    python scripts/body_suspension_example.py --n 128 --validation 32 --candidates 100000 \\
        --verify 30 --output studies/body-small/study.toml           # a smaller budget
    python scripts/body_suspension_example.py --only front_spring_stiffness rear_spring_stiffness \
        --output studies/springs/study.toml                           # a reduced design space
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from chassisopt.templates import BODY_SUSPENSION_AT_REFERENCE, body_suspension_study

ROOT = Path(__file__).resolve().parents[1]
#: the reduced study's variables: springs, bump stops and dampers of both axles
SUSPENSION = tuple(f"{axle}_{what}" for axle in ("front", "rear") for what in (
    "spring_stiffness", "bump_stop_engagement", "bump_stop_exponent", "damper_bump_low_speed_ratio",
    "damper_rebound_low_speed_ratio", "damper_high_speed_ratio"))
REDUCED = {"only": list(SUSPENSION), "n": 128, "validation": 32, "infill": 128, "per_round": 32, "verify": 40,
           "candidates": 100_000, "name": "body-suspension-reduced",
           "output": ROOT / "examples" / "body_suspension_reduced.toml"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=512, help="training designs (Sobol)")
    parser.add_argument("--infill", type=int, default=512, help="exact runs of the infill rounds")
    parser.add_argument("--per-round", type=int, default=64, help="designs per infill round")
    parser.add_argument("--method", default="optimise", choices=["optimise", "sample"], help="the search")
    parser.add_argument("--validation", type=int, default=100, help="validation designs")
    parser.add_argument("--candidates", type=int, default=1_000_000, help="candidates searched on the surrogates")
    parser.add_argument("--verify", type=int, default=200, help="Pareto designs verified with the exact model")
    parser.add_argument("--ride-slack", type=float, default=0.05, help="share a ride index may worsen")
    parser.add_argument("--jturn-slack", type=float, default=0.05, help="share a J-turn index may leave its target")
    parser.add_argument("--score-gain", type=float, default=0.0,
                        help="[infill.stop] score_gain (default 0: spend the whole budget, so that the example "
                             "compares with the one-shot procedure at equal exact runs)")
    parser.add_argument("--all-variables", action="store_true",
                        help="keep the variables screening found inert (default: left at the reference)")
    parser.add_argument("--only", nargs="+", metavar="VARIABLE",
                        help="a reduced study: these variables only, every other at the reference")
    parser.add_argument("--reduced", action="store_true",
                        help="the reduced study of the headroom figure (sets the options above; see the text)")
    parser.add_argument("--name", default="body-suspension")
    parser.add_argument("--output", type=Path, default=ROOT / "examples" / "body_suspension.toml")
    args = parser.parse_args()
    if args.reduced:
        vars(args).update(REDUCED)
    start = time.perf_counter()
    at_reference = () if args.all_variables else BODY_SUSPENSION_AT_REFERENCE
    if args.only:
        from chassisopt.vehicle.body_suspension import FullCar

        names = FullCar().space.names
        unknown = [v for v in args.only if v not in names]
        if unknown:
            raise SystemExit(f"--only: {', '.join(unknown)} not a variable of full_car; its variables: "
                             f"{', '.join(names)}")
        at_reference = tuple(v for v in names if v not in args.only)
    text = body_suspension_study(name=args.name, n=args.n, validation=args.validation, candidates=args.candidates,
                                 verify=args.verify, ride_slack=args.ride_slack, jturn_slack=args.jturn_slack,
                                 infill=args.infill, per_round=args.per_round, method=args.method,
                                 score_gain=args.score_gain,
                                 at_reference=at_reference, reduced=bool(args.only))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text, encoding="utf-8")
    print(f"wrote {args.output} ({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
