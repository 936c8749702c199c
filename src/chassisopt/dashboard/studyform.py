"""The Set up form: a study file as form values, form values as a study file, checked like ``validate``.

A new study starts from the commented template of a built-in model
(:func:`chassisopt.templates.study_template`); an existing one from its own file.
The form changes the study's name and seed, the running conditions, the
variables' ranges and reference, the objectives, the constraints and the budgets;
every other section of the file is kept as it was. The text is checked by
:func:`check_study_text`, which takes the same steps as ``chassisopt validate``
(TOML, the study-file schema, then the model built with its variables and
conditions), so the form accepts exactly what the command accepts, with the same
one-line messages.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

from ..errors import ChassisoptError, StudyFileError
from ..registry import builtin_model
from ..studyfile import parse_study
from ..templates import study_template

__all__ = ["template_data", "file_data", "form_values", "apply_form", "toml_text", "check_study_text",
           "BUDGETS"]

#: the budget fields of the form: (section, key)
BUDGETS = (("doe", "n"), ("doe", "validation"), ("search", "n"), ("verify", "max_designs"), ("run", "executor"),
           ("run", "workers"))


def template_data(model: str, name: str | None = None) -> dict:
    """The study file ``chassisopt init MODEL`` writes, parsed (a dict)."""
    return tomllib.loads(study_template(model, name=name))


def file_data(path: Path) -> dict:
    """An existing study file, parsed (a dict), or a StudyFileError naming what is wrong."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyFileError(str(path), "", f"cannot be read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(str(path), "", f"not valid TOML: {exc}") from None


def form_values(data: Mapping) -> dict:
    """What the form shows for a parsed study file (JSON-able).

    Returns
    -------
    dict
        ``model``, ``name``, ``seed``, ``conditions`` (the chosen ones), ``all_conditions``,
        ``variables`` (rows: variable, unit, admissible, lower, upper, reference, include),
        ``indexes`` (rows: index, unit, objective, target, min, max), ``budgets``
        (``"section.key"`` -> value) and ``kinds`` (surrogate kinds).
    """
    study = data.get("study", {})
    model_name = study.get("model", "")
    rows, index_rows, all_conditions = [], [], []
    try:
        model = builtin_model(model_name).build(dict(data.get("model", {}).get("parameters", {})))
    except ChassisoptError:
        model = None
    variables = data.get("variables", {})
    objectives = data.get("objectives", {})
    constraints = data.get("constraints", {})
    if model is not None:
        all_conditions = [c.name for c in model.conditions if c.name]  # a model without named conditions has ""
        for v in model.space:
            spec = variables.get(v.name)
            rows.append({"variable": v.name, "unit": v.unit, "admissible": f"{v.lower:g} to {v.upper:g}",
                         "lower": (spec or {}).get("lower", v.lower), "upper": (spec or {}).get("upper", v.upper),
                         "reference": (spec or {}).get("reference", v.reference),
                         "include": "yes" if spec is not None or not variables else "no"})
        for full, index in model.indexes:
            obj = objectives.get(full)
            if not objectives:
                kind = "default"
            elif obj is None:
                kind = "no"
            else:
                kind = "target" if "target" in obj else obj.get("sense", "default")
            con = constraints.get(full, {})
            index_rows.append({"index": full, "unit": index.unit, "objective": kind,
                               "target": (obj or {}).get("target"), "min": con.get("min"), "max": con.get("max")})
    budgets = {f"{sec}.{key}": data.get(sec, {}).get(key) for sec, key in BUDGETS}
    return {"model": model_name, "name": study.get("name", ""), "seed": study.get("seed", 0),
            "conditions": list(data.get("model", {}).get("conditions") or all_conditions),
            "all_conditions": all_conditions, "variables": rows, "indexes": index_rows, "budgets": budgets,
            "kinds": list(data.get("fit", {}).get("kinds", ["linear", "quadratic", "kriging", "neural"]))}


def _number(value: object) -> float | int | None:
    """A form cell as a number (None when empty); text that is not a number stays text for the schema to reject."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return value
    text = str(value).strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text  # type: ignore[return-value]


def apply_form(base: Mapping, values: Mapping) -> dict:
    """The study file *base* (a parsed dict) with the form's *values* (as :func:`form_values` gives them)."""
    data = json.loads(json.dumps(base))  # a deep copy of plain TOML data
    study = data.setdefault("study", {})
    study["name"] = values.get("name", study.get("name"))
    study["model"] = values.get("model", study.get("model"))
    seed = _number(values.get("seed"))
    if seed is not None:
        study["seed"] = seed
    model = data.setdefault("model", {})
    if values.get("conditions") is not None and values.get("all_conditions", True):
        model["conditions"] = [c for c in values["conditions"] if c]
    elif values.get("conditions") is not None:
        model.pop("conditions", None)  # the model has no named running conditions
    variables = {}
    for row in values.get("variables", []):
        if str(row.get("include", "yes")).lower() not in ("yes", "true", "1"):
            continue
        entry = {k: _number(row.get(k)) for k in ("lower", "upper", "reference")}
        entry = {k: v for k, v in entry.items() if v is not None}
        if row.get("unit"):
            entry["unit"] = row["unit"]
        variables[row["variable"]] = entry
    if values.get("variables") is not None:
        data["variables"] = variables
    objectives, constraints = {}, {}
    rows = values.get("indexes")
    chosen = set(model.get("conditions") or [])
    if rows is not None and chosen:
        # indexes of running conditions left out are neither objectives nor constraints
        rows = [r for r in rows if r["index"].rpartition(".")[0] in chosen or "." not in r["index"]]
    for row in rows or []:
        kind = row.get("objective") or "default"
        if kind == "target":
            objectives[row["index"]] = {"target": _number(row.get("target"))}
        elif kind in ("min", "max"):
            objectives[row["index"]] = {"sense": kind}
        elif kind == "default":
            objectives[row["index"]] = {}
        bounds = {k: _number(row.get(k)) for k in ("min", "max")}
        bounds = {k: v for k, v in bounds.items() if v is not None}
        if bounds:
            constraints[row["index"]] = bounds
    if rows is not None:
        # every index left at its default: the study file's short form (no [objectives] table)
        all_default = all((r.get("objective") or "default") == "default" for r in rows)
        data["objectives"] = {} if all_default else objectives
        data["constraints"] = constraints
    for key, value in (values.get("budgets") or {}).items():
        section, _, field = key.partition(".")
        value = value if section == "run" and field == "executor" else _number(value)
        if value is None:
            data.setdefault(section, {}).pop(field, None)
        else:
            data.setdefault(section, {})[field] = value
    if values.get("kinds") is not None:
        data.setdefault("fit", {})["kinds"] = list(values["kinds"])
    return data


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")
_INLINE = ("objectives", "constraints")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # JSON string escapes are valid TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }" if v else "{}"
    raise TypeError(f"study file: cannot write a {type(v).__name__} ({v!r})")


def toml_text(data: Mapping, *, header: str = "") -> str:
    """A study-file dict as TOML text: top-level tables, one level of sub-tables, inline tables below."""
    lines = [f"# {line}" for line in header.splitlines()] + ([""] if header else [])

    def table(prefix: str, body: Mapping) -> None:
        # objectives and constraints read best as one inline table per index
        inline = prefix in _INLINE
        scalars = {k: v for k, v in body.items() if inline or not isinstance(v, Mapping) or not v}
        if scalars or len(scalars) == len(body):
            lines.append(f"[{prefix}]")
            lines.extend(f"{_key(k)} = {_value(v)}" for k, v in scalars.items())
            lines.append("")
        for k, v in body.items():
            if k not in scalars:
                table(f"{prefix}.{_key(k)}", v)

    for name, body in data.items():
        if isinstance(body, Mapping):
            table(_key(name), body)
        else:
            lines.insert(0, f"{_key(name)} = {_value(body)}")
    return "\n".join(lines).rstrip() + "\n"


def check_study_text(text: str, file: Path):
    """Check a study file's text as ``chassisopt validate`` checks the file; returns the :class:`Study`.

    Raises
    ------
    StudyFileError
        The first problem, in the one-line form the command prints (``FILE: field: what``).
    """
    from ..study import Study

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(str(file), "", f"not valid TOML: {exc}") from None
    spec = parse_study(data, path=str(file))
    return Study(spec, file.parent, path=str(file), execute=False)
