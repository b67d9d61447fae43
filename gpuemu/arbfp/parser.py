"""``!!ARBfp1.0`` text to checked :mod:`gpuemu.arbfp.ir` (ARB_fragment_program 3.11.2-3.11.6).

Every load-time rule of the spec is checked here, with the spec's wording where it has one,
and every error found is reported (``gpuemu.ProgramError``; after a syntax error the parser
skips to the next ``;`` and goes on):

* grammar (options first, statements, ``END``; masks in ``xyzw``/``rgba`` order, swizzles of
  1 or 4 components of one set, scalar operands with a scalar suffix, SWZ's extended swizzle);
* names: declared once, declared before use, not a reserved keyword; attributes and parameters
  are read-only, results write-only; parameter arrays only indexed, indices in range; array
  sizes matching their initialiser; ``a <= b`` in ranges;
* integer ranges of bindings (texture coordinate sets, image units, env/local numbers, light,
  matrix and row numbers) against :class:`Limits`;
* options: supported ones only, at most one fog option and one precision hint;
* one texture target per texture image unit;
* resource limits (3.11.3.6): total, ALU and texture instructions, texture indirections
  (counted with the spec's own algorithm, issue 24), temporaries, parameters (distinct state
  vectors and numerically distinct constants), attributes (distinct bindings), reduced for
  fog options as 3.11.4.5.1 says.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..diagnostics import DiagnosticSink, SourcePos
from ..lang.cursor import Cursor
from ..lang.literals import MAX_INT_DIGITS, int_text, int_value
from . import ir
from .lexer import Token, tokenize

__all__ = ["Limits", "LIMITS", "DEFAULT_LIMITS", "parse", "count_indirections",
           "indirection_starts", "resources"]


@dataclass(frozen=True)
class Limits:
    """Implementation-dependent limits (GetProgramiv / GetIntegerv values).

    The profiles in :data:`LIMITS`: ``"radeon9700"`` (R300, the default: 64 ALU + 32 texture
    instructions, 4 indirections, 32 temporaries, 32 parameters, 10 attributes),
    ``"geforcefx"`` (NV30: 1024 of each instruction kind, indirections unlimited = the texture
    instruction limit, 32 temporaries, 64 parameters, 16 attributes) and ``"minimum"`` (the
    spec's minimum maxima). The hardware numbers are those the drivers of 2003 reported, as
    far as they are documented; see docs/arb_fragment_program.md.
    """

    max_instructions: int = 96
    max_alu_instructions: int = 64
    max_tex_instructions: int = 32
    max_tex_indirections: int = 4
    max_temporaries: int = 32
    max_parameters: int = 32
    max_attribs: int = 10
    max_env_parameters: int = 32
    max_local_parameters: int = 32
    max_texture_image_units: int = 16
    max_texture_coords: int = 8
    max_texture_units: int = 8
    max_lights: int = 8
    max_program_matrices: int = 8
    max_vertex_units: int = 1
    max_palette_matrices: int = 0


LIMITS = {
    "radeon9700": Limits(),
    "geforcefx": Limits(max_instructions=1024, max_alu_instructions=1024,
                        max_tex_instructions=1024, max_tex_indirections=1024,
                        max_temporaries=32, max_parameters=64, max_attribs=16,
                        max_env_parameters=256, max_local_parameters=512,
                        max_texture_image_units=16, max_texture_coords=8,
                        max_texture_units=4),
    "minimum": Limits(max_instructions=72, max_alu_instructions=48, max_tex_instructions=24,
                      max_tex_indirections=4, max_temporaries=16, max_parameters=24,
                      max_attribs=10, max_env_parameters=24, max_local_parameters=24,
                      max_texture_image_units=2, max_texture_coords=2, max_texture_units=2),
}
DEFAULT_LIMITS = LIMITS["radeon9700"]

_SAT = "_SAT"
_RESERVED = frozenset(
    [op for op in ir.OPCODES] + [op + _SAT for op in ir.OPCODES if op != "KIL"]
    + ["ALIAS", "ATTRIB", "END", "OPTION", "OUTPUT", "PARAM", "TEMP",
       "fragment", "program", "result", "state", "texture"])
_DECL = ("TEMP", "PARAM", "ATTRIB", "OUTPUT", "ALIAS")


class _Syntax(Exception):
    def __init__(self, tok: Token, message: str):
        super().__init__(message)
        self.tok = tok
        self.message = message


@dataclass
class _Symbol:
    kind: str            # temp, attrib, param, array, output
    # temp / attrib / param / output index, or a tuple of param indices for an array
    value: object
    pos: SourcePos


def _f32(x: float) -> float:
    with np.errstate(over="ignore"):
        return float(np.float32(x))


class _Parser(Cursor):
    def __init__(self, toks: list, sink: DiagnosticSink, limits: Limits):
        super().__init__(toks, sink)
        self.lim = limits
        self.names: dict = {}
        self.params: list = []
        self.param_index: dict = {}
        self.attribs: list = []
        self.attrib_index: dict = {}
        self.num_temps = 0
        self.instructions: list = []
        self.options: list = []
        self.temp_pos: list = []       # declaring token of each temporary
        self.param_pos: list = []      # token starting the first binding of each parameter
        self.attrib_pos: list = []     # token starting the first binding of each attribute
        self.bstart: Token | None = None

    # -- token helpers -----------------------------------------------------------------------
    def at(self, text: str) -> bool:
        t = self.tok
        return t.kind in ("PUNCT", "IDENT", "TARGET") and t.text == text

    def expect(self, text: str, what: str | None = None) -> Token:
        if not self.at(text):
            raise _Syntax(self.tok, f"expected {what or repr(text)}, found {self._desc(self.tok)}")
        return self.advance()

    def ident(self, what: str = "an identifier") -> Token:
        if self.tok.kind != "IDENT":
            raise _Syntax(self.tok, f"expected {what}, found {self._desc(self.tok)}")
        return self.advance()

    def integer(self, what: str = "an integer") -> tuple:
        t = self.tok
        if t.kind != "INT":
            raise _Syntax(t, f"expected {what}, found {self._desc(t)}")
        self.advance()
        return int_value(t.text), t

    @staticmethod
    def _desc(t: Token) -> str:
        return "end of program" if t.kind == "EOF" else repr(t.text)

    @staticmethod
    def _int(value: int, tok: Token) -> str:
        """An integer for a message (as written when it is too long to be converted)."""
        return str(value) if value < 10 ** MAX_INT_DIGITS else int_text(tok.text)

    def check_range(self, value: int, tok: Token, limit: int, what: str, name: str) -> int:
        if not 0 <= value < limit:
            self.error(tok, f"{what} {self._int(value, tok)} out of range "
                            f"(0 to {name}-1 = {limit - 1})")
            return 0
        return value

    # -- resources ---------------------------------------------------------------------------
    def add_param(self, b: ir.ParamBinding) -> int:
        k = b.key
        if k not in self.param_index:
            self.param_index[k] = len(self.params)
            self.params.append(b)
            self.param_pos.append(self.bstart or self.tok)
        return self.param_index[k]

    def add_attrib(self, name: str) -> int:
        if name not in self.attrib_index:
            self.attrib_index[name] = len(self.attribs)
            self.attribs.append(name)
            self.attrib_pos.append(self.bstart or self.tok)
        return self.attrib_index[name]

    def declare(self, tok: Token, sym: _Symbol) -> None:
        name = tok.text
        if name in _RESERVED:
            self.error(tok, f"'{name}' is a reserved keyword and may not be used as an identifier")
            return
        if name in self.names:
            prev = self.names[name].pos
            self.error(tok, f"variable '{name}' is declared more than once "
                            f"(first declared at {prev.line}:{prev.column})")
            return
        self.names[name] = sym

    # -- program -----------------------------------------------------------------------------
    def program(self) -> None:
        while self.at("OPTION"):
            self.guarded(self.option)
        while True:
            t = self.tok
            if t.kind == "EOF":
                self.error(t, "program must end with \"END\"")
                return
            if t.kind == "IDENT" and t.text == "END":
                self.advance()
                if self.tok.kind != "EOF":
                    self.error(self.tok, "text after END is not part of the program")
                return
            self.guarded(self.statement)

    def guarded(self, func) -> None:
        start = self.i
        try:
            func()
        except _Syntax as e:
            self.error(e.tok, e.message)
            # Skip to the end of the statement (never past END).
            if self.i == start and self.tok.kind != "EOF" and not self.at(";"):
                self.advance()
            while self.tok.kind != "EOF" and not self.at(";") and not self.at("END"):
                self.advance()
            if self.at(";"):
                self.advance()

    def option(self) -> None:
        self.expect("OPTION")
        t = self.ident("a program option name")
        self.expect(";", "';' after the option")
        name = t.text
        if name not in ir.OPTIONS:
            self.error(t, f"program option '{name}' is not supported")
            return
        if name in self.options:
            return
        for group, what in ((ir.FOG_OPTIONS, "fog application option"),
                            (ir.PRECISION_OPTIONS, "precision control option")):
            if name in group:
                other = [o for o in self.options if o in group]
                if other:
                    self.error(t, f"only one {what} may be specified "
                                  f"('{other[0]}' and '{name}')")
                    return
        self.options.append(name)

    def statement(self) -> None:
        t = self.tok
        if t.kind != "IDENT":
            raise _Syntax(t, f"expected an instruction or declaration, found {self._desc(t)}")
        if t.text == "OPTION":
            raise _Syntax(t, "OPTION statements must come before all other statements")
        if t.text in _DECL:
            getattr(self, "decl_" + t.text.lower())()
        else:
            self.instruction()
        self.expect(";", "';'")

    # -- declarations ------------------------------------------------------------------------
    def new_name(self) -> Token:
        t = self.ident("a variable name")
        return t

    def decl_temp(self) -> None:
        self.advance()
        while True:
            t = self.new_name()
            before = len(self.names)
            self.declare(t, _Symbol("temp", self.num_temps, SourcePos(t.line, t.column)))
            if len(self.names) > before:
                self.num_temps += 1
                self.temp_pos.append(t)
            if not self.at(","):
                break
            self.advance()

    def decl_attrib(self) -> None:
        self.advance()
        t = self.new_name()
        self.expect("=")
        b = self.tok
        if not self.at("fragment"):
            raise _Syntax(b, f"expected a fragment attribute binding, found {self._desc(b)}")
        idx = self.attrib_binding()
        self.declare(t, _Symbol("attrib", idx, SourcePos(t.line, t.column)))

    def decl_output(self) -> None:
        self.advance()
        t = self.new_name()
        self.expect("=")
        if not self.at("result"):
            raise _Syntax(self.tok, f"expected a result binding, found {self._desc(self.tok)}")
        idx = self.result_binding()
        self.declare(t, _Symbol("output", idx, SourcePos(t.line, t.column)))

    def decl_alias(self) -> None:
        self.advance()
        t = self.new_name()
        self.expect("=")
        r = self.ident("an established variable name")
        sym = self.names.get(r.text)
        if sym is None:
            self.error(r, f"'{r.text}' is not a declared variable")
            return
        self.declare(t, sym)

    def decl_param(self) -> None:
        self.advance()
        t = self.new_name()
        pos = SourcePos(t.line, t.column)
        if self.at("["):
            self.advance()
            size = None
            size_tok = None
            if not self.at("]"):
                size, size_tok = self.integer("an array size")
                if not 1 <= size <= self.lim.max_parameters:
                    self.error(size_tok, f"array size {self._int(size, size_tok)} out of range "
                                         f"(1 to MAX_PROGRAM_PARAMETERS_ARB = "
                                         f"{self.lim.max_parameters})")
                    size = None
                    size_tok = None
            self.expect("]")
            self.expect("=")
            self.expect("{", "'{' to start the parameter array initialiser")
            entries = []
            while True:
                entries.extend(self.param_multiple_item())
                if self.at(","):
                    self.advance()
                    continue
                break
            self.expect("}", "'}' or ',' in the parameter array initialiser")
            if size_tok is not None and size != len(entries):
                self.error(size_tok, f"array size {size} does not match the number of "
                                     f"parameter bindings in the initialization list "
                                     f"({len(entries)})")
            self.declare(t, _Symbol("array", tuple(entries), pos))
        else:
            self.expect("=")
            idx = self.param_single_decl()
            self.declare(t, _Symbol("param", idx, pos))

    # -- bindings ----------------------------------------------------------------------------
    def attrib_binding(self) -> int:
        self.bstart = self.tok
        self.expect("fragment")
        self.expect(".")
        t = self.ident("a fragment attribute (color, texcoord, fogcoord, position)")
        if t.text == "color":
            which = "primary"
            if self.at(".") and self.peek().text in ("primary", "secondary"):
                self.advance()
                which = self.advance().text
            return self.add_attrib(f"fragment.color.{which}")
        if t.text == "texcoord":
            n = 0
            if self.at("["):
                self.advance()
                n, nt = self.integer("a texture coordinate set number")
                self.expect("]")
                n = self.check_range(n, nt, self.lim.max_texture_coords,
                                     "texture coordinate set", "MAX_TEXTURE_COORDS_ARB")
            return self.add_attrib(f"fragment.texcoord[{n}]")
        if t.text in ("fogcoord", "position"):
            return self.add_attrib(f"fragment.{t.text}")
        raise _Syntax(t, f"'{t.text}' is not a fragment attribute (color, texcoord, fogcoord, "
                         f"position)")

    def result_binding(self) -> int:
        self.expect("result")
        self.expect(".")
        t = self.ident("a result (color, depth)")
        if t.text == "color":
            return 0
        if t.text == "depth":
            return 1
        raise _Syntax(t, f"'{t.text}' is not a fragment result (color, depth)")

    def opt_index(self, limit: int, what: str, name: str, required: bool = False) -> int:
        if not self.at("["):
            if required:
                raise _Syntax(self.tok, f"expected '[' and a {what} number")
            return 0
        self.advance()
        n, nt = self.integer(f"a {what} number")
        self.expect("]")
        return self.check_range(n, nt, limit, what, name)

    def opt_face(self) -> str:
        if self.at(".") and self.peek().text in ("front", "back"):
            self.advance()
            return self.advance().text
        return "front"

    def state_item(self, multiple: bool) -> list:
        """After ``state``: the canonical names of the bound vector(s)."""
        self.expect("state")
        self.expect(".")
        t = self.ident("a state item")
        k = t.text
        if k == "material":
            face = self.opt_face()
            self.expect(".")
            p = self.ident("a material property")
            if p.text not in ("ambient", "diffuse", "specular", "emission", "shininess"):
                raise _Syntax(p, f"'{p.text}' is not a material property")
            return [f"state.material.{face}.{p.text}"]
        if k == "light":
            n = self.opt_index(self.lim.max_lights, "light", "MAX_LIGHTS", required=True)
            self.expect(".")
            p = self.ident("a light property")
            if p.text == "spot":
                self.expect(".")
                self.expect("direction", "'direction'")
                return [f"state.light[{n}].spot.direction"]
            if p.text not in ("ambient", "diffuse", "specular", "position", "attenuation",
                              "half"):
                raise _Syntax(p, f"'{p.text}' is not a light property")
            return [f"state.light[{n}].{p.text}"]
        if k == "lightmodel":
            if self.at(".") and self.peek().text == "ambient":
                self.advance()
                self.advance()
                return ["state.lightmodel.ambient"]
            face = self.opt_face()
            self.expect(".")
            self.expect("scenecolor", "'ambient' or 'scenecolor'")
            return [f"state.lightmodel.{face}.scenecolor"]
        if k == "lightprod":
            n = self.opt_index(self.lim.max_lights, "light", "MAX_LIGHTS", required=True)
            face = self.opt_face()
            self.expect(".")
            p = self.ident("a light product property")
            if p.text not in ("ambient", "diffuse", "specular"):
                raise _Syntax(p, f"'{p.text}' is not a light product property")
            return [f"state.lightprod[{n}].{face}.{p.text}"]
        if k == "texenv":
            n = self.opt_index(self.lim.max_texture_units, "legacy texture unit",
                               "MAX_TEXTURE_UNITS")
            self.expect(".")
            self.expect("color", "'color'")
            return [f"state.texenv[{n}].color"]
        if k == "fog":
            self.expect(".")
            p = self.ident("'color' or 'params'")
            if p.text not in ("color", "params"):
                raise _Syntax(p, f"'{p.text}' is not a fog property (color, params)")
            return [f"state.fog.{p.text}"]
        if k == "depth":
            self.expect(".")
            self.expect("range", "'range'")
            return ["state.depth.range"]
        if k == "matrix":
            return self.matrix_item(multiple)
        raise _Syntax(t, f"'{k}' is not a state item")

    def matrix_item(self, multiple: bool) -> list:
        self.expect(".")
        t = self.ident("a matrix name")
        k = t.text
        if k == "modelview":
            n = self.opt_index(self.lim.max_vertex_units, "modelview matrix",
                               "MAX_VERTEX_UNITS_ARB")
            base = f"state.matrix.modelview[{n}]"
        elif k in ("projection", "mvp"):
            base = f"state.matrix.{k}"
        elif k == "texture":
            n = self.opt_index(self.lim.max_texture_coords, "texture coordinate set",
                               "MAX_TEXTURE_COORDS_ARB")
            base = f"state.matrix.texture[{n}]"
        elif k == "palette":
            if self.lim.max_palette_matrices == 0:
                self.error(t, "state.matrix.palette needs ARB_matrix_palette, which is not "
                              "supported")
            n = self.opt_index(max(self.lim.max_palette_matrices, 1), "palette matrix",
                               "MAX_PALETTE_MATRICES_ARB", required=True)
            base = f"state.matrix.palette[{n}]"
        elif k == "program":
            n = self.opt_index(self.lim.max_program_matrices, "program matrix",
                               "MAX_PROGRAM_MATRICES_ARB", required=True)
            base = f"state.matrix.program[{n}]"
        else:
            raise _Syntax(t, f"'{k}' is not a matrix (modelview, projection, mvp, texture, "
                             f"palette, program)")
        if self.at(".") and self.peek().text in ("inverse", "transpose", "invtrans"):
            self.advance()
            base += "." + self.advance().text
        rows = None
        if self.at(".") and self.peek().text == "row":
            self.advance()
            self.advance()
            self.expect("[")
            a, at = self.integer("a matrix row number")
            a = self.check_range(a, at, 4, "matrix row", "4")
            b = a
            if self.at(".."):
                dd = self.advance()
                b, bt = self.integer("a matrix row number")
                b = self.check_range(b, bt, 4, "matrix row", "4")
                if not multiple:
                    self.error(dd, "a row range binds several vectors; only a parameter array "
                                   "can hold them")
                elif a > b:
                    self.error(at, f"first matrix row {a} is greater than the last {b}")
                    b = a
            self.expect("]")
            rows = range(a, b + 1)
        if rows is None:
            if not multiple:
                raise _Syntax(self.tok, "a matrix binds four vectors; select one with .row[n] "
                                        "(or bind it to a parameter array)")
            rows = range(4)
        return [f"{base}.row[{r}]" for r in rows]

    def program_item(self, multiple: bool) -> list:
        self.expect("program")
        self.expect(".")
        t = self.ident("'env' or 'local'")
        if t.text not in ("env", "local"):
            raise _Syntax(t, f"'{t.text}' is not a program parameter (env, local)")
        lim = self.lim.max_env_parameters if t.text == "env" else self.lim.max_local_parameters
        name = "MAX_PROGRAM_ENV_PARAMETERS_ARB" if t.text == "env" else \
            "MAX_PROGRAM_LOCAL_PARAMETERS_ARB"
        self.expect("[")
        a, at = self.integer(f"a program {t.text} parameter number")
        a = self.check_range(a, at, lim, f"program {t.text} parameter", name)
        b = a
        if self.at(".."):
            dd = self.advance()
            b, bt = self.integer(f"a program {t.text} parameter number")
            b = self.check_range(b, bt, lim, f"program {t.text} parameter", name)
            if not multiple:
                self.error(dd, "a parameter range binds several vectors; only a parameter "
                               "array can hold them")
                b = a
            elif a > b:
                self.error(at, f"first parameter number {a} is greater than the last {b}")
                b = a
        self.expect("]")
        return [ir.ParamBinding(t.text, (n,)) for n in range(a, b + 1)]

    def signed_float(self) -> float:
        sign = 1.0
        if self.at("-") or self.at("+"):
            sign = -1.0 if self.advance().text == "-" else 1.0
        t = self.tok
        if t.kind not in ("INT", "FLOAT"):
            raise _Syntax(t, f"expected a number, found {self._desc(t)}")
        self.advance()
        return _f32(sign * float(t.text))

    def const_vector(self) -> ir.ParamBinding:
        self.expect("{")
        vals = [self.signed_float()]
        while self.at(","):
            c = self.advance()
            if len(vals) == 4:
                raise _Syntax(c, "a constant vector has at most four components")
            vals.append(self.signed_float())
        self.expect("}", "'}' or ',' in the constant vector")
        vals += [0.0, 0.0, 1.0][len(vals) - 1:]
        return ir.ParamBinding("const", tuple(vals))

    def param_single_decl(self) -> int:
        t = self.tok
        self.bstart = t
        if self.at("state"):
            return self.add_param(ir.ParamBinding("state", (self.state_item(False)[0],)))
        if self.at("program"):
            return self.add_param(self.program_item(False)[0])
        if self.at("{"):
            return self.add_param(self.const_vector())
        if self.at("-") or self.at("+") or t.kind in ("INT", "FLOAT"):
            v = self.signed_float()
            return self.add_param(ir.ParamBinding("const", (v, v, v, v)))
        raise _Syntax(t, f"expected a state, program or constant binding, found {self._desc(t)}")

    def param_multiple_item(self) -> list:
        t = self.tok
        self.bstart = t
        if self.at("state"):
            return [self.add_param(ir.ParamBinding("state", (n,)))
                    for n in self.state_item(True)]
        if self.at("program"):
            return [self.add_param(b) for b in self.program_item(True)]
        if self.at("{"):
            return [self.add_param(self.const_vector())]
        if self.at("-") or self.at("+") or t.kind in ("INT", "FLOAT"):
            v = self.signed_float()
            return [self.add_param(ir.ParamBinding("const", (v, v, v, v)))]
        raise _Syntax(t, f"expected a state, program or constant binding, found {self._desc(t)}")

    # -- operands ----------------------------------------------------------------------------
    def src_reg(self) -> tuple:
        """<srcReg>: (file, index)."""
        t = self.tok
        self.bstart = t
        if self.at("fragment"):
            return "attrib", self.attrib_binding()
        if self.at("state"):
            return "param", self.add_param(ir.ParamBinding("state", (self.state_item(False)[0],)))
        if self.at("program"):
            return "param", self.add_param(self.program_item(False)[0])
        if self.at("{"):
            return "param", self.add_param(self.const_vector())
        if t.kind in ("INT", "FLOAT"):
            self.advance()
            v = _f32(float(t.text))
            return "param", self.add_param(ir.ParamBinding("const", (v, v, v, v)))
        if self.at("result"):
            self.result_binding()
            self.error(t, "fragment program result variables are write-only")
            return "temp", 0
        if t.kind != "IDENT":
            raise _Syntax(t, f"expected a source register, found {self._desc(t)}")
        self.advance()
        if t.text in _RESERVED:
            raise _Syntax(t, f"'{t.text}' is a reserved keyword, not a register")
        sym = self.names.get(t.text)
        if sym is None:
            self.error(t, f"'{t.text}' is not a declared variable")
            if self.at("["):
                self.advance()
                self.integer()
                self.expect("]")
            return "temp", 0
        if sym.kind == "array":
            if not self.at("["):
                self.error(t, f"parameter array '{t.text}' must be indexed ({t.text}[n])")
                return "param", sym.value[0]
            self.advance()
            n, nt = self.integer("an array index")
            self.expect("]")
            if n >= len(sym.value):
                self.error(nt, f"array index {self._int(n, nt)} out of range: '{t.text}' has "
                               f"{len(sym.value)} entries")
                return "param", sym.value[0]
            return "param", sym.value[n]
        if self.at("["):
            self.error(self.tok, f"'{t.text}' is not a parameter array and cannot be indexed")
            self.advance()
            self.integer()
            self.expect("]")
        if sym.kind == "output":
            self.error(t, f"'{t.text}' is a result variable; fragment program result "
                          f"variables are write-only")
            return "temp", 0
        return {"temp": "temp", "attrib": "attrib", "param": "param"}[sym.kind], sym.value

    def suffix(self, scalar: bool) -> tuple:
        if not self.at("."):
            if scalar:
                raise _Syntax(self.tok, "a scalar operand needs a component suffix "
                                        "(.x, .y, .z, .w, .r, .g, .b or .a)")
            return ir.IDENTITY_SWIZZLE
        self.advance()
        t = self.ident("a swizzle suffix")
        s = t.text
        for names in ("xyzw", "rgba"):
            if all(ch in names for ch in s):
                if len(s) == 1:
                    c = names.index(s)
                    return (c, c, c, c)
                if len(s) == 4 and not scalar:
                    return tuple(names.index(ch) for ch in s)
        if scalar:
            raise _Syntax(t, f"'.{s}' is not a scalar suffix (one of x, y, z, w, r, g, b, a)")
        raise _Syntax(t, f"'.{s}' is not a swizzle suffix (one component, or four of xyzw "
                         f"or of rgba, not mixed)")

    def src(self, scalar: bool) -> ir.SrcReg:
        negate = False
        if self.at("-") or self.at("+"):
            negate = self.advance().text == "-"
        st = self.tok
        file, index = self.src_reg()
        sw = self.suffix(scalar)
        return ir.SrcReg(file, index, sw, negate, SourcePos(st.line, st.column))

    def dst(self) -> ir.DstReg:
        t = self.tok
        pos = SourcePos(t.line, t.column)
        if self.at("result"):
            file, index = "output", self.result_binding()
        elif t.kind == "IDENT" and t.text not in _RESERVED:
            self.advance()
            sym = self.names.get(t.text)
            if sym is None:
                self.error(t, f"'{t.text}' is not a declared variable")
                file, index = "temp", 0
            elif sym.kind == "temp":
                file, index = "temp", sym.value
            elif sym.kind == "output":
                file, index = "output", sym.value
            elif sym.kind == "attrib":
                self.error(t, f"'{t.text}' is a fragment attribute; attribute variables are "
                              f"read-only")
                file, index = "temp", 0
            else:
                self.error(t, f"'{t.text}' is a program parameter; parameters cannot be "
                              f"written")
                file, index = "temp", 0
                if sym.kind == "array" and self.at("["):
                    self.advance()
                    self.integer()
                    self.expect("]")
        elif self.at("fragment") or self.at("state") or self.at("program"):
            raise _Syntax(t, f"'{t.text}' bindings are read-only and cannot be a destination")
        else:
            raise _Syntax(t, f"expected a destination register, found {self._desc(t)}")
        mask = "xyzw"
        if self.at("."):
            self.advance()
            m = self.ident("a write mask")
            mask = None
            for names in ("xyzw", "rgba"):
                if m.text and all(ch in names for ch in m.text):
                    idx = [names.index(ch) for ch in m.text]
                    if idx == sorted(set(idx)):
                        mask = "".join("xyzw"[k] for k in idx)
            if mask is None:
                raise _Syntax(m, f"'.{m.text}' is not a write mask (components in xyzw or rgba "
                                 f"order, not mixed, each at most once)")
        return ir.DstReg(file, index, mask, pos)

    def ext_swizzle(self) -> tuple:
        comps = []
        sets = set()
        first = self.tok
        for k in range(4):
            if k:
                self.expect(",", "',' in the extended swizzle (four components)")
            neg = False
            if self.at("-") or self.at("+"):
                neg = self.advance().text == "-"
            t = self.tok
            if t.kind == "INT" and t.text in ("0", "1"):
                self.advance()
                comps.append((ir.SWZ_ZERO if t.text == "0" else ir.SWZ_ONE, neg))
            elif t.kind == "IDENT" and len(t.text) == 1 and t.text in "xyzwrgba":
                self.advance()
                if t.text in "xyzw":
                    sets.add("xyzw")
                    comps.append(("xyzw".index(t.text), neg))
                else:
                    sets.add("rgba")
                    comps.append(("rgba".index(t.text), neg))
            else:
                raise _Syntax(t, f"expected an extended swizzle component (0, 1, x, y, z, w, "
                                 f"r, g, b or a), found {self._desc(t)}")
        if len(sets) > 1:
            self.error(first, "extended swizzle mixes xyzw and rgba components")
        return tuple(comps)

    def instruction(self) -> None:
        t = self.advance()
        name = t.text
        sat = name.endswith(_SAT) and name != "KIL"
        op = name[:-len(_SAT)] if sat else name
        if op not in ir.OPCODES or name == "KIL_SAT":
            raise _Syntax(t, f"'{name}' is not an instruction or declaration")
        pos = SourcePos(t.line, t.column)
        if op == "KIL":
            s = self.src(False)
            self.instructions.append(ir.Instruction("KIL", False, None, (s,), pos=pos))
            return
        d = self.dst()
        self.expect(",", "',' after the destination")
        if op == "SWZ":
            st = self.tok
            file, index = self.src_reg()
            if self.at("."):
                raise _Syntax(self.tok, "SWZ takes no swizzle suffix on its source; "
                                        "the extended swizzle follows after ','")
            s = ir.SrcReg(file, index, ir.IDENTITY_SWIZZLE, False, SourcePos(st.line, st.column))
            self.expect(",", "',' and the extended swizzle")
            ext = self.ext_swizzle()
            self.instructions.append(ir.Instruction("SWZ", sat, d, (s,), ext, pos=pos))
            return
        if op in ir.SAMPLE_OPCODES:
            s = self.src(False)
            self.expect(",", "',' and a texture image unit")
            self.expect("texture", "'texture'")
            unit = self.opt_index(self.lim.max_texture_image_units, "texture image unit",
                                  "MAX_TEXTURE_IMAGE_UNITS_ARB")
            self.expect(",", "',' and a texture target")
            tt = self.tok
            if tt.text not in ir.TARGETS or tt.kind not in ("TARGET", "IDENT"):
                raise _Syntax(tt, f"expected a texture target (1D, 2D, 3D, CUBE, RECT), found "
                                  f"{self._desc(tt)}")
            self.advance()
            self.instructions.append(ir.Instruction(op, sat, d, (s,), None, unit, tt.text, pos))
            return
        if op in ir.SCALAR_OPCODES:
            srcs = (self.src(True),)
        elif op == "POW":
            a = self.src(True)
            self.expect(",", "',' and the second operand")
            srcs = (a, self.src(True))
        else:
            n = 1 if op in ir.VECTOR1_OPCODES else (2 if op in ir.BINARY_OPCODES else 3)
            srcs = [self.src(False)]
            for _ in range(n - 1):
                self.expect(",", "',' and the next operand")
                srcs.append(self.src(False))
            srcs = tuple(srcs)
        self.instructions.append(ir.Instruction(op, sat, d, srcs, pos=pos))


def count_indirections(instructions) -> int:
    """Texture indirections as the spec counts them (issue 24 pseudo-code).

    Write masks and swizzles are ignored; only temporaries matter.
    """
    return 1 + len(indirection_starts(instructions))


def indirection_starts(instructions) -> list:
    """Indices of the texture instructions that start a new node (indirection 2, 3, ...)."""
    starts = []
    temps_output = set()
    alu_temps = set()
    for k, ins in enumerate(instructions):
        out_temp = ins.dst.index if ins.dst is not None and ins.dst.file == "temp" else None
        if ins.is_tex:
            s = ins.srcs[0]
            if (s.file == "temp" and s.index in temps_output) or \
                    (ins.opcode != "KIL" and out_temp is not None and out_temp in alu_temps):
                starts.append(k)
                temps_output = set()
                alu_temps = set()
        else:
            for s in ins.srcs:
                if s.file == "temp":
                    alu_temps.add(s.index)
            if out_temp is not None:
                alu_temps.add(out_temp)
        if ins.opcode != "KIL" and out_temp is not None:
            temps_output.add(out_temp)
    return starts


def resources(program: ir.Program) -> dict:
    """The program's resource counts as GetProgramiv reports them.

    Returns
    -------
    dict with ``instructions``, ``alu_instructions``, ``tex_instructions``,
    ``tex_indirections``, ``temporaries``, ``parameters``, ``attribs``.
    """
    nalu = sum(1 for i in program.instructions if not i.is_tex)
    ntex = len(program.instructions) - nalu
    seen = set()
    for p in program.params:
        # constants count once per numerically distinct vector (-0.0 == 0.0)
        seen.add(("const", p.value) if p.kind == "const" else (p.kind, p.value))
    return {
        "instructions": len(program.instructions), "alu_instructions": nalu,
        "tex_instructions": ntex, "tex_indirections": count_indirections(program.instructions),
        "temporaries": program.num_temps, "parameters": len(seen),
        "attribs": len(program.attribs),
    }


def _check_limits(p: _Parser, program: ir.Program, end: Token) -> None:
    """Each limit's error points at the first item over the limit (END if unknown)."""
    lim = p.lim
    res = resources(program)
    fog = program.fog_option
    minus = {"ARB_fog_exp": 3, "ARB_fog_exp2": 4, "ARB_fog_linear": 2}.get(fog, 0)
    note = f" (reduced for OPTION {fog})" if fog else ""
    ins = program.instructions

    def at_ins(items, k):
        if k < len(items) and items[k].pos is not None:
            return items[k].pos
        return end

    def over(count, limit, what, name, reduce, where):
        limit = limit - reduce
        if count > limit:
            tok = where(limit)
            p.error(tok, f"program exceeds the {what} limit: {count} > {name} = {limit}"
                         f"{note if reduce else ''}")

    alu = [i for i in ins if not i.is_tex]
    tex = [i for i in ins if i.is_tex]
    starts = [ins[k] for k in indirection_starts(ins)]
    distinct = []
    seen = set()
    for b, tok in zip(program.params, p.param_pos):
        key = ("const", b.value) if b.kind == "const" else (b.kind, b.value)
        if key not in seen:
            seen.add(key)
            distinct.append(tok)

    def at_tok(toks):
        return lambda k: toks[k] if k < len(toks) else end

    over(res["instructions"], lim.max_instructions, "instruction",
         "MAX_PROGRAM_INSTRUCTIONS_ARB", minus, lambda k: at_ins(ins, k))
    over(res["alu_instructions"], lim.max_alu_instructions, "ALU instruction",
         "MAX_PROGRAM_ALU_INSTRUCTIONS_ARB", minus, lambda k: at_ins(alu, k))
    over(res["tex_instructions"], lim.max_tex_instructions, "texture instruction",
         "MAX_PROGRAM_TEX_INSTRUCTIONS_ARB", 0, lambda k: at_ins(tex, k))
    # node limit+1 is started by starts[limit - 1]
    over(res["tex_indirections"], lim.max_tex_indirections, "texture indirection",
         "MAX_PROGRAM_TEX_INDIRECTIONS_ARB", 0, lambda k: at_ins(starts, k - 1))
    over(res["temporaries"], lim.max_temporaries, "temporary",
         "MAX_PROGRAM_TEMPORARIES_ARB", 1 if fog else 0, at_tok(p.temp_pos))
    over(res["parameters"], lim.max_parameters, "program parameter binding",
         "MAX_PROGRAM_PARAMETERS_ARB", 2 if fog else 0, at_tok(distinct))
    over(res["attribs"], lim.max_attribs, "attribute binding",
         "MAX_PROGRAM_ATTRIBS_ARB", 1 if fog else 0, at_tok(p.attrib_pos))


def parse(text: str, source: str = "<string>", limits: Limits | str | None = None) -> ir.Program:
    """Parse and check a ``!!ARBfp1.0`` program text.

    Parameters
    ----------
    text : str
    source : str
        Name for messages.
    limits : Limits or str, optional
        A :class:`Limits` or a profile name of :data:`LIMITS`; default ``"radeon9700"``.

    Raises
    ------
    gpuemu.ProgramError
        With every error found.
    """
    if limits is None:
        limits = DEFAULT_LIMITS
    elif isinstance(limits, str):
        if limits not in LIMITS:
            raise ValueError(f"unknown limits profile {limits!r}; one of {sorted(LIMITS)}")
        limits = LIMITS[limits]
    sink = DiagnosticSink(text, source)
    toks = tokenize(text, sink)
    if sink.errors and toks[-1].kind == "EOF" and len(toks) == 1:
        sink.raise_if_errors()
    p = _Parser(toks, sink, limits)
    p.program()
    # one texture target per image unit (3.11.6)
    targets = {}
    for ins in p.instructions:
        if ins.unit is None:
            continue
        prev = targets.setdefault(ins.unit, ins.target)
        if prev != ins.target:
            sink.error(ins.pos.line, ins.pos.column,
                       f"program samples from multiple texture targets on texture image unit "
                       f"{ins.unit} ({prev} and {ins.target})")
    program = ir.Program(tuple(p.options), tuple(p.instructions), p.num_temps,
                         tuple(p.attribs), tuple(p.params), source, text)
    end = p.toks[max(p.i - 1, 0)]
    _check_limits(p, program, end)
    sink.raise_if_errors()
    return program

