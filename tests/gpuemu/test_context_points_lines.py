"""Points, lines, stencil, logic op and polygon offset through the GL context (GL 1.4 §2.11,
§3.3-3.5.5, §4.1.5, §4.1.10). Window coordinates are made exact with Ortho(0, W, 0, H), so
expected pixels are worked from the spec's rules here."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.context import Context
from tests.gpuemu.pipeline.test_lines import diamond_exit

ENGINES = ["numba", "numpy"]


def ctx_ortho(w=16, h=16, **kw):
    ctx = Context(w, h, color="float32", **kw)
    ctx.MatrixMode(gl.PROJECTION)
    ctx.Ortho(0, w, 0, h, -1, 1)
    ctx.MatrixMode(gl.MODELVIEW)
    return ctx


def lit(ctx):
    img = ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)
    return {(int(x), int(y)) for y, x in np.argwhere(img[..., 3] > 0)}


@pytest.mark.parametrize("engine", ENGINES)
def test_line_pixels_are_the_diamond_exit_set(engine):
    rng = np.random.default_rng(11)
    for _ in range(12):
        p = rng.integers(4, 56, 4) / 4.0
        ctx = ctx_ortho(engine=engine)
        ctx.Begin(gl.LINES)
        ctx.Vertex2f(p[0], p[1])
        ctx.Vertex2f(p[2], p[3])
        ctx.End()
        assert lit(ctx) == diamond_exit(p[:2], p[2:]), p
        assert ctx.GetError() == gl.NO_ERROR


@pytest.mark.parametrize("engine", ENGINES)
def test_strip_shares_endpoints_once_and_loop_closes(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.ONE, gl.ONE)
    ctx.Color4f(0.25, 0, 0, 0.25)
    ctx.Begin(gl.LINE_STRIP)
    for v in ((2.5, 2.5), (8.5, 2.5), (8.5, 9.5)):
        ctx.Vertex2f(*v)
    ctx.End()
    img = ctx.ReadPixels(0, 0, 16, 16, gl.RGBA, gl.FLOAT)
    want = {(x, 2) for x in range(2, 8)} | {(8, y) for y in range(2, 9)}
    assert lit(ctx) == want
    assert np.all(img[..., 0][img[..., 3] > 0] == np.float32(0.25))   # each pixel once
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.Begin(gl.LINE_LOOP)
    for v in ((2.5, 2.5), (8.5, 2.5), (8.5, 9.5)):
        ctx.Vertex2f(*v)
    ctx.End()
    closing = diamond_exit((8.5, 9.5), (2.5, 2.5))
    assert lit(ctx) == want | closing


@pytest.mark.parametrize("engine", ENGINES)
def test_stipple_runs_on_through_a_strip_and_resets_for_lines(engine):
    pattern = 0b1100_1010_0111_0001
    strip = ctx_ortho(engine=engine)
    strip.Enable(gl.LINE_STIPPLE)
    strip.LineStipple(2, pattern)
    strip.Begin(gl.LINE_STRIP)
    for x in (0.5, 5.5, 12.5):
        strip.Vertex2f(x, 3.5)
    strip.End()
    # one counter over both segments: the fragment at x gets s = x, bit floor(x / 2).
    assert lit(strip) == {(x, 3) for x in range(12) if (pattern >> (x // 2)) & 1}
    sep = ctx_ortho(engine=engine)
    sep.Enable(gl.LINE_STIPPLE)
    sep.LineStipple(2, pattern)
    sep.Begin(gl.LINES)
    for x in (0.5, 5.5, 5.5, 12.5):
        sep.Vertex2f(x, 3.5)
    sep.End()
    want = {(x, 3) for x in range(5) if (pattern >> (x // 2)) & 1} | \
        {(x, 3) for x in range(5, 12) if (pattern >> ((x - 5) // 2)) & 1}
    assert lit(sep) == want


@pytest.mark.parametrize("engine", ENGINES)
def test_wide_line_through_context(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.LineWidth(2.6)                     # rounds to 3
    ctx.Begin(gl.LINES)
    ctx.Vertex2f(3.5, 6.5)
    ctx.Vertex2f(9.5, 6.5)
    ctx.End()
    assert lit(ctx) == {(x, y) for x in range(3, 9) for y in (5, 6, 7)}


@pytest.mark.parametrize("engine", ENGINES)
def test_line_attributes_perspective_correct(engine):
    # Clip coordinates given directly (identity matrices): w differs at the ends.
    ctx = Context(32, 4, color="float32", engine=engine)
    wa, wb = 1.0, 4.0
    xa, xb = -0.9, 0.8                       # NDC; window x = 16 (xd + 1)
    ctx.Begin(gl.LINES)
    ctx.Color4f(0, 0, 0, 1)
    ctx.Vertex4f(xa * wa, 0.1 * wa, 0, wa)
    ctx.Color4f(1, 0, 0, 1)
    ctx.Vertex4f(xb * wb, 0.1 * wb, 0, wb)
    ctx.End()
    img = ctx.ReadPixels(0, 0, 32, 4, gl.RGBA, gl.FLOAT)
    xwa = np.float64(np.float32(16) * np.float32(xa * wa) / np.float32(wa) + 16)
    xwb = np.float64(np.float32(16) * (np.float32(xb * wb) / np.float32(wb)) + 16)
    sa = np.floor(np.float32(xwa) * 256 + 0.5) / 256
    sb = np.floor(np.float32(xwb) * 256 + 0.5) / 256
    row = img[2]
    xs = np.flatnonzero(row[:, 3] > 0)
    assert len(xs) > 20
    for x in xs:
        t = (x + 0.5 - sa) / (sb - sa)                     # eq. 3.3 (horizontal line)
        f = (t / wb) / ((1 - t) / wa + t / wb)             # eq. 3.4, fa = 0, fb = 1
        f = min(max(f, 0.0), 1.0)        # the first centre lies before pa: t < 0, clamped
        assert abs(row[x, 0] - f) < 2e-7, x


@pytest.mark.parametrize("engine", ENGINES)
def test_points_size_clip_and_wide_points_leave_the_viewport(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.PointSize(3)
    ctx.Begin(gl.POINTS)
    ctx.Vertex2f(5.9, 2.1)
    ctx.Vertex2f(17.0, 3.0)                  # outside the volume: discarded
    ctx.End()
    assert lit(ctx) == {(i, j) for i in (4, 5, 6) for j in (1, 2, 3)}
    assert ctx.last_draw.clipped == 1
    # A wide point inside a small viewport draws outside it (only the vertex is clipped).
    ctx = Context(16, 16, color="float32", engine=engine)
    ctx.Viewport(4, 4, 8, 8)
    ctx.PointSize(4)
    ctx.Begin(gl.POINTS)
    ctx.Vertex2f(-1.0, -1.0)                 # window (4, 4): even width, centre (4, 4)
    ctx.End()
    assert lit(ctx) == {(i, j) for i in range(2, 6) for j in range(2, 6)}


@pytest.mark.parametrize("engine", ENGINES)
def test_line_clipped_at_the_volume(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.Begin(gl.LINES)
    ctx.Vertex2f(4.5, 8.5)
    ctx.Vertex2f(30.5, 8.5)                  # leaves through x = w at window x = 16
    ctx.End()
    # The clipped end (16, 8.5) is the segment's end point: perturbed, it lies in pixel 15's
    # diamond, so the half-open rule leaves pixel 15 out.
    assert lit(ctx) == diamond_exit((4.5, 8.5), (16.0, 8.5)) == {(x, 8) for x in range(4, 15)}
    assert ctx.last_draw.clipped == 1


def test_engines_identical_scene():
    rng = np.random.default_rng(4)
    pos = rng.uniform(-1.2, 1.2, (200, 4)).astype(np.float32)
    pos[:, 2] = rng.uniform(-0.9, 0.9, 200)
    pos[:, 3] = rng.uniform(0.7, 1.4, 200)
    pos[:, :3] *= pos[:, 3:]
    col = rng.uniform(0, 1, (200, 4)).astype(np.float32)
    out = []
    for engine in ENGINES:
        ctx = Context(48, 40, engine=engine, stencil=True)
        ctx.Enable(gl.DEPTH_TEST)
        ctx.Enable(gl.BLEND)
        ctx.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
        ctx.Enable(gl.STENCIL_TEST)
        ctx.StencilOp(gl.INCR, gl.DECR, gl.INCR_WRAP)
        for mode, lw in ((gl.LINES, 1), (gl.LINE_STRIP, 2), (gl.POINTS, 3)):
            ctx.LineWidth(lw)
            ctx.PointSize(lw)
            ctx.draw(mode, pos, color=col)
        out.append((ctx.framebuffer.color.copy(), ctx.framebuffer.depth.copy(),
                    ctx.framebuffer.stencil.copy()))
    for a, b in zip(*out):
        assert a.tobytes() == b.tobytes()


def test_smooth_points_and_lines_say_so():
    ctx = Context(4, 4)
    ctx.Enable(gl.LINE_SMOOTH)
    with pytest.raises(NotImplementedError, match="antialiasing"):
        ctx.draw(gl.LINES, np.zeros((2, 3), np.float32))


# ----------------------------------------------------------------------------- stencil
@pytest.mark.parametrize("engine", ENGINES)
def test_stencil_counts_overlapping_draws(engine):
    ctx = ctx_ortho(8, 8, engine=engine, stencil=True)
    ctx.Enable(gl.STENCIL_TEST)
    ctx.StencilFunc(gl.ALWAYS, 0, 0xFF)
    ctx.StencilOp(gl.KEEP, gl.KEEP, gl.INCR)
    rects = [(0, 0, 6, 6), (2, 2, 8, 8), (4, 0, 8, 4)]
    for x0, y0, x1, y1 in rects:
        ctx.Begin(gl.QUADS)
        for v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            ctx.Vertex2f(*v)
        ctx.End()
    want = np.zeros((8, 8), np.uint8)
    for x0, y0, x1, y1 in rects:
        want[y0:y1, x0:x1] += 1
    st = ctx.ReadPixels(0, 0, 8, 8, gl.STENCIL_INDEX, gl.UNSIGNED_BYTE)
    assert np.array_equal(st, want)
    # Draw only where exactly two rectangles overlap.
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.StencilFunc(gl.EQUAL, 2, 0xFF)
    ctx.StencilOp(gl.KEEP, gl.KEEP, gl.KEEP)
    ctx.Begin(gl.QUADS)
    for v in ((0, 0), (8, 0), (8, 8), (0, 8)):
        ctx.Vertex2f(*v)
    ctx.End()
    assert lit(ctx) == {(int(x), int(y)) for y, x in np.argwhere(want == 2)}
    assert ctx.GetIntegerv(gl.STENCIL_BITS).tolist() == [8]


def test_stencil_state_errors_and_queries():
    ctx = Context(2, 2, stencil=True)
    ctx.StencilFunc(gl.LESS + 100, 0, 1)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.StencilOp(gl.KEEP, gl.INCR_WRAP, gl.DECR_WRAP)
    assert ctx.GetIntegerv(gl.STENCIL_PASS_DEPTH_FAIL).tolist() == [gl.INCR_WRAP]
    ctx.LogicOp(gl.XOR)
    assert ctx.GetIntegerv(gl.LOGIC_OP_MODE).tolist() == [gl.XOR]
    ctx.LogicOp(gl.ADD)
    assert ctx.GetError() == gl.INVALID_ENUM
    ctx.PointSize(0)
    ctx.LineWidth(-1)
    assert ctx.GetError() == gl.INVALID_VALUE
    nost = Context(2, 2)
    nost.ReadPixels(0, 0, 2, 2, gl.STENCIL_INDEX, gl.UNSIGNED_BYTE)
    assert nost.GetError() == gl.INVALID_OPERATION


@pytest.mark.parametrize("engine", ENGINES)
def test_logic_op_in_context(engine):
    ctx = Context(2, 1, engine=engine)
    ctx.ClearColor(0xAC / 255, 0, 0, 0)
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.Enable(gl.COLOR_LOGIC_OP)
    ctx.LogicOp(gl.XOR)
    ctx.Color4f(0xCA / 255, 0, 0, 0)
    ctx.draw(gl.QUADS, np.float32([[-1, -1], [1, -1], [1, 1], [-1, 1]]))
    px = ctx.ReadPixels(0, 0, 2, 1, gl.RGBA, gl.UNSIGNED_BYTE)
    assert px[0, :, 0].tolist() == [0xAC ^ 0xCA] * 2


# ----------------------------------------------------------------------------- offset
@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_offset_units_and_factor(engine):
    quad = np.float32([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    ctx = Context(4, 4, engine=engine)
    ctx.Enable(gl.DEPTH_TEST)
    ctx.draw(gl.QUADS, quad)
    base = ctx.framebuffer.read_depth(raw=True).astype(np.int64)
    ctx.Enable(gl.POLYGON_OFFSET_FILL)
    ctx.PolygonOffset(0.0, -3.0)
    ctx.DepthFunc(gl.LESS)
    ctx.Color4f(0, 1, 0, 1)
    ctx.draw(gl.QUADS, quad)             # coplanar: passes only thanks to the offset
    assert ctx.last_draw.counters["passed"] == 16
    # r = one step of the 24-bit buffer: the stored value moves by exactly 3 steps.
    assert np.array_equal(ctx.framebuffer.read_depth(raw=True).astype(np.int64), base - 3)
    # factor: a slope dz/dx = 0.5 per pixel (z from 0 to 1 across 4 pixels in window depth
    # ... zw = (zd + 1) / 2, zd = x: dzw/dxw = (1/2) / (4/2) = 0.25); factor 4 -> o = 1.
    ctx2 = Context(4, 1, engine=engine)
    ctx2.Enable(gl.DEPTH_TEST)
    ctx2.DepthFunc(gl.ALWAYS)
    ctx2.Enable(gl.POLYGON_OFFSET_FILL)
    ctx2.PolygonOffset(-1.0, 0.0)
    slope = np.float32([[-1, -1, -1], [1, -1, 1], [1, 1, 1], [-1, 1, -1]])
    ctx2.draw(gl.QUADS, slope)
    d = ctx2.framebuffer.read_depth(raw=True)[0].astype(np.int64)
    zw = (np.arange(4) + 0.5) / 4.0                # zw at the centres without offset
    want = np.floor(np.clip(zw - 0.25, 0, 1) * (2 ** 24 - 1) + 0.5)
    assert np.abs(d - want).max() <= 1             # float32 window-z rounding only


# ----------------------------------------------------------------------------- PolygonMode
def quad(ctx, pts, flags=None, mode=gl.QUADS):
    ctx.Begin(mode)
    for i, v in enumerate(pts):
        if flags is not None:
            ctx.EdgeFlag(flags[i])
        ctx.Vertex2f(*v)
    ctx.End()


def outline(pts, flags=None):
    n = len(pts)
    out = set()
    for i in range(n):
        if flags is None or flags[i]:
            out |= diamond_exit(pts[i], pts[(i + 1) % n])
    return out


RECT = [(2.5, 2.5), (10.5, 2.5), (10.5, 8.5), (2.5, 8.5)]


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_mode_line_outline_and_edge_flags(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.PolygonMode(gl.FRONT_AND_BACK, gl.LINE)
    quad(ctx, RECT)
    assert lit(ctx) == outline(RECT)
    assert ctx.last_draw.fragments == len(outline(RECT)) == 28
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    flags = [True, False, True, True]                 # the edge from vertex 1 is interior
    quad(ctx, RECT, flags, mode=gl.POLYGON)
    assert lit(ctx) == outline(RECT, flags)
    # Strips ignore edge flags: every edge of every triangle is a boundary edge.
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    quad(ctx, [RECT[0], RECT[1], RECT[3], RECT[2]], [False] * 4, mode=gl.TRIANGLE_STRIP)
    assert lit(ctx) == outline([RECT[0], RECT[1], RECT[3]]) | outline([RECT[1], RECT[2],
                                                                      RECT[3]])
    assert ctx.GetIntegerv(gl.POLYGON_MODE).tolist() == [gl.LINE, gl.LINE]


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_mode_point_uses_flagged_vertices(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.PolygonMode(gl.FRONT, gl.POINT)
    quad(ctx, RECT, [True, False, True, False], mode=gl.POLYGON)
    assert lit(ctx) == {(2, 2), (10, 8)}


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_mode_line_draws_edges_made_by_clipping(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.PolygonMode(gl.FRONT, gl.LINE)
    big = [(4.5, 4.5), (20.5, 4.5), (20.5, 10.5), (4.5, 10.5)]
    quad(ctx, big)
    # Clipped at x = w (window x = 16.0, exact here): the new edge x = 16 is a boundary edge.
    clipped = [(4.5, 4.5), (16.0, 4.5), (16.0, 10.5), (4.5, 10.5)]
    want = {(x, y) for x, y in outline(clipped) if x < 16}
    assert lit(ctx) == want
    assert {(15, y) for y in range(4, 10)} <= want


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_mode_respects_culling_and_facing(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.PolygonMode(gl.BACK, gl.LINE)
    ctx.Enable(gl.CULL_FACE)                          # culls BACK before the mode applies
    quad(ctx, RECT[::-1])
    assert lit(ctx) == set()
    ctx.Disable(gl.CULL_FACE)
    quad(ctx, RECT[::-1])
    assert lit(ctx) == outline(RECT[::-1])


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_offset_line(engine):
    ctx = ctx_ortho(engine=engine)
    ctx.Enable(gl.DEPTH_TEST)
    ctx.Color4f(1, 0, 0, 1)
    quad(ctx, RECT)
    ctx.PolygonMode(gl.FRONT, gl.LINE)
    ctx.Color4f(0, 1, 0, 1)
    quad(ctx, RECT)                                   # coplanar outline: fails LESS inside
    img = ctx.ReadPixels(0, 0, 16, 16, gl.RGBA, gl.FLOAT)
    # The filled rectangle's pixels: centres 3.5..9.5 plus the left edge 2.5 in x, 3.5..7.5
    # plus the top edge 8.5 in y (top-left rule).
    inside = {(x, y) for x in range(2, 10) for y in range(3, 9)}
    green = {(int(x), int(y)) for y, x in np.argwhere(img[..., 1] > 0)}
    assert green == outline(RECT) - inside
    ctx.Enable(gl.POLYGON_OFFSET_LINE)
    ctx.PolygonOffset(0, -1)
    quad(ctx, RECT)
    img = ctx.ReadPixels(0, 0, 16, 16, gl.RGBA, gl.FLOAT)
    green = {(int(x), int(y)) for y, x in np.argwhere(img[..., 1] > 0)}
    assert green == outline(RECT)


def test_mixed_fill_and_line_keep_primitive_order():
    # Front FILL, back LINE in one draw, overlapping, blended: the same image as drawing the
    # primitives one by one.
    tri_f = [(1, 1), (12, 1), (1, 12)]
    tri_b = [(3, 3), (3, 14), (14, 3)]
    tri_f2 = [(2, 2), (13, 2), (2, 13)]
    pos = np.float32(tri_f + tri_b + tri_f2)
    col = np.repeat(np.float32([[1, 0, 0, 0.5], [0, 1, 0, 0.5], [0, 0, 1, 0.5]]), 3, axis=0)
    imgs = []
    for one_by_one in (False, True):
        ctx = ctx_ortho()
        ctx.Enable(gl.BLEND)
        ctx.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
        ctx.PolygonMode(gl.BACK, gl.LINE)
        if one_by_one:
            for k in range(3):
                ctx.draw(gl.TRIANGLES, pos[3 * k:3 * k + 3], color=col[3 * k:3 * k + 3])
        else:
            ctx.draw(gl.TRIANGLES, pos, color=col)
        imgs.append(ctx.ReadPixels(0, 0, 16, 16, gl.RGBA, gl.FLOAT))
    assert imgs[0].tobytes() == imgs[1].tobytes()


def test_polygon_modes_engines_identical():
    rng = np.random.default_rng(9)
    pos = rng.uniform(-1.3, 1.3, (90, 3)).astype(np.float32)
    col = rng.uniform(0, 1, (90, 4)).astype(np.float32)
    edge = rng.uniform(0, 1, 90) > 0.3
    out = []
    for engine in ENGINES:
        ctx = Context(40, 32, engine=engine)
        ctx.Enable(gl.DEPTH_TEST)
        ctx.PolygonMode(gl.FRONT, gl.LINE)
        ctx.PolygonMode(gl.BACK, gl.POINT)
        ctx.PointSize(2)
        ctx.draw(gl.TRIANGLES, pos, color=col, edge_flag=edge)
        ctx.draw(gl.QUAD_STRIP, pos[:40], color=col[:40])
        out.append((ctx.framebuffer.color.copy(), ctx.framebuffer.depth.copy()))
    for a, b in zip(*out):
        assert a.tobytes() == b.tobytes()


class _DepthShader:
    """A plugged configuration that writes depth 0.25 (like result.depth / DEPTH_REPLACE)."""

    def __init__(self, writes):
        self.writes_depth = writes

    def shade(self, frags, textures):
        if self.writes_depth:
            frags.z[...] = np.float32(0.25)
        return np.ones((len(frags), 4), np.float32), None


@pytest.mark.parametrize("writes", [True, False])
def test_depth_replace_comes_after_polygon_offset(writes):
    # FAITHFULNESS 46: a replaced depth replaces the offset z; without replacement the offset
    # stays. Quad at window z 0.5, offset units -4 (4 depth steps).
    ctx = Context(2, 2)
    ctx.Enable(gl.DEPTH_TEST)
    ctx.DepthFunc(gl.ALWAYS)
    ctx.Enable(gl.POLYGON_OFFSET_FILL)
    ctx.PolygonOffset(0, -4)
    ctx.set_fragment_shader(_DepthShader(writes))
    ctx.draw(gl.QUADS, np.float32([[-1, -1], [1, -1], [1, 1], [-1, 1]]))
    top = 2 ** 24 - 1
    want = np.floor(0.25 * top + 0.5) if writes else np.floor(0.5 * top + 0.5) - 4
    assert np.all(ctx.framebuffer.read_depth(raw=True) == want)


# ----------------------------------------------------------------------------- tracking
def test_track_matrix_uses_vp_tracking_bit_for_bit():
    from gpuemu.vp import tracking

    rng = np.random.default_rng(12)
    ctx = Context(2, 2)
    m = rng.normal(size=(4, 4)).astype(np.float32)
    p = rng.normal(size=(4, 4)).astype(np.float32)
    ctx.MatrixMode(gl.PROJECTION)
    ctx.LoadTransposeMatrixf(p)
    ctx.MatrixMode(gl.MODELVIEW)
    ctx.LoadTransposeMatrixf(m)
    for slot, (mat, tr) in enumerate([(gl.MODELVIEW, gl.INVERSE_NV),
                                      (gl.MODELVIEW_PROJECTION_NV, gl.INVERSE_TRANSPOSE_NV),
                                      (gl.PROJECTION, gl.TRANSPOSE_NV)]):
        ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 4 * slot, mat, tr)
    mvp = (p.astype(np.float64) @ m.astype(np.float64)).astype(np.float32)
    want = [np.linalg.inv(m.astype(np.float64)).astype(np.float32),
            np.linalg.inv(mvp.astype(np.float64)).astype(np.float32).T, p.T]
    for slot, w in enumerate(want):
        got = ctx.params[4 * slot:4 * slot + 4]
        assert got.tobytes() == np.ascontiguousarray(w).tobytes()
    assert ctx.params[4:8].tobytes() == tracking.tracked_rows(mvp, "INVERSE_TRANSPOSE").tobytes()
    ctx.LoadMatrixf(np.zeros(16))                 # singular: NaN rows
    assert np.isnan(ctx.params[0:4]).all()


@pytest.mark.parametrize("engine", ENGINES)
def test_line_texture_lod_along_the_line(engine):
    # §3.8.8 for lines: rho = |d(u, v)/dt| / l. A horizontal line of length l = 16 px in
    # clip space with w = 1 at the start and 2 at the end, s from 0 to 1 on a 64-texel-wide
    # texture: u(t) = 64 (t sb/wb) / ((1-t)/wa + t/wb), du/dt = 64 (sb/wb)(qa/wa) / den^2.
    ctx = Context(32, 4, engine=engine)
    tex = ctx.GenTextures(1)[0]
    ctx.BindTexture(gl.TEXTURE_2D, tex)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 64, 64, 0, gl.RGBA, gl.FLOAT,
                   np.ones((64, 64, 4), np.float32))
    ctx.Enable(gl.TEXTURE_2D)
    ctx.capture_fragments = True
    wa, wb = 1.0, 2.0
    ctx.Begin(gl.LINES)
    ctx.TexCoord2f(0, 0)
    ctx.Vertex4f(-0.5 * wa, 0.1 * wa, 0, wa)        # window x = 8
    ctx.TexCoord2f(1, 0)
    ctx.Vertex4f(0.5 * wb, 0.1 * wb, 0, wb)         # window x = 24
    ctx.End()
    frags = ctx.last_fragments[0]
    assert len(frags) == 16
    t = (frags.x + 0.5 - 8.0) / 16.0
    den = (1 - t) / wa + t / wb
    rho = 64 * (1 / wb) * (1 / wa) / den ** 2 / 16.0
    np.testing.assert_allclose(frags.lod[0], np.log2(rho), atol=1e-6)
    # A point: rho = 1, lambda' = 0.
    ctx.Begin(gl.POINTS)
    ctx.Vertex2f(0, 0)
    ctx.End()
    assert ctx.last_fragments[0].lod[0].tolist() == [0.0]


def test_point_distance_attenuation_and_clamp():
    # derived size = clamp(size sqrt(1 / (a + b d + c d^2))) (§3.3), d the eye distance.
    ctx = ctx_ortho(32, 32)
    ctx.PointSize(8)
    ctx.PointParameterfv(gl.POINT_DISTANCE_ATTENUATION, [0.0, 0.0, 1.0])   # size / d
    ctx.Begin(gl.POINTS)
    ctx.Vertex3f(8.5, 8.5, 0.0)          # eye distance sqrt(8.5^2 * 2) = 12.02: 8/12.02 -> 1
    ctx.End()
    assert lit(ctx) == {(8, 8)}
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.PointParameterfv(gl.POINT_DISTANCE_ATTENUATION, [0.25, 0.0, 0.0])  # 8 * 2 = 16
    ctx.PointParameterf(gl.POINT_SIZE_MAX, 3.0)                            # clamped to 3
    ctx.Begin(gl.POINTS)
    ctx.Vertex2f(8.5, 8.5)
    ctx.End()
    assert lit(ctx) == {(i, j) for i in (7, 8, 9) for j in (7, 8, 9)}
    ctx.PointParameterf(gl.POINT_SIZE_MIN, -1.0)
    assert ctx.GetError() == gl.INVALID_VALUE


def test_draw_stats_count_segments_and_points():
    ctx = ctx_ortho()
    ctx.draw(gl.LINE_LOOP, np.float32([[1, 1], [30, 1], [5, 5]]))    # one leaves the volume
    st = ctx.last_draw
    assert (st.primitives, st.segments, st.clipped) == (1, 3, 2)
    ctx.draw(gl.POINTS, np.float32([[1, 1], [30, 1], [5, 5]]))
    assert (ctx.last_draw.points, ctx.last_draw.clipped) == (2, 1)
    ctx.PolygonMode(gl.FRONT_AND_BACK, gl.LINE)
    ctx.draw(gl.QUADS, np.float32(RECT))
    assert ctx.last_draw.segments == 4
    assert ctx.totals.segments == 7 and ctx.totals.points == 2


@pytest.mark.parametrize("engine", ENGINES)
def test_vertex_program_point_size_and_front_colors(engine):
    # FAITHFULNESS 6: o[PSIZ].x sizes points when VERTEX_PROGRAM_POINT_SIZE_NV is on; points
    # use the front colors even with two-sided color.
    prog = (b"!!VP1.0 MOV o[HPOS], v[0]; MOV o[COL0], v[3]; MOV o[BFC0], v[4];"
            b" MOV o[PSIZ], v[6]; END")
    ctx = Context(16, 16, color="float32", engine=engine, strict=True)
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(prog), prog)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    ctx.Enable(gl.VERTEX_PROGRAM_TWO_SIDE_NV)
    pos = np.float32([[-0.3125, -0.3125, 0, 1], [0.5, 0.5, 0, 1]])   # window (5.5, 5.5), (12, 12)
    size = np.float32([[3, 0, 0, 1], [2, 0, 0, 1]])
    ctx.draw(gl.POINTS, pos, color=np.float32([[1, 0, 0, 1]] * 2),
             secondary_color=np.float32([[0, 1, 0]] * 2), attribs={6: size})
    assert lit(ctx) == {(5, 5), (12, 12)}                                  # PointSize 1
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.Enable(gl.VERTEX_PROGRAM_POINT_SIZE_NV)
    ctx.draw(gl.POINTS, pos, color=np.float32([[1, 0, 0, 1]] * 2),
             secondary_color=np.float32([[0, 1, 0]] * 2), attribs={6: size})
    want = {(i, j) for i in (4, 5, 6) for j in (4, 5, 6)} | \
        {(i, j) for i in (11, 12) for j in (11, 12)}
    assert lit(ctx) == want
    img = ctx.ReadPixels(0, 0, 16, 16, gl.RGBA, gl.FLOAT)
    assert img[5, 5].tolist() == [1, 0, 0, 1]


@pytest.mark.parametrize("engine", ENGINES)
def test_polygon_stipple(engine):
    # §3.5.2: bit (x mod 32, y mod 32); rows of 4 bytes from the bottom, MSB first. Row 0 =
    # 0x80 0 0 0x01 (x = 0 and x = 31), row 1 = 0xF0 ... (x = 0..3), the rest zero.
    pat = np.zeros((32, 4), np.uint8)
    pat[0] = (0x80, 0, 0, 0x01)
    pat[1] = (0xF0, 0, 0, 0)
    ctx = ctx_ortho(40, 4, engine=engine)
    ctx.PolygonStipple(pat)
    ctx.Enable(gl.POLYGON_STIPPLE)
    ctx.draw(gl.QUADS, np.float32([[0, 0], [40, 0], [40, 4], [0, 4]]))
    assert lit(ctx) == {(0, 0), (31, 0), (32, 0)} | {(x, 1) for x in (0, 1, 2, 3, 32, 33,
                                                                     34, 35)}
    assert ctx.GetPolygonStipple().tobytes() == pat.tobytes()
    # Lines are not polygon-stippled.
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    ctx.draw(gl.LINES, np.float32([[0.5, 2.5], [10.5, 2.5]]))
    assert lit(ctx) == {(x, 2) for x in range(10)}
