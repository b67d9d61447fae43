"""nvparse ``!!RC1.0`` text -> checked :mod:`gpuemu.rc.ir` (NVPARSE_FORMATS.md §2).

Every rule of the grammar and the restrictions of NV_register_combiners that a text can
break is checked here, with nvparse's defaults: a bare register is SIGNED_IDENTITY in a
general combiner and UNSIGNED_IDENTITY in the final combiner; ``r = x;`` is ``x * 1``; ``one``
becomes ``zero`` under the mapping with the same value; a missing ``out.a`` gives alpha 0.
"""
from __future__ import annotations

from ..diagnostics import DiagnosticSink, SourcePos
from ..lang.cursor import Cursor
from . import ir
from .lexer import Token, tokenize

__all__ = ["parse"]

_SCALE_BIAS_KEYWORDS = {v: k for k, v in ir.SCALE_BIAS.items()}

# Mapping written in the text (general combiner) -> (mapping of the register, of `one`).
_GENERAL_MAPPING = {
    (False, None): "signed_identity", (True, None): "signed_negate",
    (False, "expand"): "expand_normal", (True, "expand"): "expand_negate",
    (False, "half_bias"): "half_bias_normal", (True, "half_bias"): "half_bias_negate",
    (False, "unsigned"): "unsigned_identity", (False, "unsigned_invert"): "unsigned_invert",
}
# `one` under mapping m is `zero` under ONE_REWRITE[m] (same value, nvparse's rewrite).
ONE_REWRITE = {
    "unsigned_identity": "unsigned_invert",      # 1
    "unsigned_invert": "unsigned_identity",      # 0
    "expand_normal": "unsigned_invert",          # 1
    "signed_identity": "unsigned_invert",        # 1
    "expand_negate": "expand_normal",            # -1
    "signed_negate": "expand_normal",            # -1
    "half_bias_normal": "half_bias_negate",      # +0.5
    "half_bias_negate": "half_bias_normal",      # -0.5
}
_MAPPING_WORDS = ("expand", "half_bias", "unsigned", "unsigned_invert")


class _Parser(Cursor):
    def __init__(self, text: str, source: str):
        self.text = text
        self.source = source
        sink = DiagnosticSink(text, source)
        super().__init__(tokenize(text, sink), sink)

    # -- token helpers -------------------------------------------------------------------
    def at(self, value: str, kind: str = "punct") -> bool:
        return self.tok.kind == kind and self.tok.value == value

    def expect(self, value: str, kind: str = "punct") -> Token:
        t = self.tok
        if t.kind == kind and t.value == value:
            return self.advance()
        found = "end of text" if t.kind == "eof" else repr(t.value)
        self.error(t, f"expected '{value}', found {found}")
        raise _Sync()

    def sync(self) -> None:
        """Skip to just after the next ';' or before a '}' so parsing can go on."""
        while self.tok.kind != "eof" and not self.at(";") and not self.at("}"):
            self.advance()
        if self.at(";"):
            self.advance()

    @staticmethod
    def pos(tok: Token) -> SourcePos:
        return SourcePos(tok.line, tok.column)

    # -- grammar -------------------------------------------------------------------------
    def program(self) -> ir.Program:
        if not self.toks:
            self.sink.raise_if_errors()
        consts = {}
        self.constdefs(consts, where="global")
        stages = []
        while self.at("{"):
            st = self.general(len(stages))
            if st is not None:
                stages.append(st)
        if len(stages) > ir.MAX_GENERAL_COMBINERS:
            self.error(self.tok, f"{len(stages)} general combiners; at most "
                                 f"{ir.MAX_GENERAL_COMBINERS} (MAX_GENERAL_COMBINERS_NV)")
        if not stages:
            # nvparse: no general combiner -> one zeroed stage, all outputs DISCARD.
            stages.append(ir.Stage(ir.Portion.zeroed(False), ir.Portion.zeroed(True)))
        final = self.final()
        self.sink.raise_if_errors()
        return ir.Program(tuple(stages), final, consts.get("const0"), consts.get("const1"),
                          source=self.source, text=self.text)

    def constdefs(self, consts: dict, where: str) -> None:
        while self.tok.kind == "word" and self.tok.value in ("const0", "const1") \
                and self.peek().kind == "punct" and self.peek().value == "=":
            t = self.advance()
            try:
                if t.suffix is not None:
                    self.error(t, f"a constant definition names the whole register, not '.{t.suffix}'")
                self.expect("=")
                self.expect("(")
                vals = [self.number()]
                for _ in range(3):
                    self.expect(",")
                    vals.append(self.number())
                self.expect(")")
                self.expect(";")
                if t.value in consts:
                    self.error(t, f"{t.value} is defined twice in the {where} constants")
                consts[t.value] = tuple(vals)
            except _Sync:
                self.sync()

    def number(self) -> float:
        sign = 1.0
        if self.at("-") or self.at("+"):
            sign = -1.0 if self.advance().value == "-" else 1.0
        t = self.tok
        if t.kind != "num":
            self.error(t, f"expected a number, found {t.value!r}" if t.kind != "eof"
                       else "expected a number, found end of text")
            raise _Sync()
        self.advance()
        return sign * float(t.value)

    def general(self, index: int):
        open_tok = self.expect("{")
        consts = {}
        self.constdefs(consts, where=f"stage {index}")
        portions = {}
        while not self.at("}") and self.tok.kind != "eof":
            t = self.tok
            if t.kind == "word" and t.value in ("rgb", "alpha") and t.suffix is None:
                self.advance()
                if t.value in portions:
                    self.error(t, f"the {t.value} portion is given twice in one general combiner")
                p = self.portion(alpha=(t.value == "alpha"), head=t)
                portions.setdefault(t.value, p)
            elif t.kind == "word" and t.value in ("const0", "const1"):
                self.error(t, "constant definitions must come before the portions of a stage")
                self.sync()
            else:
                self.error(t, f"expected 'rgb' or 'alpha' portion, found {t.value!r}"
                           if t.kind != "eof" else "expected 'rgb' or 'alpha' portion")
                self.sync()
                if self.at("}") and self.peek().kind in ("eof",):
                    break
        if self.at("}"):
            self.advance()
        else:
            self.error(self.tok, "expected '}' closing the general combiner")
        return ir.Stage(portions.get("rgb", ir.Portion.zeroed(False)),
                        portions.get("alpha", ir.Portion.zeroed(True)),
                        consts.get("const0"), consts.get("const1"), pos=self.pos(open_tok))

    def portion(self, alpha: bool, head: Token) -> ir.Portion:
        name = "alpha" if alpha else "rgb"
        try:
            self.expect("{")
        except _Sync:
            self.sync()
            return ir.Portion.zeroed(alpha)
        products = []      # (out, in1, in2, dot, tok)
        summ = None        # (out, mux, tok)
        biasscale = None
        written = {}
        while not self.at("}") and self.tok.kind != "eof":
            t = self.tok
            try:
                if t.kind == "word" and t.value in _SCALE_BIAS_KEYWORDS:
                    self.advance()
                    self.expect("(")
                    self.expect(")")
                    self.expect(";")
                    if biasscale is not None:
                        self.error(t, f"only one scale/bias setting per portion (already "
                                      f"'{ir.SCALE_BIAS[biasscale]}')")
                    biasscale = _SCALE_BIAS_KEYWORDS[t.value]
                    continue
                out = self.output_register(alpha)
                self.expect("=")
                if out is not None and out != "discard":
                    if out in written:
                        self.error(t, f"register {out} is written twice in one {name} portion "
                                      "(outputs must be distinct or discard)")
                    written[out] = t
                e = self.tok
                if e.kind == "word" and e.value in ("mux", "sum") and e.suffix is None \
                        and self.peek().kind == "punct" \
                        and self.peek().value == "(":
                    self.advance()
                    self.expect("(")
                    self.expect(")")
                    self.expect(";")
                    if summ is not None:
                        self.error(e, f"only one sum() or mux() per portion")
                    elif len(products) < 2:
                        self.error(e, f"{e.value}() needs two products before it "
                                      "(AB and CD are summed or muxed)")
                    summ = (out, e.value == "mux", e)
                    continue
                in1 = self.general_input(alpha)
                dot = False
                if self.at("*") or self.at("."):
                    op = self.advance()
                    dot = op.value == "."
                    if dot and alpha:
                        self.error(op, "a dot product ('.') is not allowed in the alpha portion")
                    in2 = self.general_input(alpha)
                else:
                    # "r = x;" is x * 1 with 1 = unsigned_invert(zero) (nvparse).
                    in2 = ir.Input("zero", "alpha" if alpha else "rgb", "unsigned_invert")
                self.expect(";")
                if summ is not None:
                    self.error(t, "a product after sum()/mux() is not allowed")
                elif len(products) >= 2:
                    self.error(t, "a portion has at most two products (AB and CD)")
                else:
                    products.append((out, in1, in2, dot, t))
            except _Sync:
                self.sync()
        if self.at("}"):
            self.advance()
        else:
            self.error(self.tok, f"expected '}}' closing the {name} portion")
        if not products:
            self.error(head, f"the {name} portion has no product")
        z = ir.ZERO_INPUT_ALPHA if alpha else ir.ZERO_INPUT_RGB
        ab = products[0] if products else ("discard", z, z, False, head)
        cd = products[1] if len(products) > 1 else ("discard", z, z, False, head)
        bias, scale = biasscale if biasscale is not None else (0.0, 1.0)
        return ir.Portion(ab[1], ab[2], cd[1], cd[2],
                          ab_output=ab[0] or "discard", cd_output=cd[0] or "discard",
                          sum_output=(summ[0] or "discard") if summ else "discard",
                          ab_dot=ab[3], cd_dot=cd[3], mux=bool(summ and summ[1]),
                          bias=bias, scale=scale, pos=self.pos(head))

    def output_register(self, alpha: bool):
        t = self.tok
        if t.kind != "word":
            self.error(t, f"expected an output register, found {t.value!r}" if t.kind != "eof"
                       else "expected an output register")
            raise _Sync()
        self.advance()
        if t.value not in ir.WRITE_REGISTERS:
            if t.value in ir.READ_ONLY_REGISTERS or t.value == "one":
                self.error(t, f"register {t.value} is read-only and cannot be written")
            elif t.value in ir.PSEUDO_REGISTERS or t.value == "out":
                self.error(t, f"{t.value} can only be used in the final combiner")
            else:
                self.error(t, f"unknown register {t.value!r}")
            return None
        self._check_suffix(t, alpha, output=True)
        return t.value

    def _check_suffix(self, t: Token, alpha: bool, output: bool = False) -> str:
        """The component usage a register suffix selects in a portion."""
        s = t.suffix
        if s is None:
            return "alpha" if alpha else "rgb"
        if s not in ("rgb", "a", "b"):
            hint = " (nvparse has only .rgb, .a and .b; put spaces around a dot product)"
            self.error(t, f"unknown component suffix '.{s}'{hint}")
            return "alpha" if alpha else "rgb"
        if output:
            if (alpha and s != "a") or (not alpha and s != "rgb"):
                self.error(t, f"output '{t.value}.{s}' does not match the "
                              f"{'alpha' if alpha else 'rgb'} portion")
            return "alpha" if alpha else "rgb"
        if alpha:
            if s == "rgb":
                self.error(t, f"'{t.value}.rgb' cannot be used in the alpha portion "
                              "(use .a or .b)")
                return "alpha"
            return "blue" if s == "b" else "alpha"
        if s == "b":
            self.error(t, f"'{t.value}.b' cannot be used in the rgb portion (use .rgb or .a)")
            return "rgb"
        return "alpha" if s == "a" else "rgb"

    def general_input(self, alpha: bool) -> ir.Input:
        start = self.tok
        neg = False
        if self.at("-"):
            self.advance()
            neg = True
        wrap = None
        t = self.tok
        if t.kind == "word" and t.value in _MAPPING_WORDS and t.suffix is None:
            wrap = t.value
            self.advance()
            self.expect("(")
            reg = self.register_token()
            self.expect(")")
        else:
            reg = self.register_token()
        if neg and wrap in ("unsigned", "unsigned_invert"):
            self.error(start, f"'-{wrap}(...)' is not a mapping (there is no negated {wrap})")
        mapping = _GENERAL_MAPPING.get((neg, wrap), "signed_identity")
        return self._input(reg, mapping, alpha, final=False, start=start)

    def register_token(self) -> Token:
        t = self.tok
        if t.kind != "word":
            self.error(t, f"expected a register, found {t.value!r}" if t.kind != "eof"
                       else "expected a register, found end of text")
            raise _Sync()
        self.advance()
        return t

    def _input(self, t: Token, mapping: str, alpha: bool, final: bool, start: Token,
               variable: str = "") -> ir.Input:
        usage = self._check_suffix(t, alpha)
        name = t.value
        pos = self.pos(start)
        if name == "one":
            return ir.Input("zero", usage, ONE_REWRITE[mapping], pos=pos)
        if name == "discard":
            self.error(t, "discard cannot be read")
        elif name == "out":
            self.error(t, "out cannot be read")
        elif name in ir.PSEUDO_REGISTERS:
            if not final:
                self.error(t, f"{name} can only be read in the final combiner")
            elif usage != "rgb":
                self.error(t, f"{name} takes rgb usage only")
            elif variable in ("e", "f", "g"):
                self.error(t, f"{name} cannot be used as final combiner variable "
                              f"{variable.upper()}")
        elif name not in ir.READ_REGISTERS:
            self.error(t, f"unknown register {name!r}")
        elif name == "fog" and usage == "alpha" and not final:
            self.error(t, "fog alpha cannot be read in a general combiner")
        return ir.Input(name, usage, mapping, pos=pos)

    # -- final combiner ------------------------------------------------------------------
    def final_input(self, variable: str = "", alpha: bool = False) -> ir.Input:
        start = self.tok
        mapping = "unsigned_identity"
        t = self.tok
        if self.at("-"):
            self.error(t, "the final combiner has no negated mappings (only unsigned and "
                          "unsigned_invert)")
            self.advance()
            t = self.tok
        if t.kind == "word" and t.value in _MAPPING_WORDS and t.suffix is None:
            if t.value in ("expand", "half_bias"):
                self.error(t, f"{t.value}() is not allowed in the final combiner (only unsigned "
                              "and unsigned_invert)")
            mapping = {"unsigned_invert": "unsigned_invert"}.get(t.value, "unsigned_identity")
            self.advance()
            self.expect("(")
            reg = self.register_token()
            self.expect(")")
        else:
            reg = self.register_token()
        return self._input(reg, mapping, alpha, final=True, start=start, variable=variable)

    def final(self) -> ir.FinalCombiner:
        v = {}
        clamp = False
        seen = {}
        while self.tok.kind != "eof":
            t = self.tok
            try:
                if t.kind == "punct" and t.value == "{":
                    self.error(t, "general combiners must come before the final combiner")
                    self.general(0)
                    continue
                if t.kind == "word" and t.value == "clamp_color_sum" and t.suffix is None:
                    self.advance()
                    self.expect("(")
                    self.expect(")")
                    self.expect(";")
                    clamp = True
                    continue
                if t.kind == "word" and t.value == "final_product" and t.suffix is None:
                    self.advance()
                    self.expect("=")
                    e = self.final_input("e")
                    self.expect("*")
                    f = self.final_input("f")
                    self.expect(";")
                    if "final_product" in seen:
                        self.error(t, "final_product is defined twice")
                    seen["final_product"] = t
                    v["e"], v["f"] = e, f
                    continue
                if t.kind == "word" and t.value == "out" and t.suffix in ("rgb", "a"):
                    self.advance()
                    self.expect("=")
                    key = "out." + t.suffix
                    if key in seen:
                        self.error(t, f"{key} is assigned twice")
                    seen[key] = t
                    if t.suffix == "a":
                        g = self.final_input("g", alpha=True)
                        self.expect(";")
                        v["g"] = g
                    else:
                        v.update(self.rgb_function(t))
                    continue
                if t.kind == "word" and t.value == "out":
                    self.error(t, "expected out.rgb or out.a")
                else:
                    self.error(t, f"unexpected {t.value!r} in the final combiner (expected "
                                  "final_product, out.rgb, out.a or clamp_color_sum())")
                self.advance()
                self.sync()
            except _Sync:
                self.sync()
        if "final_product" not in seen:
            for key in ("a", "b", "c", "d"):
                if key in v and v[key].register == "final_product":
                    self.sink.warning(v[key].pos.line, v[key].pos.column,
                                      "final_product is read but never defined (it is 0)")
        return ir.FinalCombiner(**v, color_sum_clamp=clamp)

    def rgb_function(self, head: Token) -> dict:
        z = ir.ZERO_INPUT_RGB
        one = ir.Input("zero", "rgb", "unsigned_invert")
        if self.tok.kind == "word" and self.tok.value == "lerp" and self.tok.suffix is None:
            a, b, c = self.lerp()
            d = z
            if self.at("+"):
                self.advance()
                d = self.final_input("d")
            self.expect(";")
            return self._check_a(dict(a=a, b=b, c=c, d=d))
        x = self.final_input("a")
        if self.at(";"):
            self.advance()
            return dict(a=z, b=z, c=z, d=x)
        if self.at("+"):
            self.advance()
            if self.tok.kind == "word" and self.tok.value == "lerp":
                a, b, c = self.lerp()
                self.expect(";")
                return self._check_a(dict(a=a, b=b, c=c, d=x))
            d = self.final_input("d")
            self.expect(";")
            if x.register == "color_sum":
                x, d = d, x     # nvparse's swap: A may not be color_sum; A*1 + D is symmetric.
            return dict(a=x, b=one, c=z, d=d)
        self.expect("*")
        y = self.final_input("b")
        d = z
        if self.at("+"):
            self.advance()
            d = self.final_input("d")
        self.expect(";")
        if x.register == "color_sum":
            x, y = y, x         # nvparse's swap (C is zero, so A*B is symmetric).
        return dict(a=x, b=y, c=z, d=d)

    def _check_a(self, v: dict) -> dict:
        a = v["a"]
        if a.register == "color_sum":
            self.sink.error(a.pos.line, a.pos.column,
                            "color_sum cannot be variable A of the final combiner (the lerp "
                            "factor)")
        return v

    def lerp(self):
        self.advance()
        self.expect("(")
        a = self.final_input("a")
        self.expect(",")
        b = self.final_input("b")
        self.expect(",")
        c = self.final_input("c")
        self.expect(")")
        return a, b, c


class _Sync(Exception):
    """Raised to abandon a statement after an error (the parser then re-synchronises)."""


def parse(text: str, source: str = "<string>") -> ir.Program:
    """Parse and check an nvparse ``!!RC1.0`` text.

    Raises
    ------
    gpuemu.ProgramError
        With every error found.
    """
    return _Parser(text, source).program()
