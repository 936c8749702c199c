"""One-at-a-time sweep of the 36 body-suspension variables through the J-turn (docs/handling_sweep.md).

Each variable goes to the lower and to the upper end of its admissible range
with the others at the reference; the table gives the change of every J-turn
index from the lower to the upper end, in % of the reference car's value
(``100 (y(upper) - y(lower)) / |y(reference)|``), from :func:`chassisopt.screening.variable_sweep`.

Run::

    python scripts/handling_sweep.py > docs/handling_sweep.md
"""

from __future__ import annotations

import time

import numpy as np

from chassisopt.screening import variable_sweep
from chassisopt.vehicle.handling import Handling


def main() -> None:
    model = Handling()
    start = time.perf_counter()
    sweep = variable_sweep(model, conditions=["jturn_100"])
    elapsed = time.perf_counter() - start
    # change lower -> upper of every index, % of |reference|: shape (n_vars, n_indexes)
    delta = 100.0 * (sweep.upper - sweep.lower)
    cond = model.condition("jturn_100")
    short = {"lateral_acc": "a_y", "sideslip_angle": "β", "roll_angle": "roll", "lateral_acc_delay": "D50 a_y",
             "yaw_rate_delay": "D50 r", "roll_angle_delay": "D50 roll", "yaw_rate_overshoot": "r overshoot",
             "yaw_rate_response_time": "T_R90 r"}
    print("# Handling sweep: every design variable through the J-turn\n")
    print("Written by `python scripts/handling_sweep.py > docs/handling_sweep.md` (reference car of")
    print("`chassisopt.vehicle.handling.HandlingParameters`). Each variable goes from the lower to the upper")
    print("end of its admissible range, the others at the reference; each cell is the change of a")
    print("`jturn_100` index in % of the reference car's value. 0 means exactly no change: either the")
    print("variable does not enter the handling model (longitudinal bushings, vertical subframe mounts), or")
    print("it shapes a progressive law that the J-turn does not reach at the reference car's engagement")
    print("and linear limits (the bushing exponents, and the lower-arm bushings' linear limits where the")
    print("J-turn's deflection stays below the smallest linear limit of 0.5 mm). The jounce bumpers, engaged")
    print("at 35/32 mm, are reached by the outer wheels, so their engagement and exponent act")
    print("(docs/physics.md §3.5 gives the J-turn with the bumpers out of reach).\n")
    ref = ", ".join(f"{short[i.name]} {v:.4g} {i.unit}" for i, v in zip(cond.indexes, sweep.reference))
    print(f"Reference car: {ref}.\n")
    print("| variable | range | " + " | ".join(short[i.name] for i in cond.indexes) + " |")
    print("|---|---|" + "---:|" * len(cond.indexes))
    for j, var in enumerate(model.space):
        cells = " | ".join("0" if d == 0 else f"{d:+.2f}" for d in delta[j])
        print(f"| `{var.name}` | {var.lower:g}-{var.upper:g} {var.unit} | {cells} |")
    moved = [v.name for j, v in enumerate(model.space) if np.abs(delta[j]).max() > 0]
    print(f"\n{len(moved)} of {len(model.space)} variables move at least one J-turn index; "
          f"{2 * len(sweep.variables) + 1} J-turns in {elapsed:.1f} s.")


if __name__ == "__main__":
    main()
