"""Build the quarter-car FMU and its road input tables beside this study file.

    python examples/fmu_quarter_car/prepare.py

The FMU is compiled from ``tests/fixtures/quarter_car_fmu.c`` with the system C
compiler (nothing is downloaded); the road tables are the effective roads
(tandem-cam envelope of the obstacle, docs/physics.md §1.6) of the built-in quarter
car's running conditions on its half-step time grid, so the FMU sees the road
the built-in model sees.
"""

import sys
from pathlib import Path

import numpy as np

from chassisopt.vehicle.quarter_car import QuarterCar

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "tests" / "fixtures"))
from build_fmu import build_quarter_car_fmu  # noqa: E402

CONDITIONS = ("cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120", "rough_60")


def main() -> None:
    print(build_quarter_car_fmu(HERE))
    car = QuarterCar()
    for name in CONDITIONS:
        road = car._road(car.condition(name))
        t = np.arange(len(road.height)) * road.h
        np.savetxt(HERE / f"{name}.csv", np.column_stack([t, road.height, road.rate, road.cos_beta]),
                   delimiter=",", header="time,road_height,road_rate,road_cos_slope", comments="", fmt="%.17g")
        print(HERE / f"{name}.csv")


if __name__ == "__main__":
    main()
