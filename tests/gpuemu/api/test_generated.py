"""Generated configurations (hypothesis): built through GL calls on one context and through
their text form (``state_text``, then nvparse / ProgramStringARB) on another, they give the
same state and the same framebuffer."""
import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gpuemu import Context, gl
from gpuemu.api import nvparse, state_text
from gpuemu.api.nvparse import _texture_shader_for_text

from ._scene import POS, ST, W, H, texture_2d

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _context(strict=True):
    return Context(W, H, color="float32", depth=False, strict=strict, engine="numpy")


def _textures(ctx, units):
    rng = np.random.default_rng(3)
    for u in units:
        texture_2d(ctx, u, rng.integers(0, 256, (2, 4, 4)) / 255.0)


def _draw(ctx, units=6):
    rng = np.random.default_rng(11)
    n = POS.shape[0]
    col = rng.uniform(0, 1, (n, 4))
    sec = rng.uniform(0, 1, (n, 3))
    tc = {u: np.c_[ST + rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(-1, 1.5, n),
                   rng.uniform(0.5, 1.5, n)] for u in range(units)}
    ctx.draw(gl.TRIANGLES, POS, color=col, secondary_color=sec, texcoord=tc,
             fog_coord=rng.uniform(0, 1, n))
    return ctx.ReadPixels(0, 0, W, H, gl.RGBA, gl.FLOAT)


# -- register combiners -----------------------------------------------------------------------

REGS = [gl.ZERO, gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV, gl.FOG, gl.PRIMARY_COLOR_NV,
        gl.SECONDARY_COLOR_NV, gl.SPARE0_NV, gl.SPARE1_NV, gl.TEXTURE0_ARB, gl.TEXTURE1_ARB]
OUTS = [gl.PRIMARY_COLOR_NV, gl.SECONDARY_COLOR_NV, gl.SPARE0_NV, gl.SPARE1_NV,
        gl.TEXTURE0_ARB, gl.TEXTURE1_ARB]
MAPPINGS = [gl.UNSIGNED_IDENTITY_NV, gl.UNSIGNED_INVERT_NV, gl.EXPAND_NORMAL_NV,
            gl.EXPAND_NEGATE_NV, gl.HALF_BIAS_NORMAL_NV, gl.HALF_BIAS_NEGATE_NV,
            gl.SIGNED_IDENTITY_NV, gl.SIGNED_NEGATE_NV]
SCALE_BIAS = [(gl.NONE, gl.NONE), (gl.SCALE_BY_TWO_NV, gl.NONE), (gl.SCALE_BY_FOUR_NV, gl.NONE),
              (gl.SCALE_BY_ONE_HALF_NV, gl.NONE), (gl.NONE, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV),
              (gl.SCALE_BY_TWO_NV, gl.BIAS_BY_NEGATIVE_ONE_HALF_NV)]
color = st.tuples(*[st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0, 0.2])] * 4)


@st.composite
def combiner_calls(draw):
    calls = []
    ngc = draw(st.integers(1, 3))
    calls.append(("CombinerParameteriNV", gl.NUM_GENERAL_COMBINERS_NV, ngc))
    for s in range(ngc):
        stage = gl.COMBINER0_NV + s
        for portion in (gl.RGB, gl.ALPHA):
            for var in (gl.VARIABLE_A_NV, gl.VARIABLE_B_NV, gl.VARIABLE_C_NV, gl.VARIABLE_D_NV):
                inp = draw(st.sampled_from(REGS))
                usages = [gl.RGB, gl.ALPHA] if portion == gl.RGB else [gl.ALPHA, gl.BLUE]
                if inp == gl.FOG:
                    usages = [u for u in usages if u != gl.ALPHA]
                calls.append(("CombinerInputNV", stage, portion, var, inp,
                              draw(st.sampled_from(MAPPINGS)), draw(st.sampled_from(usages))))
            outs = draw(st.lists(st.sampled_from(OUTS), min_size=0, max_size=3, unique=True))
            outs = [gl.DISCARD_NV] * (3 - len(outs)) + outs
            outs = draw(st.permutations(outs))
            scale, bias = draw(st.sampled_from(SCALE_BIAS))
            dots = (draw(st.booleans()), draw(st.booleans())) if portion == gl.RGB else \
                (False, False)
            calls.append(("CombinerOutputNV", stage, portion, *outs, scale, bias, *dots,
                          draw(st.booleans())))
        if draw(st.booleans()):
            calls.append(("CombinerStageParameterfvNV", stage, gl.CONSTANT_COLOR0_NV,
                          draw(color)))
    for k in (gl.CONSTANT_COLOR0_NV, gl.CONSTANT_COLOR1_NV):
        if draw(st.booleans()):
            calls.append(("CombinerParameterfvNV", k, draw(color)))
    calls.append(("Enable" if draw(st.booleans()) else "Disable", gl.PER_STAGE_CONSTANTS_NV))
    pseudo = [gl.E_TIMES_F_NV, gl.SPARE0_PLUS_SECONDARY_COLOR_NV]
    for var in (gl.VARIABLE_E_NV, gl.VARIABLE_F_NV, gl.VARIABLE_G_NV, gl.VARIABLE_A_NV,
                gl.VARIABLE_B_NV, gl.VARIABLE_C_NV, gl.VARIABLE_D_NV):
        allowed = REGS + ([] if var in (gl.VARIABLE_E_NV, gl.VARIABLE_F_NV, gl.VARIABLE_G_NV)
                          else pseudo[:1] if var == gl.VARIABLE_A_NV else pseudo)
        inp = draw(st.sampled_from(allowed))
        if var == gl.VARIABLE_G_NV:
            usage = draw(st.sampled_from([gl.ALPHA, gl.BLUE]))
        elif inp in pseudo:
            usage = gl.RGB
        else:
            usage = draw(st.sampled_from([gl.RGB, gl.ALPHA]))
        mapping = draw(st.sampled_from([gl.UNSIGNED_IDENTITY_NV, gl.UNSIGNED_INVERT_NV]))
        calls.append(("FinalCombinerInputNV", var, inp, mapping, usage))
    calls.append(("CombinerParameteriNV", gl.COLOR_SUM_CLAMP_NV, int(draw(st.booleans()))))
    return calls, draw(st.booleans())


def _combiner_scene(ctx, fog: bool):
    _textures(ctx, (0, 1))
    for u in (0, 1):
        ctx.ActiveTexture(gl.TEXTURE0 + u)
        ctx.Enable(gl.TEXTURE_2D)
    ctx.ActiveTexture(gl.TEXTURE0)
    if fog:
        ctx.Fogi(gl.FOG_MODE, gl.LINEAR)
        ctx.Fogi(gl.FOG_COORDINATE_SOURCE, gl.FOG_COORDINATE)
        ctx.Fogfv(gl.FOG_COLOR, [0.25, 0.5, 1.0, 1.0])
        ctx.Enable(gl.FOG)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    return _draw(ctx, 2)


@SETTINGS
@given(combiner_calls())
def test_generated_combiners_by_calls_and_by_text(case):
    calls, fog = case
    a = _context()
    for name, *args in calls:
        getattr(a, name)(*args)
    text = state_text(_rc_config(a))
    b = _context()
    nvparse(b, text)
    assert b.register_combiners_program() == a.register_combiners_program()
    assert b.IsEnabled(gl.PER_STAGE_CONSTANTS_NV) == (
        a.register_combiners_program().per_stage_constants)
    assert _combiner_scene(a, fog).tobytes() == _combiner_scene(b, fog).tobytes()


def _rc_config(ctx):
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    cfg = ctx.active_fragment_shader()
    ctx.Disable(gl.REGISTER_COMBINERS_NV)
    return cfg


# -- texture shaders ---------------------------------------------------------------------------

RGBA_OPS = {gl.TEXTURE_2D, gl.PASS_THROUGH_NV, gl.OFFSET_TEXTURE_2D_NV,
            gl.OFFSET_TEXTURE_2D_SCALE_NV, gl.DEPENDENT_AR_TEXTURE_2D_NV,
            gl.DEPENDENT_GB_TEXTURE_2D_NV, gl.DOT_PRODUCT_TEXTURE_2D_NV}
num = st.sampled_from([-1.0, -0.5, 0.0, 0.25, 0.5, 1.0, 2.0])


@st.composite
def texture_shader_calls(draw):
    """Per unit a statement the text form has (simple, cull, offset, dependent, or a 2-unit
    dot-product group), each dependent one reading an earlier unit with an RGBA result."""
    ops, calls, unit = [], [], 0
    while unit < 4:
        rgba = [u for u, op in enumerate(ops) if op in RGBA_OPS and u <= 2]
        kinds = ["simple", "cull"] + (["offset", "dependent"] if rgba else []) + \
            (["dot"] if rgba and unit <= 2 else [])
        kind = draw(st.sampled_from(kinds))
        t = [("ActiveTextureARB", gl.TEXTURE0 + unit)]
        if kind == "simple":
            op = draw(st.sampled_from([gl.NONE, gl.TEXTURE_2D, gl.PASS_THROUGH_NV]))
            t.append(("TexEnvi", gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, op))
        elif kind == "cull":
            op = gl.CULL_FRAGMENT_NV
            t += [("TexEnvi", gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, op),
                  ("TexEnviv", gl.TEXTURE_SHADER_NV, gl.CULL_MODES_NV,
                   [draw(st.sampled_from([gl.LESS, gl.GEQUAL])) for _ in range(4)])]
        elif kind == "offset":
            op = draw(st.sampled_from([gl.OFFSET_TEXTURE_2D_NV, gl.OFFSET_TEXTURE_2D_SCALE_NV]))
            t += [("TexEnvi", gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, op),
                  ("TexEnvi", gl.TEXTURE_SHADER_NV, gl.PREVIOUS_TEXTURE_INPUT_NV,
                   gl.TEXTURE0 + draw(st.sampled_from(rgba))),
                  ("TexEnvfv", gl.TEXTURE_SHADER_NV, gl.OFFSET_TEXTURE_MATRIX_NV,
                   [draw(num) for _ in range(4)]),
                  ("TexEnvf", gl.TEXTURE_SHADER_NV, gl.OFFSET_TEXTURE_SCALE_NV, draw(num)),
                  ("TexEnvf", gl.TEXTURE_SHADER_NV, gl.OFFSET_TEXTURE_BIAS_NV, draw(num))]
        elif kind == "dependent":
            op = draw(st.sampled_from([gl.DEPENDENT_AR_TEXTURE_2D_NV,
                                       gl.DEPENDENT_GB_TEXTURE_2D_NV]))
            t += [("TexEnvi", gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, op),
                  ("TexEnvi", gl.TEXTURE_SHADER_NV, gl.PREVIOUS_TEXTURE_INPUT_NV,
                   gl.TEXTURE0 + draw(st.sampled_from(rgba)))]
        else:
            last = draw(st.sampled_from([gl.DOT_PRODUCT_TEXTURE_2D_NV,
                                         gl.DOT_PRODUCT_DEPTH_REPLACE_NV]))
            for k, op in enumerate((gl.DOT_PRODUCT_NV, last)):
                t += [("ActiveTextureARB", gl.TEXTURE0 + unit + k),
                      ("TexEnvi", gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, op),
                      ("TexEnvi", gl.TEXTURE_SHADER_NV, gl.PREVIOUS_TEXTURE_INPUT_NV,
                       gl.TEXTURE0 + draw(st.sampled_from(rgba))),
                      ("TexEnvi", gl.TEXTURE_SHADER_NV, gl.RGBA_UNSIGNED_DOT_PRODUCT_MAPPING_NV,
                       draw(st.sampled_from([gl.UNSIGNED_IDENTITY_NV, gl.EXPAND_NORMAL_NV])))]
            ops += [gl.DOT_PRODUCT_NV]
            op = last
            unit += 1
        # parameters no operation of the unit reads: the text form leaves them out
        if draw(st.booleans()):
            t.append(("TexEnvfv", gl.TEXTURE_SHADER_NV, gl.CONST_EYE_NV, [draw(num)] * 3))
        ops.append(op)
        calls += t
        unit += 1
    return calls


def _shader_scene(ctx):
    _textures(ctx, range(4))
    ctx.Enable(gl.TEXTURE_SHADER_NV)
    return _draw(ctx, 4)


@SETTINGS
@given(texture_shader_calls())
def test_generated_texture_shaders_by_calls_and_by_text(calls):
    a = _context()
    for name, *args in calls:
        getattr(a, name)(*args)
    a.ActiveTexture(gl.TEXTURE0)
    a.Enable(gl.TEXTURE_SHADER_NV)
    text = state_text(a.active_fragment_shader())
    a.Disable(gl.TEXTURE_SHADER_NV)
    b = _context()
    nvparse(b, text)
    assert b.texture_shader_program() == _texture_shader_for_text(a.texture_shader_program())
    assert _shader_scene(a).tobytes() == _shader_scene(b).tobytes()


# -- ATI fragment shaders ----------------------------------------------------------------------

OPS = {1: [gl.MOV_ATI], 2: [gl.ADD_ATI, gl.MUL_ATI, gl.SUB_ATI, gl.DOT3_ATI, gl.DOT4_ATI],
       3: [gl.MAD_ATI, gl.LERP_ATI, gl.CND_ATI, gl.CND0_ATI, gl.DOT2_ADD_ATI]}
SWIZ = [gl.SWIZZLE_STR_ATI, gl.SWIZZLE_STQ_ATI, gl.SWIZZLE_STR_DR_ATI, gl.SWIZZLE_STQ_DQ_ATI]


@st.composite
def fragment_shader_calls(draw):
    """Calls of one definition: routing, instructions, perhaps a second pass. Calls the
    specification refuses are part of the sequence (GL ignores them)."""
    calls = []
    two = draw(st.booleans())
    for p in range(2 if two else 1):
        colors = (p == 1) or not two
        for _ in range(draw(st.integers(1 if p == 1 else 0, 3))):
            op = draw(st.sampled_from(["PassTexCoordATI", "SampleMapATI"]))
            src = (gl.REG_0_ATI + draw(st.integers(0, 5)) if p == 1 and draw(st.booleans())
                   else gl.TEXTURE0 + draw(st.integers(0, 5)))
            calls.append((op, gl.REG_0_ATI + draw(st.integers(0, 5)), src,
                          draw(st.sampled_from(SWIZ))))
        for _ in range(draw(st.integers(1, 5))):
            n = draw(st.integers(1, 3))
            args = []
            for _ in range(n):
                choices = ([gl.REG_0_ATI + k for k in range(6)] + [gl.CON_0_ATI, gl.CON_3_ATI,
                                                                   gl.ZERO, gl.ONE]
                           + ([gl.PRIMARY_COLOR_ARB, gl.SECONDARY_INTERPOLATOR_ATI]
                              if colors else []))
                args += [draw(st.sampled_from(choices)),
                         draw(st.sampled_from([gl.NONE, gl.RED, gl.GREEN, gl.BLUE, gl.ALPHA])),
                         draw(st.sampled_from([gl.NONE, gl.X2_BIT_ATI, gl.COMP_BIT_ATI,
                                               gl.NEGATE_BIT_ATI | gl.BIAS_BIT_ATI]))]
            op = draw(st.sampled_from(OPS[n]))
            dst = gl.REG_0_ATI + draw(st.integers(0, 5))
            mod = draw(st.sampled_from([gl.NONE, gl.X2_BIT_ATI, gl.HALF_BIT_ATI,
                                        gl.SATURATE_BIT_ATI, gl.X8_BIT_ATI | gl.SATURATE_BIT_ATI]))
            kind = draw(st.sampled_from(["pair", "color", "alpha"]))
            if kind in ("pair", "color"):
                mask = gl.NONE if kind == "pair" else draw(st.sampled_from(
                    [gl.NONE, gl.RED_BIT_ATI, gl.GREEN_BIT_ATI | gl.BLUE_BIT_ATI]))
                calls.append((f"ColorFragmentOp{n}ATI", op, dst, mask, mod, *args))
            if kind in ("pair", "alpha"):
                calls.append((f"AlphaFragmentOp{n}ATI", op, dst, mod, *args))
    consts = [("SetFragmentShaderConstantATI", gl.CON_0_ATI, draw(color))] \
        if draw(st.booleans()) else []
    return consts + calls


def _ati_scene(ctx, cap):
    _textures(ctx, range(6))
    ctx.Enable(cap)
    return _draw(ctx, 6)


@SETTINGS
@given(fragment_shader_calls(), color)
def test_generated_fragment_shaders_by_calls_and_by_text(calls, global_c3):
    a = _context(strict=False)
    a.SetFragmentShaderConstantATI(gl.CON_3_ATI, global_c3)
    a.BindFragmentShaderATI(1)
    a.BeginFragmentShaderATI()
    for name, *args in calls:
        getattr(a, name)(*args)
    a.EndFragmentShaderATI()
    a.error_log.clear()
    while a.GetError() != gl.NO_ERROR:
        pass
    assume(a.fragment_shaders_ati[1].definition is not None)
    a.Enable(gl.FRAGMENT_SHADER_ATI)
    text = state_text(a.active_fragment_shader())
    assume(not text.startswith("#"))          # state the text form cannot say
    b = _context()
    b.BindProgramARB(gl.TEXT_FRAGMENT_SHADER_ATI, 1)
    b.ProgramStringARB(gl.TEXT_FRAGMENT_SHADER_ATI, gl.PROGRAM_FORMAT_ASCII_ARB, len(text), text)
    prog_a = a.active_fragment_shader().program.program
    assert b.text_fragment_programs[1].definition.program() == prog_a
    a.Disable(gl.FRAGMENT_SHADER_ATI)
    assert _ati_scene(a, gl.FRAGMENT_SHADER_ATI).tobytes() == \
        _ati_scene(b, gl.TEXT_FRAGMENT_SHADER_ATI).tobytes()
    assert a.GetError() == gl.NO_ERROR
