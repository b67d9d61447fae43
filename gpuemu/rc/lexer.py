"""Tokens of nvparse's ``!!RC1.0`` text (NVPARSE_FORMATS.md §2, lexical rules).

A register word with a component suffix (``tex0.rgb``, ``spare0.a``, ``col1.b``, ``out.rgb``)
is one token, so a free-standing ``.`` is always the dot-product operator, as in nvparse.
Whitespace is spaces, tabs and line breaks (:mod:`gpuemu.lang.text`); comments are
``/* ... */``, ``// ...`` and ``# ...``.
"""
from __future__ import annotations

import re

from ..diagnostics import DiagnosticSink
from ..lang.lexer import Rule, Token, TokenTable

__all__ = ["Token", "tokenize", "HEADER", "REGISTER_WORDS", "TABLE"]

HEADER = "!!RC1.0"
REGISTER_WORDS = frozenset({
    "col0", "col1", "tex0", "tex1", "tex2", "tex3", "spare0", "spare1", "fog",
    "const0", "const1", "zero", "one", "discard", "final_product", "color_sum", "out",
})
_WHITESPACE = " \t\r\n"

TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    Rule(None, r"/\*.*?\*/|//[^\r\n]*|\#[^\r\n]*", comment=True),
    Rule(None, r"/\*", error="unterminated /* comment", stop=True),
    Rule("num", r"[0-9]+(?:\.[0-9]*)?|\.[0-9]+"),
    # a word and its suffix; split below unless the word is a register
    Rule("word", r"[A-Za-z_][A-Za-z_0-9]*(?:\.[A-Za-z_][A-Za-z_0-9]*)?"),
    Rule("punct", r"[{}();,.*+=\-]"),
], eof="eof", invalid=lambda ch: f"unexpected character {ch!r}", flags=re.DOTALL)


def tokenize(text: str, sink: DiagnosticSink, comments: bool = False) -> list:
    """Split the text after the ``!!RC1.0`` header into tokens; errors go to ``sink``.

    ``comments``: keep comments as ``COMMENT`` tokens (for the formatter).

    Returns
    -------
    list of Token, ending with an ``eof`` token; empty if the header is missing.
    """
    if not text.startswith(HEADER):
        if text.lstrip().startswith(HEADER):
            sink.error(1, 1, "whitespace before the program header '!!RC1.0' is not allowed")
        else:
            sink.error(1, 1, "program must begin with the header '!!RC1.0'")
        return []
    # At the end of the last line (not after the final newline), so the caret has a line.
    raw = TABLE.tokenize(text, sink, len(HEADER), len(text.rstrip(_WHITESPACE)), comments)
    tokens = []
    for t in raw:
        dot = t.text.find(".") if t.kind == "word" else -1
        if dot < 0:
            tokens.append(t)
            continue
        word, suffix = t.text[:dot], t.text[dot + 1:]
        at, line, col = t.offset, t.line, t.column
        if word in REGISTER_WORDS:
            tokens.append(Token("word", word, at, t.end, line, col, suffix))
        else:
            # "a.b" where a is not a register: the parser sees word, '.', word.
            tokens.append(Token("word", word, at, at + dot, line, col))
            tokens.append(Token("punct", ".", at + dot, at + dot + 1, line, col + dot))
            tokens.append(Token("word", suffix, at + dot + 1, t.end, line, col + dot + 1))
    return tokens
