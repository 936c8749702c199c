"""CarSim-style parsfile of the design's springs, dampers, bump stops and bushings, as tables.

A parsfile (the VehicleSim text format CarSim reads and writes) is a list of
``KEYWORD value`` lines and tables: a ``KEYWORD_TABLE`` line naming the table,
rows of numbers, ``ENDTABLE``; ``#`` starts a comment line, and the file opens
with ``PARSFILE`` and a ``#FullDataName`` line. chassisopt writes one file,
``chassisopt.par``, with the keywords below; their names follow CarSim's
suspension screens (compression-positive force tables against displacement or
rate, mm and N), but they are chassisopt's own choice and were not checked
against a CarSim release: map them onto your dataset's keywords when you import
the tables (``docs/property_files.md``).

=====================================  ===================================  ======================
keyword                                 rows                                 sign
=====================================  ===================================  ======================
``SPRING_FORCE_TABLE <corner>``        spring compression mm, force N       compression positive
``DAMPER_FORCE_TABLE <corner>``        compression rate mm/s, force N       compression positive
``BUMP_STOP_FORCE_TABLE <corner>``     bumper compression mm, force N       compression positive
``BUSHING_FORCE_TABLE <part> <axis>``  deflection mm, force N               odd, along the axis
=====================================  ===================================  ======================

``<corner>`` is ``front`` or ``rear``; ``<part>`` a
:data:`~chassisopt.interchange.components.BUSHING_PARTS` name, ``<axis>`` x, y or z.
A damper's compression rate is the negative of the models' extension speed, so
its table is the law's curve mirrored (``F_comp(v) = -F(-v)``). The spring
table's compression is measured from the free length, as in the ``.spr``; the
rows are those of :mod:`chassisopt.interchange.teimorbit` (the same 0.5 % rule).

:func:`read_parsfile_tables` reads the tables of such a file back (SI); a broken
table is one line naming the file, the line and the keyword.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import StudyFileError
from .components import Components
from .teimorbit import FileHeader, bump_stop_curve, bushing_curve, damper_curve, read_text, spring_curve

__all__ = ["write_parsfile", "read_parsfile_tables", "KEYWORDS"]

#: The table keywords written, with their abscissa's SI unit per mm or mm/s of the file.
KEYWORDS = ("SPRING_FORCE_TABLE", "DAMPER_FORCE_TABLE", "BUMP_STOP_FORCE_TABLE", "BUSHING_FORCE_TABLE")


def _table(keyword: str, args: str, x: np.ndarray, y: np.ndarray) -> list[str]:
    return [f"{keyword} {args}"] + [f"{a * 1e3:.10g}, {b:.10g}" for a, b in zip(x, y)] + ["ENDTABLE"]


def write_parsfile(path: str | Path, components: Components, header: FileHeader) -> Path:
    """Write the components as one CarSim-style parsfile.

    Parameters
    ----------
    path : str or Path
    components : Components
    header : FileHeader

    Returns
    -------
    Path
    """
    lines = ["PARSFILE", f"#FullDataName chassisopt`{header.study} {header.design}`{header.design_key}"]
    lines += [f"# {line}" for line in header.lines()]
    lines += ["# Units: mm, mm/s, N. Wheel-equivalent: wheel travel and force at the wheel.",
              "# Tables: compression positive (dampers: compression rate); bushings odd along their axis."]
    for corner, law in components.springs.items():
        lines += [f"# {corner} spring: free length to the design position {law.design_deflection * 1e3:.6g} mm"]
        lines += _table("SPRING_FORCE_TABLE", corner, *spring_curve(law))
    for corner, law in components.dampers.items():
        v, f = damper_curve(law)
        lines += _table("DAMPER_FORCE_TABLE", corner, -v[::-1], -f[::-1])
    for corner, law in components.bump_stops.items():
        lines += [f"# {corner} bump stop: engages {law.engagement * 1e3:.6g} mm above the design position"]
        lines += _table("BUMP_STOP_FORCE_TABLE", corner, *bump_stop_curve(law))
    for part, law in components.bushings.items():
        for axis, direction in law.directions.items():
            lines += _table("BUSHING_FORCE_TABLE", f"{part} {axis}", *bushing_curve(direction))
    lines.append("END")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def read_parsfile_tables(path: str | Path) -> dict[tuple[str, ...], tuple[np.ndarray, np.ndarray]]:
    """The force tables of a parsfile, by ``(KEYWORD, arg, ...)``, abscissa and force in SI.

    Damper tables are read as written (compression rate, compression force).

    Raises
    ------
    StudyFileError
        A table row that is not two numbers, a table without ``ENDTABLE``, an abscissa that
        does not increase, a table given twice: one line naming file, line and keyword.
    """
    where, text = read_text(path, "parsfile")
    tables: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray]] = {}
    current: tuple[str, ...] | None = None
    rows: list[tuple[float, float]] = []
    start = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        at = f"{where}:{number}"
        if current is None:
            words = line.split()
            if words[0].upper() in KEYWORDS:
                current, rows, start = tuple([words[0].upper(), *words[1:]]), [], number
                if current in tables:
                    raise StudyFileError(at, " ".join(current), "table given twice")
            continue
        if line.upper() == "ENDTABLE":
            x = np.array([r[0] for r in rows]) * 1e-3
            y = np.array([r[1] for r in rows])
            if x.size < 2:
                raise StudyFileError(f"{where}:{start}", " ".join(current), f"a table needs 2 rows, got {x.size}")
            tables[current] = (x, y)
            current = None
            continue
        if line.upper() == "END" or line.split()[0].upper() in KEYWORDS:
            raise StudyFileError(at, " ".join(current), f"no ENDTABLE before {line!r} (the table starts on line "
                                 f"{start})")
        parts = line.replace(",", " ").split()
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != 2 or not all(math.isfinite(v) for v in values):
            raise StudyFileError(at, " ".join(current), f"a table row is two numbers, got {line!r}")
        if rows and not values[0] > rows[-1][0]:
            raise StudyFileError(at, " ".join(current), f"non-monotonic table: {values[0]:g} after {rows[-1][0]:g}")
        rows.append((values[0], values[1]))
    if current is not None:
        raise StudyFileError(f"{where}:{start}", " ".join(current), "no ENDTABLE")
    return tables
