"""Long checks of the full-car ride model (minutes): ``python -m pytest tests/test_full_car_slow.py -m slow``."""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.vehicle.full_car import FullCarRide
from chassisopt.vehicle.full_car.sweep import variable_sweep

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def model() -> FullCarRide:
    return FullCarRide()


def test_no_inert_variable(model):
    """Every one of the 36 variables moves at least one index by 1 % over its range (docs/full_car_sweep.md)."""
    sweep = variable_sweep(model)
    assert sweep.inert(0.01) == []


@pytest.mark.parametrize("condition", [c[0] for c in __import__(
    "chassisopt.vehicle.full_car.model", fromlist=["CONDITIONS"]).CONDITIONS])
def test_batch_matches_solve_ivp_within_one_percent(model, condition):
    rng = np.random.default_rng(3)
    X = np.vstack([model.space.reference,
                   model.space.lower + rng.random((1, 36)) * (model.space.upper - model.space.lower)])
    batch = model.evaluate(X, condition=condition)
    reference = model.reference_evaluate(X, condition)
    assert batch.ok.all() and reference.ok.all()
    assert np.allclose(batch.Y, reference.Y, rtol=0.01, atol=0.0)
