"""Every ```python block of README.md and docs/*.md runs as it stands.

A block that cannot run on its own (an API overview whose names stand for the caller's data,
a module of a package) is marked by an HTML comment on the line before it,
``<!-- not-tested: reason -->``; an unmarked block that fails is a failing test.
"""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARK = re.compile(r"^<!--\s*not-tested:\s*(\S.*?)\s*-->\s*$")


def python_blocks(text: str, name: str):
    """``(name:line, code, reason)`` per ```python block; ``reason`` is the not-tested mark's
    text, or None for a block that must run."""
    lines = text.splitlines()
    out = []
    i = 0
    while i < len(lines):
        if lines[i].strip() == "```python":
            start = i
            j = i + 1
            while j < len(lines) and lines[j].strip() != "```":
                j += 1
            if j == len(lines):
                raise ValueError(f"{name}:{start + 1}: unterminated ```python block")
            k = start - 1
            while k >= 0 and not lines[k].strip():
                k -= 1
            m = MARK.match(lines[k].strip()) if k >= 0 else None
            out.append((f"{name}:{start + 1}", "\n".join(lines[start + 1:j]) + "\n",
                        m.group(1) if m else None))
            i = j
        i += 1
    return out


def run_block(where: str, code: str) -> None:
    exec(compile(code, where, "exec"), {"__name__": "__doc_snippet__"})


BLOCKS = [b for p in DOCS for b in python_blocks(p.read_text(encoding="utf-8"),
                                                 str(p.relative_to(ROOT)))]


@pytest.mark.parametrize("where, code, reason", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_doc_snippet_runs(where, code, reason, tmp_path, monkeypatch):
    if reason is not None:
        pytest.skip(f"marked not-tested: {reason}")
    monkeypatch.chdir(tmp_path)            # snippets may write files (celproj.png, ...)
    run_block(where, code)


def test_there_are_snippets_and_most_run():
    assert any(w.startswith("README.md:") and r is None for w, _, r in BLOCKS)
    assert sum(r is None for _, _, r in BLOCKS) > sum(r is not None for _, _, r in BLOCKS)


def test_an_unmarked_broken_snippet_fails_and_a_marked_one_is_skipped():
    text = ("intro\n\n```python\nx = undefined_name\n```\n\n"
            "<!-- not-tested: overview -->\n```python\ny = other_undefined\n```\n"
            "<!-- a plain comment -->\n```python\nz = 1 / 0\n```\n")
    blocks = python_blocks(text, "fake.md")
    assert [(w, r) for w, _, r in blocks] == [("fake.md:3", None), ("fake.md:8", "overview"),
                                              ("fake.md:12", None)]
    with pytest.raises(NameError, match="undefined_name"):
        run_block(*blocks[0][:2])
    with pytest.raises(ZeroDivisionError):
        run_block(*blocks[2][:2])
    with pytest.raises(ValueError, match="unterminated"):
        python_blocks("```python\nx = 1\n", "cut.md")
