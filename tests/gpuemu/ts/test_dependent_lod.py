"""FAITHFULNESS 49: the level of detail of dependent texture fetches.

NV_texture_shader leaves lambda of dependent fetches to the implementation (issue "How is
the mipmap lambda parameter computed for dependent texture fetches?" - "Very carefully").
The choice made here (docs/texture_shader.md): every fetch whose coordinates a previous
stage computed (OFFSET_*, DEPENDENT_*, DOT_PRODUCT_TEXTURE_*, the reflect and diffuse cube
maps) uses lambda = 0, which by GL 1.4 §3.8.8/§3.8.9 (lambda <= c: magnification) reads the
*levelbase* image with the magnification filter, whatever lambda the rasterizer computed for
the unit; the conventional fetches (TEXTURE_1D/2D/3D/CUBE_MAP) use the rasterizer's lambda.

Every level of the textures below is one constant colour, a different one per level, so the
colour a fetch returns names the level it read. MIN_FILTER NEAREST_MIPMAP_NEAREST with MAG
NEAREST gives c = 0, and lambda = 1 selects level levelbase + ceil(1 + 1/2) - 1 =
levelbase + 1 (§3.8.8, eq. 3.22).
"""
import numpy as np
import pytest

from gpuemu import gl
from gpuemu.texture import Texture
from gpuemu.ts import TextureShader, ir

from .helpers import const_texture

LEVEL_COLOURS = np.float32([[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]])   # levels 0, 1, 2
SIZE = 4
N = 5
LOD = 1.0


def _mipmapped(target, base_level=0):
    """SIZE^k texture with levels 0..2, level l filled with LEVEL_COLOURS[l]."""
    tex = Texture(target)
    for level in range(3):
        n = SIZE >> level
        c = LEVEL_COLOURS[level]
        if target == gl.TEXTURE_3D:
            tex.tex_image_3d(target, level, gl.RGBA8, n, n, n, 0, gl.RGBA, gl.FLOAT,
                             np.broadcast_to(c, (n, n, n, 4)).copy())
        elif target == gl.TEXTURE_CUBE_MAP:
            for face in range(6):
                tex.tex_image_2d(gl.TEXTURE_CUBE_MAP_POSITIVE_X + face, level, gl.RGBA8, n, n,
                                 0, gl.RGBA, gl.FLOAT, np.broadcast_to(c, (n, n, 4)).copy())
        else:
            tex.tex_image_2d(target, level, gl.RGBA8, n, n, 0, gl.RGBA, gl.FLOAT,
                             np.broadcast_to(c, (n, n, 4)).copy())
    tex.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST_MIPMAP_NEAREST)
    tex.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    tex.tex_parameter(gl.TEXTURE_BASE_LEVEL, base_level)
    assert tex.is_complete()
    return tex


PT = ir.Stage("PASS_THROUGH")
DP = ir.Stage("DOT_PRODUCT")

#: (stages, unit -> (target of the mipmapped texture, or a helper texture), dependent units)
CASES = {
    "OFFSET_TEXTURE_2D": ([ir.Stage("TEXTURE_2D"), ir.Stage("OFFSET_TEXTURE_2D")],
                          {0: "dsdt", 1: gl.TEXTURE_2D}, (1,)),
    "OFFSET_TEXTURE_2D_SCALE": ([ir.Stage("TEXTURE_2D"), ir.Stage("OFFSET_TEXTURE_2D_SCALE")],
                                {0: "dsdt_mag", 1: gl.TEXTURE_2D}, (1,)),
    "DEPENDENT_AR_TEXTURE_2D": ([PT, ir.Stage("DEPENDENT_AR_TEXTURE_2D")],
                                {1: gl.TEXTURE_2D}, (1,)),
    "DEPENDENT_GB_TEXTURE_2D": ([PT, ir.Stage("DEPENDENT_GB_TEXTURE_2D")],
                                {1: gl.TEXTURE_2D}, (1,)),
    "DOT_PRODUCT_TEXTURE_2D": ([PT, DP, ir.Stage("DOT_PRODUCT_TEXTURE_2D")],
                               {2: gl.TEXTURE_2D}, (2,)),
    "DOT_PRODUCT_TEXTURE_3D": ([PT, DP, DP, ir.Stage("DOT_PRODUCT_TEXTURE_3D")],
                               {3: gl.TEXTURE_3D}, (3,)),
    "DOT_PRODUCT_TEXTURE_CUBE_MAP": ([PT, DP, DP, ir.Stage("DOT_PRODUCT_TEXTURE_CUBE_MAP")],
                                     {3: gl.TEXTURE_CUBE_MAP}, (3,)),
    "DOT_PRODUCT_REFLECT_CUBE_MAP": ([PT, DP, DP, ir.Stage("DOT_PRODUCT_REFLECT_CUBE_MAP")],
                                     {3: gl.TEXTURE_CUBE_MAP}, (3,)),
    "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP": (
        [PT, DP, DP, ir.Stage("DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP")],
        {3: gl.TEXTURE_CUBE_MAP}, (3,)),
    "DOT_PRODUCT_DIFFUSE_CUBE_MAP": (
        [PT, DP, ir.Stage("DOT_PRODUCT_DIFFUSE_CUBE_MAP"), ir.Stage("DOT_PRODUCT_REFLECT_CUBE_MAP")],
        {2: gl.TEXTURE_CUBE_MAP, 3: gl.TEXTURE_CUBE_MAP}, (2, 3)),
}


def _textures(spec, base_level):
    out = {}
    for u, t in spec.items():
        if t == "dsdt":
            out[u] = const_texture(gl.TEXTURE_2D, gl.DSDT8_NV, "DSDT", [0.25, -0.25])
        elif t == "dsdt_mag":
            # MAG = 1 with the default scale 1 and bias 0: Scale = 1, the texel unchanged
            out[u] = const_texture(gl.TEXTURE_2D, gl.DSDT8_MAG8_NV, "DSDT_MAG", [0.25, -0.25, 1])
        else:
            out[u] = _mipmapped(t, base_level)
    return out


def _coords(rng):
    return {u: np.concatenate([rng.uniform(0.1, 0.9, (N, 3)), np.ones((N, 1))], 1)
            .astype(np.float32) for u in range(4)}


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("base_level", [0, 1])
@pytest.mark.parametrize("name", list(CASES))
def test_dependent_fetches_read_levelbase_whatever_lambda(name, base_level, engine):
    stages, spec, dependent = CASES[name]
    sh = TextureShader(ir.Program.from_stages(stages))
    tex = _textures(spec, base_level)
    lods = {u: np.full(N, LOD, np.float32) for u in range(4)}
    res = sh.run(_coords(np.random.default_rng(49)), tex, engine=engine, lods=lods)
    for u in dependent:
        assert res.consistent[u] is True
        np.testing.assert_array_equal(res.rgba[u], np.tile(LEVEL_COLOURS[base_level], (N, 1)),
                                      err_msg=f"unit {u} did not read levelbase")


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("target", [gl.TEXTURE_2D, gl.TEXTURE_3D, gl.TEXTURE_CUBE_MAP])
def test_conventional_fetches_take_the_rasterizer_lambda(target, engine):
    # the control: the same texture and lambda through a conventional stage reads level 1
    op = {gl.TEXTURE_2D: "TEXTURE_2D", gl.TEXTURE_3D: "TEXTURE_3D",
          gl.TEXTURE_CUBE_MAP: "TEXTURE_CUBE_MAP"}[target]
    sh = TextureShader(ir.Program.from_stages([ir.Stage(op)]))
    lods = {0: np.full(N, LOD, np.float32)}
    res = sh.run(_coords(np.random.default_rng(1)), {0: _mipmapped(target)}, engine=engine,
                 lods=lods)
    np.testing.assert_array_equal(res.rgba[0], np.tile(LEVEL_COLOURS[1], (N, 1)))
    # and without a lambda (points, or no derivative): lambda = 0, level 0
    res = sh.run(_coords(np.random.default_rng(1)), {0: _mipmapped(target)}, engine=engine)
    np.testing.assert_array_equal(res.rgba[0], np.tile(LEVEL_COLOURS[0], (N, 1)))
