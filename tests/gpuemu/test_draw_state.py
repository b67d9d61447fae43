"""The draw-state snapshot (gpuemu.pipeline.draw_state): its stage keys are computed when the
state changes, not per draw, and a change of state is seen by the next draw."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gpuemu import Context, gl
from gpuemu.pipeline.draw_state import KEY_COMPUTATIONS, DrawState

TRI = np.array([[-1, -1], [3, -1], [-1, 3]], np.float32)     # covers the whole window
KINDS = ("vertex", "ops", "fused")


def _counts():
    return {k: KEY_COMPUTATIONS[k] for k in KINDS}


def _delta(before):
    return {k: KEY_COMPUTATIONS[k] - v for k, v in before.items()}


def _ctx(engine="fused"):
    ctx = Context(8, 8, color="float32", engine=engine)
    ctx.ClearColor(0, 0, 0, 0)
    ctx.Clear(gl.COLOR_BUFFER_BIT)
    return ctx


def test_repeated_draws_of_one_state_compute_each_key_once():
    ctx = _ctx()
    color = np.full((3, 4), 0.25, np.float32)
    before = _counts()
    for _ in range(5):
        ctx.draw(gl.TRIANGLES, TRI, color=color)
        assert ctx.last_draw.engine == "fused"
    assert _delta(before) == {"vertex": 1, "ops": 1, "fused": 1}
    # the same snapshot served every draw
    assert ctx._draw_state() is ctx._draw_state()


def test_array_draws_keep_the_snapshot():
    # DrawElements is not a state change (celproj draws its batches this way)
    ctx = _ctx()
    ctx.VertexPointer(2, gl.FLOAT, 0, TRI)
    ctx.EnableClientState(gl.VERTEX_ARRAY)
    ctx.DrawArrays(gl.TRIANGLES, 0, 3)
    s = ctx._draw_state()
    before = _counts()
    for _ in range(3):
        ctx.DrawElements(gl.TRIANGLES, 3, gl.UNSIGNED_INT, np.array([0, 1, 2], np.uint32))
        ctx.GetError()                      # queries do not change the state either
        ctx.GetFloatv(gl.VIEWPORT)
    assert _delta(before) == {"vertex": 0, "ops": 0, "fused": 0}
    assert ctx._draw_state() is s


def test_a_state_change_is_seen_by_the_next_draw():
    ctx = _ctx()
    color = np.full((3, 4), 0.25, np.float32)
    ctx.draw(gl.TRIANGLES, TRI, color=color)
    first = ctx._draw_state()
    # without blending the pixel is the fragment's color: 0.25
    assert ctx.ReadPixels(3, 3, 1, 1, gl.RGBA, gl.FLOAT)[0, 0, 0] == np.float32(0.25)
    before = _counts()
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.ONE, gl.ONE)
    ctx.draw(gl.TRIANGLES, TRI, color=color)
    assert _delta(before) == {"vertex": 1, "ops": 1, "fused": 1}
    assert ctx._draw_state() is not first
    assert first.ops_key != ctx._draw_state().ops_key
    # ONE, ONE: 0.25 + 0.25, exact in float32
    assert ctx.ReadPixels(3, 3, 1, 1, gl.RGBA, gl.FLOAT)[0, 0, 0] == np.float32(0.5)


def test_plain_attributes_and_plugged_configurations_invalidate():
    ctx = _ctx()
    ctx.draw(gl.TRIANGLES, TRI)
    s = ctx._draw_state()
    ctx.engine = "numba"
    assert ctx._draw_state() is not s and ctx._draw_state().staged_engine == "numba"
    assert not ctx._draw_state().fused_engine
    s = ctx._draw_state()
    ctx.capture_fragments = True
    assert ctx._draw_state() is not s
    s = ctx._draw_state()
    ctx.set_fragment_shader(None)
    assert ctx._draw_state() is not s
    s = ctx._draw_state()
    ctx.invalidate_draw_state()
    assert ctx._draw_state() is not s


def test_the_snapshot_is_frozen_and_holds_copies():
    ctx = _ctx()
    ctx.DepthFunc(gl.LEQUAL)
    s = ctx._draw_state()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.ops = None
    ctx.ops.depth.func = gl.GREATER     # not through a command: the snapshot keeps its copy
    assert s.ops.depth.func == gl.LEQUAL
    ctx.Viewport(0, 0, 4, 4)
    assert s.viewport == (0, 0, 8, 8) and ctx._draw_state().viewport == (0, 0, 4, 4)


def test_a_failing_command_invalidates_too():
    # a command that records an error changed nothing, but dropping the snapshot is safe
    ctx = _ctx()
    s = ctx._draw_state()
    ctx.BlendFunc(12345, gl.ONE)
    assert ctx.GetError() == gl.INVALID_ENUM
    assert ctx._draw_state() is not s
    assert isinstance(ctx._draw_state(), DrawState)


@pytest.mark.parametrize("engine", ["fused", "numba"])
def test_a_texture_changed_through_its_own_methods_is_seen(engine):
    # a bound 2x2 texture of one colour, modulating white: its texel is the image; the object is then
    # changed without a GL command (its own tex_image_2d / tex_parameter) between draws
    ctx = _ctx(engine)
    ctx.Enable(gl.TEXTURE_2D)
    (name,) = ctx.GenTextures(1)
    ctx.BindTexture(gl.TEXTURE_2D, name)
    ctx.TexParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 2, 2, 0, gl.RGBA, gl.FLOAT,
                   np.tile(np.float32([51, 102, 204, 255]) / np.float32(255), (2, 2, 1)))
    color = np.ones((3, 4), np.float32)
    tc = np.tile(np.float32([0.5, 0.5, 0.0, 1.0]), (3, 1))

    def draw():
        ctx.draw(gl.TRIANGLES, TRI, color=color, texcoord={0: tc})
        return ctx.ReadPixels(0, 0, 8, 8, gl.RGBA, gl.FLOAT)[4, 4]

    # RGBA is stored in 8 bits: k / 255 comes back as k / 255 (times the colour 1)
    np.testing.assert_array_equal(draw(), np.float32([51, 102, 204, 255]) / np.float32(255))
    tex = ctx.bound_texture(0, gl.TEXTURE_2D)
    v = tex.version
    tex.tex_image_2d(gl.TEXTURE_2D, 0, gl.RGBA, 2, 2, 0, gl.RGBA, gl.FLOAT,
                     np.tile(np.float32([255, 0, 128, 255]) / np.float32(255), (2, 2, 1)))
    assert tex.version > v
    np.testing.assert_array_equal(draw(), np.float32([255, 0, 128, 255]) / np.float32(255))
    # an incomplete texture (mipmap filter, one level of a 2x2) disables the unit (3.8.10): the
    # fragment keeps its colour; the snapshot must see the parameter change to know
    tex.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR)
    np.testing.assert_array_equal(draw(), [1.0, 1.0, 1.0, 1.0])


@pytest.mark.parametrize("engine", ["fused", "numba", "numpy"])
def test_q_zero_texture_coordinates_draw_without_an_exception(engine):
    # q = 0 at every vertex: s/q is Inf/NaN (IEEE), the rasterizer's lambda divides by 0;
    # a draw gives an image (whatever texel NaN coordinates select), never ZeroDivisionError
    ctx = _ctx(engine)
    ctx.Enable(gl.TEXTURE_2D)
    (name,) = ctx.GenTextures(1)
    ctx.BindTexture(gl.TEXTURE_2D, name)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 2, 2, 0, gl.RGBA, gl.FLOAT,
                   np.full((2, 2, 4), 0.5, np.float32))
    ctx.TexParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR)
    ctx.draw(gl.TRIANGLES, TRI, color=np.ones((3, 4), np.float32),
             texcoord={0: np.zeros((3, 4), np.float32)})
    px = ctx.ReadPixels(0, 0, 8, 8, gl.RGBA, gl.FLOAT)
    assert px.shape == (8, 8, 4)
