"""Static figures (matplotlib) for slides and papers: the report's content as PNG and PDF.

Each function takes an open :class:`~chassisopt.report.query.StudyReader` and
returns a ``matplotlib.figure.Figure`` (None when its stage has not run), drawn
from the same query layer and in the same colours as the interactive figures.
:func:`save_static_figures` writes them all.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import query as q
from .figures import COLORS, VERDICT_LEGEND, axis_label, verdict_colours

__all__ = ["coverage_plot", "correlation_plot", "parity_plot", "pareto_plot", "parallel_plot", "robustness_plot", "robust_share_plot",
           "verification_plot", "improvement_plot", "save_static_figures"]


def _figure(width: float, height: float, *, grid: bool = False):
    # the object-oriented API, never pyplot: no global state, no display backend needed
    from matplotlib.figure import Figure

    # panel grids are spaced by hand: the constrained layout costs seconds per save on a grid
    return Figure(figsize=(width, height), layout=None if grid else "constrained")


def _axes_grid(fig, n: int, cols: int):
    rows = math.ceil(n / cols)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    top = 1.0 - 0.55 / fig.get_figheight()  # room for the title, in inches
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.45 / fig.get_figheight() + 0.03, top=top,
                        hspace=0.55, wspace=0.35)
    for ax in axes:
        ax.locator_params(nbins=5)
    for ax in axes[n:]:
        ax.set_visible(False)
    return axes[:n]


def coverage_plot(r: q.StudyReader):
    """Histogram of each variable over the training designs, ok and failed stacked."""
    frame = q.designs(r, "train")
    if frame.empty:
        return None
    names, units = list(r.space.names), r.units()
    cols = min(4, len(names))
    fig = _figure(3.0 * cols, 2.4 * math.ceil(len(names) / cols) + 0.5, grid=True)
    failed = (frame["status"] != "ok").to_numpy()
    for ax, name in zip(_axes_grid(fig, len(names), cols), names):
        var = r.space[name]
        bins = np.linspace(var.lower, var.upper, 17)
        ax.hist([frame.loc[~failed, name], frame.loc[failed, name]], bins=bins, stacked=True,
                color=[COLORS["ok"], COLORS["failed"]], label=["ok", "failed"])
        ax.set_title(axis_label(name, units), fontsize=8)
        ax.tick_params(labelsize=7)
    fig.axes[0].legend(fontsize=7)
    fig.suptitle(f"Design of experiments: {len(frame)} training designs ({int(failed.sum())} failed)")
    return fig


def correlation_plot(r: q.StudyReader):
    """Spearman heat map of the oriented objectives; dropped ones are marked."""
    corr, red = q.correlation(r), q.reduction(r)
    if corr is None or red is None:
        return None
    n = len(corr)
    kept = set(red["kept"])
    fig = _figure(max(5.0, 0.4 * n + 3), max(4.0, 0.4 * n + 2))
    ax = fig.subplots()
    im = ax.imshow(corr.to_numpy(), vmin=-1, vmax=1, cmap="RdBu_r")
    labels = [c if c in kept else f"{c} (dropped)" for c in corr.index]
    ax.set_xticks(range(n), labels, rotation=90, fontsize=7)
    ax.set_yticks(range(n), labels, fontsize=7)
    if n <= 20:
        for i in range(n):
            for j in range(n):
                v = corr.iat[i, j]
                if np.isfinite(v):
                    ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6,
                            color="white" if abs(v) > 0.6 else "black")
    fig.colorbar(im, ax=ax, label="Rs")
    ax.set_title(f"Spearman rank correlation: {len(kept)} of {n} kept", fontsize=10)
    return fig


def _parity_axes(fig, pairs, cols: int = 3) -> None:
    for ax, (name, exact, pred, sub) in zip(_axes_grid(fig, len(pairs), cols), pairs):
        finite = np.isfinite(exact) & np.isfinite(pred)
        if finite.any():
            lo, hi = min(exact[finite].min(), pred[finite].min()), max(exact[finite].max(), pred[finite].max())
            ax.plot([lo, hi], [lo, hi], "--", color="#888", lw=1)
        ax.scatter(exact, pred, s=8, color=COLORS["front"])
        ax.set_title(f"{name} ({sub})" if sub else name, fontsize=8)
        ax.set_xlabel("exact", fontsize=7)
        ax.set_ylabel("predicted", fontsize=7)
        ax.tick_params(labelsize=7)


def parity_plot(r: q.StudyReader):
    """Exact against predicted on the validation designs, one panel per output."""
    data = q.parity(r)
    if data is None or data.empty:
        return None
    pairs = [(n, g["exact"].to_numpy(), g["predicted"].to_numpy(), str(g["kind"].iloc[0]))
             for n, g in data.groupby("output", sort=False)]
    cols = min(3, len(pairs))
    fig = _figure(3.3 * cols, 3.0 * math.ceil(len(pairs) / cols) + 0.4, grid=True)
    _parity_axes(fig, pairs, cols)
    fig.suptitle("Validation: predicted against exact (held-out designs)")
    return fig


def wrapped_title(ax, text: str, *, fontsize: float = 9) -> None:
    """Set *ax*'s title wrapped to the figure's width, so that long index names are never cut off."""
    import textwrap

    width_in = ax.figure.get_figwidth()
    # a character of DejaVu Sans is about 0.6 em wide; keep a margin for the figure's edges
    chars = max(20, int(0.92 * width_in * 72 / (0.6 * fontsize)))
    ax.set_title("\n".join(textwrap.wrap(text, chars, break_on_hyphens=False)) or text, fontsize=fontsize)


def pareto_plot(r: q.StudyReader, a: str, b: str, *, cloud_points: int = 5000):
    """The front on objectives *a* and *b* with the cloud, the verified designs, reference and chosen design."""
    fr = q.front(r)
    if fr is None:
        return None
    units = r.units()
    fig = _figure(6.0, 4.6)
    ax = fig.subplots()
    cl = q.cloud(r, cloud_points)
    if cl is not None and len(cl) and a in cl and b in cl:
        ax.scatter(cl[a], cl[b], s=2, color=COLORS["cloud"], label=f"candidates (sample of {len(cl):,})",
                   rasterized=True)
    ax.scatter(fr[a], fr[b], s=4, color=COLORS["front"], label=f"surrogate Pareto set ({len(fr):,})",
               rasterized=len(fr) > 2000)
    ver = q.verified(r)
    if ver is not None and f"{a}.exact" in ver and f"{b}.exact" in ver:
        ok = ver["ok"]
        ax.scatter(ver[f"{a}.predicted"], ver[f"{b}.predicted"], s=20, facecolors="none",
                   edgecolors=COLORS["predicted"], label=f"verified, predicted ({len(ver)})")
        ax.scatter(ver.loc[ok, f"{a}.exact"], ver.loc[ok, f"{b}.exact"], s=20, marker="x", color=COLORS["verified"],
                   label=f"verified, exact ({int(ok.sum())})")
        if ver["chosen"].any():
            row = ver[ver["chosen"]].iloc[0]
            ax.scatter([row[f"{a}.exact"]], [row[f"{b}.exact"]], s=90, marker="D", color=COLORS["chosen"],
                       edgecolor="black", label="chosen design", zorder=5)
    ref = q.reference_values(r)
    if ref is not None:
        ax.scatter([ref[a]], [ref[b]], s=160, marker="*", color=COLORS["reference"], label="reference design",
                   zorder=6)
    for c in r.study.constraints():  # thresholds on the projected indexes
        for bound in (c.min, c.max):
            if bound is not None and c.name in (a, b):
                (ax.axvline if c.name == a else ax.axhline)(bound, color="#555", ls=":", lw=1)
    ax.set_xlabel(axis_label(a, units), fontsize=8)
    ax.set_ylabel(axis_label(b, units), fontsize=8)
    ax.legend(fontsize=7)
    wrapped_title(ax, f"Pareto projection: {a} against {b}")
    return fig


def parallel_plot(r: q.StudyReader, *, max_lines: int | None = None):
    """Parallel coordinates of the Pareto designs, each axis scaled to its range (variables: study range)."""
    fr = q.front(r)
    if fr is None or fr.empty:
        return None
    from matplotlib.collections import LineCollection

    names = list(r.space.names) + [o.name for o in r.kept_objectives() if o.name in fr]
    V = fr[names].to_numpy(dtype=float)
    lo, hi = np.nanmin(V, axis=0), np.nanmax(V, axis=0)
    for j, n in enumerate(names):
        if n in r.space.names:
            lo[j], hi[j] = r.space[n].lower, r.space[n].upper
    U = (V - lo) / np.where(hi > lo, hi - lo, 1.0)
    if max_lines is not None and len(U) > max_lines:
        U = U[np.random.default_rng(0).choice(len(U), max_lines, replace=False)]
    fig = _figure(max(7.0, 0.7 * len(names) + 2), 4.2)
    ax = fig.subplots()
    x = np.arange(len(names))
    if len(U) > r.study.spec.report.front_points:
        # a line per design takes minutes to draw: the spread of every design per axis, the verified ones as lines
        for (a, b), alpha, label in (((5, 95), 0.25, "5-95 %"), ((25, 75), 0.5, "25-75 %")):
            p_lo, p_hi = np.nanpercentile(U, [a, b], axis=0)
            ax.fill_between(x, p_lo, p_hi, color=COLORS["front"], alpha=alpha, lw=0,
                            label=f"{label} of the {len(U):,} Pareto designs")
        ax.plot(x, np.nanmedian(U, axis=0), color=COLORS["front"], lw=1.5, label="median")
        ver = q.verified(r)
        if ver is not None and len(ver):
            W = (fr.iloc[ver["front_row"].to_numpy()][names].to_numpy(dtype=float) - lo) / np.where(hi > lo, hi - lo, 1)
            ax.plot(x, W.T, color=COLORS["verified"], lw=0.5, alpha=0.6)
            ax.plot([], [], color=COLORS["verified"], lw=0.5, label=f"verified designs ({len(W)})")
        ax.legend(fontsize=7, loc="upper right")
        U = U[:0]
    color = fr["robust_index"].to_numpy() if "robust_index" in fr and max_lines is None and len(U) else None
    segs = [np.column_stack([x, u]) for u in U]
    lc = LineCollection(segs, linewidths=0.4, alpha=0.5, cmap="viridis" if color is not None else None,
                        colors=None if color is not None else COLORS["front"], rasterized=len(segs) > 500)
    if color is not None:
        lc.set_array(color)
        fig.colorbar(lc, ax=ax, label="robustness index")
    ax.add_collection(lc)
    ax.set_xlim(-0.2, len(names) - 0.8)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("share of the axis range", fontsize=8)
    for j in x:
        ax.axvline(j, color="#999", lw=0.6)
    ax.set_title(f"Parallel coordinates of {len(fr):,} Pareto designs", fontsize=9)
    return fig


def robustness_plot(r: q.StudyReader):
    """Histogram of the robustness index over the front, with the robust level."""
    fr, info = q.front(r), q.robustness(r)
    if fr is None or info is None or "robust_index" not in fr:
        return None
    fig = _figure(6.0, 3.4)
    ax = fig.subplots()
    ax.hist(fr["robust_index"], bins=40, color=COLORS["front"])
    ax.axvline(info["level"], color=COLORS["robust"], ls="--", label=f"level {info['level']:g}")
    ax.set_xlabel("robustness index", fontsize=8)
    ax.set_ylabel("designs", fontsize=8)
    ax.legend(fontsize=7)
    ax.set_title(f"{info['n_robust']:,} of {info['n_front']:,} Pareto designs robust", fontsize=9)
    return fig


def robust_share_plot(r: q.StudyReader):
    """The share of the front robust per level, with the study's level marked."""
    curve = q.robust_share(r)
    if curve is None:
        return None
    a = curve.attrs
    fig = _figure(6.0, 3.4)
    ax = fig.subplots()
    ax.plot(curve["level"], curve["share_pct"], "o-", ms=3, color=COLORS["robust"])
    ax.axvline(a["level"], color=COLORS["reference"], ls="--",
               label=f"level {a['level']:.3g}: {a['n_robust']:,} of {a['n_front']:,}")
    ax.set_ylim(-3, 103)
    ax.set_xlabel("robustness level", fontsize=8)
    ax.set_ylabel("robust designs (% of the front)", fontsize=8)
    ax.legend(fontsize=7)
    ax.set_title("Share of the Pareto designs robust per level", fontsize=9)
    return fig


def verification_plot(r: q.StudyReader):
    """Predicted against exact on the verified designs, one panel per output."""
    ver, rec = q.verified(r), r.record("verify")
    if ver is None or rec is None or not ver["ok"].any():
        return None
    ok = ver["ok"]
    pairs = [(n, ver.loc[ok, f"{n}.exact"].to_numpy(), ver.loc[ok, f"{n}.predicted"].to_numpy(), "")
             for n in rec.outputs]
    cols = min(3, len(pairs))
    fig = _figure(3.3 * cols, 3.0 * math.ceil(len(pairs) / cols) + 0.4, grid=True)
    _parity_axes(fig, pairs, cols)
    fig.suptitle(f"Verification: predicted against exact on {int(ok.sum())} Pareto designs")
    return fig


def improvement_plot(r: q.StudyReader):
    """Δ% of the chosen design against the reference, per objective."""
    table = q.improvement(r)
    if table is None:
        return None
    fig = _figure(6.5, 1.0 + 0.3 * len(table))
    ax = fig.subplots()
    ax.barh(table["objective"], table["delta_pct"], color=verdict_colours(table["verdict"]))
    ax.invert_yaxis()
    ax.axvline(0, color="black", lw=0.8)
    ax.tick_params(labelsize=7)
    ax.set_xlabel(VERDICT_LEGEND, fontsize=7)
    wrapped_title(ax, f"{table.attrs['label']}: {table.attrs['summary']}")
    return fig


def save_static_figures(r: q.StudyReader, folder: str | Path, *, formats: tuple[str, ...] = ("png", "pdf"),
                        pairs: list[tuple[str, str]] | None = None, cloud_points: int = 5000,
                        dpi: int = 150, on_error: Callable[[str, Exception], None] | None = None) -> list[Path]:
    """Write every static figure that has data as ``<folder>/<name>.<format>``; returns the paths.

    *on_error* ``(figure name, exception)``, when given, is told of a figure that cannot be drawn
    (a damaged artifact), which is then skipped; by default the exception propagates.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pairs = q.objective_pairs(r) if pairs is None else pairs
    figures = [("coverage", lambda: coverage_plot(r)), ("correlation", lambda: correlation_plot(r)),
               ("parity", lambda: parity_plot(r))]
    figures += [(f"pareto_{i + 1}", lambda a=a, b=b: pareto_plot(r, a, b, cloud_points=cloud_points))
                for i, (a, b) in enumerate(pairs)]
    figures += [("parallel", lambda: parallel_plot(r)), ("robustness", lambda: robustness_plot(r)),
                ("robust_share", lambda: robust_share_plot(r)),
                ("verification", lambda: verification_plot(r)), ("improvement", lambda: improvement_plot(r))]
    paths = []
    for name, draw in figures:
        try:
            fig = draw()
            if fig is None:
                continue
            for fmt in formats:
                path = folder / f"{name}.{fmt}"
                fig.savefig(path, dpi=dpi)
                paths.append(path)
        except Exception as exc:  # noqa: BLE001 - handed to the caller's handler, or raised
            if on_error is None:
                raise
            on_error(f"figure {name}", exc)
    return paths
