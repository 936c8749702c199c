"""The study: the stages chained, each record persisted, resumed where it stopped.

:class:`Study` builds the model a study file describes (:func:`chassisopt.study.build.build_model`),
runs the stages of :data:`chassisopt.study.stages.TABLE` in order, writes each stage's record
to the study database and its arrays to ``artifacts/``, and skips a stage whose inputs have
not changed. The stages' work is done by the method's plain functions; nothing here
computes.

Folder layout::

    <study>/study.toml     the study file
    <study>/study.db       the study database (SQLite, WAL)
    <study>/artifacts/     large arrays of the later stages (<stage>.npz, surrogates/)
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from ..doe import Design, design_of_experiments
from ..errors import ChassisoptError, ConfigError, StudyChangedError
from ..objectives import Constraint, Objective, constraints_from_spec, objectives_from_spec
from ..records import StageRecord, record_class
from ..simulate.engine import BatchRecord, SimulationSummary
from ..simulate.executors import Executor, make_executor
from ..space import DesignSpace
from ..store import Store, StudyLock, move_aside
from ..studyfile import StudySpec, load_study_file
from ..surrogates import SurrogateSet
from .build import build_model, code_of
from .rounds import surrogates_path
from .results import EvaluationTable, RunReport, StageResult, StudyStatus, design_frame, export_results, study_status
from .stages import COMPUTING, STAGES, record_designs, report, simulate_stored, stage, stage_digest

__all__ = ["Study", "StudyStatus", "StageResult", "RunReport"]
R = TypeVar("R", bound=StageRecord)
if TYPE_CHECKING:
    import pandas as pd


class Study:
    """A study file and its folder.

    Parameters
    ----------
    spec : StudySpec
    folder : Path
        Where ``study.db`` lives.
    path : str
        The study file's path, for messages.
    """

    def __init__(self, spec: StudySpec, folder: str | Path, *, path: str | None = None,
                 execute: bool = True) -> None:
        self.spec = spec
        self.folder = Path(folder)
        self.path = path or str(self.folder / "study.toml")
        self.executes = execute
        #: who held the study's lock when a run of this object took it over (that run was interrupted)
        self.interrupted: str | None = None
        self.model = build_model(spec, folder=self.folder, path=self.path, execute=execute)

    @classmethod
    def open(cls, path: str | Path, *, execute: bool = True) -> "Study":
        """Load and validate a study file (or a folder holding ``study.toml``).

        With *execute* False the study folder's own code is never imported (a ``python:``
        model's function stands deferred): what commands that only read a study use.
        """
        path = Path(path)
        file = path / "study.toml" if path.is_dir() else path
        spec = load_study_file(file)
        return cls(spec, file.parent, path=str(file), execute=execute)

    def code(self) -> str | None:
        """What running this study executes from its folder, in one line (None for a built-in model)."""
        return code_of(self.spec, self.folder)

    # -- objects -----------------------------------------------------------------
    @property
    def space(self) -> DesignSpace:
        return self.model.space

    @property
    def db_path(self) -> Path:
        return self.folder / "study.db"

    def design(self) -> Design:
        """The design of experiments (deterministic for the study's seed)."""
        doe = self.spec.doe
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return design_of_experiments(self.space, doe.n, validation=doe.validation, method=doe.method,
                                         scramble=doe.scramble, rng=self.spec.study.seed)

    def digest(self) -> str:
        """What fixes the designs and their results: model fingerprint, space and DOE settings."""
        payload = {"fingerprint": self.model.fingerprint(),
                   "space": [(v.name, v.lower, v.upper, v.reference) for v in self.space],
                   # the validation set has its own sequence: its size may change without touching the rest
                   "doe": self.spec.doe.model_dump(exclude={"validation"}), "seed": self.spec.study.seed}
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]

    def store(self, *, readonly: bool = False) -> Store:
        return Store(self.db_path, readonly=readonly)

    def executor(self, *, kind: str | None = None, workers: int | None = None,
                 scheduler: str | None = None) -> Executor:
        run = self.spec.run
        return make_executor(kind or run.executor, workers=workers or run.workers,
                             scheduler=scheduler or run.scheduler)

    # -- stages ------------------------------------------------------------------
    def _check_store(self, store: Store) -> None:
        digest = store.get_meta("digest")
        if digest is not None and digest != self.digest():
            raise StudyChangedError(
                f"{self.db_path}: was made with other variables, DOE settings, seed or model parameters than "
                f"{self.path} now has; run with --restart to move the old database aside and start again")

    def run_doe(self, store: Store) -> Design:
        """Stage 1: draw the designs and record them (idempotent; :func:`chassisopt.study.stages.record_designs`)."""
        return record_designs(self, store)

    def run(self, *, executor: Executor | None = None, batch_size: int | None = None,
            timeout: float | None = None, on_batch: Callable[[BatchRecord, int, int], None] | None = None,
            restart: bool = False, until: str | None = None,
            on_stage: Callable[[str, object], None] | None = None,
            on_round: Callable[[dict], None] | None = None) -> RunReport:
        """Run every stage that is not finished yet, in order.

        Parameters
        ----------
        executor : Executor, optional
            Default: the one the study file names.
        on_batch : callable, optional
            Progress callback ``(record, finished, total)`` after each stored batch.
        restart : bool
            Move an existing ``study.db`` aside (``study.db.<time>.bak``) first.
        until : str, optional
            Last stage to run (default: all of :data:`STAGES`, ending with ``report``). When the
            run goes to ``report`` and a stage fails, the report is still written (it says what
            is missing and why) before the error is raised.
        on_stage : callable, optional
            Called with ``(stage name, result)`` as each later stage finishes.
        on_round : callable, optional
            Called with each infill round's summary (:class:`~chassisopt.records.InfillRecord`).
        """
        if until is not None and until not in STAGES:
            raise ConfigError(f"until: {until!r} is not a stage; stages are {', '.join(STAGES)}")
        # one writer per study for the whole run: a second run is refused, naming the holder
        with StudyLock(self.folder) as lock:
            if lock.previous is not None:
                self.interrupted = lock.previous.describe()
            return self._run(executor=executor, batch_size=batch_size, timeout=timeout, on_batch=on_batch,
                             restart=restart, until=until, on_stage=on_stage, on_round=on_round)

    def _run(self, *, executor: Executor | None, batch_size: int | None, timeout: float | None,
             on_batch: Callable[[BatchRecord, int, int], None] | None, restart: bool, until: str | None,
             on_stage: Callable[[str, object], None] | None, on_round: Callable[[dict], None] | None) -> RunReport:
        start = time.perf_counter()
        if restart:
            move_aside(self.db_path)
        executor = executor or self.executor()
        with self.store() as store:
            self._check_store(store)
            design = self.run_doe(store)
            if until == "doe":
                report = RunReport(design, SimulationSummary(), 0, time.perf_counter() - start,
                                   self.model.index_names)
                return report
            summary, skipped = self.simulate(store, executor, batch_size, timeout, on_batch)
            report = RunReport(design, summary, skipped, 0.0, self.model.index_names)
            last = STAGES.index(until) if until else len(STAGES) - 1
            try:
                for name in COMPUTING[2:last + 1]:
                    result = self.run_stage(name, store=store, executor=executor, batch_size=batch_size,
                                            timeout=timeout, on_batch=on_batch, on_round=on_round)
                    report.stages[name] = result
                    if on_stage is not None:
                        on_stage(name, result)
            except ChassisoptError:
                # the report says what is missing and why, so it is written after a failed stage too
                if STAGES[last] == "report":
                    self.run_report(store=store)
                raise
            if STAGES[last] == "report":
                result = self.run_report(store=store)
                report.stages["report"] = result
                if on_stage is not None:
                    on_stage("report", result)
        report.seconds = time.perf_counter() - start
        return report

    def run_report(self, *, store: Store | None = None, output: str | Path | None = None) -> StageResult:
        """The last stage: the HTML report, figures and exports (:func:`chassisopt.study.stages.report`).

        It only reads the study; any error in it is recorded as the stage's failure and
        returned, never raised, so it cannot lose what the stages before it computed.
        """
        if store is None:
            with StudyLock(self.folder), self.store() as own:
                return report(self, own, output)
        return report(self, store, output)

    def simulate(self, store: Store, executor: Executor, batch_size: int | None, timeout: float | None,
                 on_batch: Callable[[BatchRecord, int, int], None] | None, role: str | None = None
                 ) -> tuple[SimulationSummary, int]:
        """Stage 2 (and the exact runs of ``verify``): :func:`chassisopt.study.stages.simulate_stored`."""
        return simulate_stored(self, store, executor, batch_size, timeout, on_batch, role=role)

    # -- stages after the exact runs ------------------------------------------------
    @property
    def artifacts(self) -> Path:
        return self.folder / "artifacts"

    def objectives(self) -> tuple[Objective, ...]:
        """Every objective of the study (before the Spearman reduction)."""
        senses = {f: i.sense for f, i in self.model.indexes}
        targets = self.model.targets() if any(s == "target" for s in senses.values()) else {}
        return objectives_from_spec(self.model.index_names, self.spec.objectives, senses, targets)

    def constraints(self) -> tuple[Constraint, ...]:
        return constraints_from_spec(self.spec.constraints)

    def stage_digest(self, store: Store, name: str) -> str:
        """What fixes stage *name*'s result (:func:`chassisopt.study.stages.stage_digest`)."""
        return stage_digest(self, store, name)

    def run_stage(self, name: str, *, store: Store | None = None, executor: Executor | None = None,
                  batch_size: int | None = None, timeout: float | None = None,
                  on_batch: Callable[[BatchRecord, int, int], None] | None = None,
                  force: bool = False, on_round: Callable[[dict], None] | None = None) -> StageResult:
        """Run one stage after ``simulate`` (``reduce``, ``fit``, ``search``, ``robust``, ``verify``,
        ``decide``), or load its stored result when it is finished and its inputs are unchanged.

        Raises
        ------
        ConfigError
            An earlier stage is not finished.
        """
        body = stage(name).body
        if store is None:
            with StudyLock(self.folder), self.store() as own:
                self._check_store(own)
                return self.run_stage(name, store=own, executor=executor, batch_size=batch_size,
                                      timeout=timeout, on_batch=on_batch, force=force, on_round=on_round)
        i = STAGES.index(name)
        for prev in STAGES[:i]:
            st = store.stage(prev)
            if st is None or st[0] != "done" or (prev not in ("doe", "simulate")
                                                 and st[1].get("digest") != self.stage_digest(store, prev)):
                raise ConfigError(f"stage {name!r} needs stage {prev!r} first: run `chassisopt "
                                  f"{'run' if prev in ('doe', 'simulate') else prev} {self.path}` "
                                  f"(or `chassisopt run {self.path}`)")
        digest = self.stage_digest(store, name)
        st = store.stage(name)
        if not force and st is not None and st[0] == "done" and st[1].get("digest") == digest:
            return StageResult(name, st[1])
        store.set_stage(name, "running", digest=digest)
        self.artifacts.mkdir(parents=True, exist_ok=True)
        try:
            result = body(self, store, executor=executor, batch_size=batch_size, timeout=timeout,
                          on_batch=on_batch, on_round=on_round)
            info, arrays = result.to_record()
            if arrays:
                np.savez(self.artifacts / f"{name}.npz", **arrays)
        except ChassisoptError as exc:
            # kept for the report and the dashboard: which stage stopped the study, and why
            store.set_stage(name, "failed", digest=digest, error=str(exc))
            raise
        output = hashlib.sha256(f"{digest}:{time.time_ns()}".encode()).hexdigest()[:16]
        store.set_stage(name, "done", digest=digest, output=output, **info)
        return StageResult(name, store.stage(name)[1], result, computed=True)

    def exact(self, store: Store, role: str, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Designs of *role* whose every evaluation succeeded, and their values of *names*."""
        roles, keys, X, Y, status, _ = store.table([(c.name, len(c.indexes)) for c in self.model.conditions], role)
        cols = [self.model.index_names.index(n) for n in names]
        ok = np.array([st == "ok" for st in status], dtype=bool)
        return X[ok] if len(keys) else np.empty((0, len(self.space))), Y[ok][:, cols] if len(keys) else \
            np.empty((0, len(cols))), [k for k, o in zip(keys, ok) if o]

    def kept_objectives(self, store: Store) -> tuple[Objective, ...]:
        st = store.stage("reduce")
        kept = set(st[1]["kept"]) if st else None
        return tuple(o for o in self.objectives() if kept is None or o.name in kept)

    def surrogate_outputs(self, store: Store) -> tuple[str, ...]:
        """Indexes the surrogates must predict: kept objectives and constrained indexes."""
        names = [o.name for o in self.kept_objectives(store)]
        names += [c.name for c in self.constraints() if c.name in self.model.index_names and c.name not in names]
        return tuple(names)

    def surrogates(self, *, stage: str = "latest") -> SurrogateSet:
        """The chosen surrogates: ``stage="fit"`` those the ``fit`` stage validated on the design of experiments,
        ``"latest"`` those the search and later stages use (:func:`chassisopt.study.rounds.surrogates_path`)."""
        return SurrogateSet.load(surrogates_path(self, stage=stage))

    def record(self, name: str, *, store: Store | None = None) -> StageRecord | None:
        """The typed record stage *name* left (:mod:`chassisopt.records`), or None before it finished.

        Its arrays are read from ``artifacts/<name>.npz`` when the stage wrote them.
        """
        cls = record_class(name)
        if store is None:
            with self.store(readonly=True) as own:
                return self.record(name, store=own)
        st = store.stage(name)
        if st is None or st[0] != "done":
            return None
        path = self.artifacts / f"{name}.npz"
        if cls.ARRAYS and path.exists():
            with np.load(path) as z:
                return cls.from_record(st[1], {k: z[k] for k in z.files})
        return cls.from_record(st[1])

    def read(self, cls: type[R], *, store: Store | None = None) -> R:
        """The record of *cls*'s stage; a ConfigError naming the command to run when it is missing."""
        rec = self.record(cls.stage, store=store)
        if not isinstance(rec, cls):
            raise ConfigError(f"{self.path}: no {cls.stage} result yet: run `chassisopt {cls.stage} {self.path}`")
        return rec

    # -- reading -----------------------------------------------------------------
    def results(self, role: str | None = None) -> EvaluationTable:
        """``(roles, keys, X, Y, status, message)`` from the store; see :meth:`Store.table`."""
        with self.store(readonly=True) as store:
            return store.table([(c.name, len(c.indexes)) for c in self.model.conditions], role)

    def status(self) -> StudyStatus:
        """What is in the study's database (:func:`chassisopt.study.results.study_status`)."""
        return study_status(self)

    def dataframe(self) -> "pd.DataFrame":
        """Designs, statuses and index values as a pandas DataFrame (one row per design)."""
        return design_frame(*self.results(), self.space.names, self.model.index_names)

    def export(self, fmt: str, output: str | Path | None = None) -> Path:
        """Write the results table as ``results.csv`` or ``results.parquet``; returns the path."""
        return export_results(self, fmt, output)
