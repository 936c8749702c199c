"""The ``infill`` stage of a study: rounds of exact runs through the study's engine and store.

Each round is :func:`chassisopt.infill.infill_round`; this module gives it what a study
has: the exact model through :func:`chassisopt.study.stages.simulate_stored` (so the
round's runs are batched, parallel, failure-tolerant and stored like every other run,
under the role ``infill_NNN`` of round NNN), the surrogates the ``fit`` stage chose refitted on every
exact run (kriging warm-started from its last length scales), and persistence: after each
round its state is written to ``artifacts/infill/round_NNN.npz`` and ``.json``, so a
killed study starts again at the next round, and a round killed halfway runs again
choosing the same designs (its seed depends only on the state before it), whose finished
evaluations the store already holds.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..infill import Aim, InfillState, RoundResult, StopCriterion, infill_round, start_infill
from ..objectives import Objective, orient
from ..errors import ConfigError
from ..progress import task
from ..records import FitRecord, InfillRecord
from ..store import Store, design_key
from ..surrogates import SurrogateSet, make_surrogate, surrogate_class

if TYPE_CHECKING:
    from .study import Study

__all__ = ["run_infill", "refit_chosen", "infill_folder", "finished_rounds", "surrogates_path", "decision_designs",
           "decision_aim"]

_FORMAT = 1


def infill_folder(study: "Study") -> Path:
    """Where the rounds' states and the refitted surrogates live."""
    return study.artifacts / "infill"


def surrogates_path(study: "Study", *, stage: str = "latest") -> Path:
    """Where the study's chosen surrogates are.

    ``stage="fit"``: those the ``fit`` stage fitted and validated on the design of
    experiments; ``"latest"``: those the search and the stages after it use, refitted on
    every exact run after infill rounds (``artifacts/infill/surrogates``), else the fit's.

    Raises
    ------
    ConfigError
        Nothing fitted yet.
    """
    path = study.artifacts / "surrogates"
    if stage == "latest" and (study.artifacts / "infill" / "surrogates").exists() and study.db_path.exists():
        with study.store(readonly=True) as store:
            st = store.stage("infill")
        if st is not None and st[0] == "done" and st[1].get("n_rounds", 0) > 0:
            path = study.artifacts / "infill" / "surrogates"
    if not path.exists():
        raise ConfigError(f"{study.path}: no fitted surrogates yet: run `chassisopt fit {study.path}`")
    return path


def refit_chosen(choice: tuple[str, ...], params: Mapping[str, Mapping[str, Any]], names: tuple[str, ...],
                 lower: np.ndarray, upper: np.ndarray, *, seed: int = 0
                 ) -> Callable[[np.ndarray, np.ndarray, Mapping[str, Any] | None], tuple[SurrogateSet, dict]]:
    """A fit function for the rounds: each output's chosen kind fitted again on the exact runs so far.

    Each kind is fitted once on the outputs that chose it, with the study's ``[fit.params]``
    and, where the kind draws random numbers and the study file gives no ``random_state``, one
    seeded from *seed* (so a round gives the same surrogates in any process); a kriging fit
    starts from the last round's length scales without restarts (the ``warm`` it returns).
    """

    def fit(X: np.ndarray, Y: np.ndarray, warm: Mapping[str, Any] | None) -> tuple[SurrogateSet, dict]:
        members, columns, new_warm = {}, [None] * len(choice), {}
        for kind in dict.fromkeys(choice):
            cols = [j for j, c in enumerate(choice) if c == kind]
            kw = dict(params.get(kind, {}))
            if "random_state" in surrogate_class(kind)._param_names() and kw.get("random_state") is None:
                kw["random_state"] = int(np.random.default_rng([seed, len(kind)]).integers(0, 2**31 - 1))
            if kind == "kriging" and warm is not None and "kriging" in warm:
                kw.update(length_scale=np.asarray(warm["kriging"]), n_restarts=0)
            sur = make_surrogate(kind, **kw).fit(X, Y[:, cols], lower=lower, upper=upper)
            members[kind] = sur
            for k, j in enumerate(cols):
                columns[j] = (kind, k)
            if kind == "kriging":
                new_warm["kriging"] = np.asarray(sur.length_scales_).copy()
        return SurrogateSet(members, columns, names=names), new_warm  # type: ignore[arg-type]

    return fit


def _save_state(folder: Path, state: InfillState, result: RoundResult, digest: str) -> None:
    arrays = {"X": state.X, "Y": state.Y, "ok": state.ok, "lower": state.lower, "upper": state.upper}
    arrays.update({f"warm.{k}": np.asarray(v) for k, v in (state.warm or {}).items()})
    info = {"format": _FORMAT, "digest": digest, "rounds_done": state.rounds_done, "n_initial": state.n_initial,
            "hypervolume": state.hypervolume, "seed": state.seed,
            "source_gain": list(state.source_gain) if state.source_gain is not None else None,
            "round": _round_info(result)}
    stem = folder / f"round_{result.round:03d}"
    np.savez(str(stem) + ".tmp.npz", **arrays)
    Path(str(stem) + ".tmp.npz").replace(str(stem) + ".npz")
    # the JSON last: a round counts as finished only when both files are there
    Path(str(stem) + ".tmp.json").write_text(json.dumps(info), encoding="utf-8")
    Path(str(stem) + ".tmp.json").replace(str(stem) + ".json")


def _load_states(folder: Path, digest: str) -> tuple[InfillState | None, list[dict]]:
    """The state after the last finished round and every finished round's summary (rounds of this
    stage's *digest* only: those of other inputs are not resumed)."""
    rounds, state = [], None
    for r in range(100_000):
        stem = folder / f"round_{r:03d}"
        if not (Path(str(stem) + ".json").exists() and Path(str(stem) + ".npz").exists()):
            break
        info = json.loads(Path(str(stem) + ".json").read_text(encoding="utf-8"))
        if info.get("format") != _FORMAT or info.get("digest") != digest:
            break
        with np.load(str(stem) + ".npz") as z:
            warm = {k.removeprefix("warm."): z[k] for k in z.files if k.startswith("warm.")}
            state = InfillState(X=z["X"], Y=z["Y"], ok=z["ok"].astype(bool), rounds_done=info["rounds_done"],
                                n_initial=info["n_initial"], lower=z["lower"], upper=z["upper"],
                                hypervolume=info["hypervolume"], seed=info["seed"], warm=warm or None,
                                source_gain=tuple(info["source_gain"]) if info["source_gain"] else None)
        rounds.append(info["round"])
    return state, rounds


def finished_rounds(study: "Study", store: Store) -> list[dict]:
    """The summaries of the infill rounds finished so far (also while the stage runs), oldest first."""
    folder = infill_folder(study)
    digest = study.stage_digest(store, "infill")
    out = []
    for r in range(100_000):
        file = folder / f"round_{r:03d}.json"
        if not file.exists():
            break
        info = json.loads(file.read_text(encoding="utf-8"))
        if info.get("format") != _FORMAT or info.get("digest") != digest:
            break
        out.append(info["round"])
    return out


def _round_info(result: RoundResult) -> dict:
    return {"round": result.round, "n_added": result.n_added, "n_ok": int(result.ok_added.sum()),
            "n_runs": result.n_runs, "hypervolume": float(result.hypervolume),
            "hypervolume_gain": float(result.hypervolume_gain), "hypervolume_estimated": result.hypervolume_estimated,
            "verification_error": float(result.verification_error),
            "balanced_score": float(result.balanced_score), "mean_score": float(result.mean_score),
            "score_gain": float(result.score_gain), "scored_on_aim": result.scored_on_aim,
            "stop": bool(result.stop), "seconds": float(result.seconds), "fit_seconds": float(result.fit_seconds),
            "search_seconds": float(result.search_seconds)}


def decision_aim(decide: Any, y_ref: np.ndarray, names: Sequence[str], objectives: Sequence[Objective],
                 fallback_scale: np.ndarray) -> tuple[Aim, ...]:
    """The ``[decide]`` pick as the achievement functions the rounds aim at.

    ``balanced`` and ``mean``: the reference design's oriented objectives as the
    aspiration point and their magnitudes as scales, so that the achievement is the
    largest loss against the reference in % of it (the balanced pick's criterion),
    and the same with the sum of the losses deciding (``augment`` 1: the mean pick's
    criterion, the worst loss counted once more); both are aimed at, the pick's own
    first, since the summary reports both the pick and the verified design with the
    largest mean improvement. ``reference``: the
    aspiration values given, the reference design's elsewhere. ``weights``: the
    weights on the balanced aim; ``index``: that objective weighted a thousand times
    the others. A target objective is scaled by its target (by the reference's value
    for a target of zero), an objective whose reference value is zero by
    *fallback_scale* (the initial front's range).

    Parameters
    ----------
    decide : DecideSpec
        The ``[decide]`` section (``pick``, ``index``, ``weights``, ``reference``).
    y_ref : ndarray of shape (len(names),)
        The reference design's exact values.
    fallback_scale : ndarray of shape (n_objectives,)
    """
    obj_names = [o.name for o in objectives]
    z = orient(np.asarray(y_ref, float)[None, :], names, objectives)[0]
    cols = [list(names).index(o.name) for o in objectives]
    scale = np.array([abs(o.target) if o.sense == "target" and o.target else abs(y_ref[j])
                      for o, j in zip(objectives, cols)], dtype=float)
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, np.asarray(fallback_scale, float))
    weights = None
    if decide.pick == "reference":
        for n, v in decide.reference.items():
            if n in obj_names:  # an aspiration on an objective the reduction dropped does not steer
                z[obj_names.index(n)] = objectives[obj_names.index(n)].oriented(np.array([float(v)]))[0]
    elif decide.pick == "weights":
        w = np.array([float(decide.weights.get(n, 0.0)) for n in obj_names])
        weights = np.where(w > 0, w, 1e-3 * max(w.max(), 1.0))
    elif decide.pick == "index" and decide.index in obj_names:
        weights = np.where(np.array(obj_names) == decide.index, 1.0, 1e-3)
    # what decide.improvements counts: no target, no index whose reference value is 0
    scored = np.array([o.sense != "target" and np.isfinite(y_ref[j]) and y_ref[j] != 0
                       for o, j in zip(objectives, cols)])
    if decide.pick in ("balanced", "mean"):
        balanced, mean = Aim(z, scale, scored=scored), Aim(z, scale, augment=1.0, scored=scored)
        return (mean, balanced) if decide.pick == "mean" else (balanced, mean)
    return (Aim(z, scale, weights, scored=scored),)


def run_infill(study: "Study", store: Store, *, simulate: Callable[..., object],
               on_round: Callable[[dict], None] | None = None) -> InfillRecord:
    """The ``infill`` stage: rounds until ``[infill] budget`` exact runs are spent or ``[infill.stop]`` holds.

    Parameters
    ----------
    simulate : callable
        ``simulate(role)``: runs every missing evaluation of the stored designs of *role*
        (the study's engine and executor).
    on_round : callable, optional
        Called with each round's summary (a dict, see :class:`~chassisopt.records.InfillRecord`).
    """
    spec = study.spec.infill
    start = time.perf_counter()
    folder = infill_folder(study)
    if spec.budget == 0:
        return InfillRecord(budget=0, per_round=spec.per_round, stopped="off", n_rounds=0, n_added=0)
    folder.mkdir(parents=True, exist_ok=True)
    names = study.surrogate_outputs(store)
    objectives = study.kept_objectives(store)
    constraints = study.constraints()
    space = study.space
    fitted = study.read(FitRecord, store=store)
    params = {k: dict(v) for k, v in study.spec.fit.params.items()}
    fit = refit_chosen(tuple(fitted.choice), params, tuple(names), space.lower, space.upper,
                       seed=study.spec.study.seed)
    fp = study.model.fingerprint()
    layout = [(c.name, len(c.indexes)) for c in study.model.conditions]
    cols = [study.model.index_names.index(n) for n in names]

    def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # each round's designs are a role of their own: infill_000, infill_001, ...
        role = f"infill_{len(rounds):03d}"
        keys = [design_key(fp, x) for x in X]
        store.put_designs(role, X, keys)
        simulate(role)
        _, stored_keys, _, Y, status, _ = store.table(layout, role)
        by_key = {k: (y, s == "ok") for k, y, s in zip(stored_keys, Y, status)}
        rows = [by_key.get(k, (np.full(len(study.model.index_names), np.nan), False)) for k in keys]
        return np.array([y[cols] for y, _ in rows]), np.array([o for _, o in rows], dtype=bool)

    digest = study.stage_digest(store, "infill")
    state, rounds = _load_states(folder, digest)
    if state is None:
        X0, Y0 = [], []
        for role in ("train", "validation", "reference"):
            X, Y, _ = study.exact(store, role, names)
            X0.append(X)
            Y0.append(Y)
        X0a, Y0a = np.vstack(X0), np.vstack(Y0)
        state = start_infill(X0a, Y0a, np.ones(len(X0a), bool), space, names, objectives, constraints,
                             rng=study.spec.study.seed)
    stop = StopCriterion(spec.stop.hypervolume_gain, spec.stop.verification_error, spec.stop.score_gain)
    _, Y_ref, _ = study.exact(store, "reference", names)
    aim = decision_aim(study.spec.decide, Y_ref[0], names, objectives, state.upper - state.lower) \
        if len(Y_ref) else None
    stopped = "criterion" if rounds and rounds[-1]["stop"] else "budget"
    with task("infill", spec.budget, unit="infill runs", start=state.n_runs - state.n_initial) as progress:
        while stopped != "criterion" and state.n_runs - state.n_initial < spec.budget:
            n = min(spec.per_round, spec.budget - (state.n_runs - state.n_initial))
            result, state = infill_round(state, evaluate, fit, space, names, objectives, constraints, per_round=n,
                                         stop=stop, kappa=spec.kappa, n_candidates=spec.candidates,
                                         n_generations=spec.generations, aim=aim,
                                         constraint_margin=spec.constraint_margin,
                                         trust_radius=spec.trust_radius, batch=spec.batch,
                                         aim_share=spec.aim_share)
            _save_state(folder, state, result, digest)
            rounds.append(_round_info(result))
            progress.update(state.n_runs - state.n_initial, rounds=len(rounds))
            if on_round is not None:
                on_round(rounds[-1])
            if result.stop:
                stopped = "criterion"
    # the surrogates the search and the stages after it use: refitted on every exact run
    final, _ = fit(state.X[state.ok], state.Y[state.ok], state.warm)
    final.save(folder / "surrogates")
    return InfillRecord(budget=spec.budget, per_round=spec.per_round, stopped=stopped, n_rounds=len(rounds),
                        n_added=state.n_runs - state.n_initial, rounds=rounds,
                        seconds=time.perf_counter() - start)


def decision_designs(study: "Study", store: Store, X_verify: np.ndarray, Y_verify: np.ndarray,
                     ok_verify: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Every exact design the decision chooses from: the verified ones, then the infill rounds' own.

    The infill rounds ran their designs through the exact model like the ``verify`` stage
    did, so the decision may pick any of them; their rows follow the verified designs',
    round by round (a design already verified is not repeated). Without finished rounds
    the designs are the verified ones alone, unchanged.

    Parameters
    ----------
    X_verify : ndarray of shape (n_verify, n_vars)
    Y_verify : ndarray of shape (n_verify, n_outputs)
        Their exact values of the surrogate outputs.
    ok_verify : ndarray of shape (n_verify,) of bool

    Returns
    -------
    (X, Y, ok, Y_every, sources)
        ``X`` of shape (n, n_vars), ``Y`` of shape (n, n_outputs), ``ok`` of shape (n,),
        ``Y_every`` of shape (n, n_indexes): every index of the model, NaN where it failed, and
        ``sources``, what each row is (``verified design 3``, ``infill round 1, design 2``;
        numbered from 0 as the stored tables are).
    """
    names = list(study.model.index_names)
    cols = [names.index(n) for n in study.surrogate_outputs(store)]
    layout = [(c.name, len(c.indexes)) for c in study.model.conditions]
    fp = study.model.fingerprint()
    _, keys, _, Y_stored, _, _ = store.table(layout, "verify")
    by_key = dict(zip(keys, Y_stored))
    seen = [design_key(fp, x) for x in X_verify]
    Y_every = [by_key.get(k, np.full(len(names), np.nan)) for k in seen]
    X_out, Y_out, ok_out = [np.asarray(X_verify, float)], [np.asarray(Y_verify, float)], [np.asarray(ok_verify, bool)]
    sources = [f"verified design {i}" for i in range(len(X_verify))]
    st = store.stage("infill")
    n_rounds = int(st[1].get("n_rounds", 0)) if st is not None and st[0] == "done" else 0
    known = set(seen)
    for r in range(n_rounds):
        _, rkeys, rX, rY, status, _ = store.table(layout, f"infill_{r:03d}")
        fresh = [i for i, k in enumerate(rkeys) if k not in known]
        known.update(rkeys)
        if not fresh:
            continue
        X_out.append(rX[fresh])
        Y_out.append(rY[fresh][:, cols])
        ok_out.append(np.array([status[i] == "ok" for i in fresh], dtype=bool))
        Y_every.extend(rY[i] for i in fresh)
        sources.extend(f"infill round {r}, design {i}" for i in fresh)
    Y_all = np.array(Y_every, dtype=float).reshape(-1, len(names))
    return np.vstack(X_out), np.vstack(Y_out), np.concatenate(ok_out), Y_all, sources
