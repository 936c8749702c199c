"""The self-contained HTML report of a study.

One file: plotly.js is embedded once (no network needed to open it), the figures
are interactive, the tables are HTML tables, and a print style sheet keeps
figures and tables whole on a page. Every numeric cell carries the stored value
unrounded in ``data-value``; the text shows it to 5 significant digits.

A stage that has not run, failed, or is out of date is stated where its
section would be, with the reason and the command that produces it, so the
report of a partial study is still a report.

Extension: :func:`register_section` adds a section built by another module
(the layout comparison of a study that belongs to one registers itself there).
"""

from __future__ import annotations

import html
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import figures as F
from ..decide import SIGN_CONVENTION
from ..study.results import funnel
from ..verify import constraint_sentence, front_sentence
from . import query as q
from .text import bounds_sentence, robust_meaning, scores_basis

__all__ = ["Section", "ReportFiles", "register_section", "report_html", "write_report", "MAX_TABLE_ROWS"]

#: rows shown per table in the page (the exports hold every row)
MAX_TABLE_ROWS = 200

#: column headings of the seed's Tab. 9
_TAB9 = {"mean_abs_err": "Mean ABS Err. [%]", "std_abs_err": "Std ABS Err. [%]", "max_abs_err": "Max ABS Err. [%]",
         "r2": "R²", "cop": "CoP", "fit_time_s": "Fit [s]"}


@dataclass
class Section:
    """A report section built outside this module (see :func:`register_section`).

    Attributes
    ----------
    title : str
    notes : list of str
        Paragraphs of plain text.
    tables : list of (str, DataFrame)
        Caption and table.
    figures : list of (str, plotly Figure)
        Name and figure.
    """

    title: str
    notes: list[str] = field(default_factory=list)
    tables: list[tuple[str, pd.DataFrame]] = field(default_factory=list)
    figures: list[tuple[str, object]] = field(default_factory=list)


_SECTIONS: list[Callable[[q.StudyReader], Section | None]] = []


def register_section(provider: Callable[[q.StudyReader], Section | None]) -> Callable:
    """Add a section to every report: ``provider(reader)`` returns a :class:`Section`, or None when it does
    not apply to the study (the layout comparison returns None for a study that belongs to no comparison).
    Usable as a decorator; registering the same provider twice has no effect."""
    if provider not in _SECTIONS:
        _SECTIONS.append(provider)
    return provider


@dataclass
class ReportFiles:
    """What :func:`write_report` wrote."""

    html: Path
    files: list[Path]
    missing: list[dict]
    seconds: float
    problems: list[str] = field(default_factory=list)


# -- HTML pieces ----------------------------------------------------------------------------
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1200px;padding:0 24px 48px;color:#222;line-height:1.4}
h1{font-size:1.7em;margin-top:24px} h2{border-bottom:2px solid #1f77b4;padding-bottom:4px;margin-top:40px}
h3{margin-top:24px} nav{background:#f4f6f8;padding:8px 12px;border-radius:6px;font-size:.9em}
nav a{margin-right:12px;white-space:nowrap} table{border-collapse:collapse;margin:8px 0 16px;font-size:.85em}
th,td{border:1px solid #ccc;padding:3px 8px;vertical-align:top} th{background:#eef2f6;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap} p.caption{font-weight:600;margin:12px 0 2px}
.missing{background:#fff4e5;border-left:4px solid #f0a020;padding:8px 12px;margin:8px 0}
.missing code,.cmd{background:#f4f4f4;padding:1px 4px} .ok{color:#2a7d2a} .bad{color:#b22}
.figure{margin:12px 0 24px;page-break-inside:avoid;break-inside:avoid} pre{background:#f7f7f7;padding:8px;overflow-x:auto;font-size:.8em}
.summary td{border:none;padding:1px 12px 1px 0}
@media print{nav{display:none} body{max-width:none;padding:0} h2{page-break-before:auto;break-after:avoid}
 table,.figure,pre{page-break-inside:avoid;break-inside:avoid} .js-plotly-plot .modebar{display:none!important}
 a{color:inherit;text-decoration:none}}
"""


def _esc(value: object) -> str:
    return html.escape(str(value), quote=True)


def _cell(value: object) -> str:
    if isinstance(value, (bool, np.bool_)):
        return f"<td>{'yes' if value else 'no'}</td>"
    if isinstance(value, (int, np.integer)):
        return f'<td class="num" data-value="{int(value)}">{int(value)}</td>'
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return '<td class="num" data-value="nan">-</td>' if math.isnan(v) else \
                f'<td class="num" data-value="{v}">{v}</td>'
        return f'<td class="num" data-value="{v!r}">{v:.5g}</td>'
    if value is None:
        return "<td></td>"
    return f"<td>{_esc(value)}</td>"


def table_html(frame: pd.DataFrame, *, name: str, caption: str = "", max_rows: int = MAX_TABLE_ROWS) -> str:
    """An HTML table; numeric cells keep the exact value in ``data-value``; at most *max_rows* rows shown."""
    shown = frame.head(max_rows)
    head = "".join(f'<th data-col="{_esc(c)}">{_esc(c)}</th>' for c in frame.columns)
    body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>"
                   for row in shown.itertuples(index=False, name=None))
    more = (f'<p class="note">{len(shown)} of {len(frame):,} rows shown; every row is in the exported '
            f"<code>{_esc(name)}</code> table.</p>") if len(frame) > len(shown) else ""
    cap = f'<p class="caption">{_esc(caption)}</p>' if caption else ""
    return (f'{cap}<table data-table="{_esc(name)}" data-rows="{len(frame)}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{body}</tbody></table>{more}")


def _kv_table(items: dict, name: str, caption: str = "") -> str:
    frame = pd.DataFrame({"item": list(items), "value": [v if not isinstance(v, (list, dict)) else
                                                         ", ".join(map(str, v)) for v in items.values()]})
    return table_html(frame, name=name, caption=caption)


def _missing_html(entries: list[dict], stages: tuple[str, ...]) -> str:
    """The notes for the missing stages among *stages* (empty when none is missing)."""
    out = []
    for m in entries:
        if m["stage"] in stages:
            out.append(f'<div class="missing" data-missing="{_esc(m["stage"])}"><b>Not available: '
                       f'{_esc(m["what"])}</b> ({_esc(m["status"])}): {_esc(m["why"])}. '
                       f'To produce it: <code>{_esc(m["fix"])}</code></div>')
    return "".join(out)


def _broken(anchor: str, exc: Exception) -> str:
    return (f'<div class="missing" data-broken="{_esc(anchor)}"><b>This section could not be built</b>: '
            f"{_esc(type(exc).__name__)}: {_esc(exc)}</div>")


class _Figures:
    """Renders plotly figures into the page, plotly.js included once in the head."""

    def __init__(self) -> None:
        self.names: list[str] = []

    def __call__(self, name: str, fig) -> str:
        import plotly.io as pio

        if fig is None:
            return ""
        div = pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=f"fig-{name}",
                          config={"displaylogo": False, "responsive": True})
        self.names.append(name)
        return f'<div class="figure" data-figure="{_esc(name)}">{div}</div>'


# -- the report -------------------------------------------------------------------------------
def report_html(r: q.StudyReader, *, cloud_points: int | None = None, files: list[Path] | None = None,
                base: Path | None = None, problems: list[str] | None = None) -> tuple[str, list[str], list[dict]]:
    """The report page of an open study.

    Returns
    -------
    text : str
        The whole HTML document.
    figures : list of str
        Names of the figures in it (each in a ``div.figure[data-figure=NAME]``).
    missing : list of dict
        :func:`~chassisopt.report.query.missing`.
    """
    import plotly.offline

    cloud_points = r.study.spec.report.cloud if cloud_points is None else cloud_points
    fig = _Figures()
    miss = q.missing(r)
    info = q.setup(r)
    parts: list[str] = []
    toc: list[tuple[str, str]] = []

    def section(anchor: str, title: str) -> None:
        toc.append((anchor, title))
        parts.append(f'<h2 id="{anchor}">{_esc(title)}</h2>')

    # -- what is missing, up front
    if problems:
        parts.append('<div class="missing" id="problems"><b>Parts of this report could not be written</b> (a '
                     "damaged file in the study folder?):<ul>" + "".join(f"<li>{_esc(p)}</li>" for p in problems)
                     + "</ul></div>")
    if miss:
        parts.append('<div class="missing" id="missing-summary"><b>This report is incomplete.</b><ul>'
                     + "".join(f"<li>{_esc(m['what'])}: {_esc(m['status'])} - {_esc(m['why'])} "
                               f"(<code>{_esc(m['fix'])}</code>)</li>" for m in miss) + "</ul></div>")
    else:
        parts.append('<p class="ok" id="missing-summary">Every stage of the method is done and up to date.</p>')

    def _setup() -> None:
        parts.append(_kv_table({"study": info["name"], "model": info["model"], "study file": info["study_file"],
                                "seed": info["seed"], "reference from": info["reference_from"] or "the model",
                                **info["budgets"]}, "setup", "Study"))
        parts.append(table_html(q.variables(r), name="variables", caption="Design variables and ranges"))
        parts.append(table_html(q.conditions(r).drop(columns=["condition_description"]), name="conditions",
                                caption="Running conditions and indexes"))
        parts.append(table_html(q.objectives(r), name="objectives", caption="Objectives (kept: after the Spearman "
                                "reduction)"))
        cons = q.constraints(r)
        parts.append(table_html(cons, name="constraints", caption="Constraints") if len(cons)
                     else "<p>No constraints.</p>")
        parts.append(_kv_table(info["versions"], "versions", "Versions"))
        table = q.stages(r)
        # this page is the report stage's own result: its row says so, not the state before it was written
        table.loc[table["stage"] == "report", ["status", "updated_utc", "error"]] = \
            ["this report", time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), ""]
        parts.append(table_html(table, name="stages", caption="Stages"))

    def _doe() -> None:
        parts.append(_missing_html(miss, ("doe", "simulate")))
        frame = q.designs(r)
        if len(frame):
            counts = frame.groupby(["role", "status"]).size().unstack(fill_value=0).reset_index()
            counts.columns.name = None
            parts.append(table_html(counts, name="run_counts", caption="Designs per role and outcome (a design is ok "
                                    "when every running condition is)"))
            cov = q.coverage(r)
            parts.append(_kv_table({"training designs": cov["n_train"], "ok in every condition": cov["n_ok"],
                                    "centred L2 discrepancy": cov["discrepancy"],
                                    "same for uniform random points": cov["discrepancy_random"],
                                    "smallest distance between designs (unit cube)": cov["min_distance"]},
                                   "coverage", "Coverage of the space by the training designs (lower discrepancy is "
                                   "more uniform)"))
            parts.append(fig("coverage", F.coverage_figure(r)))

    def _failures() -> None:
        fails = q.failures(r)
        if len(fails):
            n_designs = fails["key"].nunique()
            parts.append(f'<p class="bad" id="failure-count">{len(fails):,} evaluations failed, on {n_designs:,} '
                         "designs. A failed design never reaches the surrogates; its message says which running "
                         "condition failed and why.</p>")
            by = fails.groupby(["condition", "status"]).size().reset_index(name="evaluations")
            parts.append(table_html(by, name="failure_counts", caption="Failures per condition and status"))
            parts.append(table_html(fails, name="failures", caption="Failed evaluations with their messages"))
        elif r.table()[0]:
            parts.append('<p class="ok" id="failure-count">No evaluation failed.</p>')

    def _reduction() -> None:
        parts.append(_missing_html(miss, ("reduce",)))
        red = q.reduction(r)
        if red is not None:
            parts.append(f"<p>{len(red['kept'])} of {len(red['names'])} objectives kept: "
                         f"{_esc(', '.join(red['kept']))}.</p>")
            if len(red["dropped"]):
                parts.append(table_html(red["dropped"], name="dropped", caption="Dropped objectives and the kept one "
                                        "that represents each"))
            if len(red["conflicting"]):
                parts.append(table_html(red["conflicting"], name="conflicting", caption="Conflicting pairs"))
            parts.append(fig("correlation", F.correlation_figure(r)))

    def _surrogates() -> None:
        parts.append(_missing_html(miss, ("fit",)))
        val = q.validation(r)
        if val is not None:
            summary = val["summary"].rename(columns=_TAB9)
            parts.append(table_html(summary, name="validation", caption=f"Validation on {val['n_validation']} designs "
                                    f"not used in training ({val['n_train']} training runs); absolute errors in %"))
            per = val["per_output"].rename(columns=_TAB9)
            parts.append(table_html(per, name="validation_per_output", caption="Per output and kind (chosen: the kind "
                                    "the search uses)"))
            for kind, why in val["failed"].items():
                parts.append(f"<p>{_esc(kind)}: not fitted: {_esc(why)}</p>")
            parts.append(f"<details><summary>The validation table as text</summary><pre>{_esc(val['text'])}</pre>"
                         "</details>")
            parts.append(fig("parity", F.parity_figure(r)))

    def _infill() -> None:
        parts.append(_missing_html(miss, ("infill",)))
        rounds = q.infill_rounds(r)
        rec = r.record("infill")
        if rec is None:
            return
        if rounds is None:
            parts.append("<p>No infill rounds ([infill] budget = 0): the exact runs of the design of experiments "
                         "and of the verification only, as in the seed's procedure.</p>")
            return
        parts.append(f"<p>{rec.n_added} exact runs added in {rec.n_rounds} rounds of up to {rec.per_round} "
                     f"(budget {rec.budget}); stopped because {rec.stop_reason}. Each round refits the chosen "
                     "surrogates on every exact run so far, searches them and runs the designs on the predicted "
                     "front, where the surrogates are uncertain and where the pick lands. The search below uses the "
                     "surrogates "
                     "refitted on every run.</p>")
        basis = scores_basis(bool(rec.rounds[-1].get("scored_on_aim")))
        measure = (f"the decision scores ({basis}; lower is better; beyond 4 objectives they stop the rounds) and "
                   "their fall over the round" if q.rounds_scored(rec.rounds) else
                   "hypervolume of the verified front (objectives normalised by the initial front, reference point "
                   f"1.1) and its gain over the round, the decision scores ({basis}; lower is better)")
        parts.append(table_html(rounds, name="infill_rounds", caption=f"Infill rounds: {measure}, and the mean "
                                "|error| of the round's predictions (% of each index's range)"))

    def _front() -> None:
        parts.append(_missing_html(miss, ("search",)))
        res = r.record("search")
        fr = q.front(r)
        if res is not None and fr is not None:
            parts.append(_kv_table({"method": res.method, "candidates": res.n_candidates, "feasible": res.n_feasible,
                                    "Pareto-optimal": res.n_front, "found by the optimiser": res.n_optimised,
                                    "objectives": res.objectives, "seconds": res.seconds}, "search",
                                   "Search on the surrogates (Sobol candidates; with method optimise, then NSGA-III "
                                   "and a refinement toward the ideal point)"))
            if r.record("verify") is None:
                parts.append('<div class="missing">The front below is the surrogates\' prediction only: no design '
                             "has been verified with the exact model yet.</div>")
            pairs = q.objective_pairs(r)
            kept = {o.name for o in r.kept_objectives()}
            for pair in r.study.spec.report.pairs:
                dropped = [n for n in pair if n not in kept]
                if dropped:
                    parts.append(f"<p>Pair {_esc(' / '.join(pair))} not shown: {_esc(', '.join(dropped))} was dropped "
                                 "by the Spearman reduction (the kept objective that represents it is in the "
                                 "reduction section).</p>")
            if not pairs:
                parts.append("<p>A single kept objective: no projection on pairs of objectives.</p>")
            for i, (a, b) in enumerate(pairs):
                parts.append(fig(f"pareto_{i + 1}", F.pareto_figure(r, a, b, cloud_points=cloud_points)))
            if len(fr) > r.study.spec.report.front_points:
                parts.append(f"<p>The front holds {len(fr):,} designs, more than <code>[report] front_points</code> "
                             f"({r.study.spec.report.front_points:,}): the projections show the density of all of "
                             "them (designs per cell) instead of one mark each, and the parallel coordinates show "
                             "the verified designs over the spread of the whole front. Every design is in the "
                             "exported <code>pareto</code> table and in the static figures.</p>")
            parts.append(fig("parallel", F.parallel_figure(r)))
            parts.append(fig("front_spread", F.front_spread_figure(r)))

    def _robustness() -> None:
        parts.append(_missing_html(miss, ("robust",)))
        rob = q.robustness(r)
        if rob is not None:
            rob.pop("front_per_level", {})
            parts.append(f'<p id="robust-meaning">{_esc(robust_meaning(r.record("robust")))}</p>')
            parts.append(_kv_table(rob, "robustness", "Minimum-sensitivity robustness of the Pareto designs"))
            curve = q.robust_share(r)
            if curve is not None:
                parts.append(fig("robust_share", F.robust_share_figure(r)))
                parts.append(table_html(curve, name="robust_levels", caption="Front per robustness level"))
            parts.append(fig("robustness", F.robustness_figure(r)))

    def _verification() -> None:
        parts.append(_missing_html(miss, ("verify",)))
        verr = q.verification_errors(r)
        if verr is not None:
            ver = r.record("verify")
            parts.append(f"<p>{ver.n_ok} of {ver.n_verified} verified designs ran; "
                         f"{_esc(front_sentence(ver))}.</p>")
            parts.append(f'<p class="{"bad" if ver.constraint_misses else "ok"}" id="constraint-check">'
                         f"{_esc(constraint_sentence(ver))}</p>")
            parts.append(table_html(verr, name="verification", caption="Predicted against exact: |%err| per output"))
            for msg in ver.failures:
                parts.append(f'<p class="bad">failed verification run: {_esc(msg)}</p>')
            parts.append(fig("verification", F.verification_figure(r)))

    def _decision() -> None:
        parts.append(_missing_html(miss, ("decide",)))
        steps = funnel(r.study)
        if len(steps) > 1:
            parts.append('<p id="funnel"><b>The funnel</b> (the seed\'s Fig. 7): '
                         + " &rarr; ".join(f"{_esc(step)}: {_esc(count)}" for step, count in steps) + "</p>")
        times = q.stage_times(r)
        if times is not None:
            parts.append(table_html(times, name="stage_times", caption="Wall time of each stage, the last time it "
                                    "computed (the report's own time is that of the report before this one)"))
        imp = q.improvement(r)
        if imp is not None:
            tab10 = imp.drop(columns=["objective"]).rename(columns={"delta_pct": "Δ%"})
            parts.append(table_html(tab10, name="improvement",
                                    caption=f"The {imp.attrs['label']} against the reference in every index of the "
                                            f"study, exact values ({SIGN_CONVENTION}); {imp.attrs['summary']}"))
            chosen = q.chosen_design(r)
            ends = r.record("decide").chosen_at_bounds
            vars_frame = pd.DataFrame({"variable": list(r.space.names),
                                       "unit": [v.unit for v in r.space],
                                       "lower": [v.lower for v in r.space], "upper": [v.upper for v in r.space],
                                       "reference": [v.reference for v in r.space],
                                       "chosen": [chosen["values"][n] for n in r.space.names],
                                       "at an end of its range": [ends.get(n, "") for n in r.space.names]})
            parts.append(table_html(vars_frame, name="chosen_design", caption="The chosen design (written to "
                                    "chosen.toml: the reference of a new study)"))
            if ends:
                parts.append(f'<p class="bad" id="chosen-at-bounds">{_esc(bounds_sentence(r.record("decide")).strip())}'
                             "</p>")
            other = q.improvement(r, "balanced")
            if other is not None:
                dec = r.record("decide")
                parts.append(f"<details><summary>The {_esc(other.attrs['label'])} "
                             f"({_esc(dec.source(dec.balanced_row))}; {other.attrs['summary']})"
                             "</summary>"
                             + table_html(other.drop(columns=["objective"]).rename(columns={"delta_pct": "Δ%"}),
                                          name="improvement_other") + "</details>")
            parts.append(fig("improvement", F.improvement_figure(r)))

    for anchor, title, build in (
        ("setup", "Study set-up", _setup),
        ("doe", "Design of experiments and exact runs", _doe),
        ("failures", "Failed evaluations", _failures),
        ("reduction", "Spearman reduction", _reduction),
        ("surrogates", "Surrogates: validation (Tab. 9 layout) and parity", _surrogates),
        ("infill", "Infill rounds", _infill),
        ("front", "Pareto front", _front),
        ("robustness", "Robustness", _robustness),
        ("verification", "Verification with the exact model", _verification),
        ("decision", "Improvement over the reference (Tab. 10 layout) and the chosen design", _decision),
    ):
        section(anchor, title)
        try:
            build()
        except Exception as exc:  # noqa: BLE001 - one broken part must not lose the rest of the report
            parts.append(_broken(anchor, exc))

    # -- registered sections (layout comparison, ...)
    for provider in _SECTIONS:
        try:
            extra = provider(r)
        except Exception as exc:  # noqa: BLE001 - one broken extension must not lose the report
            extra = Section(f"{getattr(provider, '__name__', 'section')}", [f"could not be built: "
                                                                          f"{type(exc).__name__}: {exc}"])
        if extra is None:
            continue
        anchor = f"extra-{len(toc)}"
        section(anchor, extra.title)
        try:
            parts.extend(f"<p>{_esc(n)}</p>" for n in extra.notes)
            parts.extend(table_html(t, name=f"{anchor}-{i}", caption=c) for i, (c, t) in enumerate(extra.tables))
            parts.extend(fig(f"{anchor}-{name}", f) for name, f in extra.figures)
        except Exception as exc:  # noqa: BLE001 - one broken extension must not lose the report
            parts.append(_broken(anchor, exc))

    if files:
        section("files", "Files")
        rel = [p.relative_to(base) if base and p.is_relative_to(base) else p for p in files]
        parts.append("<ul>" + "".join(f'<li><a href="{_esc(p.as_posix())}">{_esc(p.as_posix())}</a></li>'
                                      for p in rel) + "</ul>")

    nav = "<nav>" + " ".join(f'<a href="#{a}">{_esc(t)}</a>' for a, t in toc) + "</nav>"
    head = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_esc(info["name"])} - '
            f'chassisopt report</title><meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<style>{_CSS}</style><script>{plotly.offline.get_plotlyjs()}</script></head><body>")
    title = (f'<h1>{_esc(info["name"])}: {_esc(info["model"])}</h1><table class="summary"><tr><td>generated'
             f'</td><td>{_esc(info["generated"])}</td></tr><tr><td>chassisopt</td><td>'
             f'{_esc(info["versions"]["chassisopt"])}</td></tr></table>')
    return head + title + nav + "".join(parts) + "</body></html>", fig.names, miss


def write_report(study, *, output: str | Path | None = None, static: bool | None = None,
                 formats: tuple[str, ...] = ("csv", "parquet"), cloud_points: int | None = None) -> ReportFiles:
    """Write the report of a study: ``report.html``, static figures, exported tables and ``chosen.toml``.

    Parameters
    ----------
    study : Study or str or Path
        An opened :class:`~chassisopt.Study`, or its file or folder.
    output : str or Path, optional
        The folder to write into; default ``<study>/report``.
    static : bool, optional
        Write the PNG and PDF figures (default: the study file's ``report.static``).
    formats : tuple of str
        Export formats for the tables (``csv``, ``parquet``, ``xlsx``).

    Layout::

        report/report.html        the self-contained page
        report/figures/*.png|pdf  the static figures
        report/tables/*.csv|parquet   designs, indexes, failures, pareto, verified
        report/chosen.toml        the chosen design, readable as a new study's reference
    """
    from ..study import Study
    from .export import export_tables, write_design_file
    from .static import save_static_figures

    start = time.perf_counter()
    if not isinstance(study, Study):
        study = Study.open(study, execute=False)
    out = Path(output) if output is not None else study.folder / "report"
    problems: list[str] = []

    def note(what: str, exc: Exception) -> None:
        problems.append(f"{what}: {type(exc).__name__}: {exc}")

    with q.StudyReader(study) as r:
        # made once the study's database opened: a study not run yet leaves no empty folder behind
        out.mkdir(parents=True, exist_ok=True)
        files = export_tables(r, out / "tables", formats, on_error=note)
        if (out / "chosen.toml").exists():
            (out / "chosen.toml").unlink()  # a stale choice from an earlier run must not be taken for this one
        try:
            chosen = write_design_file(r, out / "chosen.toml")
        except Exception as exc:  # noqa: BLE001 - reported in the page
            chosen = None
            note("chosen.toml", exc)
        if chosen is not None:
            files.append(chosen)
        if study.spec.report.static if static is None else static:
            files += save_static_figures(r, out / "figures", on_error=note,
                                         cloud_points=study.spec.report.cloud if cloud_points is None else cloud_points)
        text, _, missing = report_html(r, cloud_points=cloud_points, files=files, base=out, problems=problems)
    page = out / "report.html"
    tmp = page.with_suffix(".html.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(page)  # a reader never sees half a page
    return ReportFiles(page, [page, *files], missing, time.perf_counter() - start, problems)
