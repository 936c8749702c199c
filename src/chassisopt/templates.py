"""Ready, commented study files for the built-in models (``chassisopt init``)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from .errors import ConfigError, suggest
from .registry import builtin_model
from .simulate.base import Model
from .studyfile import read_design_file

__all__ = ["study_template", "body_suspension_study", "BODY_SUSPENSION_AT_REFERENCE"]

#: The body-suspension variables that screening finds inert, ride and J-turn alike; the shipped example leaves
#: them out. They move no index by 1 % over their admissible ranges (docs/full_car_sweep.md,
#: docs/handling_sweep.md): the exponents of the front lower-arm y bushing and of the rear subframe x mount, and
#: the subframe z mounts. Over the example's ±30 % ranges ``chassisopt screen`` finds every one of the other 28
#: moving an index by 1 % or more (docs/full_car_changes.md).
BODY_SUSPENSION_AT_REFERENCE = (
    "lca_front_bushing_y_exponent",
    "subframe_front_mount_z_stiffness", "subframe_front_mount_z_linear_limit", "subframe_front_mount_z_exponent",
    "subframe_rear_mount_x_exponent",
    "subframe_rear_mount_z_stiffness", "subframe_rear_mount_z_linear_limit", "subframe_rear_mount_z_exponent",
)


def _num(value: float) -> str:
    text = f"{value:.6g}"
    return text if any(c in text for c in ".en") else text + ".0"


def _objective_lines(model: Model) -> list[str]:
    """The ``[objectives]`` body: a commented example, or every index when some are goal programming."""
    senses = {full: index for full, index in model.indexes}
    if not any(i.sense == "target" for i in senses.values()):
        return ["# default: every index, minimised. A target turns an index into goal programming:",
                f'# "{model.index_names[0]}" = {{ target = 1.0 }}']
    targets = model.targets()
    lines = ["# Goal programming: an index with a target is minimised as its deviation |y - target|",
             "# (targets default to the reference car's values); {} keeps an index's default sense.",
             "# Listing objectives here replaces the default of every index: keep the ones you want."]
    for full, index in model.indexes:
        if index.sense == "target" and full in targets:
            lines.append(f'"{full}" = {{ target = {_num(round(targets[full], 6))} }}   # {index.unit}, reference car')
        else:
            lines.append(f'"{full}" = {{}}')
    return lines


def study_template(model_name: str, *, name: str | None = None, n: int | None = None,
                   validation: int | None = None, seed: int = 1, executor: str = "processes",
                   candidates: int = 1_000_000, verify: int = 200, reference_from: str | Path | None = None,
                   study_folder: str | Path = ".", infill: int | None = None, per_round: int | None = None,
                   method: str = "optimise", score_gain: float = 0.005) -> str:
    """The text of a study file for built-in model *model_name*, every variable and condition listed.

    With *reference_from* (a design file, e.g. the ``chosen.toml`` of a report), the study reads its
    reference design from that file (``[study] reference_from``) and its ranges lie around it.

    The search optimises on the surrogates (*method* ``"optimise"``) and *infill* exact runs
    (default: as many as the design of experiments) are spent in rounds of *per_round*
    (default: an eighth of them, at least 8) after the first fit; ``infill=0`` and
    ``method="sample"`` write the seed's one-shot procedure; *score_gain* is ``[infill.stop]
    score_gain`` (0: the rounds spend the whole budget).
    """
    entry = builtin_model(model_name)
    model: Model = entry.build()
    chosen: dict[str, float] = {}
    if reference_from is not None:
        design_model, chosen = read_design_file(reference_from, where="--reference")
        if design_model != model_name:
            raise ConfigError(f"--reference: {reference_from} is a design of {design_model!r}, not of {model_name!r}")
        for var in chosen:
            if var not in model.space:
                raise ConfigError(f"--reference: {reference_from}: {model_name} has no variable {var!r}")
        reference_from = os.path.relpath(Path(reference_from).resolve(), Path(study_folder).resolve())
    n = n or entry.doe_n
    validation = entry.validation if validation is None else validation
    infill = n if infill is None else infill
    per_round = max(8, infill // 8) if per_round is None else per_round
    lines = [
        f"# chassisopt study: {entry.description}",
        "# Every key is checked; `chassisopt validate` tells what is wrong and where.",
        "# Units: the ones written beside each variable (engineering units); indexes: the units listed below.",
        "",
        "[study]",
        f'name = "{name or model_name.replace("_", "-")}"',
        f'model = "{model_name}"',
        f"seed = {seed}                 # seeds the Sobol design (the rough road: "
        "[model.parameters] road_seed)",
        *([f"reference_from = {json.dumps(Path(reference_from).as_posix())}   # the reference design "
           "(a report's chosen.toml)"] if reference_from is not None else []),
        "",
        "[model]",
        "# running conditions to simulate (default: all of them)",
        "conditions = [" + ", ".join(f'"{c.name}"' for c in model.conditions) + "]",
        "",
        "[model.parameters]",
        "# fixed parameters of the reference vehicle may be changed here, e.g.",
    ]
    params = entry.parameters()
    shown = 0
    for field_name in getattr(params, "__dataclass_fields__", {}):
        value = getattr(params, field_name)
        if isinstance(value, (int, float, str)) and not isinstance(value, bool) and shown < 4:
            rendered = f'"{value}"' if isinstance(value, str) else _num(float(value))
            lines.append(f"# {field_name} = {rendered}")
            shown += 1
    lines += ["", "# Design variables: the range the design of experiments spans, and the reference design."]
    if entry.study_range is not None:
        lines.append(f"# Ranges are ±{100 * entry.study_range:g} % around the reference; each may be widened up to "
                     "the admissible range given in its comment.")
    for var in model.space:
        lower, upper = var.lower, var.upper
        centre = chosen.get(var.name, var.reference)
        if entry.study_range is not None:
            lower = max(var.lower, centre * (1 - entry.study_range))
            upper = min(var.upper, centre * (1 + entry.study_range))
        lines += [
            "",
            f"[variables.{var.name}]",
            (f"# {var.description}" if var.description else "#")
            + f" (admissible {_num(var.lower)} to {_num(var.upper)} {var.unit})",
            f"lower = {_num(lower)}",
            f"upper = {_num(upper)}",
            f"# reference = {_num(centre)}: from {reference_from}" if var.name in chosen
            else f"reference = {_num(var.reference)}",
            f'unit = "{var.unit}"',
        ]
    lines += [
        "",
        "# Indexes of this model (all minimised unless stated):",
    ]
    for full, index in model.indexes:
        lines.append(f"#   {full:<40s} [{index.unit}] {index.description}")
    # a model may name its objectives, default thresholds and reduction (``study_defaults()``):
    # the engine suspension minimises three indexes under 40-52 displacement limits
    defaults = model.study_defaults() if callable(getattr(model, "study_defaults", None)) else {}
    lines += ["", "[objectives]"]
    if defaults.get("objectives"):
        lines.append("# the indexes to minimise (an empty table: the index's default sense); a target turns an "
                     "index into goal programming, e.g. { target = 1.0 }")
        lines += [f'"{name}" = {{}}' for name in defaults["objectives"]]
    else:
        lines += _objective_lines(model)
    lines += ["", "[constraints]"]
    if defaults.get("constraints"):
        lines.append("# thresholds that a design must meet (engineering estimates: set your own)")
        lines += [f'"{name}" = {{ min = {_num(-limit)}, max = {_num(limit)} }}   # {unit}'
                  for name, (limit, unit) in defaults["constraints"].items()]
    else:
        lines += ["# thresholds that a design must meet, e.g.",
                  f'# "{model.index_names[-1]}" = {{ max = 0.1 }}']
    reduce_threshold = defaults.get("reduce_threshold", 0.95)
    # one set of length scales per index is worth its cost on small spaces; on large ones
    # (the 36-variable car) the shared set keeps the fit to seconds
    fit = {"kinds": ["linear", "quadratic", "kriging", "neural"], "folds": 5,
           "kriging": {"hyperparameters": "per_output" if len(model.space) <= 12 else "shared"},
           **defaults.get("fit", {})}
    lines += [
        "",
        "[doe]",
        f"n = {n}                  # training designs (Sobol; a power of two)",
        'method = "sobol"         # sobol | lhs | halton',
        "scramble = true          # Owen scrambling",
        f"validation = {validation}         # held-out designs from an independent sequence",
        "",
        "[run]",
        f'executor = "{executor}"  # serial | processes | dask',
        "# batch_size = 256       # designs per batch; default: the model's preferred size, shared over the workers",
        "# workers = 2            # default: one per core",
        "# timeout = 600          # seconds per batch; a batch past it is split until the slow design is found",
        '# scheduler = "tcp://host:8786"   # an existing Dask scheduler',
        "",
        "[reduce]",
        f"threshold = {_num(reduce_threshold):<13s}# Spearman Rs above which two objectives are redundant "
        f"(one is dropped{'; 1.0 keeps every objective' if reduce_threshold >= 1 else ''})",
        "",
        "[fit]",
        f"kinds = [{', '.join(repr(k).replace(chr(39), chr(34)) for k in fit['kinds'])}]   "
        "# compared on the validation set",
        f"folds = {fit['folds']}                # cross-validation folds for the coefficient of prognosis"
        + ("" if fit["folds"] else " (0: none; the validation set measures the accuracy)"),
        "",
        "[fit.params.kriging]",
        *(f"{key} = {value!r}".replace("'", '"') + ("   # per_output | shared" if key == "hyperparameters" else "")
          for key, value in fit["kriging"].items()),
        "",
        "[infill]",
        f"{f'budget = {infill}':<25s}# exact runs spent in rounds after the first fit (0: the seed's one-shot "
        "procedure)",
        f"{f'per_round = {per_round}':<25s}# designs per round: on the predicted front, near the verified "
        "front, where the pick lands",
        "# kappa = 0.0            # standard deviations of an optimistic bound, where the surrogates give one (0: means)",
        "# candidates = 65536     # Sobol candidates seeding each round's optimiser",
        "# generations = 100      # NSGA-III generations per round",
        "# constraint_margin = 0.0 # share of each index threshold the local steps and aimed designs keep inside it",
        "# trust_radius = 0.1     # share of each variable's range a global design may lie from the verified front",
        "# batch = \"volume\"       # volume: the designs adding the most hypervolume; coverage: those filling the "
        "front's largest gaps",
        "# aim_share = 0.25       # share of each round's designs aimed at where the [decide] pick lands",
        "",
        "[infill.stop]",
        "hypervolume_gain = 0.005 # stop when the verified front's hypervolume grows by less than this share in a "
        "round ...",
        "verification_error = 1.0 # ... and the round's designs were predicted within this mean |error| "
        "(% of each index's range)",
        f"{f'score_gain = {score_gain:g}':<25s}# beyond 4 objectives, instead of the hypervolume: what the balanced and the mean "
        "pick reach improves by less than this share of the reference's values",
        "",
        "[search]",
        f"{'method = ' + json.dumps(method):<25s}# sample: the seed's Sobol candidates | optimise: then NSGA-III "
        "and a refinement",
        f"n = {candidates}            # Sobol candidates evaluated on the surrogates",
        "generations = 200        # NSGA-III generations on the surrogates (method optimise)",
        "",
        "[robust]",
        "tolerance = 0.02         # tolerance on each variable, share of its range",
        'level = "auto"           # normalised sensitivity at or below which a design is robust; auto: the '
        "front's median",
        "",
        "[verify]",
        f"max_designs = {verify}        # Pareto designs re-simulated with the exact model",
        "improving_share = 0.5    # of them, taken among those predicted to beat the reference everywhere",
        "",
        "[decide]",
        'pick = "balanced"        # balanced (best worst-case gain) | mean | index | weights | reference',
        "",
    ]
    return "\n".join(lines)


def body_suspension_study(*, name: str = "body-suspension", n: int = 1024, validation: int = 100, candidates: int = 1_000_000,
               verify: int = 200, ride_slack: float = 0.05, jturn_slack: float = 0.05,
               executor: str = "processes", infill: int | None = None, per_round: int | None = None,
               method: str = "optimise", at_reference: tuple[str, ...] = (), score_gain: float = 0.005,
               reduced: bool = False) -> str:
    """The body-suspension study file: ``chassisopt init full_car`` with the constraints of
    :func:`chassisopt.vehicle.body_suspension.reference_constraints` (the reference car simulated once).

    Defaults are the seed's set-up (1024 Sobol runs, 100 validation runs, 10^6
    candidates, 200 verified); ``examples/body_suspension.toml`` is this text
    (``python scripts/body_suspension_example.py``). The variables named in
    *at_reference* are left out of the design space (a study keeps a variable it does not
    list at the model's reference), as a user does with those that screening found inert.
    *score_gain* is ``[infill.stop] score_gain`` (0: the rounds spend the whole budget).
    With *reduced* the file says that the variables at the reference were left out to
    reduce the study, not because screening found them inert.

    Raises
    ------
    chassisopt.errors.ConfigError
        For a name in *at_reference* that is not a variable of ``full_car``.
    """
    from .vehicle.body_suspension import FullCar, reference_constraints

    _check_variable_names(at_reference, FullCar().space.names)
    text = study_template("full_car", name=name, n=n, validation=validation, candidates=candidates, verify=verify,
                          executor=executor, infill=infill, per_round=per_round, method=method,
                          score_gain=score_gain)
    if at_reference:
        text = _without_variables(text, at_reference, reduced=reduced)
    head, tail = text.split("[constraints]\n", 1)
    tail = tail.split("\n\n", 1)[1]  # drop the template's commented example
    body = "\n".join(reference_constraints(FullCar(), ride_slack, jturn_slack))
    return f"{head}[constraints]\n{body}\n\n{tail}"


def _check_variable_names(names: tuple[str, ...], valid: tuple[str, ...]) -> None:
    unknown = [v for v in names if v not in valid]
    if unknown:
        raise ConfigError(f"body_suspension_study: at_reference: {unknown[0]!r} is not a variable of full_car"
                          f"{suggest(unknown[0], valid)}")


def _without_variables(text: str, names: tuple[str, ...], *, reduced: bool = False) -> str:
    """*text* (a study template) without the ``[variables.<name>]`` tables of *names*, and a comment listing them."""
    blocks = text.split("\n\n")
    kept = [b for b in blocks if not any(b.startswith(f"[variables.{v}]\n") for v in names)]
    why = "to reduce the study" if reduced else \
        "as screening found them inert (no index moves by 1 % over their ranges; docs/full_car_changes.md)"
    note = f"# Left at the reference car's values, {why}:\n" + "\n".join(f"#   {v}" for v in names)
    first = next(i for i, b in enumerate(kept) if b.startswith("[variables."))
    kept.insert(first, note)
    return "\n\n".join(kept)
