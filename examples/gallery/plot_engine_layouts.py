"""
Engine mount layouts compared
=============================

The seed paper's second application: the mounting system of a powertrain. Two
layouts, three mounts (``engine_three_mounts``) and two mounts with a torque rod
(``engine_two_mounts_rod``), each optimised for noise at the driver's ear
(Mean(Spl)) and engine bounce (Peak(Zp)) under limits on every mount deflection,
then compared on their verified fronts, as ``chassisopt compare`` does. The
studies are reduced here to 64 + 16 exact runs, 2·10^4 candidates and up to 12
verified designs; the user guide's comparison used 1024 + 150 runs and 10^6
candidates.
"""

# %%
# One study per layout
# --------------------
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.compare import compare_studies, plot_comparison
from chassisopt.templates import study_template

root = Path(tempfile.mkdtemp())
folders = []
for layout in ("engine_three_mounts", "engine_two_mounts_rod"):
    folder = root / layout
    folder.mkdir()
    (folder / "study.toml").write_text(study_template(
        layout, name=layout, n=64, validation=16, candidates=20_000, verify=12,
        executor="serial", infill=0, method="sample"))
    Study.open(folder).run(until="decide")
    folders.append(folder)

# %%
# The comparison
# --------------
# Hypervolume of each verified front at a common reference point, the share of
# each front that the other dominates, and the part of the joint hypervolume that
# only one front covers.
comparison = compare_studies(folders)
print(comparison.to_text())

# %%
# The verified fronts, noise against engine bounce
# ------------------------------------------------
fig = plot_comparison(comparison)
fig
