"""Calibrate the reference car of the handling model to the seed paper's Tab. 4 (computed column).

Four targets, four parameters (docs/physics.md §3.5): the steady yaw rate sets the
steering-system compliance, the sideslip the rear roll steer, the roll angle the
front anti-roll bar, and the D50 of lateral acceleration the steering lag. The
other parameters keep their defaults (steering ratio 17, λ_Ky 1.3, ...). The fit
solves the four equations by least squares on the relative errors
(scipy.optimize.least_squares), starting from the current defaults, and prints
the fitted values and the table against Tab. 4.

Run::

    python scripts/calibrate_handling.py           # fit and print
    python scripts/calibrate_handling.py --check   # only print the table of the current defaults

The fitted values are the ``calibration`` defaults of
:class:`chassisopt.vehicle.handling.HandlingParameters` and, for the front
anti-roll bar, of the car both models share
(:class:`chassisopt.vehicle.reference_car.ReferenceCar`).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
from scipy.optimize import least_squares

from chassisopt.vehicle.handling import Handling, HandlingParameters
from chassisopt.vehicle.reference_car import ReferenceCar

#: Tab. 4, computed column: sideslip (deg, magnitude), roll (deg), steady yaw rate (deg/s), D50 of a_y (s)
TABLE_4 = {"sideslip": 1.4, "roll": 3.2, "yaw_rate": 13.0, "lateral_acc_delay": 0.11}
TABLE_4_EXPERIMENT = {"sideslip": 1.4, "roll": 3.2, "yaw_rate": 12.0, "lateral_acc_delay": 0.12}
#: parameter, unit shown, factor from SI to that unit
FITTED = (("steering_compliance", "deg/kN", math.degrees(1.0) * 1e3),
          ("rear_roll_steer", "-", 1.0),
          ("front_anti_roll_bar", "kN*m/rad", 1e-3),
          ("steering_lag", "s", 1.0))
#: fitted parameters that belong to the car (shared with the ride model), not to HandlingParameters
CAR_FIELDS = frozenset(f.name for f in dataclasses.fields(ReferenceCar))


def with_values(base: HandlingParameters, values: dict[str, float]) -> HandlingParameters:
    """*base* with the fitted *values* set, the car's fields on its car."""
    car = {k: v for k, v in values.items() if k in CAR_FIELDS}
    own = {k: v for k, v in values.items() if k not in CAR_FIELDS}
    return base.evolve(car=base.vehicle().evolve(**car), **own) if car else base.evolve(**own)


def jturn(parameters: HandlingParameters) -> dict[str, float]:
    """The Tab. 4 quantities of the reference design with *parameters*."""
    model = Handling(parameters)
    res = model.simulate(model.space.reference)
    if res.status[0] != "ok":
        raise RuntimeError(res.message[0])
    m = res.metrics
    return {"sideslip": -math.degrees(m["sideslip"]["steady"][0]), "roll": math.degrees(m["roll"]["steady"][0]),
            "yaw_rate": math.degrees(m["yaw_rate"]["steady"][0]),
            "lateral_acc_delay": float(m["lateral_acc"]["delay"][0]),
            "lateral_acc": float(m["lateral_acc"]["steady"][0]), "yaw_rate_delay": float(m["yaw_rate"]["delay"][0]),
            "roll_angle_delay": float(m["roll"]["delay"][0]), "yaw_rate_overshoot": float(m["yaw_rate"]["overshoot"][0]),
            "yaw_rate_response_time": float(m["yaw_rate"]["response_time"][0])}


def table(values: dict[str, float]) -> str:
    rows = [("Slip angle at c.g. β [deg]", "sideslip", "{:.2f}"), ("Roll angle θ [deg]", "roll", "{:.2f}"),
            ("Steady-state yaw rate [deg/s]", "yaw_rate", "{:.2f}"),
            ("Delay time D50-Acc-y [s]", "lateral_acc_delay", "{:.3f}")]
    lines = [f"{'':32s} {'experimental':>12s} {'seed computed':>14s} {'chassisopt':>11s} {'error':>8s}"]
    for label, key, fmt in rows:
        err = 100.0 * (values[key] / TABLE_4[key] - 1.0)
        lines.append(f"{label:32s} {TABLE_4_EXPERIMENT[key]:12g} {TABLE_4[key]:14g} "
                     f"{fmt.format(values[key]):>11s} {err:+7.2f}%")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="print the table of the current defaults only")
    args = parser.parse_args()
    base = HandlingParameters()
    start = time.perf_counter()
    if not args.check:
        keys = ("sideslip", "roll", "yaw_rate", "lateral_acc_delay")
        x0 = np.array([getattr(base, name) for name, _, _ in FITTED])
        scale = np.abs(x0) + np.array([1e-6, 0.01, 1e3, 0.01])

        def residual(z: np.ndarray) -> np.ndarray:
            x = z * scale
            got = jturn(with_values(base, {name: float(v) for (name, _, _), v in zip(FITTED, x)}))
            return np.array([got[k] / TABLE_4[k] - 1.0 for k in keys])

        fit = least_squares(residual, x0 / scale, diff_step=1e-3, xtol=1e-8, ftol=1e-8)
        x = fit.x * scale
        base = with_values(base, {name: float(v) for (name, _, _), v in zip(FITTED, x)})
        print(f"fit: {fit.nfev} J-turns, {fit.message}")
        for (name, unit, factor), value in zip(FITTED, x):
            print(f"  {name} = {float(value):.6g}   ({value * factor:.4g} {unit})")
    got = jturn(base)
    print(table(got))
    print("other J-turn indexes of the reference car: "
          + ", ".join(f"{k} {got[k]:.4g}" for k in ("lateral_acc", "yaw_rate_delay", "roll_angle_delay",
                                                  "yaw_rate_overshoot", "yaw_rate_response_time")))
    print(f"({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
