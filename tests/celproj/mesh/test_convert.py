"""celproj.mesh.convert: meshio / VTK meshes, conforming splits, cell data to point data."""

import meshio
import numpy as np
import pytest

from celproj.errors import MeshRepairWarning, RenderError
from celproj.mesh.convert import cell_to_point, from_meshio, split_cells
from celproj.projection.camera import ViewCamera
from celproj.projection.renderer import render
from celproj.optics.transfer import TransferFunction


def _block(order=None):
    """A 2 x 1 x 1 block: a hexahedron [0,1]^3 and two wedges filling [1,2] x [0,1]^2 (their
    triangles in the xy plane, split along the diagonal (1,0)-(2,1)), then a pyramid on the
    hexahedron's top (apex (0.5, 0.5, 1.5)) and two tetrahedra on the wedges' tops (apex
    (1.5, 0.5, 1.5)). Vertex numbers permuted by ``order`` (so the split rule meets
    arbitrary numberings)."""
    pts = [[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1, 2)]
    pts += [[0.5, 0.5, 1.5], [1.5, 0.5, 1.5]]
    i = lambda x, y, z: x + 3 * y + 6 * z          # noqa: E731
    hexa = [i(0, 0, 0), i(1, 0, 0), i(1, 1, 0), i(0, 1, 0), i(0, 0, 1), i(1, 0, 1), i(1, 1, 1),
            i(0, 1, 1)]
    w1 = [i(1, 0, 0), i(2, 0, 0), i(2, 1, 0), i(1, 0, 1), i(2, 0, 1), i(2, 1, 1)]
    w2 = [i(1, 0, 0), i(2, 1, 0), i(1, 1, 0), i(1, 0, 1), i(2, 1, 1), i(1, 1, 1)]
    pyr = [i(0, 0, 1), i(1, 0, 1), i(1, 1, 1), i(0, 1, 1), 12]
    t1 = [i(1, 0, 1), i(2, 0, 1), i(2, 1, 1), 13]
    t2 = [i(1, 0, 1), i(2, 1, 1), i(1, 1, 1), 13]
    pts = np.array(pts, float)
    if order is not None:           # vertex k of the file is old vertex order[k]
        inv = np.argsort(order)
        pts = pts[order]
        hexa, w1, w2, pyr, t1, t2 = ([int(inv[v]) for v in c] for c in (hexa, w1, w2, pyr, t1, t2))
    return pts, [("hexahedron", np.array([hexa])), ("wedge", np.array([w1, w2])),
                 ("pyramid", np.array([pyr])), ("tetra", np.array([t1, t2]))]


def _faces(tets):
    f = {}
    for t in tets:
        for k in range(4):
            key = tuple(sorted(np.delete(t, k)))
            f[key] = f.get(key, 0) + 1
    return f


@pytest.mark.parametrize("seed", range(6))
def test_mixed_cells_split_conformingly(seed):
    order = np.random.default_rng(seed).permutation(14)
    pts, blocks = _block(order)
    tets, parent, new = split_cells(len(pts), blocks)
    allp = np.concatenate([pts, [pts[r[r >= 0]].mean(axis=0) for r in new]])
    # every tetrahedron has volume, together they are the cells' volume:
    # 1 + 1 + 1/6 (pyramid) + 2 * 1/12 (tetrahedra)
    p = allp[tets]
    vol = np.abs(np.einsum("ij,ij->i", p[:, 1] - p[:, 0],
                           np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))) / 6
    assert np.all(vol > 1e-9)
    assert vol.sum() == pytest.approx(2 + 1 / 6 + 1 / 6, abs=1e-12)
    # no cracks: a face is in one tetrahedron (on the boundary) or two; a face in one lies
    # on the union's boundary (z = 0, y = 0, y = 1, x = 0, x = 2, or a slanted top face)
    faces = _faces(tets)
    assert max(faces.values()) <= 2
    boundary = [k for k, n in faces.items() if n == 1]
    for k in boundary:
        c = allp[list(k)]
        on_box = any(np.all(c[:, a] == v) for a, v in ((2, 0), (1, 0), (1, 1), (0, 0), (0, 2)))
        top = np.all(c[:, 2] >= 1) and not np.all(c[:, 2] == 1)
        assert on_box or top, c
    # tetrahedra per cell: 12 (hexahedron), 8 + 8 (wedges), 2 (pyramid), 1 + 1
    assert np.bincount(parent).tolist() == [12, 8, 8, 2, 1, 1]


def test_cell_data_to_point_data_is_the_mean_over_the_cells_at_a_point():
    # two tetrahedra sharing the face (1, 2, 3); points 0 and 4 in one cell each
    cells = [np.array([[0, 1, 2, 3], [1, 2, 3, 4]])]
    np.testing.assert_allclose(cell_to_point(6, cells, [np.array([2.0, 6.0])]),
                               [2, 4, 4, 4, 6, 0])
    # blocks of several types count alike (a triangle on the boundary too, as VTK's "all")
    got = cell_to_point(5, [np.array([[0, 1, 2, 3]]), np.array([[1, 2, 4]])],
                        [np.array([3.0]), np.array([9.0])])
    np.testing.assert_allclose(got, [3, 6, 6, 3, 9])


def test_a_constant_field_on_mixed_cells_renders_constant():
    # the hexahedron and the two wedges, seen along x: every ray crosses 2 units of them
    # and the interface x = 1 between them; a crack would show as less opacity
    pts, blocks = _block(np.random.default_rng(1).permutation(14))
    m = meshio.Mesh(pts, blocks[:2], point_data={"c": np.full(len(pts), 0.5)})
    with pytest.warns(MeshRepairWarning, match="removed 2 unused vertices"):   # the apexes
        mesh = from_meshio(m)
    tf = TransferFunction([0.0, 1.0], [[1, 0.5, 0.25]] * 2, [0.7, 0.7])
    cam = ViewCamera(position=(-5, 0.5, 0.5), focal_point=(1, 0.5, 0.5), view_up=(0, 0, 1),
                     parallel_projection=True, parallel_scale=0.5)
    for path, tol in (("reference", 1e-6), ("float", 6e-4)):
        res = render(mesh, size=(16, 16), path=path, tf=tf, camera=cam, progress=False)
        a = res.image[1:-1, 1:-1, 3]                  # away from the silhouette pixels
        np.testing.assert_allclose(a, 1 - np.exp(-0.7 * 2.0), atol=tol, err_msg=path)
    assert any("split into tetrahedra" in n for n in res.stats["notes"])


def test_meshio_mesh_with_cell_data_renders_and_says_so():
    pts, blocks = _block()
    kv = [np.array([1.0]), np.array([2.0, 4.0]), np.array([3.0]), np.array([5.0, 5.0])]
    m = meshio.Mesh(pts, blocks, cell_data={"k": kv})
    res = render(m, size=(8, 8), path="float", progress=False)
    assert res.stats["settings"]["scalar"] == "k"
    assert any("CellDataToPointData" in n for n in res.stats["notes"])
    with pytest.raises(RenderError, match="a mesh is a TetMesh, a meshio.Mesh"):
        render(42, size=(8, 8))
    with pytest.raises(RenderError, match="polyhedron|cannot be split"):
        render(meshio.Mesh(pts, [("tetra", blocks[3][1]), ("polyhedron8", np.zeros((1, 8), int))]),
               size=(8, 8))


def test_vtk_unstructured_grid_gives_the_meshio_mesh_when_vtk_is_installed():
    vtk = pytest.importorskip("vtkmodules.vtkCommonDataModel")
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    pts, blocks = _block()
    g = vtk.vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(pts, deep=True))
    g.SetPoints(p)
    types = {"hexahedron": 12, "wedge": 13, "pyramid": 14, "tetra": 10}
    vals = []
    for t, c in blocks:
        for row in c:
            g.InsertNextCell(types[t], len(row), [int(v) for v in row])
            vals.append(float(len(vals)))
    arr = numpy_to_vtk(np.array(vals), deep=True)
    arr.SetName("k")
    g.GetCellData().AddArray(arr)
    a = render(g, size=(8, 8), path="float", progress=False)
    m = meshio.Mesh(pts, blocks, cell_data={"k": [np.array(vals[:1]), np.array(vals[1:3]),
                                                  np.array(vals[3:4]), np.array(vals[4:])]})
    b = render(m, size=(8, 8), path="float", progress=False)
    np.testing.assert_array_equal(a.image, b.image)
    assert a.image[..., 3].max() > 0
