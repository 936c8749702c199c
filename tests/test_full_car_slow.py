"""Long checks of the full-car ride model (minutes): ``python -m pytest tests/test_full_car_slow.py -m slow``."""

from __future__ import annotations

import numpy as np
import pytest

from chassisopt.vehicle.full_car import FullCarRide
from chassisopt.screening import variable_sweep

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def model() -> FullCarRide:
    return FullCarRide()


@pytest.fixture(scope="module")
def sweep(model):
    return variable_sweep(model)


#: The variables docs/full_car_sweep.md finds inert (< 1 % on every index): the exponents of the LCA front y
#: bushing and of the rear subframe x mount, and the subframe z mounts (templates.BODY_SUSPENSION_AT_REFERENCE).
DOCUMENTED_INERT = sorted(
    [f"{b}_{w}" for b in ("subframe_front_mount_z", "subframe_rear_mount_z")
     for w in ("stiffness", "linear_limit", "exponent")]
    + ["subframe_rear_mount_x_exponent", "lca_front_bushing_y_exponent"])


def test_sweep_matches_the_documented_table(sweep):
    assert sorted(sweep.inert(0.01)) == DOCUMENTED_INERT


def test_every_rate_stiffness_and_x_y_linear_limit_moves_an_index(sweep):
    """Each spring rate, x and y bushing stiffness and x and y linear limit, swept over its range, moves some
    index by >= 1 %: only exponents and the subframe z mounts (in series with far softer springs) stay inert."""
    inert = sweep.inert(0.01)
    assert inert and all(v.endswith("_exponent") or v.startswith(("subframe_front_mount_z", "subframe_rear_mount_z"))
                         for v in inert)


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
