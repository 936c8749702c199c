"""The quarter-car FMU against the built-in quarter car: agreement and time per evaluation.

The FMU (compiled from ``tests/fixtures`` with the system C compiler, FMI 2.0 and
3.0) gets the built-in model's effective roads as input tables and the same
design variables through unit factors; both are run on ``--n`` Sobol designs
plus the reference in the obstacle conditions (``--rough`` adds the 30 s ISO
8608 road). Printed per FMI version and interface: the largest and mean
relative difference of every index (the issue bounds it at 1 %), the index
where it is largest, and the wall time per evaluation (one design, one
condition) of the FMU in its worker process against the built-in model's time
per design in one vectorised call on the same designs. Then the wall time from
the start of a run that stalls (the fixture FMU's ``stall_time``: it stops
advancing) to its ``timeout`` status, and of one that hangs in native code
(``hang_time``) until its worker is killed, with a time limit of 0.5 s (the
kill comes after the limit and a grace for the worker to answer itself).

Usage::

    PYTHONPATH=src python benchmarks/bench_fmu.py --n 16
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from chassisopt.simulate.base import Index
from chassisopt.simulate.external import ExternalCondition, VariableLink
from chassisopt.simulate.fmu import FmuModel
from chassisopt.simulate.signals import SignalIndex
from chassisopt.vehicle.quarter_car import QuarterCar

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "fixtures"))
from build_fmu import build_quarter_car_fmu  # noqa: E402

OBSTACLES = ("cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120")
LINKS = {"spring_stiffness": VariableLink("spring_stiffness", 1000.0),
         "bump_stop_engagement": VariableLink("bump_stop_engagement", 1e-3),
         "damper_bump_low_speed_ratio": VariableLink("damper_bump_low_speed", 1200.0),
         "damper_rebound_low_speed_ratio": VariableLink("damper_rebound_low_speed", 3000.0),
         "damper_high_speed_ratio": VariableLink("damper_high_speed_ratio", 0.35)}


def conditions(car: QuarterCar, names: tuple[str, ...]) -> list[ExternalCondition]:
    out = []
    for name in names:
        road = car._road(car.condition(name))
        table = np.zeros(len(road.height), dtype=[(n, float) for n in
                                                  ("time", "road_height", "road_rate", "road_cos_slope")])
        table["time"] = np.arange(len(road.height)) * road.h
        table["road_height"], table["road_rate"], table["road_cos_slope"] = road.height, road.rate, road.cos_beta
        start = 3.0 if name.startswith("rough") else None
        first = (SignalIndex(Index("body_acc_weighted_rms", "m/s^2"), "body_acc", "weighted_rms", weighting="Wk",
                             start=start) if start else SignalIndex(Index("body_acc_pp", "m/s^2"), "body_acc", "pp"))
        out.append(ExternalCondition(name, (
            first,
            SignalIndex(Index("tyre_force_rms", "N"), "tyre_force_dynamic", "rms", start=start),
            SignalIndex(Index("travel_max", "m"), "travel", "abs_max", start=start)), stop_time=road.duration,
            inputs=table))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=16, help="Sobol designs besides the reference")
    parser.add_argument("--rough", action="store_true", help="add rough_60 (30 s of road per run)")
    args = parser.parse_args()
    car = QuarterCar()
    names = OBSTACLES + (("rough_60",) if args.rough else ())
    space = car.space
    X = np.vstack([space.reference, qmc.scale(qmc.Sobol(len(space), seed=1).random(args.n), space.lower,
                                              space.upper)])
    start = time.perf_counter()
    expected = {c: car.evaluate(X, condition=c).Y for c in names}
    builtin_per_design = (time.perf_counter() - start) / (X.shape[0] * len(names))
    conds = conditions(car, names)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{X.shape[0]} designs x {len(names)} conditions x 3 indexes; built-in quarter car "
              f"{builtin_per_design * 1e3:.1f} ms per design and condition (vectorised)")
        for version in ("2.0", "3.0"):
            fmu = build_quarter_car_fmu(Path(tmp) / version, fmi_version=version)
            for interface in ("co_simulation", "model_exchange"):
                model = FmuModel(fmu, space, conds, links=LINKS, interface=interface, output_interval=2.5e-4,
                                 relative_tolerance=1e-8, parameters={"internal_step": 2.5e-4}, timeout=600)
                model.evaluate(X[:1], condition=names[0])  # start the worker
                start = time.perf_counter()
                rel, worst, n_failed = [], [], 0
                for c in names:
                    ev = model.evaluate(X, condition=c)
                    n_failed += ev.n_failed
                    r = np.abs(ev.Y / expected[c] - 1)
                    rel.append(r)
                    worst.append((np.nanmax(r), f"{c}.{model.condition(c).indexes[int(np.nanargmax(r) % 3)].name}"))
                per_eval = (time.perf_counter() - start) / (X.shape[0] * len(names))
                model.close()
                r = np.concatenate(rel)
                where = max(worst)[1]
                print(f"  FMI {version} {interface:15s} max |rel| {100 * np.nanmax(r):.3f} % (at {where}), "
                      f"mean {100 * np.nanmean(r):.3f} %, failed {n_failed}; {per_eval * 1e3:.0f} ms per evaluation")
        stall_timeout(Path(tmp), car, space)


def stall_timeout(tmp: Path, car: QuarterCar, space) -> None:
    """How long a stalled and a hung run take to come back as timeouts, against their 0.5 s time limit."""
    fmu = build_quarter_car_fmu(tmp / "stall", fmi_version="2.0")
    cleat = conditions(car, ("cleat_30",))[0]
    bad = [ExternalCondition(what, cleat.indexes, parameters={f"{what}_time": 0.05}, stop_time=1.5,
                             inputs=cleat.inputs) for what in ("stall", "hang")]
    model = FmuModel(fmu, space, [cleat, *bad], links=LINKS, output_interval=2.5e-4,
                     parameters={"internal_step": 2.5e-4}, timeout=0.5)
    for what in ("stall", "hang"):
        model.evaluate(space.reference, condition="cleat_30")  # a started worker
        start = time.perf_counter()
        ev = model.evaluate(space.reference, condition=what)
        took = time.perf_counter() - start
        print(f"a run that {what}s at 0.05 s of 1.5 s, time limit 0.5 s: status {ev.status[0]} "
              f"({ev.message[0][:60]}...), back after {took:.2f} s")
    model.close()


if __name__ == "__main__":
    main()
