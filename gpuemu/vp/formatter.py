"""Print a :class:`gpuemu.vp.ir.Program` as canonical program text.

The canonical form: the header on its own line, ``OPTION NV_position_invariant;`` if set, one
instruction per line as ``OPCODE dst, src, ...;``, ``END``. Attribute registers use their
mnemonic (``v[OPOS]``; ``v[6]`` and ``v[7]`` have none; a VSP1.0 program has only ``v[0]``),
outputs their name (``o[HPOS]``), swizzles their shortest form (none for ``.xyzw``, one letter
when all four select the same component), masks are omitted when they are ``.xyzw``, and
relative addresses are written ``c[A0.x]``, ``c[A0.x+k]`` or ``c[A0.x-k]``.

``parse(format_program(p)) == p`` for every checked program ``p``.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.comments import weave
from . import ir
from .lexer import tokenize

__all__ = ["format_program", "format_lines", "format_instruction", "format_src", "format_dst"]

_HEADER = {"VP1.0": "!!VP1.0", "VP1.1": "!!VP1.1", "VSP1.0": "!!VSP1.0"}
_COMPONENTS = "xyzw"


def _swizzle_suffix(swizzle: tuple, scalar: bool) -> str:
    swizzle = tuple(swizzle)
    if len(swizzle) != 4 or any(c not in (0, 1, 2, 3) for c in swizzle):
        raise ValueError(f"invalid swizzle {swizzle!r}")
    if scalar:
        if len(set(swizzle)) != 1:
            raise ValueError(f"a scalar operand needs a replicated swizzle, got {swizzle!r}")
        return "." + _COMPONENTS[swizzle[0]]
    if swizzle == ir.IDENTITY_SWIZZLE:
        return ""
    if len(set(swizzle)) == 1:
        return "." + _COMPONENTS[swizzle[0]]
    return "." + "".join(_COMPONENTS[c] for c in swizzle)


def _register(file: str, index: int, relative: bool, kind: str) -> str:
    if file == "R":
        return f"R{index}"
    if file == "v":
        if kind == "VSP1.0":
            return f"v[{index}]"
        return f"v[{ir.ATTRIB_NAMES.get(index, index)}]"
    if file == "c":
        if not relative:
            return f"c[{index}]"
        if index == 0:
            return "c[A0.x]"
        return f"c[A0.x{'+' if index > 0 else '-'}{abs(index)}]"
    if file == "o":
        return f"o[{ir.OUTPUT_NAMES[index]}]"
    if file == "A":
        return "A0.x"
    raise ValueError(f"unknown register file {file!r}")


def format_src(src: ir.SrcReg, scalar: bool = False, kind: str = "VP1.0") -> str:
    """One source operand, e.g. ``-c[A0.x+18].x``."""
    sign = "-" if src.negate else ""
    return sign + _register(src.file, src.index, src.relative, kind) + _swizzle_suffix(
        src.swizzle, scalar)


def format_dst(dst: ir.DstReg, kind: str = "VP1.0") -> str:
    """One destination operand, e.g. ``o[HPOS].xy`` or ``A0.x``."""
    reg = _register(dst.file, dst.index, False, kind)
    if dst.file == "A" or dst.mask == "xyzw":
        return reg
    return f"{reg}.{dst.mask}"


def format_instruction(inst: ir.Instruction, kind: str = "VP1.0") -> str:
    """One instruction line, ``OPCODE dst, src, ...;``."""
    scalar = inst.opcode in ir.SCALAR_OPCODES
    operands = [format_dst(inst.dst, kind)]
    operands += [format_src(s, scalar, kind) for s in inst.srcs]
    return f"{inst.opcode} {', '.join(operands)};"


def format_lines(program: ir.Program) -> list:
    """The canonical lines of ``program``, each with the source line it comes from (or None).

    Returns
    -------
    list of (str, int or None)
    """
    lines = [(_HEADER[program.kind], None)]
    if program.position_invariant:
        lines.append(("OPTION NV_position_invariant;", None))
    lines += [(format_instruction(inst, program.kind), inst.pos.line if inst.pos else None)
              for inst in program.instructions]
    lines.append(("END", None))
    return lines


def format_program(program: ir.Program, comments: bool = False) -> str:
    """Canonical text of ``program``.

    Parameters
    ----------
    program : gpuemu.vp.ir.Program
    comments : bool
        Keep the comments of the text the program was parsed from (``program.text``), next to
        the instructions they were next to (see :mod:`gpuemu.lang.comments`).

    Returns
    -------
    str
        Newline-terminated program text that parses back to an equal ``Program``.
    """
    lines = format_lines(program)
    if comments and program.text:
        return weave(lines, tokenize(program.text, DiagnosticSink(program.text), comments=True))
    return "\n".join(text for text, _ in lines) + "\n"
