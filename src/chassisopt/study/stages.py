"""The stages of a study: an explicit table, what each depends on, and each stage's body.

Every body gathers its inputs from the study (its model, objectives, constraints and
study-file sections) and from the store (the exact runs and the records of the stages
before it), calls the method's plain function for the work itself
(:func:`chassisopt.reduce.reduce_indexes`, :func:`chassisopt.surrogates.compare_surrogates`,
:func:`chassisopt.search.search`, :func:`chassisopt.robust.check_front`,
:func:`chassisopt.verify.verify_front`, :func:`chassisopt.decide.decide`) and returns
the stage's typed record (:mod:`chassisopt.records`). :class:`~chassisopt.study.Study`
persists the record and chains the stages in the order of :data:`TABLE`.

A stage's digest chains on the output of the stage before it and on the study-file
sections the stage reads (:attr:`Stage.sections`), so that a change of ``[search]``
reruns the search and everything after it, and nothing before.

The last stage, ``report``, only reads: its writer is found through the
``chassisopt.report`` entry point (the HTML report of :mod:`chassisopt.report`), so
that the study layer never imports a reader.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..decide import at_bounds, decide
from ..doe import Design
from ..errors import ConfigError, SimulationError
from ..objectives import orient
from ..progress import task
from ..records import (DecisionRecord, FitRecord, InfillRecord, ReductionRecord, RobustRecord, SearchRecord,
                       StageRecord, VerifyRecord)
from ..reduce import reduce_indexes
from ..robust import check_front
from ..search import search
from ..simulate.engine import BatchRecord, SimulationSummary, simulate
from ..simulate.executors import Executor
from ..simulate.function import FunctionModel
from ..store import Store, design_key
from ..surrogates import compare_surrogates
from ..verify import select_for_verification, verify_front
from ..front import optimise_front
from ..threads import one_blas_thread
from .build import code_digest
from .rounds import decision_designs, run_infill

from .results import StageResult

if TYPE_CHECKING:
    from .study import Study

__all__ = ["Stage", "TABLE", "STAGES", "COMPUTING", "stage", "stage_digest", "report_writer", "record_time",
           "stage_times"]


@dataclass(frozen=True)
class Stage:
    """One stage after ``simulate``.

    Attributes
    ----------
    name : str
    sections : tuple of str
        The study-file sections the stage reads (besides the stages before it).
    body : callable
        ``body(study, store, **run_options) -> StageRecord``.
    """

    name: str
    sections: tuple[str, ...]
    body: Callable[..., StageRecord]


#: the study database's meta key of the stage times
_TIMES_KEY = "stage_seconds"


def record_time(store: Store, name: str, seconds: float) -> None:
    """Store the wall time of stage *name* (the last time it computed) in the study database."""
    times = dict(store.get_meta(_TIMES_KEY) or {})
    times[name] = {"seconds": float(seconds), "at": time.time()}
    store.set_meta(**{_TIMES_KEY: times})


def stage_times(store: Store) -> dict[str, dict[str, float]]:
    """``{stage: {"seconds": wall time, "at": epoch seconds}}``: each stage's last computation."""
    return dict(store.get_meta(_TIMES_KEY) or {})


def _timed(name: str, body: Callable[..., StageRecord]) -> Callable[..., StageRecord]:
    """*body* with its wall time recorded under *name* when it finishes."""

    def timed(study: "Study", store: Store, **options: Any) -> StageRecord:
        start = time.perf_counter()
        result = body(study, store, **options)
        record_time(store, name, time.perf_counter() - start)
        return result

    timed.__name__ = timed.__qualname__ = body.__name__
    timed.__doc__ = body.__doc__
    return timed


def record_designs(study: "Study", store: Store) -> Design:
    """Stage 1: draw the designs of experiments and record them in *store* (idempotent)."""
    design = study.design()
    fp = study.model.fingerprint()
    stored = store.stage("doe")
    if stored is None or stored[0] != "done" or stored[1].get("validation") != len(design.validation):
        for role, X in design.roles():
            store.put_designs(role, X, [design_key(fp, x) for x in X])
        store.set_meta(digest=study.digest(), study=study.spec.study.name, model=study.model.name,
                       fingerprint=fp, variables=list(study.space.names),
                       units=[v.unit for v in study.space], index_names=list(study.model.index_names),
                       conditions=[[c.name, [i.name for i in c.indexes]] for c in study.model.conditions],
                       code_digest=code_digest(study.spec, study.folder))
        store.set_stage("doe", "done", train=len(design.train), validation=len(design.validation))
    return design


def simulate_stored(study: "Study", store: Store, executor: Executor, batch_size: int | None, timeout: float | None,
                    on_batch: Callable[[BatchRecord, int, int], None] | None, role: str | None = None
                    ) -> tuple[SimulationSummary, int]:
    """Stage 2 (and the exact runs of ``verify``): every missing evaluation of the stored designs of *role*."""
    roles, keys, X = store.designs(role)
    done = store.done()
    conditions = [c.name for c in study.model.conditions]
    unique = dict.fromkeys(keys)
    total = len(unique) * len(conditions)
    skipped = sum((k, c) in done for k in unique for c in conditions)
    finished, failed = skipped, 0
    name = "simulate" if role is None else f"simulate_{role}"
    store.set_stage(name, "running", total=total)
    start = time.perf_counter()
    # a Python function model whose output has the wrong number of columns is said in one line: a batch
    # failing on its shape waits (not stored) until the reference design's own verdict; a reference that
    # fails on its shape stops the run, anything else lets the waiting batches be stored
    references = {k for k, r in zip(keys, roles) if r == "reference"} \
        if role is None and isinstance(study.model, FunctionModel) else set()
    pending = bool(references) and not any((k, c) in done for k in references for c in conditions)
    waiting: list[BatchRecord] = []

    def shape_failures(rec: BatchRecord, among: set[str] | None = None) -> list[str]:
        return [m for k, m, st in zip(rec.keys, rec.evaluation.message, rec.evaluation.status)
                if st != "ok" and "returned shape" in m and (among is None or k in among)]

    with task(name, total, unit="evaluations", start=skipped) as progress:
        def store_record(rec: BatchRecord) -> None:
            nonlocal finished, failed
            store.put_evaluations(rec.condition, rec.keys, rec.evaluation.Y, rec.evaluation.status,
                                  rec.evaluation.message, rec.seconds)
            finished += len(rec.keys)
            failed += rec.evaluation.n_failed
            progress.update(finished, failed=failed)
            if on_batch is not None:
                on_batch(rec, finished, total)

        def record(rec: BatchRecord) -> None:
            nonlocal pending
            if pending and references & set(rec.keys):
                wrong = shape_failures(rec, references)
                if wrong:
                    raise ConfigError(f"{study.path}: study.model: on the reference design, {wrong[0]}; give one "
                                      "[indexes] table per column of the model's output, in order")
                pending = False
                for held in waiting:
                    store_record(held)
                waiting.clear()
            if pending and shape_failures(rec):
                waiting.append(rec)
                return
            store_record(rec)

        summary = simulate(study.model, X, keys, executor=executor, done=done,
                           batch_size=batch_size or study.spec.run.batch_size,
                           timeout=timeout if timeout is not None else study.spec.run.timeout,
                           on_batch=record)
        for held in waiting:
            store_record(held)
    store.set_stage(name, "done", total=total, **{f"n_{k}": v for k, v in store.status_counts().items()})
    if finished > skipped:
        record_time(store, name, time.perf_counter() - start)
    return summary, skipped


def _check_some_design_complete(store: Store, keys: Mapping[str, None], conditions: list[str]) -> None:
    """Raise SimulationError, naming the first failure, when no design ran ok in every condition."""
    ok: dict[str, int] = {}
    first = None
    for row in store.evaluations():
        if row.design not in keys:
            continue
        if row.status == "ok":
            ok[row.design] = ok.get(row.design, 0) + 1
        elif first is None:
            first = row
    if first is None or any(n == len(conditions) for n in ok.values()):
        return
    raise SimulationError(f"simulate: all {len(keys)} designs failed (none ran ok in every condition); the "
                          f"first failure: design {first.design} in {first.condition or 'its condition'}: "
                          f"{first.status}: {first.message}")


def _reduce(study: "Study", store: Store, **_: object) -> ReductionRecord:
    objectives = study.objectives()
    names = [o.name for o in objectives]
    _, Y, _ = study.exact(store, "train", names)
    if len(Y) == 0:
        _check_some_design_complete(store, dict.fromkeys(store.designs("train").keys),
                                    [c.name for c in study.model.conditions])
    d = study.spec.decide
    # goal-programming targets and whatever the decision names are never dropped
    keep = [o.name for o in objectives if o.sense == "target" or o.name == d.index or o.name in d.weights
            or o.name in d.reference]
    red = reduce_indexes(orient(Y, names, objectives), names, threshold=study.spec.reduce.threshold,
                         threshold_conflict=study.spec.reduce.conflict, keep=keep)
    return ReductionRecord(kept=list(red.kept), represented_by=red.represented_by,
                           conflicting=[list(c) for c in red.conflicting], names=list(red.names),
                           threshold=red.threshold, correlation=red.correlation)


def _fit(study: "Study", store: Store, **_: object) -> FitRecord:
    names = study.surrogate_outputs(store)
    X_tr, Y_tr, _ = study.exact(store, "train", names)
    X_va, Y_va, _ = study.exact(store, "validation", names)
    if len(X_va) == 0:
        raise ConfigError(f"{study.path}: doe.validation: the fit needs validation designs that succeeded "
                          f"(got {study.spec.doe.validation} designs, {len(X_va)} ok); set doe.validation = 100")
    with one_blas_thread():
        cmp = compare_surrogates(X_tr, Y_tr, X_va, Y_va, kinds=study.spec.fit.kinds,
                                 params={k: dict(v) for k, v in study.spec.fit.params.items()}, names=names,
                                 lower=study.space.lower, upper=study.space.upper, cv_folds=study.spec.fit.folds,
                                 rng=study.spec.study.seed)
    chosen = cmp.surrogate_set()
    chosen.save(study.artifacts / "surrogates")
    summary = {k: {c: float(v) for c, v in cmp.summary.loc[k].items()} for k in cmp.kinds}
    per_output = {f"{o}|{k}": {c: (v if isinstance(v, str) else float(v)) for c, v in row.items()}
                  for (o, k), row in cmp.per_output.iterrows()}
    return FitRecord(outputs=list(names), choice=list(chosen.choice), summary=summary, per_output=per_output,
                     failed=dict(cmp.failed), table=cmp.to_text(), n_train=cmp.n_train,
                     n_validation=cmp.n_validation)


def _infill(study: "Study", store: Store, **options: Any) -> InfillRecord:
    def simulate(role: str) -> None:
        study.simulate(store, options.get("executor") or study.executor(), options.get("batch_size"),
                       options.get("timeout"), options.get("on_batch"), role=role)

    with one_blas_thread():  # the rounds refit the surrogates
        return run_infill(study, store, simulate=simulate, on_round=options.get("on_round"))


def _search(study: "Study", store: Store, **_: object) -> SearchRecord:
    names = study.surrogate_outputs(store)
    sset = study.surrogates()
    units = {**{v.name: v.unit for v in study.space}, **{f: i.unit for f, i in study.model.indexes}}
    # the candidates' own sequence, apart from the design of experiments' (the study's seed)
    seed = study.spec.study.seed + 1
    spec = study.spec.search
    objectives, constraints = study.kept_objectives(store), study.constraints()
    with task("search", spec.n, unit="candidates") as progress:
        res = search(sset.predict, study.space, names, objectives, constraints, n=spec.n, chunk=spec.chunk,
                     rng=seed, units=units, stages=sset.output_stages(), on_chunk=progress.advance)
    if spec.method == "sample":
        return SearchRecord(outputs=list(names), objectives=list(res.objective_names),
                            n_candidates=res.n_candidates, n_feasible=res.n_feasible, n_front=int(len(res.ids)),
                            seconds=res.seconds, candidate_seed=seed, chunk=spec.chunk, X=res.X, Y=res.Y, F=res.F,
                            ids=res.ids, cloud_X=res.cloud_X, cloud_Y=res.cloud_Y)
    with task("optimise", spec.generations, unit="generations") as progress:
        def predict_generation(X: np.ndarray) -> np.ndarray:
            # one prediction per generation (the refinement's few after them count as the last)
            progress.update(min(progress.done + 1, spec.generations))
            return sset.predict(X)

        found = optimise_front(predict_generation, study.space, names, objectives, constraints, res,
                               n_generations=spec.generations, pop_size=spec.population, n_refine=spec.refine,
                               rng=seed)
    return SearchRecord(outputs=list(names), objectives=list(res.objective_names), n_candidates=res.n_candidates,
                        n_feasible=res.n_feasible, n_front=int(len(found.ids)), seconds=res.seconds + found.seconds,
                        candidate_seed=seed, chunk=spec.chunk, method="optimise", n_optimised=found.n_optimised,
                        refined=found.refined, X=found.X, Y=found.Y, F=found.F, ids=found.ids, cloud_X=res.cloud_X,
                        cloud_Y=res.cloud_Y)


def _robust(study: "Study", store: Store, **_: object) -> RobustRecord:
    res = study.read(SearchRecord, store=store)
    sset = study.surrogates()
    outputs = study.surrogate_outputs(store)
    cols = [outputs.index(o.name) for o in study.kept_objectives(store)]

    def predict(X: np.ndarray) -> np.ndarray:
        return sset.predict(X)[:, cols]

    def gradient(X: np.ndarray) -> np.ndarray:
        return sset.gradient(X, outputs=cols)

    return check_front(predict, res.X, res.F, tolerance=study.spec.robust.tolerance, level=study.spec.robust.level,
                       lower=study.space.lower, upper=study.space.upper, rng=study.spec.study.seed,
                       gradient=gradient)


def _verify(study: "Study", store: Store, **options: Any) -> VerifyRecord:
    res = study.read(SearchRecord, store=store)
    outputs = study.surrogate_outputs(store)
    objectives = study.kept_objectives(store)
    # a share of the budget goes to designs predicted to beat the reference in every objective
    # (those are the ones an engineer will choose from); the rest covers the whole front
    F_ref = orient(study.surrogates().predict(study.space.reference), outputs, objectives)
    better = (res.F <= F_ref).all(axis=1)
    rows = select_for_verification(res.F, study.spec.verify.max_designs, preferred=better,
                                   share=study.spec.verify.improving_share)
    if res.refined:
        # the designs refined toward the ideal point are where an aggregate pick lands: always verified
        rows = np.array(list(dict.fromkeys([*res.refined, *rows.tolist()]))[:study.spec.verify.max_designs],
                        dtype=rows.dtype)
    X = res.X[rows]
    fp = study.model.fingerprint()
    store.put_designs("verify", X, [design_key(fp, x) for x in X])
    study.simulate(store, options.get("executor") or study.executor(), options.get("batch_size"),
                   options.get("timeout"), options.get("on_batch"), role="verify")
    table = store.table([(c.name, len(c.indexes)) for c in study.model.conditions], "verify")
    _, _, _, Yv, status, message = table
    Y_exact = Yv[:, [study.model.index_names.index(n) for n in outputs]]
    ok = np.array([s == "ok" for s in status], dtype=bool)
    _, Y_train, _ = study.exact(store, "train", outputs)
    return verify_front(rows, X, res.Y[rows], Y_exact, ok, outputs, orient(Y_exact, outputs, objectives),
                        Y_train, failures=[m for m, s in zip(message, status) if s != "ok"],
                        constraints=study.constraints(), variables=study.space.names)


def _decide(study: "Study", store: Store, **_: object) -> DecisionRecord:
    outputs = study.surrogate_outputs(store)
    ver = study.read(VerifyRecord, store=store)
    _, Y_ref, _ = study.exact(store, "reference", outputs)
    if len(Y_ref) == 0:
        raise ConfigError(f"{study.path}: the reference design failed in the exact model; no comparison possible")
    d = study.spec.decide
    # every index of the verified designs and of the reference, for tables that show them all
    # the verified designs and the infill rounds' exact designs, the verified ones first
    X, Y, ok, Y_all, sources = decision_designs(study, store, ver.X, ver.Y_exact, ver.ok)
    names = list(study.model.index_names)
    _, y_ref_all, _ = study.exact(store, "reference", names)
    reduction = study.read(ReductionRecord, store=store)
    every = (Y_all, y_ref_all[0], names, study.objectives(), reduction.represented_by)
    rec = decide(X, Y, ok, Y_ref[0], outputs, study.space.names, study.kept_objectives(store),
                 study.constraints(), {f: idx.unit for f, idx in study.model.indexes}, pick=d.pick, index=d.index,
                 weights=d.weights, reference=d.reference, every=every, where=study.path)
    return dataclasses.replace(rec, chosen_source=sources[rec.chosen_row], balanced_source=sources[rec.balanced_row],
                               knee_source=sources[rec.knee_row], n_verified=len(ver.X),
                               chosen_at_bounds=at_bounds(rec.x_chosen, study.space))


#: the stages after ``simulate``, in order, with the study-file sections each reads
TABLE: tuple[Stage, ...] = (
    Stage("reduce", ("objectives", "reduce"), _timed("reduce", _reduce)),
    Stage("fit", ("constraints", "fit"), _timed("fit", _fit)),
    Stage("infill", ("constraints", "infill", "decide"), _timed("infill", _infill)),
    Stage("search", ("constraints", "search"), _timed("search", _search)),
    Stage("robust", ("robust",), _timed("robust", _robust)),
    Stage("verify", ("verify",), _timed("verify", _verify)),
    Stage("decide", ("decide",), _timed("decide", _decide)),
)
#: every stage of a study, in order
STAGES: tuple[str, ...] = ("doe", "simulate", *(s.name for s in TABLE), "report")
#: the stages that compute; ``report`` only reads what they left
COMPUTING: tuple[str, ...] = STAGES[:-1]
_BY_NAME = {s.name: s for s in TABLE}


def stage(name: str) -> Stage:
    """The stage called *name* (one after ``simulate``)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ConfigError(f"stage: {name!r} is not one of {', '.join(_BY_NAME)}") from None


def stage_digest(study: "Study", store: Store, name: str) -> str:
    """What fixes stage *name*'s result: the output of the stage before it and the sections it reads."""
    i = STAGES.index(name)
    previous = store.stage(STAGES[i - 1])
    # chain on what the previous stage produced (its "output" changes at every run, --force included)
    before = previous[1].get("output", previous[1].get("digest", "")) \
        if previous and STAGES[i - 1] not in ("doe", "simulate") else study.digest()
    sections = {sec: getattr(study.spec, sec) for sec in stage(name).sections}
    dumped = {k: (v.digest_dump() if hasattr(v, "digest_dump") else {n: e.model_dump() for n, e in v.items()})
              for k, v in sections.items()}
    if name == "reduce":
        # the objectives actually used (senses may come from the model, not the study file)
        dumped["used"] = [dataclasses.asdict(o) for o in study.objectives()]
    payload = json.dumps({"before": before, **dumped}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def report(study: "Study", store: Store, output: str | Path | None = None) -> StageResult:
    """The ``report`` stage: write the report unless one written since the last change is there.

    A report written since the last change of any stage, of the runs and of the
    ``[report]`` section is kept (``chassisopt report`` always writes it again). Any error
    is recorded as the stage's failure and returned, never raised.
    """
    # what the report shows: every stage's outcome, the runs, the [report] section
    seen = {n: (st[0], st[1].get("output"), st[1].get("error")) for n in COMPUTING
            if (st := store.stage(n)) is not None}
    payload = json.dumps({"stages": seen, "runs": store.status_counts(), "report": study.spec.report.model_dump(),
                          "digest": study.digest(), "output": str(output)}, sort_keys=True, default=str)
    digest = hashlib.sha256(payload.encode()).hexdigest()[:16]
    stored = store.stage("report")
    if stored is not None and stored[0] == "done" and stored[1].get("digest") == digest \
            and Path(stored[1].get("html", "")).exists():
        return StageResult("report", stored[1])
    start = time.perf_counter()
    try:
        written = report_writer()(study, output=output)
        info = {"html": str(written.html), "files": len(written.files), "missing": written.missing,
                "problems": written.problems, "seconds": written.seconds, "digest": digest}
        status = "done"
    except Exception as exc:  # noqa: BLE001 - a report failure must never abort the study
        info = {"error": f"{type(exc).__name__}: {exc}"}
        status = "failed"
    store.set_stage("report", status, **info)
    record_time(store, "report", time.perf_counter() - start)
    return StageResult("report", info, None, computed=status == "done")


def report_writer() -> Callable[..., Any]:
    """The report writer installed under the ``chassisopt.report`` entry point (``write_report(study, output=)``)."""
    found = importlib.metadata.entry_points(group="chassisopt.report", name="html")
    for entry in found:
        return entry.load()
    raise ConfigError("report: no report writer is installed (entry point 'chassisopt.report'); "
                      "reinstall chassisopt (`pip install -e .`)")
