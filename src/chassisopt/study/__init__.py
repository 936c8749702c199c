"""A study: a study file, its model, the method's stages chained and persisted, resumed where it stopped.

- :mod:`chassisopt.study.build`: the study file becomes a model (built-in, Python, FMU, batch solver).
- :mod:`chassisopt.study.stages`: the explicit table of the stages, what each depends on, and their bodies
  as calls of the method's plain functions.
- :mod:`chassisopt.study.study`: :class:`Study`, which chains the stages, keeps their digests and
  persists their records.
"""

from .build import build_model
from .stages import STAGES
from .study import RunReport, StageResult, Study, StudyStatus

__all__ = ["Study", "build_model", "StudyStatus", "StageResult", "RunReport", "STAGES"]
