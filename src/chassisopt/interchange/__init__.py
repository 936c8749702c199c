"""Interchange with the engineer's own simulators: the design out as property files, the reference car in.

- :mod:`~chassisopt.interchange.components`: one design's springs, dampers, bump stops and
  bushings as law objects (:func:`design_components`).
- :mod:`~chassisopt.interchange.teimorbit`: ADAMS/Car TeimOrbit ``.spr``, ``.dpr``, ``.bum``,
  ``.bus`` writers and reader.
- :mod:`~chassisopt.interchange.carsim`: a CarSim-style parsfile of force tables.
- :mod:`~chassisopt.interchange.fmu_start`: FMU start values (TOML and JSON).
- :mod:`~chassisopt.interchange.fit`: the laws fitted to a curve (least squares).
- :mod:`~chassisopt.interchange.reference`: the reference design and fixed data read from files.
- :mod:`~chassisopt.interchange.export`: a finished study's design written in one of the formats.

Errors in a file are one :class:`~chassisopt.errors.StudyFileError` line naming the file, the line and the key.
"""

from .carsim import read_parsfile_tables, write_parsfile
from .components import (BUSHING_PARTS, BumpStopLaw, BushingDirection, BushingLaw, Components, DamperLaw, SpringLaw,
                         design_components)
from .export import FORMATS, export_design, study_design, write_components
from .fit import FitResult, fit_damper, fit_progressive
from .fmu_start import fmu_start_values, write_fmu_start_values
from .reference import ReferenceFromFiles, read_reference, write_reference_study
from .teimorbit import (FileHeader, PropertyFile, read_property_file, write_bump_stop, write_bushing, write_damper,
                        write_spring)

__all__ = [
    "BUSHING_PARTS", "BumpStopLaw", "BushingDirection", "BushingLaw", "Components", "DamperLaw", "SpringLaw",
    "design_components",
    "FileHeader", "PropertyFile", "read_property_file", "write_spring", "write_damper", "write_bump_stop",
    "write_bushing",
    "read_parsfile_tables", "write_parsfile",
    "fmu_start_values", "write_fmu_start_values",
    "FitResult", "fit_damper", "fit_progressive",
    "ReferenceFromFiles", "read_reference", "write_reference_study",
    "FORMATS", "export_design", "study_design", "write_components",
]
