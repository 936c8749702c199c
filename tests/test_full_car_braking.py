"""Longitudinal tyre force, braking events and potholes of the full-car ride model.

A wheel in the air carries no tyre force; the friction limit holds under braking; steady
braking matches a hand calculation and holds while the car slows; a braking event reaches
its obstacle at its speed; the braking indexes converge with the step; at the reference car
no pothole is jumped.
"""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.vehicle.full_car import (
    COORDINATES, Braking, FullCarParameters, FullCarRide, braking_equilibrium, longitudinal_tyre_data,
)
from chassisopt.vehicle.full_car.assembly import BUSHING, SUSPENSION, TYRE_X, TYRE_Y, TYRE_Z
from chassisopt.vehicle.full_car.equations import FX, FY, OMEGA, STATE_NAMES, V0
from chassisopt.vehicle.integrate import integrate

FL = 0


@pytest.fixture(scope="module")
def model() -> FullCarRide:
    return FullCarRide()


def _lifted(y0: np.ndarray, lift: float) -> np.ndarray:
    """The state *y0* with the front-left wheel centre raised by *lift* (m) and tyre-force states set."""
    y = y0.copy()
    y[:, COORDINATES.index("fl_z")] += lift
    y[:, FX] = -2000.0
    y[:, FY] = 500.0
    return y


def test_wheel_in_the_air_carries_no_tyre_force(model):
    prob = model.problem(model.space.reference, "pothole_80")
    rhs = prob.rhs
    y = _lifted(prob.y0, 0.05)  # 50 mm up: well clear of its 17 mm static deflection
    dy = rhs(0.0, y)
    assert rhs.normal_tyre_force[FL, 0] == 0.0 and rhs.vertical_tyre_force[FL, 0] == 0.0
    f = rhs.element_force
    assert f[TYRE_Z][FL, 0] == 0.0 and f[TYRE_X][FL, 0] == 0.0 and f[TYRE_Y][FL, 0] == 0.0
    # no torque on the spinning wheel, and the relaxed force decays towards zero (no slip stiffness)
    assert dy[0, OMEGA][FL] == 0.0
    assert dy[0, FX][FL] == pytest.approx(-rhs.V / rhs.sigma_x * y[0, FX][FL], rel=1e-12)
    # the wheels on the road keep their force
    assert np.all(f[TYRE_X][1:, 0] != 0.0) and np.all(rhs.normal_tyre_force[1:, 0] > 0)


def test_wheel_in_the_air_during_an_event():
    """The 0.5 m pothole at 120 km/h throws the wheels off the road: no tyre force while they fly."""
    m = FullCarRide(FullCarParameters(pothole_length_120=0.5))
    prob = m.problem(m.space.reference, "pothole_120")
    rhs = prob.rhs
    normal, vertical, fore_aft, lateral = [], [], [], []

    def outputs(t, y, dy):
        normal.append(rhs.normal_tyre_force[:, 0].copy())
        vertical.append(rhs.vertical_tyre_force[:, 0].copy())
        fore_aft.append(rhs.element_force[TYRE_X][:, 0].copy())
        lateral.append(rhs.element_force[TYRE_Y][:, 0].copy())

    res = integrate(rhs, prob.y0, dt=m.parameter_set.time_step, n_steps=prob.n_steps // 2, outputs=outputs,
                    record_every=1, state_bound=prob.state_bound, check_every=10, state_names=STATE_NAMES)
    assert not any(res.messages())
    normal, vertical, fore_aft, lateral = map(np.array, (normal, vertical, fore_aft, lateral))
    off = normal <= 0.0
    assert off[:, FL].sum() >= 10  # at least 5 ms off the road (0.5 ms steps)
    assert np.all(vertical[off] == 0.0) and np.all(fore_aft[off] == 0.0) and np.all(lateral[off] == 0.0)
    assert np.abs(fore_aft[~off[:, FL], FL]).max() > 100.0  # and back on the road it has one again


def test_friction_limit_under_braking(model):
    prob = model.problem(model.space.reference, "braking_pothole_40")
    rhs = prob.rhs
    tyre = longitudinal_tyre_data()
    y = prob.y0.copy()
    y[:, FX] = -1e5  # a relaxed force far beyond the limit, and a nearly locked wheel
    y[:, OMEGA] = -0.95 * rhs.V / rhs.r_e0[:, 0]
    dy = rhs(0.0, y)
    f_n = rhs.normal_tyre_force[:, 0]
    limit = tyre.longitudinal_friction(f_n) * f_n
    # the force on the wheel is the friction limit mu_x(F_n) F_n, and the state relaxes towards it
    assert np.allclose(-rhs.element_force[TYRE_X][:, 0], -limit, rtol=1e-12)
    target = y[0, FX] + dy[0, FX] * rhs.sigma_x / rhs.V
    assert np.allclose(target, -limit, rtol=1e-6)
    # at 95 % slip the anti-lock limit has released the brakes: only the tyre decelerates the wheel
    assert np.allclose(dy[0, OMEGA], rhs.r_l[:, 0] * limit / model.car.wheel_spin_inertia + rhs.spin_deceleration[:, 0])
    # the mu of the shipped set: 1.21 at its nominal load
    assert float(tyre.longitudinal_friction(tyre.nominal_load)) == pytest.approx(1.21)
    # steady braking beyond what the front tyres carry has no equilibrium
    heavy = FullCarRide(FullCarParameters(braking_deceleration=1.4 * model.car.gravity, obstacle_duration=0.6))
    assert not heavy.problem(heavy.space.reference, "braking_pothole_40").ok[0]


def test_static_braking_equilibrium_matches_hand_calculation(model):
    car, asm = model.car, model.assembly
    prob = model.problem(model.space.reference, "braking_cleat_50")
    rhs = prob.rhs
    assert prob.ok[0]
    dy = rhs(0.0, prob.y0)
    assert np.abs(dy[0, V0:V0 + len(COORDINATES)]).max() < 1e-6  # at rest in the decelerating frame
    assert np.abs(dy[0, FX]).max() < 1e-6 and np.abs(dy[0, OMEGA]).max() < 1e-6
    a, g, L = model.parameter_set.braking_deceleration, car.gravity, car.wheelbase
    iw, r_e0 = car.wheel_spin_inertia, rhs.r_e0[:, 0]
    # load transfer: moment balance about the rear contact, d'Alembert force m a at the CG height
    # and the wheels' spin deceleration I_w a / r_e0 each
    transfer = (car.total_mass * a * car.cg_height + np.sum(iw * a / r_e0)) / L / 2
    dfz = rhs.vertical_tyre_force[:, 0] - asm.static_wheel_load
    assert dfz[:2] == pytest.approx([transfer] * 2, rel=0.02)
    assert dfz[2:] == pytest.approx([-transfer] * 2, rel=0.02)
    # brake torque split as the car's
    torque = rhs.brake_torque[:, 0]
    assert (torque[0] + torque[1]) / torque.sum() == pytest.approx(car.front_brake_torque_share)
    # pitch from the deflections: front tyre and spring take the transfer; the rear trailing arm
    # (pivot z_P above the ground, l ahead of the wheel centre) takes the rear brake force too
    fx_rear = rhs.steady_slip_force[2, 0]
    z_pivot, arm = car.rear_arm_pivot_height, car.rear_arm_length
    h_wheel = asm.wheel_centres[2, 2]
    rear_spring = -transfer + (-z_pivot * fx_rear + (h_wheel - z_pivot) * car.rear_unsprung_mass * a
                               + iw * a / r_e0[2]) / arm
    c_z = car.tyre.vertical_stiffness
    front_drop = transfer / c_z + transfer / car.front_spring_stiffness
    rear_drop = -transfer / c_z + rear_spring / car.rear_spring_stiffness
    pitch = (front_drop - rear_drop) / L
    assert prob.y0[0, COORDINATES.index("body_pitch")] == pytest.approx(pitch, rel=0.02)
    spring = rhs.element_force[SUSPENSION][:, 0] - asm.preload
    assert spring[2] == pytest.approx(rear_spring, rel=0.02, abs=5.0)


def test_subframe_mounts_carry_the_rear_brake_force_in_steady_braking(model):
    """The rear axle's brake force, less the d'Alembert forces of the rear wheels and the subframe,
    passes the trailing-arm pivots into the subframe and is shared by its four x mounts."""
    car = model.car
    prob = model.problem(model.space.reference, "braking_cleat_50")
    rhs = prob.rhs
    rhs(0.0, prob.y0)
    a = model.parameter_set.braking_deceleration
    brake_rear = -rhs.steady_slip_force[2:, 0].sum()  # N, both rear tyres, > 0
    mounts = rhs.element_force[BUSHING][[4, 6, 12, 14], 0]  # subframe front / rear x mount, left then right
    share = (brake_rear - (2 * car.rear_unsprung_mass + car.subframe_mass) * a) / 4
    assert brake_rear > 1000.0
    assert np.abs(mounts) == pytest.approx([share] * 4, rel=1e-6)
    # the index is the largest resultant (x, z) force of a mount over the event: at least the preload
    ev = model.evaluate(model.space.reference, condition="braking_cleat_50")
    preload = np.hypot(mounts, rhs.element_force[BUSHING][[5, 7, 13, 15], 0]).max()
    j = model.condition("braking_cleat_50").index_names.index("braking_cleat_50.subframe_mount_force_peak")
    assert ev.status[0] == "ok" and ev.Y[0, j] >= preload


@pytest.mark.parametrize("condition", ["braking_pothole_40",
                                       pytest.param("braking_cleat_50", marks=pytest.mark.slow)])
def test_seat_longitudinal_pp_converges_with_the_step(condition):
    coarse = FullCarRide().evaluate(FullCarRide().space.reference, condition=condition)
    default = FullCarParameters()
    fine_model = FullCarRide(FullCarParameters(time_step=default.time_step / 2,
                                               braking_time_step=default.braking_time_step / 2))
    fine = fine_model.evaluate(fine_model.space.reference, condition=condition)
    assert coarse.status[0] == "ok" and fine.status[0] == "ok"
    j = fine_model.condition(condition).index_names.index(f"{condition}.seat_long_acc_pp")
    assert coarse.Y[0, j] == pytest.approx(fine.Y[0, j], rel=0.02)


@pytest.mark.parametrize("condition", ["pothole_80", "pothole_120"])
def test_no_pothole_is_jumped_at_the_reference_car(model, condition):
    """With the per-speed lengths the wheels drop into the pothole and are off the road at most 45 ms."""
    ev, rec = model.simulate(model.space.reference, condition)
    assert ev.status[0] == "ok"
    assert rec.longest_airborne.max() <= 0.045
    speed = model.condition(condition).parameters["speed_kmh"] / 3.6
    # the wheel drops far enough to be off the road for most of the time the pothole takes to cross
    assert rec.longest_airborne[0, :2].max() > 0.5 * model.pothole_length(speed * 3.6) / speed


def test_braking_rejects_bad_parameters():
    with pytest.raises(Exception, match="slip_release"):
        Braking(3.9, slip_limit=0.2, slip_release=0.1)
    with pytest.raises(Exception, match="deceleration"):
        Braking(0.0)
    with pytest.raises(Exception, match="brake_slip_release"):
        FullCarParameters(brake_slip_limit=0.2, brake_slip_release=0.15)


def test_braking_equilibrium_needs_braking(model):
    prob = model.problem(model.space.reference, "cleat_30")
    with pytest.raises(Exception, match="no braking"):
        braking_equilibrium(prob.rhs)


def test_braking_event_reaches_its_obstacle_at_its_speed_and_slows(model):
    """The road of a braking event passes at V(t) = V0 - a t with V(lead_time) the event's speed: the front
    cams touch the pothole at lead_time, the rear ones when the car has travelled one wheelbase more."""
    p = model.parameter_set
    a, lead = p.braking_deceleration, p.obstacle_lead_time
    road = model.road("braking_pothole_40")
    assert road.deceleration == a
    assert road.speed_at(lead) == pytest.approx(40 / 3.6)
    twin = model.road("pothole_40")
    assert twin.deceleration == 0.0 and twin.speed_at(1.0) == pytest.approx(40 / 3.6)

    def first_drop(table, wheel: int) -> float:
        return float(np.argmax(np.abs(table.values[:, wheel]) > 1e-9) * table.h)

    # each wheel drops into the pothole where it does at constant speed: s(t) - s(lead) = V (t_twin - lead)
    # along s(t) = V0 t - a t^2 / 2, so the rear wheels, a wheelbase behind, arrive later than the twin's
    v0, speed = road.speed, twin.speed

    def travelled(t: float) -> float:
        return v0 * t - a * t * t / 2

    for wheel in (0, 2):
        s_drop = travelled(lead) + speed * (first_drop(twin, wheel) - lead)
        t_drop = (v0 - np.sqrt(v0 ** 2 - 2 * a * s_drop)) / a
        assert first_drop(road, wheel) == pytest.approx(t_drop, abs=2 * road.h)
    assert first_drop(road, 2) > first_drop(twin, 2) + 0.005


def test_steady_braking_keeps_its_slip_as_the_car_slows(model):
    """On a flat road the car stays in steady braking while it slows: the tyre force holds and the wheel's
    spin deviation follows the falling speed, ω = (κ V(t) + rolling) / r_e0 at a constant slip κ
    (the rolling-radius term ∝ V too)."""
    from chassisopt.vehicle.full_car import FullCarRHS, RoadTable

    prob = model.problem(model.space.reference, "braking_cleat_50")
    road = prob.road
    flat = np.tile(np.r_[np.zeros(8), np.ones(4), np.zeros(4)], (road.values.shape[0], 1))
    flat_road = RoadTable(h=road.h, values=flat, duration=road.duration, speed=road.speed,
                          deceleration=road.deceleration)
    rhs = FullCarRHS(model.car, model.assembly, prob.designs, flat_road, prob.rhs.braking)
    y0, ok = braking_equilibrium(rhs)
    assert ok[0]
    t_end = 1.5
    res = integrate(rhs, y0, dt=model.parameter_set.braking_time_step,
                    n_steps=int(round(t_end / model.parameter_set.braking_time_step)), record_every=10 ** 9,
                    state_bound=prob.state_bound, check_every=10, state_names=STATE_NAMES)
    assert not any(res.messages())
    y = res.y
    np.testing.assert_allclose(y[0, FX], rhs.steady_slip_force[:, 0], rtol=5e-3)
    # slip and rolling-radius terms both scale with V: the deviation falls in proportion to the speed
    # (here by 40 %), within the lag of the wheel's slip dynamics (some 60 ms behind the ramp)
    change = y[0, OMEGA] - y0[0, OMEGA]
    expected = y0[0, OMEGA] * (road.speed_at(t_end) / road.speed - 1.0)
    assert np.all(np.abs(expected) > 0.3 * np.abs(y0[0, OMEGA]))
    np.testing.assert_allclose(change, expected, rtol=0.05)


def test_braking_that_would_stop_the_car_is_refused():
    with pytest.raises(Exception, match="braking_deceleration.*obstacle_duration"):
        FullCarRide(FullCarParameters(braking_deceleration=6.0))
