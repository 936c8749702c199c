"""
The body-suspension study, reduced
==================================

The seed paper's body-suspension study (its section 7): one design is one car,
simulated in the nine ride events of ``full_car_ride`` and the ISO 7401 J-turn
of ``handling``; 36 design variables (springs, bump stops, dampers, bushings and
subframe mounts) and 40 indexes. The search is constrained the seed's way: no
ride index more than 5 % worse than the reference car's, no J-turn index more
than 5 % from its target. ``examples/body_suspension.toml`` is the full study
(512 + 100 Sobol runs, 512 in infill rounds, 10^6 candidates, 200 verified);
here it runs with 32 + 8 Sobol designs, 10^4 candidates and 6 verified, which
shows every stage and its outputs, not the optimum.
"""

# %%
# The study file
# --------------
# :func:`chassisopt.templates.body_suspension_study` simulates the reference car
# once to set the constraints' thresholds, then writes the study file that
# ``python scripts/body_suspension_example.py`` writes, at the sizes given.
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.report import open_study, query, static
from chassisopt.templates import body_suspension_study

folder = Path(tempfile.mkdtemp()) / "body"
folder.mkdir()
text = body_suspension_study(name="body", n=32, validation=8, candidates=10_000, verify=6,
                             executor="processes", infill=0, method="sample")
(folder / "study.toml").write_text(text.replace('kinds = ["linear", "quadratic", "kriging", "neural"]',
                                                'kinds = ["linear", "kriging"]'))

# %%
# Every stage
# -----------
study = Study.open(folder)
study.run(until="decide")
with open_study(folder) as r:
    reduction = query.reduction(r)
    print(query.validation(r)["text"])
    errors = query.verification_errors(r)
print(f"verified designs, mean |%err| over {len(errors)} outputs: {errors['mean_abs_err'].mean():.2f} %")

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
