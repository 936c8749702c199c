"""ISO 2631-1 frequency weightings and comfort quantities, for the vehicle models.

The implementation lives in :mod:`chassisopt.iso2631`, a module below both
:mod:`chassisopt.simulate` and :mod:`chassisopt.vehicle`; every public name is
re-exported here (docs/physics.md §1.4).
"""

from __future__ import annotations

from ..iso2631 import (
    MIN_SAMPLING_RATE,
    WEIGHTINGS,
    WeightingParameters,
    discomfort,
    vibration_dose_value,
    weighted_rms,
    weighted_signal,
    weighting_response,
    weighting_sos,
)

__all__ = [
    "MIN_SAMPLING_RATE",
    "WeightingParameters",
    "WEIGHTINGS",
    "weighting_response",
    "weighting_sos",
    "weighted_signal",
    "weighted_rms",
    "vibration_dose_value",
    "discomfort",
]
