"""FMU models: a quarter-car FMU compiled from C during the tests runs through a study and gives
the built-in quarter car's indexes; validation against modelDescription.xml; timeouts and failures.

The slow check of the rough road (ISO 2631 weighted RMS over 30 s) runs with
``python -m pytest tests/test_fmu.py -m slow``.
"""

import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from chassisopt import Study
from chassisopt.errors import StudyFileError
from chassisopt.simulate import DaskExecutor, ProcessExecutor, SerialExecutor
from chassisopt.vehicle.quarter_car import QuarterCar

sys.path.insert(0, str(Path(__file__).parent / "fixtures"))
from build_fmu import build_quarter_car_fmu  # noqa: E402

OBSTACLES = ("cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120")


from conftest import require
require("fmpy", "fmu")


@pytest.fixture(scope="session")
def fmu_file(tmp_path_factory):
    """The quarter-car FMU, compiled once per test session (needs gcc or cc)."""
    if not (os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no C compiler to build the test FMU")
    return build_quarter_car_fmu(tmp_path_factory.mktemp("fmu"))


@pytest.fixture(scope="session")
def fmu3_file(tmp_path_factory, fmu_file):
    """The same quarter car as an FMI 3.0 FMU."""
    return build_quarter_car_fmu(tmp_path_factory.mktemp("fmu3"), fmi_version="3.0")


def write_road(folder: Path, qc: QuarterCar, name: str) -> float:
    """The built-in model's effective road of *name* as the FMU's input table; returns its duration (s)."""
    road = qc._road(qc.condition(name))
    t = np.arange(len(road.height)) * road.h
    table = np.column_stack([t, road.height, road.rate, road.cos_beta])
    np.savetxt(folder / f"{name}.csv", table, delimiter=",", header="time,road_height,road_rate,road_cos_slope",
               comments="", fmt="%.17g")
    return road.duration


def quarter_car_study(folder: Path, fmu: Path, conditions=OBSTACLES, *, interface="co_simulation",
                      output_interval=2.5e-4, timeout=60.0, extra_conditions: str = "", n=2) -> Path:
    """A study of the FMU with the built-in quarter car's variables, conditions and indexes."""
    qc = QuarterCar()
    (folder / "quarter_car.fmu").write_bytes(fmu.read_bytes())
    variables = "".join(
        f"[variables.{v.name}]\nlower = {v.lower!r}\nupper = {v.upper!r}\nreference = {v.reference!r}\n"
        f"unit = \"{v.unit}\"\n\n" for v in qc.space)
    blocks = []
    for name in conditions:
        duration = write_road(folder, qc, name)
        discard = "discard = 3.0\n" if name.startswith("rough") else ""
        blocks.append(f"[model.fmu.conditions.{name}]\nstop_time = {duration!r}\ninputs = \"{name}.csv\"\n{discard}")
    obstacles = [c for c in conditions if not c.startswith("rough")] or ["none"]
    rough = [c for c in conditions if c.startswith("rough")] or ["none"]
    text = f"""
[study]
name = "fmu-quarter-car"
model = "fmu"
seed = 4

{variables}
[model]
conditions = {list(conditions)!r}

[model.fmu]
path = "quarter_car.fmu"
interface = "{interface}"
output_interval = {output_interval!r}
relative_tolerance = 1e-8
timeout = {timeout!r}
parameters = {{ internal_step = 2.5e-4 }}

[model.fmu.variables.spring_stiffness]
scale = 1000.0
[model.fmu.variables.bump_stop_engagement]
scale = 0.001
[model.fmu.variables.damper_bump_low_speed_ratio]
name = "damper_bump_low_speed"
scale = 1200.0
[model.fmu.variables.damper_rebound_low_speed_ratio]
name = "damper_rebound_low_speed"
scale = 3000.0
[model.fmu.variables.damper_high_speed_ratio]
scale = 0.35

{chr(10).join(blocks)}
{extra_conditions}

[model.fmu.indexes.body_acc_pp]
signal = "body_acc"
function = "pp"
unit = "m/s^2"
conditions = {obstacles!r}

[model.fmu.indexes.body_acc_weighted_rms]
signal = "body_acc"
function = "weighted_rms"
weighting = "Wk"
unit = "m/s^2"
conditions = {rough!r}

[model.fmu.indexes.tyre_force_rms]
signal = "tyre_force_dynamic"
function = "rms"
unit = "N"

[model.fmu.indexes.travel_max]
signal = "travel"
function = "abs_max"
unit = "m"

[doe]
n = {n}
validation = 0

[run]
executor = "processes"
workers = 2
"""
    text = text.replace("conditions = ['none']\n", "conditions = ['unused']\n")
    path = folder / "study.toml"
    path.write_text(text)
    return path


def _without_unused_indexes(path: Path) -> None:
    # an index whose conditions are all absent is dropped from the file
    text = path.read_text()
    for block in text.split("\n\n"):
        if "conditions = ['unused']" in block:
            text = text.replace(block, "")
    path.write_text(text)


def _builtin(X: np.ndarray, conditions) -> np.ndarray:
    qc = QuarterCar()
    return np.concatenate([qc.evaluate(X, condition=c).Y for c in conditions], axis=1)


@pytest.mark.parametrize("version, interface", [("2.0", "co_simulation"), ("2.0", "model_exchange"),
                                                ("3.0", "co_simulation"), ("3.0", "model_exchange")])
def test_fmu_study_gives_the_builtin_quarter_car_indexes_within_1_percent(tmp_path, fmu_file, fmu3_file, version,
                                                                          interface):
    # co-simulation: the FMU's own RK4, inputs interpolated through their derivatives (FMI 2.0) or held
    # over the 0.25 ms step (FMI 3.0); model exchange: FMPy's CVode (rtol 1e-8), inputs applied at
    # every evaluation
    conditions = ("cleat_30", "pothole_120")  # pothole_120: the worst agreement over 17 designs
    fmu = fmu_file if version == "2.0" else fmu3_file
    path = quarter_car_study(tmp_path, fmu, conditions, interface=interface)
    _without_unused_indexes(path)
    study = Study.open(path)
    assert study.model.model.fmi_type == {"co_simulation": "CoSimulation", "model_exchange": "ModelExchange"}[
        interface]
    assert study.model.index_names == tuple(f"{c}.{i}" for c in conditions
                                            for i in ("body_acc_pp", "tyre_force_rms", "travel_max"))
    # the FMU runs in its own worker process under either executor
    executor = ProcessExecutor(2) if (version, interface) == ("2.0", "co_simulation") else SerialExecutor()
    report = study.run(executor=executor, until="simulate")
    assert report.summary.by_status == {"ok": 3 * len(conditions)}
    _, _, X, Y, status, _ = study.results()
    assert status == ["ok"] * 3
    expected = _builtin(X, conditions)
    rel = np.abs(Y / expected - 1)
    assert rel.max() < 0.01, rel.max()
    # the comparison can fail: the indexes move with the design by far more than 1 %
    assert (np.ptp(expected, axis=0) / np.abs(expected).mean(axis=0)).min() > 0.05


@pytest.mark.slow
def test_rough_road_weighted_rms_matches_the_builtin_within_1_percent(tmp_path, fmu_file):
    path = quarter_car_study(tmp_path, fmu_file, conditions=("rough_60",), n=2)
    _without_unused_indexes(path)
    study = Study.open(path)
    study.run(executor=ProcessExecutor(2), until="simulate")
    _, _, X, Y, status, _ = study.results()
    assert status == ["ok"] * 3
    rel = np.abs(Y / _builtin(X, ("rough_60",)) - 1)
    assert rel.max() < 0.01, rel.max()


MISBEHAVING = """
[model.fmu.conditions.stall]
stop_time = 1.5
inputs = "cleat_30.csv"
parameters = {{ stall_time = 0.05 }}

[model.fmu.conditions.hang]
stop_time = 1.5
inputs = "cleat_30.csv"
parameters = {{ hang_time = 0.05 }}

[model.fmu.conditions.fail]
stop_time = 1.5
inputs = "cleat_30.csv"
parameters = {{ fail_time = {fail_time} }}

[model.fmu.conditions.crash]
stop_time = 1.5
inputs = "cleat_30.csv"
parameters = {{ crash_time = 0.1 }}

[model.fmu.conditions.short]
stop_time = 0.05
inputs = "cleat_30.csv"
"""


@pytest.fixture(scope="module")
def misbehaving(tmp_path_factory, fmu_file):
    folder = tmp_path_factory.mktemp("misbehaving")
    path = quarter_car_study(folder, fmu_file, conditions=("cleat_30",), timeout=0.5,
                             extra_conditions=MISBEHAVING.format(fail_time=0.3))
    text = path.read_text().replace("conditions = ['cleat_30']\n\n[model.fmu]", "[model.fmu]")
    path.write_text(text.replace("conditions = ['cleat_30']\n", "conditions = ['cleat_30', 'stall', 'hang', 'fail', 'crash', 'short']\n"))
    _without_unused_indexes(path)
    return Study.open(path)


def test_a_run_that_does_not_reach_its_stop_time_is_a_timeout(misbehaving):
    model = misbehaving.model
    ev = model.evaluate(model.space.reference, condition="stall")
    assert ev.status.tolist() == ["timeout"]
    assert np.isnan(ev.Y).all()
    assert "exceeded the time limit of 0.5 s at t = " in ev.message[0] and "of 1.5 s" in ev.message[0]
    reached = float(ev.message[0].split("at t = ")[1].split(" s")[0])
    assert 0.05 <= reached < 1.5  # a short series, recorded as a timeout, not as numbers


def test_an_fmu_that_hangs_in_native_code_is_killed(misbehaving):
    model = misbehaving.model
    ev = model.evaluate(model.space.reference, condition="hang")
    # how long the limit and the grace take is measured by benchmarks/bench_fmu.py
    assert ev.status.tolist() == ["timeout"]
    assert "worker process killed" in ev.message[0]
    # the next run gets a fresh worker and succeeds
    # (a 50 ms run: well inside the 0.5 s limit of this study even on a loaded machine)
    assert model.evaluate(model.space.reference, condition="short").status.tolist() == ["ok"]


def test_an_fmu_error_is_a_failed_row_with_the_fmi_message(misbehaving):
    model = misbehaving.model
    ev = model.evaluate(model.space.reference, condition="fail")
    assert ev.status.tolist() == ["failed"]
    assert ev.message[0].startswith("fmu:quarter_car.fmu/fail: ")
    assert "fmi2DoStep" in ev.message[0]


def test_an_fmu_that_crashes_takes_only_its_worker_with_it(misbehaving):
    model = misbehaving.model
    ev = model.evaluate(model.space.reference, condition="crash")
    assert ev.status.tolist() == ["failed"]
    assert "the FMU worker process died (signal 11" in ev.message[0]
    # (a 50 ms run: well inside the 0.5 s limit of this study even on a loaded machine)
    assert model.evaluate(model.space.reference, condition="short").status.tolist() == ["ok"]


def test_fmu_and_batch_models_run_on_dask(tmp_path, fmu_file):
    from dask.distributed import LocalCluster

    from test_batch import check_batch_study_on

    (tmp_path / "fmu").mkdir()
    (tmp_path / "batch").mkdir()
    path = quarter_car_study(tmp_path / "fmu", fmu_file, conditions=("pothole_40",))
    _without_unused_indexes(path)
    study = Study.open(path)
    # one cluster for both (each study connects to it by address, as to a remote scheduler)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=40) as cluster:
        study.run(executor=DaskExecutor(cluster.scheduler_address), until="simulate")
        _, _, X, Y, status, _ = study.results()
        assert status == ["ok"] * 3
        assert np.abs(Y / _builtin(X, ("pothole_40",)) - 1).max() < 0.01
        check_batch_study_on(tmp_path / "batch", DaskExecutor(cluster.scheduler_address))


def test_fmu_worker_dies_with_its_parent(tmp_path, fmu_file):
    # a worker must not outlive the process it serves, even one killed with SIGKILL
    path = quarter_car_study(tmp_path, fmu_file, conditions=("cleat_30",))
    _without_unused_indexes(path)
    script = textwrap.dedent(f"""
        import sys, time
        from chassisopt import Study
        s = Study.open({str(path)!r})
        s.model.evaluate(s.model.space.reference, condition="cleat_30")
        print(s.model.model._worker.proc.pid, flush=True)
        time.sleep(60)
    """)
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{worker}/stat") as fh:
                if fh.read().rsplit(")", 1)[1].split()[0] == "Z":
                    break
        except FileNotFoundError:
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"FMU worker {worker} survived its parent")


# -- validation against modelDescription.xml ------------------------------------------------------
@pytest.mark.parametrize("old, new, message", [
    ("[model.fmu.variables.damper_high_speed_ratio]\nscale = 0.35",
     "[model.fmu.variables.damper_high_speed_ratio]\nname = \"damper_high_speed_rati\"\nscale = 0.35",
     "design variable damper_high_speed_ratio -> 'damper_high_speed_rati' is not a variable of the FMU "
     "(did you mean 'damper_high_speed_ratio'?)"),
    ("[model.fmu.variables.spring_stiffness]\nscale = 1000.0",
     "[model.fmu.variables.spring_stiffness]\nname = \"body_acc\"\nscale = 1000.0",
     "'body_acc' is a output (continuous) variable of the FMU; only parameters and inputs can be set"),
    ("parameters = { internal_step = 2.5e-4 }", "parameters = { internal_stepp = 2.5e-4 }",
     "parameter 'internal_stepp' is not a variable of the FMU (did you mean 'internal_step'?)"),
    ("signal = \"travel\"", "signal = \"travl\"",
     "index travel_max signal 'travl' is not a variable of the FMU (did you mean 'travel'?)"),
    ("stop_time = 1.5", "stop_time = 9.0", "the inputs cover [0, 1.5005] s, not the simulated [0, 9] s"),
    ("path = \"quarter_car.fmu\"", "path = \"quarter_cr.fmu\"", "FMU 'quarter_cr.fmu' not found"),
])
def test_fmu_names_are_checked_against_the_model_description(tmp_path, fmu_file, old, new, message):
    path = quarter_car_study(tmp_path, fmu_file, conditions=("cleat_30",))
    _without_unused_indexes(path)
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(StudyFileError) as info:
        Study.open(path)
    assert message in str(info.value)


def test_input_columns_must_be_inputs(tmp_path, fmu_file):
    path = quarter_car_study(tmp_path, fmu_file, conditions=("cleat_30",))
    _without_unused_indexes(path)
    csv = tmp_path / "cleat_30.csv"
    csv.write_text(csv.read_text().replace("road_cos_slope", "spring_stiffness", 1))
    with pytest.raises(StudyFileError, match="input column 'spring_stiffness' is not an input of the FMU"):
        Study.open(path)


def test_fmu_condition_needs_a_stop_time(tmp_path, fmu_file):
    path = quarter_car_study(tmp_path, fmu_file, conditions=("cleat_30",))
    _without_unused_indexes(path)
    text = path.read_text()
    path.write_text(text.replace("stop_time = 1.5\n", "", 1))
    with pytest.raises(StudyFileError, match=r"model.fmu.conditions.cleat_30.stop_time: missing"):
        Study.open(path)


def test_fmu_model_pickles_without_its_worker(tmp_path, fmu_file):
    import pickle

    path = quarter_car_study(tmp_path, fmu_file, conditions=("cleat_30",))
    _without_unused_indexes(path)
    model = Study.open(path).model
    model.evaluate(model.space.reference, condition="cleat_30")
    clone = pickle.loads(pickle.dumps(model))
    assert clone.model._worker is None and model.model._worker is not None
    assert clone.fingerprint() == model.fingerprint()
    # a changed FMU file changes the fingerprint: the store never mixes two models' results
    assert model.model.digest and math.isfinite(model.model.cost("cleat_30"))


def test_serial_executor_runs_the_fmu_too(tmp_path, fmu_file):
    path = quarter_car_study(tmp_path, fmu_file, conditions=("pothole_80",))
    _without_unused_indexes(path)
    study = Study.open(path)
    report = study.run(executor=SerialExecutor(), until="simulate")
    assert report.summary.by_status == {"ok": 3}


def test_fmu_model_passes_check_model(tmp_path, fmu_file):
    from chassisopt.simulate import check_model

    path = quarter_car_study(tmp_path, fmu_file, conditions=("pothole_40",))
    _without_unused_indexes(path)
    passed = check_model(Study.open(path).model, n=2)
    assert "names" in passed and len(passed) >= 4
