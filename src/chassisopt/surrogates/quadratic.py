"""Full quadratic response surface (intercept, linear, squares, cross terms)."""

from __future__ import annotations

from typing import ClassVar

from ._polynomial import PolynomialSurrogate

__all__ = ["QuadraticSurrogate"]


class QuadraticSurrogate(PolynomialSurrogate):
    """Full quadratic polynomial per output, by least squares.

    ``y = c0 + sum_i b_i v_i + sum_i a_ii v_i^2 + sum_{i<j} a_ij v_i v_j`` with
    ``v = 2 u - 1`` (``u``: design in the unit cube). It has
    ``(d + 1)(d + 2) / 2`` terms - 28 for d = 6, 703 for d = 36 - and needs at
    least as many runs; :meth:`fit` raises :class:`~chassisopt.errors.ConfigError`
    with the number needed otherwise.

    Parameters
    ----------
    ridge : float, default 0.0
        Ridge penalty ``ridge * |c[1:]|^2`` added to the mean squared residual
        (standardised outputs). A tiny value (1e-10 .. 1e-6) steadies a fit
        whose run count is close to the number of terms.

    Attributes
    ----------
    coef_ : ndarray of shape (n_terms, n_outputs)
        Coefficients in standardised output units, terms ordered as ``powers_``.
    powers_ : ndarray of int of shape (n_terms, n_vars)
        Exponent of each variable in each term.
    rank_ : int
        Rank of the design matrix.
    quadratic_form_ : ndarray of shape (n_vars, n_vars, n_outputs)
        The second-order coefficients as symmetric matrices (``v^T A v``),
        derived from ``coef_``; what ``predict`` uses.
    """

    kind: ClassVar[str] = "quadratic"
    prediction_cost: ClassVar[int] = 1
    degree: ClassVar[int] = 2

    def __init__(self, *, ridge: float = 0.0) -> None:
        self.ridge = ridge
