"""The reference renderer in perspective, against independent float64 ray integrations.

Ground truth as for the orthographic tests: tests/celproj/raycast64.py, here with its
perspective rays (each pixel's own direction, from the near-plane point towards the pixel's
far-plane point), and for a single tetrahedron the closed form 1 - exp(-tau l) of the
thickness l along each ray (slab method in the test)."""
import numpy as np
import pytest

from celproj.mesh.generators import box, single_tetrahedron
from celproj.optics.transfer import TransferFunction
from celproj.projection.camera import ViewCamera
from celproj.reference import pixel_ray_field, render_reference
from tests.celproj.raycast64 import edge_distance_px, integrate, pixel_rays


def _cam(mesh, w, h, position, angle=35.0):
    c = mesh.corners.mean(axis=0)
    return ViewCamera(position, c, (0, 0, 1), view_angle=angle).to_camera(w, h, mesh.bounds)


def test_perspective_rays_come_from_the_eye():
    mesh = single_tetrahedron()
    eye = np.array([2.0, -3.0, 1.5])
    cam = _cam(mesh, 9, 7, eye)
    o, d, L = pixel_ray_field(cam)
    # every ray is on the line from the eye through its near-plane point
    np.testing.assert_allclose(np.cross(o - eye, d), 0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1, atol=1e-14)
    near, far = cam.view.clipping_range
    # the near point of the central ray is at the near distance, the far one at far
    v = -cam.view.view_plane_normal
    cos = d @ v
    np.testing.assert_allclose((o - eye) @ v, near, rtol=1e-12)
    np.testing.assert_allclose(L * cos, far - near, rtol=1e-12)


def test_single_tetrahedron_in_perspective_is_one_minus_exp_of_thickness():
    mesh = single_tetrahedron()
    tau, col = 2.0, np.array([0.9, 0.6, 0.3])
    tf = TransferFunction([0, 1], [col, col], [tau, tau])
    cam = _cam(mesh, 24, 20, (1.6, -1.9, 1.2), angle=40.0)
    img, st = render_reference(mesh, cam, tf)
    o, d = pixel_rays(cam)                          # the test's own rays
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    # slab method: the tetrahedron x, y, z >= 0, x + y + z <= 1
    planes = [(np.array([-1.0, 0, 0]), 0.0), (np.array([0, -1.0, 0]), 0.0),
              (np.array([0, 0, -1.0]), 0.0), (np.array([1.0, 1, 1]) / np.sqrt(3), 1 / np.sqrt(3))]
    lo = np.full(len(o), -np.inf)
    hi = np.full(len(o), np.inf)
    for n, a in planes:
        nd = d @ n
        t = (a - o @ n) / nd
        lo = np.where(nd < 0, np.maximum(lo, t), lo)
        hi = np.where(nd > 0, np.minimum(hi, t), hi)
    thick = np.clip(hi - lo, 0, None).reshape(img.shape[:2])
    alpha = 1 - np.exp(-tau * thick)
    assert (thick > 0.3).sum() > 20                  # the tetrahedron covers many pixels
    away = edge_distance_px(mesh, cam) > 0.5         # silhouette pixel centres: either side
    np.testing.assert_allclose(img[..., 3][away], alpha[away], atol=1e-6)
    np.testing.assert_allclose(img[..., :3][away], (alpha[..., None] * col)[away], atol=1e-6)
    assert st["max_error_bound"] <= 1e-6


@pytest.mark.parametrize("position", [(2.2, -2.5, 1.9), (-1.5, 0.4, 2.6)])
def test_box_in_perspective_matches_an_independent_integration(position):
    mesh = box(3, field="linear")
    tf = TransferFunction([0, 0.5, 1], [[0.1, 0.2, 0.9], [0.9, 0.9, 0.2], [0.8, 0.1, 0.1]],
                          [0.5, 3.0, 1.0])
    cam = _cam(mesh, 20, 20, position)
    img, st = render_reference(mesh, cam, tf, tol=1e-7)
    want = integrate(mesh, cam, tf)
    away = edge_distance_px(mesh, cam) > 0.5
    assert away.sum() > 100
    err = np.abs(img - want)[away]
    assert err.max() < 1e-6, err.max()
    assert st["rays_hit"] > 100


def test_perspective_reference_through_the_renderer_and_its_stats():
    from celproj.projection.renderer import render
    mesh = box(2, field="linear")
    cam = ViewCamera((2.5, -2.0, 1.8), (0.5, 0.5, 0.5), (0, 0, 1), view_angle=40)
    res = render(mesh, size=(10, 10), path="reference", camera=cam, progress=False)
    assert res.camera.is_perspective and res.image[..., 3].max() > 0.1
