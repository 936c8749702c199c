"""Progress with the time left, silent without a reporter, and each stage's stored wall time."""

from __future__ import annotations

import io

import pytest
from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from chassisopt.progress import Reporter, format_seconds, task, time_left, track
from chassisopt.study.stages import stage_times

from conftest import small_quarter_car_text, write_study


def test_time_left_is_the_rate_so_far_applied_to_the_work_left():
    assert time_left(10.0, 25, 100) == pytest.approx(30.0)
    assert time_left(10.0, 0, 100) != time_left(10.0, 0, 100)  # NaN before any unit is done
    assert [format_seconds(s) for s in (4.24, 42.4, 192.0, 3900.0)] == ["4.2 s", "42 s", "3 min 12 s", "1 h 05 min"]


def test_the_first_units_set_up_does_not_lengthen_the_estimate(monkeypatch):
    import chassisopt.progress as progress

    clock = [100.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: clock[0])
    with task("optimise", 200, unit="generations") as t:
        clock[0] += 6.0  # the first generation carries the set-up: 6 s
        t.update(1)
        assert t.left == pytest.approx(6.0 * 199)  # one unit: the rate so far
        clock[0] += 0.1  # then 0.1 s a generation
        t.update(2)
        assert t.left == pytest.approx(0.1 * 198)  # not 3.05 s a generation, about 10 min


def test_plain_lines_say_count_share_and_time_left_and_nothing_without_a_reporter(capsys):
    with task("simulate", 10, unit="evaluations") as t:  # no reporter installed: silent
        t.advance(5)
    assert capsys.readouterr() == ("", "")
    out = io.StringIO()
    with Reporter(out, rich=False, interval=0.0):
        with task("simulate", 10, unit="evaluations", start=2) as t:
            t.update(6, failed=1)
        for _ in track("fit", ["linear", "kriging"], unit="surrogate kinds"):
            pass
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("simulate: 6/10 evaluations (60 %), 1 failed, about ") and lines[0].endswith(" left")
    assert lines[1].startswith("simulate: 6/10 evaluations (60 %), 1 failed, done in ")
    assert lines[2].startswith("fit: 0/2 surrogate kinds (0 %), linear")
    assert lines[-1].startswith("fit: 2/2 surrogate kinds (100 %), kriging, done in ")


def test_a_run_stores_each_stage_time_and_the_cli_shows_them(tmp_path):
    file = write_study(tmp_path, small_quarter_car_text("qc-times"))
    result = CliRunner().invoke(app, ["run", str(file), "--until", "fit"])
    assert result.exit_code == 0, result.output
    # every long stage said where it was, in plain lines (the runner's stderr is no terminal)
    assert "simulate: " in result.output and "fit: " in result.output and "done in" in result.output
    assert "Wall time of each stage" in result.output and "in this run" in result.output
    assert "2 running conditions" in result.output
    with Study.open(file).store(readonly=True) as store:
        times = stage_times(store)
    assert {"simulate", "reduce", "fit"} <= set(times) and all(t["seconds"] >= 0 for t in times.values())
    status = CliRunner().invoke(app, ["status", str(file)])
    assert status.exit_code == 0, status.output
    assert "{" not in status.output and "'" not in status.output, status.output
    assert f"fit done ({format_seconds(times['fit']['seconds'])})" in status.output
    assert "designs: reference 1, train 32, validation 16" in status.output


_SHORT_MODEL = """
import numpy as np


def evaluate(X):
    return np.column_stack([X[:, 0] + X[:, 1], X[:, 0] * X[:, 2]])
"""

_SHORT_STUDY = "\n".join([
    '[study]\nname = "short"\nmodel = "python:short_model:evaluate"',
    *(f"[variables.{v}]\nlower = 0.0\nupper = 1.0" for v in "abc"),
    *(f'[indexes.{f}]\nunit = "-"' for f in ("f1", "f2", "f3")),
    "[doe]\nn = 16\nvalidation = 4",
    '[run]\nexecutor = "serial"',
]) + "\n"


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_an_own_model_with_too_few_columns_is_said_in_one_line_before_the_design_of_experiments(tmp_path, executor):
    (tmp_path / "short_model.py").write_text(_SHORT_MODEL)
    file = write_study(tmp_path, _SHORT_STUDY.replace('executor = "serial"', f'executor = "{executor}"'))
    result = CliRunner().invoke(app, ["run", str(file)])
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and errors[0].startswith(f"error: {file}: study.model: on the reference design, ")
    assert "returned shape (1, 2), expected (1, 3) for indexes f1, f2, f3" in errors[0], errors
    assert "Traceback" not in result.output
    # nothing of the design of experiments ran, and the wrong evaluation is not kept
    with Study.open(file).store(readonly=True) as store:
        assert store.status_counts() == {}


def test_the_fit_runs_blas_on_one_thread(tmp_path, monkeypatch):
    """Small matrices: BLAS threads only contend (the fit of a 3-variable model took 14 x longer with 2)."""
    from threadpoolctl import threadpool_info

    import chassisopt.study.stages as stages

    seen = []
    real = stages.compare_surrogates

    def spy(*args, **kwargs):
        seen.append({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})
        return real(*args, **kwargs)

    monkeypatch.setattr(stages, "compare_surrogates", spy)
    file = write_study(tmp_path, small_quarter_car_text("qc-blas"))
    Study.open(file).run(until="fit")
    assert seen == [{1}]
