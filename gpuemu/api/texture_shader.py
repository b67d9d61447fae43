"""The texture-shader state of NV_texture_shader / NV_texture_shader2 set through TexEnv.

A 2002 setup ports call for call (the slides' GeForce3 texture shader)::

    ctx.ActiveTextureARB(gl.TEXTURE0_ARB)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.TEXTURE_3D)
    ctx.ActiveTextureARB(gl.TEXTURE1_ARB)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.DOT_PRODUCT_NV)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.PREVIOUS_TEXTURE_INPUT_NV, gl.TEXTURE0_ARB)
    ...
    ctx.Enable(gl.TEXTURE_SHADER_NV)
    ok = ctx.GetTexEnviv(gl.TEXTURE_SHADER_NV, gl.SHADER_CONSISTENT_NV)[0]

The per-unit state is held as :class:`gpuemu.ts.ir.Stage` values (the IR records exactly the
state of TS 3.8.13.3 with the specification's initial values), so :func:`texture_shader_program`
is only the assembly of the four stages; :func:`program_calls` gives the TexEnv calls of a
parsed ``!!TS1.0`` program.

Choices (docs/gl_entry_points.md): the texture shader has the GeForce3/4's four stages, so
TexEnv(TEXTURE_SHADER_NV, ...) on texture units 4..7 is INVALID_OPERATION and "the last unit"
of 3.8.13.2 is unit 3; the operations of NV_texture_shader3 are not emulated (INVALID_ENUM).
CULL_MODES_NV, OFFSET_TEXTURE_MATRIX_NV and CONST_EYE_NV take the vector forms only (TS
revision of July 2, 2003): given to TexEnvi / TexEnvf they are INVALID_ENUM.
"""
from __future__ import annotations

from .. import gl
from ..errors import GLError
from ._common import Call, enum, enum_name, enum_value

__all__ = ["TextureShaderCommands", "texture_shader_program", "program_calls",
           "NUM_TEXTURE_SHADER_UNITS", "TS3_OPERATIONS"]

#: Texture shader stages (GeForce3/4; gpuemu.ts.ir.NUM_TEXTURE_UNITS).
NUM_TEXTURE_SHADER_UNITS = 4

#: NV_texture_shader3's operations (not emulated: TexEnv gives INVALID_ENUM).
TS3_OPERATIONS = frozenset({
    gl.OFFSET_PROJECTIVE_TEXTURE_2D_NV, gl.OFFSET_PROJECTIVE_TEXTURE_2D_SCALE_NV,
    gl.OFFSET_PROJECTIVE_TEXTURE_RECTANGLE_NV, gl.OFFSET_PROJECTIVE_TEXTURE_RECTANGLE_SCALE_NV,
    gl.OFFSET_HILO_TEXTURE_2D_NV, gl.OFFSET_HILO_TEXTURE_RECTANGLE_NV,
    gl.OFFSET_HILO_PROJECTIVE_TEXTURE_2D_NV, gl.OFFSET_HILO_PROJECTIVE_TEXTURE_RECTANGLE_NV,
    gl.DEPENDENT_HILO_TEXTURE_2D_NV, gl.DEPENDENT_RGB_TEXTURE_3D_NV,
    gl.DEPENDENT_RGB_TEXTURE_CUBE_MAP_NV, gl.DOT_PRODUCT_PASS_THROUGH_NV,
    gl.DOT_PRODUCT_TEXTURE_1D_NV, gl.DOT_PRODUCT_AFFINE_DEPTH_REPLACE_NV,
})

_CULL = {gl.GEQUAL: "GEQUAL", gl.LESS: "LESS"}
_CULL_ENUM = {v: k for k, v in _CULL.items()}
_MAPPING = {gl.UNSIGNED_IDENTITY_NV: "UNSIGNED_IDENTITY", gl.EXPAND_NORMAL_NV: "EXPAND_NORMAL"}
_MAPPING_ENUM = {v: k for k, v in _MAPPING.items()}
_VECTOR_ONLY = (gl.CULL_MODES_NV, gl.OFFSET_TEXTURE_MATRIX_NV, gl.CONST_EYE_NV)


def texture_shader_program(stages):
    """The :class:`gpuemu.ts.ir.Program` of the four units' state."""
    from ..ts import ir
    return ir.Program.from_stages(tuple(stages))


def _op_enum_name(op: str) -> str:
    from ..ts import ir
    value = ir.OPERATION_ENUM[op]
    if op == "NONE":
        return "NONE"
    for suffix in ("_NV", ""):
        name = op + suffix
        if getattr(gl, name, None) == value:
            return name
    return gl.name(value)


def program_calls(program, *, restore_unit: int | None = 0, defaults: bool = True) -> list:
    """The TexEnv calls that set ``program`` (a :class:`gpuemu.ts.ir.Program`), unit by unit
    after ``ActiveTextureARB``.

    Parameters
    ----------
    program : gpuemu.ts.ir.Program
    restore_unit : int or None
        The texture unit made active again at the end (None: leave the last one active).
    defaults : bool
        True (the text road): every parameter of every unit is set, so the state does not
        depend on what was set before. False: parameters at their initial value are left
        out (the calls a programmer writes from the initial state).

    Returns
    -------
    list of :class:`gpuemu.api.Call`
    """
    from ..ts import ir
    T, S = enum("TEXTURE_SHADER_NV"), enum
    initial = ir.Stage()
    calls = []
    for u, st in enumerate(program.stages):
        unit = []
        if defaults or st.operation != initial.operation:
            unit.append(Call("TexEnvi", (T, S("SHADER_OPERATION_NV"),
                                         enum(_op_enum_name(st.operation)))))
        if defaults or st.cull_modes != initial.cull_modes:
            unit.append(Call("TexEnviv", (T, S("CULL_MODES_NV"),
                                          tuple(enum(m) for m in st.cull_modes))))
        if defaults or st.mapping != initial.mapping:
            unit.append(Call("TexEnvi", (T, S("RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV"),
                                         enum(st.mapping + "_NV"))))
        # unit 0 has no previous unit: any value there is INVALID_OPERATION (3.8.13)
        if u > 0 and (defaults or st.previous_input != initial.previous_input):
            unit.append(Call("TexEnvi", (T, S("PREVIOUS_TEXTURE_INPUT_NV"),
                                         enum(f"TEXTURE{st.previous_input}_ARB"))))
        if defaults or st.offset_matrix != initial.offset_matrix:
            unit.append(Call("TexEnvfv", (T, S("OFFSET_TEXTURE_MATRIX_NV"),
                                          tuple(st.offset_matrix))))
        if defaults or st.offset_scale != initial.offset_scale:
            unit.append(Call("TexEnvf", (T, S("OFFSET_TEXTURE_SCALE_NV"), st.offset_scale)))
        if defaults or st.offset_bias != initial.offset_bias:
            unit.append(Call("TexEnvf", (T, S("OFFSET_TEXTURE_BIAS_NV"), st.offset_bias)))
        if defaults or st.const_eye != initial.const_eye:
            unit.append(Call("TexEnvfv", (T, S("CONST_EYE_NV"), tuple(st.const_eye))))
        if unit:
            calls.append(Call("ActiveTextureARB", (enum(f"TEXTURE{u}_ARB"),)))
            calls += unit
    if restore_unit is not None:
        calls.append(Call("ActiveTextureARB", (enum(f"TEXTURE{int(restore_unit)}_ARB"),)))
    return calls


def _float(v, what: str) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        raise GLError(gl.INVALID_VALUE, f"{what}: {v!r} is not a number") from None


class TextureShaderCommands:
    """TexEnv(TEXTURE_SHADER_NV, ...) and GetTexEnv*(TEXTURE_SHADER_NV, ...); mixed into
    :class:`gpuemu.Context`, which calls :meth:`_init_texture_shader`."""

    def _init_texture_shader(self) -> None:
        from ..ts import ir
        self.texture_shader_stages = [ir.Stage() for _ in range(NUM_TEXTURE_SHADER_UNITS)]
        self.texture_shader_version = 0
        # TexEnv(TEXTURE_SHADER_NV, ...) reaches _texture_shader_env through the context's
        # per-target TexEnv routing (TexEnvf/i/fv/iv pass the values as a list).
        self.add_texenv_target(gl.TEXTURE_SHADER_NV, self._texture_shader_env)

    def _shader_unit(self, what: str) -> int:
        u = self.active_texture
        if u >= NUM_TEXTURE_SHADER_UNITS:
            raise GLError(gl.INVALID_OPERATION, f"{what} on texture unit {u}: the texture "
                          f"shader has {NUM_TEXTURE_SHADER_UNITS} stages (units 0.."
                          f"{NUM_TEXTURE_SHADER_UNITS - 1})")
        return u

    def _texture_shader_env(self, unit, pname, vals) -> None:
        from ..ts import ir
        w = f"TexEnv(TEXTURE_SHADER_NV, {enum_name(pname)})"
        unit = self._shader_unit(w)
        st = self.texture_shader_stages[unit]
        if pname in _VECTOR_ONLY and len(vals) == 1:
            raise GLError(gl.INVALID_ENUM, f"{w}: only TexEnviv / TexEnvfv set it")
        if pname == gl.SHADER_OPERATION_NV:
            v = enum_value(vals[0], w)
            if v in TS3_OPERATIONS:
                raise GLError(gl.INVALID_ENUM, f"{w}: {enum_name(v)} is an NV_texture_shader3 "
                              "operation, which the emulator does not support")
            if v not in ir.ENUM_OPERATION:
                raise GLError(gl.INVALID_ENUM, f"{w}: {enum_name(v)} is not a texture shader "
                              "operation")
            op = ir.ENUM_OPERATION[v]
            if not ir.allowed_on_unit(op, unit, NUM_TEXTURE_SHADER_UNITS):
                raise GLError(gl.INVALID_OPERATION, f"{w}: {enum_name(v)} is not allowed on "
                              f"texture unit {unit} (3.8.13.2)")
            new = st.with_(operation=op)
        elif pname == gl.CULL_MODES_NV:
            if len(vals) < 4:
                raise GLError(gl.INVALID_VALUE, f"{w}: needs 4 values")
            modes = []
            for x in vals[:4]:
                v = enum_value(x, w)
                if v not in _CULL:
                    raise GLError(gl.INVALID_ENUM, f"{w}: {enum_name(v)} is not LESS or GEQUAL")
                modes.append(_CULL[v])
            new = st.with_(cull_modes=tuple(modes))
        elif pname == gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV:
            v = enum_value(vals[0], w)
            if v == gl.FORCE_BLUE_TO_ONE_NV:
                raise GLError(gl.INVALID_ENUM, f"{w}: FORCE_BLUE_TO_ONE_NV is NV_texture_shader3's "
                              "(not emulated)")
            if v not in _MAPPING:
                raise GLError(gl.INVALID_ENUM, f"{w}: {enum_name(v)} is not UNSIGNED_IDENTITY_NV "
                              "or EXPAND_NORMAL_NV")
            new = st.with_(mapping=_MAPPING[v])
        elif pname == gl.PREVIOUS_TEXTURE_INPUT_NV:
            v = enum_value(vals[0], w)
            if not gl.TEXTURE0 <= v < gl.TEXTURE0 + self._max_texture_units():
                raise GLError(gl.INVALID_ENUM, f"{w}: {enum_name(v)} is not TEXTUREi_ARB")
            i = v - gl.TEXTURE0
            if i >= unit:
                raise GLError(gl.INVALID_OPERATION, f"{w}: TEXTURE{i}_ARB is not below the "
                              f"active texture unit {unit}")
            new = st.with_(previous_input=i)
        elif pname == gl.OFFSET_TEXTURE_MATRIX_NV:
            if len(vals) < 4:
                raise GLError(gl.INVALID_VALUE, f"{w}: needs 4 values")
            new = st.with_(offset_matrix=tuple(_float(x, w) for x in vals[:4]))
        elif pname == gl.OFFSET_TEXTURE_SCALE_NV:
            new = st.with_(offset_scale=_float(vals[0], w))
        elif pname == gl.OFFSET_TEXTURE_BIAS_NV:
            new = st.with_(offset_bias=_float(vals[0], w))
        elif pname == gl.CONST_EYE_NV:
            if len(vals) < 3:
                raise GLError(gl.INVALID_VALUE, f"{w}: needs 3 values")
            new = st.with_(const_eye=tuple(_float(x, w) for x in vals[:3]))
        else:
            # SHADER_CONSISTENT_NV is a query only
            raise GLError(gl.INVALID_ENUM, f"TexEnv(TEXTURE_SHADER_NV): pname {enum_name(pname)}")
        if new != st:
            self.texture_shader_stages[unit] = new
            self.texture_shader_version += 1

    def _max_texture_units(self) -> int:
        return len(self.tex_units)

    def texture_shader_program(self):
        """The :class:`gpuemu.ts.ir.Program` of the current texture shader state."""
        return texture_shader_program(self.texture_shader_stages)

    def _shader_consistent(self, unit: int) -> bool:
        """SHADER_CONSISTENT_NV of ``unit`` for the textures bound now (TS 3.8.13)."""
        from ..ts import ir
        from ..ts.consistency import analyse
        from ..pipeline.nv_stage import _TARGET_ENUM
        bound = self._bound_textures()
        program = self.texture_shader_program()
        textures = {}
        for u, st in enumerate(program.stages):
            target = ir.FETCH_TARGET.get(st.operation)
            if target is not None:
                tex = bound.get_target(u, _TARGET_ENUM[target])
                if tex is not None:
                    textures[u] = tex
        return bool(analyse(program, textures)[unit].consistent)

    def _texture_shader_get(self, pname) -> list:
        w = f"GetTexEnv(TEXTURE_SHADER_NV, {enum_name(pname)})"
        unit = self._shader_unit(w)
        st = self.texture_shader_stages[unit]
        from ..ts import ir
        if pname == gl.SHADER_OPERATION_NV:
            return [ir.OPERATION_ENUM[st.operation]]
        if pname == gl.CULL_MODES_NV:
            return [_CULL_ENUM[m] for m in st.cull_modes]
        if pname == gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV:
            return [_MAPPING_ENUM[st.mapping]]
        if pname == gl.PREVIOUS_TEXTURE_INPUT_NV:
            return [gl.TEXTURE0 + st.previous_input]
        if pname == gl.OFFSET_TEXTURE_MATRIX_NV:
            return list(st.offset_matrix)
        if pname == gl.OFFSET_TEXTURE_SCALE_NV:
            return [st.offset_scale]
        if pname == gl.OFFSET_TEXTURE_BIAS_NV:
            return [st.offset_bias]
        if pname == gl.CONST_EYE_NV:
            return list(st.const_eye)
        if pname == gl.SHADER_CONSISTENT_NV:
            return [1 if self._shader_consistent(unit) else 0]
        raise GLError(gl.INVALID_ENUM, f"GetTexEnv(TEXTURE_SHADER_NV): pname {enum_name(pname)}")

