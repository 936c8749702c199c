"""
An FMU model
============

A study can run a Functional Mock-up Unit exported from the tool the vehicle is
modelled in (FMI 2.0 or 3.0, co-simulation or model exchange, through FMPy). The
design variables set FMU parameters by name, each running condition feeds the
FMU's inputs from a CSV table and fixes the stop time, and the indexes are
computed from the FMU's output signals with the functions the built-in models
use.

The FMU here is the quarter car the test suite compiles from C
(``tests/fixtures/quarter_car_fmu.c``) with the system C compiler; the example
is skipped, with a message, when FMPy or a compiler is missing. It compares the
FMU's indexes with the built-in ``quarter_car`` model's on the same designs and
roads, as ``benchmarks/bench_fmu.py`` does.
"""

# %%
# Build the FMU and the road tables
# ---------------------------------
# ``examples/fmu_quarter_car/prepare.py`` does the same beside its study file.
import importlib.util
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
root = next(p for p in [here, *here.parents] if (p / "tests" / "fixtures" / "build_fmu.py").exists())
compiler = shutil.which("cc") or shutil.which("gcc")
available = importlib.util.find_spec("fmpy") is not None and compiler is not None
if not available:
    print("skipped: this example needs FMPy (pip install 'chassisopt[fmu]') and a C compiler")
else:
    sys.path.insert(0, str(root / "tests" / "fixtures"))
    from build_fmu import build_quarter_car_fmu

    from chassisopt.vehicle.quarter_car import QuarterCar

    folder = Path(tempfile.mkdtemp())
    fmu = build_quarter_car_fmu(folder)
    car = QuarterCar()
    for name in ("cleat_30", "cleat_50", "pothole_40", "pothole_80", "pothole_120", "rough_60"):
        road = car._road(car.condition(name))
        t = np.arange(len(road.height)) * road.h
        np.savetxt(folder / f"{name}.csv", np.column_stack([t, road.height, road.rate, road.cos_beta]),
                   delimiter=",", header="time,road_height,road_rate,road_cos_slope", comments="", fmt="%.17g")
    print(Path(fmu).name, "and", ", ".join(sorted(p.name for p in folder.glob("*.csv"))))

# %%
# The study file's model section
# ------------------------------
# The study's N/mm become the FMU's N/m by a unit factor; each condition's stop
# time and input table are those of the built-in model.
if available:
    study_text = (root / "examples" / "fmu_quarter_car" / "study.toml").read_text()
    start = study_text.index("[model.fmu]")
    print(study_text[start:study_text.index("[model.fmu.conditions.cleat_50]")])

# %%
# The FMU against the built-in model
# ----------------------------------
# :class:`chassisopt.simulate.fmu.FMUModel` is the model a study with
# ``model = "fmu"`` builds; here it is built from the example's study file and
# evaluated on the reference and 4 Sobol designs in two of its conditions.
if available:
    import matplotlib.figure

    from chassisopt import design_of_experiments
    from chassisopt.studyfile import load_study_file
    from chassisopt.study.build import build_model

    (folder / "study.toml").write_text(study_text)
    spec = load_study_file(folder / "study.toml")
    model = build_model(spec, folder=folder, path=str(folder / "study.toml"))
    design = design_of_experiments(model.space, 4, validation=0, rng=1)
    X = np.vstack([model.space.reference, design.train])
    rows = []
    for condition in ("cleat_30", "pothole_40"):
        fmu_ev = model.evaluate(X, condition=condition)
        ref_ev = car.evaluate(X, condition=condition)
        names = list(model.condition(condition).index_names)
        ref_names = list(car.condition(condition).index_names)
        for j, name in enumerate(names):
            k = ref_names.index(name)
            rows.append((condition, name, fmu_ev.Y[:, j], ref_ev.Y[:, k]))
    for condition, name, f, b in rows:
        err = np.max(np.abs(f - b) / np.abs(b)) * 100
        print(f"{name:28s} largest difference FMU vs built-in over {len(X)} designs: {err:.2f} %")
    fig = matplotlib.figure.Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for condition, name, f, b in rows:
        ax.plot(b, f, "o", label=f"{condition}.{name}")
    lo = min(min(b.min(), f.min()) for _, _, f, b in rows)
    hi = max(max(b.max(), f.max()) for _, _, f, b in rows)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
    ax.set_xlabel("built-in quarter_car")
    ax.set_ylabel("FMU")
    ax.legend(fontsize=7)
    fig
