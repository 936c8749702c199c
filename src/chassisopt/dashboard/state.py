"""What the dashboard's callbacks share: the study, a read-only reader per thread, the cached Explore data.

Nothing here writes the study: readers open the database read-only
(:class:`~chassisopt.report.query.StudyReader`), the candidate set is kept in
memory, and a study file is written only by the Set up view, into the study
folder the dashboard was started on.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ChassisoptError
from ..report import query as q
from ..report.query import StudyReader
from . import queries as dq

__all__ = ["DashboardState", "ExploreData"]

#: rows drawn at most per trace (the counts are over every row)
DRAW_FRONT = 4000
#: lines of the parallel coordinates at most: each brush redraws them all in the browser
DRAW_LINES = 1500
DRAW_CLOUD = 4000


@dataclass
class ExploreData:
    """The surrogate front, the candidate cloud (decimated), the verified designs and the reference, cached.

    ``key`` changes whenever one of the stages they come from runs again.
    """

    key: tuple
    front: pd.DataFrame
    cloud: pd.DataFrame
    verified: pd.DataFrame | None
    reference: pd.Series | None
    outputs: tuple[str, ...]
    objectives: tuple[str, ...]
    variables: tuple[str, ...]
    units: dict[str, str]
    pairs: list[tuple[str, str]]
    n_candidates: int
    n_feasible: int
    variable_limits: tuple[tuple[str, float | None, float | None], ...]
    #: verified row of each front row (-1 where not verified)
    verified_row: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    #: the reference design's variables (its indexes are in ``reference``)
    reference_x: pd.Series | None = field(repr=False, default=None)


class DashboardState:
    """The study a dashboard shows.

    Parameters
    ----------
    study : Path
        A study folder or study file (it may not exist yet: Set up writes it).
    allow_run : bool
        Whether Set up may start ``chassisopt run`` (otherwise a CLI action only).
    sample_only : bool
        Count thresholds on the stored candidate sample instead of every candidate.
    """

    def __init__(self, study: str | Path, *, allow_run: bool = False, sample_only: bool = False) -> None:
        study = Path(study)
        self.file = study if study.suffix == ".toml" else study / "study.toml"
        self.folder = self.file.parent
        self.allow_run = allow_run
        self.sample_only = sample_only
        self._local = threading.local()
        self._lock = threading.Lock()
        self._explore: ExploreData | None = None
        self._candidates: tuple[tuple, dq.CandidateSet | None] | None = None
        self._sample: tuple[tuple, dq.CandidateSet | None] | None = None
        self._thresholds: tuple[dq.CandidateSet, pd.DataFrame] | None = None
        self._candidate_thread: threading.Thread | None = None
        self._candidate_error: str | None = None
        self._candidate_started: float | None = None
        self.run_process: subprocess.Popen | None = None
        self.run_log: Path | None = None
        self.why_not = ""

    # -- the reader ----------------------------------------------------------------------
    def reader(self) -> StudyReader | None:
        """This thread's reader (reopened when the study file changes), or None when there is none to open.

        The reason is in :attr:`why_not`.
        """
        local = self._local
        try:
            mtime = self.file.stat().st_mtime_ns
        except OSError:
            self.why_not = f"no study file at {self.file} yet: write one in Set up"
            return None
        r = getattr(local, "reader", None)
        if r is not None and getattr(local, "mtime", None) == mtime:
            r.refresh()
            return r
        if r is not None:
            r.close()
            local.reader = None
        try:
            r = q.open_study(self.file)
        except ChassisoptError as exc:
            self.why_not = str(exc)
            return None
        local.reader, local.mtime = r, mtime
        return r

    # -- Explore data ---------------------------------------------------------------------
    def _key(self, r: StudyReader) -> tuple:
        out = []
        for name in ("search", "robust", "verify", "decide"):
            st = r.stage(name)
            out.append((st[0], st[1].get("output")) if st else None)
        out.append(self.file.stat().st_mtime_ns)
        return tuple(out)

    def explore(self) -> ExploreData | None:
        """The Explore data, rebuilt when a stage it comes from changed; None before ``search``."""
        r = self.reader()
        if r is None or r.record("search") is None:
            return None
        key = self._key(r)
        with self._lock:
            if self._explore is not None and self._explore.key == key:
                return self._explore
        front = q.front(r)
        if front is None:
            return None
        cloud = q.cloud(r, DRAW_CLOUD)
        verified = q.verified(r)
        res = r.record("search")
        outputs = tuple(res.outputs)
        verified_row = np.full(len(front), -1, dtype=np.int64)
        if verified is not None:
            verified_row[verified["front_row"].to_numpy()] = np.arange(len(verified))
        limits = tuple((c.name, c.min, c.max) for c in r.study.constraints() if c.name in r.space.names)
        data = ExploreData(key, front, cloud if cloud is not None else pd.DataFrame(), verified,
                           q.reference_values(r), outputs, tuple(o.name for o in r.kept_objectives()),
                           tuple(r.space.names), r.units(), q.objective_pairs(r), int(res.n_candidates),
                           int(res.n_feasible), limits, verified_row,
                           pd.Series(np.asarray(r.space.reference, float).ravel(), index=list(r.space.names)))
        with self._lock:
            self._explore = data
        return data

    # -- the candidate set (built once per search result, in the background) -------------------
    def candidates(self, *, wait: bool = False) -> dq.CandidateSet | None:
        """The candidate set; while every candidate is predicted again (in the background), the stored
        uniform sample stands in (``exact`` False, see :meth:`candidate_status`); None before ``search``."""
        r = self.reader()
        if r is None or r.record("search") is None:
            return None
        key = self._key(r)[:1]
        with self._lock:
            if self._candidates is not None and self._candidates[0] == key:
                return self._candidates[1]
            if self._candidate_thread is None or not self._candidate_thread.is_alive():
                self._candidate_error = None
                self._candidate_started = time.time()
                thread = threading.Thread(target=self._build_candidates, args=(key,), daemon=True,
                                          name="chassisopt-candidates")
                self._candidate_thread = thread
                thread.start()
            thread = self._candidate_thread
        if wait:
            thread.join()
            with self._lock:
                return self._candidates[1] if self._candidates is not None and self._candidates[0] == key else None
        with self._lock:
            if self._sample is None or self._sample[0] != key:
                self._sample = (key, dq.candidates(r, sample_only=True))
            return self._sample[1]

    def _build_candidates(self, key: tuple) -> None:
        # a reader of its own: SQLite connections stay in the thread that opened them
        try:
            with q.open_study(self.file) as r:
                c = dq.candidates(r, sample_only=self.sample_only)
        except Exception as exc:  # noqa: BLE001 - shown on the page; the sample stands in
            self._candidate_error = f"{type(exc).__name__}: {exc}"
            try:
                with q.open_study(self.file) as r:
                    c = dq.candidates(r, sample_only=True)
            except Exception:  # noqa: BLE001
                c = None
        with self._lock:
            self._candidates = (key, c)

    def thresholds(self, c: dq.CandidateSet) -> pd.DataFrame:
        """:func:`~chassisopt.dashboard.queries.default_thresholds` of *c*, computed once per candidate set."""
        with self._lock:
            if self._thresholds is not None and self._thresholds[0] is c:
                return self._thresholds[1]
        th = dq.default_thresholds(self.reader(), c)
        with self._lock:
            self._thresholds = (c, th)
        return th

    def candidate_status(self) -> str:
        """A sentence about the candidate set being built, or its error."""
        if self._candidates is not None and self._candidate_error is None:
            return "every candidate predicted again"
        if self._candidate_error:
            return f"the candidates could not be predicted again ({self._candidate_error}); counting the sample"
        started = self._candidate_started
        return (f"counting the stored sample while every candidate is predicted again on the surrogates "
                f"({time.time() - started:.0f} s so far)") if started else "waiting for the search stage"

    # -- starting a run (only with --allow-run) ---------------------------------------------
    def start_run(self) -> str:
        """Start ``chassisopt run`` on the study in a process of its own; returns what happened, in words."""
        if not self.allow_run:
            return "starting a run is a command-line action: chassisopt run " + str(self.file)
        if self.run_process is not None and self.run_process.poll() is None:
            return f"a run started here is still going (process {self.run_process.pid})"
        if not self.file.exists():
            return "write the study file first"
        self.run_log = self.folder / "run.log"
        log = open(self.run_log, "ab")  # noqa: SIM115 - the child process owns it from here
        self.run_process = subprocess.Popen([sys.executable, "-m", "chassisopt.cli", "run", str(self.file)],
                                            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            start_new_session=True, cwd=str(self.folder))
        log.close()
        return f"started chassisopt run (process {self.run_process.pid}); its output goes to {self.run_log}"
