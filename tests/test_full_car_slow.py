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


#: The variables docs/full_car_sweep.md finds inert (< 1 % on every index): the linear limit and
#: exponent of all 8 bushings and the stiffness of the subframe z mounts. The issue asks for none;
#: this regression test keeps the documented table true until the model changes it.
DOCUMENTED_INERT = sorted(
    [f"{b}_{w}" for b in ("lca_front_bushing_x", "lca_front_bushing_y", "lca_rear_bushing_x", "lca_rear_bushing_y",
                          "subframe_front_mount_x", "subframe_front_mount_z", "subframe_rear_mount_x",
                          "subframe_rear_mount_z") for w in ("linear_limit", "exponent")]
    + ["subframe_front_mount_z_stiffness", "subframe_rear_mount_z_stiffness"])


def test_sweep_matches_the_documented_table(model):
    """Every spring, bump-stop, damper and (but the subframe z mounts) bushing stiffness moves an index by 1 %."""
    sweep = variable_sweep(model)
    assert sorted(sweep.inert(0.01)) == DOCUMENTED_INERT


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
