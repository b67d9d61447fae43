"""Tokens of ``!!ATIfs1.0`` text (ATI_text_fragment_shader §3.10.1).

``#`` comments run to the end of the line (a line break of :mod:`gpuemu.lang.text`). A ``.``
followed by letters or digits is a *suffix* token (``r0.rgb.2x.sat``, ``t0.str_dr``,
``c1.neg.bias``) except where a number may start (after ``{``, ``,``, ``=``, ``-``, ``+``
inside a constant literal), where ``.5`` is a number. ``1.2x`` is the fixed constant ``1`` with
the suffix ``.2x``, not the number 1.2.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.lexer import Rule, Token, TokenTable

__all__ = ["Token", "tokenize", "HEADER", "TABLE"]

HEADER = "!!ATIfs1.0"
_WHITESPACE = " \t\r\n"
_NUMBER_AFTER = frozenset("{,=-+")
_NUMBER = r"[0-9]+(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?"


def _suffix_allowed(prev) -> bool:
    return not (prev is not None and prev.kind == "punct" and prev.text in _NUMBER_AFTER)


TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    Rule(None, r"\#[^\r\n]*", comment=True),
    Rule("suffix", r"\.[A-Za-z_0-9]+", when=_suffix_allowed, value=lambda s: s[1:]),
    # A number directly followed by a letter is no number ("2x" where a name is expected),
    # except the integer part before a '.' ("1.2x": 1, then the suffix .2x).
    Rule("num", rf"(?>{_NUMBER})(?![A-Za-z_])"),
    Rule("num", r"[0-9]++(?=\.)"),
    Rule("word", r"[A-Za-z_][A-Za-z_0-9]*"),
    Rule("punct", r"[,;={}\[\]\-+]"),
    # An undefined token, such as a malformed number.
    Rule(None, r"[A-Za-z_0-9]+", error="undefined token {text!r}"),
], eof="eof", invalid=lambda ch: f"undefined character {ch!r}")


def tokenize(text: str, sink: DiagnosticSink, comments: bool = False) -> list:
    """Tokens after the header, ending with ``eof``; the header check reports to ``sink``.

    Returns the tokens of the whole text (without header) even when the header is missing,
    so that the parser can report further errors. ``comments``: keep comments as ``COMMENT``
    tokens (for the formatter).
    """
    pos = 0
    if text.startswith(HEADER):
        pos = len(HEADER)
    elif text.lstrip().startswith(HEADER):
        sink.error(1, 1, "whitespace before the program header '!!ATIfs1.0' is not allowed")
        pos = text.index(HEADER) + len(HEADER)
    else:
        sink.error(1, 1, "program must begin with the header '!!ATIfs1.0'")
    # At the end of the last line (not after the final newline), so the caret has a line.
    return TABLE.tokenize(text, sink, pos, len(text.rstrip(_WHITESPACE)), comments)
