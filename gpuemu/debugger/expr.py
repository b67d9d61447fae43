"""Expressions over register components and numbers, for ``print`` and conditional
breakpoints (``print R5.x - R6.x``, ``break 12 if R5.x < 0``).

A small recursive-descent parser and evaluator; user text is never handed to Python's
``eval``. Grammar::

    expr    := sum [("<" | "<=" | ">" | ">=" | "==" | "!=") sum]
    sum     := product {("+" | "-") product}
    product := unary {("*" | "/") unary}
    unary   := ("-" | "+") unary | primary
    primary := NUMBER | "inf" | "nan" | FUNCTION "(" expr {"," expr} ")" | REGISTER
             | "(" expr ")"

REGISTER is a register as ``print`` names it, with an optional component suffix (``R3``,
``R3.z``, ``o[TEX0].xy``, ``c[12]``, ``A0.x``, ``tex0.rgb``, ``fragment.texcoord[0].x``,
``program.env[6]``, a program's own names). FUNCTION is one of :data:`FUNCTIONS`.

Values are float32 vectors of 1 to 4 components, computed in float32 as the programs compute
(IEEE: x / 0 is +-Inf, 0 / 0 NaN); a one-component value combines with any other, two vectors
only if they have the same length. A comparison gives 1 or 0 per component (as SGE and SLT).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["ExprError", "Expression", "parse_expression", "FUNCTIONS"]


class ExprError(ValueError):
    """A malformed expression; ``column`` is 1-based in the expression text."""

    def __init__(self, message: str, column: int):
        super().__init__(message)
        self.message = message
        self.column = column

    def __str__(self) -> str:
        return f"{self.message} (column {self.column})"


_NUMBER = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OPS = ("<=", ">=", "==", "!=", "<", ">", "+", "-", "*", "/", "(", ")", ",")
_CMP = ("<", "<=", ">", ">=", "==", "!=")


def _dot(a, b):
    if a.size != b.size:
        raise _Shape(f"dot of a {a.size}-component and a {b.size}-component value")
    acc = np.float32(0)
    for x, y in zip(a, b):        # in component order, rounded each time (as DP3 / DP4)
        acc = np.float32(acc + np.float32(x * y))
    return np.array([acc], np.float32)


def _fold(fn):
    def f(*args):
        out = args[0]
        for a in args[1:]:
            out = _combine(fn, out, a)
        return out
    return f


#: Functions: name -> (callable on float32 vectors, least and most number of arguments).
FUNCTIONS = {
    "abs": (np.abs, 1, 1),
    "sqrt": (np.sqrt, 1, 1),
    "floor": (np.floor, 1, 1),
    "isnan": (lambda a: np.isnan(a).astype(np.float32), 1, 1),
    "isinf": (lambda a: np.isinf(a).astype(np.float32), 1, 1),
    "min": (_fold(np.minimum), 2, 8),
    "max": (_fold(np.maximum), 2, 8),
    "dot": (_dot, 2, 2),
}


class _Shape(Exception):
    pass


def _combine(fn, a, b):
    if a.size != b.size and a.size != 1 and b.size != 1:
        raise _Shape(f"a {a.size}-component value and a {b.size}-component one do not combine")
    return np.asarray(fn(a, b), np.float32).reshape(-1)


_BINARY = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide,
    "<": lambda a, b: (a < b).astype(np.float32), "<=": lambda a, b: (a <= b).astype(np.float32),
    ">": lambda a, b: (a > b).astype(np.float32), ">=": lambda a, b: (a >= b).astype(np.float32),
    "==": lambda a, b: (a == b).astype(np.float32), "!=": lambda a, b: (a != b).astype(np.float32),
}


@dataclass(frozen=True)
class _Tok:
    kind: str          # "num", "name", "reg", "op", "end"
    text: str
    col: int


def _tokens(text: str) -> list:
    out = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch.isspace():
            i += 1
            continue
        m = _NUMBER.match(text, i)
        if m and (ch.isdigit() or ch == "."):
            out.append(_Tok("num", m.group(0), i + 1))
            i = m.end()
            continue
        m = _IDENT.match(text, i)
        if m:
            j = m.end()
            k = j
            while k < n and text[k] == " ":
                k += 1
            if m.group(0).lower() in FUNCTIONS and k < n and text[k] == "(":
                out.append(_Tok("name", m.group(0).lower(), i + 1))
                i = j
                continue
            # a register: identifier, then any .ident and [...] parts (c[12], o[TEX0].xy,
            # fragment.texcoord[0].x, state.matrix.mvp.row[1])
            while j < n:
                if text[j] == "." and j + 1 < n and (text[j + 1].isalnum() or text[j + 1] == "_"):
                    j += 1
                    while j < n and (text[j].isalnum() or text[j] == "_"):
                        j += 1
                elif text[j] == "[":
                    close = text.find("]", j)
                    if close < 0:
                        raise ExprError("missing ']'", j + 1)
                    j = close + 1
                else:
                    break
            out.append(_Tok("reg", text[i:j], i + 1))
            i = j
            continue
        for op in _OPS:
            if text.startswith(op, i):
                out.append(_Tok("op", op, i + 1))
                i += len(op)
                break
        else:
            raise ExprError(f"unexpected {ch!r}", i + 1)
    out.append(_Tok("end", "", n + 1))
    return out


class Expression:
    """A parsed expression; :meth:`evaluate` gives its float32 value in a register state.

    Parameters
    ----------
    text : str
    resolve : callable str -> key
        Turns a register reference into what ``lookup`` takes (raises KeyError with a
        message for an unknown register).
    """

    def __init__(self, text: str, resolve):
        self.text = text
        self._resolve = resolve
        self._toks = _tokens(text)
        self._i = 0
        self.tree = self._expr()
        if self._tok.kind != "end":
            raise ExprError(f"unexpected {self._tok.text!r} after the expression", self._tok.col)
        del self._toks

    # -- parsing -----------------------------------------------------------------------------
    @property
    def _tok(self) -> _Tok:
        return self._toks[self._i]

    def _take(self) -> _Tok:
        t = self._toks[self._i]
        self._i += 1
        return t

    def _is(self, *ops) -> bool:
        t = self._tok
        return t.kind == "op" and t.text in ops

    def _expr(self):
        a = self._sum()
        if self._is(*_CMP):
            op = self._take().text
            a = ("bin", op, a, self._sum())
            if self._is(*_CMP):
                raise ExprError("comparisons do not chain (write them one at a time)",
                                self._tok.col)
        return a

    def _sum(self):
        a = self._product()
        while self._is("+", "-"):
            op = self._take().text
            a = ("bin", op, a, self._product())
        return a

    def _product(self):
        a = self._unary()
        while self._is("*", "/"):
            op = self._take().text
            a = ("bin", op, a, self._unary())
        return a

    def _unary(self):
        if self._is("-"):
            self._take()
            return ("neg", self._unary())
        if self._is("+"):
            self._take()
            return self._unary()
        return self._primary()

    def _primary(self):
        t = self._take()
        if t.kind == "num":
            return ("num", np.array([np.float32(float(t.text))], np.float32))
        if t.kind == "name":
            fn, lo, hi = FUNCTIONS[t.text]
            self._take()          # "("
            args = [self._expr()]
            while self._is(","):
                self._take()
                args.append(self._expr())
            if not self._is(")"):
                raise ExprError(f"expected ')' or ',' in {t.text}(...)", self._tok.col)
            self._take()
            if not lo <= len(args) <= hi:
                want = str(lo) if lo == hi else f"{lo} to {hi}"
                raise ExprError(f"{t.text} takes {want} argument{'s' if hi > 1 else ''}, "
                                f"got {len(args)}", t.col)
            return ("call", t.text, tuple(args), t.col)
        if t.kind == "reg":
            low = t.text.lower()
            if low in ("inf", "nan"):
                return ("num", np.array([np.float32(low)], np.float32))
            try:
                key = self._resolve(t.text)
            except KeyError as exc:
                raise ExprError(exc.args[0], t.col) from None
            return ("reg", key, t.col)
        if t.kind == "op" and t.text == "(":
            a = self._expr()
            if not self._is(")"):
                raise ExprError("expected ')'", self._tok.col)
            self._take()
            return a
        if t.kind == "end":
            raise ExprError("the expression ends too early", t.col)
        raise ExprError(f"unexpected {t.text!r}", t.col)

    # -- evaluation --------------------------------------------------------------------------
    def evaluate(self, lookup) -> np.ndarray:
        """float32 (k,), k = 1..4; ``lookup(key)`` gives a register's value (components
        picked). Raises ExprError for vectors of different lengths."""
        with np.errstate(all="ignore"):
            try:
                return self._eval(self.tree, lookup)
            except _Shape as exc:
                raise ExprError(str(exc.args[0]), 1) from None

    def _eval(self, node, lookup):
        kind = node[0]
        if kind == "num":
            return node[1]
        if kind == "reg":
            v = lookup(node[1])
            return np.asarray(v, np.float32).reshape(-1)
        if kind == "neg":
            return np.negative(self._eval(node[1], lookup))
        if kind == "bin":
            return _combine(_BINARY[node[1]], self._eval(node[2], lookup),
                            self._eval(node[3], lookup))
        fn = FUNCTIONS[node[1]][0]
        args = [self._eval(a, lookup) for a in node[2]]
        return np.asarray(fn(*args), np.float32).reshape(-1)

    @property
    def is_register(self) -> bool:
        """The expression is one register reference (``print`` shows it by its name)."""
        return self.tree[0] == "reg"


def parse_expression(text: str, resolve) -> Expression:
    """Parse ``text`` (raises :class:`ExprError`)."""
    if not text.strip():
        raise ExprError("empty expression", 1)
    return Expression(text, resolve)
