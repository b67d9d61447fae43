"""A :class:`gpuemu.ts.ir.Program` back to ``!!TS1.0`` text, so that ``parse(format(p)) == p``.

The text form can express only what nvparse's statements set; a configuration built in Python
with state no statement sets (a lone DOT_PRODUCT stage, a non-default offset matrix on a
TEXTURE_2D stage, ...) raises ``ValueError`` naming the unit and the state.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink
from ..lang.comments import weave
from ..lang.literals import decimal_text
from . import ir
from .lexer import tokenize
from .parser import CONST_EYE_GROUPS, DOT_GROUPS, SIMPLE, OFFSET, DEPENDENT

__all__ = ["format_program", "format_lines"]

_SIMPLE_NAME = {op: name for name, op in SIMPLE.items()}
_OFFSET_NAME = {op: name for name, (op, _) in OFFSET.items()}
_DEPENDENT_NAME = {op: name for name, op in DEPENDENT.items()}
_COND = {"GEQUAL": "GEQUAL_TO_ZERO", "LESS": "LESS_THAN_ZERO"}


def _num(x: float) -> str:
    # Positional notation: the !!TS1.0 lexer has no exponent syntax. An infinity is what an
    # overlong literal reads as, so it is written as one.
    if x != x:
        raise ValueError(f"{x!r} cannot be written in !!TS1.0 (no literal reads as NaN)")
    return decimal_text(x)


def _check_defaults(unit: int, st: ir.Stage, keep: set) -> None:
    default = ir.Stage(st.operation)
    for name in ("cull_modes", "previous_input", "mapping", "offset_matrix", "offset_scale",
                 "offset_bias", "const_eye"):
        if name not in keep and getattr(st, name) != getattr(default, name):
            raise ValueError(f"texture unit {unit}: {name}={getattr(st, name)!r} cannot be "
                             f"expressed by a !!TS1.0 statement for {st.operation}")


def _mv(st: ir.Stage) -> str:
    ref = f"tex{st.previous_input}"
    return f"expand({ref})" if st.mapping == "EXPAND_NORMAL" else ref


def _group_at(stages, unit: int, nvparse_bugs: bool):
    """The dot-product group (name, parts) that starts at ``unit``, or None."""
    ops = tuple(s.operation for s in stages[unit:unit + 3])
    candidates = []
    for name, parts in DOT_GROUPS.items():
        if nvparse_bugs and name == "3d":
            parts = ("DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_2D")
        candidates.append((name, parts))
    for name, parts in candidates:
        if ops[:len(parts)] == parts:
            return name, parts
    return None


def format_program(program: ir.Program, comments: bool = False) -> str:
    """Write ``program`` as ``!!TS1.0`` text, one statement per texture unit.

    ``comments``: keep the comments of the text the program was parsed from (``program.text``)
    next to the statements they were next to (see :mod:`gpuemu.lang.comments`).

    Raises
    ------
    ValueError
        If some state cannot be expressed by nvparse statements.
    """
    lines = format_lines(program)
    if comments and program.text:
        return weave(lines, tokenize(program.text, DiagnosticSink(program.text), comments=True))
    return "\n".join(text for text, _ in lines) + "\n"


def format_lines(program: ir.Program) -> list:
    """The statements of ``program``, each with the source line it comes from (or None).

    Returns
    -------
    list of (str, int or None)
    """
    stages = program.stages
    out = [("!!TS1.0", None)]
    unit = 0
    while unit < len(stages):
        st = stages[unit]
        op = st.operation
        if op in _SIMPLE_NAME:
            _check_defaults(unit, st, set())
            out.append(_at(st, f"{_SIMPLE_NAME[op]}();"))
        elif op == "CULL_FRAGMENT":
            _check_defaults(unit, st, {"cull_modes"})
            out.append(_at(st, "cull_fragment(" + ", ".join(_COND[m] for m in st.cull_modes)
                           + ");"))
        elif op in _OFFSET_NAME:
            scaled = op.endswith("_SCALE")
            _check_defaults(unit, st, {"previous_input", "offset_matrix", "offset_scale", "offset_bias"}
                            if scaled else {"previous_input", "offset_matrix"})
            vals = list(st.offset_matrix) + ([st.offset_scale, st.offset_bias] if scaled else [])
            out.append(_at(st, f"{_OFFSET_NAME[op]}(tex{st.previous_input}, "
                           + ", ".join(_num(v) for v in vals) + ");"))
        elif op in _DEPENDENT_NAME:
            _check_defaults(unit, st, {"previous_input"})
            out.append(_at(st, f"{_DEPENDENT_NAME[op]}(tex{st.previous_input});"))
        else:
            found = _group_at(stages, unit, program.nvparse_bugs)
            if found is None:
                raise ValueError(f"texture unit {unit}: {op} is not the start of a dot-product "
                                 f"group that a !!TS1.0 statement can express")
            name, parts = found
            n = len(parts)
            for k in range(1, n + 1):
                part = stages[unit + k - 1]
                keep = {"previous_input", "mapping"}
                args = [_mv(part)]
                if name in CONST_EYE_GROUPS and k == n:
                    keep.add("const_eye")
                    if program.nvparse_bugs and part.const_eye != (0.0, 0.0, 0.0):
                        raise ValueError(f"texture unit {unit + k - 1}: with nvparse_bugs the "
                                         f"constant eye is always (0,0,0), got {part.const_eye}")
                _check_defaults(unit + k - 1, part, keep)
                if name in CONST_EYE_GROUPS and k == 1:
                    eye = stages[unit + n - 1].const_eye
                    args += [_num(e) for e in eye]
                out.append(_at(part, f"dot_product_{name}_{k}of{n}(" + ", ".join(args) + ");"))
            unit += n
            continue
        unit += 1
    return out


def _at(stage: ir.Stage, text: str) -> tuple:
    return text, stage.pos.line if stage.pos is not None else None
