"""The text form of call-built configurations (state_text, the debugger's
load_configuration) and the ARB program queries."""
import pytest

from gpuemu import gl, ts
from gpuemu.api import state_text
from gpuemu.debugger import UsageError, load_configuration

from ._scene import context

N = gl.NONE


def test_texture_shader_text_leaves_out_what_no_operation_reads():
    ctx = context(strict=True)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    ctx.TexEnvfv(gl.TEXTURE_SHADER_NV, gl.OFFSET_TEXTURE_MATRIX_NV, [2, 0, 0, 2])
    ctx.Enable(gl.TEXTURE_SHADER_NV)
    text = state_text(ctx.active_fragment_shader())
    assert text == "!!TS1.0\ntexture_2d();\nnop();\nnop();\nnop();\n"
    loaded = load_configuration(ctx.active_fragment_shader())
    assert loaded is None              # TS alone feeds texenv: not a debugger configuration
    assert ts.parse(text).stages[0].offset_matrix == (1.0, 0.0, 0.0, 1.0)


def test_state_the_text_forms_cannot_say():
    ctx = context(strict=True)
    ctx.ActiveTexture(gl.TEXTURE1)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.DOT_PRODUCT_NV)
    ctx.Enable(gl.TEXTURE_SHADER_NV)
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    cfg = ctx.active_fragment_shader()
    text = state_text(cfg)
    assert text.startswith("# ts: no text form: texture unit 1: DOT_PRODUCT")
    assert "!!RC1.0" in text
    with pytest.raises(UsageError, match="no text form"):
        load_configuration(cfg)
    # an alpha DOT3 with its own destination: two instructions no text statement pairs
    a = context(strict=True)
    a.BeginFragmentShaderATI()
    a.ColorFragmentOp2ATI(gl.DOT3_ATI, gl.REG_0_ATI, N, N, gl.PRIMARY_COLOR_ARB, N, N,
                          gl.ONE, N, N)
    a.AlphaFragmentOp2ATI(gl.DOT3_ATI, gl.REG_1_ATI, N, gl.ZERO, N, N, gl.ZERO, N, N)
    a.EndFragmentShaderATI()
    a.Enable(gl.FRAGMENT_SHADER_ATI)
    assert state_text(a.active_fragment_shader()).startswith("# afs: no text form")


def test_call_built_configuration_in_the_debugger():
    from gpuemu.debugger import Session
    ctx = context(strict=True)
    ctx.BeginFragmentShaderATI()
    ctx.ColorFragmentOp2ATI(gl.MUL_ATI, gl.REG_0_ATI, N, N, gl.PRIMARY_COLOR_ARB, N, N,
                            gl.CON_1_ATI, N, N)
    ctx.EndFragmentShaderATI()
    ctx.SetFragmentShaderConstantATI(gl.CON_1_ATI, [0.5, 0.25, 1.0, 1.0])
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    loaded = load_configuration(ctx.active_fragment_shader())
    assert loaded.kind == "afs" and loaded.files[0].name == "<GL state: afs>"
    assert loaded.files[0].lines == ["!!ATIfs1.0", "StartConstants;",
                                     "    CONSTANT c1 = {0.5, 0.25, 1.0, 1.0};", "EndConstants;",
                                     "StartOutputPass;", "    MUL r0.rgb, color0, c1;",
                                     "EndPass;"]
    import numpy as np
    fin = {"texcoords": {}, "colors": {0: np.array([[0.5, 1.0, 0.5, 1.0]])}, "fog": None,
           "lods": {}, "n": 1}
    s = Session(loaded, 1, fin=fin, fprm={"constants": None, "env": None, "local": None})
    t = s.trace(0)
    step = [st for st in t.steps if st.part == "afs" and "MUL" in st.text][0]
    assert step.lines == (("<GL state: afs>", 6),)      # the line of the text form
    assert step.source.strip() == "MUL r0.rgb, color0, c1;"


def test_program_queries_of_a_fragment_program_arb():
    text = "!!ARBfp1.0\nMOV result.color, fragment.color;\nEND\n"
    ctx = context(strict=True)
    ctx.BindProgramARB(gl.FRAGMENT_PROGRAM_ARB, 3)
    ctx.ProgramStringARB(gl.FRAGMENT_PROGRAM_ARB, gl.PROGRAM_FORMAT_ASCII_ARB, len(text), text)
    assert ctx.GetProgramivARB(gl.FRAGMENT_PROGRAM_ARB, gl.PROGRAM_BINDING_ARB)[0] == 3
    assert ctx.GetProgramStringARB(gl.FRAGMENT_PROGRAM_ARB, gl.PROGRAM_STRING_ARB) == text
