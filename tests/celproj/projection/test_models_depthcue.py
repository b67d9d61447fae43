"""Intensity depth cueing (celproj.projection.models.depthcue): the vertex program's weight and renders of
one tetrahedron with a constant field against float64 (entry depth and length per pixel)."""
import numpy as np
import pytest

import celproj
from celproj.mesh import generators
from celproj.projection.models import ModelRequest, model_setup
from celproj.projection.models.depthcue import depthcue_parameters
from celproj.optics.transfer import TransferFunction
from gpuemu import programs, vp
from tests.celproj.projection.test_models_iso import rays, tet_interval

COLOR = np.array([0.9, 0.6, 0.3])
TAU = 0.5
BOUNDS = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])


def expected_weight(points, towards, far_weight):
    """Written from the model's definition: 1 at the bounding sphere's nearest point,
    far_weight at its farthest, linear in depth, clamped."""
    c = BOUNDS.mean(axis=0)
    R = 0.5 * np.linalg.norm(BOUNDS[1] - BOUNDS[0])
    depth_from_nearest = R - (points - c) @ towards          # 0 .. 2R
    return np.clip(1.0 - (1.0 - far_weight) * depth_from_nearest / (2 * R), 0, 1)


@pytest.mark.parametrize("far_weight", [0.25, 0.0, 1.0])
def test_vertex_program_weight(far_weight):
    prog = vp.assemble(programs.read("weiler2002/cellproj_depthcue.vp"), "cellproj_depthcue.vp")
    rng = np.random.default_rng(4)
    m = 200
    pts = rng.uniform(-0.3, 1.3, (m, 3))                 # some beyond the sphere: clamped
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    params = np.zeros((96, 4), np.float32)
    params[0:4] = np.eye(4)
    params[8] = (1000, 1, 0, 0)
    params[11] = (-1, -1, 1, 0)
    params[12, :3] = e
    for k, v in depthcue_parameters(BOUNDS, far_weight).items():
        params[k] = v
    opos = np.zeros((m, 4))
    opos[:, :3] = pts
    opos[:, 3] = 0.37                                    # the plane offset: must not matter
    out = prog.run({"OPOS": opos, "TEX0": np.tile([0.0, 0.0, 0.0, 1.0], (m, 1))}, params,
                   outputs=["COL0"])["COL0"].astype(np.float64)
    w = expected_weight(pts, e, far_weight)
    # the program's o[COL0] is unclamped; GL clamps colours at the vertex
    np.testing.assert_allclose(np.clip(out, 0, 1), np.repeat(w[:, None], 4, 1), atol=2e-6)


def constant_tet():
    m = generators.single_tetrahedron((0.5, 0.5, 0.5, 0.5))
    tf = TransferFunction([0.0, 1.0], [COLOR, COLOR], [TAU, TAU])
    return m, tf


@pytest.mark.parametrize("path,atol", [("float", 2e-5), ("geforce3", 0.03), ("radeon8500", 0.03)])
def test_single_tet_emission_times_entry_weight(path, atol):
    mesh, tf = constant_tet()
    r = celproj.render(mesh, size=(48, 48), path=path, model="depthcue", tf=tf, view=(140, 40),
                       zoom=2.0, model_options={"far_weight": 0.0})
    px = r.pixels.astype(np.float64)
    assert np.all(np.isfinite(px)) and px.min() >= 0 and px.max() <= 1
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    o, d = rays(r.camera, 48, 48)
    lo, hi = tet_interval(P, o, d)
    hit = hi > lo
    inside = (lambda a, b: b > a)(*tet_interval(P, o, d, -2e-3))
    outside = ~(lambda a, b: b > a)(*tet_interval(P, o, d, 2e-3))
    L = np.where(hit, hi - lo, 0.0)
    entry = o + np.where(hit, lo, 0.0)[:, None] * d
    w = expected_weight(entry, -d, 0.0)
    want = (w * L)[:, None] * COLOR * TAU                  # associated emission c tau l, weighted
    got = px.reshape(-1, 4)[:, :3]
    assert inside.sum() > 200
    err = np.abs(got - want)
    assert err[inside].max() <= atol
    assert np.all(got[outside] == 0)
    # the weight really varies over the image (the test would pass with w = 1 otherwise)
    assert w[inside].max() - w[inside].min() > 0.05


def test_bad_options():
    with pytest.raises(ValueError, match=r"far_weight must be in \[0, 1\]"):
        model_setup("depthcue", ModelRequest(bounds=BOUNDS, options={"far_weight": 1.5}))
    with pytest.raises(ValueError, match="needs the mesh's bounds"):
        model_setup("depthcue", ModelRequest(tf=constant_tet()[1]))
    with pytest.raises(ValueError, match="unknown depth cue options: gamma"):
        model_setup("depthcue", ModelRequest(bounds=BOUNDS, options={"gamma": 2}))
    s = model_setup("depthcue", ModelRequest(bounds=BOUNDS, tf=constant_tet()[1]))
    assert not s.sort and s.blend.src == s.blend.dst and s.table == "3d"


def test_depthcue_program_engines_bit_identical():
    from tests.celproj.projection.test_models_iso import _random_params, _random_vertex_inputs
    prog = vp.assemble(programs.read("weiler2002/cellproj_depthcue.vp"))
    rng = np.random.default_rng(9)
    ins, params = _random_vertex_inputs(rng, 300), _random_params(rng)
    a = prog.run(ins, params, engine="numpy")
    b = prog.run(ins, params, engine="numba")
    for k in a:
        np.testing.assert_array_equal(a[k].view(np.uint32), b[k].view(np.uint32))


def test_radeon_shader_uses_the_centred_length_axis_when_asked():
    from celproj.projection.paths import TableResources, get_path
    from gpuemu import Context
    mesh, tf = constant_tet()
    s = model_setup("depthcue", ModelRequest(bounds=BOUNDS, tf=tf))
    for centred in (False, True):
        res = TableResources((0.0, 1.0), 8, 8, 1.0, 8, "float", edge_fix=centred,
                             centred_length=centred)
        # the model describes its fragment stage as data; the path builds it
        assert s.shader is None and s.stage is not None
        cfg = get_path("radeon8500").table_stage(Context(4, 4), s, res, s.stage)
        import re
        text = cfg.program.text
        assert bool(re.search(r"MAD\s+r5\.b, r3\.r, r4, r3\.b;", text)) == centred
        assert bool(re.search(r"MUL\s+r5\.b, r3\.r, r4;", text)) != centred
        assert ("texel-centred length axis" in cfg.info["fragment_shader"]) == centred
        assert cfg.info["fragment_shader"].startswith(
            "weiler2002/cellproj_modulate_radeon8500.afs")


def test_reference_path_measures_depth_as_the_model_does():
    # --path reference with the model's reference_options (depth from the bounding-sphere
    # centre, the entry point's weight) against the float path: the documented agreement
    # (docs/cell_projection_models.md: max 7.3e-4, mean 5.6e-6 on box(6) at 96x96; here the
    # brightest pixel is 0.6, not 0.22, and a few pixels at grazing faces reach 0.4 %)
    mesh = generators.box(3, jitter=0.2, seed=3)
    kw = dict(size=(32, 32), model="depthcue", view=(30, 20), edge_fix="on")
    flt = celproj.render(mesh, path="float", **kw)
    ref = celproj.render(mesh, path="reference", **kw)
    opts = ref.stats["settings"]["reference_options"]
    assert opts["depth_cue_sampling"] == "front"
    np.testing.assert_allclose(opts["depth_reference"], mesh.corners.mean(axis=0))
    err = np.abs(flt.pixels.astype(np.float64) - ref.pixels)
    assert flt.pixels.max() > 0.05                            # something to compare
    assert err.max() < 0.01 and np.quantile(err, 0.995) < 1e-3 and err.mean() < 5e-5
    # without the options the reference measures eye distance: far from the float path
    from celproj.reference import render_reference
    from celproj.optics.transfer import default_tf
    s = model_setup("depthcue", ModelRequest(bounds=mesh.bounds,
                                             default_tf=lambda: default_tf(mesh)))
    plain, _ = render_reference(mesh, ref.camera, s.tf, s.optical)
    assert np.abs(flt.pixels - plain).max() > 0.01
