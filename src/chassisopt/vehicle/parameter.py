"""One way to declare a physical parameter: a dataclass field with its unit, source tag and meaning.

Every parameter set of the built-in models (the quarter car, the reference car, the full-car
ride model, the powertrain) declares its fields with :func:`parameter`, so tables, templates
and reports read the unit and the source (docs/physics.md tags [S], [C], [E], [M], calibration)
from the field's metadata in one format.
"""

from __future__ import annotations

from dataclasses import field

__all__ = ["parameter"]


def parameter(default: object, unit: str, source: str, doc: str = "") -> object:
    """A dataclass field carrying its unit, source tag and one line of meaning.

    A list or dict default is copied for every instance (a ``default_factory``).
    """
    metadata = {"unit": unit, "source": source, "doc": doc}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=metadata)
    return field(default=default, metadata=metadata)
