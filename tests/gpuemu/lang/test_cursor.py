"""The parsing cursor: never past the end token, look-ahead clamped, errors at tokens."""
from __future__ import annotations

from gpuemu.diagnostics import DiagnosticSink
from gpuemu.lang.cursor import Cursor
from gpuemu.lang.lexer import Token
from gpuemu.lang.text import SourcePos


def test_cursor_moves_and_stops_at_the_end_token():
    toks = [Token("w", "a", 0, 1, 1, 1), Token("w", "b", 2, 3, 1, 3), Token("eof", "", 3, 3, 1, 4)]
    sink = DiagnosticSink("a b")
    c = Cursor(toks, sink)
    assert c.tok.text == "a" and c.peek().text == "b" and c.peek(5).kind == "eof"
    assert c.previous is toks[0]
    assert c.advance().text == "a" and c.previous is toks[0]
    c.advance()
    assert c.at_end
    assert c.advance().kind == "eof" and c.advance().kind == "eof" and c.tok.kind == "eof"
    c.error(toks[1], "at b")
    c.error(SourcePos(1, 1), "at a")
    assert [(d.line, d.column, d.message) for d in sink.errors] == [(1, 3, "at b"), (1, 1, "at a")]
