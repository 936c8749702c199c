"""The embedded default store: one SQLite file per study folder (``study.db``).

Contract (beyond :class:`~chassisopt.store.base.BaseStore`'s)
--------------------------------------------------------------
* WAL journal, so readers (``status``, ``export``, reports, the dashboard) never
  block the running study and are never blocked by it; readers open the file
  read-only.
* Every write is one transaction followed by a passive WAL checkpoint, so
  ``study.db`` alone holds everything committed: a copy of it taken between two
  batches, or a ``study.db`` whose ``-wal`` file was deleted, loses at most the
  batch in flight. When the ``-wal`` file disappears under a running writer, the
  writer reconnects so that the next batches land in a file readers can see.
* An evaluation's key is ``(design key, condition)``; the design key is a digest
  of the model's fingerprint and the design's exact float64 values, so a resumed
  run recognises what is finished and computes only what is missing.
* Values are stored as JSON text (exact for float64; NaN as ``null``).
* A file that is empty, truncated, not SQLite, or another program's database is
  refused with :class:`~chassisopt.store.base.StoreDamagedError` naming the file;
  it is never taken for a new study.

Tables: ``meta`` (key/value), ``designs`` (role, position, key, x),
``evaluations`` (design, condition, status, message, y, seconds),
``stages`` (name, status, info, updated).
"""

from __future__ import annotations

import functools
import json
import os
import sqlite3
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .._version import __version__
from ..errors import StoreError
from .base import (
    ROLE_ORDER,
    BaseStore,
    Designs,
    EvaluationRow,
    FailureRow,
    StoreBusyError,
    StoreDamagedError,
    StoreOpenError,
    Table,
)
from .lock import lock_holder

__all__ = ["SQLiteStore", "SCHEMA_VERSION", "check_database_file", "translate_sqlite_error", "move_aside"]

SCHEMA_VERSION = "1"

_TABLES = ("meta", "designs", "evaluations", "stages")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS designs (
    role TEXT NOT NULL, position INTEGER NOT NULL, key TEXT NOT NULL, x TEXT NOT NULL,
    PRIMARY KEY (role, position));
CREATE INDEX IF NOT EXISTS designs_key ON designs (key);
CREATE TABLE IF NOT EXISTS evaluations (
    design TEXT NOT NULL, condition TEXT NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL,
    y TEXT NOT NULL, seconds REAL NOT NULL, PRIMARY KEY (design, condition));
CREATE INDEX IF NOT EXISTS evaluations_status ON evaluations (status);
CREATE TABLE IF NOT EXISTS stages (
    name TEXT PRIMARY KEY, status TEXT NOT NULL, info TEXT NOT NULL, updated REAL NOT NULL);
"""

# role order of BaseStore.designs, as SQL
_ROLE_RANK = ("CASE role " + " ".join(f"WHEN '{r}' THEN {i}" for i, r in enumerate(ROLE_ORDER))
              + f" ELSE {len(ROLE_ORDER)} END, role, position")

_HEADER = b"SQLite format 3\x00"

_F = TypeVar("_F", bound=Callable[..., Any])


def _dumps(values: Iterable[float]) -> str:
    return json.dumps([None if not np.isfinite(v) else float(v) for v in values])


def _loads(text: str) -> list[float]:
    return [np.nan if v is None else v for v in json.loads(text)]


def _parse_rows(texts: list[str], width: int | None = None) -> np.ndarray:
    """JSON arrays (``null`` for NaN) as one float array, parsed in one call."""
    if not texts:
        return np.empty((0, width or 0))
    # one json.loads of the joined text is several times faster than one per row
    return np.array(json.loads("[" + ",".join(texts) + "]"), dtype=float)


_RESTORE = ("restore it from a backup (`chassisopt backup` makes one), or run with --restart to move it "
            "aside and start the study again")


def check_database_file(path: str | Path) -> None:
    """Refuse a file that cannot be a study database, before SQLite opens it.

    SQLite takes a zero-byte file for a new, empty database; a study would then
    start again silently. This check reads the 100-byte header only.

    Raises
    ------
    StoreDamagedError
        Empty, shorter than a header, not starting with the SQLite header, an
        impossible page size, or (when no ``-wal`` file could still complete it)
        shorter than the page count its header records.
    StoreOpenError
        The path is a folder or cannot be read.
    """
    path = Path(path)
    if path.is_dir():
        raise StoreOpenError(f"{path}: is a folder, not a study database file")
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            header = fh.read(100)
    except OSError as exc:
        raise StoreOpenError(f"{path}: cannot read the study database ({exc.strerror})") from None
    if size == 0:
        raise StoreDamagedError(f"{path}: is empty (0 bytes), not a study database; {_RESTORE}")
    if len(header) < 100 or not header.startswith(_HEADER):
        kind = "a text file" if _looks_like_text(header) else "not an SQLite database"
        raise StoreDamagedError(f"{path}: is {kind}, not a study database (damaged or overwritten); {_RESTORE}")
    page_size = int.from_bytes(header[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    if page_size < 512 or page_size & (page_size - 1):
        raise StoreDamagedError(f"{path}: has a damaged header (page size {page_size}); {_RESTORE}")
    wal = Path(f"{path}-wal")
    if wal.exists() and wal.stat().st_size > 0:
        return  # a crash may have left the file short of pages that the -wal file still holds
    n_pages = int.from_bytes(header[28:32], "big")
    valid = header[92:96] == header[24:28]  # the page count is trustworthy only then
    if size % page_size or (valid and n_pages * page_size > size):
        raise StoreDamagedError(f"{path}: is truncated ({size} bytes, its header records "
                                f"{n_pages * page_size}); {_RESTORE}")


def move_aside(path: str | Path) -> list[Path]:
    """Move a study database and its ``-wal``/``-shm`` files to ``<name>.<time>.bak*`` (a fresh start
    keeps the old results); returns the new paths."""
    import shutil
    import time

    path = Path(path)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    moved = []
    for suffix in ("", "-wal", "-shm"):
        old = Path(str(path) + suffix)
        if old.exists():
            new = Path(str(path) + f".{stamp}.bak{suffix}")
            shutil.move(old, new)
            moved.append(new)
    return moved


def _looks_like_text(data: bytes) -> bool:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return all(c >= 32 or c in (9, 10, 13) for c in data)


def translate_sqlite_error(exc: sqlite3.Error, path: str | Path) -> StoreError:
    """The :class:`StoreError` that says what an SQLite error means for a study database.

    Parameters
    ----------
    exc : sqlite3.Error
    path : str or Path
        The database file, named in the message.

    Returns
    -------
    StoreBusyError, StoreDamagedError, StoreOpenError or StoreError
        Locked by another process; damaged; cannot be opened, read or written; other.
    """
    name = getattr(exc, "sqlite_errorname", "") or ""
    text = " ".join(str(exc).split())
    lower = text.lower()
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "locked" in lower:
        return StoreBusyError(f"{path}: is locked by another process ({text}); wait until the other "
                              "`chassisopt run` on this study has finished, or stop it")
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")) or "malformed" in lower or "not a database" in lower:
        return StoreDamagedError(f"{path}: is damaged ({text}); {_RESTORE}")
    if (name.startswith(("SQLITE_CANTOPEN", "SQLITE_IOERR", "SQLITE_PERM", "SQLITE_READONLY", "SQLITE_FULL",
                         "SQLITE_AUTH")) or "unable to open" in lower or "disk i/o" in lower
            or "readonly" in lower or "disk is full" in lower):
        return StoreOpenError(f"{path}: cannot be opened, read or written ({text}); check that the folder "
                              "exists and is writable, that the disk is not full, and that no other program "
                              "removed the study's files")
    return StoreError(f"{path}: study database error ({text})")


def _translated(method: _F) -> _F:
    """Raise a :class:`StoreError` naming the file instead of an ``sqlite3.Error``."""

    @functools.wraps(method)
    def wrapper(self: SQLiteStore, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except sqlite3.Error as exc:
            raise translate_sqlite_error(exc, self.path) from exc

    return wrapper  # type: ignore[return-value]


class SQLiteStore(BaseStore):
    """A study database in one SQLite file.

    Parameters
    ----------
    path : str or Path
        The ``study.db`` file (created, with its folder, when writing and missing).
    readonly : bool
        Open for reading only: never creates the file, never blocks a writer.
    timeout : float
        Seconds to wait for a lock held by another connection before
        :class:`StoreBusyError`.

    Raises
    ------
    StoreDamagedError
        The file is empty, truncated, garbage or another program's database.
    StoreOpenError
        The file cannot be opened; read-only and missing.
    StoreBusyError
        Another process holds the database locked.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False, timeout: float = 30.0) -> None:
        self.path = Path(path)
        self.location = str(self.path)
        self.readonly = readonly
        self.timeout = float(timeout)
        self._conn: sqlite3.Connection | None = None
        self._wal = False
        self._by_status = "evaluations"
        if readonly and not self.path.exists():
            raise StoreOpenError(f"{self.path}: no study database here yet (run the study first)")
        if self.path.exists():
            try:
                check_database_file(self.path)
            except StoreDamagedError:
                holder = lock_holder(self.path.parent) if readonly else None
                if holder is not None and self.path.stat().st_size == 0:
                    raise StoreBusyError(f"{self.path}: is being created by the run of {holder.describe()}; "
                                         "try again in a moment") from None
                raise
        try:
            self._connect()
        except sqlite3.Error as exc:
            self._close()
            raise translate_sqlite_error(exc, self.path) from exc
        except StoreError:
            self._close()
            raise

    def _connect(self) -> None:
        if self.readonly:
            self._conn = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=self.timeout)
            self._check_tables(create=False)
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreOpenError(f"{self.path}: cannot create its folder ({exc.strerror})") from None
        existed = self.path.exists() and self.path.stat().st_size > 0
        self._conn = sqlite3.connect(self.path, timeout=self.timeout)
        if existed:
            # a run must not add to a damaged file; 50 ms for a 14 MB store (10^5 evaluations)
            problems = [r[0] for r in self._conn.execute("PRAGMA quick_check(2)")]
            if problems != ["ok"]:
                found = " ".join("; ".join(problems).split())  # one line
                raise StoreDamagedError(f"{self.path}: is damaged ({found}); {_RESTORE}")
        mode = self._conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        self._wal = str(mode).lower() == "wal"  # a file system without shared memory keeps a rollback journal
        self._conn.execute("PRAGMA synchronous=NORMAL")
        self._check_tables(create=True)
        self._conn.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchone()

    def _check_tables(self, *, create: bool) -> None:
        """Refuse another program's database; create the schema in an empty one."""
        assert self._conn is not None
        tables = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if tables and not set(_TABLES) <= tables:
            raise StoreDamagedError(f"{self.path}: is an SQLite database but not a study database (its tables: "
                                    f"{', '.join(sorted(tables))}); move it away or point at the study's own "
                                    "study.db")
        if create:
            with self._conn:
                self._conn.executescript(_SCHEMA)
                self._conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
                # the version of chassisopt that created the store, kept when a later version writes to it
                self._conn.execute("INSERT OR IGNORE INTO meta VALUES ('chassisopt_version', ?)",
                                   (json.dumps(__version__),))
        indexes = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'index'")}
        # a store written by an earlier version, opened read-only, has no status index
        self._by_status = ("evaluations INDEXED BY evaluations_status" if "evaluations_status" in indexes
                           else "evaluations")
        if not create and not tables:
            raise StoreDamagedError(f"{self.path}: holds no study tables (a run stopped before it wrote "
                                    "anything, or another program's file); run the study to create it")
        schema = self._get_meta("schema", None)
        if str(schema) != SCHEMA_VERSION:
            written = self._get_meta("chassisopt_version", "an earlier version")
            raise StoreError(f"{self.path}: store schema {schema!r} (written by chassisopt {written}), chassisopt "
                             f"{__version__} reads {SCHEMA_VERSION!r}; use the chassisopt version that wrote it, "
                             "or run with --restart")

    @property
    def conn(self) -> sqlite3.Connection:
        if self._conn is None:
            raise StoreError(f"{self.path}: the store is closed")
        return self._conn

    def _close(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    # -- durability --------------------------------------------------------------
    @_translated
    def _checkpoint(self) -> None:
        # PASSIVE never waits for readers: a dashboard polling the store cannot stall the run;
        # frames it could not copy (a reader was using them) are copied by the next checkpoint
        self.conn.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchone()
        if self._wal and not Path(f"{self.path}-wal").exists():
            # the -wal file was deleted under us: our connection still writes to the unlinked file,
            # where no reader finds it; everything is checkpointed, so reconnecting loses nothing
            self._close()
            self._connect()

    @_translated
    def _backup(self, dest: Path) -> None:
        tmp = dest.with_name(dest.name + ".part")
        tmp.unlink(missing_ok=True)
        target = sqlite3.connect(tmp)
        try:
            self.conn.backup(target)  # SQLite's online backup: a consistent snapshot while writers go on
            target.execute("PRAGMA journal_mode=DELETE")  # the copy is one self-contained file
        finally:
            target.close()
        os.replace(tmp, dest)

    def _write(self, sql: str, rows: list[tuple]) -> None:
        with self.conn:
            self.conn.executemany(sql, rows)
        self._checkpoint()

    # -- meta --------------------------------------------------------------------
    @_translated
    def _get_meta(self, key: str, default: object) -> object:
        row = self.conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return json.loads(row[0]) if row else default

    @_translated
    def _set_meta(self, items: dict[str, object]) -> None:
        self._write("INSERT OR REPLACE INTO meta VALUES (?, ?)", [(k, json.dumps(v)) for k, v in items.items()])

    # -- designs -----------------------------------------------------------------
    @_translated
    def _put_designs(self, role: str, X: np.ndarray, keys: list[str]) -> None:
        with self.conn:
            self.conn.execute("DELETE FROM designs WHERE role = ?", (role,))
            self.conn.executemany("INSERT INTO designs VALUES (?, ?, ?, ?)",
                                  [(role, i, k, _dumps(x)) for i, (k, x) in enumerate(zip(keys, X))])
        self._checkpoint()

    def _design_filter(self, role: str | None) -> tuple[str, tuple]:
        return ("", ()) if role is None else (" WHERE role = ?", (role,))

    @_translated
    def _designs(self, role: str | None) -> Designs:
        where, args = self._design_filter(role)
        rows = self.conn.execute(f"SELECT role, key, x FROM designs{where} ORDER BY {_ROLE_RANK}", args).fetchall()
        X = _parse_rows([r[2] for r in rows]) if rows else np.empty((0, 0))
        return Designs([r[0] for r in rows], [r[1] for r in rows], X)

    # -- evaluations -------------------------------------------------------------
    @_translated
    def _put_evaluations(self, condition: str, keys: list[str], Y: np.ndarray, status: list[str],
                         message: list[str], seconds_per_row: float) -> None:
        self._write("INSERT OR IGNORE INTO evaluations VALUES (?, ?, ?, ?, ?, ?)",
                    [(k, condition, s, m, _dumps(y), seconds_per_row)
                     for k, y, s, m in zip(keys, Y, status, message)])

    @_translated
    def _done(self) -> set[tuple[str, str]]:
        return set(self.conn.execute("SELECT design, condition FROM evaluations"))

    @_translated
    def _evaluations(self, condition: str | None) -> list[EvaluationRow]:
        sql = "SELECT design, condition, status, message, y FROM evaluations"
        args: tuple = ()
        if condition is not None:
            sql += " WHERE condition = ?"
            args = (condition,)
        return [EvaluationRow(d, c, s, m, _loads(y)) for d, c, s, m, y in self.conn.execute(sql + " ORDER BY rowid",
                                                                                               args)]

    @_translated
    def _status_counts(self) -> dict[str, int]:
        return dict(self.conn.execute("SELECT status, COUNT(*) FROM evaluations GROUP BY status"))

    def _failed(self) -> list[FailureRow]:
        """Evaluations not ok, in stored order.

        Two range lookups on the status index (below and above ``'ok'``) merged by rowid: the
        planner scans the whole table for ``status != 'ok' ORDER BY rowid`` instead.
        """
        rows: list[tuple] = []
        for op in ("<", ">"):
            rows += self.conn.execute(f"SELECT rowid, design, condition, status, message FROM {self._by_status} "
                                      f"WHERE status {op} 'ok'").fetchall()
        rows.sort(key=lambda r: r[0])
        return [FailureRow(*r[1:]) for r in rows]

    @_translated
    def _failures(self) -> list[FailureRow]:
        return self._failed()

    @_translated
    def _forget(self, pairs: list[tuple[str, str]]) -> None:
        self._write("DELETE FROM evaluations WHERE design = ? AND condition = ?", pairs)

    @_translated
    def _last_failure(self) -> FailureRow | None:
        # without INDEXED BY, max(rowid) walks the table back from its end until a row matches
        row = self.conn.execute(
            "SELECT design, condition, status, message FROM evaluations WHERE rowid = (SELECT max(r) FROM ("
            f"SELECT max(rowid) AS r FROM {self._by_status} WHERE status < 'ok' UNION ALL "
            f"SELECT max(rowid) FROM {self._by_status} WHERE status > 'ok'))").fetchone()
        return None if row is None else FailureRow(*row)

    @_translated
    def _table(self, layout: list[tuple[str, int]], role: str | None) -> Table:
        roles, keys, X = self._designs(role)
        n = len(keys)
        Y = np.full((n, sum(k for _, k in layout)), np.nan)
        n_stored = np.zeros(n, dtype=int)
        where, args = self._design_filter(role)
        # one indexed lookup per (design, condition) through the primary key, rows in design order
        sql = (f"SELECT e.status, e.y FROM designs LEFT JOIN evaluations AS e "
               f"ON e.design = designs.key AND e.condition = ?{where} ORDER BY {_ROLE_RANK}")
        start = 0
        for name, k in layout:
            rows = self.conn.execute(sql, (name, *args)).fetchall()
            stored = np.array([r[0] is not None for r in rows], dtype=bool)
            ok = np.flatnonzero([r[0] == "ok" for r in rows])
            n_stored += stored
            if len(ok) and k:
                Y[ok, start:start + k] = _parse_rows([rows[i][1] for i in ok], k)
            start += k
        status = ["ok" if c == len(layout) else "pending" for c in n_stored]
        message = [""] * n
        if n:
            positions: dict[str, list[int]] = {}
            for i, key in enumerate(keys):
                positions.setdefault(key, []).append(i)
            names = {name for name, _ in layout}
            first: set[int] = set()
            # failures are read through the status index and filtered here: a filter on designs and
            # conditions in SQL makes the planner scan every evaluation instead
            for d, c, s, m in self._failed():
                if c not in names:
                    continue
                for i in positions.get(d, ()):
                    if i not in first:
                        first.add(i)
                        status[i], message[i] = s, (f"{c}: {m}" if c else m)
        return Table(roles, keys, X, Y, status, message)

    # -- stages ------------------------------------------------------------------
    @_translated
    def _set_stage(self, name: str, status: str, info: dict) -> None:
        self._write("INSERT OR REPLACE INTO stages VALUES (?, ?, ?, ?)", [(name, status, json.dumps(info), time.time())])

    @_translated
    def _stage(self, name: str) -> tuple[str, dict, float] | None:
        row = self.conn.execute("SELECT status, info, updated FROM stages WHERE name = ?", (name,)).fetchone()
        return (row[0], json.loads(row[1]), float(row[2])) if row else None

    @_translated
    def _stages(self) -> dict[str, str]:
        return dict(self.conn.execute("SELECT name, status FROM stages ORDER BY updated"))
