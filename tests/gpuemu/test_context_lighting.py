"""The conventional vertex stage through the Context: lighting (2.13), ColorMaterial, two-sided
lighting's back colours, the automatic color sum, TexGen (2.10.4) and their state commands.
Expected pixels are worked out by hand from the spec's equations."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import Context, gl

ENGINES = ("numpy", "numba")


def ctx_for(engine, size=4):
    return Context(size, size, color="float32", depth=False, engine=engine, strict=True)


def big_triangle(ctx, normal=(0, 0, 1), cw=False, color=None):
    ctx.Begin(gl.TRIANGLES)
    if color is not None:
        ctx.Color4f(*color)
    ctx.Normal3f(*normal)
    pts = [(-1, -1), (3, -1), (-1, 3)]
    for p in (pts[::-1] if cw else pts):
        ctx.Vertex2f(*p)
    ctx.End()


def pixel(ctx, x=1, y=1):
    return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)[y, x]


@pytest.mark.parametrize("engine", ENGINES)
def test_head_on_light(engine):
    ctx = ctx_for(engine)
    ctx.Enable(gl.LIGHTING)
    big_triangle(ctx)
    # no light enabled: emission 0 + ambient 0.2 * scene 0.2
    np.testing.assert_allclose(pixel(ctx), [0.04, 0.04, 0.04, 1.0], atol=1e-7)
    ctx.Enable(gl.LIGHT0)
    big_triangle(ctx)
    np.testing.assert_allclose(pixel(ctx), [0.84, 0.84, 0.84, 1.0], atol=1e-7)
    assert ctx.IsEnabled(gl.LIGHT0) and not ctx.IsEnabled(gl.LIGHT1)


@pytest.mark.parametrize("engine", ENGINES)
def test_light_position_in_eye_coordinates_and_normal_transform(engine):
    ctx = ctx_for(engine)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    # light specified under a rotation of 90 degrees about y (+z -> +x): it shines along +x
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.Rotatef(90, 0, 1, 0)
    ctx.Lightfv(gl.LIGHT0, gl.POSITION, [0, 0, 1, 0])
    ctx.LoadIdentity()
    np.testing.assert_allclose(ctx.GetLightfv(gl.LIGHT0, gl.POSITION), [1, 0, 0, 0], atol=1e-6)
    big_triangle(ctx, normal=(0, 0, 1))      # n . VP = 0: ambient only
    np.testing.assert_allclose(pixel(ctx), [0.04, 0.04, 0.04, 1.0], atol=1e-6)
    ctx.Lightfv(gl.LIGHT0, gl.POSITION, [1, 0, 1, 0])
    # under Scalef(2, 1, 1) the normal (0.6, 0, 0.8) becomes n Mu^-1 = (0.3, 0, 0.8)
    ctx.Scalef(2, 1, 1)
    vp = np.array([1.0, 0.0, 1.0]) / np.sqrt(2.0)
    for normalize in (False, True):
        (ctx.Enable if normalize else ctx.Disable)(gl.NORMALIZE)
        big_triangle(ctx, normal=(0.6, 0, 0.8))
        n = np.array([0.3, 0.0, 0.8])
        if normalize:
            n /= np.linalg.norm(n)
        np.testing.assert_allclose(pixel(ctx)[:3], 0.04 + 0.8 * (n @ vp), atol=2e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_sided_back_face(engine):
    ctx = ctx_for(engine)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    ctx.Materialfv(gl.BACK, gl.DIFFUSE, [0.0, 0.5, 0.0, 1.0])
    ctx.Materialfv(gl.BACK, gl.AMBIENT, [0.0, 0.0, 0.0, 1.0])
    # a clockwise (back-facing) triangle whose normal points away from the light
    big_triangle(ctx, normal=(0, 0, -1), cw=True)
    # one-sided: the front colour with n -> ambient only, even on the back face
    np.testing.assert_allclose(pixel(ctx), [0.04, 0.04, 0.04, 1.0], atol=1e-7)
    ctx.LightModeli(gl.LIGHT_MODEL_TWO_SIDE, 1)
    big_triangle(ctx, normal=(0, 0, -1), cw=True)
    # back colour: back material with -n = (0, 0, 1) facing the light
    np.testing.assert_allclose(pixel(ctx), [0.0, 0.5, 0.0, 1.0], atol=1e-7)
    big_triangle(ctx, normal=(0, 0, -1), cw=False)     # front-facing: front colour
    np.testing.assert_allclose(pixel(ctx), [0.04, 0.04, 0.04, 1.0], atol=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_separate_specular_color_sum_is_automatic(engine):
    ctx = ctx_for(engine)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    ctx.Materialfv(gl.FRONT, gl.SPECULAR, [0.1, 0.0, 0.0, 1.0])
    ctx.Materialfv(gl.FRONT, gl.DIFFUSE, [0.5, 0.5, 0.5, 0.25])
    ctx.LightModeli(gl.LIGHT_MODEL_COLOR_CONTROL, gl.SEPARATE_SPECULAR_COLOR)
    assert not ctx.IsEnabled(gl.COLOR_SUM)
    big_triangle(ctx)
    # pri = 0.04 + 0.5, sec = 0.1 * 1^0 (n.h = 1); color sum (3.9) adds them; A from dcm
    np.testing.assert_allclose(pixel(ctx), [0.64, 0.54, 0.54, 0.25], atol=1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_color_material(engine):
    ctx = ctx_for(engine)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    ctx.Lightfv(gl.LIGHT0, gl.DIFFUSE, [0.5, 0.5, 0.5, 1.0])
    assert ctx.GetIntegerv(gl.COLOR_MATERIAL_FACE)[0] == gl.FRONT_AND_BACK
    assert ctx.GetIntegerv(gl.COLOR_MATERIAL_PARAMETER)[0] == gl.AMBIENT_AND_DIFFUSE
    ctx.Enable(gl.COLOR_MATERIAL)
    big_triangle(ctx, color=(1.0, 0.0, 0.5, 0.75))
    # acm = dcm = current color: 0.2 c + 0.5 c = 0.7 c; alpha = dcm's
    np.testing.assert_allclose(pixel(ctx), [0.7, 0.0, 0.35, 0.75], atol=1e-6)
    # the replacement is permanent (2.13.3)
    np.testing.assert_allclose(ctx.GetMaterialfv(gl.FRONT, gl.DIFFUSE), [1, 0, 0.5, 0.75])
    ctx.Disable(gl.COLOR_MATERIAL)
    ctx.Color4f(0, 1, 0, 1)
    np.testing.assert_allclose(ctx.GetMaterialfv(gl.BACK, gl.AMBIENT), [1, 0, 0.5, 0.75])
    big_triangle(ctx)
    np.testing.assert_allclose(pixel(ctx), [0.7, 0.0, 0.35, 0.75], atol=1e-6)
    # mode EMISSION: emission tracks, ambient/diffuse keep their last values
    ctx.ColorMaterial(gl.FRONT, gl.EMISSION)
    ctx.Enable(gl.COLOR_MATERIAL)
    big_triangle(ctx, color=(0.0, 0.25, 0.0, 1.0))
    np.testing.assert_allclose(pixel(ctx), [0.7, 0.25, 0.35, 0.75], atol=1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_color_material_per_vertex_array(engine):
    ctx = ctx_for(engine, size=8)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    # mode first: enabling under the initial AMBIENT_AND_DIFFUSE would set acm to the current
    # color (1, 1, 1, 1) for good (2.13.3)
    ctx.ColorMaterial(gl.FRONT_AND_BACK, gl.DIFFUSE)
    ctx.Enable(gl.COLOR_MATERIAL)
    ctx.ShadeModel(gl.FLAT)
    pos = np.float32([[-1, -1], [1, -1], [-1, 1], [1, -1], [1, 1], [-1, 1]])
    col = np.float32([[0, 0, 0, 1]] * 2 + [[1, 0, 0, 1]] + [[0, 0, 0, 1]] * 2 +
                     [[0, 0, 1, 1]])
    ctx.VertexPointer(2, gl.FLOAT, 0, pos)
    ctx.ColorPointer(4, gl.FLOAT, 0, col)
    ctx.EnableClientState(gl.VERTEX_ARRAY)
    ctx.EnableClientState(gl.COLOR_ARRAY)
    ctx.DrawArrays(gl.TRIANGLES, 0, 6)
    img = ctx.ReadPixels(0, 0, 8, 8, gl.RGBA, gl.FLOAT)
    # flat: the third vertex of each triangle is lit with its own color as dcm
    # 0.2 * 0.2 + (1, 0, 0) * 1 -> red clamped to 1
    np.testing.assert_allclose(img[1, 1], [1.0, 0.04, 0.04, 1.0], atol=1e-6)
    np.testing.assert_allclose(img[6, 6], [0.04, 0.04, 1.0, 1.0], atol=1e-6)


def test_vertex_program_mode_ignores_lighting():
    ctx = ctx_for("numpy")
    prog = "!!VP1.0\nMOV o[HPOS], v[OPOS];\nMOV o[COL0], v[COL0];\nEND"
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(prog), prog)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    ctx.Enable(gl.LIGHTING)
    ctx.Enable(gl.LIGHT0)
    big_triangle(ctx, color=(0.25, 0.5, 0.75, 1.0))
    np.testing.assert_allclose(pixel(ctx), [0.25, 0.5, 0.75, 1.0], atol=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_texgen_object_linear_through_a_draw(engine):
    ctx = ctx_for(engine, size=8)
    tid = int(ctx.GenTextures(1)[0])
    ctx.BindTexture(gl.TEXTURE_1D, tid)
    texels = np.float32([[0, 0, 0, 1], [0.25, 0, 0, 1], [0.5, 0, 0, 1], [1, 0, 0, 1]])
    ctx.TexImage1D(gl.TEXTURE_1D, 0, gl.RGBA, 4, 0, gl.RGBA, gl.FLOAT, texels)
    ctx.TexParameteri(gl.TEXTURE_1D, gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    ctx.TexParameteri(gl.TEXTURE_1D, gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    ctx.Enable(gl.TEXTURE_1D)
    ctx.TexGeni(gl.S, gl.TEXTURE_GEN_MODE, gl.OBJECT_LINEAR)
    ctx.TexGenfv(gl.S, gl.OBJECT_PLANE, [0.25, 0, 0, 0.25])    # s = (x + 1) / 4
    ctx.Enable(gl.TEXTURE_GEN_S)
    # the texture matrix applies after generation: scale s by 2 -> s = (x + 1) / 2
    ctx.MatrixMode(gl.TEXTURE)
    ctx.Scalef(2, 1, 1)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.TexCoord1f(0.9)                        # replaced by the generated s
    ctx.Begin(gl.QUADS)
    for p in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        ctx.Vertex2f(*p)
    ctx.End()
    img = ctx.ReadPixels(0, 0, 8, 8, gl.RGBA, gl.FLOAT)
    # pixel column px: x = (px + 0.5) / 4 - 1, s = (px + 0.5) / 8, texel floor(4 s) = px // 2
    # (texels are stored with 8 bits: k / 255)
    np.testing.assert_allclose(img[3, :, 0], np.round(texels[np.arange(8) // 2, 0] * 255) / 255,
                               rtol=0, atol=1e-7)
    assert ctx.IsEnabled(gl.TEXTURE_GEN_S) and not ctx.IsEnabled(gl.TEXTURE_GEN_T)
    ctx.ActiveTexture(gl.TEXTURE1)
    assert not ctx.IsEnabled(gl.TEXTURE_GEN_S)     # per texture unit


def test_texgen_state_commands():
    ctx = Context(2, 2)
    np.testing.assert_array_equal(ctx.GetTexGenfv(gl.T, gl.EYE_PLANE), [0, 1, 0, 0])
    assert ctx.GetTexGeniv(gl.Q, gl.TEXTURE_GEN_MODE)[0] == gl.EYE_LINEAR
    ctx.Translatef(1, 0, 0)
    ctx.TexGenfv(gl.S, gl.EYE_PLANE, [1, 0, 0, 0])
    np.testing.assert_allclose(ctx.GetTexGenfv(gl.S, gl.EYE_PLANE), [1, 0, 0, -1])
    ctx.TexGeni(gl.R, gl.TEXTURE_GEN_MODE, gl.SPHERE_MAP)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.TexGeni(gl.S, gl.OBJECT_PLANE, 1)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.TexGeni(gl.R, gl.TEXTURE_GEN_MODE, gl.REFLECTION_MAP)
    assert ctx.GetError() == gl.NO_ERROR
    assert ctx.GetTexGeniv(gl.R, gl.TEXTURE_GEN_MODE)[0] == gl.REFLECTION_MAP
    ctx.Enable(gl.TEXTURE_GEN_Q)
    assert ctx.GetFloatv(gl.TEXTURE_GEN_Q)[0] == 1.0


def test_lighting_state_queries_and_caps():
    ctx = Context(2, 2)
    for cap in (gl.LIGHTING, gl.COLOR_MATERIAL, gl.NORMALIZE, gl.RESCALE_NORMAL, gl.LIGHT7):
        assert not ctx.IsEnabled(cap)
        ctx.Enable(cap)
        assert ctx.IsEnabled(cap)
        ctx.Disable(cap)
    assert ctx.GetIntegerv(gl.MAX_LIGHTS)[0] == 8
    np.testing.assert_allclose(ctx.GetFloatv(gl.LIGHT_MODEL_AMBIENT), [0.2, 0.2, 0.2, 1])
    ctx.ColorMaterial(gl.FRONT, gl.LIGHT0)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.Begin(gl.TRIANGLES)
    ctx.ColorMaterial(gl.FRONT, gl.AMBIENT)
    ctx.End()
    assert ctx.GetError() == gl.INVALID_OPERATION


def _lit_scene(engine):
    ctx = Context(24, 24, color="float32", depth=False, engine=engine, strict=True)
    rng = np.random.default_rng(7)
    ctx.Enable(gl.LIGHTING)
    ctx.LightModeli(gl.LIGHT_MODEL_TWO_SIDE, 1)
    ctx.LightModeli(gl.LIGHT_MODEL_LOCAL_VIEWER, 1)
    ctx.LightModeli(gl.LIGHT_MODEL_COLOR_CONTROL, gl.SEPARATE_SPECULAR_COLOR)
    ctx.Materialfv(gl.FRONT_AND_BACK, gl.SPECULAR, [0.6, 0.5, 0.4, 1.0])
    ctx.Materialf(gl.FRONT, gl.SHININESS, 33.0)
    ctx.Materialf(gl.BACK, gl.SHININESS, 5.0)
    ctx.Translatef(0.1, 0.0, -2.0)
    for i in range(8):
        ctx.Enable(gl.LIGHT0 + i)
        ctx.Lightfv(gl.LIGHT0 + i, gl.DIFFUSE, list(rng.uniform(0, 0.4, 4)))
        ctx.Lightfv(gl.LIGHT0 + i, gl.SPECULAR, list(rng.uniform(0, 0.4, 4)))
        ctx.Lightfv(gl.LIGHT0 + i, gl.POSITION, list(np.r_[rng.uniform(-2, 2, 3), i % 2]))
        if i % 3 == 0:
            ctx.Lightf(gl.LIGHT0 + i, gl.SPOT_CUTOFF, 40.0)
            ctx.Lightf(gl.LIGHT0 + i, gl.SPOT_EXPONENT, 9.0)
            ctx.Lightfv(gl.LIGHT0 + i, gl.SPOT_DIRECTION, list(rng.normal(size=3)))
        ctx.Lightf(gl.LIGHT0 + i, gl.LINEAR_ATTENUATION, 0.3)
    ctx.Enable(gl.COLOR_MATERIAL)
    ctx.Enable(gl.RESCALE_NORMAL)
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Frustum(-1, 1, -1, 1, 1, 10)
    ctx.MatrixMode(gl.MODELVIEW)
    tid = int(ctx.GenTextures(1)[0])
    ctx.BindTexture(gl.TEXTURE_2D, tid)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 4, 4, 0, gl.RGBA, gl.FLOAT,
                   rng.uniform(0, 1, (4, 4, 4)).astype(np.float32))
    ctx.TexParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    ctx.Enable(gl.TEXTURE_2D)
    ctx.TexGeni(gl.S, gl.TEXTURE_GEN_MODE, gl.SPHERE_MAP)
    ctx.TexGeni(gl.T, gl.TEXTURE_GEN_MODE, gl.SPHERE_MAP)
    ctx.Enable(gl.TEXTURE_GEN_S)
    ctx.Enable(gl.TEXTURE_GEN_T)
    n = 30
    pos = rng.uniform(-0.8, 0.8, (n, 3)).astype(np.float32)
    nrm = rng.normal(size=(n, 3)).astype(np.float32)
    col = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    ctx.VertexPointer(3, gl.FLOAT, 0, pos)
    ctx.NormalPointer(gl.FLOAT, 0, nrm)
    ctx.ColorPointer(4, gl.FLOAT, 0, col)
    for a in (gl.VERTEX_ARRAY, gl.NORMAL_ARRAY, gl.COLOR_ARRAY):
        ctx.EnableClientState(a)
    ctx.DrawArrays(gl.TRIANGLES, 0, n)
    return ctx.ReadPixels(0, 0, 24, 24, gl.RGBA, gl.FLOAT)


def test_lit_textured_scene_engines_bit_identical():
    a, b = _lit_scene("numpy"), _lit_scene("numba")
    assert np.count_nonzero(a[..., 3]) > 50          # the scene covers pixels
    np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
