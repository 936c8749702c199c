"""The documentation: a broken reference fails the build, every public name has an API entry, one version.

The site itself is built by ``.ci/run`` (``python -m sphinx -W --keep-going -b html docs
build/docs/html``); these checks are the fast part of it that ``python -m pytest`` runs.
"""

from __future__ import annotations

import importlib
import re
import runpy
import sqlite3
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import apipages  # noqa: E402

sphinx_app = pytest.importorskip("sphinx.application", reason="the docs tools: pip install -e '.[docs]'")


def _conf() -> dict:
    """The settings of docs/conf.py, as Sphinx reads them."""
    return runpy.run_path(str(DOCS / "conf.py"))


def _build(tmp_path: Path, page: str) -> tuple[int, str]:
    """Build a one-page project with docs/conf.py's Markdown settings, warnings as errors; (status, warnings)."""
    import io

    conf = _conf()
    src = tmp_path / "src"
    src.mkdir(parents=True)
    settings = {key: conf[key] for key in ("myst_enable_extensions", "myst_heading_anchors", "suppress_warnings",
                                           "source_suffix", "root_doc")}
    (src / "conf.py").write_text("extensions = ['myst_parser']\n"
                                 + "".join(f"{k} = {v!r}\n" for k, v in settings.items()))
    (src / "index.md").write_text("# Index\n\n```{toctree}\nother\n```\n\n" + page)
    (src / "other.md").write_text("(other-label)=\n# Other\n\nThe other page.\n")
    warnings = io.StringIO()
    app = sphinx_app.Sphinx(str(src), str(src), str(tmp_path / "html"), str(tmp_path / "doctrees"), "html",
                            status=None, warning=warnings, warningiserror=True, keep_going=True)
    try:
        app.build()
    except Exception as exc:  # older Sphinx raises on the first warning even with keep_going
        return 1, warnings.getvalue() + str(exc)
    return app.statuscode, warnings.getvalue()


def test_a_broken_reference_fails_the_build(tmp_path):
    status, warnings = _build(tmp_path / "good", "See [the other page](other.md), {ref}`other-label`.\n")
    assert status == 0, warnings
    for broken in ("See [a missing page](missing.md).\n", "See {ref}`missing-label`.\n", "See {doc}`missing`.\n"):
        folder = tmp_path / f"bad{len(broken)}"
        status, warnings = _build(folder, broken)
        assert status != 0, broken
        assert "missing" in warnings, warnings


def test_every_public_name_has_an_api_entry_and_a_docstring():
    pages = apipages.pages()
    names = {p.name for p in pages}
    assert {"chassisopt", "chassisopt.surrogates", "chassisopt.report.query", "chassisopt.vehicle.powertrain"} <= names
    assert not any(part.startswith("_") for n in names for part in n.split("."))
    undocumented = [p.name for p in pages if not (importlib.import_module(p.name).__doc__ or "").strip()]
    assert not undocumented, undocumented
    exported = 0
    for page in pages:
        text = apipages._rst(page)
        assert f".. automodule:: {page.name}" in text
        for e in page.exports:
            exported += 1
            assert e.documented, f"{e.exported} has no docstring"
            if e.kind in ("class", "function"):
                assert e.target is not None and e.target.split(".")[0] == "chassisopt", e
                # described on its own module's page, or on the package's page when its module is private
                module = e.target.rpartition(".")[0] if e.target != e.exported else page.name
                while module not in names:
                    module = module.rpartition(".")[0]
                listed = f"~{e.target}" in text
                assert listed, (page.name, e.exported)
    assert exported > 150


def test_the_api_pages_are_written_for_every_public_module(tmp_path):
    written = apipages.write_pages(tmp_path)
    assert {p.stem for p in written} == {p.name for p in apipages.pages()}
    (tmp_path / "chassisopt.gone.rst").write_text("stale")
    apipages.write_pages(tmp_path)
    assert not (tmp_path / "chassisopt.gone.rst").exists()


def test_one_version_for_package_docs_changelog_and_store(tmp_path):
    import chassisopt
    from chassisopt.store import Store

    assert re.fullmatch(r"\d+\.\d+\.\d+", chassisopt.__version__)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" in project["project"]["dynamic"] and "version" not in project["project"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "chassisopt._version.__version__"}
    conf = _conf()
    assert conf["release"] == conf["version"] == chassisopt.__version__
    assert f"## [{chassisopt.__version__}]" in (ROOT / "CHANGELOG.md").read_text()
    with Store(tmp_path / "study.db") as store:
        assert store.get_meta("chassisopt_version") == chassisopt.__version__
    # a store created by another version keeps its creator's version and is refused by schema with its name
    with sqlite3.connect(tmp_path / "study.db") as conn:
        conn.execute("UPDATE meta SET value = '\"0.0.9\"' WHERE key = 'chassisopt_version'")
        conn.execute("UPDATE meta SET value = '99' WHERE key = 'schema'")
    conn.close()
    from chassisopt.errors import StoreError

    with pytest.raises(StoreError, match=r"written by chassisopt 0\.0\.9\), chassisopt " + re.escape(chassisopt.__version__)):
        with Store(tmp_path / "study.db"):
            pass


def test_escaping_leaves_literals_and_fixes_bars_and_trailing_underscores():
    assert apipages.escape_docstring_line("the |%err| of ``|x|`` and :func:`f_`") == \
        "the \\|%err\\| of ``|x|`` and :func:`f_`"
    assert apipages.escape_docstring_line("fitted: theta_, n_outputs_.") == "fitted: theta\\_, n_outputs\\_."
    assert apipages.escape_docstring_line("+----+----+") == "+----+----+"
