"""The entry points of ATI_fragment_shader, and ATI_text_fragment_shader's program objects.

A 2002 setup ports call for call::

    shader = ctx.GenFragmentShadersATI(1)
    ctx.BindFragmentShaderATI(shader)
    ctx.BeginFragmentShaderATI()
    ctx.PassTexCoordATI(gl.REG_0_ATI, gl.TEXTURE0_ARB, gl.SWIZZLE_STR_ATI)
    ctx.ColorFragmentOp2ATI(gl.SUB_ATI, gl.REG_2_ATI, gl.NONE, gl.NONE,
                            gl.REG_0_ATI, gl.RED, gl.NONE, gl.REG_0_ATI, gl.GREEN, gl.NONE)
    ...
    ctx.EndFragmentShaderATI()
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)

A definition is checked call by call with the errors of the specification (its Errors
section), by :class:`DefinitionCalls`; the same class receives the calls that an
``!!ATIfs1.0`` text turns into (:func:`program_calls`), which is how ``ProgramStringARB(
TEXT_FRAGMENT_SHADER_ATI, ...)`` and :func:`gpuemu.api.nvparse` load a text: the two roads
build the same definition. :meth:`ShaderDefinition.program` gives the
:class:`gpuemu.afs.ir.Program` the executors run.

Choices where the specification leaves room (docs/gl_entry_points.md):

* "each texture coordinate source can only draw upon STR or STQ components throughout the
  shader" names no error: a routing call that breaks it is INVALID_OPERATION, as the
  listed same-pass rule is.
* A definition that cannot be run (AFS: "undefined") - being defined, failed at
  EndFragmentShaderATI, never defined - draws nothing and records INVALID_OPERATION at the
  draw, as an invalid ARB fragment program does.
* Constants outside [0, 1] ("undefined values") are clamped to [0, 1] when set; the global
  constants (SetFragmentShaderConstantATI outside a definition) start as (0, 0, 0, 0).
* A SampleMapATI of a unit with no complete texture reads (0, 0, 0, 0).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import Call, bits, enum, enum_name, gl_command, values_of

__all__ = ["AtiFragmentShaderCommands", "ShaderDefinition", "DefinitionCalls", "program_calls",
           "NUM_REGISTERS", "NUM_CONSTANTS", "NUM_TEXTURE_UNITS"]

NUM_REGISTERS = 6
NUM_CONSTANTS = 8
#: Texture units of the Radeon 8500 (TEXTURE6/7 are "greater than the number of texture
#: units available": INVALID_ENUM).
NUM_TEXTURE_UNITS = 6
MAX_PAIRS = 8
NUM_ENV_PARAMETERS = 8     # ATI_text_fragment_shader: program.env[0..7], program.local[0..7]

_OPS = {1: {gl.MOV_ATI: "MOV"},
        2: {gl.ADD_ATI: "ADD", gl.MUL_ATI: "MUL", gl.SUB_ATI: "SUB", gl.DOT3_ATI: "DOT3",
            gl.DOT4_ATI: "DOT4"},
        3: {gl.MAD_ATI: "MAD", gl.LERP_ATI: "LERP", gl.CND_ATI: "CND", gl.CND0_ATI: "CND0",
            gl.DOT2_ADD_ATI: "DOT2ADD"}}
_OP_ENUM = {name: k for table in _OPS.values() for k, name in table.items()}
_OP_ENUM_NAME = {"MOV": "MOV_ATI", "ADD": "ADD_ATI", "MUL": "MUL_ATI", "SUB": "SUB_ATI",
                 "DOT3": "DOT3_ATI", "DOT4": "DOT4_ATI", "MAD": "MAD_ATI", "LERP": "LERP_ATI",
                 "CND": "CND_ATI", "CND0": "CND0_ATI", "DOT2ADD": "DOT2_ADD_ATI"}
_SWIZZLE = {gl.SWIZZLE_STR_ATI: "str", gl.SWIZZLE_STQ_ATI: "stq",
            gl.SWIZZLE_STR_DR_ATI: "str_dr", gl.SWIZZLE_STQ_DQ_ATI: "stq_dq"}
_SWIZZLE_ENUM = {v: k for k, v in _SWIZZLE.items()}
_REP = {gl.NONE: None, gl.RED: "r", gl.GREEN: "g", gl.BLUE: "b", gl.ALPHA: "a"}
_REP_NAME = {None: "NONE", "r": "RED", "g": "GREEN", "b": "BLUE", "a": "ALPHA"}
_MASK_BITS = {"r": gl.RED_BIT_ATI, "g": gl.GREEN_BIT_ATI, "b": gl.BLUE_BIT_ATI}
_DST_SCALE = {gl.X2_BIT_ATI: "2x", gl.X4_BIT_ATI: "4x", gl.X8_BIT_ATI: "8x",
              gl.HALF_BIT_ATI: "half", gl.QUARTER_BIT_ATI: "quarter",
              gl.EIGHTH_BIT_ATI: "eighth"}
_DST_SCALE_BIT = {v: k for k, v in _DST_SCALE.items()}
_ARG_MOD_BITS = gl.X2_BIT_ATI | gl.COMP_BIT_ATI | gl.NEGATE_BIT_ATI | gl.BIAS_BIT_ATI


# ------------------------------------------------------------------ a definition
@dataclass
class _PassState:
    routes: list = field(default_factory=list)
    pairs: list = field(default_factory=list)      # [color or None, alpha or None]
    swizzles: dict = field(default_factory=dict)   # (kind, index) -> swizzle in this pass
    last_color_open: bool = False                  # the last ALU call was a color op whose
                                                   # pair has no alpha op yet


@dataclass
class ShaderDefinition:
    """The instructions of one fragment shader as the calls give them.

    ``phase``: 0 nothing yet, 1 routing of pass 1, 2 ALU of pass 1, 3 routing of pass 2,
    4 ALU of pass 2. ``constants``: CON_k -> value set inside the definition;
    ``bindings``: CON_k -> ("env" | "local", i), which only a text program has.
    """

    passes: list = field(default_factory=list)
    phase: int = 0
    constants: dict = field(default_factory=dict)
    bindings: dict = field(default_factory=dict)
    families: dict = field(default_factory=dict)   # texture coordinate set -> "str" / "stq"

    def program(self, global_constants=None):
        """The :class:`gpuemu.afs.ir.Program`: one pass or two (the last is the output pass).

        Parameters
        ----------
        global_constants : float32 (8, 4), optional
            The global values of the constants the program reads and neither sets nor binds
            itself (SetFragmentShaderConstantATI outside a definition); written into the IR
            as literal bindings. Without them such a constant reads (0, 0, 0, 0).
        """
        from ..afs import ir
        passes = []
        for p in self.passes or [_PassState()]:
            pairs = []
            for color, alpha in p.pairs:
                if alpha is not None and color is not None and alpha.op in ir.DOT_OPCODES:
                    # the alpha half of a dot product ignores its arguments (Table 3.21 note):
                    # they are the colour op's, so the pair is one text statement
                    alpha = ir.AlphaOp(alpha.op, alpha.dst, alpha.mod, alpha.sat, color.args)
                pairs.append(ir.Pair(color, alpha))
            passes.append(ir.Pass(tuple(p.routes), tuple(pairs)))
        consts = []
        read = {a.index for p in passes for pair in p.pairs for op in (pair.color, pair.alpha)
                if op is not None for a in op.args if a.kind == "c"}
        for k in range(NUM_CONSTANTS):
            if k in self.bindings:
                kind, i = self.bindings[k]
                consts.append(ir.ConstBinding(k, kind, param=i))
            elif k in self.constants:
                consts.append(ir.ConstBinding(k, "literal", values=tuple(self.constants[k])))
            elif k in read and global_constants is not None:
                vals = tuple(float(x) for x in global_constants[k])
                consts.append(ir.ConstBinding(k, "literal", values=vals))
        return ir.Program(tuple(passes), tuple(consts),
                          source="<GL state: ATI fragment shader>")


def _reg(v, what: str, name: str) -> int:
    k = int(v) - gl.REG_0_ATI
    if not 0 <= k < NUM_REGISTERS:
        raise GLError(gl.INVALID_ENUM, f"{what}: {name} {enum_name(v)} is not REG_0_ATI.."
                      f"REG_{NUM_REGISTERS - 1}_ATI")
    return k


def _source(v, what: str, name: str) -> tuple:
    """A routing source: ("t", unit) or ("r", register)."""
    if gl.TEXTURE0 <= int(v) < gl.TEXTURE0 + NUM_TEXTURE_UNITS:
        return "t", int(v) - gl.TEXTURE0
    if gl.REG_0_ATI <= int(v) < gl.REG_0_ATI + NUM_REGISTERS:
        return "r", int(v) - gl.REG_0_ATI
    raise GLError(gl.INVALID_ENUM, f"{what}: {name} {enum_name(v)} is not a register or a "
                  f"texture unit 0..{NUM_TEXTURE_UNITS - 1}")


def _arg(v, rep, mod, what: str, n: int):
    from ..afs import ir
    v = int(v)
    if gl.REG_0_ATI <= v < gl.REG_0_ATI + NUM_REGISTERS:
        kind, index = "r", v - gl.REG_0_ATI
    elif gl.CON_0_ATI <= v < gl.CON_0_ATI + NUM_CONSTANTS:
        kind, index = "c", v - gl.CON_0_ATI
    elif v == gl.ZERO:
        kind, index = "zero", 0
    elif v == gl.ONE:
        kind, index = "one", 0
    elif v == gl.PRIMARY_COLOR_ARB:
        kind, index = "color0", 0
    elif v == gl.SECONDARY_INTERPOLATOR_ATI:
        kind, index = "color1", 0
    else:
        raise GLError(gl.INVALID_ENUM, f"{what}: arg{n} {enum_name(v)} is not a register, "
                      "constant, ZERO, ONE, PRIMARY_COLOR_ARB or SECONDARY_INTERPOLATOR_ATI")
    if int(rep) not in _REP:
        raise GLError(gl.INVALID_ENUM, f"{what}: arg{n}Rep {enum_name(rep)} is not NONE, RED, "
                      "GREEN, BLUE or ALPHA")
    mod = int(mod)
    if mod & ~_ARG_MOD_BITS:
        raise GLError(gl.INVALID_ENUM, f"{what}: arg{n}Mod 0x{mod:X} has bits other than "
                      "2X_BIT_ATI, COMP_BIT_ATI, NEGATE_BIT_ATI, BIAS_BIT_ATI")
    return ir.Arg(kind, index, _REP[int(rep)], neg=bool(mod & gl.NEGATE_BIT_ATI),
                  x2=bool(mod & gl.X2_BIT_ATI), bias=bool(mod & gl.BIAS_BIT_ATI),
                  comp=bool(mod & gl.COMP_BIT_ATI))


def _dst_mod(v, what: str) -> tuple:
    v = int(v)
    if v & ~(0x3F | gl.SATURATE_BIT_ATI):
        raise GLError(gl.INVALID_ENUM, f"{what}: dstMod 0x{v:X} has unknown bits")
    scales = [name for bit, name in _DST_SCALE.items() if v & bit]
    if len(scales) > 1:
        raise GLError(gl.INVALID_ENUM, f"{what}: dstMod has several mutually exclusive "
                      f"modifiers ({', '.join(scales)})")
    return (scales[0] if scales else "none"), bool(v & gl.SATURATE_BIT_ATI)


class DefinitionCalls:
    """The definition commands of ATI_fragment_shader applied to one
    :class:`ShaderDefinition`: every check of the specification, raising GLError; the
    definition is unchanged by a failed call. The context's entry points forward to it;
    the text road issues :func:`program_calls` to it.
    """

    def __init__(self, definition: ShaderDefinition) -> None:
        self.d = definition

    # -- routing ---------------------------------------------------------------------------
    def _route(self, op: str, dst, src, swizzle, what: str) -> None:
        from ..afs import ir
        d = self.d
        k = _reg(dst, what, "dst")
        kind, index = _source(src, what, "coord" if op == "PassTexCoord" else "interp")
        if int(swizzle) not in _SWIZZLE:
            raise GLError(gl.INVALID_ENUM, f"{what}: swizzle {enum_name(swizzle)}")
        sw = _SWIZZLE[int(swizzle)]
        if d.phase == 4:
            raise GLError(gl.INVALID_OPERATION, f"{what}: two shader passes have already been "
                          "specified")
        phase = {0: 1, 1: 1, 2: 3, 3: 3}[d.phase]
        if kind == "r" and phase == 1:
            raise GLError(gl.INVALID_OPERATION, f"{what}: a register source (REG_{index}_ATI) in "
                          "the first pass")
        if kind == "r" and sw in ("stq", "stq_dq"):
            raise GLError(gl.INVALID_OPERATION, f"{what}: a register source with "
                          f"{enum_name(swizzle)}")
        p = d.passes[-1] if phase == d.phase else _PassState()
        if any(r.dst == k for r in p.routes):
            raise GLError(gl.INVALID_OPERATION, f"{what}: REG_{k}_ATI is already written by a "
                          "routing instruction of this pass")
        old = p.swizzles.get((kind, index))
        if old is not None and old != sw:
            raise GLError(gl.INVALID_OPERATION, f"{what}: {kind}{index} is read with another "
                          "swizzle in this pass")
        family = "stq" if sw.startswith("stq") else "str"
        if kind == "t" and d.families.get(index, family) != family:
            raise GLError(gl.INVALID_OPERATION, f"{what}: TEXTURE{index}_ARB was read with the "
                          f"{d.families[index]} components; a coordinate set draws on STR or "
                          "STQ throughout the shader")
        if phase != d.phase:
            d.passes.append(p)
            d.phase = phase
        p.routes.append(ir.Route(op, k, kind, index, sw))
        p.swizzles[(kind, index)] = sw
        p.last_color_open = False
        if kind == "t":
            d.families[index] = family

    def PassTexCoordATI(self, dst, coord, swizzle) -> None:
        self._route("PassTexCoord", dst, coord, swizzle, "PassTexCoordATI")

    def SampleMapATI(self, dst, interp, swizzle) -> None:
        self._route("SampleMap", dst, interp, swizzle, "SampleMapATI")

    # -- ALU -------------------------------------------------------------------------------
    def _alu_pass(self) -> tuple:
        d = self.d
        phase = {0: 2, 1: 2, 2: 2, 3: 4, 4: 4}[d.phase]
        p = d.passes[-1] if d.phase in (1, 2, 3, 4) else _PassState()
        return phase, p

    def _commit(self, phase, p) -> None:
        d = self.d
        if not d.passes or d.passes[-1] is not p:
            d.passes.append(p)
        d.phase = phase

    @staticmethod
    def _check_constants(args, n: int, what: str) -> None:
        consts = {a.index for a in args if a.kind == "c"}
        if n == 3 and len(consts) == 3:
            raise GLError(gl.INVALID_OPERATION, f"{what}: three different constants")

    def _color(self, n: int, op, dst, dstMask, dstMod, args) -> None:
        from ..afs import ir
        w = f"ColorFragmentOp{n}ATI"
        if int(op) not in _OPS[n]:
            raise GLError(gl.INVALID_ENUM, f"{w}: op {enum_name(op)}")
        name = _OPS[n][int(op)]
        k = _reg(dst, w, "dst")
        mask_bits = int(dstMask)
        if mask_bits & ~(gl.RED_BIT_ATI | gl.GREEN_BIT_ATI | gl.BLUE_BIT_ATI):
            raise GLError(gl.INVALID_ENUM, f"{w}: dstMask 0x{mask_bits:X}")
        mask = "".join(c for c, bit in _MASK_BITS.items() if mask_bits & bit) or "rgb"
        mod, sat = _dst_mod(dstMod, w)
        a = tuple(_arg(v, r, m, w, i + 1) for i, (v, r, m) in enumerate(args))
        phase, p = self._alu_pass()
        if len(p.pairs) >= MAX_PAIRS:
            raise GLError(gl.INVALID_OPERATION, f"{w}: more than {MAX_PAIRS} instructions in "
                          "this shader pass")
        for i, x in enumerate(a):
            if x.kind == "color1" and (x.rep == "a" or (name == "DOT4" and x.rep is None)):
                raise GLError(gl.INVALID_OPERATION, f"{w}: arg{i + 1} reads the alpha of "
                              "SECONDARY_INTERPOLATOR_ATI")
        self._check_constants(a, n, w)
        self._commit(phase, p)
        p.pairs.append([ir.ColorOp(name, k, mask, mod, sat, a), None])
        p.last_color_open = True

    def _alpha(self, n: int, op, dst, dstMod, args) -> None:
        from ..afs import ir
        w = f"AlphaFragmentOp{n}ATI"
        if int(op) not in _OPS[n]:
            raise GLError(gl.INVALID_ENUM, f"{w}: op {enum_name(op)}")
        name = _OPS[n][int(op)]
        k = _reg(dst, w, "dst")
        mod, sat = _dst_mod(dstMod, w)
        a = tuple(_arg(v, r, m, w, i + 1) for i, (v, r, m) in enumerate(args))
        phase, p = self._alu_pass()
        joins = phase == self.d.phase and p.last_color_open
        prev = p.pairs[-1][0] if joins else None
        if name in ir.DOT_OPCODES and (prev is None or prev.op != name):
            raise GLError(gl.INVALID_OPERATION, f"{w}: {_OP_ENUM_NAME[name]} without the "
                          "matching colour instruction immediately before it")
        if prev is not None and prev.op == "DOT4" and name != "DOT4":
            raise GLError(gl.INVALID_OPERATION, f"{w}: only DOT4_ATI may follow a DOT4_ATI "
                          "colour instruction")
        if not joins and len(p.pairs) >= MAX_PAIRS:
            raise GLError(gl.INVALID_OPERATION, f"{w}: more than {MAX_PAIRS} instructions in "
                          "this shader pass")
        for i, x in enumerate(a):
            if x.kind == "color1" and x.rep in (None, "a"):
                raise GLError(gl.INVALID_OPERATION, f"{w}: arg{i + 1} reads the alpha of "
                              "SECONDARY_INTERPOLATOR_ATI")
        self._check_constants(a, n, w)
        self._commit(phase, p)
        alpha = ir.AlphaOp(name, k, mod, sat, a)
        if joins:
            p.pairs[-1][1] = alpha
        else:
            p.pairs.append([None, alpha])
        p.last_color_open = False

    def ColorFragmentOp1ATI(self, op, dst, dstMask, dstMod, arg1, arg1Rep, arg1Mod) -> None:
        self._color(1, op, dst, dstMask, dstMod, [(arg1, arg1Rep, arg1Mod)])

    def ColorFragmentOp2ATI(self, op, dst, dstMask, dstMod, arg1, arg1Rep, arg1Mod,
                            arg2, arg2Rep, arg2Mod) -> None:
        self._color(2, op, dst, dstMask, dstMod, [(arg1, arg1Rep, arg1Mod),
                                                  (arg2, arg2Rep, arg2Mod)])

    def ColorFragmentOp3ATI(self, op, dst, dstMask, dstMod, arg1, arg1Rep, arg1Mod,
                            arg2, arg2Rep, arg2Mod, arg3, arg3Rep, arg3Mod) -> None:
        self._color(3, op, dst, dstMask, dstMod, [(arg1, arg1Rep, arg1Mod),
                                                  (arg2, arg2Rep, arg2Mod),
                                                  (arg3, arg3Rep, arg3Mod)])

    def AlphaFragmentOp1ATI(self, op, dst, dstMod, arg1, arg1Rep, arg1Mod) -> None:
        self._alpha(1, op, dst, dstMod, [(arg1, arg1Rep, arg1Mod)])

    def AlphaFragmentOp2ATI(self, op, dst, dstMod, arg1, arg1Rep, arg1Mod,
                            arg2, arg2Rep, arg2Mod) -> None:
        self._alpha(2, op, dst, dstMod, [(arg1, arg1Rep, arg1Mod), (arg2, arg2Rep, arg2Mod)])

    def AlphaFragmentOp3ATI(self, op, dst, dstMod, arg1, arg1Rep, arg1Mod,
                            arg2, arg2Rep, arg2Mod, arg3, arg3Rep, arg3Mod) -> None:
        self._alpha(3, op, dst, dstMod, [(arg1, arg1Rep, arg1Mod), (arg2, arg2Rep, arg2Mod),
                                         (arg3, arg3Rep, arg3Mod)])

    def SetFragmentShaderConstantATI(self, dst, value) -> None:
        k = _constant_index(dst, "SetFragmentShaderConstantATI")
        self.d.constants[k] = _constant_value(value)

    def finish(self):
        """EndFragmentShaderATI's checks; the IR (without global constants) on success."""
        d = self.d
        if len(d.passes) == 2:
            for pair in d.passes[0].pairs:
                for op in pair:
                    if op is not None and any(a.kind in ("color0", "color1") for a in op.args):
                        raise GLError(gl.INVALID_OPERATION, "EndFragmentShaderATI: "
                                      "PRIMARY_COLOR_ARB or SECONDARY_INTERPOLATOR_ATI in the "
                                      "first pass of a two-pass shader")
        prog = d.program()
        try:
            from ..afs import AtiFragmentShader
            AtiFragmentShader(prog)
        except (ValueError, KeyError) as exc:      # pragma: no cover - calls check everything
            raise GLError(gl.INVALID_OPERATION, f"EndFragmentShaderATI: the shader cannot be "
                          f"compiled: {exc}") from None
        return prog


def _constant_index(dst, what: str) -> int:
    k = int(dst) - gl.CON_0_ATI
    if not 0 <= k < NUM_CONSTANTS:
        raise GLError(gl.INVALID_ENUM, f"{what}: dst {enum_name(dst)} is not CON_0_ATI.."
                      f"CON_{NUM_CONSTANTS - 1}_ATI")
    return k


def _constant_value(value) -> tuple:
    vals = values_of(value, "SetFragmentShaderConstantATI", 4)
    return tuple(min(max(float(v), 0.0), 1.0) for v in vals[:4])


# ------------------------------------------------------------------ IR -> calls
def _arg_call(a) -> tuple:
    if a.kind == "r":
        src = enum(f"REG_{a.index}_ATI")
    elif a.kind == "c":
        src = enum(f"CON_{a.index}_ATI")
    else:
        src = enum({"zero": "ZERO", "one": "ONE", "color0": "PRIMARY_COLOR_ARB",
                    "color1": "SECONDARY_INTERPOLATOR_ATI"}[a.kind])
    mod = ((gl.X2_BIT_ATI if a.x2 else 0) | (gl.COMP_BIT_ATI if a.comp else 0)
           | (gl.NEGATE_BIT_ATI if a.neg else 0) | (gl.BIAS_BIT_ATI if a.bias else 0))
    return src, enum(_REP_NAME[a.rep]), bits(mod, ("X2_BIT_ATI", "COMP_BIT_ATI",
                                                   "NEGATE_BIT_ATI", "BIAS_BIT_ATI"))


_DST_MOD_NAMES = ("X2_BIT_ATI", "X4_BIT_ATI", "X8_BIT_ATI", "HALF_BIT_ATI", "QUARTER_BIT_ATI",
                  "EIGHTH_BIT_ATI", "SATURATE_BIT_ATI")


def _dst_mod_call(mod: str, sat: bool):
    v = (_DST_SCALE_BIT[mod] if mod != "none" else 0) | (gl.SATURATE_BIT_ATI if sat else 0)
    return bits(v, _DST_MOD_NAMES)


def _unobserved_register(p) -> int | None:
    """A register other than r0 that pass ``p`` neither routes nor reads (carrying it into
    the pass changes nothing), or None."""
    used = {r.dst for r in p.routes} | {r.src for r in p.routes if r.src_kind == "r"}
    for pair in p.pairs:
        for op in pair.color, pair.alpha:
            if op is not None:
                used |= {a.index for a in op.args if a.kind == "r"}
    for k in range(NUM_REGISTERS - 1, 0, -1):
        if k not in used:
            return k
    return None


def program_calls(program) -> list:
    """The ATI_fragment_shader calls that define ``program`` (a :class:`gpuemu.afs.ir.Program`)
    between BeginFragmentShaderATI and EndFragmentShaderATI (not included): the literal
    constants (SetFragmentShaderConstantATI inside the definition), then per pass its routing
    and its instruction pairs (ColorFragmentOp, then AlphaFragmentOp).

    Two cases of the text form need care, as the calls cannot say them directly:

    * a second pass without routing (the calls start a pass with its first routing
      instruction): a ``PassTexCoordATI(REG_k, REG_k, SWIZZLE_STR_ATI)`` of a register the
      pass never reads starts it;
    * the alpha half of an implicit DOT2ADD/DOT3/DOT4 pair ignores its arguments; where they
      read SECONDARY_INTERPOLATOR_ATI's alpha (an error for an alpha instruction) ZERO is
      passed instead.

    Raises
    ------
    ValueError
        If a routeless second pass reads every register r1..r5.
    """
    from ..afs import ir
    calls = []
    literal = [b for b in program.constants if b.kind == "literal"]
    for b in literal:
        vals = tuple(float(v) for v in b.values) + (0.0,) * (4 - len(b.values))
        calls.append(Call("SetFragmentShaderConstantATI", (enum(f"CON_{b.index}_ATI"), vals)))
    for n, p in enumerate(program.passes):
        routes = list(p.routes)
        if n == 1 and not routes:
            k = _unobserved_register(p)
            if k is None:
                raise ValueError("the output pass has no routing instruction and reads every "
                                 "register r1..r5: ATI_fragment_shader's calls cannot start it")
            routes = [ir.Route("PassTexCoord", k, "r", k, "str")]
        for r in routes:
            src = enum(f"TEXTURE{r.src}_ARB") if r.src_kind == "t" else enum(f"REG_{r.src}_ATI")
            calls.append(Call(f"{r.op}ATI", (enum(f"REG_{r.dst}_ATI"), src,
                                             enum(f"SWIZZLE_{r.swizzle.upper()}_ATI"))))
        for pair in p.pairs:
            c, a = pair.color, pair.alpha
            if c is not None:
                n_args = len(c.args)
                mask = 0 if c.mask == "rgb" else sum(_MASK_BITS[x] for x in c.mask)
                args = [x for arg in c.args for x in _arg_call(arg)]
                calls.append(Call(f"ColorFragmentOp{n_args}ATI", (
                    enum(_OP_ENUM_NAME[c.op]), enum(f"REG_{c.dst}_ATI"),
                    bits(mask, ("RED_BIT_ATI", "GREEN_BIT_ATI", "BLUE_BIT_ATI")),
                    _dst_mod_call(c.mod, c.sat), *args)))
            if a is not None:
                a_args = a.args
                if a.op in ir.DOT_OPCODES:
                    a_args = tuple(ir.Arg("zero") if (x.kind == "color1" and x.rep in (None, "a"))
                                   else x for x in a_args)
                args = [x for arg in a_args for x in _arg_call(arg)]
                calls.append(Call(f"AlphaFragmentOp{len(a_args)}ATI", (
                    enum(_OP_ENUM_NAME[a.op]), enum(f"REG_{a.dst}_ATI"),
                    _dst_mod_call(a.mod, a.sat), *args)))
    return calls


def define(program) -> ShaderDefinition:
    """A :class:`ShaderDefinition` built by issuing :func:`program_calls` of ``program``
    (raises GLError where the calls refuse it), with the program's ``program.env`` /
    ``program.local`` bindings (ATI_text_fragment_shader; no call sets them)."""
    d = ShaderDefinition()
    calls = DefinitionCalls(d)
    for c in program_calls(program):
        c.issue(calls)
    calls.finish()
    for b in program.constants:
        if b.kind in ("env", "local"):
            d.bindings[b.index] = (b.kind, b.param)
    return d


# ------------------------------------------------------------------ the context's commands
@dataclass
class FragmentShaderObject:
    """A fragment shader object: its last complete definition (None: never defined, or the
    last definition failed), and whether it is being defined now."""

    definition: ShaderDefinition | None = None
    defining: bool = False
    version: int = 0


@dataclass
class TextProgramObject:
    """An ATI_text_fragment_shader program object (ARB program object API)."""

    definition: ShaderDefinition | None = None
    text: str = ""
    local: np.ndarray = field(default_factory=lambda: np.zeros((NUM_ENV_PARAMETERS, 4),
                                                               np.float32))
    version: int = 0


class AtiFragmentShaderCommands:
    """GL entry points of ATI_fragment_shader and the TEXT_FRAGMENT_SHADER_ATI target of the
    ARB program API (ATI_text_fragment_shader); mixed into :class:`gpuemu.Context`, which
    calls :meth:`_init_ati_fragment_shader`."""

    def _init_ati_fragment_shader(self) -> None:
        self.fragment_shaders_ati = {0: FragmentShaderObject()}
        self.fragment_shader_binding_ati = 0
        self._afs_defining: ShaderDefinition | None = None
        self.fragment_shader_constants_ati = np.zeros((NUM_CONSTANTS, 4), np.float32)
        self._afs_constants_version = 0
        self.text_fragment_programs = {0: TextProgramObject()}
        self.text_fragment_program_binding = 0
        self.text_fragment_env = np.zeros((NUM_ENV_PARAMETERS, 4), np.float32)

    # -- object management ------------------------------------------------------------------
    def _outside_definition(self, what: str) -> None:
        if self._afs_defining is not None:
            raise GLError(gl.INVALID_OPERATION, f"{what} inside a BeginFragmentShaderATI / "
                          "EndFragmentShaderATI pair")

    def _inside_definition(self, what: str) -> DefinitionCalls:
        if self._afs_defining is None:
            raise GLError(gl.INVALID_OPERATION, f"{what} outside a BeginFragmentShaderATI / "
                          "EndFragmentShaderATI pair")
        return DefinitionCalls(self._afs_defining)

    def GenFragmentShadersATI(self, range: int) -> int:
        """GenFragmentShadersATI(range): the first of ``range`` contiguous unused names
        (0 when range is 0 or on any error)."""
        try:
            if self._in_begin:
                raise GLError(gl.INVALID_OPERATION, "GenFragmentShadersATI is not allowed "
                              "between Begin and End")
            self._outside_definition("GenFragmentShadersATI")
            n = int(range)
            if n == 0:
                raise GLError(gl.INVALID_VALUE, "GenFragmentShadersATI: range is 0")
            if n < 0:
                raise GLError(gl.INVALID_VALUE, f"GenFragmentShadersATI: range {n}")
        except GLError as e:
            self._record(e)
            return 0
        first = 1
        objs = self.fragment_shaders_ati
        while any(first + i in objs for i in builtins_range(n)):
            first += 1
        for i in builtins_range(n):
            objs[first + i] = FragmentShaderObject()
        return first

    @gl_command
    def BindFragmentShaderATI(self, id: int) -> None:
        self._outside_definition("BindFragmentShaderATI")
        self.fragment_shaders_ati.setdefault(int(id), FragmentShaderObject())
        self.fragment_shader_binding_ati = int(id)

    @gl_command
    def DeleteFragmentShaderATI(self, id: int) -> None:
        """Deleting the default shader or an unused name is silently ignored (rev 1.6); a
        deleted bound shader leaves the default one bound."""
        self._outside_definition("DeleteFragmentShaderATI")
        i = int(id)
        if i == 0 or i not in self.fragment_shaders_ati:
            return
        del self.fragment_shaders_ati[i]
        if self.fragment_shader_binding_ati == i:
            self.fragment_shader_binding_ati = 0

    def IsFragmentShaderATI(self, id: int) -> bool:
        """Not an ATI_fragment_shader command: whether ``id`` names a shader object."""
        return int(id) != 0 and int(id) in self.fragment_shaders_ati

    @gl_command
    def BeginFragmentShaderATI(self) -> None:
        self._outside_definition("BeginFragmentShaderATI")
        obj = self.fragment_shaders_ati[self.fragment_shader_binding_ati]
        self._afs_defining = ShaderDefinition()
        obj.defining = True
        obj.version += 1

    @gl_command
    def EndFragmentShaderATI(self) -> None:
        """Closes the definition even when it fails (the shader is then undefined)."""
        calls = self._inside_definition("EndFragmentShaderATI")
        obj = self.fragment_shaders_ati.get(self.fragment_shader_binding_ati)
        self._afs_defining = None
        try:
            calls.finish()
        except GLError:
            if obj is not None:
                obj.definition, obj.defining = None, False
                obj.version += 1
            raise
        if obj is not None:
            obj.definition, obj.defining = calls.d, False
            obj.version += 1

    @gl_command
    def PassTexCoordATI(self, dst, coord, swizzle) -> None:
        self._inside_definition("PassTexCoordATI").PassTexCoordATI(dst, coord, swizzle)

    @gl_command
    def SampleMapATI(self, dst, interp, swizzle) -> None:
        self._inside_definition("SampleMapATI").SampleMapATI(dst, interp, swizzle)

    @gl_command
    def ColorFragmentOp1ATI(self, *args) -> None:
        self._inside_definition("ColorFragmentOp1ATI").ColorFragmentOp1ATI(*args)

    @gl_command
    def ColorFragmentOp2ATI(self, *args) -> None:
        self._inside_definition("ColorFragmentOp2ATI").ColorFragmentOp2ATI(*args)

    @gl_command
    def ColorFragmentOp3ATI(self, *args) -> None:
        self._inside_definition("ColorFragmentOp3ATI").ColorFragmentOp3ATI(*args)

    @gl_command
    def AlphaFragmentOp1ATI(self, *args) -> None:
        self._inside_definition("AlphaFragmentOp1ATI").AlphaFragmentOp1ATI(*args)

    @gl_command
    def AlphaFragmentOp2ATI(self, *args) -> None:
        self._inside_definition("AlphaFragmentOp2ATI").AlphaFragmentOp2ATI(*args)

    @gl_command
    def AlphaFragmentOp3ATI(self, *args) -> None:
        self._inside_definition("AlphaFragmentOp3ATI").AlphaFragmentOp3ATI(*args)

    @gl_command
    def SetFragmentShaderConstantATI(self, dst, value) -> None:
        """Inside a definition the constant belongs to the shader; outside it is the global
        value that shaders which do not set it read."""
        if self._afs_defining is not None:
            DefinitionCalls(self._afs_defining).SetFragmentShaderConstantATI(dst, value)
            return
        k = _constant_index(dst, "SetFragmentShaderConstantATI")
        self.fragment_shader_constants_ati[k] = _constant_value(value)
        self._afs_constants_version += 1

    def _ati_state_value(self, pname):
        """The deprecated ATI_fragment_shader queries (fixed values), or None."""
        fixed = {gl.NUM_FRAGMENT_REGISTERS_ATI: NUM_REGISTERS,
                 gl.NUM_FRAGMENT_CONSTANTS_ATI: NUM_CONSTANTS, gl.NUM_PASSES_ATI: 2,
                 gl.NUM_INSTRUCTIONS_PER_PASS_ATI: MAX_PAIRS,
                 gl.NUM_INSTRUCTIONS_TOTAL_ATI: 2 * MAX_PAIRS,
                 gl.COLOR_ALPHA_PAIRING_ATI: 1, gl.NUM_INPUT_INTERPOLATOR_COMPONENTS_ATI: 3,
                 gl.NUM_LOOPBACK_COMPONENTS_ATI: 3}
        return [fixed[pname]] if pname in fixed else None

    # -- ATI_text_fragment_shader: the ARB program API with TEXT_FRAGMENT_SHADER_ATI ----------
    def _text_object(self) -> TextProgramObject:
        return self.text_fragment_programs[self.text_fragment_program_binding]

    def _arb_fragment_object(self, pid: int) -> bool:
        """Whether ``pid`` names a program object bound to FRAGMENT_PROGRAM_ARB."""
        return pid != 0 and pid in self._arb()["local"]

    def BindProgramARB(self, target: int, program: int) -> None:
        if target != gl.TEXT_FRAGMENT_SHADER_ATI:
            if int(program) != 0 and int(program) in self.text_fragment_programs:
                self._record(GLError(gl.INVALID_OPERATION, f"BindProgramARB: program {program} "
                                     "is a TEXT_FRAGMENT_SHADER_ATI program"))
                return
            super().BindProgramARB(target, program)
            return
        pid = int(program)
        if self._arb_fragment_object(pid):
            self._record(GLError(gl.INVALID_OPERATION, f"BindProgramARB: program {pid} is a "
                                 "FRAGMENT_PROGRAM_ARB program"))
            return
        if pid not in self.text_fragment_programs:
            self.text_fragment_programs[pid] = TextProgramObject()
            # program names are shared between targets: GenProgramsARB must not hand it out
            self._arb()["objects"].setdefault(pid, None)
        self.text_fragment_program_binding = pid

    def DeleteProgramsARB(self, n: int, programs) -> None:
        for pid in np.ravel(np.asarray(programs))[: int(n)]:
            pid = int(pid)
            if pid != 0 and pid in self.text_fragment_programs:
                del self.text_fragment_programs[pid]
                if self.text_fragment_program_binding == pid:
                    self.text_fragment_program_binding = 0
        super().DeleteProgramsARB(n, programs)

    def IsProgramARB(self, program: int) -> bool:
        obj = self.text_fragment_programs.get(int(program))
        if int(program) != 0 and obj is not None and obj.definition is not None:
            return True
        return super().IsProgramARB(program)

    def ProgramStringARB(self, target: int, format: int, len: int, string) -> None:
        """With TEXT_FRAGMENT_SHADER_ATI: parse the ``!!ATIfs1.0`` text and define the bound
        program object by issuing the ATI_fragment_shader calls of the text
        (:func:`program_calls`). A text that fails leaves the object as it was, records
        INVALID_OPERATION and sets PROGRAM_ERROR_POSITION_ARB / PROGRAM_ERROR_STRING_ARB."""
        if target != gl.TEXT_FRAGMENT_SHADER_ATI:
            super().ProgramStringARB(target, format, len, string)
            return
        from .. import afs
        from ..diagnostics import ProgramError
        from ..arb_program_state import _offset
        st = self._arb()
        if format != gl.PROGRAM_FORMAT_ASCII_ARB:
            self._record(GLError(gl.INVALID_ENUM, f"ProgramStringARB: format {enum_name(format)}"))
            return
        text = string.decode("ascii") if isinstance(string, (bytes, bytearray)) else str(string)
        text = text[: int(len)]
        pid = self.text_fragment_program_binding
        try:
            prog = afs.parse(text, source=f"<program {pid}>", texture_units=NUM_TEXTURE_UNITS)
            d = define(prog)
        except ProgramError as exc:
            dg = exc.diagnostics[0]
            st["error_position"] = _offset(text, dg.line, dg.column)
            st["error_string"] = str(exc)
            self._record(GLError(gl.INVALID_OPERATION, f"ProgramStringARB: {exc}"))
            return
        except (GLError, ValueError) as exc:
            st["error_position"] = 0
            st["error_string"] = (f"<program {pid}>: the text cannot be expressed as "
                                  f"ATI_fragment_shader calls: {exc}")
            self._record(GLError(gl.INVALID_OPERATION, f"ProgramStringARB: {st['error_string']}"))
            return
        st["error_position"] = -1
        st["error_string"] = ""
        obj = self._text_object()
        obj.definition, obj.text = d, text
        obj.version += 1

    def _text_param(self, table, index, values, what: str) -> None:
        if not 0 <= int(index) < NUM_ENV_PARAMETERS:
            self._record(GLError(gl.INVALID_VALUE, f"{what}: index {index} outside 0.."
                                 f"{NUM_ENV_PARAMETERS - 1}"))
            return
        table[int(index)] = np.asarray(values_of(values, what, 4)[:4], np.float64)

    def ProgramEnvParameter4fvARB(self, target, index, params) -> None:
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            self._text_param(self.text_fragment_env, index, params, "ProgramEnvParameter4fvARB")
        else:
            super().ProgramEnvParameter4fvARB(target, index, params)

    def ProgramEnvParameter4fARB(self, target, index, x, y, z, w) -> None:
        self.ProgramEnvParameter4fvARB(target, index, (x, y, z, w))

    def ProgramEnvParameter4dvARB(self, target, index, params) -> None:
        self.ProgramEnvParameter4fvARB(target, index, params)

    def ProgramEnvParameter4dARB(self, target, index, x, y, z, w) -> None:
        self.ProgramEnvParameter4fvARB(target, index, (x, y, z, w))

    def ProgramLocalParameter4fvARB(self, target, index, params) -> None:
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            obj = self._text_object()
            self._text_param(obj.local, index, params, "ProgramLocalParameter4fvARB")
        else:
            super().ProgramLocalParameter4fvARB(target, index, params)

    def ProgramLocalParameter4fARB(self, target, index, x, y, z, w) -> None:
        self.ProgramLocalParameter4fvARB(target, index, (x, y, z, w))

    def ProgramLocalParameter4dvARB(self, target, index, params) -> None:
        self.ProgramLocalParameter4fvARB(target, index, params)

    def ProgramLocalParameter4dARB(self, target, index, x, y, z, w) -> None:
        self.ProgramLocalParameter4fvARB(target, index, (x, y, z, w))

    def _text_get(self, table, index, what):
        if not 0 <= int(index) < NUM_ENV_PARAMETERS:
            self._record(GLError(gl.INVALID_VALUE, f"{what}: index {index}"))
            return None
        return table[int(index)].copy()

    def GetProgramEnvParameterfvARB(self, target, index):
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            return self._text_get(self.text_fragment_env, index, "GetProgramEnvParameterfvARB")
        return super().GetProgramEnvParameterfvARB(target, index)

    def GetProgramEnvParameterdvARB(self, target, index):
        v = self.GetProgramEnvParameterfvARB(target, index)
        return None if v is None else np.asarray(v, np.float64)

    def GetProgramLocalParameterfvARB(self, target, index):
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            return self._text_get(self._text_object().local, index,
                                  "GetProgramLocalParameterfvARB")
        return super().GetProgramLocalParameterfvARB(target, index)

    def GetProgramLocalParameterdvARB(self, target, index):
        v = self.GetProgramLocalParameterfvARB(target, index)
        return None if v is None else np.asarray(v, np.float64)

    def GetProgramivARB(self, target, pname):
        """PROGRAM_LENGTH_ARB, PROGRAM_FORMAT_ARB and PROGRAM_BINDING_ARB of the bound program
        of TEXT_FRAGMENT_SHADER_ATI or FRAGMENT_PROGRAM_ARB."""
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            text, binding = self._text_object().text, self.text_fragment_program_binding
        elif target == gl.FRAGMENT_PROGRAM_ARB:
            st = self._arb()
            prog = st["objects"].get(st["bound"])
            text = getattr(getattr(prog, "program", None), "text", "") or ""
            binding = st["bound"]
        else:
            self._record(GLError(gl.INVALID_ENUM, f"GetProgramivARB: target {enum_name(target)}"))
            return None
        table = {gl.PROGRAM_LENGTH_ARB: len(text), gl.PROGRAM_FORMAT_ARB:
                 gl.PROGRAM_FORMAT_ASCII_ARB, gl.PROGRAM_BINDING_ARB: binding}
        if pname not in table:
            self._record(GLError(gl.INVALID_ENUM, f"GetProgramivARB: pname {enum_name(pname)}"))
            return None
        return np.asarray([table[pname]], np.int64)

    def GetProgramStringARB(self, target, pname):
        """The bound program's text (PROGRAM_STRING_ARB)."""
        if pname != gl.PROGRAM_STRING_ARB:
            self._record(GLError(gl.INVALID_ENUM, f"GetProgramStringARB: pname "
                                 f"{enum_name(pname)}"))
            return None
        if target == gl.TEXT_FRAGMENT_SHADER_ATI:
            return self._text_object().text
        if target == gl.FRAGMENT_PROGRAM_ARB:
            st = self._arb()
            prog = st["objects"].get(st["bound"])
            return getattr(getattr(prog, "program", None), "text", "") or ""
        self._record(GLError(gl.INVALID_ENUM, f"GetProgramStringARB: target {enum_name(target)}"))
        return None

    def GetString(self, name: int):
        s = super().GetString(name)
        if name == gl.EXTENSIONS and s is not None:
            s += " GL_ATI_text_fragment_shader"
        return s


builtins_range = range
