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
import shutil
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from ..doe import Design, design_of_experiments
from ..errors import ChassisoptError, ConfigError, StoreError
from ..objectives import Constraint, Objective, constraints_from_spec, objectives_from_spec
from ..records import StageRecord, record_class
from ..simulate.engine import BatchRecord, SimulationSummary, simulate
from ..simulate.executors import Executor, make_executor
from ..space import DesignSpace
from ..store import Store, design_key
from ..studyfile import StudySpec, load_study_file
from ..surrogates import SurrogateSet
from .build import build_model
from .reading import EvaluationTable, StudyStatus, design_frame, export_results, study_status
from .stages import COMPUTING, STAGES, report_writer, stage, stage_digest

__all__ = ["Study", "StudyStatus", "StageResult", "RunReport"]

if TYPE_CHECKING:
    import pandas as pd

R = TypeVar("R", bound=StageRecord)


@dataclass(frozen=True)
class StageResult:
    """What a stage after ``simulate`` left in the store.

    Attributes
    ----------
    name : str
    info : dict
        The stored summary (JSON data: tables as text, counts, errors, choices).
    value : object or None
        The full result object (:class:`~chassisopt.reduce.Reduction`,
        :class:`~chassisopt.surrogates.SurrogateComparison`,
        :class:`~chassisopt.search.SearchResult`, :class:`~chassisopt.robust.Robustness`,
        :class:`~chassisopt.verify.Verification`, the decision tables) when the stage ran in
        this call; None when its stored result was reused.
    computed : bool
    """

    name: str
    info: dict
    value: object = None
    computed: bool = False


@dataclass
class RunReport:
    """What :meth:`Study.run` did."""

    design: Design
    summary: SimulationSummary
    skipped: int
    seconds: float
    index_names: tuple[str, ...] = field(default_factory=tuple)
    stages: dict[str, object] = field(default_factory=dict)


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

    def __init__(self, spec: StudySpec, folder: str | Path, *, path: str | None = None) -> None:
        self.spec = spec
        self.folder = Path(folder)
        self.path = path or str(self.folder / "study.toml")
        self.model = build_model(spec, folder=self.folder, path=self.path)

    @classmethod
    def open(cls, path: str | Path) -> "Study":
        """Load and validate a study file (or a folder holding ``study.toml``)."""
        path = Path(path)
        file = path / "study.toml" if path.is_dir() else path
        spec = load_study_file(file)
        return cls(spec, file.parent, path=str(file))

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
            raise StoreError(
                f"{self.db_path}: was made with other variables, DOE settings, seed or model parameters than "
                f"{self.path} now has; run with --restart to move the old database aside and start again")

    def run_doe(self, store: Store) -> Design:
        """Stage 1: draw the designs and record them (idempotent)."""
        design = self.design()
        fp = self.model.fingerprint()
        stored = store.stage("doe")
        if stored is None or stored[0] != "done" or stored[1].get("validation") != len(design.validation):
            for role, X in design.roles():
                store.put_designs(role, X, [design_key(fp, x) for x in X])
            store.set_meta(digest=self.digest(), study=self.spec.study.name, model=self.model.name,
                           fingerprint=fp, variables=list(self.space.names),
                           units=[v.unit for v in self.space], index_names=list(self.model.index_names),
                           conditions=[[c.name, [i.name for i in c.indexes]] for c in self.model.conditions])
            store.set_stage("doe", "done", train=len(design.train), validation=len(design.validation))
        return design

    def run(self, *, executor: Executor | None = None, batch_size: int | None = None,
            timeout: float | None = None, on_batch: Callable[[BatchRecord, int, int], None] | None = None,
            restart: bool = False, until: str | None = None,
            on_stage: Callable[[str, object], None] | None = None) -> RunReport:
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
        """
        if until is not None and until not in STAGES:
            raise ConfigError(f"until: {until!r} is not a stage; stages are {', '.join(STAGES)}")
        start = time.perf_counter()
        if restart and self.db_path.exists():
            stamp = time.strftime("%Y%m%d-%H%M%S")
            for suffix in ("", "-wal", "-shm"):
                old = Path(str(self.db_path) + suffix)
                if old.exists():
                    shutil.move(old, str(self.db_path) + f".{stamp}.bak{suffix}")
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
                                            timeout=timeout, on_batch=on_batch)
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
        """The last stage: the HTML report, figures and exports (:func:`chassisopt.report.write_report`).

        It only reads the study; any error in it is recorded as the stage's failure and
        returned, never raised, so it cannot lose what the stages before it computed. A report
        written since the last change of any stage, of the runs and of the ``[report]`` section
        is kept (``chassisopt report`` always writes it again).
        """
        if store is None:
            with self.store() as own:
                return self.run_report(store=own, output=output)
        # what the report shows: every stage's outcome, the runs, the [report] section
        seen = {n: (st[0], st[1].get("output"), st[1].get("error")) for n in COMPUTING
                if (st := store.stage(n)) is not None}
        payload = json.dumps({"stages": seen, "runs": store.status_counts(), "report": self.spec.report.model_dump(),
                              "digest": self.digest(), "output": str(output)}, sort_keys=True, default=str)
        digest = hashlib.sha256(payload.encode()).hexdigest()[:16]
        stored = store.stage("report")
        if stored is not None and stored[0] == "done" and stored[1].get("digest") == digest \
                and Path(stored[1].get("html", "")).exists():
            return StageResult("report", stored[1])
        try:
            written = report_writer()(self, output=output)
            info = {"html": str(written.html), "files": len(written.files), "missing": written.missing,
                    "problems": written.problems, "seconds": written.seconds, "digest": digest}
            status = "done"
        except Exception as exc:  # noqa: BLE001 - a report failure must never abort the study
            info = {"error": f"{type(exc).__name__}: {exc}"}
            status = "failed"
        store.set_stage("report", status, **info)
        return StageResult("report", info, None, computed=status == "done")

    def simulate(self, store: Store, executor: Executor, batch_size: int | None, timeout: float | None,
                  on_batch: Callable[[BatchRecord, int, int], None] | None, role: str | None = None
                  ) -> tuple[SimulationSummary, int]:
        """Stage 2 (and the exact runs of ``verify``): every missing evaluation of the stored designs."""
        _, keys, X = store.designs(role)
        done = store.done()
        conditions = [c.name for c in self.model.conditions]
        unique = dict.fromkeys(keys)
        total = len(unique) * len(conditions)
        skipped = sum((k, c) in done for k in unique for c in conditions)
        finished = skipped
        stage = "simulate" if role is None else f"simulate_{role}"
        store.set_stage(stage, "running", total=total)

        def record(rec: BatchRecord) -> None:
            nonlocal finished
            store.put_evaluations(rec.condition, rec.keys, rec.evaluation.Y, rec.evaluation.status,
                                  rec.evaluation.message, rec.seconds)
            finished += len(rec.keys)
            if on_batch is not None:
                on_batch(rec, finished, total)

        summary = simulate(self.model, X, keys, executor=executor, done=done,
                           batch_size=batch_size or self.spec.run.batch_size,
                           timeout=timeout if timeout is not None else self.spec.run.timeout,
                           on_batch=record)
        store.set_stage(stage, "done", total=total, **{f"n_{k}": v for k, v in store.status_counts().items()})
        return summary, skipped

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
                  force: bool = False) -> StageResult:
        """Run one stage after ``simulate`` (``reduce``, ``fit``, ``search``, ``robust``, ``verify``,
        ``decide``), or load its stored result when it is finished and its inputs are unchanged.

        Raises
        ------
        ConfigError
            An earlier stage is not finished.
        """
        body = stage(name).body
        if store is None:
            with self.store() as own:
                self._check_store(own)
                return self.run_stage(name, store=own, executor=executor, batch_size=batch_size,
                                      timeout=timeout, on_batch=on_batch, force=force)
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
                          on_batch=on_batch)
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

    def surrogates(self):
        """The chosen surrogates (stage ``fit``), loaded from the study folder."""
        path = self.artifacts / "surrogates"
        if not path.exists():
            raise ConfigError(f"{self.path}: no fitted surrogates yet: run `chassisopt fit {self.path}`")
        return SurrogateSet.load(path)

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
        """What is in the study's database (:func:`chassisopt.study.reading.study_status`)."""
        return study_status(self)

    def dataframe(self) -> "pd.DataFrame":
        """Designs, statuses and index values as a pandas DataFrame (one row per design)."""
        return design_frame(*self.results(), self.space.names, self.model.index_names)

    def export(self, fmt: str, output: str | Path | None = None) -> Path:
        """Write the results table as ``results.csv`` or ``results.parquet``; returns the path."""
        return export_results(self, fmt, output)
