"""The same study gives the same results on Dask as on local processes: an embedded LocalCluster, and a
scheduler and two workers started as processes of their own, one of them killed in the middle of the study."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from chassisopt import DaskExecutor, ProcessExecutor, SerialExecutor, Study

from conftest import COUNTING_STUDY, write_study

SRC = str(Path(__file__).resolve().parents[1] / "src")


def test_dask_local_cluster_matches_processes(study_dir):
    path = write_study(study_dir, COUNTING_STUDY.format(n=16, executor="processes", conditions='["a", "b"]'))
    study = Study.open(path)
    study.run(executor=ProcessExecutor(2), until="simulate")
    expected = study.results()
    (study_dir / "study.db").unlink()
    report = study.run(executor=DaskExecutor(workers=2), until="simulate")
    got = study.results()
    assert report.summary.submitted == (16 + 8 + 1) * 2
    assert got[1] == expected[1]
    np.testing.assert_array_equal(got[3], expected[3])
    assert got[4] == expected[4]


# -- a real cluster: a scheduler and two workers started as their own processes -------------------------
def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start(args: list[str], env: dict, log: Path) -> subprocess.Popen:
    return subprocess.Popen([str(Path(sys.executable).parent / "dask"), *args], env=env, stdin=subprocess.DEVNULL,
                            stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines()) if path.exists() else 0


def test_a_study_on_a_separately_started_cluster_survives_a_lost_worker(study_dir, tmp_path):
    from dask.distributed import Client

    text = COUNTING_STUDY.format(n=32, executor="serial", conditions='["a", "b"]').replace("batch_size = 4",
                                                                                            "batch_size = 2")
    local = tmp_path / "local"
    local.mkdir()
    for f in study_dir.glob("*.py"):
        shutil.copy(f, local / f.name)
    expected_study = Study.open(write_study(local, text))
    expected_study.run(executor=SerialExecutor(), until="simulate")
    expected = expected_study.results()

    path = write_study(study_dir, text)
    computed = study_dir / "computed.log"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, str(study_dir)]), "CHASSISOPT_TEST_LOG": str(computed),
           "OMP_NUM_THREADS": "1", "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard"],
                    env, tmp_path / "scheduler.log")]
    try:
        procs += [_start(["worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                          "--name", f"w{k}"], env, tmp_path / f"worker{k}.log") for k in range(2)]
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)
        run = subprocess.Popen([sys.executable, "-c", "from chassisopt.cli import main; main()", "run", str(path),
                                "--scheduler", address, "--until", "simulate"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        total = (32 + 8 + 1) * 2
        deadline = time.monotonic() + 60
        while _lines(computed) < total // 4 and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        at_kill = _lines(computed)
        assert 0 < at_kill < total, at_kill  # the worker is lost in the middle of the simulation
        os.killpg(procs[1].pid, signal.SIGKILL)
        out, _ = run.communicate(timeout=120)
        assert run.returncode == 0, out
        assert "Traceback" not in out
    finally:
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    assert procs[1].returncode == -signal.SIGKILL
    got = Study.open(path).results()
    assert got[1] == expected[1]  # the same designs
    np.testing.assert_array_equal(got[3], expected[3])  # the same values, bit for bit
    assert got[4] == expected[4] and set(got[4]) == {"ok"}  # every row ok: the lost batches ran again
    assert _lines(computed) >= total


def test_batches_run_again_when_the_worker_holding_the_only_copy_of_the_model_is_lost():
    """The scheduler cancels every batch on scattered data it lost (or forgets its result): each runs again,
    and from then on the model travels inside the tasks."""
    from dask.distributed import LocalCluster

    from chassisopt.problems import problem
    from chassisopt.simulate.executors import Batch, BatchFailure

    model = problem("linear_quarter_car")
    X = model.space.from_unit(np.random.default_rng(0).random((40, 2)))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        session = DaskExecutor(cluster.scheduler_address).session(model)
        try:
            client = session._client
            holder = sorted(client.nthreads())[0]
            # the only copy of the model on one worker, as a broadcast scatter can leave it
            session._model = client.scatter(model, workers=[holder], broadcast=False, hash=False)
            for i in range(20):
                session.submit(Batch(model.conditions[0].name, X[2 * i: 2 * i + 2], [f"d{2 * i}", f"d{2 * i + 1}"]))
            outcomes = []
            for result in session.as_completed():
                outcomes.append(result.outcome)
                if len(outcomes) == 3:
                    os.kill(client.run(os.getpid, workers=[holder])[holder], signal.SIGKILL)
        finally:
            session.close()
    assert len(outcomes) == 20
    assert not [o.message for o in outcomes if isinstance(o, BatchFailure)]
    assert session._model is model  # no longer a scattered copy
    got = np.vstack([o.Y for o in outcomes])
    assert np.isfinite(got).all()


def test_a_result_that_cannot_be_gathered_within_the_time_limit_is_a_timeout_not_a_hang(monkeypatch):
    """A finished batch whose result a lost worker took along is computed again; gathering it waits one time
    limit at most, then the batch has timed out and the others go on."""
    from dask.distributed import Future, LocalCluster

    from chassisopt.problems import problem
    from chassisopt.simulate.executors import Batch, BatchFailure

    model = problem("linear_quarter_car")
    X = model.space.from_unit(np.random.default_rng(0).random((6, 2)))
    gathered = Future.result
    waits = []

    def result(self, timeout=None):
        waits.append(timeout)
        if len(waits) == 2:  # the second batch's result went with its worker and is never computed again
            raise TimeoutError
        return gathered(self, timeout=timeout)

    monkeypatch.setattr(Future, "result", result)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        session = DaskExecutor(cluster.scheduler_address).session(model, timeout=30.0)
        try:
            for i in range(3):
                session.submit(Batch(model.conditions[0].name, X[2 * i: 2 * i + 2], [f"d{2 * i}", f"d{2 * i + 1}"]))
            outcomes = [r.outcome for r in session.as_completed()]
        finally:
            session.close()
    assert waits == [30.0, 30.0, 30.0]
    failed = [o for o in outcomes if isinstance(o, BatchFailure)]
    assert len(outcomes) == 3 and len(failed) == 1
    assert failed[0].status == "timeout" and "not computed again within the time limit of 30 s" in failed[0].message
    assert all(np.isfinite(o.Y).all() for o in outcomes if not isinstance(o, BatchFailure))
