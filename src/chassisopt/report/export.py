"""Exports: the study's tables as CSV / Parquet (Excel when ``openpyxl`` is installed) and the chosen design
as a design file that a new study reads back as its reference (``[study] reference_from``).

Tables (one file each, ``<name>.<format>``)

=========== =====================================================================================
designs     every exact run's design: role, position, key, status, message, variables
indexes     the same rows with their index values (NaN where not ok)
failures    every failed evaluation: role, design key, condition, status, message, variables
pareto      the surrogate Pareto set: candidate, variables, predicted indexes, robustness, verified
verified    the verified designs: variables, predicted and exact indexes, status, ranking, choice
=========== =====================================================================================
"""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from . import query as q

__all__ = ["export_tables", "design_file_text", "write_design_file", "TABLES", "FORMATS"]

TABLES = ("designs", "indexes", "failures", "pareto", "verified")
FORMATS = ("csv", "parquet", "xlsx")


def _tables(r: q.StudyReader) -> dict[str, Callable[[], pd.DataFrame | None]]:
    head = ["role", "position", "key", "status", "message"]
    return {"designs": lambda: q.designs(r)[head + list(r.space.names)],
            "indexes": lambda: q.designs(r)[head[:4] + list(r.model.index_names)],
            "failures": lambda: q.failures(r), "pareto": lambda: q.front(r), "verified": lambda: q.verified(r)}


def export_tables(r: q.StudyReader, folder: str | Path, formats: tuple[str, ...] = ("csv", "parquet"), *,
                  on_error: Callable[[str, Exception], None] | None = None) -> list[Path]:
    """Write :data:`TABLES` (those the study has) in each of *formats* into *folder*; returns the paths.

    Parameters
    ----------
    on_error : callable, optional
        Called with ``(table name, exception)`` for a table that cannot be built (a damaged
        artifact), which is then skipped; by default the exception propagates.

    Raises
    ------
    ConfigError
        An unknown format, or ``xlsx`` without ``openpyxl`` installed.
    """
    from ..errors import ConfigError

    for fmt in formats:
        if fmt not in FORMATS:
            raise ConfigError(f"--format: {fmt!r} is not one of {', '.join(FORMATS)}")
        if fmt == "xlsx" and importlib.util.find_spec("openpyxl") is None:
            raise ConfigError("--format: xlsx needs openpyxl (pip install 'chassisopt[excel]')")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    tables: dict[str, pd.DataFrame | None] = {}
    for name, build in _tables(r).items():
        try:
            tables[name] = build()
        except Exception as exc:  # noqa: BLE001 - handed to the caller's handler, or raised
            if on_error is None:
                raise
            on_error(f"table {name}", exc)
    for fmt in formats:
        if fmt == "xlsx":
            path = folder / "tables.xlsx"
            with pd.ExcelWriter(path) as writer:
                for name, frame in tables.items():
                    if frame is not None:
                        frame.to_excel(writer, sheet_name=name, index=False)
            paths.append(path)
            continue
        for name, frame in tables.items():
            if frame is None:
                continue
            path = folder / f"{name}.{fmt}"
            if fmt == "csv":
                frame.to_csv(path, index=False)
            else:
                frame.to_parquet(path, index=False)
            paths.append(path)
    return paths


def _toml_key(name: str) -> str:
    return name if name.replace("_", "").replace("-", "").isalnum() else json.dumps(name)


def design_file_text(chosen: dict) -> str:
    """The design file of :func:`~chassisopt.report.query.chosen_design`'s result (TOML text).

    Values are written with ``repr`` (17 significant digits), so reading the file back gives the
    exact float64 values of the chosen design.
    """
    source = chosen.get("source") or f"verified design {chosen['verified_row']}"
    lines = [f"# chassisopt design file: the design chosen in study {chosen['study']!r} "
             f"(pick {chosen['pick']!r}, {source}).",
             "# Use it as the reference of a new study:  [study] reference_from = \"chosen.toml\"",
             "# or:  chassisopt init MODEL FOLDER --reference chosen.toml",
             "", "[design]", f"model = {json.dumps(chosen['model'])}", f"study = {json.dumps(chosen['study'])}",
             f"pick = {json.dumps(chosen['pick'])}",
             f"average_improvement = {float(chosen['average_improvement'])!r}   # % over the reference, mean "
             "over every objective to minimise or maximise, as the report's table (nan: every objective is a "
             "goal-programming target)"]
    if "kept_average_improvement" in chosen:
        lines.append(f"kept_average_improvement = {float(chosen['kept_average_improvement'])!r}   # the same "
                     "over the objectives the reduction kept")
    lines += ["varied = [" + ", ".join(json.dumps(n) for n in chosen["varied"]) + "]",
             "", "[design.values]   # every variable of the model, in its unit"]
    for name, value in chosen["values"].items():
        unit = chosen["units"].get(name, "")
        lines.append(f"{_toml_key(name)} = {float(value)!r}" + (f"   # {unit}" if unit else ""))
    if chosen["indexes"]:
        lines += ["", "[design.indexes]   # exact values of every index of the design (for information; not "
                  "read back)"]
        lines += [f"{_toml_key(n)} = {float(v)!r}" for n, v in chosen["indexes"].items() if v == v]
    return "\n".join(lines) + "\n"


def write_design_file(r: q.StudyReader, path: str | Path) -> Path | None:
    """Write the chosen design as a design file; None (nothing written) before the ``decide`` stage."""
    chosen = q.chosen_design(r)
    if chosen is None:
        return None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(design_file_text(chosen), encoding="utf-8")
    return path
