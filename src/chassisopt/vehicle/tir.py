"""Reader of tyre property files (``.tir``, TeimOrbit format) for the Magic Formula.

A ``.tir`` file is a list of ``[SECTION]`` blocks of ``KEY = value`` lines;
``$`` and ``!`` start a comment (whole line or trailing), string values are
quoted (``'meter'``). :func:`read_tir` returns every numeric key of the file
(upper case, section forgotten) with the line it came from, after checking:

- the ``[UNITS]`` section, if present, is SI (meter, newton, radians, kg,
  second) - the coefficients are read as they are, never converted;
- no key appears twice;
- every value of a coefficient is a number;
- the keys a Magic Formula needs (:data:`REQUIRED_KEYS`) are present.

Every error is a :class:`~chassisopt.errors.ConfigError` of one line naming the
file, the line and the key, e.g.
``tyre.tir:57: PCY1 = 'abc' is not a number``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError

__all__ = ["TirFile", "read_tir", "REQUIRED_KEYS"]

#: Keys without which the lateral and longitudinal pure-slip forces are undefined.
REQUIRED_KEYS = ("FNOMIN", "UNLOADED_RADIUS", "PCY1", "PDY1", "PKY1", "PKY2", "PCX1", "PDX1", "PKX1")

_SI_UNITS = {
    "LENGTH": ("meter", "metre", "m"),
    "FORCE": ("newton", "n"),
    "ANGLE": ("radians", "radian", "rad"),
    "MASS": ("kg", "kilogram"),
    "TIME": ("second", "sec", "s"),
}
_SECTION = re.compile(r"^\[(?P<name>[A-Za-z0-9_ ]+)\]$")
_ENTRY = re.compile(r"^(?P<key>[A-Za-z][A-Za-z0-9_]*)\s*=\s*(?P<value>.*)$")


@dataclass(frozen=True)
class TirFile:
    """The numeric content of a tyre property file.

    Attributes
    ----------
    path : str
        The file read.
    values : dict of str to float
        Every numeric key (upper case) and its value, in the file's units (SI).
    strings : dict of str to str
        Every quoted string value (``PROPERTY_FILE_FORMAT``, ``TYRESIDE``, ...).
    lines : dict of str to int
        The line (1-based) each key was read from.
    """

    path: str
    values: dict[str, float] = field(default_factory=dict)
    strings: dict[str, str] = field(default_factory=dict)
    lines: dict[str, int] = field(default_factory=dict)

    def where(self, key: str) -> str:
        """``file:line`` of *key* (just the file if it is not in it)."""
        line = self.lines.get(key)
        return f"{self.path}:{line}" if line else self.path


def _strip_comment(text: str) -> str:
    """The line without its ``$`` or ``!`` comment (outside quotes)."""
    quoted = False
    for k, ch in enumerate(text):
        if ch == "'":
            quoted = not quoted
        elif ch in "$!" and not quoted:
            return text[:k]
    return text


def read_tir(path: str | Path, *, required: tuple[str, ...] = REQUIRED_KEYS) -> TirFile:
    """Read a ``.tir`` tyre property file.

    Parameters
    ----------
    path : str or Path
        The file.
    required : tuple of str
        Keys that must be present (default: :data:`REQUIRED_KEYS`).

    Returns
    -------
    TirFile

    Raises
    ------
    chassisopt.errors.ConfigError
        The file cannot be read, a line is not ``KEY = value``, a key repeats, a
        coefficient is not a finite number, the units are not SI, or a required
        key is missing; the message names the file, the line and the key.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the tyre property file ({exc.strerror or exc})") from None
    out = TirFile(str(path))
    section = ""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        match = _SECTION.match(line)
        if match:
            section = match.group("name").strip().upper()
            continue
        match = _ENTRY.match(line)
        if not match:
            raise ConfigError(f"{path}:{number}: expected '[SECTION]' or 'KEY = value', got {raw.strip()!r}")
        key = match.group("key").upper()
        value = match.group("value").strip()
        if key in out.lines:
            raise ConfigError(f"{path}:{number}: {key} appears twice (first on line {out.lines[key]})")
        out.lines[key] = number
        if value.startswith("'"):
            if not (len(value) >= 2 and value.endswith("'")):
                raise ConfigError(f"{path}:{number}: {key} = {value}: unterminated quoted string")
            string = value[1:-1].strip()
            out.strings[key] = string
            if section == "UNITS" and key in _SI_UNITS and string.lower() not in _SI_UNITS[key]:
                raise ConfigError(f"{path}:{number}: {key} = '{string}': only SI tyre files are read "
                                  f"(expected '{_SI_UNITS[key][0]}'); convert the file")
            continue
        try:
            number_value = float(value)
        except ValueError:
            raise ConfigError(f"{path}:{number}: {key} = {value!r} is not a number") from None
        if not math.isfinite(number_value):
            raise ConfigError(f"{path}:{number}: {key} = {value} must be finite")
        out.values[key] = number_value
    for key in required:
        if key not in out.values:
            hint = " (it is a string here)" if key in out.strings else ""
            raise ConfigError(f"{path}: required key {key} is missing{hint}")
    return out
