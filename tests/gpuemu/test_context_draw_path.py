"""The draw path's shortcuts (gpuemu.context): distinct elements without a sort, the row
gather of float32 client arrays, and the fused interpolation, against plain definitions."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.context import Context, _distinct_elements


@pytest.mark.parametrize("ind", [
    np.array([5, 3, 9, 0, 7], np.int64),                    # all distinct, unsorted
    np.array([4, 4, 1, 9, 1, 0, 4], np.int64),              # repeats
    np.array([3, 10**9, 3, 7], np.int64),                   # too wide for a mark array
    np.array([10**9, 5], np.int64),                         # distinct, too wide
    np.zeros(0, np.int64),
])
def test_distinct_elements_reproduce_the_indices(ind):
    uniq, inv = _distinct_elements(ind)
    assert inv.shape == ind.shape and inv.dtype.kind == "i"
    assert np.array_equal(uniq[inv], ind)
    assert uniq.size == len(set(ind.tolist()))              # each element once
    if uniq.size != ind.size:
        assert np.array_equal(uniq, np.unique(ind))         # repeats: np.unique's rows


def _scene(ctx: Context, pos, col, tex) -> None:
    ctx.Enable(gl.BLEND)
    ctx.BlendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    ctx.VertexPointer(4, gl.FLOAT, 0, pos)
    ctx.ColorPointer(4, gl.FLOAT, 0, col)
    ctx.TexCoordPointer(4, gl.FLOAT, 0, tex)
    for a in (gl.VERTEX_ARRAY, gl.COLOR_ARRAY, gl.TEXTURE_COORD_ARRAY):
        ctx.EnableClientState(a)


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_distinct_permuted_elements_draw_what_the_arrays_in_that_order_draw(engine):
    # DrawElements with distinct indices in a scrambled order (the vertex stage then runs in
    # that order) against DrawArrays of the arrays permuted by hand: the same image, bit for
    # bit, and the same counts.
    rng = np.random.default_rng(5)
    n = 3 * 40
    pos = np.concatenate([rng.uniform(-1.1, 1.1, (n, 2)), rng.uniform(-0.9, 0.9, (n, 1)),
                          rng.uniform(0.5, 2.0, (n, 1))], axis=1).astype(np.float32)
    pos[:, :3] *= pos[:, 3:]                                 # varied w: perspective weights
    col = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    tex = rng.uniform(-2, 2, (n, 4)).astype(np.float32)
    ind = rng.permutation(n).astype(np.uint32)
    a = Context(48, 48, color="float32", engine=engine)
    _scene(a, pos, col, tex)
    a.capture_fragments = True
    a.DrawElements(gl.TRIANGLES, n, gl.UNSIGNED_INT, ind)
    fa = a.last_fragments[0]
    b = Context(48, 48, color="float32", engine=engine)
    _scene(b, pos[ind], col[ind], tex[ind])
    b.capture_fragments = True
    b.DrawArrays(gl.TRIANGLES, 0, n)
    fb = b.last_fragments[0]
    assert a.GetError() == b.GetError() == gl.NO_ERROR
    assert a.last_draw.fragments == b.last_draw.fragments > 500
    img_a = a.framebuffer.color.tobytes()
    assert img_a == b.framebuffer.color.tobytes()
    assert fa.attrs.keys() == fb.attrs.keys()
    for k in fa.attrs:
        assert fa.attrs[k].tobytes() == fb.attrs[k].tobytes()
    assert "COL0" in fa.attrs


def test_float32_rows_gather_matches_the_byte_level_fetch():
    rng = np.random.default_rng(8)
    arr = rng.normal(0, 1, (50, 3)).astype(np.float32)
    arr[7, 1] = np.nan
    idx = rng.integers(0, 50, 40).astype(np.int64)
    from gpuemu.context import _ArrayState, _TYPES
    a = _ArrayState(enabled=True, size=3, type=gl.FLOAT, stride=0, pointer=arr)
    fast = Context._fetch_float32_rows(a, np.ascontiguousarray(arr), idx,
                                       _TYPES[gl.FLOAT][0], (0, 0, 0, 1))
    want = np.ones((idx.size, 4), np.float32)
    want[:, :3] = arr[idx]
    want[:, 3] = 1.0
    assert fast is not None
    np.testing.assert_array_equal(fast, want)               # NaN where arr has it
