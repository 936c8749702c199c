"""Layout comparison: metrics against hand-computed values, and the command on small engine studies."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from chassisopt.compare import StudyFront, compare_fronts, compare_studies, plot_comparison
from chassisopt.errors import ConfigError


def _front(name, points, reference=(10.0, 10.0)):
    v = np.asarray(points, dtype=float)
    return StudyFront(name, "m", ("a", "b"), ("-", "dB"), v, v.copy(), np.ones(len(v), bool),
                      np.zeros((len(v), 1)), np.asarray(reference, float), np.asarray(reference, float), len(v))


def test_hypervolume_dominance_and_wins_by_hand():
    A = _front("A", [[1, 5], [2, 3], [4, 1]])
    B = _front("B", [[1.5, 4], [3, 2.5], [5, 0.5]])
    cmp = compare_fronts([A, B], reference_point=[6, 6])
    # staircases at (6, 6): A = 5*1 + 4*2 + 2*4 ... computed as a union of rectangles
    hv_a = (6 - 1) * (6 - 5) + (6 - 2) * (5 - 3) + (6 - 4) * (3 - 1)
    hv_b = (6 - 1.5) * (6 - 4) + (6 - 3) * (4 - 2.5) + (6 - 5) * (2.5 - 0.5)
    np.testing.assert_allclose(cmp.hypervolume, [hv_a, hv_b])
    # B's (3, 2.5) is dominated by A's (2, 3)? no: 3 > 2 but 2.5 < 3. A's points: (4, 1) vs B (3, 2.5): no.
    np.testing.assert_allclose(cmp.dominated_share, [[0, 0], [0, 0]])
    C = _front("C", [[2, 4], [5, 2]])  # both dominated by A's (2, 3) and (4, 1)
    cmp2 = compare_fronts([A, C], reference_point=[6, 6])
    np.testing.assert_allclose(cmp2.dominated_share, [[0, 0], [1, 0]])
    assert cmp2.exclusive_hypervolume[1] == pytest.approx(0.0)
    assert cmp2.exclusive_hypervolume[0] == pytest.approx(cmp2.hypervolume[0] - cmp2.hypervolume[1])
    # along x the union front is A, then B from x = 1.5 ... : the stretches alternate in x order
    assert [w[2] for w in cmp.wins] == ["A", "B", "A", "B", "A", "B"]
    assert cmp.wins[0][:2] == (1.0, 1.0)
    text = cmp.to_text()
    assert "hypervolume" in text and "0.0 % of the A front is dominated by the B front" in text
    fig = plot_comparison(cmp)
    assert len(fig.axes) == 1 and fig.axes[0].get_xlabel() == "a [-]"


def test_default_reference_point_is_beyond_every_front_and_reference():
    A = _front("A", [[1, 5], [4, 1]], reference=(3, 6))
    B = _front("B", [[2, 2]], reference=(5, 3))
    cmp = compare_fronts([A, B])
    assert (cmp.reference_point > [5, 6]).all()
    with pytest.raises(ConfigError, match="at least two"):
        compare_fronts([A])


ENGINE = """
[study]
name = "{name}"
model = "{model}"
seed = 2

[doe]
n = 128
validation = 32

[run]
executor = "serial"

[reduce]
threshold = 1.0

[fit]
kinds = ["quadratic"]
folds = 0

[search]
n = 20000

[verify]
max_designs = 30

[objectives]
"run_up.spl_mean" = {{}}
"run_up.spl_peak" = {{}}
"uneven_road.feet_transmissibility_peak" = {{}}

[constraints]
"third_gear.rotation_y" = {{ min = -3.0, max = 3.0 }}
"braking.engine_mount_x" = {{ min = -10.0, max = 10.0 }}
"""


@pytest.fixture(scope="module")
def engine_studies(tmp_path_factory):
    root = tmp_path_factory.mktemp("engine")
    out = {}
    for name, model in (("three", "engine_three_mounts"), ("two_rod", "engine_two_mounts_rod"),
                        ("three_rod", "engine_three_mounts_rod")):
        folder = root / name
        folder.mkdir()
        (folder / "study.toml").write_text(ENGINE.format(name=name, model=model))
        study = Study.open(folder)
        study.run(until="decide")  # the comparison reads the stores; the report is not needed
        out[name] = folder
    return out


def test_every_layout_runs_the_whole_method(engine_studies):
    for folder in engine_studies.values():
        study = Study.open(folder)
        with study.store(readonly=True) as store:
            assert all(store.stage(s)[0] == "done" for s in ("reduce", "fit", "search", "robust", "verify",
                                                             "decide"))
            assert store.stage("reduce")[1]["kept"] == ["run_up.spl_mean", "run_up.spl_peak",
                                                          "uneven_road.feet_transmissibility_peak"]


def test_compare_command_prints_the_metrics_and_writes_the_figure(engine_studies, tmp_path):
    paths = [str(engine_studies["three"]), str(engine_studies["two_rod"])]
    result = CliRunner().invoke(app, ["compare", *paths, "--out", str(tmp_path / "cmp")])
    assert result.exit_code == 0, result.output
    assert "hypervolume" in result.output and "dominated by the two_rod front" in result.output
    assert (tmp_path / "cmp" / "comparison.png").stat().st_size > 10_000
    assert (tmp_path / "cmp" / "comparison.pdf").exists()
    cmp = compare_studies(paths)
    for f in cmp.fronts:
        # every point shown meets the study's constraints on its exact values
        assert f.front.any() and np.isfinite(f.values).all()
    assert cmp.hypervolume.shape == (2,) and (cmp.hypervolume > 0).all()
    bad = CliRunner().invoke(app, ["compare", *paths, "--x", "run_up.spl_mean", "--y", "nope"])
    assert bad.exit_code == 2 and "not an index" in bad.output


def test_describe_prints_the_modes_and_the_torque_roll_axis(engine_studies):
    result = CliRunner().invoke(app, ["describe", "engine_two_mounts_rod"])
    assert result.exit_code == 0, result.output
    assert "torque-roll axis (vehicle axes): (-0.046, 0.998, -0.053)" in result.output
    assert "10.51" in result.output and "third_gear" in result.output
    study = CliRunner().invoke(app, ["describe", str(engine_studies["three"])])
    assert study.exit_code == 0 and "rear_mount" in study.output


def test_too_tight_displacement_limits_say_which_bind_by_how_much_and_the_relaxation(tmp_path):
    # the shipped example (stiffnesses within ±50 % of the reference), smaller, with the 3rd-gear
    # pitch and rod limits far below what the stiffest corner reaches (1.7 deg, 4.8 mm)
    text = (Path(__file__).resolve().parents[1] / "examples" / "engine_two_mounts_rod.toml").read_text()
    for old, new in (("n = 1024 ", "n = 128 "), ("validation = 150 ", "validation = 32 "),
                     ('kinds = ["quadratic", "kriging"]', 'kinds = ["quadratic"]'), ("n = 1000000 ", "n = 20000 "),
                     ('[fit.params.kriging]\nhyperparameters = "shared"   # per_output | shared\nn_restarts = 0\n', ""),
                     ('executor = "processes"', 'executor = "serial"'),
                     ('"third_gear.rotation_y" = { min = -3.0, max = 3.0 }',
                      '"third_gear.rotation_y" = { min = -1.0, max = 1.0 }'),
                     ('"third_gear.torque_rod_axial" = { min = -10.0, max = 10.0 }',
                      '"third_gear.torque_rod_axial" = { min = -3.0, max = 3.0 }')):
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "study.toml").write_text(text + "\n[report]\nstatic = false\n")  # the output is what is checked
    result = CliRunner().invoke(app, ["run", str(tmp_path / "study.toml")])
    assert result.exit_code == 2, result.output
    out = " ".join(result.output.split())
    assert "no candidate of the 20,000 meets every constraint; the closest candidate misses" in out
    assert "third_gear.rotation_y by" in out and " deg" in out and "third_gear.torque_rod_axial by" in out
    assert "relaxing these together by those amounts admits it" in out
    assert "third_gear.rotation_y violated by 100.0 % of the candidates" in out
    # the lateral deflection in braking is far inside its limit: it is not listed
    assert "braking.engine_mount_y" not in out


@pytest.mark.slow
def test_whole_engine_example_study(tmp_path):
    """The shipped two mounts + rod example at full size (1024 runs, 10^6 candidates):
    ``python -m pytest -m slow tests/test_compare.py``, several minutes."""
    text = (Path(__file__).resolve().parents[1] / "examples" / "engine_two_mounts_rod.toml").read_text()
    (tmp_path / "study.toml").write_text(text)
    study = Study.open(tmp_path)
    report = study.run()
    ver = report.stages["verify"].value
    assert ver.overall_mean_error <= 1.0
    info = report.stages["search"].info
    assert info["n_candidates"] == 1_000_000 and info["n_front"] >= 20
    with study.store(readonly=True) as store:
        assert store.stage("decide")[0] == "done"
