"""``!!ATIfs1.0`` text -> checked :mod:`gpuemu.afs.ir` (ATI_text_fragment_shader §3.10.1).

Every syntax rule and all fourteen semantic restrictions of the spec (plus the API errors of
ATI_fragment_shader that a text can trigger, FAITHFULNESS 62-70) are checked, each reported
with its position; one run reports every error it can.

Choices where the text leaves a gap (see docs/ati_fragment_shader.md):

* the BNF omits the commas the examples write (``SampleMap r0, t0.str;``,
  ``MUL r0, r1, r2;``); commas are required;
* ``<optionalSaturate>`` has no empty alternative in the BNF; ``.sat`` is read as optional;
* a program needs an output pass (an empty program has no defined color).
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink, SourcePos
from ..lang.cursor import Cursor
from ..lang.literals import int_text, int_value
from . import ir
from .lexer import Token, tokenize

__all__ = ["parse"]

_MASKS = frozenset(m for m in (
    "r", "g", "rg", "b", "rb", "gb", "rgb", "a", "ra", "ga", "rga", "ba", "rba", "gba", "rgba"))
_HINTS = {
    "COND0": "the extension's token is CND0",
    "COND": "the extension's token is CND",
    "DOT2_ADD": "the text form's token is DOT2ADD",
    "SampleMapATI": "the text form's token is SampleMap",
    "PassTexCoordATI": "the text form's token is PassTexCoord",
}
_ARG_MODS = ("neg", "2x", "bias", "comp")
_STATEMENT_WORDS = frozenset(ir.OPCODE_ARITY) | frozenset(_HINTS) | frozenset({
    "PassTexCoord", "SampleMap", "StartPrelimPass", "StartOutputPass", "EndPass",
    "StartConstants", "EndConstants", "CONSTANT"})


class _Sync(Exception):
    pass


class _Parser(Cursor):
    def __init__(self, text: str, source: str, texture_units: int = ir.NUM_TEXTURE_UNITS):
        self.units = texture_units
        self.text = text
        self.source = source
        sink = DiagnosticSink(text, source)
        super().__init__(tokenize(text, sink), sink)
        self.consts = {}          # index -> ConstBinding
        self.families = {}        # texcoord set -> ("str" | "stq", first token)

    @staticmethod
    def _found(t: Token) -> str:
        if t.kind == "eof":
            return "end of text"
        return repr("." + t.value) if t.kind == "suffix" else repr(t.value)

    def expect_punct(self, value: str) -> Token:
        if self.tok.kind == "punct" and self.tok.value == value:
            return self.advance()
        self.error(self.tok, f"expected '{value}', found {self._found(self.tok)}")
        raise _Sync()

    def expect_word(self, value: str) -> Token:
        if self.tok.kind == "word" and self.tok.value == value:
            return self.advance()
        self.error(self.tok, f"expected '{value}', found {self._found(self.tok)}")
        raise _Sync()

    def sync(self) -> None:
        """Skip past the next ';' - or stop before an instruction word that starts a later
        line, so that one missing ';' does not hide the errors of the lines after it."""
        line = self.tok.line
        while self.tok.kind != "eof" and not (self.tok.kind == "punct" and self.tok.value == ";"):
            t = self.tok
            if t.line > line and t.kind == "word" and t.value in _STATEMENT_WORDS:
                return
            self.advance()
        if self.tok.kind != "eof":
            self.advance()

    def is_word(self, value: str) -> bool:
        return self.tok.kind == "word" and self.tok.value == value

    @staticmethod
    def pos(t: Token) -> SourcePos:
        return SourcePos(t.line, t.column)

    # -- program -------------------------------------------------------------------------
    def program(self) -> ir.Program:
        if self.is_word("StartConstants"):
            self.constants_block()
        passes = []
        prelim_tok = None
        if self.is_word("StartPrelimPass"):
            prelim_tok = self.tok
            passes.append(self.pass_block("StartPrelimPass", index=0, last=False))
        has_output = False
        if self.is_word("StartOutputPass"):
            passes.append(self.pass_block("StartOutputPass", index=len(passes), last=True))
            has_output = True
        if self.tok.kind != "eof":
            t = self.tok
            if t.kind == "word" and t.value in ("StartPrelimPass", "StartConstants"):
                self.error(t, f"'{t.value}' must come before the output pass")
            elif t.kind == "word" and (t.value in ir.OPCODE_ARITY or t.value in _HINTS
                                       or t.value in ("PassTexCoord", "SampleMap")):
                self.error(t, "instructions must be inside 'StartOutputPass;' ... 'EndPass;' "
                              "(or 'StartPrelimPass;' ... 'EndPass;')")
                self.statements_for_diagnostics()
            else:
                self.error(t, f"unexpected {self._found(t)} (expected StartConstants, "
                              "StartPrelimPass or StartOutputPass)")
        if not has_output:
            where = prelim_tok if prelim_tok is not None else self.toks[-1]
            self.error(where, "the program has no output pass ('StartOutputPass;' ... "
                              "'EndPass;')")
        self.sink.raise_if_errors()
        consts = tuple(self.consts[k] for k in sorted(self.consts))
        return ir.Program(tuple(passes), consts, source=self.source, text=self.text)

    def statements_for_diagnostics(self) -> None:
        """Check stray statements outside a pass so their own errors are reported too."""
        routes, stmts = [], []
        while self.tok.kind != "eof":
            t = self.tok
            if t.kind == "word" and t.value in ("StartPrelimPass", "StartOutputPass",
                                                  "StartConstants", "EndPass"):
                self.advance()
                self.sync()
                continue
            try:
                self.statement(routes, stmts, first_pass=True, last=True, dsts={})
            except _Sync:
                self.sync()

    # -- constants -----------------------------------------------------------------------
    def constants_block(self) -> None:
        self.advance()
        try:
            self.expect_punct(";")
        except _Sync:
            self.sync()
        while not self.is_word("EndConstants") and self.tok.kind != "eof":
            t = self.tok
            try:
                if not self.is_word("CONSTANT"):
                    self.error(t, f"expected 'CONSTANT' or 'EndConstants', found {self._found(t)}")
                    raise _Sync()
                self.advance()
                name = self.tok
                idx = self.const_name(name)
                self.advance()
                self.expect_punct("=")
                b = self.binding(idx if idx is not None else 0, name)
                self.expect_punct(";")
                if idx is not None:
                    if idx in self.consts:
                        self.error(name, f"constant c{idx} is bound more than once")
                    else:
                        self.consts[idx] = b
            except _Sync:
                self.sync()
        if self.is_word("EndConstants"):
            self.advance()
            try:
                self.expect_punct(";")
            except _Sync:
                self.sync()
        else:
            self.error(self.tok, "missing 'EndConstants;'")

    def const_name(self, t: Token):
        if t.kind == "word" and len(t.value) == 2 and t.value[0] == "c" and t.value[1].isdigit():
            k = int(t.value[1])
            if k < ir.NUM_CONSTANTS:
                return k
        if t.kind == "word" and t.value.startswith("c") and t.value[1:].isdigit():
            self.error(t, f"there is no program constant {t.value} (c0 .. c7)")
        else:
            self.error(t, f"expected a program constant c0 .. c7, found {self._found(t)}")
        raise _Sync()

    def binding(self, idx: int, name: Token) -> ir.ConstBinding:
        t = self.tok
        if self.is_word("program"):
            self.advance()
            s = self.tok
            if s.kind != "suffix" or s.value not in ("env", "local"):
                self.error(s, f"expected '.env' or '.local', found {self._found(s)}")
                raise _Sync()
            self.advance()
            self.expect_punct("[")
            nt = self.tok
            if nt.kind != "num" or not nt.value.isdigit():
                self.error(nt, f"expected an integer parameter number, found {self._found(nt)}")
                raise _Sync()
            self.advance()
            self.expect_punct("]")
            k = int_value(nt.value)
            if k > 7:
                self.error(nt, f"program.{s.value}[{int_text(nt.value.lstrip('0') or '0')}]: "
                               "the parameter number must be 0 .. 7")
            return ir.ConstBinding(idx, s.value, param=k, pos=self.pos(name))
        if t.kind == "punct" and t.value == "{":
            self.advance()
            vals = [self.normalized_float()]
            while self.tok.kind == "punct" and self.tok.value == ",":
                self.advance()
                vals.append(self.normalized_float())
            close = self.expect_punct("}")
            if len(vals) > 4:
                self.error(close, f"a literal constant has at most 4 components, not {len(vals)}")
                vals = vals[:4]
            return ir.ConstBinding(idx, "literal", values=tuple(vals), pos=self.pos(name))
        self.error(t, f"expected program.env[n], program.local[n] or {{...}}, found "
                      f"{self._found(t)}")
        raise _Sync()

    def normalized_float(self) -> float:
        t = self.tok
        sign = 1.0
        if t.kind == "punct" and t.value in "+-":
            sign = -1.0 if t.value == "-" else 1.0
            self.advance()
        nt = self.tok
        if nt.kind != "num":
            self.error(nt, f"expected a number, found {self._found(nt)}")
            raise _Sync()
        self.advance()
        v = sign * float(nt.value)
        if not (0.0 <= v <= 1.0):
            self.error(t, f"literal constant {v:g} is outside [0, 1] (a normalizedFloat)")
        return v

    # -- passes --------------------------------------------------------------------------
    def pass_block(self, start: str, index: int, last: bool) -> ir.Pass:
        head = self.advance()
        try:
            self.expect_punct(";")
        except _Sync:
            self.sync()
        first_pass = index == 0
        routes, stmts, dsts = [], [], {}
        while not self.is_word("EndPass") and self.tok.kind != "eof":
            t = self.tok
            if t.kind == "word" and t.value in ("StartPrelimPass", "StartOutputPass",
                                                  "StartConstants"):
                self.error(t, f"missing 'EndPass;' before '{t.value}'")
                break
            try:
                self.statement(routes, stmts, first_pass, last, dsts)
            except _Sync:
                self.sync()
        if self.is_word("EndPass"):
            self.advance()
            try:
                self.expect_punct(";")
            except _Sync:
                self.sync()
        elif not (self.tok.kind == "word"):
            self.error(self.tok, f"missing 'EndPass;' closing '{start}'")
        if start == "StartPrelimPass" and not stmts:
            self.error(head, "a preliminary pass must contain at least one ALU instruction")
        pairs = self.make_pairs(stmts)
        if len(pairs) > ir.MAX_PAIRS_PER_PASS:
            self.error(stmts[-1][0] if stmts else head,
                       f"{len(pairs)} instruction pairs in one pass; at most "
                       f"{ir.MAX_PAIRS_PER_PASS} are allowed")
        return ir.Pass(tuple(routes), tuple(pairs))

    def statement(self, routes, stmts, first_pass, last, dsts) -> None:
        t = self.tok
        if t.kind == "word" and t.value in ("PassTexCoord", "SampleMap"):
            self.advance()
            if stmts:
                self.error(t, f"{t.value} must come before the ALU instructions of its pass")
            r = self.route(t, first_pass, dsts)
            if r is not None:
                routes.append(r)
            return
        if t.kind == "word" and t.value in ir.OPCODE_ARITY:
            self.advance()
            stmts.append(self.alu(t, last))
            return
        if t.kind == "word" and t.value in _HINTS:
            self.error(t, f"unknown instruction {t.value!r} ({_HINTS[t.value]})")
        elif t.kind == "word" and t.value.upper() in ir.OPCODE_ARITY:
            self.error(t, f"unknown instruction {t.value!r} (instruction names are upper case: "
                          f"{t.value.upper()})")
        else:
            self.error(t, f"unknown instruction {self._found(t)}")
        raise _Sync()

    def reg_index(self, t: Token, what: str = "register") -> int:
        if t.kind == "word" and len(t.value) >= 2 and t.value[0] == "r" and t.value[1:].isdigit():
            k = int_value(t.value[1:])
            if k < min(ir.NUM_REGISTERS, self.units):
                return k
            if k < ir.NUM_REGISTERS:
                self.error(t, f"register {t.value} is numbered at or above the number of texture "
                              f"units ({self.units})")
            else:
                self.error(t, f"there is no register {t.value} (r0 .. r5; the Radeon 8500 has "
                              f"{ir.NUM_TEXTURE_UNITS} texture units)")
            raise _Sync()
        self.error(t, f"expected a {what} r0 .. r5, found {self._found(t)}")
        raise _Sync()

    def route(self, op: Token, first_pass: bool, dsts: dict):
        dt = self.tok
        dst = self.reg_index(dt, "destination register")
        self.advance()
        self.expect_punct(",")
        st = self.tok
        if st.kind == "word" and len(st.value) >= 2 and st.value[0] == "t" and st.value[1:].isdigit():
            kind, src = "t", int_value(st.value[1:])
            if src >= ir.NUM_TEXTURE_UNITS:
                self.error(st, f"there is no texture coordinate set {st.value} (t0 .. t5)")
            elif src >= self.units:
                self.error(st, f"texture coordinate set {st.value} is numbered at or above the "
                               f"number of texture units ({self.units})")
        elif st.kind == "word" and st.value.startswith("r") and st.value[1:].isdigit():
            kind, src = "r", self.reg_index(st)
        else:
            self.error(st, f"expected a texture coordinate set t0 .. t5 or a register, found "
                           f"{self._found(st)}")
            raise _Sync()
        self.advance()
        sw = self.tok
        if sw.kind != "suffix":
            self.error(sw, "expected a coordinate selection .str, .stq, .str_dr or .stq_dq")
            raise _Sync()
        if sw.value not in ir.SWIZZLES:
            self.error(sw, f"unknown coordinate selection '.{sw.value}' (.str, .stq, .str_dr, "
                           ".stq_dq)")
            raise _Sync()
        self.advance()
        self.expect_punct(";")
        if dst in dsts:
            self.error(dt, f"register r{dst} is already written by a routing instruction in this "
                           "pass")
        dsts[dst] = dt
        if kind == "r":
            if first_pass:
                self.error(st, f"{op.value} cannot read a register ({st.value}) in the first pass")
            elif sw.value in ("stq", "stq_dq"):
                self.error(sw, f"a register source in the second pass allows only .str and "
                               f".str_dr, not '.{sw.value}'")
        elif src < ir.NUM_TEXTURE_UNITS:
            fam = "stq" if sw.value.startswith("stq") else "str"
            prev = self.families.get(src)
            if prev is None:
                self.families[src] = (fam, sw)
            elif prev[0] != fam:
                self.error(sw, f"t{src} is used with '.{prev[0]}' components at line "
                               f"{prev[1].line}; it cannot also be used with '.{fam}'")
        return ir.Route(op.value, dst, kind, src, sw.value, pos=self.pos(op))

    # -- ALU -----------------------------------------------------------------------------
    def alu(self, op: Token, last: bool):
        dt = self.tok
        dst = self.reg_index(dt, "destination register")
        self.advance()
        mask, mod, sat = None, "none", False
        stage = 0   # 0: mask allowed, 1: mod allowed, 2: sat allowed, 3: nothing
        while self.tok.kind == "suffix":
            s = self.advance()
            v = s.value
            if v in _MASKS and stage == 0:
                mask, stage = v, 1
            elif v in ir.DST_MODS and v != "none" and stage <= 1:
                mod, stage = v, 2
            elif v == "sat" and stage <= 2:
                sat, stage = True, 3
            elif v in _MASKS or v in ir.DST_MODS or v == "sat":
                if v in ir.DST_MODS and mod != "none":
                    self.error(s, f"only one of .2x .4x .8x .half .quarter .eighth may be given "
                                  f"(already '.{mod}')")
                else:
                    self.error(s, f"'.{v}' is out of order: write dst[.mask][.modifier][.sat]")
            else:
                hint = (" (write masks are in rgba order)"
                        if set(v) <= set("rgba") else "")
                self.error(s, f"unknown destination suffix '.{v}'{hint}")
        args = []
        arity = ir.OPCODE_ARITY[op.value]
        for k in range(arity):
            self.expect_punct(",")
            args.append(self.arg(last))
        if self.tok.kind == "punct" and self.tok.value == ",":
            self.error(self.tok, f"{op.value} takes {arity} argument(s)")
            raise _Sync()
        self.expect_punct(";")
        consts = {a.index for a in args if a.kind == "c"}
        if len(consts) > 2:
            self.error(op, "at most 2 different constants can be used in one instruction")
        if mask is None:
            cmask, has_a = "rgb", True
        else:
            cmask, has_a = "".join(c for c in mask if c in "rgb"), "a" in mask
        if op.value in ir.DOT_OPCODES and not cmask:
            self.error(op, f"{op.value} cannot write only alpha (.a): an alpha mask is allowed "
                           "only together with a color mask")
        # secondary color alpha (ATFS rule 12 / AFS errors)
        for a in args:
            if a.kind != "color1":
                continue
            uses_alpha = (cmask and a.rep == "a") or \
                (cmask and op.value == "DOT4" and a.rep is None) or \
                (has_a and op.value not in ir.DOT_OPCODES and a.rep in (None, "a"))
            if uses_alpha:
                self.sink.error(a.pos.line, a.pos.column,
                                "the alpha of color1 (the secondary color) cannot be used")
        return (op, dst, cmask, has_a, mod, sat, tuple(args))

    def arg(self, last: bool) -> ir.Arg:
        t = self.tok
        pos = self.pos(t)
        if t.kind == "word" and t.value[0] == "r" and t.value[1:].isdigit():
            kind, index = "r", self.reg_index(t)
        elif t.kind == "word" and t.value[0] == "c" and t.value[1:].isdigit():
            k = int_value(t.value[1:])
            if k >= ir.NUM_CONSTANTS:
                self.error(t, f"there is no program constant {t.value} (c0 .. c7)")
                raise _Sync()
            kind, index = "c", k
            if k not in self.consts:
                self.error(t, f"constant c{k} is used but not declared in the constants block")
        elif t.kind == "num" and t.value in ("0", "1"):
            kind, index = ("zero" if t.value == "0" else "one"), 0
        elif t.kind == "word" and t.value in ("color0", "color1"):
            kind, index = t.value, 0
            if not last:
                self.error(t, f"{t.value} can be used only in the output pass")
        else:
            self.error(t, f"expected an argument (r0-r5, c0-c7, 0, 1, color0, color1), found "
                          f"{self._found(t)}")
            raise _Sync()
        self.advance()
        rep = None
        mods = {}
        nxt = 0
        while self.tok.kind == "suffix":
            s = self.advance()
            v = s.value
            if v in ("r", "g", "b", "a") and rep is None and not mods:
                rep = v
            elif v in _ARG_MODS:
                k = _ARG_MODS.index(v)
                if v in mods:
                    self.error(s, f"argument modifier '.{v}' is given twice")
                elif k < nxt:
                    self.error(s, "argument modifiers must be written in the order "
                                  ".neg.2x.bias.comp")
                mods[v] = True
                nxt = max(nxt, k + 1)
            elif v in ("r", "g", "b", "a"):
                self.error(s, "the replicate selector (.r .g .b .a) comes once, before the "
                              "modifiers")
            else:
                self.error(s, f"unknown argument suffix '.{v}' (.r .g .b .a, then .neg .2x "
                              ".bias .comp)")
        return ir.Arg(kind, index, rep, neg="neg" in mods, x2="2x" in mods,
                      bias="bias" in mods, comp="comp" in mods, pos=pos)

    def make_pairs(self, stmts) -> list:
        pairs = []
        pending = None          # (ColorOp, op token) waiting for an alpha op
        for (op, dst, cmask, has_a, mod, sat, args) in stmts:
            p = self.pos(op)
            color = ir.ColorOp(op.value, dst, cmask, mod, sat, args, pos=p) if cmask else None
            alpha = ir.AlphaOp(op.value, dst, mod, sat, args, pos=p) if has_a else None
            if color is not None and alpha is not None:
                if pending is not None:
                    pairs.append(ir.Pair(pending[0], None))
                    pending = None
                pairs.append(ir.Pair(color, alpha))
            elif color is not None:
                if pending is not None:
                    pairs.append(ir.Pair(pending[0], None))
                pending = (color, op)
            elif alpha is not None:
                if pending is not None:
                    if pending[0].op == "DOT4":
                        self.error(op, "the instruction after a DOT4 that does not write alpha "
                                       "must write a color channel (it cannot be alpha only)")
                    pairs.append(ir.Pair(pending[0], alpha))
                    pending = None
                else:
                    pairs.append(ir.Pair(None, alpha))
        if pending is not None:
            pairs.append(ir.Pair(pending[0], None))
        return pairs


def parse(text: str, source: str = "<string>", texture_units: int = ir.NUM_TEXTURE_UNITS
          ) -> ir.Program:
    """Parse and check an ``!!ATIfs1.0`` text.

    ``texture_units`` is the implementation's number of texture units (6 on the Radeon 8500):
    registers and coordinate sets numbered at or above it are errors (ATFS rules 13, 14).

    Raises
    ------
    gpuemu.ProgramError
        With every error found.
    """
    p = _Parser(text, source, texture_units)
    if p.sink.errors and not text.lstrip().startswith("!!"):
        # No header at all: still report what is wrong in the statements themselves.
        p.statements_for_diagnostics()
        p.sink.raise_if_errors()
    return p.program()
