"""The body-suspension study: ``full_car`` = the ride model and the J-turn on one car."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from chassisopt import check_model
from chassisopt.errors import ConfigError
from chassisopt.registry import build_builtin
from chassisopt.simulate.base import Restricted
from chassisopt.study import Study
from chassisopt.templates import study_template
from chassisopt.vehicle.body_suspension import BodySuspensionParameters, FullCar
from chassisopt.vehicle.full_car import CONDITIONS, FullCarParameters, FullCarRide, variables
from chassisopt.vehicle.handling import JTURN_INDEXES, Handling, HandlingParameters
from chassisopt.vehicle.reference_car import ReferenceCar

#: short ride events and a J-turn at twice the step: the same equations at a fraction of the cost
SHORT_RIDE = FullCarParameters(obstacle_duration=0.3, rough_road_duration=3.2, rough_road_discard=3.0)
SHORT_JTURN = HandlingParameters(time_step=4e-3)


@pytest.fixture(scope="module")
def short() -> FullCar:
    return FullCar(BodySuspensionParameters(ride=SHORT_RIDE, handling=SHORT_JTURN))


def test_twelve_conditions_forty_nine_indexes():
    model = build_builtin("full_car")
    assert isinstance(model, FullCar) and model.name == "full_car"
    assert [c.name for c in model.conditions] == [c[0] for c in CONDITIONS] + ["jturn_100"]
    # 32 ride indexes of the seed's events, 9 of the two braking events, 8 of the J-turn
    assert len(model.index_names) == 32 + 9 + len(JTURN_INDEXES) == 49
    senses = {full: i.sense for full, i in model.indexes}
    assert [f for f, s in senses.items() if s == "target"] == [f"jturn_100.{i.name}" for i in JTURN_INDEXES]
    assert model.owner("jturn_100") is model.handling and model.owner("rough_60") is model.ride
    # one design space, the ride model's, references from the reference car
    assert list(model.space.names) == [v.name for v in variables(ReferenceCar())]
    assert model.space["front_bump_stop_engagement"].reference == ReferenceCar().front_bump_stop_engagement * 1e3


def test_handling_takes_the_reference_car():
    car = ReferenceCar()
    p = HandlingParameters()
    assert p.vehicle() == car
    assert (p.total_mass, p.wheelbase, p.front_track, p.sprung_yaw_inertia) == \
        (car.total_mass, car.wheelbase, car.front_track, car.body_yaw_inertia)
    assert p.lca_front_bushing_y_max_force == car.lca_front_bushing_y_max_force
    assert p.bushing_progressive_range == car.bushing_progressive_range
    assert p.subframe_mount_half_spacing == car.subframe_mount_lateral
    heavier = car.evolve(total_mass=1400.0, front_track=1.52)
    model = Handling(HandlingParameters(car=heavier))
    assert model.parameter_set.total_mass == 1400.0 and model.parameter_set.front_track == 1.52
    # a vehicle the J-turn sees differently is another model
    assert model.fingerprint() != Handling().fingerprint()


def test_passes_check_model(short):
    # one ride event and the J-turn: every ride event shares one right-hand side (tests/test_full_car.py)
    some = Restricted(short, short.space, conditions=["cleat_30", "jturn_100"])
    assert "deterministic and batch-independent" in check_model(some, n=2)
    pickle.loads(pickle.dumps(short))


def test_same_values_as_each_model_alone(short):
    space = short.space
    rng = np.random.default_rng(7)
    X = space.lower + rng.random((2, len(space))) * (space.upper - space.lower)
    X = np.vstack([space.reference, X])
    ride = FullCarRide(SHORT_RIDE)
    jturn = Handling(SHORT_JTURN)
    for condition, alone in (("one_sided_pothole_40", ride), ("jturn_100", jturn)):
        ev = short.evaluate(X, condition=condition)
        ref = alone.evaluate(X, condition=condition)
        assert ev.ok.all(), ev.message
        np.testing.assert_array_equal(ev.Y, ref.Y)


def test_template_writes_a_sound_study(tmp_path, monkeypatch):
    # the J-turn targets are the reference car's own indexes (computed here on the short J-turn)
    model = FullCar(BodySuspensionParameters(handling=SHORT_JTURN))
    reference = model.handling.evaluate(model.space.reference, condition="jturn_100")
    assert reference.ok.all()
    expected = dict(zip(model.handling.index_names, reference.Y[0]))
    assert model.targets() == pytest.approx(expected)
    monkeypatch.setattr(FullCar, "targets", lambda self: dict(expected))
    text = study_template("full_car")
    assert 'model = "full_car"' in text and text.count("[variables.") == 36
    assert "n = 1024" in text
    (tmp_path / "study.toml").write_text(text)
    objectives = Study.open(tmp_path).objectives()
    by_name = {o.name: o for o in objectives}
    assert len(objectives) == 49
    for name, value in expected.items():
        assert by_name[name].sense == "target" and by_name[name].target == pytest.approx(value, rel=1e-5)
    assert all(o.sense == "min" for o in objectives if not o.name.startswith("jturn_100."))


def test_parameters_route_to_their_model():
    p = BodySuspensionParameters.from_overrides({"steering_rise_time": 0.3, "road_class": "B",
                                                 "handling_time_step": 4e-3})
    assert p.handling.steering_rise_time == 0.3 and p.handling.time_step == 4e-3
    assert p.ride.road_class == "B" and p.ride.time_step == FullCarParameters().time_step
    with pytest.raises(ConfigError, match="time_step: both the ride and the handling model"):
        BodySuspensionParameters.from_overrides({"time_step": 1e-3})
    with pytest.raises(ConfigError, match="steering_rise_tme: not a parameter of full_car.*steering_rise_time"):
        BodySuspensionParameters.from_overrides({"steering_rise_tme": 0.3})
    with pytest.raises(ConfigError, match="different cars.*total_mass"):
        BodySuspensionParameters(handling=HandlingParameters(car=ReferenceCar().evolve(total_mass=1400.0)))


def test_car_file_sets_both_models(tmp_path):
    car = ReferenceCar().evolve(total_mass=1380.0)
    path = tmp_path / "car.toml"
    car.to_toml(path)
    p = BodySuspensionParameters.from_overrides({"car_file": str(path)})
    assert p.ride.vehicle() == car == p.handling.vehicle()
    assert dataclasses.replace(p).car_file == str(path)


def test_demo_refuses_an_unknown_model(tmp_path):
    from typer.testing import CliRunner

    from chassisopt.cli import app

    result = CliRunner().invoke(app, ["demo", str(tmp_path / "d"), "--model", "half_car"])
    assert result.exit_code != 0
    assert "--model: 'half_car' is not one of full_car, quarter_car" in result.output
    assert not (tmp_path / "d").exists()


def test_example_spends_the_seeds_budget_of_exact_runs_the_recommended_way():
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "body_suspension.toml"
    study = Study.open(example)
    spec = study.spec
    from chassisopt.templates import BODY_SUSPENSION_AT_REFERENCE

    # the variables screening finds inert stay at the reference
    assert study.model.name == "full_car" and len(study.model.space) == 36 - len(BODY_SUSPENSION_AT_REFERENCE) == 28
    assert not set(BODY_SUSPENSION_AT_REFERENCE) & set(study.model.space.names)
    # the seed's 1024 + 100 + 200 exact runs, spent the recommended way: 512 + 100, 512 in infill rounds, 200
    assert (spec.doe.n, spec.doe.validation, spec.infill.budget, spec.verify.max_designs) == (512, 100, 512, 200)
    assert spec.doe.n + spec.doe.validation + spec.infill.budget + spec.verify.max_designs == 1024 + 100 + 200
    assert (spec.search.n, spec.search.method) == (10**6, "optimise")
    # the rounds spend their budget: the example compares with the one-shot procedure at equal exact runs
    assert spec.infill.stop.score_gain == 0
    # every ride index may worsen by 5 %, every J-turn index stays within 5 % of its target
    assert len(spec.constraints) == 49
    targets = {o.name: o.target for o in study.objectives() if o.sense == "target"}
    assert len(targets) == 8
    for name, target in targets.items():
        c = spec.constraints[name]
        assert sorted((c.min, c.max)) == pytest.approx(sorted((0.95 * target, 1.05 * target)), rel=1e-5)



def test_template_leaves_screened_variables_at_reference(tmp_path):
    from chassisopt import templates

    fixed = ("subframe_front_mount_z_stiffness", "lca_front_bushing_x_exponent")
    # the ride model's template (the body-suspension one adds the J-turn and its reference run)
    text = templates._without_variables(study_template("full_car_ride", n=16, validation=4), fixed)
    assert "[variables.subframe_front_mount_z_stiffness]" not in text and "[variables.front_spring_stiffness]" in text
    assert "#   lca_front_bushing_x_exponent" in text and "as screening found them inert" in text
    # a study reduced on purpose says so instead
    reduced = templates._without_variables(study_template("full_car_ride", n=16, validation=4), fixed, reduced=True)
    assert "to reduce the study:" in reduced and "screening" not in reduced.split("[variables.")[0].split("Left at")[1]
    path = tmp_path / "study.toml"
    path.write_text(text, encoding="utf-8")
    study = Study.open(path)
    assert len(study.model.space) == 36 - len(fixed)
    assert all(name not in study.model.space for name in fixed)
    with pytest.raises(ConfigError, match="did you mean 'lca_front_bushing_x_exponent'"):
        templates.body_suspension_study(n=16, at_reference=("lca_front_bushing_x_exponnt",))
