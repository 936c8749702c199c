"""Engine suspension physics against independent computations and docs/physics.md §4.8 test values."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from chassisopt.errors import ConfigError
from chassisopt.vehicle.powertrain import (
    EngineSuspensionParameters,
    EngineThreeMounts,
    EngineThreeMountsRod,
    EngineTwoMountsRod,
    Layout,
    LinearVehicle,
    Mount,
    Powertrain,
    euler_rotation,
    feet_transmissibility,
    load_acoustic_transfer,
    load_layout,
    load_powertrain,
    mount_deflections,
    rigid_body_modes,
    run_up_response,
    second_order_excitation,
    static_response,
    stiffness_matrix,
    torque_roll_axis,
)

# docs/physics.md §4.7: the public NVHteam set (InputParameters.m): mount points and CG in mm, Euler angles in deg
_NVH_CG = np.array([807.342, 153.998, 312.416]) * 1e-3
_NVH_INERTIA = np.array([[5.163, 0.301, -0.368], [0.301, 3.458, 0.222], [-0.368, 0.222, 4.431]])
_NVH_MASS = 122.922


def _nvh_layout() -> Layout:
    points = ([900, 476.267, 440.66], [1133, -182.685, 57], [619.09, -122, 116.167])
    angles = ([0, 0, 90], [0, 0, 0], [0, -10, 0])
    k = ([18.2, 40, 31], [29.4, 12.2, 28], [16, 31.2, 30])  # kN/m, x5 in the file
    mounts = tuple(Mount(f"m{i + 1}", tuple(np.array(p) * 1e-3 - _NVH_CG), tuple(np.array(kk) * 5.0), tuple(a))
                   for i, (p, a, kk) in enumerate(zip(points, angles, k)))
    return Layout("nvhteam", mounts)


def _k_local(layout: Layout) -> np.ndarray:
    return layout.reference_stiffness[None] * 1e3


def _virtual_work_stiffness(layout: Layout, k_local: np.ndarray) -> np.ndarray:
    """Column j: the generalised mount forces at the CG for a unit q_j, by d = u + θ × r and r × f."""
    R = layout.rotations
    K = np.zeros((6, 6))
    for j in range(6):
        q = np.zeros(6)
        q[j] = 1.0
        for i, r in enumerate(layout.positions):
            d = q[:3] + np.cross(q[3:], r)
            f = R[i] @ (k_local[i] * (R[i].T @ d))
            K[:3, j] += f
            K[3:, j] += np.cross(r, f)
    return K


def test_euler_rotation_is_rz_ry_rx():
    a = np.array([20.0, -35.0, 50.0])
    c, s = np.cos(np.deg2rad(a)), np.sin(np.deg2rad(a))
    Rx = np.array([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]])
    Ry = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
    Rz = np.array([[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]])
    np.testing.assert_allclose(euler_rotation(a), Rz @ Ry @ Rx, atol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stiffness_matrix_equals_direct_virtual_work(seed):
    rng = np.random.default_rng(seed)
    mounts = tuple(Mount(f"m{i}", tuple(rng.uniform(-0.4, 0.4, 3)), tuple(rng.uniform(50, 400, 3)),
                         tuple(rng.uniform(-90, 90, 3))) for i in range(4))
    layout = Layout("random", mounts)
    k = rng.uniform(50e3, 400e3, (3, 4, 3))
    K = stiffness_matrix(layout, k)
    for n in range(3):
        np.testing.assert_allclose(K[n], _virtual_work_stiffness(layout, k[n]), rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(K[n], K[n].T, rtol=1e-12, atol=1e-6)


def test_nvhteam_modes_tra_and_static_response():
    layout = _nvh_layout()
    K = stiffness_matrix(layout, _k_local(layout))
    M = np.zeros((6, 6))
    M[:3, :3] = _NVH_MASS * np.eye(3)
    M[3:, 3:] = _NVH_INERTIA
    modes = rigid_body_modes(K, M, _NVH_INERTIA, np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(modes.frequency[0], [7.45, 7.94, 9.41, 11.98, 16.79, 22.58], atol=0.006)
    assert [("x", "y", "z", "rx", "ry", "rz")[j] for j in modes.dominant[0]] == ["y", "z", "x", "rz", "rx", "rz"]
    np.testing.assert_allclose(modes.tra, [-0.062, 0.997, -0.055], atol=6e-4)
    q = static_response(K, np.array([0, 0, -_NVH_MASS * 9.81, 0, 70.0, 0]))
    assert q[0, 2] * 1e3 == pytest.approx(-2.97, abs=0.006)


def test_illustrative_set_modes_decoupling_and_tra():
    model = EngineTwoMountsRod()
    table = model.mode_table()
    np.testing.assert_allclose(table.frequency_hz, [6.20, 7.83, 8.30, 10.51, 11.24, 14.57], atol=0.006)
    assert list(table.dominant) == ["y", "z", "x", "ry", "rz", "rx"]
    np.testing.assert_allclose(table.decoupling_pct.round(), [94, 94, 81, 75, 89, 93])
    np.testing.assert_allclose(model.modes(model.space.reference).tra, [-0.046, 0.998, -0.053], atol=6e-4)
    # each column of the kinetic-energy distribution sums to 1
    np.testing.assert_allclose(model.modes(model.space.reference).ked.sum(axis=1), 1.0, atol=1e-12)


def test_illustrative_set_static_load_cases():
    model = EngineTwoMountsRod()
    t = model.statics_table()
    assert t.loc["gravity", "u_z_mm"] == pytest.approx(-4.0, abs=0.05)
    assert t.loc["gravity", "engine_mount_z_mm"] == pytest.approx(-3.8, abs=0.05)
    assert t.loc["gravity", "transaxle_mount_z_mm"] == pytest.approx(-4.2, abs=0.05)
    assert t.loc["braking", "u_x_mm"] == pytest.approx(3.4, abs=0.05)
    assert t.loc["braking", "engine_mount_x_mm"] == pytest.approx(4.4, abs=0.05)
    assert t.loc["cornering_left", "u_y_mm"] == pytest.approx(-6.3, abs=0.05)
    assert model.powertrain.third_gear_axle_torque == pytest.approx(780, abs=1)
    assert t.loc["third_gear", "rotation_y_deg"] == pytest.approx(-2.39, abs=0.006)
    assert -8.95 <= t.loc["third_gear", "engine_mount_x_mm"] <= -8.75
    assert -8.95 <= t.loc["third_gear", "transaxle_mount_x_mm"] <= -8.75
    assert t.loc["third_gear", "torque_rod_axial_mm"] == pytest.approx(7.2, abs=0.05)
    # forward drive turns the engine top rearwards; left cornering throws it right
    assert t.loc["third_gear", "rotation_y_deg"] < 0 and t.loc["cornering_right", "u_y_mm"] > 0


@pytest.mark.parametrize("cls", [EngineThreeMounts, EngineTwoMountsRod, EngineThreeMountsRod])
def test_mode_frequencies_equal_scipy_eigh(cls):
    model = cls()
    rng = np.random.default_rng(3)
    X = model.space.from_unit(rng.random((5, len(model.space))))
    modes = model.modes(X)
    K = model.stiffness_matrix(X)
    for n in range(5):
        w2 = scipy.linalg.eigh(K[n], model.powertrain.mass_matrix, eigvals_only=True)
        np.testing.assert_allclose(modes.frequency[n], np.sqrt(w2) / (2 * np.pi), rtol=1e-10)


def test_torque_roll_axis_is_the_free_body_rotation():
    inertia = Powertrain().inertia_matrix
    e = torque_roll_axis(inertia, np.array([0.0, 1.0, 0.0]))
    # a torque about y on a free body: angular acceleration I^-1 T, parallel to the TRA
    alpha = np.linalg.solve(inertia, [0.0, 50.0, 0.0])
    np.testing.assert_allclose(np.cross(e, alpha), 0.0, atol=1e-12)
    assert np.linalg.norm(e) == pytest.approx(1.0)


def test_second_order_force_and_torque_match_the_physics_table():
    pt = Powertrain()
    rpm = np.array([1500.0, 3000.0, 4500.0, 6000.0])
    force, torque = second_order_excitation(pt, rpm, gas=False)
    np.testing.assert_allclose(force, [647, 2586, 5820, 10346], atol=1.0)
    np.testing.assert_allclose(np.abs(torque), [41.7, 166.8, 375.4, 667.3], atol=0.06)
    # the full-load gas torque is in anti-phase with the inertia torque: the net torque dips
    _, with_gas = second_order_excitation(pt, rpm)
    assert (np.abs(with_gas[1:]) < np.abs(torque[1:])).all()


def test_second_order_force_against_exact_slider_crank_kinematics():
    pt = Powertrain()
    r, l, m = pt.crank_radius, pt.conrod_length, pt.reciprocating_mass
    omega = 3000 * 2 * np.pi / 60
    theta = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    # piston acceleration of one cylinder from its exact position x(θ) = r cos θ + sqrt(l² - r² sin² θ)
    x = r * np.cos(theta) + np.sqrt(l ** 2 - (r * np.sin(theta)) ** 2)
    h = theta[1] - theta[0]
    acc = (np.roll(x, -1) - 2 * x + np.roll(x, 1)) / h ** 2 * omega ** 2
    # four cylinders at 0-180-180-0: their 2nd harmonics add, the firsts cancel
    total = sum(-m * np.roll(acc, int(round(phase / h))) for phase in (0, np.pi, np.pi, 0))
    harmonic = 2 * np.abs(np.fft.rfft(total)[2]) / len(theta)
    lam = r / l
    force, _ = second_order_excitation(pt, np.array([3000.0]), gas=False)
    assert harmonic == pytest.approx(force[0] * (1 + lam ** 2 / 4), rel=2e-3)
    assert abs(np.fft.rfft(total)[1]) / len(theta) < 1e-9 * harmonic


def test_floor_transmissibility_matches_the_physics_test_values():
    v = LinearVehicle()
    assert v.front_axle_distance - 0.6 == pytest.approx(v.feet_x)

    def mounts(total_vertical):
        k = total_vertical * (1 + 0.1j)
        # two vertical groups at ±0.15 m: heave k, pitch k 0.15², no coupling
        return np.array([[[k, 0.0], [0.0, k * 0.15 ** 2]]])

    f = np.linspace(5.0, 20.0, 1501)
    T = feet_transmissibility(v, 165.0, 4.6, mounts(400e3), f)[0]
    assert T.max() == pytest.approx(0.288, abs=6e-4) and f[T.argmax()] == pytest.approx(9.07, abs=0.011)
    assert np.sqrt(np.mean(T ** 2)) == pytest.approx(0.115, abs=6e-4)
    assert feet_transmissibility(v, 165.0, 4.6, mounts(400e3), np.array([10.0]))[0, 0] == pytest.approx(0.202, abs=6e-4)
    low = np.linspace(0.5, 5.0, 4501)
    Tb = feet_transmissibility(v, 165.0, 4.6, mounts(400e3), low)[0]
    assert Tb.max() == pytest.approx(1.77, abs=6e-3) and low[Tb.argmax()] == pytest.approx(1.15, abs=0.006)
    for k, peak, at in ((250e3, 0.297, 7.2), (600e3, 0.276, 11.0)):
        T = feet_transmissibility(v, 165.0, 4.6, mounts(k), f)[0]
        assert T.max() == pytest.approx(peak, abs=6e-4) and f[T.argmax()] == pytest.approx(at, abs=0.06)


def _symmetric_layout() -> Layout:
    # four equal mounts, symmetric about the CG in x and y, level with it: heave decouples from the rest
    return Layout("symmetric", tuple(Mount(f"m{i}", (sx * 0.2, sy * 0.3, 0.0), (100.0, 100.0, 200.0))
                                     for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)))))


def test_run_up_transmitted_force_is_the_heave_closed_form_and_the_mass_line(tmp_path):
    layout = _symmetric_layout()
    pt = Powertrain(inertia=((7.0, 0.0, 0.0), (0.0, 4.6, 0.0), (0.0, 0.0, 6.0)), crank_centre=(0.0, 0.0, 0.0))
    names = [f"{m.name}_{a}" for m in layout.mounts for a in "xyz"]
    rows = ["frequency_hz," + ",".join(names)] + [f"{f:g}," + ",".join("0.01" for _ in names) for f in (40, 220)]
    (tmp_path / "tfa.csv").write_text("\n".join(rows) + "\n")
    tfa = load_acoustic_transfer(tmp_path / "tfa.csv")
    assert not tfa.coherent
    rpm = np.linspace(1500, 6000, 10)
    k_local = layout.reference_stiffness[None] * 1e3
    res = run_up_response(layout, pt, k_local, rpm, tfa, dynamic_factor=1.5, loss_factor=0.1)
    force, _ = second_order_excitation(pt, rpm)
    kz = 1.5 * (1 + 0.1j) * 4 * 200e3
    Omega = 2 * np.pi * rpm / 30
    Fz = res.mount_force[0, :, :, 2].sum(axis=1)
    np.testing.assert_allclose(Fz, kz * force / (kz - pt.mass * Omega ** 2), rtol=1e-9)
    # mass-controlled above the rigid-body modes: |F| -> |K*| F2 / (m Ω²), within 1 % at 200 Hz
    assert abs(Fz[-1]) == pytest.approx(abs(kz) * force[-1] / (pt.mass * Omega[-1] ** 2), rel=0.01)
    # heave only: the RSS over the four equal z paths, and the pitch torque adds nothing vertical
    np.testing.assert_allclose(res.mount_force[0, :, :, :2].sum(axis=1), 0.0, atol=1e-9 * abs(Fz).max())
    p2 = (np.abs(res.mount_force[0]) ** 2).sum(axis=(1, 2)) * 0.01 ** 2
    np.testing.assert_allclose(res.spl[0], 10 * np.log10(p2 / 20e-6 ** 2), rtol=1e-12)


def test_coherent_sum_with_phases_is_never_above_the_magnitude_sum(tmp_path):
    model = EngineTwoMountsRod()
    names = [f"{m.name}_{a}" for m in model.layout.mounts for a in "xyz"]
    header = "frequency_hz," + ",".join(names) + "," + ",".join(n + "_phase_deg" for n in names)
    rows = [header] + [f"{f:g}," + ",".join("0.01" for _ in names) + "," + ",".join("0" for _ in names)
                       for f in (40, 220)]
    (tmp_path / "tfa.csv").write_text("\n".join(rows) + "\n")
    coherent = EngineTwoMountsRod(EngineSuspensionParameters(acoustic_transfer_file=str(tmp_path / "tfa.csv")))
    assert coherent.transfer.coherent
    x = model.space.reference
    res = run_up_response(coherent.layout, coherent.powertrain, coherent.local_stiffness(x), np.array([3000.0]),
                          coherent.transfer, dynamic_factor=1.8, loss_factor=0.1)
    p_coherent = 20e-6 * 10 ** (res.spl[0, 0] / 20)
    assert p_coherent <= 0.01 * np.abs(res.mount_force[0, 0]).sum() * (1 + 1e-12)
    assert p_coherent == pytest.approx(0.01 * abs(res.mount_force[0, 0].sum()), rel=1e-9)


def test_softer_mounts_lower_the_noise_stiffer_mounts_meet_the_displacement_limits():
    model = EngineTwoMountsRod()
    defaults = model.study_defaults()
    names = model.index_names
    ref = model.space.reference
    X = np.vstack([ref, 0.6 * ref, 1.6 * ref])
    X = np.clip(X, model.space.lower, model.space.upper)
    ev = model.evaluate_all(X)
    assert ev.ok.all()
    spl = ev.Y[:, [names.index("run_up.spl_mean"), names.index("run_up.spl_peak")]]
    assert (spl[1] < spl[0] - 2.0).all() and (spl[2] > spl[0] + 2.0).all()
    limits = {n: lim for n, (lim, _) in defaults["constraints"].items()}
    violated = [{n for n, lim in limits.items() if abs(ev.Y[i, names.index(n)]) > lim} for i in range(3)]
    assert violated[0] == set()  # the reference meets every default limit
    assert violated[1]  # soft: some limit broken (the drive torque swings the powertrain)
    assert violated[2] == set()  # stiff: every limit met
    # displacement grows as the mounts soften
    third = names.index("third_gear.rotation_y")
    assert ev.Y[1, third] < ev.Y[0, third] < ev.Y[2, third] < 0


@pytest.mark.parametrize("cls, n_vars, n_disp", [(EngineThreeMounts, 9, 48), (EngineTwoMountsRod, 7, 40),
                                                  (EngineThreeMountsRod, 10, 52)])
def test_layouts_have_the_variables_and_constraints_of_tab_8(cls, n_vars, n_disp):
    model = cls()
    assert len(model.space) == n_vars
    assert len(model.study_defaults()["constraints"]) == n_disp
    assert set(model.study_defaults()["objectives"]) <= set(model.index_names)
    assert len(model.index_names) == n_disp + 3
    assert all(v.unit == "N/mm" and v.scale == 1000.0 for v in model.space)


def test_check_model_passes_and_the_model_is_deterministic():
    from chassisopt.simulate import check_model

    passed = check_model(EngineThreeMountsRod(), n=3)
    assert "names" in passed


def test_a_layout_that_leaves_a_motion_free_gives_failed_rows():
    line = Layout("collinear", tuple(Mount(name, (0.0, y, 0.0), (100.0, 100.0, 200.0)) for name, y in
                                     (("engine_mount", -0.3), ("rear_mount", 0.0), ("transaxle_mount", 0.3))))
    model = EngineThreeMounts(EngineSuspensionParameters(layout=line, acoustic_transfer_file=""))
    ev = model.evaluate(model.space.reference, condition="braking")
    assert ev.status[0] == "failed" and "rigid-body motion" in ev.message[0]


def test_layout_and_powertrain_files_round_trip(tmp_path):
    (tmp_path / "layout.toml").write_text(
        '[[mount]]\nname = "engine_mount"\nkind = "mount"\nposition = [0.02, -0.33, 0.16]\n'
        'stiffness = [120.0, 150.0, 220.0]\n'
        '[[mount]]\nname = "transaxle_mount"\nposition = [-0.04, 0.36, 0.17]\nstiffness = [120.0, 150.0, 180.0]\n'
        '[[mount]]\nname = "torque_rod"\nkind = "rod"\nposition = [-0.28, 0.02, -0.22]\n'
        'stiffness = [250.0, 5.0, 5.0]\n')
    (tmp_path / "pt.toml").write_text("mass = 165.0\ninertia = [[7.0, 0.3, -0.4], [0.3, 4.6, 0.3], "
                                      "[-0.4, 0.3, 6.0]]\n")
    assert load_powertrain(tmp_path / "pt.toml") == Powertrain()
    layout = load_layout(tmp_path / "layout.toml")
    model = EngineTwoMountsRod(EngineSuspensionParameters(layout_file=str(tmp_path / "layout.toml"),
                                                          powertrain_file=str(tmp_path / "pt.toml")))
    ref = EngineTwoMountsRod()
    strip = [(m.name, m.kind, m.position, m.stiffness, m.orientation) for m in ref.layout.mounts]
    assert [(m.name, m.kind, m.position, m.stiffness, m.orientation) for m in model.layout.mounts] == strip
    assert layout.n_mounts == 3
    np.testing.assert_array_equal(model.evaluate_all(model.space.reference).Y, ref.evaluate_all(ref.space.reference).Y)
    (tmp_path / "car.toml").write_text("body_mass = 1100.0\nfeet_x = 0.5\n")
    heavier = EngineTwoMountsRod(EngineSuspensionParameters(vehicle_file=str(tmp_path / "car.toml")))
    assert heavier.parameter_set.vehicle == LinearVehicle(body_mass=1100.0, feet_x=0.5)
    assert heavier.evaluate(heavier.space.reference, condition="uneven_road").Y[0, 0] != \
        ref.evaluate(ref.space.reference, condition="uneven_road").Y[0, 0]
    (tmp_path / "bad.toml").write_text('[[mount]]\nname = "a"\nposition = [0, 0, 0]\nstiffnes = [1, 1, 1]\n')
    with pytest.raises(ConfigError, match="stiffnes"):
        load_layout(tmp_path / "bad.toml")


@pytest.mark.parametrize("change, match", [
    ({"inertia": ((7.0, -9.0, 0.0), (-9.0, 4.6, 0.0), (0.0, 0.0, 6.0))}, "principal moments"),
    ({"mass": -1.0}, "mass"),
    ({"crank_radius": 0.2}, "crank_radius"),
])
def test_bad_powertrain_data_is_a_one_line_error(change, match):
    with pytest.raises(ConfigError, match=match):
        Powertrain(**change)


def test_bad_mount_and_parameters_name_the_field():
    with pytest.raises(ConfigError, match="stiffness"):
        Mount("m", (0, 0, 0), (100, -1, 100))
    with pytest.raises(ConfigError, match="loss_factor"):
        EngineSuspensionParameters(loss_factor=float("nan"))
    # the shipped transfer functions know the reference mounts only
    odd = Layout("odd", (Mount("engine_mount", (0, -0.3, 0), (1, 1, 1)), Mount("sump_mount", (0, 0.3, 0), (1, 1, 1))))
    with pytest.raises(ConfigError, match="no column 'sump_mount_x'"):
        EngineThreeMounts(EngineSuspensionParameters(layout=odd))


def test_static_deflections_are_local_axes():
    # a mount turned 90 deg about z: its local x is the vehicle y
    layout = Layout("turned", (Mount("a", (0.0, 0.3, 0.0), (100.0, 200.0, 300.0), (0.0, 0.0, 90.0)),
                               Mount("b", (0.0, -0.3, 0.0), (100.0, 200.0, 300.0)),
                               Mount("c", (0.3, 0.0, 0.1), (100.0, 200.0, 300.0))))
    d = mount_deflections(layout, np.array([[0.0, 1e-3, 0.0, 0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(d[0, 0], [1e-3, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(d[0, 1], [0.0, 1e-3, 0.0], atol=1e-15)


def test_fast_frequency_responses_equal_the_direct_6x6_solves():
    model = EngineThreeMountsRod()
    rng = np.random.default_rng(7)
    X = model.space.from_unit(rng.random((3, len(model.space))))
    p = model.parameter_set
    # run-up: direct complex solve of (K* - Ω² M) q = f per frequency
    rpm = np.array([1500.0, 2400.0, 6000.0])
    k = model.local_stiffness(X)
    res = run_up_response(model.layout, model.powertrain, k, rpm, model.transfer,
                          dynamic_factor=p.dynamic_factor_noise, loss_factor=p.loss_factor)
    Kc = stiffness_matrix(model.layout, p.dynamic_factor_noise * (1 + 1j * p.loss_factor) * k)
    force, torque = second_order_excitation(model.powertrain, rpm)
    pt = model.powertrain
    for n in range(3):
        for i, r in enumerate(rpm):
            f = np.concatenate([force[i] * np.array(pt.cylinder_axis),
                                force[i] * np.cross(pt.crank_centre, pt.cylinder_axis)
                                + torque[i] * np.array(pt.crank_axis)])
            q = scipy.linalg.solve(Kc[n] - (2 * np.pi * r / 30) ** 2 * pt.mass_matrix, f)
            d = np.array([np.array(m.position) for m in model.layout.mounts])
            disp = q[:3][None] + np.cross(q[3:][None], d)
            Kv = model.layout.rotations @ (k[n][:, :, None] * p.dynamic_factor_noise * (1 + 1j * p.loss_factor)
                                           * np.swapaxes(model.layout.rotations, 1, 2))
            np.testing.assert_allclose(res.mount_force[n, i], np.einsum("mij,mj->mi", Kv, disp), rtol=1e-9)
    # uneven road: the full 6x6 system per frequency with a general complex mount block
    v = LinearVehicle()
    Km = np.array([[[3e5 + 3e4j, -2e4 + 1e3j], [-2e4 + 1e3j, 9e3 + 8e2j]]])
    f = np.array([5.0, 9.0, 13.5, 20.0])
    T = feet_transmissibility(v, 165.0, 4.6, Km, f)[0]
    a, b, xp = v.front_axle_distance, v.rear_axle_distance, v.powertrain_x
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        Z = np.zeros((6, 6), complex)
        for vec, kk, c in (([1, -a, 0, 0, -1, 0], v.front_spring_stiffness, v.front_damping),
                           ([1, b, 0, 0, 0, -1], v.rear_spring_stiffness, v.rear_damping)):
            e = np.array(vec, float)
            Z += (kk + 1j * w * c) * np.outer(e, e)
        G = np.array([[-1, xp, 1, 0, 0, 0], [0, -1, 0, 1, 0, 0]], float)
        Z += G.T @ Km[0] @ G
        Z[4, 4] += v.front_tyre_stiffness
        Z[5, 5] += v.rear_tyre_stiffness
        Z -= w ** 2 * np.diag([v.body_mass, v.body_pitch_inertia, 165.0, 4.6, v.front_unsprung_mass,
                               v.rear_unsprung_mass])
        rhs = np.zeros(6, complex)
        rhs[4] = v.front_tyre_stiffness
        q = scipy.linalg.solve(Z, rhs)
        assert T[i] == pytest.approx(abs(q[0] - v.feet_x * q[1]), rel=1e-9)


@pytest.mark.parametrize("name, n_constraints", [("engine_three_mounts", 48), ("engine_two_mounts_rod", 40),
                                                 ("engine_three_mounts_rod", 52)])
def test_examples_are_the_init_templates_and_validate(name, n_constraints):
    from chassisopt.studyfile import load_study_file
    from chassisopt.templates import study_template

    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.toml"
    # the layout comparison of the user guide was measured with the seed's one-shot procedure
    assert path.read_text() == study_template(name, name=name, infill=0, method="sample")
    spec = load_study_file(path)
    assert len(spec.constraints) == n_constraints and len(spec.objectives) == 3
    assert spec.reduce.threshold == 1.0 and spec.doe.n == 1024 and spec.verify.max_designs == 200


def test_guide_engine_example_runs(capsys):
    from test_readme import _python_blocks, guide_page

    blocks = _python_blocks(guide_page("engine"), "# The engine suspension")
    assert len(blocks) == 1
    exec(compile(blocks[0], "docs/guide/engine.md", "exec"), {})
    out = capsys.readouterr().out
    assert "tra_roll_pct" in out and "third_gear" in out and "run_up.spl_mean" in out


def test_mass_controlled_mount_force_is_flat_with_rpm_and_proportional_to_stiffness():
    # docs/physics.md §4.6: above the rigid-body modes F ≈ K* F2 / (m Ω²), F2 ∝ ω²: flat with rpm, ∝ stiffness
    model = EngineTwoMountsRod()
    rpm = np.linspace(3000.0, 6000.0, 7)
    k = model.local_stiffness(model.space.reference)
    forces = []
    for scale in (1.0, 2.0):
        res = run_up_response(model.layout, model.powertrain, scale * k, rpm, model.transfer,
                              dynamic_factor=1.5, loss_factor=0.1, gas=False)
        forces.append(np.abs(res.mount_force[0, :, 0, 2]))  # engine-side mount, vertical
    assert forces[0].max() / forces[0].min() < 1.05
    np.testing.assert_allclose(forces[1] / forces[0], 2.0, rtol=0.12)
    # the same set and factor give the 22-25 N of docs/physics.md §4.6 at the engine-side mount
    assert 20.0 < forces[0].mean() < 26.0


def test_a_missing_data_file_names_the_study_file_field(tmp_path):
    from typer.testing import CliRunner

    from chassisopt.cli import app

    text = (Path(__file__).resolve().parents[1] / "examples" / "engine_two_mounts_rod.toml").read_text()
    (tmp_path / "study.toml").write_text(text.replace('# layout_file = ""', 'layout_file = "nope.toml"'))
    result = CliRunner().invoke(app, ["validate", str(tmp_path / "study.toml")])
    assert result.exit_code == 2
    assert "model.parameters.layout_file: layout file nope.toml: no such file" in result.output
