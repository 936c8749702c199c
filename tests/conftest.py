import os
import shutil
from pathlib import Path

import pytest

#: a skip whose reason starts so is an extra (or a system package) missing: CI fails on it
EXTRA_MISSING = "extra missing:"


def require(module: str, extra: str):
    """Import *module* or skip the test module, saying which extra installs it.

    Where the environment variable ``CI`` is set, a test skipped for a missing extra fails
    the run instead (:func:`pytest_sessionfinish`): CI installs every extra, so a skip
    there is a broken install, not a choice.
    """
    return pytest.importorskip(module, reason=f"{EXTRA_MISSING} {module} (pip install -e '.[{extra}]')")


_skipped_extras: list[str] = []


def pytest_runtest_logreport(report):
    if report.skipped and isinstance(report.longrepr, tuple) and EXTRA_MISSING in str(report.longrepr[2]):
        _skipped_extras.append(f"{report.nodeid}: {report.longrepr[2]}")


def pytest_collectreport(report):
    if report.skipped and EXTRA_MISSING in str(report.longrepr):
        _skipped_extras.append(f"{report.nodeid}: {report.longrepr}")


def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("CI") and _skipped_extras:
        for line in _skipped_extras:
            print(f"\nCI: test skipped for a missing extra: {line}")
        session.exitstatus = 1

MODELS = Path(__file__).parent / "models"


@pytest.fixture
def study_dir(tmp_path):
    """A fresh folder holding the test models, ready for a study file."""
    for f in MODELS.glob("*.py"):
        shutil.copy(f, tmp_path / f.name)
    return tmp_path


def small_quarter_car_text(name: str = "qc-small", constraints: str | None = None) -> str:
    """The quarter-car example at reduced size: 2 conditions, 32 + 16 runs, linear and quadratic
    surrogates, 20 000 candidates, 12 verified; *constraints* replaces the commented example line of
    the ``[constraints]`` table."""
    from chassisopt.templates import study_template

    text = study_template("quarter_car", name=name, n=32, validation=16, executor="serial",
                          candidates=20_000, verify=12, infill=0, method="sample")
    text = text.replace('conditions = ["cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120", '
                        '"rough_60"]', 'conditions = ["cleat_30", "pothole_40"]')
    text = text.replace('kinds = ["linear", "quadratic", "kriging", "neural"]', 'kinds = ["linear", "quadratic"]')
    text = text.replace("folds = 5", "folds = 0").replace('[fit.params.kriging]\nhyperparameters = "per_output"', "")
    if constraints is not None:
        text = text.replace('# "rough_60.travel_max" = { max = 0.1 }', constraints)
    return text


def write_study(folder: Path, text: str) -> Path:
    path = folder / "study.toml"
    path.write_text(text)
    return path


FAULTY_STUDY = """
[study]
name = "faults"
model = "python:faulty_model:evaluate"
seed = 3

[variables.selector]
lower = 0.0
upper = 1.0

[variables.x]
lower = -1.0
upper = 1.0

[indexes.y1]
unit = "m"
[indexes.y2]
unit = "N"

[doe]
n = 64
validation = 0

[run]
executor = "{executor}"
batch_size = 16
timeout = 1.5
workers = 2
"""

COUNTING_STUDY = """
[study]
name = "counting"
model = "python:counting_model:evaluate"
seed = 5

[model]
conditions = {conditions}

[variables.u]
lower = 0.0
upper = 2.0

[variables.v]
lower = -1.0
upper = 1.0

[indexes.f1]
[indexes.f2]

[doe]
n = {n}
validation = 8

[run]
executor = "{executor}"
batch_size = 4
workers = 2
"""
