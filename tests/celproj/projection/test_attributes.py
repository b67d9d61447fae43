import numpy as np
import pytest

from celproj.projection.attributes import VERTICES_PER_CELL, build_arrays, program_parameters
from celproj.projection.camera import Camera
from celproj.mesh.generators import box, single_tetrahedron
from celproj.mesh.tetmesh import TetMesh


def random_mesh(seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(4, 3))
    cells = np.array([[0, 1, 2, 3]])
    if np.linalg.det(pts[1:] - pts[0]) < 0:          # keep one of each orientation below
        cells = cells[:, [0, 2, 1, 3]]
    return TetMesh(pts, cells, rng.uniform(2.0, 5.0, 4))


@pytest.mark.parametrize("mesh", [single_tetrahedron(), random_mesh(1), random_mesh(2), box(2)],
                         ids=["unit", "random1", "random2", "box2"])
def test_planes_windings_and_scalars_match_float64_geometry(mesh):
    a = build_arrays(mesh)
    lo, hi = mesh.scalar_range
    n = mesh.n_cells
    pos = a.position.reshape(n, 4, 3, 4).astype(np.float64)
    col = a.color.reshape(n, 4, 3, 4).astype(np.float64)
    tex = a.texcoord.reshape(n, 4, 3, 4).astype(np.float64)
    for t in range(n):
        P = mesh.points[mesh.cells[t]]
        centre = P.mean(axis=0)
        emax = max(np.linalg.norm(P[i] - P[j]) for i in range(4) for j in range(i))
        for f in range(4):
            tri = pos[t, f, :, :3]
            # counter-clockwise seen from outside: the right-hand normal points away from the cell
            nrm = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            assert nrm @ (tri.mean(axis=0) - centre) > 0
            for j in range(3):
                nx, ny, idx, scale = tex[t, f, j]
                assert idx == j
                assert scale == pytest.approx(emax, rel=1e-6)
                nz2 = 1.0 - nx * nx - ny * ny
                assert nz2 >= -1e-6
                nvec = np.array([nx, ny, np.sqrt(max(nz2, 0.0))])
                plane_a = pos[t, f, j, 3]
                others = [tri[k] for k in range(3) if k != j]
                fourth = [p for p in P if not any(np.allclose(p, q) for q in tri)][0]
                for q in others + [fourth]:                 # the plane opposite w_j
                    assert nvec @ q == pytest.approx(plane_a, abs=1e-5)
                assert abs(nvec @ tri[j] - plane_a) > 1e-3   # and w_j is not on it
                # scalar mapped to [0, 1]
                s_true = (mesh.scalars[mesh.cells[t]][np.all(np.isclose(P, tri[j]), axis=1)][0] - lo) / (hi - lo)
                assert col[t, f, j, 3] == pytest.approx(s_true, abs=1e-6)


def test_gradient_is_the_mapped_scalar_gradient():
    mesh = random_mesh(3)
    a = build_arrays(mesh)
    P = mesh.points[mesh.cells[0]]
    s = mesh.scalars[mesh.cells[0]]
    g_true = np.linalg.solve(P[1:] - P[0], s[1:] - s[0]) / (s.max() - s.min())
    np.testing.assert_allclose(a.color[:, :3].astype(np.float64), np.tile(g_true, (12, 1)), rtol=1e-5, atol=1e-6)


def test_indices_follow_the_cell_order():
    a = build_arrays(box(1))
    idx = a.indices([3, 0])
    assert idx.dtype == np.uint32
    np.testing.assert_array_equal(idx, np.r_[np.arange(36, 48), np.arange(0, 12)])
    assert a.indices().size == VERTICES_PER_CELL * a.n_cells


def test_program_parameters_layout():
    cam = Camera.orbit(((0, 0, 0), (1, 1, 1)), 64, 32, azimuth=10, elevation=5)
    c = program_parameters(cam, thickness_range=2.0)
    assert c.dtype == np.float32 and c.shape == (96, 4)
    np.testing.assert_allclose(c[0:4], (cam.projection @ cam.modelview).astype(np.float32))
    np.testing.assert_array_equal(c[8], [1000, 0.5, 0, 0])
    np.testing.assert_array_equal(c[11], [-1, -1, 1, 0])
    np.testing.assert_array_equal(c[18:21], np.eye(4)[:3])
    # c[12] is the unit vector towards the viewer: the eye +z axis in model coordinates
    towards = np.linalg.inv(cam.modelview[:3, :3]) @ [0, 0, 1]
    np.testing.assert_allclose(c[12, :3], towards / np.linalg.norm(towards), rtol=1e-6)
    assert c[12, 3] == 0


# ------------------------------------------------------------------------------ recentre
def test_recentre_origin_grid_and_modes():
    from celproj.projection.attributes import RECENTRE_BITS, recentre_origin

    unit = ((0, 0, 0), (1, 1, 1))
    assert recentre_origin(unit, "off").tolist() == [0, 0, 0]
    assert recentre_origin(unit, "auto").tolist() == [0, 0, 0]      # near the origin: kept
    # on: the centre 0.5 rounded (halves up) to the grid step 1 = the extent's power of two
    assert recentre_origin(unit, "on").tolist() == [1, 1, 1]
    assert recentre_origin(unit, True).tolist() == [1, 1, 1]
    far = ((1e6, -2e6, 3.0), (1e6 + 3.0, -2e6 + 1.0, 4.0))          # extent 3: step 4
    o = recentre_origin(far, "auto")
    assert o.tolist() == [1e6, -2e6, 0.0]       # 1e6 / 4 is a whole number; z (3.5) kept at 0
    # the auto threshold: an offset of more than 2**RECENTRE_BITS grid steps
    step = 1.0
    edge = 2.0 ** RECENTRE_BITS * step
    assert recentre_origin(((edge - 0.5,) * 3, (edge + 0.5,) * 3), "auto").tolist() == [0] * 3
    assert recentre_origin(((edge + 0.5,) * 3, (edge + 1.5,) * 3), "auto").tolist() == [edge + 1] * 3
    with pytest.raises(ValueError, match="recentre must be"):
        recentre_origin(unit, "centre")
    with pytest.raises(ValueError, match="not finite"):
        recentre_origin(((0, 0, np.nan), (1, 1, 1)), "on")


def test_recentred_arrays_are_exact_and_describe_the_same_planes():
    # box(2) + 1e6: every coordinate a multiple of 1/2, so v - o is exact in float32 too
    base = box(2)
    far = TetMesh(base.points + 1e6, base.cells, base.scalars)
    a0 = build_arrays(base)
    a = build_arrays(far)                                     # auto: re-centred
    assert a.origin.tolist() == [1e6 + 1] * 3                 # centre 1e6 + 1/2, halves up
    # (box(2)'s float32 positions are exact, so a0 + 1e6 is the far mesh's coordinates)
    np.testing.assert_array_equal(a.position[:, :3].astype(np.float64) + a.origin,
                                  a0.position[:, :3].astype(np.float64) + 1e6)
    # plane offsets: n . (v - o) = a - n . o; the same planes as the unshifted mesh's, moved
    nrm = np.c_[a.texcoord[:, :2].astype(np.float64),
                np.sqrt(np.maximum(1 - (a.texcoord[:, :2].astype(np.float64) ** 2).sum(1), 0))]
    shift = nrm @ (np.full(3, 1e6) - a.origin)
    np.testing.assert_allclose(a.position[:, 3], a0.position[:, 3] + shift, atol=1e-6)
    np.testing.assert_array_equal(a.color, a0.color)
    np.testing.assert_array_equal(a.texcoord, a0.texcoord)
    # off: the slides' model coordinates, float32 of 1e6 + x (0.0625 apart)
    off = build_arrays(far, recentre="off")
    assert off.origin.tolist() == [0, 0, 0]
    assert np.all(off.position[:, :3] >= 1e6 - 1)


def test_program_parameters_fold_the_origin_into_the_mvp():
    cam = Camera.orbit(((1e6, 1e6, 1e6), (1e6 + 1, 1e6 + 1, 1e6 + 1)), 32, 32, 30, 20)
    o = np.full(3, 1e6 + 1)
    c = program_parameters(cam, 1.0, origin=o)
    # a model point p maps to mvp p; the re-centred point p - o through c[0..3] lands there
    p = np.array([1e6 + 0.25, 1e6 + 0.75, 1e6 + 0.5, 1.0])
    q = np.r_[p[:3] - o, 1.0]
    want = cam.mvp @ p
    np.testing.assert_allclose(c[0:4].astype(np.float64) @ q, want, atol=1e-6)
    # without folding, float32 of the same matrix against the raw point is far off
    raw = program_parameters(cam, 1.0)
    assert np.abs(raw[0:4].astype(np.float64) @ p.astype(np.float32) - want).max() > 1e-3


@pytest.mark.parametrize("scale, words", [
    (1e50, r"coordinates up to 1e\+50 \(from the origin \(0, 0, 0\)\) exceed what the float32"),
    (1e-32, r"the longest cell edge is 1.41e-32, too small for the float32 vertex arrays"),
])
def test_meshes_beyond_float32_are_refused_not_filled_with_inf_or_zero(scale, words):
    # float32 holds neither: the arrays would be inf (with an overflow warning) or 0.
    m = single_tetrahedron()
    big = TetMesh(m.points * scale, m.cells, m.scalars)
    with pytest.raises(ValueError, match=words):
        build_arrays(big)
    ok = TetMesh(m.points * (1e29 if scale > 1 else 1e-29), m.cells, m.scalars)
    a = build_arrays(ok)
    assert np.all(np.isfinite(a.position)) and np.all(a.texcoord[:, 3] > 0)


def test_a_far_mesh_fits_after_recentring():
    # extent 1e16 at 1e31 from the origin: beyond the limit as it is, within it re-centred
    m = single_tetrahedron()
    far = TetMesh(m.points * 1e16 + 1e31, m.cells, m.scalars)
    with pytest.raises(ValueError, match="exceed"):
        build_arrays(far, recentre="off")
    a = build_arrays(far, recentre="on")
    assert np.all(np.abs(a.position[:, :3]) <= 2e16) and np.all(np.isfinite(a.position))


@pytest.mark.parametrize("d", [0.0, -1.0, float("nan"), float("inf"), 1e-39])
def test_program_parameters_refuse_a_thickness_range_without_a_float32_reciprocal(d):
    cam = Camera.orbit(((0, 0, 0), (1, 1, 1)), 8, 8)
    with pytest.raises(ValueError, match="thickness_range"):     # before: ZeroDivisionError
        program_parameters(cam, d)
