"""The handling J-turn: batch RK4 over designs against a per-design ``solve_ivp`` loop.

Both integrate the same equations: the per-design right-hand side is the batched
one on a batch of one design (``Handling.right_hand_side``). What it prints:

1. designs/s of ``Handling.evaluate`` (batch RK4, 2 ms) over ``--n`` Sobol designs;
2. designs/s of ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8) over the first
   ``--n-ivp`` of them, sampled on the same 2 ms grid, and the ratio;
3. the largest difference of every J-turn index between the two on that subset
   (the batch integrator's accuracy, and that of the D50 interpolation on the grid).

CPU times are ``time.process_time()``: on a shared machine they are the fair
comparison; wall time also counts the other load.

Usage::

    python benchmarks/bench_handling.py --n 256 --n-ivp 4
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np
from scipy.integrate import solve_ivp
from scipy.stats import qmc

from chassisopt.vehicle.handling import JTURN_INDEXES, STATE_NAMES, Handling, step_response_metrics


def ivp_indexes(model: Handling, x: np.ndarray) -> np.ndarray:
    """The J-turn indexes of one design by solve_ivp (RK45), on the batch's time grid."""
    p = model.parameter_set
    rhs = model.right_hand_side(x[None, :])
    t = np.arange(0.0, p.duration + 0.5 * p.time_step, p.time_step)
    ramp_end = p.steering_start + p.steering_rise_time
    ay = np.empty(t.size)

    def f(time_: float, y: np.ndarray) -> np.ndarray:
        return rhs(time_, y[None, :])[0]

    # three pieces, so that the integrator never steps over a kink of the handwheel ramp
    pieces, y0 = [], np.zeros(len(STATE_NAMES))
    for lo, hi in ((0.0, p.steering_start), (p.steering_start, ramp_end), (ramp_end, p.duration)):
        grid = t[(t >= lo - 1e-12) & (t <= hi + 1e-12)]
        sol = solve_ivp(f, (lo, hi), y0, method="RK45", rtol=1e-8, atol=1e-10, t_eval=np.clip(grid, lo, hi))
        pieces.append((grid, sol.y))
        y0 = sol.y[:, -1]
    states = np.full((len(STATE_NAMES), t.size), np.nan)
    for grid, ys in pieces:
        idx = np.searchsorted(t, grid - 1e-12)
        states[:, idx] = ys
    for k in range(t.size):
        rhs(float(t[k]), states[:, k][None, :])
        ay[k] = rhs.lateral_acc[0]
    common = dict(origin=p.steering_start + 0.5 * p.steering_rise_time, start=p.steering_start,
                  steady_window=p.steady_window, settle_window=p.settle_window, settle_tolerance=p.settle_tolerance)
    m_ay = step_response_metrics(t, ay[None, :], **common)
    m_r = step_response_metrics(t, states[1][None, :], **common)
    m_phi = step_response_metrics(t, states[2][None, :], **common)
    m_b = step_response_metrics(t, np.arctan2(states[0], p.speed)[None, :], **common)
    return np.array([m_ay["steady"][0], math.degrees(m_b["steady"][0]), math.degrees(m_phi["steady"][0]),
                     m_ay["delay"][0], m_r["delay"][0], m_phi["delay"][0], m_r["overshoot"][0],
                     m_r["response_time"][0]])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=256)
    parser.add_argument("--n-ivp", type=int, default=4)
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    model = Handling()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        X = model.space.from_unit(qmc.Sobol(d=len(model.space), scramble=True, seed=args.seed).random(args.n))
    c0, w0 = time.process_time(), time.perf_counter()
    ev = model.evaluate(X, condition="jturn_100")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    print(f"batch RK4: {args.n} designs in {cpu:.1f} s CPU ({wall:.1f} s wall): {args.n / cpu:.1f} designs/s; "
          f"{ev.n_failed} failed")
    for i in np.flatnonzero(~ev.ok):
        print(f"  row {i}: {ev.message[i]}")
    c0 = time.process_time()
    ivp = np.array([ivp_indexes(model, x) for x in X[:args.n_ivp]])
    cpu_ivp = time.process_time() - c0
    print(f"solve_ivp RK45 (rtol 1e-8), one design at a time: {args.n_ivp} designs in {cpu_ivp:.1f} s CPU: "
          f"{args.n_ivp / cpu_ivp:.2f} designs/s")
    print(f"ratio: {(args.n / cpu) / (args.n_ivp / cpu_ivp):.0f}x")
    diff = np.abs(ev.Y[:args.n_ivp] / ivp - 1.0).max(axis=0)
    for index, d in zip(JTURN_INDEXES, diff):
        print(f"  {index.name:24s} batch vs solve_ivp: max |rel. diff| {100 * d:.2e} %")


if __name__ == "__main__":
    main()
