"""The handling model: the J-turn of the C-segment car, its linear gains and its evaluation."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from ...simulate.base import FAILED, OK, Condition, Evaluation, Model
from ...space import DesignSpace
from ..full_car.model import variables
from ..integrate import integrate
from ..magic_formula import MagicFormulaTyre
from .equations import Designs, HandlingRHS
from .metrics import JTURN_INDEXES, step_response_metrics
from .parameters import EQUATIONS_VERSION, STATE_NAMES, HandlingParameters

__all__ = ["Handling", "JTurnResponse", "LinearGains"]


@dataclass(frozen=True)
class LinearGains:
    """Steady-state gains of the linear bicycle model built from the model's own parameters.

    Each attribute is an ndarray of shape (n_designs,).

    Attributes
    ----------
    yaw_rate : 1/s
        r / δ_H (per radian of handwheel).
    lateral_acc : m/s² per rad
        a_y / δ_H.
    sideslip : -
        β / δ_H.
    roll : s²/m
        φ / a_y (roll gradient, rad per m/s²).
    understeer_gradient : rad/(m/s²)
        K in ``δ_rw = L r/V + K a_y``.
    front_cornering_stiffness, rear_cornering_stiffness : N/rad
        Axle cornering stiffness at the static loads.
    front_compliance, rear_compliance : rad/N
        Steer per newton of axle lateral force.

    See Also
    --------
    front_compliance_steer : the front's compliance as a K&C rig reports it.
    """

    yaw_rate: np.ndarray
    lateral_acc: np.ndarray
    sideslip: np.ndarray
    roll: np.ndarray
    understeer_gradient: np.ndarray
    front_cornering_stiffness: np.ndarray
    rear_cornering_stiffness: np.ndarray
    front_compliance: np.ndarray
    rear_compliance: np.ndarray

    @property
    def front_compliance_steer(self) -> np.ndarray:
        """Lateral-force compliance steer of the front as a K&C rig measures it, rad/N, shape (n_designs,).

        Each front wheel's steer per newton of lateral force at its own contact
        patch, both wheels loaded alike: ``2 front_compliance`` (the steering
        system sees the axle's force, each arm its wheel's).
        """
        return 2.0 * self.front_compliance


@dataclass
class JTurnResponse:
    """Time histories and indexes of a J-turn for a batch of designs.

    Attributes
    ----------
    t : ndarray of shape (n_samples,), s
    handwheel, lateral_acc, yaw_rate, sideslip, roll : ndarray of shape (n_designs, n_samples)
        Handwheel angle (rad), lateral acceleration of the centre of gravity
        ``v̇_y + V r`` (m/s²), yaw rate (rad/s), sideslip ``atan(v_y/V)`` (rad),
        roll angle (rad).
    metrics : dict of str to dict of str to ndarray of shape (n_designs,)
        :func:`step_response_metrics` of ``lateral_acc``, ``yaw_rate``, ``roll``, ``sideslip``.
    Y : ndarray of shape (n_designs, 8)
        The indexes of :data:`JTURN_INDEXES` in their units (deg, s, ...).
    status : ndarray of shape (n_designs,) of str
    message : list of str
    """

    t: np.ndarray
    handwheel: np.ndarray
    lateral_acc: np.ndarray
    yaw_rate: np.ndarray
    sideslip: np.ndarray
    roll: np.ndarray
    metrics: dict
    Y: np.ndarray
    status: np.ndarray
    message: list


class Handling(Model):
    """The ISO 7401 J-turn of the C-segment car at 100 km/h (one condition, ``jturn_100``).

    Parameters
    ----------
    parameters : HandlingParameters, optional
        Fixed data; default the reference car (calibrated to the seed's Tab. 4).

    Notes
    -----
    Numerics: RK4 at 2 ms; halving the step changes no index by more than
    0.2 % (``tests/test_handling.py``), and ``benchmarks/bench_handling.py``
    compares the indexes with a per-design ``solve_ivp`` (RK45, rtol 1e-8). One
    design costs 2500 steps of four right-hand-side calls of some 300 NumPy
    operations on (n, 4) arrays, so the cost per design falls steeply with the
    batch size.
    """

    name = "handling"
    preferred_batch_size = 512

    def __init__(self, parameters: HandlingParameters | None = None) -> None:
        if parameters is None:
            parameters = HandlingParameters()
        if not isinstance(parameters, HandlingParameters):
            raise ConfigError(f"Handling: parameters must be HandlingParameters, got {type(parameters).__name__}")
        self._setup(parameters, parameters.tyre())

    def _setup(self, parameters: HandlingParameters, tyre: MagicFormulaTyre) -> None:
        self.parameter_set = parameters
        self.tyre = tyre
        self.space = DesignSpace(variables(parameters.vehicle()))
        p = parameters
        text = (f"ISO 7401 J-turn at {p.speed * 3.6:g} km/h, {math.degrees(p.handwheel_angle):g} deg handwheel "
                f"in {p.steering_rise_time:g} s")
        self.conditions = (Condition("jturn_100", JTURN_INDEXES, text,
                                     {"speed_kmh": p.speed * 3.6, "handwheel_deg": math.degrees(p.handwheel_angle),
                                      "rise_time": p.steering_rise_time}),)
        self._targets: dict[str, float] | None = None

    def parameters(self) -> dict:
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict(), "tyre": self.tyre.to_dict()}

    def cost(self, condition: str) -> float:
        """Relative cost of one design: the number of time steps."""
        self.condition(condition)
        return float(round(self.parameter_set.duration / self.parameter_set.time_step))

    def call_overhead(self, condition: str) -> float:
        """A call's own work, in designs' worth: 200 (on one core the J-turn takes 7.8 s of CPU time
        for 8 designs and 15.5 s for 256, about 250 designs' worth)."""
        self.condition(condition)
        return 200.0

    def targets(self) -> dict[str, float]:
        """Goal-programming targets: the reference car's J-turn indexes (computed once, then kept)."""
        if self._targets is None:
            ev = self.evaluate(self.space.reference, condition="jturn_100")
            if not ev.ok[0]:
                raise ConfigError(f"{self.name}: the reference car fails the J-turn ({ev.message[0]}); "
                                  "no default targets")
            names = self.condition("jturn_100").index_names
            self._targets = {n: float(v) for n, v in zip(names, ev.Y[0])}
        return dict(self._targets)

    def __getstate__(self) -> dict:
        # the tyre travels as coefficients: a worker need not see the user's .tir file
        return {"parameter_set": self.parameter_set, "tyre": self.tyre}

    def __setstate__(self, state: dict) -> None:
        self._setup(state["parameter_set"], state["tyre"])

    # -- designs ----------------------------------------------------------------------
    def _designs(self, X: np.ndarray) -> Designs:
        si = self.space.to_si(X)
        p = self.parameter_set
        col = {name: np.ascontiguousarray(si[:, j]) for j, name in enumerate(self.space.names)}

        def wheels(front: np.ndarray, rear: np.ndarray) -> np.ndarray:
            return np.stack([front, front, rear, rear], axis=1)

        def axle(name: str) -> np.ndarray:
            return wheels(col[f"front_{name}"], col[f"rear_{name}"])

        def law(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return col[f"{name}_stiffness"], col[f"{name}_linear_limit"], col[f"{name}_exponent"]

        return Designs(
            spring=axle("spring_stiffness"),
            bump_engagement=axle("bump_stop_engagement"),
            bump_exponent=axle("bump_stop_exponent"),
            bump_low_speed=wheels(col["front_damper_bump_low_speed_ratio"] * p.front_damper_bump_low_speed,
                                  col["rear_damper_bump_low_speed_ratio"] * p.rear_damper_bump_low_speed),
            rebound_low_speed=wheels(col["front_damper_rebound_low_speed_ratio"] * p.front_damper_rebound_low_speed,
                                     col["rear_damper_rebound_low_speed_ratio"] * p.rear_damper_rebound_low_speed),
            high_speed_ratio=wheels(col["front_damper_high_speed_ratio"] * p.front_damper_high_speed_ratio,
                                    col["rear_damper_high_speed_ratio"] * p.rear_damper_high_speed_ratio),
            lca_front_y=law("lca_front_bushing_y"),
            lca_rear_y=law("lca_rear_bushing_y"),
            subframe_front_x=law("subframe_front_mount_x"),
            subframe_rear_x=law("subframe_rear_mount_x"),
        )

    def right_hand_side(self, X: np.ndarray) -> HandlingRHS:
        """The batched equations of the J-turn for designs ``X`` (validated), for tests and studies of the model."""
        return HandlingRHS(self.parameter_set, self._designs(self.space.validate(X)), self.tyre)

    # -- linear analysis ------------------------------------------------------------------
    def linear_gains(self, X: np.ndarray) -> LinearGains:
        """Steady-state gains of the linear bicycle model with this model's parameters.

        Axle cornering stiffness ``2 |K_yα|`` at the static wheel loads; front
        compliance ``c_s + (s_F/(K_F l_F) + (1 - s_F)/(K_R l_R))/2`` (each wheel
        carries half the axle force), rear ``e_r / (2 y_m² (K_x,front + K_x,rear))``;
        roll gradient ``m_s h_s / (K_φ - m_s g h_s)`` with
        ``K_φ = Σ K_spring t²/2 + K_arb``. With ``F_f = m a_y b/L``, ``F_r = m a_y a/L``::

            δ_rw = L r/V + K a_y,   K = m b/L (1/C_f + c_f) - m a/L (1/C_r + c_r) + (ε_f - ε_r) G_φ
            β    = b r/V - ε_r G_φ a_y - m a/L (1/C_r + c_r) a_y

        Parameters
        ----------
        X : ndarray of shape (n_designs, 36)

        Returns
        -------
        LinearGains
        """
        p = self.parameter_set
        d = self._designs(self.space.validate(X))
        m, a, b, L, V = p.total_mass, p.cg_to_front_axle, p.cg_to_rear_axle, p.wheelbase, p.speed
        fz_f, fz_r = p.static_wheel_loads
        c_f_axle = 2.0 * abs(float(self.tyre.cornering_stiffness(fz_f)))
        c_r_axle = 2.0 * abs(float(self.tyre.cornering_stiffness(fz_r)))
        s = p.lca_front_bushing_load_share
        wheel = s / (d.lca_front_y[0] * p.lca_front_bushing_steer_lever) \
            + (1 - s) / (d.lca_rear_y[0] * p.lca_rear_bushing_steer_lever)
        comp_f = p.steering_compliance + wheel / 2.0
        k_psi = 2.0 * p.subframe_mount_half_spacing ** 2 * (d.subframe_front_x[0] + d.subframe_rear_x[0])
        comp_r = p.subframe_steer_lever / k_psi
        k_phi = (d.spring[:, 0] * p.front_track ** 2 / 2 + d.spring[:, 2] * p.rear_track ** 2 / 2
                 + p.front_anti_roll_bar + p.rear_anti_roll_bar)
        ms_hs = p.sprung_mass * p.roll_arm
        roll = ms_hs / (k_phi - ms_hs * p.gravity)
        rear = m * a / L * (1.0 / c_r_axle + comp_r)
        k_us = m * b / L * (1.0 / c_f_axle + comp_f) - rear + (p.front_roll_steer - p.rear_roll_steer) * roll
        yaw = (V / L) / (1.0 + k_us * V * V / L) / p.steering_ratio
        lat = V * yaw
        sideslip = b * yaw / V - (p.rear_roll_steer * roll + rear) * lat
        n = d.n
        return LinearGains(yaw, lat, sideslip, roll, k_us, np.full(n, c_f_axle), np.full(n, c_r_axle), comp_f, comp_r)

    # -- simulation ----------------------------------------------------------------------
    def simulate(self, X: np.ndarray) -> JTurnResponse:
        """Run the J-turn for designs ``X`` and keep the time histories.

        Parameters
        ----------
        X : ndarray of shape (n_designs, 36)
            Designs in the variables' units.

        Returns
        -------
        JTurnResponse
        """
        X = self.space.validate(X)
        p = self.parameter_set
        rhs = self.right_hand_side(X)
        n = X.shape[0]
        V = p.speed

        def outputs(t: float, y: np.ndarray, dy: np.ndarray) -> dict[str, np.ndarray]:
            return {"lateral_acc": rhs.lateral_acc.copy(), "yaw_rate": y[:, 1].copy(),
                    "sideslip": np.arctan2(y[:, 0], V), "roll": y[:, 2].copy()}

        n_steps = int(round(p.duration / p.time_step))
        bound = np.array([V, 10.0, 1.0, 50.0, 1.0, 2.0, 2.0, 2.0, 2.0])
        res = integrate(rhs, np.zeros((n, len(STATE_NAMES))), dt=p.time_step, n_steps=n_steps, outputs=outputs,
                        state_bound=bound, state_names=STATE_NAMES)
        t = res.t
        o = res.outputs
        handwheel = np.array([rhs.handwheel(float(ti)) for ti in t])
        origin = p.steering_start + 0.5 * p.steering_rise_time
        common = dict(origin=origin, start=p.steering_start, steady_window=p.steady_window,
                      settle_window=p.settle_window, settle_tolerance=p.settle_tolerance)
        with np.errstate(invalid="ignore"):
            metrics = {
                "lateral_acc": step_response_metrics(t, o["lateral_acc"], **common, settle_floor=0.005),
                "yaw_rate": step_response_metrics(t, o["yaw_rate"], **common, settle_floor=1e-4),
                "roll": step_response_metrics(t, o["roll"], **common, settle_floor=1e-4),
                "sideslip": step_response_metrics(t, o["sideslip"], **common, settle_floor=2e-4),
            }
        ay, yaw, roll, beta = (metrics[k] for k in ("lateral_acc", "yaw_rate", "roll", "sideslip"))
        Y = np.stack([ay["steady"], np.degrees(beta["steady"]), np.degrees(roll["steady"]), ay["delay"],
                      yaw["delay"], roll["delay"], yaw["overshoot"], yaw["response_time"]], axis=1)
        status = np.full(n, OK, dtype=object)
        message = [""] * n
        where = f"{self.name}/jturn_100"
        diverged = res.messages()
        max_beta = np.nanmax(np.abs(o["sideslip"]), axis=1, initial=0.0)
        turn = 1.0 if p.handwheel_angle > 0 else -1.0
        for i in range(n):
            reason = ""
            if diverged[i]:
                reason = diverged[i]
            elif max_beta[i] > p.spin_sideslip_limit:
                k = int(np.argmax(np.abs(o["sideslip"][i]) > p.spin_sideslip_limit))
                reason = (f"spins: sideslip reached {math.degrees(p.spin_sideslip_limit):g} deg at "
                          f"t = {t[k]:.3f} s")
            elif not (turn * yaw["steady"][i] > 0 and turn * ay["steady"][i] > 0):
                reason = (f"turns the wrong way: steady yaw rate {math.degrees(yaw['steady'][i]):.3g} deg/s, "
                          f"lateral acceleration {ay['steady'][i]:.3g} m/s^2 for a handwheel step of "
                          f"{math.degrees(p.handwheel_angle):g} deg")
            else:
                unsettled = [name for name, m in metrics.items() if not m["settled"][i]]
                if unsettled:
                    worst = max(unsettled, key=lambda k: metrics[k]["variation"][i])
                    reason = (f"does not settle (limit cycle or slow drift): {worst} varies by "
                              f"{100 * metrics[worst]['variation'][i]:.3g} % of its mean over the last "
                              f"{p.settle_window:g} s")
                elif not np.isfinite(Y[i]).all():
                    reason = "a response never crosses 50 % or 90 % of its steady state"
            if reason:
                status[i] = FAILED
                message[i] = f"{where}: {reason}"
        Y[status != OK] = np.nan
        return JTurnResponse(t, np.broadcast_to(handwheel, (n, t.size)), o["lateral_acc"], o["yaw_rate"],
                             o["sideslip"], o["roll"], metrics, Y, status, message)

    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        res = self.simulate(X)
        return Evaluation(res.Y, res.status, res.message)
