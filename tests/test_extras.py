"""A command that needs an extra says in one line which one to install (exit 2, no traceback)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

_WITHOUT = """
import sys
sys.path.insert(0, {src!r})
for name in {missing!r}:
    sys.modules[name] = None  # what an install without the extra looks like to an import
from chassisopt.cli import app
app({argv!r})
"""


def _run_without(missing: list[str], argv: list[str]) -> subprocess.CompletedProcess:
    code = textwrap.dedent(_WITHOUT).format(src=str(SRC), missing=missing, argv=argv)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("missing", [["dash"], ["werkzeug"]])
def test_dashboard_without_its_extra_names_it_in_one_line(tmp_path, missing):
    out = _run_without(missing, ["dashboard", str(tmp_path)])
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    # a module of the extra that imports the missing one is missing too (dash without werkzeug)
    assert lines[0].startswith("error: dashboard: needs the 'dashboard' extra (")
    assert lines[0].endswith(" not installed): pip install 'chassisopt[dashboard]'")
    assert all(name in lines[0] for name in missing)


def test_excel_export_without_its_extra_names_it_in_one_line(tmp_path):
    from conftest import small_quarter_car_text, write_study

    file = write_study(tmp_path, small_quarter_car_text("qc-excel"))
    out = _run_without(["openpyxl"], ["export", str(file), "--all", "--format", "xlsx"])
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines() == [
        "error: export --format xlsx: needs the 'excel' extra (openpyxl not installed): pip install "
        "'chassisopt[excel]'"]
