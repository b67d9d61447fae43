"""Opaque isosurfaces (celproj.projection.models.iso) against float64 geometry written here: the table,
the N-light vertex program, and renders of a single tetrahedron with a linear field (the
isosurface is a plane) and of a box with s = x (the front-most iso-value is visible)."""
import numpy as np
import pytest

import celproj
from celproj.mesh import generators
from celproj.projection.models import ModelRequest, model_setup
from celproj.projection.models.iso import (MAX_LIGHTS, RAMP_BIAS, first_crossing, iso_table,
                                           isolit_program, light_parameters)
from gpuemu import vp

# ------------------------------------------------------------------------------ helpers


def rays(camera, w, h):
    """Pixel-centre rays of an orthographic camera (float64): origins (h*w, 3), unit dir."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    ndc = np.stack([(xs.ravel() + 0.5) / w * 2 - 1, (ys.ravel() + 0.5) / h * 2 - 1,
                    -np.ones(w * h), np.ones(w * h)], 1)
    inv = np.linalg.inv(camera.projection @ camera.modelview)
    o = ndc @ inv.T
    o = o[:, :3] / o[:, 3:]
    far = ndc.copy()
    far[:, 2] = 1
    f = far @ inv.T
    d = f[:, :3] / f[:, 3:] - o
    return o, d[0] / np.linalg.norm(d[0])


def tet_interval(P, o, d, grow=0.0):
    """[lam_in, lam_out] of rays o + lam d in the tetrahedron P (4, 3), its planes moved
    outward by ``grow``; empty where lam_out <= lam_in."""
    lo = np.full(len(o), -np.inf)
    hi = np.full(len(o), np.inf)
    for k in range(4):
        q = [i for i in range(4) if i != k]
        n = np.cross(P[q[1]] - P[q[0]], P[q[2]] - P[q[0]])
        n /= np.linalg.norm(n)
        if n @ (P[k] - P[q[0]]) > 0:
            n = -n
        num = n @ P[q[0]] + grow - o @ n
        den = n @ d
        if den > 0:
            hi = np.minimum(hi, num / den)
        else:
            lo = np.maximum(lo, num / den)
    return lo, hi


SCALARS = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)   # s = x/3 + 2y/3 + z on the unit tetrahedron
GRAD = np.array([1 / 3, 2 / 3, 1.0])
VIEW = (140.0, 40.0)
W = 64
ZOOM = 2.0


@pytest.fixture(scope="module")
def tet():
    return generators.single_tetrahedron(SCALARS)


def expected_tet(camera, iso, w=W, s_tol=0.0, geo_tol=1e-3):
    """Covered (crossing) pixels of the iso plane in the unit tetrahedron, and the pixels
    whose classification is robust: ray well inside or well outside, crossing margin in s
    larger than ``s_tol``."""
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    o, d = rays(camera, w, w)
    lo, hi = tet_interval(P, o, d)
    hit = hi > lo
    s_in = (o + lo[:, None] * d) @ GRAD
    s_out = (o + hi[:, None] * d) @ GRAD
    a, b = np.minimum(s_in, s_out), np.maximum(s_in, s_out)
    covered = hit & (a <= iso) & (iso <= b)
    lo_s, hi_s = tet_interval(P, o, d, -geo_tol)       # shrunk: surely inside
    lo_g, hi_g = tet_interval(P, o, d, geo_tol)        # grown: surely outside if missed
    inside = hi_s > lo_s
    outside = ~(hi_g > lo_g)
    margin = np.where(hit, np.minimum(np.abs(iso - a), np.abs(b - iso)), np.inf)
    robust = outside | (inside & (margin > s_tol))
    return covered.reshape(w, w), robust.reshape(w, w)


# ------------------------------------------------------------------------------ the table

def test_first_crossing_against_a_loop():
    rng = np.random.default_rng(1)
    iso = np.array([0.2, 0.45, 0.5, 0.8])
    sf, sb = rng.uniform(0, 1, (2, 500))
    idx, margin, _ = first_crossing(iso, sf, sb)
    for i in range(500):
        best, bu = -1, np.inf
        for k, v in enumerate(iso):
            if min(sf[i], sb[i]) <= v <= max(sf[i], sb[i]):
                u = abs(v - sf[i])           # distance along s from the front: first crossed
                if u < bu:
                    best, bu = k, u
        assert idx[i] == best
        assert (margin[i] >= 0) == (best >= 0)


def test_binary_table_is_the_slides_table():
    iso, cols = (0.3,), ((0.2, 0.4, 0.6),)
    t = iso_table(iso, cols, (0.0, 1.0), 16, "binary")
    assert t.shape == (1, 16, 16, 4) and t.dtype == np.float32
    s = np.linspace(0, 1, 16)
    SF, SB = np.meshgrid(s, s, indexing="ij")
    crossed = (np.minimum(SF, SB) <= 0.3) & (0.3 <= np.maximum(SF, SB))
    np.testing.assert_array_equal(t[0, ..., 3], crossed.astype(np.float32))
    np.testing.assert_array_equal(t[0, ..., :3], np.broadcast_to(np.float32(cols[0]), (16, 16, 3)))


def test_multi_iso_table_colours_the_first_crossing():
    iso = (0.25, 0.5, 0.75)
    cols = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    t = iso_table(iso, cols, (0.0, 1.0), 5, "binary")[0]   # nodes 0, .25, .5, .75, 1
    np.testing.assert_array_equal(t[0, 4, :3], [1, 0, 0])       # 0 -> 1: crosses .25 first
    np.testing.assert_array_equal(t[4, 0, :3], [0, 0, 1])       # 1 -> 0: crosses .75 first
    np.testing.assert_array_equal(t[1, 4, :3], [1, 0, 0])       # starts on .25
    np.testing.assert_array_equal(t[3, 1, :3], [0, 0, 1])       # .75 -> .25
    assert t[0, 0, 3] == 0 and t[2, 2, 3] == 1                  # 0-0 misses, .5-.5 touches


def bilinear(t, x, y):
    """Bilinear lookup of a (n, n) array at fractional indices (x along axis 0)."""
    i, j = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - i, y - j
    return ((1 - fx) * (1 - fy) * t[i, j] + fx * (1 - fy) * t[i + 1, j]
            + (1 - fx) * fy * t[i, j + 1] + fx * fy * t[i + 1, j + 1])


@pytest.mark.parametrize("iso", [0.31, 0.52, 0.77])
def test_ramp_alpha_puts_the_half_level_on_the_surface(iso):
    n = 32
    h = 1.0 / (n - 1)
    a = iso_table((iso,), ((1, 1, 1),), (0.0, 1.0), n, "ramp")[0, ..., 3].astype(np.float64)
    b = iso_table((iso,), ((1, 1, 1),), (0.0, 1.0), n, "binary")[0, ..., 3].astype(np.float64)
    # s_front crossing the iso-value with s_back = 0.98 beyond it: alpha 0.5 exactly h/32
    # beyond the surface (the dilation RAMP_BIAS), on both sides of the crossing region
    b32 = RAMP_BIAS
    assert b32 == 1.0 / 32
    assert bilinear(a, iso / h + b32, 0.98 / h) == pytest.approx(0.5, abs=1e-7)   # float32
    assert bilinear(a, iso / h - 0.2, 0.98 / h) > 0.5 > bilinear(a, iso / h + 0.2, 0.98 / h)
    # s_back crossing it with s_front = 0.02 in front of it
    assert bilinear(a, 0.02 / h, iso / h - b32) == pytest.approx(0.5, abs=1e-7)
    # the slides' binary alpha has its half level half-way between the bracketing nodes
    mid = np.floor(iso / h) + 0.5
    assert bilinear(b, mid, 0.98 / h) == pytest.approx(0.5, abs=1e-12)
    assert abs(mid * h - iso) > 1e-3


# ------------------------------------------------------------------------------ lighting

@pytest.mark.parametrize("n", [1, 3, MAX_LIGHTS])
def test_isolit_program_lights_against_float64(n):
    text = isolit_program(n)
    prog = vp.assemble(text, f"isolit{n}")
    rng = np.random.default_rng(n)
    m = 50
    g = rng.normal(size=(m, 3))
    g[0] = 0                                      # constant field: ambient only
    lights = [(rng.normal(size=3), rng.uniform(0, 0.3, 3)) for _ in range(n)]
    params = np.zeros((96, 4), np.float32)
    for k, v in light_parameters(lights, (0.1, 0.15, 0.2)).items():
        params[k] = v
    params[11] = (-1, -1, 1, 0)
    params[8] = (1000, 1, 0, 0)
    params[12] = (0, 0, 1, 0)
    col = np.zeros((m, 4), np.float32)
    col[:, :3] = g
    tex0 = np.tile(np.float32([0.0, 0.0, 0.0, 1.0]), (m, 1))
    out = prog.run({"COL0": col, "TEX0": tex0, "OPOS": np.zeros((m, 4))}, params,
                   outputs=["COL0"])["COL0"].astype(np.float64)
    ref = np.tile([0.1, 0.15, 0.2], (m, 1))
    nrm = np.linalg.norm(g.astype(np.float32).astype(np.float64), axis=1, keepdims=True)
    ghat = np.divide(g, nrm, out=np.zeros_like(g), where=nrm > 0)
    for d, c in lights:
        ref += np.abs(ghat @ (d / np.linalg.norm(d)))[:, None] * c
    np.testing.assert_allclose(out[:, :3], ref, rtol=0, atol=2e-5 * n + 1e-5)
    np.testing.assert_array_equal(out[:, 3], 1.0)          # ambient alpha, lights alpha 0
    np.testing.assert_allclose(out[0, :3], [0.1, 0.15, 0.2], atol=1e-7)


def test_too_many_lights_and_bad_options_are_clear_errors():
    with pytest.raises(ValueError, match="1 to 25 directional lights"):
        isolit_program(MAX_LIGHTS + 1)
    with pytest.raises(ValueError, match="light 1: direction must be a non-zero"):
        light_parameters([((0, 0, 0), (1, 1, 1))])
    req = ModelRequest(iso=(0.2, 0.4), options={"colors": [(1, 0, 0)]})
    with pytest.raises(ValueError, match="one \\(r, g, b\\) colour per iso-value"):
        model_setup("iso", req)
    with pytest.raises(ValueError, match="unknown iso model options: bogus"):
        model_setup("iso", ModelRequest(options={"bogus": 1}))
    with pytest.raises(ValueError, match="iso alpha must be one of"):
        model_setup("iso", ModelRequest(options={"alpha": "soft"}))


def test_setup_state():
    s = model_setup("iso", ModelRequest(iso=(0.3,)))
    assert not s.sort and s.depth_test and not s.blend.enabled and s.table == "2d"
    lit = model_setup("iso-lit", ModelRequest(iso=(0.3,), lights=[((0, 0, 1), (1, 1, 1))] * 4))
    assert lit.vertex_program_text.count("MAX R2, R2, -R2;") == 4
    assert set(lit.parameters) == {30, 32, 33, 34, 35, 36, 37, 38, 39}


# ------------------------------------------------------------------------------ renders

def test_float_path_single_tet_plane_coverage_and_colour(tet):
    iso, col = 0.45, (0.8, 0.5, 0.25)
    r = celproj.render(tet, size=(W, W), path="float", model="iso", iso=[iso], view=VIEW, zoom=ZOOM,
                       model_options={"colors": [col]})
    px = r.pixels
    assert np.all(np.isfinite(px)) and px.min() >= 0 and px.max() <= 1
    cov, robust = expected_tet(r.camera, iso, s_tol=1e-5)
    got = px[..., 3] > 0.5
    assert cov.sum() > 300                                   # a real plane, not a corner
    assert np.array_equal(got[robust], cov[robust])
    assert (~robust).sum() < 0.05 * cov.sum()
    np.testing.assert_allclose(px[got][:, :3], np.broadcast_to(col, (got.sum(), 3)), atol=1e-6)


def test_float_path_lit_intensity(tet):
    iso, col = 0.45, (0.9, 0.9, 0.6)
    L = np.array([0.3, -0.5, 0.8])
    lc = np.array([0.7, 0.6, 0.5])
    r = celproj.render(tet, size=(W, W), path="float", model="iso-lit", iso=[iso], view=VIEW,
                       zoom=ZOOM,
                       lights=[(L, lc)], model_options={"colors": [col], "ambient": 0.1})
    got = r.pixels[..., 3] > 0.5
    shade = np.clip(0.1 + abs(GRAD @ L) / np.linalg.norm(GRAD) / np.linalg.norm(L) * lc, 0, 1)
    np.testing.assert_allclose(r.pixels[got][:, :3], np.broadcast_to(shade * col, (got.sum(), 3)),
                               atol=2e-6)


@pytest.mark.parametrize("path", ["geforce3", "radeon8500"])
def test_hardware_single_tet_coverage_within_table_resolution(tet, path):
    iso, col = 0.45, (0.8, 0.5, 0.25)
    n_s = 32
    counts = {}
    for alpha in ("binary", "ramp"):
        r = celproj.render(tet, size=(W, W), path=path, model="iso", iso=[iso], view=VIEW,
                           zoom=ZOOM,
                           table_size=n_s, model_options={"colors": [col], "alpha": alpha})
        px = r.pixels
        assert np.all(np.isfinite(px)) and px.min() >= 0 and px.max() <= 1
        got = px[..., 3] > 0.5
        # the table's node spacing in s, plus the exit error of the min texture / registers
        h = 1.0 / (n_s - 1)
        tol = (0.5 if alpha == "binary" else 0.05) * h + 1.5 * np.linalg.norm(GRAD) / 32
        cov, robust = expected_tet(r.camera, iso, s_tol=tol, geo_tol=2e-3)
        assert np.array_equal(got[robust], cov[robust]), alpha
        counts[alpha] = int((got != cov).sum())
        np.testing.assert_allclose(px[got][:, :3], np.broadcast_to(col, (got.sum(), 3)),
                                   atol=1.5 / 255)
    assert counts["ramp"] <= counts["binary"]


def test_geforce3_lit_single_tet(tet):
    iso, col = 0.45, (0.9, 0.9, 0.6)
    L = np.array([0.3, -0.5, 0.8])
    lc = np.array([0.7, 0.6, 0.5])
    r = celproj.render(tet, size=(W, W), path="geforce3", model="iso-lit", iso=[iso],
                       view=VIEW, zoom=ZOOM, lights=[(L, lc)],
                       model_options={"colors": [col], "ambient": 0.1})
    got = r.pixels[..., 3] > 0.5
    shade = np.clip(0.1 + abs(GRAD @ L) / np.linalg.norm(GRAD) / np.linalg.norm(L) * lc, 0, 1)
    # 8-bit table colour times the 8-bit primary colour in 9-bit combiners, 8-bit framebuffer
    np.testing.assert_allclose(r.pixels[got][:, :3], np.broadcast_to(shade * col, (got.sum(), 3)),
                               atol=3 / 255)


@pytest.mark.parametrize("path,azimuth,visible", [("geforce3", 90.0, 1), ("geforce3", -90.0, 0),
                                                  ("float", 90.0, 1)])
def test_box_front_most_iso_value_wins_the_depth_test(path, azimuth, visible):
    # s = x on [0, 1]^3; azimuth +90 looks from +x (the 0.6 surface is in front), -90 from -x.
    # Rays along the grid lines hit edges between two front faces of one cell, where the
    # slides' invalid-value trick gives a zero-length segment and the surface behind shows
    # through (tests/celproj/projection/test_edges.py); with the edge fix the image is exact.
    mesh = generators.box(3, field=lambda x, y, z: x)
    cols = [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    r = celproj.render(mesh, size=(40, 40), path=path, model="iso", iso=[0.3, 0.6],
                       view=(azimuth, 0.0), model_options={"colors": cols}, edge_fix="on")
    px = r.pixels
    got = px[..., 3] > 0.5
    o, d = rays(r.camera, 40, 40)
    assert abs(abs(d[0]) - 1) < 1e-9
    # the box's yz square, shrunk by a pixel: every ray there crosses both planes
    y, z = o[:, 1], o[:, 2]
    inner = ((y > 0.03) & (y < 0.97) & (z > 0.03) & (z < 0.97)).reshape(40, 40)
    assert inner.sum() > 100 and got[inner].all()
    np.testing.assert_allclose(px[inner][:, :3], np.broadcast_to(cols[visible], (inner.sum(), 3)),
                               atol=1.5 / 255)


# ------------------------------------------------------------------------------ engines

def _random_vertex_inputs(rng, m):
    opos = np.concatenate([rng.normal(size=(m, 3)), rng.uniform(-1, 1, (m, 1))], 1)
    col = np.concatenate([rng.normal(size=(m, 3)), rng.uniform(0, 1, (m, 1))], 1)
    nxy = rng.uniform(-0.7, 0.7, (m, 2))
    tex0 = np.concatenate([nxy, rng.integers(0, 3, (m, 1)), rng.uniform(0.5, 2, (m, 1))], 1)
    ins = {"OPOS": opos, "COL0": col, "TEX0": tex0}
    for a in (9, 10, 11):
        v = rng.normal(size=(m, 4))
        v[:, 3] = 0
        ins[a] = v
    return ins


def _random_params(rng):
    p = rng.normal(size=(96, 4)).astype(np.float32)
    p[8] = (1000, 0.5, 0, 0)
    p[11] = (-1, -1, 1, 0)
    p[18:21] = np.eye(4)[:3]
    return p


@pytest.mark.parametrize("n", [1, 4])
def test_isolit_program_engines_bit_identical(n):
    prog = vp.assemble(isolit_program(n), f"isolit{n}")
    rng = np.random.default_rng(7)
    ins, params = _random_vertex_inputs(rng, 300), _random_params(rng)
    a = prog.run(ins, params, engine="numpy")
    b = prog.run(ins, params, engine="numba")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k].view(np.uint32), b[k].view(np.uint32))


@pytest.mark.parametrize("precision", ["float", "hardware"])
def test_modulate_programs_engines_bit_identical_and_products(precision):
    from gpuemu import afs, gl, programs, rc
    from gpuemu.texture import Texture
    rng = np.random.default_rng(8)
    n = 400
    tex3 = (np.round(rng.uniform(0, 1, (n, 4)) * 255) / 255).astype(np.float32)
    col0 = (np.round(rng.uniform(0, 1, (n, 4)) * 255) / 255).astype(np.float32)
    comb = rc.assemble(programs.read("weiler2002/cellproj_modulate_geforce3.rc"))
    a = comb.run({"tex3": tex3, "col0": col0}, precision=precision, engine="numpy")
    b = comb.run({"tex3": tex3, "col0": col0}, precision=precision, engine="numba")
    np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
    np.testing.assert_allclose(a[:, :3], tex3[:, :3] * col0[:, :3], atol=1.01 / 510)
    np.testing.assert_array_equal(a[:, 3], tex3[:, 3])
    # the ATI program with a real 3D RGBA8 table
    k = 4
    table = Texture(gl.TEXTURE_3D)
    table.tex_image_3d(gl.TEXTURE_3D, 0, gl.RGBA8, k, k, k, 0, gl.RGBA, gl.FLOAT,
                       rng.uniform(0, 1, (k, k, k, 4)).astype(np.float32))
    table.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR)
    ati = afs.assemble(programs.read("weiler2002/cellproj_modulate_radeon8500.afs"))
    tc = {u: rng.uniform(0, 1, (n, 4)).astype(np.float32) for u in (0, 1, 3)}
    colors = {"primary": col0, "secondary": np.zeros((n, 4), np.float32)}
    x = ati.run(tc, {0: table}, colors=colors, precision=precision, engine="numpy")
    y = ati.run(tc, {0: table}, colors=colors, precision=precision, engine="numba")
    np.testing.assert_array_equal(x.view(np.uint32), y.view(np.uint32))
    plain = afs.assemble(programs.read("weiler2002/cellproj_radeon8500.afs"))
    z = plain.run(tc, {0: table}, precision=precision)
    np.testing.assert_allclose(x[:, :3], z[:, :3] * col0[:, :3], atol=2 / 4096)
    np.testing.assert_array_equal(x[:, 3], z[:, 3])


@pytest.mark.parametrize("path,alpha,n_s,max_wrong", [("float", "binary", 64, 0),
                                                      ("geforce3", "ramp", 64, 12)])
def test_oblique_two_isosurfaces_first_crossing(path, alpha, n_s, max_wrong):
    # s = x, iso 0.3 and 0.6, an oblique view: per pixel the colour of the first plane the ray
    # meets inside the box (or nothing), from the float64 ray-box intersection
    mesh = generators.box(4, field=lambda x, y, z: x)
    S = 64
    cols = [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    r = celproj.render(mesh, size=(S, S), path=path, model="iso", iso=[0.3, 0.6],
                       view=(65.0, 25.0), edge_fix="on", table_size=n_s,
                       model_options={"colors": cols, "alpha": alpha})
    o, d = rays(r.camera, S, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (0 - o) / d, (1 - o) / d
    ta, tb = np.minimum(t0, t1).max(1), np.maximum(t0, t1).min(1)
    hit = tb > ta
    xa, xb = o[:, 0] + ta * d[0], o[:, 0] + tb * d[0]
    lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
    c3, c6 = hit & (lo <= 0.3) & (0.3 <= hi), hit & (lo <= 0.6) & (0.6 <= hi)
    first6 = np.abs(0.6 - xa) < np.abs(0.3 - xa)
    want = np.where(c3 & c6, np.where(first6, 1, 0), np.where(c6, 1, np.where(c3, 0, -1)))
    px = r.pixels.reshape(-1, 4)
    got = np.where(px[:, 3] > 0.5, np.where(px[:, 2] > px[:, 0], 1, 0), -1)
    assert (want == 0).sum() > 100 and (want == 1).sum() > 100
    # entry or exit within the 8-bit sub-pixel snap (1/512 px, here 5e-5 in s) of an
    # iso-value: either answer is right
    snap = np.zeros(S * S, bool)
    for v in (0.3, 0.6):
        snap |= hit & ((np.abs(xa - v) < 2e-4) | (np.abs(xb - v) < 2e-4))
    assert snap.sum() < 5
    assert int(((got != want) & ~snap).sum()) <= max_wrong


def test_reference_path_gets_the_lit_models_ambient():
    # --path reference with model_options={"ambient": ...}: the reference lights with the same
    # ambient (reference_options), so the float path agrees with it (documented: a few pixels
    # whose entry lies within the sub-pixel snap of a crossing differ); with the reference's
    # default ambient 0.2 instead every lit pixel would be off
    mesh = generators.box(3, jitter=0.2, seed=3)
    kw = dict(size=(24, 24), model="iso-lit", iso=[0.45], view=(30, 20), edge_fix="on",
              model_options={"ambient": 0.5})
    flt = celproj.render(mesh, path="float", **kw)
    ref = celproj.render(mesh, path="reference", **kw)
    assert ref.stats["settings"]["reference_options"]["ambient"] == 0.5
    cov = (flt.pixels[..., 3] > 0.5) & (ref.pixels[..., 3] > 0.5)
    assert cov.sum() > 50
    err = np.abs(flt.pixels[..., :3].astype(np.float64) - ref.pixels[..., :3]).max(axis=-1)
    assert (err[cov] > 1e-3).mean() < 0.02
