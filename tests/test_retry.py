"""``chassisopt run --retry-failed``: the failed and timed-out rows only are computed again, and the later
stages follow."""

from pathlib import Path

from typer.testing import CliRunner

from chassisopt import Study
from chassisopt.cli import app
from conftest import COUNTING_STUDY

# fails on designs with u > 1 while a file named "licence_down" lies beside it; logs every row it computes
FLAKY = '''
from pathlib import Path
import numpy as np

HERE = Path(__file__).parent

def evaluate(X, condition):
    with open(HERE / "computed.txt", "a") as fh:
        for row in X:
            fh.write(f"{condition} {float(row[0])!r} {float(row[1])!r}\\n")
    if (HERE / "licence_down").exists() and np.any(X[:, 0] > 1.0):
        raise RuntimeError("licence server unreachable")
    return np.column_stack([X[:, 0] ** 2 + X[:, 1], np.cos(X[:, 0]) * X[:, 1]])
'''

STUDY = COUNTING_STUDY.format(n=16, executor="serial", conditions='["a", "b"]').replace(
    "counting_model", "flaky_model").replace("batch_size = 4", "batch_size = 1") + """
[fit]
kinds = ["linear", "quadratic"]
folds = 0
"""


def _computed(folder: Path) -> list[str]:
    path = folder / "computed.txt"
    lines = path.read_text().splitlines() if path.exists() else []
    path.unlink(missing_ok=True)
    return lines


def test_retry_failed_computes_exactly_the_failed_rows_and_the_later_stages_again(tmp_path):
    (tmp_path / "flaky_model.py").write_text(FLAKY)
    (tmp_path / "study.toml").write_text(STUDY)
    (tmp_path / "licence_down").write_text("")
    run = ["run", str(tmp_path), "--until", "fit"]
    result = CliRunner().invoke(app, run)
    assert result.exit_code == 0, result.output
    first = _computed(tmp_path)
    study = Study.open(tmp_path)
    with study.store(readonly=True) as store:
        failed = {(f.design, f.condition) for f in store.failures()}
        _, keys, X = store.designs()
        before = {name: store.stage(name)[1]["output"] for name in ("reduce", "fit")}
    u = dict(zip(keys, X[:, 0]))
    assert failed and failed == {(k, c) for k in set(keys) for c in ("a", "b") if u[k] > 1.0}
    assert len(first) == 2 * len(set(keys))

    # nothing failed is computed again by a plain run; nothing later either
    result = CliRunner().invoke(app, run)
    assert result.exit_code == 0 and _computed(tmp_path) == [], result.output

    (tmp_path / "licence_down").unlink()  # the licence server is back
    result = CliRunner().invoke(app, run + ["--retry-failed"])
    assert result.exit_code == 0, result.output
    assert f"retrying {len(failed)} evaluations ({len(failed)} failed, 0 timed out)" in result.output
    again = _computed(tmp_path)
    rows = {(c, float(a)) for c, a, _ in (line.split() for line in again)}
    assert len(again) == len(failed)  # each failed row once, no other
    assert rows == {(c, float(u[k])) for k, c in failed}
    with study.store(readonly=True) as store:
        assert store.failures() == []
        assert store.status_counts() == {"ok": 2 * len(set(keys))}
        after = {name: store.stage(name) for name in ("reduce", "fit")}
    for name in ("reduce", "fit"):  # their input changed: both ran again
        assert after[name][0] == "done" and after[name][1]["output"] != before[name], name

    result = CliRunner().invoke(app, run + ["--retry-failed"])  # nothing left to retry: nothing runs
    assert result.exit_code == 0 and _computed(tmp_path) == [], result.output
    assert "retrying 0 evaluations" in result.output
