"""Least-squares polynomial response surfaces (shared by linear and quadratic)."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from ..errors import ConfigError
from .base import Surrogate

__all__ = ["PolynomialSurrogate", "polynomial_powers"]


def polynomial_powers(d: int, degree: int) -> np.ndarray:
    """Exponents of the terms: intercept, linear, then (degree 2) squares and cross terms.

    Returns
    -------
    powers : ndarray of int of shape (n_terms, d)
        ``n_terms`` is ``d + 1`` (degree 1) or ``(d + 1)(d + 2) / 2`` (degree 2).
    """
    rows = [np.zeros(d, dtype=np.int64)]
    eye = np.eye(d, dtype=np.int64)
    rows.extend(eye)
    if degree >= 2:
        rows.extend(2 * eye)
        for i in range(d):
            for j in range(i + 1, d):
                rows.append(eye[i] + eye[j])
    return np.array(rows, dtype=np.int64)


def _features(V: np.ndarray, degree: int) -> np.ndarray:
    """Design matrix of shape (m, n_terms) in the order of :func:`polynomial_powers`."""
    m, d = V.shape
    cols = [np.ones((m, 1)), V]
    if degree >= 2:
        cols.append(V * V)
        iu, ju = np.triu_indices(d, k=1)
        cols.append(V[:, iu] * V[:, ju])
    return np.hstack(cols)


class PolynomialSurrogate(Surrogate):
    """Polynomial of a given degree fitted by (optionally ridge-regularised) least squares.

    The polynomial is written in ``v = 2 u - 1`` with ``u`` in the unit cube, so
    that every variable spans [-1, 1] and the design matrix stays well
    conditioned whatever the units.
    """

    degree: ClassVar[int] = 1
    analytic_gradient: ClassVar[bool] = True
    predict_chunk_size: ClassVar[int] = 16384

    ridge: float

    @classmethod
    def _n_terms(cls, d: int) -> int:
        return d + 1 if cls.degree == 1 else (d + 1) * (d + 2) // 2

    @classmethod
    def _minimum_runs(cls, d: int) -> int:
        return cls._n_terms(d)

    def _fit(self, U: np.ndarray, Z: np.ndarray) -> None:
        ridge = self.ridge
        if isinstance(ridge, bool) or not isinstance(ridge, (int, float, np.floating)) or not ridge >= 0 \
                or not np.isfinite(ridge):
            raise ConfigError(f"{type(self).__name__}: ridge must be a finite number >= 0, got {ridge!r}")
        n, d = U.shape
        A = _features(2.0 * U - 1.0, self.degree)
        p = A.shape[1]
        if ridge > 0:
            # minimise |A c - z|^2 / n + ridge |c[1:]|^2 (the intercept is not shrunk)
            pen = np.zeros((p - 1, p))
            pen[:, 1:] = np.sqrt(ridge * n) * np.eye(p - 1)
            A_aug = np.vstack([A, pen])
            Z_aug = np.vstack([Z, np.zeros((p - 1, Z.shape[1]))])
            coef, _, rank, _ = np.linalg.lstsq(A_aug, Z_aug, rcond=None)
        else:
            coef, _, rank, _ = np.linalg.lstsq(A, Z, rcond=None)
        if rank < p:
            warnings.warn(f"{type(self).__name__}.fit: the design matrix has rank {rank} < {p} terms "
                          f"(degenerate design); the minimum-norm solution is used; pass ridge=1e-8 or add runs",
                          stacklevel=3)
        self.coef_ = coef
        self.powers_ = polynomial_powers(d, self.degree)
        self.rank_ = int(rank)
        self._set_quadratic_form()

    def _set_quadratic_form(self) -> None:
        """The second-order terms as one symmetric matrix per output, ``quadratic_form_`` (d, d, k).

        Predicting ``v^T A v`` this way costs d^2 k per design instead of
        building the d^2/2 cross-term columns.
        """
        if self.degree < 2:
            return
        d = self.powers_.shape[1]
        k = self.coef_.shape[1]
        A = np.zeros((d, d, k))
        idx = np.arange(d)
        A[idx, idx, :] = self.coef_[d + 1:2 * d + 1]
        iu, ju = np.triu_indices(d, k=1)
        half = 0.5 * self.coef_[2 * d + 1:]
        A[iu, ju, :] = half
        A[ju, iu, :] = half
        self.quadratic_form_ = A

    def _predict(self, U: np.ndarray, return_std: bool) -> tuple[np.ndarray, None]:
        V = 2.0 * U - 1.0
        d = V.shape[1]
        out = V @ self.coef_[1:d + 1]
        out += self.coef_[0]
        if self.degree >= 2:
            k = self.coef_.shape[1]
            W = (V @ self.quadratic_form_.reshape(d, d * k)).reshape(len(V), d, k)
            out += np.einsum("mi,mik->mk", V, W)
        return out, None

    def _gradient(self, U: np.ndarray) -> np.ndarray:
        V = 2.0 * U - 1.0
        d = V.shape[1]
        k = self.coef_.shape[1]
        G = np.broadcast_to(self.coef_[1:d + 1], (len(V), d, k)).copy()
        if self.degree >= 2:  # ∇(vᵀAv) = 2 A v, A symmetric
            G += 2.0 * (V @ self.quadratic_form_.reshape(d, d * k)).reshape(len(V), d, k)
        return 2.0 * np.transpose(G, (0, 2, 1))  # dv/du = 2

    def _get_state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {"coef_": self.coef_, "powers_": self.powers_}, {"rank_": self.rank_}

    def _set_state(self, arrays: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        self.coef_ = arrays["coef_"]
        self.powers_ = arrays["powers_"]
        self.rank_ = int(info["rank_"])
        self._set_quadratic_form()
