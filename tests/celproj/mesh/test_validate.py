import re
import warnings

import numpy as np
import pytest

from celproj.mesh.generators import box, single_tetrahedron
from celproj.errors import MeshError, MeshQualityWarning, MeshRepairWarning
from celproj.mesh.tetmesh import TetMesh
from celproj.mesh.readers import combustion_chamber_paths, load_combustion_chamber, read_plot3d_xyz
from celproj.mesh.validate import cell_quality, folded_faces, validate

P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=float)


def two_tets(**kw):
    cells = kw.pop("cells", [[0, 1, 2, 3], [1, 2, 3, 4]])
    pts = kw.pop("points", P)
    s = kw.pop("scalars", np.arange(len(pts), dtype=float))
    return TetMesh(pts, cells, s, **kw)


def test_valid_mesh_passes_unchanged():
    m = two_tets(cells=[[0, 1, 2, 3], [1, 2, 3, 4]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, rep = validate(m, return_report=True)
    assert out is m
    assert rep.min_quality > 0.3


def test_nan_coordinates():
    p = P.copy()
    p[3, 1] = np.nan
    with pytest.raises(MeshError, match=r"coordinates of 1 vertices are NaN or infinite \(vertices 3\)"):
        validate(two_tets(points=p))


@pytest.mark.parametrize("scale", [1e300, 1e200, 1e110])
def test_coordinates_whose_edges_or_volumes_overflow_float64(scale):
    # Before: accepted, then "segment lengths must be finite" from the optical models.
    with pytest.raises(MeshError, match=r"coordinates too large: the edge lengths or volumes "
                                        r"of 2 cells overflow float64 \(cells 0, 1"):
        validate(two_tets(points=P * scale))
    validate(two_tets(points=P * 1e100))      # volumes 1e300: still in range


@pytest.mark.parametrize("points, how", [
    (np.zeros((5, 3)), "the vertices coincide"),
    (P * 1e-300, "the mesh spans 1e-300: its edge lengths underflow float64"),
    (P * [1, 1, 0], "its points all have the same z"),
    (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0], [4, 2, 0]]) @ np.array(
        [[1, 0, 0], [0, 1, 0], [0, 0, 1.0]]) + [[0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 3],
                                                 [0, 0, 4]], "every cell is flat"),
])
def test_a_mesh_without_any_volume_is_an_error(points, how):
    # Before: kept with a zero-volume warning, then ZeroDivisionError at 1 / thickness.
    with pytest.raises(MeshError, match=f"all 2 cells have zero volume \\({how}"):
        validate(two_tets(points=points))


def test_inf_scalars_and_fields():
    s = np.arange(5.0)
    s[4] = np.inf
    with pytest.raises(MeshError, match=r"scalar values .*\(vertices 4\)"):
        validate(two_tets(scalars=s))
    with pytest.raises(MeshError, match=r"point field 'f'"):
        validate(two_tets(point_data={"f": [0, 0, np.nan, 0, 0]}))


def test_index_out_of_range():
    with pytest.raises(MeshError, match=r"out of range \[0, 5\) in 1 cells \(cells 1; cell 1 = \[1, 2, 3, 5\]\)"):
        validate(two_tets(cells=[[0, 1, 2, 3], [1, 2, 3, 5]]))
    with pytest.raises(MeshError, match="out of range"):
        validate(two_tets(cells=[[0, 1, 2, -1]]))


def test_repeated_vertex_error_and_drop():
    m = two_tets(cells=[[0, 1, 2, 3], [1, 3, 3, 4]])
    with pytest.raises(MeshError, match=r"repeated vertex in 1 cells \(cells 1"):
        validate(m)
    with pytest.warns(MeshRepairWarning, match="dropped 1 degenerate cells"):
        out = validate(m, drop_degenerate=True, remove_unused=False)
    assert out.n_cells == 1


def test_inverted_cells_fixed_and_reported():
    m = two_tets(cells=[[0, 2, 1, 3], [1, 2, 3, 4]])
    assert m.signed_volumes()[0] < 0
    with pytest.warns(MeshRepairWarning, match=r"fixed the orientation of 1 inverted cells .*cells 0"):
        out, rep = validate(m, return_report=True)
    assert np.all(out.signed_volumes() > 0)
    np.testing.assert_array_equal(rep.flipped, [0])
    assert sorted(out.cells[0]) == [0, 1, 2, 3]
    with pytest.raises(MeshError, match="1 cells are inverted"):
        validate(m, fix_orientation=False)


def test_zero_volume_reported_or_dropped():
    p = np.vstack([P, [0.5, 0.5, 0.0]])     # vertex 5 in the plane z = 0
    m = two_tets(points=p, cells=[[0, 1, 2, 3], [0, 1, 2, 5]], scalars=np.zeros(6))
    with pytest.warns(MeshQualityWarning, match=r"1 cells have zero volume \(cells 1\)"):
        out, rep = validate(m, return_report=True, remove_unused=False)
    np.testing.assert_array_equal(rep.zero_volume, [1])
    with pytest.warns(MeshRepairWarning):
        out = validate(m, drop_degenerate=True)
    assert out.n_cells == 1 and out.n_points == 4


def test_near_degenerate_listed_and_dropped():
    # sliver below the face (0, 1, 2) of cell 0 (above it, it would overlap cell 0: a fold)
    p = np.vstack([P, [0.3, 0.3, -1e-5]])    # quality about 1e-4
    m = two_tets(points=p, cells=[[0, 1, 2, 3], [0, 2, 1, 5]], scalars=np.zeros(6))
    q = cell_quality(m)
    assert q[1] < 1e-3 and q[0] > 0.5
    out, rep = validate(m, return_report=True, remove_unused=False)
    np.testing.assert_array_equal(rep.near_degenerate, [1])
    with pytest.warns(MeshRepairWarning, match="1 with quality"):
        out = validate(m, drop_degenerate=True, remove_unused=False)
    assert out.n_cells == 1


def test_non_manifold_face_rejected():
    p = np.vstack([P, [-1, -1, -1]])
    m = two_tets(points=p, cells=[[0, 1, 2, 3], [1, 2, 3, 4], [1, 3, 2, 5]], scalars=np.zeros(6))
    with pytest.raises(MeshError, match=r"non-manifold mesh: face with vertices \(1, 2, 3\) is shared by 3 cells \(0, 1, 2\)"):
        validate(m)


def test_duplicate_cell_rejected():
    with pytest.raises(MeshError, match="cells 0 and 1 have the same vertices"):
        validate(two_tets(cells=[[0, 1, 2, 3], [1, 0, 3, 2]]))


def test_unused_vertices_removed():
    m = two_tets(cells=[[0, 1, 2, 3]])
    with pytest.warns(MeshRepairWarning, match=r"removed 1 unused vertices \(vertices 4\)"):
        out = validate(m)
    assert out.n_points == 4
    np.testing.assert_array_equal(out.scalars, [0, 1, 2, 3])
    out = validate(m, remove_unused=False)
    assert out.n_points == 5


def test_remap_keeps_fields():
    m = TetMesh(np.vstack([[5, 5, 5], P[:4]]), [[1, 2, 3, 4]], np.arange(5.0), {"f": np.arange(5.0) * 2})
    with pytest.warns(MeshRepairWarning):
        out = validate(m)
    np.testing.assert_array_equal(out.cells, [[0, 1, 2, 3]])
    np.testing.assert_array_equal(out.point_data["f"], [2, 4, 6, 8])


def test_empty_mesh():
    with pytest.raises(MeshError, match="no cells"):
        validate(TetMesh(P, np.zeros((0, 4), int), np.zeros(5)))


def test_generated_meshes_are_valid():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for m in (box(3), single_tetrahedron(), box(2, split=6, jitter=0.1)):
            assert validate(m) is m


# --------------------------------------------------------------------------- folded faces
# Face (0, 1, 2) lies in z = 0; apex 3 at height 1 and apex 4 at height 1/2: both above it, so the
# two (positively oriented, well-shaped) cells overlap.
FOLD_P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, 1.0], [0.3, 0.3, 0.5]])


def folded_pair(apex4=(0.3, 0.3, 0.5), scale=1.0, shift=0.0):
    p = FOLD_P.copy()
    p[4] = apex4
    cells = [[0, 1, 2, 3], [0, 1, 2, 4]] if apex4[2] > 0 else [[0, 1, 2, 3], [0, 2, 1, 4]]
    return TetMesh(p * scale + shift, cells, np.arange(5.0))


def test_folded_face_warned_with_the_cells_named():
    m = folded_pair()
    assert np.all(m.signed_volumes() > 0) and cell_quality(m).min() > 0.3
    np.testing.assert_array_equal(folded_faces(m), [[0, 1]])
    with pytest.warns(MeshQualityWarning, match=r"1 interior faces are folded: .*cell pairs \(0, 1\)\)"):
        out, rep = validate(m, return_report=True)
    assert out is m
    np.testing.assert_array_equal(rep.folded, [[0, 1]])
    assert rep.n_folded == 1


def test_folded_error_ignore_and_drop():
    m = folded_pair()
    with pytest.raises(MeshError, match=r"1 interior faces are folded.*\(0, 1\)"):
        validate(m, folded="error")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, rep = validate(m, folded="ignore", return_report=True)
    assert out is m and rep.n_folded == 1
    # drop: the cell in most folded faces, on a tie the smaller one (cell 1, height 1/2)
    with pytest.warns(MeshRepairWarning) as rec:
        out, rep = validate(m, folded="drop", return_report=True)
    msgs = [str(w.message) for w in rec]
    assert any(re.search(r"dropped 1 cells to remove 1 folded faces .*: cells 1$", s) for s in msgs), msgs
    np.testing.assert_array_equal(out.cells, [[0, 1, 2, 3]])
    np.testing.assert_array_equal(rep.dropped, [1])
    assert folded_faces(out).shape == (0, 2)
    with pytest.raises(ValueError, match="folded must be"):
        validate(m, folded="fix")


def test_unfolded_pair_and_orientation_independence():
    m = folded_pair(apex4=(0.3, 0.3, -0.5))          # apex below the face: a proper neighbour
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, rep = validate(m, return_report=True)
    assert rep.n_folded == 0 and folded_faces(m).shape == (0, 2)
    # The test does not depend on the cells' orientation: inverted copies give the same pairs.
    f = folded_pair()
    inv = TetMesh(f.points, f.cells[:, [0, 1, 3, 2]], f.scalars)
    np.testing.assert_array_equal(folded_faces(inv), [[0, 1]])


@pytest.mark.parametrize("scale, shift", [(1e-6, 1e3), (1e6, -1e7)])
def test_fold_test_is_relative(scale, shift):
    np.testing.assert_array_equal(folded_faces(folded_pair(scale=scale, shift=shift)), [[0, 1]])


def test_near_coplanar_apex_is_no_fold():
    # apex 1e-13 above the face: within the relative tolerance, the cell is flat (zero volume), not folded
    m = folded_pair(apex4=(0.3, 0.3, 1e-13))
    assert folded_faces(m).shape == (0, 2)
    with pytest.warns(MeshQualityWarning, match="zero volume"):
        _, rep = validate(m, return_report=True)
    assert rep.n_folded == 0
    # 1e-6 above it is a real (thin) fold
    np.testing.assert_array_equal(folded_faces(folded_pair(apex4=(0.3, 0.3, 1e-6))), [[0, 1]])


def _folds_brute_force(mesh):
    """Folded faces by a dictionary of faces and 3x3 determinants (independent of the module)."""
    faces = {}
    for t, c in enumerate(mesh.cells.tolist()):
        for i in range(4):
            key = tuple(sorted(c[:i] + c[i + 1:]))
            faces.setdefault(key, []).append((t, c[i]))
    out = []
    for (a, b, c), owners in faces.items():
        if len(owners) == 2:
            pa, pb, pc = mesh.points[[a, b, c]]
            s = [np.sign(np.linalg.det(np.array([pb - pa, pc - pa, mesh.points[v] - pa]))) for _, v in owners]
            if s[0] == s[1] != 0:
                out.append(sorted([owners[0][0], owners[1][0]]))
    return sorted(out)


def test_folds_of_strongly_jittered_boxes_match_brute_force():
    total = 0
    for seed in range(3):
        m = box(3, jitter=0.45, seed=seed)            # jitter this large inverts (then flips) cells
        ref = _folds_brute_force(m)
        got = folded_faces(m)
        assert got.tolist() == ref
        total += len(ref)
        _, rep = validate(m, folded="ignore", return_report=True)
        assert rep.folded.tolist() == ref
    assert total > 0                                  # the check saw folds


def test_valid_boxes_have_no_folds():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for m in (box(4), box(3, jitter=0.15, seed=2), box(3, split=6, jitter=0.1)):
            out, rep = validate(m, return_report=True)
            assert out is m and rep.n_folded == 0


def test_combustion_chamber_folds_come_from_two_corner_folded_hexahedra():
    xyz, _ = combustion_chamber_paths()
    pts, dims = read_plot3d_xyz(xyz)
    assert dims == (57, 33, 25)
    G = pts.reshape(dims[2], dims[1], dims[0], 3)            # [k, j, i]
    # Jacobian of the grid at every corner of every hexahedron, from its three edges along +i, +j, +k
    # (forward differences at the low corners, backward at the high ones).
    n = 0
    bad = []
    for dk in (0, 1):
        for dj in (0, 1):
            for di in (0, 1):
                ei = G[dk:dk + 24, dj:dj + 32, 1:57] - G[dk:dk + 24, dj:dj + 32, 0:56]
                ej = G[dk:dk + 24, 1:33, di:di + 56] - G[dk:dk + 24, 0:32, di:di + 56]
                ek = G[1:25, dj:dj + 32, di:di + 56] - G[0:24, dj:dj + 32, di:di + 56]
                J = np.einsum("...j,...j->...", ei, np.cross(ej, ek))
                n += J.size
                for k, j, i in zip(*np.nonzero(J <= 0)):
                    bad.append(((i, j, k), (i + di, j + dj, k + dk), J[k, j, i]))
    assert n == 8 * 56 * 32 * 24
    # Exactly two corners fold: hexahedron (39, 0, 0) at grid point (39, 0, 0) and its mirror image
    # (the grid is symmetric in y, j -> 32 - j), hexahedron (39, 31, 0) at grid point (39, 32, 0).
    assert [(h, p) for h, p, _ in bad] == [((39, 0, 0), (39, 0, 0)), ((39, 31, 0), (39, 32, 0))]
    assert all(-1e-3 < J < -5e-4 for *_, J in bad)
    # The 5-split variant with corner tetrahedra at those points (parity 0; hexahedron 39 is odd)
    # has two inverted tetrahedra, oriented positively they fold over 4 faces: the renderer
    # engineer's cells 191, 195, 196, 8872, 8875, 8877.
    m0 = load_combustion_chamber(parity=0)
    np.testing.assert_array_equal(folded_faces(m0), [[191, 196], [195, 196], [8872, 8877], [8875, 8877]])
    assert 39 in m0.cells[196] and 39 + 57 * 32 in m0.cells[8877]
    # The shipped default (parity "auto" -> 1) puts those corners into central tetrahedra: no folds.
    m = load_combustion_chamber()
    assert m.n_cells == 215040
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, rep = validate(m, return_report=True)
    assert out is m and rep.n_folded == 0
