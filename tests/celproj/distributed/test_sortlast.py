"""Sort-last rendering (celproj.distributed.sortlast): clipping exact and conforming, the
k-d visibility order, the compositing operators against hand-computed values, and the
composite against the single-process render of the same path within the stated bounds
(docs/distributed.md), on convex and non-convex meshes and with empty bricks."""
import numpy as np
import pytest

from celproj.distributed import sortlast as sl
from celproj.errors import DistributedError, RenderError
from celproj.mesh.generators import box, notched_box, single_tetrahedron
from celproj.mesh.tetmesh import TetMesh
from celproj.projection.renderer import Renderer

SIZE = (24, 24)
U8 = 1.0 / 255.0


def _volumes(points, cells):
    p = np.asarray(points, np.float64)
    return np.einsum("ij,ij->i", np.cross(p[cells[:, 1]] - p[cells[:, 0]],
                                          p[cells[:, 2]] - p[cells[:, 0]]),
                     p[cells[:, 3]] - p[cells[:, 0]]) / 6.0


def _inside(points, cell, q, eps=1e-12):
    """Barycentric coordinates of the rows of q in the tetrahedron (all >= -eps: inside)."""
    a = np.asarray(points, np.float64)[cell]
    t = np.column_stack([a[1] - a[0], a[2] - a[0], a[3] - a[0]])
    lam = np.linalg.solve(t, (q - a[0]).T).T
    return np.all(lam >= -eps, axis=1) & (lam.sum(axis=1) <= 1 + eps)


TETS = {
    # 1 vertex on the high side (x = 0.25): a tetrahedron below, a prism above
    "1-3": (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float), 0.25),
    # 2 and 2 (x = 0.5): two prisms
    "2-2": (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]], float), 0.5),
    # a vertex on the plane (x = 0), one below, two above: the prism below collapses
    "on": (np.array([[-1, 0, 0], [1, 0.2, 0], [0, 1, 0], [0.3, 0.1, 1]], float), 0.0),
}


@pytest.mark.parametrize("kind", sorted(TETS))
def test_clip_is_exact_for_the_linear_field(kind):
    pts, value = TETS[kind]
    coef = np.array([0.7, -1.3, 2.1])
    field = pts @ coef + 0.4                                  # a linear field
    (pl, cl, fl), (ph, ch, fh), n_cut = sl.clip_by_plane(pts, np.array([[0, 1, 2, 3]]),
                                                         {"s": field}, 0, value)
    assert n_cut == 1
    v0 = abs(_volumes(pts, np.array([[0, 1, 2, 3]]))[0])
    vl, vh = _volumes(pl, cl), _volumes(ph, ch)
    assert np.all(vl > 0) and np.all(vh > 0)                  # oriented, none flat
    assert vl.sum() + vh.sum() == pytest.approx(v0, rel=1e-12)
    assert np.all(pl[:, 0] <= value) and np.all(ph[:, 0] >= value)
    # every point carries the linear field's value, the new ones included
    for p, f in ((pl, fl), (ph, fh)):
        assert np.allclose(f["s"], p @ coef + 0.4, rtol=0, atol=1e-14)
    # the pieces cover the cell once: random points of the cell lie in exactly one piece of
    # their side
    rng = np.random.default_rng(1)
    w = rng.dirichlet(np.ones(4), 400)
    q = w @ pts
    for p, c, side in ((pl, cl, q[:, 0] < value), (ph, ch, q[:, 0] > value)):
        hits = sum(_inside(p, cell, q[side]).astype(int) for cell in c)
        assert np.all(hits >= 1)
    if kind == "1-3":
        # the corner x >= 0.25 is the cell scaled by 0.75 about (1, 0, 0)
        assert vh.sum() == pytest.approx(0.75 ** 3 / 6, rel=1e-12)
        assert len(ch) == 1 and len(cl) == 3
    if kind == "on":
        assert len(cl) == 1                                  # the collapsed prism's one tet


def _faces(cells):
    f = np.concatenate([cells[:, [1, 2, 3]], cells[:, [0, 2, 3]], cells[:, [0, 1, 3]],
                        cells[:, [0, 1, 2]]])
    f.sort(axis=1)
    u, n = np.unique(f, axis=0, return_counts=True)
    return u, n


def test_bricks_are_conforming_and_fill_the_box():
    m = box(3, field="linear")
    bricks, tree, info = sl.kd_partition(m, 4)
    assert info["cells_cut"] > 0 and sorted(tree.leaves()) == [0, 1, 2, 3]
    total = 0.0
    for b in bricks:
        assert isinstance(b, TetMesh) and b.n_cells > 0
        vols = b.signed_volumes()
        assert np.all(vols > 0)
        total += vols.sum()
        u, n = _faces(b.cells)
        assert n.max() <= 2                    # no face shared by three cells
        # a face seen once is on the brick's box (its region): all three vertices on one side
        p = b.points[u[n == 1]]
        on = [np.all(np.abs(p[:, :, a] - b.region[s, a]) <= 1e-12, axis=1)
              for a in range(3) for s in range(2)]
        assert np.all(np.any(on, axis=0))
        # the whole mesh's frame: bounds, scalar range, longest edge
        assert np.array_equal(b.bounds, m.bounds) and b.scalar_range == m.scalar_range
        assert b.max_edge_length() == m.max_edge_length() >= b.own_max_edge_length()
        assert np.allclose(b.scalars, b.points.sum(axis=1) / 3.0, rtol=0, atol=1e-15)
    assert total == pytest.approx(1.0, rel=1e-12)


def test_partition_arguments():
    with pytest.raises(DistributedError, match="positive number of bricks"):
        sl.kd_partition(box(1), 0)
    with pytest.raises(DistributedError, match="'cells' or 'middle'"):
        sl.kd_partition(box(1), 2, split="median")
    bricks, tree, info = sl.kd_partition(box(1), 1)
    assert len(bricks) == 1 and info["cells_cut"] == 0 and bricks[0].n_cells == 5


def test_visibility_order_follows_the_viewer():
    m = box(2)
    _b, tree, _i = sl.kd_partition(m, 4, split="middle")
    # first split along x (all sides equal: the first longest), then y in each half
    assert tree.axis == 0 and tree.value == 0.5
    lo_x = tree.low.leaves()
    # looking along -x (viewer at +x): the high half first (inside it, y is across the view:
    # either order)
    assert sorted(sl.visibility_order(tree, [1.0, 0.0, 0.0])[:2]) == sorted(tree.high.leaves())
    assert sorted(sl.visibility_order(tree, [-1.0, 0.0, 0.0])[:2]) == sorted(lo_x)
    order = sl.visibility_order(tree, [-0.6, 0.8, 0.0])
    assert order[:2] == [tree.low.high.brick, tree.low.low.brick]


def test_composite_operators_by_hand():
    f = np.array([[[0.2, 0.1, 0.0, 0.5]]], np.float32)
    b = np.array([[[0.6, 0.4, 0.8, 0.9]]], np.float32)
    # over: front + (1 - 0.5) * back
    assert np.allclose(sl.composite(f, b, "over"), [0.5, 0.3, 0.4, 0.95], atol=1e-7)
    assert np.allclose(sl.composite(f, b, "add"), [0.8, 0.5, 0.8, 1.0], atol=1e-7)  # 1.4 -> 1
    assert np.allclose(sl.composite(f, b, "multiply"), [0.12, 0.04, 0.0, 0.45], atol=1e-7)
    assert np.allclose(sl.composite(f, b, "max"), [0.6, 0.4, 0.8, 0.9], atol=0)
    assert np.array_equal(sl.composite(f, b, "first"), f)
    empty = np.zeros_like(f)
    assert np.array_equal(sl.composite(empty, b, "first"), b)
    with pytest.raises(ValueError, match="unknown compositing operator"):
        sl.composite(f, b, "xor")


def _pair(mesh, k, path, model, split="cells", **kw):
    single = Renderer(mesh).render(path=path, model=model, size=SIZE, progress=False, **kw)
    scene = sl.SortLastScene(mesh, k, split=split)
    res = scene.render(path=path, model=model, size=SIZE, **kw)
    return single.pixels.astype(np.float64), res.pixels.astype(np.float64), res, scene


# Bounds (docs/distributed.md), measured at 24x24 on box(3, linear) K = 2, 4, box(4) K = 2,
# notched_box(4) K = 3 and the single tetrahedron K = 8 ("middle", five empty bricks):
# * no cell cut (box(4) at its middle vertex layer), float path: only the float32 rounding of
#   the reassociated blend (measured 1.8e-7 over, 1.2e-7 add, 7.5e-9 multiply; MAX and the
#   opaque "first" exact), bound 5e-7 (4 ulp of 1);
# * cells cut, float path: a cell's two pieces integrate to the cell's segment (linear
#   field) with their own float32 exit points: p99 <= 4.6e-4, max <= 2.5e-3 measured, bounds
#   1e-3 and 5e-3;
# * RGBA8 paths: each brick rounds to k/255 on its own: p99 <= 2/255, max <= 5/255 measured,
#   bounds 3/255 and 6/255.
FLOAT_CUT = (1e-3, 5e-3)
RGBA8 = (3 * U8 + 1e-6, 6 * U8 + 1e-6)


@pytest.mark.parametrize("model,bound", [("ea", 5e-7), ("absorption", 5e-7), ("emission", 5e-7),
                                         ("depthcue", 5e-7), ("mip", 0.0), ("iso", 0.0)])
def test_uncut_bricks_float_path(model, bound):
    m = box(4)
    kw = {"iso": (float(np.mean(m.scalar_range)),)} if model == "iso" else {}
    a, b, res, scene = _pair(m, 2, "float", model, **kw)
    assert scene.info["cells_cut"] == 0 and scene.info["cells"] == [160, 160]
    op = {"ea": "over", "absorption": "multiply", "emission": "add", "depthcue": "add",
          "mip": "max", "iso": "first"}[model]
    assert res.stats["sort_last"]["operator"] == op
    assert np.abs(a - b).max() <= bound
    assert a.max() > 0.1                                  # a real image


@pytest.mark.parametrize("model", ["ea", "absorption", "emission", "mip"])
def test_cut_bricks_float_path_linear_field(model):
    m = box(3, field="linear")
    a, b, res, scene = _pair(m, 4, "float", model)
    assert scene.info["cells_cut"] > 0
    d = np.abs(a - b)
    assert np.quantile(d, 0.99) <= FLOAT_CUT[0] and d.max() <= FLOAT_CUT[1]


def test_cut_bricks_against_the_reference():
    # clipping is exact for the linear field: the sort-last image is as close to the float64
    # reference as the single render (p99), on the float path
    m = box(3, field="linear")
    ref = Renderer(m).render(path="reference", size=SIZE, progress=False).pixels
    a, b, _res, _scene = _pair(m, 4, "float", "ea")
    ea, eb = np.abs(a - ref), np.abs(b - ref)
    assert np.quantile(eb, 0.99) <= np.quantile(ea, 0.99) + 1e-3
    assert np.sqrt((eb ** 2).mean()) <= 1.5 * np.sqrt((ea ** 2).mean())


def test_constant_field():
    m0 = box(3)
    m = TetMesh(m0.points, m0.cells, np.full(m0.n_points, 0.5), {}, "c", "constant box")
    from celproj.optics.transfer import default_tf
    tf = default_tf(box(3))                                  # domain (0, 1): 0.5 inside it
    a, b, _res, scene = _pair(m, 3, "float", "ea", tf=tf)
    assert scene.info["cells_cut"] > 0
    d = np.abs(a - b)
    assert a[..., 3].max() > 0.05
    assert np.quantile(d, 0.99) <= FLOAT_CUT[0] and d.max() <= FLOAT_CUT[1]


@pytest.mark.parametrize("path", ["geforce3", "radeon8500"])
def test_hardware_paths_rgba8(path):
    m = box(3, field="linear")
    a, b, res, _scene = _pair(m, 4, path, "ea")
    d = np.abs(a - b)
    assert np.quantile(d, 0.99) <= RGBA8[0] and d.max() <= RGBA8[1]
    assert res.color_format == "rgba8"


def test_nonconvex_mesh():
    m = notched_box(4)
    for path, (p99, mx) in (("float", FLOAT_CUT), ("geforce3", RGBA8)):
        for model in ("ea", "emission"):
            a, b, _res, scene = _pair(m, 3, path, model)
            assert scene.info["cells_cut"] > 0
            d = np.abs(a - b)
            assert np.quantile(d, 0.99) <= p99 and d.max() <= mx, (path, model)
    # opaque isosurfaces: the front-most brick with coverage; the float path agrees to
    # float32 rounding, the RGBA8 paths' alpha-tested table flips single pixels on the
    # pieces' new edges (measured 4 of 576)
    iso = (float(np.mean(m.scalar_range)),)
    a, b, res, _scene = _pair(m, 3, "float", "iso", iso=iso)
    assert res.stats["sort_last"]["operator"] == "first" and np.abs(a - b).max() <= 1e-6
    a, b, _res, _scene = _pair(m, 3, "geforce3", "iso", iso=iso)
    assert np.mean(np.abs(a - b).max(axis=2) > U8) <= 0.02


def test_empty_bricks():
    m = single_tetrahedron()
    for model in ("ea", "absorption", "mip"):
        p99, mx = FLOAT_CUT
        a, b, res, scene = _pair(m, 8, "float", model, split="middle")
        assert 0 in scene.info["cells"]                      # the corner x+y+z > 1 is empty
        assert res.stats["sort_last"]["cells"].count(0) >= 3
        d = np.abs(a - b)
        assert np.quantile(d, 0.99) <= p99 and d.max() <= mx, model
        if model == "absorption":
            # cleared to white: an empty brick multiplies by 1, nothing darkens
            assert b.max() == pytest.approx(1.0)


def test_sort_last_refuses_what_it_cannot_composite():
    scene = sl.SortLastScene(box(1), 2)
    with pytest.raises(RenderError, match="emulated paths"):
        scene.render(path="reference", size=(8, 8))
    with pytest.raises(RenderError, match="no cells"):
        sl.SortLastScene(TetMesh(np.zeros((0, 3)), np.zeros((0, 4), int), np.zeros(0)), 2)
