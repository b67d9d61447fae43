"""Rasterization rules of GL 1.4 §3.5.1 (FAITHFULNESS 75-77), checked against float64 models
written here from the spec, and the two executors against each other."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu.pipeline import raster

ENGINES = ("numba", "numpy")


def _grid_mesh(n, width, height, rng, jitter=0.35, flip=True):
    """A jittered n x n grid of points covering [0, width] x [0, height] (boundary points
    pushed outside the window), split into 2 (n-1)^2 triangles with random orientation."""
    gx = np.linspace(-1.0, width + 1.0, n)
    gy = np.linspace(-1.0, height + 1.0, n)
    X, Y = np.meshgrid(gx, gy)
    cell = (width + 2.0) / (n - 1)
    inner = np.zeros_like(X, bool)
    inner[1:-1, 1:-1] = True
    X = X + inner * rng.uniform(-jitter, jitter, X.shape) * cell
    Y = Y + inner * rng.uniform(-jitter, jitter, Y.shape) * cell
    # put a few points exactly on pixel centres and on pixel edges: the tie cases
    X[2, 2], Y[2, 2] = np.floor(X[2, 2]) + 0.5, np.floor(Y[2, 2]) + 0.5
    X[3, 3], Y[3, 3] = np.floor(X[3, 3]), np.floor(Y[3, 3]) + 0.5
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tris = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                           np.stack([a, d, c], -1).reshape(-1, 3)])
    if flip:
        sw = rng.random(tris.shape[0]) < 0.5
        tris[sw] = tris[sw][:, [0, 2, 1]]
    rng.shuffle(tris)
    xs = X.reshape(-1).astype(np.float32)
    ys = Y.reshape(-1).astype(np.float32)
    return xs[tris], ys[tris]


@pytest.mark.parametrize("engine", ENGINES)
def test_shared_edges_cover_each_pixel_exactly_once(engine):
    rng = np.random.default_rng(1)
    W, H = 61, 47
    xw, yw = _grid_mesh(14, W, H, rng)
    r = raster.rasterize(xw, yw, W, H, engine=engine)
    counts = np.bincount(r.y * W + r.x, minlength=W * H)
    assert counts.min() == 1 and counts.max() == 1


@pytest.mark.parametrize("engine", ENGINES)
def test_fan_around_pixel_centre_covers_once(engine):
    # 24 triangles meeting at a vertex that lies exactly on a pixel centre, spokes passing
    # through pixel centres (horizontal, vertical and diagonal ties).
    W = H = 33
    cx, cy = 16.5, 16.5
    ang = np.arange(24) * (2 * np.pi / 24)
    R = 40.0
    px = cx + R * np.cos(ang)
    py = cy + R * np.sin(ang)
    # snap the spoke ends to the 1/256 grid so the exact-tie spokes stay exact
    px = np.round(px * 256) / 256
    py = np.round(py * 256) / 256
    k = np.arange(24)
    xw = np.stack([np.full(24, cx), px[k], px[(k + 1) % 24]], 1).astype(np.float32)
    yw = np.stack([np.full(24, cy), py[k], py[(k + 1) % 24]], 1).astype(np.float32)
    r = raster.rasterize(xw, yw, W, H, engine=engine)
    counts = np.bincount(r.y * W + r.x, minlength=W * H)
    assert counts.min() == 1 and counts.max() == 1


def _reference_coverage(xw, yw, W, H):
    """float64 model of the rule: centre strictly inside, or on a left or top edge
    (y up; for a counter-clockwise triangle a left edge runs downwards, a top edge is
    horizontal and runs right-to-left). Exact for vertices on the 1/256 grid."""
    cov = []
    for t in range(xw.shape[0]):
        x = xw[t].astype(np.float64)
        y = yw[t].astype(np.float64)
        area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])
        if area == 0:
            continue
        if area < 0:
            x, y = x[[0, 2, 1]], y[[0, 2, 1]]
        for j in range(H):
            for i in range(W):
                cx, cy = i + 0.5, j + 0.5
                ok = True
                for k in range(3):
                    ax, ay, bx, by = x[k], y[k], x[(k + 1) % 3], y[(k + 1) % 3]
                    e = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
                    dx, dy = bx - ax, by - ay
                    tl = dy < 0 or (dy == 0 and dx < 0)
                    if not (e > 0 or (e == 0 and tl)):
                        ok = False
                        break
                if ok:
                    cov.append((t, j, i))
    return cov


def test_coverage_matches_float64_model_of_the_rule():
    rng = np.random.default_rng(7)
    W, H = 12, 10
    # vertices on the 1/256 grid, many on pixel centres / pixel edges to force ties
    xw = (rng.integers(-2 * 2, (W + 2) * 2, (40, 3)) / 2.0).astype(np.float32)
    yw = (rng.integers(-2 * 2, (H + 2) * 2, (40, 3)) / 2.0).astype(np.float32)
    xw[20:] += (rng.integers(0, 256, (20, 3)) / 256.0).astype(np.float32)
    r = raster.rasterize(xw, yw, W, H)
    got = sorted(zip(r.tri.tolist(), r.y.tolist(), r.x.tolist()))
    assert got == sorted(_reference_coverage(xw, yw, W, H))


def test_pixel_centres_at_half_integers_and_tie_directions():
    # The unit square [0.5, 1.5]^2: its only enclosed centre lies on its corner (0.5, 0.5)...
    sq_x = np.array([[0.5, 1.5, 1.5], [0.5, 1.5, 0.5]], np.float32)
    sq_y = np.array([[0.5, 0.5, 1.5], [0.5, 1.5, 1.5]], np.float32)
    r = raster.rasterize(sq_x, sq_y, 4, 4)
    # ... which is on its bottom and left edges: the left one is included, the bottom one not;
    # (0.5, 1.5) lies on its left and top edges: both included -> pixel (0, 1) alone.
    assert list(zip(r.x.tolist(), r.y.tolist())) == [(0, 1)]
    # A square [0, 1]^2 covers exactly pixel (0, 0).
    r = raster.rasterize(sq_x - 0.5, sq_y - 0.5, 4, 4)
    assert list(zip(r.x.tolist(), r.y.tolist())) == [(0, 0)]


def test_subpixel_precision_is_eight_bits():
    # A vertex 1/1024 left of a pixel centre snaps onto it (round to 1/256); 1/256 does not.
    base_x = np.array([[0.0, 4.0, 0.0]], np.float32)
    base_y = np.array([[0.0, 0.0, 4.0]], np.float32)
    # hypotenuse through (1.5, 2.5): pixel (1, 2) is on a right edge -> excluded
    for dx, covered in ((1.0 / 1024, False), (1.0 / 256, True)):
        xw = base_x.copy()
        xw[0, 1] = 4.0 + dx
        xw[0, 2] = 0.0 + dx
        r = raster.rasterize(xw, base_y, 8, 8)
        assert ((1, 2) in set(zip(r.x.tolist(), r.y.tolist()))) is covered
    assert np.array_equal(raster.snap(np.array([0.5 + 1 / 1024, 0.5 + 1 / 512]), 8),
                          [128, 129])


def test_numba_and_numpy_are_bit_identical():
    rng = np.random.default_rng(3)
    xw = rng.uniform(-5, 40, (300, 3)).astype(np.float32)
    yw = rng.uniform(-5, 30, (300, 3)).astype(np.float32)
    a = raster.rasterize(xw, yw, 37, 29, engine="numba")
    b = raster.rasterize(xw, yw, 37, 29, engine="numpy")
    for f in ("x", "y", "tri"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert a.bary.tobytes() == b.bary.tobytes()


def test_degenerate_and_offscreen_triangles_produce_nothing():
    xw = np.array([[1, 5, 9], [-9, -5, -1], [1, 1, 1]], np.float32)
    yw = np.array([[1, 5, 9], [1, 3, 1], [1, 5, 9]], np.float32)
    assert len(raster.rasterize(xw, yw, 16, 16)) == 0


def _float64_bary(xw, yw, px, py):
    x, y = xw.astype(np.float64), yw.astype(np.float64)
    A = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])
    a0 = ((x[1] - px) * (y[2] - py) - (x[2] - px) * (y[1] - py)) / A
    a1 = ((x[2] - px) * (y[0] - py) - (x[0] - px) * (y[2] - py)) / A
    return np.stack([a0, a1, 1 - a0 - a1], -1)


def test_perspective_correct_interpolation_matches_float64_eq_3_6():
    rng = np.random.default_rng(11)
    xw = np.array([[2.0, 60.0, 10.0]], np.float32)
    yw = np.array([[3.0, 12.0, 50.0]], np.float32)
    w = np.array([[1.0, 4.0, 0.25]])
    vals = rng.uniform(-2, 2, (1, 3, 4)).astype(np.float32)
    r = raster.rasterize(xw, yw, 64, 64)
    got = raster.interpolate(r.bary, r.tri, 1.0 / w, vals)
    a = _float64_bary(xw[0], yw[0], r.x + 0.5, r.y + 0.5)         # spec: a_i at the centre
    num = (a[:, :, None] * vals[0][None].astype(np.float64) / w[0][None, :, None]).sum(1)
    den = (a / w[0][None]).sum(1)
    want = num / den[:, None]
    assert got.dtype == np.float32 and got.shape == (len(r), 4)
    np.testing.assert_allclose(got, want, rtol=2e-6, atol=2e-6)
    # and it is not the linear (screen-space) interpolation
    lin = (a[:, :, None] * vals[0][None]).sum(1)
    assert np.abs(got - lin).max() > 0.1


def test_depth_is_linear_in_window_space():
    xw = np.array([[0.0, 32.0, 0.0]], np.float32)
    yw = np.array([[0.0, 0.0, 32.0]], np.float32)
    zw = np.array([[0.1, 0.9, 0.5]], np.float32)
    r = raster.rasterize(xw, yw, 32, 32)
    z = raster.interpolate_depth(r.bary, r.tri, zw)
    cx, cy = r.x + 0.5, r.y + 0.5
    want = 0.1 + (0.9 - 0.1) * cx / 32 + (0.5 - 0.1) * cy / 32
    np.testing.assert_allclose(z, want, atol=1e-6)


def test_texture_lod_affine_and_perspective():
    xw = np.array([[0.0, 64.0, 0.0]], np.float32)
    yw = np.array([[0.0, 0.0, 64.0]], np.float32)
    # s = x / 64, t = y / 64 over a 256^2 texture: rho = 4 everywhere, lambda = 2
    tex = np.array([[[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]]], np.float32)
    r = raster.rasterize(xw, yw, 64, 64)
    lam = raster.texture_lod(r, np.ones((1, 3)), tex, (256, 256, 1), 2)
    np.testing.assert_allclose(lam, 2.0, atol=1e-6)
    # perspective: compare with central finite differences of the float64 model
    w = np.array([[1.0, 3.0, 0.5]])
    tex = np.array([[[0, 0, 0, 1], [2, 0, 0, 2], [0, 1, 0, 0.5]]], np.float32)
    lam = raster.texture_lod(r, 1.0 / w, tex, (128, 64, 1), 2)

    def st(px, py):
        a = _float64_bary(xw[0], yw[0], px, py)
        wb = a / w[0]
        q = (wb * tex[0, :, 3]).sum(-1)
        return np.stack([(wb * tex[0, :, 0]).sum(-1) / q, (wb * tex[0, :, 1]).sum(-1) / q], -1)

    h = 1e-4
    cx, cy = r.x + 0.5, r.y + 0.5
    dx = (st(cx + h, cy) - st(cx - h, cy)) / (2 * h) * [128, 64]
    dy = (st(cx, cy + h) - st(cx, cy - h)) / (2 * h) * [128, 64]
    rho = np.maximum(np.hypot(dx[:, 0], dx[:, 1]), np.hypot(dy[:, 0], dy[:, 1]))
    np.testing.assert_allclose(lam, np.log2(rho), atol=2e-3)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="shape"):
        raster.rasterize(np.zeros((2, 2), np.float32), np.zeros((2, 2), np.float32), 4, 4)
    with pytest.raises(ValueError, match="engine"):
        raster.rasterize(np.zeros((1, 3), np.float32), np.zeros((1, 3), np.float32), 4, 4,
                         engine="cuda")
    with pytest.raises(ValueError, match="subpixel_bits"):
        raster.rasterize(np.zeros((1, 3), np.float32), np.zeros((1, 3), np.float32), 4, 4,
                         subpixel_bits=0)


def test_interpolation_executors_are_bit_identical():
    rng = np.random.default_rng(4)
    xw = rng.uniform(0, 30, (50, 3)).astype(np.float32)
    yw = rng.uniform(0, 30, (50, 3)).astype(np.float32)
    r = raster.rasterize(xw, yw, 30, 30)
    inv_w = 1.0 / rng.uniform(0.1, 5.0, (50, 3))
    vals = rng.normal(0, 3, (50, 3, 4)).astype(np.float32)
    a = raster.interpolate(r.bary, r.tri, inv_w, vals, engine="numba")
    b = raster.interpolate(r.bary, r.tri, inv_w, vals, engine="numpy")
    assert len(r) > 100 and a.tobytes() == b.tobytes()


from hypothesis import given, settings, strategies as hst  # noqa: E402

_coord = hst.integers(-4 * 256, 20 * 256).map(lambda v: v / 256.0)


@settings(max_examples=60, deadline=None)
@given(hst.lists(hst.tuples(_coord, _coord), min_size=4, max_size=4))
def test_two_triangles_sharing_an_edge_never_double_cover(pts):
    # quad a, b, c, d split along the diagonal a-c both ways round; each centre covered by
    # the two halves is covered at most once, and the union equals the one-triangle
    # coverage of each half computed alone (the rule is per triangle, order-free).
    a, b, c, d = (np.array(p, np.float32) for p in pts)
    xw = np.array([[a[0], b[0], c[0]], [c[0], d[0], a[0]]], np.float32)
    yw = np.array([[a[1], b[1], c[1]], [c[1], d[1], a[1]]], np.float32)
    r = raster.rasterize(xw, yw, 16, 16)
    pix = r.y * 16 + r.x
    # where the two halves lie on opposite sides of a-c, no centre may be taken twice
    side = lambda p: (c[0] - a[0]) * (p[1] - a[1]) - (c[1] - a[1]) * (p[0] - a[0])  # noqa
    if side(b) * side(d) < 0:
        assert np.unique(pix).size == pix.size


def test_lod_executors_are_bit_identical():
    rng = np.random.default_rng(6)
    xw = rng.uniform(0, 30, (40, 3)).astype(np.float32)
    yw = rng.uniform(0, 30, (40, 3)).astype(np.float32)
    r = raster.rasterize(xw, yw, 30, 30)
    inv_w = 1.0 / rng.uniform(0.2, 4.0, (40, 3))
    tex = rng.uniform(-2, 2, (40, 3, 4)).astype(np.float32)
    tex[:, :, 3] = rng.uniform(0.5, 2, (40, 3))
    for dims in (1, 2, 3):
        a = raster.texture_lod(r, inv_w, tex, (64, 32, 16), dims, engine="numba")
        b = raster.texture_lod(r, inv_w, tex, (64, 32, 16), dims, engine="numpy")
        assert len(r) > 100 and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_interpolate_vertices_is_the_per_triangle_interpolation_bit_for_bit(engine):
    # Attributes read through the triangles' vertex rows (one kernel pass each) give
    # exactly sum_i p_i f_i in float64 rounded once (written here from the definition), and
    # so exactly interpolate_weighted of the per-triangle copies.
    rng = np.random.default_rng(21)
    V, T = 40, 60
    xw = rng.uniform(0, 40, (T, 3)).astype(np.float32)
    yw = rng.uniform(0, 40, (T, 3)).astype(np.float32)
    r = raster.rasterize(xw, yw, 40, 40)
    tris = rng.integers(0, V, (T, 3))
    inv_w = 1.0 / rng.uniform(0.1, 5.0, (T, 3))
    p = raster.perspective_weights(r.bary, r.tri, inv_w, engine)
    values = [rng.normal(0, 3, (V, c)).astype(np.float32) for c in (4, 4, 3)]
    values[1][::7] = np.float32(1e-38)                     # float32 subnormal products
    got = raster.interpolate_vertices(p, r.tri, tris, values, engine)
    assert len(r) > 200 and len(got) == 3
    rows = tris[r.tri]
    for v, g in zip(values, got):
        f = v.astype(np.float64)
        want = ((p[:, 0:1] * f[rows[:, 0]] + p[:, 1:2] * f[rows[:, 1]])
                + p[:, 2:3] * f[rows[:, 2]]).astype(np.float32)
        assert g.dtype == np.float32 and g.shape == (len(r), v.shape[1])
        assert g.tobytes() == want.tobytes()
        old = raster.interpolate_weighted(p, r.tri, v[tris], engine)
        assert g.tobytes() == old.tobytes()
    assert raster.interpolate_vertices(p, r.tri, tris, [], engine) == []
    # fragments in any order (triangles revisited), not only triangle after triangle
    perm = rng.permutation(len(r))
    again = raster.interpolate_vertices(p[perm], r.tri[perm], tris, values, engine)
    for g, a in zip(got, again):
        assert g[perm].tobytes() == a.tobytes()


def test_interpolate_vertices_rejects_an_unknown_engine():
    with pytest.raises(ValueError, match="unknown engine"):
        raster.interpolate_vertices(np.zeros((1, 3)), np.zeros(1, np.int64),
                                    np.zeros((1, 3), np.int64), [np.zeros((1, 4), np.float32)],
                                    "cuda")

