import numpy as np
import pytest

from celproj.mesh.connectivity import SEED_FACES, STANDARD_FACES, compute_connectivity, face_table
from celproj.mesh.generators import box, single_tetrahedron
from celproj.errors import MeshError
from celproj.mesh.tetmesh import TetMesh


def test_single_tet_planes_analytic():
    m = single_tetrahedron()
    c = compute_connectivity(m)
    s3 = 1 / np.sqrt(3)
    # standard: face i opposite vertex i
    np.testing.assert_allclose(c.normals[0], [[s3, s3, s3], [-1, 0, 0], [0, -1, 0], [0, 0, -1]], atol=1e-15)
    np.testing.assert_allclose(c.offsets[0], [s3, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(c.face_areas[0], [np.sqrt(3) / 2, 0.5, 0.5, 0.5])
    np.testing.assert_array_equal(c.neighbor, -np.ones((1, 4)))
    assert c.boundary_faces.shape == (4, 2)
    # scalars 0, 1/3, 2/3, 1 at the corners: s = x/3 + 2y/3 + z
    np.testing.assert_allclose(c.gradient[0], [1 / 3, 2 / 3, 1], rtol=1e-14)
    assert c.gradient_constant[0] == pytest.approx(0.0, abs=1e-15)


def test_seed_convention_vertex_in_face():
    m = box(2, jitter=0.1)
    c = compute_connectivity(m, convention="seed")
    P = m.points[m.cells]                                  # (m, 4, 3)
    # v_{t,i} lies in face i: n_{t,i} . v_{t,i} = offset_{t,i}
    np.testing.assert_allclose(np.einsum("tij,tij->ti", c.normals, P), c.offsets, atol=1e-13)
    # and the opposite vertex is strictly inside
    opp = P[:, c.opposite_vertex]
    assert np.all(np.einsum("tij,tij->ti", c.normals, opp) < c.offsets)
    assert face_table("seed")[1].tolist() == [3, 0, 1, 2]
    with pytest.raises(ValueError, match="unknown face convention"):
        face_table("other")


@pytest.mark.parametrize("convention", ["standard", "seed"])
def test_neighbours_are_symmetric_and_share_vertices(convention):
    m = box((3, 2, 2), jitter=0.1, seed=1)
    c = compute_connectivity(m, convention=convention)
    faces = STANDARD_FACES if convention == "standard" else SEED_FACES
    t, i = np.nonzero(c.neighbor >= 0)
    a, f = c.neighbor[t, i], c.neighbor_face[t, i]
    np.testing.assert_array_equal(c.neighbor[a, f], t)      # a_{a_{t,i}, f_{t,i}} = t
    np.testing.assert_array_equal(c.neighbor_face[a, f], i)
    va = np.sort(m.cells[t[:, None], faces[i]], axis=1)
    vb = np.sort(m.cells[a[:, None], faces[f]], axis=1)
    np.testing.assert_array_equal(va, vb)
    # shared faces have opposite normals and offsets
    np.testing.assert_allclose(c.normals[t, i], -c.normals[a, f], atol=1e-12)
    np.testing.assert_allclose(c.offsets[t, i], -c.offsets[a, f], atol=1e-12)


def test_gradient_of_linear_field_is_exact():
    g = np.array([0.3, -1.2, 2.5])
    m = box(3, field=lambda x, y, z: 0.7 + g[0] * x + g[1] * y + g[2] * z, jitter=0.15, seed=2)
    c = m.connectivity()
    np.testing.assert_allclose(c.gradient, np.broadcast_to(g, c.gradient.shape), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c.gradient_constant, 0.7, atol=1e-12)
    x = m.centroids()
    np.testing.assert_allclose(c.scalar_at(np.arange(m.n_cells), x), 0.7 + x @ g, atol=1e-12)


def test_sliver_gradient_and_planes():
    # a sliver of height 1e-7: the gradient of a linear field must still be recovered
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 1e-7]])
    g = np.array([1.0, 2.0, 3.0])
    m = TetMesh(pts, [[0, 1, 2, 3]], pts @ g)
    c = m.connectivity()
    assert not c.degenerate_gradient[0]
    np.testing.assert_allclose(c.gradient[0], g, rtol=1e-8)
    assert np.all(np.isfinite(c.normals))
    # zero volume: least-squares (minimum-norm) gradient, no NaN
    pts2 = pts.copy()
    pts2[3, 2] = 0.0
    c2 = TetMesh(pts2, [[0, 1, 2, 3]], pts2 @ g).connectivity()
    assert c2.degenerate_gradient[0]
    np.testing.assert_allclose(c2.gradient[0], [1, 2, 0], atol=1e-12)


def test_inverted_cell_still_gets_outward_normals():
    m = TetMesh(single_tetrahedron().points, [[0, 2, 1, 3]], np.zeros(4))
    c = m.connectivity()
    P = m.points[m.cells[0]]
    for i in range(4):
        opp = P[c.opposite_vertex[i]]
        assert c.normals[0, i] @ opp < c.offsets[0, i]


def test_non_manifold_rejected_by_connectivity():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [-1, -1, -1]], float)
    m = TetMesh(pts, [[0, 1, 2, 3], [1, 2, 3, 4], [1, 3, 2, 5]], np.zeros(6))
    with pytest.raises(MeshError, match="shared by 3 cells"):
        m.connectivity()


def test_large_index_fallback_path():
    # more than 2^21 vertices: the lexsort path must pair faces the same way
    m = box((2, 2, 1))
    big = TetMesh(np.vstack([m.points, np.zeros(((1 << 21), 3))]), m.cells, np.zeros(m.n_points + (1 << 21)))
    c1, c2 = m.connectivity(), big.connectivity()
    np.testing.assert_array_equal(c1.neighbor, c2.neighbor)
    np.testing.assert_array_equal(c1.neighbor_face, c2.neighbor_face)


def test_convexity():
    assert box(3, jitter=0.1).connectivity().is_convex()
    # bend one boundary vertex inwards: no longer convex
    m = box(3)
    p = m.points.copy()
    k = np.flatnonzero(np.all(np.isclose(p, [1 / 3, 1 / 3, 0.0]), axis=1))[0]
    p[k, 2] = 0.2
    assert not TetMesh(p, m.cells, m.scalars).connectivity().is_convex()
