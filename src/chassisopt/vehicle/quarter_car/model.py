"""The quarter-car model: design variables, running conditions, indexes, evaluation."""

from __future__ import annotations

import numpy as np

from ...simulate.base import FAILED, OK, Condition, Evaluation, Index, Model
from ...space import DesignSpace, Variable
from ..comfort import weighted_rms
from ..integrate import integrate
from ..parameter import parameters_or_default
from ..road import SEED_EVENT_SPEEDS, cleat_event, event_conditions, pothole_event, rough_road_event
from ..road_cache import RoadTableCache
from .equations import Designs, QuarterCarProblem, QuarterCarRHS, RoadTable, static_travel
from .modes import QuarterCarModes, linearised_modes
from .parameters import EQUATIONS_VERSION, STATE_NAMES, QuarterCarParameters
from .roads import road_table

__all__ = ["QuarterCar"]


_OBSTACLE_INDEXES = (
    Index("body_acc_pp", "m/s^2", "min", "body vertical acceleration, peak to peak"),
    Index("tyre_force_rms", "N", "min", "RMS of the dynamic tyre force F_z - F_z,static (road holding)"),
    Index("travel_max", "m", "min", "maximum |suspension travel| from static (working space)"),
)
_ROUGH_INDEXES = (
    Index("body_acc_weighted_rms", "m/s^2", "min", "ISO 2631-1 Wk-weighted RMS body vertical acceleration"),
    Index("tyre_force_rms", "N", "min", "RMS of the dynamic tyre force F_z - F_z,static (road holding)"),
    Index("travel_max", "m", "min", "maximum |suspension travel| from static (working space)"),
)
_CONDITIONS = event_conditions(SEED_EVENT_SPEEDS)


def _variables() -> tuple[Variable, ...]:
    return (
        Variable("spring_stiffness", 10.0, 45.0, 24.13, "N/mm", "spring wheel rate K", 1000.0),
        Variable("bump_stop_engagement", 30.0, 90.0, 60.0, "mm", "free travel to the bump stop X_it", 1e-3),
        Variable("bump_stop_exponent", 1.5, 4.0, 3.0, "-", "bump stop exponent i", 1.0),
        Variable("damper_bump_low_speed_ratio", 0.5, 2.0, 1.0, "-", "c_bl / reference c_bl", 1.0),
        Variable("damper_rebound_low_speed_ratio", 0.5, 2.0, 1.0, "-", "c_rl / reference c_rl", 1.0),
        Variable("damper_high_speed_ratio", 0.5, 2.0, 1.0, "-", "r_h / reference r_h", 1.0),
    )


class QuarterCar(Model):
    """Quarter car of the front corner: 6 design variables, 6 running conditions.

    Parameters
    ----------
    parameters : QuarterCarParameters, optional
        Fixed data; default the C-segment front corner of docs/physics.md §2.6.

    Notes
    -----
    Design variables (``space``): ``spring_stiffness`` (N/mm, wheel rate),
    ``bump_stop_engagement`` (mm, free jounce travel from the design position to
    the bump stop), ``bump_stop_exponent`` (-), and three ratios multiplying the
    reference damper curve: ``damper_bump_low_speed_ratio``,
    ``damper_rebound_low_speed_ratio``, ``damper_high_speed_ratio``.

    Running conditions: ``cleat_30``, ``cleat_50`` (100 × 25 mm cleat),
    ``pothole_40``, ``pothole_80``, ``pothole_120`` (0.5 m × 60 mm) with indexes
    ``body_acc_pp``, ``tyre_force_rms``, ``travel_max``; ``rough_60`` (ISO 8608)
    with ``body_acc_weighted_rms``, ``tyre_force_rms``, ``travel_max``. All
    indexes are minimised and in SI units.

    Road class: "C" by default. The paper does not give it (docs/physics.md §2.3: B/C).
    On class C the body sees about 1 m/s² weighted, and the travel reaches the
    bump stop for short engagements, so the bump-stop variables act on the rough
    road too; class B (half the amplitude) is a smooth road where friction
    dominates the differences. Change it with ``road_class``.

    Time step: 0.5 ms. Halving it changes no index by more than 0.5 % over the
    design space (pothole_120 is the worst case). The stiffest state is the Dahl
    friction, which relaxes at ``k0 |v| / F_c``: RK4 is stable for a suspension
    speed ``|v| < 2.785 F_c / (k0 dt)`` = 8.9 m/s with the defaults, against at
    most 4 m/s seen in the design space (pothole_40). Raising ``k0`` or lowering
    ``F_c`` narrows that margin; a run that breaks it is a failed row ("diverged
    at t = ... (state bound exceeded: friction_force ...)"), never a number.
    Peak-to-peak values are taken over every step (2 kHz).
    """

    name = "quarter_car"
    #: Designs per call. The right-hand side is some 55 NumPy calls on arrays of n_designs, so
    #: the fixed cost of a call dominates below about a thousand designs: one call on 1000
    #: designs runs 1.6x the designs/s of 500 and 8x that of 64, on cleat_30 and rough_60
    #: alike (benchmarks/bench_simulate.py --batch-sizes). The engine caps the batch at
    #: the designs per worker anyway. Memory: rough_60 keeps 30 001 acceleration samples a
    #: design, 240 MB at 1000 designs.
    preferred_batch_size = 1000

    def __init__(self, parameters: QuarterCarParameters | None = None) -> None:
        self.parameter_set = parameters_or_default("QuarterCar", parameters, QuarterCarParameters)
        self.space = DesignSpace(_variables())
        self.conditions = tuple(self._condition(name, kind, speed) for name, kind, speed in _CONDITIONS)
        self._roads: RoadTableCache[RoadTable] = RoadTableCache()

    def _condition(self, name: str, kind: str, speed: float) -> Condition:
        p = self.parameter_set
        if kind == "cleat":
            extra, text = cleat_event(speed, length=p.cleat_length, height=p.cleat_height,
                                      duration=p.obstacle_duration)
        elif kind == "pothole":
            extra, text = pothole_event(speed, length=p.pothole_length, depth=p.pothole_depth,
                                        duration=p.obstacle_duration)
        else:
            extra, text = rough_road_event(speed, road_class=p.road_class, road_seed=p.road_seed,
                                           duration=p.rough_road_duration, discard=p.rough_road_discard)
        indexes = _ROUGH_INDEXES if kind == "rough" else _OBSTACLE_INDEXES
        return Condition(name, indexes, text, {"kind": kind, "speed_kmh": speed, **extra})

    def parameters(self) -> dict:
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict()}

    def cost(self, condition: str) -> float:
        """Relative CPU cost of one design in *condition*: the number of time steps it takes.

        Every step costs the same four right-hand-side calls, so the simulated time
        over the step ranks the conditions (with the defaults 3000 for an obstacle,
        60000 for ``rough_60``); the Wk filter of the rough road adds little.

        Raises
        ------
        chassisopt.errors.ConfigError
            If *condition* is not one of :attr:`conditions`.
        """
        duration = float(self.condition(condition).parameters["duration"])
        return float(round(duration / self.parameter_set.time_step))

    def call_overhead(self, condition: str) -> float:
        """A call's own work, in designs' worth: 1000 (on one core ``rough_60`` takes 14.0 s of CPU
        time for 8 designs and 17.6 s for 256: each step's array operations cost about what
        960 designs' arithmetic does)."""
        self.condition(condition)
        return 1000.0

    # -- designs -----------------------------------------------------------------------
    def _designs(self, X: np.ndarray) -> Designs:
        si = self.space.to_si(X)
        p = self.parameter_set
        col = {name: np.ascontiguousarray(si[:, j]) for j, name in enumerate(self.space.names)}
        return Designs(
            stiffness=col["spring_stiffness"],
            bump_engagement=col["bump_stop_engagement"],
            bump_exponent=col["bump_stop_exponent"],
            bump_low_speed=col["damper_bump_low_speed_ratio"] * p.damper_bump_low_speed,
            rebound_low_speed=col["damper_rebound_low_speed_ratio"] * p.damper_rebound_low_speed,
            high_speed_ratio=col["damper_high_speed_ratio"] * p.damper_high_speed_ratio,
        )

    # -- linear analysis -----------------------------------------------------------------
    def linearised_modes(self, X: np.ndarray) -> QuarterCarModes:
        """Natural frequencies and damping of the model linearised about static equilibrium.

        See :func:`.modes.linearised_modes`.

        Parameters
        ----------
        X : ndarray of shape (n_designs, 6)
            Designs in the variables' units.

        Returns
        -------
        QuarterCarModes
            Arrays of shape (n_designs, 2): body (bounce) then wheel (hop).
        """
        return linearised_modes(self.parameter_set, self._designs(self.space.validate(X)))

    # -- simulation --------------------------------------------------------------------
    def problem(self, X: np.ndarray, condition: str) -> QuarterCarProblem:
        """Set up the equations of *condition* for designs ``X`` (validated)."""
        X = self.space.validate(X)
        cond = self.condition(condition)
        return self._problem(self._designs(X), cond)

    def _problem(self, d: Designs, cond: Condition) -> QuarterCarProblem:
        p = self.parameter_set
        road = self._road(cond)
        x_s, ok = static_travel(p, d)
        rhs = QuarterCarRHS(p, d, x_s, road)
        bound = np.array([p.position_bound, p.velocity_bound, p.position_bound, p.velocity_bound,
                          p.friction_bound_factor * p.damper_friction_force])
        return QuarterCarProblem(rhs=rhs, parameter_set=p, designs=d, y0=np.zeros((d.n, 5)), duration=road.duration, time_step=p.time_step,
                                 state_bound=bound, static_travel=x_s, static_tyre_load=p.static_tyre_load, ok=ok)

    def _road(self, cond: Condition) -> RoadTable:
        """Effective road of *cond* on the half-step time grid; computed once, then cached."""
        return self._roads.get(cond.name, lambda: road_table(self.parameter_set, cond))

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        p = self.parameter_set
        d = self._designs(X)
        prob = self._problem(d, condition)
        rough = condition.parameters["kind"] == "rough"
        n = d.n
        rhs = prob.rhs
        f_static = prob.static_tyre_load
        acc_max = np.full(n, -np.inf)
        acc_min = np.full(n, np.inf)
        sumsq = np.zeros(n)
        travel_max = np.zeros(n)
        count = [0]
        start = p.rough_road_discard if rough else 0.0

        def reduce(t: float, y: np.ndarray, dy: np.ndarray) -> None:
            if t < start - 1e-12:
                return
            if not rough:  # the rough road's first index is the weighted RMS, from the history
                a = dy[:, 1]
                np.maximum(acc_max, a, out=acc_max)
                np.minimum(acc_min, a, out=acc_min)
            f = rhs.tyre_force - f_static
            f *= f
            np.add(sumsq, f, sumsq)
            travel = y[:, 2] - y[:, 0]
            np.abs(travel, travel)
            np.maximum(travel_max, travel, out=travel_max)
            count[0] += 1

        if rough:
            def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> dict[str, np.ndarray]:
                reduce(t, y, dy)
                return {"body_acc": dy[:, 1]}
            every = int(round(1.0 / (p.sample_rate * p.time_step)))
        else:
            def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> None:
                reduce(t, y, dy)
            every = 1

        res = integrate(rhs, prob.y0, dt=p.time_step, n_steps=prob.n_steps, outputs=outputs,
                        record_every=every, state_bound=prob.state_bound, state_names=STATE_NAMES)
        tyre_rms = np.sqrt(sumsq / max(count[0], 1))
        if rough:
            acc = res.outputs["body_acc"]
            first = np.empty((n, 1))
            for i in range(0, n, 256):  # row blocks bound the filter's temporaries
                block = np.nan_to_num(acc[i:i + 256])  # diverged rows are failed below
                first[i:i + 256, 0] = weighted_rms(block, p.sample_rate, "Wk", discard=p.rough_road_discard)
        else:
            first = (acc_max - acc_min)[:, None]
        Y = np.concatenate([first, tyre_rms[:, None], travel_max[:, None]], axis=1)

        status = np.full(n, OK, dtype=object)
        message = [""] * n
        where = f"{self.name}/{condition.name}"
        for i, text in enumerate(res.messages()):
            if not prob.ok[i]:
                status[i] = FAILED
                message[i] = f"{where}: no static equilibrium found (travel {prob.static_travel[i]:.4g} m)"
            elif text:
                status[i] = FAILED
                message[i] = f"{where}: {text}"
        return Evaluation(Y, status, message)
