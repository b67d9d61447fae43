"""Perspective cell projection on the float path (programs/weiler2002/cellproj_perspective.vp)
against the perspective reference and an independent float64 integration."""
import numpy as np
import pytest

from celproj.errors import RenderError
from celproj.mesh.generators import box, single_tetrahedron
from celproj.optics.transfer import TransferFunction
from celproj.projection.camera import ViewCamera
from celproj.projection.renderer import render
from tests.celproj.raycast64 import edge_distance_px, integrate

TF = TransferFunction([0, 0.5, 1], [[0.1, 0.2, 0.9], [0.9, 0.9, 0.2], [0.8, 0.1, 0.1]],
                      [0.5, 3.0, 1.0])
#: The float path's bound away from edges (tests/celproj/projection/test_renderer.py).
FLOAT_TOL = 6e-4


def _cam(mesh, position, angle=35.0):
    return ViewCamera(position, mesh.corners.mean(axis=0), (0, 0, 1), view_angle=angle)


def test_single_tetrahedron_constant_tf_in_perspective():
    mesh = single_tetrahedron()
    tf = TransferFunction([0, 1], [[0.9, 0.6, 0.3]] * 2, [2.0, 2.0])
    res = render(mesh, size=(32, 32), path="float", tf=tf, camera=_cam(mesh, (1.6, -1.9, 1.2), 40),
                 progress=False)
    want = integrate(mesh, res.camera, tf)           # GL row order, like res.pixels
    away = edge_distance_px(mesh, res.camera) > 1.0
    assert (want[..., 3] > 0.2).sum() > 50
    err = np.abs(res.pixels.astype(np.float64) - want)[away]
    assert err.max() < FLOAT_TOL, err.max()
    assert any("cellproj_perspective.vp" in n for n in res.stats["notes"])
    assert res.stats["settings"]["vertex_program"].endswith("cellproj_perspective.vp")


@pytest.mark.parametrize("position", [(2.2, -2.5, 1.9), (-1.4, 0.3, 2.4), (0.7, 0.1, -2.5)])
def test_box_in_perspective_against_the_reference(position):
    mesh = box(3, field="linear")
    cam = _cam(mesh, position)
    flt = render(mesh, size=(32, 32), path="float", tf=TF, camera=cam, progress=False)
    ref = render(mesh, size=(32, 32), path="reference", tf=TF, camera=cam, progress=False)
    assert flt.stats["settings"]["ordering"]["method"] == "mpvo"
    assert flt.stats["settings"]["ordering"]["exact"]
    err = np.abs(flt.pixels.astype(np.float64) - ref.pixels)
    away = edge_distance_px(mesh, flt.camera) > 1.0
    assert ref.pixels[..., 3].max() > 0.3
    assert err[away].max() < FLOAT_TOL, err[away].max()
    # near edges: the invalid-parameter band of the slides' trick (no edge fix in perspective)
    assert err.max() < 0.01 and err.mean() < 1e-4


def test_what_cannot_render_in_perspective_says_so():
    mesh = box(2, field="linear")
    cam = _cam(mesh, (2.2, -2.5, 1.9))
    with pytest.raises(RenderError, match="edge-fix"):
        render(mesh, size=(8, 8), path="float", camera=cam, edge_fix="on", progress=False)
    with pytest.raises(RenderError, match="orthographic only"):
        render(mesh, size=(8, 8), path="float", model="iso", iso=[0.5], camera=cam,
               progress=False)
    with pytest.raises(RenderError, match="path 'float'"):
        render(mesh, size=(8, 8), path="geforce3", camera=cam, progress=False)


# -- the radeon9700 path: cellproj_perspective.vp + cellproj_perspective_r300.fp ---------------
#: The hardware paths' bound (tests/celproj/projection/test_renderer.py): RGBA8 table texels,
#: the RGBA8 framebuffer's rounding after every blend, the table's resolution.
HW_TOL = 4.0 / 255.0


def test_radeon9700_single_tetrahedron_constant_tf():
    mesh = single_tetrahedron()
    tf = TransferFunction([0, 1], [[0.9, 0.6, 0.3]] * 2, [2.0, 2.0])
    res = render(mesh, size=(32, 32), path="radeon9700", tf=tf,
                 camera=_cam(mesh, (1.6, -1.9, 1.2), 40), progress=False)
    want = integrate(mesh, res.camera, tf)
    away = edge_distance_px(mesh, res.camera) > 1.0
    assert (want[..., 3] > 0.2).sum() > 50
    err = np.abs(res.pixels.astype(np.float64) - want)[away]
    assert err.max() < HW_TOL, err.max()
    setup = res.stats["settings"]["path_setup"]
    assert setup["fragment_program"].endswith("cellproj_perspective_r300.fp")


@pytest.mark.parametrize("position", [(2.2, -2.5, 1.9), (-1.4, 0.3, 2.4)])
def test_radeon9700_box_against_the_reference(position):
    mesh = box(3, field="linear")
    cam = _cam(mesh, position)
    hw = render(mesh, size=(32, 32), path="radeon9700", tf=TF, camera=cam, progress=False)
    ref = render(mesh, size=(32, 32), path="reference", tf=TF, camera=cam, progress=False)
    inside = ref.pixels[..., 3] > 0.05
    assert inside.sum() > 150
    err = np.abs(hw.pixels.astype(np.float64) - ref.pixels)[inside]
    # every pixel of this box is within a pixel of a projected edge: the bound of the
    # orthographic hardware paths over all of them (the GeForce3 path, parallel, measures
    # 0.012 max and 0.0021 mean on this box)
    assert err.max() < HW_TOL and err.mean() < 3e-3, (err.max(), err.mean())


def test_radeon9700_is_for_perspective_cameras_and_3d_table_models():
    mesh = box(2, field="linear")
    with pytest.raises(RenderError, match="renders perspective cameras"):
        render(mesh, size=(8, 8), path="radeon9700", progress=False)
    with pytest.raises(RenderError, match="3D table"):
        render(mesh, size=(8, 8), path="radeon9700", model="mip",
               camera=_cam(mesh, (2.2, -2.5, 1.9)), progress=False)
