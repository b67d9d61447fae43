"""celproj.render with what a ParaView or VTK user brings: VTK's cameras, opacity unit
distance, named colour maps."""
import json

import numpy as np
import pytest

from celproj.mesh.generators import box
from celproj.projection.camera import ViewCamera
from celproj.projection.renderer import render


@pytest.fixture(scope="module")
def slab():
    # a box 2 x 3 x 1 with a constant field: every ray along y crosses 3 units of it
    return box(2, field=lambda x, y, z: np.full_like(x, 0.7), bounds=((0, 0, 0), (2, 3, 1)))


C = (0.9, 0.6, 0.3)
PRESET = json.dumps({"Name": "flat", "ColorSpace": "Diverging",
                     "RGBPoints": [0, *C, 1, *C], "Points": [0, 0.4, 0.5, 0, 1, 0.4, 0.5, 0]})


@pytest.mark.parametrize("path, tol", [("reference", 1e-6), ("float", 6e-4),
                                       ("geforce3", 4 / 255)])
def test_a_paraview_preset_with_unit_distance_integrates_as_vtk_does(slab, path, tol):
    # VTK: extinction = opacity / ScalarOpacityUnitDistance, colour emitted in proportion to
    # it; a constant field over a length L gives colour C (1 - exp(-a L / u)), opacity
    # 1 - exp(-a L / u) (here a = 0.4, u = 2.5, L = 3).
    u, a, L = 2.5, 0.4, 3.0
    cam = ViewCamera(position=(1, -10, 0.5), focal_point=(1, 1.5, 0.5), view_up=(0, 0, 1),
                     parallel_projection=True, parallel_scale=1.0)
    res = render(slab, size=(16, 16), path=path, tf=PRESET, unit_distance=u, camera=cam,
                 progress=False)
    alpha = 1 - np.exp(-a * L / u)
    img = res.image          # parallel scale 1: the slab (2 x 1) covers x in [-1, 1], z in +-0.5
    centre = img[6:10, 4:12]
    np.testing.assert_allclose(centre[..., 3], alpha, atol=tol)
    np.testing.assert_allclose(centre[..., :3], np.broadcast_to(np.multiply(C, alpha), centre[..., :3].shape),
                               atol=tol)
    assert np.all(img[:3, :, 3] == 0)           # above the slab: nothing
    s = res.stats["settings"]
    assert "2.5 mesh units" in s["extinction_unit"] and s["tf_range"] == pytest.approx([0.2, 1.2])


def test_the_json_map_default_unit_distance_is_paraviews(slab):
    from celproj.optics.transfer import default_unit_distance
    u = default_unit_distance(slab)
    assert u == pytest.approx(np.sqrt(14.0) / slab.n_cells ** (1 / 3))
    cam = ViewCamera(position=(1, -10, 0.5), focal_point=(1, 1.5, 0.5), view_up=(0, 0, 1),
                     parallel_projection=True, parallel_scale=1.0)
    res = render(slab, size=(8, 8), path="reference", tf=PRESET, camera=cam, progress=False)
    np.testing.assert_allclose(res.image[4, 4, 3], 1 - np.exp(-0.4 * 3.0 / u), atol=1e-6)


def test_a_view_camera_renders_on_the_ray_caster_in_perspective(slab):
    cam = ViewCamera(position=(1, -6, 0.5), focal_point=(1, 1.5, 0.5), view_up=(0, 0, 1),
                     view_angle=30)
    res = render(slab, size=(12, 12), path="raycast", tf=PRESET, unit_distance=2.5,
                 camera=cam, progress=False)
    assert res.camera.is_perspective and res.camera.view is not None
    # the central ray runs along y through the whole slab: the closed form again
    np.testing.assert_allclose(res.image[5:7, 5:7, 3], 1 - np.exp(-0.4 * 3.0 / 2.5),
                               atol=4 / 255)
