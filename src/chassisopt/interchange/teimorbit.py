"""TeimOrbit property files (the ADAMS/Car ``.spr``, ``.dpr``, ``.bum``, ``.bus`` formats): writers and a reader.

A TeimOrbit file is a list of ``[BLOCK]`` sections; ``$`` starts a comment
(whole line or trailing, outside quotes); a section holds ``KEY = value`` lines,
a ``(COMMENTS)`` sub-block of quoted strings, or a curve: a ``{ x y }`` column
header followed by rows of two numbers. What chassisopt writes:

=======  ======================================================================  ============================
file     blocks                                                                  curve columns
=======  ======================================================================  ============================
``spr``  ``[MDI_HEADER]``, ``[UNITS]``, ``[SPRING_DATA]`` ``FREE_LENGTH``,       ``{ disp force }``
         ``[CURVE]``: spring and bump stop (seed eq. 2) together
``dpr``  ``[MDI_HEADER]``, ``[UNITS]``, ``[CURVE]``                              ``{ vel force }``
``bum``  ``[MDI_HEADER]``, ``[UNITS]``, ``[CURVE]`` from the engagement on       ``{ disp force }``
``bus``  ``[MDI_HEADER]``, ``[UNITS]``, ``[DAMPING]``, one                       ``{ x fx }``, ``{ y fy }``,
         ``[FX_CURVE]``/``[FY_CURVE]``/``[FZ_CURVE]`` per modelled direction     ``{ z fz }``
=======  ======================================================================  ============================

Units: ``LENGTH = 'mm'``, ``FORCE = 'newton'``, ``TIME = 'second'`` (velocity
mm/s), ``ANGLE = 'degrees'``, ``MASS = 'kg'``. Signs: spring and bump-stop
displacement is compression, damper velocity is extension (rebound) positive;
the laws are wheel-equivalent (wheel travel, force at the wheel), as in the
models. ``FREE_LENGTH`` is the spring's compression at the design position
(``preload / K``) plus the installed length passed to :func:`write_spring`
(0 when none is given: set the installed length or the preload in the assembly).

Curves are sampled so that linear interpolation between the rows reproduces the
law within 0.5 % of the force at every point of the curve's span (a floor of 1 %
of the largest force of the span near a zero crossing); ``tests/test_interchange.py``
measures it.

:func:`read_property_file` reads any of these files (the reader accepts meter,
millimetre and centimetre, newton and kilonewton, second and millisecond, and
converts to SI); every error is a :class:`~chassisopt.errors.StudyFileError` of one
line naming the file, the line and the key, e.g.
``damper.dpr:14: CURVE.vel: not increasing (12.0 after 15.0)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import StudyFileError
from .components import BumpStopLaw, BushingLaw, DamperLaw, SpringLaw

__all__ = [
    "FileHeader",
    "Curve",
    "PropertyFile",
    "read_property_file",
    "write_spring",
    "write_damper",
    "write_bump_stop",
    "write_bushing",
    "spring_curve",
    "damper_curve",
    "bump_stop_curve",
    "bushing_curve",
    "FILE_TYPES",
]

#: File type -> the curve blocks it must hold.
FILE_TYPES = {"spr": ("CURVE",), "dpr": ("CURVE",), "bum": ("CURVE",), "bus": ()}

_LENGTH = {"mm": 1e-3, "millimeter": 1e-3, "millimetre": 1e-3, "cm": 1e-2, "centimeter": 1e-2,
           "centimetre": 1e-2, "meter": 1.0, "metre": 1.0, "m": 1.0}
_FORCE = {"newton": 1.0, "n": 1.0, "kilo_newton": 1e3, "kilonewton": 1e3, "kn": 1e3}
_TIME = {"second": 1.0, "sec": 1.0, "s": 1.0, "millisecond": 1e-3, "ms": 1e-3}
_UNIT_TABLES = {"LENGTH": _LENGTH, "FORCE": _FORCE, "TIME": _TIME}
_SECTION = re.compile(r"^\[(?P<name>[A-Za-z0-9_ ]+)\]$")
_ENTRY = re.compile(r"^(?P<key>[A-Za-z][A-Za-z0-9_]*)\s*=\s*(?P<value>.*)$")
_COLUMNS = re.compile(r"^\{(?P<body>[^}]*)\}$")
_BUSHING_BLOCKS = {"x": "FX_CURVE", "y": "FY_CURVE", "z": "FZ_CURVE"}


@dataclass(frozen=True)
class FileHeader:
    """What the comment header of every exported file carries, so a file can be traced to its study.

    Parameters
    ----------
    study : str
        The study's name.
    design_key : str
        The design's key in the study store (:func:`chassisopt.store.design_key`).
    design : str
        Which design: ``chosen``, ``balanced``, ``verified row 12``, ``reference``.
    date : str
        ISO date of the export.
    model : str
        The model's name.
    """

    study: str
    design_key: str
    design: str
    date: str
    model: str = ""

    def lines(self) -> list[str]:
        """The header as plain text lines (no comment marker)."""
        return [f"chassisopt study {self.study}, model {self.model or '-'}",
                f"design {self.design}, key {self.design_key}",
                f"written {self.date}"]


@dataclass(frozen=True)
class Curve:
    """A curve block read from a file, in SI.

    Attributes
    ----------
    block : str
        Its block name (``CURVE``, ``FX_CURVE``).
    columns : tuple of str
        The column names of its ``{ }`` header.
    x, y : ndarray of shape (n_rows,)
        Abscissa (m or m/s) and force (N).
    first_line : int
        Line of the ``{ }`` header.
    """

    block: str
    columns: tuple[str, str]
    x: np.ndarray
    y: np.ndarray
    first_line: int


@dataclass(frozen=True)
class PropertyFile:
    """A TeimOrbit property file as read.

    Attributes
    ----------
    path : str
        The file, as given to :func:`read_property_file`.
    file_type : str
        ``FILE_TYPE`` of ``[MDI_HEADER]`` (``spr``, ``dpr``, ``bum``, ``bus``, ...).
    values : dict of str to float or str
        Every ``KEY = value`` as ``"BLOCK.KEY"``, numbers in the file's units.
    lines : dict of str to int
        The line of each ``"BLOCK.KEY"``.
    curves : dict of str to Curve
        By block name.
    comments : list of str
        The ``(COMMENTS)`` strings.
    units : dict of str to float
        SI factor of ``LENGTH``, ``FORCE`` and ``TIME``.
    """

    path: str
    file_type: str
    values: dict[str, float | str] = field(default_factory=dict)
    lines: dict[str, int] = field(default_factory=dict)
    curves: dict[str, Curve] = field(default_factory=dict)
    comments: list[str] = field(default_factory=list)
    units: dict[str, float] = field(default_factory=dict)


def _strip_comment(text: str) -> str:
    quoted = False
    for k, ch in enumerate(text):
        if ch == "'":
            quoted = not quoted
        elif ch == "$" and not quoted:
            return text[:k]
    return text


def read_text(path: str | Path, what: str) -> tuple[str, str]:
    """``(str(path), text)`` of a file, or a StudyFileError naming it and *what* it should be."""
    try:
        return str(path), Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise StudyFileError(str(path), "", f"cannot read the {what} ({exc.strerror or exc})") from None


def read_property_file(path: str | Path, *, file_type: str | None = None) -> PropertyFile:
    """Read a TeimOrbit property file.

    Parameters
    ----------
    path : str or Path
    file_type : str, optional
        The ``FILE_TYPE`` expected (``spr``, ``dpr``, ``bum``, ``bus``); default: any.

    Returns
    -------
    PropertyFile
        Curves converted to SI (m or m/s, N).

    Raises
    ------
    StudyFileError
        One line naming the file, the line and the key: the file cannot be read; it does
        not start with ``[MDI_HEADER]`` or lacks ``FILE_TYPE``/``FILE_VERSION``/``FILE_FORMAT``
        (a broken header); a ``[UNITS]`` entry that is unknown or given twice with two
        values (mixed units), or a column header whose unit differs from ``[UNITS]``; a
        line that is neither a block, an entry nor a curve row; a curve whose abscissa
        does not increase or whose force decreases (non-monotonic); a missing block.
    """
    where, text = read_text(path, "property file")
    values: dict[str, float | str] = {}
    lines: dict[str, int] = {}
    rows: dict[str, list[tuple[int, float, float]]] = {}
    columns: dict[str, tuple[tuple[str, str], int]] = {}
    comments: list[str] = []
    block = ""
    in_comments = False
    first_block_line = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        at = f"{where}:{number}"
        match = _SECTION.match(line)
        if match:
            name = match.group("name").strip().upper()
            if not first_block_line:
                first_block_line = number
                if name != "MDI_HEADER":
                    raise StudyFileError(at, "MDI_HEADER", f"a property file starts with [MDI_HEADER], got [{name}]")
            if name in {k.partition(".")[0] for k in lines} | set(columns):
                raise StudyFileError(at, name, "block appears twice")
            block, in_comments = name, False
            continue
        if not block:
            raise StudyFileError(at, "MDI_HEADER", f"a property file starts with [MDI_HEADER], got {raw.strip()!r}")
        if line.upper() == "(COMMENTS)":
            in_comments = True
            continue
        if in_comments and (line.startswith("'") or line.startswith("{")):
            if line.startswith("'"):
                comments.append(line.strip("'").strip())
            continue
        in_comments = False
        match = _COLUMNS.match(line)
        if match:
            names = match.group("body").split()
            if len(names) != 2:
                raise StudyFileError(at, block, f"a curve has two columns, got {{{match.group('body').strip()}}}")
            if block in columns:
                raise StudyFileError(at, block, "two column headers in one block")
            columns[block] = ((names[0], names[1]), number)
            rows[block] = []
            continue
        match = _ENTRY.match(line)
        if match:
            key = f"{block}.{match.group('key').upper()}"
            value = match.group("value").strip()
            if key in lines:
                if block == "UNITS" and value.strip("'").strip().lower() != str(values[key]).lower():
                    raise StudyFileError(at, key, f"mixed units: {value} here, '{values[key]}' on line {lines[key]}")
                raise StudyFileError(at, key, f"appears twice (first on line {lines[key]})")
            lines[key] = number
            if value.startswith("'"):
                if len(value) < 2 or not value.endswith("'"):
                    raise StudyFileError(at, key, f"unterminated quoted string {value}")
                values[key] = value[1:-1].strip()
            else:
                try:
                    values[key] = float(value)
                except ValueError:
                    raise StudyFileError(at, key, f"{value!r} is not a number") from None
                if not math.isfinite(values[key]):
                    raise StudyFileError(at, key, f"{value} must be finite")
            continue
        if block in rows:
            parts = line.split()
            try:
                numbers = [float(p) for p in parts]
            except ValueError:
                numbers = []
            if len(numbers) != 2 or not all(math.isfinite(v) for v in numbers):
                names = columns[block][0]
                raise StudyFileError(at, f"{block}.{names[0]}", f"a curve row is two finite numbers, got "
                                     f"{raw.strip()!r}")
            rows[block].append((number, numbers[0], numbers[1]))
            continue
        raise StudyFileError(at, block, f"expected 'KEY = value', a '{{ x y }}' header or a curve row, "
                             f"got {raw.strip()!r}")
    last = len(text.splitlines())
    return _assemble(where, values, lines, rows, columns, comments, file_type, last)


def _assemble(where, values, lines, rows, columns, comments, file_type, last: int) -> PropertyFile:
    """The file's content checked and in SI; *last* is its last line, where a missing block is reported."""
    for key in ("FILE_TYPE", "FILE_VERSION", "FILE_FORMAT"):
        if f"MDI_HEADER.{key}" not in values:
            line = lines.get("MDI_HEADER.FILE_TYPE") or min(lines.values(), default=1)
            raise StudyFileError(f"{where}:{line}", f"MDI_HEADER.{key}", "missing: a broken header")
    kind = str(values["MDI_HEADER.FILE_TYPE"]).lower()
    if file_type is not None and kind != file_type:
        raise StudyFileError(f"{where}:{lines['MDI_HEADER.FILE_TYPE']}", "MDI_HEADER.FILE_TYPE",
                             f"expected '{file_type}', got '{kind}'")
    if not any(k.startswith("UNITS.") for k in lines):
        raise StudyFileError(f"{where}:{last}", "UNITS", "missing block: the file ends without [UNITS], so the "
                             "curves' units are not known")
    units = {}
    for name, table in _UNIT_TABLES.items():
        key = f"UNITS.{name}"
        if key not in values:
            if name == "TIME" and kind != "dpr":
                units[name] = 1.0
                continue
            raise StudyFileError(f"{where}:{min(v for k, v in lines.items() if k.startswith('UNITS.'))}", key,
                                 "missing")
        unit = str(values[key]).lower()
        if unit not in table:
            raise StudyFileError(f"{where}:{lines[key]}", key, f"unknown unit '{values[key]}' (known: "
                                 f"{', '.join(sorted(table))})")
        units[name] = table[unit]
    x_factor = units["LENGTH"] / units["TIME"] if kind == "dpr" else units["LENGTH"]
    curves = {}
    for block, ((cx, cy), first) in columns.items():
        data = rows[block]
        if len(data) < 2:
            raise StudyFileError(f"{where}:{first}", block, f"a curve needs at least 2 rows, got {len(data)}")
        for name in (cx, cy):
            _check_column_unit(where, first, block, name, values)
        x = np.array([r[1] for r in data]) * x_factor
        y = np.array([r[2] for r in data]) * units["FORCE"]
        for k in range(1, len(data)):
            if not x[k] > x[k - 1]:
                raise StudyFileError(f"{where}:{data[k][0]}", f"{block}.{cx.split('(')[0]}",
                                     f"non-monotonic curve: {data[k][1]:g} after {data[k - 1][1]:g} "
                                     "(the abscissa must increase)")
            if y[k] < y[k - 1]:
                raise StudyFileError(f"{where}:{data[k][0]}", f"{block}.{cy.split('(')[0]}",
                                     f"non-monotonic curve: force {data[k][2]:g} after {data[k - 1][2]:g} "
                                     "(a passive element's force never decreases)")
        curves[block] = Curve(block, (cx, cy), x, y, first)
    for block in FILE_TYPES.get(kind, ()):
        if block not in curves:
            raise StudyFileError(f"{where}:{last}", block, f"missing block: the file ends without [{block}], "
                                 f"where a '{kind}' file holds its curve")
    if kind == "bus" and not any(b in curves for b in _BUSHING_BLOCKS.values()):
        raise StudyFileError(f"{where}:{last}", "FX_CURVE", "missing block: a bushing file holds at least one of "
                             "[FX_CURVE], [FY_CURVE], [FZ_CURVE]")
    return PropertyFile(where, kind, values, lines, curves, comments, units)


def _check_column_unit(where: str, line: int, block: str, name: str, values: dict) -> None:
    """A column written ``disp(m)`` or ``disp[m]`` must agree with ``[UNITS]``: else mixed units."""
    match = re.match(r"^[A-Za-z_]+[\(\[](?P<unit>[^\)\]]+)[\)\]]$", name)
    if not match:
        return
    unit = match.group("unit").lower()
    for part in re.split(r"[/*]", unit):
        for quantity, table in _UNIT_TABLES.items():
            if part in table:
                declared = str(values.get(f"UNITS.{quantity}", "")).lower()
                if declared and table.get(declared) != table[part]:
                    raise StudyFileError(f"{where}:{line}", f"{block}.{name}",
                                         f"mixed units: the column is in '{part}', [UNITS] {quantity} is "
                                         f"'{declared}'")


# ------------------------------------------------------------------------------ sampling

def _segments(*pieces: tuple[float, float, int]) -> np.ndarray:
    """Union of ``linspace(lo, hi, n)`` pieces, sorted, duplicates dropped."""
    return np.unique(np.concatenate([np.linspace(lo, hi, n) for lo, hi, n in pieces if hi > lo]))


def spring_curve(law: SpringLaw) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(deflection m, force N)`` of a spring's curve: the linear zone, then 80 rows over the bump stop."""
    lo, hi = law.curve_range
    d0, b = law.design_deflection, law.bump_stop
    start, full = d0 + b.engagement, d0 + b.engagement + b.stop_range
    d = _segments((lo, start, 11), (start, full, 81), (full, hi, 11))
    return d, law.force(d)


def bump_stop_curve(law: BumpStopLaw) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(penetration m, force N)`` past the engagement: 81 over the range, 11 beyond."""
    lo, hi = law.curve_range
    p = _segments((lo, law.stop_range, 81), (law.stop_range, hi, 11))
    return p, law.force(p)


def damper_curve(law: DamperLaw) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(velocity m/s, force N)``: 0 and 200 geometric steps each way from 10 µm/s to the top speed.

    Geometric spacing follows both the ``tanh`` switch at ``v = 0`` (width ``sign_smoothing``) and
    the knee (width ``knee_smoothing``) closely enough for the 0.5 % rule.
    """
    lo, hi = law.curve_range
    side = np.geomspace(1e-5, hi, 200)
    v = np.concatenate([-side[::-1], [0.0], side])
    v = v[(v >= lo) & (v <= hi)]
    return v, law.force(v)


def bushing_curve(direction) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(deflection m, force N)`` of one bushing direction, symmetric: linear zone, 61 rows over
    each progressive zone, 11 beyond."""
    lo, hi = direction.curve_range
    a, b = direction.linear_limit, direction.linear_limit + direction.progressive_range
    pos = _segments((0.0, a, 6), (a, b, 61), (b, hi, 11))
    x = np.unique(np.concatenate([-pos, pos]))
    return x, direction.force(x)


# ------------------------------------------------------------------------------ writers

def _rule(name: str) -> str:
    return "$" + "-" * max(3, 78 - len(name)) + name


def _preamble(file_type: str, header: FileHeader, title: str, notes: list[str]) -> list[str]:
    out = [f"$ {line}" for line in header.lines()] + [f"$ {n}" for n in notes]
    out += [_rule("MDI_HEADER"), "[MDI_HEADER]", f"FILE_TYPE = '{file_type}'", "FILE_VERSION = 4.0",
            "FILE_FORMAT = 'ASCII'", "(COMMENTS)", "{comment_string}", f"'{title}'"]
    # a quote would end the TeimOrbit string early
    out += ["'" + line.replace("'", '"') + "'" for line in header.lines()]
    out += [_rule("UNITS"), "[UNITS]", "LENGTH = 'mm'", "ANGLE = 'degrees'", "FORCE = 'newton'", "MASS = 'kg'",
            "TIME = 'second'"]
    return out


def _table(block: str, columns: str, x: np.ndarray, y: np.ndarray, x_scale: float) -> list[str]:
    out = [_rule(block), f"[{block}]", f"{{ {columns} }}"]
    out += [f"{xv * x_scale:.10g} {yv:.10g}" for xv, yv in zip(x, y)]
    return out


def _write(path: str | Path, lines: list[str]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_spring(path: str | Path, law: SpringLaw, header: FileHeader, *, name: str = "spring",
                 installed_length: float = 0.0) -> Path:
    """Write a spring ``.spr``: ``FREE_LENGTH`` and the curve of spring and bump stop together.

    Parameters
    ----------
    path : str or Path
    law : SpringLaw
    header : FileHeader
    name : str
        The component's name in the comments (``front spring``).
    installed_length : float, m
        The spring's length at the design position in the user's assembly; ``FREE_LENGTH`` is it
        plus ``preload / K``. 0 (default) writes the compression at the design position alone.

    Returns
    -------
    Path
    """
    b = law.bump_stop
    notes = [f"{name}: wheel rate {law.stiffness / 1e3:.6g} N/mm, preload {law.preload:.6g} N at the design "
             f"position ({law.design_deflection * 1e3:.6g} mm compression);",
             f"bump stop (seed eq. 2) engages {b.engagement * 1e3:.6g} mm above the design position, exponent "
             f"{b.exponent:.6g}, {b.max_force:.6g} N at {b.stop_range * 1e3:.6g} mm; the curve holds both.",
             "Wheel-equivalent: displacement is wheel travel, compression positive; force at the wheel."]
    lines = _preamble("spr", header, f"chassisopt {name}", notes)
    lines += [_rule("SPRING_DATA"), "[SPRING_DATA]",
              f"FREE_LENGTH = {(installed_length + law.design_deflection) * 1e3:.10g}"]
    d, f = spring_curve(law)
    lines += _table("CURVE", "disp force", d, f, 1e3)
    return _write(path, lines)


def write_damper(path: str | Path, law: DamperLaw, header: FileHeader, *, name: str = "damper") -> Path:
    """Write a damper ``.dpr``: the force-velocity curve of the three-parameter law (extension positive)."""
    notes = [f"{name}: c_bl {law.bump_low_speed:.6g} N*s/m, c_rl {law.rebound_low_speed:.6g} N*s/m, "
             f"r_h {law.high_speed_ratio:.6g}, knee {law.knee_speed:.6g} m/s;",
             "velocity positive in extension (rebound); wheel-equivalent (wheel speed, force at the wheel)."]
    lines = _preamble("dpr", header, f"chassisopt {name}", notes)
    v, f = damper_curve(law)
    lines += _table("CURVE", "vel force", v, f, 1e3)
    return _write(path, lines)


def write_bump_stop(path: str | Path, law: BumpStopLaw, header: FileHeader, *, name: str = "bump stop") -> Path:
    """Write a bump stop ``.bum``: force against bumper compression from the engagement on (seed eq. 2)."""
    notes = [f"{name}: engages {law.engagement * 1e3:.6g} mm of wheel travel above the design position "
             "(set it as the clearance in the assembly);",
             f"exponent {law.exponent:.6g}, {law.max_force:.6g} N at {law.stop_range * 1e3:.6g} mm, then its tangent."]
    lines = _preamble("bum", header, f"chassisopt {name}", notes)
    p, f = bump_stop_curve(law)
    lines += _table("CURVE", "disp force", p, f, 1e3)
    return _write(path, lines)


def write_bushing(path: str | Path, law: BushingLaw, header: FileHeader, *, name: str = "bushing") -> Path:
    """Write a bushing ``.bus``: Kelvin-Voigt damping and one force-deflection curve per modelled direction.

    Only the directions the model holds are written (``[FX_CURVE]`` ...); merge the others from the
    simulator's own file for the part.
    """
    notes = [f"{name}: " + "; ".join(
        f"{axis}: K {d.stiffness / 1e3:.6g} N/mm, linear to {d.linear_limit * 1e3:.6g} mm, exponent "
        f"{d.exponent:.6g}, {d.max_force:.6g} N over {d.progressive_range * 1e3:.6g} mm"
        for axis, d in law.directions.items()),
        "Only the modelled directions are written; the others come from your own file for this part."]
    lines = _preamble("bus", header, f"chassisopt {name}", notes)
    lines += [_rule("DAMPING"), "[DAMPING]"]
    lines += [f"{axis.upper()}_DAMPING = {d.damping * 1e-3:.10g}   $ N*s/mm" for axis, d in law.directions.items()]
    for axis, d in law.directions.items():
        x, f = bushing_curve(d)
        lines += _table(_BUSHING_BLOCKS[axis], f"{axis} f{axis}", x, f, 1e3)
    return _write(path, lines)
