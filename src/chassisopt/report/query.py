"""The read-only query layer over a study: what the report and the dashboard show.

Every function takes an open :class:`StudyReader` and returns a pandas
DataFrame, or a dict of plain values and DataFrames; none writes the study. The reader opens the study
database read-only (SQLite WAL), so it never blocks a running ``chassisopt run``
and sees each batch as soon as it is stored. The values are the stored ones,
unrounded: figures and tables format them, never change them.

What a stage left is read from the store (``stages`` table) and the arrays
beside it (``artifacts/*.npz``, ``artifacts/surrogates``); a stage that is
missing, failed, unfinished or out of date is reported by :func:`missing`
instead of raising, so a report of a partial study still opens.

Functions
---------
setup, variables, conditions, constraints, objectives   the study set-up
stages, missing                                         what ran, what did not and why
design_frame, designs, failures, progress               exact runs (one row per design)
coverage                                                the design of experiments' coverage of the space
correlation, reduction                                  Spearman reduction
validation, parity                                      surrogate validation (seed Tab. 9) and parity data
front, cloud, objective_pairs                           the surrogate Pareto set and the candidate cloud
robustness                                              minimum-sensitivity summary
verified, verification_errors                           predicted against exact
improvement, chosen_design                              the seed's Tab. 10 and the chosen design
"""

from __future__ import annotations

import importlib.metadata
import platform
import time

import numpy as np
import pandas as pd

from ..objectives import feasible
from ..study import STAGES
from ..study.results import design_frame
from .._version import __version__
from ..errors import ConfigError
from .reader import STAGE_LABELS, StudyReader, is_current, open_study

__all__ = [
    "StudyReader", "open_study", "STAGE_LABELS",
    "setup", "variables", "conditions", "constraints", "objectives", "stages", "missing",
    "design_frame", "designs", "failures", "progress", "coverage", "correlation", "reduction",
    "validation", "parity", "infill_rounds", "front", "cloud", "objective_pairs", "robustness", "verified",
    "verification_errors", "improvement", "chosen_design",
]

def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def setup(r: StudyReader) -> dict:
    """The study set-up: name, model, seed, budgets, versions (JSON-able)."""
    spec = r.study.spec
    return {
        "name": spec.study.name, "description": spec.study.description, "model": r.model.name,
        "study_file": str(r.study.path), "seed": spec.study.seed,
        "reference_from": spec.study.reference_from,
        "n_variables": len(r.space), "n_conditions": len(r.model.conditions),
        "n_indexes": len(r.model.index_names),
        "budgets": {"doe.n": spec.doe.n, "doe.method": spec.doe.method, "doe.validation": spec.doe.validation,
                    "fit.kinds": list(spec.fit.kinds), "fit.folds": spec.fit.folds, "search.n": spec.search.n,
                    "robust.tolerance": spec.robust.tolerance, "robust.level": spec.robust.level,
                    "verify.max_designs": spec.verify.max_designs, "decide.pick": spec.decide.pick,
                    "reduce.threshold": spec.reduce.threshold},
        "versions": {"chassisopt": __version__, "python": platform.python_version(),
                     **{d: _version(d) for d in ("numpy", "scipy", "pandas", "plotly", "matplotlib")},
                     "store schema": r.store.get_meta("schema")},
        "generated": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    }


def variables(r: StudyReader) -> pd.DataFrame:
    """Design variables: name, unit, lower, upper, reference, description."""
    return pd.DataFrame([{"variable": v.name, "unit": v.unit, "lower": v.lower, "upper": v.upper,
                          "reference": v.reference, "description": v.description} for v in r.space])


def conditions(r: StudyReader) -> pd.DataFrame:
    """Running conditions and their indexes (one row per index)."""
    rows = []
    for c in r.model.conditions:
        for i in c.indexes:
            rows.append({"condition": c.name, "index": i.name, "full_name": f"{c.name}.{i.name}" if c.name
                         else i.name, "unit": i.unit, "sense": i.sense, "description": i.description,
                         "condition_description": getattr(c, "description", "")})
    return pd.DataFrame(rows, columns=["condition", "index", "full_name", "unit", "sense", "description",
                                       "condition_description"])


def objectives(r: StudyReader) -> pd.DataFrame:
    """Every objective: sense, target, and whether the Spearman reduction kept it."""
    kept = {o.name for o in r.kept_objectives()} if r.done("reduce") else None
    units = r.units()
    return pd.DataFrame([{"objective": o.name, "unit": units.get(o.name, ""), "sense": o.sense,
                          "target": o.target, "kept": (o.name in kept) if kept is not None else None}
                         for o in r.study.objectives()], columns=["objective", "unit", "sense", "target", "kept"])


def constraints(r: StudyReader) -> pd.DataFrame:
    """Constraints: name, unit, min, max."""
    units = r.units()
    return pd.DataFrame([{"constraint": c.name, "unit": units.get(c.name, ""), "min": c.min, "max": c.max}
                         for c in r.study.constraints()], columns=["constraint", "unit", "min", "max"])


# -- stages and what is missing -----------------------------------------------------------
def stages(r: StudyReader) -> pd.DataFrame:
    """One row per stage: status (done, running, failed, out of date, not run), when, error."""

    rows = []
    for name in STAGES:
        st = r.stage(name)
        if st is None:
            status, updated, error = "not run", None, ""
        else:
            status, error = st[0], st[1].get("error", "")
            if status == "done" and name != "report" and not is_current(r, name, st[1]):
                status = "out of date"
            when = r.store.stage_updated(name)
            updated = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(when)) if when is not None else None
        rows.append({"stage": name, "what": STAGE_LABELS.get(name, name), "status": status,
                     "updated_utc": updated, "error": error})
    return pd.DataFrame(rows)


def missing(r: StudyReader) -> list[dict]:
    """Stages whose results are not there, each with why and what to run.

    Returns
    -------
    list of dict
        ``{"stage", "what", "status", "why", "fix"}`` per missing stage, in order;
        empty when every stage up to ``decide`` is done and current.
    """

    out = []
    path = r.study.path
    first_missing = None
    for name in STAGES:
        if name == "report":
            continue
        st = r.stage(name)
        cmd = "run" if name in ("doe", "simulate") else name
        if st is None:
            status = "not run"
            why = (f"needs the {STAGE_LABELS[first_missing]} first" if first_missing
                   else "the study was stopped before this stage")
        elif st[0] == "failed":
            status, why = "failed", st[1].get("error", "failed without a message")
        elif st[0] == "running":
            status, why = "unfinished", "started but never finished (interrupted, or running now)"
        elif not is_current(r, name, st[1]):
            status, why = "out of date", "the study file changed since this stage ran"
        else:
            continue
        first_missing = first_missing or name
        out.append({"stage": name, "what": STAGE_LABELS[name], "status": status, "why": why,
                    "fix": f"chassisopt {cmd} {path}"})
    return out


# -- exact runs ---------------------------------------------------------------------------
def designs(r: StudyReader, role: str | None = None) -> pd.DataFrame:
    """Every stored design (or those of one role) with its status and index values (NaN where not ok)."""
    return design_frame(*r.table(role), r.space.names, r.model.index_names)


def failures(r: StudyReader) -> pd.DataFrame:
    """Every failed evaluation: role(s), design key, condition, status, message, and the design's variables."""
    roles, keys, X, _, _, _ = r.table()
    where: dict[str, tuple[list[str], np.ndarray]] = {}
    for role, key, x in zip(roles, keys, X):
        entry = where.setdefault(key, ([], x))
        if role not in entry[0]:
            entry[0].append(role)
    rows = []
    for design, condition, status, message in r.store.failures():
        if design not in where:  # a design no role holds any more (replaced verification set)
            continue
        role_list, x = where[design]
        rows.append({"role": ",".join(role_list), "key": design, "condition": condition, "status": status,
                     "message": message, **dict(zip(r.space.names, map(float, x)))})
    return pd.DataFrame(rows, columns=["role", "key", "condition", "status", "message", *r.space.names])


def progress(r: StudyReader) -> dict:
    """Evaluation counts (ok, failed by status, pending) and the stage now running, for a monitor."""
    _, keys, _ = r.store.designs()
    counts = r.store.status_counts()
    expected = len(set(keys)) * len(r.model.conditions)
    running = [n for n, s in r.store.stages().items() if s == "running"]
    return {"counts": counts, "finished": int(sum(counts.values())), "expected": expected,
            "pending": max(expected - int(sum(counts.values())), 0),
            "running_stage": running[-1] if running else None,
            "last_failure": list(r.store.last_failure() or []) or None}


def coverage(r: StudyReader) -> dict:
    """How well the training designs cover the space.

    Returns
    -------
    dict
        ``n_train``, ``n_ok`` (succeeded in every condition), ``discrepancy``
        (centred L2 discrepancy of the training designs in the unit cube; lower is
        more uniform), ``discrepancy_random`` (the same for as many uniform random
        points, seeded, as a yardstick), ``min_distance`` (smallest distance
        between two designs in the unit cube), and ``per_variable``: a DataFrame of
        the min and max of each variable over the training designs, as a share
        of its range.
    """
    from scipy.stats import qmc

    roles, _, X, _, status, _ = r.table("train")
    if not len(roles):
        return {"n_train": 0, "n_ok": 0, "discrepancy": float("nan"), "discrepancy_random": float("nan"),
                "min_distance": float("nan"), "per_variable": pd.DataFrame()}
    U = r.space.to_unit(X)
    U = np.clip(U, 0.0, 1.0)
    rand = np.random.default_rng(0).random(U.shape)
    from scipy.spatial.distance import pdist

    per = pd.DataFrame({"variable": list(r.space.names), "unit": [v.unit for v in r.space],
                        "min": X.min(axis=0), "max": X.max(axis=0),
                        "covered_share": U.max(axis=0) - U.min(axis=0)})
    return {"n_train": int(len(roles)), "n_ok": int(sum(s == "ok" for s in status)),
            "discrepancy": float(qmc.discrepancy(U)), "discrepancy_random": float(qmc.discrepancy(rand)),
            "min_distance": float(pdist(U).min()) if len(U) > 1 else float("nan"), "per_variable": per}


# -- reduction ----------------------------------------------------------------------------
def correlation(r: StudyReader) -> pd.DataFrame | None:
    """Spearman rank correlation of the oriented objectives (square DataFrame), or None before ``reduce``."""
    rec = r.record("reduce")
    if rec is None:
        return None
    return pd.DataFrame(rec.correlation, index=rec.names, columns=rec.names)


def reduction(r: StudyReader) -> dict | None:
    """Kept and dropped objectives: ``kept``, ``dropped`` (name -> the kept one representing it, and Rs),
    ``conflicting`` pairs with their Rs, ``threshold``; None before ``reduce``."""
    rec = r.record("reduce")
    corr = correlation(r)
    if rec is None or corr is None:
        return None
    dropped = pd.DataFrame([{"dropped": d, "represented_by": k, "rs": float(corr.loc[d, k])}
                            for d, k in rec.represented_by.items()], columns=["dropped", "represented_by", "rs"])
    conflicting = pd.DataFrame([{"a": a, "b": b, "rs": rs} for a, b, rs in rec.conflicting],
                               columns=["a", "b", "rs"])
    return {"kept": list(rec.kept), "names": list(rec.names), "dropped": dropped,
            "conflicting": conflicting, "threshold": rec.threshold}


# -- surrogates ---------------------------------------------------------------------------
def validation(r: StudyReader) -> dict | None:
    """The validation of the surrogates (the seed's Tab. 9) as stored by ``fit``; None before it.

    Returns
    -------
    dict
        ``summary`` (DataFrame: one row per kind: mean/std/max |%err|, R², CoP, fit time),
        ``per_output`` (DataFrame: output, kind, measure, errors, R², CoP, chosen),
        ``choice`` (output -> chosen kind), ``failed`` (kind -> why), ``text`` (the
        seed's layout), ``n_train``, ``n_validation``.
    """
    rec = r.record("fit")
    if rec is None:
        return None
    summary = pd.DataFrame([{"kind": k, **v} for k, v in rec.summary.items()])
    choice = dict(zip(rec.outputs, rec.choice))
    rows = []
    for key, values in rec.per_output.items():
        output, _, kind = key.partition("|")
        rows.append({"output": output, "kind": kind, **values, "chosen": choice.get(output) == kind})
    return {"summary": summary, "per_output": pd.DataFrame(rows), "choice": choice, "failed": dict(rec.failed),
            "text": rec.table, "n_train": rec.n_train, "n_validation": rec.n_validation}


def parity(r: StudyReader) -> pd.DataFrame | None:
    """Exact against predicted values of the validation designs, per output, for the chosen surrogates.

    Returns
    -------
    DataFrame or None
        Columns ``output``, ``kind``, ``exact``, ``predicted``, ``position``
        (the design's position in the validation set); None before ``fit``.
    """
    rec = r.record("fit")
    if rec is None or not (r.study.artifacts / "surrogates").exists():
        return None

    def compute() -> pd.DataFrame:
        outputs = list(rec.outputs)
        roles, _, X, Y, status, _ = r.table("validation")
        ok = np.array([s == "ok" for s in status], dtype=bool)
        frames = []
        if ok.any():
            cols = [r.model.index_names.index(n) for n in outputs]
            predicted = r.study.surrogates(stage="fit").predict(X[ok])
            positions = np.flatnonzero(ok)
            for j, name in enumerate(outputs):
                frames.append(pd.DataFrame({"output": name, "kind": rec.choice[j], "exact": Y[ok][:, cols[j]],
                                            "predicted": predicted[:, j], "position": positions}))
        return pd.concat(frames, ignore_index=True) if frames else \
            pd.DataFrame(columns=["output", "kind", "exact", "predicted", "position"])

    return r.cached("parity", compute)


def infill_rounds(r: StudyReader) -> pd.DataFrame | None:
    """The infill rounds, one row each (``round``, ``n_added``, ``n_ok``, ``n_runs``, ``hypervolume``,
    ``hypervolume_gain``, ``balanced_score``, ``mean_score``, ``score_gain`` (what the balanced and the
    mean pick reach: among the rounds' designs when the rounds aim at the decision, else on the verified
    front; the stop criterion beyond 4 objectives), ``verification_error``,
    ``stop``, ``seconds``); None without rounds. Beyond 4 objectives, where the scores stop the rounds and a
    Monte Carlo hypervolume is 0 to its resolution, the two hypervolume columns are left out."""
    rec = r.record("infill")
    if rec is None or not rec.rounds:
        return None
    columns = ["round", "n_added", "n_ok", "n_runs", "hypervolume", "hypervolume_gain", "balanced_score",
               "mean_score", "score_gain", "verification_error", "stop", "seconds"]
    if rounds_scored(rec.rounds):
        columns = [c for c in columns if not c.startswith("hypervolume")]
    return pd.DataFrame(rec.rounds).reindex(columns=columns)


def rounds_scored(rounds) -> bool:
    """Whether infill rounds measured their verified front by the decision scores (beyond 4 objectives)."""
    return any(info.get("hypervolume_estimated") for info in rounds)


# -- search, robustness, verification -------------------------------------------------------
def front(r: StudyReader) -> pd.DataFrame | None:
    """The surrogate Pareto set: candidate id, variables, predicted indexes, robustness, verified flag.

    Columns: ``candidate`` (position in the candidate sequence), every variable,
    every surrogate output (predicted), ``robust_index`` and ``robust`` when the
    robust stage is done, ``verified`` (re-simulated). None before ``search``.
    """
    res = r.record("search")
    if res is None:
        return None
    frame = pd.DataFrame({"candidate": res.ids.astype(np.int64)})
    values = {n: res.X[:, j] for j, n in enumerate(r.space.names)}
    values.update({n: res.Y[:, j] for j, n in enumerate(res.outputs)})
    frame = pd.concat([frame, pd.DataFrame(values)], axis=1)
    rob = r.record("robust")
    if rob is not None and len(rob.index) == len(frame):
        frame["robust_index"] = rob.index
        frame["robust"] = rob.robust.astype(bool)
    ver = r.record("verify")
    verified = np.zeros(len(frame), dtype=bool)
    if ver is not None:
        verified[ver.rows] = True
    frame["verified"] = verified
    return frame


def cloud(r: StudyReader, max_points: int | None = None, *, rng: int = 0) -> pd.DataFrame | None:
    """The uniform sample of evaluated candidates the search kept (variables and predicted indexes).

    Parameters
    ----------
    max_points : int, optional
        Decimate to at most this many rows (a seeded uniform subsample) for display;
        the front and the verified designs are never decimated.
    """
    res = r.record("search")
    if res is None:
        return None
    X, Y = res.cloud_X, res.cloud_Y
    if max_points is not None and len(X) > max_points:
        keep = np.sort(np.random.default_rng(rng).choice(len(X), max_points, replace=False))
        X, Y = X[keep], Y[keep]
    values = {n: X[:, j] for j, n in enumerate(r.space.names)}
    values.update({n: Y[:, j] for j, n in enumerate(res.outputs)})
    return pd.DataFrame(values)


def objective_pairs(r: StudyReader, n_pairs: int = 4) -> list[tuple[str, str]]:
    """Pairs of objectives to project the front on.

    Those named in the study file (``[report] pairs``) first; otherwise the most
    conflicting pairs of kept objectives (lowest Spearman Rs), each objective in
    at most two pairs while others remain.
    """
    kept = [o.name for o in r.kept_objectives()]
    chosen = [tuple(p) for p in r.study.spec.report.pairs]
    if chosen:
        # an objective the Spearman reduction dropped has no surrogate, hence no front value
        return [p for p in chosen if p[0] in kept and p[1] in kept]  # type: ignore[misc]
    if len(kept) < 2:
        return []
    corr = correlation(r)
    pairs = [(a, b) for i, a in enumerate(kept) for b in kept[i + 1:]]
    if corr is not None:
        pairs.sort(key=lambda p: (np.nan_to_num(corr.loc[p[0], p[1]], nan=1.0)))
    out: list[tuple[str, str]] = []
    uses: dict[str, int] = {}
    for a, b in pairs:
        if len(out) >= n_pairs:
            break
        if uses.get(a, 0) < 2 and uses.get(b, 0) < 2:
            out.append((a, b))
            uses[a], uses[b] = uses.get(a, 0) + 1, uses.get(b, 0) + 1
    for p in pairs:  # fewer objectives than pairs wanted: take what is left
        if len(out) >= n_pairs:
            break
        if p not in out:
            out.append(p)
    return out


def robustness(r: StudyReader) -> dict | None:
    """The robust stage's summary (tolerance, level, robust count, front per level, Monte Carlo check)."""
    rec = r.record("robust")
    if rec is None:
        return None
    return {k: v for k, v in rec.to_record()[0].items()}


def stage_times(r: StudyReader) -> pd.DataFrame | None:
    """Each stage's wall time the last time it computed: columns ``stage``, ``wall time [s]``, ``when``.

    In the order of the stages (the exact runs of a role after the stage that ran them).
    None when no stage has recorded one.
    """
    from ..study.stages import stage_times as stored

    times = stored(r.store)
    if not times:
        return None
    order = [n for n in STAGES if n in times] + sorted(n for n in times if n not in STAGES)
    return pd.DataFrame({"stage": order, "wall time [s]": [float(times[n]["seconds"]) for n in order],
                         "when": [pd.Timestamp(times[n]["at"], unit="s").strftime("%Y-%m-%d %H:%M:%S UTC")
                                  for n in order]})


def robust_share(r: StudyReader) -> pd.DataFrame | None:
    """The share of the front robust per level: columns ``level``, ``robust designs``, ``share_pct``.

    The curve's levels run from the least to the most sensitive front design (and include
    the study's level); ``attrs["level"]`` is the level used. None before ``robust``.
    """
    rec = r.record("robust")
    if rec is None or not rec.front_per_level:
        return None
    frame = pd.DataFrame({"level": [float(k) for k in rec.front_per_level],
                          "robust designs": list(rec.front_per_level.values())})
    frame["share_pct"] = 100.0 * frame["robust designs"] / max(rec.n_front, 1)
    frame.attrs.update(level=rec.level, n_front=rec.n_front, n_robust=rec.n_robust, tolerance=rec.tolerance)
    return frame


def verified(r: StudyReader) -> pd.DataFrame | None:
    """The verified designs: front row, variables, predicted and exact indexes, status, verified front, ranking.

    Columns: ``front_row`` (row of :func:`front`), ``candidate``, variables,
    ``<index>.predicted`` and ``<index>.exact`` per surrogate output, ``ok``,
    ``on_verified_front``, ``feasible`` (meets every constraint on its exact
    values), ``k_optimality`` (for the designs the decision ranked), ``chosen``,
    ``balanced``, ``knee``. None before ``verify``.
    """
    ver = r.record("verify")
    if ver is None:
        return None
    outputs = list(ver.outputs)
    search = r.record("search")
    frame = pd.DataFrame({"front_row": ver.rows.astype(np.int64),
                          "candidate": search.ids[ver.rows].astype(np.int64) if search is not None else -1})
    values = {n: ver.X[:, j] for j, n in enumerate(r.space.names)}
    for j, n in enumerate(outputs):
        values[f"{n}.predicted"] = ver.Y_pred[:, j]
        values[f"{n}.exact"] = ver.Y_exact[:, j]
    frame = pd.concat([frame, pd.DataFrame(values)], axis=1)
    frame["ok"] = ver.ok.astype(bool)
    frame["on_verified_front"] = ver.front.astype(bool)
    frame["feasible"] = feasible(r.study.constraints(), ver.X, ver.Y_exact, outputs, r.space.names, ver.ok)
    dec = r.record("decide")
    kopt = np.full(len(frame), -1, dtype=np.int64)
    for flags in ("chosen", "balanced", "knee"):
        frame[flags] = False
    if dec is not None:
        # rows past the verified designs are the infill rounds' exact designs, not in this frame
        for row, k in dec.k_optimality.items():
            if int(row) < len(frame):
                kopt[int(row)] = k
        for flag, row in (("chosen", dec.chosen_row), ("balanced", dec.balanced_row), ("knee", dec.knee_row)):
            if row < len(frame):
                frame.loc[row, flag] = True
    frame["k_optimality"] = kopt
    return frame


def verification_errors(r: StudyReader) -> pd.DataFrame | None:
    """Mean and max |%err| of the prediction per output over the verified designs, as ``verify`` stored them."""
    ver = r.record("verify")
    if ver is None:
        return None
    return pd.DataFrame({"output": ver.outputs, "mean_abs_err": ver.mean_error, "max_abs_err": ver.max_error})


def reference_values(r: StudyReader) -> pd.Series | None:
    """Exact index values of the reference design (None when it has not succeeded)."""
    roles, _, _, Y, status, _ = r.table("reference")
    if not roles or status[0] != "ok":
        return None
    return pd.Series(Y[0], index=list(r.model.index_names))


def improvement(r: StudyReader, which: str = "chosen") -> pd.DataFrame | None:
    """The seed's Tab. 10 for the chosen design, or for the decide stage's second design
    (``which="balanced"``: the best-balanced one, or the one with the largest mean improvement when
    the pick is itself ``balanced``), over every index of the study, from the stored exact values.

    Columns: ``condition``, ``index``, ``objective`` (full name), ``what`` (objective,
    represented by another, target, constraint, index), ``unit``, ``kind`` (min, max,
    target, constraint, index), ``reference``, ``design``, ``delta_pct`` (Δ% against the
    reference, or against the target for a target objective: :data:`chassisopt.decide.SIGN_CONVENTION`),
    ``verdict`` (better, worse, same; meets, misses for a constraint).
    The table's ``attrs`` hold ``label``, ``average_improvement`` (%, the pick's criterion over
    the kept objectives, positive is better), ``better``, ``worse``, ``judged`` and ``summary``
    (a caption phrase). None before ``decide``.
    """
    if which not in ("chosen", "balanced"):
        raise ConfigError(f"improvement: which must be 'chosen' or 'balanced', got {which!r}")
    dec = r.record("decide")
    if dec is None or not dec.rows:
        return None
    rows = dec.rows if which == "chosen" else dec.balanced_rows
    frame = pd.DataFrame(rows, columns=["objective", "what", "unit", "kind", "reference", "design", "delta_pct",
                                        "verdict"])
    frame.insert(0, "index", [n.rpartition(".")[2] for n in frame["objective"]])
    frame.insert(0, "condition", [n.rpartition(".")[0] for n in frame["objective"]])
    judged = frame[frame["verdict"].isin(["better", "worse", "same"])]
    frame.attrs.update(label=dec.chosen_label if which == "chosen" else dec.balanced_label,
                       average_improvement=dec.average_improvement if which == "chosen"
                       else dec.balanced_average_improvement,
                       summary=dec.summary if which == "chosen" else dec.balanced_summary,
                       text=dec.table if which == "chosen" else dec.balanced_table,
                       better=int((judged["verdict"] == "better").sum()),
                       worse=int((judged["verdict"] == "worse").sum()), judged=len(judged))
    return frame


def chosen_design(r: StudyReader) -> dict | None:
    """The chosen design: ``values`` of every model variable (the study's and the fixed ones), ``units``,
    ``verified_row`` (its row among the exact designs the decision chose from), ``source`` (which
    design that is, in words), ``pick``, the exact values of every index of the model (``indexes``)
    and the mean improvement over every objective to minimise or maximise, kept or dropped by the
    reduction (``average_improvement``, %, as the improvement table's) and over the kept ones
    (``kept_average_improvement``); None before ``decide``."""
    dec, ver = r.record("decide"), r.record("verify")
    if dec is None:
        return None
    x = np.array([dec.x_chosen[n] for n in r.space.names])
    full = _full_design(r.model, x)
    if dec.rows:  # the improvement table: every index of the model, exact values
        indexes = {row["objective"]: float(row["design"]) for row in dec.rows}
    else:  # a record of an earlier version: the verified design's surrogate outputs
        indexes = dict(zip(ver.outputs, map(float, ver.Y_exact[dec.chosen_row]))) \
            if ver is not None and dec.chosen_row < len(ver.Y_exact) else {}
    every = dec.all_average_improvement
    return {"study": r.study.spec.study.name, "model": r.study.spec.study.model, "pick": dec.pick,
            "verified_row": dec.chosen_row, "source": dec.source(dec.chosen_row), "varied": list(r.space.names),
            "values": full, "units": _full_units(r.model), "indexes": indexes,
            "average_improvement": dec.average_improvement if every is None else every,
            "kept_average_improvement": dec.average_improvement}


def _full_design(model, x: np.ndarray) -> dict[str, float]:
    """A study design as values of every variable of the underlying model (the fixed ones included)."""
    from ..simulate.base import Restricted

    if isinstance(model, Restricted):
        return dict(zip(model.model.space.names, map(float, model.expand(x[None, :])[0])))
    return dict(zip(model.space.names, map(float, x)))


def _full_units(model) -> dict[str, str]:
    from ..simulate.base import Restricted

    space = model.model.space if isinstance(model, Restricted) else model.space
    return {v.name: v.unit for v in space}


def jsonable(value: object) -> object:
    """A query's result as plain JSON data: DataFrames as lists of records, arrays as lists, NaN as None.

    ``json.dumps(jsonable(query.validation(r)))`` works for every query of this module (what a web
    page receives).
    """
    if isinstance(value, pd.DataFrame):
        return [{str(k): jsonable(v) for k, v in row.items()} for row in value.to_dict(orient="records")]
    if isinstance(value, pd.Series):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value


def oriented_front(r: StudyReader) -> np.ndarray | None:
    """Oriented objectives of the surrogate front (smaller is better), columns as :func:`objectives` kept."""
    res = r.record("search")
    return None if res is None else res.F


__all__ += ["reference_values", "oriented_front", "jsonable"]
