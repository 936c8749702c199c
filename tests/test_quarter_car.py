"""Tests of the quarter-car model (chassisopt.vehicle.quarter_car)."""

from __future__ import annotations

import dataclasses
import json
import pickle

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.simulate.base import FAILED, OK, Model
from chassisopt.vehicle.integrate import integrate
from chassisopt.vehicle.quarter_car import QuarterCar, QuarterCarParameters
from chassisopt.vehicle.tyre import TyreVertical

# Short events keep the file fast; the physics is the default model's.
SHORT = QuarterCarParameters(obstacle_duration=0.3, rough_road_duration=1.2, rough_road_discard=0.4)


@pytest.fixture(scope="module")
def model() -> QuarterCar:
    return QuarterCar(SHORT)


def designs(model: QuarterCar, **columns: list[float]) -> np.ndarray:
    """Rows of the reference design with the given columns changed."""
    n = max(len(v) for v in columns.values())
    X = np.repeat(model.space.reference, n, axis=0)
    for name, values in columns.items():
        X[:, model.space.index(name)] = values
    return X


def test_contract(model):
    assert isinstance(model, Model)
    assert model.name == "quarter_car"
    assert model.space.names == (
        "spring_stiffness", "bump_stop_engagement", "bump_stop_exponent",
        "damper_bump_low_speed_ratio", "damper_rebound_low_speed_ratio", "damper_high_speed_ratio",
    )
    assert model.space["spring_stiffness"].unit == "N/mm" and model.space["spring_stiffness"].scale == 1000.0
    assert model.space["bump_stop_engagement"].scale == 1e-3
    assert [c.name for c in model.conditions] == [
        "cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120", "rough_60"]
    assert model.condition("cleat_30").index_names == (
        "cleat_30.body_acc_pp", "cleat_30.tyre_force_rms", "cleat_30.travel_max")
    assert model.condition("rough_60").index_names[0] == "rough_60.body_acc_weighted_rms"
    assert all(i.sense == "min" for _, i in model.indexes)


def test_every_parameter_has_unit_and_source():
    for f in dataclasses.fields(QuarterCarParameters):
        assert f.metadata.get("unit"), f.name
        assert set(f.metadata.get("source", "").split("/")) <= {"S", "C", "E", "M"}, f.name


def test_parameters_are_json_and_feed_the_fingerprint(model):
    text = json.dumps(model.parameters(), sort_keys=True)
    assert '"sprung_mass": 354.0' in text and '"vertical_stiffness": 230000.0' in text
    assert model.fingerprint() == QuarterCar(SHORT).fingerprint()
    assert model.fingerprint() != QuarterCar(SHORT.evolve(road_seed=1)).fingerprint()


def test_bad_parameters_are_reported():
    with pytest.raises(ConfigError, match="sprung_mass must be > 0"):
        QuarterCarParameters(sprung_mass=0.0)
    with pytest.raises(ConfigError, match="sample_rate must be >= 1000 Hz"):
        QuarterCarParameters(sample_rate=500.0)


# ----------------------------------------------------------------------------- linear analysis

def test_linearised_frequencies_match_physics():
    # docs/physics.md §2.7: m_s 354, m_u 40, k_s 24.13 kN/m, k_t 230 kN/m; c = 1800 N·s/m, no tyre damping
    m = QuarterCar(QuarterCarParameters(tyre=TyreVertical(vertical_damping=0.0)))
    ratio = 1800.0 / ((1200.0 + 3000.0) / 2)  # the damper's slope at rest is (c_bl + c_rl)/2
    X = designs(m, damper_bump_low_speed_ratio=[1.0, ratio], damper_rebound_low_speed_ratio=[1.0, ratio])
    modes = m.linearised_modes(X)
    np.testing.assert_allclose(modes.undamped_frequency[1], [1.249, 12.69], rtol=1e-3)
    np.testing.assert_allclose(modes.damped_frequency[1], [1.223, 11.95], rtol=1e-3)
    np.testing.assert_allclose(modes.damping_ratio[1], [0.27, 0.29], atol=0.005)
    # more damping lowers the damped frequencies and raises the damping ratios
    assert np.all(modes.damping_ratio[0] > modes.damping_ratio[1])
    assert np.all(modes.damped_frequency[0] < modes.damped_frequency[1])


def test_linearised_stiffness_includes_an_engaged_bump_stop():
    # a lighter preload makes a soft spring settle onto a short bump stop
    p = QuarterCarParameters(spring_preload=354 * 9.81 - 700.0)
    m = QuarterCar(p)
    X = designs(m, spring_stiffness=[10.0, 10.0], bump_stop_engagement=[90.0, 30.0])
    modes = m.linearised_modes(X)
    assert modes.undamped_frequency[1, 0] > 1.2 * modes.undamped_frequency[0, 0]


# ----------------------------------------------------------------------------- static equilibrium

def test_static_equilibrium_on_an_engaged_bump_stop():
    p = QuarterCarParameters(spring_preload=354 * 9.81 - 700.0, cleat_height=0.0, obstacle_duration=0.2)
    m = QuarterCar(p)
    X = designs(m, spring_stiffness=[10.0, 10.0, 45.0], bump_stop_engagement=[90.0, 30.0, 30.0])
    prob = m.problem(X, "cleat_30")
    x_s = prob.static_travel
    np.testing.assert_allclose(x_s[0], 700.0 / 10e3, rtol=1e-9)  # linear: 70 mm, below 90 mm
    assert 0.030 < x_s[1] < 0.070  # engaged: the stop carries part of the load
    dy = prob.rhs(0.0, prob.y0)
    assert np.abs(dy).max() < 1e-8
    # a flat road (cleat of height 0): the car stays still
    ev = m.evaluate(X, condition="cleat_30")
    assert ev.ok.all()
    assert np.abs(ev.Y).max() < 1e-8


def test_reference_starts_at_rest_at_design_position(model):
    X = designs(model, spring_stiffness=[10.0, 24.13, 45.0], bump_stop_engagement=[30.0, 60.0, 90.0])
    prob = model.problem(X, "pothole_40")
    np.testing.assert_array_equal(prob.static_travel, 0.0)
    assert np.abs(prob.rhs(0.0, prob.y0)).max() < 1e-9


# ----------------------------------------------------------------------------- numerics

def test_results_converge_when_the_step_is_halved():
    base = QuarterCarParameters(obstacle_duration=0.3)
    X = np.array([[24.13, 60.0, 3.0, 1.0, 1.0, 1.0], [12.0, 30.0, 4.0, 0.5, 0.6, 0.5]])
    coarse = QuarterCar(base)
    fine = QuarterCar(base.evolve(time_step=base.time_step / 2, sample_rate=1000.0))
    for cond in ("cleat_50", "pothole_80"):
        a = coarse.evaluate(X, condition=cond).Y
        b = fine.evaluate(X, condition=cond).Y
        change = np.abs(a / b - 1.0)
        assert change[:, :2].max() < 0.01, (cond, change)  # p-p acceleration and RMS tyre force


def test_diverging_row_is_failed_and_the_others_untouched():
    # at twice the default step and twice the default pre-sliding stiffness the Dahl
    # friction state goes unstable on fast designs in the pothole (a real blow-up)
    p = QuarterCarParameters(time_step=1e-3, damper_presliding_stiffness=100e3, obstacle_duration=0.25)
    m = QuarterCar(p)
    X = np.array([[34.2, 50.39, 2.5, 1.44, 1.13, 1.89],
                  [37.79, 75.58, 3.54, 1.09, 0.69, 1.55],
                  [25.23, 89.49, 2.23, 1.74, 1.57, 1.14]])
    ev = m.evaluate(X, condition="pothole_40")
    assert ev.status.tolist() == [OK, FAILED, OK]
    assert ev.message[1].startswith("quarter_car/pothole_40: diverged at t = 0.1")
    assert "state bound exceeded: friction_force" in ev.message[1]
    assert np.isnan(ev.Y[1]).all() and np.isfinite(ev.Y[[0, 2]]).all()
    alone = m.evaluate(X[[0, 2]], condition="pothole_40")
    np.testing.assert_array_equal(ev.Y[[0, 2]], alone.Y)


def test_deterministic_batch_independent_and_picklable(model):
    X = np.array([[24.13, 60.0, 3.0, 1.0, 1.0, 1.0], [15.0, 35.0, 2.0, 1.7, 0.8, 1.2],
                  [40.0, 85.0, 3.8, 0.6, 1.9, 0.7]])
    clone = pickle.loads(pickle.dumps(model))
    a = model.evaluate(X, condition="rough_60").Y
    # the same design alone, in a copy sent through pickle: bit for bit the same
    np.testing.assert_array_equal(a[1:2], clone.evaluate(X[1:2], condition="rough_60").Y)


def test_per_design_rhs_wraps_the_batched_one(model):
    X = np.array([[24.13, 60.0, 3.0, 1.0, 1.0, 1.0], [15.0, 35.0, 2.0, 1.7, 0.8, 1.2]])
    prob = model.problem(X, "cleat_50")
    rng = np.random.default_rng(0)
    y = rng.normal(scale=[0.01, 0.3, 0.01, 0.5, 30.0], size=(2, 5))
    t = 0.07
    batched = prob.rhs(t, y)
    for i in range(2):
        np.testing.assert_array_equal(prob.design_rhs(i)(t, y[i]), batched[i])
    # a non-finite row (a design blowing up inside a step) leaves the other row alone
    y_bad = y.copy()
    y_bad[1, 2] = np.nan
    with np.errstate(invalid="ignore"):
        dy = prob.rhs(t, y_bad)
    np.testing.assert_array_equal(dy[0], batched[0])


# ----------------------------------------------------------------------------- physics sanity

def test_stiffer_spring_raises_body_acceleration_and_lowers_travel(model):
    X = designs(model, spring_stiffness=[12.0, 24.13, 40.0])
    for cond in ("cleat_30", "pothole_40"):
        Y = model.evaluate(X, condition=cond).Y
        assert np.all(np.diff(Y[:, 0]) > 0), (cond, Y)  # body_acc_pp
        assert np.all(np.diff(Y[:, 2]) < 0), (cond, Y)  # travel_max
    Y = model.evaluate(X, condition="rough_60").Y
    assert np.all(np.diff(Y[:, 0]) > 0)  # weighted RMS grows with the ride frequency


def test_more_damping_lowers_tyre_force_on_the_cleat_and_travel_on_the_pothole(model):
    X = designs(model, damper_rebound_low_speed_ratio=[0.5, 1.0, 2.0], damper_high_speed_ratio=[0.5, 1.0, 2.0])
    Y = model.evaluate(X, condition="cleat_50").Y
    assert np.all(np.diff(Y[:, 1]) < 0)
    Y = model.evaluate(X, condition="pothole_80").Y
    assert np.all(np.diff(Y[:, 2]) < 0)


def test_softer_tyre_lowers_tyre_force_on_the_cleat():
    X = QuarterCar(SHORT).space.reference
    soft = QuarterCar(SHORT.evolve(tyre=TyreVertical(vertical_stiffness=190e3)))
    hard = QuarterCar(SHORT.evolve(tyre=TyreVertical(vertical_stiffness=270e3)))
    assert soft.evaluate(X, condition="cleat_30").Y[0, 1] < hard.evaluate(X, condition="cleat_30").Y[0, 1]


def test_bump_stop_acts_only_when_reached(model):
    X = designs(model, bump_stop_engagement=[30.0, 60.0, 90.0], spring_stiffness=[10.0] * 3,
                damper_high_speed_ratio=[0.5] * 3)
    prob = model.problem(X, "pothole_40")
    res = integrate(prob.rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, outputs=prob.signals)
    travel = res.outputs["travel"].max(axis=1)
    assert travel[2] < 0.090  # the 90 mm stop is never reached ...
    assert travel[0] > 0.030  # ... the 30 mm one is
    Y = model.evaluate(X, condition="pothole_40").Y
    assert Y[0, 2] < Y[2, 2]  # the engaged stop limits the travel


def test_cleat_input_has_the_enveloped_shape(model):
    road = model._road(model.condition("cleat_30"))
    w = np.array(road.height)
    # docs/physics.md §1.6 regression: max effective height 25 mm over the 100 x 25 mm cleat
    assert abs(w.max() - 0.025) < 1e-4
    assert w[0] == 0.0 and w[-1] == 0.0


def test_rhs_calls_the_unchecked_kernels_and_never_raises(model, monkeypatch):
    from chassisopt.vehicle import components, tyre

    X = np.array([[24.13, 60.0, 3.0, 1.0, 1.0, 1.0], [15.0, 35.0, 2.0, 1.7, 0.8, 1.2],
                  [40.0, 85.0, 3.8, 0.6, 1.9, 0.7]])
    prob = model.problem(X, "pothole_40")
    rng = np.random.default_rng(1)
    y = rng.normal(scale=[0.05, 0.5, 0.05, 1.0, 60.0], size=(3, 5))
    batched = prob.rhs(0.1, y)

    def refuse(*args, **kwargs):
        raise AssertionError("the right-hand side validated an argument")

    # Validation belongs to the public laws; the right-hand side computes only.
    monkeypatch.setattr(components, "_as_float", refuse)
    monkeypatch.setattr(tyre, "_positive", refuse)
    # A row blowing up (inf, huge, NaN) gives a non-finite row and leaves the others bit for bit.
    for bad in (np.inf, -1e300, np.nan):
        y_bad = y.copy()
        y_bad[1] = [bad, 1.0, -bad, bad, bad]
        with np.errstate(all="ignore"):
            dy = prob.rhs(0.1, y_bad)
        np.testing.assert_array_equal(dy[[0, 2]], batched[[0, 2]])
        assert not np.isfinite(dy[1]).all()


def test_engaged_stops_match_the_public_spring_law(model):
    # The right-hand side evaluates the stops on the engaged rows only; the force is the full law's.
    from chassisopt.vehicle.components import progressive_spring_force

    X = designs(model, bump_stop_engagement=[30.0, 60.0, 90.0, 45.0], bump_stop_exponent=[1.5, 3.0, 4.0, 2.0])
    prob = model.problem(X, "cleat_30")
    p = model.parameter_set
    d = prob.designs
    for x in (np.array([0.040, 0.070, 0.120, 0.0]), np.array([-0.090, -0.12, 0.0, -0.05])):
        expected = (d.stiffness * x
                    + progressive_spring_force(np.maximum(x, 0.0), 0.0, d.bump_engagement, d.bump_exponent,
                                               p.bump_stop_max_force, d.bump_engagement + p.bump_stop_range)
                    + progressive_spring_force(np.minimum(x, 0.0), 0.0, p.rebound_stop_engagement,
                                               p.rebound_stop_exponent, p.rebound_stop_max_force,
                                               p.rebound_stop_engagement + p.rebound_stop_range))
        np.testing.assert_array_equal(prob.rhs.elastic_force(x), expected)


def test_cost_and_batch_size_for_the_scheduler(model):
    # cost = time steps per design: heaviest first
    assert model.cost("cleat_30") == model.cost("pothole_120") == round(0.3 / 5e-4)
    assert model.cost("rough_60") == round(1.2 / 5e-4)
    default = QuarterCar()
    assert default.cost("rough_60") == 60000.0 and default.cost("cleat_50") == 3000.0
    assert max(default.conditions, key=lambda c: default.cost(c.name)).name == "rough_60"
    with pytest.raises(ConfigError, match="no running condition 'rough_80'"):
        model.cost("rough_80")
    assert QuarterCar.preferred_batch_size == model.preferred_batch_size >= 64


def test_road_table_ships_without_its_derived_segments(model):
    road = model._road(model.condition("cleat_30"))
    assert len(road.segments) == len(road.height) - 1
    assert "segments" not in road.__getstate__()
    clone = pickle.loads(pickle.dumps(road))
    assert clone == road and clone.segments == road.segments
    # the lookup interpolates the table linearly, as np.interp does
    rhs = model.problem(model.space.reference, "cleat_30").rhs
    t = np.array([0.0, 0.05321, 0.1, 0.2127, 0.29])
    grid = np.arange(len(road.height)) * road.h
    for ti in t:
        w, w_dot, cos_beta = rhs.road_at(float(ti))
        np.testing.assert_allclose([w, w_dot, cos_beta],
                                   [np.interp(ti, grid, road.height), np.interp(ti, grid, road.rate),
                                    np.interp(ti, grid, road.cos_beta)], rtol=1e-12, atol=1e-15)


def test_condition_descriptions_and_parameters() -> None:
    model = QuarterCar()
    cleat = model.condition("cleat_50")
    assert cleat.description == "100 x 25 mm cleat at 50 km/h"
    assert cleat.parameters == {"kind": "cleat", "speed_kmh": 50.0, "length": 0.1, "height": 0.025, "duration": 1.5}
    pothole = model.condition("pothole_120")
    assert pothole.description == "0.5 m x 60 mm pothole at 120 km/h"
    assert list(pothole.parameters) == ["kind", "speed_kmh", "length", "depth", "duration"]
    rough = model.condition("rough_60")
    assert rough.description == "ISO 8608 class C road at 60 km/h (seed 0)"
    assert rough.parameters == {"kind": "rough", "speed_kmh": 60.0, "road_class": "C", "road_seed": 0,
                                "duration": 30.0, "discard": 3.0}
