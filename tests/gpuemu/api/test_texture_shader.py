"""NV_texture_shader / NV_texture_shader2 through TexEnv(TEXTURE_SHADER_NV, ...): the initial
state of Table 6.TextureShaders, the errors of 3.8.13 / 3.8.13.2 / Errors, GetTexEnv, the
spec's consistency example, and draws from call-built state."""
import numpy as np
import pytest

from gpuemu import gl, programs, ts
from gpuemu.api import calls_of, nvparse
from gpuemu.ts import ir

from ._scene import context, errors, pixels, quad, texture_2d

T = gl.TEXTURE_SHADER_NV


def _unit(ctx, u):
    ctx.ActiveTextureARB(gl.TEXTURE0_ARB + u)


@pytest.mark.parametrize("unit", range(4))
def test_initial_state(unit):
    ctx = context(strict=True)
    assert ctx.IsEnabled(T) is False
    _unit(ctx, unit)
    iv = lambda p: list(ctx.GetTexEnviv(T, p))           # noqa: E731
    fv = lambda p: list(ctx.GetTexEnvfv(T, p))           # noqa: E731
    assert iv(gl.SHADER_OPERATION_NV) == [gl.NONE]
    assert iv(gl.CULL_MODES_NV) == [gl.GEQUAL] * 4
    assert iv(gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV) == [gl.UNSIGNED_IDENTITY_NV]
    assert iv(gl.PREVIOUS_TEXTURE_INPUT_NV) == [gl.TEXTURE0_ARB]
    assert fv(gl.CONST_EYE_NV) == [0, 0, -1]
    assert fv(gl.OFFSET_TEXTURE_MATRIX_NV) == [1, 0, 0, 1]
    assert fv(gl.OFFSET_TEXTURE_SCALE_NV) == [1] and fv(gl.OFFSET_TEXTURE_BIAS_NV) == [0]
    assert iv(gl.SHADER_CONSISTENT_NV) == [1]


# 3.8.13.2: the lowest unit each operation is allowed on, and DOT_PRODUCT / DIFFUSE never on
# the last unit (3 here, four texture shader stages)
FROM_UNIT = {
    gl.NONE: 0, gl.TEXTURE_1D: 0, gl.TEXTURE_2D: 0, gl.TEXTURE_RECTANGLE_NV: 0,
    gl.TEXTURE_CUBE_MAP: 0, gl.TEXTURE_3D: 0, gl.PASS_THROUGH_NV: 0, gl.CULL_FRAGMENT_NV: 0,
    gl.OFFSET_TEXTURE_2D_NV: 1, gl.OFFSET_TEXTURE_2D_SCALE_NV: 1,
    gl.OFFSET_TEXTURE_RECTANGLE_NV: 1, gl.OFFSET_TEXTURE_RECTANGLE_SCALE_NV: 1,
    gl.DEPENDENT_AR_TEXTURE_2D_NV: 1, gl.DEPENDENT_GB_TEXTURE_2D_NV: 1, gl.DOT_PRODUCT_NV: 1,
    gl.DOT_PRODUCT_DEPTH_REPLACE_NV: 2, gl.DOT_PRODUCT_TEXTURE_2D_NV: 2,
    gl.DOT_PRODUCT_TEXTURE_RECTANGLE_NV: 2, gl.DOT_PRODUCT_DIFFUSE_CUBE_MAP_NV: 2,
    gl.DOT_PRODUCT_TEXTURE_3D_NV: 3, gl.DOT_PRODUCT_TEXTURE_CUBE_MAP_NV: 3,
    gl.DOT_PRODUCT_REFLECT_CUBE_MAP_NV: 3, gl.DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP_NV: 3,
}


@pytest.mark.parametrize("op", sorted(FROM_UNIT))
@pytest.mark.parametrize("unit", range(4))
def test_shader_operation_restrictions_per_unit(op, unit):
    ctx = context()
    _unit(ctx, unit)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, op)
    ok = unit >= FROM_UNIT[op] and not (unit == 3 and op in (gl.DOT_PRODUCT_NV,
                                                              gl.DOT_PRODUCT_DIFFUSE_CUBE_MAP_NV))
    assert errors(ctx) == ([] if ok else [gl.INVALID_OPERATION])
    assert ctx.GetTexEnviv(T, gl.SHADER_OPERATION_NV)[0] == (op if ok else gl.NONE)


def test_previous_texture_input_must_name_a_unit_below_the_active_one():
    ctx = context()
    _unit(ctx, 2)
    ctx.TexEnvi(T, gl.PREVIOUS_TEXTURE_INPUT_NV, gl.TEXTURE1_ARB)
    assert errors(ctx) == []
    for bad in (gl.TEXTURE2_ARB, gl.TEXTURE3_ARB, gl.TEXTURE7_ARB):
        ctx.TexEnvi(T, gl.PREVIOUS_TEXTURE_INPUT_NV, bad)
        assert errors(ctx) == [gl.INVALID_OPERATION]
    ctx.TexEnvi(T, gl.PREVIOUS_TEXTURE_INPUT_NV, gl.TEXTURE8)
    assert errors(ctx) == [gl.INVALID_ENUM]
    assert ctx.GetTexEnviv(T, gl.PREVIOUS_TEXTURE_INPUT_NV)[0] == gl.TEXTURE1_ARB
    _unit(ctx, 0)
    # "i greater than or equal to the current active texture unit": on unit 0 every value
    ctx.TexEnvi(T, gl.PREVIOUS_TEXTURE_INPUT_NV, gl.TEXTURE0_ARB)
    assert errors(ctx) == [gl.INVALID_OPERATION]


def test_parameters_and_their_errors():
    ctx = context()
    _unit(ctx, 1)
    ctx.TexEnviv(T, gl.CULL_MODES_NV, [gl.LESS, gl.GEQUAL, gl.LESS, gl.LESS])
    ctx.TexEnvi(T, gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV, gl.EXPAND_NORMAL_NV)
    ctx.TexEnvfv(T, gl.OFFSET_TEXTURE_2D_MATRIX_NV, [0.5, -0.25, 2.0, 1.5])   # the alias
    ctx.TexEnvf(T, gl.OFFSET_TEXTURE_2D_SCALE_NV, 3.0)
    ctx.TexEnvf(T, gl.OFFSET_TEXTURE_2D_BIAS_NV, -0.5)
    ctx.TexEnvfv(T, gl.CONST_EYE_NV, [1.0, 2.0, 3.0])
    assert errors(ctx) == []
    assert list(ctx.GetTexEnviv(T, gl.CULL_MODES_NV)) == [gl.LESS, gl.GEQUAL, gl.LESS, gl.LESS]
    assert list(ctx.GetTexEnvfv(T, gl.OFFSET_TEXTURE_MATRIX_NV)) == [0.5, -0.25, 2.0, 1.5]
    assert list(ctx.GetTexEnviv(T, gl.OFFSET_TEXTURE_MATRIX_NV)) == [1, 0, 2, 2]
    assert ctx.GetTexEnvfv(T, gl.OFFSET_TEXTURE_SCALE_NV)[0] == 3.0
    assert ctx.GetTexEnvfv(T, gl.OFFSET_TEXTURE_BIAS_NV)[0] == -0.5
    assert list(ctx.GetTexEnvfv(T, gl.CONST_EYE_NV)) == [1, 2, 3]
    # the vector-only parameters through TexEnvi / TexEnvf (TS revision of July 2003)
    for p in (gl.CULL_MODES_NV, gl.OFFSET_TEXTURE_MATRIX_NV, gl.CONST_EYE_NV):
        ctx.TexEnvi(T, p, gl.LESS)
        assert errors(ctx) == [gl.INVALID_ENUM]
    for p, v in ((gl.CULL_MODES_NV, [gl.LESS, gl.EQUAL, gl.LESS, gl.LESS]),
                 (gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV, [gl.SIGNED_IDENTITY_NV]),
                 (gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV, [gl.FORCE_BLUE_TO_ONE_NV]),
                 (gl.SHADER_OPERATION_NV, [gl.MODULATE]),
                 (gl.SHADER_OPERATION_NV, [gl.DOT_PRODUCT_TEXTURE_1D_NV]),   # TS3: not emulated
                 (gl.SHADER_CONSISTENT_NV, [1]), (gl.TEXTURE_ENV_MODE, [gl.MODULATE])):
        ctx.TexEnviv(T, p, v)
        assert errors(ctx) == [gl.INVALID_ENUM], (gl.name(p), v)
    assert list(ctx.GetTexEnviv(T, gl.CULL_MODES_NV)) == [gl.LESS, gl.GEQUAL, gl.LESS, gl.LESS]
    assert ctx.GetTexEnviv(T, gl.TEXTURE_ENV_MODE) is None
    assert errors(ctx) == [gl.INVALID_ENUM]


def test_units_without_a_texture_shader_stage():
    ctx = context()
    ctx.ActiveTextureARB(gl.TEXTURE4_ARB)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    assert ctx.GetTexEnviv(T, gl.SHADER_OPERATION_NV) is None
    assert errors(ctx) == [gl.INVALID_OPERATION]


def test_the_specs_consistency_query_example():
    """NV_texture_shader Issues: glActiveTextureARB(stage_to_check);
    glGetTexEnviv(GL_TEXTURE_SHADER_NV, GL_SHADER_CONSISTENT_NV, &consistent)."""
    ctx = context(strict=True)
    stage_to_check = gl.TEXTURE0_ARB
    ctx.ActiveTextureARB(stage_to_check)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    # the default 2D texture has no image: the stage is inconsistent
    consistent = ctx.GetTexEnviv(T, gl.SHADER_CONSISTENT_NV)
    assert consistent[0] == 0
    texture_2d(ctx, 0, np.ones((2, 2, 4)) * 0.5)
    ctx.ActiveTextureARB(stage_to_check)
    assert ctx.GetTexEnviv(T, gl.SHADER_CONSISTENT_NV)[0] == 1
    # a DEPENDENT_AR stage after it reads an unsigned RGBA result: consistent once it has its
    # own 2D texture
    ctx.ActiveTextureARB(gl.TEXTURE1_ARB)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.DEPENDENT_AR_TEXTURE_2D_NV)
    assert ctx.GetTexEnviv(T, gl.SHADER_CONSISTENT_NV)[0] == 0
    texture_2d(ctx, 1, np.ones((2, 2, 4)))
    ctx.ActiveTextureARB(gl.TEXTURE1_ARB)
    assert ctx.GetTexEnviv(T, gl.SHADER_CONSISTENT_NV)[0] == 1


def test_texture_shader_alone_feeds_the_texture_environments():
    """TEXTURE_SHADER_NV without combiners: unit 0's TEXTURE_2D result is modulated with the
    primary colour by unit 0's (default MODULATE) environment; PASS_THROUGH on unit 1 gives
    RGBA = clamp(s, t, r, q) to the next environment; the texture enables are ignored."""
    ctx = context(strict=True)
    k = np.array([204, 102, 51, 153]) / 255.0
    texture_2d(ctx, 0, np.broadcast_to(k, (2, 2, 4)))
    _unit(ctx, 0)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    _unit(ctx, 1)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.PASS_THROUGH_NV)
    ctx.TexEnvi(gl.TEXTURE_ENV, gl.TEXTURE_ENV_MODE, gl.MODULATE)
    _unit(ctx, 0)
    ctx.Enable(T)
    col = np.array([0.5, 0.25, 1.0, 1.0])
    n = 6
    tc1 = np.tile([0.75, 2.0, -1.0, 0.5], (n, 1))
    quad(ctx, color=col, texcoord={1: tc1, 0: np.c_[np.full((n, 2), 0.25), np.zeros(n),
                                                     np.ones(n)]})
    want = col * k * np.clip([0.75, 2.0, -1.0, 0.5], 0, 1)
    np.testing.assert_allclose(pixels(ctx)[1, 1], want, atol=3e-7)
    # same as conventional texturing of unit 0 when unit 1 passes (1, 1, 1, 1)
    assert ctx.IsEnabled(gl.TEXTURE_2D) is False


def test_cull_fragment_discards():
    ctx = context(strict=True)
    ctx.ClearColor(0.25, 0.25, 0.25, 0.25)
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.CULL_FRAGMENT_NV)
    ctx.TexEnviv(T, gl.CULL_MODES_NV, [gl.GEQUAL, gl.LESS, gl.GEQUAL, gl.GEQUAL])
    ctx.Enable(T)
    n = 6
    # s >= 0 passes, t < 0 passes: t = 0.5 fails
    quad(ctx, color=(1, 0, 0, 1), texcoord={0: np.tile([0.5, 0.5, 0, 1], (n, 1))})
    np.testing.assert_array_equal(pixels(ctx), 0.25)
    quad(ctx, color=(1, 0, 0, 1), texcoord={0: np.tile([0.5, -0.5, 0, 1], (n, 1))})
    np.testing.assert_array_equal(pixels(ctx)[3, 3], [1, 0, 0, 1])


def test_depth_replace_replaces_the_fragment_depth():
    """DOT_PRODUCT_DEPTH_REPLACE: z = dotP / dotC (TS 3.8.13.1.21); a depth test then
    keeps the nearer one."""
    ctx = context(depth=True, strict=True)
    texture_2d(ctx, 0, np.ones((1, 1, 4)))
    _unit(ctx, 0)
    ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    for u, op in ((1, gl.DOT_PRODUCT_NV), (2, gl.DOT_PRODUCT_DEPTH_REPLACE_NV)):
        _unit(ctx, u)
        ctx.TexEnvi(T, gl.SHADER_OPERATION_NV, op)
    _unit(ctx, 0)
    ctx.Enable(T)
    ctx.Enable(gl.DEPTH_TEST)
    ctx.DepthFunc(gl.ALWAYS)
    n = 6
    # unit 0's result is (1, 1, 1, 1): dotP = 0.125 + 0.125 + 0 = 0.25, dotC = 0.5
    tc = {0: np.tile([0.5, 0.5, 0, 1], (n, 1)), 1: np.tile([0.125, 0.125, 0, 1], (n, 1)),
          2: np.tile([0.25, 0.25, 0, 1], (n, 1))}
    quad(ctx, texcoord=tc)
    z = ctx.ReadPixels(0, 0, 6, 6, gl.DEPTH_COMPONENT, gl.FLOAT)
    np.testing.assert_allclose(z, 0.5, atol=2 ** -23)


def test_nvparse_text_sets_every_unit_and_keeps_the_active_unit():
    ctx = context(strict=True)
    _unit(ctx, 1)
    ctx.TexEnviv(T, gl.CULL_MODES_NV, [gl.LESS] * 4)          # the text resets it
    ctx.ActiveTextureARB(gl.TEXTURE2_ARB)
    nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.ts"))
    assert ctx.active_texture == 2
    assert ctx.texture_shader_program() == ts.parse(programs.read(
        "weiler2002/cellproj_geforce3.ts"))
    _unit(ctx, 1)
    assert list(ctx.GetTexEnviv(T, gl.CULL_MODES_NV)) == [gl.GEQUAL] * 4


def test_minimal_calls_of_the_slides_setup():
    calls = [str(c) for c in calls_of(programs.read("weiler2002/cellproj_geforce3.ts"),
                                      defaults=False)]
    assert calls == [
        "glActiveTextureARB(GL_TEXTURE0_ARB);",
        "glTexEnvi(GL_TEXTURE_SHADER_NV, GL_SHADER_OPERATION_NV, GL_TEXTURE_3D);",
        "glActiveTextureARB(GL_TEXTURE1_ARB);",
        "glTexEnvi(GL_TEXTURE_SHADER_NV, GL_SHADER_OPERATION_NV, GL_DOT_PRODUCT_NV);",
        "glActiveTextureARB(GL_TEXTURE2_ARB);",
        "glTexEnvi(GL_TEXTURE_SHADER_NV, GL_SHADER_OPERATION_NV, GL_DOT_PRODUCT_NV);",
        "glActiveTextureARB(GL_TEXTURE3_ARB);",
        "glTexEnvi(GL_TEXTURE_SHADER_NV, GL_SHADER_OPERATION_NV, GL_DOT_PRODUCT_TEXTURE_3D_NV);",
        "glActiveTextureARB(GL_TEXTURE0_ARB);",
    ]


@pytest.mark.parametrize("text", [
    "!!TS1.0\ntexture_rectangle();\noffset_rectangle_scale(tex0, 0.5, -1, 1, 0.25, 2, -0.5);\n"
    "dependent_gb(tex1);\npass_through();\n",
    "!!TS1.0\ntexture_2d();\ndot_product_reflect_cube_map_const_eye_1of3(expand(tex0), 1, -2, 0.5);"
    "\ndot_product_reflect_cube_map_const_eye_2of3(tex0);\n"
    "dot_product_reflect_cube_map_const_eye_3of3(tex0);\n",
    "!!TS1.0\ntexture_2d();\noffset_2d(tex0, 1, 2, 3, 4);\ndot_product_depth_replace_1of2(tex1);\n"
    "dot_product_depth_replace_2of2(tex1);\n",
    "!!TS1.0\ncull_fragment(LESS_THAN_ZERO, GEQUAL_TO_ZERO, LESS_THAN_ZERO, LESS_THAN_ZERO);\n"
    "texture_cube_map();\ndependent_ar(tex1);\ntexture_1d();\n",
])
def test_texts_round_trip_through_their_calls(text):
    """TexEnv sets exactly the fields of ir.Stage: the state the calls build is the text's."""
    ctx = context(strict=True)
    nvparse(ctx, text)
    assert ctx.texture_shader_program() == ts.parse(text)


def test_texture_queries_of_the_texture_shader_formats():
    ctx = context(strict=True)
    ctx.BindTexture(gl.TEXTURE_2D, 3)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.SIGNED_HILO16_NV, 2, 2, 0, gl.HILO_NV, gl.FLOAT,
                   np.zeros((2, 2, 2), np.float32))
    ctx.TexParameterfv(gl.TEXTURE_2D, gl.TEXTURE_BORDER_VALUES_NV, [-0.5, 2.0, 0.25, 1.0])
    assert ctx.GetTexLevelParameteriv(gl.TEXTURE_2D, 0, gl.TEXTURE_HI_SIZE_NV)[0] == 16
    assert ctx.GetTexLevelParameteriv(gl.TEXTURE_2D, 0, gl.TEXTURE_LO_SIZE_NV)[0] == 16
    assert ctx.GetTexLevelParameteriv(gl.TEXTURE_2D, 0, gl.TEXTURE_DS_SIZE_NV)[0] == 0
    assert ctx.GetTexLevelParameterfv(gl.TEXTURE_2D, 0, gl.TEXTURE_WIDTH)[0] == 2
    # "Queries of TEXTURE_BORDER_COLOR return the same values as TEXTURE_BORDER_VALUES"
    for p in (gl.TEXTURE_BORDER_VALUES_NV, gl.TEXTURE_BORDER_COLOR):
        np.testing.assert_array_equal(ctx.GetTexParameterfv(gl.TEXTURE_2D, p),
                                      [-0.5, 2.0, 0.25, 1.0])
    assert ctx.GetTexParameteriv(gl.TEXTURE_2D, gl.TEXTURE_BORDER_COLOR)[3] == 2 ** 31 - 1
    # pixel transfer is not emulated: the scales and biases keep Table 6's initial values
    assert ctx.GetFloatv(gl.HI_SCALE_NV)[0] == 1.0 and ctx.GetFloatv(gl.VIBRANCE_BIAS_NV)[0] == 0
