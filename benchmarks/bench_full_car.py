"""Full-car ride model: 1000 designs x 11 ride conditions, and the batch RK4 against solve_ivp.

What it prints:

1. the wall time (and designs/s) of ``--n`` Sobol designs x every condition through
   the study engine (:func:`chassisopt.simulate.simulate`) on ``--workers`` local
   processes, as a study runs it; the CPU time of each condition's batches;
2. the same events for the first ``--n-ivp`` designs through a per-design
   reference integration (:meth:`FullCarRide.reference_evaluate`: scipy
   ``solve_ivp`` RK45 at ``--rtol``, dense output sampled at the record times,
   the same right-hand side and post-processing); per index the largest
   relative difference from the batch result (the target: within 1 %), and the
   CPU seconds per design and condition of both, with their ratio;
3. with ``--round N``: one infill round's work, N designs of the body-suspension model
   (``full_car``: the ride conditions and the J-turn) through the engine on ``--workers``
   processes, its batches as the engine cuts them (a condition split over the workers only
   where that shortens the run) against every condition cut over every worker, in the same
   run; the wall times, their ratio and whether the results are equal bit for bit;
4. with ``--sweep-doc PATH``: the one-at-a-time sweep of the 36 variables written
   as a Markdown table (``docs/full_car_sweep.md``); where variables are inert, the
   measurements that say why: the bushings' static and largest deflections per event,
   the tyre deflection in the potholes against rim contact, and the sweep of the
   linear limits and exponents with the strongest rubber data of docs/physics.md §1.1.

CPU times are ``time.process_time()`` of this process (the reference) and, for
the engine run, the CPU time of this process plus its worker processes
(``getrusage``): on a shared machine wall time also counts the other load, so
both are printed, with the wall time the CPU time would take on idle cores.

Usage::

    PYTHONPATH=src python benchmarks/bench_full_car.py --n 1000 --n-ivp 3
    PYTHONPATH=src python benchmarks/bench_full_car.py --n 0 --n-ivp 0 --sweep-doc docs/full_car_sweep.md
    PYTHONPATH=src python benchmarks/bench_full_car.py --n 0 --n-ivp 0 --round 16
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

import numpy as np
from scipy.stats import qmc

from chassisopt.simulate import simulate
from chassisopt.simulate.executors import ProcessExecutor, SerialExecutor
from chassisopt.vehicle.full_car import N_STATES, FullCarRide
from chassisopt.screening import variable_sweep


def sobol_designs(model: FullCarRide, n: int, seed: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # balance warning when n is not a power of 2
        unit = qmc.Sobol(d=len(model.space), scramble=True, seed=seed).random(n)
    return model.space.from_unit(unit)


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its finished child processes (the engine's workers)."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


def full_run(model: FullCarRide, X: np.ndarray, workers: int) -> dict[str, np.ndarray]:
    """Every condition for every design through the engine; returns Y per condition (NaN where failed)."""
    keys = [str(i) for i in range(X.shape[0])]
    results = {c.name: np.full((X.shape[0], len(c.indexes)), np.nan) for c in model.conditions}
    cpu = {c.name: 0.0 for c in model.conditions}
    failed: dict[str, list[str]] = {}

    def on_batch(rec) -> None:
        rows = [int(k) for k in rec.keys]
        results[rec.condition][rows] = rec.evaluation.Y
        cpu[rec.condition] += rec.seconds
        for i in np.flatnonzero(~rec.evaluation.ok):
            failed.setdefault(rec.condition, []).append(rec.evaluation.message[i])

    executor = ProcessExecutor(workers) if workers > 1 else SerialExecutor()
    w0 = time.perf_counter()
    c0 = _cpu_seconds()
    summary = simulate(model, X, keys, executor=executor, on_batch=on_batch)
    wall = time.perf_counter() - w0
    cpu_total = _cpu_seconds() - c0
    n_runs = X.shape[0] * len(model.conditions)
    print(f"engine        : {X.shape[0]} designs x {len(model.conditions)} conditions on {workers} worker(s): "
          f"{wall:.1f} s wall ({wall / 60:.2f} min), {X.shape[0] / wall:.2f} designs/s "
          f"(all conditions), {n_runs / wall:.1f} design-conditions/s; {summary.failed} failed rows")
    print(f"  CPU time of this process and its workers: {cpu_total:.1f} s ({cpu_total / n_runs * 1e3:.1f} ms per "
          f"design-condition), i.e. {cpu_total / workers:.1f} s ({cpu_total / workers / 60:.2f} min) of wall time "
          f"on {workers} otherwise idle cores")
    for name, seconds in cpu.items():
        print(f"  {name:24s} {seconds:8.1f} s wall in batches ({seconds / X.shape[0] * 1e3:.1f} ms a design)")
    for name, messages in failed.items():
        print(f"  failed in {name}: {len(messages)}, e.g. {messages[0]}")
    return results


def reference_check(model: FullCarRide, X: np.ndarray, batch: dict[str, np.ndarray] | None, rtol: float,
                    max_step: float, conditions: list[str]) -> None:
    """solve_ivp design by design against the batch on the same designs."""
    worst = 0.0
    t_ivp = t_batch = 0.0
    for name in conditions:
        model.evaluate(X[:1], condition=name)  # road table cached
        t0 = time.process_time()
        ev_b = model.evaluate(X, condition=name)
        t_batch += time.process_time() - t0
        if batch is not None:  # the engine's numbers must be the same as this call's
            assert np.allclose(batch[name][: X.shape[0]], ev_b.Y, rtol=1e-12, equal_nan=True), name
        t0 = time.process_time()
        ev_r = model.reference_evaluate(X, name, rtol=rtol, max_step=max_step)
        t_ivp += time.process_time() - t0
        rel = np.abs(ev_b.Y - ev_r.Y) / np.abs(ev_r.Y)
        worst = max(worst, float(np.nanmax(rel)))
        for j, index in enumerate(model.condition(name).index_names):
            print(f"  {index:40s} batch {ev_b.Y[0, j]:11.5g}  solve_ivp {ev_r.Y[0, j]:11.5g}  "
                  f"max |rel. diff| over {X.shape[0]} designs {100 * np.nanmax(rel[:, j]):6.3f} %")
    n = X.shape[0] * len(conditions)
    print(f"reference     : solve_ivp RK45 rtol {rtol:g}, max_step {max_step * 1e3:g} ms: {t_ivp / n:.2f} s CPU per "
          f"design-condition; the batch of only {X.shape[0]} designs in one call {t_batch / n:.3f} s "
          f"({t_ivp / t_batch:.0f}x; at 1000 designs compare with the engine's CPU per design-condition); "
          f"largest difference {100 * worst:.3f} % ({'within' if worst <= 0.01 else 'NOT within'} 1 %)")


def bushing_deflections(model: FullCarRide) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Deflections (m) of the eight design bushings of the reference design, per event.

    Returns
    -------
    static : ndarray of shape (8,)
        Static deflection from the design position (the larger of left and right).
    dynamic : ndarray of shape (n_conditions, 8)
        Largest |deflection - static| over each event (either side).
    total : ndarray of shape (n_conditions, 8)
        Largest |deflection| from the design position, static preload included: what
        the progressive law sees (it acts beyond the linear limit of |x|).
    beyond : ndarray of shape (n_conditions, 8)
        Time (s) the deflection spends beyond the linear limits' lower bound (the longer
        side): how long the progressive zone can act at all.
    """
    from chassisopt.vehicle.full_car.assembly import BUSHING, ELEMENTS
    from chassisopt.vehicle.integrate import integrate
    from chassisopt.vehicle.reference_car import BUSHINGS

    assert [e[:-5] for e in ELEMENTS[BUSHING][:8]] == list(BUSHINGS)
    X = model.space.reference
    dynamic = np.zeros((len(model.conditions), 16))
    total = np.zeros((len(model.conditions), 16))
    beyond = np.zeros((len(model.conditions), 16))
    static = np.zeros(16)
    x_lo = np.tile([model.space[f"{b}_linear_limit"].lower * model.space[f"{b}_linear_limit"].scale
                    for b in BUSHINGS], 2)
    for k, cond in enumerate(model.conditions):
        prob = model.problem(X, cond.name)
        static = (prob.rhs.B @ prob.y0.T[:24])[BUSHING, 0]

        def out(t, y, dy, prob=prob, d0=static, k=k):
            x = (prob.rhs.B @ y.T[:24])[BUSHING, 0]
            np.maximum(dynamic[k], np.abs(x - d0), out=dynamic[k])
            np.maximum(total[k], np.abs(x), out=total[k])
            beyond[k] += 2 * prob.time_step * (np.abs(x) > x_lo)

        integrate(prob.rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, outputs=out, record_every=2)
    sides = lambda a: np.maximum(np.abs(a[..., :8]), np.abs(a[..., 8:]))  # noqa: E731
    return sides(static), sides(dynamic), sides(total), sides(beyond)


def pothole_tyre_deflection(model: FullCarRide, depths: tuple[float, ...] = (0.06, 0.08)) -> list[tuple]:
    """Largest tyre deflection (m) and normal force (N) of the reference design in the symmetric potholes.

    Returns ``(depth m, condition, front deflection m, rear deflection m, front force N,
    rear force N, tyre deflection at rim contact m)`` per depth and pothole speed.
    """
    from chassisopt.vehicle.full_car.assembly import TYRE_Z
    from chassisopt.vehicle.integrate import integrate

    rows = []
    for depth in depths:
        m = FullCarRide(model.parameter_set.evolve(pothole_depth=depth))
        for cond in (c.name for c in m.conditions if c.parameters["kind"] == "pothole"):
            prob = m.problem(m.space.reference, cond)
            rhs = prob.rhs
            rho, f_n = np.zeros(4), np.zeros(4)

            def out(t, y, dy, rhs=rhs, rho=rho, f_n=f_n):
                here = rhs.road.at(t)[0:4] - (rhs.B @ y.T[:24])[TYRE_Z, 0] + rhs.rho_s[:, 0]
                np.maximum(rho, here, out=rho)
                np.maximum(f_n, rhs.normal_tyre_force[:, 0], out=f_n)

            integrate(rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, outputs=out, record_every=1)
            rows.append((depth, cond, rho[0], rho[2], f_n[0], f_n[2], rhs.rho_bottom))
    return rows


#: The bushing linear limits and exponents: the variables the progressive zones act through.
def _progressive_variables(model: FullCarRide) -> list[str]:
    return [v for v in model.space.names if v.endswith(("bushing_x_linear_limit", "bushing_y_linear_limit",
                                                         "mount_x_linear_limit", "mount_z_linear_limit"))
            or (("bushing" in v or "mount" in v) and v.endswith("_exponent"))]


def strongest_bushing_data(model: FullCarRide):
    """The sweep of the linear limits and exponents with the bushing data at the top of docs/physics.md §1.1.

    Every bushing's F_max at 10 kN with the shortest progressive zone (X_max - X_it = 3 mm)
    and the deepest pothole of docs/physics.md §2.3 (80 mm): the most the progressive zones can act
    with rubber data in the documented ranges. Obstacle events at constant speed only (the
    rough road deflects the bushings least; with these data the braking pothole drives the
    progressive zones so hard that the model's explicit step diverges at the reference).
    """
    from chassisopt.vehicle.full_car.model import FullCarParameters
    from chassisopt.vehicle.reference_car import BUSHINGS

    car = model.car.evolve(bushing_progressive_range=3e-3, **{f"{b}_max_force": 10e3 for b in BUSHINGS})
    strong = FullCarRide(FullCarParameters(car=car, pothole_depth=0.08))
    # the braking events are left out: with these data and the softer fore-aft bushings the braking
    # pothole drives the progressive zones so hard that the explicit step diverges at the reference
    obstacles = [c.name for c in strong.conditions
                 if c.parameters["kind"] != "rough" and not c.name.startswith("braking_")]
    return variable_sweep(strong, conditions=obstacles, variables=_progressive_variables(strong))


def _inert_explanation(model: FullCarRide, sweep) -> list[str]:
    """Markdown lines on where the bushings deflect and how far the progressive zones can act."""
    from chassisopt.vehicle.reference_car import BUSHINGS

    static, dynamic, total, beyond = bushing_deflections(model)
    names = [c.name for c in model.conditions]
    lo = {v.name: v.lower for v in model.space.variables}
    t0 = time.perf_counter()
    strong = strongest_bushing_data(model)
    strong_s = time.perf_counter() - t0
    best, where = strong.largest()
    tyre = pothole_tyre_deflection(model)
    obstacles = [c.name for c in model.conditions if c.parameters["kind"] != "rough"]
    stiff = variable_sweep(model, conditions=obstacles, variables=[
        "lca_front_bushing_x_stiffness", "lca_rear_bushing_x_stiffness", "lca_rear_bushing_y_stiffness",
        "subframe_front_mount_x_stiffness"])
    cleat = np.array([i.startswith("cleat") for i in stiff.indexes])
    braking = np.array([c.parameters["kind"].startswith("braking_") for c in model.conditions])
    pothole_names = [c.name for c in model.conditions if c.parameters["kind"] == "pothole"]
    by_event = {(d, c): (ff, fr) for d, c, _, _, ff, fr, _ in tyre}
    depths = sorted({d for d, *_ in tyre})
    depth_change = max(100 * abs(by_event[(depths[-1], c)][k] / by_event[(depths[0], c)][k] - 1)
                       for c in pothole_names for k in (0, 1))
    split = [(row[cleat].max(), row[~cleat].max()) for row in stiff.change]
    # the z mounts' stiffness on the ride indexes and on the mounts' own force peak, apart
    mounts = np.array([i.endswith(".subframe_mount_force_peak") for i in sweep.indexes])
    ride, own = sweep.change[:, ~mounts].max(axis=1), sweep.change[:, mounts].max(axis=1, initial=0.0)
    head = "| event | " + " | ".join(f"`{b}`" for b in BUSHINGS) + " |"
    rule = "|---|" + "---:|" * len(BUSHINGS)
    return [
        "## Where the bushings deflect",
        "",
        "A linear limit or an exponent acts only where |x|, the bushing's deflection from the",
        "design position with its static preload, passes the linear limit (0.5-3 mm, reference",
        "1.5 mm). Static deflection of the reference design, and the largest |x| in each event",
        "(either side), in mm:",
        "",
        head,
        rule,
        "| static | " + " | ".join(f"{1e3 * v:.2f}" for v in static) + " |",
        *[f"| `{c}` | " + " | ".join(f"{1e3 * v:.2f}" for v in row) + " |" for c, row in zip(names, total)],
        "",
        f"Largest deflection from static over the {len(names)} events: "
        + ", ".join(f"`{b}` {1e3 * v:.2f} mm" for b, v in zip(BUSHINGS, dynamic.max(axis=0))) + ".",
        "",
        "Largest |x| over the constant-speed events and over the braking events, static or braking",
        "preload included, against the linear limits' lower bound "
        f"({lo[BUSHINGS[0] + '_linear_limit']:g} mm): "
        + ", ".join(f"`{b}` {1e3 * total[~braking, n].max():.2f} / {1e3 * total[braking, n].max():.2f} mm"
                    for n, b in enumerate(BUSHINGS)) + ".",
        "Over their ranges the stiffnesses of "
        + ", ".join(f"`{v}`" for v in stiff.variables) + " move the cleats' indexes by "
        + ", ".join(f"{100 * c:.1f}" for c, _ in split) + " % and the other obstacle events' by "
        + ", ".join(f"{100 * p:.1f}" for _, p in split) + " %.",
        "",
        "### The pothole: edge impact without rim contact",
        "",
        "Largest tyre deflection and normal force of the reference design in the symmetric potholes",
        "(" + ", ".join(f"`{c}` {model.condition(c).parameters['length']:g} m" for c in pothole_names)
        + " long; `pothole_tyre_deflection` in the benchmark). The rim touches at "
        f"{1e3 * tyre[0][6]:.1f} mm of tyre deflection:",
        "",
        "| depth | event | tyre deflection front / rear | normal force front / rear |",
        "|---:|---|---:|---:|",
        *[f"| {1e3 * d:.0f} mm | `{c}` | {1e3 * rf:.1f} / {1e3 * rr:.1f} mm | {ff / 1e3:.2f} / {fr / 1e3:.2f} kN |"
          for d, c, rf, rr, ff, fr, _ in tyre],
        "",
        f"The rim is {'not ' if max(max(r[2], r[3]) for r in tyre) < tyre[0][6] else ''}reached, and the "
        f"far-edge force changes by at most {depth_change:.1f} % from {1e3 * tyre[0][0]:.0f} to "
        f"{1e3 * tyre[-1][0]:.0f} mm of depth: a deeper pothole within docs/physics.md §2.3 loads the",
        "bushings little harder.",
        "",
        "### The strongest progressive zones the documented rubber data allow",
        "",
        f"The same sweep of the {len(strong.variables)} linear limits and exponents, over the "
        f"{sum(not n.startswith('braking_') for n in obstacles)} obstacle events at constant speed (with these "
        "data the braking pothole diverges at the model's step, so the braking events are left out), with",
        "every bushing's F_max at the top of docs/physics.md §1.1 (10 kN, reference data 4-6 kN), the",
        "shortest progressive zone (X_max - X_it = 3 mm, as the reference) and the deepest pothole",
        f"of docs/physics.md §2.3 (80 mm, reference 60 mm); `strongest_bushing_data` in the benchmark, {strong_s:.0f} s:",
        "",
        "| variable | largest change of an index | index |",
        "|---|---:|---|",
        *[f"| `{v}` | {100 * b:.2f} % | `{w}` |" for v, b, w in zip(strong.variables, best, where)],
        "",
        f"{sum(b < 0.01 for b in best)} of {len(best)} stay below 1 % even so; the largest change is "
        f"{100 * best.max():.2f} % (`{strong.variables[int(np.argmax(best))]}`), and no exponent moves an index "
        f"by more than {100 * max(b for v, b in zip(strong.variables, best) if v.endswith('exponent')):.2f} %.",
        "The subframe mounts' linear limits and exponents stay below "
        f"{100 * max(b for v, b in zip(strong.variables, best) if v.startswith('subframe')):.2f} % with these "
        "data too, so the reference car keeps its mid-range data (F_max 4-6 kN, pothole 60 mm).",
        f"The subframe z mounts ({4 * model.car.subframe_front_mount_z_stiffness / 1e3:g} N/mm together at the "
        "reference, seed Tab. 5: 1000-3000 N/mm each) are in series with the rear springs (wheel rate "
        f"{2 * model.car.rear_spring_stiffness / 1e3:g} N/mm for the axle, "
        f"{4 * model.car.subframe_front_mount_z_stiffness / (2 * model.car.rear_spring_stiffness):.0f} times softer) "
        "and carry only the subframe and the arms' pivot loads, so their stiffness moves the ride indexes by no",
        "more than " + ", ".join(
            f"{100 * ride[i]:.2f} % (`{v}`)" for i, v in enumerate(sweep.variables) if v.endswith("_z_stiffness"))
        + "; the braking events' `subframe_mount_force_peak`, the mounts' own load, by " + ", ".join(
            f"{100 * own[i]:.2f} %" for i, v in enumerate(sweep.variables) if v.endswith("_z_stiffness")) + ".",
        "",
        *_law_shape_ceiling(model, sweep, total.max(axis=0), beyond),
    ]


def _law_shape_ceiling(model: FullCarRide, sweep, largest: np.ndarray, beyond: np.ndarray) -> list[str]:
    """Markdown: per bushing, the force its law's shape can add against the force its stiffness range changes.

    *largest* (m, shape (8,)) is each bushing's largest |deflection| over the events, static
    preload included; *beyond* (s, shape (n_conditions, 8)) the time each event keeps it past
    the linear limits' lower bound.
    """
    from chassisopt.vehicle.components import progressive_spring_force
    from chassisopt.vehicle.full_car import linearised_modes
    from chassisopt.vehicle.full_car.assembly import COORDINATES
    from chassisopt.vehicle.reference_car import BUSHINGS

    car = model.car
    best = dict(zip(sweep.variables, sweep.largest()[0]))
    var = {v.name: v for v in model.space.variables}
    modes = linearised_modes(model, model.space.reference, method="assembled")
    subframe = []
    for k in range(modes.frequency.shape[1]):
        j = int(np.argmax(modes.energy[0, k]))
        if COORDINATES[j].startswith("subframe") and COORDINATES[j] not in [c for c, _ in subframe]:
            subframe.append((COORDINATES[j], float(modes.frequency[0, k])))
    obstacle = np.array([c.parameters["kind"] != "rough" for c in model.conditions])
    rows, dominated, other, longest = [], [], [], {}
    for n, (b, x) in enumerate(zip(BUSHINGS, largest)):
        k, lim, ex = var[f"{b}_stiffness"], var[f"{b}_linear_limit"], var[f"{b}_exponent"]
        # the most the progressive zone adds at x: the lowest linear limit, either exponent bound
        x_it = lim.lower * lim.scale
        progressive = max(float(progressive_spring_force(x, 0.0, x_it, i, car.bushing(b)[1],
                                                         x_it + car.bushing_progressive_range))
                          for i in (ex.lower, ex.upper))
        swing = max(k.upper - k.reference, k.reference - k.lower) * k.scale * x
        longest[b] = float(beyond[obstacle, n].max())
        (dominated if progressive < swing else other).append(b)
        rows.append(f"| `{b}` | {1e3 * x:.2f} mm | {1e3 * longest[b]:.0f} ms | {progressive:.0f} N | {swing:.0f} N | "
                    f"{100 * best[f'{b}_stiffness']:.2f} % | {100 * best[f'{b}_linear_limit']:.2f} % | "
                    f"{100 * best[f'{b}_exponent']:.2f} % |")
    noise = [j for j, name in enumerate(sweep.indexes) if name.endswith("interior_noise_force_rms")]
    z_noise = {v: 100 * sweep.change[i, noise].max() for i, v in enumerate(sweep.variables)
               if v.endswith("_z_stiffness")}
    window = max(float(c.parameters["duration"]) for c in model.conditions if c.parameters["kind"] != "rough")
    above = all(f > model.parameter_set.seat_lowpass_frequency for _, f in subframe)
    ntf_modes = sorted({f for modes_ in model.ntf.modes for f, _, _ in modes_})
    return [
        "### The law's shape against the stiffness range",
        "",
        "At each bushing's largest deflection of any event, the most its progressive zone adds (the",
        "linear limit at its lower bound, the exponent at either bound, F_max as in the reference data)",
        f"against the largest change of K·x that its stiffness range makes at the same deflection; the",
        f"longest time any obstacle event ({window:g} s) keeps it past that lowest linear limit; and the",
        "largest change of an index each of the three variables makes (from the sweep above):",
        "",
        "| bushing | largest deflection | time past the lowest X_it | progressive force | K range x deflection "
        "| K | linear limit | exponent |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
        *rows,
        "",
        *_ceiling_verdict(dominated, other, best, longest),
        "The subframe's own modes on its mounts: "
        + ", ".join(f"{c.removeprefix('subframe_')} {f:.0f} Hz" for c, f in subframe)
        + " (assembled stiffness, reference design)"
        + (f", all above the seat signals' {model.parameter_set.seat_lowpass_frequency:g} Hz low-pass. "
           if above else ". ")
        + "The cleats' interior noise, which takes the four mounts' forces through the noise transfer",
        f"functions (modes at {' and '.join(f'{f:g}' for f in ntf_modes)} Hz), moves by "
        + ", ".join(f"{v:.2f} % (`{k}`)" for k, v in z_noise.items()) + " with the z stiffnesses.",
        "",
    ]


def _ceiling_verdict(dominated: list[str], other: list[str], best: dict, longest: dict) -> list[str]:
    def names(bs):
        return ", ".join(f"`{b}`" for b in bs)

    def span(bs, what):
        v = [100 * best[f"{b}_{w}"] for b in bs for w in what]
        return f"{min(v):.2f}-{max(v):.2f} %"

    out = []
    if dominated:
        out += [f"For {names(dominated)} the stiffness range changes the force more than the progressive",
                f"zone can add: their stiffnesses move the indexes by {span(dominated, ['stiffness'])}, their "
                f"linear limits and exponents by {span(dominated, ['linear_limit', 'exponent'])}.", ""]
    if other:
        t = max(longest[b] for b in other)
        out += [f"For {names(other)} the progressive zone can add more than the stiffness range at the",
                f"largest deflection, and it spends up to {1e3 * t:.0f} ms of an event past the lowest "
                "linear limit (a braking event's preload keeps it there throughout):",
                f"their stiffnesses move the indexes by {span(other, ['stiffness'])}, their linear limits and "
                f"exponents by {span(other, ['linear_limit', 'exponent'])}.", ""]
    return out


def round_run(n: int, workers: int, seed: int) -> None:
    """An infill round's simulations: the engine's cut against every condition cut over every worker."""
    from chassisopt.vehicle.body_suspension import FullCar

    model = FullCar()
    X = sobol_designs(model, n, seed)
    keys = [str(i) for i in range(n)]
    walls, values = {}, {}
    for label, size in (("engine's cut", None), ("cut over every worker", -(-n // workers))):
        got: dict[tuple[str, str], np.ndarray] = {}

        def on_batch(rec, got=got) -> None:
            for k, y in zip(rec.keys, rec.evaluation.Y):
                got[(k, rec.condition)] = y

        w0 = time.perf_counter()
        summary = simulate(model, X, keys, executor=ProcessExecutor(workers), batch_size=size, on_batch=on_batch)
        walls[label], values[label] = time.perf_counter() - w0, got
        print(f"round of {n}: {label:22s} {walls[label]:7.1f} s wall, {summary.batches} batches, "
              f"{summary.ok} ok of {summary.submitted}")
    a, b = values.values()
    same = a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    first, second = walls.values()
    print(f"round of {n}: {second / first:.2f}x faster; results equal bit for bit: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=1000, help="designs of the engine run (default 1000; 0 skips)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--n-ivp", type=int, default=3, help="designs of the solve_ivp reference (default 3)")
    parser.add_argument("--ivp-conditions", default="", help="comma-separated conditions (default: all)")
    parser.add_argument("--rtol", type=float, default=1e-6, help="solve_ivp rtol (default 1e-6)")
    parser.add_argument("--max-step", type=float, default=2e-3,
                        help="solve_ivp max_step in s, so RK45 cannot step over an obstacle from rest")
    parser.add_argument("--seed", type=int, default=7, help="Sobol seed")
    parser.add_argument("--round", type=int, default=0, help="designs of an infill round of the body-suspension "
                        "model: the engine's batches against every condition cut over every worker (0 skips)")
    parser.add_argument("--sweep-doc", default="", help="write the variable sweep table to this Markdown file")
    args = parser.parse_args()

    model = FullCarRide()
    p = model.parameter_set
    print(f"full_car_ride: {N_STATES} states a design, RK4 dt = {p.time_step * 1e3:g} ms, "
          f"obstacles {p.obstacle_duration:g} s, rough road {p.rough_road_duration:g} s")
    X = sobol_designs(model, max(args.n, args.n_ivp, 1), args.seed)
    X[0] = model.space.reference[0]
    batch = full_run(model, X[: args.n], args.workers) if args.n else None
    if args.n_ivp:
        conditions = args.ivp_conditions.split(",") if args.ivp_conditions else [c.name for c in model.conditions]
        reference_check(model, X[: args.n_ivp], batch, args.rtol, args.max_step, conditions)
    if args.round:
        round_run(args.round, args.workers, args.seed)
    if args.sweep_doc:
        t0 = time.perf_counter()
        sweep = variable_sweep(model)
        seconds = time.perf_counter() - t0
        inert = sweep.inert(0.01)
        text = "\n".join([
            "# Full-car ride model: one-at-a-time sweep of the 36 design variables",
            "",
            "Each of the 36 design variables is set to its lower and to its upper bound with every other",
            f"variable at the reference ({2 * len(model.space) + 1} designs x {len(model.conditions)} ride "
            "conditions); the table gives the largest relative",
            f"change of any of the {len(model.index_names)} indexes against the reference design, and which "
            "index it is.",
            "A variable is inert if it moves no index by 1 % or more.",
            "",
            "Made with `PYTHONPATH=src python benchmarks/bench_full_car.py --n 0 --n-ivp 0 --sweep-doc "
            f"docs/full_car_sweep.md` ({seconds:.0f} s wall on a shared 2-core machine);",
            "the slow test `tests/test_full_car_slow.py::test_sweep_matches_the_documented_table` checks the inert set.",
            "",
            sweep.markdown(0.01),
            "",
            f"Inert variables: {', '.join(inert) if inert else 'none'}.",
            "",
            *(_inert_explanation(model, sweep) if inert else []),
            "## The reference design's indexes",
            "",
            "| index | unit | value |",
            "|---|---|---:|",
            *[f"| `{name}` | {unit} | {value:.4g} |" for name, unit, value in zip(
                sweep.indexes, [i.unit for _, i in model.indexes], sweep.reference)],
            "",
        ])
        with open(args.sweep_doc, "w", encoding="utf-8") as fh:
            fh.write(text)
        print(f"sweep         : {seconds:.0f} s; inert: {inert or 'none'}; written to {args.sweep_doc}")


if __name__ == "__main__":
    main()
