""":mod:`gpuemu.rc.ir` -> nvparse ``!!RC1.0`` text, such that ``parse(format(p)) == p``.

The text is explicit: every product is written ``out = A * B;`` with each variable's mapping
spelled out, so nothing depends on nvparse's defaults except where they are the normal form.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.comments import weave
from ..lang.literals import decimal_text
from . import ir
from .lexer import tokenize

__all__ = ["format_program", "format_lines", "format_portion"]

# General combiner: mapping -> (prefix, wrapper) in nvparse's words.
_GENERAL_WRAP = {
    "signed_identity": ("", None), "signed_negate": ("-", None),
    "expand_normal": ("", "expand"), "expand_negate": ("-", "expand"),
    "half_bias_normal": ("", "half_bias"), "half_bias_negate": ("-", "half_bias"),
    "unsigned_identity": ("", "unsigned"), "unsigned_invert": ("", "unsigned_invert"),
}


def _num(x: float) -> str:
    # The !!RC1.0 lexer has no exponent syntax (and no inf): positional digits, which read
    # back as the same double; an infinity is what an overlong literal reads as.
    if x != x:
        raise ValueError(f"{x!r} cannot be written in !!RC1.0 (no literal reads as NaN)")
    return decimal_text(x)


def _const(name: str, v: tuple) -> str:
    return f"{name} = ({', '.join(_num(x) for x in v)});"


def _reg(inp: ir.Input, alpha_portion: bool) -> str:
    if inp.usage == "rgb":
        suffix = ".rgb"
    elif inp.usage == "alpha":
        suffix = ".a"
    else:
        suffix = ".b"
    if inp.register in ir.PSEUDO_REGISTERS:
        return inp.register
    return inp.register + suffix


def _general_input(inp: ir.Input, alpha: bool) -> str:
    prefix, wrap = _GENERAL_WRAP[inp.mapping]
    r = _reg(inp, alpha)
    return f"{prefix}{wrap}({r})" if wrap else f"{prefix}{r}"


def _final_input(inp: ir.Input) -> str:
    r = _reg(inp, False)
    return f"unsigned_invert({r})" if inp.mapping == "unsigned_invert" else r


def _out(name: str, alpha: bool) -> str:
    if name == "discard":
        return name
    return name + (".a" if alpha else ".rgb")


def _line(*inputs):
    """The first source line among some inputs' positions (None if none has one)."""
    lines = [i.pos.line for i in inputs if i.pos is not None]
    return min(lines) if lines else None


def format_portion(p: ir.Portion, alpha: bool, indent: str) -> list:
    """The ``!!RC1.0`` lines of one portion (``alpha``: the alpha portion), each prefixed by
    ``indent``; also used by the debugger to describe a stage."""
    return [text for text, _ in _portion_lines(p, alpha, indent)]


def _portion_lines(p: ir.Portion, alpha: bool, indent: str) -> list:
    lines = []
    zero = ir.ZERO_INPUT_ALPHA if alpha else ir.ZERO_INPUT_RGB
    one = ir.Input("zero", zero.usage, "unsigned_invert")
    cd_unused = (p.cd_output == "discard" and p.c == zero and p.d == zero and not p.cd_dot
                 and not p.mux and p.sum_output == "discard")
    for k, (out, x, y, dot) in enumerate(((p.ab_output, p.a, p.b, p.ab_dot),
                                          (p.cd_output, p.c, p.d, p.cd_dot))):
        if k == 1 and cd_unused:
            continue                    # nvparse leaves an absent CD at zero and discard
        if y == one and not dot:
            # "r = x;" is nvparse's x * unsigned_invert(zero)
            lines.append((f"{indent}{_out(out, alpha)} = {_general_input(x, alpha)};",
                          _line(x)))
            continue
        op = " . " if dot else " * "
        lines.append((f"{indent}{_out(out, alpha)} = {_general_input(x, alpha)}{op}"
                      f"{_general_input(y, alpha)};", _line(x, y)))
    if p.mux or p.sum_output != "discard":
        lines.append((f"{indent}{_out(p.sum_output, alpha)} = {'mux' if p.mux else 'sum'}();",
                      None))
    if (p.bias, p.scale) != (0.0, 1.0):
        lines.append((f"{indent}{ir.SCALE_BIAS[(p.bias, p.scale)]}();", None))
    return lines


def _portion_is_zeroed(p: ir.Portion, alpha: bool) -> bool:
    return p == ir.Portion.zeroed(alpha)


def format_program(prog: ir.Program, comments: bool = False) -> str:
    """The ``!!RC1.0`` text of a configuration.

    Parameters
    ----------
    prog : gpuemu.rc.ir.Program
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
    """The lines of the ``!!RC1.0`` text, each with the source line it comes from (or None).

    Returns
    -------
    list of (str, int or None)
    """
    out = [("!!RC1.0", None)]
    if prog.const0 is not None:
        out.append((_const("const0", prog.const0), None))
    if prog.const1 is not None:
        out.append((_const("const1", prog.const1), None))
    zero_stage = ir.Stage(ir.Portion.zeroed(False), ir.Portion.zeroed(True))
    stages = prog.stages
    if len(stages) == 1 and stages[0] == zero_stage:
        stages = ()     # nvparse adds this stage itself when there is none
    for s in stages:
        out.append(("{", s.pos.line if s.pos is not None else None))
        if s.const0 is not None:
            out.append(("  " + _const("const0", s.const0), None))
        if s.const1 is not None:
            out.append(("  " + _const("const1", s.const1), None))
        both_zero = _portion_is_zeroed(s.rgb, False) and _portion_is_zeroed(s.alpha, True)
        for name, p, alpha in (("rgb", s.rgb, False), ("alpha", s.alpha, True)):
            if _portion_is_zeroed(p, alpha) and not (both_zero and name == "rgb"):
                continue
            out.append((f"  {name} {{", p.pos.line if p.pos is not None else None))
            out.extend(_portion_lines(p, alpha, "    "))
            out.append(("  }", None))
        out.append(("}", None))
    f = prog.final
    if f.color_sum_clamp:
        out.append(("clamp_color_sum();", None))
    if f.e != ir.ZERO_INPUT_RGB or f.f != ir.ZERO_INPUT_RGB:
        out.append((f"final_product = {_final_input(f.e)} * {_final_input(f.f)};",
                    _line(f.e, f.f)))
    z = ir.ZERO_INPUT_RGB
    if f.a == f.b == f.c == z:
        out.append((f"out.rgb = {_final_input(f.d)};", _line(f.d)))
    elif f.c == z and f.a.register != "color_sum":
        plus = "" if f.d == z else f" + {_final_input(f.d)}"
        out.append((f"out.rgb = {_final_input(f.a)} * {_final_input(f.b)}{plus};",
                    _line(f.a, f.b, f.d)))
    else:
        out.append((f"out.rgb = lerp({_final_input(f.a)}, {_final_input(f.b)}, "
                    f"{_final_input(f.c)}) + {_final_input(f.d)};", _line(f.a, f.b, f.c, f.d)))
    out.append((f"out.a = {_final_input(f.g)};", _line(f.g)))
    return out
