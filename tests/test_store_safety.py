"""A store that survives its files: WAL checkpoints, damaged files, one writer, backup."""

import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import COUNTING_STUDY, write_study
from typer.testing import CliRunner

from chassisopt import SerialExecutor, Study
from chassisopt.cli import app
from chassisopt.errors import StoreError
from chassisopt.store import (
    Store,
    StoreBusyError,
    StoreDamagedError,
    StoreOpenError,
    StudyLock,
    lock_holder,
    translate_sqlite_error,
)

SRC = os.path.join(os.path.dirname(__file__), os.pardir, "src")
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.abspath(SRC), os.environ.get("PYTHONPATH", "")]))


def _python(code: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _count(db) -> int:
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return conn.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    finally:
        conn.close()


# -- the database file alone is complete -----------------------------------------------
def _study(study_dir):
    return Study.open(write_study(study_dir, COUNTING_STUDY.format(n=16, executor="serial", conditions='["a", "b"]')))


def test_a_copy_of_study_db_alone_during_a_run_holds_every_committed_batch(study_dir, tmp_path):
    study = _study(study_dir)
    copies = []

    def copy_alone(record, finished, total):
        dest = tmp_path / f"copy{len(copies)}.db"
        shutil.copy(study.db_path, dest)  # the -wal file is left behind on purpose
        copies.append((dest, finished))

    study.run(executor=SerialExecutor(), until="simulate", on_batch=copy_alone)
    assert len(copies) >= 10
    for dest, finished in copies:
        assert not os.path.exists(f"{dest}-wal")
        with Store(dest, readonly=True) as copy:
            assert len(copy.done()) == finished, dest
            assert len(copy.designs().keys) == 16 + 8 + 1


def test_deleting_the_wal_during_a_run_loses_nothing_committed(study_dir):
    study = _study(study_dir)
    wal = f"{study.db_path}-wal"
    seen = []

    def delete_wal(record, finished, total):
        if len(seen) in (2, 6):
            os.remove(wal)
        seen.append(finished)
        with Store(study.db_path, readonly=True) as reader:  # a reader opened after the deletion sees it all
            assert len(reader.done()) == finished

    report = study.run(executor=SerialExecutor(), until="simulate", on_batch=delete_wal)
    total = (16 + 8 + 1) * 2
    assert seen[-1] == total and _count(study.db_path) == total
    again = study.run(executor=SerialExecutor(), until="simulate")
    assert report.summary.submitted == total and again.summary.submitted == 0


_WRITER = """
import sys, time
import numpy as np
from chassisopt.store import Store
keys = [f"k{i:03d}" for i in range(400)]
with Store(sys.argv[1]) as store:
    if not store.designs().keys:
        store.put_designs("train", np.arange(800.0).reshape(400, 2), keys)
    done = {k for k, _ in store.done()}
    todo = [k for k in keys if k not in done]
    for b in range(0, len(todo), 10):
        batch = todo[b:b + 10]
        store.put_evaluations("c", batch, [[float(k[1:]), 2.0 * float(k[1:])] for k in batch],
                              ["ok"] * len(batch), [""] * len(batch), 0.01)
        print(len(done) + b + len(batch), flush=True)
        time.sleep(0.01)
"""


def test_kill_9_then_a_lost_or_damaged_wal_loses_at_most_the_batch_in_flight(tmp_path):
    db = tmp_path / "study.db"
    rng = np.random.default_rng(3)
    for attempt in range(3):
        proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(db)], env=ENV, stdout=subprocess.PIPE, text=True)
        committed = 0
        for _ in range(int(rng.integers(2, 8))):
            committed = int(proc.stdout.readline())
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        wal = f"{db}-wal"
        if attempt == 1:  # garbage over the -wal file instead of none
            with open(wal, "r+b") as f:
                f.write(rng.bytes(os.path.getsize(wal)))
        else:
            os.remove(wal)
        stored = _count(db)
        assert committed <= stored <= committed + 10, (committed, stored)  # + the batch in flight
    proc = subprocess.run([sys.executable, "-c", _WRITER, str(db)], env=ENV, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    with Store(db, readonly=True) as store:
        rows = store.evaluations()
    assert len(rows) == 400 and all(r.y == [float(r.design[1:]), 2.0 * float(r.design[1:])] for r in rows)


# -- damaged files: one line, never a fresh start --------------------------------------
def _damage(kind: str, path, size: int) -> None:
    if kind == "zero bytes":
        os.truncate(path, 0)
    elif kind == "truncated":
        os.truncate(path, size // 2)
    elif kind == "garbage header":
        with open(path, "r+b") as f:
            f.write(np.random.default_rng(0).bytes(100))
    elif kind == "garbage body":
        with open(path, "r+b") as f:
            f.seek(2 * 4096)
            f.write(np.random.default_rng(1).bytes(size - 3 * 4096))
    elif kind == "text file":
        path.write_text("[study]\nname = 'not a database'\n" * 10)


DAMAGE = ("zero bytes", "truncated", "garbage header", "garbage body", "text file")


@pytest.fixture
def stored_study(study_dir):
    """A study folder whose study.db holds 1000 designs and their evaluations (closed, checkpointed)."""
    write_study(study_dir, COUNTING_STUDY.format(n=16, executor="serial", conditions='["a", "b"]'))
    rng = np.random.default_rng(0)
    keys = [f"k{i}" for i in range(1000)]
    with Store(study_dir / "study.db") as store:
        store.put_designs("train", rng.random((1000, 2)), keys)
        store.put_evaluations("a", keys, rng.random((1000, 2)), ["ok"] * 1000, [""] * 1000, 1.0)
        store.set_stage("simulate", "running", total=2000)
    return study_dir


@pytest.mark.parametrize("kind", DAMAGE)
def test_a_damaged_store_is_one_line_through_the_cli(stored_study, kind):
    db = stored_study / "study.db"
    _damage(kind, db, db.stat().st_size)
    before = db.read_bytes()
    for command in (["status"], ["run", "--until", "simulate"], ["backup"]):
        args = [command[0], str(stored_study), *command[1:]] + ([str(stored_study / "copy.db")]
                                                                  if command[0] == "backup" else [])
        result = CliRunner().invoke(app, args)
        out = result.output.strip()
        assert result.exit_code == 1, (command, out)
        assert "Traceback" not in out and len(out.splitlines()) == 1, (command, out)
        assert out.startswith(f"error: {db}: ") and ("--restart" in out), (command, out)
    assert db.read_bytes() == before  # never taken for a new study
    assert not (stored_study / "copy.db").exists()


@pytest.mark.parametrize("kind", DAMAGE)
def test_a_damaged_store_is_a_store_damaged_error(stored_study, kind):
    db = stored_study / "study.db"
    _damage(kind, db, db.stat().st_size)
    for readonly in (False, True):
        with pytest.raises(StoreDamagedError, match=str(db)):
            with Store(db, readonly=readonly) as store:
                store.table([("a", 2), ("b", 2)])


def test_errors_say_locked_or_cannot_open(tmp_path):
    db = tmp_path / "study.db"
    Store(db).close()
    holder = sqlite3.connect(db)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        with pytest.raises(StoreBusyError, match="locked by another process"):
            with Store(db, timeout=0.05) as store:
                store.set_meta(digest="x")
    finally:
        holder.close()
    (tmp_path / "file").write_text("")
    with pytest.raises(StoreOpenError, match="cannot create its folder"):
        Store(tmp_path / "file" / "study.db")
    with pytest.raises(StoreOpenError, match="is a folder"):
        Store(tmp_path, readonly=True)
    assert isinstance(translate_sqlite_error(sqlite3.OperationalError("disk I/O error"), db), StoreOpenError)
    assert isinstance(translate_sqlite_error(sqlite3.DatabaseError("file is not a database"), db),
                      StoreDamagedError)


def test_the_cli_maps_a_raw_sqlite_error_to_one_line(monkeypatch, stored_study):
    def broken(self):
        raise sqlite3.DatabaseError("database disk image is malformed")

    monkeypatch.setattr(Study, "status", broken)
    result = CliRunner().invoke(app, ["status", str(stored_study)])
    assert result.exit_code == 1 and len(result.output.strip().splitlines()) == 1, result.output
    assert "is damaged" in result.output and "another `chassisopt run`" not in result.output


def test_backup_command_copies_a_store_in_use(stored_study, tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("backups")
    with Store(stored_study / "study.db") as writer:
        writer.put_evaluations("b", ["k0"], [[1.0, 2.0]], ["ok"], [""], 1.0)
        result = CliRunner().invoke(app, ["backup", str(stored_study), str(tmp_path)])
        assert result.exit_code == 0, result.output
        assert result.output.strip() == f"wrote {tmp_path / 'study.db'}"
    with Store(tmp_path / "study.db", readonly=True) as copy:
        assert len(copy.done()) == 1001
    result = CliRunner().invoke(app, ["backup", str(stored_study), str(tmp_path)])
    assert result.exit_code == 1 and "already exists" in result.output


# -- one writer --------------------------------------------------------------------------
_HOLDER = """
import os, sys, time
from chassisopt.store import StudyLock
lock = StudyLock(sys.argv[1]).acquire()
if len(sys.argv) > 2 and os.fork() == 0:  # a forked worker
    os.write(1, f"child {os.getpid()}\\n".encode())  # one write each: the two processes share the pipe
    time.sleep(60)
    os._exit(0)
os.write(1, f"held {os.getpid()}\\n".encode())
time.sleep(60)
"""


def _hold(folder, *, fork: bool = False) -> tuple[subprocess.Popen, list[str]]:
    proc = subprocess.Popen([sys.executable, "-c", _HOLDER, str(folder)] + (["fork"] if fork else []), env=ENV,
                            stdout=subprocess.PIPE, text=True)
    lines = [proc.stdout.readline().split() for _ in range(2 if fork else 1)]
    return proc, lines


def test_a_second_writer_is_refused_naming_the_holder_and_a_stale_lock_is_taken_over(stored_study):
    proc, _ = _hold(stored_study)
    try:
        holder = lock_holder(stored_study)
        assert holder is not None and holder.pid == proc.pid
        with pytest.raises(StoreBusyError, match=f"another run is writing this study \\(pid {proc.pid} on "):
            StudyLock(stored_study).acquire()
        out = CliRunner().invoke(app, ["status", str(stored_study)]).output
        assert f"simulate running (pid {proc.pid})" in out and "{'" not in out, out
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    assert lock_holder(stored_study) is None  # the OS released it with the process
    out = CliRunner().invoke(app, ["status", str(stored_study)]).output
    assert "simulate interrupted" in out and "running" not in out, out
    with StudyLock(stored_study) as lock:
        assert lock.previous is not None and lock.previous.pid == proc.pid
        assert lock_holder(stored_study).pid == os.getpid()
    assert lock_holder(stored_study) is None and (stored_study / "study.lock").read_text() == ""


def test_a_forked_worker_does_not_keep_its_dead_coordinators_lock(tmp_path):
    proc, lines = _hold(tmp_path, fork=True)
    child = int(next(line[1] for line in lines if line[0] == "child"))
    try:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        os.kill(child, 0)  # the worker lives on
        with StudyLock(tmp_path) as lock:
            assert lock.previous.pid == proc.pid
    finally:
        os.kill(child, signal.SIGKILL)


def test_the_lock_is_reentrant_within_a_process(tmp_path):
    outer = StudyLock(tmp_path).acquire()
    with StudyLock(tmp_path / "study.lock") as inner:
        assert inner.holder == outer.holder
    assert lock_holder(tmp_path).pid == os.getpid()  # the outer one still holds it
    outer.release()
    outer.release()
    assert lock_holder(tmp_path) is None


def test_readers_need_no_lock(stored_study):
    proc, _ = _hold(stored_study)
    try:
        with Store(stored_study / "study.db", readonly=True) as reader:
            assert len(reader.done()) == 1000
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)


def test_a_missing_lock_folder_is_a_store_error(tmp_path):
    with pytest.raises(StoreError, match="cannot create the study's lock file"):
        StudyLock(tmp_path / "missing" / "study.lock").acquire()


def test_two_concurrent_runs_the_second_refused_and_after_kill_9_a_run_resumes(tmp_path, study_dir):
    import time

    text = COUNTING_STUDY.format(n=256, executor="serial", conditions='["a", "b"]')
    path = write_study(study_dir, text)
    log = tmp_path / "computed.log"
    env = dict(os.environ, CHASSISOPT_TEST_LOG=str(log))
    cmd = [sys.executable, "-m", "chassisopt.cli", "run", str(path), "--until", "simulate"]
    first = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 16):
        time.sleep(0.05)
    second = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert second.returncode != 0
    lines = [line for line in second.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and f"pid {first.pid}" in lines[0], second.stderr
    assert first.poll() is None, "the first run ended before the kill: give it more work"
    first.send_signal(signal.SIGKILL)
    first.wait(20)
    third = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert third.returncode == 0, third.stderr
    assert "resumed the study after an interrupted run" in third.stdout
    rows = log.read_text().splitlines()
    # the refused run computed nothing; the killed one's batch in flight (4 designs) at most ran twice
    assert len(rows) - len(set(rows)) <= 4
    assert len(set(rows)) == (256 + 8 + 1) * 2


HANGING_MODEL = '''
import os
import time
from pathlib import Path

import numpy as np


def evaluate(X):
    Path(os.environ["CHASSISOPT_TEST_PIDS"]).joinpath(str(os.getpid())).write_text("")
    time.sleep(1000)
    return np.zeros((len(X), 1))
'''


def test_workers_die_with_a_killed_coordinator(tmp_path):
    import time

    (tmp_path / "hanging_model.py").write_text(HANGING_MODEL)
    write_study(tmp_path, """
[study]
name = "hang"
model = "python:hanging_model:evaluate"
[variables.u]
lower = 0.0
upper = 1.0
[indexes.f]
[doe]
n = 8
validation = 0
[run]
executor = "processes"
workers = 2
batch_size = 2
""")
    pids = tmp_path / "pids"
    pids.mkdir()
    env = dict(os.environ, CHASSISOPT_TEST_PIDS=str(pids))
    proc = subprocess.Popen([sys.executable, "-m", "chassisopt.cli", "run", str(tmp_path), "--until", "simulate"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(pids.iterdir())) < 2:
        time.sleep(0.1)
    workers = [int(p.name) for p in pids.iterdir()]
    assert len(workers) == 2
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    time.sleep(5)
    alive = []
    for pid in workers:
        # a zombie has ended: it waits only for its parent (init, or this process where an earlier test made
        # it a child subreaper) to read its status
        try:
            with open(f"/proc/{pid}/stat") as fh:
                state = fh.read().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            continue
        if state != "Z":
            alive.append(pid)
    assert alive == [], f"workers {alive} outlived their coordinator"
