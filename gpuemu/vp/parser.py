"""Parse and check NV_vertex_program 1.0/1.1 and NV_vertex_state_program 1.0 texts.

:func:`parse` turns a program text into a checked :class:`gpuemu.vp.ir.Program`. It checks the
grammar of VP §2.14.1.7 (VSP1.0: §2.14.4; VP1.1: VP11 §2.14.A, §2.14.B) and every load-time
("fails to load") rule of the specs, reports each problem at the token that causes it, recovers
at the next ``;`` and goes on, so that one run reports every error it can. The choices made
where the specs are open are listed in ``docs/vp_assembler.md``.

:func:`parse_instructions` checks a bare instruction sequence (a *fragment*, as the slides print
them) with the per-instruction rules only.
"""
from __future__ import annotations

import re

from ..diagnostics import DiagnosticSink
from ..lang.cursor import Cursor
from ..lang.literals import int_text, int_value
from . import ir
from .lexer import EOF, HEADER, INT, PUNCT, WORD, Token, describe, tokenize

__all__ = ["parse", "parse_instructions", "HEADERS"]

HEADERS = {"!!VP1.0": "VP1.0", "!!VP1.1": "VP1.1", "!!VSP1.0": "VSP1.0"}
_KIND_HEADER = {v: k for k, v in HEADERS.items()}
_ALL_OPCODES = frozenset(ir.VP11_OPCODES)
_TEMP = re.compile(r"R(0|[1-9][0-9]*)\Z")
_COMPONENTS = "xyzw"
_POSITION_INVARIANT = "NV_position_invariant"


class _Syntax(Exception):
    """Raised after a syntax error has been reported; the caller skips to the next ``;``."""


class _Reg:
    """A register reference as written, before the context (source or destination) is checked."""

    __slots__ = ("file", "index", "relative", "tok", "ok", "mnemonic")

    def __init__(self, file, index, tok, relative=False, ok=True, mnemonic=False):
        self.file = file
        self.index = index
        self.relative = relative
        self.tok = tok
        self.ok = ok
        self.mnemonic = mnemonic


def _reg_text(file: str, index: int, relative: bool) -> str:
    if file == "c" and relative:
        return "c[A0.x]" if index == 0 else f"c[A0.x{index:+d}]"
    if file == "R":
        return f"R{index}"
    return f"{file}[{index}]"


class _Parser(Cursor):
    def __init__(self, text: str, source: str):
        self.text = text
        self.source = source
        sink = DiagnosticSink(text, source)
        self.lines = sink.lines
        super().__init__(tokenize(text, sink), sink)
        self.kind = "VP1.0"
        self.position_invariant = False
        self.instructions: list[ir.Instruction] = []
        self.count = 0
        # True once an instruction failed before its destination was known: the "does not write
        # HPOS" check would then be a guess, so it is skipped (the program fails anyway).
        self.dst_uncertain = False
        self.written_files: set = set()
        self.hpos_written = False

    # ------------------------------------------------------------------ tokens
    def is_punct(self, tok: Token, ch: str) -> bool:
        return tok.kind == PUNCT and tok.text == ch

    def is_word(self, tok: Token, text: str) -> bool:
        return tok.kind == WORD and tok.text == text

    def expect_punct(self, ch: str, context: str) -> Token:
        tok = self.tok
        if not self.is_punct(tok, ch):
            self.error(tok, f"expected '{ch}' {context}, found {describe(tok)}")
            raise _Syntax
        return self.advance()

    def recover(self) -> None:
        """Skip to just after the next ``;`` (or to ``END`` / the end of the text)."""
        while True:
            tok = self.tok
            if tok.kind == EOF or self.is_word(tok, "END"):
                return
            self.advance()
            if self.is_punct(tok, ";"):
                return

    # ------------------------------------------------------------------ program
    def program(self, allow_leading_whitespace: bool) -> ir.Program:
        head = self.tok
        if head.kind != HEADER:
            self.error(head, "program must begin with the header !!VP1.0, !!VP1.1 or !!VSP1.0, "
                             f"found {describe(head)}")
            self.raise_errors()
        if head.text not in HEADERS:
            self.error(head, f"unknown program header '{head.text}' "
                             "(expected !!VP1.0, !!VP1.1 or !!VSP1.0)")
            self.raise_errors()
        self.advance()
        self.kind = HEADERS[head.text]
        if head.offset != 0 and not allow_leading_whitespace:
            self.error(head, f"the header {head.text} must be the first characters of the program "
                             "(no whitespace or comment may precede it)")

        while self.is_word(self.tok, "OPTION"):
            self.option()

        end_tok = None
        while True:
            tok = self.tok
            if tok.kind == EOF:
                # point just after the last token, not at an empty line after it
                last = self.toks[self.i - 1] if self.i else tok
                self.error(self.lines.position(last.end), "program does not end with END")
                break
            if self.is_word(tok, "END"):
                end_tok = self.advance()
                break
            if self.is_word(tok, "OPTION"):
                self.error(tok, "OPTION must precede the instructions")
                self.option(late=True)
                continue
            self.statement()

        if end_tok is not None:
            extra = self.tok
            if extra.kind != EOF:
                self.error(extra, f"unexpected {describe(extra)} after END")

        self.whole_program_checks(end_tok)
        self.raise_errors()
        return ir.Program(
            kind=self.kind,
            instructions=tuple(self.instructions),
            position_invariant=self.position_invariant,
            source=self.source,
            text=self.text,
        )

    def fragment(self, kind: str) -> tuple:
        self.kind = kind
        while self.tok.kind != EOF:
            tok = self.tok
            if self.is_word(tok, "END") or tok.kind == HEADER:
                self.error(tok, f"unexpected {describe(tok)} in an instruction sequence")
                self.advance()
                continue
            self.statement()
        self.raise_errors()
        return tuple(self.instructions)

    def raise_errors(self):
        self.sink.raise_if_errors(sort=True)

    def option(self, late: bool = False) -> None:
        """``OPTION name ;``. A late one (after instructions) is parsed but changes nothing."""
        tok = self.advance()  # OPTION
        try:
            if self.kind != "VP1.1" and not late:
                self.error(tok, f"OPTION is only available in !!VP1.1 programs, "
                                f"not in {_KIND_HEADER[self.kind]}")
            name = self.tok
            if name.kind != WORD:
                self.error(name, f"expected an option name after OPTION, found {describe(name)}")
                raise _Syntax
            self.advance()
            if name.text != _POSITION_INVARIANT:
                self.error(name, f"unknown option '{name.text}' "
                                 f"(the only option is {_POSITION_INVARIANT})")
            elif self.kind == "VP1.1" and not late:
                self.position_invariant = True
            self.end_of_statement("after the option")
        except _Syntax:
            self.recover()

    @property
    def max_instructions(self) -> int:
        if self.position_invariant:
            return ir.MAX_INSTRUCTIONS_POSITION_INVARIANT
        return ir.MAX_INSTRUCTIONS

    def whole_program_checks(self, end_tok):
        # The spec puts the error position of whole-program rules at the end of the text
        # (PROGRAM_ERROR_POSITION_NV = len); the caret goes under END, or the end of the text.
        where = end_tok if end_tok is not None else self.tok
        if self.count == 0:
            self.error(where, "program has no instructions (the grammar requires at least one)")
            return
        if self.dst_uncertain:
            return
        if self.kind == "VSP1.0":
            if "c" not in self.written_files:
                self.error(where, "vertex state program does not write at least one program "
                                  "parameter register")
        elif not self.position_invariant and not self.hpos_written:
            self.error(where, "vertex program does not write at least one component of the "
                              "HPOS register (o[HPOS])")

    # ------------------------------------------------------------------ instructions
    def statement(self) -> None:
        try:
            self.instruction()
        except _Syntax:
            self.recover()

    def instruction(self) -> None:
        op = self.tok
        if op.kind != WORD:
            self.dst_uncertain = True
            self.error(op, f"expected an instruction, found {describe(op)}")
            raise _Syntax
        self.advance()
        name = op.text
        if name not in _ALL_OPCODES:
            self.dst_uncertain = True
            hint = ""
            if name.upper() in _ALL_OPCODES:
                hint = " (opcodes are upper case)"
            elif name.upper() in ("END", "OPTION"):
                hint = f" ({name.upper()} is upper case)"
            self.error(op, f"unknown instruction '{name}'{hint}")
            raise _Syntax
        self.count += 1
        if self.count == self.max_instructions + 1:
            if self.position_invariant:
                self.error(op, "position-invariant vertex program contains more than "
                               f"{ir.MAX_INSTRUCTIONS_POSITION_INVARIANT} instructions")
            else:
                what = "vertex state program" if self.kind == "VSP1.0" else "vertex program"
                self.error(op, f"{what} contains more than {ir.MAX_INSTRUCTIONS} instructions")
        ok = True
        if name not in ir.VP_OPCODES and self.kind != "VP1.1":
            self.error(op, f"{name} is a VP1.1 instruction; it is not available in a "
                           f"{_KIND_HEADER[self.kind]} program")
            ok = False

        try:
            dst, dst_ok = self.dst_operand(name)
        except _Syntax:
            self.dst_uncertain = True
            raise
        ok &= dst_ok
        srcs = []
        good_srcs = []  # a register already reported as wrong does not count as a read
        scalar = name in ir.SCALAR_OPCODES
        for _ in range(ir.OPCODE_ARITY[name]):
            self.expect_punct(",", f"before the next operand of {name}")
            src, src_ok, register_ok = self.src_operand(name, scalar)
            srcs.append(src)
            if register_ok:
                good_srcs.append(src)
            ok &= src_ok
        self.end_of_statement("at the end of the instruction")
        ok &= self.check_unique_reads(good_srcs)
        if ok:
            self.instructions.append(ir.Instruction(name, dst, tuple(srcs), op.pos))

    def end_of_statement(self, context: str) -> None:
        tok = self.tok
        if self.is_punct(tok, ";"):
            self.advance()
            return
        prev = self.toks[self.i - 1]
        new_line = tok.line > prev.line
        starts_statement = tok.kind == WORD and (
            tok.text in _ALL_OPCODES or tok.text in ("END", "OPTION"))
        if new_line and starts_statement:
            # A ';' forgotten at the end of a line: point just after the line's last token and
            # carry on with the next line's instruction.
            self.error(self.lines.position(prev.end),
                       f"expected ';' {context}, found {describe(tok)}")
            return
        self.error(tok, f"expected ';' {context}, found {describe(tok)}")
        raise _Syntax

    def check_unique_reads(self, srcs) -> bool:
        ok = True
        for file, what in (("c", "program parameter"), ("v", "vertex attribute")):
            first = None
            for src in srcs:
                if src.file != file:
                    continue
                if first is None:
                    first = src
                elif src.key != first.key:
                    self.error(src.pos, f"instruction sources more than one unique {what} "
                                        f"register ({_reg_text(*first.key)} and "
                                        f"{_reg_text(*src.key)})")
                    ok = False
                    break
        return ok

    # ------------------------------------------------------------------ operands
    def register(self) -> _Reg:
        tok = self.advance()
        if tok.kind != WORD:
            self.error(tok, f"expected a register, found {describe(tok)}")
            raise _Syntax
        t = tok.text
        m = _TEMP.match(t)
        if m:
            index = int_value(m.group(1))
            if index >= ir.NUM_TEMPS:
                self.error(tok, f"'R{int_text(m.group(1))}' is not a temporary register "
                                "(R0 to R11)")
                return _Reg("R", 0, tok, ok=False)
            return _Reg("R", index, tok)
        if t == "v":
            return self.attrib_register(tok)
        if t == "c":
            return self.param_register(tok)
        if t == "o":
            return self.result_register(tok)
        if t == "A0":
            self.address_suffix(tok)
            return _Reg("A", 0, tok)
        hint = ""
        if re.fullmatch(r"r[0-9]+|[VCO]|a0", t):
            hint = " (register names are case-sensitive)"
        self.error(tok, f"unknown register '{t}'{hint}")
        raise _Syntax

    def address_suffix(self, a0: Token) -> None:
        """``A0`` has been read; the address register is only ever written ``A0.x``."""
        self.expect_punct(".", "after A0 (the address register is A0.x)")
        comp = self.tok
        if not self.is_word(comp, "x"):
            self.error(comp, f"the address register is A0.x; found A0.{comp.text}")
            raise _Syntax
        self.advance()

    def attrib_register(self, tok: Token) -> _Reg:
        self.expect_punct("[", "after v")
        num = self.advance()
        reg = None
        if num.kind == INT:
            index = int_value(num.text)
            if index >= ir.NUM_ATTRIBS:
                self.error(num, f"vertex attribute register v[{int_text(num.text)}] does not exist "
                                "(v[0] to v[15])")
                reg = _Reg("v", 0, tok, ok=False)
            else:
                reg = _Reg("v", index, tok)
        elif num.kind == WORD:
            if num.text in ir.ATTRIB_INDEX:
                reg = _Reg("v", ir.ATTRIB_INDEX[num.text], tok, mnemonic=True)
            else:
                self.error(num, f"unknown vertex attribute register name '{num.text}' (OPOS, "
                                "WGHT, NRML, COL0, COL1, FOGC, TEX0 to TEX7, or 0 to 15)")
                reg = _Reg("v", 0, tok, ok=False)
        else:
            self.error(num, f"expected a vertex attribute register number or name, "
                            f"found {describe(num)}")
            raise _Syntax
        self.expect_punct("]", "after the vertex attribute register")
        return reg

    def result_register(self, tok: Token) -> _Reg:
        self.expect_punct("[", "after o")
        name = self.advance()
        if name.kind == WORD and name.text in ir.OUTPUT_INDEX:
            reg = _Reg("o", ir.OUTPUT_INDEX[name.text], tok)
        elif name.kind in (WORD, INT):
            self.error(name, f"unknown vertex result register '{name.text}' (HPOS, COL0, COL1, "
                             "BFC0, BFC1, FOGC, PSIZ, TEX0 to TEX7)")
            reg = _Reg("o", 1, tok, ok=False)
        else:
            self.error(name, f"expected a vertex result register name, found {describe(name)}")
            raise _Syntax
        self.expect_punct("]", "after the vertex result register")
        return reg

    def param_register(self, tok: Token) -> _Reg:
        self.expect_punct("[", "after c")
        first = self.advance()
        if first.kind == INT:
            index = int_value(first.text)
            reg = _Reg("c", index, tok)
            if index >= ir.NUM_PARAMS:
                self.error(first, f"program parameter register c[{int_text(first.text)}] does not "
                                  "exist (c[0] to c[95])")
                reg.ok = False
                reg.index = 0
            self.expect_punct("]", "after the program parameter number")
            return reg
        if not self.is_word(first, "A0"):
            self.error(first, "expected a program parameter number (0 to 95) or A0.x, "
                              f"found {describe(first)}")
            raise _Syntax
        self.address_suffix(first)
        reg = _Reg("c", 0, tok, relative=True)
        sign = self.tok
        if sign.kind == PUNCT and sign.text in "+-":
            self.advance()
            num = self.advance()
            if num.kind != INT:
                self.error(num, f"expected an offset after 'A0.x{sign.text}', "
                                f"found {describe(num)}")
                raise _Syntax
            k = int_value(num.text)
            if self.position_invariant:
                self.error(sign, "position-invariant vertex programs do not support relative "
                                 "addressing with an offset (only c[A0.x] is in their grammar)")
                reg.ok = False
            elif sign.text == "+" and k > 63:
                self.error(num, f"relative offset +{int_text(num.text)} out of range "
                                "(c[A0.x+0] to c[A0.x+63])")
                reg.ok = False
            elif sign.text == "-" and k > 64:
                self.error(num, f"relative offset -{int_text(num.text)} out of range "
                                "(c[A0.x-0] to c[A0.x-64])")
                reg.ok = False
            else:
                reg.index = k if sign.text == "+" else -k
        self.expect_punct("]", "after the relative address")
        return reg

    def components(self) -> tuple[str, Token | None]:
        """Read an optional ``.`` suffix; returns its letters and the ``.`` token."""
        dot = self.tok
        if not self.is_punct(dot, "."):
            return "", None
        self.advance()
        tok = self.tok
        if tok.kind != WORD:
            self.error(tok, f"expected component letters after '.', found {describe(tok)}")
            raise _Syntax
        self.advance()
        letters = tok.text
        # The grammar makes each component its own token, so "x y z w" is as good as "xyzw".
        while True:
            more = self.tok
            if more.kind == WORD and more.text and all(ch in _COMPONENTS for ch in more.text):
                letters += more.text
                self.advance()
            else:
                break
        bad = [ch for ch in letters if ch not in _COMPONENTS]
        if bad:
            self.error(tok, f"invalid component '{bad[0]}' in '.{letters}' "
                            "(components are x, y, z and w, lower case)")
            raise _Syntax
        return letters, dot

    def dst_operand(self, opcode: str):
        reg = self.register()
        ok = reg.ok
        tok = reg.tok
        if opcode == "ARL":
            if reg.file != "A":
                self.error(tok, "ARL must write the address register A0.x")
                self.components()  # whatever mask it has, the register is the error
                ok = False
            elif self.is_punct(self.tok, "."):
                self.error(self.tok, "the destination A0.x takes no write mask")
                raise _Syntax
            return ir.DstReg("A", 0, "x", tok.pos), ok
        if reg.file == "A":
            self.error(tok, f"only ARL can write the address register A0.x, not {opcode}")
            ok = False
        elif reg.file == "v":
            self.error(tok, "vertex attribute registers are read-only")
            ok = False
        elif reg.file == "o":
            if self.kind == "VSP1.0":
                self.error(tok, "a vertex state program may not write any vertex result register")
                ok = False
            elif reg.index == ir.OUTPUT_INDEX["HPOS"] and self.position_invariant:
                self.error(tok, "o[HPOS] cannot be written by a position-invariant vertex "
                                "program (its grammar has no HPOS)")
                ok = False
        elif reg.file == "c":
            if self.kind != "VSP1.0":
                self.error(tok, "vertex programs cannot write program parameter registers "
                                "(only vertex state programs can)")
                ok = False
            elif reg.relative:
                self.error(tok, "a vertex state program writes only absolute program "
                                "parameter registers c[0] to c[95], not c[A0.x...]")
                ok = False
        letters, dot = self.components()
        mask = "xyzw"
        if dot is not None:
            order = [_COMPONENTS.index(ch) for ch in letters]
            if any(b <= a for a, b in zip(order, order[1:])):
                self.error(dot, f"invalid write mask '.{letters}': components must be in "
                                "xyzw order, each at most once")
                ok = False
            else:
                mask = letters
        if ok and reg.file in ("o", "c"):
            self.written_files.add(reg.file)
        if ok and reg.file == "o" and reg.index == ir.OUTPUT_INDEX["HPOS"]:
            self.hpos_written = True
        return ir.DstReg(reg.file, reg.index, mask, tok.pos), ok

    def src_operand(self, opcode: str, scalar: bool):
        sign = self.tok
        negate = False
        ok = True
        if self.is_punct(sign, "-"):
            self.advance()
            negate = True
        elif self.is_punct(sign, "+"):
            self.advance()
            if self.kind != "VP1.1":
                self.error(sign, f"unary '+' is only allowed in !!VP1.1 programs, "
                                 f"not in {_KIND_HEADER[self.kind]}")
                ok = False
        reg = self.register()
        ok &= reg.ok
        tok = reg.tok
        if reg.file == "o":
            self.error(tok, "vertex result registers are write-only; o[...] cannot be read")
            ok = False
        elif reg.file == "A":
            self.error(tok, "the address register A0.x can only be used as the index of "
                            "c[A0.x]")
            ok = False
        elif reg.file == "v" and self.kind == "VSP1.0" and (reg.index != 0 or reg.mnemonic):
            self.error(tok, "a vertex state program may not read any vertex attribute register "
                            "other than register zero (written v[0])")
            ok = False
        register_ok = ok  # the register itself (what the one-unique-register rule counts)
        letters, dot = self.components()
        where = dot if dot is not None else tok
        if reg.file == "A":
            swizzle = ir.IDENTITY_SWIZZLE  # already an error; its suffix is part of A0.x
        elif scalar:
            if len(letters) != 1:
                found = f"'.{letters}'" if letters else "no suffix"
                self.error(where, f"the scalar operand of {opcode} needs exactly one component "
                                  f"(.x, .y, .z or .w), found {found}")
                ok = False
                swizzle = ir.IDENTITY_SWIZZLE
            else:
                swizzle = (_COMPONENTS.index(letters),) * 4
        elif not letters:
            swizzle = ir.IDENTITY_SWIZZLE
        elif len(letters) == 1:
            swizzle = (_COMPONENTS.index(letters),) * 4
        elif len(letters) == 4:
            swizzle = tuple(_COMPONENTS.index(ch) for ch in letters)
        else:
            self.error(where, f"invalid swizzle '.{letters}': a source swizzle has one or "
                              "four components")
            ok = False
            swizzle = ir.IDENTITY_SWIZZLE
        file = reg.file if reg.file in ("v", "R", "c") else "R"
        return ir.SrcReg(file, reg.index, reg.relative, swizzle, negate, tok.pos), ok, register_ok


def _as_text(text) -> str:
    # LoadProgramNV takes an array of ubytes: decode byte for byte, so that every column is a
    # byte offset (as PROGRAM_ERROR_POSITION_NV counts) and a stray high byte is reported.
    if isinstance(text, (bytes, bytearray, memoryview)):
        return bytes(text).decode("latin-1")
    if not isinstance(text, str):
        raise TypeError(f"a program text must be str or bytes, not {type(text).__name__}")
    return text


def parse(text: str, source: str = "<string>", *, allow_leading_whitespace: bool = False
          ) -> ir.Program:
    """Parse and check a ``!!VP1.0``, ``!!VP1.1`` or ``!!VSP1.0`` program.

    Parameters
    ----------
    text : str or bytes
        The program text, header first (bytes are taken one character per byte).
    source : str
        Name of the text for messages (a file path, or ``"<string>"``).
    allow_leading_whitespace : bool
        Accept whitespace and comments before the header. Off by default: like the ARB
        program specs and Mesa's NV parser, the header must be the first characters.

    Returns
    -------
    gpuemu.vp.ir.Program

    Raises
    ------
    gpuemu.ProgramError
        With every error found, sorted by position; ``str()`` prints each as
        ``source:line:col: error: message`` with the source line and a caret.
    """
    return _Parser(_as_text(text), source).program(allow_leading_whitespace)


def parse_instructions(text: str, kind: str = "VP1.0", source: str = "<string>", *,
                       position_invariant: bool = False) -> tuple:
    """Parse a bare instruction sequence (no header, no ``END``) with per-instruction checks.

    Used for program fragments, such as the listings on the Weiler 2002 slides. The
    whole-program rules (HPOS or a c[] written, the instruction limit) are not applied.

    Parameters
    ----------
    text : str
    kind : {"VP1.0", "VP1.1", "VSP1.0"}
        Which grammar the instructions follow.
    source : str
    position_invariant : bool
        Parse as inside a VP1.1 ``OPTION NV_position_invariant;`` program.

    Returns
    -------
    tuple of gpuemu.vp.ir.Instruction

    Raises
    ------
    gpuemu.ProgramError
    """
    if kind not in _KIND_HEADER:
        raise ValueError(f"unknown program kind {kind!r}")
    p = _Parser(_as_text(text), source)
    p.position_invariant = position_invariant and kind == "VP1.1"
    return p.fragment(kind)
