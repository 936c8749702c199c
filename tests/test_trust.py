"""A study folder is data, not code, until the user runs it.

Its module writes a marker file on import. Every command that only reads a study leaves no
marker; ``run`` imports it, after saying in one line which code it runs.
"""

import sys

import pytest
from typer.testing import CliRunner

from chassisopt.cli import app
from conftest import write_study

MODULE = '''
from pathlib import Path
Path(__file__).with_name("IMPORTED").write_text("the study's module was imported")
print("the study's module is being imported")

import numpy as np


def evaluate(X):
    return np.column_stack([X[:, 0] ** 2 + X[:, 1], (X[:, 0] - 1.0) ** 2 - X[:, 1]])
'''

STUDY = """
[study]
name = "trust"
model = "python:sent_model:evaluate"
seed = 2

[variables.u]
lower = 0.0
upper = 2.0
[variables.v]
lower = -1.0
upper = 1.0

[indexes.f1]
[indexes.f2]

[doe]
n = 16
validation = 4

[fit]
kinds = ["linear", "quadratic"]
folds = 0

[search]
n = 2000

[verify]
max_designs = 4

[run]
executor = "serial"
"""


@pytest.fixture(scope="module")
def sent(tmp_path_factory):
    """A study folder as someone sends it: its model module, the study file, and its results."""
    folder = tmp_path_factory.mktemp("sent")
    (folder / "sent_model.py").write_text(MODULE)
    write_study(folder, STUDY)
    result = CliRunner().invoke(app, ["run", str(folder)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].startswith("runs code from the study folder: the Python model python:sent_model:evaluate")
    assert "the study's module is being imported" in lines[1:]  # named first, imported after
    assert (folder / "IMPORTED").exists()
    (folder / "IMPORTED").unlink()
    return folder


@pytest.mark.parametrize("command", [["validate"], ["status"], ["export"], ["export", "--all"], ["describe"],
                                     ["report"]])
def test_commands_that_only_read_never_import_the_study_folders_code(sent, command, tmp_path):
    extra = ["--output", str(tmp_path / "out")] if command[0] == "export" else []
    result = CliRunner().invoke(app, [command[0], str(sent), *command[1:], *extra])
    assert result.exit_code == 0, result.output
    assert not (sent / "IMPORTED").exists(), command


def test_the_dashboard_state_and_the_report_reader_never_import_it(sent):
    from chassisopt.dashboard.state import DashboardState
    from chassisopt.report import open_study, query

    with open_study(sent) as r:
        assert len(query.front(r)) > 0 and query.improvement(r) is not None
    state = DashboardState(sent / "study.toml")
    assert state.explore() is not None
    assert not (sent / "IMPORTED").exists()


def test_a_changed_module_is_said_before_the_run(sent):
    (sent / "sent_model.py").write_text(MODULE + "\n# edited\n")
    result = CliRunner().invoke(app, ["run", str(sent)])
    assert result.exit_code == 0, result.output
    assert "the study folder's code changed since its results were stored" in result.output


def test_an_output_parser_outside_the_study_folder_is_refused(tmp_path):
    from chassisopt.errors import StudyFileError
    from chassisopt.study import Study

    study_text = f'''
[study]
name = "b"
model = "batch"
[variables.k]
lower = 1.0
upper = 2.0
[model.batch]
command = ["{__import__("sys").executable}", "solver.py"]
[model.batch.outputs.summary]
file = "out.py"
format = "python"
function = "runpy:run_path"
[model.batch.conditions.c]
[model.batch.indexes.x]
signal = "x"
function = "max"
'''
    write_study(tmp_path, study_text)
    (tmp_path / "solver.py").write_text("")
    with pytest.raises(StudyFileError, match=r"model.batch.outputs.summary.function.*'runpy:run_path': an output "
                                             r"parser must be a function of a module in the study folder"):
        Study.open(tmp_path)



@pytest.mark.parametrize("command", [["screen", "--out"], ["verify", "--force"]])
def test_commands_that_run_its_code_name_it_before_importing_it(sent, command, tmp_path):
    # a module name of its own: one imported before in this process would not run again
    module = f"sent_model_{command[0]}"
    (tmp_path / f"{module}.py").write_text(MODULE)
    (tmp_path / "study.toml").write_text((sent / "study.toml").read_text().replace("sent_model", module))
    if command[0] == "verify":
        assert CliRunner().invoke(app, ["run", str(tmp_path)]).exit_code == 0
        sys.modules.pop(module)
    extra = [str(tmp_path / "screening")] if command[0] == "screen" else []
    result = CliRunner().invoke(app, [command[0], str(tmp_path), *command[1:], *extra])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].startswith(f"runs code from the study folder: the Python model python:{module}:evaluate")
    assert "the study's module is being imported" in lines[1:]
