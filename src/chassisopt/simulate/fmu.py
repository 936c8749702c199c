"""FMU models: a Functional Mock-up Unit (FMI 2.0 or 3.0, model exchange or co-simulation) through FMPy.

Design variables reach the FMU as start values of its parameters, by name
(each with a unit factor, :class:`~chassisopt.simulate.external.VariableLink`);
a running condition sets more parameters, feeds input signals from a table and
fixes the stop time; the indexes come from the recorded output signals
(:mod:`chassisopt.simulate.signals`). Every name is checked against the FMU's
``modelDescription.xml`` when the model is built, i.e. at ``chassisopt validate``.

Each run happens in a worker process (:mod:`chassisopt.simulate._fmu_worker`), one
per model and calling process, reused from run to run: an FMU that crashes
takes only its worker with it, and one that hangs inside a native call is
killed. A run that does not reach its stop time is never a short series taken as
valid: past the time limit it is a ``timeout`` row, and an FMU that stops early
on its own is a ``failed`` row.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import select
import struct
import subprocess
import sys
import tempfile
import time as _time
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import ConfigError, suggest
from ..space import DesignSpace
from .base import FAILED, OK, TIMEOUT
from ._fmu_worker import _write_frame
from .external import ExternalCondition, ExternalModel, RunResult, VariableLink

__all__ = ["FmuModel", "read_input_table", "fmu_variables"]

Interface = Literal["auto", "model_exchange", "co_simulation"]
_FMI_TYPE = {"model_exchange": "ModelExchange", "co_simulation": "CoSimulation"}
#: seconds a worker gets beyond the run's time limit to return a partial result itself
_GRACE = 2.0
#: seconds a worker may take to start (import FMPy) and to extract an FMU, outside any run's limit
_STARTUP = 300.0


def _fmpy():
    try:
        import fmpy
    except ImportError:  # pragma: no cover - fmpy is a dependency
        raise ConfigError("FMU models need FMPy: pip install 'fmpy>=0.3.20'") from None
    return fmpy


def _model_description(path: Path) -> Any:
    fmpy = _fmpy()
    if not path.is_file():
        raise ConfigError(f"FMU {str(path)!r} not found")
    try:
        return fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:  # a broken zip or XML: one line, the user's file is at fault
        raise ConfigError(f"FMU {str(path)!r} cannot be read: {type(exc).__name__}: {exc}") from None


def fmu_variables(path: str | Path) -> dict[str, object]:
    """The variables of an FMU by name (FMPy's ``ScalarVariable`` objects).

    Raises
    ------
    ConfigError
        The file is missing or is not an FMU FMPy can read.
    """
    return {v.name: v for v in _model_description(Path(path)).modelVariables}


def read_input_table(path: str | Path) -> np.ndarray:
    """Input signals for an FMU from a CSV file: a header line, ``time`` first, one column per input.

    Returns
    -------
    ndarray, structured
        Fields ``time`` (s, increasing) and one per input, as FMPy takes them.

    Raises
    ------
    ConfigError
        Missing file, no ``time`` column first, non-numeric or non-finite values,
        time not increasing.
    """
    path = Path(path)
    where = f"inputs {str(path)!r}"
    if not path.is_file():
        raise ConfigError(f"{where}: file not found")
    with path.open(encoding="utf-8") as fh:
        header = fh.readline()
    names = [h.strip() for h in header.strip().split(",")]
    if not names or names[0] != "time":
        raise ConfigError(f"{where}: the first column must be 'time', got {names[0] if names else 'nothing'!r}")
    if len(names) < 2 or len(set(names)) != len(names):
        raise ConfigError(f"{where}: needs 'time' and at least one input column, each named once; got {names}")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise ConfigError(f"{where}: not a numeric table ({exc})") from None
    if data.shape[1] != len(names) or data.shape[0] < 2:
        raise ConfigError(f"{where}: expected at least 2 rows of {len(names)} columns, got {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ConfigError(f"{where}: holds a value that is not a finite number")
    if not np.all(np.diff(data[:, 0]) >= 0):
        raise ConfigError(f"{where}: time must not decrease")
    table = np.zeros(data.shape[0], dtype=[(n, np.float64) for n in names])
    for j, n in enumerate(names):
        table[n] = data[:, j]
    return table


class FmuModel(ExternalModel):
    """An FMU as a model.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    space : DesignSpace
        The design variables, in the study's units.
    conditions : sequence of ExternalCondition
        Each with a ``stop_time`` (s); optional ``parameters`` (FMU start values)
        and ``inputs`` (a structured array, :func:`read_input_table`).
    links : mapping of str to VariableLink, optional
        The FMU parameter each design variable sets and its unit factor; default
        the parameter of the same name, factor 1.
    parameters : mapping of str to float, optional
        Fixed FMU start values for every condition.
    interface : {"auto", "model_exchange", "co_simulation"}
        ``auto``: co-simulation if the FMU offers it, else model exchange.
    solver : {"CVode", "Euler"}
        Integrator of a model-exchange FMU.
    output_interval : float, s
        Sampling of the recorded signals (e.g. 5e-4 for 2 kHz).
    step_size : float, s, optional
        Step of the Euler solver.
    relative_tolerance : float, optional
        CVode's (and a co-simulation FMU's) tolerance.
    max_step : float, s, optional
        CVode's largest step; default the output interval when the condition has
        input tables (a short road event cannot be stepped over), else FMPy's
        (a 50th of the run).
    timeout : float, s, optional
        Wall-clock limit of one run: past it FMPy stops the run and its row is a
        timeout; a worker stuck inside an FMU call is killed ``_GRACE`` (2 s) plus
        10 % of the limit later.
    start_time : float, s
    name : str, optional

    Raises
    ------
    ConfigError
        A name that is not a variable of the FMU (with a suggestion), a design
        variable that is not a settable real parameter, an input column that is
        not an input, a condition without a stop time.
    """

    #: FMU runs are cheap to hand over; a few per batch amortise the executor's round trip
    preferred_batch_size = 4

    def __init__(self, path: str | Path, space: DesignSpace, conditions: Sequence[ExternalCondition], *,
                 links: Mapping[str, VariableLink] | None = None, parameters: Mapping[str, float] | None = None,
                 interface: Interface = "auto", solver: str = "CVode", output_interval: float,
                 step_size: float | None = None, relative_tolerance: float | None = None,
                 max_step: float | None = None, timeout: float | None = None, start_time: float = 0.0,
                 name: str | None = None) -> None:
        self.path = Path(path).resolve()
        super().__init__(space, conditions, links=links, name=name or f"fmu:{self.path.name}")
        self.fixed = {str(k): v for k, v in (parameters or {}).items()}
        if interface not in ("auto", "model_exchange", "co_simulation"):
            raise ConfigError(f"{self.name}: interface must be auto, model_exchange or co_simulation, "
                              f"got {interface!r}")
        if solver not in ("CVode", "Euler"):
            raise ConfigError(f"{self.name}: solver must be 'CVode' or 'Euler', got {solver!r}")
        for label, value in (("output_interval", output_interval), ("step_size", step_size),
                             ("relative_tolerance", relative_tolerance), ("max_step", max_step),
                             ("timeout", timeout)):
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"{self.name}: {label} must be a positive number, got {value!r}")
        self.solver = solver
        self.output_interval = float(output_interval)
        self.step_size = step_size
        self.relative_tolerance = relative_tolerance
        self.max_step = max_step
        self.timeout = timeout
        self.start_time = float(start_time)
        self.digest = hashlib.sha256(self.path.read_bytes()).hexdigest()[:16] if self.path.is_file() else ""
        self.fmi_type = self._check(interface)
        self._worker: _WorkerHandle | None = None

    # -- validation ------------------------------------------------------------------
    def _check(self, interface: Interface) -> str:
        md = _model_description(self.path)
        variables = {v.name: v for v in md.modelVariables}
        if interface == "auto":
            fmi_type = "CoSimulation" if md.coSimulation is not None else "ModelExchange"
        else:
            fmi_type = _FMI_TYPE[interface]
            offered = md.coSimulation if fmi_type == "CoSimulation" else md.modelExchange
            if offered is None:
                raise ConfigError(f"{self.name}: the FMU does not offer {interface.replace('_', ' ')}")
        if fmi_type == "ModelExchange" and md.modelExchange is None:
            raise ConfigError(f"{self.name}: the FMU offers neither co-simulation nor model exchange")
        names = list(variables)

        def known(name: str, what: str) -> object:
            if name not in variables:
                raise ConfigError(f"{self.name}: {what} {name!r} is not a variable of the FMU"
                                  f"{suggest(name, names)}")
            return variables[name]

        def settable(name: str, what: str) -> None:
            var = known(name, what)
            if var.causality not in ("parameter", "input") or var.variability == "constant":  # type: ignore[attr-defined]
                raise ConfigError(f"{self.name}: {what} {name!r} is a {var.causality} "  # type: ignore[attr-defined]
                                  f"({var.variability}) variable of the FMU; only parameters and inputs "  # type: ignore[attr-defined]
                                  "can be set")

        for var, link in self.links.items():
            settable(link.target, f"design variable {var} ->")
            if variables[link.target].type not in ("Real", "Float64", "Float32"):  # type: ignore[attr-defined]
                raise ConfigError(f"{self.name}: design variable {var} -> {link.target!r} is of type "
                                  f"{variables[link.target].type}; a design variable needs a real one")  # type: ignore[attr-defined]
        for name in self.fixed:
            settable(name, "parameter")
            if name in {link.target for link in self.links.values()}:
                raise ConfigError(f"{self.name}: parameter {name!r} is also set by a design variable")
        for cond in self.external_conditions.values():
            where = f"condition {cond.name}:"
            if cond.stop_time is None or not cond.stop_time > self.start_time:
                raise ConfigError(f"{self.name}: {where} stop_time must be after the start time "
                                  f"({self.start_time:g} s), got {cond.stop_time!r}")
            for name in cond.parameters:
                settable(name, f"{where} parameter")
            if cond.inputs is not None:
                for name in cond.inputs.dtype.names[1:]:  # type: ignore[index]
                    var = known(name, f"{where} input column")
                    if var.causality != "input":  # type: ignore[attr-defined]
                        raise ConfigError(f"{self.name}: {where} input column {name!r} is not an input of the FMU "
                                          f"(its causality is {var.causality})")  # type: ignore[attr-defined]
                t = cond.inputs["time"]
                if t[0] > self.start_time or t[-1] < cond.stop_time:
                    raise ConfigError(f"{self.name}: {where} the inputs cover [{t[0]:g}, {t[-1]:g}] s, not the "
                                      f"simulated [{self.start_time:g}, {cond.stop_time:g}] s")
            for ix in cond.indexes:
                for sig in ix.signals:
                    known(sig, f"{where} index {ix.index.name} signal")
        return fmi_type

    def parameters(self) -> dict:
        return {**super().parameters(), "fmu_sha256": self.digest, "fixed": self.fixed, "fmi_type": self.fmi_type,
                "solver": self.solver, "output_interval": self.output_interval, "step_size": self.step_size,
                "relative_tolerance": self.relative_tolerance, "max_step": self.max_step,
                "start_time": self.start_time}

    def cost(self, condition: str) -> float:
        cond = self.external_conditions[self.condition(condition).name]
        return float(cond.stop_time or 1.0) - self.start_time

    # -- pickling: a worker process belongs to the process that started it ------------
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_worker"] = None
        return state

    def close(self) -> None:
        """Stop this process's FMU worker (a later run starts a new one)."""
        self._close_worker()

    def _close_worker(self) -> None:
        if self._worker is not None:
            self._worker.close()
            self._worker = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: nothing left to tidy
            pass

    # -- one run ---------------------------------------------------------------------
    def _run(self, values: dict[str, float], condition: ExternalCondition) -> RunResult:
        outputs = sorted({s for ix in condition.indexes for s in ix.signals})
        request = {
            "path": str(self.path), "digest": self.digest, "fmi_type": self.fmi_type,
            "start_values": {**self.fixed, **dict(condition.parameters), **values},
            "inputs": condition.inputs, "start_time": self.start_time, "stop_time": float(condition.stop_time or 0),
            "output": outputs, "solver": self.solver, "output_interval": self.output_interval,
            "step_size": self.step_size, "relative_tolerance": self.relative_tolerance, "timeout": self.timeout,
            # with input tables CVode must not step over more than an output interval (an input feature
            # shorter than its step would go unseen)
            "max_step": self.max_step if self.max_step is not None else (
                self.output_interval if condition.inputs is not None else None),
        }
        deadline = None if self.timeout is None else self.timeout + _GRACE + 0.1 * self.timeout
        try:
            if self._worker is None or not self._worker.alive():
                self._worker = _WorkerHandle()
            if self.digest not in self._worker.loaded:
                # start-up and extraction are not the run's: they get their own, generous limit
                got = self._worker.request({"load": True, "path": str(self.path), "digest": self.digest},
                                           _STARTUP)
                if got["status"] != OK:
                    return RunResult(FAILED, f"the FMU cannot be loaded: {got['message']}")
                self._worker.loaded.add(self.digest)
            reply = self._worker.request(request, deadline)
        except _Hung as exc:
            self._close_worker()
            if exc.args:
                return RunResult(FAILED, str(exc.args[0]))
            return RunResult(TIMEOUT, f"exceeded the time limit of {self.timeout:g} s inside the FMU "
                                      "(worker process killed)")
        except _Died as exc:
            self._close_worker()
            return RunResult(FAILED, f"the FMU worker process died ({exc})")
        if reply["status"] != OK:
            return RunResult(reply["status"], reply["message"])
        return RunResult(OK, "", reply["outputs"], reply["time"])


# -- the worker process ----------------------------------------------------------------------
class _Hung(Exception):
    pass


class _Died(Exception):
    pass


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes:
    chunks = []
    while n:
        if deadline is not None:
            left = deadline - _time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise _Hung()
        chunk = os.read(fd, min(n, 1 << 20))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


class _WorkerHandle:
    """A ``_fmu_worker.py`` child speaking length-prefixed pickles over its pipes."""

    def __init__(self) -> None:
        self._log = tempfile.TemporaryFile()
        env = dict(os.environ)
        # the child finds FMPy (and NumPy) wherever this process did
        env["PYTHONPATH"] = os.pathsep.join([p for p in sys.path if p] + [env.get("PYTHONPATH", "")])
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).with_name("_fmu_worker.py")),
                                      str(os.getpid())],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log, env=env)
        #: digests of the FMUs this worker has extracted
        self.loaded: set[str] = set()
        try:
            self._receive(_time.monotonic() + _STARTUP)
        except _Hung:
            self.close()
            raise _Hung(f"the FMU worker process did not start within {_STARTUP:g} s") from None

    def alive(self) -> bool:
        return self.proc.poll() is None

    def _stderr_tail(self) -> str:
        try:
            self._log.seek(0)
            lines = self._log.read().decode(errors="replace").strip().splitlines()
        except (OSError, ValueError):
            return ""
        return lines[-1][:300] if lines else ""

    def request(self, payload: dict, timeout: float | None) -> dict:
        """Send *payload* and return the reply; :class:`_Hung` past *timeout* s, :class:`_Died` if it died."""
        try:
            _write_frame(self.proc.stdin, payload)
        except (BrokenPipeError, OSError):
            self._died()
        return self._receive(None if timeout is None else _time.monotonic() + timeout)

    def _receive(self, deadline: float | None) -> dict:
        try:
            fd = self.proc.stdout.fileno()  # type: ignore[union-attr]
            (size,) = struct.unpack("<Q", _read_exact(fd, 8, deadline))
            return pickle.loads(_read_exact(fd, size, deadline))
        except (EOFError, OSError):
            self._died()

    def _died(self) -> typing.NoReturn:
        try:
            code = self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait(5)
        tail = self._stderr_tail()
        reason = f"signal {-code}" if code < 0 else f"exit code {code}"
        raise _Died(reason + (f": {tail}" if tail else ""))

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(5)
        for fh in (self.proc.stdin, self.proc.stdout, self._log):
            try:
                fh.close()  # type: ignore[union-attr]
            except OSError:
                pass
