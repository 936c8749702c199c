"""``chassisopt export STUDY --design chosen|balanced|ROW --to teimorbit|carsim|fmu``: one design, out.

The design comes from the finished study through its store: the ``decide``
stage's ``x_chosen`` and ``x_balanced``, or the verified design of row ``ROW``
(the numbering of the report's verified designs). Every file's comment header
names the study, the design and its key in the store, and the date.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import numpy as np

from ..errors import ConfigError, StoreError
from .carsim import write_parsfile
from .components import design_components
from .fmu_start import fmu_start_values, write_fmu_start_values
from .teimorbit import FileHeader, write_bump_stop, write_bushing, write_damper, write_spring

__all__ = ["study_design", "export_design", "write_components", "FORMATS"]

FORMATS = ("teimorbit", "carsim", "fmu")


def study_design(study, design: str = "chosen") -> tuple[dict[str, float], str, str]:
    """``(values, label, key)`` of a design of a finished study.

    Parameters
    ----------
    study : Study
        :meth:`chassisopt.Study.open`.
    design : str
        ``chosen``, ``balanced``, or the row of a verified design (an integer).

    Returns
    -------
    values : dict of str to float
        Every variable of the study's model, in the variables' units (fixed ones included).
    label : str
        ``chosen``, ``balanced`` or ``verified row N``.
    key : str
        The design's key in the study store.

    Raises
    ------
    ConfigError
        No finished ``decide`` (or ``verify``) stage, or a row out of range.
    StoreError
        The study database belongs to another version of the study file.
    """
    from ..simulate.base import Restricted
    from ..store import design_key

    if not study.db_path.exists():
        raise ConfigError(f"{study.path}: no results yet (run the study first)")
    with study.store(readonly=True) as store:
        digest = store.get_meta("digest")
        if digest is not None and digest != study.digest():
            raise StoreError(f"{study.db_path}: was made with other variables, DOE settings, seed or model "
                             f"parameters than {study.path} now has: its designs are not this study's")
        if design in ("chosen", "balanced"):
            dec = study.record("decide", store=store)
            if dec is None:
                raise ConfigError(f"--design {design}: the decide stage of {study.path} has not finished "
                                  f"(run `chassisopt run {study.path}`)")
            x_named = dec.x_chosen if design == "chosen" else dec.x_balanced
            x = np.array([x_named[n] for n in study.space.names], dtype=float)
            label = design
        else:
            try:
                row = int(design)
            except ValueError:
                raise ConfigError(f"--design: {design!r} is none of chosen, balanced or a verified row "
                                  "number") from None
            _, _, X = store.designs("verify")
            if not 0 <= row < len(X):
                raise ConfigError(f"--design: verified row {row} does not exist ({len(X)} verified designs: "
                                  f"0 to {len(X) - 1})")
            x = np.asarray(X[row], dtype=float)
            label = f"verified row {row}"
    model = study.model
    full = model.expand(x[None, :])[0] if isinstance(model, Restricted) else x
    space = model.model.space if isinstance(model, Restricted) else model.space
    return dict(zip(space.names, map(float, full))), label, design_key(model.fingerprint(), x)


def write_components(folder: str | Path, model, values: dict[str, float], header: FileHeader,
                     to: str = "teimorbit") -> list[Path]:
    """Write the components of design *values* of *model* in format *to*; returns the paths written.

    ``teimorbit``: ``<corner>_spring.spr``, ``<corner>_damper.dpr``, ``<corner>_bump_stop.bum``,
    ``<part>.bus``; ``carsim``: ``chassisopt.par``; ``fmu``: ``start_values.toml`` and ``.json``.
    """
    folder = Path(folder)
    if to not in FORMATS:
        raise ConfigError(f"--to: {to!r} is not one of {', '.join(FORMATS)}")
    if to == "fmu":
        return write_fmu_start_values(folder, fmu_start_values(model, values), header)
    parts = design_components(model, values)
    if to == "carsim":
        return [write_parsfile(folder / "chassisopt.par", parts, header)]
    out = []
    for corner, law in parts.springs.items():
        out.append(write_spring(folder / f"{corner}_spring.spr", law, header, name=f"{corner} spring"))
    for corner, law in parts.dampers.items():
        out.append(write_damper(folder / f"{corner}_damper.dpr", law, header, name=f"{corner} damper"))
    for corner, law in parts.bump_stops.items():
        out.append(write_bump_stop(folder / f"{corner}_bump_stop.bum", law, header, name=f"{corner} bump stop"))
    for part, law in parts.bushings.items():
        out.append(write_bushing(folder / f"{part}.bus", law, header, name=part.replace("_", " ")))
    return out


def export_design(study, *, design: str = "chosen", to: str = "teimorbit", output: str | Path | None = None,
                  date: str | None = None) -> list[Path]:
    """Write one design of a finished study as simulator files.

    Parameters
    ----------
    study : Study
    design : str
        ``chosen``, ``balanced`` or a verified row.
    to : {"teimorbit", "carsim", "fmu"}
    output : str or Path, optional
        Folder; default ``<study folder>/export/<to>``.
    date : str, optional
        ISO date for the headers (default today, UTC).

    Returns
    -------
    list of Path
    """
    if to not in FORMATS:
        raise ConfigError(f"--to: {to!r} is not one of {', '.join(FORMATS)}")
    values, label, key = study_design(study, design)
    header = FileHeader(study.spec.study.name, key, label,
                        date or _dt.datetime.now(_dt.timezone.utc).date().isoformat(), study.spec.study.model)
    folder = Path(output) if output is not None else study.folder / "export" / to
    return write_components(folder, study.model, values, header, to)
