"""The README's first screen and its example, and the user guide's Python examples, run as written."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
GUIDE = ROOT / "docs" / "guide"

#: the two commands of the first screen: install and run the demo; install the tests and run them
FIRST_SCREEN = (
    "python3 -m venv .venv && . .venv/bin/activate && pip install . && chassisopt demo",
    "python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[test]' && python -m pytest",
)


def _python_blocks(text: str, section: str) -> list[str]:
    """The ```python blocks of the section of *text* that starts at *section*, up to the next ``## `` heading."""
    start = text.index(section)
    end = text.find("\n## ", start + len(section))
    end = len(text) if end == -1 else end
    blocks, i = [], start
    while (i := text.find("```python", i, end)) != -1:
        j = text.index("```", i + 9)
        blocks.append(text[i + 9:j])
        i = j + 3
    return blocks


def guide_page(name: str) -> str:
    """The text of the user guide's page ``docs/guide/<name>.md``."""
    return (GUIDE / f"{name}.md").read_text(encoding="utf-8")


def test_readme_is_one_screen_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    # the two commands come first, each alone in its block, before any other section
    blocks = re.findall(r"```bash\n(.*?)\n```", text[:text.index("\n## ")], re.S)
    assert tuple(blocks[:2]) == FIRST_SCREEN
    promise = " ".join(text[:text.index("\n## ")].split())
    for words in ("runs the demo study in a fresh folder `chassisopt-demo/`", "through every stage of the method to the report",
                  "runs the test suite", "`chassisopt demo --model quarter_car` runs the quarter-car demo"):
        assert words in promise, words
    assert "![" in text and "docs/images/readme_pareto.png" in text


def test_readme_links_resolve():
    text = README.read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [link for link in links if not link.startswith(("http://", "https://"))]
    assert len(local) >= 15
    missing = [link for link in local if not (ROOT / link).exists()]
    assert not missing, missing


def test_readme_example_runs(tmp_path, monkeypatch, capsys):
    (code,) = _python_blocks(README.read_text(encoding="utf-8"), "## A study in ten lines")
    assert len(code.strip().splitlines()) <= 11
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "cleat_30.body_acc_pp" in out and "objective" in out and ("better" in out or "worse" in out)
    assert (tmp_path / "qc" / "study.db").exists()


def test_from_python_examples_run(capsys):
    blocks = _python_blocks(guide_page("python"), "# From Python")
    assert len(blocks) == 2
    for code in blocks:
        exec(compile(code, "docs/guide/python.md", "exec"), {})
    out = capsys.readouterr().out
    assert "Mean ABS Err." in out and "better than the reference in" in out and "cleat_30.body_acc_pp" in out
