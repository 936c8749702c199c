"""One writer per study: an OS file lock on ``study.lock`` held for the life of a writing run.

The lock is ``flock(LOCK_EX)`` on ``<study>/study.lock``, a file that records
the holder (PID, host, start time) as JSON. The operating system releases the
lock when the holding process ends, however it ends (``kill -9`` included), so
a lock left behind is recognised by the record alone: the file names a holder
but nobody holds the lock. :meth:`StudyLock.acquire` then takes it over and
keeps the old record in :attr:`StudyLock.previous`.

Readers (``status``, ``export``, the dashboard) never take the lock;
:func:`lock_holder` says whether a run holds it, without disturbing one.

Within one process the lock is re-entrant (a run that opens several stages
takes it once); processes forked by the holder (local workers) close their
copy of the descriptor, so a worker that outlives its coordinator does not keep
the study locked. ``flock`` is local to one machine (and to NFS clients that
forward it); two hosts writing one study on a file system without it are not
kept apart.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .base import StoreBusyError, StoreOpenError

__all__ = ["LockHolder", "StudyLock", "lock_holder", "LOCK_NAME"]

#: The lock file's name in a study folder.
LOCK_NAME = "study.lock"

# locks held by this process, by real path: [file descriptor, holder, depth]
_HELD: dict[str, list] = {}
_GUARD = threading.Lock()


def _forget_in_child() -> None:
    # a forked child shares the open file description: closing its descriptor keeps the parent's
    # lock (flock is released by LOCK_UN or by the last close), unlocking would release it for all
    for entry in _HELD.values():
        try:
            os.close(entry[0])
        except OSError:
            pass
    _HELD.clear()


os.register_at_fork(after_in_child=_forget_in_child)


@dataclass(frozen=True)
class LockHolder:
    """Who holds (or held) a study's lock.

    Attributes
    ----------
    pid : int
        Process id (0 when the record could not be read).
    host : str
        Host name of the process.
    started : float
        When it took the lock (seconds since the epoch).
    """

    pid: int
    host: str
    started: float

    def describe(self) -> str:
        """``pid 123 on host, since 2026-12-20 15:02:58 UTC``."""
        if not self.pid:
            return "a process whose record is not readable yet"
        when = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(self.started))
        return f"pid {self.pid} on {self.host}, since {when}"

    @classmethod
    def _parse(cls, text: str) -> LockHolder | None:
        if not text.strip():
            return None
        try:
            data = json.loads(text)
            return cls(int(data["pid"]), str(data["host"]), float(data["started"]))
        except (ValueError, KeyError, TypeError):
            return cls(0, "", 0.0)


def _read(fd: int) -> LockHolder | None:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 4096):
        chunks.append(chunk)
    return LockHolder._parse(b"".join(chunks).decode("utf-8", "replace"))


class StudyLock:
    """The exclusive lock of a study folder's writer.

    Parameters
    ----------
    path : str or Path
        The lock file (``<study>/study.lock``), or the study folder.
    wait : float
        Seconds to retry before refusing (covers a reader's brief probe by
        :func:`lock_holder`; a run that really holds the lock is refused after it).

    Attributes
    ----------
    holder : LockHolder or None
        This process's record while the lock is held.
    previous : LockHolder or None
        The record of a holder that ended without releasing the lock (killed),
        found and taken over by :meth:`acquire`; None otherwise.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()                # a study folder
    >>> with StudyLock(folder) as lock:
    ...     if lock.previous:
    ...         print(f"took over the lock of {lock.previous.describe()} (that run was interrupted)")
    ...     print(lock.path.name, lock.holder is not None)   # study.run() goes here
    study.lock True
    """

    def __init__(self, path: str | Path, *, wait: float = 0.5) -> None:
        path = Path(path)
        self.path = path / LOCK_NAME if path.is_dir() else path
        self.wait = float(wait)
        self.holder: LockHolder | None = None
        self.previous: LockHolder | None = None
        self._key: str | None = None

    @property
    def held(self) -> bool:
        """True while this object holds the lock."""
        return self._key is not None

    def acquire(self) -> StudyLock:
        """Take the lock, or raise :class:`StoreBusyError` naming the run that holds it.

        Raises
        ------
        StoreBusyError
            Another process holds the lock.
        StoreOpenError
            The lock file cannot be created (folder missing or not writable).
        """
        if self.held:
            return self
        key = os.path.realpath(self.path)
        with _GUARD:
            if key in _HELD:  # re-entrant within one process
                _HELD[key][2] += 1
                self.holder, self._key = _HELD[key][1], key
                return self
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as exc:
                raise StoreOpenError(f"{self.path}: cannot create the study's lock file ({exc.strerror})") from None
            deadline = time.monotonic() + self.wait
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if time.monotonic() >= deadline:
                        other = _read(fd)
                        os.close(fd)
                        who = other.describe() if other else "another process"
                        raise StoreBusyError(
                            f"{self.path}: another run is writing this study ({who}); wait for it to finish or "
                            "stop it (a lock left by a killed run is taken over automatically)") from None
                    time.sleep(0.02)
            self.previous = _read(fd)  # a record nobody holds: its run ended without releasing
            self.holder = LockHolder(os.getpid(), socket.gethostname(), time.time())
            record = json.dumps({"pid": self.holder.pid, "host": self.holder.host,
                                 "started": self.holder.started}).encode()
            os.ftruncate(fd, 0)
            os.pwrite(fd, record, 0)
            os.fsync(fd)
            _HELD[key] = [fd, self.holder, 1]
            self._key = key
        return self

    def release(self) -> None:
        """Release the lock (idempotent); the file stays, emptied, so that no other run races on its inode."""
        if self._key is None:
            return
        with _GUARD:
            key, self._key = self._key, None
            entry = _HELD.get(key)
            if entry is None:
                return
            entry[2] -= 1
            if entry[2] > 0:
                return
            del _HELD[key]
            fd = entry[0]
            try:
                os.ftruncate(fd, 0)
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)

    def __enter__(self) -> StudyLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock_holder(path: str | Path) -> LockHolder | None:
    """The run that holds a study's lock now, or None (no run, or one that ended without releasing it).

    Parameters
    ----------
    path : str or Path
        The lock file or the study folder.

    Notes
    -----
    Takes a shared lock for an instant to test it; a writer that tries at that
    instant retries (:class:`StudyLock`'s ``wait``). Needs read access only.
    """
    path = Path(path)
    path = path / LOCK_NAME if path.is_dir() else path
    key = os.path.realpath(path)
    with _GUARD:
        if key in _HELD:
            return _HELD[key][1]
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise StoreOpenError(f"{path}: cannot read the study's lock file ({exc.strerror})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read(fd) or LockHolder(0, "", 0.0)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)
