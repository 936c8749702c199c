"""Progress of the long stages, with an estimate of the time left, and the wall time of each stage.

A stage says what it does through :func:`task`; whoever runs it decides where that goes
by installing a :class:`Reporter` (the command line installs one for the whole run)::

    with Reporter(sys.stderr):           # rich bars on a terminal, plain lines otherwise
        study.run()

    # inside a stage
    with task("robust", total=n, unit="designs") as t:
        for chunk in chunks:
            ...
            t.advance(len(chunk))

Without a reporter, :func:`task` costs nothing and prints nothing (a notebook or a test
calling a stage alone stays quiet). The reporter is held in a context variable, so that
the stages need no extra argument, and threads or tasks of their own see none.

The estimate of the time left is the rate since the task started (work done in this
call only: a resumed simulation's stored runs do not count) applied to the work left.
"""

from __future__ import annotations

import contextvars
import sys
import time
from collections.abc import Iterable, Iterator, Mapping
from typing import IO, Any

__all__ = ["Reporter", "Task", "task", "track", "current", "format_seconds", "time_left", "stage_time_table"]

_CURRENT: contextvars.ContextVar["Reporter | None"] = contextvars.ContextVar("chassisopt_progress", default=None)


def format_seconds(seconds: float) -> str:
    """``4.2 s``, ``3 min 12 s``, ``1 h 05 min``: a duration as a person reads it."""
    if not seconds == seconds or seconds < 0:  # NaN or negative: unknown
        return "?"
    if seconds < 60:
        return f"{seconds:.1f} s" if seconds < 10 else f"{seconds:.0f} s"
    minutes, sec = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {sec:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


def time_left(elapsed: float, done: float, total: float) -> float:
    """Seconds left at the rate so far (``done`` of ``total`` units in ``elapsed`` s); NaN before any unit."""
    if done <= 0 or total <= 0:
        return float("nan")
    return max(elapsed / done * (total - done), 0.0)


class Task:
    """One stage's (or one step's) progress: ``total`` units of work, ``done`` so far.

    Made by :func:`task`; :meth:`advance` or :meth:`update` move it, leaving the ``with``
    block finishes it.
    """

    def __init__(self, reporter: "Reporter | None", name: str, total: int, unit: str, start: int = 0) -> None:
        self.reporter = reporter
        self.name = name
        self.total = int(total)
        self.unit = unit
        self.done = int(start)
        self.start_done = int(start)
        self.started = time.perf_counter()
        self.fields: dict[str, Any] = {}
        #: what the task is doing now (shown before the fields), e.g. the surrogate kind being fitted
        self.doing = ""
        self._handle: Any = None
        self._first: tuple[float, int] | None = None  # time and count of the first update that did work

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    @property
    def left(self) -> float:
        """Seconds left at the rate of this call's work.

        From the second update on, the rate is that since the first one: the first unit
        of a task often carries its set-up (worker processes starting, an optimiser's first
        population), which would make the first estimates many times too long.
        """
        if self._first is not None and self.done > self._first[1]:
            at, done = self._first
            return time_left(time.perf_counter() - at, self.done - done, self.total - done)
        return time_left(self.elapsed, self.done - self.start_done, self.total - self.start_done)

    def advance(self, n: int = 1, **fields: Any) -> None:
        """``n`` more units done; *fields* (e.g. ``failed=3``) are shown beside the count."""
        self.update(self.done + n, **fields)

    def update(self, done: int, *, total: int | None = None, **fields: Any) -> None:
        """``done`` units done so far (optionally a new *total*)."""
        self.done = int(done)
        if self._first is None and self.done > self.start_done:
            self._first = (time.perf_counter(), self.done)
        if total is not None:
            self.total = int(total)
        self.fields.update(fields)
        if self.reporter is not None:
            self.reporter._update(self)

    def __enter__(self) -> "Task":
        if self.reporter is not None:
            self.reporter._start(self)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.reporter is not None:
            self.reporter._finish(self, failed=exc[0] is not None)


def current() -> "Reporter | None":
    """The reporter installed for this context, or None."""
    return _CURRENT.get()


def task(name: str, total: int, *, unit: str = "steps", start: int = 0) -> Task:
    """A :class:`Task` reporting to the current reporter (silent without one).

    Parameters
    ----------
    name : str
        The stage or step, as the line starts (``"simulate"``, ``"fit"``).
    total : int
        Units of work in all.
    unit : str, keyword-only
        What a unit is, plural (``"evaluations"``, ``"designs"``).
    start : int, keyword-only
        Units already done before this call (stored results): counted in ``done`` but
        not in the rate.
    """
    return Task(current(), name, total, unit, start)


def track(name: str, items: Iterable[Any], *, unit: str = "steps") -> Iterator[Any]:
    """Yield *items*, one :class:`Task` step each (what is being done now: ``str(item)``)."""
    items = list(items)
    with task(name, len(items), unit=unit) as t:
        for item in items:
            t.doing = str(item)
            t.update(t.done)
            yield item
            t.advance()


class Reporter:
    """Where the tasks' progress goes: rich bars on a terminal, plain lines otherwise.

    Parameters
    ----------
    stream : file, optional
        Default ``sys.stderr`` (the results go to stdout, progress beside them).
    rich : bool, optional
        Force rich bars (True) or plain lines (False); default: rich when *stream* is a
        terminal.
    interval : float
        Plain lines: at most one line per task every *interval* seconds (and one when it
        ends).

    A reporter is a context manager that installs itself for the code inside its ``with``
    block; it is also callable as the ``on_batch(record, finished, total)`` callback of
    :meth:`chassisopt.study.Study.run` (it then does nothing: the simulation reports
    through :func:`task` itself).
    """

    def __init__(self, stream: IO[str] | None = None, *, rich: bool | None = None, interval: float = 2.0) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.rich = bool(getattr(self.stream, "isatty", lambda: False)()) if rich is None else rich
        self.interval = float(interval)
        self._bar: Any = None
        self._token: contextvars.Token | None = None
        self._last: dict[int, float] = {}

    # -- installation ------------------------------------------------------------
    def __enter__(self) -> "Reporter":
        if self.rich:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, \
                TimeRemainingColumn

            self._bar = Progress(TextColumn("{task.description:<10s}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.fields[unit]} {task.fields[extra]}"), TimeElapsedColumn(),
                                 TextColumn("left"), TimeRemainingColumn(),
                                 console=Console(file=self.stream), transient=False)
            self._bar.__enter__()
        self._token = _CURRENT.set(self)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._token is not None:
            _CURRENT.reset(self._token)
            self._token = None
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
            self._bar = None

    def __call__(self, *_: object) -> None:
        """The ``on_batch`` callback: nothing to do (see the class docstring)."""

    # -- the tasks' events -------------------------------------------------------
    @staticmethod
    def _extra(t: Task) -> str:
        return ", ".join([*([t.doing] if t.doing else []), *(f"{v} {k}" for k, v in t.fields.items())])

    def _start(self, t: Task) -> None:
        if self._bar is not None:
            t._handle = self._bar.add_task(t.name, total=t.total, completed=t.done, unit=t.unit, extra="")
        self._last[id(t)] = time.perf_counter()

    def _update(self, t: Task) -> None:
        if self._bar is not None:
            if t._handle is not None:
                self._bar.update(t._handle, completed=t.done, total=t.total, extra=self._extra(t))
            return
        now = time.perf_counter()
        if now - self._last.get(id(t), 0.0) >= self.interval and t.done < t.total:
            self._last[id(t)] = now
            left = t.left
            self._line(t, f"about {format_seconds(left)} left" if left == left else "")

    def _finish(self, t: Task, *, failed: bool) -> None:
        self._last.pop(id(t), None)
        if self._bar is not None:
            if t._handle is not None:
                self._bar.update(t._handle, completed=t.done, extra=self._extra(t))
                self._bar.stop_task(t._handle)
            return
        # a task that finished at once said nothing before: one line is enough if it did work
        if t.total > 0 and (t.done > t.start_done or failed):
            self._line(t, "stopped" if failed else f"done in {format_seconds(t.elapsed)}")

    def _line(self, t: Task, tail: str) -> None:
        pct = 100.0 * t.done / t.total if t.total else 100.0
        extra = self._extra(t)
        parts = [f"{t.name}: {t.done:,}/{t.total:,} {t.unit} ({pct:.0f} %)", extra, tail]
        print(", ".join(p for p in parts if p), file=self.stream, flush=True)


def stage_time_table(times: Mapping[str, Mapping[str, Any]], order: tuple[str, ...]) -> list[tuple[str, str, str]]:
    """Rows ``(stage, wall time, when)`` of the stored stage times, in *order*.

    Parameters
    ----------
    times : mapping
        ``{stage: {"seconds": float, "at": float (epoch s), "run": str}}`` as the study
        stores them.
    order : tuple of str
        The stages in order; those with no stored time are left out.
    """
    rows = []
    for name in order:
        if name in times:
            entry = times[name]
            rows.append((name, format_seconds(float(entry.get("seconds", float("nan")))),
                         time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(entry.get("at", 0.0))))))
    return rows
