"""Infill rounds and the optimising search inside a study: stored, resumed, printed, and off by default."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from chassisopt.cli import app
from chassisopt.study import Study
from conftest import write_study

#: two objectives of four variables with a known front on the box's boundary (ZDT1: x2..x4 = 0)
MODEL = '''
import os
import time

import numpy as np


def evaluate(X):
    time.sleep(0.01 * len(X))
    log = os.environ.get("CHASSISOPT_TEST_LOG")
    if log:
        with open(log, "a") as f:
            f.writelines(" ".join(repr(float(v)) for v in row) + "\\n" for row in X)
    g = 1.0 + 9.0 * X[:, 1:].mean(axis=1)
    return np.column_stack([X[:, 0], g * (1.0 - np.sqrt(X[:, 0] / g))])
'''

STUDY = """
[study]
name = "zdt"
model = "python:zdt_model:evaluate"
seed = 4
{variables}
[indexes.f1]
[indexes.f2]

[doe]
n = 16
validation = 8

[fit]
kinds = ["kriging"]
folds = 0

[infill]
budget = {budget}
per_round = 8
candidates = 4096
generations = 20

[search]
method = "{method}"
n = 4096
generations = 30

[robust]
level = 0.1

[verify]
max_designs = 8

[run]
executor = "serial"
batch_size = 4
"""

VARIABLES = "".join(f"\n[variables.x{i}]\nlower = 0.0\nupper = 1.0\n" for i in range(4))


def _study(folder: Path, *, budget: int = 16, method: str = "optimise") -> Path:
    (folder / "zdt_model.py").write_text(MODEL)
    return write_study(folder, STUDY.format(variables=VARIABLES, budget=budget, method=method))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("zdt")
    result = CliRunner().invoke(app, ["run", str(_study(folder)), "--until", "decide"])
    assert result.exit_code == 0, result.output
    return Study.open(folder), result.output


def test_rounds_are_run_stored_and_printed(finished):
    study, output = finished
    rec = study.record("infill")
    assert rec.n_added == 16 and rec.n_rounds == 2 and rec.stopped == "budget"
    assert [r["n_added"] for r in rec.rounds] == [8, 8] and rec.rounds[-1]["n_runs"] == 16 + 8 + 1 + 16
    for r in rec.rounds:
        assert f"infill round {r['round']}: 8 designs run" in output
    roles, _, X, _, status, _ = study.results()
    infill = [r.startswith("infill_") for r in roles]
    assert sorted(set(r for r in roles if r.startswith("infill_"))) == ["infill_000", "infill_001"]
    assert sum(infill) == 16 and all(s == "ok" for s, i in zip(status, infill) if i)
    # the rounds' designs feed the surrogates the search uses
    assert (study.artifacts / "infill" / "surrogates").exists()


def test_the_optimising_search_reaches_the_boundary_front(finished):
    study, _ = finished
    res = study.record("search")
    assert res.method == "optimise" and res.n_optimised > 0
    # ZDT1's front: x2..x4 at their lower bound; NSGA-III and the refinement get there, candidates do not
    optimised = res.ids >= res.n_candidates
    assert np.median(res.X[optimised][:, 1:].max(axis=1)) < 0.02
    ver = study.record("verify")
    assert set(res.refined) <= set(ver.rows.tolist())


def test_the_decision_chooses_among_the_verified_and_the_rounds_exact_designs(finished):
    from chassisopt.decide import improvements
    from chassisopt.objectives import feasible, orient
    from chassisopt.pareto import nondominated
    from chassisopt.study.rounds import decision_designs

    study, _ = finished
    ver, dec = study.record("verify"), study.record("decide")
    with study.store(readonly=True) as store:
        X, Y, ok, Y_every, sources = decision_designs(study, store, ver.X, ver.Y_exact, ver.ok)
        outputs = study.surrogate_outputs(store)
        names = list(study.model.index_names)
        _, y_ref_every, _ = study.exact(store, "reference", names)
    n_verify = len(ver.X)
    # the verified designs first, unchanged, then the rounds' designs not verified already
    assert np.array_equal(X[:n_verify], ver.X) and np.array_equal(Y[:n_verify], ver.Y_exact)
    assert n_verify < len(X) <= n_verify + 16 and Y_every.shape == (len(X), 2)
    roles, _, X_run, _, _, _ = study.results()
    infill_X = X_run[[r.startswith("infill_") for r in roles]]
    assert all(np.isclose(infill_X, x).all(axis=1).any() for x in X[n_verify:])
    # each row says which design it is: the verified ones by their row, the rounds' by round and position
    assert sources[:n_verify] == [f"verified design {i}" for i in range(n_verify)]
    for source, x in zip(sources[n_verify:], X[n_verify:]):
        r, i = (int(v) for v in source.removeprefix("infill round ").split(", design "))
        in_round = X_run[[role == f"infill_{r:03d}" for role in roles]]
        assert i < len(in_round) and np.isclose(in_round, x).all(axis=1).any()
    # the balanced pick (the study's default) and the best mean improvement over every objective,
    # among the feasible designs non-dominated over them all
    rows = np.flatnonzero(feasible(study.constraints(), X, Y, outputs, study.space.names, ok))
    rows = rows[nondominated(orient(Y_every[rows], names, study.objectives()), keep_duplicates=True)]
    imp = improvements(Y_every[rows], y_ref_every[0], names, study.objectives())
    assert dec.pick == "balanced"
    assert dec.chosen_row == rows[int(np.nanargmax(imp.min(axis=1)))]
    assert dec.balanced_row == rows[int(np.nanargmax(imp.mean(axis=1)))]
    assert dec.x_chosen == dict(zip(study.space.names, map(float, X[dec.chosen_row])))
    assert dec.rows[0]["design"] == pytest.approx(Y_every[dec.chosen_row][0])
    # the rounds' designs are on ZDT1's boundary front: here one of the two picks is one of them
    assert max(dec.chosen_row, dec.balanced_row) >= n_verify
    # the readers show a pick from the rounds: flagged when verified, its exact values either way
    from chassisopt.report import StudyReader, query

    with StudyReader(study) as r:
        frame, chosen = query.verified(r), query.chosen_design(r)
    assert len(frame) == n_verify and frame["chosen"].sum() == (dec.chosen_row < n_verify)
    assert chosen["indexes"] == {n: pytest.approx(v) for n, v in zip(names, Y_every[dec.chosen_row])}
    assert chosen["source"] == dec.chosen_source == sources[dec.chosen_row]
    assert dec.balanced_source == sources[dec.balanced_row] and dec.n_designs == len(X)
    from chassisopt.report.export import design_file_text

    assert f"(pick 'balanced', {sources[dec.chosen_row]})." in design_file_text(chosen).splitlines()[0]


def test_a_finished_infill_stage_stays_valid_when_the_file_spells_out_the_defaults(finished, tmp_path):
    import shutil

    study, _ = finished
    with study.store(readonly=True) as store:
        stored = store.stage("infill")[1]["digest"]
    for extra, same in (('batch = "volume"\naim_share = 0.25', True), ('batch = "coverage"', False),
                        ("aim_share = 0.0", False)):
        copy = tmp_path / f"copy{len(extra)}"
        shutil.copytree(study.folder, copy)
        toml = copy / "study.toml"
        toml.write_text(toml.read_text().replace("per_round = 8\n", f"per_round = 8\n{extra}\n"))
        again = Study.open(copy)
        with again.store(readonly=True) as store:
            assert (again.stage_digest(store, "infill") == stored) is same, extra


def test_a_study_file_without_infill_keeps_the_one_shot_path(tmp_path):
    study = Study.open(_study(tmp_path, budget=0, method="sample"))
    study.run(until="search")
    assert study.record("infill").stopped == "off"
    assert study.record("search").method == "sample" and study.record("search").n_optimised == 0
    assert not (study.artifacts / "infill").exists()
    # a study file with neither an [infill] table nor a search method: the seed's procedure too
    text = (tmp_path / "study.toml").read_text()
    head, _, tail = text.partition("[infill]\n")
    bare = head + tail[tail.index("[search]"):].replace('method = "sample"\n', "")
    assert "[infill]" not in bare and "method =" not in bare
    (tmp_path / "bare").mkdir()
    (tmp_path / "bare" / "zdt_model.py").write_text(MODEL)
    spec = Study.open(write_study(tmp_path / "bare", bare)).spec
    assert spec.infill.budget == 0 and spec.search.method == "sample"


def test_bad_infill_keys_are_one_line_errors(tmp_path):
    for good, bad, field in (("budget = 16", "budget = -1", "infill.budget"),
                             ("per_round = 8", "per_round = 0", "infill.per_round"),
                             ("per_round = 8", "per_round = 8\ntrust_radius = 0", "infill.trust_radius"),
                             ("per_round = 8", 'per_round = 8\nbatch = "cover"', "infill.batch"),
                             ("per_round = 8", "per_round = 8\naim_share = 1.5", "infill.aim_share"),
                             ("budget = 16", "budgte = 3", "infill.budgte")):
        text = STUDY.format(variables=VARIABLES, budget=16, method="optimise").replace(good, bad)
        write_study(tmp_path, text)
        (tmp_path / "zdt_model.py").write_text(MODEL)
        result = CliRunner().invoke(app, ["validate", str(tmp_path)])
        assert result.exit_code == 2 and field in result.output, result.output
    text = STUDY.format(variables=VARIABLES, budget=16, method="anneal")
    write_study(tmp_path, text)
    result = CliRunner().invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 2 and "search.method" in result.output


def test_kill_9_in_an_infill_round_then_run_recomputes_nothing_finished(tmp_path):
    cli = [sys.executable, "-m", "chassisopt.cli", "run"]
    # the uninterrupted run, in a process of its own like the interrupted one (same BLAS threads)
    (tmp_path / "whole").mkdir()
    whole = subprocess.run([*cli, str(_study(tmp_path / "whole")), "--until", "decide"], capture_output=True,
                           text=True, timeout=600)
    assert whole.returncode == 0, whole.stderr
    (tmp_path / "killed").mkdir()
    path = _study(tmp_path / "killed")
    log = tmp_path / "computed.log"
    env = dict(os.environ, CHASSISOPT_TEST_LOG=str(log))
    proc = subprocess.Popen([*cli, str(path), "--until", "decide"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    # kill once the first round is stored, in the second
    deadline = time.time() + 300
    while time.time() < deadline and not (path.parent / "artifacts" / "infill" / "round_000.json").exists():
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(20)
    first = log.read_text().splitlines()
    result = subprocess.run([*cli, str(path), "--until", "decide"], env=env, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr
    rows = log.read_text().splitlines()
    # at most the batch in flight at the kill (4 designs) runs twice; nothing stored is computed again
    assert len(rows) - len(set(rows)) <= 4, "a finished evaluation was computed again"
    assert len(first) >= 16 + 8 + 1 + 8
    # and the study equals the uninterrupted one
    study, reference = Study.open(path.parent), Study.open(tmp_path / "whole")
    for role in ("infill_000", "infill_001", "verify"):
        a, b = study.results(role), reference.results(role)
        assert np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3]), role
    assert study.record("decide").x_chosen == reference.record("decide").x_chosen


def test_the_rounds_aim_at_the_study_files_pick():
    from chassisopt.objectives import Objective
    from chassisopt.optimise import achievement
    from chassisopt.studyfile import DecideSpec
    from chassisopt.study.rounds import decision_aim

    names = ("a", "b", "c")
    objectives = (Objective("a"), Objective("b", sense="max"), Objective("c", sense="target", target=2.0))
    y_ref = np.array([4.0, 5.0, 0.0])
    fallback = np.array([9.0, 9.0, 9.0])
    aim, mean = decision_aim(DecideSpec(pick="balanced"), y_ref, names, objectives, fallback)
    np.testing.assert_allclose(aim.reference, [4.0, -5.0, 2.0])
    np.testing.assert_allclose(aim.scale, [4.0, 5.0, 2.0])
    assert aim.weights is None
    # its achievement is the balanced pick's criterion: the largest loss against the reference, per unit of it
    Y = np.array([[3.0, 4.0, 2.0], [5.0, 6.0, 2.0], [3.0, 6.0, 2.0]])
    # 25 % better and 20 % worse; 25 % worse and 20 % better; 25 % and 20 % better
    F = np.column_stack([Y[:, 0], -Y[:, 1], np.abs(Y[:, 2] - 2.0)])
    np.testing.assert_allclose(achievement(F, aim.reference, aim.scale), [0.2, 0.25, -0.2], atol=1e-3)
    # the mean pick's aim: the sum of the losses and the worst once more; every row meets c's target,
    # from which the reference is 2 away (a loss of -1 each): sums -1.05, -0.95, -1.45
    np.testing.assert_allclose(achievement(F, mean.reference, mean.scale, augment=mean.augment),
                               [0.2 - 1.05, 0.25 - 0.95, -0.2 - 1.45], atol=1e-12)
    assert [a.augment for a in decision_aim(DecideSpec(pick="mean"), y_ref, names, objectives, fallback)] == [1.0, 1e-4]
    (aim,) = decision_aim(DecideSpec(pick="reference", reference={"a": 1.0, "b": 7.0}), y_ref, names, objectives,
                          fallback)
    np.testing.assert_allclose(aim.reference, [1.0, -7.0, 2.0])
    (aim,) = decision_aim(DecideSpec(pick="index", index="b"), np.array([0.0, 5.0, 1.0]), names, objectives,
                          fallback)
    np.testing.assert_allclose(aim.scale, [9.0, 5.0, 2.0])
    assert aim.weights[1] == 1.0 and aim.weights[0] < 0.01
