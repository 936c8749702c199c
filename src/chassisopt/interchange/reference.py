"""The reference car read from the engineer's property files (``chassisopt init MODEL PATH --reference-from``).

:func:`read_reference` reads TeimOrbit spring (``.spr``), damper (``.dpr``),
bump-stop (``.bum``) and bushing (``.bus``) files, and ``.tir`` tyre files, and
tells what it made of each, one line per quantity:

- **mapped**: a design variable or a fixed parameter the file determines (a spring's
  wheel rate, a bushing's linear limit, a bump stop's ``F_max``), from the law fitted
  to the curve, which for a curve of the law itself is the law to rounding;
- **fitted**: the three-parameter damper law (``c_bl``, ``c_rl``, ``r_h`` at the
  model's knee speed) fitted to a measured force-velocity curve, with its error;
- **not mapped**: what the model cannot take, and why.

Which component a file is comes from its ``FILE_TYPE``; which corner or part, from
its name: ``front``/``rear`` in a spring, damper or bump-stop file's name or, failing
that, in its ``(COMMENTS)`` (the quarter car has one corner, ``front``), a part of
:data:`~chassisopt.interchange.components.BUSHING_PARTS` (``lca_front_bushing``) in
a bushing file's name. Curves are wheel-equivalent (wheel travel, force at the wheel).

How the values reach the study: the body-suspension models keep their fixed data in
the vehicle (:class:`~chassisopt.vehicle.reference_car.ReferenceCar`), so a fitted
damper becomes the car's reference damper (and the ratio variables 1) and every
fixed value goes to a car file; the quarter car's fixed data are
``[model.parameters]`` entries. :func:`write_reference_study` writes the study file,
the design file of the reference design and, where needed, the car file.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..space import DesignSpace
from .components import BUSHING_PARTS
from .fit import fit_damper, fit_progressive
from .teimorbit import Curve, PropertyFile, read_property_file

__all__ = ["ReferenceFromFiles", "read_reference", "write_reference_study"]

_BODY_MODELS = ("full_car", "full_car_ride", "handling")
_TYRE_MODELS = ("full_car", "handling")
_AXIS_BLOCKS = {"FX_CURVE": "x", "FY_CURVE": "y", "FZ_CURVE": "z"}
#: Two files giving one quantity must agree to this share, else the first is kept and the clash said.
_AGREE = 5e-3


@dataclass
class ReferenceFromFiles:
    """What the property files gave.

    Attributes
    ----------
    model : str
        The built-in model.
    values : dict of str to float
        Design variables (the variables' units) the files determine.
    car : dict of str to float
        :class:`ReferenceCar` fields (SI) for the body-suspension models.
    parameters : dict of str to object
        ``[model.parameters]`` entries (the quarter car's fixed data, ``tyre_file``).
    lines : list of str
        One line per mapped, fitted or not-mapped quantity.
    damper_fit_error_pct : dict of str to float
        Largest deviation of each fitted damper law, % of the curve's peak force, by file.
    """

    model: str
    values: dict[str, float] = field(default_factory=dict)
    car: dict[str, float] = field(default_factory=dict)
    parameters: dict[str, object] = field(default_factory=dict)
    lines: list[str] = field(default_factory=list)
    damper_fit_error_pct: dict[str, float] = field(default_factory=dict)
    _sources: dict[str, str] = field(default_factory=dict, repr=False)

    def _set(self, table: dict, key: str, value: float, source: str, shown: str, label: str = "") -> None:
        label = label or key
        if key in table and abs(table[key] - value) > _AGREE * max(abs(table[key]), 1e-300):
            self.lines.append(f"not mapped: {label} = {shown} from {source}: {self._sources[label]} gave "
                              f"{table[key]:.6g} (kept)")
            return
        table[key] = value
        self._sources[label] = source
        self.lines.append(f"mapped: {label} = {shown} from {source}")


def _corner(path: Path, comments: list[str], family: str) -> str | None:
    """``front`` or ``rear`` from the file's name, else from its ``(COMMENTS)``; None when neither says one."""
    if family == "quarter":
        return "front"
    for text in (path.stem.lower(), " ".join(comments).lower()):
        hits = [c for c in ("front", "rear") if c in text]
        if len(hits) == 1:
            return hits[0]
    return None


def _part(path: Path) -> str | None:
    stem = path.stem.lower()
    hits = [p for p in BUSHING_PARTS if p in stem]
    return max(hits, key=len) if hits else None


def read_reference(paths: list[str | Path], model_name: str) -> ReferenceFromFiles:
    """Read property files into a reference design and fixed parameters of *model_name*.

    Parameters
    ----------
    paths : list of str or Path
        ``.spr``, ``.dpr``, ``.bum``, ``.bus`` and ``.tir`` files.
    model_name : str
        A built-in model with suspension components: ``full_car``, ``full_car_ride``,
        ``handling``, ``quarter_car``.

    Returns
    -------
    ReferenceFromFiles

    Raises
    ------
    ConfigError
        A model without components; a broken file (one line naming file, line and key,
        :func:`~chassisopt.interchange.teimorbit.read_property_file`).
    """
    from ..registry import builtin_model

    if model_name in _BODY_MODELS:
        family = "body"
    elif model_name == "quarter_car":
        family = "quarter"
    else:
        raise ConfigError(f"--reference-from: model {model_name!r} has no spring, damper or bushing laws; "
                          f"property files are read for {', '.join(_BODY_MODELS)} and quarter_car")
    model = builtin_model(model_name).build()
    space = model.space
    out = ReferenceFromFiles(model_name)
    if family == "body":
        from ..vehicle.full_car import assemble
        from ..vehicle.reference_car import ReferenceCar

        fixed = ReferenceCar()
        preload = {"front": float(assemble(fixed).preload[0]), "rear": float(assemble(fixed).preload[2])}
    else:
        from ..vehicle.quarter_car import QuarterCarParameters

        fixed = QuarterCarParameters()
        preload = {"front": fixed.spring_preload}
    for raw in paths:
        path = Path(raw)
        if path.suffix.lower() == ".tir":
            _tyre(out, path, model_name)
            continue
        pf = read_property_file(path)
        kind = pf.file_type
        if kind == "bus":
            _bushing(out, path, pf, family, space, fixed)
            continue
        if kind not in ("spr", "dpr", "bum"):
            out.lines.append(f"not mapped: {path}: FILE_TYPE '{kind}' is none of spr, dpr, bum, bus, tir")
            continue
        corner = _corner(path, pf.comments, family)
        if corner is None:
            out.lines.append(f"not mapped: {path}: neither its name nor its comments say front or rear "
                             "(which corner it is)")
            continue
        prefix = f"{corner}_" if family == "body" else ""
        curve = pf.curves["CURVE"]
        if kind == "dpr":
            _damper(out, path, curve, family, prefix, fixed)
        elif kind == "spr":
            fit = fit_progressive(curve.x, curve.y, where=str(path))
            p = fit.parameters
            _design(out, space, f"{prefix}spring_stiffness", p["stiffness"], str(path))
            if p["max_force"] > 0:
                _design(out, space, f"{prefix}bump_stop_engagement",
                        p["engagement"] - preload[corner] / p["stiffness"], str(path))
                _design(out, space, f"{prefix}bump_stop_exponent", p["exponent"], str(path))
                _fixed(out, family, "bump_stop_max_force", p["max_force"], str(path), "N")
                _fixed(out, family, "bump_stop_range", p["stop_range"], str(path), "m")
            else:
                out.lines.append(f"not mapped: {prefix}bump_stop_*: {path} is linear all along (no bump stop)")
            out.lines.append(f"fitted: {path}: spring and bump stop, error max {fit.max_error_pct:.3g} % of "
                             "the peak force")
        else:
            fit = fit_progressive(curve.x, curve.y, linear=False, where=str(path))
            p = fit.parameters
            _design(out, space, f"{prefix}bump_stop_exponent", p["exponent"], str(path))
            _fixed(out, family, "bump_stop_max_force", p["max_force"], str(path), "N")
            _fixed(out, family, "bump_stop_range", p["stop_range"], str(path), "m")
            out.lines.append(f"not mapped: {prefix}bump_stop_engagement: a .bum curve starts at the stop "
                             f"({path}); the .spr gives it")
    return out


def _design(out: ReferenceFromFiles, space: DesignSpace, name: str, si_value: float, source: str) -> None:
    """Map design variable *name* (an SI value), if inside its admissible range."""
    var = space[name]
    value = si_value / var.scale
    # a value on a bound may come back a rounding beyond it
    slack = 1e-6 * (var.upper - var.lower)
    if var.lower - slack <= value <= var.upper + slack:
        value = min(max(value, var.lower), var.upper)
    else:
        out.lines.append(f"not mapped: {name} = {value:.6g} {var.unit} from {source}: outside the admissible "
                         f"range {var.lower:g} to {var.upper:g} {var.unit} (the reference value is kept)")
        return
    out._set(out.values, name, float(value), source, f"{value:.6g} {var.unit}")


def _fixed(out: ReferenceFromFiles, family: str, name: str, value: float, source: str, unit: str) -> None:
    """Map fixed value *name*: a car field (body family) or a ``[model.parameters]`` entry."""
    table, label = (out.car, f"car.{name}") if family == "body" else (out.parameters, f"model.parameters.{name}")
    out._set(table, name, float(value), source, f"{value:.6g} {unit}", label)  # type: ignore[arg-type]


def _damper(out: ReferenceFromFiles, path: Path, curve: Curve, family: str, prefix: str, fixed: object) -> None:
    """Fit the three-parameter law at the model's knee (*fixed*: the car or the quarter car's parameters)."""
    fit = fit_damper(curve.x, curve.y, knee_speed=fixed.damper_knee_speed,
                     knee_smoothing=fixed.damper_knee_smoothing, sign_smoothing=fixed.damper_sign_smoothing,
                     where=str(path))
    p = fit.parameters
    out.lines.append(f"fitted: {path}: three-parameter damper law at knee {fixed.damper_knee_speed:g} m/s: "
                     f"c_bl {p['bump_low_speed']:.6g} N*s/m, c_rl {p['rebound_low_speed']:.6g} N*s/m, "
                     f"r_h {p['high_speed_ratio']:.4g}; error RMS {fit.rms_error_pct:.2f} %, max "
                     f"{fit.max_error_pct:.2f} % of the peak force")
    out.damper_fit_error_pct[str(path)] = fit.max_error_pct
    for law_name in ("bump_low_speed", "rebound_low_speed", "high_speed_ratio"):
        unit = "-" if law_name == "high_speed_ratio" else "N*s/m"
        _fixed(out, family, f"{prefix}damper_{law_name}", p[law_name], str(path), unit)
        ratio = f"{prefix}damper_{law_name}_ratio" if law_name != "high_speed_ratio" else f"{prefix}damper_{law_name}"
        out._set(out.values, ratio, 1.0, str(path), "1 (the fitted law is the new reference)")


def _bushing(out: ReferenceFromFiles, path: Path, pf: PropertyFile, family: str, space: DesignSpace,
             car: object) -> None:
    """Fit each modelled direction of a bushing file; the loss factor from its ``[DAMPING]``."""
    if family != "body":
        out.lines.append(f"not mapped: {path}: the {out.model} model has no bushings")
        return
    part = _part(path)
    if part is None:
        out.lines.append(f"not mapped: {path}: its name must hold one of {', '.join(BUSHING_PARTS)}")
        return
    etas = []
    for block, curve in pf.curves.items():
        axis = _AXIS_BLOCKS.get(block)
        if axis is None:
            out.lines.append(f"not mapped: {path}: [{block}] (the model has translational bushing laws only)")
            continue
        if axis not in BUSHING_PARTS[part]:
            out.lines.append(f"not mapped: {path}: [{block}]: the model has no {part} law along {axis}")
            continue
        name = f"{part}_{axis}"
        fit = fit_progressive(curve.x, curve.y, where=f"{path} [{block}]")
        p = fit.parameters
        _design(out, space, f"{name}_stiffness", p["stiffness"], str(path))
        if p["max_force"] > 0:
            _design(out, space, f"{name}_linear_limit", p["engagement"], str(path))
            _design(out, space, f"{name}_exponent", p["exponent"], str(path))
            _fixed(out, family, f"{name}_max_force", p["max_force"], str(path), "N")
            _fixed(out, family, "bushing_progressive_range", p["stop_range"], str(path), "m")
        out.lines.append(f"fitted: {path} [{block}]: error max {fit.max_error_pct:.3g} % of the peak force")
        key = f"DAMPING.{axis.upper()}_DAMPING"
        if key in pf.values and not isinstance(pf.values[key], str) and p["stiffness"] > 0:
            c = float(pf.values[key]) * pf.units["FORCE"] * pf.units["TIME"] / pf.units["LENGTH"]
            etas.append(c * 2.0 * np.pi * car.bushing_reference_frequency / p["stiffness"])
    for eta in etas:
        _fixed(out, family, "bushing_loss_factor", float(eta), str(path), "-")


def _tyre(out: ReferenceFromFiles, path: Path, model_name: str) -> None:
    """A ``.tir`` file, checked, as the handling model's ``tyre_file``."""
    from ..vehicle.tir import read_tir

    read_tir(path)  # one line naming file, line and key if broken
    if model_name not in _TYRE_MODELS:
        out.lines.append(f"not mapped: {path}: the {model_name} model has no Magic Formula tyre")
        return
    out.parameters["tyre_file"] = str(path.resolve())
    out._sources["model.parameters.tyre_file"] = str(path)
    out.lines.append(f"mapped: tyre_file = {path} (Magic Formula, read at every run)")


def write_reference_study(model_name: str, path: str | Path, files: list[str | Path], *,
                          force: bool = False) -> tuple[Path, ReferenceFromFiles]:
    """Write a study of *model_name* whose reference comes from property *files*.

    Beside the study file: ``reference.toml`` (the reference design, every variable) and, for the
    body-suspension models when a fixed value was read, ``car.toml`` (the vehicle with those values),
    named in ``[model.parameters] car_file``.

    Returns
    -------
    (Path, ReferenceFromFiles)
        The study file and what the files gave.

    Raises
    ------
    ConfigError
        A file exists (without *force*), a broken property file, a model without components.
    """
    from ..registry import builtin_model
    from ..templates import study_template

    path = Path(path)
    file = path if path.suffix == ".toml" else path / "study.toml"
    folder = file.parent
    found = read_reference(list(files), model_name)
    written = [file, folder / "reference.toml"] + ([folder / "car.toml"] if found.car else [])
    for target in written:
        if target.exists() and not force:
            raise ConfigError(f"{target}: already exists (use --force to overwrite)")
    folder.mkdir(parents=True, exist_ok=True)
    model = builtin_model(model_name).build()
    values = {v.name: found.values.get(v.name, v.reference) for v in model.space}
    sources = ", ".join(str(Path(f)) for f in files)
    design = ["# chassisopt design file: the reference design read from property files", f"# {sources}", "",
              "[design]", f"model = {json.dumps(model_name)}", 'study = "reference-from-files"',
              'pick = "reference"', "", "[design.values]   # every variable of the model, in its unit"]
    design += [f"{name} = {value!r}   # {model.space[name].unit}" for name, value in values.items()]
    (folder / "reference.toml").write_text("\n".join(design) + "\n", encoding="utf-8")
    entries = dict(found.parameters)
    if found.car:
        from ..vehicle.reference_car import ReferenceCar

        ReferenceCar().evolve(**found.car).to_toml(folder / "car.toml")
        # the models read car and tyre files relative to the working folder: an absolute path
        entries["car_file"] = str((folder / "car.toml").resolve())
    if model_name == "quarter_car":
        from ..vehicle.quarter_car import QuarterCarParameters

        dataclasses.replace(QuarterCarParameters(), **{k: v for k, v in entries.items()})  # checks the values
    text = study_template(model_name, name=folder.name if file.name == "study.toml" else file.stem,
                          reference_from=folder / "reference.toml", study_folder=folder)
    lines = [f"{k} = {json.dumps(v) if isinstance(v, str) else repr(float(v))}   # from "
             f"{found._sources.get(f'model.parameters.{k}', sources)}" for k, v in entries.items()]
    text = text.replace("[model.parameters]\n", "[model.parameters]\n" + "".join(line + "\n" for line in lines), 1)
    file.write_text(text, encoding="utf-8")
    return file, found
