"""Read-only queries the dashboard needs beyond :mod:`chassisopt.report.query`.

Plain functions over the same :class:`~chassisopt.report.query.StudyReader`,
returning arrays, DataFrames or JSON-able dicts; none writes the study.

Functions
---------
monitor              what a running study is doing: stages, counts, the latest failures
candidates           the predicted indexes of every candidate the search evaluated (10^5..10^7)
default_thresholds   the threshold sliders' ranges and starting values
feasible             how many candidates meet a set of thresholds, and which thresholds bind
brushed              front designs inside parallel-coordinates brushes (and a lasso or box)
display_rows         a seeded subset of rows to draw, always keeping some rows
improvement_of       the seed's Tab. 10 for any design's index values

The candidate set
-----------------
The search stage stores the front and a uniform sample of 20 000 evaluated
candidates (``artifacts/search.npz``), not the 10^6 candidates themselves. The
candidates are a scrambled Sobol sequence drawn from the study's seed, so
:func:`candidates` draws the same sequence again (:func:`chassisopt.search`'s own
generator, the same chunks) and predicts it with the stored surrogates: the counts
are over exactly the candidates the search evaluated, with exactly its predictions.
It checks that claim against the store (the regenerated candidates at the front's
positions equal the stored front designs, their predictions the stored ones); when
the check fails (a study made by another version) it falls back to the stored
uniform sample and says so (``CandidateSet.exact`` is False and the counts are
scaled estimates).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..decide import improvement_table
from ..errors import ConfigError
from ..study.rounds import finished_rounds
from ..report import query as q
from ..report.query import StudyReader
from ..search import CLOUD
from ..search import candidates as search_candidates


__all__ = ["monitor", "CandidateSet", "candidates", "default_thresholds", "Feasible", "feasible", "brushed",
           "display_rows", "improvement_of", "search_seed"]


# -- monitor ------------------------------------------------------------------------------
def monitor(r: StudyReader, *, failures: int = 20) -> dict:
    """What the study is doing now, for the Monitor view (JSON-able).

    Parameters
    ----------
    failures : int
        How many of the latest failed evaluations to return.

    Returns
    -------
    dict
        ``stages`` (list of dicts: stage, what, status, updated_utc, error),
        ``running_stage`` (name or None) and ``running_since`` (UNIX time, s),
        ``counts`` (status -> evaluations), ``ok``, ``failed``, ``finished``,
        ``expected``, ``pending`` (evaluations not stored yet: queued or running;
        the store records finished batches only), ``failures`` (the latest ones,
        newest first: design, condition, status, message), ``missing`` (see
        :func:`chassisopt.report.query.missing`), ``infill_rounds`` (the rounds finished so far:
        hypervolume of the verified front, verification error, designs added), ``read_at`` (UNIX time, s).
    """
    prog = q.progress(r)
    counts = {k: int(v) for k, v in prog["counts"].items()}
    stages = q.stages(r)
    running = prog["running_stage"]
    since = None
    # the simulate stage of a verification is stored as "simulate_verify"
    for name, status in r.store.stages().items():
        if status == "running":
            running, since = name, _updated(r, name)
    latest = r.store.failures()[-failures:][::-1] if failures else []
    return {"stages": stages.to_dict("records"), "running_stage": running, "running_since": since,
            "counts": counts, "ok": counts.get("ok", 0), "failed": sum(v for k, v in counts.items() if k != "ok"),
            "finished": prog["finished"], "expected": prog["expected"], "pending": prog["pending"],
            "failures": [{"design": d, "condition": c, "status": s, "message": m} for d, c, s, m in latest],
            "missing": q.missing(r), "infill_rounds": finished_rounds(r.study, r.store), "read_at": time.time()}


def _updated(r: StudyReader, name: str) -> float | None:
    return r.store.stage_updated(name)


# -- the candidate set --------------------------------------------------------------------
@dataclass(frozen=True)
class CandidateSet:
    """The predicted outputs of the candidates the search evaluated.

    Attributes
    ----------
    names : tuple of str
        The surrogate outputs (kept objectives and constrained indexes), columns of ``Y``.
    Y : ndarray of shape (n_rows, n_outputs)
        Predicted values, in the indexes' units.
    variable_names : tuple of str
        Design variables that a study constraint applies to, columns of ``X``.
    X : ndarray of shape (n_rows, n_constrained_variables)
    n_candidates : int
        Candidates the search evaluated.
    exact : bool
        True: the rows are every candidate (``n_rows == n_candidates``); False: the
        stored uniform sample, and counts are scaled to ``n_candidates``.
    note : str
        What the rows are, in a sentence for the page.
    seconds : float
        Time to build the set.
    """

    names: tuple[str, ...]
    Y: np.ndarray
    variable_names: tuple[str, ...]
    X: np.ndarray
    n_candidates: int
    exact: bool
    note: str
    seconds: float
    finite: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        # column-major: a threshold reads one contiguous column; the search admits only finite rows
        object.__setattr__(self, "Y", np.asfortranarray(self.Y))
        object.__setattr__(self, "X", np.asfortranarray(self.X))
        if self.finite is None:
            object.__setattr__(self, "finite", np.isfinite(self.Y).all(axis=1))

    @property
    def scale(self) -> float:
        """Candidates per row (1 for the exact set)."""
        return self.n_candidates / max(len(self.Y), 1)


def search_seed(r: StudyReader) -> int:
    """The seed of the search stage's candidate sequence, as the search record keeps it."""
    res = r.record("search")
    if res is None or res.candidate_seed is None:
        raise ConfigError(f"{r.study.path}: the search record has no candidate seed: rerun `chassisopt search "
                          f"{r.study.path} --force`")
    return int(res.candidate_seed)


def candidates(r: StudyReader, *, sample_only: bool = False) -> CandidateSet | None:
    """Every candidate's predicted outputs, drawn and predicted again as the search did; None before ``search``.

    Parameters
    ----------
    sample_only : bool
        Use the stored uniform sample only (fast; counts are estimates).

    Notes
    -----
    Memory: ``n_candidates × (n_outputs + n_constrained_variables) × 8`` bytes
    (10^6 candidates, 8 outputs: 64 MB). Time: one pass of the surrogates over the
    candidates, as in the search stage without its Pareto filter.
    """
    start = time.perf_counter()
    res = r.record("search")
    if res is None:
        return None
    names = tuple(res.outputs)
    n = int(res.n_candidates)
    var_cols = [r.space.index(c.name) for c in r.study.constraints() if c.name in r.space.names]
    var_names = tuple(r.space.names[j] for j in var_cols)
    cloud_X, cloud_Y = res.cloud_X, res.cloud_Y
    why = "asked for the sample"
    if not sample_only:
        chunk = int(res.chunk if res.chunk is not None else r.study.spec.search.chunk)
        sset = r.study.surrogates()
        Y = np.empty((n, len(names)))
        X = np.empty((n, len(var_cols)))
        ids = res.ids.astype(np.int64)
        front_X = np.empty((len(ids), len(r.space)))
        for offset, Xc in search_candidates(r.space, n, chunk, search_seed(r)):
            stop = offset + len(Xc)
            Y[offset:stop] = sset.predict(Xc)
            X[offset:stop] = Xc[:, var_cols]
            inside = (ids >= offset) & (ids < stop)
            front_X[inside] = Xc[ids[inside] - offset]
        # the search keeps every k-th candidate for its cloud, k = n // (its default cloud size)
        every = max(1, n // CLOUD)
        positions = np.arange(0, n, every)
        # front designs the optimiser found lie beyond the sequence (ids from n on): compare the others
        seq = ids < n
        same = (len(positions) == len(cloud_X) and np.array_equal(front_X[seq], res.X[seq])
                and np.allclose(Y[ids[seq]], res.Y[seq], rtol=1e-9, atol=0, equal_nan=True)
                and np.allclose(Y[positions], cloud_Y, rtol=1e-9, atol=0, equal_nan=True))
        if same:
            return CandidateSet(names, Y, var_names, X, n, True,
                                f"all {n:,} candidates of the search, predicted by the chosen surrogates",
                                time.perf_counter() - start)
        why = "the candidates drawn again differ from the stored front (a study made by another version)"
    return CandidateSet(names, np.asarray(cloud_Y, float), var_names, np.asarray(cloud_X, float)[:, var_cols], n,
                        False, f"estimated from the stored uniform sample of {len(cloud_Y):,} of the {n:,} "
                        f"candidates ({why}); counts scaled", time.perf_counter() - start)


def default_thresholds(r: StudyReader, c: CandidateSet) -> pd.DataFrame:
    """One row per threshold slider: output, unit, sense, slider range, start values, and the study's constraint.

    The range spans the finite predicted values over the candidates; a slider
    starts at the study's constraint on that index where there is one (so the
    starting count is the search's own feasible count), else at its full range.
    Columns: ``output``, ``unit``, ``sense`` (min, max, target), ``lo``, ``hi``
    (slider range), ``lower``, ``upper`` (starting thresholds; None = open).
    """
    units = r.units()
    senses = {o.name: o.sense for o in r.kept_objectives()}
    cons = {con.name: con for con in r.study.constraints()}
    rows = []
    for j, name in enumerate(c.names):
        col = c.Y[:, j]
        lo, hi = (float(np.nanmin(col[c.finite])), float(np.nanmax(col[c.finite]))) if c.finite.any() else (0.0, 1.0)
        con = cons.get(name)
        rows.append({"output": name, "unit": units.get(name, ""), "sense": senses.get(name, "constraint"),
                     "lo": lo, "hi": hi, "lower": con.min if con is not None else None,
                     "upper": con.max if con is not None else None})
    frame = pd.DataFrame(rows, columns=["output", "unit", "sense", "lo", "hi", "lower", "upper"])
    for side in ("lower", "upper"):  # None (open), never NaN: a NaN threshold would admit nothing
        frame[side] = pd.Series([row[side] for row in rows], dtype=object)
    return frame


@dataclass(frozen=True)
class Feasible:
    """How many candidates meet a set of thresholds.

    Attributes
    ----------
    n_feasible : int
        Candidates meeting every threshold and every constraint on a design
        variable (an estimate, rounded, when the set is the sample).
    n_candidates : int
    table : DataFrame
        One row per threshold: ``output``, ``lower``, ``upper``, ``violated``
        (candidates outside it, among those with finite predictions that meet the
        constraints on design variables), ``only_this`` (candidates that meet every other
        threshold but this one: how many relaxing it alone would admit) and
        ``binding`` (``only_this > 0``), sorted with the most binding first.
    exact : bool
    """

    n_feasible: int
    n_candidates: int
    table: pd.DataFrame
    exact: bool


def feasible(c: CandidateSet, thresholds: Mapping[str, tuple[float | None, float | None]],
             variable_limits: Sequence[tuple[str, float | None, float | None]] = ()) -> Feasible:
    """Count the candidates that meet *thresholds* (the PSI way: criteria constraints set by hand).

    Parameters
    ----------
    c : CandidateSet
    thresholds : mapping of output name to (lower, upper)
        ``lower <= y <= upper``; None leaves a side open. A candidate with a
        prediction that is not finite is never feasible (as in the search).
    variable_limits : sequence of (variable, lower, upper)
        The study's constraints on design variables (fixed, not sliders).
    """
    cols = {n: j for j, n in enumerate(c.names)}
    names = list(thresholds)
    # like the search: a candidate with a prediction that is not finite is never feasible
    base = c.finite.copy()
    vcols = {n: j for j, n in enumerate(c.variable_names)}
    for name, lower, upper in variable_limits:
        x = c.X[:, vcols[name]]
        if lower is not None:
            base &= x >= lower
        if upper is not None:
            base &= x <= upper
    failed = np.zeros(len(c.Y), dtype=np.uint8)  # thresholds each candidate misses
    outside: dict[str, np.ndarray] = {}
    for name in names:
        lower, upper = thresholds[name]
        if lower is None and upper is None:
            continue  # an open slider filters nothing
        y = c.Y[:, cols[name]]
        miss = np.zeros(len(y), dtype=bool)
        if lower is not None:
            miss |= y < lower
        if upper is not None:
            miss |= y > upper
        outside[name] = miss
        failed += miss
    ok = base & (failed == 0)
    one = base & (failed == 1)
    scale = c.scale if not c.exact else 1.0
    violated = [np.count_nonzero(outside[n] & base) if n in outside else 0 for n in names]
    only = [np.count_nonzero(outside[n] & one) if n in outside else 0 for n in names]
    table = pd.DataFrame({"output": names, "lower": [thresholds[n][0] for n in names],
                          "upper": [thresholds[n][1] for n in names],
                          "violated": np.rint(np.array(violated, float) * scale).astype(np.int64),
                          "only_this": np.rint(np.array(only, float) * scale).astype(np.int64)})
    table["binding"] = table["only_this"] > 0
    table = table.sort_values(["only_this", "violated"], ascending=False, kind="stable").reset_index(drop=True)
    return Feasible(int(np.rint(ok.sum() * scale)), c.n_candidates, table, c.exact)


# -- the front: brushing and what to draw -----------------------------------------------------
def brushed(frame: pd.DataFrame, ranges: Mapping[str, Sequence[Sequence[float]]],
            polygon: tuple[str, str, Sequence[tuple[float, float]]] | None = None) -> np.ndarray:
    """Rows of *frame* inside every brushed range and inside the lasso/box *polygon*.

    Parameters
    ----------
    frame : DataFrame
        The front (:func:`chassisopt.report.query.front`) or any table with the brushed columns.
    ranges : mapping of column to a list of [lo, hi]
        A row is inside a column's brush when it lies in any of its intervals (a
        parallel-coordinates axis may hold several); columns without a brush
        do not filter.
    polygon : (x column, y column, vertices), optional
        A lasso or a box drawn on a scatter projection, in the columns' units.

    Returns
    -------
    ndarray of bool, shape (n_rows,)
    """
    keep = np.ones(len(frame), dtype=bool)
    for column, intervals in ranges.items():
        if not intervals:
            continue
        v = frame[column].to_numpy(dtype=float)
        inside = np.zeros(len(frame), dtype=bool)
        for lo, hi in intervals:
            inside |= (v >= min(lo, hi)) & (v <= max(lo, hi))
        keep &= inside
    if polygon is not None:
        from matplotlib.path import Path as Polygon

        xcol, ycol, vertices = polygon
        if len(vertices) >= 3:
            pts = np.column_stack([frame[xcol].to_numpy(float), frame[ycol].to_numpy(float)])
            # radius 0 keeps the points on a box's edge where plotly puts them: inside
            keep &= Polygon(np.asarray(vertices, float)).contains_points(pts, radius=1e-12) | \
                _on_box(pts, np.asarray(vertices, float))
    return keep


def _on_box(pts: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Points inside (edges included) the bounding box of a 4-vertex axis-aligned polygon; False otherwise."""
    if len(vertices) != 4:
        return np.zeros(len(pts), dtype=bool)
    xs, ys = np.unique(vertices[:, 0]), np.unique(vertices[:, 1])
    if len(xs) != 2 or len(ys) != 2:
        return np.zeros(len(pts), dtype=bool)
    return (pts[:, 0] >= xs[0]) & (pts[:, 0] <= xs[1]) & (pts[:, 1] >= ys[0]) & (pts[:, 1] <= ys[1])


def display_rows(n: int, size: int, keep: np.ndarray | None = None, *, rng: int = 0) -> np.ndarray:
    """Sorted row numbers to draw: every row of *keep*, then a seeded uniform sample up to *size* rows
    (a uniform sample of the *keep* rows alone when they are more than *size*).

    The counts a page shows are over every row; only what is drawn is thinned, so a
    browser draws 10^4 lines instead of 10^5..10^6.
    """
    if n <= size:
        return np.arange(n)
    gen = np.random.default_rng(rng)
    must = np.flatnonzero(keep) if keep is not None else np.empty(0, dtype=np.int64)
    if len(must) >= size:  # more rows to keep than to draw: a uniform sample of them
        return np.sort(gen.choice(must, size, replace=False))
    rest = np.setdiff1d(np.arange(n), must, assume_unique=True)
    extra = gen.choice(rest, size - len(must), replace=False)
    return np.sort(np.concatenate([must, extra]))


# -- improvement of any design -----------------------------------------------------------------
def improvement_of(r: StudyReader, y: Mapping[str, float], label: str) -> pd.DataFrame | None:
    """The seed's Tab. 10 for one design given its index values (exact or predicted).

    Parameters
    ----------
    y : mapping of output name to value
        Values of every kept objective (in their units).
    label : str
        What the values are (e.g. ``verified design 12 (exact)``).

    Returns
    -------
    DataFrame or None
        Columns as :func:`chassisopt.report.query.improvement`; None when the
        reference design has no exact values.
    """
    ref = q.reference_values(r)
    if ref is None:
        return None
    objectives = r.kept_objectives()
    names = [o.name for o in objectives]
    table = improvement_table(np.array([y[n] for n in names], float), ref[names].to_numpy(), names, objectives,
                              r.units(), label=label)
    frame = pd.DataFrame({"objective": list(table.names), "unit": list(table.units), "kind": list(table.kind),
                          "reference": table.reference, "design": table.design, "delta_pct": table.delta})
    frame.attrs.update(label=label, average_improvement=table.average_improvement, summary=table.summary())
    return frame
