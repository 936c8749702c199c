"""From a study file to a model: built-in, a Python function or Model, an FMU, a batch solver.

The only place where a study file's ``[study]``, ``[model]``, ``[variables]`` and
``[indexes]`` become a :class:`~chassisopt.simulate.base.Model`; everything below
(``simulate/``, ``vehicle/``) takes explicit arguments. Every check that can be made
before a run is made here, so that ``chassisopt validate`` catches it, and every error
names the study file, the dotted field and the value.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError, StudyFileError, suggest
from ..registry import builtin_model
from ..simulate.base import Index, Model, Restricted
from ..simulate.batch import BatchModel, OutputFile
from ..simulate.external import ExternalCondition, ExternalModel, VariableLink
from ..simulate.fmu import FmuModel, read_input_table
from ..simulate.function import FunctionModel, load_object
from ..simulate.signals import signal_index_from_spec
from ..space import DesignSpace, Variable
from ..studyfile import StudySpec, read_design_file

__all__ = ["build_model", "build_external_model", "check_fit_params", "code_of", "code_digest", "study_warnings",
           "DeferredCode"]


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


class DeferredCode:
    """A study folder's own Python function, not imported: the study was opened to read it only.

    Commands that only read a study (``validate``, ``status``, ``export``, ``describe``,
    ``report``, ``dashboard``) build its model with this in place of the user's function,
    so that opening a study folder someone sent never runs its code; calling it says so.
    """

    def __init__(self, spec: str) -> None:
        self.spec = spec
        self.__module__ = spec.partition(":")[0]
        self.__qualname__ = spec.partition(":")[2]

    def __call__(self, X: object, **_: object) -> object:
        raise ConfigError(f"python:{self.spec}: the study was opened read-only, so its own code is not run; "
                          "`chassisopt run` runs it")


def check_code_without_running(spec: str, folder: Path) -> str:
    """That ``module:attribute`` can be imported, found without running any of its code; what it is.

    The module is looked up on the study folder and ``sys.path`` (nothing is imported); when it
    is a Python source file, its text is parsed and must define *attribute* at module level.

    Returns
    -------
    str
        ``"function"`` or ``"class"`` when the source says so, else ``"unknown"``.

    Raises
    ------
    ConfigError
        The module is not found, its source does not parse, or it defines no such name.
    """
    import ast
    import importlib.machinery
    import sys

    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise ConfigError(f"python model {spec!r}: expected 'python:module:function'")
    parts = module_name.split(".")
    paths = [str(Path(folder).resolve()), *sys.path]
    found = None
    for i, part in enumerate(parts):
        found = importlib.machinery.PathFinder.find_spec(part, paths)
        if found is None:
            raise ConfigError(f"python model {spec!r}: cannot import module {module_name!r} (no module named "
                              f"{'.'.join(parts[:i + 1])!r})")
        paths = list(found.submodule_search_locations or [])
    origin = getattr(found, "origin", None)
    if origin and origin.endswith(".py") and Path(origin).is_file():
        try:
            # bytes, so that the file's own encoding declaration (PEP 263) holds, as on import
            tree = ast.parse(Path(origin).read_bytes(), filename=origin)
        except SyntaxError as exc:
            where = f"{origin}, line {exc.lineno}" if exc.lineno else origin
            raise ConfigError(f"python model {spec!r}: {where}: {exc.msg} (the module does not parse; fix it "
                              "before the study can be read)") from None
        except (ValueError, UnicodeDecodeError) as exc:  # NUL bytes, an encoding that does not decode
            raise ConfigError(f"python model {spec!r}: {origin} cannot be read as Python source ({exc})") from None
        except OSError as exc:
            raise ConfigError(f"python model {spec!r}: {origin} cannot be read ({exc.strerror})") from None
        names: set[str] = set()
        kinds: dict[str, str] = {}
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
                kinds[node.name] = "class" if isinstance(node, ast.ClassDef) else "function"
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names.update(t.id for t in targets if isinstance(t, ast.Name))
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names.update((a.asname or a.name).split(".")[0] for a in node.names)
        if attr.split(".")[0] not in names:
            raise ConfigError(f"python model {spec!r}: module {module_name!r} has no attribute {attr!r}")
        return kinds.get(attr, "unknown")
    return "unknown"


def code_of(spec: StudySpec, folder: Path) -> str | None:
    """What a run of this study executes from the study folder, in one line; None for a built-in model."""
    name = spec.study.model
    if name.startswith("python:"):
        module = name.removeprefix("python:").partition(":")[0]
        file = Path(folder) / (module.replace(".", "/") + ".py")
        return f"the Python model {name} ({file if file.exists() else 'module ' + module})"
    if name == "batch" and spec.model.batch is not None:
        parsers = [o.function for o in spec.model.batch.outputs.values() if o.function]
        return (f"the batch solver command {spec.model.batch.command}"
                + (f" and the output parsers {', '.join(parsers)}" if parsers else ""))
    if name == "fmu" and spec.model.fmu is not None:
        return f"the FMU {spec.model.fmu.path} (its binary, in a worker process)"
    return None


def code_digest(spec: StudySpec, folder: Path) -> str | None:
    """SHA-256 (16 hex digits) of the study folder's code a run executes: the ``python:`` model's
    module file, or the batch solver's command and its parsers' modules; None for a built-in model."""
    import hashlib
    import json

    name = spec.study.model
    files: list[Path] = []
    extra: object = None
    if name.startswith("python:"):
        files.append(Path(folder) / (name.removeprefix("python:").partition(":")[0].replace(".", "/") + ".py"))
    elif name == "batch" and spec.model.batch is not None:
        extra = spec.model.batch.command
        files += [Path(folder) / (o.function.partition(":")[0] + ".py")
                  for o in spec.model.batch.outputs.values() if o.function]
    else:
        return None
    h = hashlib.sha256(json.dumps(extra).encode())
    for f in files:
        h.update(f.read_bytes() if f.is_file() else str(f).encode())
    return h.hexdigest()[:16]


def build_model(spec: StudySpec, *, folder: Path, path: str = "study.toml", execute: bool = True) -> Model:
    """The model a study file describes, restricted to its variables and conditions.

    The ``[fit.params]`` tables are checked here too, so that a study with a bad
    one is refused before anything is simulated.

    Parameters
    ----------
    execute : bool
        False: never import the study folder's own code (a ``python:`` model's module): the
        function is replaced by :class:`DeferredCode`, for commands that only read a study.

    Raises
    ------
    StudyFileError
        Unknown model, variable, condition or parameter; ranges outside what the
        model admits; a Python model that cannot be imported; with *execute* False, a
        ``python:`` Model class (whose indexes only its code knows).
    """
    model = _build_model(spec, folder=folder, path=path, execute=execute)
    check_fit_params(spec, len(model.space), path=path)
    return model


def _build_model(spec: StudySpec, *, folder: Path, path: str, execute: bool) -> Model:
    name = spec.study.model
    chosen = _reference_design(spec, folder, path)
    for kind in ("fmu", "batch"):
        if name != kind and getattr(spec.model, kind) is not None:
            raise StudyFileError(path, f"model.{kind}", f"{name} takes no [model.{kind}] (it would be ignored); "
                                 f"study.model = \"{kind}\" runs one")
    if name in ("fmu", "batch"):
        return _restrict_conditions(build_external_model(spec, folder=folder, path=path), spec, path)
    if name.startswith("python:"):
        try:
            if execute:
                try:
                    obj = load_object(name.removeprefix("python:"), search_path=str(folder.resolve()))
                except SystemExit as exc:  # the module ended the interpreter while it was imported
                    raise StudyFileError(path, "study.model", f"importing {name.removeprefix('python:')} "
                                         f"called sys.exit({exc.code!r}); a model module must not exit "
                                         "the interpreter") from None
            else:
                kind = check_code_without_running(name.removeprefix("python:"), folder)
                obj = DeferredCode(name.removeprefix("python:"))
        except ConfigError as exc:
            raise _study_error(path, "study.model", exc) from None
        if spec.model.parameters:
            raise StudyFileError(path, "model.parameters", f"{name} takes no [model.parameters] (they would be "
                                 "ignored): a Python model holds its fixed values itself")
        if not execute and not spec.indexes and kind != "function":
            raise StudyFileError(path, "study.model", f"{name} is a Model class whose indexes only its code "
                                 "knows, and this command does not run a study's code; `chassisopt run` does "
                                 "(or declare its [indexes.NAME] tables)")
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
        if name not in known:  # on a design variable: the threshold must leave part of its range
            c, v = spec.constraints[name], model.space[name]
            if (c.max is not None and c.max <= v.lower) or (c.min is not None and c.min >= v.upper):
                bound = f"max = {c.max:g}" if c.max is not None and c.max <= v.lower else f"min = {c.min:g}"
                raise StudyFileError(path, f"constraints.{name}", f"{bound} leaves no design (at most an end of "
                                     f"the range): the variable's range is {v.lower:g} to {v.upper:g} {v.unit}")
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



def build_external_model(spec: StudySpec, *, folder: Path, path: str = "study.toml") -> ExternalModel:
    """The FMU or batch-solver model a study file declares (``study.model = "fmu"`` or ``"batch"``).

    Everything that can be checked before a run is checked here, so that
    ``chassisopt validate`` catches it: the executable is found, every template
    placeholder is defined, every FMU name exists in its modelDescription.xml.

    Parameters
    ----------
    spec : StudySpec
    folder : Path
        The study folder (relative paths are resolved against it).
    path : str
        The study file, for messages.

    Raises
    ------
    StudyFileError
        With the dotted field and a one-line reason.
    """
    kind = spec.study.model
    section = getattr(spec.model, kind)
    where = f"model.{kind}"
    if section is None:
        raise StudyFileError(path, where, f"study.model = {kind!r} needs a [{where}] table")
    other = "batch" if kind == "fmu" else "fmu"
    if getattr(spec.model, other) is not None:
        raise StudyFileError(path, f"model.{other}", f"study.model is {kind!r}; remove the [model.{other}] table")
    if spec.model.parameters:
        raise StudyFileError(path, "model.parameters", f"an {kind} model takes its fixed values from "
                             f"[{where}] (parameters of the FMU or of each condition)")
    if spec.indexes:
        raise StudyFileError(path, "indexes", f"an {kind} model declares its indexes as [{where}.indexes.NAME]")
    if not spec.variables:
        raise StudyFileError(path, "variables", f"an {kind} model needs [variables.NAME] tables (lower, upper)")
    run_timeout = spec.run.timeout
    if run_timeout is not None and kind == "batch":
        # the executor's limit kills a worker process, not the solver's process group it waits on
        own = section.timeout
        if own is None or own >= run_timeout:
            raise StudyFileError(path, "run.timeout", f"{run_timeout:g} s would stop the worker before the solver; "
                                 f"set {where}.timeout below it (it kills the solver's whole process group)"
                                 + ("" if own is None else f", now {own:g} s"))
    variables = tuple(
        Variable(n, v.lower, v.upper, (v.lower + v.upper) / 2 if v.reference is None else v.reference,
                 unit=v.unit or "-", description=v.description)
        for n, v in spec.variables.items())
    space = DesignSpace(variables)
    links = {}
    for var, link in section.variables.items():
        if var not in space.names:
            raise StudyFileError(path, f"{where}.variables.{var}", f"not a design variable"
                                 f"{suggest(var, space.names)}; variables are {', '.join(space.names)}")
        try:
            links[var] = VariableLink(link.name or var, link.scale)
        except ConfigError as exc:
            raise StudyFileError(path, f"{where}.variables.{var}.scale", str(exc)) from None
    names = list(section.conditions)
    for ix_name, ix in section.indexes.items():
        for i, c in enumerate(ix.conditions or ()):
            if c not in names:
                raise StudyFileError(path, f"{where}.indexes.{ix_name}.conditions[{i}]", f"no condition {c!r}"
                                     f"{suggest(c, names)}; conditions are {', '.join(names)}")
    conditions = []
    for cname, c in section.conditions.items():
        cwhere = f"{where}.conditions.{cname}"
        try:
            indexes = tuple(signal_index_from_spec(n, ix, start=c.discard) for n, ix in section.indexes.items()
                            if ix.conditions is None or cname in ix.conditions)
        except ConfigError as exc:
            raise StudyFileError(path, f"{where}.indexes", str(exc)) from None
        if not indexes:
            raise StudyFileError(path, cwhere, "no index belongs to this condition")
        inputs = None
        if kind == "batch":
            for key in ("stop_time", "inputs"):
                if getattr(c, key) is not None:
                    raise StudyFileError(path, f"{cwhere}.{key}", "only an FMU condition takes it; a batch solver "
                                         "reads its run length from its input files")
        else:
            if c.stop_time is None:
                raise StudyFileError(path, f"{cwhere}.stop_time", "missing (an FMU condition needs its stop time, s)")
            if c.inputs is not None:
                try:
                    inputs = read_input_table(_inside_folder(folder, c.inputs, f"{cwhere}.inputs", path))
                except ConfigError as exc:
                    raise StudyFileError(path, f"{cwhere}.inputs", str(exc)) from None
        conditions.append(ExternalCondition(cname, indexes, dict(c.parameters), c.description, c.stop_time, inputs))
    try:
        if kind == "fmu":
            fmu_path = _inside_folder(folder, section.path, f"{where}.path", path, escape=True)
            if not fmu_path.is_file():
                raise StudyFileError(path, f"{where}.path", f"FMU {section.path!r} not found in {folder}")
            return FmuModel(fmu_path, space, conditions, links=links, parameters=dict(section.parameters),
                            interface=section.interface, solver=section.solver,
                            output_interval=section.output_interval, step_size=section.step_size,
                            relative_tolerance=section.relative_tolerance, max_step=section.max_step,
                            timeout=section.timeout,
                            start_time=section.start_time, name=f"fmu:{Path(section.path).name}")
        for out_name, o in section.outputs.items():
            if o.function:
                module = o.function.partition(":")[0]
                if not module.isidentifier() or not (Path(folder) / f"{module}.py").is_file():
                    raise StudyFileError(path, f"{where}.outputs.{out_name}.function", f"{o.function!r}: an "
                                         "output parser must be a function of a module in the study folder "
                                         f"(a file {module}.py beside the study file); the shipped parsers are "
                                         "format = 'table' and 'key_value'")
        outputs = [OutputFile(o.file, o.format, o.delimiter, o.function) for o in section.outputs.values()]
        return BatchModel(section.command, space, conditions, outputs, folder=folder,
                          templates=dict(section.templates), files=list(section.files), links=links,
                          time=section.time, error_patterns=list(section.error_patterns), logs=list(section.logs),
                          return_codes=list(section.return_codes), timeout=section.timeout,
                          work_folder=section.work_folder, keep=section.keep)
    except StudyFileError:
        raise
    except ConfigError as exc:
        raise StudyFileError(path, where, str(exc)) from None


def _inside_folder(folder: Path, relative: str, field_name: str, path: str, *, escape: bool = False) -> Path:
    """*relative* against the study folder; refused if it leaves it (unless *escape*: read-only files)."""
    root = Path(folder).resolve()
    target = (root / relative).resolve()
    if not escape and target != root and root not in target.parents:
        raise StudyFileError(path, field_name, f"{relative!r} leaves the study folder")
    return target


# -- checks that need more than one section ----------------------------------------------------------
def _accepts(annotation: str, value: object) -> bool:
    """Whether a TOML *value* fits a constructor parameter annotated *annotation* (as text)."""
    words = set(annotation.replace("|", " ").replace("[", " ").replace("]", " ").replace(",", " ").split())
    if isinstance(value, bool):
        return "bool" in words
    if isinstance(value, int):
        return bool(words & {"int", "float"})
    if isinstance(value, float):
        return "float" in words
    if isinstance(value, str):
        return "str" in words
    if isinstance(value, list):
        return bool(words & {"Sequence", "tuple", "list"})
    return False


def check_fit_params(spec: StudySpec, n_vars: int, *, path: str = "study.toml") -> None:
    """Check ``[fit.params.KIND]``: the kind is compared, every key is a parameter of its surrogate with a
    value of the parameter's type, and the surrogate's own checks of its parameters pass.

    Raises
    ------
    StudyFileError
        Naming ``fit.params.KIND`` or ``fit.params.KIND.KEY``.
    """
    import inspect

    from ..surrogates import surrogate_class

    for kind, params in spec.fit.params.items():
        where = f"fit.params.{kind}"
        if kind not in spec.fit.kinds:
            raise StudyFileError(path, where, f"{kind!r} is not in fit.kinds ({', '.join(spec.fit.kinds)}): "
                                 f"add it there or remove [{where}]")
        klass = surrogate_class(kind)
        signature = inspect.signature(klass.__init__).parameters
        names = klass._param_names()
        for key, value in params.items():
            if key not in names:
                raise StudyFileError(path, f"{where}.{key}", f"unknown parameter of the {kind} surrogate"
                                     f"{suggest(key, names)}; parameters: {', '.join(names)}")
            annotation = signature[key].annotation
            text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
            if not _accepts(text, value):
                raise StudyFileError(path, f"{where}.{key}", f"must be {text}, got {value!r}")
        surrogate = klass(**{k: tuple(v) if isinstance(v, list) else v for k, v in params.items()})
        check = getattr(surrogate, "_check_params", None)
        if check is None:
            continue
        try:
            if len(inspect.signature(check).parameters) == 2:
                check(n_vars, n_vars)
            else:
                check()
        except ConfigError as exc:
            raise StudyFileError(path, where, str(exc)) from None


def study_warnings(spec: StudySpec, n_vars: int | None = None) -> list[str]:
    """What in a valid study file deserves a warning (printed by ``validate`` and ``run``).

    Parameters
    ----------
    n_vars : int, optional
        The number of design variables; with it, the surrogates that *n* designs cannot fit are named.
    """
    from ..surrogates import minimum_runs

    out = []
    n = spec.doe.n
    if spec.doe.method == "sobol" and n & (n - 1):
        low = 1 << (n.bit_length() - 1)
        out.append(f"doe.n = {n} is not a power of two: Sobol points keep their balance only at 2^m designs; "
                   f"use {low} or {2 * low}")
    if spec.doe.validation == 0:
        out.append("doe.validation = 0: the fit needs validation designs, so `run` will stop after the simulation "
                   "at the fit stage; set doe.validation = 100")
    if n_vars:
        need = {kind: minimum_runs(kind, n_vars) for kind in spec.fit.kinds}
        short = {kind: k for kind, k in need.items() if n < k}
        if short:
            what = ", ".join(f"{kind} needs {k}" for kind, k in short.items())
            out.append(f"doe.n = {n} designs are too few for {n_vars} variables ({what})"
                       + ("; no surrogate of fit.kinds can be fitted" if len(short) == len(need) else
                          "; those kinds will be left out of the comparison"))
    return out
