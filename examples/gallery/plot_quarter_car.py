"""
The quarter-car study
=====================

The built-in ``quarter_car`` model (six design variables: spring rate, bump-stop
engagement and exponent, three damper ratios; cleats, potholes and a rough road)
through every stage of the method, at a reduced size: 64 Sobol designs and 16
held out for validation, 2·10^4 candidates on the surrogates, 12 Pareto designs
verified by the exact model. ``chassisopt init quarter_car`` writes the same study
file at full size; ``examples/quarter_car.toml`` is that file.
"""

# %%
# Write the study file
# --------------------
# :func:`chassisopt.templates.study_template` writes the commented study file that
# ``chassisopt init`` writes; the sizes are reduced here, and the seed's one-shot
# procedure (no infill rounds, Sobol candidates only) keeps it short.
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.report import open_study, query, static
from chassisopt.templates import study_template

folder = Path(tempfile.mkdtemp()) / "qc"
folder.mkdir()
(folder / "study.toml").write_text(study_template(
    "quarter_car", name="qc", n=64, validation=16, candidates=20_000, verify=12,
    executor="serial", infill=0, method="sample"))

# %%
# Run every stage
# ---------------
# ``chassisopt run`` does the same: design of experiments, simulation, Spearman
# reduction, surrogate fit, search, robustness, verification and decision. The
# report stage is left out here; the figures below read the same tables.
study = Study.open(folder)
study.run(until="decide")
print(study.status().counts, "evaluations")

# %%
# Validation of the surrogates
# ----------------------------
# Mean, standard deviation and largest absolute error in % on the held-out designs, per kind,
# in the layout of the seed's Tab. 9.
with open_study(folder) as r:
    print(query.validation(r)["text"])

# %%
# Improvement over the reference
# ------------------------------
# The chosen design's exact values against the reference design's, in every index
# of the study (negative is better for an index to minimise).
with open_study(folder) as r:
    table = query.improvement(r)
print(table[["objective", "what", "reference", "design", "delta_pct", "verdict"]].to_string(index=False))

# %%
# The Pareto projection
# ---------------------
# The candidates, the surrogate Pareto set, the verified designs (predicted and
# exact), the reference and the chosen design on the two most conflicting
# objectives.
with open_study(folder) as r:
    a, b = query.objective_pairs(r)[0]
    fig = static.pareto_plot(r, a, b)
fig
