"""
Your own model: a Python function
=================================

A vectorised Python function ``f(X) -> Y`` becomes a model when the study file
names it (``model = "python:module:function"``) and the module lies beside the
study file. Here the function is a one-degree-of-freedom vibration isolator, a
mass of 400 kg on a spring of stiffness ``k`` and a damper of damping ratio
``zeta``, shaken at its base by a harmonic motion. Its two indexes conflict:
damping lowers the resonance peak of the transmissibility and raises the
transmissibility well above resonance (at 15 Hz).

The transmissibility of the isolator is

.. math::

    T(r, \\zeta) = \\sqrt{\\frac{1 + (2 \\zeta r)^2}{(1 - r^2)^2 + (2 \\zeta r)^2}},
    \\qquad r = \\frac{\\omega}{\\omega_n}, \\quad \\omega_n = \\sqrt{k / m}.
"""

# %%
# The model and its study file
# ----------------------------
# Rows of ``X`` are designs, columns the variables in the order of the study
# file; the function returns one column per index, in the order of the
# ``[indexes.NAME]`` tables. The study layer imports the module only when the
# study runs (``chassisopt validate`` and the other read-only commands never do).
import tempfile
from pathlib import Path

from chassisopt import Study
from chassisopt.report import open_study, query, static

MODEL = '''
import numpy as np

MASS = 400.0                                   # kg
FREQUENCIES = np.linspace(0.2, 20.0, 2000)     # Hz, the band searched for the resonance peak


def transmissibility(r, zeta):
    return np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r ** 2) ** 2 + (2 * zeta * r) ** 2))


def evaluate(X):
    k = X[:, 0:1] * 1000.0                     # N/mm -> N/m
    zeta = X[:, 1:2]
    f_n = np.sqrt(k / MASS) / (2 * np.pi)      # natural frequency, Hz
    peak = transmissibility(FREQUENCIES / f_n, zeta).max(axis=1)
    at_15hz = transmissibility(15.0 / f_n, zeta)[:, 0]
    return np.column_stack([peak, at_15hz])
'''

STUDY = '''
[study]
name = "isolator"
model = "python:isolator:evaluate"
seed = 3

[variables.stiffness]
lower = 20.0
upper = 80.0
unit = "N/mm"

[variables.damping_ratio]
lower = 0.05
upper = 0.6

[indexes.resonance_peak]
unit = "-"
[indexes.transmissibility_15hz]
unit = "-"

[doe]
n = 64
validation = 16

[fit]
kinds = ["quadratic", "kriging"]

[search]
n = 20000

[verify]
max_designs = 12

[run]
executor = "serial"
'''

folder = Path(tempfile.mkdtemp()) / "isolator"
folder.mkdir()
(folder / "isolator.py").write_text(MODEL)
(folder / "study.toml").write_text(STUDY)

# %%
# Run the study
# -------------
study = Study.open(folder)
study.run(until="decide")
with open_study(folder) as r:
    print(query.validation(r)["text"])
    verified = query.verification_errors(r)
print(verified.to_string(index=False))

# %%
# The front
# ---------
# Every design on the front trades the resonance peak against the isolation at
# 15 Hz; the verified designs are the exact model's values.
with open_study(folder) as r:
    fig = static.pareto_plot(r, "resonance_peak", "transmissibility_15hz")
fig
