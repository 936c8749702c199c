"""The README's Python examples run as written."""

from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks(text: str, section: str) -> list[str]:
    start = text.index(section)
    end = text.index("\n## ", start + len(section))
    blocks, i = [], start
    while (i := text.find("```python", i, end)) != -1:
        j = text.index("```", i + 9)
        blocks.append(text[i + 9:j])
        i = j + 3
    return blocks


def test_from_python_examples_run(capsys):
    blocks = _python_blocks(README.read_text(), "## From Python")
    assert len(blocks) == 2
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "Mean ABS Err." in out and "better than the reference in" in out and "cleat_30.body_acc_pp" in out
