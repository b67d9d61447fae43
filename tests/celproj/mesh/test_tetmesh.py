import numpy as np
import pytest

from celproj.mesh.generators import single_tetrahedron
from celproj.errors import MeshError
from celproj.mesh.tetmesh import TetMesh


def test_shapes_and_dtypes():
    m = TetMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]], [1, 2, 3, 4])
    assert m.points.dtype == np.float64 and m.cells.dtype == np.int64 and m.scalars.dtype == np.float64
    assert m.n_points == 4 and m.n_cells == 1


@pytest.mark.parametrize("kw,msg", [
    (dict(points=np.zeros((4, 2))), "points must have shape"),
    (dict(cells=np.zeros((1, 3), int)), "cells must have shape"),
    (dict(cells=np.array([[0, 1, 2, 3.5]])), "integer vertex indices"),
    (dict(scalars=np.zeros(3)), "one value per point"),
    (dict(point_data={"f": np.zeros(5)}), "point field 'f'"),
])
def test_shape_errors(kw, msg):
    args = dict(points=np.eye(4)[:, :3], cells=np.array([[0, 1, 2, 3]]), scalars=np.zeros(4))
    args.update(kw)
    with pytest.raises(MeshError, match=msg):
        TetMesh(**args)


def test_unit_tet_geometry():
    m = single_tetrahedron()
    assert m.signed_volumes()[0] == pytest.approx(1.0 / 6.0)
    el = np.sort(m.edge_lengths()[0])
    np.testing.assert_allclose(el, [1, 1, 1, np.sqrt(2), np.sqrt(2), np.sqrt(2)])
    assert m.max_edge_length() == pytest.approx(np.sqrt(2))
    np.testing.assert_allclose(m.centroids()[0], [0.25, 0.25, 0.25])
    np.testing.assert_allclose(m.corners, [[0, 0, 0], [1, 1, 1]])
    # VTK's order (xmin, xmax, ymin, ymax, zmin, zmax); the (2, 3) array is m.corners
    np.testing.assert_allclose(m.bounds, [0, 1, 0, 1, 0, 1])


def test_bounds_are_vtks_order_and_warn_when_read_as_corners():
    from celproj.mesh.tetmesh import as_corner_bounds, as_vtk_bounds
    m = TetMesh([[0, 5, 2], [1, 5, 2], [0, 7, 2], [0, 5, 9.0]], [[0, 1, 2, 3]], np.zeros(4))
    np.testing.assert_array_equal(m.bounds, [0, 1, 5, 7, 2, 9])
    np.testing.assert_array_equal(m.corners, [[0, 5, 2], [1, 7, 9]])
    np.testing.assert_array_equal(as_corner_bounds(m.bounds), m.corners)
    np.testing.assert_array_equal(as_corner_bounds(m.corners), m.corners)
    np.testing.assert_array_equal(as_vtk_bounds(m.corners), m.bounds)
    with pytest.warns(FutureWarning, match="TetMesh.corners"):
        m.bounds.reshape(2, 3)              # the old way to the corners now mixes the axes
    with pytest.raises(ValueError, match="VTK's 6 numbers"):
        as_corner_bounds([1, 2, 3])


def test_with_scalar():
    m = TetMesh(np.eye(4)[:, :3], [[0, 1, 2, 3]], np.zeros(4), {"a": np.arange(4.0)}, "zero")
    a = m.with_scalar("a")
    np.testing.assert_array_equal(a.scalars, [0, 1, 2, 3])
    assert a.with_scalar("zero").scalars.sum() == 0
    with pytest.raises(MeshError, match="available: a, zero"):
        m.with_scalar("nope")
