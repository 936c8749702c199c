"""A study opened for reading: the reader every query takes, and which stage results are current.

:class:`StudyReader` opens the study database read-only (SQLite WAL), so it never
blocks a running ``chassisopt run``; it hands out each finished, up-to-date stage's
typed record (:mod:`chassisopt.records`) and caches what it read until
:meth:`StudyReader.refresh`.
"""

from __future__ import annotations

from pathlib import Path
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from ..records import record_class
from ..store import Store
from ..study import Study

__all__ = ["StudyReader", "open_study", "is_current", "STAGE_LABELS"]

T = TypeVar("T")

#: what each stage gives, in words, for the "what is missing" notes
STAGE_LABELS = {
    "doe": "design of experiments",
    "simulate": "exact simulations",
    "reduce": "Spearman reduction",
    "fit": "surrogate fit and validation",
    "infill": "infill rounds (exact runs added where the front is uncertain)",
    "search": "search on the surrogates (surrogate Pareto front)",
    "robust": "robustness check",
    "verify": "verification by the exact model",
    "decide": "improvement table and chosen design",
}


class StudyReader:
    """A study opened for reading: its file, its model, and its database read-only.

    Parameters
    ----------
    study : Study
        An opened study (:meth:`chassisopt.Study.open`).

    Notes
    -----
    Results are cached per reader; :meth:`refresh` forgets them (a dashboard
    watching a running study calls it on each poll).
    """

    def __init__(self, study: Study) -> None:
        self.study = study
        self.store = Store(study.db_path, readonly=True)
        self._cache: dict[str, object] = {}

    # -- plumbing ------------------------------------------------------------------
    def close(self) -> None:
        self.store.close()

    def __enter__(self) -> "StudyReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def cached(self, key: str, compute: Callable[[], T]) -> T:
        """``compute()``, computed once per reader (until :meth:`refresh`) under *key*."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]  # type: ignore[return-value]

    def refresh(self) -> None:
        """Forget cached results (read the store again on the next query)."""
        self._cache.clear()

    @property
    def model(self):
        return self.study.model

    @property
    def space(self):
        return self.study.space

    def stage(self, name: str) -> tuple[str, dict] | None:
        """``(status, info)`` of a stage as stored, or None."""
        return self.store.stage(name)

    def done(self, name: str) -> dict | None:
        """The stored info of a finished, up-to-date stage; None otherwise (see :func:`missing`)."""
        key = f"done:{name}"
        if key not in self._cache:
            st = self.store.stage(name)
            ok = st is not None and st[0] == "done" and is_current(self, name, st[1])
            self._cache[key] = st[1] if ok else None
        return self._cache[key]  # type: ignore[return-value]

    def record(self, name: str) -> Any:
        """The typed record (:mod:`chassisopt.records`) of a finished, up-to-date stage, with its arrays;
        None otherwise (see :func:`missing`)."""
        key = f"record:{name}"
        if key not in self._cache:
            info = self.done(name)
            cls = record_class(name)
            arrays = self.artifact(name) if cls.ARRAYS else None
            self._cache[key] = None if info is None or (cls.ARRAYS and arrays is None) else \
                cls.from_record(info, arrays)
        return self._cache[key]

    def artifact(self, name: str) -> dict[str, np.ndarray] | None:
        """The arrays of ``artifacts/<name>.npz`` (a dict), or None when absent."""
        key = f"npz:{name}"
        if key not in self._cache:
            path = self.study.artifacts / f"{name}.npz"
            if path.exists():
                with np.load(path) as z:
                    self._cache[key] = {k: z[k] for k in z.files}
            else:
                self._cache[key] = None
        return self._cache[key]  # type: ignore[return-value]

    def table(self, role: str | None = None):
        """``(roles, keys, X, Y, status, message)`` of the exact runs (see :meth:`Store.table`)."""
        key = f"table:{role}"
        if key not in self._cache:
            self._cache[key] = self.store.table([(c.name, len(c.indexes)) for c in self.model.conditions], role)
        return self._cache[key]

    def outputs(self) -> tuple[str, ...]:
        """Indexes the surrogates predict (kept objectives and constrained indexes), as the search stored them."""
        rec = self.record("search") or self.record("fit")
        if rec is not None:
            return tuple(rec.outputs)
        return self.study.surrogate_outputs(self.store)

    def kept_objectives(self):
        return self.study.kept_objectives(self.store)

    def units(self) -> dict[str, str]:
        units = {f: i.unit for f, i in self.model.indexes}
        units.update({v.name: v.unit for v in self.space})
        return units


def open_study(path: str | Path) -> StudyReader:
    """Open a study file or folder for reading (use as a context manager); its folder's own code is
    never imported (:class:`chassisopt.study.build.DeferredCode`).

    Raises
    ------
    StudyFileError
        The study file is missing or invalid.
    StoreError
        The study has no database yet.
    """

    return StudyReader(Study.open(path, execute=False))


def is_current(r: StudyReader, name: str, info: dict) -> bool:
    """A finished stage is current when its inputs equal what the study file asks now."""
    if name in ("doe", "simulate"):
        return r.store.get_meta("digest") == r.study.digest()
    try:
        return info.get("digest") == r.study.stage_digest(r.store, name)
    except (KeyError, TypeError):
        return False


# -- set-up ---------------------------------------------------------------------------
