"""Stage records: written and read back equal, every field present, readers get them from the study."""

import dataclasses
import json

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.records import (RECORDS, DecisionRecord, FitRecord, ReductionRecord, RobustRecord, SearchRecord,
                                VerifyRecord, record_class)

RNG = np.random.default_rng(7)


def _examples():
    X = RNG.random((5, 3))
    return [
        ReductionRecord(kept=["a", "b"], represented_by={"c": "a"}, conflicting=[["a", "b", -0.4]],
                        names=["a", "b", "c"], threshold=0.95, correlation=RNG.random((3, 3))),
        FitRecord(outputs=["a"], choice=["kriging"], summary={"kriging": {"mean_abs_err": 0.4}},
                  per_output={"a|kriging": {"mean_abs_err": 0.4, "measure": "relative"}}, failed={},
                  table="...", n_train=32, n_validation=8),
        SearchRecord(outputs=["a", "b"], objectives=["a"], n_candidates=1000, n_feasible=900, n_front=5,
                     seconds=0.5, candidate_seed=2, chunk=256, X=X, Y=RNG.random((5, 2)), F=RNG.random((5, 1)),
                     ids=np.arange(5), cloud_X=RNG.random((10, 3)), cloud_Y=RNG.random((10, 2))),
        RobustRecord(n_robust=3, n_front=5, tolerance=0.01, level=0.05, front_per_level={"0.05": 3},
                     monte_carlo_designs=5, monte_carlo_ratio_median=0.9, monte_carlo_ratio_max=1.1,
                     index=RNG.random(5), robust=RNG.random(5) < 0.5, deviation=RNG.random((5, 1))),
        VerifyRecord(outputs=["a", "b"], n_verified=5, n_ok=4, mean_error=[0.5, 1.5], max_error=[1.0, 4.0],
                     still_nondominated=0.75, n_front=3, failures=["row 2: diverged"], rows=np.arange(5), X=X,
                     Y_pred=RNG.random((5, 2)), Y_exact=RNG.random((5, 2)), ok=np.array([1, 1, 0, 1, 1], bool),
                     front=np.array([1, 0, 0, 1, 1], bool)),
        DecisionRecord(chosen_row=1, balanced_row=3, pick="mean", x_chosen={"k": 1.0}, x_balanced={"k": 2.0},
                       average_improvement=4.2, balanced_average_improvement=3.1, delta={"a": -4.2}, table="t",
                       balanced_table="b", k_optimality={"1": 2, "3": 1}, max_k_optimality=2, knee_row=3,
                       chosen_k_optimality=2),
    ]


def _equal(a, b) -> bool:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if x.dtype != y.dtype or not np.array_equal(x, y):
                return False
        elif json.dumps(x, sort_keys=True) != json.dumps(y, sort_keys=True):  # NaN equals NaN here
            return False
    return True


@pytest.mark.parametrize("record", _examples(), ids=lambda r: r.stage)
def test_a_record_read_back_through_json_and_npz_equals_the_one_written(record, tmp_path):
    info, arrays = record.to_record()
    assert set(arrays) == set(type(record).ARRAYS)
    stored = json.loads(json.dumps(info))  # what the database keeps
    np.savez(tmp_path / "a.npz", **arrays)
    with np.load(tmp_path / "a.npz") as z:
        back = type(record).from_record({**stored, "digest": "x", "output": "y"}, {k: z[k] for k in z.files})
    assert _equal(record, back)


def test_every_stage_with_a_result_has_a_record():
    assert list(RECORDS) == ["reduce", "fit", "infill", "search", "robust", "verify", "decide"]
    with pytest.raises(ConfigError, match="stage 'report' keeps no record"):
        record_class("report")


def test_a_summary_missing_a_field_names_it_and_the_fix():
    info, _ = _examples()[5].to_record()
    del info["knee_row"]
    with pytest.raises(ConfigError, match=r"decide record: the stored summary has no 'knee_row'.*--force"):
        DecisionRecord.from_record(info)


def test_overall_errors_and_labels_are_computed_from_the_fields():
    ver = _examples()[4]
    assert ver.overall_mean_error == pytest.approx(1.0) and ver.overall_max_error == 4.0
    dec = _examples()[5]
    assert dec.chosen_label == "chosen design (mean)" and dec.balanced_label == "best-balanced design"
    dec = dataclasses.replace(dec, pick="balanced")
    assert dec.balanced_label == "design with the largest mean improvement"


def test_a_finished_study_gives_its_records_to_readers(study_dir):
    from conftest import COUNTING_STUDY, write_study

    from chassisopt import Study

    text = COUNTING_STUDY.format(conditions='["a"]', n=32, executor="serial")
    text += '\n[fit]\nkinds = ["linear", "quadratic"]\nfolds = 0\n[search]\nn = 2000\n[verify]\nmax_designs = 6\n'
    study = Study.open(write_study(study_dir, text))
    run = study.run(until="decide")
    for name, cls in RECORDS.items():
        rec = study.record(name)
        assert isinstance(rec, cls), name
        assert _equal(rec, run.stages[name].value), name
    ver = study.record("verify")
    assert ver.X.shape == (ver.n_verified, 2) and ver.ok.dtype == bool
    assert study.record("search").candidate_seed == study.spec.study.seed + 1
    # the funnel follows the procedure's numbers, each from its record
    from chassisopt.study.results import funnel

    steps = dict(funnel(study))
    assert list(steps) == ["exact runs", "reduction", "candidates", "feasible", "Pareto-optimal", "robust",
                           "verified", "meet every constraint", "chosen"]
    # the verified and the chosen design's robustness is the robust stage's flag of their front rows
    robust = study.record("robust").robust.astype(bool)[ver.rows]
    assert steps["candidates"] == "2,000"
    assert steps["verified"] == f"{ver.n_verified:,} ({ver.n_ok:,} ran, {int(robust.sum())} of them robust)"
    dec = study.record("decide")
    assert dec.chosen_source == f"verified design {dec.chosen_row}" and dec.n_verified == ver.n_verified
    word = "robust" if robust[dec.chosen_row] else "not robust at the robustness level"
    assert steps["chosen"].startswith(f"1 (balanced): verified design {dec.chosen_row}, {word}; better than")


def test_constraint_misses_on_exact_values_are_counted_and_named():
    from chassisopt.report.text import describe_stage
    from chassisopt.objectives import Constraint
    from chassisopt.verify import constraint_sentence, front_sentence, verify_front

    X = np.array([[0.1], [0.2], [0.3], [0.4]])
    Y = np.array([[1.0, 10.0], [2.0, 12.0], [3.0, 9.0], [4.0, 11.5]])  # columns: a (objective), travel
    ok = np.array([True, True, True, False])
    constraints = [Constraint("travel", max=11.0), Constraint("x", min=0.15)]
    rec = verify_front(np.arange(4), X, Y, Y, ok, ["a", "travel"], Y[:, :1], Y, constraints=constraints,
                       variables=["x"])
    # design 1 misses travel by 1.0 (9.1 % of 11), design 0 misses x; design 3 did not run
    assert rec.n_feasible == 1
    assert rec.constraint_misses == {"travel": {"designs": 1, "worst": 1.0, "worst_pct": pytest.approx(100 / 11)},
                                     "x": {"designs": 1, "worst": pytest.approx(0.05),
                                           "worst_pct": pytest.approx(100 * 0.05 / 0.15)}}
    sentence = constraint_sentence(rec)
    assert sentence.startswith("1 of 3 verified designs that ran meet every constraint on their exact values")
    assert "travel (1 design, worst by 1 = 9.1 % of its threshold)" in sentence
    assert sentence in describe_stage("verify", rec.to_record()[0])
    # the verified front is taken among the designs that meet every constraint: design 0 has the least a,
    # but misses x, so design 2 alone is on it; design 0 still counts as non-dominated, constraints aside
    assert rec.front.tolist() == [False, False, True, False] and rec.n_front == 1
    assert rec.still_nondominated == pytest.approx(1 / 3)
    assert front_sentence(rec) == ("33 % stay non-dominated on their exact values, constraints aside; 1 on the "
                                   "verified front (non-dominated among the 1 that meet every constraint)")
    assert front_sentence(rec) in describe_stage("verify", rec.to_record()[0])


def test_the_robustness_level_says_what_share_is_robust_and_when_it_ranks_nothing():
    from chassisopt.report.text import robust_meaning

    common = dict(tolerance=0.01, front_per_level={}, monte_carlo_designs=0, monte_carlo_ratio_median=1.0,
                  monte_carlo_ratio_max=1.0, level_rule="auto")
    index = np.array([0.01, 0.03, 0.05, 0.07, 0.09])
    spread = RobustRecord(n_robust=3, n_front=5, level=0.05, index=index, robust=index <= 0.05, **common)
    assert "the front's median sensitivity (the default): 60 % of the front is robust at it" in robust_meaning(spread)
    # linear surrogates: one gradient, so every design of the front has the same index and all are "robust"
    flat = RobustRecord(n_robust=806, n_front=806, level=0.082074, index=np.full(806, 0.082074),
                        robust=np.ones(806, bool), **common)
    text = robust_meaning(flat)
    assert "every front design has the same index, 0.0821" in text and "does not tell the designs apart" in text
    assert "half" not in text and "100 %" not in text


def test_a_chosen_design_at_an_end_of_a_range_is_said_aloud():
    from chassisopt import DesignSpace, Variable
    from chassisopt.decide import at_bounds
    from chassisopt.report.text import bounds_sentence

    space = DesignSpace([Variable("spring", 10.0, 30.0, 20.0, unit="N/mm"), Variable("damper", 1.0, 3.0, 2.0),
                         Variable("stop", 20.0, 60.0, 40.0, unit="mm")])
    # 0.5 % of each range: 0.1 N/mm, 0.01, 0.2 mm
    ends = at_bounds({"spring": 10.08, "damper": 2.0, "stop": 59.85}, space)
    assert ends == {"spring": "lower", "stop": "upper"}
    assert at_bounds({"spring": 10.2, "damper": 1.02, "stop": 59.7}, space) == {}
    rec = DecisionRecord(chosen_row=0, balanced_row=0, pick="balanced", x_chosen={}, x_balanced={},
                         average_improvement=1.0, balanced_average_improvement=1.0, delta={}, table="t",
                         balanced_table="b", k_optimality={}, max_k_optimality=0, knee_row=0, chosen_k_optimality=0,
                         chosen_at_bounds=ends)
    line = bounds_sentence(rec)
    assert "within 0.5 % of it): spring (lower), stop (upper)." in line
    assert bounds_sentence(dataclasses.replace(rec, chosen_at_bounds={})) == ""
