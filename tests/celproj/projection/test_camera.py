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


# -- VTK's camera (ViewCamera) against VTK's documented formulas -----------------------------
# vtkCamera (VTK's class documentation and vtkPerspectiveTransform::SetupCamera): the view
# transform's rows are right = normalize(view_up x n), up = n x right, n = normalize(position -
# focal point), then the translation by -position. Azimuth rotates the position about the view
# up through the focal point, Elevation about the negated right axis (the view up is kept),
# Roll rotates the view up about the direction of projection, Yaw / Pitch rotate the focal
# point about the view up / the right axis through the position, Zoom divides the parallel
# scale or the view angle, Dolly divides the distance. ResetCamera: focal point at the centre,
# distance radius / sin(angle / 2), parallel scale radius (divided by the aspect when higher
# than wide). Rotations here are quaternion products, not the module's Rodrigues matrix.

from celproj.projection.camera import ViewCamera, load_camera  # noqa: E402


def _qrot(axis, deg, v):
    """v rotated by deg about axis (right-handed), as q v q* with unit quaternion q."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    h = np.radians(deg) / 2
    w, x, y, z = np.cos(h), *(np.sin(h) * a)

    def mul(p, q):
        pw, px, py, pz = p
        qw, qx, qy, qz = q
        return (pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw)
    r = mul(mul((w, x, y, z), (0.0, *np.asarray(v, float))), (w, -x, -y, -z))
    return np.array(r[1:])


def _view(position, focal, up):
    n = np.subtract(position, focal)
    n = n / np.linalg.norm(n)
    right = np.cross(up, n)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, :3] = [right, np.cross(n, right), n]
    m[:3, 3] = -m[:3, :3] @ position
    return m


P, F, U = np.array([1.0, 2.0, 3.0]), np.array([0.5, -1.0, 0.2]), np.array([0.0, 0.3, 1.0])


def test_view_camera_view_matrix_is_vtks_setup_camera():
    v = ViewCamera(P, F, U)
    np.testing.assert_allclose(v.view_matrix(), _view(P, F, U / np.linalg.norm(U)), atol=1e-14)
    # the eye is at the origin of eye space, the focal point on its -z axis at the distance
    np.testing.assert_allclose(v.view_matrix() @ [*P, 1], [0, 0, 0, 1], atol=1e-14)
    np.testing.assert_allclose(v.view_matrix() @ [*F, 1],
                               [0, 0, -np.linalg.norm(P - F), 1], atol=1e-14)


def test_view_camera_operations_follow_vtks_definitions():
    u = U / np.linalg.norm(U)
    v = ViewCamera(P, F, U).azimuth(33)
    np.testing.assert_allclose(v.position, F + _qrot(u, 33, P - F), atol=1e-14)
    np.testing.assert_allclose(v.view_up, u, atol=1e-15)
    p1 = v.position
    right = _view(p1, F, u)[0, :3]
    v.elevation(-21)
    np.testing.assert_allclose(v.position, F + _qrot(-right, -21, p1 - F), atol=1e-14)
    np.testing.assert_allclose(v.view_up, u, atol=1e-15)        # VTK keeps the view up
    p2 = v.position
    v.roll(17)
    np.testing.assert_allclose(v.view_up, _qrot(F - p2, 17, u), atol=1e-14)
    u2 = v.view_up
    v.yaw(12)
    f2 = p2 + _qrot(u2, 12, F - p2)
    np.testing.assert_allclose(v.focal_point, f2, atol=1e-14)
    right = _view(p2, f2, u2)[0, :3]
    v.pitch(-7)
    f3 = p2 + _qrot(right, -7, f2 - p2)
    np.testing.assert_allclose(v.focal_point, f3, atol=1e-14)
    v.dolly(1.3)
    np.testing.assert_allclose(v.position, f3 + (p2 - f3) / 1.3, atol=1e-14)
    v.zoom(2.0)
    assert v.view_angle == 15.0 and v.parallel_scale == 1.0
    v.parallel_projection = True
    v.zoom(4.0)
    assert v.parallel_scale == 0.25 and v.view_angle == 15.0
    v.orthogonalize_view_up()
    assert abs(v.view_up @ v.direction_of_projection) < 1e-14
    with pytest.raises(ValueError, match="dolly"):
        v.dolly(0)
    with pytest.raises(ValueError, match="zoom"):
        v.zoom(-1)


@pytest.mark.parametrize("parallel", [False, True])
def test_view_camera_projection_is_vtks_ortho_or_frustum(parallel):
    v = ViewCamera(P, F, U, view_angle=40, parallel_scale=2.5, parallel_projection=parallel,
                   clipping_range=(0.5, 20))
    m = v.projection_matrix(1.5)
    if parallel:      # x in [-2.5 * 1.5, 2.5 * 1.5], y in [-2.5, 2.5] at depths 0.5 .. 20
        np.testing.assert_allclose(m @ [3.75, 2.5, -0.5, 1], [1, 1, -1, 1], atol=1e-14)
        np.testing.assert_allclose(m @ [-3.75, -2.5, -20, 1], [-1, -1, 1, 1], atol=1e-14)
    else:             # the half-height at depth d is d tan(20 deg), the half-width 1.5 times it
        t = np.tan(np.radians(20))
        for d, z in ((0.5, -1), (20, 1)):
            c = m @ [1.5 * t * d, -t * d, -d, 1]
            np.testing.assert_allclose(c[:3] / c[3], [1, -1, z], atol=1e-12)


@pytest.mark.parametrize("aspect", [1.5, 0.5])
def test_view_camera_reset_fits_the_bounding_sphere_as_vtk_reset_camera(aspect):
    b = (-1.0, 2.0, 0.0, 1.0, -3.0, 0.5)             # VTK's order
    v = ViewCamera(P, F, U).reset(b, aspect)
    centre = np.array([0.5, 0.5, -1.25])
    radius = 0.5 * np.sqrt(3.0 ** 2 + 1.0 ** 2 + 3.5 ** 2)
    angle = np.radians(30.0)
    if aspect < 1:
        angle = 2 * np.arctan(np.tan(angle / 2) * aspect)
    n = (P - F) / np.linalg.norm(P - F)
    np.testing.assert_allclose(v.focal_point, centre, atol=1e-14)
    np.testing.assert_allclose(v.position, centre + radius / np.sin(angle / 2) * n, atol=1e-13)
    assert v.parallel_scale == pytest.approx(radius / min(aspect, 1.0), rel=1e-14)
    near, far = v.clipping_range                      # every corner inside the range
    corners = np.array([[x, y, z] for x in b[0:2] for y in b[2:4] for z in b[4:6]])
    depth = (corners - v.position) @ -n
    assert near < depth.min() and depth.max() < far


def test_view_camera_of_the_orbit_is_the_orbit_camera():
    # --view AZ,EL --zoom F is, in VTK's terms, a parallel camera on the -y side with view-up
    # +z, ResetCamera, Azimuth(AZ), Elevation(EL), Zoom(F): the same matrices.
    b = np.array([[-1, 2, 0], [3, 4, 5.0]])
    for az, el, zoom, (w, h) in ((30, 20, 1.0, (64, 48)), (-120, 75, 1.7, (40, 80)),
                                 (10, -40, 0.8, (32, 32))):
        cam = Camera.orbit(b, w, h, az, el, zoom)
        vtk_like = ViewCamera(position=(0, -1, 0), focal_point=(0, 0, 0), view_up=(0, 0, 1),
                              parallel_projection=True).reset(b.T.reshape(6), w / h)
        vtk_like.azimuth(az).elevation(el).zoom(zoom)
        from_view = vtk_like.to_camera(w, h)
        np.testing.assert_allclose(from_view.modelview[:3, :3], cam.modelview[:3, :3],
                                   atol=1e-12)
        np.testing.assert_allclose(from_view.projection[:2], cam.projection[:2], atol=1e-12)
        # the eye distance and clipping range differ (nothing changes in a parallel view):
        # the view direction through the centre is the same
        centre = b.mean(axis=0)
        for c in (cam, from_view):
            e = c.modelview @ [*centre, 1]
            np.testing.assert_allclose(e[:2], 0, atol=1e-12)
        np.testing.assert_allclose(cam.view.to_camera(w, h).modelview, cam.modelview,
                                   atol=1e-12)


def test_view_camera_json_round_trip_and_paraview_keys(tmp_path):
    v = ViewCamera(P, F, U, view_angle=40, parallel_scale=2.5, parallel_projection=True)
    v.elevation(100)          # past the pole: the transform's up is kept, as VTK does
    cam = v.to_camera(64, 48, bounds=(-1, 1, -1, 1, -1, 1))
    p = tmp_path / "cam.json"
    p.write_text(json.dumps({"camera": cam.to_dict()}))
    back = Camera.load(p)
    np.testing.assert_array_equal(back.modelview, cam.modelview)
    np.testing.assert_allclose(back.view.to_camera(64, 48).modelview, cam.modelview, atol=0)
    pv = {"CameraPosition": [1, 2, 3], "CameraFocalPoint": [0.5, -1, 0.2],
          "CameraViewUp": [0, 0.3, 1], "CameraViewAngle": 40, "CameraParallelScale": 2.5,
          "CameraParallelProjection": 1}
    got = load_camera(pv)
    assert isinstance(got, ViewCamera) and got.parallel_projection
    np.testing.assert_allclose(got.view_matrix(), ViewCamera(P, F, U).view_matrix(), atol=0)
    with pytest.raises(ValueError, match="unknown camera key"):
        load_camera({"position": [1, 2, 3], "fov": 30})
    with pytest.raises(ValueError, match="parallel to the view direction"):
        ViewCamera((0, 0, 1), (0, 0, 0), (0, 0, 1)).view_matrix()
    with pytest.raises(ValueError, match="differ"):
        ViewCamera((1, 1, 1), (1, 1, 1))


def test_view_camera_build_is_the_command_lines_camera():
    b = (0.0, 2.0, 0.0, 1.0, 0.0, 1.0)
    # no position: ResetCamera along VTK's default direction (from +z, view-up +y)
    v = ViewCamera.build(b, 1.0)
    assert v.parallel_projection
    np.testing.assert_allclose(v.focal_point, [1, 0.5, 0.5])
    np.testing.assert_allclose(v.direction_of_projection, [0, 0, -1])
    # a position alone looks at the centre of the bounds; then the operations in order
    v = ViewCamera.build(b, 1.0, position=(1, -5, 0.5), view_up=(0, 0, 1), azimuth=90,
                         elevation=10, zoom=2.0)
    ref = ViewCamera((1, -5, 0.5), (1, 0.5, 0.5), (0, 0, 1), parallel_projection=True,
                     parallel_scale=0.5 * np.sqrt(6.0)).azimuth(90).elevation(10).zoom(2.0)
    np.testing.assert_allclose(v.view_matrix(), ref.view_matrix(), atol=1e-14)
    assert v.parallel_scale == pytest.approx(ref.parallel_scale)




def test_view_camera_matches_vtk_camera_when_vtk_is_installed():
    vtkmod = pytest.importorskip("vtkmodules.vtkRenderingCore")

    def mat(m):
        return np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])

    rng = np.random.default_rng(3)
    ops = ["Azimuth", "Elevation", "Roll", "Yaw", "Pitch", "Dolly", "Zoom",
           "OrthogonalizeViewUp"]
    for parallel in (False, True):
        c = vtkmod.vtkCamera()
        c.SetPosition(*P)
        c.SetFocalPoint(*F)
        c.SetViewUp(*U)
        c.SetViewAngle(40)
        c.SetParallelScale(2.5)
        c.SetParallelProjection(parallel)
        c.SetClippingRange(0.5, 20)
        v = ViewCamera(P, F, U, 40, 2.5, parallel, (0.5, 20))
        for _ in range(40):
            op = ops[rng.integers(len(ops))]
            arg = () if op == "OrthogonalizeViewUp" else \
                (float(rng.uniform(0.5, 2.0)),) if op in ("Dolly", "Zoom") else \
                (float(rng.uniform(-120, 120)),)
            getattr(c, op)(*arg)
            name = "orthogonalize_view_up" if op == "OrthogonalizeViewUp" else op.lower()
            getattr(v, name)(*arg)
            np.testing.assert_allclose(v.view_matrix(), mat(c.GetModelViewTransformMatrix()),
                                       atol=1e-9, err_msg=op)
            np.testing.assert_allclose(v.projection_matrix(1.5),
                                       mat(c.GetProjectionTransformMatrix(1.5, -1, 1)),
                                       atol=1e-9, err_msg=op)
