"""ISO 2631-1 frequency weightings and comfort quantities, for the vehicle models.

The implementation lives in :mod:`chassisopt.iso2631`, a module below both
:mod:`chassisopt.simulate` and :mod:`chassisopt.vehicle`; every public name
(``weighting_response``, ``weighting_sos``, ``weighted_signal``, ``weighted_rms``,
``vibration_dose_value``, ``discomfort``, ``WEIGHTINGS``, ...) is re-exported here
(docs/physics.md §1.4).
"""

from __future__ import annotations

from .. import iso2631
from ..iso2631 import *  # noqa: F403  (the re-export is the point of this module)

__all__ = list(iso2631.__all__)
