"""Sub-pixel precision of triangle coverage, from an exact rational model (GL 1.4 §3.5.1).

The model: each window coordinate is snapped to the nearest multiple of 2^-b (halves up); a
pixel centre (i + 1/2, j + 1/2) is covered when it lies strictly inside the snapped triangle,
or on an edge that is a left edge (the third vertex lies to its right) or a top edge
(horizontal, third vertex below it), FAITHFULNESS 75. Everything is Fraction arithmetic, no
floating point after reading the float32 vertex coordinates, and nothing is taken from the
rasterizer. The triangles have one vertex within 3/1024 of a pixel centre, so their edges
pass close to centres and the set of covered centres depends on b; the test first checks that
the b = 8 answer differs from the 7-bit, the 9-bit and the unsnapped answers, so it pins the
precision to 8 fraction bits, not just "some" precision.
"""
from fractions import Fraction

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.context import Context
from gpuemu.pipeline import raster

W = H = 16


def _snap(v, bits):
    x = Fraction(float(v))
    if bits is None:
        return x
    k = (x * (1 << bits) + Fraction(1, 2)).__floor__()
    return Fraction(k, 1 << bits)


def _covered(xs, ys, bits):
    """Pixel centres (i, j) covered by one triangle, float32 vertices snapped to ``bits``."""
    p = [(_snap(x, bits), _snap(y, bits)) for x, y in zip(xs, ys)]
    (ax, ay), (bx, by), (cx, cy) = p
    if (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) == 0:
        return set()
    edges = []
    for (px, py), (qx, qy), (rx, ry) in ((p[0], p[1], p[2]), (p[1], p[2], p[0]),
                                         (p[2], p[0], p[1])):
        if py == qy:
            included = ry < py                                  # top edge
        else:
            included = px + (qx - px) * (ry - py) / (qy - py) < rx   # left edge
        side = (qx - px) * (ry - py) - (qy - py) * (rx - px)    # sign of the interior
        edges.append((px, py, qx, qy, side > 0, included))
    out = set()
    for j in range(H):
        for i in range(W):
            X, Y = Fraction(2 * i + 1, 2), Fraction(2 * j + 1, 2)
            inside = True
            for px, py, qx, qy, positive, included in edges:
                e = (qx - px) * (Y - py) - (qy - py) * (X - px)
                if (e == 0 and not included) or (e != 0 and (e > 0) != positive):
                    inside = False
                    break
            if inside:
                out.add((i, j))
    return out


def _triangles(count=16, seed=2002):
    """float32 (T, 3) window x and y on a 1/4096 grid, one vertex next to a pixel centre."""
    rng = np.random.default_rng(seed)
    xs = np.empty((count, 3), np.float32)
    ys = np.empty((count, 3), np.float32)
    for k in range(count):
        ci, cj = rng.integers(2, W - 2, 2)
        off = rng.integers(-12, 13, 2) / 4096.0
        xs[k, 0], ys[k, 0] = ci + 0.5 + off[0], cj + 0.5 + off[1]
        xs[k, 1:] = rng.integers(4, (W - 1) * 4096, 2) / 4096.0
        ys[k, 1:] = rng.integers(4, (H - 1) * 4096, 2) / 4096.0
    return xs, ys


XS, YS = _triangles()


def _model(bits):
    return [_covered(XS[k], YS[k], bits) for k in range(XS.shape[0])]


def test_the_triangles_tell_eight_bits_from_seven_nine_and_exact():
    eight = _model(8)
    for other in (7, 9, None):
        assert _model(other) != eight, f"the test triangles do not separate 8 from {other}"
    assert sum(map(len, eight)) > 50


@pytest.mark.parametrize("bits", [4, 8, 12])
@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_rasterizer_covers_what_the_exact_model_says(bits, engine):
    r = raster.rasterize(XS, YS, W, H, subpixel_bits=bits, engine=engine)
    got = [set() for _ in range(XS.shape[0])]
    for t, x, y in zip(r.tri.tolist(), r.x.tolist(), r.y.tolist()):
        got[t].add((x, y))
    assert got == _model(bits)
    if bits == 8:
        d = raster.rasterize(XS, YS, W, H, engine=engine)
        assert list(zip(d.tri.tolist(), d.x.tolist(), d.y.tolist())) == \
            list(zip(r.tri.tolist(), r.x.tolist(), r.y.tolist()))


def test_context_default_subpixel_precision_is_eight_bits():
    ctx = Context(W, H, color="float32", depth=False)
    assert ctx.subpixel_bits == 8
    expected = _model(8)
    for k in range(XS.shape[0]):
        ctx.Clear(gl.COLOR_BUFFER_BIT)
        # identity matrices, viewport (0, 0, 16, 16): xw = 8 xd + 8 exactly in float32
        pos = np.stack([(XS[k] - 8) / 8, (YS[k] - 8) / 8], axis=1).astype(np.float32)
        ctx.draw(gl.TRIANGLES, pos, color=np.ones((3, 4), np.float32))
        img = ctx.ReadPixels(0, 0, W, H, gl.RGBA, gl.FLOAT)
        jj, ii = np.nonzero(img[:, :, 0])
        assert set(zip(ii.tolist(), jj.tolist())) == expected[k], f"triangle {k}"
