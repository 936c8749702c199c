"""The study database: one SQLite file per study folder.

Contract
--------
* WAL journal, so readers (``status``, ``export``, reports) never block the
  running study and are never blocked by it; readers open the file read-only.
* Only the coordinator writes; every finished batch is one transaction, so a
  ``kill -9`` loses at most the batches in flight, never a stored result.
* An evaluation's key is ``(design key, condition)``; the design key is a
  digest of the model's fingerprint and the design's exact float64 values, so a
  resumed run recognises what is finished and computes only what is missing.
* Values are stored as JSON text (exact for float64; NaN as ``null``).

Tables: ``meta`` (key/value), ``designs`` (role, position, key, x),
``evaluations`` (design, condition, status, message, y, seconds),
``stages`` (name, status, info, updated).
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from .errors import StoreError

__all__ = ["Store", "design_key", "SCHEMA_VERSION"]

SCHEMA_VERSION = "1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS designs (
    role TEXT NOT NULL, position INTEGER NOT NULL, key TEXT NOT NULL, x TEXT NOT NULL,
    PRIMARY KEY (role, position));
CREATE INDEX IF NOT EXISTS designs_key ON designs (key);
CREATE TABLE IF NOT EXISTS evaluations (
    design TEXT NOT NULL, condition TEXT NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL,
    y TEXT NOT NULL, seconds REAL NOT NULL, PRIMARY KEY (design, condition));
CREATE TABLE IF NOT EXISTS stages (
    name TEXT PRIMARY KEY, status TEXT NOT NULL, info TEXT NOT NULL, updated REAL NOT NULL);
"""


def design_key(fingerprint: str, x: np.ndarray) -> str:
    """Deterministic key of one design for one model fingerprint."""
    data = np.ascontiguousarray(np.asarray(x, dtype="<f8")).tobytes()
    return hashlib.sha256(fingerprint.encode() + b"\0" + data).hexdigest()[:24]


def _dumps(values: Iterable[float]) -> str:
    return json.dumps([None if not np.isfinite(v) else float(v) for v in values])


def _loads(text: str) -> list[float]:
    return [np.nan if v is None else v for v in json.loads(text)]


class Store:
    """A study database.

    Parameters
    ----------
    path : str or Path
        The ``study.db`` file.
    readonly : bool
        Open for reading only (never creates the file, never blocks a writer).
    """

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        if readonly:
            if not self.path.exists():
                raise StoreError(f"{self.path}: no study database here yet (run the study first)")
            self._conn = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=30)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._conn = sqlite3.connect(self.path, timeout=30)
            self._conn.execute("PRAGMA journal_mode=WAL")
            self._conn.execute("PRAGMA synchronous=NORMAL")
            with self._conn:
                self._conn.executescript(_SCHEMA)
                self._conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- meta ------------------------------------------------------------------------
    def get_meta(self, key: str, default: object = None) -> object:
        row = self._conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return json.loads(row[0]) if row else default

    def set_meta(self, **items: object) -> None:
        with self._conn:
            self._conn.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                                   [(k, json.dumps(v)) for k, v in items.items()])

    # -- designs ---------------------------------------------------------------------
    def put_designs(self, role: str, X: np.ndarray, keys: Sequence[str]) -> None:
        """Record the designs of one role (``reference``, ``train``, ``validation``, ``verify``), replacing
        the role's previous designs whole (their evaluations stay, keyed by design)."""
        with self._conn:
            self._conn.execute("DELETE FROM designs WHERE role = ?", (role,))
            self._conn.executemany(
                "INSERT INTO designs VALUES (?, ?, ?, ?)",
                [(role, i, k, _dumps(x)) for i, (k, x) in enumerate(zip(keys, X))])

    def designs(self, role: str | None = None) -> tuple[list[str], list[str], np.ndarray]:
        """``(roles, keys, X)`` in role then position order."""
        sql = "SELECT role, key, x FROM designs"
        args: tuple = ()
        if role is not None:
            sql += " WHERE role = ?"
            args = (role,)
        sql += " ORDER BY CASE role WHEN 'reference' THEN 0 WHEN 'train' THEN 1 WHEN 'validation' THEN 2 ELSE 3 END, position"
        rows = self._conn.execute(sql, args).fetchall()
        X = np.array([_loads(r[2]) for r in rows]) if rows else np.empty((0, 0))
        return [r[0] for r in rows], [r[1] for r in rows], X

    # -- evaluations -----------------------------------------------------------------
    def put_evaluations(self, condition: str, keys: Sequence[str], Y: np.ndarray, status: Sequence[str],
                        message: Sequence[str], seconds: float) -> None:
        """Record one finished batch, in one transaction."""
        per_row = seconds / max(len(keys), 1)
        with self._conn:
            self._conn.executemany(
                "INSERT OR IGNORE INTO evaluations VALUES (?, ?, ?, ?, ?, ?)",
                [(k, condition, str(s), str(m), _dumps(y), per_row)
                 for k, y, s, m in zip(keys, Y, status, message)])

    def done(self) -> set[tuple[str, str]]:
        """Every finished (design key, condition) pair, ok or failed."""
        return set(self._conn.execute("SELECT design, condition FROM evaluations"))

    def evaluations(self, condition: str | None = None) -> list[tuple[str, str, str, str, list[float]]]:
        """Rows ``(design, condition, status, message, y)``."""
        sql = "SELECT design, condition, status, message, y FROM evaluations"
        args: tuple = ()
        if condition is not None:
            sql += " WHERE condition = ?"
            args = (condition,)
        return [(d, c, s, m, _loads(y)) for d, c, s, m, y in self._conn.execute(sql + " ORDER BY rowid", args)]

    def status_counts(self) -> dict[str, int]:
        return dict(self._conn.execute("SELECT status, COUNT(*) FROM evaluations GROUP BY status"))

    def last_failure(self) -> tuple[str, str, str, str] | None:
        """``(design, condition, status, message)`` of the most recent failed evaluation."""
        return self._conn.execute(
            "SELECT design, condition, status, message FROM evaluations WHERE status != 'ok' "
            "ORDER BY rowid DESC LIMIT 1").fetchone()

    def failures(self) -> list[tuple[str, str, str, str]]:
        return self._conn.execute(
            "SELECT design, condition, status, message FROM evaluations WHERE status != 'ok' "
            "ORDER BY rowid").fetchall()

    def table(self, conditions: Sequence[tuple[str, int]], role: str | None = None
              ) -> tuple[list[str], list[str], np.ndarray, np.ndarray, list[str], list[str]]:
        """Designs joined with their evaluations.

        Parameters
        ----------
        conditions : sequence of (name, n_indexes)
            Column blocks of ``Y``, in order.

        Returns
        -------
        roles, keys, X, Y, status, message
            ``Y`` of shape (n_designs, sum of n_indexes), NaN where not ok or
            not computed; ``status`` per design is ``ok`` only when every
            condition is ok, ``pending`` when one is missing, else the first
            failure's status, with its message.
        """
        roles, keys, X = self.designs(role)
        offsets: dict[str, tuple[int, int]] = {}
        col = 0
        for name, k in conditions:
            offsets[name] = (col, k)
            col += k
        Y = np.full((len(keys), col), np.nan)
        status = ["ok"] * len(keys)
        message = [""] * len(keys)
        seen: dict[str, set[str]] = {k: set() for k in keys}
        positions: dict[str, list[int]] = {}
        for i, k in enumerate(keys):
            positions.setdefault(k, []).append(i)
        for d, c, s, m, y in self.evaluations():
            if d not in positions or c not in offsets:
                continue
            start, k = offsets[c]
            for i in positions[d]:
                seen[d].add(c)
                if s == "ok":
                    Y[i, start:start + k] = y
                elif status[i] == "ok":
                    status[i], message[i] = s, (f"{c}: {m}" if c else m)
        for i, key in enumerate(keys):
            if status[i] == "ok" and len(seen[key]) < len(offsets):
                status[i] = "pending"
        return roles, keys, X, Y, status, message

    # -- stages ----------------------------------------------------------------------
    def set_stage(self, name: str, status: str, **info: object) -> None:
        with self._conn:
            self._conn.execute("INSERT OR REPLACE INTO stages VALUES (?, ?, ?, ?)",
                               (name, status, json.dumps(info), time.time()))

    def stage(self, name: str) -> tuple[str, dict] | None:
        row = self._conn.execute("SELECT status, info FROM stages WHERE name = ?", (name,)).fetchone()
        return (row[0], json.loads(row[1])) if row else None

    def stage_updated(self, name: str) -> float | None:
        """When a stage's record was last written (seconds since the epoch), or None."""
        row = self._conn.execute("SELECT updated FROM stages WHERE name = ?", (name,)).fetchone()
        return row[0] if row else None

    def stages(self) -> dict[str, str]:
        return dict(self._conn.execute("SELECT name, status FROM stages ORDER BY updated"))
