"""The quarter-car example meets the method's accuracy targets (slow: about 2 minutes on 2 cores).

    python -m pytest -m slow tests/test_example_quarter_car.py
"""

from pathlib import Path

import numpy as np
import pytest

from chassisopt import Study

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "quarter_car.toml"


@pytest.mark.slow
def test_quarter_car_example_meets_the_targets(tmp_path):
    (tmp_path / "study.toml").write_text(EXAMPLE.read_text().replace("n = 1000000", "n = 200000"))
    study = Study.open(tmp_path)
    report = study.run()
    fit = report.stages["fit"].info
    choice = fit["choice"]
    per_output = fit["per_output"]
    chosen_mean = np.mean([per_output[f"{o}|{k}"]["mean_abs_err"] for o, k in zip(fit["outputs"], choice)])
    assert fit["n_train"] == 256 and fit["n_validation"] == 100
    assert chosen_mean <= 1.0                                   # best surrogate per index, validation set
    ver = report.stages["verify"].value
    assert ver.overall_mean_error <= 2.0
    # the max is not asserted: a verified design at the soft, short-travel corner engages the bump stop
    # on pothole_40, a kink the surrogates miss (29 % on one design with these settings; docs/guide/quarter_car.md)
    assert np.median(ver.max_error) <= 5.0
    decide = report.stages["decide"].value
    assert decide.balanced_average_improvement > 0
