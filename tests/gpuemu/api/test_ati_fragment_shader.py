"""ATI_fragment_shader's entry points (object management, the Begin/End rules, pass and pair
counts, every error of its Errors section), the spec's sample shader ported call for call,
constant scoping, and ATI_text_fragment_shader's TEXT_FRAGMENT_SHADER_ATI program objects."""
import numpy as np
import pytest

from gpuemu import afs, gl, programs
from gpuemu.errors import GLError
from gpuemu.api import calls_of, nvparse

from ._scene import context, errors, pixels, quad, texture_2d

R = [gl.REG_0_ATI + k for k in range(6)]
C = [gl.CON_0_ATI + k for k in range(8)]
N = gl.NONE
STR = gl.SWIZZLE_STR_ATI


def _begin(ctx):
    sid = ctx.GenFragmentShadersATI(1)
    ctx.BindFragmentShaderATI(sid)
    ctx.BeginFragmentShaderATI()
    return sid


# -- object management ------------------------------------------------------------------------

def test_gen_fragment_shaders_returns_contiguous_unused_names():
    ctx = context()
    a = ctx.GenFragmentShadersATI(3)
    b = ctx.GenFragmentShadersATI(2)
    assert a >= 1 and b >= a + 3
    ctx.BindFragmentShaderATI(b + 10)
    c = ctx.GenFragmentShadersATI(20)
    assert not set(range(c, c + 20)) & {*range(a, a + 3), b, b + 1, b + 10}
    assert ctx.GenFragmentShadersATI(0) == 0
    assert errors(ctx) == [gl.INVALID_VALUE]


def test_delete_ignores_the_default_and_unknown_names_and_unbinds():
    ctx = context()
    s = ctx.GenFragmentShadersATI(1)
    ctx.BindFragmentShaderATI(s)
    ctx.DeleteFragmentShaderATI(0)
    ctx.DeleteFragmentShaderATI(12345)
    assert errors(ctx) == []
    ctx.DeleteFragmentShaderATI(s)
    assert ctx.fragment_shader_binding_ati == 0 and not ctx.IsFragmentShaderATI(s)


@pytest.mark.parametrize("call", [
    lambda c: c.GenFragmentShadersATI(1), lambda c: c.BindFragmentShaderATI(2),
    lambda c: c.DeleteFragmentShaderATI(1), lambda c: c.BeginFragmentShaderATI()])
def test_object_commands_inside_a_definition_are_invalid_operation(call):
    ctx = context()
    sid = _begin(ctx)
    assert call(ctx) in (None, 0)
    assert errors(ctx) == [gl.INVALID_OPERATION]
    assert ctx.fragment_shader_binding_ati == sid and ctx.IsFragmentShaderATI(sid)


@pytest.mark.parametrize("call", [
    lambda c: c.EndFragmentShaderATI(), lambda c: c.PassTexCoordATI(R[0], gl.TEXTURE0, STR),
    lambda c: c.SampleMapATI(R[0], gl.TEXTURE0, STR),
    lambda c: c.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], N, N),
    lambda c: c.ColorFragmentOp2ATI(gl.ADD_ATI, R[0], N, N, R[1], N, N, R[2], N, N),
    lambda c: c.ColorFragmentOp3ATI(gl.MAD_ATI, R[0], N, N, R[1], N, N, R[2], N, N, R[3], N, N),
    lambda c: c.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, R[1], N, N),
    lambda c: c.AlphaFragmentOp2ATI(gl.ADD_ATI, R[0], N, R[1], N, N, R[2], N, N),
    lambda c: c.AlphaFragmentOp3ATI(gl.MAD_ATI, R[0], N, R[1], N, N, R[2], N, N, R[3], N, N)])
def test_definition_commands_outside_a_definition_are_invalid_operation(call):
    ctx = context()
    call(ctx)
    assert errors(ctx) == [gl.INVALID_OPERATION]


def test_deprecated_queries_have_their_fixed_values():
    ctx = context(strict=True)
    want = {gl.NUM_FRAGMENT_REGISTERS_ATI: 6, gl.NUM_FRAGMENT_CONSTANTS_ATI: 8,
            gl.NUM_PASSES_ATI: 2, gl.NUM_INSTRUCTIONS_PER_PASS_ATI: 8,
            gl.NUM_INSTRUCTIONS_TOTAL_ATI: 16, gl.NUM_INPUT_INTERPOLATOR_COMPONENTS_ATI: 3,
            gl.NUM_LOOPBACK_COMPONENTS_ATI: 3}
    for p, v in want.items():
        assert ctx.GetIntegerv(p)[0] == v
    assert ctx.GetBooleanv(gl.COLOR_ALPHA_PAIRING_ATI)[0]
    assert not ctx.IsEnabled(gl.FRAGMENT_SHADER_ATI)


# -- the errors of a definition ----------------------------------------------------------------

def _expect(ctx, code):
    assert errors(ctx) == ([] if code is None else [code])


def test_routing_errors():
    ctx = context()
    _begin(ctx)
    ctx.PassTexCoordATI(R[1], R[2], STR)              # a register in the first pass
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.PassTexCoordATI(gl.REG_6_ATI, gl.TEXTURE0, STR)   # the Radeon 8500 has 6 registers
    _expect(ctx, gl.INVALID_ENUM)
    ctx.SampleMapATI(R[0], gl.TEXTURE6, STR)          # the Radeon 8500 has 6 units
    _expect(ctx, gl.INVALID_ENUM)
    ctx.SampleMapATI(R[0], gl.TEXTURE0, gl.SWIZZLE_STRQ_ATI)
    _expect(ctx, gl.INVALID_ENUM)
    ctx.SampleMapATI(R[0], gl.TEXTURE0, STR)
    ctx.PassTexCoordATI(R[0], gl.TEXTURE1, STR)       # the same dst twice in a pass
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.PassTexCoordATI(R[1], gl.TEXTURE0, gl.SWIZZLE_STR_DR_ATI)   # another swizzle, same pass
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.PassTexCoordATI(R[1], gl.TEXTURE0, STR)       # the same swizzle is fine
    _expect(ctx, None)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[2], N, N, R[0], N, N)
    ctx.PassTexCoordATI(R[3], R[3], gl.SWIZZLE_STQ_ATI)   # second pass: a register with STQ
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.PassTexCoordATI(R[3], gl.TEXTURE0, gl.SWIZZLE_STQ_ATI)   # t0 drew on STR before
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.PassTexCoordATI(R[3], gl.TEXTURE0, gl.SWIZZLE_STR_DR_ATI)  # another projection: fine
    ctx.PassTexCoordATI(R[2], R[2], STR)
    _expect(ctx, None)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[2], N, N)
    ctx.SampleMapATI(R[4], gl.TEXTURE2, STR)          # two passes already specified
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.EndFragmentShaderATI()
    _expect(ctx, None)


def test_eight_pairs_per_pass():
    ctx = context()
    _begin(ctx)
    for _ in range(8):
        ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], N, N)
        ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, R[1], N, N)   # completes the pair
    _expect(ctx, None)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, R[1], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    # the second pass has its own eight
    ctx.PassTexCoordATI(R[1], R[1], STR)
    ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, R[1], N, N)
    _expect(ctx, None)
    ctx.EndFragmentShaderATI()
    _expect(ctx, None)
    prog = ctx.fragment_shaders_ati[ctx.fragment_shader_binding_ati].definition.program()
    assert [len(p.pairs) for p in prog.passes] == [8, 1]


def test_instruction_errors():
    ctx = context()
    _begin(ctx)
    SEC = gl.SECONDARY_INTERPOLATOR_ATI
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, R[0], N, N, SEC, gl.ALPHA, N, R[1], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.AlphaFragmentOp2ATI(gl.MUL_ATI, R[0], N, SEC, N, N, R[1], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.ColorFragmentOp2ATI(gl.DOT4_ATI, R[0], N, N, SEC, N, N, R[1], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, R[0], N, N, SEC, gl.BLUE, N, R[1], N, N)
    ctx.AlphaFragmentOp2ATI(gl.MUL_ATI, R[0], N, SEC, gl.GREEN, N, R[1], N, N)
    _expect(ctx, None)
    ctx.ColorFragmentOp3ATI(gl.MAD_ATI, R[0], N, N, C[0], N, N, C[1], N, N, C[2], N, N)
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.AlphaFragmentOp3ATI(gl.LERP_ATI, R[0], N, C[0], N, N, C[1], N, N, C[0], N, N)
    _expect(ctx, None)                                  # two different constants
    ctx.AlphaFragmentOp2ATI(gl.DOT3_ATI, R[0], N, R[1], N, N, R[2], N, N)   # no DOT3 before
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.ColorFragmentOp2ATI(gl.DOT3_ATI, R[0], N, N, R[1], N, N, R[2], N, N)
    ctx.AlphaFragmentOp2ATI(gl.DOT4_ATI, R[0], N, R[1], N, N, R[2], N, N)   # not matching
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.AlphaFragmentOp2ATI(gl.DOT3_ATI, R[3], N, R[1], N, N, R[2], N, N)
    _expect(ctx, None)
    ctx.ColorFragmentOp2ATI(gl.DOT4_ATI, R[0], N, N, R[1], N, N, R[2], N, N)
    ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, R[1], N, N)   # only DOT4 after a DOT4
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[1], N, N, R[1], N, N)   # or another colour op
    _expect(ctx, None)
    for call in (
        lambda: ctx.ColorFragmentOp1ATI(gl.ADD_ATI, R[0], N, N, R[1], N, N),   # op of arity 2
        lambda: ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N,
                                        gl.X2_BIT_ATI | gl.HALF_BIT_ATI, R[1], N, N),
        lambda: ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], 8, N, R[1], N, N),
        lambda: ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, gl.TEXTURE0, N, N),
        lambda: ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], gl.RGB, N),
        lambda: ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], N, 16),
        lambda: ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, gl.CON_0_ATI, N, R[1], N, N)):
        call()
        _expect(ctx, gl.INVALID_ENUM)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, gl.X8_BIT_ATI | gl.SATURATE_BIT_ATI, R[1],
                            N, N)
    _expect(ctx, None)


def test_end_refuses_colours_in_the_first_pass_and_closes_the_definition():
    ctx = context()
    sid = _begin(ctx)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[1], N, N, gl.PRIMARY_COLOR_ARB, N, N)
    ctx.PassTexCoordATI(R[1], R[1], STR)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, R[1], N, N)
    _expect(ctx, None)
    ctx.EndFragmentShaderATI()
    _expect(ctx, gl.INVALID_OPERATION)
    ctx.EndFragmentShaderATI()                     # the pair was closed anyway
    _expect(ctx, gl.INVALID_OPERATION)
    assert ctx.fragment_shaders_ati[sid].definition is None


def test_drawing_with_an_invalid_shader_draws_nothing():
    ctx = context()
    ctx.ClearColor(0.5, 0.5, 0.5, 0.5)
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    quad(ctx, color=(1, 0, 0, 1))                   # the default shader was never defined
    assert errors(ctx) == [gl.INVALID_OPERATION]
    _begin(ctx)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, gl.PRIMARY_COLOR_ARB, N, N)
    quad(ctx, color=(1, 0, 0, 1))                   # being defined
    assert errors(ctx) == [gl.INVALID_OPERATION]
    np.testing.assert_array_equal(pixels(ctx), 0.5)
    ctx.EndFragmentShaderATI()
    quad(ctx, color=(1, 0, 0, 1))
    assert errors(ctx) == []
    # the colour op wrote r0.rgb; r0.a is undefined at the start (0 here)
    np.testing.assert_array_equal(pixels(ctx)[0, 0], [1, 0, 0, 0])


def test_constants_set_inside_a_definition_belong_to_the_shader():
    """Outside a definition SetFragmentShaderConstantATI sets the global value; a shader that
    sets the constant itself overrides it when bound (AFS 3.8.11)."""
    ctx = context(strict=True)
    ctx.SetFragmentShaderConstantATI(C[2], [0.25, 0.5, 0.75, 1.0])
    own = _begin(ctx)
    ctx.SetFragmentShaderConstantATI(C[2], [1.0, 0.0, -3.0, 0.5])     # clamped to [0, 1]
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, C[2], N, N)
    ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, C[2], N, N)
    ctx.EndFragmentShaderATI()
    glob = _begin(ctx)
    ctx.ColorFragmentOp1ATI(gl.MOV_ATI, R[0], N, N, C[2], N, N)
    ctx.AlphaFragmentOp1ATI(gl.MOV_ATI, R[0], N, C[2], N, N)
    ctx.EndFragmentShaderATI()
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    quad(ctx)
    np.testing.assert_array_equal(pixels(ctx)[2, 2], [0.25, 0.5, 0.75, 1.0])
    ctx.SetFragmentShaderConstantATI(C[2], [0.125, 0.0, 0.0, 1.0])
    quad(ctx)
    np.testing.assert_array_equal(pixels(ctx)[2, 2], [0.125, 0.0, 0.0, 1.0])
    ctx.BindFragmentShaderATI(own)
    quad(ctx)
    np.testing.assert_array_equal(pixels(ctx)[2, 2], [1.0, 0.0, 0.0, 0.5])
    assert glob != own


# -- the sample shader of the specification, call for call ------------------------------------

def chrome_calls(ctx):
    """ATI_fragment_shader "Sample Usage" (rev 1.8), ported call for call."""
    shadername = ctx.GenFragmentShadersATI(1)
    ctx.BindFragmentShaderATI(shadername)
    ctx.BeginFragmentShaderATI()
    # Pass 1
    ctx.PassTexCoordATI(gl.REG_1_ATI, gl.TEXTURE1_ARB, gl.SWIZZLE_STR_ATI)  # N
    ctx.PassTexCoordATI(gl.REG_2_ATI, gl.TEXTURE2_ARB, gl.SWIZZLE_STR_ATI)  # light to vertex
    ctx.PassTexCoordATI(gl.REG_3_ATI, gl.TEXTURE3_ARB, gl.SWIZZLE_STR_ATI)  # H
    ctx.SampleMapATI(gl.REG_4_ATI, gl.TEXTURE4_ARB, gl.SWIZZLE_STR_ATI)     # L
    # reg4 = N.L
    ctx.ColorFragmentOp2ATI(gl.DOT3_ATI, gl.REG_4_ATI, gl.NONE, gl.NONE,
                            gl.REG_1_ATI, gl.NONE, gl.NONE,
                            gl.REG_4_ATI, gl.NONE, gl.X2_BIT_ATI | gl.BIAS_BIT_ATI)
    # reg1 = N.H
    ctx.ColorFragmentOp2ATI(gl.DOT3_ATI, gl.REG_1_ATI, gl.NONE, gl.NONE,
                            gl.REG_1_ATI, gl.NONE, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE)
    # reg1(green) = H.H (aka |H|^2)
    ctx.ColorFragmentOp2ATI(gl.DOT3_ATI, gl.REG_1_ATI, gl.GREEN_BIT_ATI, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE)
    # reg2 = |light to vertex|^2
    ctx.ColorFragmentOp2ATI(gl.DOT3_ATI, gl.REG_2_ATI, gl.NONE, gl.NONE,
                            gl.REG_2_ATI, gl.NONE, gl.NONE,
                            gl.REG_2_ATI, gl.NONE, gl.NONE)
    # Pass 2
    ctx.SampleMapATI(gl.REG_0_ATI, gl.TEXTURE5_ARB, gl.SWIZZLE_STR_ATI)  # environment map
    ctx.SampleMapATI(gl.REG_2_ATI, gl.REG_2_ATI, gl.SWIZZLE_STR_ATI)     # attenuation map
    ctx.SampleMapATI(gl.REG_3_ATI, gl.REG_1_ATI, gl.SWIZZLE_STR_ATI)     # (N.H)^256 map
    ctx.PassTexCoordATI(gl.REG_4_ATI, gl.REG_4_ATI, gl.SWIZZLE_STR_ATI)  # pass N.L through
    # reg3 = (N.H)^256 * (N.L)
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, gl.REG_3_ATI, gl.NONE, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE,
                            gl.REG_4_ATI, gl.NONE, gl.NONE)
    # reg3 = specular * environment map
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, gl.REG_3_ATI, gl.NONE, gl.NONE,
                            gl.REG_0_ATI, gl.NONE, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE)
    # reg4 = diffuse * environment map
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, gl.REG_4_ATI, gl.NONE, gl.NONE,
                            gl.REG_0_ATI, gl.NONE, gl.NONE,
                            gl.REG_4_ATI, gl.NONE, gl.NONE)
    # reg0 = (specular * environment map) + (diffuse * environment map)
    ctx.ColorFragmentOp2ATI(gl.ADD_ATI, gl.REG_0_ATI, gl.NONE, gl.NONE,
                            gl.REG_3_ATI, gl.NONE, gl.NONE,
                            gl.REG_4_ATI, gl.NONE, gl.NONE)
    # apply point light attenuation
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, gl.REG_0_ATI, gl.NONE, gl.SATURATE_BIT_ATI,
                            gl.REG_0_ATI, gl.NONE, gl.NONE,
                            gl.REG_2_ATI, gl.RED, gl.NONE)
    ctx.EndFragmentShaderATI()
    return shadername


CHROME_TEXT = """!!ATIfs1.0
StartPrelimPass;
    PassTexCoord r1, t1.str;
    PassTexCoord r2, t2.str;
    PassTexCoord r3, t3.str;
    SampleMap r4, t4.str;
    DOT3 r4.rgb, r1, r4.2x.bias;
    DOT3 r1.rgb, r1, r3;
    DOT3 r1.g, r3, r3;
    DOT3 r2.rgb, r2, r2;
EndPass;
StartOutputPass;
    SampleMap r0, t5.str;
    SampleMap r2, r2.str;
    SampleMap r3, r1.str;
    PassTexCoord r4, r4.str;
    MUL r3.rgb, r3, r4;
    MUL r3.rgb, r0, r3;
    MUL r4.rgb, r0, r4;
    ADD r0.rgb, r3, r4;
    MUL r0.rgb.sat, r0, r2.r;
EndPass;
"""


def _chrome_scene(ctx):
    rng = np.random.default_rng(7)
    for u in range(6):
        texture_2d(ctx, u, rng.integers(0, 256, (4, 4, 4)) / 255.0)
    n = 6
    tc = {u: np.c_[rng.uniform(-0.2, 1.2, (n, 3)), np.ones(n)] for u in range(6)}
    quad(ctx, color=(0.5, 0.5, 0.5, 1), texcoord=tc)
    return pixels(ctx)


def test_the_specs_sample_shader_is_its_text_and_draws_as_it():
    ctx = context(strict=True)
    sid = chrome_calls(ctx)
    prog = ctx.fragment_shaders_ati[sid].definition.program()
    assert prog == afs.parse(CHROME_TEXT)
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    by_calls = _chrome_scene(ctx)
    other = context(strict=True)
    pid = int(other.GenProgramsARB(1)[0])
    other.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, pid)
    other.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB,
                           len(CHROME_TEXT), CHROME_TEXT)
    other.Enable(gl.TEXT_FRAGMENT_SHADER_ATI)
    by_text = _chrome_scene(other)
    assert by_calls.tobytes() == by_text.tobytes()
    assert by_calls[..., :3].max() > 0                  # something was drawn


# -- ATI_text_fragment_shader -----------------------------------------------------------------

def test_the_text_specs_local_parameter_example():
    """ATI_text_fragment_shader: c1 bound to program.local[3] and set with
    glProgramLocalParameter4dARB(TEXT_FRAGMENT_SHADER_ATI, 3, 0.4, 0.0, 0.5, 0.25)."""
    text = ("!!ATIfs1.0\nStartConstants;\n    CONSTANT c1 = program.local[3];\nEndConstants;\n"
            "StartOutputPass;\n    MOV r0, c1;\nEndPass;\n")
    ctx = context(strict=True)
    pid = int(ctx.GenProgramsARB(1)[0])
    ctx.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, pid)
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(text),
                         text)
    ctx.ProgramLocalParameter4dARB(gl.TEXT_FRAGMENT_SHADER_ATI,  # target
                                   3,                            # index
                                   0.4,                          # x
                                   0.0,                          # y
                                   0.5,                          # z
                                   0.25)                         # w
    ctx.Enable(gl.TEXT_FRAGMENT_SHADER_ATI)
    assert ctx.IsProgramARB(pid)
    quad(ctx)
    np.testing.assert_array_equal(pixels(ctx)[1, 4], np.float32([0.4, 0.0, 0.5, 0.25]))
    np.testing.assert_array_equal(
        ctx.GetProgramLocalParameterdvARB(gl.TEXT_FRAGMENT_SHADER_ATI, 3),
        np.float32([0.4, 0, 0.5, 0.25]))            # parameters are stored as floats
    # an env parameter, read at each draw
    text2 = text.replace("program.local[3]", "program.env[7]")
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(text2),
                         text2)
    ctx.ProgramEnvParameter4fARB(gl.TEXT_FRAGMENT_SHADER_ATI, 7, 0.0, 1.0, 0.0, 1.0)
    quad(ctx)
    np.testing.assert_array_equal(pixels(ctx)[1, 4], [0, 1, 0, 1])
    with pytest.raises(GLError) as exc:
        ctx.ProgramEnvParameter4fvARB(gl.TEXT_FRAGMENT_SHADER_ATI, 8, [0, 0, 0, 0])
    assert exc.value.code == gl.INVALID_VALUE


def test_program_string_errors_keep_the_object():
    ctx = context()
    ctx.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, 5)
    good = "!!ATIfs1.0\nStartOutputPass;\n    MOV r0, color0;\nEndPass;\n"
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(good), good)
    bad = "!!ATIfs1.0\nStartOutputPass;\n    MOV r0, color2;\nEndPass;\n"
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(bad), bad)
    assert errors(ctx) == [gl.INVALID_OPERATION]
    assert ctx.program_error_position_arb == bad.index("color2")
    assert "color2" in ctx.GetString(gl.PROGRAM_ERROR_STRING_ARB)
    assert ctx.GetProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_STRING_ARB) == good
    assert ctx.GetProgramivARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_LENGTH_ARB)[0] == len(good)
    # legal text the ATI_fragment_shader calls cannot say: t0 read .str and .str_dr in one pass
    two = ("!!ATIfs1.0\nStartOutputPass;\n    SampleMap r0, t0.str;\n"
           "    PassTexCoord r1, t0.str_dr;\nEndPass;\n")
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(two), two)
    assert errors(ctx) == [gl.INVALID_OPERATION]
    assert "another swizzle" in ctx.GetString(gl.PROGRAM_ERROR_STRING_ARB)
    ctx.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB + 1, 3, "!!A")
    assert errors(ctx) == [gl.INVALID_ENUM]
    assert "GL_ATI_text_fragment_shader" in ctx.GetString(gl.EXTENSIONS).split()


def test_program_names_are_shared_with_fragment_program_arb():
    ctx = context()
    a, b = (int(x) for x in ctx.GenProgramsARB(2))
    ctx.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, a)
    ctx.BindProgramARB(gl.FRAGMENT_PROGRAM_ARB, b)
    ctx.BindProgramARB(gl.FRAGMENT_PROGRAM_ARB, a)
    assert errors(ctx) == [gl.INVALID_OPERATION]
    ctx.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, b)
    assert errors(ctx) == [gl.INVALID_OPERATION]
    ctx.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, 99)
    assert 99 not in set(int(x) for x in ctx.GenProgramsARB(100))
    ctx.DeleteProgramsARB(1, [99])
    assert ctx.text_fragment_program_binding == 0


def test_nvparse_defines_the_bound_shader_with_the_calls_of_the_text():
    text = programs.read("weiler2002/cellproj_radeon8500.afs")
    ctx = context(strict=True)
    sid = ctx.GenFragmentShadersATI(1)
    ctx.BindFragmentShaderATI(sid)
    nvparse(ctx, text)
    assert ctx.fragment_shaders_ati[sid].definition.program() == afs.parse(text)
    calls = calls_of(text)
    assert str(calls[0]) == "glBeginFragmentShaderATI();"
    assert "glColorFragmentOp3ATI(GL_MAD_ATI, GL_REG_5_ATI, GL_RED_BIT_ATI, GL_NONE, " \
           "GL_REG_1_ATI, GL_RED, GL_NONE, GL_REG_4_ATI, GL_NONE, GL_NONE, GL_REG_1_ATI, " \
           "GL_BLUE, GL_NONE);" in [str(c) for c in calls]


def test_text_forms_the_calls_cannot_say_directly():
    """A routeless output pass is started by a carry of a register it does not read; the
    ignored arguments of an alpha DOT3 may not read color1's alpha (ZERO is passed)."""
    text = ("!!ATIfs1.0\nStartPrelimPass;\n    PassTexCoord r1, t0.str;\n"
            "    MOV r2, r1;\nEndPass;\nStartOutputPass;\n    DOT3 r0, color1, c0;\n"
            "    ADD r1, r0, r3;\nEndPass;\n")
    text = text.replace("!!ATIfs1.0\n", "!!ATIfs1.0\nStartConstants;\n    CONSTANT c0 = "
                        "{0.5, 0.25, 1, 1};\nEndConstants;\n")
    calls = [str(c) for c in calls_of(text)]
    assert "glPassTexCoordATI(GL_REG_5_ATI, GL_REG_5_ATI, GL_SWIZZLE_STR_ATI);" in calls
    assert any(c.startswith("glAlphaFragmentOp2ATI(GL_DOT3_ATI, GL_REG_0_ATI, GL_NONE, GL_ZERO")
               for c in calls)
    a = context(strict=True)
    nvparse(a, text)
    a.Enable(gl.FRAGMENT_SHADER_ATI)
    b = context(strict=True)
    b.set_fragment_shader(afs.assemble(text), when=gl.FRAGMENT_SHADER_ATI)
    b.Enable(gl.FRAGMENT_SHADER_ATI)
    for ctx in (a, b):
        quad(ctx, color=(0.5, 0.25, 1, 1), secondary=(0.25, 0.75, 0.5))
    assert pixels(a).tobytes() == pixels(b).tobytes()


def test_gen_between_begin_and_end_returns_0():
    ctx = context()
    ctx.Begin(gl.TRIANGLES)
    assert ctx.GenFragmentShadersATI(2) == 0
    ctx.End()
    assert errors(ctx) == [gl.INVALID_OPERATION]
    assert set(ctx.fragment_shaders_ati) == {0}
