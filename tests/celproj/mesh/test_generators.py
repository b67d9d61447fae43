import numpy as np
import pytest

from celproj.mesh.generators import FIELDS, box, hollow_box, notched_box, single_tetrahedron
from celproj.mesh.structured import (hex_grid_cells, inverted_split_cells, orient_positive,
                                     structured_tets)
from celproj.mesh.tetmesh import TetMesh
from celproj.mesh.validate import folded_faces


@pytest.mark.parametrize("split", [5, 6])
def test_box_counts_volume_and_conformity(split):
    n = (3, 4, 2)
    m = box(n, split=split)
    assert m.n_cells == split * 24
    assert m.n_points == 4 * 5 * 3
    v = m.signed_volumes()
    assert np.all(v > 0)
    assert v.sum() == pytest.approx(1.0)
    # A conforming mesh has 2 boundary triangles per boundary square of the grid.
    squares = 2 * (3 * 4 + 3 * 2 + 4 * 2)
    conn = m.connectivity()
    assert conn.boundary_faces.shape[0] == 2 * squares


def test_box_cells_argument_and_jitter():
    m = box(cells=5 * 27, jitter=0.15, seed=3)
    assert m.n_cells == 135
    assert np.all(m.signed_volumes() > 0)
    assert m.signed_volumes().sum() == pytest.approx(1.0)   # boundary vertices stay put


def test_fields():
    m = box(2, field="linear")
    np.testing.assert_allclose(m.scalars, m.points.sum(axis=1) / 3)
    m = box(2, field=lambda x, y, z: 2 * x - z, bounds=((0, 0, 0), (2, 1, 1)))
    np.testing.assert_allclose(m.scalars, 2 * m.points[:, 0] - m.points[:, 2])
    assert set(FIELDS) >= {"radial", "sine", "marschner_lobb", "linear"}
    with pytest.raises(ValueError, match="unknown field"):
        box(2, field="nope")


def test_split_5_parity_alternates():
    c = hex_grid_cells((3, 2, 2), split=5)
    # central tets (first of each group of 5) of hex (0,0,0) and (1,0,0): even and odd corners
    assert sorted(c[0]) == [0, 4, 7, 9]          # corners 000, 110, 101, 011 of a 3x2x2 grid
    assert sorted(c[5]) == [2, 4, 7, 11]         # corners 100, 010, 001, 111 of the next hex


def test_single_tetrahedron():
    m = single_tetrahedron()
    assert m.n_cells == 1 and m.signed_volumes()[0] > 0


def test_hollow_and_notched():
    h = hollow_box(8, hole=0.5)
    assert h.signed_volumes().sum() == pytest.approx(1 - 0.5 ** 3)
    assert not h.connectivity().is_convex()
    n = notched_box(8, notch=0.5)
    assert n.signed_volumes().sum() == pytest.approx(1 - 0.5 * 0.5)
    assert not n.connectivity().is_convex()
    assert box(3).connectivity().is_convex()
    # no unused vertices after removing cells
    used = np.zeros(h.n_points, bool)
    used[h.cells.ravel()] = True
    assert used.all()


def test_split5_parity_variants_conform():
    n = (3, 2, 2)
    c0 = hex_grid_cells((4, 3, 3), split=5, parity=0)
    c1 = hex_grid_cells((4, 3, 3), split=5, parity=1)
    # hexahedron (0, 0, 0): parity 0 puts the central tetrahedron on corners 0, 3, 5, 6, parity 1 on 1, 2, 4, 7
    # (corner (di, dj, dk) has index di + 4 dj + 12 dk in a 4 x 3 x 3 grid)
    assert sorted(c0[0]) == [0, 1 + 4, 1 + 12, 4 + 12] and sorted(c1[0]) == [1, 4, 12, 1 + 4 + 12]
    for parity in (0, 1):
        m = box(n, split=5)
        m = type(m)(m.points, orient_positive(m.points, hex_grid_cells((4, 3, 3), 5, parity=parity)), m.scalars)
        assert np.all(m.signed_volumes() > 0) and m.signed_volumes().sum() == pytest.approx(1.0)
        assert m.connectivity().boundary_faces.shape[0] == 2 * 2 * (3 * 2 + 3 * 2 + 2 * 2)
    with pytest.raises(ValueError, match="parity"):
        hex_grid_cells((2, 2, 2), parity=2)


def test_auto_parity_avoids_a_corner_folded_hexahedron():
    # Two hexahedra along i (3 x 2 x 2 points, unit spacing); grid point (1, 0, 0) moved to
    # (0.4, 0.6, 0.6), across the plane x - y - z = 0 of its neighbours (0,0,0), (1,1,0), (1,0,1):
    # the grid folds at corner 1 of hexahedron 0. Parity 0 has a corner tetrahedron there
    # (cell 1 = corners 1, 0, 3, 5 = points 1, 0, 4, 7): inverted. Parity 1 puts the point into
    # central tetrahedra (and the corner tetrahedra at (0,0,0), (1,1,0), (1,0,1)), all positive.
    m = box((2, 1, 1), bounds=((0, 0, 0), (2, 1, 1)))
    p = m.points.copy()
    assert np.array_equal(p[1], [1, 0, 0])
    p[1] = [0.4, 0.6, 0.6]
    shape = (3, 2, 2)
    assert inverted_split_cells(p, shape, 5, parity=0).tolist() == [1]
    assert sorted(hex_grid_cells(shape, 5, parity=0)[1]) == [0, 1, 4, 7]
    assert inverted_split_cells(p, shape, 5, parity=1).tolist() == []
    auto = structured_tets(p, shape, 5, parity="auto")
    np.testing.assert_array_equal(auto, orient_positive(p, hex_grid_cells(shape, 5, parity=1)))
    assert np.array_equal(structured_tets(p, shape, 5), orient_positive(p, hex_grid_cells(shape, 5, parity=0)))
    folds0 = folded_faces(TetMesh(p, structured_tets(p, shape, 5, parity=0), m.scalars))
    assert folds0.shape[0] > 0 and np.all(np.any(folds0 == 1, axis=1))
    assert folded_faces(TetMesh(p, auto, m.scalars)).shape == (0, 2)
