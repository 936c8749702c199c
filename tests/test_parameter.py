"""The pieces every model's fixed data shares: nested-object checks, defaults, per-design arrays, names."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.space import is_identifier
from chassisopt.vehicle.parameter import DesignArrays, check_instance, parameters_or_default
from chassisopt.vehicle.quarter_car import QuarterCar, QuarterCarParameters


@dataclass(frozen=True)
class _Arrays(DesignArrays):
    stiffness: np.ndarray
    damping: np.ndarray


def test_check_instance_names_where_what_and_the_type_received() -> None:
    check_instance("Car", "tyre", QuarterCarParameters(), QuarterCarParameters)
    with pytest.raises(ConfigError, match=r"^Car: tyre must be QuarterCarParameters, got int$"):
        check_instance("Car", "tyre", 3, QuarterCarParameters)
    with pytest.raises(ConfigError, match=r"^Car: tyre must be a TyreVertical, got str$"):
        check_instance("Car", "tyre", "x", QuarterCarParameters, "a TyreVertical")


def test_parameters_or_default() -> None:
    given = QuarterCarParameters(sprung_mass=400.0)
    assert parameters_or_default("QuarterCar", given, QuarterCarParameters) is given
    assert parameters_or_default("QuarterCar", None, QuarterCarParameters) == QuarterCarParameters()
    with pytest.raises(ConfigError, match=r"^QuarterCar: parameters must be QuarterCarParameters, got dict$"):
        QuarterCar({"sprung_mass": 400.0})  # type: ignore[arg-type]


def test_design_arrays_count_and_take_rows() -> None:
    d = _Arrays(np.arange(5.0), np.arange(10.0).reshape(5, 2))
    assert d.n == 5
    one = d.take(3)
    assert isinstance(one, _Arrays) and one.n == 1
    np.testing.assert_array_equal(one.damping, [[6.0, 7.0]])
    picked = d.take(np.array([4, 0]))
    np.testing.assert_array_equal(picked.stiffness, [4.0, 0.0])
    assert picked.damping.flags.c_contiguous
    np.testing.assert_array_equal(d.take(slice(1, 3)).stiffness, [1.0, 2.0])


@pytest.mark.parametrize("name, ok", [("cleat_30", True), ("_x", True), ("A1", True), ("1a", False),
                                      ("a-b", False), ("", False), ("a b", False), ("é", False)])
def test_is_identifier(name: str, ok: bool) -> None:
    assert is_identifier(name) is ok
