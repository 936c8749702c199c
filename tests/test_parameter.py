"""The pieces every model's fixed data shares: nested-object checks, defaults, per-design arrays, names."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.space import is_identifier
from chassisopt.vehicle.parameter import (
    DesignArrays,
    check_instance,
    check_positive,
    check_road_timing,
    parameters_or_default,
)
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


def test_check_positive_names_the_first_field_not_above_zero() -> None:
    check_positive(_Arrays(1.0, 2.0), "Car", ("stiffness", "damping"))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^Car: damping must be > 0, got 0.0$"):
        check_positive(_Arrays(1.0, 0.0), "Car", ("stiffness", "damping"))  # type: ignore[arg-type]


@pytest.mark.parametrize("time_step, sample_rate, discard, error", [
    (5e-4, 1000.0, 3.0, None),
    (2.5e-4, 2000.0, 3.0, None),
    (5e-4, 1000.0, 30.0, r"rough_road_discard \(30 s\) must be shorter than rough_road_duration \(30 s\)"),
    (5e-4, 500.0, 3.0, r"sample_rate must be >= 1000 Hz and 1/time_step \(2000 Hz\) divided by an integer, got 500 Hz"),
    (5e-4, 1500.0, 3.0, r"got 1500 Hz"),  # 2000 Hz / 1500 Hz is not an integer
    (5e-4, 4000.0, 3.0, r"got 4000 Hz"),  # above the integration rate
    (5e-4, 0.0, 3.0, r"got 0 Hz"),
])
def test_check_road_timing(time_step: float, sample_rate: float, discard: float, error: str | None) -> None:
    def check() -> None:
        check_road_timing("Car", time_step=time_step, sample_rate=sample_rate, rough_road_duration=30.0,
                          rough_road_discard=discard)

    if error is None:
        check()
    else:
        with pytest.raises(ConfigError, match=error):
            check()
