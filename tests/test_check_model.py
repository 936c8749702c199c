import numpy as np
import pytest

from chassisopt import DesignSpace, FunctionModel, Index, Variable
from chassisopt.problems import DTLZ2, ZDT1, LinearQuarterCar
from chassisopt.simulate.checks import check_model
from chassisopt.vehicle.quarter_car import QuarterCar

SPACE = DesignSpace((Variable("a", 0.0, 1.0, 0.5), Variable("b", 0.0, 1.0, 0.5)))


def good(X):
    return np.column_stack([X[:, 0] + X[:, 1], X[:, 0] * X[:, 1]])


def random_output(X):
    return np.random.default_rng().random((len(X), 2))


@pytest.mark.parametrize("model", [LinearQuarterCar(), ZDT1(), DTLZ2(), FunctionModel(good, SPACE, (Index("s"), Index("p")))],
                         ids=["linear_quarter_car", "zdt1", "dtlz2", "function"])
def test_shipped_models_pass(model):
    assert len(check_model(model)) == 4


def test_quarter_car_passes():
    from chassisopt.simulate import Restricted

    car = QuarterCar()
    # the obstacle events: the rough road takes 20x longer and is covered by the quarter-car tests
    assert len(check_model(Restricted(car, car.space, conditions=["cleat_30", "pothole_120"]), n=2)) == 4


def test_a_non_deterministic_model_fails():
    with pytest.raises(AssertionError, match="not deterministic"):
        check_model(FunctionModel(random_output, SPACE, (Index("s"), Index("p"))))


def test_a_model_that_cannot_be_pickled_fails():
    model = FunctionModel(lambda X: good(X), SPACE, (Index("s"), Index("p")))
    with pytest.raises(AssertionError, match="cannot be sent to worker processes"):
        check_model(model)


def test_public_names_exist():
    import chassisopt

    for name in chassisopt.__all__:
        assert hasattr(chassisopt, name), name


def test_a_model_that_returns_complex_values_is_refused_not_cast():
    from chassisopt.errors import SimulationError

    model = FunctionModel(lambda X: good(X) + 1e-3j, SPACE, (Index("s"), Index("p")))
    with pytest.raises(SimulationError, match="returned complex values"):
        model.evaluate_all(SPACE.reference)
