"""Draw observers: the stage records of a draw, against values that follow from the GL spec,
and the rule that observing changes no bit of the image."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.context import Context
from gpuemu.pipeline import observers as obs


class Log:
    """Keeps every record (all fragments, or those at ``pixels``)."""

    def __init__(self, pixels=None):
        if pixels is not None:
            self.pixels = pixels
        self.records = []

    def draw_begin(self, rec):
        self.records.append(("begin", rec))

    def rasterized(self, rec):
        self.records.append(("raster", rec))

    def shaded(self, rec):
        self.records.append(("shaded", rec))

    def fragment_ops(self, rec):
        self.records.append(("ops", rec))

    def last(self, kind):
        return [r for k, r in self.records if k == kind][-1]


def quad(ctx, z, color, x0=-1.0, x1=1.0):
    """A window-filling (or x-limited) quad at NDC depth z (window depth z/2 + 1/2)."""
    pos = np.array([[x0, -1, z, 1], [x1, -1, z, 1], [x1, 1, z, 1], [x0, 1, z, 1]], np.float32)
    ctx.draw(gl.QUADS, pos, color=np.tile(np.float32(color), (4, 1)))


def scene(ctx):
    """Three quads: a far one, a nearer half-transparent one over the left half, one behind
    both (fails LESS wherever it lands), with alpha 0.25 / 0.75 (alpha test GREATER 0.5)."""
    ctx.Enable(gl.DEPTH_TEST)
    ctx.DepthFunc(gl.LESS)
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    quad(ctx, 0.5, (0.2, 0.4, 0.6, 1.0))
    ctx.Enable(gl.ALPHA_TEST)
    ctx.AlphaFunc(gl.GREATER, 0.5)
    quad(ctx, 0.0, (1.0, 0.0, 0.0, 0.75), x1=0.0)
    quad(ctx, 0.0, (0.0, 1.0, 0.0, 0.25), x0=0.0)       # fails the alpha test
    ctx.Disable(gl.ALPHA_TEST)
    quad(ctx, 0.8, (0.0, 0.0, 1.0, 1.0))                  # behind: fails the depth test


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("early", [False, True])
def test_observing_changes_no_bit(engine, early):
    images = []
    for observed in (False, True):
        ctx = Context(16, 8, engine=engine, early_depth_test=early, stencil=True)
        ctx.Enable(gl.STENCIL_TEST)
        ctx.StencilFunc(gl.ALWAYS, 1, 0xFF)
        ctx.StencilOp(gl.KEEP, gl.INCR, gl.INCR)
        if observed:
            ctx.add_draw_observer(Log())
            ctx.add_draw_observer(Log(pixels=[(3, 3)]))
        scene(ctx)
        fb = ctx.framebuffer
        images.append((fb.color.copy(), fb.depth.copy(), fb.stencil.copy()))
    for a, b in zip(*images):
        assert np.array_equal(a, b)


def test_outcomes_and_the_pixel_before_and_after():
    ctx = Context(16, 8)
    log = Log()
    ctx.add_draw_observer(log)
    scene(ctx)
    ops = [r for k, r in log.records if k == "ops"]
    assert len(ops) == 4 and [r.draw for r in ops] == [0, 1, 2, 3]
    first, red, green, blue = ops
    assert (first.outcome == obs.PASSED).all() and first.index.size == 16 * 8
    assert (red.outcome == obs.PASSED).all() and red.index.size == 8 * 8
    assert (green.outcome == obs.ALPHA).all() and green.index.size == 8 * 8
    assert (blue.outcome == obs.DEPTH).all() and blue.index.size == 16 * 8
    # the far quad over the cleared buffer: (0.2, 0.4, 0.6, 1) as 8-bit, depth (0.5 + 1) / 2
    assert (first.color_before == 0).all()
    assert (first.color_after == np.round(np.array([0.2, 0.4, 0.6, 1.0]) * 255)).all()
    dmax = (1 << 24) - 1
    assert (first.depth_before == dmax).all()
    assert (first.depth_after == np.floor(0.75 * dmax + 0.5)).all()
    # red over it: SRC_ALPHA, ONE_MINUS_SRC_ALPHA with 8-bit source and destination
    d = np.round(np.array([0.2, 0.4, 0.6, 1.0]) * 255) / 255
    s = np.array([1.0, 0.0, 0.0, np.round(0.75 * 255) / 255])
    want = np.round(np.clip(s * s[3] + d * (1 - s[3]), 0, 1) * 255)
    assert np.all(np.abs(red.color_after.astype(int) - want) <= 1)
    # a failed fragment leaves its pixel as it was
    for r in (green, blue):
        assert np.array_equal(r.color_before, r.color_after)
        assert np.array_equal(r.depth_before, r.depth_after)
    # the chain of one pixel across the draws ends at the framebuffer
    x, y = 2, 5
    chain = []
    for r in ops:
        rast = [rec for k, rec in log.records if k == "raster" and rec.draw == r.draw][0]
        at = np.flatnonzero((rast.fragments.x[r.index] == x) & (rast.fragments.y[r.index] == y))
        chain += [(r.color_before[i], r.color_after[i]) for i in at]
    for (_, a), (b, _) in zip(chain, chain[1:]):
        assert np.array_equal(a, b)
    assert np.array_equal(chain[-1][1], ctx.framebuffer.color[y, x])


def test_window_depth_is_given_where_the_draw_does_not_interpolate_it():
    ctx = Context(8, 8, depth=False)
    log = Log()
    ctx.add_draw_observer(log)
    # a plane z_ndc = x_ndc / 2: window depth (x_ndc / 2 + 1) / 2 at each pixel centre
    pos = np.array([[-1, -1, -0.5, 1], [1, -1, 0.5, 1], [1, 1, 0.5, 1], [-1, 1, -0.5, 1]],
                   np.float32)
    ctx.draw(gl.QUADS, pos)
    r = log.last("raster")
    assert np.all(r.fragments.z == 0)                 # what the draw itself uses: no depth
    xn = (r.fragments.x + 0.5) / 8 * 2 - 1
    assert np.allclose(r.window_z, (xn / 2 + 1) / 2, atol=1e-6)
    assert log.last("ops").depth_before is None


def test_pixels_restrict_the_outcome_record_exactly():
    everything, one = Log(), Log(pixels=[(12, 1)])
    ctx = Context(16, 8)
    ctx.add_draw_observer(everything)
    ctx.add_draw_observer(one)
    scene(ctx)
    for a, b in zip([r for k, r in everything.records if k == "ops"],
                    [r for k, r in one.records if k == "ops"]):
        assert a is b                                  # one record covers the union
    ctx2 = Context(16, 8)
    alone = Log(pixels=[(12, 1)])
    ctx2.add_draw_observer(alone)
    scene(ctx2)
    rasts = [r for k, r in alone.records if k == "raster"]
    seen = 0
    for rast, r in zip(rasts, [r for k, r in alone.records if k == "ops"]):
        assert set(zip(rast.fragments.x[r.index], rast.fragments.y[r.index])) <= {(12, 1)}
        seen += r.index.size
        ref = [x for k, x in everything.records if k == "ops" and x.draw == r.draw][0]
        pos = np.searchsorted(ref.index, r.index)
        assert np.array_equal(ref.outcome[pos], r.outcome)
        assert np.array_equal(ref.color_after[pos], r.color_after)
    assert seen == 3                     # the far quad, the green (alpha-failed), the blue one


def test_early_depth_rejection_and_scissor_are_reported():
    ctx = Context(8, 8, early_depth_test=True)
    log = Log()
    ctx.add_draw_observer(log)
    ctx.Enable(gl.DEPTH_TEST)
    quad(ctx, 0.0, (1, 1, 1, 1))
    ctx.Enable(gl.SCISSOR_TEST)
    ctx.Scissor(0, 0, 4, 8)
    quad(ctx, 0.5, (1, 0, 0, 1))                     # behind: rejected before shading
    sh = log.last("shaded")
    assert sh.index.size == 0 and sh.rgba.shape == (0, 4)
    r = log.last("ops")
    assert r.index.size == 64 and (r.outcome == obs.EARLY_DEPTH).all()
    quad(ctx, -0.5, (0, 1, 0, 1))                    # in front: passes, except outside the box
    r = log.last("ops")
    x = log.last("raster").fragments.x[r.index]
    assert (r.outcome[x < 4] == obs.PASSED).all() and (r.outcome[x >= 4] == obs.SCISSOR).all()
    assert obs.outcome_name(obs.SCISSOR) == "failed the scissor test"


def test_draw_begin_gives_array_elements_inputs_and_primitive_vertices():
    ctx = Context(8, 8)
    log = Log()
    ctx.add_draw_observer(log)
    pos = np.array([[-1, -1, 0, 1], [1, -1, 0, 1], [1, 1, 0, 1], [-1, 1, 0, 1]], np.float32)
    col = np.eye(4, dtype=np.float32)
    ctx.draw(gl.TRIANGLES, pos, color=col, indices=np.array([3, 0, 1, 3, 1, 2]))
    b = log.last("begin")
    assert b.mode == gl.TRIANGLES and b.count == 6
    assert b.elements.tolist() == [3, 0, 1, 3, 1, 2]
    assert b.primitive_vertices(1).tolist() == [3, 4, 5]
    vin = b.vertex_inputs([3, 4, 5])
    assert np.array_equal(vin[0], pos[[3, 1, 2]]) and np.array_equal(vin[3], col[[3, 1, 2]])


def test_detached_observer_sees_nothing_more():
    ctx = Context(4, 4)
    log = Log()
    ctx.add_draw_observer(log)
    quad(ctx, 0, (1, 1, 1, 1))
    n = len(log.records)
    ctx.remove_draw_observer(log)
    quad(ctx, 0, (1, 1, 1, 1))
    assert len(log.records) == n
    with pytest.raises(ValueError):
        ctx.remove_draw_observer(log)
