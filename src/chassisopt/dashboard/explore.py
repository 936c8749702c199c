"""The Explore page's logic: brushing, lasso selection, the figures, the selected designs, a picked design.

Plain functions of the dashboard's :class:`~chassisopt.dashboard.state.ExploreData` and plain
values (numbers, lists, dicts), so that they are tested without a browser;
:mod:`chassisopt.dashboard.app` wires them to the page.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from ..report.figures import COLORS, axis_label
from . import queries as dq
from .state import DRAW_FRONT, DRAW_LINES, DashboardState, ExploreData

__all__ = ["parallel_columns", "default_axes", "influence", "MAX_AXES", "brush_from_restyle", "polygon_from_selection", "selection_mask", "parallel_figure",
           "scatter_figure", "selected_table", "pick_from_click", "picked_improvement"]


#: axes of the parallel coordinates by default (more are picked by hand)
MAX_AXES = 15


def parallel_columns(ex: ExploreData) -> list[str]:
    """Every axis the parallel coordinates can show, in order: design variables, then the surrogate outputs."""
    return list(ex.variables) + list(ex.outputs)


def influence(ex: ExploreData, *, sample: int = 5000) -> pd.Series:
    """Each design variable's influence on the front: its largest |Spearman ρ| with a kept objective.

    Computed on a seeded sample of at most *sample* front designs; descending.
    """
    objectives = [o for o in ex.objectives if o in ex.front] or [o for o in ex.outputs if o in ex.front]
    rows = np.random.default_rng(0).permutation(len(ex.front))[:sample]
    ranks = ex.front.iloc[np.sort(rows)][[*ex.variables, *objectives]].rank()
    rho = ranks.corr().loc[list(ex.variables), objectives].abs().max(axis=1).fillna(0.0)
    return rho.sort_values(ascending=False, kind="stable")


def default_axes(ex: ExploreData, limit: int = MAX_AXES) -> list[str]:
    """The axes shown first: the kept objectives, then the most influential variables, at most *limit* in all.

    In the order of :func:`parallel_columns` (variables first), so that brushing keeps its meaning.
    """
    objectives = [o for o in ex.objectives if o in ex.front][:limit]
    room = max(limit - len(objectives), 0)
    variables = set(influence(ex).index[:room]) if room else set()
    return [c for c in parallel_columns(ex) if c in variables or c in objectives]


def brush_from_restyle(restyle: Sequence | None, brush: Mapping | None, columns: Sequence[str]) -> dict:
    """Fold one parallel-coordinates ``restyleData`` event into the brushes (column -> list of [lo, hi])."""
    brush = dict(brush or {})
    if not restyle:
        return brush
    change = restyle[0] if isinstance(restyle, (list, tuple)) else restyle
    for key, value in (change or {}).items():
        if not key.startswith("dimensions[") or not key.endswith("].constraintrange"):
            continue
        j = int(key[len("dimensions["):key.index("]")])
        if j >= len(columns):
            continue
        # plotly sends the list of ranges, sometimes wrapped once more per trace
        if isinstance(value, list) and len(value) == 1 and isinstance(value[0], list) and value[0] \
                and isinstance(value[0][0], list):
            value = value[0]
        if not value:
            brush.pop(columns[j], None)
        elif isinstance(value[0], (int, float)):
            brush[columns[j]] = [[float(value[0]), float(value[1])]]
        else:
            brush[columns[j]] = [[float(a), float(b)] for a, b in value]
    return brush


def polygon_from_selection(selected: Mapping | None, x: str, y: str) -> dict | None:
    """A box or lasso drawn on the scatter as ``{"x", "y", "vertices"}``; None when nothing is drawn."""
    if not selected:
        return None
    if selected.get("range") and "x" in selected["range"] and "y" in selected["range"]:
        (x0, x1), (y0, y1) = selected["range"]["x"], selected["range"]["y"]
        vertices = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    elif selected.get("lassoPoints") and "x" in selected["lassoPoints"]:
        vertices = [list(p) for p in zip(selected["lassoPoints"]["x"], selected["lassoPoints"]["y"])]
    else:
        return None
    return {"x": x, "y": y, "vertices": vertices}


def selection_mask(ex: ExploreData, brush: Mapping | None, polygon: Mapping | None, filters: Sequence[str],
                   thresholds: Mapping[str, Sequence[float | None]] | None = None) -> np.ndarray:
    """Front designs selected by the brushes, the drawn polygon, the filters (robust, verified, thresholds)."""
    front = ex.front
    keep = dq.brushed(front, brush or {}, (polygon["x"], polygon["y"], polygon["vertices"]) if polygon else None)
    if "robust" in filters and "robust" in front:
        keep &= front["robust"].to_numpy(bool)
    if "verified" in filters:
        keep &= front["verified"].to_numpy(bool)
    if "thresholds" in filters and thresholds:
        for name, (lo, hi) in thresholds.items():
            v = front[name].to_numpy(float)
            if lo is not None:
                keep &= v >= lo
            if hi is not None:
                keep &= v <= hi
    return keep


def _colour(ex: ExploreData, by: str) -> tuple[np.ndarray | None, str]:
    f = ex.front
    if by == "robust_index" and "robust_index" in f:
        return f["robust_index"].to_numpy(float), "robustness index (lower is more robust)"
    if by == "k_optimality" and ex.verified is not None:
        k = np.full(len(f), -1.0)
        rows = ex.verified_row >= 0
        k[rows] = ex.verified["k_optimality"].to_numpy(float)[ex.verified_row[rows]]
        return k, "k-optimality (-1: not ranked)"
    if by == "verified":
        return f["verified"].to_numpy(float), "verified"
    return None, ""


@functools.lru_cache(maxsize=1)
def _template() -> dict:
    """The plotly_white template as plain JSON (a named template in a dict figure is not looked up)."""
    import plotly.io as pio

    return pio.templates["plotly_white"].to_plotly_json()


def _layout(**kw) -> dict:
    # figures are plain dicts: plotly.py's validation of a figure object costs more than the query behind it
    return {"template": _template(), "margin": {"l": 60, "r": 20, "t": 40, "b": 50}, "font": {"size": 12}, **kw}


def _trace(kind: str, x, y, name: str, marker: dict, **kw) -> dict:
    return {"type": kind, "x": np.asarray(x, float), "y": np.asarray(y, float), "mode": "markers", "name": name,
            "marker": marker, **kw}


def _marks(ex: ExploreData, columns: Sequence[str]) -> list[tuple[str, str, dict[str, float]]]:
    """The designs marked on the parallel coordinates: ``(name, colour, values by column)``.

    The chosen design (its exact indexes where verified) and the reference (its variables and
    exact indexes); a design with a column it has no value for is left out.
    """
    out = []
    if ex.verified is not None and "chosen" in ex.verified and ex.verified["chosen"].any():
        row = ex.verified[ex.verified["chosen"].to_numpy(bool)].iloc[0]
        values = {c: float(row[f"{c}.exact"] if f"{c}.exact" in row else row[c]) for c in columns
                  if f"{c}.exact" in row or c in row}
        out.append(("chosen", COLORS["chosen"], values))
    if ex.reference is not None and ex.reference_x is not None:
        ref = pd.concat([ex.reference_x, ex.reference])
        out.append(("reference", COLORS["reference"], {c: float(ref[c]) for c in columns if c in ref}))
    return [m for m in out if len(m[2]) == len(columns)]


def _viridis(lo: float, hi: float) -> list[list]:
    from plotly.colors import sequential

    stops = sequential.Viridis
    return [[lo + (hi - lo) * k / (len(stops) - 1), c] for k, c in enumerate(stops)]


def parallel_figure(ex: ExploreData, colour: str, brush: Mapping | None, filters: Sequence[str],
                    axes: Sequence[str] | None = None) -> dict:
    """Parallel coordinates of the Pareto designs (a seeded sample when there are many; verified kept).

    *axes*: the columns shown, in the order of :func:`parallel_columns` (default
    :func:`default_axes`). The chosen design and the reference are drawn as lines of their
    own colour, named on the colour bar.
    """
    keep = selection_mask(ex, {}, None, [f for f in filters if f != "thresholds"])
    rows = np.flatnonzero(keep)
    shown = rows[dq.display_rows(len(rows), DRAW_LINES, ex.front["verified"].to_numpy(bool)[rows])]
    values, label = _colour(ex, colour)
    picked = set(default_axes(ex) if axes is None else axes)
    columns = [c for c in parallel_columns(ex) if c in picked]
    marks = _marks(ex, columns)
    dims = []
    for col in columns:
        v = ex.front[col].to_numpy(float)
        extra = [m[2][col] for m in marks]
        d = {"label": axis_label(col, ex.units), "values": np.concatenate([v[shown], extra]),
             "range": [float(np.nanmin([*v, *extra])), float(np.nanmax([*v, *extra]))]}
        if brush and col in brush:
            d["constraintrange"] = brush[col] if len(brush[col]) > 1 else brush[col][0]
        dims.append(d)
    # one colour scale: the front's values (or one colour) below, a band per marked design above
    base = values[shown] if values is not None else np.zeros(len(shown))
    finite = base[np.isfinite(base)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    hi = hi if hi > lo else lo + 1.0
    step = (hi - lo) / 8
    at = [hi + step * (k + 1) for k in range(len(marks))]
    top = (at[-1] if at else hi) + step / 2
    span = top - lo

    def frac(x: float) -> float:
        return min(max((x - lo) / span, 0.0), 1.0)

    if values is not None:
        scale = [[frac(x), c] for x, c in _viridis(lo, hi + step / 2)]
        ticks = list(np.linspace(lo, hi, 5))
        text = [f"{t:.3g}" for t in ticks]
    else:
        scale = [[0.0, COLORS["front"]], [frac(hi + step / 2), COLORS["front"]]]
        ticks, text = [lo + (hi - lo) / 2], ["Pareto designs"]
    for (name, colour_, _), x in zip(marks, at):
        scale += [[frac(x - step / 2), colour_], [frac(x + step / 2), colour_]]
        ticks.append(x)
        text.append(name)
    scale[-1][0] = 1.0
    line = {"color": np.concatenate([base, at]), "colorscale": scale, "cmin": lo, "cmax": top, "showscale": True,
            "colorbar": {"title": {"text": label or "lines"}, "tickvals": ticks, "ticktext": text}}
    hidden = len(parallel_columns(ex)) - len(columns)
    title = (f"Pareto designs: {len(shown):,} drawn of {len(rows):,}"
             + (f"; {' and '.join(m[0] for m in marks)} marked" if marks else "")
             + (f"; {hidden} more axes in the picker" if hidden else ""))
    return {"data": [{"type": "parcoords", "dimensions": dims, "line": line, "labelangle": -30,
                      "labelfont": {"size": 10}}],
            # the title sits above the margin that the slanted axis labels take
            "layout": _layout(height=470, uirevision="parcoords", margin={"l": 80, "r": 120, "t": 150, "b": 30},
                              title={"text": title, "y": 0.98, "yanchor": "top"})}


def scatter_figure(ex: ExploreData, x: str, y: str, selected: np.ndarray, picked: Mapping | None = None, *,
                   active: bool = True) -> dict:
    """A projection on two indexes: candidate cloud, surrogate front (selected ones highlighted), verified, reference.

    With *active* False (nothing brushed, drawn or filtered) the front is drawn plain. Every trace is
    WebGL, so they stack in the order drawn (WebGL traces cover SVG ones).
    """
    data = []
    if len(ex.cloud) and x in ex.cloud and y in ex.cloud:
        data.append(_trace("scattergl", ex.cloud[x], ex.cloud[y], "candidates (sample)",
                           {"size": 3, "color": COLORS["cloud"]}, hoverinfo="skip"))
    verified = ex.front["verified"].to_numpy(bool)
    rows = dq.display_rows(len(ex.front), DRAW_FRONT, selected | verified)
    sel = selected[rows] & active
    fx, fy = ex.front[x].to_numpy(float), ex.front[y].to_numpy(float)
    for part, name, marker in ((rows[~sel], "surrogate front",
                                {"size": 5, "color": COLORS["front"], "opacity": 0.35 if sel.any() else 0.8}),
                               (rows[sel], "selected", {"size": 6, "color": "#ff7f0e"})):
        data.append(_trace("scattergl", fx[part], fy[part], name, marker,
                           customdata=np.column_stack([np.zeros(len(part)), part])))
    if ex.verified is not None and f"{x}.exact" in ex.verified and f"{y}.exact" in ex.verified:
        v = ex.verified
        data.append(_trace("scattergl", v[f"{x}.exact"], v[f"{y}.exact"], "verified (exact)",
                           {"size": 9, "symbol": "diamond", "color": COLORS["verified"],
                            "line": {"width": 1, "color": "white"}},
                           customdata=np.column_stack([np.ones(len(v)), v["front_row"]])))
    if ex.reference is not None and x in ex.reference and y in ex.reference:
        data.append(_trace("scattergl", [ex.reference[x]], [ex.reference[y]], "reference (exact)",
                           {"size": 15, "symbol": "star", "color": COLORS["reference"]}))
    if picked is not None:
        px, py = _picked_point(ex, picked, x, y)
        data.append(_trace("scattergl", [px], [py], "picked", {"size": 18, "symbol": "circle-open",
                                                                "color": COLORS["chosen"], "line": {"width": 3}},
                           hoverinfo="skip"))
    title = (f"{int(selected.sum()):,} of {len(selected):,} Pareto designs selected" if active
             else f"{len(selected):,} Pareto designs (brush an axis or draw a box to select)")
    return {"data": data, "layout": _layout(height=480, dragmode="select", uirevision=f"{x}|{y}",
                                            xaxis={"title": {"text": axis_label(x, ex.units)}},
                                            yaxis={"title": {"text": axis_label(y, ex.units)}},
                                            title={"text": title}, legend={"orientation": "h", "y": -0.2})}


def _picked_point(ex: ExploreData, picked: Mapping, x: str, y: str) -> tuple[float, float]:
    row = int(picked["row"])
    vrow = ex.verified_row[row]
    if vrow >= 0 and f"{x}.exact" in ex.verified:
        return float(ex.verified[f"{x}.exact"].iloc[vrow]), float(ex.verified[f"{y}.exact"].iloc[vrow])
    return float(ex.front[x].iloc[row]), float(ex.front[y].iloc[row])


def selected_table(ex: ExploreData, selected: np.ndarray, *, max_rows: int = 100) -> pd.DataFrame:
    """The selected Pareto designs: front row, candidate, variables, predicted outputs, robustness, verified."""
    cols = ["candidate", *ex.variables, *ex.outputs] + [c for c in ("robust_index", "robust", "verified")
                                                         if c in ex.front]
    rows = np.flatnonzero(selected)[:max_rows]  # index first: the front may hold 10^5 rows
    frame = ex.front.iloc[rows][cols].reset_index(drop=True)
    frame.insert(0, "front_row", rows)
    return frame


def pick_from_click(click: Mapping | None) -> dict | None:
    """The front row of a clicked front or verified point (``{"row"}``), or None (cloud, reference)."""
    if not click or not click.get("points"):
        return None
    point = click["points"][0]
    data = point.get("customdata")
    if data is None or len(data) < 2:
        return None
    return {"row": int(data[1])}


def picked_improvement(state: DashboardState, ex: ExploreData, picked: Mapping | None) -> tuple[str, pd.DataFrame | None]:
    """The picked design's improvement table (exact values if verified, else predicted) and its title."""
    if picked is None:
        return "pick a design: click a point of the front or a verified design", None
    row = int(picked["row"])
    vrow = int(ex.verified_row[row])
    r = state.reader()
    if vrow >= 0 and bool(ex.verified["ok"].iloc[vrow]):
        y = {n: float(ex.verified[f"{n}.exact"].iloc[vrow]) for n in ex.outputs}
        label = f"verified design {vrow} (front row {row}; exact values)"
    else:
        y = {n: float(ex.front[n].iloc[row]) for n in ex.outputs}
        label = f"front row {row} (predicted by the surrogates; not verified)"
    table = dq.improvement_of(r, y, label)
    if table is None:
        return "the reference design has no exact values: no improvement table", None
    title = f"{label}: {table.attrs['summary']}"
    return title, table


# ==========================================================================================
# Set up
# ==========================================================================================
