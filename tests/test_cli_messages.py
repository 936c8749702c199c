"""What the commands say: aligned and complete listings, plurals, errors that name the user's file and
leave nothing behind, the right exit code for a changed study."""

from __future__ import annotations

from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app

from conftest import small_quarter_car_text, write_study


def test_describe_lists_every_index_aligned_and_the_study_seed(tmp_path):
    text = small_quarter_car_text("qc-describe").replace("seed = 1 ", "seed = 7 ")
    text = text.replace('conditions = ["cleat_30", "pothole_40"]', 'conditions = ["pothole_120", "rough_60"]')
    file = write_study(tmp_path, text)
    result = CliRunner().invoke(app, ["describe", str(file)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    model = Study.open(file, execute=False).model
    assert lines[0].endswith(f"2 running conditions, {len(model.index_names)} indexes")
    assert "  study seed 7 (the designs of experiments); rough road seed 0 ([model.parameters] road_seed)" in lines
    listed = [line.split()[1] for line in lines if line.startswith("  index ")]
    assert listed == list(model.index_names)
    # the descriptions start in one column, whatever the length of the condition's name
    conditions = [line for line in lines if line.startswith("  condition ")]
    assert len(conditions) == 2 and len({line.index(":") for line in conditions}) == 2  # names differ in length
    starts = {len(line) - len(line.split(":", 1)[1].lstrip()) for line in conditions}
    assert len(starts) == 1  # the descriptions start in one column


def test_one_running_condition_is_singular(tmp_path):
    text = small_quarter_car_text("qc-one").replace('conditions = ["cleat_30", "pothole_40"]',
                                                    'conditions = ["cleat_30"]')
    result = CliRunner().invoke(app, ["validate", str(write_study(tmp_path, text))])
    assert result.exit_code == 0, result.output
    assert " 1 running condition, " in result.output


def test_init_with_an_unreadable_reference_names_the_users_file_and_writes_nothing(tmp_path):
    notes = tmp_path / "notes.json"
    notes.write_text('{"spring": 1}')
    result = CliRunner().invoke(app, ["init", "quarter_car", str(tmp_path / "new"), "--reference", str(notes)])
    assert result.exit_code == 2, result.output
    assert result.output.startswith(f"error: {notes}: ") and "reference.toml" not in result.output
    assert not (tmp_path / "new").exists()


def test_report_of_a_study_not_run_leaves_no_folder(tmp_path):
    file = write_study(tmp_path, small_quarter_car_text("qc-not-run"))
    result = CliRunner().invoke(app, ["report", str(file)])
    assert result.exit_code == 1 and "run the study first" in result.output
    assert not (tmp_path / "report").exists()


def test_a_changed_design_of_experiments_is_bad_input_naming_this_folder(tmp_path):
    first = tmp_path / "first"
    first.mkdir()
    file = write_study(first, small_quarter_car_text("qc-changed"))
    assert CliRunner().invoke(app, ["run", str(file), "--until", "simulate"]).exit_code == 0
    # a copy of the study elsewhere, then a new design of experiments
    copy = tmp_path / "copy"
    copy.mkdir()
    (copy / "study.db").write_bytes((first / "study.db").read_bytes())
    (copy / "study.toml").write_text(file.read_text().replace("n = 32", "n = 40"))
    result = CliRunner().invoke(app, ["run", str(copy / "study.toml")])
    assert result.exit_code == 2, result.output
    assert f"error: {copy / 'study.db'}: was made with other variables" in result.output
    assert "--restart" in result.output and str(first) not in result.output
