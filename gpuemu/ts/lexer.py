"""Tokens of the nvparse ``!!TS1.0`` texture shader text (NVPARSE_FORMATS.md section 1).

Comments are ``/* ... */``, ``// ...`` and ``# ...`` (a line comment ends at a line break of
:mod:`gpuemu.lang.text`); whitespace is spaces, tabs and line breaks. Tokens are ``( ) ; ,``,
float literals ``[+-]?digits[.digits]`` / ``[+-]?.digits`` (ASCII digits), and words. Words
are classified by the parser, which knows the statement names; the lexer only reports
characters that cannot start any token.
"""
from __future__ import annotations

import re

from ..diagnostics import DiagnosticSink
from ..lang.lexer import Rule, Token, TokenTable

__all__ = ["Token", "tokenize", "HEADER", "TABLE"]

HEADER = "!!TS1.0"
_WHITESPACE = " \t\r\n"

TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    Rule(None, r"/\*.*?\*/", comment=True),
    Rule(None, r"(?://|\#)[^\r\n]*", comment=True),
    Rule(None, r"/\*", error="unterminated /* comment", stop=True),
    Rule("number", r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)"),
    Rule("word", r"[A-Za-z_][A-Za-z_0-9]*"),
    Rule("punct", r"[();,]"),
], eof="eof", invalid=lambda ch: f"unexpected character {ch!r}", flags=re.DOTALL)

# What to skip after a missing header, so that the rest still gets checked.
_HEADER_LIKE = re.compile(r"\s*(?:!![A-Za-z0-9.]*)?")


def tokenize(text: str, sink: DiagnosticSink, comments: bool = False) -> list:
    """Split ``text`` (without its header check) into tokens; errors go to ``sink``.

    The header ``!!TS1.0`` must open the text (leading whitespace allowed) and is dropped.
    The returned list always ends with an ``eof`` token. ``comments``: keep comments as
    ``COMMENT`` tokens (for the formatter).
    """
    start = len(text) - len(text.lstrip(_WHITESPACE))
    if text.startswith(HEADER, start):
        offset = start + len(HEADER)
    else:
        sink.error_at(start, f"expected the header '{HEADER}' at the start of the text")
        offset = _HEADER_LIKE.match(text, start).end()
    return TABLE.tokenize(text, sink, offset, comments=comments)
