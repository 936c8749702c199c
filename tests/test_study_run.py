"""A study runs through the engine and store, fails gracefully, and resumes."""

import numpy as np
import pytest

from chassisopt import Study
from chassisopt.simulate import SerialExecutor

from conftest import COUNTING_STUDY, FAULTY_STUDY, write_study


def _faulty(study_dir, executor="processes"):
    return Study.open(write_study(study_dir, FAULTY_STUDY.format(executor=executor)))


def _expected_status(s):
    if 0.10 <= s < 0.12:
        return "failed", "solver crashed on purpose"
    if 0.30 <= s < 0.32:
        return "invalid", "y1 is nan"
    if 0.50 <= s < 0.52:
        return "invalid", "y2 is inf"
    if 0.70 <= s < 0.72:
        return "failed", "returned shape"
    if 0.90 <= s < 0.92:
        return "timeout", "time limit"
    return "ok", ""


def test_fault_injection_isolates_each_failing_design(study_dir):
    from typer.testing import CliRunner

    from chassisopt.cli import app

    study = _faulty(study_dir)
    result = CliRunner().invoke(app, ["run", study.path, "--until", "simulate"])
    assert result.exit_code == 0, result.output
    roles, keys, X, Y, status, message = study.results()
    expected = [_expected_status(s) for s in X[:, 0]]
    kinds = {e[0] for e in expected}
    assert {"failed", "invalid", "timeout", "ok"} <= kinds, "the Sobol design must hit every fault band"
    assert {e[1] for e in expected} == {"", "solver crashed on purpose", "y1 is nan", "y2 is inf", "returned shape",
                                        "time limit"}, "every fault band, not only every kind"
    for (exp_status, exp_text), st, msg, y in zip(expected, status, message, Y):
        assert st == exp_status, (st, msg)
        assert exp_text in msg
        if st == "ok":
            assert np.isfinite(y).all()
        else:
            assert np.isnan(y).all()  # a failed row never carries numbers
    n_failed = sum(e[0] != "ok" for e in expected)
    assert f"{n_failed} designs with a failed evaluation" in " ".join(result.output.split())


def test_serial_executor_times_out_with_an_alarm(study_dir):
    import sys

    sys.path.insert(0, str(study_dir))
    try:
        import faulty_model
    finally:
        sys.path.remove(str(study_dir))
    from chassisopt import DesignSpace, FunctionModel, Index, Variable, simulate

    space = DesignSpace((Variable("selector", 0, 1, 0.5), Variable("x", -1, 1, 0)))
    model = FunctionModel(faulty_model.evaluate, space, (Index("y1"), Index("y2")))
    X = np.array([[0.5, 0.0], [0.91, 0.0], [0.2, 0.3], [0.11, 0.0]])
    rows = {}
    simulate(model, X, ["a", "b", "c", "d"], executor=SerialExecutor(), batch_size=4, timeout=0.3,
             on_batch=lambda r: rows.update({k: s for k, s in zip(r.keys, r.evaluation.status)}))
    assert rows == {"a": "invalid", "b": "timeout", "c": "ok", "d": "failed"}


def test_processes_and_serial_give_identical_values(study_dir):
    a = Study.open(write_study(study_dir, COUNTING_STUDY.format(n=16, executor="processes",
                                                                conditions='["a", "b"]')))
    a.run(until="simulate")
    Ya = a.results()[3]
    (study_dir / "study.db").unlink()
    a.run(executor=SerialExecutor(), until="simulate")
    Yb = a.results()[3]
    np.testing.assert_array_equal(Ya, Yb)
    assert a.model.index_names == ("a.f1", "a.f2", "b.f1", "b.f2")


def test_second_run_computes_nothing(study_dir, tmp_path, monkeypatch):
    log = tmp_path / "log.txt"
    monkeypatch.setenv("CHASSISOPT_TEST_LOG", str(log))
    study = Study.open(write_study(study_dir, COUNTING_STUDY.format(n=8, executor="serial",
                                                                    conditions='["a", "b"]')))
    first = study.run(until="simulate")
    lines = log.read_text().splitlines()
    assert first.summary.submitted == (8 + 8 + 1) * 2 == len(lines)
    second = study.run(until="simulate")
    assert second.summary.submitted == 0 and second.skipped == len(lines)
    assert log.read_text().splitlines() == lines


def test_changed_study_file_refuses_the_old_store(study_dir):
    path = write_study(study_dir, COUNTING_STUDY.format(n=8, executor="serial", conditions='["a"]'))
    Study.open(path).run(until="simulate")
    path.write_text(path.read_text().replace("seed = 5", "seed = 6"))
    from chassisopt.errors import StoreError

    with pytest.raises(StoreError, match="--restart"):
        Study.open(path).run(until="simulate")
    Study.open(path).run(restart=True, until="simulate")
    assert list(study_dir.glob("study.db.*.bak"))


def test_export_round_trip(study_dir):
    import pandas as pd

    study = Study.open(write_study(study_dir, COUNTING_STUDY.format(n=8, executor="serial", conditions='["a"]')))
    study.run(until="simulate")
    csv = pd.read_csv(study.export("csv"))
    parquet = pd.read_parquet(study.export("parquet"))
    assert list(csv.columns) == ["role", "position", "key", "status", "message", "u", "v", "a.f1", "a.f2"]
    assert len(csv) == 17 and (csv.status == "ok").all()
    np.testing.assert_allclose(csv[["a.f1", "a.f2"]].to_numpy(), parquet[["a.f1", "a.f2"]].to_numpy(),
                               rtol=1e-15)
