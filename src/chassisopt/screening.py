"""Screening of the design variables: does every variable move an index?

Before a design of experiments spends its runs, each variable is set to its
lower and then to its upper bound with every other variable at the reference
(``2 n_variables + 1`` designs per running condition, one-at-a-time). For every
index the signed relative change against the reference design is kept at both
bounds. A variable that moves no index by at least a threshold (1 % by default)
is *inert* for the conditions swept: it is only noise for the surrogates, and
the study can keep it at its reference value instead.

The designs run through :func:`chassisopt.simulate.simulate`, the path a
study's exact runs take, so any executor (serial, processes, Dask), batch size
and time limit apply, and any model kind works (built-in, a Python function,
an FMU, a batch simulator).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError, SimulationError, suggest
from .simulate.base import Model
from .simulate.engine import BatchRecord, simulate
from .simulate.executors import Executor

__all__ = ["VariableSweep", "sweep_designs", "variable_sweep", "write_screening", "screening_advice"]


@dataclass(frozen=True)
class VariableSweep:
    """Result of :func:`variable_sweep`.

    Attributes
    ----------
    variables : tuple of str
        The swept variables, in sweep order.
    units : tuple of str
        Unit of each swept variable.
    bounds : ndarray of shape (n_variables, 2)
        Lower and upper bound of each swept variable, in its unit.
    indexes : tuple of str
        Full index names ``condition.index``.
    index_units : tuple of str
        Unit of each index.
    reference : ndarray of shape (n_indexes,)
        Index values of the reference design, in the indexes' units.
    conditions : tuple of str
        The running conditions swept.
    lower, upper : ndarray of shape (n_variables, n_indexes), -
        Signed relative change of each index with the variable at its lower
        (upper) bound: ``(y(bound) - y(reference)) / |y(reference)|``. Where an
        index is exactly 0 at the reference the change is absolute (in its unit).
    """

    variables: tuple[str, ...]
    units: tuple[str, ...]
    bounds: np.ndarray
    indexes: tuple[str, ...]
    index_units: tuple[str, ...]
    conditions: tuple[str, ...]
    reference: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def change(self) -> np.ndarray:
        """ndarray of shape (n_variables, n_indexes), -: largest |relative change| over the two bounds."""
        return np.maximum(np.abs(self.lower), np.abs(self.upper))

    def largest(self) -> tuple[np.ndarray, list[str]]:
        """Per variable: its largest relative change (-) and the index it moves most."""
        best, where = self._largest()
        return best, [self.indexes[k] for k in where]

    def _largest(self) -> tuple[np.ndarray, np.ndarray]:
        j = np.argmax(self.change, axis=1)
        return self.change[np.arange(len(self.variables)), j], j

    def inert(self, threshold: float = 0.01) -> list[str]:
        """Variables that move no index by at least *threshold* (relative, 0.01 = 1 %)."""
        best, _ = self.largest()
        return [v for v, b in zip(self.variables, best) if not b >= threshold]

    def summary(self, threshold: float = 0.01) -> list[dict]:
        """One row per variable: its unit and bounds, the index it moves most, the changes in % and the verdict.

        Keys: ``variable``, ``unit``, ``lower``, ``upper``, ``index``, ``index_unit``,
        ``largest_pct``, ``at_lower_pct``, ``at_upper_pct`` (signed changes of that
        index at the two bounds), ``passes`` (largest change >= *threshold*).
        """
        best, where = self._largest()
        rows = []
        for i, (v, b, j) in enumerate(zip(self.variables, best, where)):
            rows.append({"variable": v, "unit": self.units[i], "lower": float(self.bounds[i, 0]),
                         "upper": float(self.bounds[i, 1]), "index": self.indexes[j],
                         "index_unit": self.index_units[j], "largest_pct": 100.0 * float(b),
                         "at_lower_pct": 100.0 * float(self.lower[i, j]),
                         "at_upper_pct": 100.0 * float(self.upper[i, j]), "passes": bool(b >= threshold)})
        return rows

    def markdown(self, threshold: float = 0.01) -> str:
        """The sweep as a Markdown table: per variable its largest change, the index, both bounds' changes, verdict."""
        lines = ["| variable | largest change of an index | index | at lower bound | at upper bound "
                 "| ≥ {:g} % |".format(100 * threshold),
                 "|---|---:|---|---:|---:|:-:|"]
        for r in self.summary(threshold):
            lines.append(f"| `{r['variable']}` | {r['largest_pct']:.2f} % | `{r['index']}` | "
                         f"{r['at_lower_pct']:+.2f} % | {r['at_upper_pct']:+.2f} % | "
                         f"{'yes' if r['passes'] else 'no'} |")
        return "\n".join(lines)

    def write_csv(self, path: str | Path) -> Path:
        """Every (variable, index) pair as a CSV row: bounds, reference value, signed changes in %."""
        path = Path(path)
        with path.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["variable", "unit", "lower", "upper", "index", "index_unit", "index_reference",
                        "change_at_lower_pct", "change_at_upper_pct", "largest_change_pct"])
            change = self.change
            for i, v in enumerate(self.variables):
                for j, name in enumerate(self.indexes):
                    w.writerow([v, self.units[i], repr(float(self.bounds[i, 0])), repr(float(self.bounds[i, 1])),
                                name, self.index_units[j], repr(float(self.reference[j])),
                                repr(100.0 * float(self.lower[i, j])), repr(100.0 * float(self.upper[i, j])),
                                repr(100.0 * float(change[i, j]))])
        return path


def sweep_designs(space, variables: Sequence[str] | None = None, *, where: str = "sweep",
                  of: str = "the design space") -> tuple[np.ndarray, list[str]]:
    """The one-at-a-time designs of a sweep: the reference, then each variable at its lower and upper bound.

    Parameters
    ----------
    space : DesignSpace
    variables : sequence of str, optional
        Variables to move (default: all, in the space's order); the others stay at the reference.
    where, of : str, keyword-only
        How an unknown variable's message names the caller and what the space belongs to.

    Returns
    -------
    X : ndarray of shape (2 n_variables + 1, n_space_variables)
    labels : list of str
        What each row is: "the reference design", "<name> at its lower bound <value> <unit>", ...

    Raises
    ------
    chassisopt.errors.ConfigError
        An unknown variable.
    """
    names = list(space.names)
    swept = names if variables is None else list(dict.fromkeys(variables))
    for v in swept:
        if v not in names:
            raise ConfigError(f"{where}: {v!r} is not a variable of {of}{suggest(v, names)}")
    X = np.repeat(space.reference[0][None, :], 2 * len(swept) + 1, axis=0)
    labels = ["the reference design"]
    for k, v in enumerate(swept):
        j = names.index(v)
        for row, bound, value in ((1 + 2 * k, "lower", space.lower[j]), (2 + 2 * k, "upper", space.upper[j])):
            X[row, j] = value
            labels.append(f"{v} at its {bound} bound {value:g} {space[v].unit}")
    return X, labels


def variable_sweep(model: Model, *, conditions: Sequence[str] | None = None,
                   variables: Sequence[str] | None = None, executor: Executor | None = None,
                   batch_size: int | None = None, timeout: float | None = None) -> VariableSweep:
    """Sweep every variable of *model* (or those named) to both bounds, one at a time.

    Parameters
    ----------
    model : Model
        Any model; a study's model (:attr:`chassisopt.study.Study.model`) sweeps the
        study's variables over the study's ranges around its reference, with its
        fixed values.
    conditions : sequence of str, optional
        Running conditions to sweep; default: all of the model's.
    variables : sequence of str, optional
        Variables to sweep (default: all); the others stay at the reference.
    executor : Executor, optional
        Where the ``2 n_swept + 1`` designs per condition run; default: this process.
    batch_size : int, optional
        Designs per batch; default: the model's preferred batch size.
    timeout : float, optional
        Time limit per batch, in seconds.

    Returns
    -------
    VariableSweep

    Raises
    ------
    chassisopt.errors.ConfigError
        An unknown variable or condition.
    chassisopt.errors.SimulationError
        A sweep design failed (the sweep needs every value); the message names
        the variable, the bound and its value, the condition and why.
    """
    space = model.space
    names = list(space.names)
    X, labels = sweep_designs(space, variables, where="variable_sweep", of=model.name)
    swept = names if variables is None else list(dict.fromkeys(variables))
    cond_names = [c.name for c in model.conditions] if conditions is None else list(dict.fromkeys(conditions))
    conds = [model.condition(c) for c in cond_names]
    columns = [names.index(v) for v in swept]
    # one key per row: a bound equal to the reference must still be its own row
    keys = [f"sweep-{i}" for i in range(len(X))]
    row = {k: i for i, k in enumerate(keys)}
    Y = {c.name: np.full((len(X), len(c.indexes)), np.nan) for c in conds}
    failures: list[tuple[str, int, str, str]] = []

    def record(rec: BatchRecord) -> None:
        rows = [row[k] for k in rec.keys]
        Y[rec.condition][rows] = rec.evaluation.Y
        for i, ok, st, msg in zip(rows, rec.evaluation.ok, rec.evaluation.status, rec.evaluation.message):
            if not ok:
                failures.append((rec.condition, i, st, msg))

    simulate(model, X, keys, executor=executor, conditions=cond_names, batch_size=batch_size,
             timeout=timeout, on_batch=record)
    if failures:
        order = {c: n for n, c in enumerate(cond_names)}
        cond, i, status, msg = min(failures, key=lambda f: (order[f[0]], f[1]))
        what = labels[i]
        more = f" ({len(failures) - 1} more sweep designs failed)" if len(failures) > 1 else ""
        where = f"condition {cond!r}" if cond else "the model's only running condition"
        raise SimulationError(f"variable_sweep: {what} failed in {where}: {status}: {msg}{more}")
    Yall = np.concatenate([Y[c] for c in cond_names], axis=1)
    base = Yall[0]
    rel = (Yall[1:] - base) / np.where(np.abs(base) > 0, np.abs(base), 1.0)
    units = dict((f, i.unit) for c in conds for f, i in zip(c.index_names, c.indexes))
    index_names = tuple(n for c in conds for n in c.index_names)
    return VariableSweep(
        variables=tuple(swept), units=tuple(space[v].unit for v in swept),
        bounds=np.column_stack([space.lower[columns], space.upper[columns]]),
        indexes=index_names, index_units=tuple(units[n] for n in index_names), conditions=tuple(cond_names),
        reference=base, lower=rel[0::2], upper=rel[1::2])


def write_screening(sweep: VariableSweep, out: str | Path, *, threshold: float = 0.01,
                    title: str = "Screening of the design variables", advice: str = "") -> tuple[Path, Path]:
    """Write ``screening.csv`` (every variable and index) and ``screening.md`` (the table per variable).

    Parameters
    ----------
    sweep : VariableSweep
    out : path
        A folder (the files are ``screening.csv`` and ``screening.md`` in it), or a
        file name whose stem names both (``spring.md`` -> ``spring.csv``, ``spring.md``).
    threshold : float, -
        Relative change an index must reach for a variable to pass (0.01 = 1 %).
    title, advice : str
        The Markdown file's heading, and a paragraph after the list of inert variables.

    Returns
    -------
    (csv_path, md_path)
    """
    out = Path(out)
    if out.suffix in (".csv", ".md"):
        csv_path, md_path = out.with_suffix(".csv"), out.with_suffix(".md")
    else:
        csv_path, md_path = out / "screening.csv", out / "screening.md"
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    sweep.write_csv(csv_path)
    inert = sweep.inert(threshold)
    n_var, n_cond = len(sweep.variables), len(sweep.conditions)
    text = [f"# {title}", "",
            f"Each of the {n_var} variables at its lower and at its upper bound, the others at the reference "
            f"({2 * n_var + 1} designs x {n_cond} running conditions); the change of each of the "
            f"{len(sweep.indexes)} indexes is relative to the reference design. A variable passes if it moves "
            f"some index by at least {100 * threshold:g} % (an index that is exactly 0 at the reference counts "
            f"its change in its own unit). Every value: `{csv_path.name}`.", "",
            sweep.markdown(threshold), "",
            f"Inert variables: {', '.join(f'`{v}`' for v in inert) if inert else 'none'}."]
    if advice:
        text += ["", advice]
    md_path.write_text("\n".join(text) + "\n", encoding="utf-8")
    return csv_path, md_path


def screening_advice(study, inert: Sequence[str], conditions: Sequence[str] | None = None) -> str:
    """One sentence on how to keep the *inert* variables of *study* out of its design of experiments.

    Parameters
    ----------
    study : chassisopt.study.Study
    inert : sequence of str
        The inert variables (:meth:`VariableSweep.inert`).
    conditions : sequence of str, optional
        The conditions swept, if only some of the study's: the advice then says which were left out.
    """
    if not inert:
        return ""
    known = [c.name for c in study.model.conditions]
    left_out = [c for c in known if conditions is not None and c not in conditions]
    advice = _removal_advice(study, inert)
    if left_out:
        advice = (f"Swept in {', '.join(conditions)} only: a variable inert there may move an index of "
                  f"{', '.join(left_out)}; screen those too before you remove it. " + advice)
    return advice


def _removal_advice(study, inert: Sequence[str]) -> str:
    from .simulate.base import Restricted
    from .simulate.function import FunctionModel

    model, file = study.model, study.path
    left = len(model.space) - len(inert)
    tables = ", ".join(f"[variables.{v}]" for v in inert)
    if isinstance(model, FunctionModel):
        return (f"The function takes one column of X per [variables.NAME] table: to keep the inert variables out, "
                f"remove {tables} from {file} and their columns from the function together.")
    if not isinstance(model, Restricted):  # an FMU or a batch simulator: the study file names its inputs
        return (f"Remove {tables} from {file} and give the simulator their reference values as fixed inputs: "
                f"the design of experiments then spans the {left} variables that move an index.")
    if not study.spec.variables:
        return (f"{file} varies every variable of {model.name}: list only the {left} that move an index as "
                f"[variables.NAME] tables to keep the inert ones at their reference values.")
    return (f"Remove {tables} from {file} to keep them at their reference values (the model's, or the "
            f"study.reference_from design's): the design of experiments then spans the {left} variables that "
            f"move an index.")
