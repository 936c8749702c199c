"""chassisopt: multi-objective design of road-vehicle suspensions by global approximation.

The stages are plain functions (``design_of_experiments``, ``simulate``); a
:class:`Study` chains them from a study file and keeps every result in the
study database.
"""

from ._version import __version__
from .doe import Design, design_of_experiments, sample
from .errors import (
    ChassisoptError,
    ConfigError,
    NotFittedError,
    SimulationError,
    StoreError,
    StudyFileError,
)
from .simulate import (
    Condition,
    DaskExecutor,
    Evaluation,
    FunctionModel,
    Index,
    Model,
    ProcessExecutor,
    SerialExecutor,
    simulate,
)
from .decide import choose_design, improvement_table
from .objectives import Constraint, Objective
from .reduce import reduce_indexes
from .robust import robustness
from .search import search
from .simulate import check_model
from .space import DesignSpace, Variable
from .store import Store
from .study import Study
from .verify import compare_verified, select_for_verification


__all__ = [
    "ChassisoptError",
    "Condition",
    "ConfigError",
    "DaskExecutor",
    "Design",
    "DesignSpace",
    "Evaluation",
    "FunctionModel",
    "Index",
    "Model",
    "NotFittedError",
    "ProcessExecutor",
    "SerialExecutor",
    "SimulationError",
    "Store",
    "StoreError",
    "Study",
    "StudyFileError",
    "Variable",
    "design_of_experiments",
    "sample",
    "simulate",
    "check_model",
    "Constraint",
    "Objective",
    "reduce_indexes",
    "robustness",
    "search",
    "select_for_verification",
    "compare_verified",
    "improvement_table",
    "choose_design",
    "__version__",
]
