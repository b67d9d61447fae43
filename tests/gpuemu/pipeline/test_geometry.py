"""Primitive assembly (GL 1.4 §2.6.1, Table 2.9), clipping (§2.11, §2.13.8), window transform
(§2.10.1), facing (eq. 2.6) and culling, against values derived from the spec here."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline import geometry, raster


def test_triangles_ignore_leftover_vertices():
    a = geometry.assemble(gl.TRIANGLES, 8)
    assert a.tris.tolist() == [[0, 1, 2], [3, 4, 5]]
    assert a.provoking.tolist() == [2, 5]            # Table 2.9: vertex 3i (1-based)


def test_strip_keeps_winding_by_vertex_a_b_toggle():
    a = geometry.assemble(gl.TRIANGLE_STRIP, 6)
    # §2.6.1: triangle from A, B, current; A and B alternate
    assert a.tris.tolist() == [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5]]
    assert a.provoking.tolist() == [2, 3, 4, 5]      # i + 2
    assert geometry.assemble(gl.TRIANGLE_STRIP, 2).tris.shape == (0, 3)


def test_fan_quads_quad_strip_polygon():
    assert geometry.assemble(gl.TRIANGLE_FAN, 5).tris.tolist() == [[0, 1, 2], [0, 2, 3],
                                                                   [0, 3, 4]]
    q = geometry.assemble(gl.QUADS, 9)
    assert q.tris.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]
    assert q.prim.tolist() == [0, 0, 1, 1] and q.provoking.tolist() == [3, 7]
    s = geometry.assemble(gl.QUAD_STRIP, 7)          # odd count: last vertex ignored
    # quad i is v(2i), v(2i+1), v(2i+3), v(2i+2)
    assert s.tris.tolist() == [[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]]
    assert s.provoking.tolist() == [3, 5]            # 2i + 2 (1-based)
    p = geometry.assemble(gl.POLYGON, 5)
    assert p.tris.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]] and p.provoking.tolist() == [0]
    assert p.prim.tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match="polygon mode"):
        geometry.assemble(gl.LINES, 4)


def _clip1(clip, attr):
    return geometry.clip_triangles(np.asarray(clip, np.float32),
                                   {"A": np.asarray(attr, np.float32)},
                                   np.array([[0, 1, 2]]), np.array([0]))


def test_inside_triangle_is_untouched_and_outside_is_dropped():
    clip = [[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]]
    c, a, t, p, n = _clip1(clip, np.eye(3, 4))
    assert n == 0 and t.tolist() == [[0, 1, 2]] and np.array_equal(c, np.float32(clip))
    c, a, t, p, n = _clip1([[2, 0, 0, 1], [3, 0, 0, 1], [2, 1, 0, 1]], np.eye(3, 4))
    assert t.shape[0] == 0


def test_near_plane_clip_interpolates_attributes_in_clip_space():
    # a triangle crossing z = -w (the near plane): vertex 0 behind it
    clip = np.array([[0, 0, -3, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]], np.float64)
    attr = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], np.float64)
    c, a, t, p, n = _clip1(clip, attr)
    assert n == 1 and t.shape[0] == 2 and p.tolist() == [0, 0]
    used = np.unique(t)
    cc = c[used].astype(np.float64)
    w = cc[:, 3]
    assert np.all(np.abs(cc[:, :3]) <= w[:, None] * (1 + 1e-6))
    # new vertices on edges 0-1 and 0-2 at t = d_in / (d_in - d_out), d = w + z
    for k, (pin, attr_in) in enumerate(((clip[1], attr[1]), (clip[2], attr[2]))):
        din, dout = pin[3] + pin[2], clip[0][3] + clip[0][2]
        tt = din / (din - dout)
        want_pos = pin + tt * (clip[0] - pin)
        want_attr = attr_in + tt * (attr[0] - attr_in)
        hit = np.all(np.isclose(cc, want_pos, atol=1e-6), axis=1)
        assert hit.sum() == 1
        np.testing.assert_allclose(a["A"][used][hit][0], want_attr, atol=1e-6)


def test_shared_edge_gets_bit_identical_clip_vertices():
    # Two triangles sharing the edge 1-2, which crosses x = w; each sees it in the other order.
    clip = np.array([[0, 0, 0, 1], [3, 0.3, 0, 1], [0.2, 0.9, 0, 1], [3, 1.7, 0, 1]],
                    np.float32)
    tris = np.array([[0, 1, 2], [2, 1, 3]])
    c, a, t, p, n = geometry.clip_triangles(clip, {}, tris, np.array([0, 1]))
    pts = [tuple(c[v]) for v in np.unique(t[p == 0]) if v >= 4]
    pts1 = [tuple(c[v]) for v in np.unique(t[p == 1]) if v >= 4]
    on_shared = set(pts) & set(pts1)
    assert len(on_shared) >= 1           # the point where edge 1-2 meets x = w, bit-equal


def test_clipped_triangle_covers_the_same_pixels_as_the_unclipped_one():
    rng = np.random.default_rng(5)
    W = H = 40
    for _ in range(20):
        clip = np.c_[rng.uniform(-2.5, 2.5, (3, 2)), np.zeros(3), np.ones(3)].astype(np.float32)
        c, a, t, p, n = geometry.clip_triangles(clip, {}, np.array([[0, 1, 2]]), np.array([0]))
        xw, yw, zw, iw = geometry.window_transform(c, (0, 0, W, H), (0.0, 1.0))
        got = raster.rasterize(xw[t], yw[t], W, H)
        xw0, yw0, _, _ = geometry.window_transform(clip, (0, 0, W, H), (0.0, 1.0))
        want = raster.rasterize(xw0[None, :3], yw0[None, :3], W, H)
        g = set(zip(got.x.tolist(), got.y.tolist()))
        w = set(zip(want.x.tolist(), want.y.tolist()))
        # the clipped pieces may differ only where a cut vertex was snapped differently
        assert len(g ^ w) <= 2
        assert len(got.x) == len(g)          # the pieces never overlap


def test_window_transform_formula():
    clip = np.array([[0.5, -0.25, 0.5, 2.0], [-2, 2, -2, 2]], np.float32)
    xw, yw, zw, iw = geometry.window_transform(clip, (10, 20, 200, 100), (0.2, 0.6))
    xd, yd, zd = clip[:, 0] / clip[:, 3], clip[:, 1] / clip[:, 3], clip[:, 2] / clip[:, 3]
    np.testing.assert_allclose(xw, 100 * xd + 110, rtol=1e-7)
    np.testing.assert_allclose(yw, 50 * yd + 70, rtol=1e-7)
    np.testing.assert_allclose(zw, 0.2 * zd + 0.4, rtol=1e-6)
    np.testing.assert_allclose(iw, [0.5, 0.5])


def test_facing_and_culling():
    xw = np.array([0, 4, 0, 4], np.float32)
    yw = np.array([0, 0, 4, 4], np.float32)
    tris = np.array([[0, 1, 2], [1, 0, 3]])       # CCW, CW
    a2 = geometry.signed_area(xw, yw, tris)
    assert a2.tolist() == [16.0, -16.0]            # eq. 2.6 (times 2): legs of 4
    ccw = geometry.primitive_facing(a2, np.array([0, 1]), 2, gl.CCW)
    assert ccw.tolist() == [True, False]
    assert geometry.primitive_facing(a2, np.array([0, 1]), 2, gl.CW).tolist() == [False, True]
    assert geometry.cull(ccw, False, gl.BACK).tolist() == [True, True]
    assert geometry.cull(ccw, True, gl.BACK).tolist() == [True, False]
    assert geometry.cull(ccw, True, gl.FRONT).tolist() == [False, True]
    assert geometry.cull(ccw, True, gl.FRONT_AND_BACK).tolist() == [False, False]


def test_polygon_facing_uses_the_whole_polygon():
    # A non-planar-in-window "bow" quad: one fan triangle CW, but the polygon's area is CCW.
    xw = np.array([0, 10, 10, 0, 4.9], np.float32)
    yw = np.array([0, 0, 10, 10, -1], np.float32)
    a = geometry.assemble(gl.POLYGON, 5)
    tris = a.tris[:, [0, 1, 2]]
    a2 = geometry.signed_area(xw, yw, tris)
    assert (a2 < 0).any()
    assert geometry.primitive_facing(a2, a.prim, 1).tolist() == [True]


@pytest.mark.parametrize("guard", [1.0, 4.0])
def test_vectorized_clipper_is_bit_identical_to_the_loop(guard):
    rng = np.random.default_rng(12)
    V = 300
    clip = np.c_[rng.uniform(-3, 3, (V, 3)), rng.uniform(-0.5, 2, (V, 1))].astype(np.float32)
    attr = {"COL0": rng.uniform(0, 1, (V, 4)).astype(np.float32),
            "TEX0": rng.normal(0, 2, (V, 4)).astype(np.float32)}
    tris = rng.integers(0, V, (200, 3))
    # force exact on-plane vertices (d = 0) too
    clip[:20, 0] = clip[:20, 3]
    prim = np.arange(200)
    a = geometry.clip_triangles(clip, attr, tris, prim, guard, engine="vectorized")
    b = geometry.clip_triangles(clip, attr, tris, prim, guard, engine="loop")
    assert a[4] == b[4] > 50
    assert a[0].tobytes() == b[0].tobytes() and np.array_equal(a[2], b[2])
    assert np.array_equal(a[3], b[3])
    for k in attr:
        assert a[1][k].tobytes() == b[1][k].tobytes()
    # every output vertex that a triangle uses is inside the (guarded) view volume
    used = a[0][np.unique(a[2])].astype(np.float64)
    w = used[:, 3:4]
    assert np.all(np.abs(used[:, :2]) <= guard * w * (1 + 1e-5) + 1e-6)
    assert np.all(np.abs(used[:, 2:3]) <= w * (1 + 1e-5) + 1e-6)


@pytest.mark.parametrize("engine", ["vectorized", "loop"])
def test_all_inside_shortcut_and_an_unused_outside_vertex(engine):
    # Every vertex inside: nothing clipped, the arrays pass as they are. An outside vertex
    # that no triangle uses takes the general path, which must give the same triangles.
    clip = np.array([[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0.5, 1], [-1, -1, -1, 1],
                     [1, 1, 1, 1]], np.float32)
    tris = np.array([[0, 1, 2], [3, 4, 0]], np.int64)
    prim = np.array([0, 1], np.int64)
    attrs = {"COL0": np.arange(20, dtype=np.float32).reshape(5, 4)}
    c2, a2, t2, p2, n = geometry.clip_triangles(clip, attrs, tris, prim, engine=engine)
    assert n == 0 and t2.tolist() == [[0, 1, 2], [3, 4, 0]] and p2.tolist() == [0, 1]
    assert np.array_equal(c2, clip) and np.array_equal(a2["COL0"], attrs["COL0"])
    far = np.vstack([clip, [[5, 0, 0, 1]]]).astype(np.float32)     # x > w: outside, unused
    attrs_far = {"COL0": np.arange(24, dtype=np.float32).reshape(6, 4)}
    c3, a3, t3, p3, n3 = geometry.clip_triangles(far, attrs_far, tris, prim, engine=engine)
    assert n3 == 0 and t3.tolist() == tris.tolist() and p3.tolist() == [0, 1]
    assert np.array_equal(c3, far)


@pytest.mark.parametrize("guard", [1.0, 16.0])
def test_all_inside_check_is_the_plane_distance_test(guard):
    # The compiled early-out says exactly what (d >= 0).all() over the float32 distances
    # says, on the boundary (x = +-w, x = +-g w), with NaN, infinities, negative w.
    from gpuemu.pipeline.geometry import _all_inside
    rng = np.random.default_rng(9)
    specials = np.float32([0.0, -0.0, 1.0, -1.0, 16.0, -16.0, np.inf, -np.inf, np.nan,
                           1e-45, -1e-45, 3e38])
    n_true = 0
    for _ in range(300):
        c = rng.uniform(-1, 1, (5, 4)).astype(np.float32)
        c[:, 3] = rng.uniform(0.5, 2, 5).astype(np.float32)
        if rng.random() < 0.5:
            c[rng.integers(0, 5), rng.integers(0, 4)] = rng.choice(specials)
        if rng.random() < 0.3:
            v, a = rng.integers(0, 5), rng.integers(0, 3)
            c[v, a] = c[v, 3] * np.float32(guard if a < 2 else 1) * rng.choice([-1, 1])
        with np.errstate(over="ignore", invalid="ignore"):     # 3e38 * 16, inf - inf
            want = bool((geometry._plane_distances(c, guard) >= 0).all())
        n_true += want
        assert _all_inside(c, guard) == want
    assert 30 < n_true < 270
