"""The report: it opens in a real browser, its numbers are the store's, and a partial study still gets one."""

import hashlib
import shutil
import html.parser
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from chassisopt.errors import ConfigError
from chassisopt.report import Section, figures, query, register_section, static, write_report
from chassisopt.report import html as report_html_module
from chassisopt.store import Store
from chassisopt.templates import study_template

from conftest import require, small_quarter_car_text, write_study

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


def _small_quarter_car(folder: Path) -> Path:
    """The quarter-car example at reduced size: 2 conditions, 32 + 16 runs, 20 000 candidates, 12 verified."""
    return write_study(folder, small_quarter_car_text("qc-small"))


@pytest.fixture(scope="module")
def qc(tmp_path_factory):
    folder = tmp_path_factory.mktemp("qc")
    study = Study.open(_small_quarter_car(folder))
    run = study.run()
    return study, run


class _Tables(html.parser.HTMLParser):
    """Every ``table[data-table]`` of a page: rows of (text, data-value) cells, and the header."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, dict] = {}
        self._table = None
        self._cell = None
        self._row = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table" and "data-table" in a:
            self._table = self.tables.setdefault(a["data-table"], {"columns": [], "rows": []})
        elif self._table is not None and tag == "tr":
            self._row = []
        elif self._table is not None and tag in ("td", "th"):
            self._cell = [tag, "", a.get("data-value")]

    def handle_endtag(self, tag):
        if tag == "table":
            self._table = None
        elif self._table is not None and tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell)
            self._cell = None
        elif self._table is not None and tag == "tr" and self._row is not None:
            if all(c[0] == "th" for c in self._row):
                self._table["columns"] = [c[1] for c in self._row]
            else:
                self._table["rows"].append([(c[1], c[2]) for c in self._row])
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[1] += data


def _tables(page: Path) -> dict[str, pd.DataFrame]:
    """Each table as a DataFrame of exact values (data-value) where numeric, text elsewhere."""
    parser = _Tables()
    parser.feed(page.read_text(encoding="utf-8"))
    out = {}
    for name, t in parser.tables.items():
        rows = [[float(v) if v is not None else text for text, v in row] for row in t["rows"]]
        out[name] = pd.DataFrame(rows, columns=t["columns"])
        out[name].attrs["cells"] = t["rows"]
    return out


def _launch(playwright, user_data_dir):
    return playwright.chromium.launch_persistent_context(
        user_data_dir, executable_path=str(CHROMIUM), headless=True, viewport={"width": 1280, "height": 900},
        args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
              "--disable-component-update", "--disable-sync"])


# -- the report of the quarter-car example --------------------------------------------------
def test_run_ends_with_the_report_and_every_part_is_written(qc):
    study, run = qc
    assert "report" in run.stages and run.stages["report"].computed
    out = study.folder / "report"
    page = out / "report.html"
    assert page.stat().st_size < 25e6
    text = page.read_text(encoding="utf-8")
    assert "https://" not in text.split("<body>", 1)[1].split("<script")[0]  # nothing fetched from the network
    assert "Every stage of the method is done" in text
    # the stages table: every stage done, and the report's own row is this page, written on the first run
    stages = text.split('data-table="stages"', 1)[1].split("</table>", 1)[0]
    assert "not run" not in stages and "this report" in stages
    for name in ("designs", "indexes", "failures", "pareto", "verified"):
        assert (out / "tables" / f"{name}.csv").exists() and (out / "tables" / f"{name}.parquet").exists()
    for name in ("coverage", "correlation", "parity", "pareto_1", "parallel", "robustness", "robust_share",
                 "verification", "improvement"):
        for fmt in ("png", "pdf"):
            assert (out / "figures" / f"{name}.{fmt}").stat().st_size > 5_000
    with study.store(readonly=True) as store:
        assert store.stage("report")[0] == "done"
    again = study.run()  # nothing changed: the report is kept, not written again
    assert not again.stages["report"].computed and again.stages["report"].info["html"] == str(page)


def test_the_report_says_what_the_robustness_level_means(qc):
    """The default level is the front's median: the share is informative, and the page says what the level means."""
    study, _ = qc
    rec = study.record("robust")
    assert rec.level_rule == "auto" and 0 < rec.n_robust < rec.n_front
    text = (study.folder / "report" / "report.html").read_text(encoding="utf-8")
    assert html.escape(f"Level {rec.level:.3g} means: production tolerances of \u00b1{100 * rec.tolerance:g} % "
                       "of each variable's range move a robust design") in text
    with query.StudyReader(study) as r:
        curve = query.robust_share(r)
    assert curve["share_pct"].is_monotonic_increasing and curve["share_pct"].iloc[-1] == 100.0
    assert curve.loc[curve["level"] == float(f"{rec.level:g}"), "robust designs"].tolist() == [rec.n_robust]
    table = _tables(study.folder / "report" / "report.html")["robust_levels"]
    assert table["robust designs"].tolist() == curve["robust designs"].tolist()


def test_the_report_lists_each_stages_wall_time(qc):
    study, _ = qc
    from chassisopt.study.stages import stage_times

    with study.store(readonly=True) as store:
        stored = stage_times(store)
    table = _tables(study.folder / "report" / "report.html")["stage_times"]
    assert table["stage"].tolist()[:3] == ["simulate", "reduce", "fit"]
    assert dict(zip(table["stage"], table["wall time [s]"])) == pytest.approx(
        {n: t["seconds"] for n, t in stored.items() if n in set(table["stage"])})


def _open_in_chromium(page_path: Path, tmp_path: Path, name: str, artifacts: bool = True) -> dict:
    """Open a report page in Debian's chromium; console errors, page errors, network requests, the figures
    as drawn and, with *artifacts*, a screenshot and a print to PDF (both kept under test-artifacts/)."""
    sync_api = require("playwright.sync_api", "test")
    if not CHROMIUM.exists():
        pytest.skip("Debian's chromium is not installed (apt-get install chromium; .ci/run does it)")
    ARTIFACTS.mkdir(exist_ok=True)
    problems: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = _launch(p, tempfile.mkdtemp(dir=tmp_path))
        try:
            page = browser.new_page()
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("request", lambda req: problems.append(f"request {req.url}")
                    if not req.url.startswith(("file:", "data:", "blob:", "about:")) else None)
            page.goto(page_path.as_uri(), wait_until="load")
            rendered = page.evaluate("""() => Array.from(document.querySelectorAll('div.figure')).map(d => {
                const plot = d.querySelector('.js-plotly-plot');
                return {name: d.dataset.figure, drawn: !!(plot && plot._fullLayout && plot._fullData.length),
                        svg: d.querySelectorAll('svg.main-svg').length, height: d.getBoundingClientRect().height,
                        marks: d.querySelectorAll('path.point, g.point, image, canvas').length};
            })""")
            missing = page.evaluate("Array.from(document.querySelectorAll('[data-missing]')).map(d => d.innerText)")
            nav_shown = None
            if artifacts:
                page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)
                # printed: the navigation goes, the figures stay
                page.emulate_media(media="print")
                nav_shown = page.evaluate("getComputedStyle(document.querySelector('nav')).display") != "none"
                page.pdf(path=str(ARTIFACTS / f"{name}.pdf"), format="A4", print_background=True)
        finally:
            browser.close()
    return {"problems": problems, "rendered": rendered, "missing": missing, "nav_shown": nav_shown,
            "screenshot": ARTIFACTS / f"{name}.png" if artifacts else None,
            "pdf": ARTIFACTS / f"{name}.pdf" if artifacts else None}


def test_report_opens_in_headless_chromium_with_every_figure_rendered(qc, tmp_path):
    study, _ = qc
    with query.open_study(study.folder) as r:
        _, expected, _ = report_html_module.report_html(r)
    assert len(expected) >= 10
    seen = _open_in_chromium(study.folder / "report" / "report.html", tmp_path, "report-quarter-car")
    assert seen["problems"] == [] and seen["missing"] == []
    assert [f["name"] for f in seen["rendered"]] == expected
    for f in seen["rendered"]:
        assert f["drawn"] and f["svg"] >= 1 and f["height"] > 200 and f["marks"] > 0, f
    assert seen["screenshot"].stat().st_size > 50_000
    assert not seen["nav_shown"] and seen["pdf"].stat().st_size > 100_000


def test_every_number_in_the_report_tables_equals_the_store(qc):
    study, _ = qc
    tables = _tables(study.folder / "report" / "report.html")
    # shown text: the exact value to 5 significant digits
    for name, frame in tables.items():
        for row in frame.attrs["cells"]:
            for text, value in row:
                if value is not None and value != "nan":
                    assert float(text) == pytest.approx(float(f"{float(value):.5g}"), rel=1e-12), (name, text)
    with Store(study.db_path, readonly=True) as store:
        fit, verify, decide, search = (store.stage(n)[1] for n in ("fit", "verify", "decide", "search"))
        conds = [(c.name, len(c.indexes)) for c in study.model.conditions]
        roles, _, _, Y, status, _ = store.table(conds, "reference")
        _, _, Xv, Yv, _, _ = store.table(conds, "verify")
    names = list(study.model.index_names)
    x_chosen = np.array([decide["x_chosen"][n] for n in study.space.names])
    y_chosen = Yv[[np.array_equal(x, x_chosen) for x in Xv].index(True)]
    imp = tables["improvement"]
    # every index of the model, not only the objectives the reduction kept
    assert len(imp) == len(names) == len(decide["delta"])
    for _, row in imp.iterrows():
        full = f"{row['condition']}.{row['index']}"
        assert row["reference"] == Y[0, names.index(full)]
        assert row["design"] == y_chosen[names.index(full)]
        assert row["Δ%"] == pytest.approx(decide["delta"][full], rel=1e-12)
    val = tables["validation"].set_index("kind")
    for kind, summary in fit["summary"].items():
        assert val.loc[kind, "Mean ABS Err. [%]"] == summary["mean_abs_err"]
        assert val.loc[kind, "Max ABS Err. [%]"] == summary["max_abs_err"]
        assert val.loc[kind, "R²"] == summary["r2"]
    ver = tables["verification"]
    assert ver["mean_abs_err"].tolist() == verify["mean_error"]
    assert ver["max_abs_err"].tolist() == verify["max_error"]
    kv = dict(zip(tables["search"]["item"], tables["search"]["value"]))
    assert kv["candidates"] == search["n_candidates"] and kv["Pareto-optimal"] == search["n_front"]
    chosen = tables["chosen_design"].set_index("variable")
    for name, value in decide["x_chosen"].items():
        assert chosen.loc[name, "chosen"] == value
    variables = tables["variables"].set_index("variable")
    for v in study.space:
        assert (variables.loc[v.name, "lower"], variables.loc[v.name, "upper"]) == (v.lower, v.upper)


def test_the_summary_counts_the_indexes_the_results_table_says_are_better(qc, tmp_path):
    study, _ = qc
    dec = study.record("decide")
    results = pd.read_csv(study.export("csv", tmp_path / "results.csv"))
    ref = results[results["role"] == "reference"].iloc[0]
    x = [dec.x_chosen[n] for n in study.space.names]
    chosen = results[(results["role"] == "verify")
                     & np.all([results[n] == v for n, v in zip(study.space.names, x)], axis=0)].iloc[0]
    objectives = {o.name: o for o in study.objectives()}
    better = sum(float(chosen[n]) < float(ref[n]) if o.sense == "min" else float(chosen[n]) > float(ref[n])
                 for n, o in objectives.items() if o.sense != "target")
    worse = sum(float(chosen[n]) > float(ref[n]) if o.sense == "min" else float(chosen[n]) < float(ref[n])
                for n, o in objectives.items() if o.sense != "target")
    assert (dec.better, dec.worse, dec.judged) == (better, worse, len(objectives))
    assert f"better than the reference in {better} of {len(objectives)} indexes" in dec.summary
    # each regression is named with its Δ% in the CLI's words, and the table marks it
    for name, delta in dec.regressions.items():
        assert delta == pytest.approx(100 * (chosen[name] - ref[name]) / abs(ref[name]), rel=1e-9)
    with query.open_study(study.folder) as r:
        imp = query.improvement(r)
    assert set(imp.loc[imp["verdict"] == "worse", "objective"]) == set(dec.regressions)
    assert "all" not in dec.summary or dec.worse == 0


def test_one_sign_convention_and_colours_follow_the_verdict(qc):
    study, _ = qc
    with query.open_study(study.folder) as r:
        imp = query.improvement(r)
        fig = figures.improvement_figure(r)
    colours = list(fig.data[0].marker.color)
    for verdict, delta, kind, colour in zip(imp["verdict"], imp["delta_pct"], imp["kind"], colours):
        if kind == "min":  # Δ% negative is better, positive is worse: one convention for table and figure
            assert verdict == ("better" if delta < 0 else "worse" if delta > 0 else "same")
        assert colour == figures.verdict_colours([verdict])[0]
    assert colours.count(figures.COLORS["verified"]) == (imp["verdict"].isin(["worse", "misses"])).sum()
    assert "negative is better" in fig.layout.xaxis.title.text


def test_exports_hold_the_whole_front_and_every_verified_design(qc):
    study, _ = qc
    out = study.folder / "report" / "tables"
    with Store(study.db_path, readonly=True) as store:
        n_front, n_verified = store.stage("search")[1]["n_front"], store.stage("verify")[1]["n_verified"]
    pareto = pd.read_parquet(out / "pareto.parquet")
    assert len(pareto) == n_front and pareto["verified"].sum() == n_verified
    with np.load(study.artifacts / "search.npz") as z:
        np.testing.assert_array_equal(pareto[list(study.space.names)].to_numpy(), z["X"])
    verified = pd.read_csv(out / "verified.csv")
    assert len(verified) == n_verified and verified["chosen"].sum() == 1
    designs = pd.read_parquet(out / "designs.parquet")
    pd.testing.assert_frame_equal(designs, study.dataframe()[designs.columns.tolist()])


def test_figures_are_functions_returning_figure_objects(qc):
    import matplotlib.figure
    import plotly.graph_objects as go

    study, _ = qc
    with query.open_study(study.folder) as r:
        a, b = query.objective_pairs(r)[0]
        fig = figures.pareto_figure(r, a, b, cloud_points=1000)
        assert isinstance(fig, go.Figure)
        names = [t.name for t in fig.data]
        assert any(n.startswith("surrogate Pareto set") for n in names) and "reference design" in names
        front = next(t for t in fig.data if t.name.startswith("surrogate Pareto set"))
        assert len(front.x) == r.done("search")["n_front"]  # the front is never decimated
        cloud = next(t for t in fig.data if t.name.startswith("candidates"))
        assert len(cloud.x) == 1000
        assert isinstance(static.pareto_plot(r, a, b), matplotlib.figure.Figure)


def test_the_chosen_design_comes_back_as_the_reference_of_a_new_study(qc, tmp_path):
    study, _ = qc
    chosen = study.folder / "report" / "chosen.toml"
    with Store(study.db_path, readonly=True) as store:
        x = store.stage("decide")[1]["x_chosen"]
    result = CliRunner().invoke(app, ["init", "quarter_car", str(tmp_path / "next"), "--reference", str(chosen)])
    assert result.exit_code == 0, result.output
    new = Study.open(tmp_path / "next")
    assert new.spec.study.reference_from == "reference.toml"
    np.testing.assert_array_equal(new.space.reference[0], [x[n] for n in new.space.names])
    for v in new.space:  # ranges around the chosen value
        assert v.lower < x[v.name] < v.upper
    # a study varying two variables keeps the others at the chosen values, not the model's
    two = study_template("quarter_car", name="two").split("[variables.spring_stiffness]")[0]
    two = two.replace('seed = 1 ', f'reference_from = "{chosen.as_posix()}"\nseed = 1 ')
    two += "[variables.spring_stiffness]\nlower = 15.0\nupper = 32.0\n"
    new = Study.open(write_study(tmp_path, two))
    assert new.space.names == ("spring_stiffness",)
    assert new.space.reference[0, 0] == x["spring_stiffness"]
    full = new.model.expand(new.space.reference)[0]
    np.testing.assert_array_equal(full, [x[n] for n in new.model.model.space.names])


def test_a_design_file_of_another_model_is_refused_in_one_line(qc, tmp_path):
    study, _ = qc
    bad = tmp_path / "other.toml"
    bad.write_text((study.folder / "report" / "chosen.toml").read_text().replace('model = "quarter_car"',
                                                                                 'model = "zdt1"'))
    with pytest.raises(ConfigError, match=r"study.reference_from: .* is a design of 'zdt1', not of 'quarter_car'"):
        Study.open(write_study(tmp_path, f'[study]\nname = "x"\nmodel = "quarter_car"\n'
                                         f'reference_from = "{bad.as_posix()}"\n'))


def test_report_reads_the_study_without_writing_it(qc, tmp_path):
    study, _ = qc
    before = hashlib.sha256(study.db_path.read_bytes()).hexdigest()
    write_report(study, output=tmp_path / "again", static=False)
    assert hashlib.sha256(study.db_path.read_bytes()).hexdigest() == before
    result = CliRunner().invoke(app, ["report", str(study.folder), "-o", str(tmp_path / "cli"), "--no-static"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "cli" / "report.html").exists() and not (tmp_path / "cli" / "figures").exists()


def test_a_registered_section_appears_in_the_report(qc, tmp_path):
    import plotly.graph_objects as go

    study, _ = qc

    def layouts(reader):
        table = pd.DataFrame({"layout": ["three mounts", "two mounts + rod"], "hypervolume": [0.61, 0.72]})
        return Section("Layout comparison", ["two layouts compared"], [("metrics", table)],
                       [("front", go.Figure(go.Scatter(x=[1, 2], y=[2, 1])))])

    register_section(layouts)
    try:
        text = write_report(study, output=tmp_path, static=False).html.read_text(encoding="utf-8")
    finally:
        report_html_module._SECTIONS.remove(layouts)
    assert "Layout comparison" in text and 'data-figure="extra-' in text and "0.72" in text


# -- partial studies --------------------------------------------------------------------------
FAULTY = """
[study]
name = "faults"
model = "python:faulty_model:evaluate"
seed = 3

[variables.selector]
lower = 0.0
upper = 0.8          # below the band where the model hangs

[variables.x]
lower = -1.0
upper = 1.0

[indexes.y1]
unit = "m"
[indexes.y2]
unit = "N"

[doe]
n = 64
validation = 16

[run]
executor = "serial"
batch_size = 16

[fit]
kinds = ["quadratic"]
folds = 0

[search]
n = 4096

[verify]
max_designs = 8

[report]
static = false
{extra}
"""


def test_a_study_with_failures_lists_every_failure_with_its_message(study_dir):
    study = Study.open(write_study(study_dir, FAULTY.format(extra="")))
    study.run()
    text = (study_dir / "report" / "report.html").read_text(encoding="utf-8")
    with Store(study.db_path, readonly=True) as store:
        fails = store.failures()
    assert fails
    n_designs = len({f[0] for f in fails})
    assert f"{len(fails):,} evaluations failed, on {n_designs:,} designs" in text
    for message in {f[3] for f in fails}:
        assert message.replace("'", "&#x27;").replace('"', "&quot;") in text
    table = _tables(study_dir / "report" / "report.html")["failures"]
    assert len(table) == len(fails)
    assert pd.read_csv(study_dir / "report" / "tables" / "failures.csv")["message"].tolist() == [f[3] for f in fails]


def test_an_empty_feasible_set_gives_a_report_that_says_which_constraint_binds(study_dir):
    study = Study.open(write_study(study_dir, FAULTY.format(extra="[constraints]\ny1 = { max = -5.0 }")))
    with pytest.raises(ConfigError, match="no candidate of the [0-9,]+ meets every constraint"):
        study.run()
    page = study_dir / "report" / "report.html"
    text = page.read_text(encoding="utf-8")
    assert 'data-missing="search"' in text and "meets every constraint" in text and "y1 violated by 100.0 %" in text
    assert "This report is incomplete" in text
    for later in ("robust", "verify", "decide"):
        assert f'data-missing="{later}"' in text
    assert "needs the search on the surrogates (surrogate Pareto front) first" in text
    assert not (study_dir / "report" / "chosen.toml").exists()
    with Store(study.db_path, readonly=True) as store:
        assert store.stage("search")[0] == "failed"
        assert store.stage("fit")[0] == "done"  # nothing computed before is lost
    result = CliRunner().invoke(app, ["run", str(study_dir)])
    assert result.exit_code == 2 and f"report (what is missing and why): {page}" in result.output
    # a user's model with failures and no front: the page still opens cleanly and says what is missing
    seen = _open_in_chromium(page, study_dir, "report-infeasible")
    assert seen["problems"] == []
    assert [f["name"] for f in seen["rendered"]] == ["coverage", "correlation", "parity"]
    assert all(f["drawn"] and f["marks"] > 0 for f in seen["rendered"])
    assert len(seen["missing"]) == 4 and "meets every constraint" in seen["missing"][0]


def test_a_study_stopped_before_verification_says_the_front_is_unverified(study_dir):
    study = Study.open(write_study(study_dir, FAULTY.format(extra="")))
    study.run(until="robust")
    written = write_report(study)
    assert [m["stage"] for m in written.missing] == ["verify", "decide"]
    assert written.missing[0]["why"] == "the study was stopped before this stage"
    text = written.html.read_text(encoding="utf-8")
    assert "no design has been verified with the exact model yet" in text
    assert 'data-figure="parallel"' in text and 'data-figure="pareto_1"' in text
    assert f"chassisopt verify {study.path}" in text


def test_a_broken_artifact_costs_its_section_only(study_dir):
    study = Study.open(write_study(study_dir, FAULTY.format(extra="")))
    study.run()
    (study.artifacts / "verify.npz").write_bytes(b"not an npz file")
    written = write_report(study, output=study_dir / "again")
    text = written.html.read_text(encoding="utf-8")
    assert 'data-broken="verification"' in text and "This section could not be built" in text
    assert any(p.startswith("table verified: ValueError") for p in written.problems)
    assert "Parts of this report could not be written" in text
    assert (study_dir / "again" / "tables" / "designs.csv").exists()
    assert 'data-figure="parity"' in text and 'data-table="validation"' in text


def test_a_report_failure_never_loses_the_computed_stages(study_dir, monkeypatch):
    import chassisopt.report

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(chassisopt.report, "write_report", broken)
    study = Study.open(write_study(study_dir, FAULTY.format(extra="")))
    run = study.run()
    assert run.stages["report"].info == {"error": "RuntimeError: disk full"}
    with Store(study.db_path, readonly=True) as store:
        assert all(store.stage(n)[0] == "done" for n in ("reduce", "fit", "search", "robust", "verify", "decide"))
        assert store.stage("report")[0] == "failed"


def test_export_all_writes_every_table_and_the_chosen_design(qc, tmp_path):
    study, _ = qc
    result = CliRunner().invoke(app, ["export", str(study.folder), "--all", "--format", "parquet",
                                      "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [f"{n}.parquet" for n in ("designs", "indexes", "failures", "pareto", "verified")] + ["chosen.toml"])
    bad = CliRunner().invoke(app, ["export", str(study.folder), "--all", "--format", "json", "-o", str(tmp_path)])
    assert bad.exit_code == 2 and "'json' is not one of csv, parquet, xlsx" in bad.output


def test_the_guide_report_example_runs(qc, tmp_path, monkeypatch, capsys):
    study, _ = qc
    section = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "report.md").read_text(encoding="utf-8")
    code = section[section.index("```python") + 9:]
    code = code[:code.index("```")].replace('"studies/qc"', repr(str(study.folder)))
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/guide/report.md", "exec"), {})
    assert "[]" in capsys.readouterr().out  # nothing missing
    assert (tmp_path / "front.html").exists() and (tmp_path / "front.pdf").exists()


def test_excel_export_holds_one_sheet_per_table(qc, tmp_path):
    require("openpyxl", "excel")
    study, _ = qc
    result = CliRunner().invoke(app, ["export", str(study.folder), "--all", "--format", "xlsx", "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    sheets = pd.read_excel(tmp_path / "tables.xlsx", sheet_name=None)
    assert list(sheets) == ["designs", "indexes", "failures", "pareto", "verified"]
    with Store(study.db_path, readonly=True) as store:
        assert len(sheets["pareto"]) == store.stage("search")[1]["n_front"]


def test_a_constraint_on_a_projected_index_is_drawn_at_its_limit(study_dir):
    study = Study.open(write_study(study_dir, FAULTY.format(extra="[constraints]\ny1 = { max = 0.6 }")))
    study.run(until="decide")
    with query.open_study(study_dir) as r:
        fig = figures.pareto_figure(r, "y1", "y2")
        front = query.front(r)
    assert [(s.x0, s.x1) for s in fig.layout.shapes] == [(0.6, 0.6)]
    assert front["y1"].max() <= 0.6


def test_every_query_gives_json_data_for_a_web_page(qc):
    import json

    study, _ = qc
    with query.open_study(study.folder) as r:
        results = {name: getattr(query, name)(r) for name in (
            "setup", "variables", "conditions", "constraints", "objectives", "stages", "missing", "designs",
            "failures", "progress", "coverage", "correlation", "reduction", "validation", "parity", "front",
            "cloud", "objective_pairs", "robustness", "verified", "verification_errors", "improvement",
            "chosen_design", "reference_values")}
    for name, value in results.items():
        assert value is not None, name
        json.dumps(query.jsonable(value), allow_nan=False)
    assert results["progress"]["pending"] == 0 and results["progress"]["finished"] == 2 * 61


def test_a_compare_module_with_report_section_is_registered(monkeypatch):
    import sys
    import types

    import chassisopt.report as report

    fake = types.ModuleType("chassisopt.compare")
    fake.report_section = lambda reader: None
    monkeypatch.setitem(sys.modules, "chassisopt.compare", fake)
    try:
        report._register_layout_comparison()
        assert fake.report_section in report_html_module._SECTIONS
    finally:
        if fake.report_section in report_html_module._SECTIONS:
            report_html_module._SECTIONS.remove(fake.report_section)


def test_a_front_above_front_points_is_drawn_as_densities_with_every_design_counted(qc, tmp_path):
    import matplotlib.figure
    import plotly.graph_objects as go

    study, _ = qc
    folder = tmp_path / "copy"
    shutil.copytree(study.folder, folder, ignore=shutil.ignore_patterns("report"))
    with (folder / "study.toml").open("a") as f:
        f.write("\n[report]\nfront_points = 500\n")
    with query.open_study(folder) as r:
        assert query.missing(r) == []  # the [report] section changes no stage
        n_front = len(query.front(r))
        a, b = query.objective_pairs(r)[0]
        density = next(t for t in figures.pareto_figure(r, a, b).data if isinstance(t, go.Heatmap))
        assert np.nansum(np.asarray(density.z, dtype=float)) == n_front
        parallel = figures.parallel_figure(r)
        assert len(parallel.data[0].dimensions[0].values) == len(query.verified(r))
        spread = figures.front_spread_figure(r)
        assert spread is not None and "Spread of the" in spread.layout.title.text
        assert isinstance(static.parallel_plot(r), matplotlib.figure.Figure)
    text = write_report(Study.open(folder), static=False).html.read_text(encoding="utf-8")
    assert 'data-figure="front_spread"' in text and "more than <code>[report] front_points</code>" in text


def test_the_engine_example_report_opens_in_headless_chromium(tmp_path):
    """The engine-suspension example (two mounts + rod, 40 displacement constraints) at reduced size.

    16 infill runs, and without the static figures (the quarter-car report's test draws them), the screenshot
    and the PDF print: they took most of the time.
    """
    text = study_template("engine_two_mounts_rod", name="engine-small", n=64, validation=16, executor="serial",
                          candidates=20_000, verify=12, infill=16) + "\n[report]\nstatic = false\n"
    study = Study.open(write_study(tmp_path, text))
    study.run()
    with query.open_study(study.folder) as r:
        _, expected, _ = report_html_module.report_html(r)
        assert query.missing(r) == []
    seen = _open_in_chromium(study.folder / "report" / "report.html", tmp_path, "report-engine", artifacts=False)
    assert seen["problems"] == [] and seen["missing"] == []
    assert [f["name"] for f in seen["rendered"]] == expected and len(expected) >= 10
    for f in seen["rendered"]:
        assert f["drawn"] and f["svg"] >= 1 and f["height"] > 200 and f["marks"] > 0, f


def test_a_long_figure_title_is_wrapped_inside_the_figure():
    """pareto_1.png of the body-suspension study: two long index names must not run off the figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = static._figure(6.0, 4.6)
    ax = fig.subplots()
    title = ("Pareto projection: one_sided_pothole_120.seat_vert_acc_pp against "
             "one_sided_pothole_120.wheel_force_rms_max")
    static.wrapped_title(ax, title)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    box = ax.title.get_window_extent(canvas.get_renderer())
    assert ax.title.get_text().replace("\n", " ") == title
    assert 0 <= box.x0 and box.x1 <= fig.bbox.width and box.y1 <= fig.bbox.height
