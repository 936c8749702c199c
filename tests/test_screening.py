"""Screening of the design variables (chassisopt.screening, ``chassisopt screen``)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from chassisopt.errors import ConfigError, SimulationError
from chassisopt.screening import variable_sweep, write_screening

#: A Python function model with a closed-form answer: ``a`` moves y1 by -50 % / +50 % at its bounds (and y2 by
#: 0.0667 %), ``b`` moves y2 by -33.3 % / +33.3 %, ``dead`` moves nothing. ``fail_at`` makes chosen rows fail.
FUNCTION_MODEL = '''
import os

import numpy as np


def evaluate(X, condition):
    a, b, dead = X.T
    gain = {"slow": 1.0, "fast": 2.0}[condition]
    Y = np.column_stack([gain * (2.0 + a), 1.0 + 0.5 * b + 0.001 * a])
    fail = os.environ.get("SCREEN_FAIL")  # "condition:mode": rows with b at its upper bound fail
    if fail and fail.split(":")[0] == condition:
        bad = b > 1.99
        if fail.split(":")[1] == "raise" and bad.any():
            raise ValueError("solver diverged")
        Y[bad, 1] = np.nan
    return Y
'''

FUNCTION_STUDY = '''
[study]
name = "screen"
model = "python:screen_model:evaluate"
seed = 1

[model]
conditions = ["slow", "fast"]

[variables.a]
lower = -1.0
upper = 1.0
unit = "mm"

[variables.b]
lower = 0.0
upper = 2.0
unit = "N/mm"

[variables.dead]
lower = 0.0
upper = 10.0

[indexes.y1]
unit = "m/s^2"
[indexes.y2]
unit = "N"

[doe]
n = 16
validation = 0

[run]
executor = "serial"
'''


@pytest.fixture
def function_study(tmp_path) -> Path:
    (tmp_path / "screen_model.py").write_text(FUNCTION_MODEL)
    (tmp_path / "study.toml").write_text(FUNCTION_STUDY)
    return tmp_path


def _csv(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _screen(*args: str):
    return CliRunner().invoke(app, ["screen", *args])


# ----------------------------------------------------------------------------- the sweep

def test_function_model_changes_are_the_closed_form(function_study):
    """Signed changes at both bounds: (y(bound) - y(ref)) / |y(ref)|, per condition."""
    sweep = variable_sweep(Study.open(function_study).model)
    assert sweep.variables == ("a", "b", "dead")
    assert sweep.units == ("mm", "N/mm", "-")
    assert sweep.indexes == ("slow.y1", "slow.y2", "fast.y1", "fast.y2")
    assert sweep.index_units == ("m/s^2", "N", "m/s^2", "N")
    assert sweep.conditions == ("slow", "fast")
    np.testing.assert_array_equal(sweep.bounds, [[-1, 1], [0, 2], [0, 10]])
    np.testing.assert_allclose(sweep.reference, [2.0, 1.5, 4.0, 1.5])
    np.testing.assert_allclose(sweep.lower, [[-0.5, -0.001 / 1.5, -0.5, -0.001 / 1.5],
                                             [0, -1 / 3, 0, -1 / 3], [0, 0, 0, 0]], atol=1e-14)
    np.testing.assert_allclose(sweep.upper, [[0.5, 0.001 / 1.5, 0.5, 0.001 / 1.5],
                                             [0, 1 / 3, 0, 1 / 3], [0, 0, 0, 0]], atol=1e-14)
    best, where = sweep.largest()
    np.testing.assert_allclose(best, [0.5, 1 / 3, 0.0], atol=1e-14)
    assert where[:2] == ["slow.y1", "slow.y2"]
    assert sweep.inert(0.01) == ["dead"]
    row = sweep.summary(0.01)[1]
    assert row["index"] == "slow.y2" and row["passes"]
    assert row["at_lower_pct"] == pytest.approx(-100 / 3) and row["at_upper_pct"] == pytest.approx(100 / 3)


def test_threshold_changes_the_verdict(function_study):
    sweep = variable_sweep(Study.open(function_study).model)
    assert sweep.inert(0.0005) == ["dead"]  # 0.05 %: a's 0.0667 % on y2 would pass, its 50 % does anyway
    assert sweep.inert(0.33) == ["dead"]  # b moves y2 by 33.3 %
    assert sweep.inert(0.34) == ["b", "dead"]
    assert sweep.inert(0.51) == ["a", "b", "dead"]
    # the same through the command: the table's last column and the inert line follow --threshold
    result = _screen(str(function_study), "--threshold", "40")
    assert result.exit_code == 0, result.output
    assert "inert (move no index by 40 % or more): b, dead" in result.output
    assert [r["passes"] for r in sweep.summary(0.40)] == [True, False, False]


def test_named_variables_and_conditions_only(function_study):
    model = Study.open(function_study).model
    sweep = variable_sweep(model, conditions=["fast"], variables=["dead", "b"])
    assert sweep.variables == ("dead", "b") and sweep.indexes == ("fast.y1", "fast.y2")
    np.testing.assert_allclose(sweep.upper, [[0, 0], [0, 1 / 3]], atol=1e-14)
    with pytest.raises(ConfigError, match="'bb' is not a variable.*did you mean 'b'"):
        variable_sweep(model, variables=["bb"])
    with pytest.raises(ConfigError, match="no running condition 'fats'"):
        variable_sweep(model, conditions=["fats"])


def test_batches_give_the_same_sweep(function_study):
    model = Study.open(function_study).model
    one = variable_sweep(model)
    small = variable_sweep(model, batch_size=2)
    np.testing.assert_array_equal(one.lower, small.lower)
    np.testing.assert_array_equal(one.upper, small.upper)


@pytest.mark.parametrize("mode,why", [("nan", "invalid: python:screen_model:evaluate: fast.y2 is nan"),
                                      ("raise", "failed: ValueError: solver diverged")])
def test_a_failed_sweep_design_names_variable_bound_and_condition(function_study, monkeypatch, mode, why):
    monkeypatch.setenv("SCREEN_FAIL", f"fast:{mode}")
    model = Study.open(function_study).model
    with pytest.raises(SimulationError) as err:
        variable_sweep(model)
    msg = str(err.value)
    assert msg.startswith("variable_sweep: b at its upper bound 2 N/mm failed in condition 'fast': ")
    assert why in msg
    # the same row in the command: one line, exit code 1, nothing written
    result = _screen(str(function_study))
    assert result.exit_code == 1, result.output
    assert "error: variable_sweep: b at its upper bound 2 N/mm failed in condition 'fast'" in result.output
    assert "Traceback" not in result.output
    assert not (function_study / "screening.csv").exists()


def test_a_failed_reference_is_named(function_study, monkeypatch):
    """Every row fails in 'slow' when b's upper bound is its reference: the reference design is named first."""
    text = FUNCTION_STUDY.replace("[variables.b]\nlower = 0.0\nupper = 2.0", "[variables.b]\nlower = 0.0\n"
                                  "upper = 2.0\nreference = 2.0")
    (function_study / "study.toml").write_text(text)
    monkeypatch.setenv("SCREEN_FAIL", "slow:nan")
    with pytest.raises(SimulationError, match=r"the reference design failed in condition 'slow'.*\(\d+ more"):
        variable_sweep(Study.open(function_study).model)


# ----------------------------------------------------------------------------- the command

def test_function_model_dead_variable_is_reported_inert(function_study):
    study_file = function_study / "study.toml"
    before = study_file.read_bytes()
    result = _screen(str(function_study))
    assert result.exit_code == 0, result.output
    assert "inert (move no index by 1 % or more): dead" in result.output
    assert "[variables.dead]" in result.output and "columns from the function" in result.output
    rows = _csv(function_study / "screening.csv")
    assert len(rows) == 3 * 4
    dead = [r for r in rows if r["variable"] == "dead"]
    assert all(float(r["largest_change_pct"]) == 0.0 for r in dead)
    b_y2 = next(r for r in rows if r["variable"] == "b" and r["index"] == "fast.y2")
    assert float(b_y2["change_at_lower_pct"]) == pytest.approx(-100 / 3)
    assert float(b_y2["change_at_upper_pct"]) == pytest.approx(100 / 3)
    assert b_y2["unit"] == "N/mm" and b_y2["index_unit"] == "N" and float(b_y2["index_reference"]) == 1.5
    md = (function_study / "screening.md").read_text()
    assert "| `dead` | 0.00 % |" in md and md.count("| yes |") == 2 and md.count("| no |") == 1
    assert "Inert variables: `dead`." in md
    # read-only on the study
    assert study_file.read_bytes() == before
    assert not (function_study / "study.db").exists()


def test_screening_some_conditions_says_which_were_left_out(function_study):
    result = _screen(str(function_study), "--conditions", "slow")
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Swept in slow only: a variable inert there may move an index of fast" in text
    full = " ".join(_screen(str(function_study)).output.split())
    assert "Swept in" not in full


def test_quarter_car_study_screens_through_the_cli(tmp_path):
    """The built-in study screens as `run` would build it; the files hold the values the function returns."""
    folder = tmp_path / "qc"
    assert CliRunner().invoke(app, ["init", "quarter_car", str(folder)]).exit_code == 0
    before = (folder / "study.toml").read_bytes()
    # two of its conditions: the rough road alone takes most of a full screening's time
    result = _screen(str(folder), "--executor", "serial", "--conditions", "cleat_30",
                     "--conditions", "pothole_40")
    assert result.exit_code == 0, result.output
    study = Study.open(folder)
    sweep = variable_sweep(study.model, conditions=["cleat_30", "pothole_40"])
    rows = {(r["variable"], r["index"]): r for r in _csv(folder / "screening.csv")}
    assert len(rows) == len(study.space) * len(sweep.indexes) == len(study.space) * 2 * 3
    for i, v in enumerate(sweep.variables):
        for j, name in enumerate(sweep.indexes):
            r = rows[(v, name)]
            assert float(r["change_at_lower_pct"]) == pytest.approx(100 * sweep.lower[i, j], rel=1e-9, abs=1e-12)
            assert float(r["change_at_upper_pct"]) == pytest.approx(100 * sweep.upper[i, j], rel=1e-9, abs=1e-12)
            assert float(r["index_reference"]) == pytest.approx(sweep.reference[j], rel=1e-12)
    # the study's ranges, not the model's admissible ones
    spring = study.space["spring_stiffness"]
    assert float(rows[("spring_stiffness", "cleat_30.body_acc_pp")]["lower"]) == spring.lower
    md = (folder / "screening.md").read_text()
    for r in sweep.summary(0.01):
        assert f"| `{r['variable']}` |" in md
    full = _csv(folder / "screening.csv")
    inert = sorted({r["variable"] for r in full} - {r["variable"] for r in full
                                                     if float(r["largest_change_pct"]) >= 1.0})
    assert inert, "the quarter car's bump stop is not reached at the reference: its variables are inert"
    assert f"Inert variables: {', '.join(f'`{v}`' for v in study.space.names if v in inert)}." in md
    assert "Remove [variables." in result.output
    assert (folder / "study.toml").read_bytes() == before and not (folder / "study.db").exists()


def test_out_names_the_files(function_study, tmp_path):
    result = _screen(str(function_study / "study.toml"), "--conditions", "fast", "--out",
                     str(tmp_path / "out" / "spring.md"))
    assert result.exit_code == 0, result.output
    rows = _csv(tmp_path / "out" / "spring.csv")
    assert {r["index"] for r in rows} == {"fast.y1", "fast.y2"}
    assert (tmp_path / "out" / "spring.md").exists() and not (function_study / "screening.md").exists()
    csv_path, md_path = write_screening(variable_sweep(Study.open(function_study).model), tmp_path / "folder")
    assert csv_path == tmp_path / "folder" / "screening.csv" and md_path.name == "screening.md"


@pytest.mark.parametrize("args,message", [
    (["--threshold", "abc"], "error: --threshold: 'abc' is not a number"),
    (["--threshold", "0"], "error: --threshold: must be a positive number of percent, got '0'"),
    (["--threshold", "-1"], "error: --threshold: must be a positive number of percent, got '-1'"),
    (["--threshold", "nan"], "error: --threshold: must be a positive number of percent, got 'nan'"),
    (["--conditions", "slow,fats"], "error: --conditions: 'fats' is not a running condition"),
    (["--conditions", ","], "error: --conditions: ',' names no running condition"),
    (["--executor", "cloud"], "error: --executor: 'cloud' is not one of serial, processes, dask"),
])
def test_bad_arguments_exit_2_with_one_line(function_study, args, message):
    result = _screen(str(function_study), *args)
    out = result.output.strip()
    assert result.exit_code == 2, out
    assert len(out.splitlines()) == 1 and out.startswith(message), out


def test_a_study_that_does_not_validate_exits_2(function_study):
    path = function_study / "study.toml"
    path.write_text(FUNCTION_STUDY.replace("lower = 0.0\nupper = 10.0", "lower = 10.0\nupper = 0.0"))
    result = _screen(str(path))
    out = result.output.strip()
    assert result.exit_code == 2, out
    assert len(out.splitlines()) == 1 and out.startswith(f"error: {path}: variables.dead"), out
    assert "(10)" in out and not (function_study / "screening.csv").exists()


def test_batch_solver_study_screens_through_the_same_path(tmp_path):
    """A command-line solver model: the spring rate moves the natural frequency as sqrt(k) does."""
    from test_batch import write

    path = write(tmp_path, modes=("ok", "exit_nonzero"))
    result = _screen(str(path), "--conditions", "ok")
    assert result.exit_code == 0, result.output
    rows = {r["index"]: r for r in _csv(tmp_path / "screening.csv")}
    frequency = rows["ok.frequency"]  # reference 20 N/mm, bounds 10 and 40 N/mm
    assert float(frequency["change_at_lower_pct"]) == pytest.approx(100 * (np.sqrt(0.5) - 1), rel=1e-6)
    assert float(frequency["change_at_upper_pct"]) == pytest.approx(100 * (np.sqrt(2.0) - 1), rel=1e-6)
    assert "no inert variable" in result.output
    result = _screen(str(path), "--conditions", "exit_nonzero")
    assert result.exit_code == 1
    assert ("error: variable_sweep: the reference design failed in condition 'exit_nonzero': failed: "
            "batch:python/exit_nonzero: solver ended with exit code 3") in result.output
    assert "(2 more sweep designs failed)" in result.output


def test_removing_the_inert_tables_keeps_the_others_changes(tmp_path):
    """Variables whose tables are removed stay at their reference: the others sweep exactly as before.

    (An active variable is removed too, so a wrong fixed value would change the others' numbers.)
    """
    import re

    full, cut = tmp_path / "full", tmp_path / "cut"
    for folder in (full, cut):
        assert CliRunner().invoke(app, ["init", "quarter_car", str(folder)]).exit_code == 0
    text = (cut / "study.toml").read_text()
    text, n = re.subn(r"\[variables\.(bump_stop_engagement|damper_high_speed_ratio)\]\n(?:#.*\n)?(?:\w+ = .*\n)+", "", text)
    assert n == 2
    (cut / "study.toml").write_text(text)
    assert _screen(str(full), "--conditions", "cleat_30", "--executor", "serial").exit_code == 0
    result = _screen(str(cut), "--conditions", "cleat_30", "--executor", "serial")
    assert result.exit_code == 0, result.output
    assert "inert (move no index by 1 % or more): bump_stop_exponent" in result.output
    rows_full = {(r["variable"], r["index"]): r for r in _csv(full / "screening.csv")}
    rows_cut = _csv(cut / "screening.csv")
    assert {r["variable"] for r in rows_cut} == {"spring_stiffness", "bump_stop_exponent",
                                                 "damper_bump_low_speed_ratio", "damper_rebound_low_speed_ratio"}
    for r in rows_cut:
        same = rows_full[(r["variable"], r["index"])]
        assert r["change_at_lower_pct"] == same["change_at_lower_pct"]
        assert r["change_at_upper_pct"] == same["change_at_upper_pct"]
