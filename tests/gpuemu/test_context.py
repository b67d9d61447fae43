"""The GL context: GL-named entry points, errors, the Pythonic layer, and whole draws whose
results follow from the spec (GL 1.4 chapters 2-4, NV_vertex_program)."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.context import Context
from gpuemu.errors import GLError


def _tri(ctx, pts, color=(1, 0, 0, 1)):
    ctx.Begin(gl.TRIANGLES)
    ctx.Color4f(*color)
    for p in pts:
        ctx.Vertex2f(*p)
    ctx.End()


def _img(ctx):
    return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)


def test_immediate_triangle_and_readpixels_rows_bottom_to_top():
    ctx = Context(8, 8, color="float32")
    # lower half of the window only: y in [-1, 0] in NDC -> rows 0..3
    ctx.Begin(gl.QUADS)
    ctx.Color4f(0.25, 0.5, 0.75, 1.0)
    for p in ((-1, -1), (1, -1), (1, 0), (-1, 0)):
        ctx.Vertex2f(*p)
    ctx.End()
    img = _img(ctx)
    assert ctx.GetError() == gl.NO_ERROR
    assert np.all(img[:4] == np.float32([0.25, 0.5, 0.75, 1.0]))
    assert np.all(img[4:] == 0)
    s = ctx.last_draw
    assert (s.vertices, s.primitives, s.triangles, s.fragments, s.written) == (4, 1, 2, 32, 32)


def test_rgba8_quantizes_colors():
    ctx = Context(4, 4)
    _tri(ctx, ((-1, -1), (3, -1), (-1, 3)), color=(0.5, 0.2, 1.0, 1.0))
    px = ctx.ReadPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE)
    assert px[0, 0].tolist() == [128, 51, 255, 255]      # round(c * 255), §2.13.9


def test_errors_are_recorded_in_order_and_clear():
    ctx = Context(4, 4)
    ctx.Enable(0x1234)                                 # not a cap
    ctx.DepthFunc(gl.TRIANGLES)                        # not a compare function
    ctx.Viewport(0, 0, -1, 4)
    assert ctx.GetError() == gl.INVALID_ENUM
    assert ctx.GetError() == gl.INVALID_VALUE
    assert ctx.GetError() == gl.NO_ERROR
    assert ctx.ops.depth.func == gl.LESS               # the command was ignored


def test_commands_between_begin_and_end_are_invalid_operation():
    ctx = Context(4, 4)
    ctx.Begin(gl.TRIANGLES)
    ctx.Enable(gl.BLEND)
    ctx.Vertex2f(0, 0)
    ctx.End()
    assert ctx.GetError() == gl.INVALID_OPERATION
    assert gl.BLEND not in ctx.enables
    ctx.End()                                          # End without Begin
    assert ctx.GetError() == gl.INVALID_OPERATION


def test_strict_mode_raises():
    ctx = Context(4, 4, strict=True)
    with pytest.raises(GLError) as e:
        ctx.BlendEquation(gl.ONE)
    assert e.value.code == gl.INVALID_ENUM
    ctx.MatrixMode(gl.PROJECTION)
    ctx.PushMatrix()
    with pytest.raises(GLError) as e:
        ctx.PushMatrix()                               # projection stack depth is 2
    assert e.value.code == gl.STACK_OVERFLOW


def _mesh(n, rng):
    g = np.linspace(-1, 1, n)
    X, Y = np.meshgrid(g, g)
    X[1:-1, 1:-1] += rng.uniform(-0.3, 0.3, (n - 2, n - 2)) * (2 / (n - 1))
    Y[1:-1, 1:-1] += rng.uniform(-0.3, 0.3, (n - 2, n - 2)) * (2 / (n - 1))
    pos = np.c_[X.ravel(), Y.ravel()].astype(np.float32)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tris = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                           np.stack([a, d, c], -1).reshape(-1, 3)])
    return pos, tris


def test_additive_mesh_blends_each_pixel_once():
    ctx = Context(40, 30, color="float32")
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.ONE, gl.ONE)
    pos, tris = _mesh(11, np.random.default_rng(0))
    col = np.tile(np.float32([0.25, 0.125, 0.0625, 0.5]), (pos.shape[0], 1))
    st = ctx.draw(gl.TRIANGLES, pos, color=col, indices=tris.ravel())
    img = _img(ctx)
    assert np.all(img == np.float32([0.25, 0.125, 0.0625, 0.5]))   # no cracks, no doubles
    assert st.fragments == 40 * 30 and st.blended == 40 * 30
    assert st.vertices == pos.shape[0]                 # each element transformed once


def test_gl_named_arrays_and_python_layer_agree():
    rng = np.random.default_rng(2)
    pos = rng.uniform(-1.2, 1.2, (30, 3)).astype(np.float32)
    col = rng.uniform(0, 1, (30, 4)).astype(np.float32)
    ind = rng.integers(0, 30, 45).astype(np.uint16)
    a = Context(32, 32, color="float32")
    a.Enable(gl.BLEND)
    a.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    a.VertexPointer(3, gl.FLOAT, 0, pos)
    a.ColorPointer(4, gl.FLOAT, 0, col)
    a.EnableClientState(gl.VERTEX_ARRAY)
    a.EnableClientState(gl.COLOR_ARRAY)
    a.DrawElements(gl.TRIANGLES, 45, gl.UNSIGNED_SHORT, ind)
    b = Context(32, 32, color="float32")
    b.Enable(gl.BLEND)
    b.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    b.draw(gl.TRIANGLES, pos, color=col, indices=ind)
    c = Context(32, 32, color="float32")           # immediate mode, one Vertex per element
    c.Enable(gl.BLEND)
    c.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    c.Begin(gl.TRIANGLES)
    for i in ind:
        c.Color4fv(col[i])
        c.Vertex3fv(pos[i])
    c.End()
    assert a.GetError() == gl.NO_ERROR and _img(a).any()
    assert np.array_equal(_img(a), _img(b)) and np.array_equal(_img(a), _img(c))


def test_interleaved_ubyte_colors_with_stride():
    rec = np.zeros(3, dtype=[("xy", np.float32, 2), ("rgba", np.uint8, 4)])
    rec["xy"] = [(-1, -1), (3, -1), (-1, 3)]
    rec["rgba"] = [(255, 0, 51, 255)] * 3
    raw = rec.view(np.uint8)
    ctx = Context(2, 2, color="float32")
    ctx.VertexPointer(2, gl.FLOAT, rec.itemsize, raw)
    ctx.ColorPointer(4, gl.UNSIGNED_BYTE, rec.itemsize, raw[8:])
    ctx.EnableClientState(gl.VERTEX_ARRAY)
    ctx.EnableClientState(gl.COLOR_ARRAY)
    ctx.DrawArrays(gl.TRIANGLES, 0, 3)
    np.testing.assert_allclose(_img(ctx)[0, 0], [1.0, 0.0, 0.2, 1.0], atol=1e-7)


def test_culling_and_front_face():
    ctx = Context(8, 8, color="float32")
    ctx.Enable(gl.CULL_FACE)                          # CullFace(BACK) initially
    cw = ((-1, -1), (-1, 1), (1, -1))
    _tri(ctx, cw)
    assert ctx.last_draw.culled == 1 and ctx.last_draw.fragments == 0
    ctx.FrontFace(gl.CW)
    _tri(ctx, cw)
    assert ctx.last_draw.culled == 0 and ctx.last_draw.fragments > 0


def test_flat_shading_uses_provoking_vertex():
    ctx = Context(8, 8, color="float32")
    ctx.ShadeModel(gl.FLAT)
    ctx.Begin(gl.TRIANGLE_STRIP)
    for c, p in zip(((1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1), (1, 1, 0, 1)),
                    ((-1, -1), (1, -1), (-1, 1), (1, 1))):
        ctx.Color4f(*c)
        ctx.Vertex2f(*p)
    ctx.End()
    img = _img(ctx)
    assert img[0, 0].tolist() == [0, 0, 1, 1]          # triangle 0: vertex 3 (i + 2)
    assert img[7, 7].tolist() == [1, 1, 0, 1]          # triangle 1: vertex 4


def test_smooth_color_is_perspective_correct():
    ctx = Context(16, 16, color="float32")
    ctx.Begin(gl.TRIANGLES)
    ctx.Color4f(1, 0, 0, 1)
    ctx.Vertex4f(-1, -1, 0, 1)
    ctx.Color4f(0, 1, 0, 1)
    ctx.Vertex4f(4, -4, 0, 4)                          # window (16, 0), w = 4
    ctx.Color4f(0, 0, 1, 1)
    ctx.Vertex4f(-1, 1, 0, 1)
    ctx.End()
    img = _img(ctx)
    # at pixel (7, 4): window barycentrics from the window vertices (0,0), (16,0), (0,16)
    cx, cy = 7.5, 4.5
    a = np.array([1 - cx / 16 - cy / 16, cx / 16, cy / 16])
    w = np.array([1, 4, 1.0])
    want = (a / w) / (a / w).sum()
    np.testing.assert_allclose(img[4, 7, :3], want, atol=1e-6)


def test_colors_clamped_before_interpolation():
    ctx = Context(16, 1, color="float32")
    ctx.Begin(gl.QUADS)
    ctx.Color4f(-1, 0, 0, 1)
    ctx.Vertex2f(-1, -1)
    ctx.Color4f(3, 0, 0, 1)
    ctx.Vertex2f(1, -1)
    ctx.Vertex2f(1, 1)
    ctx.Color4f(-1, 0, 0, 1)
    ctx.Vertex2f(-1, 1)
    ctx.End()
    r = _img(ctx)[0, :, 0]
    np.testing.assert_allclose(r, (np.arange(16) + 0.5) / 16, atol=1e-6)   # clamp(-1)=0..1


def test_near_plane_clipping_with_frustum():
    ctx = Context(16, 16, color="float32", strict=True)
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Frustum(-1, 1, -1, 1, 1, 10)
    ctx.MatrixMode(gl.MODELVIEW)
    # a big floor quad y = -0.5 from behind the eye (z = 2) to beyond the far plane
    ctx.Begin(gl.QUADS)
    ctx.Color4f(1, 1, 1, 1)
    for p in ((-2, -0.5, 2), (2, -0.5, 2), (2, -0.5, -20), (-2, -0.5, -20)):
        ctx.Vertex3f(*p)
    ctx.End()
    img = _img(ctx)
    assert ctx.last_draw.clipped == 2
    assert np.isfinite(img).all()
    # The floor y = -0.5 is visible from the near plane (z = -1: yd = -0.5) to the far plane
    # (z = -10: yd = -0.05); row j has yd = (j + 0.5) / 8 - 1, so rows 4..7 exactly.
    assert img[:, 8, 0].tolist() == [0.0] * 4 + [1.0] * 4 + [0.0] * 8


def test_matrix_commands_follow_the_spec_matrices():
    ctx = Context(4, 4)
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Ortho(0, 4, 0, 2, -1, 1)
    want = np.array([[0.5, 0, 0, -1], [0, 1, 0, -1], [0, 0, -1, 0], [0, 0, 0, 1]], np.float32)
    assert np.array_equal(ctx.matrices.projection.top, want)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.LoadMatrixf(np.arange(16, dtype=np.float32))     # column-major
    assert ctx.matrices.modelview.top[0].tolist() == [0, 4, 8, 12]
    ctx.PopMatrix()
    assert ctx.GetError() == gl.STACK_UNDERFLOW


VP_MVP = """!!VP1.0
DP4 o[HPOS].x, c[0], v[OPOS];
DP4 o[HPOS].y, c[1], v[OPOS];
DP4 o[HPOS].z, c[2], v[OPOS];
DP4 o[HPOS].w, c[3], v[OPOS];
MOV o[COL0], c[8];
MOV o[BFC0], c[9];
END
"""


def _vp_ctx(**kw):
    ctx = Context(8, 8, color="float32", **kw)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(VP_MVP), VP_MVP.encode())
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 0, gl.MODELVIEW_PROJECTION_NV, gl.IDENTITY_NV)
    ctx.ProgramParameter4fNV(gl.VERTEX_PROGRAM_NV, 8, 1, 0, 0, 1)
    ctx.ProgramParameter4fNV(gl.VERTEX_PROGRAM_NV, 9, 0, 1, 0, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    return ctx


def test_track_matrix_rows_of_mvp():
    ctx = _vp_ctx()
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Ortho(-2, 2, -1, 1, -1, 1)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.Translatef(0.5, 0.25, 0)
    P = np.diag([0.5, 1.0, -1.0, 1.0])
    M = np.eye(4)
    M[:3, 3] = (0.5, 0.25, 0)
    assert np.array_equal(ctx.params[0:4], (P @ M).astype(np.float32))   # rows of P·M
    ctx.ProgramParameter4fNV(gl.VERTEX_PROGRAM_NV, 2, 0, 0, 0, 0)
    assert ctx.GetError() == gl.INVALID_OPERATION
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 0, gl.NONE, gl.IDENTITY_NV)
    assert np.array_equal(ctx.params[0:4], (P @ M).astype(np.float32))   # last values stay
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 3, gl.MODELVIEW, gl.IDENTITY_NV)
    assert ctx.GetError() == gl.INVALID_VALUE


def test_vertex_program_draw_matches_fixed_function():
    quad = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5))
    a = _vp_ctx()
    a.MatrixMode(gl.MODELVIEW)
    a.Rotatef(30, 0, 0, 1)
    _tri(a, quad, color=(0, 0, 0, 0))                 # COL0 comes from c[8]
    b = Context(8, 8, color="float32")
    b.MatrixMode(gl.MODELVIEW)
    b.Rotatef(30, 0, 0, 1)
    _tri(b, quad, color=(1, 0, 0, 1))
    assert a.GetError() == gl.NO_ERROR
    assert np.array_equal(_img(a) > 0, _img(b) > 0) and _img(a)[..., 0].sum() > 0


def test_two_sided_color_selects_bfc0_for_back_faces():
    cw = ((-1, -1), (-1, 1), (1, -1))
    ctx = _vp_ctx()
    _tri(ctx, cw)
    assert _img(ctx)[0, 0].tolist() == [1, 0, 0, 1]          # two-side off: front colors
    ctx.Enable(gl.VERTEX_PROGRAM_TWO_SIDE_NV)
    _tri(ctx, cw)
    assert _img(ctx)[0, 0].tolist() == [0, 1, 0, 1]          # back facing -> BFC0
    _tri(ctx, ((-1, -1), (1, -1), (-1, 1)))
    assert _img(ctx)[0, 0].tolist() == [1, 0, 0, 1]          # front facing -> COL0


def test_vertex_program_errors():
    ctx = Context(4, 4)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 0, 5, b"!!VP1.0 END")
    assert ctx.GetError() == gl.INVALID_VALUE
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 2, 30, b"!!VP1.0 MOV R0, R1; END")  # no HPOS
    assert ctx.GetError() == gl.INVALID_OPERATION
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    _tri(ctx, ((-1, -1), (1, -1), (-1, 1)))
    assert ctx.GetError() == gl.INVALID_OPERATION             # no valid program bound


def test_texture_modulate_and_disabled_unit():
    ctx = Context(4, 4, color="float32", strict=True)
    ctx.BindTexture(gl.TEXTURE_2D, 1)
    texels = np.array([[[255, 0, 0, 255], [0, 255, 0, 255]],
                       [[0, 0, 255, 255], [255, 255, 255, 255]]], np.uint8)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, 2, 2, 0, gl.RGBA, gl.UNSIGNED_BYTE, texels)
    ctx.TexParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    ctx.TexParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    ctx.Enable(gl.TEXTURE_2D)
    pos = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)
    st = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    col = np.tile(np.float32([0.5, 0.5, 0.5, 1]), (4, 1))
    ctx.draw(gl.QUADS, pos, color=col, texcoord={0: st})
    img = _img(ctx)
    # window pixel (i, j) samples texel (i // 2, j // 2), times the primary color (MODULATE)
    assert img[0, 0].tolist() == [0.5, 0, 0, 1] and img[0, 3].tolist() == [0, 0.5, 0, 1]
    assert img[3, 0].tolist() == [0, 0, 0.5, 1] and img[3, 3].tolist() == [0.5, 0.5, 0.5, 1]
    ctx.Disable(gl.TEXTURE_2D)
    ctx.draw(gl.QUADS, pos, color=col, texcoord={0: st})
    assert np.all(_img(ctx) == np.float32([0.5, 0.5, 0.5, 1]))


class _HalfKill:
    """A fragment-shading configuration: blue, discarding the left half of the window."""

    texture_units = ()

    def shade(self, frags, textures):
        n = len(frags)
        return np.tile(np.float32([0, 0, 1, 1]), (n, 1)), frags.x >= 4


def test_pluggable_fragment_shader_toggled_by_enable():
    ctx = Context(8, 8, color="float32")
    ctx.set_fragment_shader(_HalfKill(), when=gl.REGISTER_COMBINERS_NV)
    full = ((-1, -1), (3, -1), (-1, 3))
    _tri(ctx, full, color=(1, 0, 0, 1))
    assert np.all(_img(ctx)[..., 0] == 1)                    # not enabled: texenv
    ctx.Enable(gl.REGISTER_COMBINERS_NV)
    _tri(ctx, full, color=(1, 0, 0, 1))
    img = _img(ctx)
    assert np.all(img[:, 4:] == np.float32([0, 0, 1, 1])) and np.all(img[:, :4, 0] == 1)
    assert ctx.last_draw.killed == 32 and ctx.last_draw.written == 32


def test_depth_test_through_context():
    ctx = Context(4, 4, color="float32")
    ctx.Enable(gl.DEPTH_TEST)
    ctx.Clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT)
    full = ((-1, -1, 0.5), (3, -1, 0.5), (-1, 3, 0.5))
    for z, c in ((0.0, (1, 0, 0, 1)), (0.5, (0, 1, 0, 1)), (-0.5, (0, 0, 1, 1))):
        ctx.Begin(gl.TRIANGLES)
        ctx.Color4f(*c)
        for x, y, _ in full:
            ctx.Vertex3f(x, y, z)
        ctx.End()
    assert _img(ctx)[2, 2].tolist() == [0, 0, 1, 1]          # the nearest one (z = -0.5)
    d = ctx.ReadPixels(0, 0, 1, 1, gl.DEPTH_COMPONENT, gl.FLOAT)
    np.testing.assert_allclose(d[0, 0], 0.25, atol=1e-6)       # zw = (zd + 1) / 2


def test_points_and_lines_are_drawn():
    # Points and lines are rasterized (tests/gpuemu/test_context_points_lines.py); a bad
    # primitive mode is still INVALID_ENUM.
    ctx = Context(4, 4)
    ctx.Begin(gl.LINES)
    ctx.Vertex2f(-1, 0.1)
    ctx.Vertex2f(1, 0.1)
    ctx.End()
    assert ctx.last_draw.fragments == 4 and ctx.GetError() == gl.NO_ERROR
    ctx.Begin(0x77)
    assert ctx.GetError() == gl.INVALID_ENUM


def _scene(ctx):
    rng = np.random.default_rng(8)
    pos = np.c_[rng.uniform(-1.3, 1.3, (60, 2)), rng.uniform(-1, 1, (60, 1)),
                rng.uniform(0.6, 1.5, (60, 1))].astype(np.float32)
    col = rng.uniform(0, 1, (60, 4)).astype(np.float32)
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    ctx.Enable(gl.DEPTH_TEST)
    ctx.DepthFunc(gl.LEQUAL)
    ctx.Clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT)
    ctx.draw(gl.TRIANGLES, pos, color=col)
    ctx.draw(gl.TRIANGLE_STRIP, pos[::-1], color=col)
    return _img(ctx), ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.DEPTH_COMPONENT, gl.FLOAT)


@pytest.mark.parametrize("color", ["rgba8", "float32"])
def test_numba_and_numpy_engines_give_identical_images(color):
    a = _scene(Context(24, 20, color=color, engine="numba"))
    b = _scene(Context(24, 20, color=color, engine="numpy"))
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()


def test_vertex_attrib_arrays_override_aliased_conventional_arrays():
    prog = b"!!VP1.0 MOV o[HPOS], v[0]; MOV o[COL0], v[3]; END"
    ctx = Context(2, 2, color="float32", strict=True)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 5, len(prog), prog)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 5)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    pos = np.float32([[-1, -1, 0, 1], [3, -1, 0, 1], [-1, 3, 0, 1]])
    conv = np.float32([[1, 0, 0, 1]] * 3)
    generic = np.uint8([[0, 255, 0, 255]] * 3)
    ctx.VertexAttribPointerNV(0, 4, gl.FLOAT, 0, pos)
    ctx.ColorPointer(4, gl.FLOAT, 0, conv)
    ctx.EnableClientState(gl.COLOR_ARRAY)
    ctx.EnableClientState(gl.VERTEX_ATTRIB_ARRAY0_NV)
    ctx.DrawArrays(gl.TRIANGLES, 0, 3)
    assert _img(ctx)[0, 0].tolist() == [1, 0, 0, 1]      # attrib 3 disabled: COLOR_ARRAY
    ctx.VertexAttribPointerNV(3, 4, gl.UNSIGNED_BYTE, 0, generic)
    ctx.EnableClientState(gl.VERTEX_ATTRIB_ARRAY0_NV + 3)
    ctx.DrawArrays(gl.TRIANGLES, 0, 3)
    assert _img(ctx)[0, 0].tolist() == [0, 1, 0, 1]      # attrib array 3 wins, ubyte / 255


def test_vertex_attrib_zero_provokes_in_immediate_mode():
    prog = b"!!VP1.0 MOV o[HPOS], v[0]; MOV o[COL0], v[6]; END"
    ctx = Context(2, 2, color="float32", strict=True)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(prog), prog)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    ctx.Begin(gl.TRIANGLES)
    ctx.VertexAttrib3fNV(6, 0.25, 0.5, 0.75)              # fills w = 1
    for x, y in ((-1, -1), (3, -1), (-1, 3)):
        ctx.VertexAttrib2fNV(0, x, y)
    ctx.End()
    assert _img(ctx)[1, 1].tolist() == [0.25, 0.5, 0.75, 1.0]
    assert ctx.last_draw.vertices == 3


def test_execute_state_program_writes_parameters():
    vsp = b"!!VSP1.0 ADD c[10], v[0], c[11]; END"
    ctx = Context(2, 2, strict=True)
    ctx.ProgramParameter4fNV(gl.VERTEX_PROGRAM_NV, 11, 1, 2, 3, 4)
    ctx.LoadProgramNV(gl.VERTEX_STATE_PROGRAM_NV, 3, len(vsp), vsp)
    ctx.ExecuteProgramNV(gl.VERTEX_STATE_PROGRAM_NV, 3, np.float32([0.5, 0.5, 0.5, 0.5]))
    assert ctx.params[10].tolist() == [1.5, 2.5, 3.5, 4.5]
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 8, gl.MODELVIEW, gl.IDENTITY_NV)
    with pytest.raises(GLError) as e:                      # c[10] is now tracked
        ctx.ExecuteProgramNV(gl.VERTEX_STATE_PROGRAM_NV, 3, np.zeros(4, np.float32))
    assert e.value.code == gl.INVALID_OPERATION


def test_track_inverse_transpose():
    ctx = Context(2, 2, strict=True)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.Scalef(2, 4, 8)
    ctx.Translatef(1, 2, 3)
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 4, gl.MODELVIEW, gl.INVERSE_TRANSPOSE_NV)
    M = np.diag([2.0, 4, 8, 1]) @ np.array([[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3],
                                            [0, 0, 0, 1.0]])
    np.testing.assert_allclose(ctx.params[4:8], np.linalg.inv(M).T, rtol=1e-6)


def test_pythonic_draw_records_gl_errors_too():
    ctx = Context(4, 4)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)                   # no program bound
    st = ctx.draw(gl.TRIANGLES, np.zeros((3, 2), np.float32))
    assert ctx.GetError() == gl.INVALID_OPERATION and st.fragments == 0
    with pytest.raises(ValueError, match="primitive mode"):
        ctx.draw(gl.RGBA, np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match="shape"):
        ctx.draw(gl.TRIANGLES, np.zeros((3, 2), np.float32), color=np.zeros((2, 4)))


@pytest.mark.parametrize("mode", [gl.LINEAR, gl.EXP2])
def test_fog_factor_is_one_when_program_never_writes_fogc(mode):
    # With start = -1, end = 1 a distance of 0 (the unwritten FOGC.x) would give the LINEAR
    # factor 0.5; the spec forces 1.
    prog = b"!!VP1.0 MOV o[HPOS], v[0]; MOV o[COL0], v[3]; END"
    ctx = Context(2, 2, color="float32", strict=True)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(prog), prog)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    ctx.Enable(gl.FOG)
    ctx.Fogi(gl.FOG_MODE, mode)
    ctx.Fogf(gl.FOG_START, -1.0)
    ctx.Fogf(gl.FOG_END, 1.0)
    ctx.Fogfv(gl.FOG_COLOR, [0, 0, 1, 1])
    _tri(ctx, ((-1, -1), (3, -1), (-1, 3)), color=(1, 0, 0, 1))
    assert _img(ctx)[0, 0].tolist() == [1, 0, 0, 1]      # f = 1: no fog color at all


def test_queries():
    ctx = Context(8, 4)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.Translatef(1, 2, 3)
    mv = ctx.GetFloatv(gl.MODELVIEW_MATRIX)
    assert mv[12:15].tolist() == [1, 2, 3]                 # column-major: translation last
    assert ctx.GetIntegerv(gl.VIEWPORT).tolist() == [0, 0, 8, 4]
    ctx.Color3f(0.5, 0.25, 1)
    assert ctx.GetFloatv(gl.CURRENT_COLOR).tolist() == [0.5, 0.25, 1, 1]
    assert ctx.GetVertexAttribfvNV(3, gl.CURRENT_ATTRIB_NV).tolist() == [0.5, 0.25, 1, 1]
    ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 4, gl.PROJECTION, gl.TRANSPOSE_NV)
    assert ctx.GetTrackMatrixivNV(gl.VERTEX_PROGRAM_NV, 4, gl.TRACK_MATRIX_NV) == gl.PROJECTION
    assert ctx.GetTrackMatrixivNV(gl.VERTEX_PROGRAM_NV, 4, gl.TRACK_MATRIX_TRANSFORM_NV) == \
        gl.TRANSPOSE_NV
    assert ctx.GetIntegerv(gl.DITHER).tolist() == [1] and ctx.GetIntegerv(gl.BLEND) == [0]
    ctx.GetFloatv(gl.TRIANGLES)
    assert ctx.GetError() == gl.INVALID_ENUM


@pytest.mark.parametrize("guard", [1.0, 16.0])
def test_viewport_smaller_than_window_bounds_the_fragments(guard):
    ctx = Context(8, 8, color="float32", guard_band=guard)
    ctx.Viewport(2, 1, 4, 3)
    _tri(ctx, ((-3, -3), (5, -3), (-3, 5)))            # covers far beyond the view volume
    lit = _img(ctx)[..., 0] > 0
    want = np.zeros((8, 8), bool)
    want[1:4, 2:6] = True
    assert np.array_equal(lit, want)


def test_capture_fragments_for_a_debugger():
    ctx = Context(4, 4, color="float32")
    ctx.capture_fragments = True
    _tri(ctx, ((-1, -1), (1, -1), (-1, 1)), color=(0, 1, 0, 1))
    frags, rgba, keep = ctx.last_fragments
    assert len(frags) == ctx.last_draw.fragments == 6       # 4 * 3 / 2 below the diagonal
    assert np.all(rgba == np.float32([0, 1, 0, 1])) and frags.front_facing.all()


class _LodProbe:
    texture_units = (0,)

    def shade(self, frags, textures):
        self.lod = textures.lod_for(0, textures.get_target(0, gl.TEXTURE_2D))
        return np.tile(np.float32([1, 1, 1, 1]), (len(frags), 1)), None


def test_plugged_shader_gets_lod_on_request():
    ctx = Context(16, 16, color="float32", strict=True)
    ctx.BindTexture(gl.TEXTURE_2D, 1)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, 64, 32, 0, gl.RGBA, gl.UNSIGNED_BYTE,
                   np.zeros((32, 64, 4), np.uint8))
    probe = _LodProbe()
    ctx.set_fragment_shader(probe)
    pos = np.float32([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    st = np.float32([[0, 0], [1, 0], [1, 1], [0, 1]])
    ctx.draw(gl.QUADS, pos, texcoord={0: st})
    # 64 texels over 16 pixels in s, 32 over 16 in t: rho = 4, lambda = 2
    np.testing.assert_allclose(probe.lod, 2.0, atol=1e-6)


class _AttrProbe:
    texture_units = ()

    def __init__(self, declared=None):
        if declared is not None:
            self.attributes_read = declared

    def shade(self, frags, textures):
        self.seen = set(frags.attrs)
        return np.tile(np.float32([1, 1, 1, 1]), (len(frags), 1)), None


@pytest.mark.parametrize("declared, want", [(None, {"COL0", "COL1", "FOGC"}),
                                            (frozenset(), {"COL0"}),
                                            ({"COL1"}, {"COL0", "COL1"}),
                                            ({"FOGC"}, {"COL0", "FOGC"})])
def test_plugged_shader_gets_only_the_colours_it_declares(declared, want):
    # A plugged stage replaces texenv, color sum and fog; without a declaration it gets the
    # secondary colour and the fog coordinate anyway, with one only what it names.
    ctx = Context(8, 8, color="float32", strict=True)
    probe = _AttrProbe(declared)
    ctx.set_fragment_shader(probe)
    ctx.Enable(gl.FOG)
    ctx.Enable(gl.COLOR_SUM)
    pos = np.float32([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    ctx.draw(gl.QUADS, pos)
    assert {k for k in probe.seen if k.startswith(("COL", "FOG"))} == want


def test_texenv_can_be_routed_for_other_targets():
    ctx = Context(2, 2)
    seen = []

    def handler(unit, pname, values):
        if pname != gl.SHADER_OPERATION_NV:
            raise GLError(gl.INVALID_ENUM, "bad pname")
        seen.append((unit, values))

    ctx.add_texenv_target(gl.TEXTURE_SHADER_NV, handler)
    ctx.ActiveTexture(gl.TEXTURE0 + 2)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.SHADER_OPERATION_NV, gl.TEXTURE_2D)
    ctx.TexEnvi(gl.TEXTURE_SHADER_NV, gl.TEXTURE_ENV_MODE, gl.TEXTURE_2D)
    assert seen == [(2, [gl.TEXTURE_2D])] and ctx.GetError() == gl.INVALID_ENUM
    ctx.TexEnvi(gl.TEXTURE_2D, gl.TEXTURE_ENV_MODE, gl.MODULATE)   # unrouted target
    assert ctx.GetError() == gl.INVALID_ENUM


def test_float32_fetch_fast_path_equals_the_byte_level_fetch():
    # Context._fetch gathers tightly packed float32 arrays as rows[idx]; it must give the bits
    # of the byte-level path (float32 -> float64 -> float32), NaNs included, and fill the
    # components the array lacks
    from gpuemu.context import Context as C, _ArrayState
    rng = np.random.default_rng(3)
    for size in (2, 3, 4):
        arr = rng.normal(size=(50, size)).astype(np.float32)
        arr[3, 0] = np.nan
        arr.view(np.uint32)[5, 0] = 0x7F800001                 # a signalling NaN
        a = _ArrayState(True, size, gl.FLOAT, 0, arr)
        idx = rng.integers(0, 50, 200).astype(np.uint32)
        fast = C._fetch(a, idx, False, (0.0, 0.0, 0.0, 1.0))
        assert C._fetch_float32_rows(a, arr, idx, np.float32, (0, 0, 0, 1)) is not None
        want = np.tile(np.float32([0, 0, 0, 1]), (idx.size, 1))
        with np.errstate(invalid="ignore"):
            want[:, :size] = arr[idx].astype(np.float64).astype(np.float32)
        np.testing.assert_array_equal(fast.view(np.uint32), want.view(np.uint32))
        # the same rows with a padding component (stride 4 (size + 1)): the byte-level path
        padded = np.zeros((50, size + 1), np.float32)
        padded[:, :size] = arr
        b = _ArrayState(True, size, gl.FLOAT, 4 * (size + 1), padded)
        assert C._fetch_float32_rows(b, padded, idx, np.float32, (0, 0, 0, 1)) is None
        with np.errstate(invalid="ignore"):
            slow = C._fetch(b, idx, False, (0.0, 0.0, 0.0, 1.0))
        np.testing.assert_array_equal(fast.view(np.uint32), slow.view(np.uint32))
