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
    np.testing.assert_allclose(a.color(0.0), [0.5, 0, 0.5])
    b = from_paraview_json(p, "B", extinction_scale=4.0)
    np.testing.assert_allclose(b.extinction(5.0), 0.25 * 4.0)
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
