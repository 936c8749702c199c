"""The store contract: what a study keeps, and what every backend must do with it.

A study keeps four kinds of record, whatever the backend:

* **meta**: key/value pairs (JSON values), e.g. the study digest;
* **designs**: per role (``reference``, ``train``, ``validation``, ``verify``, ...)
  an ordered list of ``(key, x)``;
* **evaluations**: one row per ``(design key, condition)``: a status (``ok`` or a
  failure such as ``failed``, ``timeout``), a message, the index values ``y`` and
  the seconds it took;
* **stages**: per stage name a status (``running``, ``done``, ``failed``), an
  info dict (JSON) and the time it was written.

:class:`BaseStore` states the contract (like Optuna's ``BaseStorage``); its
public methods check their arguments and keep the books, the private hooks
(``_put_designs``, ``_designs``, ...) do the work of one backend. The kit in
:mod:`chassisopt.store.testing` checks a backend against the contract.

The errors a store raises::

    StoreError (chassisopt.errors)
    ├── StoreBusyError      another process holds the database or the study's lock
    ├── StoreDamagedError   the file is not a usable study database (empty, truncated, garbage, foreign)
    └── StoreOpenError      the file cannot be opened, read or written (missing folder, permissions, disk)
"""

from __future__ import annotations

import abc
import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import StoreError

__all__ = [
    "BaseStore",
    "Designs",
    "EvaluationRow",
    "FailureRow",
    "StageRecord",
    "Table",
    "StoreBusyError",
    "StoreDamagedError",
    "StoreOpenError",
    "ROLE_ORDER",
    "design_key",
]

#: Roles listed first, in this order, by :meth:`BaseStore.designs`; any other role
#: (``verify``, ...) follows in name order.
ROLE_ORDER = ("reference", "train", "validation")


class StoreBusyError(StoreError):
    """Another process holds the study database (or the study's lock) and this one must not wait."""


class StoreDamagedError(StoreError):
    """The file is not a usable study database: empty, truncated, garbage, or another program's."""


class StoreOpenError(StoreError):
    """The study database cannot be opened, read or written (folder, permissions, disk full, I/O)."""


class Designs(NamedTuple):
    """The stored designs, in role then position order (see :data:`ROLE_ORDER`)."""

    roles: list[str]
    keys: list[str]
    X: np.ndarray  # of shape (n_designs, n_vars); (0, 0) when there is none


class EvaluationRow(NamedTuple):
    """One stored evaluation: a design in one running condition."""

    design: str
    condition: str
    status: str
    message: str
    y: list[float]  # NaN where a value was not finite


class FailureRow(NamedTuple):
    """One evaluation whose status is not ``ok``."""

    design: str
    condition: str
    status: str
    message: str


class StageRecord(NamedTuple):
    """What a stage wrote: its status and its info dict."""

    status: str
    info: dict


class Table(NamedTuple):
    """Designs joined with their evaluations (see :meth:`BaseStore.table`).

    Attributes
    ----------
    roles, keys : list of str, length n_designs
    X : ndarray of shape (n_designs, n_vars)
    Y : ndarray of shape (n_designs, sum of the conditions' n_indexes)
        NaN where an evaluation is not ok or not stored.
    status : list of str
        ``ok`` when every condition is ok; the first failure's status (in the order
        the failures were stored) when one failed; else ``pending`` when one is missing.
    message : list of str
        ``"<condition>: <message>"`` of that first failure, ``""`` otherwise.
    """

    roles: list[str]
    keys: list[str]
    X: np.ndarray
    Y: np.ndarray
    status: list[str]
    message: list[str]


def design_key(fingerprint: str, x: np.ndarray) -> str:
    """Deterministic key of one design for one model fingerprint.

    Parameters
    ----------
    fingerprint : str
        The model's fingerprint (its code and parameters).
    x : ndarray of shape (n_vars,)
        The design, hashed by its exact float64 values.
    """
    data = np.ascontiguousarray(np.asarray(x, dtype="<f8")).tobytes()
    return hashlib.sha256(fingerprint.encode() + b"\0" + data).hexdigest()[:24]


def role_rank(role: str) -> tuple[int, str]:
    """Sort key of a role: :data:`ROLE_ORDER` first, then the others by name."""
    return (ROLE_ORDER.index(role), "") if role in ROLE_ORDER else (len(ROLE_ORDER), role)


class BaseStore(abc.ABC):
    """The contract of a study database.

    A study writes through one store opened for writing (one writer per study:
    :class:`chassisopt.store.StudyLock` keeps a second run out); any number of
    readers open it read-only while it runs. Every backend guarantees:

    1. **Atomic batches.** :meth:`put_evaluations` stores a batch whole or not at
       all; a finished evaluation is never overwritten (the first one stored wins),
       so a resumed run computes only what :meth:`done` does not list. Only
       :meth:`forget_failures` removes rows: failed ones, to be computed again.
    2. **Durable after return.** When a write method returns, what it wrote
       survives the end of the process (``kill -9`` included), and a reader that
       opens the store afterwards sees it (:meth:`checkpoint` is the explicit hook).
    3. **Designs per role.** :meth:`put_designs` replaces a role's designs whole;
       evaluations are keyed by design key, not by role, so they stay.
       :meth:`designs` lists roles in :data:`ROLE_ORDER` and positions in order.
    4. **JSON values.** Meta values and stage info round-trip through JSON; index
       values round-trip exactly as float64, a non-finite value comes back NaN.
    5. **Read-only means read-only.** A store opened with ``readonly=True`` never
       creates, changes or locks anything; its write methods raise
       :class:`StoreError`.
    6. **Errors are StoreErrors.** A backend raises :class:`StoreBusyError`,
       :class:`StoreDamagedError` or :class:`StoreOpenError` (one line naming the
       file and what to do), never its driver's exception.

    Subclassing
    -----------
    Implement the private hooks, each called after the public method checked its
    arguments: ``_close``, ``_get_meta``, ``_set_meta``, ``_put_designs``,
    ``_designs``, ``_put_evaluations``, ``_done``, ``_evaluations``,
    ``_status_counts``, ``_failures``, ``_forget``, ``_set_stage``, ``_stage``, ``_stages``,
    ``_backup``. ``_table``, ``_last_failure`` and ``_checkpoint`` have generic
    implementations here (a full scan and a no-op) that a backend overrides with
    indexed queries. Run :func:`chassisopt.store.testing.check_store` on a factory
    of the new backend.

    Attributes
    ----------
    location : str
        Where the data lives (a path or a URL), for messages.
    readonly : bool
    """

    location: str = "<store>"
    readonly: bool = False

    # -- lifecycle ---------------------------------------------------------------
    def close(self) -> None:
        """Release the connection (idempotent)."""
        self._close()

    def __enter__(self) -> BaseStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _writable(self, what: str) -> None:
        if self.readonly:
            raise StoreError(f"{self.location}: opened read-only, cannot {what} "
                             "(open the store with readonly=False in the run that owns the study)")

    # -- meta --------------------------------------------------------------------
    def get_meta(self, key: str, default: object = None) -> object:
        """The value stored under ``key``, or ``default``."""
        return self._get_meta(str(key), default)

    def set_meta(self, **items: object) -> None:
        """Store JSON-serialisable values by key, replacing old ones, in one transaction."""
        self._writable("set meta")
        if items:
            self._set_meta(dict(items))

    # -- designs -----------------------------------------------------------------
    def put_designs(self, role: str, X: np.ndarray, keys: Sequence[str]) -> None:
        """Record the designs of one role, replacing the role's previous designs whole.

        Parameters
        ----------
        role : str
            ``reference``, ``train``, ``validation``, ``verify`` or another name.
        X : array_like of shape (n_designs, n_vars)
        keys : sequence of str, length n_designs
            The design keys (:func:`design_key`).
        """
        self._writable("put designs")
        if not isinstance(role, str) or not role:
            raise StoreError(f"put_designs: role must be a non-empty string, got {role!r}")
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            raise StoreError(f"put_designs: X must have shape (n_designs, n_vars), got shape {X.shape}")
        keys = [str(k) for k in keys]
        if len(keys) != len(X):
            raise StoreError(f"put_designs: {len(keys)} keys for {len(X)} designs of role {role!r}")
        self._put_designs(role, X, keys)

    def designs(self, role: str | None = None) -> Designs:
        """``(roles, keys, X)`` of one role, or of every role, in role then position order."""
        return self._designs(role)

    # -- evaluations -------------------------------------------------------------
    def put_evaluations(self, condition: str, keys: Sequence[str], Y: np.ndarray, status: Sequence[str],
                        message: Sequence[str], seconds: float) -> None:
        """Record one finished batch atomically; rows already stored are kept as they are.

        Parameters
        ----------
        condition : str
            The running condition the batch was simulated in.
        keys : sequence of str, length n_rows
        Y : array_like of shape (n_rows, n_indexes)
        status, message : sequence of str, length n_rows
        seconds : float
            Wall time of the batch (s); each row is charged ``seconds / n_rows``.
        """
        self._writable("put evaluations")
        keys = [str(k) for k in keys]
        Y = np.asarray(Y, dtype=float)
        n = len(keys)
        if Y.ndim != 2 or len(Y) != n:
            raise StoreError(f"put_evaluations: Y must have shape ({n}, n_indexes) for {n} keys in condition "
                             f"{condition!r}, got shape {Y.shape}")
        status = [str(s) for s in status]
        message = [str(m) for m in message]
        if len(status) != n or len(message) != n:
            raise StoreError(f"put_evaluations: {len(status)} statuses and {len(message)} messages for {n} keys "
                             f"in condition {condition!r}")
        seconds = float(seconds)
        if not math.isfinite(seconds) or seconds < 0:
            raise StoreError(f"put_evaluations: seconds must be finite and >= 0, got {seconds!r}")
        if n:
            self._put_evaluations(str(condition), keys, Y, status, message, seconds / n)

    def done(self) -> set[tuple[str, str]]:
        """Every stored ``(design key, condition)`` pair, ok or failed."""
        return self._done()

    def evaluations(self, condition: str | None = None) -> list[EvaluationRow]:
        """Stored evaluations (of one condition, or all) in the order they were stored."""
        return self._evaluations(condition)

    def status_counts(self) -> dict[str, int]:
        """Number of stored evaluations per status."""
        return self._status_counts()

    def failures(self) -> list[FailureRow]:
        """Every evaluation whose status is not ``ok``, in the order they were stored."""
        return self._failures()

    def last_failure(self) -> FailureRow | None:
        """The most recently stored failure, or None."""
        return self._last_failure()

    def forget_failures(self, statuses: Sequence[str] = ("failed", "timeout")) -> list[FailureRow]:
        """Remove, in one transaction, the evaluations whose status is one of *statuses*, so that the next
        run computes them again (a licence server that was down, a full disk); return them in stored order.

        ``invalid`` rows (designs the model rejects) are kept by default: computing them again gives the same.
        """
        self._writable("forget failures")
        rows = [f for f in self._failures() if f.status in set(statuses)]
        if rows:
            self._forget([(f.design, f.condition) for f in rows])
        return rows

    def table(self, conditions: Sequence[tuple[str, int]] | None = None, role: str | None = None) -> Table:
        """Designs joined with their evaluations.

        Parameters
        ----------
        conditions : sequence of (name, n_indexes), optional
            Column blocks of ``Y``, in order. Default: the layout recorded under the
            meta key ``conditions`` (a list of ``[name, n_indexes]``).
        role : str, optional
            Only the designs of this role.

        Returns
        -------
        Table
            See :class:`Table`; evaluations of conditions not in the layout are ignored.
        """
        if conditions is None:
            recorded = self.get_meta("conditions")
            if recorded is None:
                raise StoreError(f"{self.location}: no condition layout recorded (meta 'conditions'); pass "
                                 "conditions=[(name, n_indexes), ...]")
            conditions = recorded  # type: ignore[assignment]
        layout: list[tuple[str, int]] = []
        for item in conditions:  # type: ignore[union-attr]
            name, k = item
            if int(k) < 0:
                raise StoreError(f"table: condition {name!r} has {k} indexes (expected >= 0)")
            layout.append((str(name), int(k)))
        return self._table(layout, role)

    # -- stages ------------------------------------------------------------------
    def set_stage(self, name: str, status: str, **info: object) -> None:
        """Write a stage's record (replacing the previous one) and make it durable."""
        self._writable(f"set stage {name!r}")
        if not isinstance(name, str) or not name or not isinstance(status, str) or not status:
            raise StoreError(f"set_stage: name and status must be non-empty strings, got {name!r}, {status!r}")
        self._set_stage(name, status, dict(info))

    def stage(self, name: str) -> StageRecord | None:
        """``(status, info)`` of a stage, or None when it has no record."""
        row = self._stage(name)
        return None if row is None else StageRecord(row[0], row[1])

    def stage_updated(self, name: str) -> float | None:
        """When a stage's record was last written (seconds since the epoch), or None."""
        row = self._stage(name)
        return None if row is None else row[2]

    def stages(self) -> dict[str, str]:
        """Status of every stage with a record, oldest record first."""
        return self._stages()

    # -- durability --------------------------------------------------------------
    def checkpoint(self) -> None:
        """Make everything committed durable where a copy of the store would find it.

        Write methods call it themselves; a study may call it at the end of a stage.
        """
        if not self.readonly:
            self._checkpoint()

    def backup(self, dest: str | Path) -> Path:
        """Write a consistent copy of the whole store to ``dest`` (refused when it exists); returns it.

        Safe while a run writes the store.
        """
        dest = Path(dest)
        if dest.exists():
            raise StoreError(f"{dest}: already exists; choose a new file for the backup")
        if not dest.parent.is_dir():
            raise StoreOpenError(f"{dest}: folder {dest.parent} does not exist")
        self._backup(dest)
        return dest

    # -- hooks -------------------------------------------------------------------
    @abc.abstractmethod
    def _close(self) -> None: ...

    @abc.abstractmethod
    def _get_meta(self, key: str, default: object) -> object: ...

    @abc.abstractmethod
    def _set_meta(self, items: dict[str, object]) -> None: ...

    @abc.abstractmethod
    def _put_designs(self, role: str, X: np.ndarray, keys: list[str]) -> None: ...

    @abc.abstractmethod
    def _designs(self, role: str | None) -> Designs: ...

    @abc.abstractmethod
    def _put_evaluations(self, condition: str, keys: list[str], Y: np.ndarray, status: list[str],
                         message: list[str], seconds_per_row: float) -> None: ...

    @abc.abstractmethod
    def _done(self) -> set[tuple[str, str]]: ...

    @abc.abstractmethod
    def _evaluations(self, condition: str | None) -> list[EvaluationRow]: ...

    @abc.abstractmethod
    def _status_counts(self) -> dict[str, int]: ...

    @abc.abstractmethod
    def _failures(self) -> list[FailureRow]: ...

    @abc.abstractmethod
    def _forget(self, pairs: list[tuple[str, str]]) -> None:
        """Delete the evaluations of these (design, condition) pairs, all or none."""

    @abc.abstractmethod
    def _set_stage(self, name: str, status: str, info: dict) -> None: ...

    @abc.abstractmethod
    def _stage(self, name: str) -> tuple[str, dict, float] | None:
        """``(status, info, updated)`` of a stage, or None."""

    @abc.abstractmethod
    def _stages(self) -> dict[str, str]: ...

    @abc.abstractmethod
    def _backup(self, dest: Path) -> None: ...

    def _checkpoint(self) -> None:
        """Nothing to do for a backend whose commits are durable where readers look."""

    def _last_failure(self) -> FailureRow | None:
        rows = self._failures()
        return rows[-1] if rows else None

    def _table(self, layout: list[tuple[str, int]], role: str | None) -> Table:
        """Generic join: one pass over every evaluation (backends override it with indexed queries)."""
        return join_table(self._designs(role), self._evaluations(None), layout)


def join_table(designs: Designs, evaluations: Iterable[EvaluationRow], layout: Sequence[tuple[str, int]]) -> Table:
    """The reference implementation of :meth:`BaseStore.table` over rows in stored order."""
    roles, keys, X = designs
    offsets: Mapping[str, tuple[int, int]] = {}
    col = 0
    for name, k in layout:
        offsets[name] = (col, k)  # type: ignore[index]
        col += k
    Y = np.full((len(keys), col), np.nan)
    status = ["ok"] * len(keys)
    message = [""] * len(keys)
    positions: dict[str, list[int]] = {}
    for i, k in enumerate(keys):
        positions.setdefault(k, []).append(i)
    seen: dict[str, set[str]] = {k: set() for k in positions}
    for d, c, s, m, y in evaluations:
        if d not in positions or c not in offsets:
            continue
        start, k = offsets[c]
        seen[d].add(c)
        for i in positions[d]:
            if s == "ok":
                Y[i, start:start + k] = y
            elif status[i] == "ok":
                status[i], message[i] = s, (f"{c}: {m}" if c else m)
    for i, key in enumerate(keys):
        if status[i] == "ok" and len(seen[key]) < len(offsets):
            status[i] = "pending"
    return Table(list(roles), list(keys), X, Y, status, message)
