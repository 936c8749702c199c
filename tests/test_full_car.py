"""Tests of the full-car ride model (chassisopt.vehicle.full_car) and the reference car.

Longer checks (the 36-variable sweep, the batch against solve_ivp) are marked
slow: ``python -m pytest tests/test_full_car_slow.py -m slow``.
"""

from __future__ import annotations

import dataclasses
import json
import pickle

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.registry import build_builtin
from chassisopt.simulate.base import FAILED, OK, Model, Restricted
from chassisopt.simulate.checks import check_model
from chassisopt.space import DesignSpace
from chassisopt.templates import study_template
from chassisopt.vehicle.full_car import (
    COORDINATES, ELEMENTS, FullCarParameters, FullCarRHS, FullCarRide, RoadTable, assemble,
    linearised_modes, load_noise_transfer_functions, roll_stiffness, seven_dof_frequencies, sound_pressure,
    static_equilibrium,
)
from chassisopt.vehicle.full_car.assembly import ANTI_ROLL_BAR, BUSHING, PIVOT, SUSPENSION
from chassisopt.vehicle.full_car.equations import N_POS, N_STATES
from chassisopt.vehicle.integrate import integrate
from chassisopt.vehicle.reference_car import ReferenceCar

# the 36 names fixed with the handling model (docs/variables.md)
BODY_VARIABLES = [
    f"{axle}_{name}" for axle in ("front", "rear") for name in (
        "spring_stiffness", "bump_stop_engagement", "bump_stop_exponent", "damper_bump_low_speed_ratio",
        "damper_rebound_low_speed_ratio", "damper_high_speed_ratio")
] + [
    f"{b}_{what}" for b in (
        "lca_front_bushing_x", "lca_front_bushing_y", "lca_rear_bushing_x", "lca_rear_bushing_y",
        "subframe_front_mount_x", "subframe_front_mount_z", "subframe_rear_mount_x", "subframe_rear_mount_z")
    for what in ("stiffness", "linear_limit", "exponent")
]


@pytest.fixture(scope="module")
def model() -> FullCarRide:
    return FullCarRide()


def random_designs(model: FullCarRide, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return model.space.lower + rng.random((n, len(model.space))) * (model.space.upper - model.space.lower)


# ------------------------------------------------------------------------------ the reference car


def test_reference_car_fields_have_unit_and_source():
    calibrated = []
    for f in dataclasses.fields(ReferenceCar):
        assert f.metadata.get("unit"), f.name
        source = f.metadata["source"]
        assert source == "calibration" or set(source.split("/")) <= {"S", "C", "E", "M"}, f.name
        assert f.metadata.get("doc"), f.name
        if source == "calibration":
            calibrated.append(f.name)
    # the front anti-roll bar is fitted to the seed's Tab. 4 roll angle (scripts/calibrate_handling.py)
    assert calibrated == ["front_anti_roll_bar"]
    assert ReferenceCar().front_anti_roll_bar == 10440.0 and ReferenceCar().rear_anti_roll_bar == 0.0


def test_reference_car_toml_round_trip(tmp_path):
    car = ReferenceCar().evolve(total_mass=1400.0, front_spring_stiffness=26e3)
    path = tmp_path / "car.toml"
    text = car.to_toml(path)
    assert "front_spring_stiffness = 26000.0  # N/m [C]" in text
    assert ReferenceCar.from_toml(path) == car
    # a partial file keeps the reference for the rest
    (tmp_path / "mine.toml").write_text("wheelbase = 2.7\n[tyre]\nvertical_stiffness = 250000.0\n")
    mine = ReferenceCar.from_toml(tmp_path / "mine.toml")
    assert mine.wheelbase == 2.7 and mine.tyre.vertical_stiffness == 250e3 and mine.total_mass == 1330.0


def test_reference_car_bad_input_names_the_field(tmp_path):
    (tmp_path / "bad.toml").write_text("wheel_base = 2.7\n")
    with pytest.raises(ConfigError, match="wheel_base.*wheelbase"):
        ReferenceCar.from_toml(tmp_path / "bad.toml")
    (tmp_path / "neg.toml").write_text("total_mass = -1.0\n")
    with pytest.raises(ConfigError, match="total_mass must be finite and >= 0 kg"):
        ReferenceCar.from_toml(tmp_path / "neg.toml")
    (tmp_path / "arb.toml").write_text("rear_anti_roll_bar = -5.0\n")
    with pytest.raises(ConfigError, match=r"rear_anti_roll_bar must be finite and >= 0 N\*m/rad, got -5.0"):
        ReferenceCar.from_toml(tmp_path / "arb.toml")
    with pytest.raises(ConfigError, match="no such vehicle file"):
        ReferenceCar.from_toml(tmp_path / "missing.toml")


def test_car_file_parameter_changes_the_model(tmp_path):
    ReferenceCar().evolve(front_spring_stiffness=30e3).to_toml(tmp_path / "car.toml")
    m = build_builtin("full_car_ride", {"car_file": str(tmp_path / "car.toml")})
    assert m.space["front_spring_stiffness"].reference == pytest.approx(30.0)
    assert m.fingerprint() != FullCarRide().fingerprint()


# ------------------------------------------------------------------------------ contract


def test_contract(model):
    assert isinstance(model, Model) and model.name == "full_car_ride"
    assert list(model.space.names) == BODY_VARIABLES
    assert model.space["front_spring_stiffness"].unit == "N/mm" and model.space["front_spring_stiffness"].scale == 1e3
    assert model.space["lca_front_bushing_y_linear_limit"].unit == "mm"
    assert np.allclose(model.space.reference[0, :2], [24.1, 35.0])
    assert [c.name for c in model.conditions] == [
        "cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120",
        "one_sided_pothole_40", "one_sided_pothole_80", "one_sided_pothole_120", "rough_60",
        "braking_pothole_40", "braking_cleat_50"]
    assert model.condition("cleat_30").index_names == (
        "cleat_30.seat_long_acc_pp", "cleat_30.wheel_force_rms_max", "cleat_30.interior_noise_force_rms")
    assert model.condition("braking_pothole_40").index_names == (
        "braking_pothole_40.seat_vert_acc_pp", "braking_pothole_40.seat_long_acc_pp",
        "braking_pothole_40.wheel_long_force_peak", "braking_pothole_40.lca_bushing_force_peak",
        "braking_pothole_40.subframe_mount_force_peak")
    units = dict(model.indexes)
    assert units["cleat_30.interior_noise_force_rms"].unit == "N"
    assert units["braking_cleat_50.lca_bushing_force_peak"].unit == "N"
    assert units["braking_cleat_50.subframe_mount_force_peak"].unit == "N"
    assert len(model.condition("one_sided_pothole_80").indexes) == 6
    assert model.condition("rough_60").index_names == ("rough_60.discomfort", "rough_60.wheel_force_rms_max")
    assert all(i.unit for _, i in model.indexes)
    assert model.cost("rough_60") == 15 * model.cost("cleat_30")
    json.dumps(model.parameters(), sort_keys=True)
    pickle.loads(pickle.dumps(model))


def test_passes_check_model():
    short = FullCarRide(FullCarParameters(obstacle_duration=0.3, rough_road_duration=3.2, rough_road_discard=3.0))
    # one event of each kind keeps it short; every kind shares the same right-hand side
    some = Restricted(short, short.space, conditions=["cleat_30", "one_sided_pothole_120"])
    assert "deterministic and batch-independent" in check_model(some, n=2)


def test_registered_and_template_lists_every_variable():
    text = study_template("full_car_ride")
    assert 'model = "full_car_ride"' in text
    assert text.count("[variables.") == 36
    assert "one_sided_pothole_120.roll_acc_rms" in text
    # the shipped example is that template
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "full_car_ride.toml"
    assert example.read_text() == study_template("full_car_ride", name="full_car_ride")


def test_parameter_errors():
    with pytest.raises(ConfigError, match="one_sided_pothole_side must be 'left' or 'right'"):
        FullCarParameters(one_sided_pothole_side="middle")
    with pytest.raises(ConfigError, match="sample_rate must be >= 1000 Hz"):
        FullCarParameters(time_step=3e-4)
    with pytest.raises(ConfigError, match="seat_lowpass_order must be >= 1"):
        FullCarParameters(seat_lowpass_order=0)


def test_noise_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such noise transfer function file"):
        load_noise_transfer_functions(tmp_path / "none.json")
    (tmp_path / "ntf.json").write_text(json.dumps({"paths": {"strut_top_x_left": {"level": 0.01}}}))
    with pytest.raises(ConfigError, match="missing"):
        load_noise_transfer_functions(tmp_path / "ntf.json")


# ------------------------------------------------------------------------------ kinematics and statics


def _rigid_motion(asm, which: str, amount: float = 1e-3) -> np.ndarray:
    """Coordinates (24,) of a rigid motion of the whole car: translation or small rotation."""
    p = np.zeros(24)
    c = asm.body_cg
    r = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}

    def disp(point: np.ndarray) -> np.ndarray:
        if which in r:
            return amount * r[which]
        d = point - c
        w = amount * {"roll": np.array([1.0, 0, 0]), "pitch": np.array([0, 1.0, 0]),
                      "yaw": np.array([0, 0, 1.0])}[which]
        return np.cross(w, d)

    col = COORDINATES.index
    b = disp(c)
    p[col("body_x")], p[col("body_y")], p[col("body_z")] = b
    rot = {"roll": 3, "pitch": 4, "yaw": 5}
    if which in rot:
        p[rot[which]] = amount
    for k, w in enumerate(("fl", "fr")):
        dx, dy, dz = disp(asm.wheel_centres[k])
        p[col(f"{w}_x")], p[col(f"{w}_y")], p[col(f"{w}_z")] = dx, dy, dz
    for k, w in enumerate(("rl", "rr")):
        dx, _, dz = disp(asm.wheel_centres[2 + k])
        p[col(f"{w}_x")], p[col(f"{w}_z")] = dx, dz
        p[col(f"{w}_pitch")] = amount if which == "pitch" else 0.0
    dx, _, dz = disp(asm.subframe_cg)
    p[col("subframe_x")], p[col("subframe_z")] = dx, dz
    p[col("subframe_pitch")] = amount if which == "pitch" else 0.0
    p[col("subframe_roll")] = amount if which == "roll" else 0.0
    if which == "yaw":
        p[22] = p[23] = amount
    return p


@pytest.mark.parametrize("which", ["x", "y", "z", "roll", "pitch", "yaw"])
def test_rigid_motion_leaves_every_connector_undeflected(which):
    asm = assemble(ReferenceCar())
    delta = asm.B @ _rigid_motion(asm, which)
    rows = np.arange(len(ELEMENTS))
    internal = np.r_[rows[SUSPENSION], rows[BUSHING], rows[PIVOT], rows[ANTI_ROLL_BAR]]
    assert np.abs(delta[internal]).max() < 1e-15, [ELEMENTS[i] for i in internal if abs(delta[i]) > 1e-15]


def _flat_rhs(model: FullCarRide, X: np.ndarray) -> FullCarRHS:
    flat = np.tile(np.r_[np.zeros(8), np.ones(4), np.zeros(4)], (2, 1))
    return FullCarRHS(model.car, model.assembly, model.designs(X), RoadTable(1.0, flat, 1.0, 50 / 3.6))


def test_static_equilibrium_carries_the_weight_60_40(model):
    X = np.vstack([model.space.reference, random_designs(model, 5)])
    rhs = _flat_rhs(model, X)
    pos, ok = static_equilibrium(rhs)
    assert ok.all()
    y = np.zeros((X.shape[0], N_STATES), order="F")
    y[:, :N_POS] = pos
    dy = rhs(0.0, y)
    loads = rhs.vertical_tyre_force.T
    weight = model.car.total_mass * model.car.gravity
    assert np.allclose(loads.sum(axis=1), weight, rtol=1e-9)
    front = loads[:, :2].sum(axis=1) / weight
    assert np.allclose(front, 1.56 / 2.60, rtol=1e-9)  # 60/40 from the CG 1.04 m behind the front axle
    assert np.allclose(loads[:, 0], loads[:, 1], rtol=1e-9)
    assert np.abs(dy[:, 24:46]).max() < 1e-6
    # the reference car's body rests within 0.1 mm (0.1 mrad) of its design position
    assert np.abs(pos[0, :6]).max() < 1e-4


def test_car_at_rest_stays_at_rest(model):
    X = np.vstack([model.space.reference, random_designs(model, 1, seed=1)])
    rhs = _flat_rhs(model, X)
    pos, ok = static_equilibrium(rhs)
    y0 = np.zeros((X.shape[0], N_STATES))
    y0[:, :N_POS] = pos
    res = integrate(rhs, y0, dt=5e-4, n_steps=10_000)  # 5 s
    drift = np.abs(res.y - y0)
    # stated tolerance: 1 µm (or µrad) and 1 µm/s after 5 s
    assert drift[:, :N_POS].max() < 1e-6
    assert drift[:, N_POS:46].max() < 1e-6


# ------------------------------------------------------------------------------ linear limit


def test_seven_dof_reproduces_physics_test_values():
    f = seven_dof_frequencies(sprung_mass=1180.0, roll_inertia=420.0, pitch_inertia=1800.0, cg_to_front_axle=1.04,
                              wheelbase=2.60, front_track=1.50, rear_track=1.48, front_wheel_rate=24.1e3,
                              rear_wheel_rate=21.4e3, front_unsprung_mass=40.0, rear_unsprung_mass=35.0,
                              tyre_stiffness=230e3)
    expected = {"bounce": 1.26, "pitch": 1.48, "roll": 1.66, "front_hop": 12.69, "rear_hop": 13.49}
    for name, value in expected.items():
        assert f[name] == pytest.approx(value, rel=5e-3), name


def test_modes_of_the_equations_match_the_assembled_stiffness(model):
    X = np.vstack([model.space.reference, random_designs(model, 2, seed=2)])
    a = linearised_modes(model, X, method="jacobian")
    b = linearised_modes(model, X, method="assembled")
    assert np.allclose(a.frequency[:, :3], 0.0, atol=1e-3)  # body x, y, yaw are free
    assert np.allclose(a.frequency[:, 3:], b.frequency[:, 3:], rtol=1e-3)
    for group in ("bounce", "pitch", "roll", "front_hop", "rear_hop"):
        assert np.allclose(a.of(group), b.of(group), rtol=1e-3), group


@pytest.mark.parametrize("bars", [(0.0, 0.0), (10440.0, 6000.0)], ids=["no_bars", "bars"])
def test_stiffened_car_matches_the_seven_dof_car(bars):
    # docs/physics.md §2.7's 7-DOF values are for no anti-roll bar; with bars, the 7-DOF car gets the same ones
    car = ReferenceCar().evolve(front_anti_roll_bar=bars[0], rear_anti_roll_bar=bars[1])
    stiff = {f"{b}_stiffness": 1e3 * getattr(car, f"{b}_stiffness") for b in (
        "lca_front_bushing_x", "lca_front_bushing_y", "lca_rear_bushing_x", "lca_rear_bushing_y",
        "subframe_front_mount_x", "subframe_front_mount_z", "subframe_rear_mount_x", "subframe_rear_mount_z")}
    stiff.update(rear_arm_pivot_x_stiffness=5e9, rear_arm_pivot_z_stiffness=5e9)
    car = car.evolve(**{k: v for k, v in stiff.items() if not k.startswith(("lca", "subframe"))})
    model = FullCarRide(FullCarParameters(car=car))
    X = model.space.reference.copy()
    for name, value in stiff.items():
        if name.startswith(("lca", "subframe")):
            var = model.space[name]
            X[0, model.space.index(name)] = value / var.scale
    # the stiffened design lies outside the admissible range: build the modes without validation
    model.space = DesignSpace(tuple(
        dataclasses.replace(v, upper=max(v.upper, float(X[0, j]))) for j, v in enumerate(model.space)))
    modes = linearised_modes(model, X)
    asm = model.assembly
    # the 7-DOF data of the same car: body + subframe as the sprung mass, about their common CG
    m_b, m_sf = car.body_mass, car.subframe_mass
    cg = (m_b * asm.body_cg + m_sf * asm.subframe_cg) / (m_b + m_sf)
    d_b, d_sf = asm.body_cg - cg, asm.subframe_cg - cg
    pitch = (car.body_pitch_inertia + m_b * (d_b[0] ** 2 + d_b[2] ** 2) + car.subframe_pitch_inertia
             + m_sf * (d_sf[0] ** 2 + d_sf[2] ** 2))
    roll = car.body_roll_inertia + m_b * d_b[2] ** 2 + car.subframe_roll_inertia + m_sf * d_sf[2] ** 2
    ref = seven_dof_frequencies(
        sprung_mass=m_b + m_sf, roll_inertia=roll, pitch_inertia=pitch, cg_to_front_axle=-cg[0],
        wheelbase=car.wheelbase, front_track=car.front_track, rear_track=car.rear_track,
        front_wheel_rate=car.front_spring_stiffness, rear_wheel_rate=car.rear_spring_stiffness,
        front_unsprung_mass=car.front_unsprung_mass,
        # the trailing arm's own pitch inertia adds I/l² to the hopping mass
        rear_unsprung_mass=car.rear_unsprung_mass + car.rear_arm_pitch_inertia / car.rear_arm_length**2,
        tyre_stiffness=car.tyre.vertical_stiffness, front_anti_roll_bar=car.front_anti_roll_bar,
        rear_anti_roll_bar=car.rear_anti_roll_bar)
    for name, value in ref.items():
        assert modes.of(name)[0] == pytest.approx(value, rel=0.05), name
        assert modes.of(name)[0] == pytest.approx(value, rel=0.01), name  # in fact within 1 %


def _without_bars(**changes: float) -> FullCarRide:
    return FullCarRide(FullCarParameters(car=ReferenceCar().evolve(front_anti_roll_bar=0.0, rear_anti_roll_bar=0.0,
                                                                   **changes)))


@pytest.mark.parametrize("method", ["jacobian", "assembled"])
def test_anti_roll_bars_add_their_rate_to_the_roll_stiffness(model, method):
    """Static roll test, wheel centres held: the front bar adds exactly K_arb; the springs give Σ K t²/2."""
    car = model.car
    X = np.vstack([model.space.reference, random_designs(model, 2, seed=3)])
    bare = roll_stiffness(_without_bars(), X, method=method)
    with_front = roll_stiffness(model, X, method=method)
    # the front bar deflects by -t φ whatever the rest of the car does: its rate adds exactly
    np.testing.assert_allclose(with_front - bare, car.front_anti_roll_bar, rtol=1e-7)
    # the springs' closed form, within the rear subframe's compliance in series (0.13 % on the reference car)
    springs = (car.front_spring_stiffness * car.front_track**2 + car.rear_spring_stiffness * car.rear_track**2) / 2
    assert bare[0] == pytest.approx(springs, rel=5e-3) and bare[0] < springs
    # the rear bar reacts on the trailing arms, which pivot in the subframe: a little less than its rate
    # on the compliant car, all of it once the subframe mounts and the arm pivots are made rigid
    rear = 6000.0
    both = FullCarRide(FullCarParameters(car=car.evolve(rear_anti_roll_bar=rear)))
    share = (roll_stiffness(both, X, method=method) - with_front) / rear
    assert np.all((share > 0.98) & (share < 1.0)), share
    stiff = dict(rear_arm_pivot_x_stiffness=5e9, rear_arm_pivot_z_stiffness=5e9)
    rigid, rigid_bare = (FullCarRide(FullCarParameters(car=car.evolve(front_anti_roll_bar=f, rear_anti_roll_bar=r,
                                                                      **stiff)))
                         for f, r in ((car.front_anti_roll_bar, rear), (0.0, 0.0)))
    Xr = model.space.reference.copy()
    for name in ("subframe_front_mount_z_stiffness", "subframe_rear_mount_z_stiffness"):
        Xr[0, model.space.index(name)] *= 1e3
    for m in (rigid, rigid_bare):  # the rigid mounts lie outside the admissible range
        m.space = DesignSpace(tuple(dataclasses.replace(v, upper=max(v.upper, float(Xr[0, j])))
                                    for j, v in enumerate(m.space)))
    stiffer = roll_stiffness(rigid, Xr, method=method)
    gain = stiffer - roll_stiffness(rigid_bare, Xr, method=method)
    assert gain[0] == pytest.approx(car.front_anti_roll_bar + rear, rel=1e-4)
    # and the whole car is then the closed form Σ K t²/2 + K_arb,front + K_arb,rear (1.5e-6 off)
    assert stiffer[0] == pytest.approx(springs + car.front_anti_roll_bar + rear, rel=1e-5)


def test_anti_roll_bars_carry_no_static_load(model):
    X = np.vstack([model.space.reference, random_designs(model, 3, seed=4)])
    with_bars, without = _flat_rhs(model, X), _flat_rhs(_without_bars(), X)
    pos, ok = static_equilibrium(with_bars)
    pos0, ok0 = static_equilibrium(without)
    assert ok.all() and ok0.all()
    np.testing.assert_allclose(pos, pos0, rtol=0.0, atol=1e-9)  # m or rad
    y = np.zeros((X.shape[0], N_STATES), order="F")
    y[:, :N_POS] = pos
    with_bars(0.0, y)
    assert np.abs(with_bars.element_force[ANTI_ROLL_BAR]).max() < 1e-6  # N: a level car does not wind them up


def test_anti_roll_bar_rolls_the_body_harder_on_the_one_sided_pothole():
    """Without the bar the body is coupled to the dropping wheel by the springs alone: less roll."""
    short = dict(obstacle_duration=0.8)
    with_bar = FullCarRide(FullCarParameters(**short))
    without = FullCarRide(FullCarParameters(car=with_bar.car.evolve(front_anti_roll_bar=0.0), **short))
    X = np.vstack([with_bar.space.reference, random_designs(with_bar, 2, seed=6)])
    names = list(with_bar.condition("one_sided_pothole_40").index_names)
    a = with_bar.evaluate(X, condition="one_sided_pothole_40")
    b = without.evaluate(X, condition="one_sided_pothole_40")
    assert a.ok.all() and b.ok.all()
    for index in ("roll_acc_pp", "roll_acc_rms"):
        j = names.index(f"one_sided_pothole_40.{index}")
        assert np.all(b.Y[:, j] < a.Y[:, j]), index
    # the symmetric pothole does not wind the bar up: the same indexes to rounding (the static
    # equilibrium's Newton steps see the bar's roll stiffness)
    np.testing.assert_allclose(with_bar.evaluate(X[:1], condition="pothole_40").Y,
                               without.evaluate(X[:1], condition="pothole_40").Y, rtol=1e-12)


def test_y_bushings_and_subframe_mounts_set_the_fore_aft_compliance(model):
    """L-arm coupling: the rear bushing's y rate sets the wheel's fore-aft mode; mounts the rear's."""
    names = ("lca_rear_bushing_y_stiffness", "lca_front_bushing_y_stiffness", "subframe_front_mount_x_stiffness")
    X = np.repeat(model.space.reference, 1 + 2 * len(names), axis=0)
    for j, name in enumerate(names):
        X[1 + 2 * j, model.space.index(name)] = model.space[name].lower
        X[2 + 2 * j, model.space.index(name)] = model.space[name].upper
    f = linearised_modes(model, X).frequency
    for j, name in enumerate(names):
        assert np.abs(f[2 + 2 * j] - f[1 + 2 * j]).max() > 0.02 * f[0, 3:].min(), name


def test_hydro_bush_carries_nothing_at_rest_and_relaxes_with_its_time_constant(model):
    """docs/physics.md §1.1: the fluid branch of the lower arms' rear hydro-bushes is unloaded at rest (the
    statics are a rubber car's with the same static rate), pulls ``k_h (δ - u_h)`` when its damper lags and
    relaxes at ``(δ - u_h) / τ``; without one (κ = 1) the state is inert and the range the seed's."""
    from chassisopt.vehicle.full_car import FullCarRHS, static_equilibrium
    from chassisopt.vehicle.full_car.equations import HB
    from chassisopt.vehicle.laws import hydro_bush_time_constant

    car = model.car
    X = model.space.reference
    prob = model.problem(X, "cleat_30")
    rhs, y0 = prob.rhs, prob.y0
    rubber = FullCarRide(FullCarParameters(car=car.evolve(lca_rear_bushing_y_hydro_stiffening=1.0,
                                                          lca_rear_bushing_y_stiffness=1.0e6)))
    # a rubber car whose y rate is the hydro-bush's static rate (below the rubber range: built directly)
    rubber_rhs = FullCarRHS(rubber.car, rubber.assembly, model.designs(X), rhs.road)
    pos_rubber, ok = static_equilibrium(rubber_rhs)
    assert ok[0] and prob.ok[0]
    np.testing.assert_allclose(y0[:, :N_POS], pos_rubber, atol=1e-12)
    dy = rhs(0.0, y0)
    np.testing.assert_allclose(y0[0, HB], (rhs.B[rhs.hydro_elements] @ y0[0, :N_POS]), rtol=1e-12)
    assert np.abs(dy[0, HB]).max() < 1e-15
    force_rest = rhs.element_force[rhs.hydro_elements, 0].copy()
    lag = y0.copy()
    lag[:, HB] -= 1e-3  # the dampers 1 mm behind their bushings
    dy = rhs(0.0, lag)
    tau = float(hydro_bush_time_constant(car.lca_rear_bushing_y_hydro_stiffening,
                                         car.lca_rear_bushing_y_hydro_peak_frequency))
    assert tau == pytest.approx(1 / (2 * np.pi * 18.0 * np.sqrt(3.0)))
    np.testing.assert_allclose(dy[0, HB], 1e-3 / tau, rtol=1e-12)
    # the branch adds k_h * 1 mm to each rear bushing's y force (plus the Kelvin-Voigt force of the arm's yaw)
    k_h = (car.lca_rear_bushing_y_hydro_stiffening - 1.0) * car.lca_rear_bushing_y_stiffness
    extra = rhs.element_force[rhs.hydro_elements, 0] - force_rest
    assert np.all(extra > 0.5 * k_h * 1e-3) and np.all(extra <= k_h * 1e-3 * (1 + 1e-9))
    # ranges: a hydro-bush's static rate below the rubber bushing's Tab. 5 range
    assert (model.space["lca_rear_bushing_y_stiffness"].lower, model.space["lca_rear_bushing_y_stiffness"].upper) \
        == (300.0, 1000.0)
    assert (rubber.space["lca_rear_bushing_y_stiffness"].lower, rubber.space["lca_rear_bushing_y_stiffness"].upper) \
        == (1000.0, 3000.0)
    r_prob = rubber.problem(rubber.space.reference, "cleat_30")
    assert not r_prob.rhs.hydro and np.all(r_prob.rhs(0.0, r_prob.y0)[:, HB] == 0.0)
    # a rubber car's modes do not depend on the frequency a hydro-bush would be taken at
    np.testing.assert_array_equal(linearised_modes(rubber, rubber.space.reference, frequency=18.0).frequency,
                                  linearised_modes(rubber, rubber.space.reference).frequency)
    with pytest.raises(ConfigError, match="frequency"):
        linearised_modes(model, X, frequency=-1.0)


# ------------------------------------------------------------------------------ events


def test_symmetric_pothole_gives_no_roll_and_sides_mirror():
    car = ReferenceCar().evolve(seat_lateral=0.0)  # a centred seat, so its vertical index mirrors too
    short = dict(car=car, obstacle_duration=0.8)
    left = FullCarRide(FullCarParameters(**short))
    right = FullCarRide(FullCarParameters(one_sided_pothole_side="right", **short))
    X = left.space.reference
    both = left.evaluate(X, condition="pothole_40")
    assert both.ok.all()
    prob = left.problem(X, "pothole_40")
    rec = left.recorder(prob, "pothole_40")
    integrate(prob.rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, record_every=2,
              outputs=lambda t, y, dy: rec(t, y, dy, prob.rhs))
    assert np.abs(rec.history[3]).max() < 1e-9 * np.abs(rec.history[2]).max()  # roll vs pitch acceleration
    histories = []
    for m in (left, right):
        prob = m.problem(X, "one_sided_pothole_40")
        rec = m.recorder(prob, "one_sided_pothole_40")
        integrate(prob.rhs, prob.y0, dt=prob.time_step, n_steps=prob.n_steps, record_every=2,
                  outputs=lambda t, y, dy, rec=rec, prob=prob: rec(t, y, dy, prob.rhs))
        histories.append(rec.history.copy())
        assert np.abs(rec.history[3]).max() > 1.0  # the one-sided pothole rolls the body (rad/s²)
    (l_, r_) = histories
    scale = np.abs(l_[3]).max()
    assert np.allclose(l_[3], -r_[3], atol=1e-9 * scale)  # mirror-image roll
    assert np.allclose(l_[1], r_[1], atol=1e-9 * np.abs(l_[1]).max())  # same vertical seat signal
    yl = left.evaluate(X, condition="one_sided_pothole_40").Y
    yr = right.evaluate(X, condition="one_sided_pothole_40").Y
    assert np.allclose(yl, yr, rtol=1e-9)


def test_cleat_seat_longitudinal_acceleration_converges():
    # 1.2 s: both axles cross the cleat and the peaks are past (the RMS windows shorten alike)
    model = FullCarRide(FullCarParameters(obstacle_duration=1.2))
    X = model.space.reference
    coarse = model.evaluate(X, condition="cleat_30").Y[0]
    fine_model = FullCarRide(FullCarParameters(obstacle_duration=1.2, time_step=2.5e-4))
    fine = fine_model.evaluate(X, condition="cleat_30").Y[0]
    assert coarse[0] > 0.5  # m/s²: the cleat pushes the seat fore and aft
    assert coarse[0] == pytest.approx(fine[0], rel=0.02)
    assert coarse[1] == pytest.approx(fine[1], rel=0.02)
    assert coarse[2] == pytest.approx(fine[2], rel=0.02)


def test_failed_rows_say_which_condition_and_why(model):
    X = np.vstack([model.space.reference, random_designs(model, 1, seed=5)])
    strict = FullCarRide(FullCarParameters(obstacle_duration=0.5, max_lift_off_time=1e-3))
    ev = strict.evaluate(X, condition="pothole_120")
    assert (ev.status == FAILED).all()
    assert all(m.startswith("full_car_ride/pothole_120: wheel ") and "off the road for" in m for m in ev.message)
    tight = FullCarRide(FullCarParameters(obstacle_duration=0.5, position_bound=1e-3))
    ev = tight.evaluate(X, condition="cleat_50")
    assert (ev.status == FAILED).all() and np.isnan(ev.Y).all()
    assert all("full_car_ride/cleat_50: diverged at t = " in m and "state bound exceeded" in m for m in ev.message)
    ok = FullCarRide(FullCarParameters(obstacle_duration=0.5)).evaluate(X, condition="cleat_50")
    assert (ok.status == OK).all() and np.isfinite(ok.Y).all()


def test_rough_road_discomfort_is_in_the_iso_range(model):
    short = FullCarRide(FullCarParameters(rough_road_duration=5.0, rough_road_discard=3.0))
    ev = short.evaluate(short.space.reference, condition="rough_60")
    assert ev.ok.all()
    discomfort, wheel = ev.Y[0]
    assert 0.1 < discomfort < 3.0  # m/s², ISO 2631 comfort scale
    assert 100.0 < wheel < 3000.0  # N


def test_sound_pressure_is_linear_and_flat_level_of_a_sine():
    ntf = load_noise_transfer_functions()
    fs, n_t = 1000.0, 4000
    t = np.arange(n_t) / fs
    forces = np.zeros((2, 22, n_t))
    forces[0, 0] = 100.0 * np.sin(2 * np.pi * 150.0 * t)
    forces[1] = 2.0 * forces[0]
    p = sound_pressure(forces, fs, ntf, taper=0.0)
    assert p[1] == pytest.approx(2.0 * p[0], rel=1e-12)
    # far above the resonances and the high-pass, the NTF is its flat level
    h = abs(ntf.response(np.array([150.0]))[0, 0])
    assert p[0] == pytest.approx(100.0 * h / np.sqrt(2), rel=0.01)
    assert h == pytest.approx(ntf.levels[0], rel=0.05)


def test_example_vehicle_file_is_the_reference_car():
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "reference_car.toml"
    assert ReferenceCar.from_toml(example) == ReferenceCar()


def test_variable_sweep_of_named_variables_matches_direct_evaluation():
    """A sweep of some variables moves only those, and its change is |Y(bound) - Y(ref)| / |Y(ref)|."""
    from chassisopt.screening import variable_sweep
    from chassisopt.vehicle.quarter_car import QuarterCar

    qc = QuarterCar()
    names = ["damper_rebound_low_speed_ratio", "spring_stiffness"]
    sweep = variable_sweep(qc, conditions=["pothole_40"], variables=names)
    assert sweep.variables == tuple(names)
    assert sweep.indexes == tuple(qc.condition("pothole_40").index_names)
    j = list(qc.space.names).index("spring_stiffness")
    X = np.repeat(qc.space.reference, 3, axis=0)
    X[1, j], X[2, j] = qc.space.lower[j], qc.space.upper[j]
    Y = qc.evaluate(X, condition="pothole_40").Y
    expected = np.maximum(np.abs(Y[1] - Y[0]), np.abs(Y[2] - Y[0])) / np.abs(Y[0])
    assert np.allclose(sweep.change[1], expected, rtol=1e-12, atol=0.0)
    assert np.all(sweep.change[0] > 0)
    with pytest.raises(ConfigError, match="spring_stifness"):
        variable_sweep(qc, conditions=["pothole_40"], variables=["spring_stifness"])


def test_the_sparse_products_are_scipys_bit_for_bit_at_every_batch_width():
    from scipy.sparse import csr_matrix

    from chassisopt.vehicle.sparse import SparseProduct

    rng = np.random.default_rng(8)
    A = rng.normal(size=(38, 24)) * (rng.random((38, 24)) < 0.15)
    product = SparseProduct(A)
    for n in (1, 3, 64, 501):
        x = rng.normal(size=(64, n))[:24]  # a row slice, as the right-hand side passes its states
        assert np.array_equal(product @ x, csr_matrix(A) @ x)
        assert np.array_equal((product @ x)[:, :1], product @ x[:, :1])  # a design alone, as in the batch
    assert np.array_equal(product @ x[:, 0], csr_matrix(A) @ x[:, 0])  # one vector
    assert np.array_equal((product[[2, 5]] @ x), (csr_matrix(A) @ x)[[2, 5]])


def test_a_design_alone_gives_what_it_gives_in_a_batch():
    ride = FullCarRide(FullCarParameters(obstacle_duration=0.3))
    X = ride.space.from_unit(np.random.default_rng(9).random((3, len(ride.space))))
    batch = ride.evaluate(X, condition="cleat_30").Y
    alone = ride.evaluate(X[1:2], condition="cleat_30").Y
    assert np.array_equal(batch[1:2], alone)
