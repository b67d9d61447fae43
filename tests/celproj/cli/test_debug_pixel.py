"""``celproj debug-pixel``: the pixel history against independent geometry and blending."""
from __future__ import annotations

import io

import numpy as np
import pytest

from celproj.mesh import generators
from celproj.cli import main
from celproj.cli.debug_pixel import pixel_history

SIZE = (64, 64)
X, Y = 32, 30
KW = dict(size=SIZE, model="ea", table_size=16, progress=False)


def covering_front_faces(mesh, camera, x, y):
    """(cell, face) of every front face whose window-space triangle contains the pixel centre
    (float64, from the mesh and the camera only)."""
    M, P = np.asarray(camera.modelview), np.asarray(camera.projection)
    vx, vy, vw, vh = camera.viewport
    pts = np.c_[mesh.points, np.ones(len(mesh.points))] @ (P @ M).T
    win = np.c_[vx + (pts[:, 0] / pts[:, 3] + 1) * vw / 2, vy + (pts[:, 1] / pts[:, 3] + 1) * vh / 2]
    c = np.array([x + 0.5, y + 0.5])
    towards = np.asarray(camera.towards_viewer(), np.float64)
    out = []
    for ci, cell in enumerate(mesh.cells):
        for f in range(4):
            tri = [v for k, v in enumerate(cell) if k != f]
            p0, p1, p2 = mesh.points[tri]
            n = np.cross(p1 - p0, p2 - p0)
            if n @ (mesh.points[cell[f]] - p0) > 0:
                n = -n                        # outward: away from the opposite vertex
            if n @ towards <= 0:
                continue                      # a back face (culled)
            a, b, d = win[tri]
            w = []
            for p, q in ((a, b), (b, d), (d, a)):
                w.append((q[0] - p[0]) * (c[1] - p[1]) - (q[1] - p[1]) * (c[0] - p[0]))
            if all(v > 0 for v in w) or all(v < 0 for v in w):
                out.append((ci, f))
    return out


@pytest.fixture(scope="module")
def mesh():
    return generators.box(3)


@pytest.fixture(scope="module", params=["radeon8500", "geforce3"])
def history(request, mesh):
    return pixel_history(X, Y, mesh, path=request.param, **KW)


def test_history_is_consistent_with_the_render(history):
    assert history.problems == []          # debugger colour == render colour, replay == image
    assert len(history.fragments) > 3
    prev = history.initial
    for r in history.fragments:
        assert np.array_equal(r.before, prev)
        prev = r.after
    assert np.array_equal(history.final, history.rendered)


def test_fragments_are_the_front_faces_covering_the_pixel(history, mesh):
    got = sorted((r.cell, r.face) for r in history.fragments)
    want = covering_front_faces(mesh, history.camera, X, Y)
    assert got == sorted(want)
    assert len(set(got)) == len(got)


def test_blending_is_over_with_associated_colour(history):
    for r in history.fragments:
        expect = r.rgba.astype(np.float64) + (1 - r.rgba[3]) * r.before.astype(np.float64)
        assert np.allclose(r.after, np.clip(expect, 0, 1), atol=1.01 / 255)


def test_history_stage_values(history):
    r = history.fragments[0]
    t = r.trace
    if history.settings["path"] == "geforce3":
        # stage 1's dot product is TEX1 . (m, m, 1) with the stage-0 result
        m = next(s for s in t.steps if s.text == "unit 0: TEXTURE_3D").changes[0].after
        dot = next(dict(s.details)["dot"] for s in t.steps if s.text == "unit 1: DOT_PRODUCT")
        assert float(dot) == pytest.approx(float(r.attrs["TEX1"][:3] @ np.array(
            [m[0], m[1], m[2]], np.float64)), rel=1e-6)
    else:
        # CND0 pairs give m = min(r, s, t) of t0, saturated; hardware precision (12 bits)
        r4 = next(s for s in t.steps if s.text.startswith("CND0 r4.sat")).changes[0].after[0]
        assert r4 == pytest.approx(min(1.0, float(np.clip(r.attrs["TEX0"][:3], -8, 8).min())),
                                   abs=2 ** -11)


@pytest.fixture(scope="module")
def mesh_file(tmp_path_factory, mesh):
    import meshio

    p = tmp_path_factory.mktemp("dp") / "box3.vtu"
    meshio.write(p, meshio.Mesh(mesh.points, [("tetra", mesh.cells)],
                                point_data={"radial": np.asarray(mesh.scalars)}))
    return str(p)


ARGS = ["--size", "64x64", "--table-size", "16", "--path", "radeon8500"]


def test_cli_prints_the_history(mesh_file, capsys):
    code = main(["debug-pixel", mesh_file, str(X), str(Y), *ARGS])
    out = capsys.readouterr().out
    assert code == 0
    assert f"pixel ({X}, {Y}) of 64x64 (image row {63 - Y} from the top); path radeon8500" in out
    assert "fragment 0: draw 0, primitive" in out and "SampleMap r0, r5.str" in out
    assert "framebuffer: (0, 0, 0, 0) -> " in out and "final pixel = " in out


def test_cli_hands_a_fragment_to_the_debugger(mesh_file, capsys, monkeypatch):
    import sys

    monkeypatch.setattr(sys, "stdin", io.StringIO("watch r5.b\nc\np r5\nq\n"))
    code = main(["debug-pixel", mesh_file, str(X), str(Y), *ARGS, "--fragment", "0", "--debug",
                 "--batch"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "fragment 0 at (32, 30)" in out and "watchpoint 1: r5.b:" in out


def test_cli_hands_a_vertex_to_the_debugger(mesh_file, capsys, monkeypatch):
    import sys

    monkeypatch.setattr(sys, "stdin", io.StringIO("c\nq\n"))
    code = main(["debug-pixel", mesh_file, str(X), str(Y), *ARGS, "--fragment", "1",
                 "--vertex", "2", "--batch"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "vertex 2 of 3" in out and "o[HPOS] = " in out and "o[TEX0] = " in out


@pytest.mark.parametrize("extra, message", [
    (["64", "10"], "outside the 64x64 image"),
    (["1", "2", "--debug"], "--debug and --vertex need --fragment N"),
    (["1", "2", "--fragment", "0", "--vertex", "3"], "--vertex wants 0, 1 or 2"),
    (["x", "2"], "X and Y must be integers"),
    (["32", "30", "--fragment", "99", "--debug"], "--fragment 99: the pixel has"),
])
def test_cli_errors(mesh_file, capsys, extra, message):
    code = main(["debug-pixel", mesh_file, *extra[:2], *ARGS, *extra[2:]])
    err = capsys.readouterr().err
    assert code == 2 and message in err, err


def test_pixel_fragment_debugger_in_a_pseudo_terminal(mesh_file):
    import sys

    from tests.gpuemu.test_cli import pty_session

    out = pty_session([sys.executable, "-c", "import sys; from celproj.cli import main; "
                       "sys.exit(main(sys.argv[1:]))", "debug-pixel", mesh_file, str(X), str(Y),
                       *ARGS, "--engine", "numpy", "--fragment", "0", "--debug"],
                      [(b"watch r5.b\n", [b"1: watch r5.b"]),
                       # r5.b = l/D: MUL in the slides' program, MAD with the default edge
                       # fix's texel-centred length axis (cellproj_radeon8500_edgefix.afs)
                       (b"c\n", [b" r5.b, r3.r, r4", b"watchpoint 1: r5.b:"]),
                       (b"s\n", [b"SampleMap r0, r5.str", b"pass 2 begins"]),
                       (b"quit\n", [])], timeout=120)
    assert b"fragment 0 at (32, 30)" in out


def window_depth_at(mesh, camera, tri, x, y):
    """float64 window depth of triangle ``tri`` (vertex rows) at the pixel centre: z is
    linear in window coordinates (GL 1.4 eq. 3.7 for depth)."""
    M, P = np.asarray(camera.modelview), np.asarray(camera.projection)
    vx, vy, vw, vh = camera.viewport
    clip = np.c_[mesh.points[tri], np.ones(3)] @ (P @ M).T
    ndc = clip[:, :3] / clip[:, 3:]
    win = np.c_[vx + (ndc[:, 0] + 1) * vw / 2, vy + (ndc[:, 1] + 1) * vh / 2, (ndc[:, 2] + 1) / 2]
    a, b, c = win
    T = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
    u, v = np.linalg.solve(T, np.array([x + 0.5 - a[0], y + 0.5 - a[1]]))
    return a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2])


def test_fragment_depth_is_the_window_depth_without_a_depth_buffer(history, mesh):
    # the cell-projection models have no depth buffer; the depth is still the fragment's
    assert history.settings["path"] in ("radeon8500", "geforce3")
    for r in history.fragments:
        tri = [v for k, v in enumerate(mesh.cells[r.cell]) if k != r.face]
        want = window_depth_at(mesh, history.camera, tri, X, Y)
        assert 0.05 < want < 0.95
        # vertices snap to 1/256 pixel (8 subpixel bits): with |dz/dx| ~ 0.01 per pixel that
        # moves z by up to ~4e-5; a depth of 0 (the defect this guards) is far outside
        assert r.depth == pytest.approx(want, abs=5e-5)
        assert r.depth_buffer is None


@pytest.fixture(scope="module")
def iso_history(mesh):
    lo, hi = mesh.scalar_range
    return pixel_history(20, 45, mesh, path="radeon8500", size=SIZE, model="iso",
                         iso=[(lo + hi) / 2], table_size=16, progress=False)


def test_alpha_and_depth_test_failures_are_reported(iso_history, mesh):
    h = iso_history
    assert h.problems == []
    outcomes = [r.outcome for r in h.fragments]
    assert "failed the alpha test" in outcomes and "failed the depth test" in outcomes
    dmax = float((1 << 24) - 1)
    for r in h.fragments:
        # AlphaFunc(GREATER, 0.5) on an 8-bit buffer compares 8-bit values (GL 1.4 4.1.4)
        passes_alpha = np.floor(float(r.rgba[3]) * 255 + 0.5) > np.floor(0.5 * 255 + 0.5)
        zq = np.floor(r.depth * dmax + 0.5)
        before, after = (np.round(np.float64(d) * dmax) for d in r.depth_buffer)
        if not passes_alpha:
            assert r.outcome == "failed the alpha test"
        elif zq >= before:                                       # DepthFunc(LESS)
            assert r.outcome == "failed the depth test"
        else:
            assert r.outcome == "passed" and after == zq
        if r.outcome != "passed":
            assert np.array_equal(r.before, r.after) and before == after
        tri = [v for k, v in enumerate(mesh.cells[r.cell]) if k != r.face]
        assert r.depth == pytest.approx(window_depth_at(mesh, h.camera, tri, 20, 45), abs=5e-5)


def test_history_text_names_the_failed_test(iso_history):
    from celproj.cli.debug_pixel import format_history

    text = format_history(iso_history)
    assert "    failed the alpha test: the framebuffer keeps (" in text
    assert "    failed the depth test: the framebuffer keeps (" in text
    assert "    depth buffer: 1 -> " in text
    assert "depth 0;" not in text
