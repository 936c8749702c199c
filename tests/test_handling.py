"""The handling model (chassisopt.vehicle.handling): Tab. 4, linear gains, ISO 7401 metrics, failures, sweep."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from chassisopt import check_model
from chassisopt.errors import ConfigError
from chassisopt.registry import build_builtin
from chassisopt.simulate.base import FAILED, OK, Model
from chassisopt.vehicle.full_car import FullCarParameters, FullCarRide, roll_stiffness, variables
from chassisopt.vehicle.reference_car import ReferenceCar
from chassisopt.vehicle.handling import (
    JTURN_INDEXES,
    Handling,
    HandlingParameters,
    step_response_metrics,
)

ROOT = Path(__file__).resolve().parents[1]
BODY_NAMES = [  # docs/variables.md
    f"{axle}_{name}" for axle in ("front", "rear")
    for name in ("spring_stiffness", "bump_stop_engagement", "bump_stop_exponent", "damper_bump_low_speed_ratio",
                 "damper_rebound_low_speed_ratio", "damper_high_speed_ratio")
] + [
    f"{b}_{part}" for b in ("lca_front_bushing_x", "lca_front_bushing_y", "lca_rear_bushing_x", "lca_rear_bushing_y",
                            "subframe_front_mount_x", "subframe_front_mount_z", "subframe_rear_mount_x",
                            "subframe_rear_mount_z")
    for part in ("stiffness", "linear_limit", "exponent")
]
#: variables that only act longitudinally or vertically: they must not move the J-turn at all
RIDE_ONLY = [n for n in BODY_NAMES if n.startswith(("lca_front_bushing_x", "lca_rear_bushing_x", "subframe_front_mount_z",
                                                       "subframe_rear_mount_z"))]
#: variables that must move the J-turn: springs, dampers, lower-arm y bushings, subframe x mounts
HANDLING = ["front_spring_stiffness", "rear_spring_stiffness"] + [
    f"{axle}_damper_{d}_ratio" for axle in ("front", "rear") for d in ("bump_low_speed", "rebound_low_speed", "high_speed")
] + ["lca_front_bushing_y_stiffness", "lca_rear_bushing_y_stiffness", "subframe_front_mount_x_stiffness",
     "subframe_rear_mount_x_stiffness"]


@pytest.fixture(scope="module")
def model() -> Handling:
    return Handling()


@pytest.fixture(scope="module")
def sweep(model):
    """Reference, then every variable at its lower and upper end (one batch): X, Y."""
    space = model.space
    X = np.repeat(space.reference, 1 + 2 * len(space), axis=0)
    for j, var in enumerate(space):
        X[1 + 2 * j, j] = var.lower
        X[2 + 2 * j, j] = var.upper
    ev = model.evaluate(X, condition="jturn_100")
    assert ev.ok.all(), [m for m in ev.message if m]
    return X, ev.Y


def column(name: str) -> int:
    return [i.name for i in JTURN_INDEXES].index(name)


# ----------------------------------------------------------------------------- contract

def test_contract(model):
    assert isinstance(model, Model) and model.name == "handling"
    assert list(model.space.names) == BODY_NAMES
    # one car in both models: the ride model's variables, references from the reference car
    assert [(v.name, v.unit, v.lower, v.upper, v.reference, v.scale) for v in model.space] == \
        [(v.name, v.unit, v.lower, v.upper, v.reference, v.scale) for v in variables()]
    assert model.space["front_spring_stiffness"].reference == 24.1 and model.space["front_spring_stiffness"].scale == 1e3
    assert model.space["lca_front_bushing_y_stiffness"].lower == 5000.0
    assert model.space["subframe_rear_mount_x_linear_limit"].unit == "mm"
    assert [c.name for c in model.conditions] == ["jturn_100"]
    assert model.index_names[0] == "jturn_100.lateral_acc"
    units = {i.name: i.unit for i in JTURN_INDEXES}
    assert units == {"lateral_acc": "m/s^2", "sideslip_angle": "deg", "roll_angle": "deg", "lateral_acc_delay": "s",
                     "yaw_rate_delay": "s", "roll_angle_delay": "s", "yaw_rate_overshoot": "-",
                     "yaw_rate_response_time": "s"}
    assert all(i.sense == "target" for i in JTURN_INDEXES)


def test_every_parameter_has_unit_and_source():
    calibrated = []
    for f in dataclasses.fields(HandlingParameters):
        assert f.metadata.get("unit"), f.name
        source = f.metadata.get("source", "")
        assert source == "calibration" or set(source.split("/")) <= {"S", "C", "E", "M"}, f.name
        if source == "calibration":
            calibrated.append(f.name)
    assert sorted(calibrated) == ["rear_roll_steer", "steering_compliance", "steering_lag"]
    # the fourth fitted value, the front anti-roll bar, is the car's (shared with the ride model)
    assert "front_anti_roll_bar" not in {f.name for f in dataclasses.fields(HandlingParameters)}
    car_fields = {f.name: f for f in dataclasses.fields(ReferenceCar)}
    assert car_fields["front_anti_roll_bar"].metadata["source"] == "calibration"
    assert HandlingParameters().front_anti_roll_bar == ReferenceCar().front_anti_roll_bar


def test_anti_roll_bars_come_from_the_car(tmp_path, model):
    """A car file sets the bars of the handling model and of the ride model: one car, one roll stiffness."""
    ReferenceCar().evolve(front_anti_roll_bar=20e3, rear_anti_roll_bar=5e3).to_toml(tmp_path / "car.toml")
    p = HandlingParameters(car_file=str(tmp_path / "car.toml"))
    assert (p.front_anti_roll_bar, p.rear_anti_roll_bar) == (20e3, 5e3)
    X = model.space.reference
    k_phi = lambda m: (m.parameter_set.sprung_mass * m.parameter_set.roll_arm  # noqa: E731
                       * (1.0 / m.linear_gains(X).roll + m.parameter_set.gravity))
    stiffer = Handling(p)
    # the linear roll stiffness grows by exactly the added bar rates (N·m/rad)
    assert k_phi(stiffer)[0] - k_phi(model)[0] == pytest.approx(20e3 - ReferenceCar().front_anti_roll_bar + 5e3,
                                                               rel=1e-9)
    # and equals the ride model's static roll test of the same car, within the rear subframe's
    # compliance that the ride model has and the handling model does not (0.11 % on the reference car)
    for handling, ride in ((model, FullCarRide()), (stiffer, FullCarRide(FullCarParameters(car_file=p.car_file)))):
        assert roll_stiffness(ride, X)[0] == pytest.approx(k_phi(handling)[0], rel=5e-3)
    with pytest.raises(TypeError, match="front_anti_roll_bar"):
        HandlingParameters(front_anti_roll_bar=1.0)  # not a handling parameter any more: the car's
    for name in ("handling", "full_car"):  # a study file is sent to the car file
        with pytest.raises(ConfigError, match="front_anti_roll_bar is a vehicle parameter .*car_file"):
            build_builtin(name, {"front_anti_roll_bar": 1.0})


def test_bad_parameters_are_reported():
    with pytest.raises(ConfigError, match="steering_ratio must be > 0"):
        HandlingParameters(steering_ratio=0.0)
    with pytest.raises(ConfigError, match="duration .* must leave at least"):
        HandlingParameters(duration=1.0)
    with pytest.raises(ConfigError, match="handwheel_angle must not be 0"):
        HandlingParameters(handwheel_angle=0.0)
    with pytest.raises(ConfigError, match="nowhere.tir: cannot read"):
        Handling(HandlingParameters(tyre_file="nowhere.tir"))


def test_a_users_tyre_file_is_read_once_and_travels_with_the_model(tmp_path, model):
    import pickle
    from importlib import resources

    from chassisopt.vehicle.magic_formula import SHIPPED_TYRE

    text = (resources.files("chassisopt.data") / SHIPPED_TYRE).read_text()
    path = tmp_path / "mine.tir"
    path.write_text(text.replace("PKY1                     = -14.95", "PKY1                     = -16.0"))
    mine = Handling(HandlingParameters(tyre_file=str(path)))
    assert mine.tyre["PKY1"] == -16.0 and mine.fingerprint() != model.fingerprint()
    blob = pickle.dumps(mine)
    path.unlink()
    clone = pickle.loads(blob)  # a worker without the file
    assert clone.tyre == mine.tyre and clone.fingerprint() == mine.fingerprint()
    np.testing.assert_allclose(mine.linear_gains(model.space.reference).front_cornering_stiffness,
                               16.0 / 14.95 * model.linear_gains(model.space.reference).front_cornering_stiffness)


def test_check_model_passes():
    short = Handling(HandlingParameters(duration=2.0, time_step=4e-3))  # a cheaper run of the same equations
    assert len(check_model(short, n=2)) == 4


def test_targets_are_the_reference_car(sweep, monkeypatch):
    _, Y = sweep
    cheap = Handling(HandlingParameters(time_step=4e-3))  # the same car at twice the step
    targets = cheap.targets()
    assert list(targets) == list(cheap.index_names)
    np.testing.assert_allclose(list(targets.values()), Y[0], rtol=1e-3)
    monkeypatch.setattr(Handling, "evaluate", lambda *a, **k: pytest.fail("targets are computed once"))
    assert cheap.targets() == targets


# ----------------------------------------------------------------------------- truth

#: the seed's Tab. 4, measured and computed columns (β magnitude deg, roll deg, yaw rate deg/s, D50(a_y) s)
TABLE_4 = {"sideslip": (1.4, 1.4), "roll": (3.2, 3.2), "yaw_rate": (12.0, 13.0), "delay": (0.11, 0.12)}


def test_reference_car_reproduces_table_4(sweep):
    """Seed Tab. 4: β 1.4°, roll 3.2°, yaw rate 12-13 °/s, D50(a_y) 0.11-0.12 s, each within 10 %."""
    _, Y = sweep
    ref = Y[0]
    yaw_rate = math.degrees(ref[column("lateral_acc")] / (100 / 3.6))  # steady state: a_y = V r
    got = {"sideslip": -ref[column("sideslip_angle")], "roll": ref[column("roll_angle")], "yaw_rate": yaw_rate,
           "delay": ref[column("lateral_acc_delay")]}
    for key, (lo, hi) in TABLE_4.items():
        assert 0.9 * lo <= got[key] <= 1.1 * hi, (key, got[key])


def test_compliance_steer_as_a_kc_rig_measures_it(model):
    """``LinearGains.front_compliance_steer`` is each front wheel's steer per newton of lateral force at its own
    contact patch with both wheels loaded alike, as the right-hand side steers the wheels."""
    gains = model.linear_gains(model.space.reference)
    np.testing.assert_allclose(gains.front_compliance_steer, 2 * gains.front_compliance, rtol=0)
    rhs = model.right_hand_side(model.space.reference)
    toe = rhs.front_toe_compliance(np.array([[1000.0, 1000.0]]))[0, 0] + model.parameter_set.steering_compliance * 2000.0
    assert toe / 1000.0 == pytest.approx(gains.front_compliance_steer[0], rel=1e-9)


def test_understeer_at_0_6_g_is_what_table_4_implies(model, sweep):
    """docs/physics.md §3.5(a): with i_s = 17, r = 13 deg/s needs a secant understeer gradient of 6.35 deg/g."""
    _, Y = sweep
    p = model.parameter_set
    ay = Y[0, column("lateral_acc")]
    r = ay / p.speed
    k_eff = math.degrees(p.handwheel_angle / p.steering_ratio - p.wheelbase * r / p.speed) / (ay / p.gravity)
    assert k_eff == pytest.approx(6.35, abs=0.05)


def test_how_the_jturn_depends_on_the_bump_stops(model, sweep):
    """The outer wheels reach the jounce bumpers in the J-turn at the reference (the roll of 3.2° is some
    42 mm of jounce against 35/32 mm of free travel); with the bumpers at 60 mm the car rolls more and
    the J-turn indexes move by the amounts docs/physics.md §3.5 states."""
    X, Y = sweep
    p = model.parameter_set
    free = model.space.reference.copy()
    for axle in ("front", "rear"):
        free[0, model.space.index(f"{axle}_bump_stop_engagement")] = 60.0
    res = model.simulate(np.vstack([model.space.reference, free]))  # one batch: the reference, then free
    jounce = np.abs(res.roll[0]).max() * p.front_track / 2
    assert jounce > p.vehicle().front_bump_stop_engagement
    assert res.status.tolist() == ["ok", "ok"], res.message
    np.testing.assert_allclose(res.Y[0], Y[0], rtol=1e-9)  # the indexes of a batch of two are the sweep's own
    rhs = model.right_hand_side(free)
    assert np.abs(res.roll[1]).max() * p.rear_track / 2 < 60e-3  # not touched any more
    assert res.Y[1, column("roll_angle")] > 1.05 * Y[0, column("roll_angle")]
    assert rhs.d.bump_engagement[0, 0] == pytest.approx(0.06)


# ----------------------------------------------------------------------------- fore-aft compliance of the car

def test_fore_aft_modes_of_the_shared_car():
    """The wheel centres' fore-aft modes of the ride model's linearisation (the car both models share): rear
    15-20 Hz; front 15-20 Hz with the lower arm's rear hydro-bush at the storage stiffness of the mode's own
    frequency (docs/physics.md §2.6). Both agree with hand models built from the hard points: the L-arm
    condensed on its yaw behind the knuckle's lever ratio (front, the hydro-bush's closed-form storage
    stiffness iterated to the hand model's own frequency), the trailing-arm pivot bushing alone (rear, wheels
    out of phase) and the body-mounts-subframe-pivots-wheels chain (rear, in phase)."""
    import scipy.linalg

    from chassisopt.vehicle.components import hydro_bush_dynamic_stiffness
    from chassisopt.vehicle.full_car.assembly import COORDINATES
    from chassisopt.vehicle.full_car.modes import hydro_mode, linearised_modes

    ride = FullCarRide()
    car = ride.car
    X = ride.space.reference
    own, loss = hydro_mode(ride, X)
    assert hydro_mode(ride, X, method="assembled")[0] == pytest.approx(own, rel=1e-4)
    modes = {method: linearised_modes(ride, X, method=method, frequency=own) for method in ("jacobian", "assembled")}
    np.testing.assert_allclose(modes["jacobian"].frequency[0, 3:], modes["assembled"].frequency[0, 3:], rtol=1e-4)
    f, e = modes["assembled"].frequency[0], modes["assembled"].energy[0]

    def fore_aft(wheels: tuple[str, str]) -> np.ndarray:
        share = e[:, [COORDINATES.index(f"{w}_x") for w in wheels]].sum(axis=1)
        return np.sort(f[share > 0.5])

    front, rear = fore_aft(("fl", "fr")), fore_aft(("rl", "rr"))
    assert front.size == 2 and rear.size == 2, (front, rear)
    assert np.all((15.0 <= rear) & (rear <= 20.0)), rear
    assert np.all((15.0 <= front) & (front <= 20.0)), front
    # the hydro-bush damps the front mode: its loss factor there is near its 30 deg peak (tan 30 deg = 0.577)
    assert 0.5 < loss[0] <= 0.578
    # at rest (the rubber rate alone) the front modes are lower, at the high-frequency rate higher
    assert linearised_modes(ride, X).of("front_fore_aft")[0] < own[0] \
        < linearised_modes(ride, X, frequency=1e4).of("front_fore_aft")[0]
    # front: L-arm on its two bushings, yaw free (a massless arm), seen through the knuckle's lever ratio
    wheel_height = car.tyre.unloaded_radius - car.front_static_wheel_load / car.tyre.vertical_stiffness
    lever = (car.strut_top_height - car.ball_joint_height) / (car.strut_top_height - wheel_height)
    y_f = car.lca_front_bushing_inboard - car.ball_joint_inboard
    y_r = car.lca_rear_bushing_inboard - car.ball_joint_inboard
    k_fx, k_fy, k_rx, k_ry = (car.bushing(n)[0] for n in
                              ("lca_front_bushing_x", "lca_front_bushing_y", "lca_rear_bushing_x", "lca_rear_bushing_y"))

    def hand_front(k_ry: float) -> float:
        yaw = k_fx * y_f ** 2 + k_rx * y_r ** 2 + k_fy * car.lca_front_bushing_ahead ** 2 \
            + k_ry * car.lca_rear_bushing_behind ** 2
        arm = k_fx + k_rx - (k_fx * y_f + k_rx * y_r) ** 2 / yaw
        return math.sqrt(lever ** 2 * arm / car.front_unsprung_mass) / (2 * math.pi)

    hand = hand_front(k_ry)
    for _ in range(50):
        hand = hand_front(float(hydro_bush_dynamic_stiffness(
            k_ry, car.lca_rear_bushing_y_hydro_stiffening, car.lca_rear_bushing_y_hydro_peak_frequency, hand).real))
    assert hand == pytest.approx(front[0], rel=0.01)
    # rear, out of phase: the subframe does not move, the pivot bushing alone
    k_p, m_r = car.rear_arm_pivot_x_stiffness, car.rear_unsprung_mass
    assert math.sqrt(k_p / m_r) / (2 * math.pi) == pytest.approx(rear[1], rel=0.02)
    # rear, in phase: body (free) - four subframe mounts - subframe - two pivots - two wheels
    k_m = 2 * (car.subframe_front_mount_x_stiffness + car.subframe_rear_mount_x_stiffness)
    K = np.array([[k_m, -k_m, 0.0], [-k_m, k_m + 2 * k_p, -2 * k_p], [0.0, -2 * k_p, 2 * k_p]])
    M = np.diag([car.body_mass, car.subframe_mass, 2 * m_r])
    chain = np.sqrt(np.maximum(scipy.linalg.eigh(K, M, eigvals_only=True), 0.0)) / (2 * math.pi)
    # within 1.5 %: the front modes, 1 Hz above, couple with it through the body (the chain has no front)
    assert chain[1] == pytest.approx(rear[0], rel=0.015)


def test_linear_range_matches_the_bicycle_model():
    """A 1° handwheel step (0.07 m/s²): steady gains equal the linear bicycle model of the same parameters."""
    small = Handling(HandlingParameters(handwheel_angle=math.radians(1.0)))
    X = np.repeat(small.space.reference, 3, axis=0)
    X[1, small.space.index("front_spring_stiffness")] = 17.0
    X[1, small.space.index("lca_rear_bushing_y_stiffness")] = 1000.0
    X[2, small.space.index("rear_spring_stiffness")] = 28.0
    X[2, small.space.index("subframe_front_mount_x_stiffness")] = 500.0
    res = small.simulate(X)
    assert (res.status == OK).all(), res.message
    gains = small.linear_gains(X)
    delta_h = small.parameter_set.handwheel_angle
    m = res.metrics
    # measured: within 1e-4 (the tyres' curvature and the load transfer at 0.07 m/s²)
    np.testing.assert_allclose(m["yaw_rate"]["steady"] / delta_h, gains.yaw_rate, rtol=5e-4)
    np.testing.assert_allclose(m["lateral_acc"]["steady"] / delta_h, gains.lateral_acc, rtol=5e-4)
    np.testing.assert_allclose(m["sideslip"]["steady"] / delta_h, gains.sideslip, rtol=5e-4)
    np.testing.assert_allclose(m["roll"]["steady"] / m["lateral_acc"]["steady"], gains.roll, rtol=5e-4)
    # the designs differ, and the gains follow them
    assert np.ptp(gains.yaw_rate) / gains.yaw_rate.mean() > 0.02


def test_left_and_right_turns_are_mirror_images(model, sweep):
    X, Y = sweep
    rows = [0, 1 + 2 * model.space.index("rear_damper_rebound_low_speed_ratio")]  # asymmetric damper, mirrored
    right = Handling(HandlingParameters(handwheel_angle=-math.radians(90.0))).evaluate(X[rows], condition="jturn_100")
    assert right.ok.all(), right.message
    signed = [column(n) for n in ("lateral_acc", "sideslip_angle", "roll_angle")]
    np.testing.assert_allclose(right.Y[:, signed], -Y[rows][:, signed], rtol=1e-9)
    others = [j for j in range(len(JTURN_INDEXES)) if j not in signed]
    np.testing.assert_allclose(right.Y[:, others], Y[rows][:, others], rtol=1e-9)


def test_results_converge_when_the_step_is_doubled(model, sweep):
    """RK4 at 4 ms is within 0.1 % of the default 2 ms; the error of 2 ms is then some 16 times smaller."""
    X, Y = sweep
    rows = [0, 1 + 2 * model.space.index("rear_spring_stiffness"), 1 + 2 * model.space.index("front_spring_stiffness")]
    coarse = Handling(HandlingParameters(time_step=4e-3)).evaluate(X[rows], condition="jturn_100")
    change = np.abs(coarse.Y / Y[rows] - 1)
    assert change.max() < 1e-3
    assert change.max() > 0  # a different step does change the result


@pytest.mark.slow
def test_results_converge_when_the_step_is_halved(model, sweep):
    """``python -m pytest -m slow tests/test_handling.py``: 1 ms against the default 2 ms."""
    X, Y = sweep
    rows = [0, 1 + 2 * model.space.index("rear_spring_stiffness")]
    fine = Handling(HandlingParameters(time_step=1e-3)).evaluate(X[rows], condition="jturn_100")
    assert np.abs(fine.Y / Y[rows] - 1).max() < 2e-4


def test_bushing_laws_are_inverted_to_machine_precision():
    """The deflection under a force, deep in the progressive zone too (up to 7 mm for a 0.5 mm linear limit)."""
    from chassisopt.vehicle.components import progressive_spring_force as law
    from chassisopt.vehicle.laws import spring_deflection as _invert_progressive

    rng = np.random.default_rng(0)
    force = rng.uniform(-8000.0, 8000.0, 500)
    k, x_it, expo = rng.uniform(0.5e6, 2e6, 500), rng.uniform(0.5e-3, 3e-3, 500), rng.uniform(2.0, 3.0, 500)
    u = _invert_progressive(force, (k, x_it, expo), 3000.0, 4e-3)
    np.testing.assert_allclose(law(u, k, x_it, expo, 3000.0, x_it + 4e-3), force, rtol=0, atol=1e-8)
    assert np.abs(u).max() > 5e-3
    # two laws in parallel behind a lever (the subframe's yaw)
    u = _invert_progressive(force, (k, x_it, expo), 3000.0, 4e-3, other=(0.7 * k, 1.2 * x_it, expo),
                            other_f_max=2000.0, lever=0.9)
    total = law(u, k, x_it, expo, 3000.0, x_it + 4e-3) + law(u, 0.7 * k, 1.2 * x_it, expo, 2000.0, 1.2 * x_it + 4e-3)
    np.testing.assert_allclose(0.9 * total, force, rtol=0, atol=1e-8)
    # inside the linear zone the linear solution is exact
    small = _invert_progressive(np.array([100.0, -100.0]), (np.array([1e6, 1e6]), 1e-3, 2.5), 3000.0, 4e-3)
    np.testing.assert_array_equal(small, [1e-4, -1e-4])


# ----------------------------------------------------------------------------- ISO 7401 metrics

def test_delays_use_interpolated_crossings():
    """First-order responses sampled at 20 ms: the interpolated D50 is far closer than the nearest sample."""
    tau = np.array([0.05, 0.083, 0.137])
    t = np.arange(0.0, 3.0 + 1e-9, 0.02)
    start = 0.101
    y = np.where(t >= start, 1.0 - np.exp(-(t - start) / tau[:, None]), 0.0) * 2.5
    m = step_response_metrics(t, y, origin=start, start=start - 0.05, steady_window=0.5, settle_window=1.0,
                              settle_tolerance=0.02)
    exact50 = tau * math.log(2.0)
    exact90 = tau * math.log(10.0)
    np.testing.assert_allclose(m["steady"], 2.5, rtol=1e-6)
    assert np.abs(m["delay"] - exact50).max() < 2.5e-3           # linear interpolation: O(dt²)
    np.testing.assert_allclose(m["response_time"], exact90, atol=2.5e-3)
    nearest = t[np.argmin(np.abs(y - 1.25), axis=1)] - start
    assert np.abs(nearest - exact50).max() > 3 * np.abs(m["delay"] - exact50).max()
    assert m["settled"].all() and np.all(m["overshoot"] < 1e-6)


def test_overshoot_of_a_second_order_response_and_the_settling_check():
    zeta, wn = 0.4, 12.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.arange(0.0, 4.0 + 1e-9, 1e-3)
    s = np.clip(t - 0.2, 0.0, None)
    step = 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * s))
    cycle = step + 0.1 * np.sin(2 * np.pi * 3.0 * t) * (t > 1.0)   # a limit cycle of 10 % on top
    m = step_response_metrics(t, np.vstack([step, -step, cycle]), origin=0.2, start=0.2, steady_window=0.5,
                              settle_window=1.0, settle_tolerance=0.02)
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    np.testing.assert_allclose(m["overshoot"][:2], expected, rtol=1e-3)
    np.testing.assert_allclose(m["steady"][:2], [1.0, -1.0], rtol=1e-6)
    np.testing.assert_allclose(m["delay"][0], m["delay"][1], rtol=1e-12)   # a negative-going response alike
    assert m["settled"].tolist() == [True, True, False]
    assert m["variation"][2] > 0.09


def test_a_spinning_car_and_a_limit_cycle_are_failed_rows():
    spinner = Handling(HandlingParameters(rear_roll_steer=1.6, steering_compliance=0.0, front_roll_steer=0.0,
                                          duration=2.5))
    ev = spinner.evaluate(spinner.space.reference, condition="jturn_100")
    assert ev.status[0] == FAILED and np.isnan(ev.Y).all()
    assert re.match(r"handling/jturn_100: spins: sideslip reached 15 deg at t = \d\.\d+ s", ev.message[0])
    cycling = Handling(HandlingParameters(tyre_friction_scale=0.6, duration=2.5))
    ev = cycling.evaluate(cycling.space.reference, condition="jturn_100")
    assert ev.status[0] == FAILED
    assert "does not settle (limit cycle or slow drift)" in ev.message[0]


# ----------------------------------------------------------------------------- sweep

def test_every_handling_variable_moves_a_jturn_index(model, sweep):
    X, Y = sweep
    change = np.abs(Y[2::2] - Y[1::2]) / np.abs(Y[0])
    by_name = dict(zip(model.space.names, change))
    for name in HANDLING:
        # the high-speed damper slope acts only while the roll rate passes the knee (about 10 deg/s at the
        # wheels' 0.13 m/s): some 0.1 % of the roll delay; everything else moves an index by over 1 %
        least = 5e-4 if name.endswith("high_speed_ratio") else 1e-2
        assert by_name[name].max() > least, (name, by_name[name])
    for name in RIDE_ONLY:
        assert by_name[name].max() == 0.0, name
    # roll stiffness: stiffer springs roll less; a larger rear share of it moves load transfer to the
    # rear axle, which then slips more (more sideslip) and understeers less (more lateral acceleration)
    # (measured 10.5 % across the front spring's range: the jounce bumpers, engaged at 35 mm on the
    # outer wheel in this turn, carry part of the roll moment)
    assert by_name["front_spring_stiffness"][column("roll_angle")] > 0.08
    j = model.space.index("rear_spring_stiffness")
    soft, stiff = Y[1 + 2 * j], Y[2 + 2 * j]
    assert stiff[column("roll_angle")] < soft[column("roll_angle")]
    assert stiff[column("sideslip_angle")] < soft[column("sideslip_angle")] < 0
    assert stiff[column("lateral_acc")] > soft[column("lateral_acc")]
    # stiffer lower-arm bushings steer less out of the turn: more lateral acceleration
    j = model.space.index("lca_rear_bushing_y_stiffness")
    assert Y[2 + 2 * j, column("lateral_acc")] > Y[1 + 2 * j, column("lateral_acc")]


def test_sweep_table_in_the_docs_is_current(model, sweep):
    _, Y = sweep
    text = (ROOT / "docs" / "handling_sweep.md").read_text()
    change = 100.0 * (Y[2::2] - Y[1::2]) / np.abs(Y[0])
    for name, row in zip(model.space.names, change):
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| `{name}` |"))
        cells = [c.strip() for c in line.strip("|").split("|")[2:]]
        np.testing.assert_allclose([float(c) for c in cells], row, atol=0.006, err_msg=name)


# ----------------------------------------------------------------------------- study

def test_a_handling_study_aims_at_the_reference_car(tmp_path, model, sweep, monkeypatch):
    """`chassisopt init handling` writes every J-turn index as a target at the reference car's value, and a
    study without [objectives] uses the same targets."""
    from chassisopt import Study
    from chassisopt.templates import study_template

    _, Y = sweep
    reference = dict(zip(model.index_names, Y[0]))
    monkeypatch.setattr(Handling, "targets", lambda self: dict(reference))  # the sweep already ran the reference
    text = study_template("handling")
    for name, value in reference.items():
        line = next(ln for ln in text.splitlines() if ln.startswith(f'"{name}" = {{ target = '))
        assert float(line.split("target = ")[1].split()[0]) == pytest.approx(value, rel=1e-5)
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "study.toml").write_text(text)
    objectives = Study.open(tmp_path / "a").objectives()
    assert [o.sense for o in objectives] == ["target"] * len(JTURN_INDEXES)
    np.testing.assert_allclose([o.target for o in objectives], Y[0], rtol=1e-5)
    start, end = text.index("[objectives]"), text.index("[constraints]")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "study.toml").write_text(text[:start] + text[end:])
    objectives = Study.open(tmp_path / "b").objectives()
    assert [(o.name, o.sense, o.target) for o in objectives] == [(n, "target", v) for n, v in reference.items()]
