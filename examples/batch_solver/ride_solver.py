"""A small command-line ride solver, driven the way a batch multibody code is.

Usage: ``python3 ride_solver.py deck.txt``. The deck holds ``name = value`` lines in
SI units: ``sprung_mass`` (kg), ``unsprung_mass`` (kg), ``spring_stiffness`` (N/m),
``damping`` (N s/m), ``tyre_stiffness`` (N/m), ``speed`` (m/s), ``bump_height`` (m),
``bump_length`` (m), ``duration`` (s). It integrates a linear two-mass quarter car
over a (1 - cos) bump with ``scipy.integrate.solve_ivp`` and writes

- ``history.csv``: time (s), body_acc (m/s^2), travel (m), tyre_force_dynamic (N)
  at 2 kHz;
- ``solver.log``: "normal end", or "*** ERROR ***" and the reason.
"""

import math
import sys

import numpy as np
from scipy.integrate import solve_ivp


def read_deck(path):
    deck = {}
    for line in open(path):
        line = line.split("#", 1)[0]
        if "=" in line:
            key, value = line.split("=", 1)
            deck[key.strip()] = float(value)
    return deck


def main():
    d = read_deck(sys.argv[1])
    ms, mu, k, c, kt = d["sprung_mass"], d["unsprung_mass"], d["spring_stiffness"], d["damping"], d["tyre_stiffness"]
    v, h, length, duration = d["speed"], d["bump_height"], d["bump_length"], d["duration"]
    lead = 0.1  # s before the bump

    def road(t):
        s = v * (t - lead)
        return np.where((s > 0) & (s < length), 0.5 * h * (1 - np.cos(2 * math.pi * s / length)), 0.0)

    def rhs(t, y):
        zb, vb, zw, vw = y
        f_susp = k * (zw - zb) + c * (vw - vb)
        return [vb, f_susp / ms, vw, (-f_susp + kt * (road(t) - zw)) / mu]

    t = np.arange(0.0, duration + 1e-12, 5e-4)
    sol = solve_ivp(rhs, (0.0, duration), [0.0, 0.0, 0.0, 0.0], t_eval=t, rtol=1e-8, atol=1e-10,
                    max_step=2e-3)
    if not sol.success:
        with open("solver.log", "w") as fh:
            fh.write(f"*** ERROR *** integration failed: {sol.message}\n")
        return 0  # like many solvers: the exit code does not tell, the log does
    zb, vb, zw, vw = sol.y
    acc = np.array([rhs(ti, yi)[1] for ti, yi in zip(sol.t, sol.y.T)])
    tyre = kt * (road(sol.t) - zw)
    np.savetxt("history.csv", np.column_stack([sol.t, acc, zw - zb, tyre]), delimiter=",",
               header="time,body_acc,travel,tyre_force_dynamic", comments="", fmt="%.10g")
    with open("solver.log", "w") as fh:
        fh.write("normal end\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
