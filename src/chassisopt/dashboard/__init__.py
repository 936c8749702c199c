"""The browser dashboard: set up, monitor and explore a study (``chassisopt dashboard STUDY``).

Built with Plotly Dash (the optional extra ``chassisopt[dashboard]``) on the
read-only query layer the report uses (:mod:`chassisopt.report.query`, with the
few more queries of :mod:`chassisopt.dashboard.queries`).

Modules
-------
queries    read-only queries: monitor snapshot, every candidate's predictions, threshold counts, brushing
state      what the callbacks share: per-thread read-only readers, cached Explore data
app        the pages (Monitor, Explore, Set up) and their callbacks, as plain functions
studyform  the Set up form: study file <-> form values, checked like ``chassisopt validate``
security   the token and Host-header guard (WSGI middleware)
server     :func:`build` (the guarded app) and :func:`serve`
"""

from __future__ import annotations

from .server import Dashboard, build, serve

__all__ = ["Dashboard", "build", "serve"]
