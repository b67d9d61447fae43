"""``celproj render`` with what a ParaView or VTK user brings: VTK's camera options."""
import json

import numpy as np
import pytest

from celproj import cli
from celproj.mesh.generators import box
from celproj.mesh.readers import write_off
from celproj.projection.camera import ViewCamera
from gpuemu.imageio import read_image


@pytest.fixture(scope="module")
def mesh_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("mesh") / "box.off"
    write_off(box(2, field="linear"), p)
    return p


def run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_vtk_camera_options_give_the_orbit_view_they_describe(mesh_file, tmp_path, capsys):
    # --view 30,20 is documented as: a camera on the -y side, view-up +z, ResetCamera,
    # Azimuth(30), Elevation(20). Spelled with the VTK options it renders the same picture.
    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    code, out, err = run(["render", mesh_file, "-o", a, "--size", "24x20", "--path", "float",
                          "--view", "30,20", "--json"], capsys)
    assert code == 0, err
    code, out, err = run(["render", mesh_file, "-o", b, "--size", "24x20", "--path", "float",
                          "--position", "0.5,-9,0.5", "--view-up", "0,0,1", "--azimuth", "30",
                          "--elevation", "20", "--json"], capsys)
    assert code == 0, err
    view = json.loads(out)["camera"]["view"]
    assert view["parallel_projection"] is True
    centre = np.array([0.5, 0.5, 0.5])
    d = np.asarray(view["position"]) - centre
    az, el = np.radians(30), np.radians(20)
    np.testing.assert_allclose(d / np.linalg.norm(d),
                               [np.sin(az) * np.cos(el), -np.cos(az) * np.cos(el), np.sin(el)],
                               atol=1e-12)
    ia, _ = read_image(a)
    ib, _ = read_image(b)
    assert ia.max() > 0.1
    np.testing.assert_allclose(ib, ia, atol=1e-4)


def test_a_paraview_camera_file_and_relative_operations(mesh_file, tmp_path, capsys):
    cam = tmp_path / "pv.json"
    cam.write_text(json.dumps({"CameraPosition": [3, -2, 4], "CameraFocalPoint": [0.5, 0.5, 0.5],
                               "CameraViewUp": [0, 0, 1], "CameraParallelScale": 0.9,
                               "CameraParallelProjection": 1}))
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "c.png", "--size", "16x16",
                          "--path", "float", "--camera", cam, "--roll", "15", "--json"],
                         capsys)
    assert code == 0, err
    got = json.loads(out)["camera"]
    want = ViewCamera((3, -2, 4), (0.5, 0.5, 0.5), (0, 0, 1), parallel_scale=0.9,
                      parallel_projection=True).roll(15)
    np.testing.assert_allclose(got["modelview"], want.view_matrix(), atol=1e-12)
    assert got["view"]["parallel_scale"] == 0.9


@pytest.mark.parametrize("args, words", [
    (["--view", "30,20", "--azimuth", "5"], "--view"),
    (["--position", "1,2"], "--position wants 3"),
    (["--position", "0.5,0.5,0.5", "--focal-point", "0.5,0.5,0.5"], "differ"),
    (["--position", "0.5,0.5,5", "--view-up", "0,0,1"], "parallel to the view direction"),
    (["--dolly", "0"], "dolly"),
])
def test_bad_vtk_camera_options_are_one_error_line(mesh_file, tmp_path, capsys, args, words):
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "e.png", "--size", "8x8",
                          *args], capsys)
    assert code == 2
    assert err.startswith("celproj render: error:") and words in err and err.count("\n") == 1


def test_reset_with_a_view_up_along_the_view_is_changed_with_a_warning(mesh_file, tmp_path,
                                                                        capsys):
    # ResetCamera looks down -z; a view-up of +z is parallel: VTK changes it (-u_z, u_x, u_y)
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "w.png", "--size", "8x8",
                          "--view-up", "0,0,1", "--json"], capsys)
    assert code == 0
    assert "warning: resetting the view up to (-1.0, 0.0, 0.0)" in err
    assert json.loads(out)["camera"]["view"]["view_up"] == [-1.0, 0.0, 0.0]


def test_help_lists_matplotlib_colormaps(capsys):
    code = cli.main(["render", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert code == 0
    for name in ("plasma", "turbo", "magma", "cool to warm", "--unit-distance", "--range"):
        assert name in out


def test_range_and_unit_distance_on_the_command_line(mesh_file, tmp_path, capsys):
    tf = tmp_path / "tf.json"
    tf.write_text(json.dumps({"Name": "t", "RGBPoints": [0, 1, 1, 1, 1, 1, 1, 1],
                              "Points": [0, 0.5, 0.5, 0, 1, 0.5, 0.5, 0]}))
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "r.png", "--size", "8x8",
                          "--path", "float", "--tf", tf, "--range", "-2,5",
                          "--unit-distance", "0.25", "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)["settings"]
    assert s["tf_range"] == [-2.0, 5.0] and "0.25 mesh units" in s["extinction_unit"]
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "r.png", "--size", "8x8",
                          "--tf", "turbo", "--range", "5,1"], capsys)
    assert code == 2 and "scalar range" in err


def test_version(capsys):
    import celproj
    code = cli.main(["--version"])
    assert code == 0 and capsys.readouterr().out.strip().startswith(f"celproj {celproj.__version__}")


def test_every_openimageio_format_by_extension_background_and_transparent(mesh_file, tmp_path,
                                                                          capsys):
    exr = tmp_path / "f.exr"
    code, out, err = run(["render", mesh_file, "-o", exr, "--size", "12x10", "--path", "float"],
                         capsys)
    assert code == 0, err
    fb, _ = read_image(exr)                     # the framebuffer, associated alpha
    bg = np.array([0.2, 0.4, 0.8])
    over = np.clip(fb[..., :3] + (1 - fb[..., 3:]) * bg, 0, 1)
    for ext in (".tif", ".jpg", ".bmp", ".tga"):
        p = tmp_path / f"f{ext}"
        code, out, err = run(["render", mesh_file, "-o", p, "--size", "12x10", "--path", "float",
                              "--background", "0.2,0.4,0.8"], capsys)
        assert code == 0, err
        img, _ = read_image(p)
        assert img.shape[:2] == (10, 12)
        diff = np.abs(img[..., :3].astype(float) - over * 255)
        if ext == ".jpg":            # lossy, chroma subsampled: on average
            assert diff.mean() < 8, diff.mean()
        else:
            assert diff.max() <= 0.5, (ext, diff.max())
    # transparent PNG: straight alpha (colour / alpha), the coverage as alpha
    p = tmp_path / "t.png"
    code, out, err = run(["render", mesh_file, "-o", p, "--size", "12x10", "--path", "float",
                          "--transparent"], capsys)
    assert code == 0, err
    img, _ = read_image(p)
    assert img.shape == (10, 12, 4)
    a = fb[..., 3]
    np.testing.assert_allclose(img[..., 3], a * 255, atol=0.5)
    inside = a > 0.2
    np.testing.assert_allclose(img[..., :3][inside] / 255.0,
                               fb[..., :3][inside] / a[inside][:, None], atol=1.5 / 255 / 0.2)
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "t.jpg", "--transparent"], capsys)
    assert code == 2 and "no alpha channel" in err
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "t.png", "--transparent",
                          "--model", "absorption"], capsys)
    assert code == 2 and "transmittance" in err
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "t.png", "--background", "2,0,0"],
                         capsys)
    assert code == 2 and "[0, 1]" in err


def test_legend_shows_the_transfer_functions_colours(mesh_file, tmp_path, capsys):
    from celproj.mesh.readers import read_off
    from celproj.optics.transfer import load_tf
    leg = tmp_path / "legend.png"
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "i.png", "--size", "8x8",
                          "--path", "float", "--tf", "plasma", "--legend", leg], capsys)
    assert code == 0, err
    img, _ = read_image(leg)
    assert img.shape[0] == 400
    tf = load_tf("plasma", read_off(mesh_file))
    lo, hi = tf.domain
    # the bar's column holds the map's colours: its top is the top of the range
    cols = img[..., :3].reshape(-1, 3).astype(float) / 255
    for s in (lo, hi, 0.5 * (lo + hi)):
        want = tf.color(s)
        assert np.abs(cols - want).max(axis=1).min() < 3 / 255, s
