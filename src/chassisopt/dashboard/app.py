"""The dashboard's pages and callbacks: Monitor, Explore and Set up.

Every callback is a thin wrapper around a plain function of this module that
takes the :class:`~chassisopt.dashboard.state.DashboardState` and plain values
(numbers, lists, dicts) and returns plain values or components, so the logic is
tested without a browser; :func:`create_app` wires them to the page.

Monitor
    stages, evaluations ok / failed / pending, rate and expected end, the latest failures
Explore
    threshold sliders counting the candidates that meet them (and which bind), parallel
    coordinates of the Pareto designs with brushing, a scatter projection of any pair of
    indexes (candidate cloud, surrogate front, verified designs, reference) with box / lasso
    selection, the table of the selected designs, and the improvement table of a picked design
Set up
    a study from a built-in model or the current study file: conditions, ranges, objectives,
    constraints and budgets, checked like ``chassisopt validate``, written as the study file
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from dash import ALL, Dash, Input, Output, State, ctx, dcc, html, no_update

from ..errors import ChassisoptError
from ..registry import BUILTIN_MODELS
from ..report.figures import axis_label
from . import queries as dq
from . import studyform as sf
from .explore import (brush_from_restyle, parallel_columns, parallel_figure, pick_from_click,
                      picked_improvement, polygon_from_selection, scatter_figure, selected_table, selection_mask)
from .state import DashboardState

__all__ = ["create_app", "monitor_data", "rate_and_end", "threshold_values", "count_thresholds",
           "brush_from_restyle", "polygon_from_selection", "selection_mask", "parallel_figure", "scatter_figure",
           "selected_table", "pick_from_click", "picked_improvement", "setup_base", "setup_text", "setup_check",
           "setup_write", "parallel_columns"]

_PAGE = {"fontFamily": "system-ui, sans-serif", "margin": "0 1.5em", "fontSize": "14px"}
_TABLE = {"borderCollapse": "collapse", "fontSize": "13px"}
_CELL = {"border": "1px solid #ddd", "padding": "2px 6px", "textAlign": "right"}


def _fmt(v: object) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


def _table(frame: pd.DataFrame, *, max_rows: int = 200) -> html.Table:
    """A read-only HTML table of the first *max_rows* rows, values shown to 4 significant digits.

    Content that callbacks return carries no ``id``: ids stay on the page's fixed containers (a
    callback that returned a component of another type under the same id would not be drawn).
    """
    head = html.Tr([html.Th(str(c)) for c in frame.columns])
    rows = []
    for rec in frame.head(max_rows).itertuples(index=False):
        rows.append(html.Tr([html.Td(_fmt(v)) for v in rec]))
    return html.Table([html.Thead(head), html.Tbody(rows)], style=_TABLE, className="chassisopt-table")


# ==========================================================================================
# Monitor
# ==========================================================================================
def monitor_data(state: DashboardState) -> dict:
    """The Monitor's content as data: :func:`~chassisopt.dashboard.queries.monitor`, or why there is none."""
    r = state.reader()
    if r is None:
        return {"available": False, "why": state.why_not, "read_at": time.time()}
    out = dq.monitor(r)
    out["available"] = True
    out["study"] = r.study.spec.study.name
    if state.run_process is not None:
        code = state.run_process.poll()
        out["run"] = {"pid": state.run_process.pid, "returncode": code, "log": str(state.run_log)}
    return out


def rate_and_end(history: Sequence[Sequence[float]], pending: int, *, window: float = 120.0
                 ) -> tuple[float | None, float | None]:
    """Evaluations per second over the polls of the last *window* seconds, and the expected end (UNIX time).

    Parameters
    ----------
    history : sequence of (time in s, evaluations finished)
        One entry per poll, oldest first.
    pending : int
        Evaluations still to store.

    Returns
    -------
    rate : float or None
        None until two polls apart in time show progress.
    end : float or None
        ``now + pending / rate``; None without a rate.
    """
    if len(history) < 2:
        return None, None
    t_now, n_now = history[-1]
    recent = [(t, n) for t, n in history if t_now - t <= window]
    t0, n0 = recent[0] if len(recent) >= 2 else history[-2]
    if t_now <= t0 or n_now <= n0:
        return (0.0, None) if t_now > t0 else (None, None)
    rate = (n_now - n0) / (t_now - t0)
    return rate, (t_now + pending / rate) if pending else t_now


def _monitor_view(data: dict, history: list) -> list:
    if not data.get("available"):
        return [html.P(data.get("why", ""))]
    rate, end = rate_and_end(history, data["pending"])
    counts = [html.Span(f"ok {data['ok']:,}", style={"marginRight": "1.5em"}),
              html.Span(f"failed {data['failed']:,}", style={"marginRight": "1.5em"}),
              html.Span(f"pending (queued or running) {data['pending']:,}", style={"marginRight": "1.5em"}),
              html.Span(f"of {data['expected']:,} evaluations")]
    share = data["finished"] / data["expected"] if data["expected"] else 0.0
    running = data.get("running_stage")
    since = data.get("running_since")
    stage_line = (f"running: {running}" + (f" since {time.strftime('%H:%M:%S', time.gmtime(since))} UTC "
                                           f"({time.time() - since:.0f} s)" if since else "")
                  if running else "no stage running")
    rate_line = ("rate: measuring (two polls needed)" if rate is None else
                 f"rate: {rate:.1f} evaluations/s" + (f"; expected end {time.strftime('%H:%M:%S', time.gmtime(end))}"
                                                      f" UTC (in {max(end - time.time(), 0):.0f} s)" if end else ""))
    stages = pd.DataFrame(data["stages"])[["stage", "what", "status", "updated_utc", "error"]]
    failures = pd.DataFrame(data["failures"], columns=["design", "condition", "status", "message"])
    parts = [html.H3(f"Study {data['study']}"), html.P(stage_line, className="monitor-stage"),
             html.Div(counts, className="monitor-counts"),
             html.Progress(value=str(data["finished"]), max=str(max(data["expected"], 1)), style={"width": "40em"}),
             html.Span(f" {100 * share:.1f} %"), html.P(rate_line, className="monitor-rate"),
             html.H4("Stages"), html.Div(_table(stages), className="monitor-stages"),
             html.H4(f"Latest failures ({data['failed']:,} in all)"),
             html.Div(_table(failures) if len(failures) else "none", className="monitor-failures")]
    if data.get("infill_rounds"):
        from ..report.query import rounds_scored

        scored = rounds_scored(data["infill_rounds"])
        front = ["balanced_score", "mean_score", "score_gain"] if scored else ["hypervolume", "hypervolume_gain"]
        rounds = pd.DataFrame(data["infill_rounds"]).reindex(columns=["round", "n_added", "n_runs", *front,
                                                                      "verification_error", "stop"])
        parts += [html.H4("Infill rounds (verified-front " + ("decision scores, lower is better" if scored else
                                                             "hypervolume") + ", verification error %, designs added)"),
                  html.Div(_table(rounds), className="monitor-infill")]
    if data.get("run"):
        run = data["run"]
        parts.append(html.P(f"run started here: process {run['pid']}, "
                            + ("still running" if run["returncode"] is None else f"ended with code {run['returncode']}")
                            + f"; output in {run['log']}"))
    parts.append(html.P(f"read at {time.strftime('%H:%M:%S', time.gmtime(data['read_at']))} UTC (read-only)",
                        style={"color": "#777"}))
    return parts


# ==========================================================================================
# Explore: thresholds
# ==========================================================================================
def threshold_values(thresholds: pd.DataFrame, values: Sequence[Sequence[float]] | None
                     ) -> dict[str, tuple[float | None, float | None]]:
    """Slider positions as thresholds: a slider at the end of its range leaves that side open."""
    out = {}
    for k, row in enumerate(thresholds.itertuples(index=False)):
        if values is None or k >= len(values) or values[k] is None:
            lo, hi = row.lower, row.upper
        else:
            a, b = values[k]
            lo = None if a <= row.lo else float(a)
            hi = None if b >= row.hi else float(b)
        out[row.output] = (lo, hi)
    return out


def count_thresholds(state: DashboardState, values: Sequence[Sequence[float]] | None) -> dict:
    """How many candidates meet the sliders' thresholds (JSON-able), or that the set is not ready.

    Returns
    -------
    dict
        ``ready`` (bool), ``text``, and when ready ``n_feasible``, ``n_candidates``,
        ``exact``, ``thresholds`` (output -> [lower, upper]) and ``table`` (records of
        :attr:`Feasible.table`).
    """
    c = state.candidates()
    if c is None:
        return {"ready": False, "text": "no search result yet"}
    ex = state.explore()
    th = state.thresholds(c)
    chosen = threshold_values(th, values)
    res = dq.feasible(c, chosen, ex.variable_limits if ex else ())
    text = (f"{res.n_feasible:,} of {res.n_candidates:,} candidates meet every threshold"
            + ("" if res.exact else " (estimated)"))
    return {"ready": True, "text": text, "n_feasible": res.n_feasible, "n_candidates": res.n_candidates,
            "exact": res.exact, "note": c.note if c.exact else f"{c.note}; {state.candidate_status()}",
            "thresholds": {k: list(v) for k, v in chosen.items()},
            "table": res.table.to_dict("records")}


def slider_step(span: float) -> float | None:
    """The largest step of 1, 2 or 5 times a power of ten giving at least 500 steps over *span* (None for no
    span): round numbers, which the slider's number boxes show whole."""
    if not span > 0 or not math.isfinite(span):
        return None
    raw = span / 500
    power = 10.0 ** math.floor(math.log10(raw))
    return max(m * power for m in (1, 2, 5) if m * power <= raw * 1.000001)


def _threshold_sliders(state: DashboardState) -> list:
    c = state.candidates()
    r = state.reader()
    if c is None or r is None:
        return [html.P("no search result yet")]
    th = state.thresholds(c)
    out = []
    for row in th.itertuples(index=False):
        step = slider_step(row.hi - row.lo)
        start = [row.lo if row.lower is None else max(row.lower, row.lo),
                 row.hi if row.upper is None else min(row.upper, row.hi)]
        out.append(html.Div([
            html.Div(f"{axis_label(row.output, r.units())} ({row.sense})", style={"fontSize": "12px"}),
            dcc.RangeSlider(id={"type": "threshold", "index": row.output}, min=row.lo, max=row.hi, step=step,
                            value=start, marks=None, allowCross=False,
                            tooltip={"placement": "bottom", "always_visible": False}),
        ], style={"marginBottom": "0.4em"}))
    return out


# ==========================================================================================
# Explore: brushing, selection, figures
# ==========================================================================================
def setup_base(state: DashboardState, model: str | None) -> dict:
    """The study file the form starts from: the current one, or the built-in model's template."""
    if model is None and state.file.exists():
        try:
            return sf.file_data(state.file)
        except ChassisoptError:
            pass
    name = state.folder.name.replace(" ", "-") or "study"
    name = "".join(ch if ch.isalnum() or ch in "_-" else "-" for ch in name) or "study"
    return sf.template_data(model or "quarter_car", name=name)


def setup_text(base: Mapping, values: Mapping) -> str:
    """The study file's text for the form's values."""
    return sf.toml_text(sf.apply_form(base, values), header="chassisopt study file (written by the dashboard's Set up)")


def setup_check(state: DashboardState, text: str) -> tuple[bool, str]:
    """Check the text as ``chassisopt validate`` would; returns (ok, the message validate prints)."""
    try:
        s = sf.check_study_text(text, state.file)
    except ChassisoptError as exc:
        return False, f"error: {exc}"
    from ..study.results import validated_line

    return True, validated_line(s)


def setup_write(state: DashboardState, text: str, overwrite: bool) -> tuple[bool, str]:
    """Write the study file after the same check; an existing file only with *overwrite*."""
    ok, message = setup_check(state, text)
    if not ok:
        return False, message + " (nothing written)"
    if state.file.exists() and not overwrite:
        return False, f"{state.file}: already exists; tick 'overwrite' to replace it (nothing written)"
    state.folder.mkdir(parents=True, exist_ok=True)
    state.file.write_text(text, encoding="utf-8")
    return True, f"wrote {state.file}; next: chassisopt run {state.file}"


def _input(id_: dict, value: object, width: str = "7em") -> dcc.Input:
    return dcc.Input(id=id_, value="" if value is None else str(value), type="text", debounce=True,
                     style={"width": width})


def _setup_form(values: dict) -> list:
    var_rows = [html.Tr([html.Th(h, style=_CELL) for h in ("variable", "unit", "admissible", "lower", "upper",
                                                           "reference", "include")])]
    for row in values["variables"]:
        name = row["variable"]
        var_rows.append(html.Tr([
            html.Td(name, style=_CELL), html.Td(row["unit"], style=_CELL), html.Td(row["admissible"], style=_CELL),
            *[html.Td(_input({"type": f"var-{k}", "index": name}, row[k]), style=_CELL)
              for k in ("lower", "upper", "reference")],
            html.Td(dcc.Dropdown(id={"type": "var-include", "index": name}, options=["yes", "no"],
                                 value=row["include"], clearable=False, style={"width": "6em"}), style=_CELL)]))
    idx_rows = [html.Tr([html.Th(h, style=_CELL) for h in ("index", "unit", "objective", "target",
                                                           "constraint min", "constraint max")])]
    for row in values["indexes"]:
        name = row["index"]
        idx_rows.append(html.Tr([
            html.Td(name, style=_CELL), html.Td(row["unit"], style=_CELL),
            html.Td(dcc.Dropdown(id={"type": "idx-objective", "index": name},
                                 options=["default", "min", "max", "target", "no"], value=row["objective"],
                                 clearable=False, style={"width": "7em"}), style=_CELL),
            *[html.Td(_input({"type": f"idx-{k}", "index": name}, row[k]), style=_CELL)
              for k in ("target", "min", "max")]]))
    budgets = [html.Span([html.Label(key + " ", htmlFor=f"budget-{key}"),
                          _input({"type": "budget", "index": key}, val, "8em")], style={"marginRight": "1.2em"})
               for key, val in values["budgets"].items()]
    return [
        html.Div([html.Label("name "), _input({"type": "study", "index": "name"}, values["name"], "14em"),
                  html.Label(" seed "), _input({"type": "study", "index": "seed"}, values["seed"], "5em")]),
        html.H4("Running conditions"),
        dcc.Checklist(id="setup-conditions", options=values["all_conditions"], value=values["conditions"],
                      inline=True),
        html.H4("Design variables"), html.Table(var_rows, style=_TABLE),
        html.H4("Objectives and constraints (indexes of the chosen conditions)"), html.Table(idx_rows, style=_TABLE),
        html.H4("Budgets"), html.Div(budgets),
        html.Div([html.Label("surrogates "),
                  dcc.Checklist(id="setup-kinds", options=["linear", "quadratic", "kriging", "neural"],
                                value=values["kinds"], inline=True)]),
    ]


def _collect(model: str, study: list, study_ids: list, conditions: list, kinds: list, var_vals: dict,
             idx_vals: dict, budgets: list, budget_ids: list, base_values: dict) -> dict:
    """Form components' values as the dict :func:`studyform.apply_form` takes."""
    s = {i["index"]: v for i, v in zip(study_ids, study)}
    variables = []
    for row in base_values["variables"]:
        n = row["variable"]
        variables.append({**row, **{k: var_vals[k].get(n, row[k]) for k in ("lower", "upper", "reference", "include")}})
    indexes = []
    for row in base_values["indexes"]:
        n = row["index"]
        indexes.append({**row, **{k: idx_vals[k].get(n, row[k]) for k in ("objective", "target", "min", "max")}})
    return {"model": model, "name": s.get("name"), "seed": s.get("seed"), "conditions": conditions,
            "all_conditions": base_values["all_conditions"],
            "variables": variables, "indexes": indexes, "kinds": kinds,
            "budgets": {i["index"]: v for i, v in zip(budget_ids, budgets)}}


# ==========================================================================================
# The app
# ==========================================================================================
def _explore_layout(state: DashboardState) -> html.Div:
    return html.Div([
        html.Div(id="explore-status"),
        html.Div([
            html.Div([html.H4("Thresholds (criteria constraints)"),
                      html.Div(id="threshold-count", style={"fontWeight": "bold", "fontSize": "16px"}),
                      html.Div(id="threshold-note", style={"color": "#777", "fontSize": "12px"}),
                      html.Div(id="threshold-sliders"), html.Div(id="threshold-binding")],
                     style={"flex": "0 0 32em", "paddingRight": "1.5em"}),
            html.Div([
                html.Div([html.Label("colour "),
                          dcc.Dropdown(id="colour-by", options=[
                              {"label": "robustness index", "value": "robust_index"},
                              {"label": "k-optimality (verified)", "value": "k_optimality"},
                              {"label": "verified", "value": "verified"}, {"label": "none", "value": "none"}],
                              value="robust_index", clearable=False, style={"width": "16em"}),
                          html.Label(" show only "),
                          dcc.Checklist(id="filters", options=[
                              {"label": "robust", "value": "robust"}, {"label": "verified", "value": "verified"},
                              {"label": "meeting the thresholds", "value": "thresholds"}], value=[], inline=True),
                          html.Button("clear selection", id="clear-selection", n_clicks=0)],
                         style={"display": "flex", "alignItems": "center", "gap": "0.6em"}),
                html.Div(id="selected-count", style={"fontWeight": "bold", "fontSize": "16px", "margin": "0.4em 0"}),
                html.Div([html.Label("axes "),
                          dcc.Dropdown(id="parallel-axes", multi=True, placeholder="axes of the parallel coordinates",
                                       style={"flex": "1 1 auto"})],
                         style={"display": "flex", "alignItems": "center", "gap": "0.6em"}),
                dcc.Graph(id="parcoords", config={"displaylogo": False}),
                html.Div([html.Label("x "), dcc.Dropdown(id="scatter-x", clearable=False, style={"width": "22em"}),
                          html.Label(" y "), dcc.Dropdown(id="scatter-y", clearable=False, style={"width": "22em"})],
                         style={"display": "flex", "alignItems": "center", "gap": "0.6em"}),
                dcc.Graph(id="scatter", config={"displaylogo": False}),
            ], style={"flex": "1 1 auto", "minWidth": "0"}),
        ], style={"display": "flex"}),
        html.H4("Selected designs"), html.Div(id="selected-table"),
        html.H4("Picked design"),
        dcc.Dropdown(id="pick-verified", placeholder="or pick a verified design", style={"width": "30em"}),
        html.Div(id="picked-title"), html.Div(id="picked-table"),
        dcc.Store(id="brush", data={}), dcc.Store(id="polygon", data=None), dcc.Store(id="picked", data=None),
        dcc.Store(id="explore-key", data=None),
        dcc.Interval(id="explore-poll", interval=1500, n_intervals=0),
    ])


def create_app(state: DashboardState) -> Dash:
    """The Dash app for *state* (debug off, every asset served from the installed packages)."""
    app = Dash(__name__, title="chassisopt dashboard", serve_locally=True, update_title=None,
               suppress_callback_exceptions=True)
    app.server.config.update(DEBUG=False, TESTING=False, PROPAGATE_EXCEPTIONS=False)
    app.enable_dev_tools(debug=False, dev_tools_ui=False, dev_tools_props_check=False,
                         dev_tools_serve_dev_bundles=False, dev_tools_hot_reload=False,
                         dev_tools_silence_routes_logging=True, dev_tools_prune_errors=True)
    app.index_string = app.index_string.replace("</head>", "<style>.chassisopt-table td, .chassisopt-table th "
                                                "{border: 1px solid #ddd; padding: 2px 6px; text-align: right}"
                                                ".dash-range-slider-input {min-width: 7em}"
                                                "</style></head>")
    app.layout = html.Div([
        html.H2(f"chassisopt dashboard: {state.file}"),
        dcc.Tabs(id="tabs", value="explore" if state.file.exists() else "setup", children=[
            dcc.Tab(label="Monitor", value="monitor", children=[
                html.Div(id="monitor"), dcc.Interval(id="monitor-poll", interval=1000, n_intervals=0),
                dcc.Store(id="monitor-history", data=[])]),
            dcc.Tab(label="Explore", value="explore", children=[_explore_layout(state)]),
            dcc.Tab(label="Set up", value="setup", children=[
                html.Div([html.Label("start from "),
                          dcc.Dropdown(id="setup-model", options=[{"label": "the current study file", "value": ""}]
                                       + [{"label": f"{n}: {e.description}", "value": n}
                                          for n, e in BUILTIN_MODELS.items()],
                                       value="" if state.file.exists() else "quarter_car", clearable=False,
                                       style={"width": "50em"})],
                         style={"display": "flex", "alignItems": "center", "gap": "0.6em"}),
                html.Div(id="setup-form"),
                html.Div([html.Button("check", id="setup-check", n_clicks=0),
                          html.Button("write study file", id="setup-write", n_clicks=0),
                          dcc.Checklist(id="setup-overwrite", options=[{"label": "overwrite", "value": "yes"}],
                                        value=[], inline=True),
                          *([html.Button("run the study", id="setup-run", n_clicks=0)] if state.allow_run else [])],
                         style={"display": "flex", "gap": "0.8em", "margin": "0.8em 0"}),
                html.Pre(id="setup-message", style={"whiteSpace": "pre-wrap"}),
                html.P("Starting the run is a command-line action (chassisopt run) unless the dashboard was "
                       "started with --allow-run." if not state.allow_run else
                       "This dashboard was started with --allow-run: 'run the study' starts chassisopt run.",
                       style={"color": "#777"}),
                html.Details([html.Summary("study file text"), html.Pre(id="setup-preview")]),
                dcc.Store(id="setup-base"), dcc.Store(id="setup-values")]),
        ]),
    ], style=_PAGE)
    _monitor_callbacks(app, state)
    _explore_callbacks(app, state)
    _setup_callbacks(app, state)
    return app


def _monitor_callbacks(app: Dash, state: DashboardState) -> None:
    @app.callback(Output("monitor", "children"), Output("monitor-history", "data"),
                  Input("monitor-poll", "n_intervals"), State("monitor-history", "data"))
    def _monitor(_n, history):
        data = monitor_data(state)
        history = list(history or [])
        if data.get("available"):
            history = (history + [[data["read_at"], data["finished"]]])[-120:]
        return _monitor_view(data, history), history


def _explore_callbacks(app: Dash, state: DashboardState) -> None:
    @app.callback(Output("explore-status", "children"), Output("threshold-sliders", "children"),
                  Output("scatter-x", "options"), Output("scatter-y", "options"), Output("scatter-x", "value"),
                  Output("scatter-y", "value"), Output("pick-verified", "options"), Output("explore-key", "data"),
                  Output("explore-poll", "disabled"),
                  Input("explore-poll", "n_intervals"), State("explore-key", "data"))
    def _load(_n, key):
        ex = state.explore()
        if ex is None:
            r = state.reader()
            why = state.why_not if r is None else "; ".join(
                f"{m['what']}: {m['status']} ({m['why']})" for m in dq.q.missing(r)[:3]) or "no search result yet"
            return (html.P(f"nothing to explore yet: {why}"), [], [], [], None, None, [], None,
                    False)
        c = state.candidates()
        exact = c is not None and c.exact
        new_key = [str(k) for k in ex.key] + [exact]
        if key == new_key:
            return (no_update,) * 8 + (exact,)
        options = [{"label": axis_label(n, ex.units), "value": n} for n in ex.outputs]
        x, y = ex.pairs[0] if ex.pairs else (ex.outputs[0], ex.outputs[min(1, len(ex.outputs) - 1)])
        verified = []
        if ex.verified is not None:
            for i, row in ex.verified.iterrows():
                tags = [t for t in ("chosen", "balanced", "knee") if row[t]]
                verified.append({"label": f"verified design {i} (front row {row['front_row']})"
                                          + (f" - {', '.join(tags)}" if tags else "")
                                          + ("" if row["ok"] else " - failed"), "value": int(row["front_row"])})
        status = html.P(f"{ex.n_candidates:,} candidates searched, {ex.n_feasible:,} feasible under the study's "
                        f"constraints, {len(ex.front):,} Pareto-optimal, "
                        f"{0 if ex.verified is None else len(ex.verified):,} verified")
        return status, _threshold_sliders(state), options, options, x, y, verified, new_key, exact

    @app.callback(Output("threshold-count", "children"), Output("threshold-note", "children"),
                  Output("threshold-binding", "children"),
                  Input({"type": "threshold", "index": ALL}, "value"), Input("explore-key", "data"))
    def _count(values, _key):
        res = count_thresholds(state, values or None)
        if not res["ready"]:
            return res["text"], "", ""
        table = pd.DataFrame(res["table"])
        table = table[table["binding"] | (table["violated"] > 0)]
        binding = (html.Div([html.Div("which thresholds bind (relaxing one alone would admit):"),
                             _table(table[["output", "lower", "upper", "violated", "only_this"]])])
                   if len(table) else html.Div("no threshold binds"))
        return res["text"], res["note"], binding

    @app.callback(Output("brush", "data"), Input("parcoords", "restyleData"), Input("clear-selection", "n_clicks"),
                  State("brush", "data"), prevent_initial_call=True)
    def _brush(restyle, _clear, brush):
        ex = state.explore()
        if ex is None or ctx.triggered_id == "clear-selection":
            return {}
        return brush_from_restyle(restyle, brush, parallel_columns(ex))

    @app.callback(Output("polygon", "data"), Input("scatter", "selectedData"), Input("clear-selection", "n_clicks"),
                  Input("scatter-x", "value"), Input("scatter-y", "value"), prevent_initial_call=True)
    def _polygon(selected, _clear, x, y):
        if ctx.triggered_id != "scatter":
            return None
        return polygon_from_selection(selected, x, y)

    @app.callback(Output("parcoords", "figure"), Input("colour-by", "value"), Input("filters", "value"),
                  Input("explore-key", "data"), Input("clear-selection", "n_clicks"), Input("parallel-axes", "value"),
                  State("brush", "data"))
    def _parcoords(colour, filters, key, _clear, axes, brush):
        ex = state.explore()
        if ex is None or key is None:
            return {}
        return parallel_figure(ex, colour, {} if ctx.triggered_id == "clear-selection" else brush, filters or [],
                               axes=axes or None)

    @app.callback(Output("scatter", "figure"), Output("selected-count", "children"),
                  Output("selected-table", "children"),
                  Input("scatter-x", "value"), Input("scatter-y", "value"), Input("brush", "data"),
                  Input("polygon", "data"), Input("filters", "value"), Input("picked", "data"),
                  Input({"type": "threshold", "index": ALL}, "value"), State("explore-key", "data"))
    def _selection(x, y, brush, polygon, filters, picked, values, key):
        trigger = ctx.triggered_id
        if isinstance(trigger, Mapping) and trigger.get("type") == "threshold" and "thresholds" not in (filters or []):
            return no_update, no_update, no_update  # the thresholds do not filter the front now
        ex = state.explore()
        if ex is None or key is None or x is None or y is None:
            return {}, "", ""
        thresholds = None
        if "thresholds" in (filters or []):
            c = state.candidates()
            if c is not None:
                thresholds = threshold_values(state.thresholds(c), values or None)
        if polygon is not None and (polygon["x"], polygon["y"]) != (x, y):
            polygon = None
        mask = selection_mask(ex, brush, polygon, filters or [], thresholds)
        active = bool(brush) or polygon is not None or bool(filters)
        count = f"{int(mask.sum()):,} of {len(mask):,} Pareto designs selected"
        return (scatter_figure(ex, x, y, mask, picked, active=active), count,
                html.Div(_table(selected_table(ex, mask, max_rows=50)),
                         style={"maxHeight": "24em", "overflow": "auto"}))

    @app.callback(Output("picked", "data"), Input("scatter", "clickData"), Input("pick-verified", "value"),
                  prevent_initial_call=True)
    def _pick(click, verified_row):
        if ctx.triggered_id == "pick-verified":
            return None if verified_row is None else {"row": int(verified_row)}
        return pick_from_click(click) or no_update

    @app.callback(Output("picked-title", "children"), Output("picked-table", "children"), Input("picked", "data"))
    def _improvement(picked):
        ex = state.explore()
        if ex is None:
            return "", ""
        title, table = picked_improvement(state, ex, picked)
        return title, (_table(table) if table is not None else "")


def _setup_callbacks(app: Dash, state: DashboardState) -> None:
    @app.callback(Output("setup-form", "children"), Output("setup-base", "data"), Output("setup-values", "data"),
                  Input("setup-model", "value"))
    def _form(model):
        base = setup_base(state, model or None)
        values = sf.form_values(base)
        return _setup_form(values), base, values

    fields = [Input({"type": "study", "index": ALL}, "value"), State({"type": "study", "index": ALL}, "id"),
              Input("setup-conditions", "value"), Input("setup-kinds", "value")]
    fields += [Input({"type": f"var-{k}", "index": ALL}, "value") for k in ("lower", "upper", "reference", "include")]
    fields += [State({"type": "var-lower", "index": ALL}, "id")]
    fields += [Input({"type": f"idx-{k}", "index": ALL}, "value") for k in ("objective", "target", "min", "max")]
    fields += [State({"type": "idx-objective", "index": ALL}, "id")]
    fields += [Input({"type": "budget", "index": ALL}, "value"), State({"type": "budget", "index": ALL}, "id")]

    @app.callback(Output("setup-preview", "children"), Output("setup-message", "children"),
                  Input("setup-check", "n_clicks"), Input("setup-write", "n_clicks"),
                  *([Input("setup-run", "n_clicks")] if state.allow_run else []),
                  State("setup-model", "value"), State("setup-base", "data"), State("setup-values", "data"),
                  State("setup-overwrite", "value"), *fields, prevent_initial_call=True)
    def _setup(*args):
        args = list(args)
        args = args[2:] if not state.allow_run else args[3:]
        model, base, base_values, overwrite, study, study_ids, conditions, kinds, *rest = args
        var_vals = dict(zip(("lower", "upper", "reference", "include"), rest[:4]))
        var_ids = rest[4]
        idx_vals = dict(zip(("objective", "target", "min", "max"), rest[5:9]))
        idx_ids = rest[9]
        budgets, budget_ids = rest[10], rest[11]
        if base is None or base_values is None:
            return no_update, no_update
        var_map = {k: {i["index"]: v for i, v in zip(var_ids, vals)} for k, vals in var_vals.items()}
        idx_map = {k: {i["index"]: v for i, v in zip(idx_ids, vals)} for k, vals in idx_vals.items()}
        values = _collect(model or base_values["model"], study, study_ids, conditions, kinds, var_map, idx_map,
                          budgets, budget_ids, base_values)
        text = setup_text(base, values)
        trigger = ctx.triggered_id
        if trigger == "setup-write":
            return text, setup_write(state, text, "yes" in (overwrite or []))[1]
        if trigger == "setup-run":
            ok, message = setup_check(state, text)
            return text, state.start_run() if ok and state.file.exists() else message
        return text, setup_check(state, text)[1]
