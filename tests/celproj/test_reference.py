"""The exact reference renderer against closed forms written here in float64.

Expected values come from the geometry of the test meshes (half-space clipping of each pixel's
ray, computed in this file from the vertices), from closed-form volume rendering integrals and
from an independent per-ray quadrature; never from the renderer's own output.
"""
from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as hst

from celproj.projection.camera import Camera, ortho
from celproj.mesh.generators import box, hollow_box, notched_box, single_tetrahedron
from celproj.mesh.tetmesh import TetMesh
from celproj.optics.optical import (AbsorptionOnly, DepthCue, EmissionAbsorption, EmissionOnly,
                                    Isosurface, segment_integral)
from celproj.reference import gauss_error_constant, pixel_rays, render_reference
from celproj.optics.transfer import TransferFunction

TAU = 2.0
COLOR = np.array([0.9, 0.5, 0.2])


def const_tf(tau=TAU, color=COLOR):
    return TransferFunction([0.0, 1.0], [color, color], [tau, tau])


def aligned_camera(W=16, near=1.0, far=5.0, left=-9 / 16, width=2.0):
    """Looking down -z at the unit cube (model z in [0, 1] is eye z in [-3, -2]). With the
    defaults, pixel centres fall exactly on x, y = -1/2 + i/8: on the grid lines of box(4)."""
    mv = np.eye(4)
    mv[2, 3] = -3.0
    return Camera(mv, ortho(left, left + width, left, left + width, near, far), (0, 0, W, W))


def test_rays(cam, perturb=(0.0, 0.0)):
    """Origins (H, W, 3) on the near plane, direction, near-to-far length, from the matrices
    (``perturb``: the window point moved by (dx, dy) pixels)."""
    inv = np.linalg.inv(cam.projection @ cam.modelview)
    _, _, W, H = cam.viewport
    xn = 2 * (np.arange(W) + 0.5 + perturb[0]) / W - 1
    yn = 2 * (np.arange(H) + 0.5 + perturb[1]) / H - 1
    X, Y = np.meshgrid(xn, yn)
    near = np.stack([X, Y, -np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    far = np.stack([X, Y, np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    d = far[..., :3] - near[..., :3]
    L = np.linalg.norm(d, axis=-1)
    return near[..., :3], d / L[..., None], L


test_rays.__test__ = False


def clip_convex(o, d, planes, L):
    """Parametric clipping of rays o + t d (t in [0, L]) against half-spaces n . x <= a."""
    t0 = np.zeros(o.shape[:-1])
    t1 = L.copy()
    empty = np.zeros(o.shape[:-1], bool)
    for n, a in planes:
        nd = d @ n
        num = a - o @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / nd
        t0 = np.where(nd < 0, np.maximum(t0, t), t0)
        t1 = np.where(nd > 0, np.minimum(t1, t), t1)
        empty |= (nd == 0) & (num < 0)
    return np.where(empty, 0.0, np.maximum(t1 - t0, 0.0)), t0, t1


def tet_planes(P):
    planes = []
    for i in range(4):
        f = [j for j in range(4) if j != i]
        n = np.cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]])
        n /= np.linalg.norm(n)
        if n @ (P[i] - P[f[0]]) > 0:
            n = -n
        planes.append((n, n @ P[f[0]]))
    return planes


BOX_PLANES = [(np.array(v, float), a) for v, a in
              [((1, 0, 0), 1), ((-1, 0, 0), 0), ((0, 1, 0), 1), ((0, -1, 0), 0), ((0, 0, 1), 1), ((0, 0, -1), 0)]]


def const_mesh(mesh, value=0.5):
    return TetMesh(mesh.points, mesh.cells, np.full(mesh.n_points, value))


def ea_const(thick, tau=TAU, color=COLOR):
    a = -np.expm1(-tau * thick)
    return np.concatenate([a[..., None] * color, a[..., None]], axis=-1)


# ------------------------------------------------------------------ geometry: single cells, slabs
@pytest.mark.parametrize("view", [(30.0, 20.0), (-70.0, 55.0), (180.0, -35.0)])
def test_single_tetrahedron_constant_tf(view):
    mesh = single_tetrahedron()
    cam = Camera.orbit(mesh.bounds, 24, 20, *view)
    img, st = render_reference(mesh, cam, const_tf())
    o, d, L = test_rays(cam)
    thick, _, _ = clip_convex(o, d, tet_planes(mesh.points), L)
    assert np.count_nonzero(thick > 0.05) > 40
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-12)
    assert st["step_cap_pixels"] == 0 and st["entries_skipped"] == 0


def test_single_tetrahedron_linear_colour_closed_form():
    """Constant extinction, colour linear in s, s linear along the ray:
    C = c0 (1 - e^{-tau L}) + m ((1 - e^{-tau L}) / tau - L e^{-tau L}), m = dc/dx."""
    mesh = single_tetrahedron((0.0, 1.0, 0.25, 0.5))
    c0, c1 = np.array([0.0, 1.0, 0.2]), np.array([1.0, 0.0, 0.6])
    tf = TransferFunction([0.0, 1.0], [c0, c1], [3.0, 3.0])
    cam = Camera.orbit(mesh.bounds, 20, 20, 40.0, 25.0)
    tol = 1e-10
    img, st = render_reference(mesh, cam, tf, tol=tol)
    o, d, L = test_rays(cam)
    thick, t0, _ = clip_convex(o, d, tet_planes(mesh.points), L)
    # s = x (vertex values 0, 1, 0.25, 0.5 on the unit tetrahedron: s = x + 0.25 y + 0.5 z)
    g = np.array([1.0, 0.25, 0.5])
    s_in = (o + t0[..., None] * d) @ g
    dsdx = d @ g
    cin = c0 + s_in[..., None] * (c1 - c0)
    m = dsdx[..., None] * (c1 - c0)
    tau = 3.0
    E = np.exp(-tau * thick)[..., None]
    C = cin * (1 - E) + m * ((1 - E) / tau - thick[..., None] * E)
    hit = thick > 0
    np.testing.assert_allclose(img[hit][:, :3], C[hit], rtol=0, atol=tol)
    np.testing.assert_allclose(img[..., 3], -np.expm1(-tau * thick), rtol=0, atol=1e-13)
    assert st["max_error_bound"] <= tol


def test_cube_axis_view_rays_through_edges_and_vertices():
    """box(4): 320 cells; pixel centres exactly on the grid lines x, y = k/4, so rays run along
    cell faces and edges and through vertices. Every ray inside the square gets the full
    thickness 1, seamlessly; the boundary is half-open as the coverage rule's perturbation
    (+eps, -eps^2) defines it, GL's top-left rule: x in [0, 1), y in (0, 1]."""
    mesh = const_mesh(box(4))
    cam = aligned_camera()
    o, r, L = pixel_rays(cam)
    xs = o[0, :, 0]
    assert np.array_equal(xs, -0.5 + np.arange(16) / 8) and np.array_equal(o[:, 0, 1], xs)
    img, st = render_reference(mesh, cam, const_tf())
    in_x = (xs >= 0) & (xs < 1)
    in_y = (xs > 0) & (xs <= 1)
    thick = (in_y[:, None] & in_x[None, :]).astype(float)
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-13)
    assert np.array_equal(st["entries"], thick.astype(int))
    assert st["entries_skipped"] == 0 and st["step_cap_pixels"] == 0


@pytest.mark.parametrize("view", [(35.0, 25.0), (0.0, 90.0), (45.0, 35.26438968)])
def test_jittered_cube_slab(view):
    """Jittered interior vertices (flat outer faces): any view must give the slab thickness."""
    mesh = const_mesh(box(3, jitter=0.2, seed=3))
    cam = Camera.orbit(mesh.bounds, 24, 24, *view)
    img, st = render_reference(mesh, cam, const_tf())
    o, d, L = test_rays(cam)
    thick, _, _ = clip_convex(o, d, BOX_PLANES, L)
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-12)
    assert st["entries_skipped"] == 0 and st["step_cap_pixels"] == 0


def test_grazing_rays_along_faces_of_a_tetrahedron():
    """Looking down -z, the faces x = 0 and y = 0 of the unit tetrahedron are parallel to the
    rays, and the pixel column x = 0 lies in one of them. Thickness 1 - x - y, half-open by
    the top-left rule: the left edge x = 0 is in, the bottom edge y = 0 and the hypotenuse
    (a right edge) are out."""
    mesh = single_tetrahedron()
    cam = aligned_camera()
    img, st = render_reference(mesh, cam, const_tf())
    xs = -0.5 + np.arange(16) / 8
    X, Y = np.meshgrid(xs, xs)
    thick = np.where((X >= 0) & (Y > 0) & (X + Y < 1), 1 - X - Y, 0.0)
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-13)


def test_hollow_box_two_entries():
    """Cavity [1/4, 3/4]^3: rays through it enter twice and integrate 1/2 in all (edges by the
    top-left rule: x in [., .), y in (., .])."""
    mesh = hollow_box(4, hole=0.5)
    cam = aligned_camera()
    img, st = render_reference(mesh, cam, const_tf())
    xs = -0.5 + np.arange(16) / 8
    X, Y = np.meshgrid(xs, xs)
    sq = (X >= 0) & (X < 1) & (Y > 0) & (Y <= 1)
    cav = (X >= 0.25) & (X < 0.75) & (Y > 0.25) & (Y <= 0.75)
    thick = np.where(cav, 0.5, np.where(sq, 1.0, 0.0))
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-13)
    assert np.array_equal(st["entries"], sq.astype(int) + cav.astype(int))


def test_hollow_box_oblique_view():
    mesh = hollow_box(4, hole=0.5)
    cam = Camera.orbit(mesh.bounds, 28, 28, 25.0, 30.0)
    img, st = render_reference(mesh, cam, const_tf())
    o, d, L = test_rays(cam)
    outer, _, _ = clip_convex(o, d, BOX_PLANES, L)
    hole = [(n, (0.75 if a == 1 else -0.25)) for n, a in BOX_PLANES]
    inner, _, _ = clip_convex(o, d, hole, L)
    thick = outer - inner
    np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-12)
    assert np.count_nonzero(st["entries"] == 2) > 20


def test_camera_inside_mesh_integrates_from_the_near_plane():
    mesh = const_mesh(box(2))
    # near plane at eye distance 2.5 = model z 0.5; far plane at 2.75 = model z 0.25
    cam = aligned_camera(near=2.5)
    img, _ = render_reference(mesh, cam, const_tf())
    xs = -0.5 + np.arange(16) / 8
    sq = ((xs > 0) & (xs <= 1))[:, None] & ((xs >= 0) & (xs < 1))[None, :]   # [y, x]
    np.testing.assert_allclose(img, ea_const(np.where(sq, 0.5, 0.0)), rtol=0, atol=1e-13)
    cam = aligned_camera(near=2.5, far=2.75)
    img, _ = render_reference(mesh, cam, const_tf())
    np.testing.assert_allclose(img, ea_const(np.where(sq, 0.25, 0.0)), rtol=0, atol=1e-13)


def test_degenerate_cell_contributes_nothing():
    """A flat cell glued under the tetrahedron's z = 0 face changes nothing."""
    tet = single_tetrahedron()
    pts = np.vstack([tet.points, [[0.25, 0.25, 0.0]]])
    cells = np.array([[0, 1, 2, 3], [0, 2, 1, 4]])
    mesh = TetMesh(pts, cells, np.zeros(5))
    cam = Camera.orbit(tet.bounds, 20, 20, 30.0, -40.0)          # from below
    img, st = render_reference(mesh, cam, const_tf())
    ref, _ = render_reference(const_mesh(tet, 0.0), cam, const_tf())
    assert st["degenerate_cells_removed"] == 1
    np.testing.assert_allclose(img, ref, rtol=0, atol=1e-14)
    assert np.count_nonzero(img[..., 3]) > 30


def chord_sum(mesh, o, d, L):
    """Sum over all cells of each ray's chord through the cell (half-space clipping of every
    cell, from the vertices): the thickness of the mesh along each ray, walk-free."""
    P = mesh.points[mesh.cells]                                  # (m, 4, 3)
    out = np.zeros(o.shape[:-1])
    planes = []
    for i in range(4):
        f = [j for j in range(4) if j != i]
        n = np.cross(P[:, f[1]] - P[:, f[0]], P[:, f[2]] - P[:, f[0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        flip = np.einsum("ij,ij->i", n, P[:, i] - P[:, f[0]]) > 0
        n[flip] *= -1
        planes.append((n, np.einsum("ij,ij->i", n, P[:, f[0]])))
    for idx in np.ndindex(out.shape):
        t0 = np.zeros(len(P))
        t1 = np.full(len(P), L[idx])
        for n, a in planes:
            nd = n @ d[idx]
            num = a - n @ o[idx]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = num / nd
            t0 = np.where(nd < 0, np.maximum(t0, t), t0)
            t1 = np.where(nd > 0, np.minimum(t1, t), t1)
            t1 = np.where((nd == 0) & (num < 0), -np.inf, t1)
        out[idx] = np.maximum(t1 - t0, 0).sum()
    return out


@pytest.mark.parametrize("view", [(20.0, 15.0), (90.0, 0.0), (-60.0, 40.0)])
def test_notched_box_equals_sum_of_chords(view):
    """A U-shaped mesh (rays along x leave and re-enter): the walk against every cell's chord."""
    mesh = const_mesh(notched_box(4, notch=0.5))
    cam = Camera.orbit(mesh.bounds, 20, 20, *view)
    img, st = render_reference(mesh, cam, const_tf())
    o, d, L = test_rays(cam)
    np.testing.assert_allclose(img, ea_const(chord_sum(mesh, o, d, L)), rtol=0, atol=1e-12)
    assert st["step_cap_pixels"] == 0 and st["folded_faces"] == 0
    if view == (90.0, 0.0):
        assert np.count_nonzero(st["entries"] == 2) > 10


@settings(max_examples=8, deadline=None)
@given(az=hst.floats(-180, 180), el=hst.floats(-89, 89), zoom=hst.floats(0.8, 2.5),
       which=hst.sampled_from(["notched", "hollow"]))
@example(az=0.0, el=0.0, zoom=0.8660254037844386, which="notched")   # rays along faces
def test_random_views_of_non_convex_meshes_equal_sum_of_chords(az, el, zoom, which):
    mesh = const_mesh(notched_box(4) if which == "notched" else hollow_box(4))
    cam = Camera.orbit(mesh.bounds, 12, 12, az, el, zoom)
    img, st = render_reference(mesh, cam, const_tf())
    exact = ea_const(chord_sum(mesh, *test_rays(cam)))
    # A ray exactly along a face or through an edge (az = el = 0 and its like) is decided by
    # the ray through the window point perturbed by (+eps, -eps^2) (the axis-view test
    # below): per pixel, the image is the sum of chords of the ray or of the perturbed ray.
    perturbed = ea_const(chord_sum(mesh, *test_rays(cam, (1e-7, -1e-13))))
    ok = np.all(np.abs(img - exact) <= 1e-12, axis=-1) | \
        np.all(np.abs(img - perturbed) <= 1e-12, axis=-1)
    assert ok.all(), (np.argwhere(~ok)[:5], img[~ok][:3], exact[~ok][:3], perturbed[~ok][:3])
    assert st["step_cap_pixels"] == 0


def axis_cameras():
    """The 24 axis-aligned orientations, each with pixel centres on the grid lines k/8."""
    import itertools
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product([1, -1], repeat=3):
            R = np.zeros((3, 3))
            for row, (col, sg) in enumerate(zip(perm, signs)):
                R[row, col] = sg
            if np.linalg.det(R) > 0:
                mv = np.eye(4)
                mv[:3, :3] = R
                mv[:3, 3] = -R @ np.full(3, 0.5) + np.array([0.5, 0.5, -3.0])
                yield Camera(mv, ortho(-9 / 16, 23 / 16, -9 / 16, 23 / 16, 1, 5), (0, 0, 16, 16))


@pytest.mark.parametrize("which", ["notched", "hollow"])
def test_axis_views_follow_the_perturbed_ray(which):
    """Rays exactly along faces, along edges and through vertices of non-convex meshes, in all
    24 axis-aligned orientations: each pixel gets the thickness of the ray through the window
    point perturbed by (+eps, -eps^2), here the sum of chords at (+1e-7, -1e-13) pixels."""
    mesh = const_mesh(notched_box(4) if which == "notched" else hollow_box(4))
    n_cams = 0
    for cam in axis_cameras():
        img, st = render_reference(mesh, cam, const_tf())
        inv = np.linalg.inv(cam.projection @ cam.modelview)
        xn = 2 * (np.arange(16) + 0.5 + 1e-7) / 16 - 1
        yn = 2 * (np.arange(16) + 0.5 - 1e-13) / 16 - 1
        X, Y = np.meshgrid(xn, yn)
        one = np.ones_like(X)
        near = np.stack([X, Y, -one, one], -1) @ inv.T
        far = np.stack([X, Y, one, one], -1) @ inv.T
        d = far[..., :3] - near[..., :3]
        L = np.linalg.norm(d, axis=-1)
        thick = chord_sum(mesh, near[..., :3], d / L[..., None], L)
        np.testing.assert_allclose(img, ea_const(thick), rtol=0, atol=1e-12)
        n_cams += 1
    assert n_cams == 24


def test_folded_mesh_is_reported_and_bounded():
    """Two cells on the same side of their shared face overlap; the walk leaves the mesh at
    the fold instead of running on, so no pixel exceeds the sum of chords."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.2, 0.2, 0.5]], float)
    # both positively oriented, both apexes above the shared face (0, 1, 2)
    mesh = TetMesh(pts, np.array([[0, 1, 2, 3], [0, 1, 2, 4]]), np.zeros(5))
    cam = Camera.orbit(mesh.bounds, 20, 20, 30.0, -40.0)
    img, st = render_reference(mesh, cam, const_tf())
    o, d, L = test_rays(cam)
    chords = chord_sum(mesh, o, d, L)
    thick = -np.log1p(-img[..., 3]) / TAU
    assert st["folded_faces"] == 1
    assert np.all(np.isfinite(img)) and np.all(thick <= chords + 1e-12)


# ------------------------------------------------------------------ accuracy of the integral
def linear_box_reference(cam, tf, n_per_piece=48):
    """EA of the field s = (x + y + z) / 3 on the unit cube by an independent per-ray
    quadrature: pieces split where s crosses a TF control point, optical depth exact
    (trapezoid of linear tau), emission by 48-point Gauss on 8 sub-intervals per piece."""
    o, d, L = test_rays(cam)
    thick, t0, t1 = clip_convex(o, d, BOX_PLANES, L)
    g = np.ones(3) / 3
    out = np.zeros(o.shape[:-1] + (4,))
    gx, gw = np.polynomial.legendre.leggauss(n_per_piece)
    gx, gw = 0.5 * (gx + 1), 0.5 * gw
    for idx in zip(*np.nonzero(thick > 0)):
        a, b = t0[idx], t1[idx]
        sa = (o[idx] + a * d[idx]) @ g
        ds = d[idx] @ g
        cuts = [a, b] + [a + (s - sa) / ds for s in tf.s if ds != 0 and a < a + (s - sa) / ds < b]
        cuts = np.sort(cuts)
        D = 0.0
        C = np.zeros(3)
        for p, q in zip(cuts[:-1], cuts[1:]):
            sub = np.linspace(p, q, 9)
            taup = tf.extinction(sa + (p - a) * ds)
            k = (tf.extinction(sa + (q - a) * ds) - taup) / (q - p)
            for u, v in zip(sub[:-1], sub[1:]):
                x = u + (v - u) * gx
                s = sa + (x - a) * ds
                Dx = D + taup * (x - p) + 0.5 * k * (x - p) ** 2
                C += ((v - u) * gw * np.exp(-Dx) * tf.extinction(s)) @ tf.color(s)
            D += 0.5 * (taup + tf.extinction(sa + (q - a) * ds)) * (q - p)
        out[idx] = [*C, -np.expm1(-D)]
    return out


FEATURE_TF = TransferFunction([0.0, 0.3, 0.45, 0.6, 1.0],
                              [[0, 0, 1], [0, 1, 1], [1, 1, 0], [1, 0, 0], [1, 1, 1]],
                              [0.5, 4.0, 12.0, 1.0, 6.0])


def test_convergence_as_tol_tightens():
    mesh = box(2, field="linear")
    cam = Camera.orbit(mesh.bounds, 14, 14, 30.0, 25.0, zoom=1.3)
    ref = linear_box_reference(cam, FEATURE_TF)
    errs = []
    for tol in (3e-2, 1e-3, 1e-5, 1e-8, 1e-11):
        img, st = render_reference(mesh, cam, FEATURE_TF, tol=tol)
        err = np.abs(img - ref).max()
        errs.append(err)
        assert err <= tol, (tol, err)
        assert st["max_error_bound"] <= tol
        assert np.all(st["error_bound"] >= 0)
    assert errs[-1] < 1e-11 and errs[0] > 10 * errs[-1]
    assert all(b <= a * 1.5 + 1e-13 for a, b in zip(errs, errs[1:]))


def test_error_bound_is_a_bound_on_the_segment_integral():
    """Per segment, at several sizes delta, the a-priori bound of gauss_error_constant must
    exceed the true error (closed form: constant extinction, linear colour)."""
    from celproj.reference import _quad, _GX, _GW
    tau, h, c0, m = 5.0, 1.7, 0.2, 0.4
    exact = (c0 * (1 - np.exp(-tau * h)) + m * ((1 - np.exp(-tau * h)) / tau - h * np.exp(-tau * h)))
    for delta in (0.25, 1.0, 3.0, 8.0):
        E, Z = gauss_error_constant(delta)
        pc = np.zeros((3, 3))
        pc[0, :] = c0 * tau
        pc[1, :] = m * tau
        st = np.zeros(7)
        _quad(h, pc, 0.0, tau, 0.0, True, 1.0, 0.0, -1.0, delta, E, Z, _GX, _GW, st)
        err = abs(st[0] - exact)
        assert err <= st[4] + 4e-16, (delta, err, st[4])      # + rounding


def test_segment_integral_agrees_on_one_cell():
    """optical.segment_integral (the shared ground truth) against the ray caster at tight
    tolerance, per pixel of a single-cell image (one segment per ray)."""
    mesh = single_tetrahedron((0.1, 0.9, 0.35, 0.6))
    cam = Camera.orbit(mesh.bounds, 16, 16, 50.0, 30.0)
    img, _ = render_reference(mesh, cam, FEATURE_TF, tol=1e-13)
    o, d, L = test_rays(cam)
    thick, t0, t1 = clip_convex(o, d, tet_planes(mesh.points), L)
    g = np.array([0.8, 0.25, 0.5])
    sf = (o + t0[..., None] * d) @ g + 0.1
    sb = (o + t1[..., None] * d) @ g + 0.1
    seg = segment_integral(FEATURE_TF, sf, sb, thick, "emission_absorption")
    hit = thick > 0
    np.testing.assert_allclose(img[hit], seg[hit], rtol=0, atol=1e-12)


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_scale_invariance_and_extreme_extinction(scale):
    """The tetrahedron scaled by k with extinction / k gives the same image; an extinction of
    1e7 per unit gives alpha 1 and the TF colour (early termination within tol)."""
    tet = single_tetrahedron((0.0, 1.0, 0.25, 0.5))
    big = TetMesh(tet.points * scale, tet.cells, tet.scalars)
    cam = Camera.orbit(tet.bounds, 16, 16, 40.0, 25.0)
    cam_big = Camera.orbit(big.bounds, 16, 16, 40.0, 25.0)
    a, _ = render_reference(tet, cam, FEATURE_TF, tol=1e-9)
    b, _ = render_reference(big, cam_big, FEATURE_TF.scaled(1.0 / scale), tol=1e-9)
    np.testing.assert_allclose(a, b, rtol=0, atol=2e-9)
    c0 = np.array([0.2, 0.7, 0.1])
    img, st = render_reference(const_mesh(tet), cam, const_tf(1e7, c0), tol=1e-8)
    o, d, L = test_rays(cam)
    thick, _, _ = clip_convex(o, d, tet_planes(tet.points), L)
    hit = thick > 1e-6
    np.testing.assert_allclose(img[hit], np.broadcast_to([*c0, 1.0], img[hit].shape), rtol=0, atol=1e-8)


# ------------------------------------------------------------------ other optical models
def test_emission_and_absorption_only_slab():
    mesh = const_mesh(box(2))
    cam = aligned_camera()
    xs = -0.5 + np.arange(16) / 8
    # [y, x], half-open by the top-left rule: x in [0, 1), y in (0, 1]
    sq = (((xs > 0) & (xs <= 1))[:, None] & ((xs >= 0) & (xs < 1))[None, :]).astype(float)
    bg = np.array([0.2, 0.4, 0.6, 1.0])
    img, _ = render_reference(mesh, cam, const_tf(), EmissionOnly(), background=bg)
    exp = bg + np.concatenate([COLOR * TAU, [0.0]]) * sq[..., None]
    np.testing.assert_allclose(img, exp, rtol=0, atol=1e-13)
    img, _ = render_reference(mesh, cam, const_tf(), EmissionOnly(emission="separate", emission_scale=0.5),
                              background=bg)
    np.testing.assert_allclose(img, bg + np.concatenate([COLOR * 0.5, [0.0]]) * sq[..., None], rtol=0, atol=1e-13)
    img, _ = render_reference(mesh, cam, const_tf(), AbsorptionOnly(), background=bg)
    np.testing.assert_allclose(img, bg * np.exp(-TAU * sq)[..., None], rtol=0, atol=1e-13)
    img, _ = render_reference(mesh, cam, const_tf(), "ea", background=bg)
    a = ea_const(sq)
    np.testing.assert_allclose(img, a + (1 - a[..., 3:]) * bg, rtol=0, atol=1e-13)


def test_separate_emission_ea():
    """E = k c, constant tau: C = k c (1 - e^{-tau L}) / tau."""
    mesh = const_mesh(box(2))
    cam = Camera.orbit(mesh.bounds, 16, 16, 20.0, 30.0)
    tol = 1e-9
    img, _ = render_reference(mesh, cam, const_tf(), EmissionAbsorption(emission="separate", emission_scale=3.0),
                              tol=tol)
    o, d, L = test_rays(cam)
    thick, _, _ = clip_convex(o, d, BOX_PLANES, L)
    a = -np.expm1(-TAU * thick)
    np.testing.assert_allclose(img[..., :3], 3.0 * COLOR * (a / TAU)[..., None], rtol=0, atol=tol)
    np.testing.assert_allclose(img[..., 3], a, rtol=0, atol=1e-13)


@pytest.mark.parametrize("mode", ["linear", "exp"])
def test_depth_cue(mode):
    """Eye distance z runs from 2 (front face z = 1) to 3 (back face) along each ray."""
    if mode == "linear":
        model = DepthCue(near=1.5, far=2.5, mode="linear")
        w_int = 0.125                    # int_2^3 clamp(2.5 - z, 0, 1) dz
        weight = lambda z: np.clip(2.5 - z, 0, 1)
    else:
        model = DepthCue(near=2.0, mode="exp", density=1.5)
        w_int = (1 - np.exp(-1.5)) / 1.5
        weight = lambda z: np.exp(-1.5 * np.maximum(z - 2.0, 0))
    mesh = const_mesh(box(2))
    cam = aligned_camera()
    xs = -0.5 + np.arange(16) / 8
    sq = ((xs > 0) & (xs <= 1))[:, None] & ((xs >= 0) & (xs < 1))[None, :]   # [y, x]
    tol = 1e-10
    img, st = render_reference(mesh, cam, const_tf(), model, tol=tol)
    exp = np.where(sq[..., None], COLOR * TAU * w_int, 0.0)
    np.testing.assert_allclose(img[..., :3], exp, rtol=0, atol=tol)
    assert st["max_error_bound"] <= tol
    # "front" sampling: one weight per cell at its entry point. The single tetrahedron seen
    # down -z: one cell per ray, entered at model z = 1 - x - y, eye distance 2 + x + y
    tet = const_mesh(single_tetrahedron())
    img, _ = render_reference(tet, cam, const_tf(), model, depth_cue_sampling="front")
    X, Y = np.meshgrid(xs, xs)
    tri = (X >= 0) & (Y > 0) & (X + Y < 1)         # top-left rule: bottom edge y = 0 out
    exp = np.where(tri[..., None], COLOR * TAU * ((1 - X - Y) * weight(2 + X + Y))[..., None], 0.0)
    np.testing.assert_allclose(img[..., :3], exp, rtol=0, atol=1e-13)


def test_depth_cue_from_a_reference_point():
    """z = (x - c) . r from c = the cube's centre: -1/2 at the front face, +1/2 at the back;
    DepthCue(near=-1/2, far=1/2) falls from 1 to 0 across the cube: int w = 1/2."""
    mesh = const_mesh(box(2))
    cam = aligned_camera()
    img, _ = render_reference(mesh, cam, const_tf(), DepthCue(near=-0.5, far=0.5), tol=1e-10,
                              depth_reference=(0.5, 0.5, 0.5))
    xs = -0.5 + np.arange(16) / 8
    sq = ((xs > 0) & (xs <= 1))[:, None] & ((xs >= 0) & (xs < 1))[None, :]   # [y, x]
    np.testing.assert_allclose(img[..., :3], np.where(sq[..., None], COLOR * TAU * 0.5, 0.0), rtol=0, atol=1e-12)


def test_mip_linear_field():
    mesh = box(3, field="linear")
    tf = TransferFunction([0.2, 0.5, 0.9], [[0, 0, 0.2], [0.3, 0.6, 0.4], [1, 0.8, 0.9]], [1, 1, 1])
    cam = Camera.orbit(mesh.bounds, 20, 20, 35.0, 25.0)
    img, _ = render_reference(mesh, cam, tf, "mip")
    o, d, L = test_rays(cam)
    thick, t0, t1 = clip_convex(o, d, BOX_PLANES, L)
    g = np.ones(3) / 3
    smax = np.maximum((o + t0[..., None] * d) @ g, (o + t1[..., None] * d) @ g)
    hit = thick > 1e-9
    exp = np.concatenate([tf.color(smax), np.clip((smax - 0.2) / 0.7, 0, 1)[..., None]], axis=-1)
    np.testing.assert_allclose(img[hit], exp[hit], rtol=0, atol=1e-12)
    assert np.all(img[thick == 0] == 0)


def test_mip_modes_differ_for_a_non_monotone_tf():
    """TF colour peaking at s = 0.5: "channel" takes the peak wherever the ray passes 0.5,
    "scalar" the colour at the largest scalar (a ray from 0.2 to 0.9: c(0.9))."""
    mesh = box(3, field="linear")
    tf = TransferFunction([0.0, 0.5, 1.0], [[0, 0, 0], [1, 1, 1], [0, 0, 0]], [1, 1, 1])
    cam = Camera.orbit(mesh.bounds, 16, 16, 35.0, 25.0)
    a, _ = render_reference(mesh, cam, tf, "mip")
    b, _ = render_reference(mesh, cam, tf, "mip", mip_mode="scalar")
    o, d, L = test_rays(cam)
    thick, t0, t1 = clip_convex(o, d, BOX_PLANES, L)
    g = np.ones(3) / 3
    sa, sb = (o + t0[..., None] * d) @ g, (o + t1[..., None] * d) @ g
    lo, hi = np.minimum(sa, sb), np.maximum(sa, sb)
    hit = thick > 1e-9
    peak = np.where((lo < 0.5) & (hi > 0.5), 1.0, np.maximum(tf.color(lo)[..., 0], tf.color(hi)[..., 0]))
    np.testing.assert_allclose(a[hit][:, 0], peak[hit], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b[hit][:, :3], tf.color(hi)[hit], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b[hit][:, 3], hi[hit], rtol=0, atol=1e-12)
    assert np.count_nonzero(np.abs(a - b) > 0.1) > 10


def _iso_expect(cam, isovals, g, s0):
    o, d, L = test_rays(cam)
    thick, t0, t1 = clip_convex(o, d, BOX_PLANES, L)
    sa = (o + t0[..., None] * d) @ g + s0
    sb = (o + t1[..., None] * d) @ g + s0
    hits = []
    for k, v in enumerate(isovals):
        crossed = (thick > 0) & ((sa >= v) != (sb >= v))
        lam = t0 + (v - sa) / (sb - sa) * (t1 - t0)
        hits.append((crossed, lam))
    return hits, thick


def test_isosurfaces_flat_and_lit_linear_field():
    mesh = box(3, field="linear")
    cam = Camera.orbit(mesh.bounds, 24, 24, -40.0, 30.0)
    iso = (0.3, 0.6)
    cols = ((1.0, 0.0, 0.0), (0.0, 0.5, 1.0))
    hits, thick = _iso_expect(cam, iso, np.ones(3) / 3, 0.0)
    (c0, l0), (c1, l1) = hits
    first0 = c0 & (~c1 | (l0 <= l1))
    first1 = c1 & ~first0
    assert first0.sum() > 10 and first1.sum() > 10
    img, st = render_reference(mesh, cam, None, Isosurface(iso, colors=cols))
    exp = np.zeros(img.shape)
    exp[first0] = [*cols[0], 1.0]
    exp[first1] = [*cols[1], 1.0]
    np.testing.assert_array_equal(img, exp)
    depth = np.where(first0, l0, np.where(first1, l1, -1.0))
    np.testing.assert_allclose(st["first_hit"], depth, rtol=0, atol=1e-12)
    # lit: material x clamp(ambient + sum |n . L| colour), n = (1, 1, 1) / sqrt 3
    lights = [((0.0, 0.0, -2.0), (0.5, 0.4, 0.3)), ((1.0, 1.0, 0.0), (0.6, 0.6, 0.9))]
    amb = (0.1, 0.2, 0.0)
    n = np.ones(3) / np.sqrt(3)
    light = np.array(amb) + abs(n[2]) * np.array([0.5, 0.4, 0.3]) + abs(n @ [1, 1, 0]) / np.sqrt(2) * np.array(
        [0.6, 0.6, 0.9])
    light = np.clip(light, 0, 1)
    img, _ = render_reference(mesh, cam, None, Isosurface(iso, colors=cols, lit=True), lights=lights, ambient=amb)
    exp[first0, :3] = np.array(cols[0]) * light
    exp[first1, :3] = np.array(cols[1]) * light
    np.testing.assert_allclose(img, exp, rtol=0, atol=1e-13)


def test_semi_transparent_isosurfaces_composite_front_to_back():
    mesh = box(3, field="linear")
    cam = Camera.orbit(mesh.bounds, 20, 20, -40.0, 30.0)
    iso = (0.4, 0.6)
    cols = np.array([[1.0, 0.0, 0.0], [0.0, 0.5, 1.0]])
    ops = (0.5, 0.25)
    bg = np.array([0.0, 0.0, 0.0, 0.0])
    img, _ = render_reference(mesh, cam, None, Isosurface(iso, colors=tuple(map(tuple, cols)), opacities=ops),
                              background=bg)
    hits, _ = _iso_expect(cam, iso, np.ones(3) / 3, 0.0)
    exp = np.zeros(img.shape)
    (c0, l0), (c1, l1) = hits
    for idx in np.ndindex(img.shape[:2]):
        seq = sorted([(l[idx], k) for k, (c, l) in enumerate(((c0, l0), (c1, l1))) if c[idx]])
        T = 1.0
        for _, k in seq:
            exp[idx][:3] += T * ops[k] * cols[k]
            exp[idx][3] += T * ops[k]
            T *= 1 - ops[k]
    np.testing.assert_allclose(img, exp, rtol=0, atol=1e-14)
    assert np.count_nonzero(np.isclose(img[..., 3], 1 - 0.5 * 0.75)) >= 5   # both crossed


def test_lit_isosurface_default_light_is_a_headlight():
    """No lights: ambient 0.2 plus a headlight of colour 0.8 along towards_viewer()."""
    mesh = box(2, field="linear")
    cam = Camera.orbit(mesh.bounds, 12, 12, -40.0, 30.0)
    img, _ = render_reference(mesh, cam, None, Isosurface((0.5,), lit=True))
    n = np.ones(3) / np.sqrt(3)
    light = min(0.2 + 0.8 * abs(n @ cam.towards_viewer()), 1.0)
    hit = img[..., 3] > 0
    assert hit.sum() > 10
    np.testing.assert_allclose(img[hit][:, :3], light, rtol=0, atol=1e-14)


def test_iso_model_by_name():
    mesh = box(2, field="linear")
    cam = Camera.orbit(mesh.bounds, 12, 12)
    a, _ = render_reference(mesh, cam, None, "iso", iso=0.5)
    b, _ = render_reference(mesh, cam, None, Isosurface((0.5,)))
    np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ determinism and errors
def test_deterministic_across_thread_counts():
    mesh = hollow_box(4, hole=0.5, field="sine")
    cam = Camera.orbit(mesh.bounds, 24, 24, 33.0, 27.0)
    tf = FEATURE_TF
    n = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a, sa = render_reference(mesh, cam, tf, tol=1e-7)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        b, sb = render_reference(mesh, cam, tf, tol=1e-7, tile_rows=5)
    finally:
        numba.set_num_threads(n)
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))
    assert np.array_equal(sa["error_bound"], sb["error_bound"])


def test_progress_callback():
    mesh = single_tetrahedron()
    cam = Camera.orbit(mesh.bounds, 8, 10)
    calls = []
    render_reference(mesh, cam, const_tf(), progress=lambda d, t: calls.append((d, t)), tile_rows=4)
    assert calls == [(4, 10), (8, 10), (10, 10)]


def test_bad_input_gives_clear_errors():
    mesh = single_tetrahedron()
    cam = Camera.orbit(mesh.bounds, 8, 8)
    with pytest.raises(ValueError, match="tol"):
        render_reference(mesh, cam, const_tf(), tol=0.0)
    with pytest.raises(ValueError, match="TransferFunction"):
        render_reference(mesh, cam, None, "ea")
    # perspective renders (tests/celproj/test_reference_perspective.py), but not with the eye
    # inside the mesh: the identity modelview puts the eye on the tetrahedron's face z = 0
    from celproj.projection.camera import frustum
    persp = Camera(np.eye(4), frustum(-1, 1, -1, 1, 0.1, 10.0), cam.viewport)
    with pytest.raises(ValueError, match="behind the eye"):
        render_reference(mesh, persp, const_tf())
    infinite = Camera(np.eye(4), np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -0.2], [0, 0, -1, 0.0]]),
                      cam.viewport)        # far plane at infinity
    with pytest.raises(ValueError, match="finite distances"):
        render_reference(mesh, infinite, const_tf())
    with pytest.raises(ValueError, match="iso="):
        render_reference(mesh, cam, const_tf(), "mip", iso=0.3)
    with pytest.raises(ValueError, match="lights"):
        render_reference(mesh, cam, None, "iso_lit", iso=0.3, lights=[1, 2])
