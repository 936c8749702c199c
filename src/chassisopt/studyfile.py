"""The study file: TOML in, a validated :class:`StudySpec` out.

Every key is validated and unknown keys are rejected, with a suggestion for a
misspelt one. Every error is a :class:`~chassisopt.errors.StudyFileError`
whose one-line message names the file, the dotted field and the value::

    study.toml: variables.spring_stiffness.lower (300.0) must be below upper (200.0)
"""

from __future__ import annotations

import math
import re
import tomllib
import typing
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import StudyFileError, suggest

__all__ = [
    "StudySpec",
    "StudySection",
    "ModelSection",
    "FmuSpec",
    "BatchSpec",
    "BatchOutputSpec",
    "ExternalConditionSpec",
    "SignalIndexSpec",
    "VariableLinkSpec",
    "VariableSpec",
    "IndexSpec",
    "ObjectiveSpec",
    "ConstraintSpec",
    "DoeSpec",
    "RunSpec",
    "ReduceSpec",
    "FitSpec",
    "SearchSpec",
    "RobustSpec",
    "VerifySpec",
    "DecideSpec",
    "ReportSpec",
    "load_study_file",
    "parse_toml",
    "read_design_file",
    "parse_study",
    "SCHEDULER_ADDRESS",
]


#: a Dask scheduler's address, as the study file and the command line take it
SCHEDULER_ADDRESS = r"^(tcp|tls|inproc|ucx)://\S+$"


class _Strict(BaseModel):
    # strict: "18" is not a number and true is not 1; an integer is still a valid float
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)
    #: keys added after stores were written, whose default is what those stores computed: at their
    #: default they are left out of a stage's digest, so that a stored stage stays valid
    _added_keys: typing.ClassVar[tuple[str, ...]] = ()

    def digest_dump(self) -> dict:
        """The section as a stage's digest sees it (:attr:`_added_keys` at their default left out)."""
        out = self.model_dump()
        for key in self._added_keys:
            if getattr(self, key) == type(self).model_fields[key].default:
                out.pop(key)
        return out


Identifier = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$", min_length=1, max_length=100)]


class StudySection(_Strict):
    """``[study]``: what is studied."""

    name: Identifier
    model: str = Field(min_length=1, description="built-in model name, or 'python:module:function'")
    seed: int = Field(0, ge=0, description="seeds the design of experiments and random roads")
    description: str = ""
    reference_from: str | None = Field(None, min_length=1, description="a design file (the chosen.toml a "
                                       "report writes), relative to the study file: its values become "
                                       "the reference design and the values of the variables not varied")


# -- the user's own simulators: [model.fmu] and [model.batch] (study.model = "fmu" or "batch") --
SignalName = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.\[\]()]*$", min_length=1, max_length=200)]
_SAFE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+\-]*$")
SafeValue = Annotated[str, Field(pattern=_SAFE.pattern, max_length=200)]


class SignalIndexSpec(_Strict):
    """``[model.fmu.indexes.NAME]`` / ``[model.batch.indexes.NAME]``: an index from an output signal."""

    signal: SignalName
    function: Literal["pp", "rms", "max", "min", "abs_max", "mean", "weighted_rms", "steady", "delay_50",
                      "final", "value"]
    unit: str = "-"
    sense: Literal["min", "max"] = "min"
    description: str = ""
    start: float | None = Field(None, description="s, first sample used")
    end: float | None = Field(None, description="s, last sample used")
    weighting: Literal["Wk", "Wd"] | None = None
    window: float = Field(0.5, gt=0, description="s, steady-state averaging window")
    reference: SignalName | None = Field(None, description="delay_50: the input whose 50 % crossing is t = 0")
    origin: float = Field(0.0, description="s, delay_50 time origin without a reference")
    scale: float = Field(1.0, description="factor applied to the result (unit change)")
    conditions: list[Identifier] | None = Field(None, min_length=1, description="conditions it belongs to "
                                                "(default all)")

    @model_validator(mode="after")
    def _check(self) -> "SignalIndexSpec":
        if self.function == "weighted_rms" and self.weighting is None:
            raise ValueError("function 'weighted_rms' needs weighting = 'Wk' (vertical) or 'Wd' (horizontal)")
        if self.start is not None and self.end is not None and not self.start < self.end:
            raise ValueError(f"start ({self.start:g} s) must be before end ({self.end:g} s)")
        return self


class VariableLinkSpec(_Strict):
    """``[model.fmu.variables.NAME]``: the simulator's name for a design variable and a unit factor."""

    name: SignalName | None = Field(None, description="default: the variable's own name (a batch placeholder "
                                    "must be an identifier)")
    scale: float = Field(1.0, description="simulator value = scale x variable value (1000 for N/mm -> N/m)")


class ExternalConditionSpec(_Strict):
    """``[model.fmu.conditions.NAME]`` / ``[model.batch.conditions.NAME]``: a running condition."""

    description: str = ""
    parameters: dict[SignalName, Union[float, int, bool, str]] = Field(default_factory=dict)
    discard: float | None = Field(None, ge=0, description="s; samples before it are left out of this condition's "
                                  "indexes unless an index sets its own start (run-in, filter transient)")
    stop_time: float | None = Field(None, gt=0, description="s, FMU only")
    inputs: str | None = Field(None, min_length=1, description="FMU only: CSV of input signals (time first)")

    @model_validator(mode="after")
    def _safe(self) -> "ExternalConditionSpec":
        for key, value in self.parameters.items():
            if isinstance(value, str) and (not _SAFE.match(value) or ".." in value):
                raise ValueError(f"parameters.{key} = {value!r} holds a shell or path character; a text value may "
                                 "use letters, digits, '_', '.', '+', '-' and not start with '.' or '-'")
        return self


class FmuSpec(_Strict):
    """``[model.fmu]``: an FMU (FMI 2.0/3.0) run through FMPy."""

    path: str = Field(min_length=1, description="the .fmu file, relative to the study folder")
    interface: Literal["auto", "model_exchange", "co_simulation"] = "auto"
    solver: Literal["CVode", "Euler"] = "CVode"
    output_interval: float = Field(gt=0, description="s, sampling of the recorded signals")
    step_size: float | None = Field(None, gt=0, description="s, Euler step")
    relative_tolerance: float | None = Field(None, gt=0, lt=1)
    max_step: float | None = Field(None, gt=0, description="s, CVode's largest step (default: the output "
                                   "interval with input tables)")
    timeout: float | None = Field(None, gt=0, description="s per run")
    start_time: float = 0.0
    parameters: dict[SignalName, Union[float, int, bool]] = Field(default_factory=dict)
    variables: dict[Identifier, VariableLinkSpec] = Field(default_factory=dict)
    conditions: dict[Identifier, ExternalConditionSpec] = Field(min_length=1)
    indexes: dict[Identifier, SignalIndexSpec] = Field(min_length=1)


class BatchOutputSpec(_Strict):
    """``[model.batch.outputs.NAME]``: a result file and its parser."""

    file: SafeValue
    format: Literal["table", "key_value", "python"] = "table"
    delimiter: str | None = Field(None, min_length=1, max_length=1)
    function: str | None = Field(None, pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$",
                                 description="python: 'module:function', function(path) -> dict")


class BatchSpec(_Strict):
    """``[model.batch]``: a command-line solver run once per design in a fresh work folder."""

    command: list[str] = Field(min_length=1, description="argument list, never a shell")
    templates: dict[SafeValue, str] = Field(default_factory=dict, description="work-folder file -> template file")
    files: list[str] = Field(default_factory=list, description="files copied unchanged into each work folder")
    outputs: dict[Identifier, BatchOutputSpec] = Field(min_length=1)
    time: Identifier = "time"
    error_patterns: list[str] = Field(default_factory=list, description="regular expressions meaning failure")
    logs: list[SafeValue] = Field(default_factory=list)
    return_codes: list[int] = Field(default_factory=lambda: [0], min_length=1)
    timeout: float | None = Field(None, gt=0, description="s per evaluation; the process group is killed")
    work_folder: str = Field("runs", min_length=1)
    keep: Literal["failed", "all", "none"] = "failed"
    variables: dict[Identifier, VariableLinkSpec] = Field(default_factory=dict)
    conditions: dict[Identifier, ExternalConditionSpec] = Field(min_length=1)
    indexes: dict[Identifier, SignalIndexSpec] = Field(min_length=1)


class ModelSection(_Strict):
    """``[model]``: options of the model."""

    conditions: list[Identifier] | None = Field(None, min_length=1, description="running conditions to simulate")
    parameters: dict[Identifier, Union[float, int, str, bool]] = Field(default_factory=dict)
    fmu: FmuSpec | None = None
    batch: BatchSpec | None = None

    @model_validator(mode="after")
    def _unique(self) -> "ModelSection":
        if self.conditions and len(set(self.conditions)) != len(self.conditions):
            dup = next(c for c in self.conditions if self.conditions.count(c) > 1)
            raise ValueError(f"conditions lists {dup!r} twice")
        return self


class VariableSpec(_Strict):
    """``[variables.NAME]``: a design variable's range."""

    lower: float
    upper: float
    reference: float | None = None
    unit: str | None = None
    description: str = ""

    @model_validator(mode="after")
    def _check(self) -> "VariableSpec":
        if not self.lower < self.upper:
            hint = " - did you swap the bounds?" if self.lower > self.upper else ""
            raise ValueError(f"lower ({self.lower:g}) must be below upper ({self.upper:g}){hint}")
        if self.reference is not None and not self.lower <= self.reference <= self.upper:
            raise ValueError(f"reference ({self.reference:g}) must lie in [{self.lower:g}, {self.upper:g}]")
        return self


class IndexSpec(_Strict):
    """``[indexes.NAME]``: an index of a Python-function model, in the column order of its output."""

    unit: str = "-"
    sense: Literal["min", "max"] = "min"
    description: str = ""


class ObjectiveSpec(_Strict):
    """``[objectives]`` entry: minimise, maximise, or reach a target (goal programming)."""

    sense: Literal["min", "max"] | None = None
    target: float | None = None
    tolerance: float = Field(0.0, ge=0.0)

    @model_validator(mode="after")
    def _check(self) -> "ObjectiveSpec":
        if self.sense is not None and self.target is not None:
            raise ValueError("give either sense or target, not both")
        return self


class ConstraintSpec(_Strict):
    """``[constraints]`` entry: a threshold on an index."""

    max: float | None = None
    min: float | None = None

    @model_validator(mode="after")
    def _check(self) -> "ConstraintSpec":
        if self.max is None and self.min is None:
            raise ValueError("needs max, min or both")
        if self.max is not None and self.min is not None and not self.min < self.max:
            raise ValueError(f"min ({self.min:g}) must be below max ({self.max:g})")
        return self


class DoeSpec(_Strict):
    """``[doe]``: the design of experiments."""

    n: int = Field(256, ge=2, le=1_000_000)
    method: Literal["sobol", "lhs", "halton"] = "sobol"
    scramble: bool = True
    validation: int = Field(100, ge=0, le=1_000_000, description="held-out designs for the surrogates' validation")


class RunSpec(_Strict):
    """``[run]``: where and how the exact simulations run."""

    executor: Literal["serial", "processes", "dask"] = "processes"
    workers: int | None = Field(None, ge=1, le=4096)
    batch_size: int | None = Field(None, ge=1, le=100_000, description="designs per batch; default: the model's")
    timeout: float | None = Field(None, gt=0, description="seconds per batch")
    scheduler: str | None = Field(None, pattern=SCHEDULER_ADDRESS)


class ReduceSpec(_Strict):
    """``[reduce]``: Spearman redundancy reduction of the objectives."""

    threshold: float = Field(0.95, gt=0.0, le=1.0, description="rank correlation above which two are redundant")
    conflict: float = Field(0.5, gt=0.0, le=1.0, description="negative correlation reported as conflicting")


SurrogateKind = Literal["linear", "quadratic", "kriging", "neural"]


class FitSpec(_Strict):
    """``[fit]``: which surrogates to compare; the best per index is chosen on the validation set."""

    kinds: list[SurrogateKind] = Field(default_factory=lambda: ["linear", "quadratic", "kriging", "neural"],
                                       min_length=1)
    folds: int = Field(5, ge=0, le=20, description="cross-validation folds for the CoP (0: none)")
    params: dict[SurrogateKind, dict[Identifier, Union[float, int, str, bool, list[int], list[float]]]] = \
        Field(default_factory=dict)

    @field_validator("folds")
    @classmethod
    def _folds(cls, v: int) -> int:
        if v == 1:
            raise ValueError("must be 0 (no cross-validation) or 2 to 20: one fold leaves nothing to train on")
        return v


class SearchSpec(_Strict):
    """``[search]``: the search on the surrogates.

    ``method = "sample"`` is the seed's procedure: *n* Sobol candidates, their constrained
    Pareto set. ``"optimise"`` then runs NSGA-III on the surrogates from that front
    (reference directions, constraints as constraints, targets as objectives) for
    *generations* generations and refines the designs nearest the front's ideal point by
    an achievement function within the variables' bounds, so that the front reaches the
    box's boundary and the optima between the candidates. A study file without the key
    keeps the seed's procedure; ``chassisopt init`` writes ``"optimise"``.
    """

    method: Literal["sample", "optimise"] = "sample"
    n: int = Field(1_000_000, ge=1, le=100_000_000)
    chunk: int = Field(65_536, ge=1_024, le=4_194_304)
    generations: int = Field(200, ge=1, le=100_000, description="NSGA-III generations (method optimise)")
    population: Optional[int] = Field(None, ge=8, le=100_000, description="NSGA-III population (default: "
                                      "the number of reference directions, at least 100)")
    refine: int = Field(8, ge=0, le=1_000, description="front designs refined toward the ideal point")


class InfillStopSpec(_Strict):
    """``[infill.stop]``: when the predicted and verified fronts agree."""

    hypervolume_gain: float = Field(0.005, ge=0.0, le=1.0, description="the verified front's hypervolume "
                                    "grows by less than this share over a round ...")
    verification_error: float = Field(1.0, ge=0.0, description="... and the round's designs were predicted "
                                      "within this mean |error| (% of each index's range over the exact runs)")
    score_gain: float = Field(0.005, ge=0.0, le=1.0, description="beyond 4 objectives, instead of the "
                              "hypervolume: what the balanced and the mean pick reach among the rounds' designs "
                              "improves by less than this share of the reference design's values over a round "
                              "(of the initial front's range in a study without a reference run)")


class InfillSpec(_Strict):
    """``[infill]``: infill rounds after the first fit (:mod:`chassisopt.infill`).

    Each round refits the surrogates on every exact run so far, searches them, runs
    *per_round* designs exactly (on the predicted front, where the decision would land,
    and with ``kappa > 0`` where the surrogates are uncertain) and adds them. Rounds
    stop when *budget* exact runs are spent or when ``[infill.stop]`` holds. ``budget = 0`` (the default of
    a study file without the table) keeps the seed's one-shot use of the exact runs.
    """

    budget: int = Field(0, ge=0, le=1_000_000, description="exact runs the rounds may spend (0: no rounds)")
    per_round: int = Field(32, ge=1, le=100_000)
    kappa: float = Field(0.0, ge=0.0, le=10.0, description="standard deviations of the optimistic bound "
                         "where the surrogates give one (0, the default: predicted means only)")
    candidates: int = Field(65_536, ge=1_024, le=10_000_000, description="Sobol candidates seeding each round")
    generations: int = Field(100, ge=1, le=100_000, description="NSGA-III generations per round")
    constraint_margin: float = Field(0.0, ge=0.0, lt=1.0, description="share of each index threshold that the "
                                     "local steps and the aimed designs keep inside it on the predictions")
    trust_radius: float = Field(0.1, gt=0.0, le=1.0, description="how far (share of each variable's range) a "
                                "design of the global search may lie from the nearest verified front design "
                                "and still be run (1: anywhere)")
    batch: Literal["volume", "coverage"] = Field("volume", description="volume: local steps and the designs "
                                                 "adding the most hypervolume; coverage: the designs filling "
                                                 "the largest gaps between the predicted and the verified front")
    aim_share: float = Field(0.25, ge=0.0, le=1.0, description="share of each round's designs aimed at where "
                             "the [decide] pick would land (0: none)")
    stop: InfillStopSpec = Field(default_factory=InfillStopSpec)

    _added_keys: typing.ClassVar[tuple[str, ...]] = ("batch", "aim_share")


class RobustSpec(_Strict):
    """``[robust]``: minimum-sensitivity robustness of the Pareto designs."""

    tolerance: float = Field(0.02, gt=0.0, le=0.5, description="tolerance on each variable, share of its range")
    level: Union[Literal["auto"], Annotated[float, Field(gt=0.0)]] = Field(
        "auto", description="normalised sensitivity at or below which a design is robust; auto: the front's median")


class VerifySpec(_Strict):
    """``[verify]``: exact re-simulation of the Pareto designs."""

    max_designs: int = Field(200, ge=1, le=100_000)
    improving_share: float = Field(0.5, ge=0.0, le=1.0, description="share of the verified designs taken "
                                   "among those predicted to beat the reference in every objective")


class DecideSpec(_Strict):
    """``[decide]``: how the design is picked among the verified ones."""

    pick: Literal["mean", "balanced", "index", "weights", "reference"] = "balanced"
    index: str | None = None
    weights: dict[str, float] = Field(default_factory=dict)
    reference: dict[str, float] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> "DecideSpec":
        if self.pick == "index" and not self.index:
            raise ValueError("pick = 'index' needs index = 'condition.index'")
        if self.pick == "weights" and not self.weights:
            raise ValueError("pick = 'weights' needs a weights table")
        bad = {k: w for k, w in self.weights.items() if not (math.isfinite(w) and w >= 0)}
        if bad:
            raise ValueError(f"weights must be finite and >= 0, got {bad}")
        if self.weights and not any(w > 0 for w in self.weights.values()):
            raise ValueError("weights are all zero: at least one must be > 0")
        if self.pick == "reference" and not self.reference:
            raise ValueError("pick = 'reference' needs a reference table (aspiration values)")
        return self


class ReportSpec(_Strict):
    """``[report]``: what the report shows."""

    pairs: list[tuple[str, str]] = Field(default_factory=list, description="pairs of objectives for the Pareto "
                                         "projections; default: the most conflicting pairs")

    @field_validator("pairs", mode="before")
    @classmethod
    def _pairs_from_lists(cls, value: object) -> object:
        # TOML has arrays, not tuples: a pair is written ["a.f1", "a.f2"]
        if isinstance(value, list):
            return [tuple(v) if isinstance(v, list) else v for v in value]
        return value
    cloud: int = Field(5_000, ge=0, le=200_000, description="candidates drawn per projection (decimated)")
    front_points: int = Field(30_000, ge=100, le=1_000_000, description="fronts with more designs are drawn "
                              "as densities in the page (every design counted) instead of one mark each")
    static: bool = Field(True, description="also write the figures as PNG and PDF")


class StudySpec(_Strict):
    """A whole study file."""

    study: StudySection
    model: ModelSection = Field(default_factory=ModelSection)
    variables: dict[Identifier, VariableSpec] = Field(default_factory=dict)
    indexes: dict[Identifier, IndexSpec] = Field(default_factory=dict)
    objectives: dict[str, ObjectiveSpec] = Field(default_factory=dict)
    constraints: dict[str, ConstraintSpec] = Field(default_factory=dict)
    doe: DoeSpec = Field(default_factory=DoeSpec)
    run: RunSpec = Field(default_factory=RunSpec)
    reduce: ReduceSpec = Field(default_factory=ReduceSpec)
    fit: FitSpec = Field(default_factory=FitSpec)
    infill: InfillSpec = Field(default_factory=InfillSpec)
    search: SearchSpec = Field(default_factory=SearchSpec)
    robust: RobustSpec = Field(default_factory=RobustSpec)
    verify: VerifySpec = Field(default_factory=VerifySpec)
    decide: DecideSpec = Field(default_factory=DecideSpec)
    report: ReportSpec = Field(default_factory=ReportSpec)


# -- error formatting -----------------------------------------------------------------
def _model_of(annotation: object) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _allowed_keys(loc: tuple) -> list[str]:
    """The field names valid at *loc* (the location of an unknown key's parent)."""
    model: type[BaseModel] | None = StudySpec
    annotation: object = None
    for part in loc:
        if model is not None and isinstance(part, str) and part in model.model_fields:
            annotation = model.model_fields[part].annotation
            model = _model_of(annotation)
            if model is None:
                origin = typing.get_origin(annotation)
                if origin is dict:
                    annotation = typing.get_args(annotation)[1]
                    model = None
                    continue
            continue
        # a free key of a dict (a variable's name): its value model follows
        model = _model_of(annotation)
    return sorted(model.model_fields) if model is not None else []


def _fmt(value: object) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:g}"
    if isinstance(value, (dict, list)) and len(repr(value)) > 60:
        return type(value).__name__
    return repr(value)


_TYPE_WORDS = {
    "float_type": "a number", "int_type": "an integer", "bool_type": "true or false", "string_type": "a text",
    "list_type": "an array", "dict_type": "a table", "model_type": "a table", "tuple_type": "an array",
}


def _toml_type(value: object) -> str:
    """The TOML name of a parsed value's type."""
    for types, name in ((bool, "a boolean"), ((int, float), "a number"), (str, "a text"), (list, "an array"),
                        (dict, "a table")):
        if isinstance(value, types):
            return name
    return type(value).__name__


def _format(path: str, exc: ValidationError) -> StudyFileError:
    errors = exc.errors(include_url=False)
    # a misspelt key also makes its correct spelling "missing": report the misspelling
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(err["loc"])
    field = ".".join(str(p) for p in loc)
    kind = err["type"]
    value = err.get("input")
    if kind == "extra_forbidden":
        allowed = _allowed_keys(loc[:-1])
        hint = suggest(str(loc[-1]), allowed)
        msg = f"unknown key{hint}; allowed here: {', '.join(allowed)}" if allowed else "unknown key"
    elif kind == "missing":
        msg = "missing (this field is required)"
    elif kind == "value_error":
        msg = str(err["msg"]).removeprefix("Value error, ")
    elif kind in ("finite_number",):
        msg = f"must be a finite number, got {_fmt(value)}"
    elif kind == "literal_error":
        msg = f"{err['msg']}, got {_fmt(value)}"
    elif kind in _TYPE_WORDS:
        msg = f"must be {_TYPE_WORDS[kind]}, got {_fmt(value)} ({_toml_type(value)})"
        if isinstance(value, str) and kind in ("float_type", "int_type", "bool_type"):
            msg += "; write it without quotes"
    else:
        text = str(err["msg"])
        # lower the first word only: a pattern quoted in the message keeps its case
        msg = f"{text[:1].lower()}{text[1:]}, got {_fmt(value)}"
    return StudyFileError(path, field, msg)


def parse_study(data: dict, *, path: str = "study.toml") -> StudySpec:
    """Validate a parsed study file (a dict) into a :class:`StudySpec`."""
    try:
        return StudySpec.model_validate(data)
    except ValidationError as exc:
        raise _format(path, exc) from None


def load_study_file(path: str | Path) -> StudySpec:
    """Read and validate a study file.

    Raises
    ------
    StudyFileError
        Missing or unreadable file, invalid TOML, or a field that fails validation.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "study.toml"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise StudyFileError(str(path), "", "no such study file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyFileError(str(path), "", f"cannot be read ({exc})") from None
    return parse_study(parse_toml(text, path=str(path)), path=str(path))


#: deepest nesting of tables and arrays a study file may have (a real one has 5)
MAX_DEPTH = 32


def parse_toml(text: str, *, path: str = "study.toml") -> dict:
    """The TOML *text* as a dict, nested at most :data:`MAX_DEPTH` deep.

    Raises
    ------
    StudyFileError
        Not valid TOML, or nested deeper than :data:`MAX_DEPTH`.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(path, "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise StudyFileError(path, "", f"nested deeper than Python can read; a study file nests at most "
                             f"{MAX_DEPTH} levels") from None
    field = _too_deep(data)
    if field is not None:
        raise StudyFileError(path, field, f"nested more than {MAX_DEPTH} levels deep; a study file needs at most 5")
    return data


def _too_deep(data: object) -> str | None:
    """The dotted path where *data* passes :data:`MAX_DEPTH` levels, or None (iterative: no recursion limit)."""
    stack: list[tuple[object, tuple[str, ...]]] = [(data, ())]
    while stack:
        value, where = stack.pop()
        if len(where) > MAX_DEPTH:
            return ".".join(where[:3]) + "..."
        if isinstance(value, dict):
            stack.extend((v, (*where, str(k))) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, (*where, f"[{i}]")) for i, v in enumerate(value))
    return None


def read_design_file(path: str | Path, *, where: str = "study.reference_from") -> tuple[str, dict[str, float]]:
    """Read a design file (``[design] model = ...`` and ``[design.values] NAME = value``).

    Returns
    -------
    model : str
        The model the design belongs to.
    values : dict of str to float
        Variable values, in the units of the model's variables.

    Raises
    ------
    StudyFileError
        Missing or unreadable file, or a field that is not as described.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise StudyFileError(str(path), where, "no such design file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise StudyFileError(str(path), where, f"cannot be read as TOML ({exc})") from None
    design = data.get("design")
    if not isinstance(design, dict) or not isinstance(design.get("model"), str):
        raise StudyFileError(str(path), "design.model", "missing: a design file names its model in [design]")
    values = design.get("values")
    if not isinstance(values, dict) or not values:
        raise StudyFileError(str(path), "design.values", "missing: a table of variable = value")
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise StudyFileError(str(path), f"design.values.{name}", f"must be a finite number, got {_fmt(value)}")
    return design["model"], {n: float(v) for n, v in values.items()}
