"""FMU start values of a design: the FMU's own variable names and their values, as TOML and JSON.

An FMU study sets each design variable as the start value of one FMU parameter
(``[model.fmu.variables]``: name and unit factor) and fixed ones for every run
(``[model.fmu] parameters``). :func:`fmu_start_values` gives those start values
for one design, every name checked against the FMU's ``modelDescription.xml``;
:func:`write_fmu_start_values` writes them as ``start_values.toml`` (a comment
header, then ``"name" = value``) and ``start_values.json`` (the header's fields
and a ``start_values`` mapping that ``fmpy.simulate_fmu(start_values=...)`` takes).
A running condition's own start values are not included: they belong to the event.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .teimorbit import FileHeader

__all__ = ["fmu_start_values", "write_fmu_start_values"]


def fmu_start_values(model: object, values: dict[str, float]) -> dict[str, float]:
    """Start values (FMU variable name -> value in the FMU's units) of the design *values*.

    Parameters
    ----------
    model : FmuModel
        The study's model, or a study's restriction of one.
    values : dict of str to float
        Every design variable of the model, in the variables' units.

    Raises
    ------
    ConfigError
        The model is not an FMU, a variable has no value, or a name is not a variable of the FMU.
    """
    from ..simulate.base import Restricted
    from ..simulate.fmu import FmuModel, fmu_variables

    inner = model.model if isinstance(model, Restricted) else model
    if not isinstance(inner, FmuModel):
        raise ConfigError(f"--to fmu: model {getattr(inner, 'name', type(inner).__name__)!r} is not an FMU; "
                          "FMU start values are written for FMU studies (--to teimorbit or carsim for the "
                          "built-in vehicle models)")
    missing = [n for n in inner.space.names if n not in values]
    if missing:
        raise ConfigError(f"design: no value for {', '.join(missing[:3])}")
    x = np.array([values[n] for n in inner.space.names], dtype=float)
    start = {**{k: float(v) for k, v in inner.fixed.items() if isinstance(v, (int, float))},
             **inner.simulator_values(x)}
    known = fmu_variables(inner.path)
    for name in start:
        if name not in known:
            raise ConfigError(f"{inner.path}: {name!r} is not a variable of the FMU's modelDescription.xml")
    return start


def write_fmu_start_values(folder: str | Path, start: dict[str, float], header: FileHeader) -> list[Path]:
    """Write ``start_values.toml`` and ``start_values.json`` into *folder*; returns both paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    toml = [f"# {line}" for line in header.lines()]
    toml += ["# FMU start values (the FMU's variable names and units)", ""]
    toml += [f"{json.dumps(name)} = {value!r}" for name, value in start.items()]
    (folder / "start_values.toml").write_text("\n".join(toml) + "\n", encoding="utf-8")
    data = {"study": header.study, "model": header.model, "design": header.design, "design_key": header.design_key,
            "date": header.date, "start_values": start}
    (folder / "start_values.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return [folder / "start_values.toml", folder / "start_values.json"]
