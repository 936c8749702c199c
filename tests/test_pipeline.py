"""The whole method through the study and the command, against known answers."""

import numpy as np
import pytest
from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from chassisopt.pareto import igd
from chassisopt.problems import LinearQuarterCar

LQC = """
[study]
name = "lqc"
model = "linear_quarter_car"
seed = 4

[doe]
n = 128
validation = 32

[run]
executor = "serial"

[fit]
kinds = ["quadratic", "kriging"]
folds = 0

[search]
n = 100000

[verify]
max_designs = 120
improving_share = 0.0          # cover the whole front: it is compared with the exact one

[report]
static = false                 # the report's own tests draw the static figures
{extra}
"""


@pytest.fixture(scope="module")
def lqc(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lqc")
    (folder / "study.toml").write_text(LQC.format(extra=""))
    study = Study.open(folder)
    report = study.run()
    return study, report


def test_verified_front_of_the_linear_quarter_car_is_within_1_percent_of_the_exact_front(lqc):
    study, report = lqc
    assert report.stages["verify"].computed
    ver = report.stages["verify"].value
    with np.load(study.artifacts / "verify.npz") as z:
        F = z["Y_exact"][z["front"]]
    _, exact = LinearQuarterCar().exact_front(301)
    assert igd(F, exact, normalise=True) <= 0.01
    assert ver.overall_mean_error <= 2.0 and ver.overall_max_error <= 5.0
    assert ver.still_nondominated >= 0.9


def test_each_stage_command_loads_its_stored_result(lqc):
    study, _ = lqc
    with study.store(readonly=True) as store:
        before = {name: store.stage(name) for name in ("reduce", "fit", "search", "robust", "verify", "decide")}
    for name in before:
        result = CliRunner().invoke(app, [name, str(study.path)])
        assert result.exit_code == 0, result.output
    with study.store(readonly=True) as store:
        after = {name: store.stage(name) for name in before}
    assert after == before  # nothing recomputed
    out = CliRunner().invoke(app, ["decide", str(study.path)]).output
    assert "better than the reference in" in out and "mean Δ%" in out


def test_a_changed_section_reruns_its_stage_and_the_ones_after(lqc, tmp_path):
    study, _ = lqc
    with study.store(readonly=True) as store:
        fit_before = store.stage("fit")
        search_before = store.stage("search")
    path = study.folder / "study.toml"
    path.write_text(LQC.format(extra="").replace("n = 100000", "n = 50000"))
    changed = Study.open(path)
    with pytest.raises(Exception, match="needs stage 'search' first"):
        changed.run_stage("verify")
    changed.run_stage("search")
    with changed.store(readonly=True) as store:
        assert store.stage("fit") == fit_before
        assert store.stage("search")[1]["n_candidates"] == 50000 != search_before[1]["n_candidates"]
    path.write_text(LQC.format(extra=""))


def test_infeasible_constraints_exit_2_and_say_which_bind(tmp_path):
    (tmp_path / "study.toml").write_text(
        LQC.format(extra='[constraints]\n"random_60.travel_rms" = { max = 0.001 }\n'))
    result = CliRunner().invoke(app, ["run", str(tmp_path / "study.toml")])
    assert result.exit_code == 2
    assert "random_60.travel_rms violated by 100.0 % of the candidates" in result.output
    assert "misses it by" in result.output


def test_verification_spends_a_share_on_designs_predicted_to_beat_the_reference(tmp_path):
    (tmp_path / "study.toml").write_text(LQC.format(extra="").replace("improving_share = 0.0", "improving_share = 0.5")
                                         .replace("n = 100000", "n = 20000").replace("max_designs = 120",
                                                                                      "max_designs = 40"))
    study = Study.open(tmp_path)
    study.run()
    with np.load(study.artifacts / "verify.npz") as z:
        Y = z["Y_exact"]
    roles, _, _, Y_all, _, _ = study.results()
    y_ref = Y_all[roles.index("reference")]
    assert ((Y <= y_ref).all(axis=1)).sum() >= 15  # most of the preferred half really is better


def test_too_few_runs_for_a_quadratic_says_how_many(tmp_path):
    text = LQC.format(extra="").replace("n = 128", "n = 4").replace("validation = 32", "validation = 8") \
        .replace('kinds = ["quadratic", "kriging"]', 'kinds = ["quadratic"]')
    (tmp_path / "study.toml").write_text(text)
    result = CliRunner().invoke(app, ["run", str(tmp_path / "study.toml")])
    assert result.exit_code == 2, result.output
    assert "quadratic" in result.output and "at least 6 runs" in result.output


NAN_MODEL = '''
import numpy as np

def evaluate(X):
    Y = np.column_stack([X[:, 0] + X[:, 1], X[:, 0] - 2 * X[:, 1]])
    Y[X[:, 0] > 0.8, 1] = np.nan     # the "simulation" fails for a fifth of the designs
    return Y
'''


def test_no_failed_row_enters_a_fit(tmp_path):
    (tmp_path / "nan_model.py").write_text(NAN_MODEL)
    (tmp_path / "study.toml").write_text("""
[study]
name = "nan"
model = "python:nan_model:evaluate"
[variables.a]
lower = 0.0
upper = 1.0
[variables.b]
lower = 0.0
upper = 1.0
[indexes.f]
[indexes.g]
[doe]
n = 64
validation = 16
[run]
executor = "serial"
[fit]
kinds = ["linear"]
folds = 0
""")
    study = Study.open(tmp_path)
    study.run(until="fit")
    roles, _, X, _, status, _ = study.results()
    n_ok = sum(r == "train" and s == "ok" for r, s in zip(roles, status))
    n_failed = sum(r == "train" and s == "invalid" for r, s in zip(roles, status))
    assert n_failed > 5
    with study.store(readonly=True) as store:
        info = store.stage("fit")[1]
    assert info["n_train"] == n_ok
    # a linear model fitted on the ok rows is exact: a NaN row would have broken it
    assert info["summary"]["linear"]["max_abs_err"] < 1e-8


SENSE_MODEL = '''
import numpy as np

def evaluate(X):
    return np.column_stack([X[:, 0] + X[:, 1] ** 2, (1 - X[:, 0]) + X[:, 1]])
'''

SENSE_STUDY = """
[study]
name = "sense"
model = "python:sense_model:evaluate"
[variables.a]
lower = 0.0
upper = 1.0
[variables.b]
lower = 0.0
upper = 1.0
[indexes.f]
sense = "{sense}"
[indexes.g]
[doe]
n = 32
validation = {validation}
[run]
executor = "serial"
[fit]
kinds = ["quadratic"]
folds = 0
[search]
n = 4096
[verify]
max_designs = {verify}
[report]
static = false
"""


def _sense_study(folder, sense="min", validation=8, verify=12):
    (folder / "sense_model.py").write_text(SENSE_MODEL)
    (folder / "study.toml").write_text(SENSE_STUDY.format(sense=sense, validation=validation, verify=verify))
    return Study.open(folder)


def test_rerun_stages_after_changes_and_keep_what_is_unchanged(tmp_path):
    study = _sense_study(tmp_path)
    study.run()
    with study.store(readonly=True) as store:
        train_evals = {k: v for k, v in ((e[0], e) for e in store.evaluations())}
        reduce_info = store.stage("reduce")[1]
    # fewer verified designs: the verify role is replaced whole, no stale rows
    study = _sense_study(tmp_path, verify=5)
    report = study.run()
    assert int(report.stages["verify"].value.ok.sum()) == 5 == report.stages["verify"].info["n_ok"]
    # a sense that comes from the model's index changes the objectives: reduce runs again
    study = _sense_study(tmp_path, sense="max", verify=5)
    study.run()
    with study.store(readonly=True) as store:
        assert store.stage("reduce")[1]["output"] != reduce_info["output"]
    # more validation designs: no restart needed, the training runs are kept
    study = _sense_study(tmp_path, sense="max", validation=12, verify=5)
    report = study.run()
    assert len(report.design.validation) == 12
    with study.store(readonly=True) as store:
        after = {e[0]: e for e in store.evaluations()}
    assert all(after[k] == v for k, v in train_evals.items() if k in after)


def test_until_doe_simulates_nothing(tmp_path):
    study = _sense_study(tmp_path)
    study.run(until="doe")
    assert study.status().finished == 0
