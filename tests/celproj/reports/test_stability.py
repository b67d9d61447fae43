"""The stability suite: one test per hard scene, asserting the property it checks.

Every case renders 32x32 with the three emulated paths and the exact reference
(celproj.reports.stability.run_case): no NaN or Inf on any path, every value in [0, 1], the
case's error figure within its documented bound (celproj.reports.stability.BOUNDS), and for
the stiff case the reference converging. Besides the suite's own check, the assertions are
written out here from the images, so a wrong check() cannot hide a failure.
"""
import numpy as np
import pytest

from celproj.reports import stability as st

SIZE = 32


def _assert_case(name, *, convergence=None):
    case = st.get_case(name, SIZE)
    res = st.run_case(case, convergence=convergence)
    ref = res["reference"]
    assert np.all(np.isfinite(ref)), f"{name}: reference not finite"
    assert ref.min() >= -1e-12 and ref.max() <= 1 + 1e-12
    for path in st.EMULATED_PATHS:
        img = np.asarray(res["images"][path], np.float64)
        assert img.shape == (SIZE, SIZE, 4)
        assert not np.any(np.isnan(img)), f"{name}/{path}: NaN"
        assert not np.any(np.isinf(img)), f"{name}/{path}: Inf"
        assert img.min() >= 0.0 and img.max() <= 1.0 + 1e-6, f"{name}/{path}: out of [0, 1]"
        err = np.abs(img - ref)
        fig = np.percentile(err, 99.0) if case.metric == "p99" else err.max()
        assert fig <= case.bound[path], f"{name}/{path}: {case.metric} {fig:.3g} > {case.bound[path]}"
        if case.max_bound is not None:
            assert err.max() <= case.max_bound[path], f"{name}/{path}: max {err.max():.3g}"
        assert res["checks"][path]["ok"]
        # Something was drawn: the image is not empty where the reference is not.
        assert img[..., 3].max() > 0.1 * ref[..., 3].max()
    return case, res


def test_stiff_extinction_converges():
    case, res = _assert_case("stiff_extinction", convergence=False)
    # tau * l spans 1e-6 ... 1e4 per cell: both ends are in the TF
    tl = case.tf.tau * 0.25
    assert tl.min() == pytest.approx(1e-6) and tl.max() == pytest.approx(1e4)
    # opacity saturates within one cell somewhere: the reference is opaque there
    assert res["reference"][..., 3].max() > 1 - 1e-6
    c = st.reference_convergence(case, coarse=1e-3, fine=1e-7)
    assert c["ok"], c
    assert c["difference"] <= 1e-3 + 1e-7


@pytest.mark.parametrize("kind", ["cap", "sliver", "needle"])
def test_degenerate_cells(kind):
    case, res = _assert_case(f"degenerate_{kind}")
    vol = np.abs(case.mesh.signed_volumes())
    assert vol.min() / vol.mean() < 1e-10          # the case really has a near-zero cell


def test_parallel_faces():
    case, res = _assert_case("parallel_faces")
    # some faces are exactly parallel to the rays: r . n == 0 in float64
    r = -case.camera.towards_viewer()
    p = case.mesh.points[case.mesh.cells]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.any(n @ r == 0.0)


def _window_xy(case, pts):
    x = np.c_[pts, np.ones(len(pts))] @ case.camera.mvp.T
    vx, vy, vw, vh = case.camera.viewport
    return np.c_[vx + (x[:, 0] / x[:, 3] + 1) * 0.5 * vw, vy + (x[:, 1] / x[:, 3] + 1) * 0.5 * vh]


def test_vertices_on_pixel_centres():
    case, res = _assert_case("vertices_on_pixel_centres")
    xw = _window_xy(case, case.mesh.points) - 0.5
    assert np.all(xw == np.round(xw))               # every vertex exactly on a pixel centre
    # The slides' method loses the segment where a centre lies exactly on an edge two front
    # faces share (beta_j = 0): every pixel beyond the regular bound is on a projected edge.
    c = case.mesh.cells
    edges = np.unique(np.sort(np.concatenate([c[:, [i, j]] for i in range(4)
                                              for j in range(i + 1, 4)]), axis=1), axis=0)
    w = _window_xy(case, case.mesh.points)
    a, b = w[edges[:, 0]], w[edges[:, 1]]
    regular = st.BOUNDS["regular_p99"]
    for path in st.EMULATED_PATHS:
        err = np.abs(np.asarray(res["images"][path], np.float64) - res["reference"]).max(axis=2)
        bad = np.argwhere(err > regular[path])
        assert len(bad) > 0                         # the artifact is there on every path
        p = bad[:, ::-1] + 0.5                      # (x, y) centres; rows are y
        d = b - a
        t = np.clip(np.einsum("pk,ek->pe", p, d) - np.einsum("ek,ek->e", a, d)[None],
                    0, None) / np.maximum(np.einsum("ek,ek->e", d, d), 1e-300)[None]
        t = np.minimum(t, 1.0)
        q = a[None] + t[..., None] * d[None]
        dist = np.linalg.norm(q - p[:, None, :], axis=-1).min(axis=1)
        assert dist.max() < 1e-9, f"{path}: a pixel off every projected edge is wrong"


def test_vertices_on_pixel_centres_edge_fix():
    # The same scene with the edge fix is regular; the reference's top-left rule for centres
    # on the silhouette matches the rasterizer's, so coverage agrees pixel for pixel.
    case, res = _assert_case("vertices_on_pixel_centres_edge_fix")
    assert case.render_options == {"edge_fix": "on"}
    cover_ref = res["reference"][..., 3] > 0
    for path in st.EMULATED_PATHS:
        assert np.array_equal(np.asarray(res["images"][path])[..., 3] > 0, cover_ref), path


def test_equal_scalars():
    case, res = _assert_case("equal_scalars")
    assert np.ptp(case.mesh.scalars) == 0.0


def test_scalars_at_tf_ends():
    case, res = _assert_case("scalars_at_tf_ends")
    assert set(np.unique(case.mesh.scalars)) == set(case.tf.domain)


@pytest.mark.parametrize("name", ["huge_scalar_range", "tiny_scalar_range"])
def test_scalar_ranges(name):
    case, res = _assert_case(name)
    # the same scene up to the scalar mapping: the reference images agree
    other = st.get_case("tiny_scalar_range" if name == "huge_scalar_range" else
                        "huge_scalar_range", SIZE)
    ref2 = st._reference(other, 1e-7)[0]
    assert np.max(np.abs(res["reference"] - ref2)) < 1e-6


def test_offset_1e6():
    case, res = _assert_case("offset_1e6")
    # the arrays were re-centred on a point of the power-of-two grid near the mesh
    assert res["stats"]["geforce3"]["settings"]["origin"] == [1e6 + 1] * 3


def test_offset_1e6_without_recentring_is_far_off():
    # recentre="off" keeps the slides' model coordinates: float32 keeps 0.0625 at 1e6, a
    # quarter of a cell, and the plane offsets cancel: far beyond the regular bound.
    case = st.get_case("offset_1e6", SIZE)
    case.render_options = {"recentre": "off"}
    res = st.run_case(case, paths=("float",))
    err = np.abs(np.asarray(res["images"]["float"], np.float64) - res["reference"])
    assert err.max() > 0.3 and np.percentile(err, 99) > 10 * case.bound["float"]
    assert res["stats"]["float"]["settings"]["origin"] == [0.0, 0.0, 0.0]


def test_sliver_keeps_its_float32_coordinates_when_recentred():
    # The grid origin (1, 0, 0) subtracts exactly and keeps the sliver's 1e-12 offsets
    # (y, z near 0); a box-centre origin would round the split point onto the edge.
    case = st.get_case("degenerate_sliver", SIZE)
    case.render_options = {"recentre": "on"}
    res = st.run_case(case, paths=("geforce3", "float"))
    assert res["stats"]["float"]["settings"]["origin"] == [1.0, 0.0, 0.0]
    for path in ("geforce3", "float"):
        assert res["checks"][path]["ok"], (path, res["figures"][path])


@pytest.mark.parametrize("name", ["tiny_scale", "huge_scale"])
def test_scales(name):
    from celproj.mesh.generators import box
    from celproj.reports.stability import _orbit, _tf

    case, res = _assert_case(name)
    # scale invariance of the exact integral (extinction scaled with 1/scale)
    m = box(4)
    ref1 = st._reference(st.StabilityCase("b", "", m, _orbit(m, SIZE), _tf()), 1e-7)[0]
    assert np.max(np.abs(res["reference"] - ref1)) < 1e-6


@pytest.mark.parametrize("name", ["nonconvex_hollow", "nonconvex_notched"])
def test_nonconvex(name):
    case, res = _assert_case(name)
    assert res["reference_stats"]["entries_used"] > res["reference_stats"]["rays_hit"]


@pytest.mark.parametrize("name", ["nz_near_zero", "nz_below_zero"])
def test_normal_reconstruction(name):
    case, res = _assert_case(name)
    p = case.mesh.points[case.mesh.cells]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    nz = np.abs(n[:, 2])
    assert np.any((nz > 0) & (nz < 1e-4))           # normals with n_z close to 0 exist


def test_suite_names_and_tuple():
    cases = st.stability_cases(16)
    assert tuple(c.name for c in cases) == st.case_names()
    name, mesh, camera, tf, model, prop, bound = cases[0]
    assert name == "stiff_extinction" and prop == "converges" and set(bound) >= set(st.EMULATED_PATHS)
    with pytest.raises(ValueError, match="unknown stability case"):
        st.stability_cases(16, names=["nope"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stiff_extinction", "parallel_faces", "nonconvex_notched",
                                  "offset_1e6"])
def test_raycast_finite_and_bounded(name):
    # The ray caster is reported by the suite without an error bound; it must stay finite and
    # bounded on the hard scenes.
    case = st.get_case(name, SIZE)
    res = st.run_case(case, paths=("raycast",), convergence=False)
    img = np.asarray(res["images"]["raycast"], np.float64)
    assert np.all(np.isfinite(img)) and img.min() >= 0.0 and img.max() <= 1.0 + 1e-6
    assert res["checks"]["raycast"]["finite"] and res["checks"]["raycast"]["bounded"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tiny_scalar_range", "offset_1e6", "degenerate_sliver",
                                  "degenerate_needle", "degenerate_cap",
                                  "vertices_on_pixel_centres"])
def test_raycast_error_on_the_fixed_cases(name):
    # Fixed in celproj.raycast: scalars normalised and positions re-centred in float64 before
    # the float32 maps (tiny_scalar_range p99 was 0.94, offset_1e6 max 0.68), and both
    # scalars of a segment from its own cell (degenerate slivers/needles: max 0.12 / 0.10).
    # Measured now: p99 <= 0.003, max <= 0.007 on all six (32 x 32, RGBA8 table); the pixel
    # centres case since the reference follows the rasterizer's top-left rule (max 0.0028).
    case = st.get_case(name, SIZE)
    res = st.run_case(case, paths=("raycast",), convergence=False)
    fig = res["figures"]["raycast"]
    assert fig["p99"] <= 0.01 and fig["max"] <= 0.02, fig
