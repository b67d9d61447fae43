"""Which stages honour the depth comparison (GL 1.4 3.8.14, ARB_shadow; FAITHFULNESS 71).

* Conventional texturing (texenv) does: the unit's texture value is the comparison's result,
  taken as L, I or A by DEPTH_TEXTURE_MODE (3.8.5), at (s/q, t/q) with R = r/q clamped.
* ATI_fragment_shader and ARB_fragment_program do not: "if fragment shader [program] mode is
  enabled, the GL behaves as if TEXTURE_COMPARE_MODE_ARB is NONE" (their "Interactions with
  ARB_shadow"); a lookup returns Dt.
* Texture shader stages do not either (NV_texture_shader has no interaction with depth
  textures; docs/textures.md): Dt, as the DEPTH_TEXTURE_MODE base.
"""
import math

import numpy as np
import pytest

from gpuemu import afs, gl
from gpuemu.arbfp import assemble as arbfp_assemble
from gpuemu.context import Context
from gpuemu.texture import Texture
from gpuemu.ts import TextureShader, ir

W = 4
DEPTH = 0.5


def _dt():
    m = 2.0 ** 24 - 1
    return np.float32(math.floor(DEPTH * m + 0.5) / m)


def _shadow_texture(mode=gl.LUMINANCE):
    t = Texture(gl.TEXTURE_2D)
    t.tex_image_2d(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, 1, 1, 0, gl.DEPTH_COMPONENT,
                   gl.FLOAT, np.float32([DEPTH]))
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    t.tex_parameter(gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE)
    t.tex_parameter(gl.DEPTH_TEXTURE_MODE, mode)
    return t


# --- conventional texturing through the context ----------------------------------------------

def _draw_ramp(ctx, q):
    """A full-window quad; r runs 0 .. 1 across x (times q), s = t = 0.5, so pixel i has
    R = r/q = (i + 1/2) / 4."""
    pos = np.float32([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]])
    r = (pos[:, 0] + 1) / 2
    tc = np.stack([np.full(6, 0.5 * q), np.full(6, 0.5 * q), r * q, np.full(6, q)], 1)
    ctx.draw(gl.TRIANGLES, pos, color=np.tile(np.float32([1, 1, 1, 1]), (6, 1)),
             texcoord={0: tc.astype(np.float32)})
    assert ctx.GetError() == gl.NO_ERROR
    return ctx.ReadPixels(0, 0, W, 1, gl.RGBA, gl.FLOAT)[0]


def _context(mode, func, env):
    ctx = Context(W, 1, color="float32", depth=False)
    name = ctx.GenTextures(1)[0]
    ctx.BindTexture(gl.TEXTURE_2D, name)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, 1, 1, 0, gl.DEPTH_COMPONENT,
                   gl.FLOAT, np.float32([DEPTH]))
    for p, v in ((gl.TEXTURE_MIN_FILTER, gl.NEAREST), (gl.TEXTURE_MAG_FILTER, gl.NEAREST),
                 (gl.TEXTURE_COMPARE_MODE_ARB, gl.COMPARE_R_TO_TEXTURE_ARB),
                 (gl.TEXTURE_COMPARE_FUNC_ARB, func), (gl.DEPTH_TEXTURE_MODE_ARB, mode)):
        ctx.TexParameteri(gl.TEXTURE_2D, p, v)
    ctx.Enable(gl.TEXTURE_2D)
    ctx.TexEnvi(gl.TEXTURE_ENV, gl.TEXTURE_ENV_MODE, env)
    assert ctx.GetError() == gl.NO_ERROR
    return ctx


@pytest.mark.parametrize("q", [1.0, 2.0])
@pytest.mark.parametrize("func", [gl.LEQUAL, gl.GEQUAL])
@pytest.mark.parametrize("mode, env", [(gl.LUMINANCE, gl.REPLACE), (gl.INTENSITY, gl.REPLACE),
                                       (gl.ALPHA, gl.MODULATE)])
def test_texenv_uses_the_comparison(mode, env, func, q):
    img = _draw_ramp(_context(mode, func, env), q)
    R = (np.arange(W) + 0.5) / W
    lit = (R <= float(_dt())) if func == gl.LEQUAL else (R >= float(_dt()))
    r = lit.astype(np.float32)
    # tables 3.22/3.23 with the primary color (1, 1, 1, 1)
    want = {gl.LUMINANCE: np.stack([r, r, r, np.ones(W)], 1),      # REPLACE: Lt, Af
            gl.INTENSITY: np.stack([r, r, r, r], 1),               # REPLACE: It, It
            gl.ALPHA: np.stack([np.ones(W)] * 3 + [r], 1)}[mode]   # MODULATE: Cf, Af At
    np.testing.assert_array_equal(img, want.astype(np.float32))


# --- the stages that behave as if TEXTURE_COMPARE_MODE were NONE -----------------------------

N = 6
R_VALUES = np.linspace(0.05, 0.95, N).astype(np.float32)   # both sides of Dt = 0.5
TC = np.stack([np.full(N, 0.5), np.full(N, 0.5), R_VALUES, np.ones(N)], 1).astype(np.float32)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_ati_fragment_shader_samples_dt(engine):
    sh = afs.assemble("!!ATIfs1.0\nStartOutputPass;\n  SampleMap r0, t0.str;\nEndPass;\n")
    t = _shadow_texture()
    assert t.sample(TC[:, :3])[:, 0].tolist() == [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]  # it compares
    rgba = sh.run({0: TC}, {0: t}, engine=engine)
    np.testing.assert_array_equal(rgba, np.tile(np.float32([_dt(), _dt(), _dt(), 1]), (N, 1)))


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_arb_fragment_program_samples_dt(engine):
    fp = arbfp_assemble("!!ARBfp1.0\nTEX result.color, fragment.texcoord[0], texture[0], 2D;\n"
                        "END\n")
    res = fp.run({"texcoord0": TC}, {0: _shadow_texture(gl.INTENSITY)}, engine=engine)
    np.testing.assert_array_equal(res.color, np.full((N, 4), _dt(), np.float32))


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_texture_shader_stage_samples_dt(engine):
    sh = TextureShader(ir.Program.from_stages([ir.Stage("TEXTURE_2D")]))
    t = _shadow_texture(gl.ALPHA)
    assert sh.shader_consistent(0, {0: t})
    res = sh.run({0: TC}, {0: t}, engine=engine)
    # NV_texture_shader table 3.E for an ALPHA texture: (1, 1, 1, A)
    np.testing.assert_array_equal(res.rgba[0], np.tile(np.float32([1, 1, 1, _dt()]), (N, 1)))


def test_ati_shader_in_the_pipeline_ignores_the_comparison():
    ctx = _context(gl.LUMINANCE, gl.LEQUAL, gl.REPLACE)
    ctx.set_fragment_shader(afs.assemble("!!ATIfs1.0\nStartOutputPass;\n"
                                         "  SampleMap r0, t0.str;\nEndPass;\n"),
                            when=gl.FRAGMENT_SHADER_ATI)
    ctx.Enable(gl.FRAGMENT_SHADER_ATI)
    img = _draw_ramp(ctx, 1.0)
    np.testing.assert_array_equal(img, np.tile(np.float32([_dt(), _dt(), _dt(), 1]), (W, 1)))
