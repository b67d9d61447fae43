"""ParaView's colour spaces (celproj.optics.colorspace) against published values."""
import numpy as np
import pytest

from celproj.optics.colorspace import (interpolate, lab_to_rgb, resample, rgb_to_lab,
                                       sampling_error)
from celproj.optics.transfer import from_paraview_json

COOL = (0.23137254902, 0.298039215686, 0.752941176471)     # ParaView's "Cool to Warm" ends
WARM = (0.705882352941, 0.0156862745098, 0.149019607843)


def test_lab_of_published_srgb_colours():
    # sRGB red is L*a*b* (53.24, 80.09, 67.20) with the D65 white; white is L* 100, a* = b* = 0
    np.testing.assert_allclose(rgb_to_lab([1.0, 0.0, 0.0]), [53.24, 80.09, 67.20], atol=0.05)
    np.testing.assert_allclose(rgb_to_lab([1.0, 1.0, 1.0]), [100.0, 0.0, 0.0], atol=0.02)
    # L* 50 is the sRGB grey 119/255 (0.4663)
    assert lab_to_rgb([50.0, 0.0, 0.0])[0] == pytest.approx(0.4663, abs=5e-4)
    rgb = np.array([[0.2, 0.5, 0.9], [0.9, 0.1, 0.05], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(lab_to_rgb(rgb_to_lab(rgb)), rgb, atol=1e-12)


def test_diverging_cool_to_warm_passes_moreland_s_white():
    # Moreland 2009, table of the cool-to-warm map: the middle is (221, 221, 221) / 255
    mid = interpolate(COOL, WARM, np.array([0.5]), "Diverging")[0]
    np.testing.assert_allclose(mid * 255, [221, 221, 221], atol=0.5)
    ends = interpolate(COOL, WARM, np.array([0.0, 1.0]), "Diverging")
    np.testing.assert_allclose(ends, [COOL, WARM], atol=1e-9)


def test_lab_midpoint_of_black_and_white_is_l50_grey():
    mid = interpolate((0, 0, 0), (1, 1, 1), np.array([0.5]), "Lab")[0]
    np.testing.assert_allclose(mid, [0.4663] * 3, atol=5e-4)


def test_hsv_goes_the_short_way_round_the_hue_circle():
    np.testing.assert_allclose(interpolate((1, 0, 0), (0, 1, 0), np.array([0.5]), "HSV")[0],
                               [1, 1, 0], atol=1e-12)            # through yellow
    np.testing.assert_allclose(interpolate((1, 0, 0), (0, 0, 1), np.array([0.5]), "HSV")[0],
                               [1, 0, 1], atol=1e-12)            # through magenta


@pytest.mark.parametrize("space", ["Lab", "Diverging", "HSV"])
def test_sampled_map_is_within_a_255th_of_the_curve(space):
    x = [0.0, 1.0, 3.0]
    rgb = [COOL, WARM, (0.1, 0.8, 0.2)]
    assert sampling_error(x, rgb, space, probes=4) < 1 / 255
    xs, cs = resample(x, rgb, space)
    assert np.all(np.diff(xs) > 0) and xs[0] == 0 and xs[-1] == 3


def test_paraview_json_is_interpolated_in_its_colour_space():
    text = ('{"Name": "cw", "ColorSpace": "Diverging", "RGBPoints": [-1, %r, %r, %r, 1, %r, %r, %r]}'
            % (*COOL, *WARM))
    tf = from_paraview_json(text)
    np.testing.assert_allclose(tf.color(0.0) * 255, [221, 221, 221], atol=0.5)
    with pytest.raises(Exception, match="ColorSpace"):
        from_paraview_json('{"RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1], "ColorSpace": "Munsell"}')


def test_colour_spaces_match_vtk_colour_transfer_function_when_installed():
    vtk = pytest.importorskip("vtkmodules.vtkRenderingCore")
    cols = [COOL, WARM, (0.1, 0.8, 0.2), (0.5, 0.5, 0.5), (0.9, 0.9, 0.1), (0, 0, 0), (1, 1, 1)]
    t = np.linspace(0, 1, 41)
    for space in ("Lab", "Diverging", "HSV"):
        f = vtk.vtkColorTransferFunction()
        getattr(f, "SetColorSpaceTo" + space)()
        for i, c in enumerate(cols):
            f.AddRGBPoint(i, *c)
        for i in range(len(cols) - 1):
            want = np.array([f.GetColor(i + u) for u in t])
            np.testing.assert_allclose(interpolate(cols[i], cols[i + 1], t, space), want,
                                       atol=5e-4, err_msg=space)
