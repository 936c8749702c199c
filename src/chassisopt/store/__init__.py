"""The study database: the store contract, the embedded SQLite default and the one-writer lock.

``Store`` is the SQLite store (:class:`~chassisopt.store.sqlite.SQLiteStore`);
:class:`~chassisopt.store.base.BaseStore` is the contract another backend
implements, checked by :func:`chassisopt.store.testing.check_store`.
"""

from .base import (
    ROLE_ORDER,
    BaseStore,
    Designs,
    EvaluationRow,
    FailureRow,
    StageRecord,
    StoreBusyError,
    StoreDamagedError,
    StoreOpenError,
    Table,
    design_key,
)
from .lock import LockHolder, StudyLock, lock_holder
from .sqlite import (
    SCHEMA_VERSION,
    SQLiteStore,
    check_database_file,
    move_aside,
    translate_sqlite_error,
)

Store = SQLiteStore

__all__ = [
    "move_aside",
    "BaseStore",
    "Designs",
    "EvaluationRow",
    "FailureRow",
    "LockHolder",
    "ROLE_ORDER",
    "SCHEMA_VERSION",
    "SQLiteStore",
    "StageRecord",
    "Store",
    "StoreBusyError",
    "StoreDamagedError",
    "StoreOpenError",
    "StudyLock",
    "Table",
    "check_database_file",
    "design_key",
    "lock_holder",
    "translate_sqlite_error",
]
