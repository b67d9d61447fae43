"""``celproj render`` (and ``celproj`` without a command)."""
import io
import json
import os

import numpy as np
import pytest

from celproj import cli
from celproj.mesh.generators import box, single_tetrahedron
from celproj.mesh.readers import write_off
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


def test_render_writes_png_and_prints_json(mesh_file, tmp_path, capsys):
    out_png = tmp_path / "a.png"
    code, out, err = run(["render", mesh_file, "-o", out_png, "--size", "32x24", "--json",
                          "--view", "40,10", "--zoom", "1.2"], capsys)
    assert code == 0, err
    stats = json.loads(out)
    s = stats["settings"]
    assert s["size"] == "32x24" and s["path"] == "geforce3" and s["model"] == "ea"
    assert s["view"] == [40.0, 10.0] and s["zoom"] == 1.2
    assert np.asarray(s["modelview"]).shape == (4, 4)
    assert np.asarray(s["projection"]).shape == (4, 4)
    assert s["viewport"] == [0, 0, 32, 24]
    assert stats["counts"]["cells"] == 40
    assert set(stats["times"]) >= {"setup", "sort", "vertex", "raster", "fragment", "blend"}
    assert "left_out" in stats
    img, meta = read_image(out_png)
    assert img.shape == (24, 32, 3) and img.dtype == np.uint8
    assert img.max() > 0


def test_exr_is_the_float_framebuffer_top_row_first(mesh_file, tmp_path, capsys):
    out_exr = tmp_path / "a.exr"
    code, out, err = run([mesh_file, "-o", out_exr, "--size", "20x20", "--path", "float",
                          "--model", "mip", "--json"], capsys)       # no command: render
    assert code == 0, err
    img, _ = read_image(out_exr)
    assert img.dtype == np.float32 and img.shape == (20, 20, 4)
    from celproj.projection.renderer import render
    res = render(str(mesh_file), size=(20, 20), path="float", model="mip")
    np.testing.assert_array_equal(img, res.image)


def test_camera_file_gives_the_same_matrices(mesh_file, tmp_path, capsys):
    code, out, _ = run([mesh_file, "-o", tmp_path / "a.png", "--size", "24x16", "--view",
                        "100,-30", "--json"], capsys)
    assert code == 0
    cam_file = tmp_path / "cam.json"
    cam_file.write_text(out)
    code, out2, err = run([mesh_file, "-o", tmp_path / "b.png", "--camera", cam_file,
                           "--json"], capsys)
    assert code == 0, err
    a, b = json.loads(out)["settings"], json.loads(out2)["settings"]
    assert a["modelview"] == b["modelview"] and a["projection"] == b["projection"]
    assert b["viewport"] == [0, 0, 24, 16]
    ia, _ = read_image(tmp_path / "a.png")
    ib, _ = read_image(tmp_path / "b.png")
    np.testing.assert_array_equal(ia, ib)


@pytest.mark.parametrize("args, message", [
    (["--size", "big"], "WxH"),
    (["--view", "1"], "--view wants 2"),
    (["--iso", "a,b"], "--iso"),
    (["--tf", "nonexistent-preset"], "not a preset"),
    (["--table-size", "100"], "power of two"),
    (["-o", "x.notanimage"], "no image format for .notanimage"),   # .jpg is written now
    (["--model", "xray"], "unknown model"),
    (["--light", "0,0,0"], "--light wants"),
    (["--light", "1,2"], "--light wants"),
    (["--model-option", "ambient"], "--model-option wants KEY=VALUE"),
    (["--model-option", "=3"], "--model-option wants KEY=VALUE"),
    (["--model-option", "gamma=2"], "model ea has no options (got gamma)"),
    (["--model", "iso", "--model-option", "colour=[[1,0,0]]"],
     "unknown iso model options: colour"),
    (["--model", "depthcue", "--model-option", "far_weight=2"], "far_weight must be in [0, 1]"),
])
def test_bad_arguments_exit_2_with_a_message(mesh_file, tmp_path, capsys, args, message):
    argv = ["render", mesh_file, "-o", tmp_path / "x.png"] + args
    if "-o" in args:
        argv = ["render", mesh_file] + args
    code, out, err = run(argv, capsys)
    assert code == 2
    assert message in err
    assert "Traceback" not in err


def test_bad_path_choice_exits_2(mesh_file, capsys):
    code, _, err = run(["render", mesh_file, "--path", "voodoo"], capsys)
    assert code == 2 and "invalid choice" in err


def test_unreadable_mesh_exits_2_and_keeps_the_old_file(tmp_path, capsys):
    out_png = tmp_path / "keep.png"
    out_png.write_bytes(b"old")
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n1 2 3\nnot numbers\n")
    code, _, err = run(["render", bad, "-o", out_png], capsys)
    assert code == 2 and "cannot read mesh" in err
    code, _, err = run(["render", tmp_path / "missing.vtu", "-o", out_png], capsys)
    assert code == 2 and "does not exist" in err
    assert out_png.read_bytes() == b"old"


def test_existing_file_is_replaced_by_the_complete_image(mesh_file, tmp_path, capsys):
    out_png = tmp_path / "x.png"
    out_png.write_bytes(b"old")
    code, out, _ = run([mesh_file, "-o", out_png, "--size", "8x8"], capsys)
    assert code == 0 and "wrote" in out
    assert read_image(out_png)[0].shape == (8, 8, 3)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".x.")]   # no temporary


def test_no_arguments_render_the_default_scene(tmp_path, capsys, monkeypatch):
    # The default scene is the 215,040-cell combustion chamber; swap in a tetrahedron to
    # check the dispatch only (the benchmark renders the real one).
    import celproj.mesh.generators
    monkeypatch.setattr(celproj.mesh.generators, "default_scene",
                        lambda scalar="density": single_tetrahedron())
    monkeypatch.chdir(tmp_path)
    code, out, err = run(["--size", "8x8"], capsys)
    assert code == 0, err
    assert (tmp_path / "celproj.png").exists()
    (tmp_path / "celproj.png").unlink()
    assert cli.main([]) == 0
    assert "wrote celproj.png (256x256, geforce3, ea)" in capsys.readouterr().out
    assert read_image(tmp_path / "celproj.png")[0].shape == (256, 256, 3)


def test_vertex_demo_still_works():
    buf = io.StringIO()
    assert cli.vertex_demo(out=buf) == 0


def test_registered_subcommands_are_dispatched(capsys):
    seen = {}

    def add(sub):
        p = sub.add_parser("hello-test", help="test command")
        p.add_argument("--n", type=int, default=1)
        return p

    def go(args):
        seen["n"] = args.n
        return 0

    cli.register_subcommand("hello-test", add, go)
    try:
        assert cli.main(["hello-test", "--n", "3"]) == 0
        assert seen["n"] == 3
    finally:
        cli._SUBCOMMANDS.pop("hello-test", None)


def test_meshio_file_with_a_named_scalar(tmp_path, capsys):
    from celproj.mesh.readers import write_meshio
    m = box(2, field="linear")
    m2 = type(m)(m.points, m.cells, m.scalars, {"linear": m.scalars, "twice": 2 * m.scalars},
                 "linear", "two fields")
    vtu = tmp_path / "m.vtu"
    write_meshio(m2, vtu)
    code, out, err = run(["render", vtu, "-o", tmp_path / "m.png", "--size", "12x12",
                          "--scalar", "twice", "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)["settings"]
    assert s["scalar"] == "twice"
    code, _, err = run(["render", vtu, "-o", tmp_path / "m.png", "--scalar", "nope"], capsys)
    assert code == 2 and "nope" in err


def test_model_options_reach_the_model(tmp_path, capsys):
    # --model-option values are JSON (the colour list) or strings (the alpha mode)
    mesh = tmp_path / "radial.off"
    write_off(box(3), mesh)
    code, out, err = run(["render", mesh, "-o", tmp_path / "a.exr", "--size", "24x24",
                          "--path", "float", "--model", "iso",
                          "--model-option", "colors=[[1, 0, 0]]", "--model-option",
                          "alpha=binary", "--json"], capsys)
    assert code == 0, err
    img, _ = read_image(tmp_path / "a.exr")
    covered = img[..., 3] > 0.5
    assert covered.sum() > 20
    np.testing.assert_array_equal(img[covered][:, :3], [[1.0, 0.0, 0.0]] * int(covered.sum()))


def test_raycast_path_through_the_command_line(mesh_file, tmp_path, capsys):
    out = tmp_path / "rc.png"
    code, text, _ = run(["render", str(mesh_file), "-o", str(out), "--size", "16x16",
                         "--path", "raycast", "--max-passes", "3", "--json", "--no-progress"], capsys)
    assert code == 0
    stats = json.loads(text)
    assert stats["settings"]["path"] == "raycast"
    img, _ = read_image(out)
    assert img.shape[:2] == (16, 16)
    assert np.any(img > 0)          # the PNG is the RGB display image


def test_raycast_options_on_another_path_are_an_error(mesh_file, tmp_path, capsys):
    code, _, err = run(["render", str(mesh_file), "-o", str(tmp_path / "x.png"), "--size", "8x8",
                        "--max-passes", "3", "--no-reentry"], capsys)
    assert code == 2
    assert "--max-passes, --no-reentry only apply to --path raycast" in err


def test_force_keeps_the_image_and_lists_what_was_forced(mesh_file, tmp_path, capsys):
    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    base = ["render", mesh_file, "--size", "16x16", "--model", "emission", "--path", "float",
            "--json"]
    code, out, err = run(base + ["-o", a], capsys)
    assert code == 0, err
    plain = json.loads(out)
    code, out, err = run(base + ["-o", b, "--force", "sort", "--force", "depth_buffer",
                                 "--force", "blending"], capsys)
    assert code == 0, err
    forced = json.loads(out)
    # emission blends (ADD): blending is not left out, so it is not forced
    assert plain["forced"] == [] and forced["forced"] == ["sort", "depth_buffer"]
    assert any(t.startswith("visibility sort") for t in plain["left_out"])
    assert forced["left_out"] == [t for t in plain["left_out"]
                                  if not t.startswith(("visibility sort", "depth buffer"))]
    ia, _ = read_image(a)
    ib, _ = read_image(b)
    np.testing.assert_array_equal(ia, ib)
    code, out, err = run(base + ["-o", b, "--force", "zbuffer"], capsys)
    assert code == 2 and "--force" in err


def test_force_table_3d_and_recentre_on_the_command_line(tmp_path, capsys):
    far = tmp_path / "far.off"
    m = box(2, field="linear")
    from celproj.mesh.tetmesh import TetMesh
    write_off(TetMesh(m.points + 1e6, m.cells, m.scalars), far)
    base = ["render", far, "--size", "16x16", "--model", "mip", "--json", "-o",
            tmp_path / "a.png"]
    code, out, err = run(base + ["--force", "table_3d"], capsys)
    assert code == 0, err
    st = json.loads(out)
    assert st["forced"] == ["table_3d"] and st["settings"]["path_setup"]["table"].endswith("x64")
    assert st["settings"]["recentre"] == "auto" and st["settings"]["origin"] == [1e6 + 1] * 3
    code, out, err = run(base + ["--recentre", "off"], capsys)
    assert code == 0, err
    assert json.loads(out)["settings"]["origin"] == [0.0, 0.0, 0.0]
    code, out, err = run(base + ["--recentre", "centre"], capsys)
    assert code == 2 and "--recentre" in err


# ------------------------------------------------------------- every path, every model
from celproj.projection.models import model_names  # noqa: E402
from celproj.projection.options import ALL_PATHS  # noqa: E402

#: What the ray caster renders (emission-absorption only; it refuses the others).
RAYCAST_MODELS = ("ea",)


@pytest.fixture(scope="module")
def cube_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("cube") / "cube.off"
    # 5 cells, s = x in [0, 1] (the "linear" field's isosurfaces are planes x + y + z = c,
    # which the default view (30, 20) sees edge-on)
    write_off(box(1, field=lambda x, y, z: x), p)
    return p


def _centre_and_corner(img):
    h, w = img.shape[:2]
    return img[h // 2, w // 2], img[0, 0]


@pytest.mark.parametrize("path", ALL_PATHS + ("raycast",))
@pytest.mark.parametrize("model", model_names())
def test_every_path_and_model_renders_from_the_command_line(cube_file, tmp_path, capsys,
                                                            path, model):
    # Before: --path reference wrote the image, then KeyError: 'front_faces' (exit 1).
    out_png = tmp_path / "a.png"
    argv = ["render", cube_file, "-o", out_png, "--size", "12x12", "--path", path,
            "--model", model, "--no-progress"]
    if model.startswith("iso"):
        argv += ["--iso", "0.5"]
    code, out, err = run(argv, capsys)
    if path == "raycast" and model not in RAYCAST_MODELS:
        assert code == 2 and err.startswith("celproj render: error: ") and "\n" == err[-1]
        assert err.count("\n") == 1 and not out_png.exists()
        return
    assert code == 0, err
    assert err == ""
    assert out.startswith(f"celproj: wrote {out_png} (12x12, {path}, ")
    assert out.rstrip().endswith(" s") and "5 cells, " in out
    if path == "reference":
        assert "5 cells, 144 pixels in " in out
    else:
        assert " front faces, " in out and " fragments in " in out
    img, _ = read_image(out_png)
    assert img.shape == (12, 12, 3)
    # The cube covers the image centre and not the corner: the two differ (absorption
    # darkens its white background, the other models brighten the black one).
    centre, corner = _centre_and_corner(img.astype(int))
    assert np.abs(centre - corner).max() > 0


# ------------------------------------------------------------------------ output files
@pytest.mark.parametrize("case", ["missing_folder", "file_as_folder", "folder_as_output",
                                  "unwritable_folder"])
def test_a_bad_output_path_is_refused_before_rendering(mesh_file, tmp_path, capsys,
                                                       monkeypatch, case):
    import celproj.projection.renderer
    (tmp_path / "plain").write_text("a file")
    (tmp_path / "dir.png").mkdir()
    (tmp_path / "ro").mkdir()
    target, words = {
        "missing_folder": (tmp_path / "no" / "such" / "x.png", "does not exist"),
        "file_as_folder": (tmp_path / "plain" / "x.png", "is a file, not a folder"),
        "folder_as_output": (tmp_path / "dir.png", "it is a folder"),
        "unwritable_folder": (tmp_path / "ro" / "x.png", "is not writable"),
    }[case]
    if case == "unwritable_folder":
        import gpuemu.imageio as imageio
        real_open = os.open

        def deny(p, flags, *a, **k):              # a folder without write permission
            if os.fspath(p).startswith(str(tmp_path / "ro")) and flags & os.O_WRONLY:
                raise PermissionError(13, "Permission denied")
            return real_open(p, flags, *a, **k)
        monkeypatch.setattr(imageio.os, "open", deny)

    def no_render(*a, **k):
        raise AssertionError("rendered before checking the output")
    monkeypatch.setattr(celproj.projection.renderer.Renderer, "render", no_render)
    code, out, err = run(["render", mesh_file, "-o", target, "--size", "8x8"], capsys)
    assert code == 2 and out == ""
    assert err == f"celproj render: error: -o: cannot write {target}: " + err.split(": ", 4)[-1]
    assert words in err and err.count("\n") == 1 and "Traceback" not in err


# ---------------------------------------------------------------- meshes that cannot render
TET = "0 0 0 0\n1 0 0 1\n0 1 0 2\n0 0 1 3\n"


@pytest.mark.parametrize("name, content, words", [
    ("huge.off", "4 1\n0 0 0 0\n1e300 0 0 1\n0 1e300 0 2\n0 0 1e300 3\n0 1 2 3\n",
     "coordinates too large"),
    ("same.off", "4 1\n" + "0.5 0.5 0.5 1\n" * 4 + "0 1 2 3\n", "the vertices coincide"),
    ("tiny.off", "4 1\n0 0 0 0\n1e-300 0 0 1\n0 1e-300 0 2\n0 0 1e-300 3\n0 1 2 3\n",
     "edge lengths underflow float64"),
    ("f32.off", "4 1\n0 0 0 0\n1e40 0 0 1\n0 1e40 0 2\n0 0 1e40 3\n0 1 2 3\n",
     "exceed what the float32 vertex arrays hold"),
    ("index.off", "4 1\n" + TET + "0 1 2 9223372036854775808\n", "out of range"),
    ("noise.off", bytes(range(128, 256)) * 2, "not ASCII"),
    ("arabic.off", "\u0664 1\n" + TET + "0 1 2 3\n", "U+0664"),
    ("underscore.off", "4 1\n" + TET + "0 1 2 1_0\n", "'1_0'"),
    ("cut.vtu", None, "no element found"),
])
def test_meshes_that_cannot_render_end_in_one_error_line(tmp_path, capsys, name, content,
                                                         words):
    f = tmp_path / name
    if content is None:                          # a .vtu cut in half
        from celproj.mesh.readers import write_meshio
        write_meshio(box(1), tmp_path / "whole.vtu")
        data = (tmp_path / "whole.vtu").read_bytes()
        f.write_bytes(data[:len(data) // 2])
    elif isinstance(content, bytes):
        f.write_bytes(content)
    else:
        f.write_text(content)
    code, out, err = run(["render", f, "-o", tmp_path / "x.png", "--size", "8x8"], capsys)
    assert code == 2 and out == ""
    last = err.splitlines()[-1]
    assert last.startswith("celproj render: error: ") and words in last, err
    assert all(ln.startswith("celproj render: ") for ln in err.splitlines())
    assert "Traceback" not in err and not (tmp_path / "x.png").exists()


def test_a_latin1_comment_renders(tmp_path, capsys):
    f = tmp_path / "latin.off"
    f.write_bytes(b"# r\xe9sum\xe9\n4 1\n" + TET.encode() + b"0 1 2 3\n")
    code, out, err = run(["render", f, "-o", tmp_path / "x.png", "--size", "8x8"], capsys)
    assert code == 0 and err == "", err


def test_warnings_are_one_line_messages_not_python_warnings(tmp_path, capsys):
    # A zero-volume cell beside a good one: before, a raw "file:line: MeshQualityWarning:" line
    # and the source line of the warn() call.
    from celproj.mesh.tetmesh import TetMesh
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0]], float)
    f = tmp_path / "flat.off"
    write_off(TetMesh(pts, [[0, 1, 2, 3], [0, 1, 2, 4]], np.arange(5.0)), f)
    code, out, err = run(["render", f, "-o", tmp_path / "x.png", "--size", "8x8"], capsys)
    assert code == 0
    assert err == ("celproj render: warning: 1 cells have zero volume (cells 1); kept (pass "
                   "drop_degenerate=True to drop them)\n")


def test_no_point_data_and_iso_outside_the_range_are_warned(tmp_path, capsys):
    import meshio
    m = box(1, field="linear")
    meshio.write(tmp_path / "bare.vtu", meshio.Mesh(m.points, [("tetra", m.cells)]))
    code, _, err = run(["render", tmp_path / "bare.vtu", "-o", tmp_path / "a.png", "--size",
                        "8x8"], capsys)
    assert code == 0
    assert err == ("celproj render: warning: bare.vtu: no point data: rendering a constant zero "
                   "field 'zero' (the image shows only the mesh's extent)\n")
    code, _, err = run(["render", tmp_path / "bare.vtu", "-o", tmp_path / "a.png", "--size",
                        "8x8", "--model", "iso", "--iso", "0,2,-1"], capsys)
    assert code == 0
    assert "celproj render: warning: --iso 2, -1 outside the range [0, 0] of the scalar " \
           "'zero': nothing is drawn for them\n" in err


def test_plot3d_grid_without_q_file_renders_with_a_note(tmp_path, capsys):
    from tests.celproj.mesh.test_readers import _grid, _write_plot3d
    dims, xyz, q = _grid()
    _write_plot3d(tmp_path, dims, xyz, q)
    (tmp_path / "g.q").unlink()
    code, out, err = run(["render", tmp_path / "g.xyz", "-o", tmp_path / "a.png", "--size",
                          "8x8", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["settings"]["scalar"] == "z"
    assert err.startswith("celproj render: warning: g.xyz: no PLOT3D Q file")
    code, out, err = run(["render", tmp_path / "g.xyz", "-o", tmp_path / "a.png", "--size",
                          "8x8", "--scalar", "x", "--json"], capsys)
    assert code == 0 and err == "" and json.loads(out)["settings"]["scalar"] == "x"


# ------------------------------------------------------------------------ arguments
def test_negative_view_values_are_accepted(mesh_file, tmp_path, capsys):
    # Before: "argument --view: expected one argument" and a usage dump.
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "a.png", "--size", "8x8",
                          "--view", "-30,20", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["settings"]["view"] == [-30.0, 20.0]
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "a.png", "--size", "8x8",
                          "--view", "-30,-20.5", "--light", "-1,-1,1", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["settings"]["view"] == [-30.0, -20.5]
    code, _, err = run(["render", mesh_file, "-o", tmp_path / "a.png", "--zoom", "-2"], capsys)
    assert code == 2 and "zoom must be positive" in err


def test_tf_file_that_is_not_json_names_the_file_not_its_contents(mesh_file, tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("hello\n")
    code, _, err = run(["render", mesh_file, "-o", tmp_path / "a.png", "--tf", notes], capsys)
    assert code == 2 and "hello" not in err
    assert f"{notes}:1:1: error: invalid JSON" in err
    code, _, err = run(["render", mesh_file, "-o", tmp_path / "a.png", "--tf",
                        tmp_path / "missing.json"], capsys)
    assert code == 2 and "not a preset" in err and "no such file" in err


def test_a_perspective_camera_file_is_refused_naming_the_ray_caster(mesh_file, tmp_path,
                                                                    capsys):
    code, out, err = run(["render", mesh_file, "-o", tmp_path / "p.png", "--size", "8x8",
                          "--path", "raycast", "--perspective", "40", "--json"], capsys)
    assert code == 0, err
    cam = tmp_path / "persp.json"
    cam.write_text(out)
    for path in ("geforce3", "radeon8500"):
        code, _, err = run(["render", mesh_file, "-o", tmp_path / "q.png", "--camera", cam,
                            "--path", path], capsys)
        assert code == 2 and "orthographic only" in err and "--path raycast" in err, err
    for path in ("float", "reference"):       # these render perspective cameras now
        code, _, err = run(["render", mesh_file, "-o", tmp_path / "q.png", "--camera", cam,
                            "--path", path], capsys)
        assert code == 0, err
    code, _, err = run(["render", mesh_file, "-o", tmp_path / "q.png", "--camera", cam,
                        "--path", "raycast"], capsys)
    assert code == 0, err
