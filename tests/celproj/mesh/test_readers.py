import hashlib

import numpy as np
import pytest

from celproj.mesh.generators import box
from celproj.errors import MeshError, MeshRepairWarning
from celproj.mesh.tetmesh import TetMesh
from celproj.mesh.readers import (combustion_chamber_paths, load_combustion_chamber, read_mesh,
                                  read_meshio, read_off, read_plot3d, write_meshio, write_off)


def test_off_roundtrip(tmp_path):
    m = box(2, jitter=0.1)
    write_off(m, tmp_path / "m.off")
    r = read_off(tmp_path / "m.off")
    np.testing.assert_array_equal(r.points, m.points)
    np.testing.assert_array_equal(r.cells, m.cells)
    np.testing.assert_array_equal(r.scalars, m.scalars)


def test_off_literal_with_comments_and_prefix(tmp_path):
    f = tmp_path / "t.off"
    f.write_text("# a tet\n4 1\n0 0 0 0.5\n1 0 0 1\n0 1 0 2\n0 0 1 3  # last vertex\n4 0 1 2 3\n")
    m = read_off(f)
    np.testing.assert_array_equal(m.cells, [[0, 1, 2, 3]])
    np.testing.assert_array_equal(m.scalars, [0.5, 1, 2, 3])
    assert read_mesh(f).n_cells == 1


@pytest.mark.parametrize("text,msg", [
    ("", "expected a vertex count"),
    ("a b\n", "vertex and tet counts"),
    ("4 1\n0 0 0 0\n1 0 0\n", "expected 4 vertex lines"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2\n", "expected 1 tets of 4 vertex indices"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 x\n", "must be integers"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 9\n", "out of range"),
    # numbers are ASCII: Python's int() and float() take these, the reader does not
    ("\u0664 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 3\n",
     r"bad.off:1:1: the first two numbers must be the vertex and tet counts: character "
     r"'\u0664' \(U\+0664, not ASCII\)"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 1_0\n",
     r"bad.off:6:8: tet indices must be integers, got '1_0': character '_'"),
    ("4 1\n0 0 0 0\n1_0 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 3\n",
     r"bad.off:3:2: bad vertex value, got '1_0'"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 \uff11 0\n0 1 2 3\n", r"bad.off:5:5: bad vertex value"),
    # indices beyond int64 (OverflowError before), floats as indices, counts
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 9223372036854775808\n",
     r"bad.off:6:7: vertex index 9223372036854775808 out of range \[0, 4\) in 1 tets"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 3.0\n",
     r"bad.off:6:7: tet indices must be integers, got '3.0'"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 -1\n", r"vertex index -1 out of range"),
    ("4.0 1\n", r"bad.off:1:1: the first two numbers must be the vertex and tet counts, got '4.0'"),
    ("-4 1\n", "negative count -4"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 3 4\n", "expected 1 tets of 4"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1.2.3 0\n0 1 2 3\n",
     r"bad.off:5:5: bad vertex value, got '1.2.3'"),
    ("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1e 0\n0 1 2 3\n", r"bad.off:5:5: bad vertex value, got '1e'"),
])
def test_off_errors(tmp_path, text, msg):
    f = tmp_path / "bad.off"
    f.write_text(text)
    with pytest.raises(MeshError, match=msg):
        read_off(f)


def test_off_bytes_that_are_not_text_are_a_mesh_error(tmp_path):
    # Random bytes, before: UnicodeDecodeError (the docstring promised MeshError).
    f = tmp_path / "noise.off"
    f.write_bytes(bytes(np.random.default_rng(3).integers(128, 256, 300, dtype=np.uint8)))
    with pytest.raises(MeshError, match=r"noise.off:1:1: .*byte 0x[89a-f][0-9a-f] \(not ASCII"):
        read_off(f)
    f.write_bytes(b"4 1\n\x00 0 0 0\n")
    with pytest.raises(MeshError, match="control byte 0x00"):
        read_off(f)


def test_off_comments_may_hold_any_bytes(tmp_path):
    # A Latin-1 comment (before: UnicodeDecodeError): comments are skipped, whatever they hold.
    f = tmp_path / "latin.off"
    f.write_bytes(b"# caf\xe9 cr\xe8me\nOFF\n4 1 # counts \xff\n0 0 0 0.5\n1 0 0 1\n0 1 0 2\n"
                  b"0 0 1 3#\xe9\n0 1 2 3\n")
    m = read_off(f)
    np.testing.assert_array_equal(m.points, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    np.testing.assert_array_equal(m.scalars, [0.5, 1, 2, 3])
    np.testing.assert_array_equal(m.cells, [[0, 1, 2, 3]])


def test_off_values_are_read_exactly(tmp_path):
    # Every float64 round-trips (17 digits), in any ASCII spelling, across line breaks.
    rng = np.random.default_rng(5)
    v = rng.standard_normal((4, 4)) * 10.0 ** rng.integers(-30, 30, (4, 4))
    v[:, :3] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    body = " ".join(f"{x:.17g}" for x in v.ravel()).replace(" ", "\n\t", 3)
    f = tmp_path / "v.off"
    f.write_text(f"TOFF 4\n1 {body}\r\n+0 1 2 3\n")
    m = read_off(f)
    assert m.scalars.tolist() == v[:, 3].tolist()
    np.testing.assert_array_equal(m.cells, [[0, 1, 2, 3]])


def test_off_reader_memory_stays_a_few_times_the_file(tmp_path):
    # A token per Python string cost about 15-30 bytes per byte of file (300 MB for 10 MB).
    import tracemalloc
    f = tmp_path / "big.off"
    write_off(box(12, jitter=0.1), f)
    size = f.stat().st_size
    assert size > 300_000
    tracemalloc.start()
    try:
        m = read_off(f, validate=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert m.n_cells == 5 * 12 ** 3
    assert peak < 8 * size, f"peak {peak / size:.1f} bytes per byte of file"


def _write_plot3d(tmp_path, dims, xyz, q, order=">", marked=False):
    ni, nj, nk = dims

    def rec(b):
        if not marked:
            return b
        n = np.array([len(b)], order + "i4").tobytes()
        return n + b + n
    hx = rec(np.array(dims, order + "i4").tobytes())
    bx = rec(np.asarray(xyz, order + "f4").tobytes())
    (tmp_path / "g.xyz").write_bytes(hx + bx)
    hq = rec(np.array([0.5, 1.0, 100.0, 0.0], order + "f4").tobytes())
    bq = rec(np.asarray(q, order + "f4").tobytes())
    (tmp_path / "g.q").write_bytes(hx + hq + bq)


@pytest.mark.parametrize("order,marked", [(">", False), ("<", False), (">", True), ("<", True)])
def test_plot3d_synthetic(tmp_path, order, marked):
    dims = (3, 2, 2)
    n = 12
    i, j, k = np.meshgrid(np.arange(3), np.arange(2), np.arange(2), indexing="ij")
    # i fastest: flatten in (k, j, i) order
    x = i.transpose(2, 1, 0).ravel() * 1.0
    y = j.transpose(2, 1, 0).ravel() * 2.0
    z = k.transpose(2, 1, 0).ravel() * 0.5
    rho = 1.0 + x
    q = np.stack([rho, rho * 3.0, rho * 4.0, 0 * x, 0 * x])
    _write_plot3d(tmp_path, dims, np.stack([x, y, z]), q, order, marked)
    m = read_plot3d(tmp_path / "g.xyz", tmp_path / "g.q")
    assert m.n_points == n and m.n_cells == 5 * 2
    np.testing.assert_allclose(m.points[:, 0], x)
    np.testing.assert_allclose(m.scalars, rho)
    np.testing.assert_allclose(m.point_data["velocity_magnitude"], 5.0)
    assert np.all(m.signed_volumes() > 0)
    assert m.signed_volumes().sum() == pytest.approx(2 * 2 * 0.5)
    m6 = read_mesh(tmp_path / "g.xyz", tmp_path / "g.q", scalar="velocity_x", split=6)
    assert m6.n_cells == 12 and m6.scalar_name == "velocity_x"
    np.testing.assert_allclose(m6.scalars, 3.0)
    with pytest.raises(MeshError, match="no field 'nope'"):
        read_plot3d(tmp_path / "g.xyz", tmp_path / "g.q", scalar="nope")


def _grid(dims=(3, 2, 2)):
    ni, nj, nk = dims
    i, j, k = np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk), indexing="ij")
    x, y, z = (a.transpose(2, 1, 0).ravel() * 1.0 for a in (i, j, k))
    q = np.stack([1.0 + x, x, y, z, 2.0 + 0 * x])
    return dims, np.stack([x + 0.5, 2.0 * y + 0.25, 0.5 * z + 1.0]), q


def test_plot3d_without_q_renders_a_coordinate_and_says_so(tmp_path):
    dims, xyz, q = _grid()
    _write_plot3d(tmp_path, dims, xyz, q)
    with pytest.warns(MeshRepairWarning, match="no PLOT3D Q file.*'z'"):
        m = read_mesh(tmp_path / "g.xyz")                # before: "no field 'density'"
    assert m.scalar_name == "z"
    np.testing.assert_array_equal(m.scalars, xyz[2])
    m = read_mesh(tmp_path / "g.xyz", scalar="x")
    np.testing.assert_array_equal(m.scalars, xyz[0])
    with pytest.raises(MeshError, match=r"no field 'density'; available: x, y, z \(without a "
                                        r"Q file; with one also density, "):
        read_plot3d(tmp_path / "g.xyz", scalar="density")


def test_plot3d_data_in_the_other_byte_order_is_an_error(tmp_path):
    # Header big-endian, coordinates little-endian: before, a mesh 4.6e-41 wide (subnormal
    # floats) rendered with exit 0.
    dims, xyz, q = _grid()
    (tmp_path / "g.xyz").write_bytes(np.array(dims, ">i4").tobytes()
                                     + np.asarray(xyz, "<f4").tobytes())
    with pytest.raises(MeshError, match="subnormal.*read little-endian they are all normal "
                                        "numbers: the file mixes byte orders"):
        read_plot3d(tmp_path / "g.xyz")
    # the same with record markers (big-endian) around little-endian data
    n = xyz.size * 4
    rec = np.array([12], ">i4").tobytes()
    body = np.array([n], ">i4").tobytes()
    (tmp_path / "m.xyz").write_bytes(rec + np.array(dims, ">i4").tobytes() + rec + body
                                     + np.asarray(xyz, "<f4").tobytes() + body)
    with pytest.raises(MeshError, match="mixes byte orders"):
        read_plot3d(tmp_path / "m.xyz")
    # a solution in the other byte order
    _write_plot3d(tmp_path, dims, xyz, q, ">")
    raw = (tmp_path / "g.q").read_bytes()
    (tmp_path / "g.q").write_bytes(raw[:28] + np.asarray(q, "<f4").tobytes())
    with pytest.raises(MeshError, match="g.q: .* solution values .*mixes byte orders"):
        read_plot3d(_fresh_xyz(tmp_path, dims, xyz), tmp_path / "g.q")


def _fresh_xyz(tmp_path, dims, xyz):
    p = tmp_path / "ok.xyz"
    p.write_bytes(np.array(dims, ">i4").tobytes() + np.asarray(xyz, ">f4").tobytes())
    return p


@pytest.mark.parametrize("order", [">", "<"])
def test_plot3d_record_markers_must_match_their_records(tmp_path, order):
    dims, xyz, q = _grid()
    _write_plot3d(tmp_path, dims, xyz, q, order, marked=True)
    raw = bytearray((tmp_path / "g.xyz").read_bytes())
    good = bytes(raw)
    for at in (0, 16, 20, len(raw) - 4):           # each of the four markers
        raw[:] = good
        raw[at:at + 4] = np.array([999], order + "i4").tobytes()
        (tmp_path / "g.xyz").write_bytes(bytes(raw))
        with pytest.raises(MeshError, match=f"record marker 999 at byte {at}"):
            read_plot3d(tmp_path / "g.xyz", tmp_path / "g.q")


def test_plot3d_flat_grid_is_an_error(tmp_path):
    dims, xyz, q = _grid()
    xyz[2] = 0.0                                   # every z zero: before, accepted
    _write_plot3d(tmp_path, dims, xyz, q)
    with pytest.raises(MeshError, match="all 10 cells have zero volume .its points all have "
                                        "the same z"):
        read_plot3d(tmp_path / "g.xyz", tmp_path / "g.q")


def test_plot3d_bad_size(tmp_path):
    (tmp_path / "bad.xyz").write_bytes(np.array([3, 2, 2], ">i4").tobytes() + b"\0" * 10)
    with pytest.raises(MeshError, match="matches no layout"):
        read_plot3d(tmp_path / "bad.xyz")


def test_combustion_chamber_full():
    xyz, q = combustion_chamber_paths()
    assert hashlib.sha256(xyz.read_bytes()).hexdigest().startswith("75e20a039c7bfc02")
    m = load_combustion_chamber()
    assert m.n_points == 47025 and m.n_cells == 215040
    assert np.all(m.signed_volumes() > 0)
    # density read independently from the raw big-endian file
    raw = np.frombuffer(q.read_bytes(), ">f4", count=47025, offset=28)
    np.testing.assert_array_equal(m.scalars, raw.astype(np.float64))
    conn = m.connectivity()
    # conforming split: only the grid's outer squares (2 triangles each) are boundary faces
    assert conn.boundary_faces.shape[0] == 2 * 2 * (56 * 32 + 56 * 24 + 32 * 24)
    assert load_combustion_chamber(split=6).n_cells == 258048


@pytest.mark.parametrize("ext", [".vtu", ".vtk", ".msh"])
def test_meshio_roundtrip(tmp_path, ext):
    m = box(2, jitter=0.1)
    m = type(m)(m.points, m.cells, m.scalars, {"f": m.scalars * 2}, "f0", "")
    path = tmp_path / f"m{ext}"
    kw = {"file_format": "gmsh22"} if ext == ".msh" else {}
    write_meshio(m, path, **kw)
    r = read_mesh(path, scalar="f")
    np.testing.assert_allclose(r.points, m.points)
    np.testing.assert_array_equal(r.cells, m.cells)
    np.testing.assert_allclose(r.scalars, m.scalars * 2)


def test_meshio_hexahedra_are_split(tmp_path):
    # Before: refused ("split them into tetrahedra first"); now split conformingly
    # (celproj.mesh.convert): 12 tetrahedra around the vertex mean, the field's mean there.
    import meshio
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    meshio.write(tmp_path / "h.vtu", meshio.Mesh(pts, [("hexahedron", np.arange(8)[None])],
                                                 point_data={"f": np.arange(8.0)}))
    r = read_meshio(tmp_path / "h.vtu")
    assert r.n_cells == 12 and r.n_points == 9
    np.testing.assert_allclose(r.points[8], [0.5, 0.5, 0.5])
    assert r.scalars[8] == pytest.approx(3.5)
    assert r.signed_volumes().sum() == pytest.approx(1.0) and np.all(r.signed_volumes() > 0)
    assert any("1 hexahedron cells split into tetrahedra" in n for n in r.notes)


def test_meshio_unreadable(tmp_path):
    (tmp_path / "x.vtu").write_text("not xml")
    with pytest.raises(MeshError, match="meshio could not read it"):
        read_meshio(tmp_path / "x.vtu")


def test_meshio_corrupt_file_gives_the_reason(tmp_path):
    # Before: "meshio could not read it (SystemExit: 1)", the reason only on meshio's stderr.
    m = box(2, field="linear")
    write_meshio(m, tmp_path / "good.vtu")
    text = (tmp_path / "good.vtu").read_bytes()
    (tmp_path / "cut.vtu").write_bytes(text[:len(text) // 2])
    with pytest.raises(MeshError, match=r"cut.vtu: meshio could not read it as vtu: no element "
                                        r"found: line \d+, column \d+ \(ParseError\)"):
        read_meshio(tmp_path / "cut.vtu")
    (tmp_path / "junk.vtk").write_text("junk\n")
    with pytest.raises(MeshError, match="junk.vtk: meshio could not read it as vtk: Illegal VTK header"):
        read_meshio(tmp_path / "junk.vtk")
    (tmp_path / "m.unknownext").write_text("x")
    with pytest.raises(MeshError, match="unknown mesh file extension '.unknownext'"):
        read_meshio(tmp_path / "m.unknownext")


def test_meshio_cell_data_becomes_point_data(tmp_path):
    # Before: only cell data was announced and a zero field rendered; now it is converted as
    # vtkCellDataToPointData does (the mean over the cells using each point) and noted.
    import meshio
    m = box(1)
    meshio.write(tmp_path / "c.vtu", meshio.Mesh(m.points, [("tetra", m.cells)],
                                                 cell_data={"pressure": [np.arange(5.0)]}))
    r = read_meshio(tmp_path / "c.vtu")
    assert r.scalar_name == "pressure"
    want = [np.mean([k for k in range(5) if v in m.cells[k]]) for v in range(m.n_points)]
    np.testing.assert_allclose(r.scalars, want)
    assert any("CellDataToPointData" in n for n in r.notes)


def test_meshio_without_fields_and_vector_field(tmp_path):
    import meshio
    m = box(1)
    meshio.write(tmp_path / "a.vtu", meshio.Mesh(m.points, [("tetra", m.cells), ("triangle", m.cells[:2, :3])]))
    with pytest.warns(MeshRepairWarning, match="a.vtu: no point data: rendering a constant zero"):
        r = read_meshio(tmp_path / "a.vtu")
    assert r.scalar_name == "zero" and np.all(r.scalars == 0) and r.n_cells == 5
    vec = np.tile([3.0, 4.0, 0.0], (m.n_points, 1))
    meshio.write(tmp_path / "b.vtu", meshio.Mesh(m.points, [("tetra", m.cells)], point_data={"v": vec}))
    r = read_meshio(tmp_path / "b.vtu")
    assert r.scalar_name == "v_magnitude"
    np.testing.assert_allclose(r.scalars, 5.0)
    with pytest.raises(MeshError, match="no such file"):
        read_meshio(tmp_path / "missing.vtu")
