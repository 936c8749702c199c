"""Batch-solver models: a simulator run as a command on input files, one run per design.

The way multibody and vehicle-dynamics codes (ADAMS/Car, CarSim and the like)
are driven in batch: for every design and running condition,

1. a fresh work folder is made inside the study folder
   (``<study>/<work_folder>/<condition>/<design digest>-<random>``);
2. the input files are written from templates in which ``{{ name }}`` (or
   ``{{ name:.6f }}``, ``{{ name:d }}``) is replaced by a declared design
   variable or condition parameter, numbers formatted here
   (:func:`~chassisopt.simulate.external.format_number`); any other
   placeholder is an error when the model is built;
3. the command runs as an argument list (never through a shell) in that
   folder, in a session of its own, its output to ``solver.out`` and
   ``solver.err``, a marker of the run in its environment;
4. failure is read from the exit code, from declared log patterns (regular
   expressions searched in ``solver.out``, ``solver.err`` and declared log
   files) and from missing or empty output files;
5. the outputs are read back by declared parsers (:class:`OutputFile`: a
   CSV/whitespace table whose columns are signals, a ``key = value`` file, or a
   user's Python function) and the indexes computed from them
   (:mod:`chassisopt.simulate.signals`).

When the run ends (exit, the per-evaluation time limit, an interrupt or the
executor's alarm) its whole process tree is killed: the solver and every
process it started, whatever process group or session they went to, found by
parent links, by the run's marker in their environment and by watching the tree
while the solver runs (:mod:`chassisopt.simulate._proctree`); the process that
runs solvers is their child subreaper, so a double-forked orphan stays below it.
Only a process that both leaves its parentage and clears its environment within
one watch interval (at most 0.5 s) escapes.

The process executor's time limit (``[run] timeout``) kills a worker process
with every process below it, the solver's tree included, but then the whole
batch is lost: keep the model's own ``timeout`` the one that fires (a study
file whose ``[run] timeout`` is not above it is refused).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import shutil
import subprocess
import tempfile
import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import ConfigError, suggest
from ..space import DesignSpace
from ._proctree import MARKER, ProcessTree, become_subreaper, new_marker
from .base import FAILED, OK, TIMEOUT
from .external import SAFE_VALUE, ExternalCondition, ExternalModel, RunResult, VariableLink, format_number

__all__ = ["BatchModel", "OutputFile", "Template", "PLACEHOLDER", "parse_table", "parse_key_value"]

#: ``{{ name }}`` or ``{{ name:spec }}`` with spec one of d, e, f, g with an optional precision
PLACEHOLDER = re.compile(r"\{\{\s*([^{}:\s]*)\s*(?::\s*([^{}\s]*)\s*)?\}\}")
_SPEC = re.compile(r"^(?:\.\d{1,2})?[efg]$|^d$")
_STDOUT, _STDERR = "solver.out", "solver.err"


def _plain_name(text: str, where: str) -> str:
    """A file name inside the work folder: no separator, no '..', nothing hidden."""
    if not isinstance(text, str) or not SAFE_VALUE.match(text) or ".." in text:
        raise ConfigError(f"{where}: {text!r} must be a plain file name (letters, digits, '_', '.', '+', '-'; "
                          "no path separator, no '..', not starting with '.' or '-')")
    return text


# -- templates ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Template:
    """A text with ``{{ name }}`` placeholders.

    Parameters
    ----------
    text : str
    where : str
        Shown in messages (the template's file).
    """

    text: str
    where: str = "template"

    def __post_init__(self) -> None:
        # every "{{" opens a placeholder: one the pattern does not read ("{{ two words }}", "{{ x") would
        # otherwise reach the solver verbatim
        valid = {m.start() for m in PLACEHOLDER.finditer(self.text)}
        for m in re.finditer(r"\{\{", self.text):
            if m.start() not in valid:
                line = self.text.count("\n", 0, m.start()) + 1
                bad = self.text[m.start():].split("\n", 1)[0][:40]
                raise ConfigError(f"{self.where}: line {line}: {bad!r} is not a placeholder; write {{{{ name }}}} "
                                  "or {{ name:.6f }} with a design variable or condition parameter")
        for m in PLACEHOLDER.finditer(self.text):
            name, spec = m.group(1), m.group(2)
            if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
                raise ConfigError(f"{self.where}: placeholder {m.group(0)!r} must name an identifier")
            if spec is not None and not _SPEC.match(spec):
                raise ConfigError(f"{self.where}: placeholder {m.group(0)!r} has format {spec!r}; use d, e, f or g "
                                  "with an optional precision such as .6f")

    @property
    def names(self) -> set[str]:
        """The placeholder names used."""
        return {m.group(1) for m in PLACEHOLDER.finditer(self.text)}

    def check(self, defined: Sequence[str]) -> None:
        """Raise ConfigError naming the first placeholder that is not in *defined*."""
        for m in PLACEHOLDER.finditer(self.text):
            if m.group(1) not in defined:
                raise ConfigError(f"{self.where}: placeholder {m.group(0)!r} is not a design variable or a "
                                  f"parameter of every condition{suggest(m.group(1), defined)}; defined: "
                                  f"{', '.join(sorted(defined))}")

    def render(self, values: Mapping[str, float | int | str | bool]) -> str:
        """The text with every placeholder replaced by its value."""
        def one(m: re.Match) -> str:
            value = values[m.group(1)]
            if isinstance(value, str):
                return value
            return format_number(float(value), m.group(2) or "")
        return PLACEHOLDER.sub(one, self.text)


# -- parsers --------------------------------------------------------------------------------
def parse_table(path: Path, *, delimiter: str | None = None, time: str = "time") -> tuple[dict, np.ndarray | None]:
    """A result table: a header line of column names, then rows of numbers.

    Parameters
    ----------
    path : Path
    delimiter : str, optional
        Column separator; default: ``,`` if the header has one, else whitespace.
        Lines starting with ``#`` are comments.
    time : str
        The column holding the sample times (s); signals are the other columns.

    Returns
    -------
    signals : dict of str to ndarray of shape (n_samples,)
    time : ndarray of shape (n_samples,) or None
        None if there is no ``time`` column.

    Raises
    ------
    ValueError
        No header, a non-numeric cell, ragged rows.
    """
    lines = [ln for ln in path.read_text(encoding="utf-8", errors="replace").splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path.name}: no header line")
    sep = delimiter if delimiter is not None else ("," if "," in lines[0] else None)
    names = [h.strip() for h in lines[0].split(sep)]
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        cells = line.split(sep)
        if len(cells) != len(names):
            raise ValueError(f"{path.name}: row {k} has {len(cells)} cells for {len(names)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ValueError(f"{path.name}: row {k} holds a cell that is not a number: {line.strip()[:80]!r}") \
                from None
    if not rows:
        raise ValueError(f"{path.name}: header but no rows")
    data = np.asarray(rows, dtype=float)
    signals = {n: data[:, j] for j, n in enumerate(names) if n != time}
    return signals, (data[:, names.index(time)] if time in names else None)


def parse_key_value(path: Path) -> dict[str, float]:
    """``name = value`` lines (``#`` comments, blank lines ignored) as scalars.

    Raises
    ------
    ValueError
        A line without ``=`` or a value that is not a number.
    """
    out: dict[str, float] = {}
    for k, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        name, sep, value = text.partition("=")
        if not sep:
            raise ValueError(f"{path.name}: line {k} is not 'name = value': {line.strip()[:80]!r}")
        try:
            out[name.strip()] = float(value.strip())
        except ValueError:
            raise ValueError(f"{path.name}: line {k}: {value.strip()[:40]!r} is not a number") from None
    return out


@dataclass(frozen=True)
class OutputFile:
    """A result file of the solver and how to read it.

    Parameters
    ----------
    file : str
        Its name in the work folder.
    format : {"table", "key_value", "python"}
    delimiter : str, optional
        ``table``: the column separator (default: comma if the header has one, else whitespace).
    function : str, optional
        ``python``: ``"module:function"``; ``function(path) -> dict`` of name to a
        number or an array, with the key ``"time"`` for the sample times. The
        module is found in the study folder and imported once per process.
    """

    file: str
    format: Literal["table", "key_value", "python"] = "table"
    delimiter: str | None = None
    function: str | None = None

    def __post_init__(self) -> None:
        _plain_name(self.file, "output file")
        if self.format not in ("table", "key_value", "python"):
            raise ConfigError(f"output {self.file}: format must be table, key_value or python, got {self.format!r}")
        if self.format == "python" and not self.function:
            raise ConfigError(f"output {self.file}: format 'python' needs function = 'module:function'")

    def read(self, folder: Path, *, time: str, search_path: str | None) -> tuple[dict, np.ndarray | None]:
        """Signals (and scalars) and the sample times of this file in *folder*."""
        path = folder / self.file
        if self.format == "table":
            return parse_table(path, delimiter=self.delimiter, time=time)
        if self.format == "key_value":
            return dict(parse_key_value(path)), None
        from .function import load_object

        fn: Callable = load_object(self.function or "", search_path=search_path)  # type: ignore[assignment]
        got = fn(path)
        if not isinstance(got, Mapping):
            raise ValueError(f"{self.function}: returned {type(got).__name__}, expected a dict of name to values")
        out = {str(k): (np.asarray(v, dtype=float) if np.ndim(v) else float(v)) for k, v in got.items()}
        t = out.pop(time, None)
        return out, (None if t is None else np.asarray(t, dtype=float))


def _tail(path: Path, n: int = 3) -> str:
    try:
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return " | ".join(lines[-n:])[:300]


class BatchModel(ExternalModel):
    """A command-line solver as a model.

    Parameters
    ----------
    command : sequence of str
        The argument list; the first is the executable (found on ``PATH`` or
        relative to the study folder). Arguments may hold placeholders.
    space : DesignSpace
    conditions : sequence of ExternalCondition
        Their ``parameters`` are the condition's placeholder values.
    outputs : sequence of OutputFile
    folder : Path
        The study folder: templates and files are read from it, work folders made in it.
    templates : mapping of str to str, optional
        Work-folder file name -> template file (relative to ``folder``).
    files : sequence of str, optional
        Files (relative to ``folder``) copied unchanged into every work folder.
    links : mapping of str to VariableLink, optional
        Placeholder name and unit factor per design variable.
    time : str
        The column or key holding the sample times (s).
    error_patterns : sequence of str
        Regular expressions; a match in the solver's output or a log is a failed run.
    logs : sequence of str
        Work-folder files searched for ``error_patterns`` besides the solver's output.
    return_codes : sequence of int
        Exit codes of a successful run.
    timeout : float, s, optional
        Per-evaluation wall-clock limit.
    work_folder : str
        Folder of the work folders, relative to ``folder`` and inside it.
    keep : {"failed", "all", "none"}
        Which work folders stay after the run.
    name : str, optional

    Raises
    ------
    ConfigError
        Executable not found; a template file missing; a placeholder that is not
        defined for every condition; a string parameter value with shell or path
        characters; a work folder outside the study folder.
    """

    def __init__(self, command: Sequence[str], space: DesignSpace, conditions: Sequence[ExternalCondition],
                 outputs: Sequence[OutputFile], *, folder: str | Path, templates: Mapping[str, str] | None = None,
                 files: Sequence[str] = (), links: Mapping[str, VariableLink] | None = None, time: str = "time",
                 error_patterns: Sequence[str] = (), logs: Sequence[str] = (), return_codes: Sequence[int] = (0,),
                 timeout: float | None = None, work_folder: str = "runs",
                 keep: Literal["failed", "all", "none"] = "failed", name: str | None = None) -> None:
        self.folder = Path(folder).resolve()
        command = list(command)
        if not command or not all(isinstance(a, str) and a for a in command):
            raise ConfigError(f"batch model: command must be a non-empty list of non-empty strings, got {command!r}")
        super().__init__(space, conditions, links=links, name=name or f"batch:{Path(command[0]).name}")
        self.executable = self._find_executable(command[0])
        self.arguments = tuple(Template(a, f"{self.name}: command argument {a!r}") for a in command[1:])
        self.templates = {}
        for dest, source in (templates or {}).items():
            _plain_name(dest, f"{self.name}: template destination")
            path = self._inside(source, f"template {dest}")
            if not path.is_file():
                raise ConfigError(f"{self.name}: template {dest}: file {source!r} not found in {self.folder}")
            self.templates[dest] = Template(path.read_text(encoding="utf-8"), f"{self.name}: template {source}")
        self.files = {}
        for source in files:
            path = self._inside(source, "file")
            if not path.is_file():
                raise ConfigError(f"{self.name}: file {source!r} not found in {self.folder}")
            self.files[_plain_name(path.name, f"{self.name}: file")] = path
        self.outputs = tuple(outputs)
        if not self.outputs:
            raise ConfigError(f"{self.name}: at least one output file is needed")
        self.time = time
        try:
            self.error_patterns = tuple(re.compile(p, re.MULTILINE) for p in error_patterns)
        except re.error as exc:
            raise ConfigError(f"{self.name}: error pattern is not a regular expression ({exc})") from None
        self.logs = tuple(_plain_name(f, f"{self.name}: log") for f in logs)
        self.return_codes = frozenset(int(c) for c in return_codes)
        if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
            raise ConfigError(f"{self.name}: timeout must be a positive number of seconds, got {timeout!r}")
        self.timeout = timeout
        self.work_root = self._inside(work_folder, "work_folder")
        if self.work_root == self.folder:
            raise ConfigError(f"{self.name}: work_folder must be a subfolder of the study folder, not the folder itself")
        if keep not in ("failed", "all", "none"):
            raise ConfigError(f"{self.name}: keep must be failed, all or none, got {keep!r}")
        self.keep = keep
        self._check_placeholders()

    # -- validation --------------------------------------------------------------------
    def _inside(self, relative: str, what: str) -> Path:
        """*relative* resolved against the study folder; refused if it leaves it."""
        if not isinstance(relative, str) or not relative or Path(relative).is_absolute():
            raise ConfigError(f"{self.name}: {what} {relative!r} must be a path relative to the study folder")
        path = (self.folder / relative).resolve()
        if path != self.folder and self.folder not in path.parents:
            raise ConfigError(f"{self.name}: {what} {relative!r} leaves the study folder {self.folder}")
        return path

    def _find_executable(self, exe: str) -> str:
        if os.sep in exe or (os.altsep and os.altsep in exe):
            path = Path(exe) if Path(exe).is_absolute() else self.folder / exe
            if path.is_file() and os.access(path, os.X_OK):
                # not resolved: a virtual environment's python must keep its own path to find its packages
                return os.path.abspath(path)
            raise ConfigError(f"{self.name}: command[0] {exe!r} is not an executable file")
        found = shutil.which(exe)
        if found is None:
            local = self.folder / exe
            if local.is_file() and os.access(local, os.X_OK):
                return str(local)
            raise ConfigError(f"{self.name}: command[0] {exe!r} not found on PATH or in the study folder")
        return found

    def _check_placeholders(self) -> None:
        variables = [link.target for link in self.links.values()]
        for target in variables:
            if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", target):
                raise ConfigError(f"{self.name}: placeholder name {target!r} must be an identifier")
        for cond in self.external_conditions.values():
            for key, value in cond.parameters.items():
                if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", key):
                    raise ConfigError(f"{self.name}: condition {cond.name}: parameter name {key!r} must be an "
                                      "identifier (it is a template placeholder)")
                if key in variables:
                    raise ConfigError(f"{self.name}: condition {cond.name}: parameter {key!r} is also a design "
                                      "variable's placeholder")
                if isinstance(value, str) and (not SAFE_VALUE.match(value) or ".." in value):
                    raise ConfigError(f"{self.name}: condition {cond.name}: parameter {key} = {value!r} holds a "
                                      "shell or path character; values may use letters, digits, '_', '.', '+', '-' "
                                      "and not start with '.' or '-'")
                if isinstance(value, float) and not math.isfinite(value):
                    raise ConfigError(f"{self.name}: condition {cond.name}: parameter {key} must be finite")
            defined = variables + list(cond.parameters) + ["condition"]
            for template in (*self.arguments, *self.templates.values()):
                template.check(defined)

    def parameters(self) -> dict:
        digest = hashlib.sha256()
        for dest in sorted(self.templates):
            digest.update(dest.encode() + b"\0" + self.templates[dest].text.encode() + b"\0")
        for dest in sorted(self.files):
            digest.update(dest.encode() + b"\0" + self.files[dest].read_bytes() + b"\0")
        return {**super().parameters(), "command": [self.executable, *(a.text for a in self.arguments)],
                "inputs_sha256": digest.hexdigest()[:16],
                "outputs": [(o.file, o.format, o.delimiter, o.function) for o in self.outputs], "time": self.time}

    # -- one run -----------------------------------------------------------------------
    def _work_folder(self, condition: str, values: Mapping[str, float]) -> Path:
        key = hashlib.sha1(repr(sorted(values.items())).encode()).hexdigest()[:10]
        parent = self.work_root / condition
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f"{key}-", dir=parent))

    def _run(self, values: dict[str, float], condition: ExternalCondition) -> RunResult:
        folder = self._work_folder(condition.name, values)
        result = RunResult(FAILED, "not run")
        try:
            result = self._run_in(folder, values, condition)
        finally:
            if self.keep == "none" or (self.keep == "failed" and result.status == OK):
                shutil.rmtree(folder, ignore_errors=True)
            elif result.status != OK:
                result.message += f" (work folder {folder.relative_to(self.folder)})"
        return result

    def _wait(self, proc: subprocess.Popen, tree: ProcessTree, started: float) -> int | None:
        """The solver's exit code, or None past the time limit; the tree is watched meanwhile."""
        pause = 0.02
        while True:
            left = None if self.timeout is None else started + self.timeout - _time.monotonic()
            if left is not None and left <= 0:
                return None
            try:
                return proc.wait(pause if left is None else min(pause, left))
            except subprocess.TimeoutExpired:
                tree.watch()
                pause = min(2 * pause, 0.5)

    def _run_in(self, folder: Path, values: dict[str, float], condition: ExternalCondition) -> RunResult:
        fill: dict[str, float | int | str | bool] = {**condition.parameters, **values, "condition": condition.name}
        for dest, template in self.templates.items():
            (folder / dest).write_text(template.render(fill), encoding="utf-8")
        for dest, source in self.files.items():
            shutil.copyfile(source, folder / dest)
        argv = [self.executable, *(a.render(fill) for a in self.arguments)]
        with open(folder / _STDOUT, "wb") as out, open(folder / _STDERR, "wb") as err:
            become_subreaper()  # orphans of the solver's children come back to this process, not to init
            marker = new_marker()
            started = _time.monotonic()
            proc = subprocess.Popen(argv, cwd=folder, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                    start_new_session=True, close_fds=True, env={**os.environ, MARKER: marker})
            tree = ProcessTree(proc.pid, marker)
            try:
                code = self._wait(proc, tree, started)
                if code is None:
                    return RunResult(TIMEOUT, f"exceeded the solver time limit of {self.timeout:g} s; process group "
                                              f"{proc.pid} and every process it started killed")
            finally:
                # whatever happened (an alarm, an interrupt, a normal exit), nothing the solver started outlives
                # the run, in whatever group or session it went
                tree.end()
                if proc.returncode is None:
                    proc.wait()
            seconds = _time.monotonic() - started
        if code not in self.return_codes:
            why = f"signal {-code}" if code < 0 else f"exit code {code}"
            tail = _tail(folder / _STDERR) or _tail(folder / _STDOUT)
            return RunResult(FAILED, f"solver ended with {why} after {seconds:.3g} s" + (f": {tail}" if tail else ""))
        for log in (_STDOUT, _STDERR, *self.logs):
            path = folder / log
            if not path.is_file():  # a log the solver did not write holds no error; missing outputs tell
                continue
            text = path.read_text(encoding="utf-8", errors="replace")
            for pattern in self.error_patterns:
                m = pattern.search(text)
                if m:
                    line = text[text.rfind("\n", 0, m.start()) + 1:].split("\n", 1)[0].strip()
                    lineno = text.count("\n", 0, m.start()) + 1
                    return RunResult(FAILED, f"{log} line {lineno} matches error pattern {pattern.pattern!r}: "
                                             f"{line[:200]!r}")
        signals: dict = {}
        time = None
        for output in self.outputs:
            path = folder / output.file
            if not path.is_file():
                return RunResult(FAILED, f"output file {output.file} was not written")
            if path.stat().st_size == 0:
                return RunResult(FAILED, f"output file {output.file} is empty")
            try:
                got, t = output.read(folder, time=self.time, search_path=str(self.folder))
            except (ValueError, OSError, ConfigError) as exc:
                return RunResult(FAILED, f"output file {output.file} cannot be read: {exc}")
            for key in got:
                if key in signals:
                    return RunResult(FAILED, f"output {key!r} comes from two output files")
            signals.update(got)
            if t is not None:
                if time is not None and (t.shape != time.shape or not np.allclose(t, time)):
                    return RunResult(FAILED, f"output file {output.file}: its time column differs from another "
                                             "file's")
                time = t
        return RunResult(OK, "", signals, time)
