"""The streaming Pareto archive: the front of a stream of chunks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ConfigError
from .filter import _finite_rows, _nondominated_rows, _points


# ----------------------------------------------------------------------------- streaming archive
class ParetoArchive:
    """The non-dominated designs of a stream of chunks, with bounded memory.

    Memory holds the current front and one chunk, never the stream. After any
    sequence of :meth:`update` calls, :attr:`front` and :attr:`ids` equal a
    one-shot :func:`nondominated` over the concatenation of the chunks (same
    rows, in stream order, same duplicate rule).

    Parameters
    ----------
    keep_duplicates : bool, keyword-only
        As in :func:`nondominated`: keep only the first copy (default) or all
        copies of a non-dominated objective vector.

    Attributes
    ----------
    front : ndarray of shape (n_front, n_objectives)
    ids : ndarray of shape (n_front,)
        The id of each front row: what was passed to :meth:`update`, or by
        default the row's position in the stream (0, 1, ... over all chunks).
    n_seen : int
        Rows received so far (NaN rows included).

    Examples
    --------
    >>> archive = ParetoArchive()
    >>> archive.update([[3, 1], [2, 2]]).update([[1, 3], [2, 3]])
    ParetoArchive(n_objectives=2, n_front=3, n_seen=4)
    >>> archive.ids
    array([0, 1, 2])
    """

    def __init__(self, *, keep_duplicates: bool = False) -> None:
        self.keep_duplicates = keep_duplicates
        self._front: np.ndarray | None = None
        self._ids: np.ndarray | None = None
        self._n_seen = 0

    def __repr__(self) -> str:
        k = None if self._front is None else self._front.shape[1]
        return f"ParetoArchive(n_objectives={k}, n_front={len(self)}, n_seen={self._n_seen})"

    def __len__(self) -> int:
        return 0 if self._front is None else self._front.shape[0]

    @property
    def n_seen(self) -> int:
        return self._n_seen

    @property
    def front(self) -> np.ndarray:
        if self._front is None:
            return np.empty((0, 0))
        return self._front

    @property
    def ids(self) -> np.ndarray:
        if self._ids is None:
            return np.empty(0, dtype=np.int64)
        return self._ids

    def update(self, F_chunk: object, ids_chunk: Sequence[object] | np.ndarray | None = None) -> ParetoArchive:
        """Merge one chunk into the archive.

        Parameters
        ----------
        F_chunk : array_like of shape (n_chunk, n_objectives)
        ids_chunk : array_like of shape (n_chunk,), optional
            Identifiers of the chunk's rows (design ids). Default: their
            positions in the stream. Use the same kind for every chunk.

        Returns
        -------
        self : ParetoArchive
        """
        where = "ParetoArchive.update"
        C = _points(F_chunk, where, "F_chunk")
        n = C.shape[0]
        if self._front is not None and C.shape[1] != self._front.shape[1]:
            raise ConfigError(f"{where}: F_chunk has {C.shape[1]} objectives, the archive has "
                              f"{self._front.shape[1]} (from the earlier chunks)")
        if ids_chunk is None:
            ids = np.arange(self._n_seen, self._n_seen + n, dtype=np.int64)
        else:
            ids = np.asarray(ids_chunk)
            if ids.shape != (n,):
                raise ConfigError(f"{where}: ids_chunk must have shape ({n},) to match F_chunk, "
                                  f"got shape {ids.shape}")
        self._n_seen += n
        ok = _finite_rows(C)
        C, ids = C[ok], ids[ok]
        if self._front is None:
            A, A_ids = C, ids
        else:
            # archive rows first: they came earlier in the stream, so "first copy" stays right
            A = np.concatenate([self._front, C])
            A_ids = np.concatenate([self._ids, ids])
        keep = _nondominated_rows(A, None, bool(self.keep_duplicates), settled=len(self))
        self._front, self._ids = A[keep], A_ids[keep]
        self._front.flags.writeable = False  # the archive's state: read it, don't edit it
        self._ids.flags.writeable = False
        return self


