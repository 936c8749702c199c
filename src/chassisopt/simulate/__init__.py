"""Models, evaluations and the engine that runs them (see :mod:`.base` for the contract)."""

from .base import (
    FAILED,
    INVALID,
    OK,
    STATUSES,
    TIMEOUT,
    Condition,
    Evaluation,
    Index,
    Model,
    Restricted,
    full_index_names,
)
from .engine import BatchRecord, SimulationSummary, simulate
from .executors import (
    Batch,
    BatchFailure,
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    make_executor,
)
from .checks import check_model
from .composite import Combined
from .function import FunctionModel, load_object
from .external import ExternalCondition, ExternalModel, VariableLink
from .signals import SignalIndex
from .batch import BatchModel, OutputFile
from .fmu import FmuModel

__all__ = [
    "OK", "FAILED", "TIMEOUT", "INVALID", "STATUSES",
    "Condition", "Evaluation", "Index", "Model", "Restricted", "full_index_names",
    "BatchRecord", "SimulationSummary", "simulate",
    "Batch", "BatchFailure", "DaskExecutor", "Executor", "ProcessExecutor", "SerialExecutor", "make_executor",
    "FunctionModel", "load_object", "check_model", "Combined",
    "ExternalCondition", "ExternalModel", "VariableLink", "SignalIndex", "BatchModel", "OutputFile", "FmuModel",
]
