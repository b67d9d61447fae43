"""Culling before the vertex stage (celproj.projection.precull): the faces left out are those GL
culls, so the images are bit for bit those of culling in GL only, the counts of culled faces
are the same, and the vertex program runs on fewer vertices."""
import numpy as np
import pytest

from celproj.mesh.generators import box, single_tetrahedron
from celproj.mesh.tetmesh import TetMesh
from celproj.projection.camera import ViewCamera
from celproj.projection.renderer import render
from tests.golden.cases import CASES, MESHES


def _both(mesh, **kw):
    on = render(mesh, progress=False, precull=True, **kw)
    off = render(mesh, progress=False, precull=False, **kw)
    return on, off


def _same(on, off, expect_fewer=True):
    assert on.pixels.dtype == off.pixels.dtype == np.float32
    assert np.array_equal(on.pixels.view(np.uint32), off.pixels.view(np.uint32))
    a, b = on.stats["counts"], off.stats["counts"]
    for k in ("front_faces", "back_faces", "fragments", "blended", "clipped_triangles"):
        assert a[k] == b[k], k
    assert b["culled_before_vertex_stage"] == 0
    assert off.stats["settings"]["precull"].startswith("off")
    assert on.stats["settings"]["precull"] == "on"
    # every face is a triangle of 3 vertices: 12 per cell without pre-culling
    assert b["vertices"] == 12 * b["cells"]
    assert a["vertices"] == b["vertices"] - 3 * a["culled_before_vertex_stage"]
    if expect_fewer:
        assert a["culled_before_vertex_stage"] > 0 and a["vertices"] < b["vertices"]


@pytest.mark.parametrize("case", [c for c in CASES if c["settings"]["kind"] == "render"],
                         ids=lambda c: c["name"])
def test_golden_scenes_bit_identical(case):
    from celproj.mesh import generators

    s = case["settings"]
    mesh = MESHES[s["mesh"]](generators)
    if "offset" in s:
        mesh = TetMesh(mesh.points + s["offset"], mesh.cells, mesh.scalars,
                       dict(mesh.point_data), mesh.scalar_name, mesh.name)
    on, off = _both(mesh, size=tuple(s["size"]), path=s["path"], model=s["model"],
                    view=tuple(s["view"]), zoom=s["zoom"], table_size=s["table_size"],
                    min_texture_size=s["min_texture_size"], engine=s["engine"],
                    edge_fix=s["edge_fix"], batch_cells=7, **(
                        {"recentre": s["recentre"]} if "recentre" in s else {}))
    _same(on, off)
    # no face is near edge-on in these views: GL's count is float64's in model space
    from celproj.projection.attributes import build_arrays
    front = build_arrays(mesh).front_face_mask(on.camera.towards_viewer())
    assert on.stats["counts"]["back_faces"] == int((~front).sum())


def _jittered(n, seed):
    """box(n) with its interior points moved (a general mesh: no two faces parallel)."""
    m = box(n, field="radial")
    rng = np.random.default_rng(seed)
    p = m.points.copy()
    inner = np.all((p > m.corners[0] + 1e-9) & (p < m.corners[1] - 1e-9), axis=1)
    step = (m.corners[1] - m.corners[0]).max() / (n - 1)
    p[inner] += rng.uniform(-0.2, 0.2, (int(inner.sum()), 3)) * step
    return TetMesh(p, m.cells, m.scalars, dict(m.point_data), m.scalar_name, "jittered")


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("path", ["geforce3", "float"])
def test_generated_meshes_and_views(seed, path):
    rng = np.random.default_rng(100 + seed)
    mesh = _jittered(4, seed)
    view = tuple(float(v) for v in rng.uniform([-180, -80], [180, 80]))
    # zoomed in: faces cross the window and the guard band; GL clips and decides those
    on, off = _both(mesh, size=(40, 32), path=path, view=view, zoom=float(rng.uniform(1, 6)),
                    batch_cells=int(rng.integers(5, 60)))
    _same(on, off)


@pytest.mark.parametrize("view", [(0.0, 0.0), (90.0, 0.0), (45.0, 0.0), (0.0, 90.0)])
def test_edge_on_faces(view):
    """Views along the grid's axes and diagonals: many faces of box(3)'s tetrahedra are edge
    on (zero window area: front in GL and here, submitted)."""
    on, off = _both(box(3, field="radial"), size=(32, 32), path="geforce3", view=view)
    _same(on, off)
    # the zero-area faces are not culled: fewer back faces than half
    assert on.stats["counts"]["back_faces"] < 2 * on.stats["counts"]["cells"]


@pytest.mark.parametrize("position", [(2.2, -2.5, 1.9), (0.2, 0.1, 0.3)])
def test_perspective_including_a_camera_inside_the_mesh(position):
    """Perspective: the second eye lies inside the box, so faces cross the near plane and
    lie behind the eye (GL clips those and decides their facing itself)."""
    mesh = box(3, field="radial")
    cam = ViewCamera(position, mesh.corners.mean(axis=0) + 0.01, (0, 0, 1), view_angle=60.0)
    on, off = _both(mesh, size=(32, 32), path="float", camera=cam, batch_cells=11)
    _same(on, off)
    if position[0] < 1:
        assert on.stats["counts"]["clipped_triangles"] > 0


def test_single_tetrahedron_and_the_switch():
    on, off = _both(single_tetrahedron(), size=(24, 24), path="geforce3")
    _same(on, off)
    with pytest.raises(Exception, match="precull must be True or False"):
        render(single_tetrahedron(), size=(8, 8), precull="yes", progress=False)


def test_the_test_is_the_vertex_programs_position():
    """HPOS of the pre-culling equals GL's vertex stage's (the full program) bit for bit."""
    from gpuemu import programs, vp
    from celproj.projection.precull import position_only
    text = programs.read("weiler2002/cellproj.vp")
    prog = vp.assemble(text)
    assert position_only(prog) is None
    # a program whose position reads another attribute is refused
    bad = text.replace("MOV R0.xyz, v[OPOS];", "ADD R0.xyz, v[OPOS], R3;")
    assert "v[8]" in position_only(vp.assemble(bad))
    bad = text.replace("MOV R0.w, c[11].z;", "MOV R0.w, v[OPOS].w;")
    assert "v[0].w" in position_only(vp.assemble(bad))
    rng = np.random.default_rng(3)
    pos = rng.uniform(-1, 1, (64, 4)).astype(np.float32)
    inputs = {0: pos, 3: rng.uniform(0, 1, (64, 4)).astype(np.float32),
              8: np.c_[rng.uniform(-.5, .5, (64, 2)), np.arange(64) % 3,
                       np.ones(64)].astype(np.float32)}
    c = np.zeros((96, 4), np.float32)
    c[0:4] = rng.uniform(-1, 1, (4, 4))
    c[8], c[11], c[12] = (1000, 1, 0, 0), (-1, -1, 1, 0), (0.3, 0.2, 0.93, 0)
    c[18:21, :3] = np.eye(3)
    full = prog.run(inputs, c, engine="numba")["HPOS"]
    only = prog.run({0: np.c_[pos[:, :3], np.full(64, 7.0, np.float32)]}, c, engine="numpy",
                    outputs=["HPOS"])["HPOS"]
    assert np.array_equal(full.view(np.uint32), only.view(np.uint32))


@pytest.mark.parametrize("guard", [1.0, 16.0, 3.0])
def test_inside_is_the_pipelines_clip_test(guard):
    from gpuemu.pipeline import geometry
    from celproj.projection.precull import inside_view_volume
    rng = np.random.default_rng(int(guard))
    w = rng.choice([-1.0, 0.0, 1e-30, 0.5, 1.0, 2.0], 4000)
    xyz = rng.choice([-1, 1], (4000, 3)) * w[:, None] * rng.choice(
        [0.0, 0.999999, 1.0, 1.0000001, guard, guard * 1.0000001, 0.5, 2 * guard], (4000, 3))
    clip = np.c_[xyz, w].astype(np.float32)
    clip[::97, 0] = np.nan
    clip[::89, 3] = np.inf
    want = (geometry._plane_distances(clip, guard) >= 0).all(axis=1)
    got = inside_view_volume(clip, guard)
    assert np.array_equal(got, want)
    assert want.any() and not want.all()
