"""The ``chassisopt`` command.

Exit codes: 0 success; 1 a run failure (the store is kept, run again to
resume) or a study database that cannot be used (damaged, locked by another
run, unreadable: one line naming the file and what to do); 2 bad input (one
line naming the file, the field and the value).
"""

from __future__ import annotations

import errno
import math
import re
import sqlite3
import sys
import time
from pathlib import Path
from typing import List, Optional

import numpy as np
import typer

from .errors import ChassisoptError, ConfigError, StudyChangedError
from .registry import BUILTIN_MODELS
from .studyfile import SCHEDULER_ADDRESS

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Multi-objective design of road-vehicle suspensions by global approximation.")


def _fail(exc: BaseException | str, code: int) -> None:
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(code)


def _guard(fn):
    """Turn chassisopt errors into one line and an exit code, never a traceback."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ConfigError as exc:
            _fail(exc, 2)
        except ChassisoptError as exc:
            _fail(exc, 1)
        except sqlite3.DatabaseError as exc:
            from .store import translate_sqlite_error

            _fail(translate_sqlite_error(exc, "study database"), 1)
        except KeyboardInterrupt:
            typer.echo("interrupted: every finished batch is stored; run the same command again to resume",
                       err=True)
            raise typer.Exit(130) from None
        except OSError as exc:  # a path that cannot be written or read: a folder for a file, a full disk
            what = exc.strerror or str(exc)
            _fail(f"{exc.filename}: {what}" if exc.filename is not None else what,
                  2 if exc.errno in _BAD_PATH else 1)
    return wrapper


#: errors of a path given on the command line (bad input: exit 2); others (a full disk) exit 1
_BAD_PATH = {errno.EISDIR, errno.EEXIST, errno.ENOTDIR, errno.ENOENT, errno.EACCES, errno.EROFS, errno.ENAMETOOLONG}


#: the modules each extra of pyproject.toml brings, all imported by the commands that need it
EXTRAS: dict[str, tuple[str, ...]] = {
    "dashboard": ("dash", "flask", "werkzeug", "plotly", "matplotlib", "waitress"),
    "excel": ("openpyxl",),
    "fmu": ("fmpy",),
}


def _require(extra: str, command: str) -> None:
    """Import every module of *extra* up front; one line naming the extra to install when any is missing."""
    import importlib

    missing = []
    for name in EXTRAS[extra]:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    if missing:
        raise ConfigError(f"{command}: needs the {extra!r} extra ({', '.join(missing)} not installed): "
                          f"pip install 'chassisopt[{extra}]'")


def _open(study: Path, *, execute: bool = True):
    """The study at *study*; with *execute* False its folder's own code is never imported (read-only commands)."""
    from .study import Study

    return Study.open(study, execute=execute)


def _to_run(s, *, restart: bool = False):
    """The study *s* (opened without executing its folder's code) ready to run, after one line naming
    that code and, if it changed since the results were stored, a second saying so."""
    from .study.build import code_digest

    code = s.code()
    if code is None:  # a built-in model: nothing of the folder runs, nothing was deferred
        return s
    stored = None
    if s.db_path.exists() and not restart:  # a damaged database is said first, in its one line
        with s.store(readonly=True) as store:
            stored = store.get_meta("code_digest")
    typer.echo(f"runs code from the study folder: {code}")
    if stored is not None:
        if stored != code_digest(s.spec, s.folder):
            typer.echo("the study folder's code changed since its results were stored: finished evaluations are "
                       "kept (run with --restart to compute them again)", err=True)
    return _open(Path(s.path))


def _Progress(label: str):
    """The progress of every stage of a command, with the time left: rich bars on a terminal, plain lines
    otherwise (:class:`chassisopt.progress.Reporter`, also the ``on_batch`` callback)."""
    from .progress import Reporter

    return Reporter(sys.stderr)


def _print_stage_times(study, computed: list[str] | None = None) -> None:
    """The table of each stage's wall time (the last time it computed); *computed*: the stages of this run."""
    from rich.console import Console
    from rich.table import Table

    from .progress import format_seconds
    from .study.stages import STAGES, stage_times

    if not study.db_path.exists():
        return
    with study.store(readonly=True) as store:
        times = stage_times(store)
    order = [n for n in STAGES if n in times] + sorted(n for n in times if n not in STAGES)
    if not order:
        return
    table = Table(title="Wall time of each stage")
    for col in ("stage", "wall time", "computed"):
        table.add_column(col, justify="right" if col == "wall time" else "left")
    for name in order:
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(times[name]["at"]))
        now = computed is not None and (name in computed or name.split("_", 1)[0] == "simulate"
                                        and "simulate" in computed)
        table.add_row(name, format_seconds(times[name]["seconds"]), "in this run" if now else when)
    Console(width=max(100, Console().width)).print(table)


def _plural(n: int, noun: str) -> str:
    from .study.results import plural

    return plural(n, noun)


def _print_summary(study, report) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(100, Console().width))
    roles, keys, X, Y, status, message = study.results()
    roles_arr = np.array(roles)
    ok = np.array(status) == "ok"
    units = dict((f, i.unit) for f, i in study.model.indexes)
    ref = np.flatnonzero(roles_arr == "reference")
    train = (roles_arr == "train")
    table = Table(title="Reference design and design of experiments (train set, ok rows)")
    for col in ("index", "unit", "reference", "min", "median", "max"):
        table.add_column(col, justify="left" if col in ("index", "unit") else "right")
    for j, name in enumerate(study.model.index_names):
        vals = Y[train & ok, j]
        ref_val = Y[ref[0], j] if len(ref) else np.nan
        cells = [f"{v:.4g}" if np.isfinite(v) else "-" for v in
                 (ref_val, *(np.percentile(vals, [0, 50, 100]) if len(vals) else [np.nan] * 3))]
        table.add_row(name, units.get(name, ""), *cells)
    console.print(table)
    n_by = {r: int((roles_arr == r).sum()) for r in ("train", "validation", "reference")}
    failed = int((~ok & (np.array(status) != "pending")).sum())
    s = report.summary
    console.print(
        f"designs: {n_by['train']} train ({study.spec.doe.method}, seed {study.spec.study.seed}), "
        f"{n_by['validation']} validation, 1 reference; {_plural(len(study.model.conditions), 'running condition')}; "
        f"{s.submitted} evaluations computed now, {report.skipped} already stored; "
        f"{failed} designs with a failed evaluation; the whole run took {report.seconds:.1f} s of wall time")
    if failed:
        for r, st, msg in zip(roles, status, message):
            if st not in ("ok", "pending"):
                console.print(f"  first failure ({r}): {st}: {msg}")
                break


def _print_stage(study, name: str) -> None:
    from .report.text import describe_stage

    with study.store(readonly=True) as store:
        st = store.stage(name)
    if st is not None:
        typer.echo("")
        typer.echo(describe_stage(name, st[1]))


def _print_round(summary: dict) -> None:
    from .report.text import round_line

    typer.echo(round_line(summary))


def _run_one(study: Path, name: str, **options) -> None:
    s = _to_run(_open(study, execute=False))
    ex = s.executor(kind=options.get("executor"))
    with _Progress(name) as progress:
        s.run_stage(name, executor=ex, on_batch=progress, force=options.get("force", False),
                    on_round=_print_round)
    _print_stage(s, name)


def _stage_command(name: str, doc: str):
    @_guard
    def command(study: Path = typer.Argument(..., help="study file or folder"),
                force: bool = typer.Option(False, "--force", help="run the stage again even if finished")) -> None:
        _run_one(study, name, force=force)

    command.__doc__ = doc
    app.command(name)(command)


for _name, _doc in (
    ("reduce", "Drop redundant objectives by Spearman rank correlation (needs the exact runs)."),
    ("fit", "Fit and validate the surrogates; choose the best kind per index."),
    ("infill", "Infill rounds: exact runs where the surrogates' front is wrong or uncertain, refit, search again."),
    ("search", "Search the surrogates for the constrained Pareto set (Sobol candidates, then NSGA-III)."),
    ("robust", "Minimum-sensitivity robustness of the Pareto designs."),
    ("verify", "Re-simulate the Pareto designs with the exact model and compare."),
    ("decide", "Improvement table against the reference; the chosen and the best-balanced design."),
):
    _stage_command(_name, _doc)


@app.command("models")
def models_cmd() -> None:
    """List the built-in models."""
    for name, entry in BUILTIN_MODELS.items():
        typer.echo(f"{name:<24s} {entry.description}")


@app.command("init")
@_guard
def init_cmd(model: str = typer.Argument(..., help="built-in model name (see `chassisopt models`)"),
             path: Path = typer.Argument(..., help="study folder, or a .toml file path"),
             force: bool = typer.Option(False, "--force", help="overwrite an existing study file"),
             reference: Optional[Path] = typer.Option(None, "--reference", help="a design file (a report's "
                                                      "chosen.toml): the new study's reference, ranges around it"),
             reference_from: Optional[list[Path]] = typer.Option(
                 None, "--reference-from", help="TeimOrbit .spr/.dpr/.bum/.bus (and .tir) files: the reference "
                 "design and fixed data read from them (repeat the option for each file)"),
             ) -> None:
    """Write a ready, commented study file for a built-in model."""
    from .templates import study_template

    if reference_from:
        from .interchange import write_reference_study

        if reference is not None:
            raise ConfigError("--reference and --reference-from: give one of them")
        file, found = write_reference_study(model, path, reference_from, force=force)
        for line in found.lines:
            typer.echo(line)
        typer.echo(f"wrote {file}; next: chassisopt run {file}")
        return
    file = path if path.suffix == ".toml" else path / "study.toml"
    if file.exists() and not force:
        raise ConfigError(f"{file}: already exists (use --force to overwrite)")
    name = file.parent.name if file.name == "study.toml" else file.stem
    if reference is not None and reference.is_file():
        # read the user's own file first: an error names it, and nothing is written before it reads
        study_template(model, name=name, reference_from=reference.resolve(), study_folder=file.parent)
        # a copy beside the study file: the new study stays whole when the old report is rewritten
        copy = file.parent / "reference.toml"
        file.parent.mkdir(parents=True, exist_ok=True)
        if copy.resolve() != reference.resolve():
            if copy.exists() and not force:
                raise ConfigError(f"{copy}: already exists (use --force to overwrite)")
            import shutil

            shutil.copyfile(reference, copy)
        reference = copy
    text = study_template(model, name=name, reference_from=reference, study_folder=file.parent)
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(text, encoding="utf-8")
    typer.echo(f"wrote {file}; next: chassisopt run {file}")


@app.command("validate")
@_guard
def validate_cmd(study: Path = typer.Argument(..., help="study file or folder")) -> None:
    """Check a study file without running anything."""
    s = _open(study, execute=False)
    from .study.results import validated_line

    typer.echo(validated_line(s))
    _warn(s)


def _forget_failures(s) -> None:
    """``run --retry-failed``: forget the failed and timed-out rows, so that this run computes them again,
    and mark the first stage after the simulation stale, so that every later stage runs again on them."""
    from .store import StudyLock

    if not s.db_path.exists():
        return
    with StudyLock(s.folder), s.store() as store:
        forgotten = store.forget_failures(("failed", "timeout"))
        st = store.stage("reduce")
        if forgotten and st is not None:
            store.set_stage("reduce", "stale", **{**st[1], "digest": ""})
    counts = {k: sum(f.status == k for f in forgotten) for k in ("failed", "timeout")}
    typer.echo(f"retrying {len(forgotten)} evaluations ({counts['failed']} failed, {counts['timeout']} timed out)")


def _warn(s) -> None:
    """Print what deserves a warning in a valid study file, one line each, on stderr."""
    from .study.build import study_warnings

    for line in study_warnings(s.spec, len(s.space)):
        typer.echo(f"warning: {s.path}: {line}", err=True)


@app.command("run")
@_guard
def run_cmd(study: Path = typer.Argument(..., help="study file or folder"),
            executor: Optional[str] = typer.Option(None, help="serial | processes | dask"),
            workers: Optional[int] = typer.Option(None, min=1, help="worker processes"),
            scheduler: Optional[str] = typer.Option(None, help="address of a Dask scheduler (tcp://host:8786)"),
            batch_size: Optional[int] = typer.Option(None, min=1, help="designs per batch"),
            timeout: Optional[float] = typer.Option(None, min=0.001, help="seconds per batch"),
            restart: bool = typer.Option(False, "--restart", help="move the old study.db aside and start again"),
            retry_failed: bool = typer.Option(False, "--retry-failed", help="compute the failed and timed-out "
                                              "evaluations again (the later stages follow)"),
            until: Optional[str] = typer.Option(None, help="last stage to run (doe, simulate, reduce, fit, "
                                                           "search, robust, verify, decide, report)"),
            ) -> None:
    """Run every unfinished stage of a study (resumable)."""
    if timeout is not None and not math.isfinite(timeout):
        raise ConfigError(f"--timeout: must be a finite number of seconds per batch, got {timeout!r}")
    s = _open(study, execute=False)  # nothing of the folder runs before the line that names it
    if executor is not None and executor not in ("serial", "processes", "dask"):
        raise ConfigError(f"--executor: {executor!r} is not one of serial, processes, dask")
    if scheduler is not None and not re.fullmatch(SCHEDULER_ADDRESS, scheduler):
        raise ConfigError(f"--scheduler: {scheduler!r} is not a scheduler address (tcp://host:8786)")
    _warn(s)
    if retry_failed and not restart:
        _forget_failures(s)
    s = _to_run(s, restart=restart)
    ex = s.executor(kind=executor, workers=workers, scheduler=scheduler)
    with _Progress("simulate") as progress:
        try:
            report = s.run(executor=ex, batch_size=batch_size, timeout=timeout, on_batch=progress,
                           restart=restart, until=until, on_round=_print_round)
        except ChassisoptError as exc:
            # a failed stage still leaves a report that says what is missing and why (not a refused
            # database: its report is the old results', possibly of the folder the study was copied from)
            if s.db_path.exists() and not isinstance(exc, StudyChangedError):
                with s.store(readonly=True) as store:
                    st = store.stage("report")
                if st is not None and st[0] == "done" and Path(st[1]["html"]).resolve().is_relative_to(
                        s.folder.resolve()):
                    typer.echo(f"report (what is missing and why): {st[1]['html']}", err=True)
            raise
    if s.interrupted:
        typer.echo(f"resumed the study after an interrupted run ({s.interrupted})")
    _print_summary(s, report)
    for name in report.stages:
        _print_stage(s, name)
    from .study.results import funnel

    steps = funnel(s)
    if len(steps) > 1:
        typer.echo("\nThe funnel: " + " -> ".join(f"{step}: {count}" for step, count in steps))
    _print_stage_times(s, ["simulate", *(n for n, r in report.stages.items() if r.computed)]
                       if report.summary.submitted else [n for n, r in report.stages.items() if r.computed])


@app.command("status")
@_guard
def status_cmd(study: Path = typer.Argument(..., help="study file or folder")) -> None:
    """Counts of finished, failed and pending evaluations (read-only; safe while a run goes on)."""
    from .store import lock_holder

    s = _open(study, execute=False)
    st = s.status()
    counts = ", ".join(f"{k} {v}" for k, v in sorted(st.counts.items())) or "none"
    holder = lock_holder(s.folder)
    # a stage left "running" by a run that no longer holds the lock was interrupted
    running = f"running (pid {holder.pid})" if holder is not None else "interrupted"
    from .progress import format_seconds
    from .study.stages import STAGES, stage_times

    stages = {n: running if v == "running" else v for n, v in st.stages.items()}
    with s.store(readonly=True) as store:
        times = stage_times(store) if s.db_path.exists() else {}
    order = [n for n in STAGES if n in stages] + sorted(n for n in stages if n not in STAGES)
    listed = ", ".join(f"{n} {stages[n]}" + (f" ({format_seconds(times[n]['seconds'])})" if n in times else "")
                       for n in order)
    typer.echo(f"{s.path}: stages: {listed or 'none run yet'}")
    typer.echo("designs: " + (", ".join(f"{role} {n}" for role, n in st.designs.items()) or "none"))
    typer.echo(f"evaluations: {counts}; pending {st.pending} of {st.expected}")
    if st.last_failure:
        d, c, status, msg = st.last_failure
        typer.echo(f"last failure: design {d} in {c}: {status}: {msg}")


@app.command("backup")
@_guard
def backup_cmd(study: Path = typer.Argument(..., help="study folder, study file or study.db"),
               dest: Path = typer.Argument(..., help="the new file (or an existing folder to put study.db in)")
               ) -> None:
    """Copy the study database consistently, also while a run writes it (SQLite online backup)."""
    from .store import Store

    db = study / "study.db" if study.is_dir() else (study if study.suffix == ".db" else study.parent / "study.db")
    target = dest / "study.db" if dest.is_dir() else dest
    with Store(db, readonly=True) as store:
        out = store.backup(target)
    typer.echo(f"wrote {out}")


@app.command("export")
@_guard
def export_cmd(study: Path = typer.Argument(..., help="study file or folder"),
               format: str = typer.Option("csv", "--format", help="csv | parquet (with --all: also xlsx)"),
               output: Optional[Path] = typer.Option(None, "--output", "-o",
                                                     help="output file (with --all: a folder)"),
               all_tables: bool = typer.Option(False, "--all", help="every table (designs, indexes, failures, "
                                               "pareto, verified) and the chosen design as chosen.toml"),
               design: str = typer.Option("chosen", "--design", help="with --to: chosen | balanced | a verified "
                                          "row number"),
               to: Optional[str] = typer.Option(None, "--to", help="teimorbit | carsim | fmu: the design as "
                                                "simulator property files in the --output folder")) -> None:
    """Export designs, statuses and indexes as CSV or Parquet (--all: every results table); --to: one design
    as simulator property files."""
    if to is None and design != "chosen":
        raise ConfigError(f"--design {design}: goes with --to teimorbit|carsim|fmu")
    if to is not None and all_tables:
        raise ConfigError("--to and --all: give one of them (--to writes one design's property files)")
    s = _open(study, execute=False)
    if to is not None:
        from .interchange import export_design

        for p in export_design(s, design=design, to=to, output=output):
            typer.echo(f"wrote {p}")
        return
    if not all_tables:
        out = s.export(format, output)
        typer.echo(f"wrote {out}")
        return
    if format == "xlsx":
        _require("excel", "export --format xlsx")
    from .report import StudyReader, export_tables, write_design_file

    folder = output or s.folder / "export"
    with StudyReader(s) as r:
        paths = export_tables(r, folder, (format,))
        chosen = write_design_file(r, folder / "chosen.toml")
    for p in paths + ([chosen] if chosen else []):
        typer.echo(f"wrote {p}")
    if chosen is None:
        typer.echo("no chosen design yet (the decide stage has not run): chosen.toml not written")


@app.command("report")
@_guard
def report_cmd(study: Path = typer.Argument(..., help="study file or folder"),
               output: Optional[Path] = typer.Option(None, "--output", "-o",
                                                     help="folder to write into (default <study>/report)"),
               static: Optional[bool] = typer.Option(None, "--static/--no-static",
                                                     help="PNG and PDF figures (default: report.static)")) -> None:
    """Write the HTML report, the figures, the exported tables and chosen.toml (read-only on the study)."""
    from .report import write_report

    s = _open(study, execute=False)
    written = write_report(s, output=output, static=static)
    typer.echo(f"wrote {written.html} and {len(written.files) - 1} more files ({written.seconds:.1f} s)")
    for m in written.missing:
        typer.echo(f"  missing: {m['what']} ({m['status']}): {m['why']}; run `{m['fix']}`")
    for problem in written.problems:
        typer.echo(f"  not written: {problem}", err=True)


@app.command("dashboard")
@_guard
def dashboard_cmd(study: Path = typer.Argument(..., help="study folder or file (a new folder opens on Set up)"),
                  host: str = typer.Option("127.0.0.1", help="address to listen on; anything but loopback "
                                                            "prints a warning"),
                  port: int = typer.Option(8050, min=0, max=65535, help="port (0: any free port)"),
                  allow_run: bool = typer.Option(False, "--allow-run", help="let Set up start `chassisopt run`"),
                  allow_host: Optional[list[str]] = typer.Option(None, "--allow-host", help="another name the "
                                                                 "browser may use for this machine (repeatable; "
                                                                 "the token is still needed)"),
                  ) -> None:
    """Set up, monitor and explore a study in the browser (read-only on the study; a token in the URL)."""
    _require("dashboard", "dashboard")
    from .dashboard import serve

    for name in allow_host or ():
        if not name or any(c in name for c in "/ @?#") or name.startswith("-"):
            raise ConfigError(f"--allow-host: {name!r} must be a host name or an address, without port or path")
    serve(study, host=host, port=port, allow_run=allow_run, allow_hosts=tuple(allow_host or ()), echo=typer.echo)


@app.command("screen")
@_guard
def screen_cmd(study: Path = typer.Argument(..., help="study file or folder"),
               threshold: str = typer.Option("1.0", "--threshold", metavar="PERCENT",
                                             help="change of an index, in % of its reference value, that a "
                                                  "variable must reach to pass"),
               conditions: Optional[List[str]] = typer.Option(None, "--conditions", help="running conditions "
                                                              "to sweep, comma-separated or the option repeated "
                                                              "(default: the study's)"),
               out: Optional[Path] = typer.Option(None, "--out", help="folder for screening.csv and screening.md, "
                                                  "or a .md/.csv file whose stem names both (default: the study "
                                                  "folder)"),
               executor: Optional[str] = typer.Option(None, help="serial | processes | dask (default: the "
                                                                 "study's run.executor)")) -> None:
    """Sweep each variable to both bounds, one at a time, and name those that move no index (read-only on the study)."""

    from rich.console import Console
    from rich.table import Table

    from .errors import suggest
    from .screening import screening_advice, variable_sweep, write_screening

    try:
        percent = float(threshold)
    except ValueError:
        raise ConfigError(f"--threshold: {threshold!r} is not a number (a change in %, e.g. 1.0)") from None
    if not (math.isfinite(percent) and percent > 0):
        raise ConfigError(f"--threshold: must be a positive number of percent, got {threshold!r}")
    if executor is not None and executor not in ("serial", "processes", "dask"):
        raise ConfigError(f"--executor: {executor!r} is not one of serial, processes, dask")
    s = _open(study, execute=False)  # the arguments are checked, and the code named, before it is imported
    known = [c.name for c in s.model.conditions]
    names = None
    if conditions is not None:
        names = list(dict.fromkeys(c.strip() for item in conditions for c in item.split(",") if c.strip()))
        if not names:
            raise ConfigError(f"--conditions: {','.join(conditions)!r} names no running condition; the study's are "
                              f"{', '.join(known)}")
        for c in names:
            if c not in known:
                raise ConfigError(f"--conditions: {c!r} is not a running condition of {s.path}"
                                  f"{suggest(c, known)}; its conditions are {', '.join(known)}")
    n_cond = len(names or known)
    s = _to_run(s)
    typer.echo(f"screening {len(s.space)} variable(s) of {s.model.name}: {2 * len(s.space) + 1} designs x "
               f"{n_cond} running condition(s) ...", err=True)
    t0 = time.perf_counter()
    sweep = variable_sweep(s.model, conditions=names, executor=s.executor(kind=executor),
                           batch_size=s.spec.run.batch_size, timeout=s.spec.run.timeout)
    seconds = time.perf_counter() - t0
    fraction = percent / 100.0
    table = Table(title=f"One-at-a-time sweep: change of each index against the reference design "
                        f"({2 * len(s.space) + 1} designs x {n_cond} conditions, {seconds:.1f} s)",
                  caption="at lower / at upper: signed change of the index it moves most, with the variable at "
                          "its lower / upper bound")
    for col in ("variable", "range", "largest change", "index it moves most", "at lower", "at upper",
                f">= {percent:g} %"):
        table.add_column(col, justify="left" if col in ("variable", "index it moves most") else "right",
                         overflow="fold")
    for r in sweep.summary(fraction):
        table.add_row(r["variable"], f"{r['lower']:g} to {r['upper']:g} {r['unit']}", f"{r['largest_pct']:.2f} %",
                      r["index"], f"{r['at_lower_pct']:+.2f} %", f"{r['at_upper_pct']:+.2f} %",
                      "yes" if r["passes"] else "[bold red]no[/]")
    console = Console(width=max(150, Console().width))
    console.print(table)
    inert = sweep.inert(fraction)
    if inert:
        console.print(f"inert (move no index by {percent:g} % or more): {', '.join(inert)}", highlight=False)
    else:
        console.print(f"no inert variable: each moves some index by {percent:g} % or more", highlight=False)
    advice = screening_advice(s, inert, names)
    if advice:
        console.print(advice, highlight=False, markup=False)
    paths = write_screening(sweep, out if out is not None else s.folder, threshold=fraction,
                            title=f"Screening of the design variables of {Path(s.path).name}", advice=advice)
    typer.echo(f"wrote {paths[0]} and {paths[1]}")


#: The demo's sizes per model: training and validation designs, candidates, verified designs.
#: full_car: the body-suspension study (12 conditions, 49 objectives) at a size that runs in minutes.
_DEMO_SIZES = {"full_car": (64, 16, 50_000, 20), "quarter_car": (256, 64, 200_000, 50)}


@app.command("demo")
@_guard
def demo_cmd(path: Path = typer.Argument(Path("chassisopt-demo"), help="a new folder for the demo study"),
             n: Optional[int] = typer.Option(None, min=2, help="training designs (default: 64 full_car, "
                                                              "256 quarter_car)"),
             model: str = typer.Option("full_car", help="full_car (the body-suspension study) | quarter_car"),
             executor: str = typer.Option("processes", help="serial | processes | dask")) -> None:
    """Create a reduced body-suspension study (or the quarter car's) in a fresh folder and run it end to end."""
    from .templates import study_template

    if model not in _DEMO_SIZES:
        raise ConfigError(f"--model: {model!r} is not one of {', '.join(_DEMO_SIZES)}")
    file = path / "study.toml"
    if file.exists():
        raise ConfigError(f"{path}: already holds a study; give another folder, or `chassisopt run {file}`")
    default_n, validation, candidates, verify = _DEMO_SIZES[model]
    n = n or default_n
    # the recommended procedure at a reduced size: as many infill runs as designs of experiments, in 4 rounds
    sizes = dict(name="demo", n=n, validation=validation, executor=executor, candidates=candidates,
                 verify=verify, infill=n, per_round=max(8, n // 4))
    if model == "full_car":
        from .templates import body_suspension_study

        typer.echo("simulating the reference car for the constraints ...")
        text = body_suspension_study(**sizes)
    else:
        text = study_template(model, **sizes)
    path.mkdir(parents=True, exist_ok=True)
    file.write_text(text, encoding="utf-8")
    typer.echo(f"demo study written to {file}")
    run_cmd(file, executor=None, workers=None, scheduler=None, batch_size=None, timeout=None, restart=False,
            until=None)


@app.command("describe")
@_guard
def describe_cmd(target: str = typer.Argument(..., help="built-in model name, or a study file or folder")) -> None:
    """Describe a model: variables and indexes; engine models add modes, decoupling, TRA and steady cases."""
    from .registry import build_builtin

    path = Path(target)
    study = None
    if target in BUILTIN_MODELS:
        model = build_builtin(target)
    elif path.exists():
        study = _open(path, execute=False)
        model = study.model
    else:
        from .registry import builtin_model

        builtin_model(target)  # the one-line error listing the valid names
        return
    inner = getattr(model, "model", model)  # a study restricts the built-in model to its variables
    typer.echo(f"{inner.name}: {len(model.space)} design variables, "
               f"{_plural(len(model.conditions), 'running condition')}, {len(model.index_names)} indexes")
    if study is not None:
        roads = sorted({c.parameters["road_seed"] for c in model.conditions if "road_seed" in c.parameters})
        typer.echo(f"  study seed {study.spec.study.seed} (the designs of experiments)"
                   + (f"; rough road seed {', '.join(map(str, roads))} ([model.parameters] road_seed)"
                      if roads else ""))
    width = max((len(v.name) for v in model.space), default=0)
    for var in model.space:
        typer.echo(f"  variable {var.name:<{width}s} [{var.unit}] {var.lower:g} to {var.upper:g}, "
                   f"reference {var.reference:g}")
    width = max((len(c.name) for c in model.conditions), default=0)
    for cond in model.conditions:
        typer.echo(f"  condition {cond.name + ':':<{width + 1}s} {cond.description}")
    width = max((len(n) for n in model.index_names), default=0)
    units = {f: i for f, i in model.indexes}
    for name in model.index_names:
        idx = units[name]
        typer.echo(f"  index {name:<{width}s} [{idx.unit}] {idx.sense}" + (f": {idx.description}"
                                                                           if idx.description else ""))
    if callable(getattr(inner, "describe", None)):
        x = None
        if inner is not model:
            x = model.expand(model.space.reference)
        typer.echo("")
        typer.echo(inner.describe(x))


@app.command("compare")
@_guard
def compare_cmd(studies: list[Path] = typer.Argument(..., help="two or more verified study files or folders"),
                x: Optional[str] = typer.Option(None, "--x", help="index on the x axis (default: engine bounce, "
                                                                  "uneven_road.feet_transmissibility_peak)"),
                y: Optional[str] = typer.Option(None, "--y", help="index on the y axis (default: noise, "
                                                                  "run_up.spl_mean)"),
                out: Path = typer.Option(Path("comparison"), "--out", help="folder for comparison.png/.pdf"),
                ) -> None:
    """Compare the verified Pareto fronts of several studies (e.g. engine layouts) on common axes."""
    from .compare import DEFAULT_AXES, compare_studies, plot_comparison

    axes = None if x is None and y is None else (x or DEFAULT_AXES[0], y or DEFAULT_AXES[1])
    result = compare_studies(studies, axes=axes)
    typer.echo(result.to_text())
    out.mkdir(parents=True, exist_ok=True)
    fig = plot_comparison(result)
    for ext in ("png", "pdf"):
        fig.savefig(out / f"comparison.{ext}", dpi=150)
    typer.echo(f"wrote {out / 'comparison.png'} and {out / 'comparison.pdf'}")


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
