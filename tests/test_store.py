"""The store contract on the SQLite store: the conformance kit, the indexed queries, backup."""

import sqlite3

import numpy as np
import pytest

from chassisopt.errors import StoreError
from chassisopt.store import BaseStore, SQLiteStore, Store, StoreOpenError, design_key
from chassisopt.store.testing import CHECKS, check_store


@pytest.fixture
def factory(tmp_path):
    return lambda name, readonly=False: Store(tmp_path / f"{name}.db", readonly=readonly)


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_sqlite_store_passes_the_kit(check, factory):
    check(factory)


def test_store_is_the_sqlite_backend_of_the_contract():
    assert Store is SQLiteStore and issubclass(Store, BaseStore)


def test_the_kit_names_the_check_a_broken_backend_fails(tmp_path):
    class FirstWriteLost(SQLiteStore):
        """Overwrites a stored evaluation: breaks "the first stored row wins"."""

        def _put_evaluations(self, condition, keys, Y, status, message, seconds_per_row):
            with self.conn:
                self.conn.executemany("DELETE FROM evaluations WHERE design = ? AND condition = ?",
                                      [(k, condition) for k in keys])
            super()._put_evaluations(condition, keys, Y, status, message, seconds_per_row)

    with pytest.raises(AssertionError, match="^check_evaluations: "):
        check_store(lambda name, readonly=False: FirstWriteLost(tmp_path / f"{name}.db", readonly=readonly))


def test_design_key_depends_on_exact_values_and_fingerprint():
    x = np.array([0.1, 0.2])
    assert design_key("m", x) == design_key("m", x.copy())
    assert design_key("m", x) != design_key("m", np.nextafter(x, 1.0))
    assert design_key("m", x) != design_key("n", x)
    assert len(design_key("m", x)) == 24


def test_table_reads_evaluations_through_the_primary_key(tmp_path):
    with Store(tmp_path / "study.db") as store:
        store.put_designs("train", np.eye(3), ["a", "b", "c"])
        store.put_evaluations("c1", ["a", "b"], np.ones((2, 2)), ["ok", "failed"], ["", "x"], 1.0)
        plan = " ".join(r[-1] for r in store.conn.execute(
            "EXPLAIN QUERY PLAN SELECT e.status, e.y FROM designs LEFT JOIN evaluations AS e "
            "ON e.design = designs.key AND e.condition = ?", ("c1",)))
        assert "SEARCH e USING INDEX sqlite_autoindex_evaluations_1" in plan, plan
        for op in ("<", ">"):  # the two ranges of BaseStore.failures
            failed_plan = " ".join(r[-1] for r in store.conn.execute(
                f"EXPLAIN QUERY PLAN SELECT design FROM evaluations WHERE status {op} 'ok'"))
            assert "USING INDEX evaluations_status" in failed_plan, failed_plan
        counts_plan = " ".join(r[-1] for r in store.conn.execute(
            "EXPLAIN QUERY PLAN SELECT status, COUNT(*) FROM evaluations GROUP BY status"))
        assert "COVERING INDEX evaluations_status" in counts_plan, counts_plan


def test_backup_of_a_store_being_written_is_one_complete_file(tmp_path):
    rng = np.random.default_rng(0)
    with Store(tmp_path / "study.db") as store:
        store.put_designs("train", rng.random((50, 3)), [f"k{i}" for i in range(50)])
        for b in range(5):
            keys = [f"k{i}" for i in range(10 * b, 10 * b + 10)]
            store.put_evaluations("c", keys, rng.random((10, 2)), ["ok"] * 10, [""] * 10, 1.0)
        with Store(tmp_path / "study.db", readonly=True) as reader:
            reader.backup(tmp_path / "copy.db")
        store.put_evaluations("c2", ["k0"], [[1.0, 2.0]], ["ok"], [""], 1.0)  # after the copy: not in it
        assert not (tmp_path / "copy.db-wal").exists()
        with Store(tmp_path / "copy.db", readonly=True) as copy:
            assert len(copy.done()) == 50 and copy.designs().keys == store.designs().keys
            assert copy.conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)


def test_missing_readonly_store_is_a_store_error(tmp_path):
    with pytest.raises(StoreOpenError, match="no study database here yet"):
        Store(tmp_path / "study.db", readonly=True)


def test_a_closed_store_says_so(tmp_path):
    store = Store(tmp_path / "study.db")
    store.close()
    store.close()
    with pytest.raises(StoreError, match="closed"):
        store.done()


def test_a_foreign_sqlite_database_is_refused(tmp_path):
    path = tmp_path / "study.db"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE notes (text TEXT)")
    conn.close()
    for readonly in (False, True):
        with pytest.raises(StoreError, match="not a study database"):
            Store(path, readonly=readonly)


def test_a_store_without_the_status_index_reads_the_same(tmp_path):
    """A store written before the status index existed, opened read-only, answers every query."""
    path = tmp_path / "study.db"
    with Store(path) as store:
        store.put_designs("train", np.eye(3), ["a", "b", "c"])
        store.put_evaluations("c1", ["a", "b", "c"], np.ones((3, 1)), ["timeout", "ok", "failed"], ["t", "", "f"], 1.0)
        want = (store.failures(), store.last_failure(), store.status_counts(), store.table([("c1", 1)]).status)
    conn = sqlite3.connect(path)
    conn.execute("DROP INDEX evaluations_status")
    conn.close()
    with Store(path, readonly=True) as old:
        assert (old.failures(), old.last_failure(), old.status_counts(), old.table([("c1", 1)]).status) == want
    assert want[1] == ("c", "c1", "failed", "f") and [f.design for f in want[0]] == ["a", "c"]

