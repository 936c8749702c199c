"""Results an engineer looks at: the HTML report, static figures, exports and the chosen design.

Modules
-------
query
    the read-only query layer: plain functions over an open study returning DataFrames and
    JSON-able dicts (the report and the dashboard both read through it)
figures
    interactive plotly figures, one function per figure
static
    the same figures with matplotlib, saved as PNG and PDF
export
    tables as CSV / Parquet (Excel with openpyxl) and the chosen design as a design file
html
    the self-contained HTML report and :func:`write_report`

From a notebook::

    from chassisopt.report import open_study, figures, query
    with open_study("studies/qc") as r:
        figures.pareto_figure(r, *query.objective_pairs(r)[0]).show()
        print(query.improvement(r))

The layout comparison hook: a module that compares layouts calls
:func:`register_section` with a function ``reader -> Section | None``; a module
``chassisopt.compare`` that defines ``report_section`` is registered on import
of this package.
"""

from __future__ import annotations

import importlib

from . import export, figures, query, static
from .export import export_tables, write_design_file
from .html import ReportFiles, Section, register_section, report_html, write_report
from .query import StudyReader, open_study

__all__ = ["query", "figures", "static", "export", "StudyReader", "open_study", "write_report", "report_html",
           "ReportFiles", "Section", "register_section", "export_tables", "write_design_file"]


def _register_layout_comparison() -> None:
    try:
        compare = importlib.import_module("chassisopt.compare")
    except ModuleNotFoundError as exc:
        if exc.name != "chassisopt.compare":
            raise
        return
    provider = getattr(compare, "report_section", None)
    if provider is not None:
        register_section(provider)


_register_layout_comparison()
