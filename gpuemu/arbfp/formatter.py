"""IR back to ``!!ARBfp1.0`` text, so that ``parse(format_program(p)) == p``.

Names are generated: every attribute binding becomes ``ATTRIB a<i>``, every parameter vector
``PARAM p<i>`` and every temporary ``TEMP t<i>``, declared in IR order, so the parser rebuilds
the same attribute, parameter and temporary lists (declared but unused bindings included).
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.comments import weave
from . import ir
from .lexer import tokenize

__all__ = ["format_program", "format_lines", "format_instruction"]

_XYZW = "xyzw"


def _swizzle(sw: tuple) -> str:
    if sw == ir.IDENTITY_SWIZZLE:
        return ""
    if len(set(sw)) == 1:
        return "." + _XYZW[sw[0]]
    return "." + "".join(_XYZW[c] for c in sw)


def _reg(s: ir.SrcReg) -> str:
    return {"attrib": "a", "param": "p", "temp": "t"}[s.file] + str(s.index)


def _src(s: ir.SrcReg, scalar: bool = False) -> str:
    sw = _swizzle(s.swizzle)
    if scalar and not sw:
        sw = ".x"
    return ("-" if s.negate else "") + _reg(s) + sw


def _dst(d: ir.DstReg) -> str:
    name = f"t{d.index}" if d.file == "temp" else ir.OUTPUT_NAMES[d.index]
    return name + ("" if d.mask == "xyzw" else "." + d.mask)


def format_instruction(ins: ir.Instruction) -> str:
    """One instruction as text (without the trailing ``;``)."""
    op = ins.opcode + ("_SAT" if ins.saturate else "")
    if ins.opcode == "KIL":
        return f"KIL {_src(ins.srcs[0])}"
    scalar = ins.opcode in ir.SCALAR_OPCODES or ins.opcode == "POW"
    if ins.opcode == "SWZ":
        comps = []
        for sel, neg in ins.ext_swizzle:
            c = "0" if sel == ir.SWZ_ZERO else ("1" if sel == ir.SWZ_ONE else _XYZW[sel])
            comps.append(("-" if neg else "") + c)
        return f"{op} {_dst(ins.dst)}, {_reg(ins.srcs[0])}, {','.join(comps)}"
    parts = [_dst(ins.dst)] + [_src(s, scalar) for s in ins.srcs]
    if ins.unit is not None:
        parts += [f"texture[{ins.unit}]", ins.target]
    return f"{op} " + ", ".join(parts)


def format_program(program: ir.Program, comments: bool = False) -> str:
    """The whole program text, ending with ``END`` and a newline.

    ``comments``: keep the comments of the text the program was parsed from
    (``program.text``) next to the instructions they were next to (see
    :mod:`gpuemu.lang.comments`); comments about declarations end up after the generated
    declarations.
    """
    lines = format_lines(program)
    if comments and program.text:
        return weave(lines, tokenize(program.text, DiagnosticSink(program.text), comments=True))
    return "\n".join(text for text, _ in lines) + "\n"


def format_lines(program: ir.Program) -> list:
    """The lines of the program text, each with the source line it comes from (or None).

    Returns
    -------
    list of (str, int or None)
    """
    lines = [("!!ARBfp1.0", None)]
    for o in program.options:
        lines.append((f"OPTION {o};", None))
    for i, a in enumerate(program.attribs):
        lines.append((f"ATTRIB a{i} = {a};", None))
    for i, p in enumerate(program.params):
        lines.append((f"PARAM p{i} = {p.text()};", None))
    if program.num_temps:
        lines.append(("TEMP " + ", ".join(f"t{i}" for i in range(program.num_temps)) + ";", None))
    for ins in program.instructions:
        lines.append((format_instruction(ins) + ";", ins.pos.line if ins.pos else None))
    lines.append(("END", None))
    return lines
