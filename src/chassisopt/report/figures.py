"""Interactive figures (plotly), one function per figure, each returning a ``plotly.graph_objects.Figure``.

Every function takes an open :class:`~chassisopt.report.query.StudyReader` and
returns None when the stage it shows has not run (the report then says what is
missing). Values are shown in the units of their variable or index; the
figures only read the query layer, so a notebook, the report and the dashboard
draw the same pictures from the same numbers.

Functions
---------
coverage_figure       histograms of the training designs per variable (ok and failed)
correlation_figure    Spearman heat map, kept and dropped indexes marked
parity_figure         exact against predicted on the validation designs, per output
pareto_figure         one projection of the front on a pair of objectives (seed Fig. 6 and 8)
parallel_figure       parallel coordinates of the Pareto designs over variables and objectives
front_spread_figure   quantiles of a large front per variable and objective
robustness_figure     robustness index over the front, with the robust level
robust_share_figure   share of the front robust per level
verification_figure   predicted against exact on the verified designs
improvement_figure    Δ% against the reference of the chosen design (seed Tab. 10 as bars)
"""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from . import query as q

__all__ = ["coverage_figure", "correlation_figure", "parity_figure", "pareto_figure", "parallel_figure",
           "front_spread_figure", "robustness_figure", "robust_share_figure", "verification_figure", "improvement_figure", "COLORS"]

#: one colour per role, the same in the static figures
COLORS = {"cloud": "#b8b8b8", "front": "#1f77b4", "verified": "#d62728", "predicted": "#ff9896",
          "reference": "#000000", "chosen": "#2ca02c", "failed": "#d62728", "ok": "#1f77b4", "robust": "#2ca02c"}

#: bar colour of an improvement table's row by its verdict against the reference
VERDICT_COLOURS = {"better": COLORS["chosen"], "meets": COLORS["chosen"], "worse": COLORS["verified"],
                   "misses": COLORS["verified"]}
VERDICT_LEGEND = ("Δ% against the reference (negative is better for an index to minimise); green: better than the "
                  "reference, red: worse, grey: not judged")


def verdict_colours(verdicts) -> list[str]:
    """One colour per row of an improvement table: green better or met, red worse or missed, grey otherwise."""
    return [VERDICT_COLOURS.get(v, COLORS["cloud"]) for v in verdicts]


_LAYOUT = dict(template="plotly_white", margin=dict(l=60, r=20, t=50, b=50), font=dict(size=12))


#: traces with more points than this are drawn with WebGL (an SVG of 10^5 points stalls a browser)
WEBGL_ABOVE = 10_000


def _display(values) -> np.ndarray:
    """Values for drawing, as float32: half the page size, and 7 digits are plenty on a screen
    (the tables and exports keep the exact float64 values)."""
    return np.asarray(values, dtype=np.float32)


def _scatter(n: int):
    return go.Scattergl if n > WEBGL_ABOVE else go.Scatter


def _front_points(r: q.StudyReader) -> int:
    return r.study.spec.report.front_points


def _density(x: np.ndarray, y: np.ndarray, name: str, bins: int = 160) -> go.Heatmap:
    """Counts of designs per cell (empty cells transparent): every design counted, a few kB whatever their number."""
    finite = np.isfinite(x) & np.isfinite(y)
    counts, xe, ye = np.histogram2d(x[finite], y[finite], bins=bins)
    z = np.where(counts > 0, counts, np.nan).T
    return go.Heatmap(x=_display(0.5 * (xe[1:] + xe[:-1])), y=_display(0.5 * (ye[1:] + ye[:-1])), z=_display(z),
                      colorscale="Blues", zmin=0, showscale=True, colorbar=dict(title="designs", x=1.02),
                      name=name, showlegend=True, hovertemplate="%{z:.0f} designs<extra></extra>")


def axis_label(name: str, units: dict[str, str]) -> str:
    """An axis title: the index or variable name and its unit in brackets (none for a ratio, "-")."""
    unit = units.get(name, "")
    return f"{name} [{unit}]" if unit and unit != "-" else name


def _grid(n: int, cols: int = 3) -> tuple[int, int]:
    cols = max(1, min(cols, n))
    return math.ceil(n / cols), cols


def coverage_figure(r: q.StudyReader) -> go.Figure | None:
    """Histogram of each variable over the training designs, stacked by outcome (ok / failed)."""
    frame = q.designs(r, "train")
    if frame.empty:
        return None
    names = list(r.space.names)
    rows, cols = _grid(len(names), 4)
    units = r.units()
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=[axis_label(n, units) for n in names])
    failed = frame["status"] != "ok"
    for k, name in enumerate(names):
        var = r.space[name]
        bins = dict(start=var.lower, end=var.upper, size=(var.upper - var.lower) / 16)
        for label, mask in (("ok", ~failed), ("failed", failed)):
            fig.add_trace(go.Histogram(x=frame.loc[mask, name], xbins=bins, name=label, legendgroup=label,
                                       marker_color=COLORS[label], showlegend=k == 0),
                          row=k // cols + 1, col=k % cols + 1)
    fig.update_layout(barmode="stack", height=220 * rows + 60,
                      title=f"Design of experiments: {len(frame)} training designs ({int(failed.sum())} failed)",
                      **_LAYOUT)
    return fig


def correlation_figure(r: q.StudyReader) -> go.Figure | None:
    """Spearman rank correlation of the oriented objectives; dropped ones are marked ``(dropped)``."""
    corr, red = q.correlation(r), q.reduction(r)
    if corr is None or red is None:
        return None
    kept = set(red["kept"])
    labels = [n if n in kept else f"{n} (dropped)" for n in corr.index]
    text = np.where(np.isfinite(corr.to_numpy()), np.vectorize(lambda v: f"{v:.2f}")(np.nan_to_num(corr.to_numpy())),
                    "")
    fig = go.Figure(go.Heatmap(z=corr.to_numpy(), x=labels, y=labels, zmin=-1, zmax=1, colorscale="RdBu",
                               reversescale=True, text=text, texttemplate="%{text}" if len(labels) <= 20 else None,
                               colorbar=dict(title="Rs")))
    size = max(420, 26 * len(labels) + 260)
    fig.update_layout(title=f"Spearman rank correlation: {len(kept)} of {len(labels)} objectives kept "
                            f"(Rs > {red['threshold']:g} is redundant)", height=size,
                      yaxis=dict(autorange="reversed"), **_LAYOUT)
    return fig


def _parity_panels(title: str, pairs: list[tuple[str, np.ndarray, np.ndarray, str]], units: dict[str, str],
                   x_title: str, y_title: str) -> go.Figure:
    rows, cols = _grid(len(pairs), 3)
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=[f"{n} ({sub})" if sub else n
                                                              for n, _, _, sub in pairs])
    for k, (name, exact, pred, _) in enumerate(pairs):
        row, col = k // cols + 1, k % cols + 1
        finite = np.isfinite(exact) & np.isfinite(pred)
        lo = float(np.min([exact[finite].min(), pred[finite].min()])) if finite.any() else 0.0
        hi = float(np.max([exact[finite].max(), pred[finite].max()])) if finite.any() else 1.0
        fig.add_trace(go.Scatter(x=[lo, hi], y=[lo, hi], mode="lines", line=dict(color="#888", dash="dash"),
                                 showlegend=False, hoverinfo="skip"), row=row, col=col)
        fig.add_trace(go.Scatter(x=exact, y=pred, mode="markers", marker=dict(size=5, color=COLORS["front"]),
                                 name=name, showlegend=False,
                                 hovertemplate=f"exact %{{x:.4g}}<br>predicted %{{y:.4g}} {units.get(name, '')}"),
                      row=row, col=col)
        fig.update_xaxes(title_text=x_title if row == rows else None, row=row, col=col)
        fig.update_yaxes(title_text=y_title if col == 1 else None, row=row, col=col)
    fig.update_layout(title=title, height=300 * rows + 60, **_LAYOUT)
    return fig


def parity_figure(r: q.StudyReader) -> go.Figure | None:
    """Exact against predicted values on the held-out validation designs, one panel per output."""
    data = q.parity(r)
    if data is None or data.empty:
        return None
    pairs = [(name, g["exact"].to_numpy(), g["predicted"].to_numpy(), str(g["kind"].iloc[0]))
             for name, g in data.groupby("output", sort=False)]
    return _parity_panels(f"Validation: predicted against exact on {data['position'].nunique()} held-out designs "
                          "(chosen surrogate per output)", pairs, r.units(), "exact", "predicted")


def pareto_figure(r: q.StudyReader, a: str, b: str, *, cloud_points: int = 5000) -> go.Figure | None:
    """The front projected on objectives *a* and *b*: candidate cloud (decimated), surrogate front,
    verified designs (predicted and exact), reference and chosen design."""
    fr = q.front(r)
    if fr is None:
        return None
    units = r.units()
    fig = go.Figure()
    cl = q.cloud(r, cloud_points)
    if cl is not None and len(cl) and a in cl and b in cl:
        fig.add_trace(_scatter(len(cl))(x=_display(cl[a]), y=_display(cl[b]), mode="markers",
                                        name=f"candidates (sample of {len(cl):,})",
                                        marker=dict(size=3, color=COLORS["cloud"]), hoverinfo="skip"))
    # the candidate number on hover, where the page can afford a third array per point
    hover = dict(customdata=fr["candidate"].to_numpy(dtype=np.int32),
                 hovertemplate="candidate %{customdata}<br>%{x:.4g}, %{y:.4g}<extra></extra>") \
        if len(fr) <= WEBGL_ABOVE else dict(hovertemplate="%{x:.4g}, %{y:.4g}<extra></extra>")
    if len(fr) <= _front_points(r):
        fig.add_trace(_scatter(len(fr))(x=_display(fr[a]), y=_display(fr[b]), mode="markers",
                                        name=f"surrogate Pareto set ({len(fr):,})",
                                        marker=dict(size=4, color=COLORS["front"]), **hover))
    else:
        # a mark per design would stall the browser: the density of every front design instead
        fig.add_trace(_density(fr[a].to_numpy(), fr[b].to_numpy(), f"surrogate Pareto set ({len(fr):,})"))
    ver = q.verified(r)
    if ver is not None and f"{a}.exact" in ver and f"{b}.exact" in ver:
        ok = ver["ok"]
        fig.add_trace(go.Scatter(x=ver[f"{a}.predicted"], y=ver[f"{b}.predicted"], mode="markers",
                                 name=f"verified, predicted ({len(ver)})",
                                 marker=dict(size=7, color=COLORS["predicted"], symbol="circle-open")))
        fig.add_trace(go.Scatter(x=ver.loc[ok, f"{a}.exact"], y=ver.loc[ok, f"{b}.exact"], mode="markers",
                                 name=f"verified, exact ({int(ok.sum())})",
                                 marker=dict(size=7, color=COLORS["verified"], symbol="x")))
    ref = q.reference_values(r)
    if ref is not None:
        fig.add_trace(go.Scatter(x=[ref[a]], y=[ref[b]], mode="markers", name="reference design",
                                 marker=dict(size=14, color=COLORS["reference"], symbol="star")))
    if ver is not None and ver["chosen"].any():
        row = ver[ver["chosen"]].iloc[0]
        fig.add_trace(go.Scatter(x=[row[f"{a}.exact"]], y=[row[f"{b}.exact"]], mode="markers",
                                 name="chosen design", marker=dict(size=13, color=COLORS["chosen"],
                                                                   symbol="diamond", line=dict(width=1))))
    for c in r.study.constraints():  # thresholds on the projected indexes
        for bound in (c.min, c.max):
            if bound is None:
                continue
            if c.name == a:
                fig.add_vline(x=bound, line=dict(color="#555", dash="dot"), annotation_text=f"{c.name} limit")
            elif c.name == b:
                fig.add_hline(y=bound, line=dict(color="#555", dash="dot"), annotation_text=f"{c.name} limit")
    fig.update_layout(title=f"Pareto projection: {a} against {b}", xaxis_title=axis_label(a, units),
                      yaxis_title=axis_label(b, units), height=480, legend=dict(orientation="h", y=-0.2), **_LAYOUT)
    return fig


def parallel_figure(r: q.StudyReader) -> go.Figure | None:
    """Parallel coordinates of the surrogate Pareto designs over the variables and the kept objectives,
    coloured by the robustness index where the robust stage ran."""
    fr = q.front(r)
    if fr is None or fr.empty:
        return None
    units = r.units()
    names = list(r.space.names) + [o.name for o in r.kept_objectives() if o.name in fr]
    title = f"Parallel coordinates of the {len(fr):,} Pareto designs (variables, then objectives)"
    whole = fr
    if len(fr) > _front_points(r):
        # one line per design would stall the browser: the verified designs as lines, the whole front
        # as its spread per axis (front_spread_figure)
        ver = q.verified(r)
        if ver is None or ver.empty:
            return None
        fr = fr.iloc[ver["front_row"].to_numpy()]
        title = (f"Parallel coordinates of the {len(fr):,} verified designs (predicted values); the spread of all "
                 f"{len(whole):,} Pareto designs is in the next figure")
    dims = []
    for n in names:
        values = _display(fr[n])
        lo, hi = float(np.nanmin(whole[n])), float(np.nanmax(whole[n]))
        if n in r.space.names:  # variables on their whole study range: where the front sits in it
            lo, hi = r.space[n].lower, r.space[n].upper
        dims.append(dict(label=axis_label(n, units), values=values, range=[lo, hi] if hi > lo else [lo - 1, lo + 1]))
    color = _display(fr["robust_index"] if "robust_index" in fr else fr[names[-1]])
    cbar = "robustness index" if "robust_index" in fr else names[-1]
    # long names: slanted labels, and room above the axes for them
    longest = max(len(d["label"]) for d in dims)
    fig = go.Figure(go.Parcoords(dimensions=dims, labelangle=-30, labelside="top",
                                 line=dict(color=color, colorscale="Viridis", showscale=True,
                                           colorbar=dict(title=cbar))))
    fig.update_layout(title=title, height=480 + 5 * longest,
                      **{**_LAYOUT, "margin": dict(l=60, r=80, t=80 + 5 * longest, b=40)})
    return fig


def front_spread_figure(r: q.StudyReader) -> go.Figure | None:
    """Where the Pareto designs lie on each variable (share of its study range) and each objective (share
    of its spread over the front): box plots from the quantiles of every front design, with the
    reference and the chosen design marked. Drawn for fronts above ``[report] front_points``."""
    fr = q.front(r)
    if fr is None or len(fr) <= _front_points(r):
        return None
    names = list(r.space.names) + [o.name for o in r.kept_objectives() if o.name in fr]
    ref, ver = q.reference_values(r), q.verified(r)
    chosen = ver[ver["chosen"]].iloc[0] if ver is not None and ver["chosen"].any() else None
    fig = go.Figure()
    for n in names:
        values = fr[n].to_numpy(dtype=float)
        if n in r.space.names:
            lo, hi = r.space[n].lower, r.space[n].upper
        else:
            lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
        span = hi - lo if hi > lo else 1.0
        q0, q05, q25, q50, q75, q95, q100 = (np.nanpercentile(values, [0, 5, 25, 50, 75, 95, 100]) - lo) / span
        fig.add_trace(go.Box(x=[n], q1=[q25], median=[q50], q3=[q75], lowerfence=[q05], upperfence=[q95],
                             marker_color=COLORS["front"], name=n, showlegend=False,
                             hovertemplate=f"{n}: 5/25/50/75/95 % of {len(fr):,} designs<extra></extra>"))
        fig.add_trace(go.Scatter(x=[n, n], y=[q0, q100], mode="markers", marker=dict(symbol="line-ew-open", size=10,
                                 color=COLORS["front"]), showlegend=False, hoverinfo="skip"))
        marks = [("reference design", COLORS["reference"], "star",
                  (ref[n] if n in ref.index else r.space[n].reference) if ref is not None else None)]
        if chosen is not None:
            marks.append(("chosen design", COLORS["chosen"], "diamond",
                          chosen[n] if n in r.space.names else chosen.get(f"{n}.exact")))
        for label, color, symbol, value in marks:
            if value is not None and np.isfinite(value):
                fig.add_trace(go.Scatter(x=[n], y=[(value - lo) / span], mode="markers", name=label,
                                         legendgroup=label, showlegend=n == names[0],
                                         marker=dict(size=11, color=color, symbol=symbol)))
    fig.update_layout(title=f"Spread of the {len(fr):,} Pareto designs per variable and objective (box: 25-75 %, "
                            "whiskers: 5-95 %, ticks: min and max)", yaxis_title="share of the range",
                      height=520, xaxis=dict(tickangle=-40), **_LAYOUT)
    return fig


def robustness_figure(r: q.StudyReader) -> go.Figure | None:
    """Distribution of the minimum-sensitivity robustness index over the front, with the robust level."""
    fr, info = q.front(r), q.robustness(r)
    if fr is None or info is None or "robust_index" not in fr:
        return None
    idx = fr["robust_index"].to_numpy()
    fig = go.Figure(go.Histogram(x=idx, nbinsx=40, marker_color=COLORS["front"], name="Pareto designs"))
    fig.add_vline(x=info["level"], line=dict(color=COLORS["robust"], dash="dash"),
                  annotation_text=f"level {info['level']:g}")
    fig.update_layout(title=f"Robustness: {info['n_robust']:,} of {info['n_front']:,} Pareto designs robust "
                            f"(tolerance {100 * info['tolerance']:g} % of each range)",
                      xaxis_title="robustness index (worst index change / front spread)",
                      yaxis_title="designs", height=380, **_LAYOUT)
    return fig


def robust_share_figure(r: q.StudyReader) -> go.Figure | None:
    """The share of the front robust per level, with the study's level marked."""
    curve = q.robust_share(r)
    if curve is None:
        return None
    a = curve.attrs
    fig = go.Figure(go.Scatter(x=curve["level"], y=curve["share_pct"], mode="lines+markers",
                               line=dict(color=COLORS["robust"]), name="robust share",
                               hovertemplate="level %{x:.3g}: %{y:.0f} % robust<extra></extra>"))
    fig.add_vline(x=a["level"], line=dict(color=COLORS["reference"], dash="dash"),
                  annotation_text=f"level {a['level']:.3g}: {a['n_robust']:,} of {a['n_front']:,}")
    fig.update_layout(title="Share of the Pareto designs robust per level", xaxis_title="robustness level",
                      yaxis_title="robust designs (% of the front)", yaxis=dict(range=[-3, 103]), height=380,
                      **_LAYOUT)
    return fig


def verification_figure(r: q.StudyReader) -> go.Figure | None:
    """Predicted against exact values of the verified designs, one panel per output."""
    ver = q.verified(r)
    rec = r.record("verify")
    if ver is None or rec is None:
        return None
    ok = ver["ok"]
    pairs = [(n, ver.loc[ok, f"{n}.exact"].to_numpy(), ver.loc[ok, f"{n}.predicted"].to_numpy(), "")
             for n in rec.outputs]
    if not ok.any():
        return None
    return _parity_panels(f"Verification: predicted against exact on {int(ok.sum())} Pareto designs",
                          pairs, r.units(), "exact", "predicted")


def improvement_figure(r: q.StudyReader) -> go.Figure | None:
    """Δ% against the reference per objective for the chosen design (negative is better for a minimised one)."""
    table = q.improvement(r)
    if table is None:
        return None
    colors = verdict_colours(table["verdict"])
    fig = go.Figure(go.Bar(x=table["delta_pct"], y=table["objective"], orientation="h", marker_color=colors,
                           customdata=np.column_stack([table["what"], table["verdict"]]),
                           hovertemplate="%{y} (%{customdata[0]}): %{x:+.2f} %, %{customdata[1]}<extra></extra>"))
    fig.update_layout(title=f"{table.attrs['label']}: Δ% against the reference ({table.attrs['summary']})",
                      xaxis_title=VERDICT_LEGEND,
                      height=120 + 28 * len(table), yaxis=dict(autorange="reversed"), **_LAYOUT)
    return fig
