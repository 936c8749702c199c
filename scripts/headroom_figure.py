"""Draw the headroom figure: every exact design of studies that ran, by mean and worst change against the reference.

    python scripts/headroom_figure.py STUDY [STUDY ...] [--labels A B] [--out docs/images/headroom.png]

For each study (read-only: nothing of its folder is imported), every exact design the
decision chooses from (the verified designs and the infill rounds' own) that meets
every constraint on its exact values is a point: its mean Δ% against the reference
over the indexes to minimise (negative is better) against its worst Δ% over them.
The designs of experiments that meet every constraint are drawn as crosses (where any do), the chosen
design and the design with the largest mean improvement are marked. The figure
shows how far beyond its own design of experiments each procedure reached, with the
same constraints, and prints the figures it draws.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from chassisopt.decide import improvements
from chassisopt.objectives import feasible
from chassisopt.report import open_study, query
from chassisopt.study.rounds import decision_designs

ROOT = Path(__file__).resolve().parents[1]


def _changes(r, X: np.ndarray, Y: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and worst Δ% over the minimised indexes, and whether each design meets every constraint."""
    names = list(r.model.index_names)
    ref = query.reference_values(r).to_numpy()
    delta = -improvements(Y, ref, names, [o for o in r.study.objectives() if o.sense == "min"])
    meets = feasible(r.study.constraints(), X, Y, names, r.space.names, ok & np.isfinite(Y).all(axis=1))
    return delta.mean(axis=1), delta.max(axis=1), meets


def study_points(path: Path) -> dict:
    with open_study(path) as r:
        ver, dec = r.record("verify"), r.record("decide")
        if ver is None or dec is None:
            raise SystemExit(f"{path}: the study has not reached its decision yet; run it first")
        X, _, ok, Y = decision_designs(r.study, r.store, ver.X, ver.Y_exact, ver.ok)
        mean, worst, meets = _changes(r, X, Y, ok)
        _, _, X_doe, Y_doe, status, _ = r.table("train")
        doe_mean, doe_worst, doe_meets = _changes(r, X_doe, Y_doe, np.asarray(status) == "ok")
        best = int(np.nanargmin(np.where(meets, mean, np.nan))) if meets.any() else None
        return {"name": r.study.spec.study.name, "mean": mean[meets], "worst": worst[meets],
                "chosen": (mean[dec.chosen_row], worst[dec.chosen_row]),
                "best": None if best is None else (mean[best], worst[best]),
                "doe_mean": doe_mean[doe_meets], "doe_worst": doe_worst[doe_meets],
                "n_exact": int(len(X)), "n_meets": int(meets.sum()), "n_doe": int(len(X_doe)),
                "n_doe_meets": int(doe_meets.sum())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="+", type=Path)
    ap.add_argument("--labels", nargs="+")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "headroom.png")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = args.labels or [None] * len(args.studies)
    fig, ax = plt.subplots(figsize=(8.0, 6.4), dpi=120)
    colours = ["tab:orange", "tab:blue", "tab:green", "tab:purple"]
    for k, (path, label) in enumerate(zip(args.studies, labels)):
        p = study_points(path)
        label = label or p["name"]
        c = colours[k % len(colours)]
        if p["n_doe_meets"]:
            ax.scatter(p["doe_mean"], p["doe_worst"], s=8, marker="x", color=c, alpha=0.35,
                       label=f"{label}: design of experiments ({p['n_doe_meets']} of {p['n_doe']})")
        ax.scatter(p["mean"], p["worst"], s=14, color=c, alpha=0.8, zorder=3 - k,
                   label=f"{label}: verified and infill designs ({p['n_meets']} of {p['n_exact']})")
        ax.scatter(*p["chosen"], s=120, marker="*", color=c, edgecolor="black", zorder=5,
                   label=f"{label}: chosen (balanced) {p['chosen'][0]:+.2f} %")
        if p["best"] is not None:
            ax.scatter(*p["best"], s=80, marker="D", color=c, edgecolor="black", zorder=5,
                       label=f"{label}: largest mean improvement {p['best'][0]:+.2f} %")
        best = "none" if p["best"] is None else f"{p['best'][0]:+.2f} % (worst {p['best'][1]:+.2f} %)"
        doe_best = f", best mean Δ% {np.min(p['doe_mean']):+.2f} %" if len(p["doe_mean"]) else ""
        print(f"{label}: {p['n_exact']} exact designs to choose from, {p['n_meets']} meet every constraint; "
              f"chosen mean Δ% {p['chosen'][0]:+.2f} % (worst {p['chosen'][1]:+.2f} %); largest mean improvement "
              f"{best}; design of experiments: {p['n_doe_meets']} of {p['n_doe']} meet every constraint{doe_best}")
    ax.axvline(0.0, color="grey", lw=0.8)
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("mean Δ% over the indexes to minimise (negative is better)")
    ax.set_ylabel("worst Δ% over them")
    ax.set_title("Exact designs meeting every constraint, against the reference car", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, bbox_inches="tight")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
