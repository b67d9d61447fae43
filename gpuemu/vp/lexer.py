"""Tokens of NV_vertex_program 1.0/1.1 and NV_vertex_state_program 1.0 texts.

The spec (VP §2.14.1.7) says the program "is parsed into a set of tokens possibly separated by
white space. Spaces, tabs, newlines, carriage returns, and comments are considered whitespace.
Comments begin with the character "#" and are terminated by a newline, a carriage return, or the
end of the program array", and that "a program is invalid if it contains any undefined tokens or
characters". The token set is the grammar's literals: the header (``!!VP1.0``, ``!!VP1.1``,
``!!VSP1.0``), words (opcodes, ``R0``..``R11``, ``v``, ``c``, ``o``, ``A0``, register mnemonics,
component letters, ``END``, ``OPTION``, ``NV_position_invariant``), decimal integers and the
punctuation ``[ ] . , ; + -``.

Words are lexed greedily (``xyzw`` is one word; the parser splits component words into
letters, because the grammar makes every component its own token). Everything is
case-sensitive, as the grammar's quoted literals are. Line breaks are those of
:mod:`gpuemu.lang.text`; any other character (a form feed, U+2028) is an undefined character.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.lexer import Rule, Token, TokenTable
from ..lang.text import LineIndex

__all__ = ["Token", "tokenize", "describe", "LineIndex", "HEADER", "WORD", "INT", "PUNCT", "EOF",
           "TABLE"]

HEADER = "header"
WORD = "word"
INT = "int"
PUNCT = "punct"
EOF = "eof"


def _invalid(ch: str) -> str:
    shown = ch if ch.isprintable() and ch.isascii() else f"U+{ord(ch):04X}"
    return f"invalid character '{shown}' in program"


TABLE = TokenTable([
    Rule(None, r"[ \t\r\n]+"),
    # A comment runs to a newline, a carriage return or the end of the text; any character may
    # appear in it (the slides' listings have en dashes in comments).
    Rule(None, r"\#[^\r\n]*", comment=True),
    # A known header is a token by itself, even if another token follows directly.
    Rule(HEADER, r"!!(?:VP1\.0|VP1\.1|VSP1\.0)|!![A-Za-z0-9_.]*"),
    Rule(WORD, r"[A-Za-z_][A-Za-z0-9_]*"),
    Rule(INT, r"[0-9]+"),
    Rule(PUNCT, r"[\[\].,;+\-]"),
], eof=EOF, invalid=_invalid)


def describe(tok: Token) -> str:
    """The token as a message quotes it."""
    return "end of program" if tok.kind == EOF else f"'{tok.text}'"


def tokenize(text: str, sink: DiagnosticSink, comments: bool = False) -> list:
    """Split a program text into tokens.

    Parameters
    ----------
    text : str
        The whole program.
    sink : DiagnosticSink
        The sink of ``text``: receives an error for every character that cannot start a token
        (outside comments); its line index gives the positions.
    comments : bool
        Keep comments as ``COMMENT`` tokens (for the formatter).

    Returns
    -------
    list of Token
        Ends with one ``EOF`` token whose offset is ``len(text)``.
    """
    return TABLE.tokenize(text, sink, comments=comments)
