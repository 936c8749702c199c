"""The dashboard's queries and callback logic, as plain functions, on one small finished study.

The study (quarter car, 2 running conditions, 32 + 16 exact runs, 20 000 candidates, one
constraint) is built once per test session by :func:`small_study` and shared with
``test_dashboard_browser.py``.
"""

import functools
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import require
require("dash", "dashboard")

from typer.testing import CliRunner  # noqa: E402

from chassisopt import Study  # noqa: E402
from chassisopt.cli import app as cli_app  # noqa: E402
from chassisopt.dashboard import app as A  # noqa: E402
from chassisopt.dashboard import explore as E  # noqa: E402
from chassisopt.dashboard import queries as dq  # noqa: E402
from chassisopt.dashboard import studyform as sf  # noqa: E402
from chassisopt.dashboard.state import DRAW_LINES, DashboardState  # noqa: E402
from chassisopt.report import open_study  # noqa: E402
from chassisopt.report import query as q  # noqa: E402
from chassisopt.report.figures import COLORS  # noqa: E402
from chassisopt.search import search  # noqa: E402
from conftest import small_quarter_car_text  # noqa: E402

TRAVEL_LIMIT = 0.045  # m, the study's constraint on pothole_40.travel_max


@functools.lru_cache(maxsize=1)
def small_study() -> Path:
    """A finished quarter-car study (every stage up to decide), built once per session; returns its file."""
    folder = Path(tempfile.mkdtemp(prefix="chassisopt-dashboard-"))
    text = small_quarter_car_text("qc-dashboard", f'"pothole_40.travel_max" = {{ max = {TRAVEL_LIMIT} }}')
    file = folder / "study.toml"
    file.write_text(text)
    Study.open(file).run(until="decide")
    return file


@pytest.fixture(scope="module")
def study():
    return small_study()


@pytest.fixture(scope="module")
def state(study):
    s = DashboardState(study)
    s.candidates(wait=True)
    return s


# -- the candidate set and the threshold counts --------------------------------------------------
def test_candidates_are_every_candidate_the_search_evaluated(study):
    with open_study(study) as r:
        c = dq.candidates(r)
        z = r.artifact("search")
        assert c.exact and len(c.Y) == c.n_candidates == 20_000
        # the front's predictions are rows of the set, at the candidates' positions
        np.testing.assert_array_equal(c.Y[z["ids"]], z["Y"])
        # and the same search run again from the study's own objects finds the same feasible count
        info = r.done("search")
        res = search(r.study.surrogates().predict, r.space, info["outputs"], r.kept_objectives(),
                     r.study.constraints(), n=info["n_candidates"], rng=dq.search_seed(r))
        assert res.n_feasible == info["n_feasible"]
        sample = dq.candidates(r, sample_only=True)
        assert not sample.exact and "estimated" in sample.note


def test_default_thresholds_count_the_searchs_feasible_candidates(state, study):
    with open_study(study) as r:
        info = r.done("search")
        c = state.candidates()
        th = dq.default_thresholds(r, c)
        row = th.set_index("output").loc["pothole_40.travel_max"]
        assert row["upper"] == TRAVEL_LIMIT and row["lo"] < TRAVEL_LIMIT < row["hi"]
    res = A.count_thresholds(state, None)
    assert res["ready"] and res["exact"]
    assert res["n_feasible"] == info["n_feasible"] < info["n_candidates"]
    assert res["text"].startswith(f"{info['n_feasible']:,} of 20,000 candidates")


def test_moving_a_threshold_counts_by_brute_force_and_names_what_binds(state, study):
    c = state.candidates()
    with open_study(study) as r:
        th = dq.default_thresholds(r, c)
    names = list(th["output"])
    acc = names.index("cleat_30.body_acc_pp")
    values = [[row.lo, row.hi] for row in th.itertuples()]
    values[names.index("pothole_40.travel_max")][1] = TRAVEL_LIMIT
    values[acc][1] = float(np.median(c.Y[:, acc]))
    res = A.count_thresholds(state, values)
    y = c.Y
    expected = (y[:, acc] <= values[acc][1]) & (y[:, names.index("pothole_40.travel_max")] <= TRAVEL_LIMIT)
    assert res["n_feasible"] == int(expected.sum())
    table = {row["output"]: row for row in res["table"]}
    only_acc = (y[:, acc] > values[acc][1]) & (y[:, names.index("pothole_40.travel_max")] <= TRAVEL_LIMIT)
    assert table["cleat_30.body_acc_pp"]["only_this"] == int(only_acc.sum()) > 0
    assert table["cleat_30.body_acc_pp"]["binding"]
    assert not table["cleat_30.tyre_force_rms"]["binding"]  # a slider left at its full range binds nothing


def test_slider_at_the_end_of_its_range_leaves_that_side_open(state, study):
    with open_study(study) as r:
        th = dq.default_thresholds(r, state.candidates())
    values = [[row.lo, row.hi] for row in th.itertuples()]
    chosen = A.threshold_values(th, values)
    assert all(v == (None, None) for v in chosen.values())
    assert A.threshold_values(th, None)["pothole_40.travel_max"] == (None, TRAVEL_LIMIT)


def test_feasible_counts_a_sample_scaled_to_every_candidate():
    Y = np.arange(10, dtype=float)[:, None]
    c = dq.CandidateSet(("y",), Y, (), np.empty((10, 0)), 1000, False, "sample", 0.0)
    res = dq.feasible(c, {"y": (None, 4.5)})
    assert res.n_feasible == 500 and not res.exact
    assert res.table.loc[0, "violated"] == 500


# -- brushing and selection ----------------------------------------------------------------------
def test_brush_from_restyle_reads_every_form_plotly_sends():
    cols = ["a", "b", "c"]
    brush = A.brush_from_restyle([{"dimensions[1].constraintrange": [[1.0, 2.0]]}, [0]], {}, cols)
    assert brush == {"b": [[1.0, 2.0]]}
    brush = A.brush_from_restyle([{"dimensions[0].constraintrange": [[[0, 1], [3, 4]]]}, [0]], brush, cols)
    assert brush == {"b": [[1.0, 2.0]], "a": [[0.0, 1.0], [3.0, 4.0]]}
    brush = A.brush_from_restyle([{"dimensions[1].constraintrange": None}, [0]], brush, cols)
    assert brush == {"a": [[0.0, 1.0], [3.0, 4.0]]}
    assert A.brush_from_restyle([{"line.color": "red"}, [0]], brush, cols) == brush


def test_brushing_and_a_box_select_the_front_designs_inside(state):
    ex = state.explore()
    front = ex.front
    col = ex.variables[0]
    lo, hi = np.percentile(front[col], [25, 60])
    mask = A.selection_mask(ex, {col: [[lo, hi]]}, None, [])
    v = front[col].to_numpy()
    np.testing.assert_array_equal(mask, (v >= lo) & (v <= hi))
    x, y = ex.pairs[0]
    box = A.polygon_from_selection({"range": {"x": [front[x].min(), front[x].median()],
                                              "y": [front[y].min(), front[y].max()]}}, x, y)
    both = A.selection_mask(ex, {col: [[lo, hi]]}, box, [])
    assert both.sum() == (mask & (front[x] <= front[x].median()).to_numpy()).sum() > 0
    lasso = A.polygon_from_selection({"lassoPoints": {"x": [0, 1, 0], "y": [0, 0, 1]}}, x, y)
    assert lasso["vertices"] == [[0, 0], [1, 0], [0, 1]]
    verified = A.selection_mask(ex, {}, None, ["verified"])
    assert verified.sum() == len(ex.verified)
    robust = A.selection_mask(ex, {}, None, ["robust"])
    assert robust.sum() == int(front["robust"].sum())


def test_figures_and_table_follow_the_selection(state):
    ex = state.explore()
    col = ex.variables[0]
    mask = A.selection_mask(ex, {col: [[ex.front[col].min(), ex.front[col].median()]]}, None, [])
    x, y = ex.pairs[0]
    fig = A.scatter_figure(ex, x, y, mask, {"row": int(ex.verified["front_row"].iloc[0])})
    names = [t["name"] for t in fig["data"]]
    assert names == ["candidates (sample)", "surrogate front", "selected", "verified (exact)", "reference (exact)",
                     "picked"]
    assert len(fig["data"][2]["x"]) == int(mask.sum())  # the small front is drawn whole
    assert fig["data"][4]["x"][0] == pytest.approx(ex.reference[x])
    plain = A.scatter_figure(ex, x, y, mask, None, active=False)
    assert len(plain["data"][2]["x"]) == 0 and len(plain["data"][1]["x"]) == len(ex.front)
    par = A.parallel_figure(ex, "robust_index", {col: [[1.0, 2.0]]}, [], axes=A.parallel_columns(ex))
    dims = par["data"][0]["dimensions"]
    assert [d["label"].split(" [")[0] for d in dims] == A.parallel_columns(ex)
    assert dims[0]["constraintrange"] == [1.0, 2.0]
    colour = par["data"][0]["line"]["color"]
    # the front's lines, then the chosen design and the reference
    assert len(colour) == min(len(ex.front), DRAW_LINES) + 2 == len(dims[0]["values"])
    assert np.isin(colour[:-2], ex.front["robust_index"]).all()  # a sample of the front's own values
    table = A.selected_table(ex, mask)
    assert len(table) == min(int(mask.sum()), 100)
    assert (table[col] <= ex.front[col].median()).all()


def test_parallel_coordinates_mark_the_chosen_design_and_the_reference(state):
    ex = state.explore()
    par = A.parallel_figure(ex, "none", {}, [])
    trace = par["data"][0]
    labels = [d["label"].split(" [")[0] for d in trace["dimensions"]]
    assert labels == E.default_axes(ex) and set(ex.objectives) <= set(labels)
    assert trace["line"]["colorbar"]["ticktext"] == ["Pareto designs", "chosen", "reference"]
    assert "chosen and reference marked" in par["layout"]["title"]["text"]
    chosen = ex.verified[ex.verified["chosen"]].iloc[0]
    values = {n: d["values"] for n, d in zip(labels, trace["dimensions"])}
    for name in labels:
        exact = chosen[f"{name}.exact"] if f"{name}.exact" in chosen else chosen[name]
        assert values[name][-2] == pytest.approx(exact)  # the chosen design's line, on its exact values
        ref = ex.reference[name] if name in ex.reference else ex.reference_x[name]
        assert values[name][-1] == pytest.approx(ref)
    # each marked line has a colour band of its own, above the front's
    scale, line = trace["line"]["colorscale"], trace["line"]
    frac = [(v - line["cmin"]) / (line["cmax"] - line["cmin"]) for v in line["color"][-2:]]
    for f, colour in zip(frac, (COLORS["chosen"], COLORS["reference"])):
        band = [c for (lo, c), (hi, _) in zip(scale, scale[1:]) if lo <= f <= hi]
        assert colour in band


def test_default_axes_are_the_kept_objectives_and_the_most_influential_variables():
    from chassisopt.dashboard.state import ExploreData

    rng = np.random.default_rng(4)
    n, names = 400, [f"x{j:02d}" for j in range(30)]
    X = rng.uniform(size=(n, 30))
    # objective k depends on variable 3 k alone, less clearly as k grows; the constraint index on x29
    Y = {f"f{k}": X[:, 3 * k] + 0.1 * (k + 1) * rng.normal(size=n) for k in range(8)}
    front = pd.DataFrame({**dict(zip(names, X.T)), **Y, "g": X[:, 29], "verified": np.zeros(n, bool)})
    ex = ExploreData(("k",), front, pd.DataFrame(), None, None, (*Y, "g"), tuple(Y), tuple(names), {}, [], n, n,
                     (), np.full(n, -1))
    axes = E.default_axes(ex)
    assert len(axes) == E.MAX_AXES == 15
    assert [a for a in axes if a.startswith("f")] == list(Y)
    assert [a for a in axes if a.startswith("x")] == [f"x{3 * k:02d}" for k in range(7)]
    assert len(A.parallel_columns(ex)) == 39  # the rest stay in the picker


def test_slider_steps_are_round_numbers():
    assert [A.slider_step(s) for s in (1.7, 2500.0, 36.0)] == [0.002, 5.0, 0.05]
    assert A.slider_step(0.0) is None


def test_display_rows_keep_the_required_rows_and_thin_the_rest():
    keep = np.zeros(10_000, dtype=bool)
    keep[[5, 9_999]] = True
    rows = dq.display_rows(10_000, 100, keep)
    assert len(rows) == 100 and {5, 9_999} <= set(rows) and np.all(np.diff(rows) > 0)
    np.testing.assert_array_equal(dq.display_rows(50, 100), np.arange(50))
    many = np.zeros(10_000, dtype=bool)
    many[::2] = True
    rows = dq.display_rows(10_000, 100, many)
    assert len(rows) == 100 and many[rows].all() and rows.max() > 5_000  # spread, not the first 100


# -- picking a design ----------------------------------------------------------------------------
def test_picked_chosen_design_has_the_reports_improvement_table(state, study):
    ex = state.explore()
    chosen = ex.verified.index[ex.verified["chosen"]][0]
    row = int(ex.verified.loc[chosen, "front_row"])
    title, table = A.picked_improvement(state, ex, A.pick_from_click({"points": [{"customdata": [1, row]}]}))
    assert "exact values" in title
    with open_study(study) as r:
        report = q.improvement(r)
    # the report shows every index of the study; the picked design's table, the objectives it predicts
    same = report.set_index("objective").loc[list(table["objective"]), "delta_pct"]
    np.testing.assert_allclose(table["delta_pct"], same, rtol=0, atol=0)
    assert table.attrs["average_improvement"] == pytest.approx(report.attrs["average_improvement"])
    # a front design that was not verified gets its predicted values, labelled so
    unverified = int(np.flatnonzero(ex.verified_row < 0)[0])
    title, table = A.picked_improvement(state, ex, {"row": unverified})
    assert "predicted" in title
    assert table["design"].iloc[0] == pytest.approx(ex.front[table["objective"].iloc[0]].iloc[unverified])
    assert A.pick_from_click({"points": [{"x": 1}]}) is None


# -- monitor --------------------------------------------------------------------------------------
def test_monitor_data_counts_the_stored_evaluations(state, study):
    data = A.monitor_data(state)
    with open_study(study) as r:
        counts = r.store.status_counts()
    assert data["available"] and data["ok"] == counts["ok"] and data["failed"] == 0
    assert data["pending"] == 0 and data["running_stage"] is None
    assert [s["status"] for s in data["stages"][:8]] == ["done"] * 8
    missing = A.monitor_data(DashboardState(study.parent / "nowhere"))
    assert not missing["available"] and "Set up" in missing["why"]


def test_rate_and_expected_end_from_the_polls():
    assert A.rate_and_end([[0.0, 0]], 100) == (None, None)
    rate, end = A.rate_and_end([[0.0, 0], [10.0, 50], [20.0, 100]], 300)
    assert rate == pytest.approx(5.0) and end == pytest.approx(80.0)
    # only the polls of the window count
    rate, _ = A.rate_and_end([[0.0, 0], [200.0, 10], [300.0, 110]], 10, window=120)
    assert rate == pytest.approx(1.0)
    assert A.rate_and_end([[0.0, 5], [10.0, 5]], 3) == (0.0, None)


# -- set up ---------------------------------------------------------------------------------------
def _validate(file: Path) -> str:
    """What ``chassisopt validate FILE`` prints."""
    result = CliRunner().invoke(cli_app, ["validate", str(file)])
    return result.output.strip()


def test_setup_checks_exactly_like_validate(tmp_path):
    state = DashboardState(tmp_path / "new")
    base = A.setup_base(state, "quarter_car")
    values = sf.form_values(base)
    values["conditions"] = ["cleat_30"]
    values["variables"][0]["lower"] = "40"  # above its upper bound
    values["indexes"][2]["max"] = "0.05"
    text = A.setup_text(base, values)
    ok, message = A.setup_check(state, text)
    state.folder.mkdir()
    state.file.write_text(text)
    assert not ok and message == _validate(state.file)
    assert "variables.spring_stiffness" in message
    values["variables"][0]["lower"] = "17.0"
    values["budgets"]["doe.n"] = "1"  # below the schema's minimum
    ok, message = A.setup_check(state, A.setup_text(base, values))
    state.file.write_text(A.setup_text(base, values))
    assert not ok and message == _validate(state.file) and "doe.n" in message


def test_setup_writes_a_study_file_that_runs_as_written(tmp_path):
    state = DashboardState(tmp_path / "new")
    base = A.setup_base(state, "zdt1")
    values = sf.form_values(base)
    values["budgets"].update({"doe.n": "64", "search.n": "5000", "verify.max_designs": "10",
                              "run.executor": "serial"})
    values["indexes"][0]["max"] = "0.8"
    text = A.setup_text(base, values)
    ok, message = A.setup_write(state, text, overwrite=False)
    assert ok and state.file.read_text() == text
    assert _validate(state.file) == A.setup_check(state, text)[1]
    s = Study.open(state.file)
    assert s.spec.doe.n == 64 and s.spec.search.n == 5000 and s.spec.constraints["f1"].max == 0.8
    ok, message = A.setup_write(state, text.replace("n = 64", "n = 128"), overwrite=False)
    assert not ok and "overwrite" in message and state.file.read_text() == text
    assert A.setup_write(state, text.replace("n = 64", "n = 128"), overwrite=True)[0]
    # the form of an existing file shows what it holds
    again = sf.form_values(A.setup_base(state, None))
    assert again["budgets"]["doe.n"] == 128 and again["indexes"][0]["max"] == 0.8


def test_setup_form_keeps_the_sections_it_does_not_show(study, tmp_path):
    base = sf.file_data(study)
    text = A.setup_text(base, sf.form_values(base))
    state = DashboardState(tmp_path / "copy")
    ok, _ = A.setup_check(state, text)
    assert ok
    s_new = sf.check_study_text(text, state.file)
    s_old = Study.open(study)
    assert s_new.spec == s_old.spec


def test_starting_a_run_needs_the_flag(tmp_path):
    shutil.copytree(small_study().parent, tmp_path / "s")
    state = DashboardState(tmp_path / "s")
    assert "command-line action" in state.start_run() and state.run_process is None
    assert "setup-run" not in str(A.create_app(state).layout)
    assert "setup-run" in str(A.create_app(DashboardState(tmp_path / "s", allow_run=True)).layout)


HALF_FAILING = '''
import numpy as np


def evaluate(X):
    """y = x^2, NaN (a failed row) for x above 0.5."""
    y = X[:, :1] ** 2
    y[X[:, 0] > 0.5] = np.nan
    return y
'''


def test_monitor_lists_the_latest_failures_with_their_messages(tmp_path):
    (tmp_path / "half_failing.py").write_text(HALF_FAILING)
    (tmp_path / "study.toml").write_text('[study]\nname = "fails"\nmodel = "python:half_failing:evaluate"\n'
                                         '[variables.x]\nlower = 0.0\nupper = 1.0\n[indexes.y]\n'
                                         '[doe]\nn = 16\nvalidation = 0\n[run]\nexecutor = "serial"\n')
    Study.open(tmp_path / "study.toml").run(until="simulate")
    data = A.monitor_data(DashboardState(tmp_path))
    with open_study(tmp_path) as r:
        stored = r.store.failures()
    assert data["failed"] == len(stored) > 0 and data["ok"] + data["failed"] == data["finished"] == 17
    assert [f["design"] for f in data["failures"]] == [d for d, *_ in stored][::-1][:20]
    assert all(f["status"] != "ok" and f["message"] for f in data["failures"])
    view = A._monitor_view(data, [])
    assert "Latest failures" in str(view) and data["failures"][0]["message"] in str(view)
