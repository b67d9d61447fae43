"""celproj.render against independently computed images.

Ground truth: tests/celproj/raycast64.py casts the pixel-centre rays in float64, intersects
them with every tetrahedron (planes computed there) and composites
celproj.optics.optical.segment_integral per segment. Tolerances follow each path's documented
precision (docs/cell_projection.md, "Precision of each path"):

* float: float32 vertex program, interpolation and blending; no table, no 8-bit steps.
* geforce3 / radeon8500: RGBA8 table texels (1/510), the 32^3 RGB8 min texture, the table's
  resolution, 9-bit combiners / 12-bit ATI registers and an RGBA8 framebuffer rounding after
  every blend (1/510 per cell along the ray).

Pixels within a small distance of a projected cell edge are the slides' edge artifacts
(1000 beta_j < lambda_exit, a band about 1/1000 of a cell wide) and pixel centres on
silhouettes; they are counted, not compared tightly.
"""
import numpy as np
import pytest

import celproj
from celproj.projection.camera import Camera
from celproj.mesh.generators import box, single_tetrahedron
from celproj.errors import RenderError
from celproj.projection.renderer import Renderer, render
from celproj.optics.transfer import TransferFunction, preset
from tests.celproj.raycast64 import cell_segments, edge_distance_px, integrate, pixel_rays

PATHS = ("float", "geforce3", "radeon8500")
W = 40
#: Largest error away from edges (distance > 1 px) per path family.
HW_TOL = 4.0 / 255.0
FLOAT_TOL = 6e-4


def constant_tf(c=(0.9, 0.6, 0.3), tau=2.0, domain=(0.0, 1.0)):
    return TransferFunction([domain[0], domain[1]], [c, c], [tau, tau], "constant")


@pytest.fixture(scope="module")
def tet():
    return single_tetrahedron()


@pytest.fixture(scope="module")
def small_box():
    return box(3, field="linear")


def _tol(path):
    return FLOAT_TOL if path == "float" else HW_TOL


# -- a single tetrahedron, analytically -------------------------------------------------------

@pytest.mark.parametrize("path", PATHS)
def test_single_tetrahedron_constant_tf_is_one_minus_exp_of_thickness(tet, path):
    tf = constant_tf()
    res = render(tet, size=(W, W), path=path, model="ea", tf=tf, zoom=1.8)
    origins, d = pixel_rays(res.camera)
    # thickness of the tetrahedron {x, y, z >= 0, x + y + z <= 1} along each ray (slab method)
    o = origins.reshape(-1, 3)
    planes = [(np.array([-1.0, 0, 0]), 0.0), (np.array([0, -1.0, 0]), 0.0),
              (np.array([0, 0, -1.0]), 0.0), (np.array([1.0, 1, 1]) / np.sqrt(3), 1 / np.sqrt(3))]
    lin, lout = np.full(len(o), -np.inf), np.full(len(o), np.inf)
    for n, a in planes:
        lam = (a - o @ n) / (n @ d)
        if n @ d < 0:
            lin = np.maximum(lin, lam)
        else:
            lout = np.minimum(lout, lam)
    thick = np.maximum(lout - lin, 0).reshape(W, W)
    alpha = 1 - np.exp(-2.0 * thick)
    want = np.concatenate([np.array([0.9, 0.6, 0.3]) * alpha[..., None], alpha[..., None]], -1)
    far = edge_distance_px(tet, res.camera) > 1.0
    err = np.abs(res.pixels - want)[far]
    assert (thick[far] > 0).sum() > 150
    assert err.max() <= _tol(path), err.max()
    # the GeForce3 / Radeon paths do differ from exact arithmetic (8-bit steps)
    if path != "float":
        assert err.max() > 1e-4


def test_single_tetrahedron_outside_is_the_clear_color(tet):
    res = render(tet, size=(W, W), path="geforce3", tf=constant_tf())
    origins, d = pixel_rays(res.camera)
    *_, hit = cell_segments(tet, origins, d)
    miss = (~hit[:, 0]).reshape(W, W) & (edge_distance_px(tet, res.camera) > 1.0)
    assert miss.sum() > 100
    assert np.all(res.pixels[miss] == 0)


# -- small meshes against float64 ray integration ---------------------------------------------

MODELS = ("ea", "emission", "absorption", "mip")


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("path", PATHS)
def test_box_against_float64_ray_integration(small_box, path, model):
    tau = 0.5 if model == "emission" else 3.0
    tf = preset("cool to warm", small_box.scalar_range, extinction=tau, ramp=True)
    res = render(small_box, size=(W, W), path=path, model=model, tf=tf, view=(35, 25))
    ref = integrate(small_box, res.camera, tf, model)
    got = res.pixels.astype(np.float64)
    if model == "absorption":           # white attenuated: every channel the transmittance
        got, ref = got[..., :3], ref[..., :3]
    ed = edge_distance_px(small_box, res.camera)
    err = np.abs(got - ref).max(-1)
    assert ref.max() > 0.2
    # away from every projected edge: the path's precision
    assert err[ed > 1.0].max() <= _tol(path)
    if path == "float":
        # closer to edges too, except inside the edge-artifact band (a few pixels)
        assert err[ed > 0.05].max() <= FLOAT_TOL
        assert np.count_nonzero(err > FLOAT_TOL) <= 0.01 * err.size


# -- cracks and double blending ---------------------------------------------------------------

def _box_thickness(cam, lo=0.0, hi=1.0):
    origins, d = pixel_rays(cam)
    o = origins.reshape(-1, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    tin = np.nanmax(np.minimum(t1, t2), axis=1)
    tout = np.nanmin(np.maximum(t1, t2), axis=1)
    h, w = origins.shape[:2]
    return np.maximum(tout - tin, 0).reshape(h, w)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("model", ["ea", "emission"])
def test_constant_field_many_cells_has_no_seams(path, model):
    mesh = box(4, field=lambda x, y, z: np.full_like(x, 0.5))       # 320 cells, constant
    c, tau = np.array([0.8, 0.5, 0.2]), (1.5 if model == "ea" else 0.5)
    tf = constant_tf(tuple(c), tau)
    res = render(mesh, size=(48, 48), path=path, model=model, tf=tf, view=(25, 30))
    L = _box_thickness(res.camera)
    if model == "ea":
        a = 1 - np.exp(-tau * L)
        want = np.concatenate([c * a[..., None], a[..., None]], -1)
    else:
        want = np.concatenate([c * tau * L[..., None], np.zeros_like(L)[..., None]], -1)
    ed = edge_distance_px(mesh, res.camera)
    inside = L > 0.05
    err = np.abs(res.pixels - want).max(-1)
    assert inside.sum() > 600
    if path == "float":
        tol = 1.2e-3
    else:
        # per cell along the ray: the table texel's 8-bit step (1/510) and the framebuffer's
        # rounding after the blend (1/510)
        _, _, _, _, hit = cell_segments(mesh, *pixel_rays(res.camera))
        tol = (hit.sum(axis=1).reshape(L.shape) + 1) / 255.0
        tol = tol[inside & (ed > 0.02)]
    # Every cell edge inside the box projects somewhere: interior pixels outside the edge
    # artifact band (about 1/1000 of a cell) must show the constant-field image. A seam (a
    # missing or doubled fragment along a shared face) would be off by a whole segment.
    ok = inside & (ed > 0.02)
    assert ok.sum() > 0.8 * inside.sum()
    assert np.all(err[ok] <= tol), (err[ok] - tol).max()
    # inside the band: the edge artifacts, a few pixels
    assert np.count_nonzero(err[inside] > np.max(tol)) <= 0.02 * inside.sum()


# -- the API ----------------------------------------------------------------------------------

def test_view_independent_arrays_are_built_once(small_box):
    r = Renderer(small_box)
    a = r.render(size=(24, 24), view=(10, 10), path="float")
    arrays = r.arrays(a.stats["settings"]["scalar_mapping"])
    b = r.render(size=(24, 24), view=(100, 40), path="float")
    assert r.arrays(b.stats["settings"]["scalar_mapping"]) is arrays
    table = r.table(a.stats["settings"]["scalar_mapping"])
    r.render(size=(24, 24), view=(200, -40), path="float")
    assert r.table(b.stats["settings"]["scalar_mapping"]) is table
    assert not np.array_equal(a.pixels, b.pixels)
    # the back faces are culled before the vertex stage: 3 vertices less per face
    c = a.stats["counts"]
    assert c["vertices"] == 12 * small_box.n_cells - 3 * c["culled_before_vertex_stage"]
    assert c["culled_before_vertex_stage"] == c["back_faces"] > 0
    off = r.render(size=(24, 24), view=(10, 10), path="float", precull=False)
    assert off.stats["counts"]["vertices"] == 12 * small_box.n_cells


def test_image_is_top_to_bottom_pixels_are_gl_order(tet):
    # Seen from the side (azimuth 0, elevation 0) the tetrahedron's wide face z = 0 is at the
    # bottom and its apex (0, 0, 1) at the top: GL row 0 (bottom) is more covered.
    res = render(tet, size=(32, 32), view=(0, 0), path="float", tf=constant_tf())
    cover = (res.pixels[..., 3] > 0).sum(axis=1)
    assert cover[:16].sum() > cover[16:].sum()
    np.testing.assert_array_equal(res.image, res.pixels[::-1])


def test_stats_and_what_is_left_out(small_box):
    ea = render(small_box, size=(24, 24), model="ea")
    em = render(small_box, size=(24, 24), model="emission")
    mip = render(small_box, size=(24, 24), model="mip")
    s = ea.stats
    assert s["settings"]["sorted"] and not em.stats["settings"]["sorted"]
    assert s["settings"]["ordering"]["method"] in ("mpvo", "mpvonc")
    assert em.stats["settings"]["ordering"] is None
    assert any("sort" in x for x in em.stats["left_out"])
    assert all("sort" not in x for x in ea.stats["left_out"])
    assert any("depth buffer" in x for x in ea.stats["left_out"])
    assert ea.stats["settings"]["depth_buffer"] is False
    assert any("3D table" in x for x in mip.stats["left_out"])
    assert mip.stats["settings"]["path_setup"]["table"].endswith("x1")
    assert ea.stats["settings"]["path_setup"]["table"] == "RGBA8 64x64x64"
    assert mip.stats["settings"]["blend"] == "MAX"
    assert ea.stats["settings"]["blend"] == "FUNC_ADD(ONE, ONE_MINUS_SRC_ALPHA)"
    c = s["counts"]
    assert c["cells"] == small_box.n_cells
    assert c["vertices"] == 3 * c["front_faces"] and c["back_faces"] == c["front_faces"]
    # front faces: the faces whose outward normal points to the viewer (float64 here)
    towards = ea.camera.towards_viewer()
    P = small_box.points[small_box.cells]
    n_front = 0
    for k in range(4):
        o = [j for j in range(4) if j != k]
        n = np.cross(P[:, o[1]] - P[:, o[0]], P[:, o[2]] - P[:, o[0]])
        n *= -np.sign(np.einsum("ij,ij->i", n, P[:, k] - P[:, o[0]]))[:, None]
        n_front += int(np.count_nonzero(n @ towards > 1e-12))
    assert c["front_faces"] == n_front
    assert c["fragments"] > 0
    for k in ("setup", "sort", "vertex", "raster", "fragment", "blend", "total"):
        assert s["times"][k] >= 0
    cam = s["camera"]
    assert np.allclose(cam["modelview"], ea.camera.modelview)
    assert cam["viewport"] == [0, 0, 24, 24]


def test_camera_round_trip_reproduces_the_image(small_box):
    a = render(small_box, size=(24, 20), view=(70, -15), zoom=1.3, path="float")
    cam = Camera.from_dict(a.stats["camera"])
    b = render(small_box, camera=cam, path="float")
    assert b.pixels.shape == (20, 24, 4)
    np.testing.assert_array_equal(a.pixels, b.pixels)


def test_repr_png_is_a_png(tet):
    res = render(tet, size=(16, 16))
    data = res._repr_png_()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert "RenderResult" in repr(res)


def test_package_exports_render(tet):
    import celproj.projection.renderer as renderer
    assert celproj.render is renderer.render and celproj.Renderer is renderer.Renderer
    res = celproj.render(tet, size=(8, 8))
    assert res.pixels.shape == (8, 8, 4)


@pytest.mark.parametrize("kw, match", [
    ({"size": "12"}, "WxH"),
    ({"size": (0, 10)}, "between"),
    ({"path": "voodoo2"}, "unknown path"),
    ({"model": "xray"}, "unknown model"),
    ({"table_size": 48}, "power of two"),
    ({"tf": "no such preset"}, "not a preset"),
    ({"zoom": -1}, "zoom"),
    ({"min_texture_size": 20}, "minimum texture size"),
    ({"length_size": 3}, "length size"),
    ({"ordering": "random"}, "ordering"),
    ({"batch_cells": 0}, "batch_cells"),
    ({"precision": "double"}, "precision"),
    ({"edge_fix": "maybe"}, "edge_fix"),
])
def test_bad_arguments_are_render_errors(tet, kw, match):
    with pytest.raises(RenderError, match=match):
        render(tet, **kw)


def test_unreadable_mesh_is_a_render_error(tmp_path):
    with pytest.raises(RenderError, match="does not exist"):
        render(str(tmp_path / "missing.off"))
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\nthis is not a mesh\n")
    with pytest.raises(RenderError, match="cannot read mesh"):
        render(str(bad))


# -- the reference path and the edge fix ------------------------------------------------------

def test_reference_path_agrees_with_the_test_ray_integration(small_box):
    tf = preset("cool to warm", small_box.scalar_range, extinction=3.0, ramp=True)
    res = render(small_box, size=(24, 24), path="reference", tf=tf)
    ref = integrate(small_box, res.camera, tf, "ea")
    assert res.stats["settings"]["path"] == "reference"
    np.testing.assert_allclose(res.pixels, ref, atol=2e-6)


def test_edge_fix_removes_the_edge_artifacts_on_the_float_path(small_box):
    tf = preset("cool to warm", small_box.scalar_range, extinction=3.0, ramp=True)
    off = render(small_box, size=(48, 48), path="float", tf=tf, edge_fix="off")
    on = render(small_box, size=(48, 48), path="float", tf=tf, edge_fix="on")
    ref = integrate(small_box, off.camera, tf, "ea")
    e_off = np.abs(off.pixels - ref).max(-1)
    e_on = np.abs(on.pixels - ref).max(-1)
    assert on.stats["settings"]["edge_fix"] == "on"
    assert "edge fix" in on.stats["settings"]["vertex_program"]
    # the artifacts: a few pixels (centres within ~1/1000 of a cell of an edge) far off
    assert e_off.max() > 10 * FLOAT_TOL
    assert np.count_nonzero(e_off > FLOAT_TOL) >= 3
    assert np.count_nonzero(e_on > FLOAT_TOL) <= 1
    assert e_on.max() < 0.5 * e_off.max()
    ed = edge_distance_px(small_box, off.camera)
    assert e_on[ed > 0.05].max() <= FLOAT_TOL


def test_progress_bar_only_when_asked_or_on_a_terminal(tet, capsys):
    render(tet, size=(8, 8), progress=True)
    err = capsys.readouterr().err
    assert "celproj: [" in err and "100.0% 1/1 cells" in err
    render(tet, size=(8, 8))          # pytest's stderr is not a terminal: no bar
    assert capsys.readouterr().err == ""


def test_explicit_size_with_a_camera_keeps_the_matrices(small_box):
    a = render(small_box, size=(24, 20), view=(70, -15), path="float")
    b = render(small_box, camera=a.camera, size=(12, 10), path="float")
    assert b.stats["settings"]["viewport"] == [0, 0, 12, 10]
    np.testing.assert_array_equal(b.camera.modelview, a.camera.modelview)
    assert b.pixels.shape == (10, 12, 4)


def test_render_reuses_the_arrays_of_the_same_mesh(small_box):
    import importlib
    render_module = importlib.import_module("celproj.projection.renderer")
    a = render(small_box, size=(8, 8), path="float")
    r = render_module._LAST["renderer"]
    b = render(small_box, size=(8, 8), path="float", view=(0, 0))
    assert render_module._LAST["renderer"] is r
    ta, tb = a.stats["times"]["arrays"], b.stats["times"]["arrays"]
    assert tb < ta or ta < 1e-3
    render(box(2), size=(8, 8), path="float")
    assert render_module._LAST["renderer"] is not r


def test_huge_cells_get_an_invalid_value_above_their_size(tet):
    # The slides' 1000 must exceed every cell's longest edge, and the edge-artifact band is
    # beta < lambda_exit / 1000: a mesh in large units (edges of 2000 sqrt(2)) gets 1000 D and
    # renders as the unit one with the extinction scaled to match.
    from celproj.mesh.tetmesh import TetMesh
    big = TetMesh(tet.points * 2000.0, tet.cells, tet.scalars, {}, "scalar", "big")
    a = render(tet, size=(24, 24), path="float", tf=constant_tf(tau=2.0), zoom=1.8)
    b = render(big, size=(24, 24), path="float", tf=constant_tf(tau=2.0 / 2000.0), zoom=1.8)
    assert b.stats["settings"]["invalid_parameter"] == pytest.approx(1000 * 2000 * np.sqrt(2))
    assert a.stats["settings"]["invalid_parameter"] == pytest.approx(1000 * np.sqrt(2))
    assert render(box(2), size=(4, 4)).stats["settings"]["invalid_parameter"] == 1000.0
    far = edge_distance_px(tet, a.camera) > 1.0
    assert np.abs(a.pixels - b.pixels)[far].max() < 1e-3


def test_a_model_program_that_does_not_assemble_is_a_clear_error(tet):
    from celproj.projection import models
    from celproj.projection.models import ModelSetup
    from celproj.optics.optical import EmissionOnly

    def broken(req):
        return ModelSetup(name="broken", optical=EmissionOnly(), tf=req.transfer_function(),
                          vertex_program_text="!!VP1.0\nMOV o[HPOS], v[OPOS];\nFROB R1, R2;\nEND\n",
                          sort=False)

    models.register("broken-test", broken)
    try:
        with pytest.raises(RenderError, match=r"did not load.*3:1: error"):
            render(tet, size=(8, 8), model="broken-test")
    finally:
        models._REGISTRY.pop("broken-test", None)


@pytest.mark.parametrize("path", PATHS)
def test_numpy_and_numba_engines_give_the_same_image(small_box, path):
    tf = preset("cool to warm", small_box.scalar_range, extinction=3.0, ramp=True)
    a = render(small_box, size=(20, 20), path=path, tf=tf, engine="numba")
    b = render(small_box, size=(20, 20), path=path, tf=tf, engine="numpy")
    assert a.stats["counts"]["fragments"] > 100
    np.testing.assert_array_equal(a.pixels.view(np.uint32), b.pixels.view(np.uint32))


def test_radeon_vertex_program_only_adds_the_division():
    from gpuemu import programs, vp
    from celproj.projection.paths.radeon8500 import radeon_vertex_program
    text = programs.read("weiler2002/cellproj.vp")
    new = radeon_vertex_program(text)
    added = [ln for ln in new.splitlines() if ln not in text.splitlines()]
    assert [ln.split("#")[0].strip() for ln in added] == ["RCP R5.y, v[TEX0].w;",
                                                          "MUL R5.x, R5.x, R5.y;"]
    vp.assemble(new, "radeon")                      # still a valid program
    with pytest.raises(ValueError, match="routing line"):
        radeon_vertex_program("!!VP1.0\nEND\n")


# ------------------------------------------------------------------------------ force=
@pytest.mark.parametrize("path", ("float", "geforce3", "radeon8500"))
@pytest.mark.parametrize("model, extra, forceable", [
    ("ea", {}, ["depth_buffer", "lighting"]),
    ("emission", {}, ["sort", "depth_buffer", "lighting"]),
    ("mip", {}, ["sort", "depth_buffer", "lighting"]),
    ("iso", {"iso": [0.3, 0.6], "view": (90.0, 0.0)}, ["sort", "lighting", "blending"]),
])
def test_forcing_a_left_out_part_keeps_the_image_bit_for_bit(small_box, path, model, extra,
                                                             forceable):
    if model == "iso":
        # s = x: from +x both planes are in view (the linear box field shows no surface)
        small_box = box(3, field=lambda x, y, z: x)
    # the staged engine: each forced part is another draw state, which the fused engine would
    # compile a routine for (its bits are the staged engine's, tests/gpuemu/test_fused.py)
    kw = dict(size=(20, 20), path=path, model=model, engine="numba",
              **{"view": (30.0, 20.0), **extra})
    base = render(small_box, **kw)
    assert base.stats["forced"] == []
    assert np.count_nonzero(base.pixels[..., :3]) > 50          # something to change
    everything = ("sort", "depth_buffer", "lighting", "blending")
    for part in forceable:
        one = render(small_box, force=(part,), **kw)
        assert one.stats["forced"] == [part]
        np.testing.assert_array_equal(one.pixels.view(np.uint32), base.pixels.view(np.uint32))
        # left_out loses exactly that entry, in the model's order
        assert one.stats["left_out"] == [t for t in base.stats["left_out"]
                                         if not t.lower().startswith(
                                             {"sort": "visibility sort",
                                              "depth_buffer": "depth buffer",
                                              "lighting": "lighting instructions",
                                              "blending": "blending"}[part])]
        st = one.stats["settings"]
        if part == "depth_buffer":
            assert st["depth_buffer"] is True and base.stats["settings"]["depth_buffer"] is False
        if part == "lighting":
            assert st["vertex_program"].endswith("+ forced lighting instructions")
        if part == "sort":
            assert st["ordering"]["forced"].startswith("computed")
            assert base.stats["settings"]["ordering"] is None
        if part == "blending":
            # the blend stage now runs: every fragment past the alpha and depth tests blends
            assert base.stats["counts"]["blended"] == 0 < one.stats["counts"]["blended"]
            assert st["blend"] == base.stats["settings"]["blend"]       # the model's own
        else:
            assert one.stats["counts"] == base.stats["counts"]
    # forcing all: only what the model leaves out is forced, the rest is moot
    allf = render(small_box, force=everything, **kw)
    assert allf.stats["forced"] == [p for p in everything if p in forceable]
    np.testing.assert_array_equal(allf.pixels.view(np.uint32), base.pixels.view(np.uint32))
    assert not any(t.lower().startswith(("visibility sort", "depth buffer", "lighting", "blend"))
                   for t in allf.stats["left_out"])


def test_force_refuses_unknown_parts(small_box):
    with pytest.raises(RenderError, match="cannot force 'zbuffer'; forceable parts: sort"):
        render(small_box, size=(8, 8), force="zbuffer")
    with pytest.raises(RenderError, match="not 'reference'"):
        render(small_box, size=(8, 8), path="reference", force=("sort",))


@pytest.mark.parametrize("path", ("geforce3", "radeon8500", "float"))
@pytest.mark.parametrize("model, extra", [
    ("mip", {}),
    ("iso", {"iso": [0.3, 0.6], "view": (90.0, 0.0)}),
])
def test_forcing_the_3d_table(path, model, extra):
    # A model whose segments do not depend on the length uses one slice; force=table_3d
    # builds the full n_l slices (each evaluated) and fetches from them. Equal slices: the
    # trilinear result differs from the bilinear one only by float32 rounding of the
    # weights, so the image agrees within 1/255 (RGBA8). The float path has no table.
    mesh = box(3, field=lambda x, y, z: x)
    kw = dict(size=(20, 20), path=path, model=model, table_size=16,
              **{"view": (30.0, 20.0), **extra})
    base = render(mesh, **kw)
    one = render(mesh, force=("table_3d",), **kw)
    assert any(t.lower().startswith("3d table") for t in base.stats["left_out"])
    if path == "float":
        assert one.stats["forced"] == []
        np.testing.assert_array_equal(one.pixels.view(np.uint32), base.pixels.view(np.uint32))
        return
    assert one.stats["forced"] == ["table_3d"]
    assert not any(t.lower().startswith("3d table") for t in one.stats["left_out"])
    assert base.stats["settings"]["path_setup"]["table"].endswith("16x16x1")
    assert one.stats["settings"]["path_setup"]["table"].endswith("16x16x16")
    assert np.count_nonzero(base.pixels[..., :3]) > 50
    assert np.abs(one.pixels.astype(np.float64) - base.pixels).max() <= 1 / 255 + 1e-7
    assert one.stats["counts"] == base.stats["counts"]


@pytest.mark.parametrize("rc_name, want", [("cellproj_geforce3.rc", frozenset()),
                                           ("cellproj_modulate_geforce3.rc", {"COL0"})])
def test_geforce3_stage_declares_the_colours_its_combiners_read(rc_name, want):
    # out.rgb = tex3.rgb (the slides' setup) reads no interpolated colour; the modulated
    # variant reads col0: the context then interpolates neither COL1 nor FOGC for them.
    from gpuemu import programs, rc, ts
    from celproj.projection.paths.geforce3 import NvCellShader

    shader = NvCellShader(ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts")),
                          rc.assemble(programs.read("weiler2002/" + rc_name)))
    assert shader.attributes_read == want


@pytest.mark.parametrize("path", ["geforce3", "radeon8500"])
def test_a_perspective_camera_is_refused_naming_the_ray_caster(tet, path):
    # The slides' vertex program takes one view direction (c[12]) for every ray, so a
    # perspective camera would render wrong without a word: the hardware paths refuse it
    # (the float path renders it with cellproj_perspective.vp: test_perspective.py).
    from celproj.raycast.caster import perspective_camera
    cam = perspective_camera(tet.bounds, 8, 8, 30.0, 20.0, fov_y=40.0)
    with pytest.raises(RenderError, match=r"orthographic only.*--path raycast"):
        render(tet, camera=cam, path=path)
    with pytest.raises(RenderError, match="perspective"):
        Renderer(tet).render(camera=cam, path=path, size=(8, 8))


def test_a_perspective_camera_renders_on_the_ray_caster(tet):
    from celproj.raycast.caster import perspective_camera
    cam = perspective_camera(tet.bounds, 8, 8, 30.0, 20.0, fov_y=40.0)
    res = render(tet, camera=cam, path="raycast")
    assert res.stats["settings"]["path"] == "raycast" and res.image.shape == (8, 8, 4)


@pytest.fixture(scope="module")
def on_centres():
    """box(4) seen along -z with every grid vertex on a pixel centre (32x32): edge-on faces
    and shared edges through whole rows and columns of pixel centres, and its float64
    reference image."""
    from celproj.reports.stability import _reference, stability_cases
    case = {c.name: c for c in stability_cases(32)}["vertices_on_pixel_centres"]
    return case, _reference(case, 1e-7)[0], Renderer(case.mesh)


@pytest.mark.parametrize("path, bound", [("geforce3", 0.02), ("radeon8500", 0.02),
                                         ("float", 1e-4)])
def test_the_edge_fix_is_the_default_and_off_is_the_slides_artifact(on_centres, path, bound):
    # Before, the default was the slides' method: rays through shared edges lost the cell's
    # segment (columns of pixels, errors up to 0.97 on the float path too).
    case, ref, r = on_centres
    kw = dict(path=path, camera=case.camera, tf=case.tf, size=(32, 32), progress=False)
    default = r.render(**kw)
    assert default.stats["settings"]["edge_fix"] == "on"
    err = np.abs(default.pixels.astype(np.float64) - ref).max(axis=2)
    assert err.max() <= bound
    off = r.render(edge_fix="off", **kw)
    assert off.stats["settings"]["edge_fix"] == "off"
    err_off = np.abs(off.pixels.astype(np.float64) - ref).max(axis=2)
    lost = err_off > 0.5
    assert lost.sum() >= 100 and np.unique(np.nonzero(lost)[1]).size >= 8


def test_the_ray_caster_takes_no_edge_fix_by_default(tet):
    assert render(tet, path="raycast", size=(8, 8)).stats["settings"]["path"] == "raycast"
    with pytest.raises(RenderError, match="does not use edge-fix"):
        render(tet, path="raycast", size=(8, 8), edge_fix="on")


def test_a_model_program_the_default_edge_fix_cannot_rewrite_renders_without_it(tet):
    # A model of its own whose program has no routing instruction: the fix was not asked
    # for, so the model renders as before (with a warning and a note); asked for, an error.
    from celproj.projection import models
    from celproj.projection.models import ADD, ModelSetup
    from celproj.optics.optical import EmissionOnly

    text = "!!VP1.0\nDP4 o[HPOS].x, c[0], v[OPOS];\nDP4 o[HPOS].y, c[1], v[OPOS];\n" \
           "DP4 o[HPOS].z, c[2], v[OPOS];\nDP4 o[HPOS].w, c[3], v[OPOS];\n" \
           "MOV o[TEX0], v[TEX0];\nMOV o[COL0], v[COL0];\nEND\n"

    def own(req):
        return ModelSetup(name="own", optical=EmissionOnly(), tf=req.transfer_function(),
                          vertex_program_text=text, blend=ADD, sort=False)

    models.register("own-program-test", own)
    try:
        with pytest.warns(UserWarning, match="the edge fix is off .the default could not apply "
                                             "it.*routing instruction"):
            res = render(tet, size=(8, 8), model="own-program-test", path="float")
        assert res.stats["settings"]["edge_fix"] == "off"
        assert any(n.startswith("the edge fix is off") for n in res.stats["notes"])
        with pytest.raises(RenderError, match="--edge-fix: .*routing instruction"):
            render(tet, size=(8, 8), model="own-program-test", path="float", edge_fix="on")
    finally:
        models._REGISTRY.pop("own-program-test", None)
