"""Draw the headroom figure: every exact design of studies that ran, by mean and worst change against the reference.

    python scripts/headroom_figure.py STUDY [STUDY ...] [--labels A B] [--out docs/images/headroom.png]
    python scripts/headroom_figure.py --attainable EXACT.json [--local LOCAL.json] STUDY [--out docs/images/headroom_exact.png]

For each study (read-only: nothing of its folder is imported), every exact design the
decision chooses from (the verified designs and the infill rounds' own) that meets
every constraint on its exact values is a point: its mean Δ% against the reference
over the indexes to minimise (negative is better) against its worst Δ% over them.
The designs of experiments that meet every constraint are drawn as crosses (where any do), the chosen
design and the design with the largest mean improvement are marked. The figure
shows how far beyond its own design of experiments each procedure reached, with the
same constraints, and prints the figures it draws.

With ``--attainable``, the figure is the best mean Δ% of the designs that meet every
constraint against the exact runs spent: the long optimisation on the exact model of
``scripts/headroom_exact.py`` (its JSON file) and the method on the same study, after its
design of experiments, its infill rounds and its verification; a second file, of its
``--local`` search from the best designs known, is drawn as the best value found.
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


def _decided(r, path: Path):
    """The verify and decide records, and every exact design the decision chooses from with its changes."""
    ver, dec = r.record("verify"), r.record("decide")
    if ver is None or dec is None:
        raise SystemExit(f"{path}: the study has not reached its decision yet; run it first")
    X, _, ok, Y, _ = decision_designs(r.study, r.store, ver.X, ver.Y_exact, ver.ok)
    return ver, dec, X, (*_changes(r, X, Y, ok),)


def study_points(path: Path) -> dict:
    with open_study(path) as r:
        _, dec, X, (mean, worst, meets) = _decided(r, path)
        _, _, X_doe, Y_doe, status, _ = r.table("train")
        doe_mean, doe_worst, doe_meets = _changes(r, X_doe, Y_doe, np.asarray(status) == "ok")
        best = int(np.nanargmin(np.where(meets, mean, np.nan))) if meets.any() else None
        return {"name": r.study.spec.study.name, "mean": mean[meets], "worst": worst[meets],
                "chosen": (mean[dec.chosen_row], worst[dec.chosen_row]),
                "best": None if best is None else (mean[best], worst[best]),
                "doe_mean": doe_mean[doe_meets], "doe_worst": doe_worst[doe_meets],
                "n_exact": int(len(X)), "n_meets": int(meets.sum()), "n_doe": int(len(X_doe)),
                "n_doe_meets": int(doe_meets.sum())}


def best_design(path: Path) -> np.ndarray | None:
    """The study's exact design (verified or infill) meeting every constraint with the best mean Δ%."""
    with open_study(path) as r:
        _, _, X, (mean, _, meets) = _decided(r, path)
        return X[int(np.nanargmin(np.where(meets, mean, np.nan)))] if meets.any() else None


def method_steps(path: Path) -> dict:
    """Best mean Δ% among the designs meeting every constraint after each step of the method, by exact runs."""
    with open_study(path) as r:
        ver, dec, X, (mean, _, meets) = _decided(r, path)
        steps, n_runs, best = [], 0, np.inf
        for role in ("reference", "train", "validation"):
            _, _, Xr, Yr, status, _ = r.table(role)
            if len(Xr):
                m, _, ok_r = _changes(r, Xr, Yr, np.asarray(status) == "ok")
                best = min([best, *m[ok_r]])
                n_runs += len(Xr)
        steps.append(("design of experiments", n_runs, best))
        n_verify = len(ver.X)
        infill = slice(n_verify, len(X))
        if len(X) > n_verify:
            best = min([best, *mean[infill][meets[infill]]])
            steps.append(("infill rounds", n_runs + len(X) - n_verify, best))
        best = min([best, *mean[:n_verify][meets[:n_verify]]])
        steps.append(("verified", n_runs + len(X), best))
        return {"name": r.study.spec.study.name, "steps": steps, "chosen": float(mean[dec.chosen_row])}


def attainable(exact: Path, study: Path, out: Path, local: Path | None = None) -> None:
    import json

    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = json.loads(exact.read_text())
    runs = [h["runs"] for h in data["history"]]
    best = [h["best_mean"] for h in data["history"]]
    m = method_steps(study)
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=120)
    ax.step(runs, best, where="post", color="tab:grey",
            label=f"long optimisation on the exact model ({data['optimiser']}): {best[-1]:+.2f} % "
                  f"after {runs[-1]} runs")
    xs = [n for _, n, _ in m["steps"]]
    ys = [b for _, _, b in m["steps"]]
    ax.plot(xs, ys, "o-", color="tab:blue", label=f"the method: {ys[-1]:+.2f} % after {xs[-1]} runs")
    for k, (what, n, b) in enumerate(m["steps"]):  # above and below in turn: equal steps do not overlap
        ax.annotate(what, (n, b), textcoords="offset points", xytext=(6, 6 if k % 2 == 0 else -12), fontsize=7)
    ax.scatter([xs[-1]], [m["chosen"]], marker="*", s=120, color="tab:blue", edgecolor="black", zorder=5,
               label=f"the method's chosen design (balanced): {m['chosen']:+.2f} %")
    overall = best[-1]
    if local is not None:
        more = json.loads(local.read_text())
        b = more["best"]["mean"]
        overall = min(overall, b)
        ax.axhline(b, color="tab:red", ls="--", lw=1.0,
                   label=f"then a local search on the exact model from the best designs found: {b:+.2f} % "
                         f"({more['history'][-1]['runs']} more runs)")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks([100, 200, 500, 1000, 2000, 5000])
    ax.set_xlabel("exact runs")
    ax.set_ylabel("best mean Δ% over the indexes to minimise,\ndesigns meeting every constraint (negative is better)")
    ax.set_title(f"{m['name']}: {len(data['variables'])} variables", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=1, frameon=False)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, bbox_inches="tight")
    share = ys[-1] / overall if overall < 0 else float("nan")
    print(f"long optimisation: {best[-1]:+.3f} % after {runs[-1]} exact runs; best found {overall:+.3f} %; the method: "
          + ", ".join(f"{what} {b:+.3f} % at {n} runs" for what, n, b in m["steps"])
          + f"; chosen (balanced) {m['chosen']:+.3f} %; the method reaches {100 * share:.0f} % of the best "
          f"mean improvement found with {100 * xs[-1] / runs[-1]:.0f} % of the genetic algorithm's runs")
    print(f"wrote {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="+", type=Path)
    ap.add_argument("--labels", nargs="+")
    ap.add_argument("--attainable", type=Path, metavar="EXACT.json",
                    help="the file of scripts/headroom_exact.py: draw the method on STUDY against it")
    ap.add_argument("--local", type=Path, metavar="LOCAL.json", help="with --attainable: the file of its --local run")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    if args.attainable:
        if len(args.studies) != 1:
            raise SystemExit("--attainable takes one study, the one the long optimisation ran on")
        return attainable(args.attainable, args.studies[0], args.out or ROOT / "docs" / "images" / "headroom_exact.png",
                          args.local)
    args.out = args.out or ROOT / "docs" / "images" / "headroom.png"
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
