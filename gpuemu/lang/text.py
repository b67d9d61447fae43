"""Lines of a program text: the one definition that lexers, diagnostics and formatters share.

A line ends at ``\\r\\n``, at a lone ``\\r`` or at ``\\n`` (``\\r\\n`` is one line break, so a
text written on Windows has the same lines as on Unix). These are the line breaks the specs
name ("newlines, carriage returns"). No other character ends a line: form feed, vertical tab,
NEL (U+0085), the file/group/record separators and U+2028/U+2029, which ``str.splitlines``
would also split at, are ordinary characters of the line they are on (whitespace in the
languages whose grammar says so, otherwise invalid characters reported where they stand).
See docs/program_texts.md.

:class:`LineIndex` finds the line starts once (linear in the text) and converts offsets to
1-based (line, column) positions in O(1) for increasing offsets (O(log n) otherwise).
"""
from __future__ import annotations

import bisect
import re
from dataclasses import dataclass

__all__ = ["SourcePos", "LineIndex", "LINE_BREAK", "split_lines"]

# One line break: CR LF, CR or LF (CR LF first, so that it is one break, not two).
LINE_BREAK = re.compile(r"\r\n?|\n")


@dataclass(frozen=True)
class SourcePos:
    """A 1-based (line, column) position in a program text."""

    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.line}:{self.column}"


def split_lines(text: str) -> list:
    """The lines of ``text`` without their line breaks (like ``str.splitlines``, but with the
    line breaks defined above: a final line break does not start another line)."""
    lines = LINE_BREAK.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


class LineIndex:
    """Offsets of one text to 1-based (line, column) positions, and its lines for quoting.

    Columns count characters from the start of the line (a tab is one column). The end of the
    text is on the last line, or on a new empty line after a final line break.
    """

    __slots__ = ("text", "_starts", "_hint", "_quoted")

    def __init__(self, text: str):
        self.text = text
        self._starts = [0] + [m.end() for m in LINE_BREAK.finditer(text)]
        self._hint = 0
        self._quoted: dict = {}

    @property
    def starts(self) -> list:
        """0-based offset of the first character of each line (read-only by convention)."""
        return self._starts

    @property
    def line_count(self) -> int:
        """Lines that can hold a position (a final line break opens one more, empty)."""
        return len(self._starts)

    def line_col(self, offset: int) -> tuple:
        """``(line, column)`` of the 0-based character ``offset`` (``len(text)`` allowed)."""
        starts = self._starts
        last = len(starts) - 1
        i = self._hint
        # Lexers ask for increasing offsets: look at the current and the next line first.
        if not (starts[i] <= offset and (i == last or offset < starts[i + 1])):
            if i < last and starts[i + 1] <= offset and (i + 1 == last or offset < starts[i + 2]):
                i += 1
            else:
                i = max(bisect.bisect_right(starts, offset) - 1, 0)
            self._hint = i
        return i + 1, offset - starts[i] + 1

    def position(self, offset: int) -> SourcePos:
        """:class:`SourcePos` of the 0-based character ``offset``."""
        return SourcePos(*self.line_col(offset))

    def offset(self, line: int, column: int) -> int:
        """The 0-based offset of a 1-based position (the inverse of :meth:`line_col`)."""
        line = min(max(line, 1), len(self._starts))
        return self._starts[line - 1] + column - 1

    def line_text(self, line: int) -> str:
        """Line ``line`` (1-based) without its line break; ``""`` outside the text.

        The same string object is returned for every diagnostic on a line, so that many
        diagnostics on one long line share it.
        """
        text = self._quoted.get(line)
        if text is None:
            if not 1 <= line <= len(self._starts):
                return ""
            start = self._starts[line - 1]
            if line < len(self._starts):
                end = self._starts[line]
                end -= 2 if end - 2 >= start and self.text.startswith("\r\n", end - 2) else 1
            else:
                end = len(self.text)
            text = self._quoted[line] = self.text[start:end]
        return text
