"""A lexer driven by a per-language token table.

Each language lists its tokens as :class:`Rule` objects, in priority order: a regular
expression, the token kind it makes (``None`` for whitespace and comments), or a diagnostic to
report. :class:`TokenTable` joins them into one regular expression and splits a text in one
pass; positions come from the text's :class:`~gpuemu.lang.text.LineIndex`, so lexing is linear
in the length of the text, however many tokens, lines or errors it has. A character that starts
no token is reported with the language's own wording and skipped, so lexing goes on.

Context-dependent tokens (ATIfs reads ``.5`` as a number after ``{``, ``,``, ``=``, ``+`` and
``-``, as a suffix elsewhere) are rules with a ``when`` condition on the previous token.
"""
from __future__ import annotations

import re
from typing import Callable, NamedTuple

from .text import SourcePos

__all__ = ["Token", "Rule", "TokenTable", "COMMENT"]

#: Kind of the comment tokens :meth:`TokenTable.tokenize` makes when asked to keep comments.
COMMENT = "comment"


class Token(NamedTuple):
    """One token.

    Attributes
    ----------
    kind : str
        The language's token kind (``"word"``, ``"IDENT"``, ...).
    text : str
        Its characters (ATIfs suffixes: without the ``.``); empty at the end of the text.
    offset, end : int
        0-based character offsets of its first character and just after its last.
    line, column : int
        1-based position of its first character.
    suffix : str or None
        Language-specific detail (the component suffix of an RC register word).
    """

    kind: str
    text: str
    offset: int
    end: int
    line: int
    column: int
    suffix: str | None = None

    @property
    def value(self) -> str:
        return self.text

    @property
    def pos(self) -> SourcePos:
        return SourcePos(self.line, self.column)


class Rule(NamedTuple):
    """One entry of a token table.

    Attributes
    ----------
    kind : str or None
        Kind of the token made; None: the characters are skipped (whitespace, comments).
    pattern : str
        Regular expression (compiled with the table's flags).
    error : str or None
        Report this message at the match instead of making a token; ``{text!r}`` in it is
        replaced by the characters matched.
    stop : bool
        Stop lexing after this match (an unterminated block comment swallows the rest).
    when : callable or None
        The rule applies only where ``when(previous token or None)`` is true.
    value : callable or None
        The token text from the characters matched (default: the characters themselves).
    comment : bool
        The characters are a comment: skipped, but kept as a ``COMMENT`` token when asked
        (the formatter puts comments back).
    """

    kind: str | None
    pattern: str
    error: str | None = None
    stop: bool = False
    when: Callable | None = None
    value: Callable | None = None
    comment: bool = False


class TokenTable:
    """The token rules of one language.

    Parameters
    ----------
    rules : sequence of Rule
        In priority order (the first rule that matches at a position wins).
    eof : str
        Kind of the token that ends every token list.
    invalid : callable
        ``invalid(ch)``: the message for a character that starts no rule.
    flags : int
        ``re`` flags for every pattern.
    """

    def __init__(self, rules, *, eof: str, invalid: Callable[[str], str], flags: int = 0):
        self.rules = tuple(rules)
        self.eof = eof
        self.invalid = invalid
        self.flags = flags
        self._conditional = tuple(i for i, r in enumerate(self.rules) if r.when is not None)
        # The leading rules that only skip characters are matched before each token by the
        # same regular expression (one match per token, not one per token and per gap).
        self._skipping = 0
        for r in self.rules:
            if r.kind is not None or r.error is not None or r.stop or r.when is not None:
                break
            self._skipping += 1
        self._compiled: dict = {}

    def _regex(self, active: tuple, comments: bool):
        key = (active, comments)
        regex = self._compiled.get(key)
        if regex is None:
            off = {i for i, on in zip(self._conditional, active) if not on}
            fold = 0 if comments else self._skipping
            gap = "|".join(r.pattern for r in self.rules[:fold])
            alternatives = [f"(?P<r{i}>{r.pattern})" for i, r in enumerate(self.rules)
                            if i >= fold and i not in off]
            # Atomic, so that the gap is never given back to let a later token start inside.
            head = f"(?>(?:{gap})*)" if gap else ""
            regex = re.compile(f"{head}(?:{'|'.join(alternatives)}|(?P<gap>))", self.flags)
            self._compiled[key] = regex
        return regex

    def tokenize(self, text: str, sink, start: int = 0, eof_offset: int | None = None,
                 comments: bool = False) -> list:
        """Split ``text[start:]`` into tokens.

        Parameters
        ----------
        text : str
        sink : gpuemu.diagnostics.DiagnosticSink
            Sink of ``text``: receives the errors; its ``lines`` gives the positions.
        start : int
            Offset to start at (after a header the language checks itself).
        eof_offset : int, optional
            Where the final end token is placed (default: the end of the text).
        comments : bool
            Keep comments as ``COMMENT`` tokens (parsers never ask for them).

        Returns
        -------
        list of Token
            Ends with one token of kind ``eof``.
        """
        rules = self.rules
        by_name = {f"r{i}": r for i, r in enumerate(rules)}
        conditional = self._conditional
        regex = self._regex
        match = regex((True,) * len(conditional), comments).match
        new = tuple.__new__
        tokens: list = []
        n = len(text)
        # Offsets only increase, so the line is found by walking the line starts forward.
        starts = sink.lines.starts
        last_line = len(starts) - 1
        line = 0
        next_start = starts[1] if last_line else n + 1
        prev = None         # the last token made (comments aside)
        decided = False     # whether the conditional rules are decided for ``prev``
        pos = start
        while pos < n:
            if conditional and not decided:
                decided = True
                active = tuple(bool(rules[i].when(prev)) for i in conditional)
                match = regex(active, comments).match
            m = match(text, pos)
            name = m.lastgroup
            if name == "gap":
                end = m.end()
                if end == pos:
                    # A character that starts no token.
                    while pos >= next_start:
                        line += 1
                        next_start = starts[line + 1] if line < last_line else n + 1
                    sink.error(line + 1, pos - starts[line] + 1, self.invalid(text[pos]))
                    end = pos + 1
                pos = end
                continue
            rule = by_name[name]
            at, end = m.span(name)
            while at >= next_start:
                line += 1
                next_start = starts[line + 1] if line < last_line else n + 1
            if rule.error is not None:
                sink.error(line + 1, at - starts[line] + 1, rule.error.format(text=m.group(name)))
            elif rule.kind is not None:
                chars = m.group(name)
                if rule.value is not None:
                    chars = rule.value(chars)
                prev = new(Token, (rule.kind, chars, at, end, line + 1, at - starts[line] + 1,
                                   None))
                tokens.append(prev)
                decided = False
            elif comments and rule.comment:
                tokens.append(new(Token, (COMMENT, m.group(name), at, end, line + 1,
                                          at - starts[line] + 1, None)))
            if rule.stop:
                break
            if end == at:      # pragma: no cover - a table error (an empty match)
                raise ValueError(f"token rule {rule.pattern!r} matched no characters")
            pos = end
        at = n if eof_offset is None else eof_offset
        tokens.append(Token(self.eof, "", at, at, *sink.lines.line_col(at)))
        return tokens
