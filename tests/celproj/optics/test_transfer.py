import json

import numpy as np
import pytest

from celproj.optics.transfer import (PRESETS, TransferFunction, from_paraview_json,
                                     opacity_to_extinction, preset)
from celproj.errors import TransferFunctionError


def tf3():
    return TransferFunction([0, 0.5, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 2, 4])


def test_piecewise_linear_and_clamped():
    tf = tf3()
    np.testing.assert_allclose(tf.color(0.25), [0.5, 0.5, 0])
    np.testing.assert_allclose(tf.extinction([0.75, -1, 2]), [3, 0, 4])
    rgb, tau = tf(np.zeros((2, 3)))
    assert rgb.shape == (2, 3, 3) and tau.shape == (2, 3)
    np.testing.assert_allclose(tf.rgba(0.5, unit_length=0.5)[3], 1 - np.exp(-1.0))


@pytest.mark.parametrize("kw,msg", [
    (dict(s=[0, 0, 1]), "increase strictly"),
    (dict(rgb=[[0, 0, 0], [0, 0, 2], [0, 0, 0]]), r"colours must lie in \[0, 1\]"),
    (dict(tau=[0, -1, 0]), "extinction must be >= 0"),
    (dict(tau=[0, 1]), "one colour and one extinction per control point"),
    (dict(s=[0, np.nan, 1]), "must be finite"),
    (dict(s=[], rgb=np.zeros((0, 3)), tau=[]), "at least one control point"),
])
def test_errors(kw, msg):
    args = dict(s=[0, 0.5, 1], rgb=np.zeros((3, 3)), tau=[0, 1, 2])
    args.update(kw)
    with pytest.raises(TransferFunctionError, match=msg):
        TransferFunction(**args)


def test_key_equality_and_variants():
    a, b = tf3(), tf3()
    assert a == b and hash(a) == hash(b) and a.key == b.key
    c = a.scaled(10.0, unit="cm")
    assert c != a and c.extinction_unit == "cm"
    np.testing.assert_allclose(c.tau, [0, 20, 40])
    r = a.rescaled(10, 20)
    np.testing.assert_allclose(r.s, [10, 15, 20])
    w = a.with_extinction([0, 1], [1, 1])
    np.testing.assert_allclose(w.extinction([0.1, 0.9]), 1.0)
    np.testing.assert_allclose(w.color(0.25), [0.5, 0.5, 0])


def test_opacity_to_extinction():
    tau = opacity_to_extinction(0.3, 2.0)
    assert 1 - np.exp(-tau * 2.0) == pytest.approx(0.3)


def test_paraview_json(tmp_path):
    presets = [{"Name": "A", "ColorSpace": "Diverging", "RGBPoints": [-1, 0, 0, 1, 1, 1, 0, 0]},
               {"Name": "B", "RGBPoints": [0, 0, 0, 0, 10, 1, 1, 1], "Points": [0, 0, 0.5, 0, 10, 0.5, 0.5, 0]}]
    p = tmp_path / "cm.json"
    p.write_text(json.dumps(presets))
    a = from_paraview_json(p)
    assert a.name == "A" and a.color_space == "Diverging" and a.domain == (-1.0, 1.0)
    # interpolated in Moreland's diverging space: blue and red are saturated with hues far
    # apart, so the middle is the white of M = max(M_blue, M_red, 88) = M_red = 117 (L* > 100:
    # white)
    np.testing.assert_allclose(a.color(0.0), [1, 1, 1], atol=1e-9)
    b = from_paraview_json(p, "B", extinction_scale=4.0)
    np.testing.assert_allclose(b.extinction(5.0), 0.25 * 4.0)
    # VTK's meaning: extinction = opacity / ScalarOpacityUnitDistance
    c = from_paraview_json(p, "B", unit_distance=2.5)
    np.testing.assert_allclose(c.extinction(5.0), 0.25 / 2.5)
    assert "2.5" in c.extinction_unit
    np.testing.assert_allclose(from_paraview_json(p, "B").extinction(5.0), 0.25)   # VTK's 1
    np.testing.assert_allclose(b.color(2.5), [0.25] * 3)
    assert from_paraview_json(json.dumps(presets[1])).name == "B"
    with pytest.raises(TransferFunctionError, match="no preset named 'C'"):
        from_paraview_json(p, "C")
    with pytest.raises(TransferFunctionError, match="invalid JSON"):
        from_paraview_json("[{", None)
    with pytest.raises(TransferFunctionError, match="groups of 4"):
        from_paraview_json(json.dumps({"RGBPoints": [0, 1, 2]}))


def test_presets():
    for name in PRESETS:
        tf = preset(name, (2.0, 5.0), extinction=3.0)
        assert tf.domain == (2.0, 5.0)
        np.testing.assert_allclose(tf.extinction([2, 5]), 3.0)
    g = preset("grayscale", ramp=True, extinction=2.0)
    np.testing.assert_allclose(g.color(0.3), [0.3] * 3)
    np.testing.assert_allclose(g.extinction(0.25), 0.5)
    cw = preset("Cool to Warm")
    np.testing.assert_allclose(cw.color(0.5), [0.865] * 3)
    with pytest.raises(TransferFunctionError, match="unknown preset"):
        preset("nope")


def test_from_opacity_is_opacity_over_unit_distance():
    from celproj.optics.transfer import from_opacity
    tf = from_opacity([0, 1], [[1, 0, 0], [0, 0, 1]], [0.2, 0.8], unit_distance=0.5)
    np.testing.assert_allclose(tf.extinction([0, 0.5, 1]), [0.4, 1.0, 1.6])
    with pytest.raises(TransferFunctionError, match="unit distance"):
        from_opacity([0, 1], [[1, 0, 0], [0, 0, 1]], [0.2, 0.8], unit_distance=0)
    with pytest.raises(TransferFunctionError, match="opacities"):
        from_opacity([0, 1], [[1, 0, 0], [0, 0, 1]], [0.2, 1.8])


def test_opacity_midpoint_and_sharpness_as_vtk_piecewise_function():
    from celproj.optics.transfer import piecewise_value
    # midpoint 0.25, sharpness 0: linear to the half value at a quarter, then linear
    pts = [[0, 0.0, 0.25, 0.0], [4, 1.0, 0.5, 0.0]]
    np.testing.assert_allclose(piecewise_value(pts, [0, 0.5, 1, 2.5, 4, 5]),
                               [0, 0.25, 0.5, 0.75, 1, 1])
    # sharpness s: t' = 0.5 (2t)^(1 + 10 s) below the midpoint, then the Hermite basis with
    # end slopes (1 - s)(v2 - v1): at t = 1/4, s = 0.5: t' = 0.5 * 0.5^6
    t = 0.5 * 0.5 ** 6
    h2, h3, h4 = -2 * t ** 3 + 3 * t ** 2, t ** 3 - 2 * t ** 2 + t, t ** 3 - t ** 2
    want = h2 * 1.0 + (h3 + h4) * 0.5
    got = piecewise_value([[0, 0.0, 0.5, 0.5], [1, 1.0, 0.5, 0.0]], [0.25])
    np.testing.assert_allclose(got, [want], rtol=1e-12)
    tf = from_paraview_json(json.dumps({"RGBPoints": [0, 0, 0, 0, 4, 1, 1, 1],
                                        "Points": [0, 0, 0.25, 0, 4, 1, 0.5, 0]}))
    np.testing.assert_allclose(tf.extinction([1.0, 2.5]), [0.5, 0.75])


def test_piecewise_function_matches_vtk_when_installed():
    vtk = pytest.importorskip("vtkmodules.vtkCommonDataModel")
    from celproj.optics.transfer import piecewise_value
    pts = np.array([[0, 0.1, 0.3, 0.0], [1, 0.9, 0.7, 0.4], [2, 0.2, 0.5, 1.0],
                    [3, 0.6, 0.5, 0.7], [4, 0.3, 0.5, 0]])
    f = vtk.vtkPiecewiseFunction()
    for p in pts:
        f.AddPoint(*p)
    x = np.linspace(-0.5, 4.5, 401)
    np.testing.assert_allclose(piecewise_value(pts, x), [f.GetValue(v) for v in x], atol=1e-12)


def test_every_matplotlib_colormap_is_a_preset():
    from matplotlib import colormaps
    from celproj.optics.transfer import preset_names
    names = preset_names()
    assert {"plasma", "turbo", "magma", "coolwarm", "plasma_r"} <= set(names)
    for name in ("plasma", "turbo", "RdBu_r", "tab10"):
        cm = colormaps[name]
        tf = preset(name, (2.0, 4.0))
        u = (np.arange(cm.N) + 0.5) / cm.N          # the table's entries at their centres
        np.testing.assert_allclose(tf.color(2.0 + 2.0 * u), cm(u)[:, :3], atol=1e-12)
    assert preset("PLASMA").name == "plasma"
    with pytest.raises(TransferFunctionError, match="matplotlib"):
        preset("no-such-map")


def test_a_render_rescales_named_and_json_maps_to_the_data_or_given_range():
    from celproj.mesh.generators import box
    from celproj.optics.transfer import default_unit_distance, load_tf
    m = box(2, field="linear", bounds=((0, 0, 0), (2, 2, 1)))      # 40 cells, scalar 0..1
    js = json.dumps({"Name": "J", "RGBPoints": [0, 0, 0, 0, 10, 1, 1, 1],
                     "Points": [0, 0.0, 0.5, 0, 10, 0.6, 0.5, 0]})
    tf = load_tf(js, m)
    lo, hi = m.scalar_range
    assert tf.domain == (lo, hi)
    u = default_unit_distance(m)
    assert u == pytest.approx(3.0 / 40 ** (1 / 3))    # ParaView's: diagonal / cbrt(cells)
    np.testing.assert_allclose(tf.extinction(hi), 0.6 / u)
    tf = load_tf(js, m, scalar_range=(-1, 3), unit_distance=0.2)
    assert tf.domain == (-1.0, 3.0)
    np.testing.assert_allclose(tf.extinction(1.0), 0.3 / 0.2)
    assert load_tf("plasma", m, scalar_range=(5, 6)).domain == (5.0, 6.0)
    tf = load_tf("viridis", m, unit_distance=0.5)
    np.testing.assert_allclose(tf.extinction([lo, hi]), [0.0, 2.0])     # the ramp 0..1 / u
    from celproj.errors import RenderError
    with pytest.raises(RenderError, match="scalar range"):
        load_tf("plasma", m, scalar_range=(3, 1))
    with pytest.raises(RenderError, match="unit distance"):
        load_tf(tf, m, unit_distance=1.0)
