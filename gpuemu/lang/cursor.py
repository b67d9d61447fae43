"""The parsing cursor the recursive-descent parsers of every language stand on."""
from __future__ import annotations

__all__ = ["Cursor"]


class Cursor:
    """A position in a token list that ends with an end-of-text token.

    The cursor never moves past the end token, and looking ahead past it gives the end token,
    so a parser can look ahead without bounds checks.

    Parameters
    ----------
    tokens : list of gpuemu.lang.lexer.Token
        Ending with the end-of-text token.
    sink : gpuemu.diagnostics.DiagnosticSink
        Where :meth:`error` reports.
    """

    def __init__(self, tokens: list, sink):
        self.toks = tokens
        self.i = 0
        self.sink = sink
        self._last = len(tokens) - 1

    @property
    def tok(self):
        """The current token."""
        return self.toks[self.i]

    def peek(self, k: int = 1):
        """The token ``k`` places after the current one (the end token past the end)."""
        return self.toks[min(self.i + k, self._last)]

    @property
    def previous(self):
        """The token before the current one (the current one at the start)."""
        return self.toks[self.i - 1] if self.i else self.toks[0]

    @property
    def at_end(self) -> bool:
        return self.i == self._last

    def advance(self):
        """Return the current token and move to the next (not past the end)."""
        i = self.i
        if i < self._last:
            self.i = i + 1
        return self.toks[i]

    def error(self, where, message: str) -> None:
        """Report ``message`` at a token or a :class:`~gpuemu.lang.text.SourcePos`."""
        self.sink.error(where.line, where.column, message)
