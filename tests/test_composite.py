"""A combined model is its parts side by side: same values, one design space, clear errors."""

import numpy as np
import pytest

from chassisopt.errors import ConfigError
from chassisopt.simulate import Combined, check_model
from chassisopt.simulate.base import Condition, Index, Model
from chassisopt.space import DesignSpace, Variable

SPACE = DesignSpace((Variable("a", 0.0, 1.0, 0.5), Variable("b", 1.0, 2.0, 1.5)))


class Sums(Model):
    name = "sums"
    space = SPACE
    conditions = (Condition("plain", (Index("sum"),)), Condition("double", (Index("twice"), Index("b"))))

    def _evaluate(self, X, condition):
        if condition.name == "plain":
            return X.sum(axis=1)
        return np.column_stack([2 * X.sum(axis=1), X[:, 1]])

    def cost(self, condition):
        return 3.0 if condition == "double" else 1.0


class Products(Model):
    name = "products"
    space = SPACE
    preferred_batch_size = 8
    conditions = (Condition("product", (Index("ab"),)),)

    def _evaluate(self, X, condition):
        return X[:, :1] * X[:, 1:]

    def targets(self):
        return {"product.ab": 0.75}


def test_combined_gives_each_part_its_own_values():
    both = Combined([Sums(), Products()], name="both")
    assert both.index_names == ("plain.sum", "double.twice", "double.b", "product.ab")
    X = np.array([[0.2, 1.1], [0.9, 1.9]])
    all_y = both.evaluate_all(X).Y
    np.testing.assert_array_equal(all_y[:, :3], Sums().evaluate_all(X).Y)
    np.testing.assert_array_equal(all_y[:, 3:], Products().evaluate_all(X).Y)
    assert both.cost("double") == 3.0 and both.cost("product") == 1.0
    assert both.preferred_batch_size == 8
    assert both.targets() == {"product.ab": 0.75}
    assert "names" in check_model(both)


def test_combined_fingerprint_follows_its_parts():
    assert Combined([Sums(), Products()], name="x").fingerprint() != Combined([Sums()], name="x").fingerprint()


def test_combined_refuses_other_spaces_and_repeated_conditions():
    class Other(Products):
        space = DesignSpace((Variable("a", 0.0, 1.0, 0.5), Variable("c", 1.0, 2.0, 1.5)))

    with pytest.raises(ConfigError, match="other design variables.*'c'"):
        Combined([Sums(), Other()], name="bad")
    with pytest.raises(ConfigError, match="'plain' is in both"):
        Combined([Sums(), Sums()], name="bad")
    with pytest.raises(ConfigError, match="no running condition 'jturn'"):
        Combined([Sums()], name="one").cost("jturn")
