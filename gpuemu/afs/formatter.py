""":mod:`gpuemu.afs.ir` -> ``!!ATIfs1.0`` text, such that ``parse(format(p)) == p``."""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.comments import weave
from . import ir
from .lexer import tokenize

__all__ = ["format_program", "format_lines", "format_pair"]


def _num(x: float) -> str:
    # repr reads back as the same double; the ATIfs lexer has exponents ("1e-07").
    return repr(float(x))


def _arg(a: ir.Arg) -> str:
    if a.kind == "r":
        s = f"r{a.index}"
    elif a.kind == "c":
        s = f"c{a.index}"
    elif a.kind == "zero":
        s = "0"
    elif a.kind == "one":
        s = "1"
    else:
        s = a.kind
    if a.rep:
        s += "." + a.rep
    for flag, name in ((a.neg, "neg"), (a.x2, "2x"), (a.bias, "bias"), (a.comp, "comp")):
        if flag:
            s += "." + name
    return s


def _dst(dst: int, mask: str, mod: str, sat: bool) -> str:
    s = f"r{dst}"
    if mask:
        s += "." + mask
    if mod != "none":
        s += "." + mod
    if sat:
        s += ".sat"
    return s


def _stmt(op: str, dst: str, args: tuple) -> str:
    return f"    {op} {dst}, " + ", ".join(_arg(a) for a in args) + ";"


def format_pair(p: ir.Pair) -> list:
    """The ``!!ATIfs1.0`` statement lines of one colour/alpha instruction pair (one line when
    both halves are the same instruction); also used by the debugger."""
    return [text for text, _ in _pair_lines(p)]


def _line(node):
    return node.pos.line if node is not None and node.pos is not None else None


def _pair_lines(p: ir.Pair) -> list:
    c, a = p.color, p.alpha
    if c is not None and a is not None and (c.op, c.dst, c.mod, c.sat, c.args) == \
            (a.op, a.dst, a.mod, a.sat, a.args):
        mask = "" if c.mask == "rgb" else c.mask + "a"
        return [(_stmt(c.op, _dst(c.dst, mask, c.mod, c.sat), c.args), _line(c))]
    lines = []
    if c is not None:
        lines.append((_stmt(c.op, _dst(c.dst, c.mask, c.mod, c.sat), c.args), _line(c)))
    if a is not None:
        lines.append((_stmt(a.op, _dst(a.dst, "a", a.mod, a.sat), a.args), _line(a)))
    return lines


def format_program(prog: ir.Program, comments: bool = False) -> str:
    """The ``!!ATIfs1.0`` text of a program.

    Parameters
    ----------
    prog : gpuemu.afs.ir.Program
    comments : bool
        Keep the comments of the text the program was parsed from (``prog.text``) next to the
        statements they were next to (see :mod:`gpuemu.lang.comments`).

    Returns
    -------
    str
    """
    lines = format_lines(prog)
    if comments and prog.text:
        return weave(lines, tokenize(prog.text, DiagnosticSink(prog.text), comments=True))
    return "\n".join(text for text, _ in lines) + "\n"


def format_lines(prog: ir.Program) -> list:
    """The statements of the program, each with the source line it comes from (or None).

    Returns
    -------
    list of (str, int or None)
    """
    out = [("!!ATIfs1.0", None)]
    if prog.constants:
        out.append(("StartConstants;", None))
        for b in prog.constants:
            if b.kind == "literal":
                rhs = "{" + ", ".join(_num(v) for v in b.values) + "}"
            else:
                rhs = f"program.{b.kind}[{b.param}]"
            out.append((f"    CONSTANT c{b.index} = {rhs};", _line(b)))
        out.append(("EndConstants;", None))
    for k, p in enumerate(prog.passes):
        last = k == len(prog.passes) - 1
        out.append(("StartOutputPass;" if last else "StartPrelimPass;", None))
        for r in p.routes:
            src = f"{r.src_kind}{r.src}"
            out.append((f"    {r.op} r{r.dst}, {src}.{r.swizzle};", _line(r)))
        for pair in p.pairs:
            out.extend(_pair_lines(pair))
        out.append(("EndPass;", None))
    return out
