import json

import numpy as np
import pytest

from celproj.projection.camera import Camera, look_rotation, ortho


def test_ortho_matches_the_gl_formula():
    m = ortho(-2, 4, -1, 3, 0.5, 10)
    # glOrtho maps (l, b, -n) to (-1, -1, -1) and (r, t, -f) to (1, 1, 1)
    np.testing.assert_allclose(m @ [-2, -1, -0.5, 1], [-1, -1, -1, 1])
    np.testing.assert_allclose(m @ [4, 3, -10, 1], [1, 1, 1, 1])


@pytest.mark.parametrize("az,el", [(0, 0), (30, 20), (-120, 75), (45, 90), (10, -90)])
def test_look_rotation_is_orthonormal_and_points_back_at_the_viewer(az, el):
    r = look_rotation(az, el)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    azr, elr = np.radians(az), np.radians(el)
    back = [np.sin(azr) * np.cos(elr), -np.cos(azr) * np.cos(elr), np.sin(elr)]
    np.testing.assert_allclose(r[2], back, atol=1e-12)


def test_orbit_fits_the_bounding_sphere_inside_the_view_volume():
    b = np.array([[-1, 2, 0], [3, 4, 5.0]])
    cam = Camera.orbit(b, 200, 100, azimuth=37, elevation=-12)
    corners = np.array([[x, y, z, 1] for x in b[:, 0] for y in b[:, 1] for z in b[:, 2]])
    ndc = corners @ cam.mvp.T
    assert np.all(np.abs(ndc[:, :3]) <= 1.0)
    assert np.all(ndc[:, 3] == 1.0)


def test_camera_round_trips_through_json(tmp_path):
    cam = Camera.orbit(((0, 0, 0), (1, 1, 1)), 64, 48, 10, 20, 1.5)
    p = tmp_path / "cam.json"
    p.write_text(json.dumps({"camera": cam.to_dict()}))
    back = Camera.load(p)
    np.testing.assert_array_equal(back.modelview, cam.modelview)
    np.testing.assert_array_equal(back.projection, cam.projection)
    assert back.viewport == (0, 0, 64, 48)


def test_perspective_cameras_load_and_say_so_malformed_ones_are_rejected():
    # glFrustum(-1, 1, -1, 1, 1, 3): a perspective camera file (the ray caster renders it;
    # the orthographic-only renderers refuse it, tests/celproj/projection/test_renderer.py).
    persp = np.zeros((4, 4))
    persp[0, 0] = persp[1, 1] = 1.0
    persp[2, 2], persp[2, 3], persp[3, 2] = -2.0, -3.0, -1.0
    cam = Camera.from_dict({"modelview": np.eye(4).tolist(), "projection": persp.tolist(),
                            "viewport": [0, 0, 1, 1]})
    assert cam.is_perspective
    assert not Camera.orbit(((0, 0, 0), (1, 1, 1)), 8, 8).is_perspective
    flat = np.zeros((4, 4))
    flat[3, 2] = -1
    with pytest.raises(ValueError, match="invertible"):
        Camera.from_dict({"modelview": np.eye(4).tolist(), "projection": flat.tolist(),
                          "viewport": [0, 0, 1, 1]})
    with pytest.raises(ValueError, match="modelview"):
        Camera.from_dict({"projection": np.eye(4).tolist()})
