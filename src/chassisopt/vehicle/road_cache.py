"""The road-table cache every ride model uses.

A ride event's effective road (the tandem-cam filtered height, its rate and
slope on the integrator's half-step time grid, docs/physics.md §1.6 and §2.3)
does not depend on the design: each model builds it once per running condition
and every batch of designs after that reads the same table (common random
numbers, docs/physics.md §2.8). :class:`RoadTableCache` holds those tables by
condition name, for the quarter car and the full-car ride model alike.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

__all__ = ["RoadTableCache"]

Table = TypeVar("Table")


class RoadTableCache(Generic[Table]):
    """Road tables of one model by running-condition name, built on first use.

    The cache belongs to one model instance, whose parameters are frozen, so the
    condition name identifies the table. It travels with a pickled model (a
    table's own ``__getstate__`` decides what is shipped).

    Examples
    --------
    >>> cache = RoadTableCache()
    >>> cache.get("cleat_30", lambda: [0.0, 0.1])
    [0.0, 0.1]
    >>> "cleat_30" in cache, len(cache)
    (True, 1)
    """

    def __init__(self) -> None:
        self._tables: dict[str, Table] = {}

    def get(self, condition: str, build: Callable[[], Table]) -> Table:
        """The table of *condition*, calling ``build()`` the first time only.

        Parameters
        ----------
        condition : str
            Running-condition name, e.g. ``"cleat_30"``.
        build : callable
            Builds the table; not called when it is cached.

        Returns
        -------
        object
            The cached table.
        """
        table = self._tables.get(condition)
        if table is None:
            table = build()
            self._tables[condition] = table
        return table

    def clear(self) -> None:
        """Forget every table (they are rebuilt on the next :meth:`get`)."""
        self._tables.clear()

    def __contains__(self, condition: object) -> bool:
        return condition in self._tables

    def __len__(self) -> int:
        return len(self._tables)

    def __iter__(self) -> Iterator[str]:
        return iter(self._tables)
