"""NV_register_combiners / NV_register_combiners2 entry points: initial state (RC Tables .5
and .6, New State), the errors of the Errors section, the queries, and what a draw computes
from call-built state (values from the spec's formulas)."""
import numpy as np
import pytest

from gpuemu import gl, programs
from gpuemu.api import calls_of, nvparse

from ._scene import context, errors, pixels, quad, texture_2d

STAGES = [gl.COMBINER0_NV + s for s in range(8)]
ABCD = (gl.VARIABLE_A_NV, gl.VARIABLE_B_NV, gl.VARIABLE_C_NV, gl.VARIABLE_D_NV)
IN, MAP, USE = gl.COMBINER_INPUT_NV, gl.COMBINER_MAPPING_NV, gl.COMBINER_COMPONENT_USAGE_NV


def _input(ctx, stage, portion, var):
    return tuple(int(ctx.GetCombinerInputParameterivNV(stage, portion, var, p)[0])
                 for p in (IN, MAP, USE))


# -- initial state ---------------------------------------------------------------------------

@pytest.mark.parametrize("stage", STAGES)
@pytest.mark.parametrize("portion, usage", [(gl.RGB, gl.RGB), (gl.ALPHA, gl.ALPHA)])
def test_general_combiner_initial_state_is_table_5(stage, portion, usage):
    ctx = context(strict=True)
    want = {gl.VARIABLE_A_NV: (gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, usage),
            gl.VARIABLE_B_NV: (gl.ZERO, gl.UNSIGNED_INVERT_NV, usage),
            gl.VARIABLE_C_NV: (gl.ZERO, gl.UNSIGNED_IDENTITY_NV, usage),
            gl.VARIABLE_D_NV: (gl.ZERO, gl.UNSIGNED_IDENTITY_NV, usage)}
    for var, w in want.items():
        assert _input(ctx, stage, portion, var) == w
    out = {p: int(ctx.GetCombinerOutputParameterivNV(stage, portion, p)[0]) for p in (
        gl.COMBINER_AB_DOT_PRODUCT_NV, gl.COMBINER_CD_DOT_PRODUCT_NV, gl.COMBINER_MUX_SUM_NV,
        gl.COMBINER_SCALE_NV, gl.COMBINER_BIAS_NV, gl.COMBINER_AB_OUTPUT_NV,
        gl.COMBINER_CD_OUTPUT_NV, gl.COMBINER_SUM_OUTPUT_NV)}
    assert out == {gl.COMBINER_AB_DOT_PRODUCT_NV: 0, gl.COMBINER_CD_DOT_PRODUCT_NV: 0,
                   gl.COMBINER_MUX_SUM_NV: 0, gl.COMBINER_SCALE_NV: gl.NONE,
                   gl.COMBINER_BIAS_NV: gl.NONE, gl.COMBINER_AB_OUTPUT_NV: gl.DISCARD_NV,
                   gl.COMBINER_CD_OUTPUT_NV: gl.DISCARD_NV, gl.COMBINER_SUM_OUTPUT_NV: gl.SPARE0_NV}
    for k in (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV):
        np.testing.assert_array_equal(ctx.GetCombinerStageParameterfvNV(stage, k), [0, 0, 0, 0])


def test_final_combiner_initial_state_is_table_6():
    ctx = context(strict=True)
    u = gl.UNSIGNED_IDENTITY_NV
    want = {gl.VARIABLE_A_NV: (gl.FOG, u, gl.ALPHA),
            gl.VARIABLE_B_NV: (gl.SPARE0_PLUS_SECONDARY_COLOR_NV, u, gl.RGB),
            gl.VARIABLE_C_NV: (gl.FOG, u, gl.RGB), gl.VARIABLE_D_NV: (gl.ZERO, u, gl.RGB),
            gl.VARIABLE_E_NV: (gl.ZERO, u, gl.RGB), gl.VARIABLE_F_NV: (gl.ZERO, u, gl.RGB),
            gl.VARIABLE_G_NV: (gl.SPARE0_NV, u, gl.ALPHA)}
    for var, w in want.items():
        got = tuple(int(ctx.GetFinalCombinerInputParameterivNV(var, p)[0]) for p in (IN, MAP, USE))
        assert got == w
        assert ctx.GetFinalCombinerInputParameterfvNV(var, IN)[0] == np.float32(w[0])


def test_new_state_table_initial_values():
    ctx = context(strict=True)
    assert ctx.IsEnabled(gl.REGISTER_COMBINERS_NV) is False
    assert ctx.IsEnabled(gl.PER_STAGE_CONSTANTS_NV) is False
    assert ctx.GetIntegerv(gl.NUM_GENERAL_COMBINERS_NV)[0] == 1
    assert ctx.GetBooleanv(gl.COLOR_SUM_CLAMP_NV)[0]
    np.testing.assert_array_equal(ctx.GetFloatv(gl.CONSTANT_COLOR0_NV), [0, 0, 0, 0])
    np.testing.assert_array_equal(ctx.GetFloatv(gl.CONSTANT_COLOR1_NV), [0, 0, 0, 0])
    # implementation dependent: at least 2; GeForce3/4 have 8
    assert ctx.GetIntegerv(gl.MAX_GENERAL_COMBINERS_NV)[0] == 8


# -- parameters ------------------------------------------------------------------------------

def test_constant_colors_are_clamped_and_integers_convert_as_table_2_6():
    ctx = context(strict=True)
    ctx.CombinerParameterfvNV(gl.CONSTANT_COLOR0_NV, [-0.5, 0.25, 1.5, 1.0])
    np.testing.assert_array_equal(ctx.GetFloatv(gl.CONSTANT_COLOR0_NV), [0, 0.25, 1, 1])
    big = 2 ** 31 - 1
    ctx.CombinerParameterivNV(gl.CONSTANT_COLOR1_NV, [big, 0, -big - 1, big // 2])
    # (2c + 1) / (2^32 - 1), then clamped to [0, 1]
    want = [1.0, 1.0 / 4294967295.0, 0.0, (2.0 * (big // 2) + 1) / 4294967295.0]
    np.testing.assert_allclose(ctx.GetFloatv(gl.CONSTANT_COLOR1_NV), want, rtol=1e-7)


def test_num_general_combiners_range_and_color_sum_clamp():
    ctx = context()
    for bad in (0, 9, -1):
        ctx.CombinerParameteriNV(gl.NUM_GENERAL_COMBINERS_NV, bad)
        assert errors(ctx) == [gl.INVALID_VALUE]
    assert ctx.GetIntegerv(gl.NUM_GENERAL_COMBINERS_NV)[0] == 1
    # 3.8.12.1: only a value greater than MAX is an error (the Errors section says >=)
    ctx.CombinerParameterfNV(gl.NUM_GENERAL_COMBINERS_NV, 8.0)
    assert errors(ctx) == [] and ctx.GetIntegerv(gl.NUM_GENERAL_COMBINERS_NV)[0] == 8
    ctx.CombinerParameteriNV(gl.COLOR_SUM_CLAMP_NV, 0)
    assert not ctx.GetBooleanv(gl.COLOR_SUM_CLAMP_NV)[0]
    ctx.CombinerParameterivNV(gl.COLOR_SUM_CLAMP_NV, [7])
    assert ctx.GetBooleanv(gl.COLOR_SUM_CLAMP_NV)[0]
    # the scalar forms do not take a colour; unknown pnames
    ctx.CombinerParameterfNV(gl.CONSTANT_COLOR0_NV, 1.0)
    ctx.CombinerParameteriNV(gl.FOG, 1)
    assert errors(ctx) == [gl.INVALID_ENUM]


def test_stage_constants_are_clamped_when_specified():
    ctx = context(strict=True)
    ctx.CombinerStageParameterfvNV(gl.COMBINER3_NV, gl.CONSTANT_COLOR1_NV, [1.25, -0.25, 0.5, 2])
    np.testing.assert_array_equal(
        ctx.GetCombinerStageParameterfvNV(gl.COMBINER3_NV, gl.CONSTANT_COLOR1_NV), [1, 0, 0.5, 1])
    np.testing.assert_array_equal(
        ctx.GetCombinerStageParameterfvNV(gl.COMBINER3_NV, gl.CONSTANT_COLOR0_NV), [0, 0, 0, 0])


# -- the errors of the Errors section ------------------------------------------------------------

S0 = gl.COMBINER0_NV
A = gl.VARIABLE_A_NV


@pytest.mark.parametrize("args, code", [
    ((S0, gl.ALPHA, A, gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_OPERATION),
    ((S0, gl.RGB, A, gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, gl.BLUE), gl.INVALID_OPERATION),
    ((S0, gl.RGB, A, gl.FOG, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA), gl.INVALID_OPERATION),
    ((S0, gl.ALPHA, A, gl.FOG, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA), gl.INVALID_OPERATION),
    ((gl.COMBINER0_NV + 8, gl.RGB, A, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.BLUE, A, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.RGB, gl.VARIABLE_E_NV, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.RGB, A, gl.E_TIMES_F_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.RGB, A, gl.TEXTURE4, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.RGB, A, gl.ZERO, gl.RGB, gl.RGB), gl.INVALID_ENUM),
    ((S0, gl.RGB, A, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RED), gl.INVALID_ENUM),
])
def test_combiner_input_errors(args, code):
    ctx = context()
    ctx.CombinerInputNV(*args)
    assert errors(ctx) == [code]
    # the command was ignored (GL 1.4 2.5)
    assert _input(ctx, S0, gl.RGB, A) == (gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    assert _input(ctx, S0, gl.ALPHA, A) == (gl.PRIMARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV,
                                             gl.ALPHA)


def test_combiner_input_accepts_fog_rgb_and_blue_in_the_alpha_portion():
    ctx = context(strict=True)
    ctx.CombinerInputNV(S0, gl.RGB, A, gl.FOG, gl.SIGNED_NEGATE_NV, gl.RGB)
    ctx.CombinerInputNV(S0, gl.ALPHA, gl.VARIABLE_D_NV, gl.FOG, gl.EXPAND_NORMAL_NV, gl.BLUE)
    assert _input(ctx, S0, gl.RGB, A) == (gl.FOG, gl.SIGNED_NEGATE_NV, gl.RGB)
    assert _input(ctx, S0, gl.ALPHA, gl.VARIABLE_D_NV) == (gl.FOG, gl.EXPAND_NORMAL_NV, gl.BLUE)


D, N = gl.DISCARD_NV, gl.NONE


@pytest.mark.parametrize("args, code", [
    ((S0, gl.ALPHA, D, D, gl.SPARE0_NV, N, N, True, False, False), gl.INVALID_VALUE),
    ((S0, gl.ALPHA, D, D, gl.SPARE0_NV, N, N, False, True, False), gl.INVALID_VALUE),
    ((S0, gl.RGB, D, D, gl.SPARE0_NV, gl.SCALE_BY_ONE_HALF_NV, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV,
      False, False, False), gl.INVALID_OPERATION),
    ((S0, gl.RGB, D, D, gl.SPARE0_NV, gl.SCALE_BY_FOUR_NV, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV,
      False, False, False), gl.INVALID_OPERATION),
    ((S0, gl.RGB, gl.SPARE1_NV, gl.SPARE1_NV, D, N, N, False, False, False), gl.INVALID_OPERATION),
    ((S0, gl.RGB, gl.SPARE0_NV, D, gl.SPARE0_NV, N, N, False, False, False), gl.INVALID_OPERATION),
    ((S0, gl.RGB, gl.ZERO, D, D, N, N, False, False, False), gl.INVALID_ENUM),
    ((S0, gl.RGB, gl.CONSTANT_COLOR0_NV, D, D, N, N, False, False, False), gl.INVALID_ENUM),
    ((S0, gl.RGB, D, D, D, gl.SCALE_BY_TWO_NV + 100, N, False, False, False), gl.INVALID_ENUM),
    ((S0, gl.RGB, D, D, D, N, gl.SCALE_BY_TWO_NV, False, False, False), gl.INVALID_ENUM),
])
def test_combiner_output_errors(args, code):
    ctx = context()
    ctx.CombinerOutputNV(*args)
    assert errors(ctx) == [code]
    assert ctx.GetCombinerOutputParameterivNV(S0, args[1], gl.COMBINER_SUM_OUTPUT_NV)[0] == \
        gl.SPARE0_NV


def test_combiner_output_legal_forms_and_queries():
    ctx = context(strict=True)
    # several DISCARD_NV are legal; dot products may be summed (rev 1.6); -0.5 bias with x2
    ctx.CombinerOutputNV(gl.COMBINER2_NV, gl.RGB, gl.TEXTURE1_ARB, D, gl.PRIMARY_COLOR_NV,
                         gl.SCALE_BY_TWO_NV, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV, True, True, True)
    q = {p: ctx.GetCombinerOutputParameterfvNV(gl.COMBINER2_NV, gl.RGB, p)[0] for p in (
        gl.COMBINER_AB_OUTPUT_NV, gl.COMBINER_CD_OUTPUT_NV, gl.COMBINER_SUM_OUTPUT_NV,
        gl.COMBINER_SCALE_NV, gl.COMBINER_BIAS_NV, gl.COMBINER_AB_DOT_PRODUCT_NV,
        gl.COMBINER_CD_DOT_PRODUCT_NV, gl.COMBINER_MUX_SUM_NV)}
    assert q == {gl.COMBINER_AB_OUTPUT_NV: gl.TEXTURE1, gl.COMBINER_CD_OUTPUT_NV: D,
                 gl.COMBINER_SUM_OUTPUT_NV: gl.PRIMARY_COLOR_NV,
                 gl.COMBINER_SCALE_NV: gl.SCALE_BY_TWO_NV,
                 gl.COMBINER_BIAS_NV: gl.BIAS_BY_NEGATIVE_ONE_HALF_NV,
                 gl.COMBINER_AB_DOT_PRODUCT_NV: 1, gl.COMBINER_CD_DOT_PRODUCT_NV: 1,
                 gl.COMBINER_MUX_SUM_NV: 1}
    ctx.CombinerOutputNV(gl.COMBINER2_NV, gl.ALPHA, D, D, D, N, N, False, False, False)


@pytest.mark.parametrize("args, code", [
    ((gl.VARIABLE_E_NV, gl.E_TIMES_F_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_OPERATION),
    ((gl.VARIABLE_F_NV, gl.SPARE0_PLUS_SECONDARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB),
     gl.INVALID_OPERATION),
    ((gl.VARIABLE_G_NV, gl.E_TIMES_F_NV, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA), gl.INVALID_OPERATION),
    ((gl.VARIABLE_A_NV, gl.SPARE0_PLUS_SECONDARY_COLOR_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB),
     gl.INVALID_OPERATION),
    ((gl.VARIABLE_G_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_OPERATION),
    ((gl.VARIABLE_B_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.BLUE), gl.INVALID_OPERATION),
    ((gl.VARIABLE_B_NV, gl.E_TIMES_F_NV, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA), gl.INVALID_OPERATION),
    ((gl.VARIABLE_B_NV, gl.SPARE0_NV, gl.SIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((gl.VARIABLE_B_NV, gl.DISCARD_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
    ((gl.COMBINER0_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB), gl.INVALID_ENUM),
])
def test_final_combiner_input_errors(args, code):
    ctx = context()
    ctx.FinalCombinerInputNV(*args)
    assert errors(ctx) == [code]
    assert ctx.GetFinalCombinerInputParameterivNV(args[0] if args[0] != gl.COMBINER0_NV
                                                   else gl.VARIABLE_B_NV, IN)[0] in (
        gl.FOG, gl.SPARE0_PLUS_SECONDARY_COLOR_NV, gl.ZERO, gl.SPARE0_NV)


def test_final_combiner_g_takes_blue_and_fog_alpha():
    ctx = context(strict=True)
    ctx.FinalCombinerInputNV(gl.VARIABLE_G_NV, gl.TEXTURE2_ARB, gl.UNSIGNED_INVERT_NV, gl.BLUE)
    ctx.FinalCombinerInputNV(gl.VARIABLE_E_NV, gl.FOG, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA)
    assert int(ctx.GetFinalCombinerInputParameterivNV(gl.VARIABLE_G_NV, USE)[0]) == gl.BLUE


def test_query_errors():
    ctx = context()
    assert ctx.GetCombinerInputParameterivNV(S0, gl.RGB, A, gl.COMBINER_SCALE_NV) is None
    assert ctx.GetCombinerOutputParameterivNV(S0, gl.RGB, gl.COMBINER_INPUT_NV) is None
    assert ctx.GetFinalCombinerInputParameterfvNV(gl.VARIABLE_A_NV, gl.COMBINER_BIAS_NV) is None
    assert ctx.GetCombinerStageParameterfvNV(S0, gl.FOG) is None
    assert errors(ctx) == [gl.INVALID_ENUM]


def test_commands_between_begin_and_end_are_invalid_operation():
    ctx = context()
    ctx.Begin(gl.TRIANGLES)
    ctx.CombinerParameteriNV(gl.NUM_GENERAL_COMBINERS_NV, 2)
    ctx.End()
    assert errors(ctx) == [gl.INVALID_OPERATION]
    assert ctx.GetIntegerv(gl.NUM_GENERAL_COMBINERS_NV)[0] == 1


# -- what a draw computes -----------------------------------------------------------------

def test_initial_state_is_gl_color_sum_and_fog():
    """The default configuration (RC Tables .5, .6): spare0 = cpri, then the final combiner
    computes min(f (spare0 + csec) + (1 - f) Cf, 1) with f = 1 while fog is disabled."""
    ctx = context(strict=True)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    quad(ctx, color=(0.25, 0.5, 0.125, 0.75), secondary=(0.5, 0.25, 0.0))
    np.testing.assert_array_equal(pixels(ctx), np.broadcast_to([0.75, 0.75, 0.125, 0.75],
                                                               (6, 6, 4)))
    # LINEAR fog with c = 0.25 between 0 and 1: f = 0.75, fog colour (1, 0, 0)
    ctx.Fogi(gl.FOG_MODE, gl.LINEAR)
    ctx.Fogf(gl.FOG_START, 0.0)
    ctx.Fogf(gl.FOG_END, 1.0)
    ctx.Fogfv(gl.FOG_COLOR, [1.0, 0.0, 0.0, 1.0])
    ctx.Fogi(gl.FOG_COORDINATE_SOURCE, gl.FOG_COORDINATE)
    ctx.Enable(gl.FOG)
    quad(ctx, color=(0.25, 0.5, 0.125, 0.75), secondary=(0.5, 0.25, 0.0), fog_coord=0.25)
    want = [0.75 * 0.75 + 0.25, 0.75 * 0.75, 0.75 * 0.125, 0.75]
    np.testing.assert_array_equal(pixels(ctx), np.broadcast_to(want, (6, 6, 4)))


def test_general_combiner_dot_product_of_expanded_texture_and_color():
    """spare0 = expand(tex0) . expand(col0) (scale 2), read as D of the final combiner; the
    texture is a conventional lookup of unit 0 (texture shaders off)."""
    ctx = context(strict=True)
    k = np.array([204, 51, 153, 255]) / 255.0          # exact RGBA8 texels
    texture_2d(ctx, 0, np.broadcast_to(k, (1, 1, 4)))
    ctx.Enable(gl.TEXTURE_2D)
    ctx.CombinerInputNV(S0, gl.RGB, A, gl.TEXTURE0_ARB, gl.EXPAND_NORMAL_NV, gl.RGB)
    ctx.CombinerInputNV(S0, gl.RGB, gl.VARIABLE_B_NV, gl.PRIMARY_COLOR_NV, gl.EXPAND_NORMAL_NV,
                        gl.RGB)
    ctx.CombinerOutputNV(S0, gl.RGB, gl.SPARE0_NV, D, D, gl.SCALE_BY_TWO_NV, N, True, False,
                         False)
    ctx.FinalCombinerInputNV(gl.VARIABLE_A_NV, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_B_NV, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_C_NV, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_D_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_G_NV, gl.TEXTURE0_ARB, gl.UNSIGNED_INVERT_NV, gl.BLUE)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    col = np.array([0.75, 0.5, 0.625, 1.0])
    quad(ctx, color=col)
    e_t, e_c = 2 * k[:3] - 1, 2 * col[:3] - 1
    dot = min(max(2 * float(e_t @ e_c), -1.0), 1.0)
    want = [max(dot, 0.0)] * 3 + [1 - k[2]]            # final mappings clamp negatives to 0
    np.testing.assert_allclose(pixels(ctx)[0, 0], want, atol=2e-7)


def test_texture_registers_use_table_2_alpha_is_0_0_0_a():
    ctx = context(strict=True)
    texture_2d(ctx, 1, np.full((1, 1, 1), 102 / 255.0), internal=gl.ALPHA8, fmt=gl.ALPHA)
    ctx.ActiveTexture(gl.TEXTURE1)
    ctx.Enable(gl.TEXTURE_2D)
    ctx.ActiveTexture(gl.TEXTURE0)
    for var in (gl.VARIABLE_A_NV, gl.VARIABLE_B_NV, gl.VARIABLE_C_NV):
        ctx.FinalCombinerInputNV(var, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_D_NV, gl.TEXTURE1_ARB, gl.UNSIGNED_INVERT_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_G_NV, gl.TEXTURE1_ARB, gl.UNSIGNED_IDENTITY_NV, gl.ALPHA)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    quad(ctx)
    np.testing.assert_allclose(pixels(ctx)[2, 3], [1, 1, 1, 102 / 255.0], atol=1e-7)


def test_per_stage_constants_are_read_by_their_stage_only():
    """RC2: with PER_STAGE_CONSTANTS_NV stage # reads s#ccc0, the final combiner gccc0."""
    ctx = context(strict=True)
    ctx.CombinerParameteriNV(gl.NUM_GENERAL_COMBINERS_NV, 2)
    ctx.CombinerParameterfvNV(gl.CONSTANT_COLOR0_NV, [0.5, 0.5, 0.5, 0.5])
    ctx.CombinerStageParameterfvNV(gl.COMBINER0_NV, gl.CONSTANT_COLOR0_NV, [0.25, 0, 0, 0])
    ctx.CombinerStageParameterfvNV(gl.COMBINER1_NV, gl.CONSTANT_COLOR0_NV, [0, 0.125, 0, 0])
    for s, out in ((gl.COMBINER0_NV, gl.SPARE0_NV), (gl.COMBINER1_NV, gl.SPARE1_NV)):
        ctx.CombinerInputNV(s, gl.RGB, A, gl.CONSTANT_COLOR0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
        ctx.CombinerOutputNV(s, gl.RGB, out, D, D, N, N, False, False, False)
    ctx.FinalCombinerInputNV(gl.VARIABLE_A_NV, gl.CONSTANT_COLOR0_NV, gl.UNSIGNED_IDENTITY_NV,
                             gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_B_NV, gl.SPARE0_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_C_NV, gl.SPARE1_NV, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_D_NV, gl.ZERO, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    quad(ctx)
    # without per-stage constants both stages read gccc0 = 0.5
    assert pixels(ctx)[0, 0, 0] == pytest.approx(0.5)
    ctx.Enable(gl.PER_STAGE_CONSTANTS_NV)
    quad(ctx)
    # lerp(0.5, spare0 = (0.25, 0, 0), spare1 = (0, 0.125, 0))
    np.testing.assert_array_equal(pixels(ctx)[0, 0, :3], [0.125, 0.0625, 0.0])


def test_built_configuration_is_cached_until_a_call_changes_it():
    ctx = context(strict=True)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    a = ctx.active_fragment_shader()
    assert ctx.active_fragment_shader() is a
    quad(ctx)
    assert ctx.active_fragment_shader() is a
    ctx.CombinerParameteriNV(gl.COLOR_SUM_CLAMP_NV, 0)
    b = ctx.active_fragment_shader()
    assert b is not a and b.rc.program.final.color_sum_clamp is False
    ctx.Enable(gl.PER_STAGE_CONSTANTS_NV)
    assert ctx.active_fragment_shader() is not b


def test_a_plugged_object_wins_over_the_state():
    from gpuemu import rc
    ctx = context(strict=True)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    obj = rc.assemble("!!RC1.0 out.rgb = col0; out.a = col0;")
    ctx.set_fragment_shader(obj, when=gl.REGISTER_COMBINERS_NV)
    assert ctx.active_fragment_shader() is obj
    ctx.set_fragment_shader(None, when=gl.REGISTER_COMBINERS_NV)
    assert ctx.active_fragment_shader() is not obj


# -- the text road ------------------------------------------------------------------------------

def test_nvparse_issues_the_calls_of_the_text():
    text = ("!!RC1.0\nconst0 = (0.5, 0.25, 1, 1);\n"
            "{ rgb { spare0 = expand(tex0) . expand(col0); scale_by_two(); }\n"
            "  alpha { spare1 = -tex1.b * const0.a; } }\n"
            "{ const1 = (0, 0.5, 0, 1);\n"
            "  rgb { discard = tex0 * col0; discard = tex1 * const1; spare1 = mux(); } }\n"
            "final_product = spare0 * col1; clamp_color_sum();\n"
            "out.rgb = lerp(tex0.a, final_product, color_sum) + zero; out.a = spare1.a;\n")
    ctx = context(strict=True)
    nvparse(ctx, text)
    assert ctx.GetIntegerv(gl.NUM_GENERAL_COMBINERS_NV)[0] == 2
    assert _input(ctx, S0, gl.RGB, A) == (gl.TEXTURE0, gl.EXPAND_NORMAL_NV, gl.RGB)
    assert _input(ctx, S0, gl.ALPHA, A) == (gl.TEXTURE1, gl.SIGNED_NEGATE_NV, gl.BLUE)
    assert ctx.GetCombinerOutputParameterivNV(S0, gl.RGB, gl.COMBINER_AB_DOT_PRODUCT_NV)[0] == 1
    assert ctx.GetCombinerOutputParameterivNV(gl.COMBINER1_NV, gl.RGB,
                                              gl.COMBINER_MUX_SUM_NV)[0] == 1
    assert ctx.IsEnabled(gl.PER_STAGE_CONSTANTS_NV)
    # nvparse's SetUnusedLocalConsts: stage 0 defines no const1 and gets the global one
    np.testing.assert_array_equal(ctx.GetCombinerStageParameterfvNV(S0, gl.CONSTANT_COLOR1_NV),
                                  [0, 0, 0, 0])
    np.testing.assert_array_equal(ctx.GetCombinerStageParameterfvNV(S0, gl.CONSTANT_COLOR0_NV),
                                  [0.5, 0.25, 1, 1])
    np.testing.assert_array_equal(
        ctx.GetCombinerStageParameterfvNV(gl.COMBINER1_NV, gl.CONSTANT_COLOR1_NV), [0, 0.5, 0, 1])
    assert ctx.GetFinalCombinerInputParameterivNV(gl.VARIABLE_B_NV, IN)[0] == gl.E_TIMES_F_NV
    assert ctx.GetBooleanv(gl.COLOR_SUM_CLAMP_NV)[0]
    # the state's IR is the text's (constants aside, which the text states differently)
    from gpuemu import rc
    assert ctx.register_combiners_program().final == rc.parse(text).final
    assert ctx.register_combiners_program().stages[0].rgb == rc.parse(text).stages[0].rgb


def test_nvparse_text_without_clamp_color_sum_sets_it_false():
    """nvparse sets COLOR_SUM_CLAMP_NV from the text (FALSE unless clamp_color_sum(); GL's
    initial value is TRUE)."""
    ctx = context(strict=True)
    nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.rc"))
    assert not ctx.GetBooleanv(gl.COLOR_SUM_CLAMP_NV)[0]
    assert not ctx.IsEnabled(gl.PER_STAGE_CONSTANTS_NV)


def test_call_listing_is_c():
    calls = calls_of(programs.read("weiler2002/cellproj_geforce3.rc"))
    assert str(calls[0]) == "glCombinerParameteriNV(GL_NUM_GENERAL_COMBINERS_NV, 1);"
    assert "glFinalCombinerInputNV(GL_VARIABLE_D_NV, GL_TEXTURE3_ARB, GL_UNSIGNED_IDENTITY_NV, " \
           "GL_RGB);" in [str(c) for c in calls]
    assert calls[0].python() == "ctx.CombinerParameteriNV(gl.NUM_GENERAL_COMBINERS_NV, 1)"


def _fog_scene(engine):
    """Texture shaders feeding the combiners, whose final combiner applies fog itself:
    out.rgb = lerp(FOG.a, tex0, FOG.rgb), out.a = tex0.a."""
    ctx = context(strict=True, engine=engine)
    k = np.array([204, 102, 51, 255]) / 255.0
    texture_2d(ctx, 0, np.broadcast_to(k, (2, 2, 4)))
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    ctx.FinalCombinerInputNV(gl.VARIABLE_B_NV, gl.TEXTURE0_ARB, gl.UNSIGNED_IDENTITY_NV, gl.RGB)
    ctx.FinalCombinerInputNV(gl.VARIABLE_G_NV, gl.TEXTURE0_ARB, gl.UNSIGNED_IDENTITY_NV,
                             gl.ALPHA)
    ctx.Fogi(gl.FOG_MODE, gl.LINEAR)
    ctx.Fogi(gl.FOG_COORDINATE_SOURCE, gl.FOG_COORDINATE)
    ctx.Fogfv(gl.FOG_COLOR, [0.0, 1.0, 0.5, 1.0])
    ctx.Enable(gl.FOG)
    ctx.Enable(gl.TEXTURE_SHADER_NV)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    quad(ctx, fog_coord=0.25)
    return ctx, k


@pytest.mark.parametrize("engine", ["numpy", "numba", "fused"])
def test_texture_shader_feeds_combiners_that_read_the_fog_register(engine):
    ctx, k = _fog_scene(engine)
    f = 0.75                                 # LINEAR fog, c = 0.25 in [0, 1]
    want = [f * k[0] + (1 - f) * 0.0, f * k[1] + (1 - f) * 1.0, f * k[2] + (1 - f) * 0.5, 1.0]
    np.testing.assert_allclose(pixels(ctx)[3, 2], want, atol=2e-7)
    # the fused engine's lane has no FOG register: the staged kernels ran
    assert ctx.last_draw.engine == ("numpy" if engine == "numpy" else "numba")
    assert pixels(ctx).tobytes() == pixels(_fog_scene("numpy")[0]).tobytes()


@pytest.mark.parametrize("engine", ["numba", "fused"])
def test_call_built_combiners_run_the_same_bits_in_every_engine(engine):
    def scene(e):
        ctx = context(strict=True, engine=e)
        nvparse(ctx, "!!RC1.0\n{ rgb { spare0 = expand(col0) . expand(col1); "
                     "scale_by_two(); } }\nout.rgb = spare0 * col0; out.a = col0.a;\n")
        ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.PASS_THROUGH_NV)
        ctx.Enable(gl.TEXTURE_SHADER_NV)
        ctx.Enable(gl.REGISTER_COMBINERS_NV)
        ctx.combiner_precision = "hardware"
        quad(ctx, color=(0.9, 0.3, 0.6, 0.7), secondary=(0.2, 0.8, 0.4))
        return ctx
    ctx = scene(engine)
    assert ctx.last_draw.engine == engine
    assert pixels(ctx).tobytes() == pixels(scene("numpy")).tobytes()
