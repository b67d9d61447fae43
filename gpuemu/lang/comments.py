"""Comments of a program text carried over to its formatted form.

The IR has no comments, but its nodes carry their source positions, so each formatter
describes its output as lines tagged with the source line they come from
(:data:`FormattedLine`), and :func:`weave` puts every comment of the original text back:

* a comment after code on its line stays at the end of the output line of that code (the last
  output line from a source line at or before it);
* a comment on a line of its own goes before the first output line that comes from a later
  source line (at the end when there is none), indented like that line.

An output line without a source line (``EndPass;``, ``}``, ``END``, a declaration) takes the
line of the next source token that is its first word, between the output lines around it with
source lines; if there is none, the line of the output line before it. Lines are kept in
output order (a line from an earlier source line than the one before it counts as coming from
the same line as that one).
"""
from __future__ import annotations

import bisect
import re

from ..lang.text import LINE_BREAK

__all__ = ["weave", "FormattedLine"]

#: One line of formatter output: its text and the 1-based source line it comes from (or None).
FormattedLine = tuple

_FIRST_WORD = re.compile(r"\s*([A-Za-z_$!][A-Za-z0-9_$.!]*|\S)")


def _anchors(lines, code) -> list:
    """The source line each output line counts as coming from (non-decreasing)."""
    n = len(lines)
    next_known = [None] * n
    known = None
    for k in range(n - 1, -1, -1):
        next_known[k] = known
        if lines[k][1] is not None:
            known = lines[k][1]
    code_lines = [t.line for t in code]
    anchors = []
    at = 0
    ti = 0                      # first code token not used yet
    missing: dict = {}          # word -> the limit it was not found before
    for k, (text, line) in enumerate(lines):
        if line is not None:
            at = max(at, line)
            ti = max(ti, bisect.bisect_left(code_lines, at))
        else:
            m = _FIRST_WORD.match(text)
            word = m.group(1) if m else ""
            limit = next_known[k]
            if word and missing.get(word) != (ti, limit):
                end = len(code) if limit is None else bisect.bisect_right(code_lines, limit)
                j = next((j for j in range(ti, end) if code[j].text == word), None)
                if j is None:
                    missing[word] = (ti, limit)
                else:
                    at = max(at, code[j].line)
                    ti = j + 1
        anchors.append(at)
    return anchors


def weave(lines, tokens, comment_kind: str = "comment") -> str:
    """The formatted text with the comments of ``tokens`` put back.

    Parameters
    ----------
    lines : list of (str, int or None)
        The formatter's output lines and their source lines.
    tokens : list of gpuemu.lang.lexer.Token
        Every token of the original text, comments included (kind ``comment_kind``).

    Returns
    -------
    str
        Newline-terminated text.
    """
    code = [t for t in tokens if t.kind != comment_kind and t.text]
    anchors = _anchors(lines, code)
    texts = [text for text, _ in lines]
    before: dict = {}          # output index -> own-line comments to put before it
    after_all = []
    last_code_line = None
    for tok in tokens:
        if tok.kind != comment_kind:
            if tok.text:
                last_code_line = tok.line
            continue
        comment = "\n".join(LINE_BREAK.split(tok.text.rstrip()))
        if last_code_line == tok.line:
            k = bisect.bisect_right(anchors, tok.line) - 1
            if k >= 0:
                texts[k] = f"{texts[k]} {comment}"
                continue
        k = bisect.bisect_right(anchors, tok.line)
        if k == len(texts):
            after_all.append(comment)
        else:
            before.setdefault(k, []).append(comment)
    out = []
    for k, text in enumerate(texts):
        indent = text[: len(text) - len(text.lstrip(" \t"))]
        out.extend(indent + c for c in before.get(k, ()))
        out.append(text)
    out.extend(after_all)
    return "\n".join(out) + "\n"
