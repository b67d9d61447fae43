"""The entry points of NV_register_combiners and NV_register_combiners2 on the context.

A 2002 setup ports call for call::

    ctx.CombinerParameteriNV(gl.NUM_GENERAL_COMBINERS_NV, 1)
    ctx.CombinerInputNV(gl.COMBINER0_NV, gl.RGB, gl.VARIABLE_A_NV, gl.TEXTURE0_ARB,
                        gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.CombinerOutputNV(gl.COMBINER0_NV, gl.RGB, gl.SPARE0_NV, gl.DISCARD_NV, gl.DISCARD_NV,
                         gl.NONE, gl.NONE, False, False, False)
    ctx.FinalCombinerInputNV(gl.VARIABLE_D_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)

The state is kept as the specification's tables hold it (GL enumerants, the initial values of
Tables NV_register_combiners.5 and .6 and of the New State table); :func:`combiners_program`
turns it into the :class:`gpuemu.rc.ir.Program` the executors run, :func:`program_calls`
turns a parsed ``!!RC1.0`` program into the calls nvparse would have issued.

Choices where the specification leaves room (docs/gl_entry_points.md):

* MAX_GENERAL_COMBINERS_NV is 8 (GeForce3/4) and NUM_GENERAL_COMBINERS_NV may be 1..8:
  section 3.8.12.1 says a value "greater than" the maximum is INVALID_VALUE, the Errors
  section says "greater or equal"; the section's wording is followed.
* The texture registers are TEXTURE0_ARB..TEXTURE3_ARB: the emulated combiners have the four
  texture units of the GeForce3/4 (TEXTURE4..7 are INVALID_ENUM).
* Per-stage constants are clamped to [0, 1] when specified (RC2 rev 1.1).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import Call, bool_value, enum, enum_name, gl_command, signed_int_to_float, \
    values_of

__all__ = ["RegisterCombinersCommands", "CombinersState", "combiners_program", "program_calls",
           "MAX_GENERAL_COMBINERS", "NUM_TEXTURE_REGISTERS"]

#: MAX_GENERAL_COMBINERS_NV (GeForce3/4; gpuemu.rc.ir.MAX_GENERAL_COMBINERS).
MAX_GENERAL_COMBINERS = 8
#: TEXTURE0_ARB.. TEXTURE<n-1>_ARB are combiner registers (the GeForce3/4's four units).
NUM_TEXTURE_REGISTERS = 4

_VARIABLES = (gl.VARIABLE_A_NV, gl.VARIABLE_B_NV, gl.VARIABLE_C_NV, gl.VARIABLE_D_NV)
_FINAL_VARIABLES = _VARIABLES + (gl.VARIABLE_E_NV, gl.VARIABLE_F_NV, gl.VARIABLE_G_NV)
_VAR_LETTER = {v: "abcdefg"[i] for i, v in enumerate(_FINAL_VARIABLES)}

# Table NV_register_combiners.1 and the words of gpuemu.rc.ir.
_REGISTER = {gl.ZERO: "zero", gl.CONSTANT_COLOR0_NV: "const0", gl.CONSTANT_COLOR1_NV: "const1",
             gl.FOG: "fog", gl.PRIMARY_COLOR_NV: "col0", gl.SECONDARY_COLOR_NV: "col1",
             gl.SPARE0_NV: "spare0", gl.SPARE1_NV: "spare1",
             **{gl.TEXTURE0 + i: f"tex{i}" for i in range(NUM_TEXTURE_REGISTERS)}}
_PSEUDO = {gl.E_TIMES_F_NV: "final_product", gl.SPARE0_PLUS_SECONDARY_COLOR_NV: "color_sum"}
_OUTPUT = {gl.DISCARD_NV: "discard", gl.PRIMARY_COLOR_NV: "col0", gl.SECONDARY_COLOR_NV: "col1",
           gl.SPARE0_NV: "spare0", gl.SPARE1_NV: "spare1",
           **{gl.TEXTURE0 + i: f"tex{i}" for i in range(NUM_TEXTURE_REGISTERS)}}
_MAPPING = {gl.UNSIGNED_IDENTITY_NV: "unsigned_identity", gl.UNSIGNED_INVERT_NV: "unsigned_invert",
            gl.EXPAND_NORMAL_NV: "expand_normal", gl.EXPAND_NEGATE_NV: "expand_negate",
            gl.HALF_BIAS_NORMAL_NV: "half_bias_normal", gl.HALF_BIAS_NEGATE_NV: "half_bias_negate",
            gl.SIGNED_IDENTITY_NV: "signed_identity", gl.SIGNED_NEGATE_NV: "signed_negate"}
_USAGE = {gl.RGB: "rgb", gl.ALPHA: "alpha", gl.BLUE: "blue"}
_SCALE = {gl.NONE: 1.0, gl.SCALE_BY_TWO_NV: 2.0, gl.SCALE_BY_FOUR_NV: 4.0,
          gl.SCALE_BY_ONE_HALF_NV: 0.5}
_BIAS = {gl.NONE: 0.0, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV: -0.5}

_ENUM_OF = {
    "register": {**{v: k for k, v in _REGISTER.items()}, **{v: k for k, v in _PSEUDO.items()}},
    "output": {v: k for k, v in _OUTPUT.items()},
    "mapping": {v: k for k, v in _MAPPING.items()},
    "usage": {v: k for k, v in _USAGE.items()},
    "scale": {v: k for k, v in _SCALE.items()},
    "bias": {v: k for k, v in _BIAS.items()},
}


@dataclass
class Variable:
    """One combiner variable: COMBINER_INPUT_NV, COMBINER_MAPPING_NV,
    COMBINER_COMPONENT_USAGE_NV (GL enumerants)."""

    input: int
    mapping: int
    usage: int


def _initial_portion(usage: int) -> "Portion":
    # Table NV_register_combiners.5 (B is ZERO inverted since the October 2000 revision)
    return Portion({gl.VARIABLE_A_NV: Variable(gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, usage),
                    gl.VARIABLE_B_NV: Variable(gl.ZERO, gl.UNSIGNED_INVERT_NV, usage),
                    gl.VARIABLE_C_NV: Variable(gl.ZERO, gl.UNSIGNED_IDENTITY_NV, usage),
                    gl.VARIABLE_D_NV: Variable(gl.ZERO, gl.UNSIGNED_IDENTITY_NV, usage)})


@dataclass
class Portion:
    """The RGB or alpha portion of a general combiner (initial values of the New State table:
    outputs DISCARD, DISCARD, SPARE0; scale and bias NONE; no dot products, no mux)."""

    variables: dict
    ab_output: int = gl.DISCARD_NV
    cd_output: int = gl.DISCARD_NV
    sum_output: int = gl.SPARE0_NV
    scale: int = gl.NONE
    bias: int = gl.NONE
    ab_dot: bool = False
    cd_dot: bool = False
    mux: bool = False


@dataclass
class GeneralStage:
    rgb: Portion = field(default_factory=lambda: _initial_portion(gl.RGB))
    alpha: Portion = field(default_factory=lambda: _initial_portion(gl.ALPHA))
    #: RC2 per-stage constants s#ccc0, s#ccc1 (initially (0, 0, 0, 0)).
    constants: list = field(default_factory=lambda: [(0.0,) * 4, (0.0,) * 4])


def _initial_final() -> dict:
    # Table NV_register_combiners.6: the final combiner applies GL's color sum and fog
    u = gl.UNSIGNED_IDENTITY_NV
    return {gl.VARIABLE_A_NV: Variable(gl.FOG, u, gl.ALPHA),
            gl.VARIABLE_B_NV: Variable(gl.SPARE0_PLUS_SECONDARY_COLOR_NV, u, gl.RGB),
            gl.VARIABLE_C_NV: Variable(gl.FOG, u, gl.RGB),
            gl.VARIABLE_D_NV: Variable(gl.ZERO, u, gl.RGB),
            gl.VARIABLE_E_NV: Variable(gl.ZERO, u, gl.RGB),
            gl.VARIABLE_F_NV: Variable(gl.ZERO, u, gl.RGB),
            gl.VARIABLE_G_NV: Variable(gl.SPARE0_NV, u, gl.ALPHA)}


@dataclass
class CombinersState:
    """The register combiners' GL state (RC 3.8.12.4, RC2 New State), enables apart.

    ``version`` counts the changes, so a configuration built from the state is rebuilt only
    after a command changed it.
    """

    num_general: int = 1
    color_sum_clamp: bool = True
    constants: list = field(default_factory=lambda: [(0.0,) * 4, (0.0,) * 4])
    stages: list = field(default_factory=lambda: [GeneralStage()
                                                  for _ in range(MAX_GENERAL_COMBINERS)])
    final: dict = field(default_factory=_initial_final)
    version: int = 0


# ------------------------------------------------------------------ state -> IR
def _input(v: Variable):
    from ..rc import ir
    reg = _REGISTER.get(v.input) or _PSEUDO[v.input]
    return ir.Input(reg, _USAGE[v.usage], _MAPPING[v.mapping])


def _portion(p: Portion):
    from ..rc import ir
    a, b, c, d = (_input(p.variables[k]) for k in _VARIABLES)
    return ir.Portion(a, b, c, d, _OUTPUT[p.ab_output], _OUTPUT[p.cd_output],
                      _OUTPUT[p.sum_output], bool(p.ab_dot), bool(p.cd_dot), bool(p.mux),
                      _BIAS[p.bias], _SCALE[p.scale])


def combiners_program(state: CombinersState, per_stage_constants: bool):
    """The :class:`gpuemu.rc.ir.Program` of the GL state: the NUM_GENERAL_COMBINERS_NV
    active stages, the final combiner, the constants as the stages read them.

    A global constant that is (0, 0, 0, 0) and a per-stage constant equal to the global one
    are left out of the IR (None), which reads the same values and keeps the text form short.
    """
    from ..rc import ir
    glob = [tuple(float(x) for x in c) for c in state.constants]
    stages = []
    for st in state.stages[:state.num_general]:
        consts = [None, None]
        if per_stage_constants:
            for k in range(2):
                v = tuple(float(x) for x in st.constants[k])
                if v != glob[k]:
                    consts[k] = v
        stages.append(ir.Stage(_portion(st.rgb), _portion(st.alpha), consts[0], consts[1]))
    f = {_VAR_LETTER[k]: _input(v) for k, v in state.final.items()}
    final = ir.FinalCombiner(**f, color_sum_clamp=bool(state.color_sum_clamp))
    g0, g1 = (None if g == (0.0,) * 4 else g for g in glob)
    return ir.Program(tuple(stages), final, g0, g1, source="<GL state: register combiners>")


# ------------------------------------------------------------------ IR -> calls
def _e(table: str, word) -> int:
    value = _ENUM_OF[table][word]
    if gl.TEXTURE0 <= value < gl.TEXTURE0 + NUM_TEXTURE_REGISTERS:
        return enum(f"TEXTURE{value - gl.TEXTURE0}_ARB")
    if value == 0:          # gl.name(0) is FALSE
        return enum("ZERO" if table == "register" else "NONE")
    return enum(gl.name(value))


def program_calls(program) -> list:
    """The GL commands that load ``program`` (a :class:`gpuemu.rc.ir.Program`), as nvparse
    issued them for an ``!!RC1.0`` text: NUM_GENERAL_COMBINERS_NV, every input and output of
    the active stages, the global constants the text sets, the per-stage constants (each stage
    that sets none gets the global value, nvparse's ``SetUnusedLocalConsts``; the global
    value is (0, 0, 0, 0) where the text sets none) with PER_STAGE_CONSTANTS_NV enabled, or
    PER_STAGE_CONSTANTS_NV disabled, the final combiner's seven inputs and
    COLOR_SUM_CLAMP_NV.

    Returns
    -------
    list of :class:`gpuemu.api.Call`
    """
    calls = [Call("CombinerParameteriNV", (enum("NUM_GENERAL_COMBINERS_NV"),
                                           len(program.stages)))]
    var_names = ("VARIABLE_A_NV", "VARIABLE_B_NV", "VARIABLE_C_NV", "VARIABLE_D_NV",
                 "VARIABLE_E_NV", "VARIABLE_F_NV", "VARIABLE_G_NV")
    for s, st in enumerate(program.stages):
        stage = enum(f"COMBINER{s}_NV")
        for portion, p in ((enum("RGB"), st.rgb), (enum("ALPHA"), st.alpha)):
            for name, inp in zip(var_names, (p.a, p.b, p.c, p.d)):
                calls.append(Call("CombinerInputNV", (
                    stage, portion, enum(name), _e("register", inp.register),
                    _e("mapping", inp.mapping), _e("usage", inp.usage))))
            calls.append(Call("CombinerOutputNV", (
                stage, portion, _e("output", p.ab_output), _e("output", p.cd_output),
                _e("output", p.sum_output), _e("scale", p.scale), _e("bias", p.bias),
                bool(p.ab_dot), bool(p.cd_dot), bool(p.mux))))
    glob = [program.const0, program.const1]
    for k, v in enumerate(glob):
        if v is not None:
            calls.append(Call("CombinerParameterfvNV", (enum(f"CONSTANT_COLOR{k}_NV"),
                                                        tuple(float(x) for x in v))))
    if program.per_stage_constants:
        calls.append(Call("Enable", (enum("PER_STAGE_CONSTANTS_NV"),)))
        for s, st in enumerate(program.stages):
            for k, v in enumerate((st.const0, st.const1)):
                if v is None:
                    v = glob[k] if glob[k] is not None else (0.0,) * 4
                calls.append(Call("CombinerStageParameterfvNV", (
                    enum(f"COMBINER{s}_NV"), enum(f"CONSTANT_COLOR{k}_NV"),
                    tuple(float(x) for x in v))))
    else:
        calls.append(Call("Disable", (enum("PER_STAGE_CONSTANTS_NV"),)))
    f = program.final
    for name, inp in zip(var_names, (f.a, f.b, f.c, f.d, f.e, f.f, f.g)):
        calls.append(Call("FinalCombinerInputNV", (
            enum(name), _e("register", inp.register), _e("mapping", inp.mapping),
            _e("usage", inp.usage))))
    calls.append(Call("CombinerParameteriNV", (enum("COLOR_SUM_CLAMP_NV"),
                                               int(bool(f.color_sum_clamp)))))
    return calls


# ------------------------------------------------------------------ the entry points
def _stage_index(stage, what: str) -> int:
    s = int(stage) - gl.COMBINER0_NV
    if not 0 <= s < MAX_GENERAL_COMBINERS:
        raise GLError(gl.INVALID_ENUM, f"{what}: stage {enum_name(stage)} is not COMBINER0_NV.."
                      f"COMBINER{MAX_GENERAL_COMBINERS - 1}_NV")
    return s


def _check(value, table, what: str, name: str) -> int:
    if value not in table:
        raise GLError(gl.INVALID_ENUM, f"{what}: {name} {enum_name(value)} is not accepted")
    return int(value)


def _color(vals, integer: bool) -> tuple:
    # RC 3.8.12.1: integers convert as Table 2.6's signed integers; colours clamp to [0, 1]
    out = []
    for v in vals[:4]:
        f = signed_int_to_float(int(v)) if integer else float(v)
        out.append(min(max(f, 0.0), 1.0))
    return tuple(out)


class RegisterCombinersCommands:
    """GL entry points of NV_register_combiners / NV_register_combiners2; mixed into
    :class:`gpuemu.Context`, which calls :meth:`_init_register_combiners`."""

    def _init_register_combiners(self) -> None:
        self.combiners = CombinersState()

    def _rc_changed(self) -> None:
        self.combiners.version += 1

    # -- CombinerParameter*NV -------------------------------------------------------------
    def _combiner_parameter(self, pname, vals, integer: bool, vector: bool, what: str) -> None:
        st = self.combiners
        if pname in (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV):
            if not vector:
                # only the v forms take a colour (RC New Tokens)
                raise GLError(gl.INVALID_ENUM, f"{what}: {enum_name(pname)} needs "
                              "CombinerParameterfvNV or CombinerParameterivNV")
            if len(vals) < 4:
                raise GLError(gl.INVALID_VALUE, f"{what}: {enum_name(pname)} needs 4 values")
            st.constants[pname - gl.CONSTANT_COLOR0_NV] = _color(vals, integer)
        elif pname == gl.NUM_GENERAL_COMBINERS_NV:
            n = float(vals[0])
            if n != int(n) or not 1 <= int(n) <= MAX_GENERAL_COMBINERS:
                raise GLError(gl.INVALID_VALUE, f"{what}: NUM_GENERAL_COMBINERS_NV {vals[0]} is "
                              f"not in 1..MAX_GENERAL_COMBINERS_NV ({MAX_GENERAL_COMBINERS})")
            st.num_general = int(n)
        elif pname == gl.COLOR_SUM_CLAMP_NV:
            st.color_sum_clamp = bool_value(vals[0])
        else:
            raise GLError(gl.INVALID_ENUM, f"{what}: pname {enum_name(pname)}")
        self._rc_changed()

    @gl_command
    def CombinerParameterfvNV(self, pname: int, params) -> None:
        self._combiner_parameter(pname, values_of(params, "CombinerParameterfvNV", 1), False,
                                 True, "CombinerParameterfvNV")

    @gl_command
    def CombinerParameterivNV(self, pname: int, params) -> None:
        self._combiner_parameter(pname, values_of(params, "CombinerParameterivNV", 1), True,
                                 True, "CombinerParameterivNV")

    @gl_command
    def CombinerParameterfNV(self, pname: int, param) -> None:
        self._combiner_parameter(pname, [param], False, False, "CombinerParameterfNV")

    @gl_command
    def CombinerParameteriNV(self, pname: int, param) -> None:
        self._combiner_parameter(pname, [param], True, False, "CombinerParameteriNV")

    # -- CombinerInputNV / CombinerOutputNV / FinalCombinerInputNV ------------------------
    @gl_command
    def CombinerInputNV(self, stage, portion, variable, input, mapping, componentUsage) -> None:
        """CombinerInputNV (RC 3.8.12.2)."""
        w = "CombinerInputNV"
        s = _stage_index(stage, w)
        _check(portion, (gl.RGB, gl.ALPHA), w, "portion")
        _check(variable, _VARIABLES, w, "variable")
        _check(input, _REGISTER, w, "input")
        _check(mapping, _MAPPING, w, "mapping")
        _check(componentUsage, _USAGE, w, "componentUsage")
        if portion == gl.ALPHA and componentUsage == gl.RGB:
            raise GLError(gl.INVALID_OPERATION, f"{w}: componentUsage RGB in the ALPHA portion")
        if portion == gl.RGB and componentUsage == gl.BLUE:
            raise GLError(gl.INVALID_OPERATION, f"{w}: componentUsage BLUE in the RGB portion")
        if componentUsage == gl.ALPHA and input == gl.FOG:
            raise GLError(gl.INVALID_OPERATION, f"{w}: the alpha of FOG (the fog factor) is "
                          "only available in the final combiner")
        p = self.combiners.stages[s].rgb if portion == gl.RGB else self.combiners.stages[s].alpha
        p.variables[int(variable)] = Variable(int(input), int(mapping), int(componentUsage))
        self._rc_changed()

    @gl_command
    def CombinerOutputNV(self, stage, portion, abOutput, cdOutput, sumOutput, scale, bias,
                         abDotProduct, cdDotProduct, muxSum) -> None:
        """CombinerOutputNV (RC 3.8.12.2)."""
        w = "CombinerOutputNV"
        s = _stage_index(stage, w)
        _check(portion, (gl.RGB, gl.ALPHA), w, "portion")
        for name, o in (("abOutput", abOutput), ("cdOutput", cdOutput), ("sumOutput", sumOutput)):
            _check(o, _OUTPUT, w, name)
        _check(scale, _SCALE, w, "scale")
        _check(bias, _BIAS, w, "bias")
        ab, cd, mux = bool_value(abDotProduct), bool_value(cdDotProduct), bool_value(muxSum)
        if portion == gl.ALPHA and (ab or cd):
            raise GLError(gl.INVALID_VALUE, f"{w}: dot products in the ALPHA portion")
        if scale in (gl.SCALE_BY_ONE_HALF_NV, gl.SCALE_BY_FOUR_NV) and \
                bias == gl.BIAS_BY_NEGATIVE_ONE_HALF_NV:
            raise GLError(gl.INVALID_OPERATION, f"{w}: BIAS_BY_NEGATIVE_ONE_HALF_NV with "
                          f"{enum_name(scale)}")
        named = [int(o) for o in (abOutput, cdOutput, sumOutput) if o != gl.DISCARD_NV]
        if len(set(named)) != len(named):
            raise GLError(gl.INVALID_OPERATION, f"{w}: abOutput, cdOutput and sumOutput do not "
                          "all name unique registers")
        st = self.combiners.stages[s]
        old = st.rgb if portion == gl.RGB else st.alpha
        new = replace(old, ab_output=int(abOutput), cd_output=int(cdOutput),
                      sum_output=int(sumOutput), scale=int(scale), bias=int(bias), ab_dot=ab,
                      cd_dot=cd, mux=mux)
        if portion == gl.RGB:
            st.rgb = new
        else:
            st.alpha = new
        self._rc_changed()

    @gl_command
    def FinalCombinerInputNV(self, variable, input, mapping, componentUsage) -> None:
        """FinalCombinerInputNV (RC 3.8.12.3)."""
        w = "FinalCombinerInputNV"
        _check(variable, _FINAL_VARIABLES, w, "variable")
        if input not in _REGISTER and input not in _PSEUDO:
            raise GLError(gl.INVALID_ENUM, f"{w}: input {enum_name(input)} is not accepted")
        _check(mapping, (gl.UNSIGNED_IDENTITY_NV, gl.UNSIGNED_INVERT_NV), w, "mapping")
        _check(componentUsage, _USAGE, w, "componentUsage")
        efg = (gl.VARIABLE_E_NV, gl.VARIABLE_F_NV, gl.VARIABLE_G_NV)
        if variable in efg and input in _PSEUDO:
            raise GLError(gl.INVALID_OPERATION, f"{w}: {enum_name(input)} in {enum_name(variable)}")
        if variable == gl.VARIABLE_A_NV and input == gl.SPARE0_PLUS_SECONDARY_COLOR_NV:
            raise GLError(gl.INVALID_OPERATION, f"{w}: SPARE0_PLUS_SECONDARY_COLOR_NV in "
                          "VARIABLE_A_NV")
        if variable == gl.VARIABLE_G_NV and componentUsage == gl.RGB:
            raise GLError(gl.INVALID_OPERATION, f"{w}: componentUsage RGB for VARIABLE_G_NV")
        if variable != gl.VARIABLE_G_NV and componentUsage == gl.BLUE:
            raise GLError(gl.INVALID_OPERATION, f"{w}: componentUsage BLUE for "
                          f"{enum_name(variable)}")
        if input in _PSEUDO and componentUsage in (gl.ALPHA, gl.BLUE):
            raise GLError(gl.INVALID_OPERATION, f"{w}: {enum_name(input)} with componentUsage "
                          f"{enum_name(componentUsage)}")
        self.combiners.final[int(variable)] = Variable(int(input), int(mapping),
                                                       int(componentUsage))
        self._rc_changed()

    # -- NV_register_combiners2 -----------------------------------------------------------
    @gl_command
    def CombinerStageParameterfvNV(self, stage, pname, params) -> None:
        """CombinerStageParameterfvNV (RC2 3.8.12.1): the values are clamped to [0, 1]."""
        w = "CombinerStageParameterfvNV"
        s = _stage_index(stage, w)
        _check(pname, (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV), w, "pname")
        vals = values_of(params, w, 4)
        self.combiners.stages[s].constants[pname - gl.CONSTANT_COLOR0_NV] = _color(vals, False)
        self._rc_changed()

    @gl_command
    def GetCombinerStageParameterfvNV(self, stage, pname) -> np.ndarray:
        w = "GetCombinerStageParameterfvNV"
        s = _stage_index(stage, w)
        _check(pname, (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV), w, "pname")
        return np.asarray(self.combiners.stages[s].constants[pname - gl.CONSTANT_COLOR0_NV],
                          np.float32)

    # -- queries ---------------------------------------------------------------------------
    def _input_parameter(self, v: Variable, pname, what: str) -> int:
        table = {gl.COMBINER_INPUT_NV: v.input, gl.COMBINER_MAPPING_NV: v.mapping,
                 gl.COMBINER_COMPONENT_USAGE_NV: v.usage}
        if pname not in table:
            raise GLError(gl.INVALID_ENUM, f"{what}: pname {enum_name(pname)}")
        return table[pname]

    def _combiner_input(self, stage, portion, variable, pname, what):
        s = _stage_index(stage, what)
        _check(portion, (gl.RGB, gl.ALPHA), what, "portion")
        _check(variable, _VARIABLES, what, "variable")
        st = self.combiners.stages[s]
        p = st.rgb if portion == gl.RGB else st.alpha
        return self._input_parameter(p.variables[int(variable)], pname, what)

    @gl_command
    def GetCombinerInputParameterivNV(self, stage, portion, variable, pname) -> np.ndarray:
        return np.asarray([self._combiner_input(stage, portion, variable, pname,
                                                "GetCombinerInputParameterivNV")], np.int64)

    @gl_command
    def GetCombinerInputParameterfvNV(self, stage, portion, variable, pname) -> np.ndarray:
        return np.asarray([self._combiner_input(stage, portion, variable, pname,
                                                "GetCombinerInputParameterfvNV")], np.float32)

    def _combiner_output(self, stage, portion, pname, what):
        s = _stage_index(stage, what)
        _check(portion, (gl.RGB, gl.ALPHA), what, "portion")
        st = self.combiners.stages[s]
        p = st.rgb if portion == gl.RGB else st.alpha
        table = {gl.COMBINER_AB_DOT_PRODUCT_NV: int(p.ab_dot),
                 gl.COMBINER_CD_DOT_PRODUCT_NV: int(p.cd_dot),
                 gl.COMBINER_MUX_SUM_NV: int(p.mux), gl.COMBINER_SCALE_NV: p.scale,
                 gl.COMBINER_BIAS_NV: p.bias, gl.COMBINER_AB_OUTPUT_NV: p.ab_output,
                 gl.COMBINER_CD_OUTPUT_NV: p.cd_output, gl.COMBINER_SUM_OUTPUT_NV: p.sum_output}
        if pname not in table:
            raise GLError(gl.INVALID_ENUM, f"{what}: pname {enum_name(pname)}")
        return table[pname]

    @gl_command
    def GetCombinerOutputParameterivNV(self, stage, portion, pname) -> np.ndarray:
        return np.asarray([self._combiner_output(stage, portion, pname,
                                                 "GetCombinerOutputParameterivNV")], np.int64)

    @gl_command
    def GetCombinerOutputParameterfvNV(self, stage, portion, pname) -> np.ndarray:
        return np.asarray([self._combiner_output(stage, portion, pname,
                                                 "GetCombinerOutputParameterfvNV")], np.float32)

    def _final_input(self, variable, pname, what):
        _check(variable, _FINAL_VARIABLES, what, "variable")
        return self._input_parameter(self.combiners.final[int(variable)], pname, what)

    @gl_command
    def GetFinalCombinerInputParameterivNV(self, variable, pname) -> np.ndarray:
        return np.asarray([self._final_input(variable, pname,
                                             "GetFinalCombinerInputParameterivNV")], np.int64)

    @gl_command
    def GetFinalCombinerInputParameterfvNV(self, variable, pname) -> np.ndarray:
        return np.asarray([self._final_input(variable, pname,
                                             "GetFinalCombinerInputParameterfvNV")], np.float32)

    def _register_combiners_state_value(self, pname):
        """GetFloatv/GetIntegerv/GetBooleanv values of RC's own state, or None."""
        st = self.combiners
        if pname in (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV):
            return list(st.constants[pname - gl.CONSTANT_COLOR0_NV])
        if pname == gl.NUM_GENERAL_COMBINERS_NV:
            return [st.num_general]
        if pname == gl.COLOR_SUM_CLAMP_NV:
            return [1.0 if st.color_sum_clamp else 0.0]
        if pname == gl.MAX_GENERAL_COMBINERS_NV:
            return [MAX_GENERAL_COMBINERS]
        return None

    def register_combiners_program(self):
        """The :class:`gpuemu.rc.ir.Program` the current combiner state runs."""
        return combiners_program(self.combiners, gl.PER_STAGE_CONSTANTS_NV in self.enables)

