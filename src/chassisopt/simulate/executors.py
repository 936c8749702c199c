"""Executors: where batches of designs are simulated.

An executor opens a *session* for one model; the caller submits
:class:`Batch` objects and iterates over the finished ones with
:meth:`Session.as_completed`, submitting more (e.g. the halves of a batch that
failed as a whole) while it iterates. Workers only compute; the coordinator
(the caller) alone writes the store.

===================  ==================================================================
``SerialExecutor``   in this process; the time limit uses ``SIGALRM`` (main thread only)
``ProcessExecutor``  local worker processes, one per core by default; a batch past its
                     time limit, or an interrupted run, has its worker killed with every
                     process below it (a batch solver's tree too) and replaced
``DaskExecutor``     a Dask cluster: an embedded ``LocalCluster`` on 127.0.0.1 (dashboard
                     off) or an existing scheduler's address
===================  ==================================================================
"""

from __future__ import annotations

import collections
import contextlib
import multiprocessing as mp
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_connections

import numpy as np

from ..errors import ConfigError, SimulationError
from ._proctree import end_descendants
from .base import FAILED, TIMEOUT, Evaluation, Model

__all__ = [
    "Batch",
    "BatchFailure",
    "Executor",
    "SerialExecutor",
    "ProcessExecutor",
    "DaskExecutor",
    "evaluate_batch",
    "make_executor",
]


@dataclass
class Batch:
    """Designs to simulate in one running condition.

    Attributes
    ----------
    condition : str
    X : ndarray of shape (n_designs, n_vars)
    keys : list of str
        The store key of each row.
    id : int
        Set by the session.
    """

    condition: str
    X: np.ndarray
    keys: list[str]
    id: int = -1


@dataclass
class BatchFailure:
    """The whole batch failed (raised, timed out, worker died, bad shape)."""

    status: str
    message: str


@dataclass
class Result:
    batch: Batch
    outcome: Evaluation | BatchFailure
    seconds: float = 0.0


def _short_traceback(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


class _InterpreterExit(BaseException):
    """``os._exit`` called by a model while :func:`_exits_as_failures` guards it."""

    def __init__(self, code: int) -> None:
        super().__init__(code)
        self.code = code


@contextlib.contextmanager
def _exits_as_failures() -> Iterator[None]:
    """Within it, ``os._exit`` in this process raises :class:`_InterpreterExit` instead of ending it.

    For the executors that run a model in one thread of their own (serial, a worker
    process): a model that ends the interpreter is a failed row, not a run that
    vanishes. A child forked meanwhile still exits for real.
    """
    real, owner = os._exit, os.getpid()

    def guarded(code: int) -> None:
        if os.getpid() != owner:
            real(code)
        raise _InterpreterExit(code)

    os._exit = guarded  # type: ignore[assignment]
    try:
        yield
    finally:
        os._exit = real


def evaluate_batch(model: Model, X: np.ndarray, condition: str) -> Evaluation | BatchFailure:
    """Evaluate one batch, turning any exception into a :class:`BatchFailure`, ``sys.exit`` included."""
    try:
        return model.evaluate(X, condition=condition)
    except SystemExit as exc:
        return BatchFailure(FAILED, f"the model called sys.exit({exc.code!r}), which would end the run")
    except _InterpreterExit as exc:
        return BatchFailure(FAILED, f"the model called os._exit({exc.code!r}), which would end the run")
    except Exception as exc:  # a user's model may raise anything: it becomes data
        return BatchFailure(FAILED, _short_traceback(exc))


class Session(ABC):
    """One model on one executor; see the module docstring."""

    def __init__(self, model: Model, timeout: float | None) -> None:
        self.model = model
        self.timeout = timeout
        self._next_id = 0
        self._queue: collections.deque[Batch] = collections.deque()

    def submit(self, batch: Batch) -> None:
        batch.id = self._next_id
        self._next_id += 1
        self._queue.append(batch)

    @abstractmethod
    def as_completed(self) -> Iterator[Result]:
        """Yield results until nothing is queued or running; submissions made meanwhile are included."""

    def close(self) -> None:  # noqa: B027 - optional hook
        pass

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Executor(ABC):
    """Factory of sessions; holds only configuration."""

    name = "executor"

    @abstractmethod
    def session(self, model: Model, *, timeout: float | None = None) -> Session: ...

    @property
    def workers(self) -> int:
        return 1


# -- serial ----------------------------------------------------------------------------
class _Alarm(BaseException):
    """Raised by SIGALRM; a BaseException so that a model's ``except Exception`` cannot swallow it."""


class SerialExecutor(Executor):
    """Run batches one after the other in this process."""

    name = "serial"

    def session(self, model: Model, *, timeout: float | None = None) -> Session:
        return _SerialSession(model, timeout)


class _SerialSession(Session):
    def as_completed(self) -> Iterator[Result]:
        can_alarm = self.timeout is not None and threading.current_thread() is threading.main_thread() \
            and hasattr(signal, "setitimer")
        while self._queue:
            batch = self._queue.popleft()
            start = time.perf_counter()
            if can_alarm:
                def _raise(signum: int, frame: object) -> None:
                    raise _Alarm()
                previous = signal.signal(signal.SIGALRM, _raise)
                signal.setitimer(signal.ITIMER_REAL, float(self.timeout))
            try:
                with _exits_as_failures():
                    outcome: Evaluation | BatchFailure = evaluate_batch(self.model, batch.X, batch.condition)
            except _Alarm:
                outcome = BatchFailure(TIMEOUT, f"exceeded the time limit of {self.timeout:g} s")
            finally:
                if can_alarm:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                    signal.signal(signal.SIGALRM, previous)
            yield Result(batch, outcome, time.perf_counter() - start)


# -- local processes -------------------------------------------------------------------
def _die_with_parent(parent: int) -> None:
    """Ask the kernel to kill this process when its parent dies (Linux), so that a killed coordinator
    leaves no worker computing for nobody; elsewhere the worker stops at its next message."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(0)


def _worker_main(conn, model: Model, sys_path: list[str], parent: int | None = None
                 ) -> None:  # pragma: no cover - runs in a child
    if parent is not None:
        _die_with_parent(parent)
    # the parent decides about interrupts; a worker must not die on Ctrl-C mid-batch
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for p in reversed(sys_path):
        if p not in sys.path:
            sys.path.insert(0, p)
    # the time limit of a batch starts when the worker is ready, not while it imports
    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        batch_id, X, condition = msg
        start = time.perf_counter()
        with _exits_as_failures():
            outcome = evaluate_batch(model, X, condition)
        try:
            conn.send((batch_id, outcome, time.perf_counter() - start))
        except (BrokenPipeError, ConnectionResetError, EOFError):  # the coordinator is gone: stop quietly
            return


class ProcessExecutor(Executor):
    """Local worker processes.

    Parameters
    ----------
    workers : int, optional
        Number of processes; default one per core.
    start_method : str
        ``"spawn"`` (default: safe beside threads) or ``"forkserver"``.
    """

    name = "processes"

    def __init__(self, workers: int | None = None, *, start_method: str = "spawn") -> None:
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise ConfigError(f"run.workers: must be a positive integer, got {workers!r}")
        self._workers = workers
        self.start_method = start_method

    @property
    def workers(self) -> int:
        if self._workers:
            return self._workers
        if hasattr(os, "sched_getaffinity"):
            return len(os.sched_getaffinity(0))
        return os.cpu_count() or 1

    def session(self, model: Model, *, timeout: float | None = None) -> Session:
        return _ProcessSession(model, timeout, self.workers, self.start_method)


class _Worker:
    def __init__(self, ctx, model: Model) -> None:
        parent, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, model, list(sys.path), os.getpid()), daemon=True)
        try:
            self.proc.start()
        except (TypeError, AttributeError, pickle.PicklingError) as exc:
            raise SimulationError(f"{model.name}: the model cannot be sent to worker processes ({exc}); "
                                  "use executor = 'serial'") from None
        child.close()
        self.conn = parent
        self.batch: Batch | None = None
        self.ready = False
        self.deadline = float("inf")
        self.started = 0.0

    def kill(self) -> None:
        """Kill the worker and every process below it (a solver's tree, wherever its session went)."""
        try:
            if self.proc.pid is not None:
                end_descendants(self.proc.pid)
            self.proc.kill()
        finally:
            self.proc.join(5)
            self.conn.close()


class _ProcessSession(Session):
    def __init__(self, model: Model, timeout: float | None, workers: int, start_method: str) -> None:
        super().__init__(model, timeout)
        self._ctx = mp.get_context(start_method)
        self._n = workers
        self._pool: list[_Worker] = []

    def _dispatch(self, worker: _Worker, batch: Batch) -> None:
        worker.batch = batch
        worker.started = time.perf_counter()
        worker.deadline = worker.started + self.timeout if self.timeout else float("inf")
        worker.conn.send((batch.id, batch.X, batch.condition))

    def as_completed(self) -> Iterator[Result]:
        while self._queue or any(w.batch is not None for w in self._pool):
            # grow the pool lazily, up to the number of queued and running batches
            busy_count = sum(w.batch is not None for w in self._pool)
            while len(self._pool) < min(self._n, len(self._queue) + busy_count):
                self._pool.append(_Worker(self._ctx, self.model))
            for w in self._pool:
                if w.ready and w.batch is None and self._queue:
                    self._dispatch(w, self._queue.popleft())
            waiting = [w for w in self._pool if w.batch is not None or not w.ready]
            if not waiting:
                continue
            deadlines = [w.deadline for w in waiting if w.batch is not None]
            wait_for = max(0.0, min(deadlines) - time.perf_counter()) if deadlines else 3600.0
            ready = wait_connections([w.conn for w in waiting], timeout=min(wait_for, 3600.0))
            now = time.perf_counter()
            for w in waiting:
                batch = w.batch
                if w.conn in ready:
                    try:
                        msg = w.conn.recv()
                    except (EOFError, OSError):
                        w.proc.join(1)
                        self._replace(w)
                        if batch is None:
                            raise SimulationError(f"a worker process failed to start (exit code "
                                                  f"{w.proc.exitcode}); is the model importable?") from None
                        yield Result(batch, BatchFailure(FAILED, f"worker process died (exit code "
                                                                 f"{w.proc.exitcode})"), now - w.started)
                        continue
                    if msg == "ready":
                        w.ready = True
                        continue
                    _, outcome, seconds = msg
                    w.batch = None
                    assert batch is not None
                    yield Result(batch, outcome, seconds)
                elif batch is not None and now >= w.deadline:
                    self._replace(w)
                    yield Result(batch, BatchFailure(TIMEOUT, f"exceeded the time limit of {self.timeout:g} s"),
                                 now - w.started)

    def _replace(self, worker: _Worker) -> None:
        worker.kill()
        self._pool.remove(worker)

    def close(self) -> None:
        for w in self._pool:
            try:
                if w.batch is None:
                    w.conn.send(None)
                    w.proc.join(2)
            except (OSError, BrokenPipeError):
                pass
            if w.proc.is_alive():
                w.kill()
        self._pool.clear()


# -- dask ------------------------------------------------------------------------------
class DaskExecutor(Executor):
    """Batches on a Dask cluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing scheduler (``tcp://host:8786``). Without it an
        embedded ``LocalCluster`` is started on 127.0.0.1 with its dashboard off.
    workers : int, optional
        Workers of the embedded cluster (one thread each); default one per core.

    Notes
    -----
    Dask cannot stop a running task: a batch past its time limit is recorded as
    timed out and abandoned, but its thread runs on until the model returns.
    Use the process executor for models that may hang. A batch whose future the
    cluster cancels, or whose result it loses with a worker (a lost worker held the
    only copy of the scattered model), is submitted again, up to 3 times, and is a
    failed batch after that; from the first such loss on, the model is sent inside
    each batch's task instead of scattered. Each run of a batch has the whole time
    limit, and the result of a batch that finished, if it is lost with a worker and
    computed again, is waited for one more limit at most; then the batch has timed out.
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, *, workers: int | None = None,
                 dashboard: bool = False) -> None:
        self.scheduler = scheduler
        self._workers = workers
        self.dashboard = dashboard

    @property
    def workers(self) -> int:
        return self._workers or os.cpu_count() or 1

    def session(self, model: Model, *, timeout: float | None = None) -> Session:
        return _DaskSession(model, timeout, self)


_DASK_RESUBMITS = 3  # a batch whose future the cluster cancels runs again this many times before it is a failure


class _DaskSession(Session):
    def __init__(self, model: Model, timeout: float | None, executor: DaskExecutor) -> None:
        super().__init__(model, timeout)
        from dask.distributed import Client, LocalCluster

        self._cluster = None
        try:
            if executor.scheduler:
                self._client = Client(executor.scheduler, timeout="30s")
            else:
                self._cluster = LocalCluster(
                    n_workers=executor.workers, threads_per_worker=1, processes=True,
                    host="127.0.0.1", dashboard_address=":0" if executor.dashboard else None,
                    silence_logs=40,
                )
                self._client = Client(self._cluster)
        except (OSError, TimeoutError, ValueError) as exc:  # ValueError: an address dask cannot parse
            if self._cluster is not None:
                self._cluster.close()
            where = executor.scheduler or "a local cluster"
            raise SimulationError(f"dask: cannot connect to {where} ({exc})") from None
        self._n = sum(self._client.nthreads().values()) or 1
        self._model = self._client.scatter(model, broadcast=True)

    def as_completed(self) -> Iterator[Result]:
        from concurrent.futures import CancelledError

        from dask.distributed import wait

        running: dict = {}
        cancelled: dict[int, int] = {}  # times each batch's future was cancelled by the cluster
        while self._queue or running:
            while self._queue and len(running) < self._n:
                batch = self._queue.popleft()
                fut = self._client.submit(evaluate_batch, self._model, batch.X, batch.condition, pure=False)
                running[fut] = (batch, time.perf_counter())
            deadline = min(s for _, s in running.values()) + self.timeout if self.timeout else None
            wait_for = None if deadline is None else max(0.0, deadline - time.perf_counter())
            try:
                done, _ = wait(list(running), timeout=wait_for, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            except CancelledError:  # the scheduler cancelled a future (it lost the data the task needs)
                done = {fut for fut in running if fut.done()}
                if not done:
                    raise
            now = time.perf_counter()
            for fut in list(running):
                batch, started = running[fut]
                if fut in done:
                    del running[fut]
                    try:
                        # A result lost with a worker after its batch finished is computed again, and
                        # gathering it waits for that: one time limit at most, so a rerun that hangs
                        # cannot hold the session.
                        outcome = fut.result(timeout=self.timeout or None)
                    except TimeoutError:
                        fut.cancel()
                        outcome = BatchFailure(TIMEOUT, f"its result was lost with a worker and not computed "
                                                        f"again within the time limit of {self.timeout:g} s")
                    except CancelledError as exc:
                        # The cluster cancelled the batch, or lost its result with a worker: not the
                        # model's failure, so it runs again on the workers that are left.
                        tries = cancelled.get(batch.id, 0)
                        if tries < _DASK_RESUBMITS:
                            cancelled[batch.id] = tries + 1
                            # The scattered model may have been lost with its worker, and a copy
                            # scattered again can land on a dying worker too: from now on the
                            # model travels inside each task, which depends on no worker's data.
                            self._model = self.model
                            self._queue.appendleft(batch)
                            continue
                        outcome = BatchFailure(FAILED, _short_traceback(exc))
                    except Exception as exc:  # a lost worker or a serialisation error: data, not a crash
                        outcome = BatchFailure(FAILED, _short_traceback(exc))
                    yield Result(batch, outcome, now - started)
                elif self.timeout and now - started >= self.timeout:
                    del running[fut]
                    fut.cancel()
                    yield Result(batch, BatchFailure(TIMEOUT, f"exceeded the time limit of {self.timeout:g} s"),
                                 now - started)

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(kind: str, *, workers: int | None = None, scheduler: str | None = None) -> Executor:
    """Executor by name: ``"serial"``, ``"processes"`` or ``"dask"``."""
    if scheduler and kind != "dask":
        kind = "dask"
    if kind == "serial":
        return SerialExecutor()
    if kind == "processes":
        return ProcessExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler, workers=workers)
    raise ConfigError(f"run.executor: {kind!r} is not one of serial, processes, dask")
