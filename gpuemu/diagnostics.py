"""Compiler-style diagnostics shared by every program language of gpuemu.

Every assembler (``!!VP1.0``, ``!!TS1.0``, ``!!RC1.0``, ``!!ATIfs1.0``, ``!!ARBfp1.0``) collects
:class:`Diagnostic` objects in a :class:`DiagnosticSink` while it parses and checks a program,
and raises one :class:`ProgramError` holding all of them, so that one run reports every error
it can (up to :data:`MAX_ERRORS`; the rest are counted and the count is printed).

``str(ProgramError)`` prints, for each diagnostic::

    programs/x.vp:12:18: error: reads two different program parameter registers
        MAD R0, c[1], v[OPOS], c[2];
                 ^

Lines and columns follow :mod:`gpuemu.lang.text` (``\\r\\n``, ``\\r`` and ``\\n`` end a line).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

from .lang.text import LINE_BREAK, LineIndex, SourcePos

__all__ = ["Diagnostic", "ProgramError", "DiagnosticSink", "SourcePos", "MAX_ERRORS"]

#: Errors one :class:`ProgramError` lists; further errors are only counted. The kept ones are
#: those first in the text, so a flood of errors (a binary file, a text in the wrong language)
#: costs time and memory linear in the text, not in the number of errors times the line length.
MAX_ERRORS = 100

#: Quoted lines longer than this are shown as a window around the column.
QUOTE_WIDTH = 120

# Control characters would move the terminal's cursor (or be invisible): each is shown as one
# visible character, so that the caret still lines up. Tabs are kept (see format()).
_SHOWN = {c: 0x2400 + c for c in range(0x20) if c != 0x09}
_SHOWN[0x7F] = 0x2421


def _shown_line(text: str) -> str:
    text = text.translate(_SHOWN)
    if text.isprintable() or all(ch.isprintable() or ch == "\t" for ch in text):
        return text
    return "".join(ch if ch.isprintable() or ch == "\t" else "\ufffd" for ch in text)


@dataclass(frozen=True)
class Diagnostic:
    """One message about a program text.

    Attributes
    ----------
    line, column : int
        1-based position of the offending token.
    message : str
        What is wrong, in the specification's wording where it has one.
    severity : str
        ``"error"`` or ``"warning"``.
    source : str
        Name of the text (file path or ``"<string>"``).
    source_line : str
        The text of the offending line, without its line break (empty if unknown).
    """

    line: int
    column: int
    message: str
    severity: str = "error"
    source: str = "<string>"
    source_line: str = ""

    def format(self) -> str:
        head = f"{self.source}:{self.line}:{self.column}: {self.severity}: {self.message}"
        if not self.source_line:
            return head
        line = self.source_line
        at = max(self.column - 1, 0)
        lead = ""
        if len(line) > QUOTE_WIDTH:
            # A window around the column, so that a flood of errors on one long line (a
            # minified or binary text) does not print the whole line each time.
            start = min(max(at - QUOTE_WIDTH // 2, 0), max(len(line) - QUOTE_WIDTH, 0))
            tail = "..." if start + QUOTE_WIDTH < len(line) else ""
            lead = "..." if start else ""
            line, at = line[start:start + QUOTE_WIDTH] + tail, at - start
        # Tabs are kept so the caret lines up under the same characters in a terminal.
        prefix = " " * len(lead) + "".join(ch if ch == "\t" else " " for ch in line[:at])
        return f"{head}\n    {lead}{_shown_line(line)}\n    {prefix}^"

    def __str__(self) -> str:
        return self.format()


class ProgramError(ValueError):
    """A program text failed to load; ``.diagnostics`` lists the errors found.

    Attributes
    ----------
    diagnostics : list of Diagnostic
        At most :data:`MAX_ERRORS` of them when raised by an assembler.
    omitted : int
        How many further errors were found but not kept.
    """

    def __init__(self, diagnostics, omitted: int = 0):
        self.diagnostics = list(diagnostics)
        self.omitted = int(omitted)
        super().__init__(self._text())

    def _text(self) -> str:
        lines = [d.format() for d in self.diagnostics]
        if self.omitted:
            source = self.diagnostics[-1].source if self.diagnostics else "<string>"
            s = "s" if self.omitted != 1 else ""
            lines.append(f"{source}: note: {self.omitted} more error{s} not shown (only the "
                         f"first {len(self.diagnostics)} are listed)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self._text()

    def __reduce__(self):
        # Rebuilt from its diagnostics (the default would pass the message text as them).
        return type(self), (self.diagnostics, self.omitted)


class DiagnosticSink:
    """Collects the diagnostics of one program text.

    Parameters
    ----------
    text : str
        The whole program text (for positions and to quote source lines).
    source : str
        Its name for messages.
    limit : int
        Errors kept (:data:`MAX_ERRORS`): the ones first in the text; the others are counted
        in :attr:`omitted`.

    Attributes
    ----------
    lines : gpuemu.lang.text.LineIndex
        The text's line index (built once; lexers take positions from it).
    """

    def __init__(self, text: str, source: str = "<string>", limit: int = MAX_ERRORS):
        self.text = text
        self.source = source
        self.limit = limit
        self.lines = LineIndex(text)
        self.omitted = 0
        self._seq = 0
        # Max-heap (by position, then order of arrival) of the errors kept, and the warnings.
        self._kept: list = []
        self._warnings: list = []

    def line_text(self, line: int) -> str:
        return self.lines.line_text(line)

    def error(self, line: int, column: int, message: str) -> None:
        key = (-line, -column, -self._seq)
        self._seq += 1
        if len(self._kept) < self.limit:
            heapq.heappush(self._kept, (key, self._diagnostic(line, column, message, "error")))
        elif key > self._kept[0][0]:
            heapq.heapreplace(self._kept, (key, self._diagnostic(line, column, message, "error")))
            self.omitted += 1
        else:
            self.omitted += 1

    def error_at(self, offset: int, message: str) -> None:
        """An error at a 0-based character offset of the text."""
        self.error(*self.lines.line_col(offset), message)

    def warning(self, line: int, column: int, message: str) -> None:
        if len(self._warnings) < self.limit:
            self._warnings.append((self._seq, self._diagnostic(line, column, message, "warning")))
        self._seq += 1

    def _diagnostic(self, line, column, message, severity) -> Diagnostic:
        return Diagnostic(line, column, message, severity, self.source, self.line_text(line))

    @property
    def errors(self) -> list:
        """The errors kept, in the order they were reported."""
        return [d for _, d in sorted(self._kept, key=lambda e: -e[0][2])]

    @property
    def error_count(self) -> int:
        """Every error reported, kept or not."""
        return len(self._kept) + self.omitted

    @property
    def warnings(self) -> list:
        return [d for _, d in self._warnings]

    @property
    def diagnostics(self) -> list:
        """Errors and warnings kept, in the order they were reported."""
        entries = [(-key[2], d) for key, d in self._kept] + self._warnings
        return [d for _, d in sorted(entries, key=lambda e: e[0])]

    def raise_if_errors(self, sort: bool = False) -> None:
        """Raise :class:`ProgramError` if an error was reported.

        ``sort``: list the errors by position (otherwise in the order they were reported).
        """
        if self._kept:
            errors = self.errors
            if sort:
                errors.sort(key=lambda d: (d.line, d.column))
            raise ProgramError(errors, self.omitted)

    @staticmethod
    def position(text: str, offset: int) -> SourcePos:
        """Convert a 0-based character offset into a 1-based line and column.

        Scans ``text`` up to ``offset``; a lexer asks :attr:`lines` instead.
        """
        line, start = 1, 0
        for m in LINE_BREAK.finditer(text, 0, offset):
            line, start = line + 1, m.end()
        return SourcePos(line, offset - start + 1)
