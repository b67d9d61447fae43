""":mod:`gpuemu.afs.ir` -> ``!!ATIfs1.0`` text, such that ``parse(format(p)) == p``."""
from __future__ import annotations

from . import ir

__all__ = ["format_program"]


def _num(x: float) -> str:
    r = repr(float(x))
    return r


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
    c, a = p.color, p.alpha
    if c is not None and a is not None and (c.op, c.dst, c.mod, c.sat, c.args) == \
            (a.op, a.dst, a.mod, a.sat, a.args):
        mask = "" if c.mask == "rgb" else c.mask + "a"
        return [_stmt(c.op, _dst(c.dst, mask, c.mod, c.sat), c.args)]
    lines = []
    if c is not None:
        lines.append(_stmt(c.op, _dst(c.dst, c.mask, c.mod, c.sat), c.args))
    if a is not None:
        lines.append(_stmt(a.op, _dst(a.dst, "a", a.mod, a.sat), a.args))
    return lines


def format_program(prog: ir.Program) -> str:
    """The ``!!ATIfs1.0`` text of a program.

    Parameters
    ----------
    prog : gpuemu.afs.ir.Program

    Returns
    -------
    str
    """
    out = ["!!ATIfs1.0"]
    if prog.constants:
        out.append("StartConstants;")
        for b in prog.constants:
            if b.kind == "literal":
                rhs = "{" + ", ".join(_num(v) for v in b.values) + "}"
            else:
                rhs = f"program.{b.kind}[{b.param}]"
            out.append(f"    CONSTANT c{b.index} = {rhs};")
        out.append("EndConstants;")
    for k, p in enumerate(prog.passes):
        last = k == len(prog.passes) - 1
        out.append("StartOutputPass;" if last else "StartPrelimPass;")
        for r in p.routes:
            src = f"{r.src_kind}{r.src}"
            out.append(f"    {r.op} r{r.dst}, {src}.{r.swizzle};")
        for pair in p.pairs:
            out.extend(format_pair(pair))
        out.append("EndPass;")
    return "\n".join(out) + "\n"
