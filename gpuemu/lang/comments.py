"""Comments of a program text carried over to its formatted form.

The IR has no comments, but its nodes carry their source positions, so each formatter
describes its output as lines tagged with the source line they come from
(:data:`FormattedLine`), and :func:`weave` puts every comment of the original text back:

* a comment after code on its line stays at the end of the output line of that code (the last
  output line from a source line at or before it);
* a comment on a line of its own goes before the first output line that comes from a later
  source line (at the end when there is none), indented like that line.

Output lines without a source line (an ``END``, a generated declaration) count as coming from
the line of the output line before them, and so does a line from an earlier source line than
the one before it (a formatter writes some statements in its own order).
"""
from __future__ import annotations

import bisect

from ..lang.text import LINE_BREAK

__all__ = ["weave", "FormattedLine"]

#: One line of formatter output: its text and the 1-based source line it comes from (or None).
FormattedLine = tuple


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
    anchors = []
    at = 0
    for _, line in lines:
        if line is not None:
            at = max(at, line)
        anchors.append(at)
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
