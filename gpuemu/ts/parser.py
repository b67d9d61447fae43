"""``!!TS1.0`` text to a checked :class:`gpuemu.ts.ir.Program` (NVPARSE_FORMATS.md section 1).

Every statement configures the next texture unit (0, 1, 2, 3); units without a statement get
``nop()`` (NONE). The checks are nvparse's (``InstList::Validate``) plus the GL
INVALID_OPERATION rules of TexEnv (TS 3.8.13.2), each reported with a line and column; one run
reports every error it can find.

``nvparse_bugs=True`` reproduces the two documented nvparse bugs literally:

1. ``dot_product_3d_3of3`` sets DOT_PRODUCT_TEXTURE_2D_NV instead of DOT_PRODUCT_TEXTURE_3D_NV;
2. ``*_const_eye_*``: the eye vector written on the ``1of3`` statement is dropped and the
   ``3of3`` stage gets CONST_EYE_NV = (0, 0, 0).

The default (``False``) gives what the statements were meant to do.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..diagnostics import DiagnosticSink, SourcePos
from ..lang.cursor import Cursor
from . import ir
from .lexer import Token, tokenize

__all__ = ["parse", "STATEMENTS", "DOT_GROUPS"]

# Simple statements: name -> operation (no arguments).
SIMPLE = {
    "nop": "NONE",
    "texture_1d": "TEXTURE_1D",
    "texture_2d": "TEXTURE_2D",
    "texture_rectangle": "TEXTURE_RECTANGLE",
    "texture_3d": "TEXTURE_3D",
    "texture_cube_map": "TEXTURE_CUBE_MAP",
    "pass_through": "PASS_THROUGH",
}
OFFSET = {
    "offset_2d": ("OFFSET_TEXTURE_2D", False),
    "offset_2d_scale": ("OFFSET_TEXTURE_2D_SCALE", True),
    "offset_rectangle": ("OFFSET_TEXTURE_RECTANGLE", False),
    "offset_rectangle_scale": ("OFFSET_TEXTURE_RECTANGLE_SCALE", True),
}
DEPENDENT = {"dependent_ar": "DEPENDENT_AR_TEXTURE_2D", "dependent_gb": "DEPENDENT_GB_TEXTURE_2D"}

# Multi-stage dot-product macros: group name -> operations of its parts, in unit order.
DOT_GROUPS = {
    "2d": ("DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_2D"),
    "rectangle": ("DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_RECTANGLE"),
    "depth_replace": ("DOT_PRODUCT", "DOT_PRODUCT_DEPTH_REPLACE"),
    "3d": ("DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_3D"),
    "cube_map": ("DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_TEXTURE_CUBE_MAP"),
    "reflect_cube_map_eye_from_qs": ("DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_REFLECT_CUBE_MAP"),
    "reflect_cube_map_const_eye":
        ("DOT_PRODUCT", "DOT_PRODUCT", "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"),
    "cube_map_and_reflect_cube_map_eye_from_qs":
        ("DOT_PRODUCT", "DOT_PRODUCT_DIFFUSE_CUBE_MAP", "DOT_PRODUCT_REFLECT_CUBE_MAP"),
    "cube_map_and_reflect_cube_map_const_eye":
        ("DOT_PRODUCT", "DOT_PRODUCT_DIFFUSE_CUBE_MAP", "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"),
}
CONST_EYE_GROUPS = frozenset({"reflect_cube_map_const_eye", "cube_map_and_reflect_cube_map_const_eye"})

STATEMENTS = (
    list(SIMPLE) + ["cull_fragment"] + list(OFFSET) + list(DEPENDENT)
    + [f"dot_product_{g}_{k}of{len(ops)}" for g, ops in DOT_GROUPS.items()
       for k in range(1, len(ops) + 1)]
)
_DOT_STATEMENT = {
    f"dot_product_{g}_{k}of{len(ops)}": (g, k, len(ops))
    for g, ops in DOT_GROUPS.items() for k in range(1, len(ops) + 1)
}
CULL_WORDS = {"GEQUAL_TO_ZERO": "GEQUAL", "LESS_THAN_ZERO": "LESS"}
# The nvparse lexer knows tex0..tex2 only: nothing can depend on the last of four units.
TEX_WORDS = {"tex0": 0, "tex1": 1, "tex2": 2}


@dataclass
class _Arg:
    kind: str          # "tex", "number", "cond"
    value: object
    expand: bool
    tok: Token


@dataclass
class _Statement:
    name: str
    args: list
    tok: Token


class _Parser(Cursor):
    def __init__(self, text: str, source: str, nvparse_bugs: bool):
        sink = DiagnosticSink(text, source)
        super().__init__(tokenize(text, sink), sink)
        self.text = text
        self.nvparse_bugs = nvparse_bugs

    # -- token helpers -------------------------------------------------------------------
    def expect(self, text: str) -> bool:
        tok = self.tok
        if tok.text == text and tok.kind == "punct":
            self.advance()
            return True
        shown = "end of text" if tok.kind == "eof" else repr(tok.text)
        self.error(tok, f"expected '{text}', found {shown}")
        return False

    def skip_to_semicolon(self) -> None:
        while self.tok.kind != "eof" and self.tok.text != ";":
            self.advance()
        if self.tok.text == ";":
            self.advance()

    # -- grammar -------------------------------------------------------------------------
    def statements(self) -> list[_Statement]:
        out = []
        while self.tok.kind != "eof":
            st = self.statement()
            if st is not None:
                out.append(st)
        return out

    def statement(self) -> _Statement | None:
        tok = self.advance()
        if tok.kind != "word":
            self.error(tok, f"expected a texture shader instruction, found {tok.text!r}")
            self.skip_to_semicolon()
            return None
        if tok.text not in STATEMENTS:
            self.error(tok, f"unrecognized texture shader instruction '{tok.text}'")
            self.skip_to_semicolon()
            return None
        if not self.expect("("):
            self.skip_to_semicolon()
            return None
        args = []
        if self.tok.text != ")":
            while True:
                arg = self.argument()
                if arg is None:
                    self.skip_to_semicolon()
                    return None
                args.append(arg)
                if self.tok.text == ",":
                    self.advance()
                    continue
                break
        if not self.expect(")"):
            self.skip_to_semicolon()
            return None
        if not self.expect(";"):
            self.skip_to_semicolon()
            return None
        return _Statement(tok.text, args, tok)

    def argument(self) -> _Arg | None:
        tok = self.advance()
        if tok.kind == "number":
            return _Arg("number", float(tok.text), False, tok)
        if tok.kind == "word":
            if tok.text in TEX_WORDS:
                return _Arg("tex", TEX_WORDS[tok.text], False, tok)
            if tok.text in CULL_WORDS:
                return _Arg("cond", CULL_WORDS[tok.text], False, tok)
            if tok.text == "expand":
                if not self.expect("("):
                    return None
                inner = self.advance()
                if inner.kind != "word" or inner.text not in TEX_WORDS:
                    self.error(inner, self._not_tex_message(inner, "expand() takes"))
                    return None
                if not self.expect(")"):
                    return None
                return _Arg("tex", TEX_WORDS[inner.text], True, tok)
            self.error(tok, self._not_tex_message(tok, "unrecognized token; an argument is"))
            return None
        shown = "end of text" if tok.kind == "eof" else repr(tok.text)
        self.error(tok, f"expected an argument, found {shown}")
        return None

    @staticmethod
    def _not_tex_message(tok: Token, lead: str) -> str:
        if tok.text.startswith("tex") and tok.text[3:].isdigit():
            return (f"'{tok.text}' is not a previous texture unit reference: only tex0, tex1 "
                    f"and tex2 exist (nothing can read the last of four units)")
        return f"{lead} tex0, tex1, tex2, expand(texN), a number, GEQUAL_TO_ZERO or LESS_THAN_ZERO; found '{tok.text}'"

    # -- checking and lowering to stages ---------------------------------------------------
    def check_args(self, st: _Statement, kinds: tuple) -> bool:
        """Check argument count and kinds (``"tex"``, ``"mv"`` = tex with expand, number, cond)."""
        if len(st.args) != len(kinds):
            self.error(st.tok, f"'{st.name}' takes {len(kinds)} argument"
                               f"{'s' if len(kinds) != 1 else ''}, got {len(st.args)}")
            return False
        ok = True
        for arg, kind in zip(st.args, kinds):
            want = "tex" if kind == "mv" else kind
            if arg.kind != want:
                names = {"tex": "a texture unit reference (tex0, tex1, tex2)",
                         "number": "a number", "cond": "GEQUAL_TO_ZERO or LESS_THAN_ZERO"}
                self.error(arg.tok, f"'{st.name}': expected {names[want]}, found '{arg.tok.text}'")
                ok = False
            elif arg.expand and kind != "mv":
                self.error(arg.tok, f"'{st.name}': expand() is allowed only on dot-product statements")
                ok = False
        return ok

    def lower(self, statements: list[_Statement]) -> tuple:
        stages: list[ir.Stage] = []
        # Per unit: (statement name, group name or None, part k, parts n) for reference checks.
        info: list[tuple] = []
        pending_eye: tuple | None = None
        for unit, st in enumerate(statements):
            if unit >= ir.NUM_TEXTURE_UNITS:
                self.error(st.tok, f"too many texture shader stages: '{st.name}' would configure "
                                   f"texture unit {unit}, but there are only "
                                   f"{ir.NUM_TEXTURE_UNITS} units (one statement per unit)")
                continue
            pos = SourcePos(st.tok.line, st.tok.column)
            if info:
                pname, pgroup, pk, pn = info[-1]
                cont = _DOT_STATEMENT.get(st.name)
                if pgroup is not None and pk < pn and cont != (pgroup, pk + 1, pn):
                    nxt = f"dot_product_{pgroup}_{pk + 1}of{pn}"
                    self.error(statements[unit - 1].tok,
                               f"'{pname}' must be followed by '{nxt}' in the next texture unit")
            stage, meta = self.lower_one(unit, st, pos, statements, info)
            if meta and meta[0] in CONST_EYE_GROUPS:
                group, k, n = meta
                if k == 1:
                    pending_eye = tuple(a.value for a in st.args[1:4]) if len(st.args) == 4 else None
                if k == n and stage is not None:
                    if self.nvparse_bugs:
                        # nvparse sets CONST_EYE from the 3of3 statement's own (unused) slots.
                        stage = stage.with_(const_eye=(0.0, 0.0, 0.0))
                    elif pending_eye is not None:
                        stage = stage.with_(const_eye=pending_eye)
            if stage is None:
                stage = ir.Stage(pos=pos)
            if not ir.allowed_on_unit(stage.operation, unit):
                self.error(st.tok, f"INVALID_OPERATION: '{st.name}' sets {stage.operation}, which "
                                   f"is not allowed on texture unit {unit}")
            stages.append(stage)
            info.append((st.name,) + (meta if meta else (None, 1, 1)))
        # A dot-product macro must be completed in the following units.
        if info:
            name, group, k, n = info[-1]
            if group is not None and k < n:
                st = statements[min(len(statements), ir.NUM_TEXTURE_UNITS) - 1]
                nxt = f"dot_product_{group}_{k + 1}of{n}"
                self.error(st.tok, f"'{name}' must be followed by '{nxt}' in the next texture unit")
        while len(stages) < ir.NUM_TEXTURE_UNITS:
            stages.append(ir.Stage())
        return tuple(stages)

    def check_reference(self, st: _Statement, arg: _Arg, unit: int, first_unit: int,
                        info: list) -> None:
        n = arg.value
        if n >= first_unit:
            where = (f"the first unit of its dot-product group (unit {first_unit})"
                     if first_unit != unit else f"this statement's unit ({unit})")
            self.error(arg.tok, f"'{st.name}': tex{n} must name a texture unit before {where}")
            return
        name, group, k, parts = info[n]
        if name == "nop" or name == "cull_fragment" or (group is not None and k < parts):
            self.error(arg.tok, f"'{st.name}': tex{n} does not produce an RGBA result "
                                f"(unit {n} is '{name}')")

    def lower_one(self, unit, st, pos, statements, info):
        name = st.name
        if name in SIMPLE:
            if not self.check_args(st, ()):
                return None, None
            return ir.Stage(SIMPLE[name], pos=pos), None
        if name == "cull_fragment":
            if not self.check_args(st, ("cond",) * 4):
                return None, None
            return ir.Stage("CULL_FRAGMENT", cull_modes=tuple(a.value for a in st.args), pos=pos), None
        if name in OFFSET:
            op, scaled = OFFSET[name]
            kinds = ("tex",) + ("number",) * (6 if scaled else 4)
            if not self.check_args(st, kinds):
                return None, None
            self.check_reference(st, st.args[0], unit, unit, info)
            vals = [a.value for a in st.args[1:]]
            kw = dict(offset_matrix=tuple(vals[:4]))
            if scaled:
                kw.update(offset_scale=vals[4], offset_bias=vals[5])
            return ir.Stage(op, previous_input=st.args[0].value, pos=pos, **kw), None
        if name in DEPENDENT:
            if not self.check_args(st, ("tex",)):
                return None, None
            self.check_reference(st, st.args[0], unit, unit, info)
            return ir.Stage(DEPENDENT[name], previous_input=st.args[0].value, pos=pos), None
        group, k, n = _DOT_STATEMENT[name]
        meta = (group, k, n)
        kinds = ("mv", "number", "number", "number") if (group in CONST_EYE_GROUPS and k == 1) else ("mv",)
        # The group must continue the previous unit's statement (k-of-n after (k-1)-of-n).
        if k > 1:
            prev = info[unit - 1] if unit >= 1 else None
            if prev is None or prev[1] != group or prev[2] != k - 1:
                self.error(st.tok, f"'{name}' must directly follow 'dot_product_{group}_{k - 1}of{n}'")
        if not self.check_args(st, kinds):
            return None, meta
        first_unit = unit - (k - 1)
        self.check_reference(st, st.args[0], unit, max(first_unit, 0), info)
        op = DOT_GROUPS[group][k - 1]
        if self.nvparse_bugs and group == "3d" and k == 3:
            op = "DOT_PRODUCT_TEXTURE_2D"   # nvparse bug 1 (ts1.0_inst.cpp)
        mapping = "EXPAND_NORMAL" if st.args[0].expand else "UNSIGNED_IDENTITY"
        return ir.Stage(op, previous_input=st.args[0].value, mapping=mapping, pos=pos), meta


def parse(text: str, source: str = "<string>", *, nvparse_bugs: bool = False) -> ir.Program:
    """Parse and check a ``!!TS1.0`` text.

    Parameters
    ----------
    text : str
        The program, starting with ``!!TS1.0``.
    source : str
        Name for messages.
    nvparse_bugs : bool
        Reproduce nvparse's documented bugs literally (see module docstring).

    Raises
    ------
    gpuemu.ProgramError
        With every error found, each as ``source:line:col: error: message``.
    """
    p = _Parser(text, source, nvparse_bugs)
    statements = p.statements()
    if not statements and not p.sink.errors:
        tok = p.tok
        p.error(tok, "empty texture shader program: at least one statement such as 'nop();' is required")
    stages = p.lower(statements)
    p.sink.raise_if_errors(sort=True)
    return ir.Program(stages, nvparse_bugs, source=source, text=text)
