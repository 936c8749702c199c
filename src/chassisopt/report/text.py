"""Stage results in words: the lines ``chassisopt run`` and the stage commands print.

Plain functions of a stage's stored summary (read back as its typed record,
:mod:`chassisopt.records`), so that the command line, a notebook and the tests print the
same text.
"""

from __future__ import annotations

import math

import numpy as np

from ..decide import AT_BOUND
from ..records import (RECORDS, DecisionRecord, FitRecord, InfillRecord, ReductionRecord, RobustRecord, SearchRecord,
                       VerifyRecord)

__all__ = ["describe_stage", "round_line", "robust_curve_line", "robust_meaning", "bounds_sentence"]


def describe_stage(name: str, info: dict) -> str:
    """A stage's stored result as the text the command prints."""
    if name == "report":
        if "error" in info:
            return f"Report: failed: {info['error']}"
        missing = "; ".join(f"{m['what']}: {m['status']}" for m in info.get("missing", []))
        return (f"Report: {info['html']} ({info['files']} files, {info['seconds']:.1f} s)"
                + (f"\n  incomplete: {missing}" if missing else "")
                + "".join(f"\n  not written: {p}" for p in info.get("problems", [])))
    if name not in RECORDS:
        return str(info)
    rec = RECORDS[name].from_record(info)
    if isinstance(rec, ReductionRecord):
        lines = [f"Spearman reduction: kept {len(rec.kept)} of {len(rec.names)} objectives "
                 f"(Rs > {rec.threshold:g} is redundant)"]
        lines += [f"  dropped {d} (represented by {k})" for d, k in rec.represented_by.items()]
        lines += [f"  conflicting: {a} / {b} (Rs = {r:.2f})" for a, b, r in rec.conflicting[:8]]
        return "\n".join(lines)
    if isinstance(rec, FitRecord):
        return rec.table
    if isinstance(rec, InfillRecord):
        if rec.stopped == "off":
            return "Infill: no rounds ([infill] budget = 0: the seed's one-shot use of the exact runs)"
        head = (f"Infill: {rec.n_rounds} rounds, {rec.n_added} exact runs added of a budget of {rec.budget} "
                f"(stopped: {rec.stop_reason}; {rec.seconds:.1f} s)")
        return "\n".join([head, *("  " + round_line(r) for r in rec.rounds)])
    if isinstance(rec, SearchRecord):
        optimised = (f"; NSGA-III and the refinement toward the ideal point found {rec.n_optimised:,} of the front's "
                     "designs" if rec.method == "optimise" else "")
        return (f"Search: {rec.n_candidates:,} candidates on the surrogates, {rec.n_feasible:,} feasible, "
                f"{rec.n_front:,} Pareto-optimal over {len(rec.objectives)} objectives{optimised} "
                f"({rec.seconds:.1f} s)")
    if isinstance(rec, RobustRecord):
        return (f"Robustness (minimum sensitivity, tolerance {100 * rec.tolerance:g} % of each range): "
                f"{rec.n_robust:,} of {rec.n_front:,} Pareto designs robust at level {rec.level:.3g}"
                f"{' (auto)' if rec.level_rule == 'auto' else ''}; Monte Carlo check on {rec.monte_carlo_designs} "
                f"designs: sampled worst case / first-order bound median {rec.monte_carlo_ratio_median:.2f}, "
                f"max {rec.monte_carlo_ratio_max:.2f}\n  share robust per level: {robust_curve_line(rec)}\n  "
                + robust_meaning(rec))
    if isinstance(rec, VerifyRecord):
        from ..verify import constraint_sentence, front_sentence

        mean = [m for m in rec.mean_error if m == m]
        mx = [m for m in rec.max_error if m == m]
        lines = [f"Verification: {rec.n_ok} of {rec.n_verified} Pareto designs re-simulated; "
                 f"predicted vs exact mean |%err| {sum(mean) / max(len(mean), 1):.2f} %, max "
                 f"{max(mx, default=float('nan')):.2f} %; {front_sentence(rec)}"]
        for n, m, x in zip(rec.outputs, rec.mean_error, rec.max_error):
            lines.append(f"  {n:<40s} mean {m:6.2f} %  max {x:6.2f} %")
        lines.append(f"Constraints on exact values: {constraint_sentence(rec)}")
        return "\n".join(lines)
    assert isinstance(rec, DecisionRecord)
    # an aggregate pick over every objective may be dominated on the kept ones alone (k-optimality -1)
    chosen_k = (rec.chosen_k_optimality if rec.chosen_k_optimality >= 0 else
                "dominated on the kept objectives, not on every objective")
    ranking = (f"\nExact designs (verified, and the infill rounds' where there were some) that meet every "
               f"constraint and are non-dominated among themselves: {len(rec.k_optimality)}, best k-optimality "
               f"{rec.max_k_optimality} (the chosen design, {rec.source(rec.chosen_row)}: {chosen_k}); knee: "
               f"{rec.source(rec.knee_row)}")
    worse = ""
    if rec.regressions:
        worse = ("\nThe chosen design is worse than the reference in " + ", ".join(
            f"{n} ({d:+.2f} %)" for n, d in sorted(rec.regressions.items(), key=lambda kv: -abs(kv[1]))))
    return rec.table + worse + bounds_sentence(rec) + "\n\n" + rec.balanced_table + ranking


def bounds_sentence(rec: DecisionRecord) -> str:
    """A line naming the chosen design's variables at an end of their range; empty if none."""
    if not rec.chosen_at_bounds:
        return ""
    names = ", ".join(f"{n} ({end})" for n, end in rec.chosen_at_bounds.items())
    return (f"\nAt an end of its range (within {100 * AT_BOUND:g} % of it): {names}. There the range, not the "
            "trade-off, stopped the design; a wider range may find a better one where the hardware allows.")


def round_line(summary: dict) -> str:
    """One infill round in one line, as ``run`` prints it.

    Beyond 4 objectives the verified front is measured by the decision's scores, which stop the
    rounds there, not by a hypervolume: a Monte Carlo estimate of it in 40 dimensions is 0 to its
    resolution whatever the front.
    """
    scores = scores_phrase(summary)
    if summary.get("hypervolume_estimated") and scores:
        front = scores
    else:
        front = (f"verified-front hypervolume {summary['hypervolume']:.4f} "
                 f"({100 * summary['hypervolume_gain']:+.2f} %)" + (f", {scores}" if scores else ""))
    return (f"infill round {summary['round']}: {summary['n_added']} designs run ({summary['n_ok']} ok, "
            f"{summary['n_runs']} exact runs in all); {front}, verification error "
            f"{summary['verification_error']:.2f} %{'; the fronts agree: stop' if summary['stop'] else ''} "
            f"({summary['seconds']:.1f} s)")


def scores_phrase(summary: dict) -> str:
    """A round's two decision scores and what they are; "" for a round stored without them."""
    if "balanced_score" not in summary:
        return ""
    gain = float(summary.get("score_gain", math.nan))
    unit = "of the reference's values" if summary.get("scored_on_aim") else "of the initial front's range"
    over = (f"{-100 * gain:+.2f} % {unit} over the round" if math.isfinite(gain) else
            "the first round with such a design, so it cannot stop the rounds")
    return (f"decision scores {summary['balanced_score']:+.4f} balanced, {summary['mean_score']:+.4f} mean "
            f"({scores_basis(bool(summary.get('scored_on_aim')))}; {over})")


def scores_basis(on_aim: bool) -> str:
    """What the rounds' two decision scores are: aimed at the decision, or on the initial front's scales."""
    if on_aim:
        return ("the least, over the rounds' designs that meet every constraint, of the largest and of the mean "
                "loss against the pick's aspiration point (the reference design unless [decide] gives one), in "
                "shares of the reference's values")
    return ("the least, over the verified front's designs, of the largest and of the mean objective normalised by "
            "the initial front")


def robust_curve_line(rec: RobustRecord, points: int = 8) -> str:
    """The share of the front robust per level, at about *points* levels: ``0.21: 0 %, 0.25: 12 %, ...``."""
    items = [(float(k), n) for k, n in rec.front_per_level.items()]
    if not items or rec.n_front == 0:
        return "no front"
    step = max(1, len(items) // points)
    shown = items[::step] + ([items[-1]] if (len(items) - 1) % step else [])
    return ", ".join(f"{lv:.3g}: {100.0 * n / rec.n_front:.0f} %" for lv, n in shown)


def robust_meaning(rec: RobustRecord) -> str:
    """What the robustness level means for this study, in one sentence."""
    why = ("the front's median sensitivity (the default)" if rec.level_rule == "auto" else
           "the level the study file sets")
    index = np.asarray(rec.index, dtype=float)
    index = index[np.isfinite(index)]
    if index.size > 1 and np.ptp(index) <= 1e-9 * np.abs(index).max():
        # linear surrogates have one gradient everywhere: every design is equally sensitive
        why += (f"; every front design has the same index, {index[0]:.3g} (surrogates whose gradients do not vary "
                "over the front, such as linear ones), so robustness does not tell the designs apart")
    elif rec.n_front:
        why += f": {100.0 * rec.n_robust / rec.n_front:.0f} % of the front is robust at it"
    return (f"Level {rec.level:.3g} means: production tolerances of \u00b1{100 * rec.tolerance:g} % of each "
            f"variable's range move a robust design, to first order and in the worst case, by at most "
            f"{100 * rec.level:.3g} % of the front's extent in its most sensitive objective; {rec.level:.3g} is "
            f"{why}.")
