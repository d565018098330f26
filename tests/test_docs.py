"""The documentation speaks of the project: no tracker references, README snippets that compile."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: A reference to a numbered tracker issue ("issue 7", "Issue 12's", "the issue-7 probe"), which
#: means nothing to a reader of the code, configs or documents on their own.
ISSUE_REFERENCE = re.compile(r"issue[ -]?[0-9]", re.IGNORECASE)
#: What is scanned: the README, the documents, the package (code and configs), scripts and examples.
SCANNED = ("README.md", "docs", "dlam", "scripts", "examples")

PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```", re.MULTILINE | re.DOTALL)


def _text_files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted(
        p for p in path.rglob("*") if p.is_file() and "__pycache__" not in p.relative_to(ROOT).parts
    )


def issue_references(paths: list[Path]) -> list[str]:
    """``path:line: text`` of every line of the text files under ``paths`` that cites an issue."""
    hits = []
    for path in paths:
        for file in _text_files(path):
            try:
                text = file.read_text(encoding="utf-8")
            except (UnicodeDecodeError, OSError):
                continue  # binary (images, weights)
            for number, line in enumerate(text.splitlines(), 1):
                if ISSUE_REFERENCE.search(line):
                    hits.append(f"{file.relative_to(ROOT)}:{number}: {line.strip()}")
    return hits


@pytest.mark.parametrize("name", SCANNED)
def test_no_issue_references(name: str) -> None:
    path = ROOT / name
    if not path.exists():
        pytest.skip(f"{name} is not in this checkout")
    hits = issue_references([path])
    assert not hits, "say what the issue meant in the project's own terms:\n" + "\n".join(hits)


def test_issue_reference_pattern() -> None:
    for cited in ("issue 7", "Issue 12's acceptance", "(ISSUE7)", "the issue-7 probes"):
        assert ISSUE_REFERENCE.search(cited)
    for plain in ("an issue with the codec", "known issues", "issue #"):
        assert not ISSUE_REFERENCE.search(plain)


def test_readme_python_snippets_compile() -> None:
    blocks = PYTHON_BLOCK.findall(README.read_text(encoding="utf-8"))
    assert blocks, "the README has python snippets"
    for index, block in enumerate(blocks):
        compile(block, f"README.md python block {index}", "exec")
