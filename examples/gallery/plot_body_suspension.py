"""
The body-suspension study, reduced
==================================

The seed paper's body-suspension study (its section 7): one design is one car,
simulated in the ride events of ``full_car_ride`` and the ISO 7401 J-turn of
``handling``; 36 design variables (springs, bump stops, dampers, bushings and
subframe mounts). The search is constrained the seed's way: no ride index more
than 5 % worse than the reference car's, no J-turn index more than 5 % from its
target. ``examples/body_suspension.toml`` is the full study (ten running
conditions, 512 + 100 Sobol runs, 512 in infill rounds, 10^6 candidates, 200
verified). Here it runs in three ride events (the 30 km/h cleat, the 40 km/h
pothole and its one-sided version) and the J-turn, with 64 + 8 Sobol designs,
kriging surrogates, 10^4 candidates and 6 verified designs: it shows every stage
and its outputs, not the optimum.
"""

# %%
# The study file
# --------------
# ``chassisopt init full_car`` writes the template; ``[model] conditions``
# restricts the running conditions and the objectives of the others are dropped.
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.report import open_study, query, static
from chassisopt.templates import study_template

CONDITIONS = ["cleat_30", "pothole_40", "one_sided_pothole_40", "jturn_100"]
SLACK = 0.05

text = study_template("full_car", name="body", n=64, validation=8, candidates=10_000, verify=6,
                      executor="serial", infill=0, method="sample")
start = text.index("conditions = [")
text = text[:start] + f"conditions = {CONDITIONS}".replace("'", '"') + text[text.index("\n", start):]
text = "\n".join(line for line in text.splitlines()
                 if not line.startswith('"') or line.split(".")[0].strip('"') in CONDITIONS)
text = text.replace('kinds = ["linear", "quadratic", "kriging", "neural"]', 'kinds = ["kriging"]')
text = text.replace("folds = 5 ", "folds = 0 ")  # no cross-validated CoP: the validation set measures
folder = Path(tempfile.mkdtemp()) / "body"
folder.mkdir()
(folder / "study.toml").write_text(text)

# %%
# Simulate and fit, then constrain
# --------------------------------
# The constraints are set from the reference car's exact values, which the study
# has simulated with its design of experiments; adding them to the study file
# changes the search and the stages after it, so the simulations and the fit are
# loaded, not run again.
Study.open(folder).run(until="fit")
with open_study(folder) as r:
    reference = query.reference_values(r)
    objectives = query.objectives(r)
targets = {name: t for name, t in zip(objectives["objective"], objectives["target"]) if t is not None and t == t}
lines = []
for index, value in reference.items():
    if index in targets:
        low, high = sorted((targets[index] * (1 - SLACK), targets[index] * (1 + SLACK)))
        lines.append(f'"{index}" = {{ min = {low:.6g}, max = {high:.6g} }}')
    else:
        lines.append(f'"{index}" = {{ max = {(1 + SLACK) * value:.6g} }}')
head, tail = text.split("[constraints]\n", 1)
(folder / "study.toml").write_text(head + "[constraints]\n" + "\n".join(lines) + "\n\n" + tail.split("\n\n", 1)[1])
print(f"{len(lines)} constraints")

# %%
# Every stage
# -----------
study = Study.open(folder)
study.run(until="decide")
with open_study(folder) as r:
    print(query.validation(r)["text"])
    errors = query.verification_errors(r)
print(f"verified designs: mean |%err| {errors['mean_abs_err'].mean():.2f} % over {len(errors)} outputs")

# %%
# Improvement of the chosen design
# --------------------------------
with open_study(folder) as r:
    table = query.improvement(r)
print(table.attrs["summary"])
print(table[["objective", "what", "delta_pct", "verdict"]].to_string(index=False))

# %%
# A Pareto projection
# -------------------
with open_study(folder) as r:
    a, b = query.objective_pairs(r)[0]
    fig = static.pareto_plot(r, a, b)
fig
