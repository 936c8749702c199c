"""The FMU worker process: runs one FMU simulation per request, sent over its pipes.

Started by :class:`chassisopt.simulate.fmu.FmuModel` as ``python _fmu_worker.py PARENT_PID``.
It imports only the standard library, NumPy and FMPy (not chassisopt), so that
it starts fast. Requests and replies are length-prefixed pickles on stdin and on
a copy of the original stdout; what the FMU itself prints goes to stderr.
"""

from __future__ import annotations

import importlib
import os
import pickle
import signal
import struct
import sys
import time as _time

import numpy as np

# the statuses of chassisopt.simulate.base, repeated: this module must not import chassisopt
OK, FAILED, TIMEOUT = "ok", "failed", "timeout"


def _write_frame(fh, obj: object) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    fh.write(struct.pack("<Q", len(data)))
    fh.write(data)
    fh.flush()



def _die_with_parent(parent: int) -> None:
    """Linux: the kernel kills this worker when its parent dies, even by SIGKILL."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(0)


def _size_input_derivatives() -> None:
    """Make FMPy's input-derivative buffers as long as the inputs they serve.

    FMPy 0.3 allocates 9 slots for the first-order input derivatives of a
    co-simulation FMU whatever the number of real inputs, so that setting them
    fails ("Can only assign sequence of same size") unless there are exactly 9.
    The buffer is resized after FMPy built it; nothing else of FMPy is touched.
    """
    from fmpy import simulation

    if getattr(simulation.Input, "_chassisopt_sized", False):
        return
    original = simulation.Input.__init__

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        original(self, *args, **kwargs)
        for k, info in enumerate(getattr(self, "continuous", [])):
            if len(info.derivatives) != len(info.vrs):
                kind = type(info.derivatives)._type_
                self.continuous[k] = info._replace(derivatives=(kind * len(info.vrs))())

    simulation.Input.__init__ = __init__
    simulation.Input._chassisopt_sized = True


def _inputs_in_cvode() -> None:
    """Let CVode see a model-exchange FMU's inputs at every time it evaluates the derivatives.

    FMPy's CVode right-hand side sets the states and the time but not the inputs,
    which are then held from one output point to the next (and, as CVode steps
    past an output point and interpolates back, applied late). Applying the
    (piecewise-linear) inputs at the evaluation time makes them a proper part of
    the ODE.
    """
    from fmpy import sundials

    if getattr(sundials.CVodeSolver, "_chassisopt_inputs", False):
        return
    original_f = sundials.CVodeSolver.f
    original_init = sundials.CVodeSolver.__init__

    def f(self, t, y, ydot, user_data):  # type: ignore[no-untyped-def]
        self.input.apply(t, discrete=False)
        return original_f(self, t, y, ydot, user_data)

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        original_init(self, *args, **kwargs)
        if _CVODE_MAX_STEP[0] is not None:
            # FMPy fixes the largest step at a 50th of the run: a short road event fits inside it
            sundials.CVodeSetMaxStep(self.cvode_mem, _CVODE_MAX_STEP[0])

    sundials.CVodeSolver.f = f
    sundials.CVodeSolver.__init__ = __init__
    sundials.CVodeSolver._chassisopt_inputs = True


#: CVode's largest step (s) for the run in progress in this worker; None: FMPy's own
_CVODE_MAX_STEP: list[float | None] = [None]


def _load(request: dict, cache: dict) -> tuple:
    """The FMU of *request* extracted and its model description read, once per worker."""
    import fmpy

    key = (request["path"], request["digest"])
    if key not in cache:
        unzipdir = fmpy.extract(request["path"])
        cache[key] = (unzipdir, fmpy.read_model_description(unzipdir))
    return cache[key]


def _simulate(request: dict, cache: dict) -> dict:
    import fmpy

    _size_input_derivatives()
    _inputs_in_cvode()
    unzipdir, md = _load(request, cache)
    stop = request["stop_time"]
    _CVODE_MAX_STEP[0] = request["max_step"]
    started = _time.monotonic()
    try:
        result = fmpy.simulate_fmu(
            unzipdir, model_description=md, fmi_type=request["fmi_type"], start_time=request["start_time"],
            stop_time=stop, solver=request["solver"], step_size=request["step_size"],
            relative_tolerance=request["relative_tolerance"], output_interval=request["output_interval"],
            start_values=request["start_values"], input=request["inputs"], output=request["output"],
            timeout=request["timeout"], record_events=False,
            # FMPy sets input derivatives for FMI 2.0 co-simulation only
            set_input_derivatives=md.fmiVersion == "2.0" and request["fmi_type"] == "CoSimulation"
            and request["inputs"] is not None and bool(md.coSimulation and md.coSimulation.canInterpolateInputs))
    except Exception as exc:  # an FMI call that failed: the run's message
        return {"status": FAILED, "message": f"{type(exc).__name__}: {exc}".strip()}
    seconds = _time.monotonic() - started
    t = np.asarray(result["time"], dtype=float)
    reached = t.size > 0 and t[-1] >= stop - 1e-6 * max(request["output_interval"], 1e-9)
    if not reached:
        end = t[-1] if t.size else request["start_time"]
        if request["timeout"] is not None and seconds >= request["timeout"]:
            return {"status": TIMEOUT, "message": f"exceeded the time limit of {request['timeout']:g} s at "
                                                  f"t = {end:g} s of {stop:g} s"}
        return {"status": FAILED, "message": f"the FMU stopped at t = {end:g} s before the stop time {stop:g} s"}
    return {"status": OK, "message": "", "time": t,
            "outputs": {name: np.asarray(result[name], dtype=float) for name in request["output"]}}


def _worker_main(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    # the protocol owns the original stdout; anything the FMU prints goes to stderr
    proto_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    proto_in = sys.stdin.buffer
    # imported before "ready", so that no run's time limit pays for them
    for module in ("fmpy.simulation", "fmpy.sundials"):
        importlib.import_module(module)

    _write_frame(proto_out, {"status": OK, "ready": True})
    cache: dict = {}
    while True:
        head = proto_in.read(8)
        if len(head) < 8:
            return
        (size,) = struct.unpack("<Q", head)
        request = pickle.loads(proto_in.read(size))
        try:
            if request.get("load"):
                _load(request, cache)
                reply = {"status": OK}
            else:
                reply = _simulate(request, cache)
        except Exception as exc:
            reply = {"status": FAILED, "message": f"{type(exc).__name__}: {exc}"}
        _write_frame(proto_out, reply)


if __name__ == "__main__":  # pragma: no cover - the worker's entry point
    _worker_main(int(sys.argv[1]) if len(sys.argv) > 1 else os.getppid())

