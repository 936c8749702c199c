"""Conformance kit: the checks every :class:`~chassisopt.store.base.BaseStore` backend must pass.

Like Optuna's storage tests: each check takes a factory and raises
:class:`AssertionError` naming what failed. The factory opens a store by name,
``factory(name, readonly=False)``; the same name opens the same store again
(to check what survives a close, and what a reader sees), each check uses names
of its own. A backend is conformant when it passes::

    from chassisopt.store import Store
    from chassisopt.store.testing import check_store
    check_store(lambda name, readonly=False: Store(tmp / f"{name}.db", readonly=readonly))
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import StoreError
from .base import (
    BaseStore,
    Designs,
    EvaluationRow,
    FailureRow,
    StageRecord,
    Table,
    join_table,
)

__all__ = ["check_store", "CHECKS", "StoreFactory"]

StoreFactory = Callable[..., BaseStore]

# values whose float64 bits a JSON or text round trip must keep
_TRICKY = np.array([0.1, 1.0 / 3.0, -2.5e-300, 1.7976931348623157e308, 5e-324, 123456789.123456789])


def _raises(fn: Callable[[], object], what: str) -> None:
    try:
        fn()
    except StoreError:
        return
    raise AssertionError(f"{what}: expected a StoreError")


def check_meta(factory: StoreFactory) -> None:
    """Meta values round-trip through JSON; a missing key gives the default; set_meta replaces."""
    with factory("meta") as store:
        assert store.get_meta("absent") is None, "get_meta: a missing key must give None"
        assert store.get_meta("absent", 7) == 7, "get_meta: a missing key must give the default"
        store.set_meta(digest="abc", sizes=[1, 2, 3], nested={"a": [1.5, None]}, flag=True)
        store.set_meta(digest="def")
        assert store.get_meta("digest") == "def", "set_meta must replace an existing key"
        assert store.get_meta("sizes") == [1, 2, 3], "set_meta: a list must round-trip"
        assert store.get_meta("nested") == {"a": [1.5, None]}, "set_meta: a dict must round-trip"
        assert store.get_meta("flag") is True, "set_meta: a boolean must round-trip"


def check_designs(factory: StoreFactory) -> None:
    """Designs come back per role in ROLE_ORDER then role name, positions in order, values exact."""
    rng = np.random.default_rng(1)
    with factory("designs") as store:
        empty = store.designs()
        assert isinstance(empty, Designs) and empty.keys == [] and empty.X.shape[0] == 0, \
            "designs: an empty store must give no designs"
        X = {r: rng.random((n, 3)) for r, n in (("verify", 2), ("validation", 3), ("train", 5), ("reference", 1))}
        X["train"][0] = _TRICKY[:3]
        X["train"][1] = _TRICKY[3:]
        for role in ("verify", "validation", "train", "reference"):  # stored out of order on purpose
            store.put_designs(role, X[role], [f"{role}{i}" for i in range(len(X[role]))])
        got = store.designs()
        order = ["reference", "train", "validation", "verify"]
        assert got.roles == [r for r in order for _ in range(len(X[r]))], f"designs: role order {got.roles}"
        assert got.keys == [f"{r}{i}" for r in order for i in range(len(X[r]))], "designs: position order"
        assert np.array_equal(got.X, np.vstack([X[r] for r in order])), "designs: X must round-trip exactly"
        assert got[1] == got.keys, "designs: must be a tuple (roles, keys, X)"
        train = store.designs("train")
        assert train.roles == ["train"] * 5 and np.array_equal(train.X, X["train"]), "designs(role): one role"
        store.put_designs("train", X["train"][:2], ["n0", "n1"])
        assert store.designs("train").keys == ["n0", "n1"], "put_designs must replace the role whole"
        assert store.designs("validation").keys == ["validation0", "validation1", "validation2"], \
            "put_designs must leave the other roles"


def check_evaluations(factory: StoreFactory) -> None:
    """A batch is stored whole; the first stored row wins; order, filters and failures as stored."""
    with factory("evaluations") as store:
        assert store.last_failure() is None and store.failures() == [], "no failure stored yet"
        assert store.status_counts() == {} and store.done() == set(), "an empty store counts nothing"
        Y = np.array([[1.0, 2.0], [np.nan, np.nan], [_TRICKY[0], np.inf]])
        store.put_evaluations("c1", ["a", "b", "c"], Y, ["ok", "failed", "ok"], ["", "diverged at 1.2 s", ""], 3.0)
        store.put_evaluations("c2", ["a"], [[5.0]], ["timeout"], ["over 5 s"], 5.0)
        store.put_evaluations("c1", ["a", "d"], [[9.0, 9.0], [3.0, 4.0]], ["ok", "ok"], ["", ""], 1.0)
        assert store.done() == {("a", "c1"), ("b", "c1"), ("c", "c1"), ("a", "c2"), ("d", "c1")}, \
            "done: every stored (design, condition)"
        rows = store.evaluations()
        assert all(isinstance(r, EvaluationRow) for r in rows), "evaluations: rows must be EvaluationRow"
        assert [(r.design, r.condition) for r in rows] == [("a", "c1"), ("b", "c1"), ("c", "c1"), ("a", "c2"),
                                                           ("d", "c1")], "evaluations: stored order"
        assert rows[0].y == [1.0, 2.0], "put_evaluations: a stored row must not be overwritten"
        assert math.isnan(rows[1].y[0]) and rows[2].y[0] == _TRICKY[0] and math.isnan(rows[2].y[1]), \
            "evaluations: values exact, non-finite as NaN"
        assert rows[1].message == "diverged at 1.2 s", "evaluations: the message must round-trip"
        assert [r.design for r in store.evaluations("c2")] == ["a"], "evaluations(condition): one condition"
        assert store.status_counts() == {"ok": 3, "failed": 1, "timeout": 1}, "status_counts"
        assert store.failures() == [FailureRow("b", "c1", "failed", "diverged at 1.2 s"),
                                    FailureRow("a", "c2", "timeout", "over 5 s")], "failures: stored order"
        assert store.last_failure() == FailureRow("a", "c2", "timeout", "over 5 s"), "last_failure"
        store.put_evaluations("c3", [], np.empty((0, 2)), [], [], 0.0)
        assert len(store.evaluations()) == 5, "put_evaluations: an empty batch stores nothing"
        assert store.forget_failures(("failed",)) == [FailureRow("b", "c1", "failed", "diverged at 1.2 s")], \
            "forget_failures: returns the rows it removed"
        assert ("b", "c1") not in store.done() and store.status_counts() == {"ok": 3, "timeout": 1}, \
            "forget_failures: only the rows of the statuses named"
        store.put_evaluations("c1", ["b"], [[7.0, 8.0]], ["ok"], [""], 1.0)
        assert store.evaluations()[-1] == EvaluationRow("b", "c1", "ok", "", [7.0, 8.0]), \
            "forget_failures: a forgotten row can be stored again"


def check_table(factory: StoreFactory) -> None:
    """table() equals the reference join on designs with pending, failed, shared and foreign rows."""
    rng = np.random.default_rng(7)
    layout = [("c1", 2), ("c2", 3), ("c3", 0), ("c4", 1)]
    with factory("table") as store:
        keys = [f"k{i}" for i in range(60)]
        store.put_designs("train", rng.random((40, 2)), keys[:40])
        store.put_designs("validation", rng.random((15, 2)), keys[40:55])
        store.put_designs("reference", rng.random((1, 2)), [keys[3]])  # a key shared by two roles
        for name, k in layout + [("other", 2)]:  # "other" is not in the layout: ignored
            chosen = [kk for kk in keys if rng.random() < 0.85]  # keys[55:] are evaluated but not designs
            status = [str(s) for s in rng.choice(["ok"] * 8 + ["failed", "timeout"], len(chosen))]
            for part in np.array_split(np.arange(len(chosen)), 3):
                store.put_evaluations(name, [chosen[i] for i in part], rng.random((len(part), k)),
                                      [status[i] for i in part], [f"{name} row {i}" for i in part], 1.0)
        evaluations = store.evaluations()
        for role in (None, "train", "validation", "reference", "verify"):
            got = store.table(layout, role)
            want = join_table(store.designs(role), evaluations, layout)
            assert isinstance(got, Table), "table: must return a Table"
            assert got.roles == want.roles and got.keys == want.keys, f"table({role}): designs"
            assert np.array_equal(got.X, want.X), f"table({role}): X"
            assert got.Y.shape == want.Y.shape and np.array_equal(got.Y, want.Y, equal_nan=True), f"table({role}): Y"
            assert got.status == want.status, f"table({role}): status"
            assert got.message == want.message, f"table({role}): message"
        statuses = set(store.table(layout).status)
        assert {"ok", "pending", "failed"} <= statuses, f"check_table: the data must cover every case ({statuses})"
        _raises(lambda: store.table(), "table() without a layout and none recorded")
        store.set_meta(conditions=[list(c) for c in layout])
        assert store.table().status == store.table(layout).status, "table(): the layout recorded in meta"


def check_stages(factory: StoreFactory) -> None:
    """Stage records round-trip, replace the previous one and list oldest first."""
    with factory("stages") as store:
        assert store.stage("fit") is None and store.stage_updated("fit") is None, "stage: none yet"
        store.set_stage("doe", "done", train=5)
        store.set_stage("simulate", "running", total=10)
        store.set_stage("simulate", "done", total=10, n_ok=9, n_failed=1)
        got = store.stage("simulate")
        assert isinstance(got, StageRecord) and got == ("done", {"total": 10, "n_ok": 9, "n_failed": 1}), \
            f"stage: the last record, got {got}"
        status, info = got
        assert status == got[0] == got.status and info == got[1] == got.info, "stage: a (status, info) tuple"
        assert list(store.stages().items()) == [("doe", "done"), ("simulate", "done")], "stages: oldest first"
        updated = store.stage_updated("simulate")
        assert updated is not None and updated >= store.stage_updated("doe"), "stage_updated"


def check_reopen(factory: StoreFactory) -> None:
    """What a write returned is there for a reader while the writer is open, and after it closed."""
    with factory("reopen") as store:
        store.put_designs("train", np.eye(2), ["a", "b"])
        store.put_evaluations("c", ["a"], [[1.5]], ["ok"], [""], 1.0)
        store.set_stage("simulate", "running", total=2)
        with factory("reopen", readonly=True) as reader:
            assert reader.done() == {("a", "c")}, "a reader must see what the open writer committed"
            assert reader.stage("simulate") == ("running", {"total": 2}), "a reader must see stage records"
    with factory("reopen") as again:
        assert again.designs().keys == ["a", "b"] and again.evaluations()[0].y == [1.5], \
            "a reopened store must hold what was written"


def check_readonly(factory: StoreFactory) -> None:
    """A read-only store reads everything and refuses every write with a StoreError."""
    with factory("readonly") as store:
        store.put_designs("train", np.eye(2), ["a", "b"])
        store.set_meta(digest="x")
    with factory("readonly", readonly=True) as reader:
        assert reader.readonly and reader.get_meta("digest") == "x", "readonly: reads"
        _raises(lambda: reader.set_meta(digest="y"), "readonly set_meta")
        _raises(lambda: reader.put_designs("train", np.eye(2), ["c", "d"]), "readonly put_designs")
        _raises(lambda: reader.put_evaluations("c", ["a"], [[1.0]], ["ok"], [""], 1.0), "readonly put_evaluations")
        _raises(lambda: reader.set_stage("doe", "done"), "readonly set_stage")
    with factory("readonly", readonly=True) as reader:
        assert reader.get_meta("digest") == "x" and reader.designs().keys == ["a", "b"], "readonly: changed nothing"


def check_bad_arguments(factory: StoreFactory) -> None:
    """Inconsistent arguments are a StoreError, and store nothing."""
    with factory("arguments") as store:
        _raises(lambda: store.put_designs("train", np.eye(2), ["a"]), "put_designs: 1 key for 2 designs")
        _raises(lambda: store.put_designs("train", np.ones(3), ["a", "b", "c"]), "put_designs: X of one dimension")
        _raises(lambda: store.put_designs("", np.eye(2), ["a", "b"]), "put_designs: empty role")
        _raises(lambda: store.put_evaluations("c", ["a", "b"], [[1.0]], ["ok", "ok"], ["", ""], 1.0),
                "put_evaluations: 1 row of Y for 2 keys")
        _raises(lambda: store.put_evaluations("c", ["a"], [[1.0]], ["ok", "ok"], [""], 1.0),
                "put_evaluations: 2 statuses for 1 key")
        _raises(lambda: store.put_evaluations("c", ["a"], [[1.0]], ["ok"], [""], -1.0),
                "put_evaluations: negative seconds")
        _raises(lambda: store.set_stage("", "done"), "set_stage: empty name")
        _raises(lambda: store.table([("c", -1)]), "table: negative index count")
        assert store.designs().keys == [] and store.done() == set(), "a refused write must store nothing"


def check_backup(factory: StoreFactory) -> None:
    """backup writes a new file and refuses to overwrite one."""
    with factory("backup") as store, tempfile.TemporaryDirectory() as tmp:
        store.put_designs("train", np.eye(2), ["a", "b"])
        dest = Path(tmp) / "copy"
        assert store.backup(dest) == dest and dest.exists(), "backup: writes dest"
        _raises(lambda: store.backup(dest), "backup onto an existing file")
        _raises(lambda: store.backup(Path(tmp) / "missing" / "copy"), "backup into a missing folder")


CHECKS: tuple[Callable[[StoreFactory], None], ...] = (
    check_meta, check_designs, check_evaluations, check_table, check_stages, check_reopen, check_readonly,
    check_bad_arguments, check_backup,
)


def check_store(factory: StoreFactory) -> None:
    """Run every check of :data:`CHECKS` on a backend.

    Parameters
    ----------
    factory : callable ``(name, readonly=False) -> BaseStore``
        Opens the store called ``name`` (creating it when writing); the same name
        opens the same store.

    Raises
    ------
    AssertionError
        Naming the first check that fails and why.
    """
    for check in CHECKS:
        try:
            check(factory)
        except AssertionError as exc:
            raise AssertionError(f"{check.__name__}: {exc}") from exc
