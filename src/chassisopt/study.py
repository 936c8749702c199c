"""A study: the stages chained, each result persisted, resumed where it stopped.

Each stage is a plain function elsewhere (:func:`chassisopt.doe.design_of_experiments`,
:func:`chassisopt.simulate.simulate`); :class:`Study` only builds the objects a
study file describes, runs the stages in order, writes their results to the
study database and skips what is already there.

Folder layout::

    <study>/study.toml     the study file
    <study>/study.db       the study database (SQLite, WAL)
    <study>/artifacts/     large arrays (later stages)
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .decide import choose_design, improvement_table
from .doe import Design, design_of_experiments
from .errors import ChassisoptError, ConfigError, StoreError, StudyFileError, suggest
from .objectives import Constraint, Objective, constraints_from_spec, objectives_from_spec, orient
from .pareto import k_optimality, knee_point, nondominated
from .reduce import Reduction, reduce_indexes
from .registry import builtin_model
from .search import SearchResult, search
from .simulate.base import Index, Model, Restricted
from .simulate.engine import BatchRecord, SimulationSummary, simulate
from .simulate.executors import Executor, make_executor
from .simulate.function import FunctionModel, load_object
from .space import DesignSpace, Variable
from .store import Store, design_key
from .verify import Verification, compare_verified, select_for_verification
from .studyfile import StudySpec, load_study_file, read_design_file

__all__ = ["Study", "build_model", "StudyStatus", "StageResult", "RunReport", "STAGES"]

STAGES = ("doe", "simulate", "reduce", "fit", "search", "robust", "verify", "decide", "report")
#: the stages that compute; ``report`` only reads what they left (:mod:`chassisopt.report`)
_COMPUTING = STAGES[:-1]
#: the study-file sections each stage after ``simulate`` depends on (besides the stages before it)
_STAGE_SECTIONS = {
    "reduce": ("objectives", "reduce"),
    "fit": ("constraints", "fit"),
    "search": ("constraints", "search"),
    "robust": ("robust",),
    "verify": ("verify",),
    "decide": ("decide",),
}


def _study_error(path: str, field: str, exc: Exception) -> StudyFileError:
    return StudyFileError(path, field, str(exc))


def _space_for_builtin(spec: StudySpec, model: Model, path: str,
                       chosen: dict[str, float] | None = None) -> DesignSpace:
    chosen = chosen or {}
    if not spec.variables:
        return DesignSpace(tuple(v.evolve(reference=chosen.get(v.name, v.reference)) for v in model.space))
    variables = []
    for name, v in spec.variables.items():
        where = f"variables.{name}"
        if name not in model.space:
            raise StudyFileError(path, where, f"{model.name} has no variable {name!r}"
                                 f"{suggest(name, model.space.names)}")
        full = model.space[name]
        if v.unit is not None and v.unit != full.unit:
            raise StudyFileError(path, f"{where}.unit", f"{v.unit!r} does not match the model's unit {full.unit!r}")
        for attr, value in (("lower", v.lower), ("upper", v.upper)):
            if not full.lower <= value <= full.upper:
                raise StudyFileError(path, f"{where}.{attr}", f"{value:g} {full.unit} is outside the admissible "
                                     f"range [{full.lower:g}, {full.upper:g}] of {model.name}")
        reference = chosen.get(name, full.reference) if v.reference is None else v.reference
        if not v.lower <= reference <= v.upper:
            source = f" (from {spec.study.reference_from})" if v.reference is None and name in chosen else ""
            raise StudyFileError(path, f"{where}.reference", f"{reference:g}{source} must lie in "
                                 f"[{v.lower:g}, {v.upper:g}] (the model's reference is {full.reference:g})")
        variables.append(full.evolve(lower=v.lower, upper=v.upper, reference=reference,
                                     description=v.description or full.description))
    return DesignSpace(tuple(variables))


def build_model(spec: StudySpec, *, folder: Path, path: str = "study.toml") -> Model:
    """The model a study file describes, restricted to its variables and conditions.

    Raises
    ------
    StudyFileError
        Unknown model, variable, condition or parameter; ranges outside what the
        model admits; a Python model that cannot be imported.
    """
    name = spec.study.model
    chosen = _reference_design(spec, folder, path)
    if name in ("fmu", "batch"):
        from .simulate.external import build_external_model

        return _restrict_conditions(build_external_model(spec, folder=folder, path=path), spec, path)
    if name.startswith("python:"):
        try:
            obj = load_object(name.removeprefix("python:"), search_path=str(folder.resolve()))
        except ConfigError as exc:
            raise _study_error(path, "study.model", exc) from None
        if isinstance(obj, type) and issubclass(obj, Model):
            obj = obj()
        if isinstance(obj, Model):
            model = obj
        elif callable(obj):
            if not spec.variables:
                raise StudyFileError(path, "variables", "a Python function model needs [variables.NAME] "
                                     "tables (lower, upper), one per column of X")
            if not spec.indexes:
                raise StudyFileError(path, "indexes", "a Python function model needs [indexes.NAME] tables, "
                                     "one per column of its output, in order")
            variables = tuple(
                Variable(n, v.lower, v.upper, chosen.get(n, (v.lower + v.upper) / 2) if v.reference is None
                         else v.reference,
                         unit=v.unit or "-", description=v.description)
                for n, v in spec.variables.items())
            indexes = tuple(Index(n, i.unit, i.sense, i.description) for n, i in spec.indexes.items())
            # a function's running conditions are whatever the study file names
            for var in chosen:
                if var not in spec.variables:
                    raise StudyFileError(path, "study.reference_from", f"{spec.study.reference_from}: no "
                                         f"variable {var!r} in [variables]{suggest(var, list(spec.variables))}")
            model = FunctionModel(obj, DesignSpace(variables), indexes, name=name,
                                  conditions=tuple(spec.model.conditions or ("",)))
            _check_index_names(model, spec, path)
            return model
        else:
            raise StudyFileError(path, "study.model", f"{name!r} is neither a function nor a Model")
    else:
        try:
            entry = builtin_model(name)
        except ConfigError as exc:
            raise _study_error(path, "study.model", exc) from None
        if spec.indexes:
            raise StudyFileError(path, "indexes", f"built-in model {name!r} defines its own indexes; "
                                 "remove the [indexes] tables")
        try:
            model = entry.build(dict(spec.model.parameters))
        except ConfigError as exc:
            msg = str(exc)
            field, _, rest = msg.partition(": ")
            raise StudyFileError(path, field if field.startswith("model.") else "model.parameters",
                                 rest or msg) from None
    for var in chosen:
        if var not in model.space:
            raise StudyFileError(path, "study.reference_from", f"{spec.study.reference_from}: {model.name} has "
                                 f"no variable {var!r}{suggest(var, model.space.names)}")
    space = _space_for_builtin(spec, model, path, chosen)
    fixed = {n: v for n, v in chosen.items() if n not in space.names}
    try:
        restricted = Restricted(model, space, fixed=fixed)
    except ConfigError as exc:
        raise _study_error(path, "study.reference_from", exc) from None
    return _restrict_conditions(restricted, spec, path)


def _reference_design(spec: StudySpec, folder: Path, path: str) -> dict[str, float]:
    """Values of ``study.reference_from`` (a design file written by a report), checked against the model name."""
    if spec.study.reference_from is None:
        return {}
    file = Path(spec.study.reference_from)
    file = file if file.is_absolute() else folder / file
    model, values = read_design_file(file)
    if model != spec.study.model:
        raise StudyFileError(path, "study.reference_from", f"{spec.study.reference_from} is a design of "
                             f"{model!r}, not of {spec.study.model!r}")
    return values


def _restrict_conditions(model: Model, spec: StudySpec, path: str) -> Model:
    if spec.model.conditions:
        names = [c.name for c in model.conditions]
        for i, c in enumerate(spec.model.conditions):
            if c not in names:
                raise StudyFileError(path, f"model.conditions[{i}]", f"{model.name} has no running condition "
                                     f"{c!r}{suggest(c, names)}; conditions are {', '.join(names)}")
        if not isinstance(model, Restricted):
            model = Restricted(model, model.space)
        model.conditions = tuple(model.model.condition(c) for c in spec.model.conditions)
    _check_index_names(model, spec, path)
    return model


def _check_index_names(model: Model, spec: StudySpec, path: str) -> None:
    known = model.index_names
    for name in spec.objectives:
        if name not in known:
            raise StudyFileError(path, f"objectives.{name}", f"no index {name!r}{suggest(name, known)}")
    for name in spec.constraints:
        if name not in known and name not in model.space.names:
            raise StudyFileError(path, f"constraints.{name}", f"no index or design variable {name!r}"
                                 f"{suggest(name, known + model.space.names)}")
    objective_names = list(spec.objectives) or list(known)
    d = spec.decide
    for key, names in (("weights", d.weights), ("reference", d.reference)):
        for name in names:
            if name not in objective_names:
                raise StudyFileError(path, f"decide.{key}.{name}", f"not an objective"
                                     f"{suggest(name, objective_names)}")
    for i, pair in enumerate(spec.report.pairs):
        for name in pair:
            if name not in objective_names:
                raise StudyFileError(path, f"report.pairs[{i}]", f"{name!r} is not an objective"
                                     f"{suggest(name, objective_names)}")
    if d.index is not None and d.index not in objective_names:
        raise StudyFileError(path, "decide.index", f"{d.index!r} is not an objective"
                             f"{suggest(d.index, objective_names)}")


@dataclass
class StudyStatus:
    """What is in a study's database."""

    stages: dict[str, str]
    designs: dict[str, int]
    counts: dict[str, int]
    expected: int
    last_failure: tuple[str, str, str, str] | None

    @property
    def finished(self) -> int:
        return sum(self.counts.values())

    @property
    def pending(self) -> int:
        return max(self.expected - self.finished, 0)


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
        import warnings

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
            summary, skipped = self._simulate(store, executor, batch_size, timeout, on_batch)
            report = RunReport(design, summary, skipped, 0.0, self.model.index_names)
            last = STAGES.index(until) if until else len(STAGES) - 1
            try:
                for name in _COMPUTING[2:last + 1]:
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
        from .report import write_report

        if store is None:
            with self.store() as own:
                return self.run_report(store=own, output=output)
        # what the report shows: every stage's outcome, the runs, the [report] section
        seen = {n: (st[0], st[1].get("output"), st[1].get("error")) for n in _COMPUTING
                if (st := store.stage(n)) is not None}
        payload = json.dumps({"stages": seen, "runs": store.status_counts(), "report": self.spec.report.model_dump(),
                              "digest": self.digest(), "output": str(output)}, sort_keys=True, default=str)
        digest = hashlib.sha256(payload.encode()).hexdigest()[:16]
        stored = store.stage("report")
        if stored is not None and stored[0] == "done" and stored[1].get("digest") == digest \
                and Path(stored[1].get("html", "")).exists():
            return StageResult("report", stored[1])
        try:
            written = write_report(self, output=output)
            info = {"html": str(written.html), "files": len(written.files), "missing": written.missing,
                    "problems": written.problems, "seconds": written.seconds, "digest": digest}
            status = "done"
        except Exception as exc:  # noqa: BLE001 - a report failure must never abort the study
            info = {"error": f"{type(exc).__name__}: {exc}"}
            status = "failed"
        store.set_stage("report", status, **info)
        return StageResult("report", info, None, computed=status == "done")

    def _simulate(self, store: Store, executor: Executor, batch_size: int | None, timeout: float | None,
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

    def _stage_digest(self, store: Store, name: str) -> str:
        i = STAGES.index(name)
        previous = store.stage(STAGES[i - 1])
        # chain on what the previous stage produced (its "output" changes at every run, --force included)
        before = previous[1].get("output", previous[1].get("digest", "")) \
            if previous and STAGES[i - 1] not in ("doe", "simulate") else self.digest()
        sections = {sec: getattr(self.spec, sec) for sec in _STAGE_SECTIONS[name]}
        dumped = {k: (v.model_dump() if hasattr(v, "model_dump") else {n: e.model_dump() for n, e in v.items()})
                  for k, v in sections.items()}
        if name == "reduce":
            # the objectives actually used (senses may come from the model, not the study file)
            dumped["used"] = [dataclasses.asdict(o) for o in self.objectives()]
        payload = json.dumps({"before": before, **dumped}, sort_keys=True)
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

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
        if name not in _COMPUTING[2:]:
            raise ConfigError(f"stage: {name!r} is not one of {', '.join(_COMPUTING[2:])}")
        if store is None:
            with self.store() as own:
                self._check_store(own)
                return self.run_stage(name, store=own, executor=executor, batch_size=batch_size,
                                      timeout=timeout, on_batch=on_batch, force=force)
        i = STAGES.index(name)
        for prev in STAGES[:i]:
            st = store.stage(prev)
            if st is None or st[0] != "done" or (prev not in ("doe", "simulate")
                                                 and st[1].get("digest") != self._stage_digest(store, prev)):
                raise ConfigError(f"stage {name!r} needs stage {prev!r} first: run `chassisopt "
                                  f"{'run' if prev in ('doe', 'simulate') else prev} {self.path}` "
                                  f"(or `chassisopt run {self.path}`)")
        digest = self._stage_digest(store, name)
        st = store.stage(name)
        if not force and st is not None and st[0] == "done" and st[1].get("digest") == digest:
            return StageResult(name, st[1])
        store.set_stage(name, "running", digest=digest)
        self.artifacts.mkdir(parents=True, exist_ok=True)
        try:
            result, info = getattr(self, f"_stage_{name}")(store, executor=executor, batch_size=batch_size,
                                                           timeout=timeout, on_batch=on_batch)
        except ChassisoptError as exc:
            # kept for the report and the dashboard: which stage stopped the study, and why
            store.set_stage(name, "failed", digest=digest, error=str(exc))
            raise
        output = hashlib.sha256(f"{digest}:{time.time_ns()}".encode()).hexdigest()[:16]
        store.set_stage(name, "done", digest=digest, output=output, **info)
        return StageResult(name, store.stage(name)[1], result, computed=True)

    def _exact(self, store: Store, role: str, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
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

    def _stage_reduce(self, store: Store, **_: object) -> tuple[Reduction, dict]:
        objectives = self.objectives()
        names = [o.name for o in objectives]
        _, Y, _ = self._exact(store, "train", names)
        F = orient(Y, names, objectives)
        d = self.spec.decide
        # goal-programming targets and whatever the decision names are never dropped
        keep = [o.name for o in objectives if o.sense == "target" or o.name == d.index or o.name in d.weights
                or o.name in d.reference]
        red = reduce_indexes(F, names, threshold=self.spec.reduce.threshold,
                             threshold_conflict=self.spec.reduce.conflict, keep=keep)
        np.savez(self.artifacts / "reduce.npz", correlation=red.correlation)
        info = {"kept": list(red.kept), "represented_by": red.represented_by,
                "conflicting": [list(c) for c in red.conflicting], "names": list(red.names),
                "threshold": red.threshold}
        return red, info

    def _stage_fit(self, store: Store, **_: object) -> tuple[object, dict]:
        from .surrogates import compare_surrogates

        names = self.surrogate_outputs(store)
        X_tr, Y_tr, _ = self._exact(store, "train", names)
        X_va, Y_va, _ = self._exact(store, "validation", names)
        if len(X_va) == 0:
            raise ConfigError(f"{self.path}: doe.validation: the fit needs validation designs that succeeded "
                              f"(got {self.spec.doe.validation} designs, {len(X_va)} ok); set doe.validation = 100")
        cmp = compare_surrogates(X_tr, Y_tr, X_va, Y_va, kinds=self.spec.fit.kinds,
                                 params={k: dict(v) for k, v in self.spec.fit.params.items()}, names=names,
                                 lower=self.space.lower, upper=self.space.upper, cv_folds=self.spec.fit.folds,
                                 rng=self.spec.study.seed)
        chosen = cmp.surrogate_set()
        chosen.save(self.artifacts / "surrogates")
        summary = {k: {c: float(v) for c, v in cmp.summary.loc[k].items()} for k in cmp.kinds}
        per_output = {f"{o}|{k}": {c: (v if isinstance(v, str) else float(v)) for c, v in row.items()}
                      for (o, k), row in cmp.per_output.iterrows()}
        info = {"outputs": list(names), "choice": list(chosen.choice), "summary": summary,
                "per_output": per_output, "failed": dict(cmp.failed), "table": cmp.to_text(),
                "n_train": cmp.n_train, "n_validation": cmp.n_validation}
        return cmp, info

    def surrogates(self):
        """The chosen surrogates (stage ``fit``), loaded from the study folder."""
        from .surrogates import SurrogateSet

        path = self.artifacts / "surrogates"
        if not path.exists():
            raise ConfigError(f"{self.path}: no fitted surrogates yet: run `chassisopt fit {self.path}`")
        return SurrogateSet.load(path)

    def _stage_search(self, store: Store, **_: object) -> tuple[SearchResult, dict]:
        names = self.surrogate_outputs(store)
        sset = self.surrogates()
        units = {**{v.name: v.unit for v in self.space}, **{f: i.unit for f, i in self.model.indexes}}
        res = search(sset.predict, self.space, names, self.kept_objectives(store), self.constraints(),
                     n=self.spec.search.n, chunk=self.spec.search.chunk, rng=self.spec.study.seed + 1, units=units)
        np.savez(self.artifacts / "search.npz", X=res.X, Y=res.Y, F=res.F, ids=res.ids,
                 cloud_X=res.cloud_X, cloud_Y=res.cloud_Y)
        info = {"outputs": list(names), "objectives": list(res.objective_names), "n_candidates": res.n_candidates,
                "n_feasible": res.n_feasible, "n_front": int(len(res.ids)), "seconds": res.seconds}
        return res, info

    def _search_result(self, store: Store) -> SearchResult:
        st = store.stage("search")
        if st is None:
            raise ConfigError(f"{self.path}: no search result yet: run `chassisopt search {self.path}`")
        info = st[1]
        with np.load(self.artifacts / "search.npz") as z:
            return SearchResult(X=z["X"], Y=z["Y"], F=z["F"], ids=z["ids"], n_candidates=info["n_candidates"],
                                n_feasible=info["n_feasible"], objective_names=tuple(info["objectives"]),
                                cloud_X=z["cloud_X"], cloud_Y=z["cloud_Y"], seconds=info["seconds"])

    def _stage_robust(self, store: Store, **_: object) -> tuple[object, dict]:
        from .robust import monte_carlo_check, robustness

        res = self._search_result(store)
        sset = self.surrogates()
        # robustness is judged on the objectives: a constrained index (a mount deflection far inside
        # its limit) would otherwise set every design's normalised sensitivity through its tiny spread
        outputs = self.surrogate_outputs(store)
        cols = [outputs.index(o.name) for o in self.kept_objectives(store)]

        def predict(X: np.ndarray) -> np.ndarray:
            return sset.predict(X)[:, cols]

        tol = self.spec.robust.tolerance * (self.space.upper - self.space.lower)
        rob = robustness(predict, res.X, tol, lower=self.space.lower, upper=self.space.upper,
                         level=self.spec.robust.level)
        np.savez(self.artifacts / "robust.npz", index=rob.index, robust=rob.robust, deviation=rob.deviation)
        # the front restricted to each robustness level: on a front, its robust part
        level = self.spec.robust.level
        levels = {f"{v:g}": int((rob.index <= v).sum()) for v in (level / 4, level / 2, level, 2 * level)}
        # the first-order estimate checked by Monte Carlo on the surrogate, on a few designs spread
        # over the front: the sampled worst case over the first-order bound (<= 1 for a linear response)
        check = select_for_verification(res.F, 20)
        mc = monte_carlo_check(predict, res.X[check], tol, n_samples=200, rng=self.spec.study.seed,
                               bounds=(self.space.lower, self.space.upper))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = mc.max_deviation / rob.deviation[check]
        ratio = ratio[np.isfinite(ratio)]
        info = {"n_robust": int(rob.robust.sum()), "n_front": int(len(res.X)),
                "tolerance": self.spec.robust.tolerance, "level": level, "front_per_level": levels,
                "monte_carlo_designs": int(len(check)),
                "monte_carlo_ratio_median": float(np.median(ratio)) if ratio.size else float("nan"),
                "monte_carlo_ratio_max": float(ratio.max()) if ratio.size else float("nan")}
        return rob, info

    def _stage_verify(self, store: Store, *, executor: Executor | None = None, batch_size: int | None = None,
                      timeout: float | None = None, on_batch=None, **_: object) -> tuple[Verification, dict]:
        res = self._search_result(store)
        # a share of the budget goes to designs predicted to beat the reference in every objective
        # (those are the ones an engineer will choose from); the rest covers the whole front
        F_ref = orient(self.surrogates().predict(self.space.reference), self.surrogate_outputs(store),
                       self.kept_objectives(store))
        better = (res.F <= F_ref).all(axis=1)
        rows = select_for_verification(res.F, self.spec.verify.max_designs, preferred=better,
                                       share=self.spec.verify.improving_share)
        X = res.X[rows]
        fp = self.model.fingerprint()
        keys = [design_key(fp, x) for x in X]
        store.put_designs("verify", X, keys)
        self._simulate(store, executor or self.executor(), batch_size, timeout, on_batch, role="verify")
        outputs = self.surrogate_outputs(store)
        roles, all_keys, Xv, Yv, status, message = store.table(
            [(c.name, len(c.indexes)) for c in self.model.conditions], "verify")
        cols = [self.model.index_names.index(n) for n in outputs]
        Y_exact = Yv[:, cols]
        ok = np.array([s == "ok" for s in status], dtype=bool)
        Y_pred = res.Y[rows]
        objectives = self.kept_objectives(store)
        F_exact = orient(Y_exact, outputs, objectives)
        # indexes that approach zero are compared in % of their spread over the exact runs
        _, Y_train, _ = self._exact(store, "train", outputs)
        spread = Y_train.max(axis=0) - Y_train.min(axis=0) if len(Y_train) else np.ones(len(outputs))
        near_zero = np.abs(Y_exact[ok]).min(axis=0) < 0.01 * spread if ok.any() else np.zeros(len(outputs), bool)
        scale = None
        if near_zero.any():
            # per-value denominators elsewhere: broadcast |exact| row by row
            scale = np.where(near_zero, spread, np.abs(Y_exact))
        ver = compare_verified(Y_pred, Y_exact, ok, outputs, F_exact,
                               scale=None if scale is None else scale[ok])
        np.savez(self.artifacts / "verify.npz", rows=rows, X=X, Y_pred=Y_pred, Y_exact=Y_exact, ok=ok,
                 front=ver.front)
        info = {"outputs": list(outputs), "n_verified": int(len(rows)), "n_ok": int(ok.sum()),
                "mean_error": ver.mean_error.tolist(), "max_error": ver.max_error.tolist(),
                "still_nondominated": ver.still_nondominated, "n_front": int(ver.front.sum()),
                "failures": [m for m, s in zip(message, status) if s != "ok"][:20]}
        return ver, info

    def _stage_decide(self, store: Store, **_: object) -> tuple[dict, dict]:
        outputs = self.surrogate_outputs(store)
        objectives = self.kept_objectives(store)
        with np.load(self.artifacts / "verify.npz") as z:
            X, Y, ok = z["X"], z["Y_exact"], z["ok"]
        _, Y_ref, _ = self._exact(store, "reference", outputs)
        if len(Y_ref) == 0:
            raise ConfigError(f"{self.path}: the reference design failed in the exact model; no comparison possible")
        y_ref = Y_ref[0]
        if not ok.any():
            raise ConfigError(f"{self.path}: every verified design failed in the exact model (see "
                              f"`chassisopt status {self.path}`); nothing to decide from")
        # pick among the verified designs that meet every constraint on their exact values,
        # non-dominated among themselves (an infeasible design must not hide a feasible one)
        cand = ok.copy()
        for c in self.constraints():
            if c.name in outputs:
                cand &= c.satisfied(Y[:, outputs.index(c.name)])
            else:
                cand &= c.satisfied(X[:, self.space.index(c.name)])
        rows = np.flatnonzero(cand)
        if rows.size == 0:
            raise ConfigError(f"{self.path}: no verified design meets every constraint on its exact values; "
                              "relax the constraints or verify more designs (verify.max_designs)")
        rows = rows[nondominated(orient(Y[rows], outputs, objectives), keep_duplicates=True)]
        F = orient(Y[rows], outputs, objectives)
        d = self.spec.decide
        i = rows[choose_design(Y[rows], F, y_ref, outputs, objectives, pick=d.pick, index=d.index,
                               weights=d.weights, reference=d.reference)]
        other = "mean" if d.pick == "balanced" else "balanced"
        j = rows[choose_design(Y[rows], F, y_ref, outputs, objectives, pick=other)]
        # ranking inside the verified front: k-optimality (stays non-dominated when any k objectives
        # are dropped) and the knee
        kopt = k_optimality(F)
        knee = int(rows[knee_point(F)]) if len(rows) > 1 else int(rows[0])
        units = {f: idx.unit for f, idx in self.model.indexes}
        chosen = improvement_table(Y[i], y_ref, outputs, objectives, units, label=f"chosen design ({d.pick})")
        balanced = improvement_table(Y[j], y_ref, outputs, objectives, units,
                                     label="best-balanced design" if other == "balanced" else
                                     "design with the largest mean improvement")
        result = {"chosen": chosen, "balanced": balanced, "X_chosen": X[i], "X_balanced": X[j]}
        info = {"chosen_row": int(i), "balanced_row": int(j), "pick": d.pick,
                "x_chosen": dict(zip(self.space.names, map(float, X[i]))),
                "x_balanced": dict(zip(self.space.names, map(float, X[j]))),
                "average_improvement": chosen.average_improvement,
                "balanced_average_improvement": balanced.average_improvement,
                "delta": dict(zip(chosen.names, map(float, chosen.delta))),
                "table": chosen.to_text(), "balanced_table": balanced.to_text(),
                "k_optimality": {str(int(r)): int(k) for r, k in zip(rows, kopt)},
                "max_k_optimality": int(kopt.max()), "knee_row": knee,
                "chosen_k_optimality": int(kopt[list(rows).index(i)])}
        return result, info

    # -- reading -----------------------------------------------------------------
    def results(self, role: str | None = None):
        """``(roles, keys, X, Y, status, message)`` from the store; see :meth:`Store.table`."""
        with self.store(readonly=True) as store:
            return store.table([(c.name, len(c.indexes)) for c in self.model.conditions], role)

    def status(self) -> StudyStatus:
        with self.store(readonly=True) as store:
            roles, keys, _ = store.designs()
            per_role: dict[str, int] = {}
            for r in roles:
                per_role[r] = per_role.get(r, 0) + 1
            conditions = {c.name for c in self.model.conditions}
            counts = store.status_counts()
            return StudyStatus(store.stages(), per_role, counts, len(set(keys)) * len(conditions),
                               store.last_failure())

    def dataframe(self):
        """Designs, statuses and index values as a pandas DataFrame (one row per design)."""
        from .report.query import design_frame

        return design_frame(*self.results(), self.space.names, self.model.index_names)

    def export(self, fmt: str, output: str | Path | None = None) -> Path:
        """Write the results table as ``results.csv`` or ``results.parquet``; returns the path."""
        if fmt not in ("csv", "parquet"):
            raise ConfigError(f"--format: {fmt!r} is not one of csv, parquet")
        out = Path(output) if output else self.folder / f"results.{fmt}"
        frame = self.dataframe()
        out.parent.mkdir(parents=True, exist_ok=True)
        if fmt == "csv":
            frame.to_csv(out, index=False)
        else:
            frame.to_parquet(out, index=False)
        return out
