"""Process trees of external solvers: found and ended whatever group or session they start.

A solver's children may leave its process group (``setpgid``), its session
(``setsid``) and, by a double fork, its parentage; signalling a group misses
them. Here a tree is found three ways, on Linux through ``/proc``:

- **parent links**: every process that descends from the root (``/proc/<pid>/stat``);
- **a marker in the environment**: the solver is started with
  ``CHASSISOPT_SOLVER_RUN=<token>`` (one random token per run), which every
  descendant inherits unless it clears its environment;
- **watching**: the members seen while the run was watched
  (:meth:`ProcessTree.watch`), kept by (pid, start time) so that a reused pid is
  never taken for one of them.

The process that starts solvers makes itself a *child subreaper*
(``prctl(PR_SET_CHILD_SUBREAPER)``), so that an orphaned descendant is re-parented
to it rather than to init and stays reachable by parent links from it.

:meth:`ProcessTree.end` stops every member (``SIGSTOP``) until a pass finds no new
one (a stopped process cannot fork), then kills them all (``SIGKILL``) and reaps
those that became this process's children. Without ``/proc`` (macOS) only the
root's process group is killed.
"""

from __future__ import annotations

import os
import secrets
import signal
import sys
import time
from dataclasses import dataclass, field

__all__ = ["MARKER", "ProcessTree", "become_subreaper", "end_descendants", "new_marker"]

#: environment variable whose value marks every process of one solver run
MARKER = "CHASSISOPT_SOLVER_RUN"
_PROC = "/proc"
_PR_SET_CHILD_SUBREAPER = 36
_subreaper: bool | None = None


def become_subreaper() -> bool:
    """Make this process the child subreaper of its descendants (Linux); True if it is one."""
    global _subreaper
    if _subreaper is None:
        _subreaper = False
        if sys.platform.startswith("linux"):
            try:
                import ctypes

                libc = ctypes.CDLL(None, use_errno=True)
                _subreaper = libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
            except (OSError, AttributeError):
                pass
    return _subreaper


def new_marker() -> str:
    """A fresh token for :data:`MARKER`."""
    return secrets.token_hex(12)


@dataclass(frozen=True)
class _Proc:
    ppid: int
    pgrp: int
    session: int
    start: int  # clock ticks after boot
    zombie: bool


def _snapshot() -> dict[int, _Proc]:
    """Every process visible under /proc."""
    out: dict[int, _Proc] = {}
    try:
        names = os.listdir(_PROC)
    except OSError:
        return out
    for name in names:
        if not name.isdigit():
            continue
        info = _read_stat(int(name))
        if info is not None:
            out[int(name)] = info
    return out


def _read_stat(pid: int) -> _Proc | None:
    """What ``/proc/<pid>/stat`` says of *pid*; None if it ended or cannot be read."""
    try:
        with open(f"{_PROC}/{pid}/stat", "rb") as fh:
            text = fh.read()
        # the command name (field 2) may hold spaces and parentheses: split after its last ')'
        fields = text[text.rfind(b")") + 2:].split()
        return _Proc(ppid=int(fields[1]), pgrp=int(fields[2]), session=int(fields[3]), start=int(fields[19]),
                     zombie=fields[0] in (b"Z", b"X"))
    except (OSError, IndexError, ValueError):
        return None


def _descend(snap: dict[int, _Proc], heads: list[int], *, exclude: int) -> set[int]:
    """*heads* and every process below them by parent links (*exclude* and what is below it left out)."""
    children: dict[int, list[int]] = {}
    for pid, p in snap.items():
        children.setdefault(p.ppid, []).append(pid)
    found: set[int] = set()
    heads = list(heads)
    while heads:
        pid = heads.pop()
        if pid in found or pid == exclude or pid not in snap:
            continue
        found.add(pid)
        heads.extend(children.get(pid, ()))
    return found


def _has_marker(pid: int, needle: bytes) -> bool:
    try:
        with open(f"{_PROC}/{pid}/environ", "rb") as fh:
            env = b"\0" + fh.read()
    except OSError:  # another user's process, or ended
        return False
    return needle in env


@dataclass
class ProcessTree:
    """The processes of one solver run.

    Parameters
    ----------
    root : int
        The solver's pid (it leads a session of its own).
    marker : str, optional
        The value of :data:`MARKER` in the solver's environment.
    """

    root: int
    marker: str | None = None
    seen: set[tuple[int, int]] = field(default_factory=set)

    def __post_init__(self) -> None:
        self._needle = None if self.marker is None else b"\0" + f"{MARKER}={self.marker}".encode() + b"\0"
        # read now, while the root surely runs: only processes started after it can be members
        root = _read_stat(self.root)
        self._root_start: int | None = None if root is None else root.start

    def members(self, snap: dict[int, _Proc] | None = None) -> set[tuple[int, int]]:
        """(pid, start time) of every live member, the root included."""
        snap = _snapshot() if snap is None else snap
        me = os.getpid()
        root = snap.get(self.root)
        if root is not None and self._root_start is None:
            self._root_start = root.start
        earliest = self._root_start if self._root_start is not None else 0
        heads = [self.root] + [pid for pid, start in self.seen if pid in snap and snap[pid].start == start]
        found = _descend(snap, heads, exclude=me)
        for pid, p in snap.items():
            if pid in found or pid == me or p.start < earliest:
                continue
            # the solver leads its own session and group; a member that left both may still carry the marker
            if p.session == self.root or p.pgrp == self.root or (
                    self._needle is not None and _has_marker(pid, self._needle)):
                found.add(pid)
        return {(pid, snap[pid].start) for pid in found if not snap[pid].zombie}

    def watch(self) -> None:
        """Remember the members now alive (call it while the run goes on)."""
        if os.path.isdir(_PROC):
            self.seen |= self.members()

    def end(self) -> int:
        """Kill every member; return how many were killed.

        The root is killed but not reaped (its :class:`subprocess.Popen` reaps it).
        """
        if not os.path.isdir(_PROC):
            try:
                os.killpg(self.root, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            return 0
        return _stop_then_kill(self.members, keep_unreaped={self.root})


def _stop_then_kill(find, *, keep_unreaped: set[int]) -> int:
    stopped: set[tuple[int, int]] = set()
    for _ in range(100):  # a pass that stops nothing new ends the hunt
        new = find() - stopped
        if not new:
            break
        for pid, start in new:
            try:
                os.kill(pid, signal.SIGSTOP)
            except (ProcessLookupError, PermissionError):
                pass
        stopped |= new
    for pid, _ in stopped:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    _reap({pid for pid, _ in stopped} - keep_unreaped)
    return len(stopped)


def _reap(pids: set[int], limit: float = 5.0) -> None:
    """Collect the exit status of those of *pids* that are (or become) this process's children."""
    me = os.getpid()
    deadline = time.monotonic() + limit
    while pids and time.monotonic() < deadline:
        snap = _snapshot()
        pids = {pid for pid in pids if pid in snap}  # gone: reaped by another parent
        mine = {pid for pid in pids if snap[pid].ppid == me}
        for pid in mine:
            try:
                done, _ = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                done = pid
            if done:
                pids.discard(pid)
        if pids:
            time.sleep(0.01)


def end_descendants(pid: int) -> int:
    """Stop *pid*, then kill it and every process that descends from it; return how many.

    *pid* itself is not reaped (its owner does that). For a worker process whose
    solvers left their session: as a subreaper it holds their orphans.
    """
    if not os.path.isdir(_PROC):
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        return 0

    def descendants() -> set[tuple[int, int]]:
        snap = _snapshot()
        return {(p, snap[p].start) for p in _descend(snap, [pid], exclude=os.getpid()) if not snap[p].zombie}

    return _stop_then_kill(descendants, keep_unreaped={pid})
