"""A fixed sparse matrix times a batch of column vectors, summed in one order for every batch width.

The vehicle models' right-hand sides multiply small constant matrices (element deflections
from coordinates, forces back to coordinates: 38 x 24 with 140 non-zeros in the full car)
by a batch of designs, ``(n_coordinates, n_designs)``, four times an RK4 step. A
compressed-row product adds each output's terms in the matrix's own order whatever the
number of designs, so a design alone gives bit for bit what it gives in a batch (a BLAS
product does not: its kernels depend on the batch width). ``scipy.sparse``'s ``@`` gives
that product, but its type dispatch costs about 15 µs a call, more than the product of a
batch of a few dozen designs; :class:`SparseProduct` calls the same compressed-row kernel
directly, so its results are those of ``csr_matrix(A) @ x`` bit for bit.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix

try:  # the kernel behind csr_matrix @ dense (scipy.sparse._compressed._matmul_multivector)
    from scipy.sparse._sparsetools import csr_matvecs as _csr_matvecs
except ImportError:  # pragma: no cover - a scipy that moved it: the public product, same kernel
    _csr_matvecs = None

__all__ = ["SparseProduct"]


class SparseProduct:
    """``A @ x`` for a fixed matrix ``A`` and ``x`` of shape ``(k,)`` or ``(k, n)``.

    Parameters
    ----------
    A : array_like of shape (m, k)
        Dense or sparse; stored in compressed-row form.
    """

    def __init__(self, A) -> None:
        self.matrix = csr_matrix(A)
        self.shape = self.matrix.shape
        self._indptr, self._indices = self.matrix.indptr, self.matrix.indices
        self._data = self.matrix.data
        self._direct = _csr_matvecs is not None and self.matrix.dtype == np.float64

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        if not (self._direct and isinstance(x, np.ndarray) and x.ndim == 2 and x.dtype == np.float64
                and x.shape[0] == self.shape[1]):
            return self.matrix @ x
        m, k = self.shape
        x = np.ascontiguousarray(x)
        out = np.zeros((m, x.shape[1]))
        _csr_matvecs(m, k, x.shape[1], self._indptr, self._indices, self._data, x.ravel(), out.ravel())
        return out

    def __getitem__(self, rows) -> "SparseProduct":
        """The product by the rows *rows* of ``A``."""
        return SparseProduct(self.matrix[rows])

    def toarray(self) -> np.ndarray:
        """``A`` as a dense array."""
        return self.matrix.toarray()
