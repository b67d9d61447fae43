"""FRAGMENT_SHADER_ATI in the pipeline: color sum and fog still follow the shader.

ATI_text_fragment_shader 3.10: the texture application and texture environments "may
optionally be replaced by an application supplied program ... In this case, subsequent
processing is still applied normally, including fog, color sum"; rev 1.0.2: it "does not
replace color sum stage, (neither did ATI_fragment_shader)". So the shader's r0 is cpri of
GL 1.4 §3.9 and the post-texturing color of §3.10:

* color sum (enabled by COLOR_SUM, by lighting, and always in vertex program mode):
  c.rgb = clamp01(cpri.rgb + csec.rgb), c.a = clamp01(cpri.a);
* then fog: C = f c + (1 - f) Cf on RGB, alpha unchanged, f = (e - z) / (e - s) for LINEAR.

The expected colors below are worked out in float64 from these formulas; the framebuffer is
float32, so nothing else rounds them.
"""
import numpy as np
import pytest

from gpuemu import afs, gl
from gpuemu.context import Context

W = H = 4
R0 = (0.875, 0.5, 0.125, 0.625)           # the shader's output, from a constant
PRIMARY = (0.9, 0.8, 0.7, 1.0)            # what texenv would have passed on (unused)
SECONDARY = (0.5, 0.25, 0.0625)           # csec
FOG_COLOR = (0.0, 0.25, 1.0, 0.5)
START, END, FOGC = 0.0, 4.0, 1.0          # LINEAR fog, f = (4 - 1) / 4 = 0.75

TEXT = f"""!!ATIfs1.0
StartConstants;
  CONSTANT c0 = {{{R0[0]}, {R0[1]}, {R0[2]}, {R0[3]}}};
EndConstants;
StartOutputPass;
  MOV r0, c0;
EndPass;
"""

QUAD = np.float32([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]])


def _expected(color_sum: bool, fog: bool) -> np.ndarray:
    c = np.array(R0, np.float64)
    if color_sum:
        c[:3] = np.clip(c[:3] + np.array(SECONDARY), 0, 1)
        c[3] = np.clip(c[3], 0, 1)
    if fog:
        f = np.clip((END - FOGC) / (END - START), 0, 1)
        c[:3] = f * c[:3] + (1 - f) * np.array(FOG_COLOR[:3])
    return c


def _context(engine, color_sum: bool, fog: bool, shader=None, when=gl.FRAGMENT_SHADER_ATI):
    ctx = Context(W, H, color="float32", depth=False, engine=engine)
    prog = afs.assemble(TEXT) if shader is None else shader
    ctx.set_fragment_shader(prog, when=when)
    if when is not None:
        ctx.Enable(when)
    if color_sum:
        ctx.Enable(gl.COLOR_SUM)
    if fog:
        ctx.Enable(gl.FOG)
        ctx.Fogi(gl.FOG_MODE, gl.LINEAR)
        ctx.Fogf(gl.FOG_START, START)
        ctx.Fogf(gl.FOG_END, END)
        ctx.Fogfv(gl.FOG_COLOR, FOG_COLOR)
        ctx.Fogi(gl.FOG_COORDINATE_SOURCE, gl.FOG_COORDINATE)
    return ctx


def _draw(ctx):
    n = QUAD.shape[0]
    ctx.draw(gl.TRIANGLES, QUAD, color=np.tile(np.float32(PRIMARY), (n, 1)),
             secondary_color=np.tile(np.float32(SECONDARY), (n, 1)),
             fog_coord=np.full(n, FOGC, np.float32))
    assert ctx.GetError() == gl.NO_ERROR
    img = ctx.ReadPixels(0, 0, W, H, gl.RGBA, gl.FLOAT)
    return img.reshape(-1, 4)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("color_sum, fog", [(False, False), (True, False), (False, True),
                                            (True, True)])
def test_color_sum_then_fog_follow_the_ati_shader(color_sum, fog, engine):
    got = _draw(_context(engine, color_sum, fog))
    want = _expected(color_sum, fog)
    np.testing.assert_allclose(got, np.tile(want, (W * H, 1)), rtol=2e-7, atol=0)


def test_the_order_is_color_sum_then_fog():
    # Red tells the order: 0.875 + 0.5 clamps to 1 before fog scales it to 0.75; fog first
    # would give clamp01(0.75 * 0.875 + 0.5) = 1.
    want = _expected(True, True)
    f = (END - FOGC) / (END - START)
    fog_first = min(f * R0[0] + (1 - f) * FOG_COLOR[0] + SECONDARY[0], 1.0)
    assert want[0] == 0.75 and fog_first == 1.0
    got = _draw(_context("numpy", True, True))
    assert np.all(got[:, 0] == np.float32(0.75))


def test_vertex_program_mode_always_sums_colors():
    # NV_vertex_program: "When vertex program mode is enabled, the color sum operation is
    # always in operation" - COLOR_SUM stays disabled here.
    ctx = _context("numpy", False, True)
    vp = (b"!!VP1.0\nMOV o[HPOS], v[OPOS];\nMOV o[COL0], v[COL0];\nMOV o[COL1], v[COL1];\n"
          b"MOV o[FOGC].x, v[FOGC].x;\nEND\n")
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(vp), vp)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    got = _draw(ctx)
    np.testing.assert_allclose(got, np.tile(_expected(True, True), (W * H, 1)), rtol=2e-7)


class _Declares:
    """A stage plugged for FRAGMENT_SHADER_ATI that reads neither COL1 nor FOGC itself."""

    attributes_read = frozenset()

    def __init__(self):
        self.inner = afs.assemble(TEXT)

    @property
    def texture_units(self):
        return ()

    def shade(self, frags, bound):
        return self.inner.shade(frags, {})


def test_colour_sum_and_fog_inputs_are_interpolated_for_a_stage_that_reads_neither():
    got = _draw(_context("numpy", True, True, shader=_Declares()))
    np.testing.assert_allclose(got, np.tile(_expected(True, True), (W * H, 1)), rtol=2e-7)


def test_an_unconditionally_plugged_ati_shader_keeps_color_sum_and_fog():
    got = _draw(_context("numpy", True, True, when=None))
    np.testing.assert_allclose(got, np.tile(_expected(True, True), (W * H, 1)), rtol=2e-7)


class _Const:
    def __init__(self, value):
        self.value = np.float32(value)

    def shade(self, frags, bound):
        return np.tile(self.value, (len(frags), 1)), np.ones(len(frags), bool)


def test_register_combiners_still_replace_color_sum_and_fog():
    # RC 3.8.12: the combiners replace texenv, color sum and fog (FAITHFULNESS 50); an ATI
    # shader registered as well does not change that while both caps are on.
    ctx = _context("numpy", True, True, shader=_Const(R0), when=gl.REGISTER_COMBINERS_NV)
    got = _draw(ctx)
    np.testing.assert_array_equal(got, np.tile(np.float32(R0), (W * H, 1)))
    ctx.set_fragment_shader(afs.assemble(TEXT), when=gl.FRAGMENT_SHADER_ATI)
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    ctx.set_fragment_shader(_Const(R0), when=(gl.FRAGMENT_SHADER_ATI, gl.REGISTER_COMBINERS_NV))
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    np.testing.assert_array_equal(_draw(ctx), np.tile(np.float32(R0), (W * H, 1)))
