"""Tokens of ``!!ARBfp1.0`` program text (ARB_fragment_program section 3.11.2).

Whitespace is what 3.11.2 lists: spaces, tabs, newlines, carriage returns (line breaks are
``\\r\\n``, ``\\r`` and ``\\n``, :mod:`gpuemu.lang.text`) and ``#`` comments (to a line break
or the end of the text). A form feed or vertical tab is an undefined character.
Tokens:

* ``IDENT``: letters, digits, ``_`` and ``$``, not starting with a digit (case-sensitive);
* ``INT``: digits; ``FLOAT``: the <floatConstant> rule (``1.5``, ``.5``, ``1.``, ``2e-3``);
  ``0..3`` lexes as INT ``..`` INT;
* ``TARGET``: ``1D``, ``2D``, ``3D`` (texture targets; ``CUBE`` and ``RECT`` are IDENTs);
* punctuation ``; , . .. [ ] { } = + -``.

Any other character is an error ("undefined token or character").
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.lexer import Rule, Token, TokenTable

__all__ = ["Token", "tokenize", "HEADER", "TABLE"]

HEADER = "!!ARBfp1.0"

TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    Rule(None, r"\#[^\r\n]*", comment=True),
    Rule("IDENT", r"[A-Za-z_$][A-Za-z0-9_$]*"),
    Rule("TARGET", r"[123]D(?![A-Za-z0-9_$])"),
    # "1." is a float, "1..3" is INT ".." INT; an exponent needs digits
    Rule("FLOAT", r"(?:[0-9]+\.(?!\.)[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[0-9]+[eE][+-]?[0-9]+"),
    Rule("INT", r"[0-9]+"),
    Rule("PUNCT", r"\.\.|[;,.\[\]{}=+\-]"),
], eof="EOF", invalid=lambda ch: f"undefined token or character {ch!r}")


def tokenize(text: str, sink: DiagnosticSink, comments: bool = False) -> list:
    """Split the text after the header into tokens.

    Errors (missing header, bad characters) go to ``sink``; lexing continues after a bad
    character so that later errors are reported too. ``comments``: keep comments as
    ``COMMENT`` tokens (for the formatter).

    Returns
    -------
    list of Token, ending with an ``EOF`` token.
    """
    if not text.startswith(HEADER):
        if text.lstrip().startswith(HEADER):
            sink.error(1, 1, "whitespace before the program header is not allowed")
        else:
            sink.error(1, 1, f"program must begin with the header \"{HEADER}\"")
        return [Token("EOF", "", 0, 0, 1, 1)]
    return TABLE.tokenize(text, sink, len(HEADER), comments=comments)
