"""VTK's mappers as peers in the error-against-time report (celproj.reports.peers)."""
from __future__ import annotations

import io

import numpy as np
import pytest

from celproj.reports import error_vs_time as evt
from celproj.reports import peers


def test_sizes_sweep_covers_every_axis_at_every_size():
    sw = evt.sizes_sweep((512, 800), peers=False)
    assert len(sw) == len(set(sw))
    for n in (512, 800):
        at = [s for s in sw if s.size == n]
        for path in ("geforce3", "radeon8500"):
            ea = [s for s in at if s.path == path and s.model == "ea"]
            assert {s.table_size for s in ea} == {8, 16, 32, 64, 128}
            assert {s.precision for s in ea} == {"hardware", "float"}
            assert any(s.edge_fix for s in ea)
        assert {s.min_texture_size for s in at if s.path == "geforce3"} == {8, 16, 32, 64}
        assert {s.edge_fix for s in at if s.path == "float" and s.model == "ea"} == {False, True}
        assert {s.passes for s in at if s.path == "raycast"} == {1, 2, 4, 8, 16, 32, 64, None}
        assert {(s.model, s.path) for s in at if s.model != "ea"} == {
            (m, p) for m in evt.OTHER_MODELS for p in ("geforce3", "radeon8500", "float")}
    assert not any(s.path in evt.PEER_SERIES for s in sw)
    with_peers = evt.sizes_sweep((512,), peers=True)
    assert [s.label() for s in with_peers if s.path in evt.PEER_SERIES] == [
        "VTK projected tetrahedra 512px", "VTK unstructured ray cast 512px"]


def test_peers_default_follows_vtk(monkeypatch):
    monkeypatch.setattr(peers, "have_vtk", lambda: False)
    assert evt.peer_settings([64]) == [] and evt.peer_settings([64], True) != []
    assert not any(s.path in evt.PEER_SERIES for s in evt.full_sweep())
    # the short sweep has no peers unless asked
    monkeypatch.setattr(peers, "have_vtk", lambda: True)
    assert not any(s.path in evt.PEER_SERIES for s in evt.short_sweep())
    assert {s.path for s in evt.full_sweep()} >= set(evt.PEER_SERIES)
    with pytest.raises(ValueError, match="emission-absorption only"):
        evt._dedupe([evt.Setting("vtk-pt", size=8, model="mip")])


def _row(label, series, size, seconds, rmse):
    return {"label": label, "series": series, "path": series, "model": "ea", "size": size,
            "seconds": seconds, "rmse": rmse, "max": rmse * 10, "p99": rmse * 3, "psnr": 40.0,
            "nan": 0, "inf": 0, "repeats": 3, "left_out": "", "error": "",
            **{f"rmse_{c}": rmse for c in "rgba"}}


def test_report_lists_peers_apart_from_the_front(tmp_path):
    rows = [_row("geforce3 a", "geforce3", 64, 1.0, 0.01),
            _row("float b", "float", 64, 2.0, 0.001),
            _row("VTK projected tetrahedra 64px", "vtk-pt", 64, 0.5, 0.005),
            _row("VTK unstructured ray cast 64px", "vtk-rc", 64, 0.1, 0.0001)]
    evt.write_report(rows, tmp_path / "report.md", mesh_label="m", command="c")
    md = (tmp_path / "report.md").read_text()
    assert "## Peers (VTK)" in md
    # the peers are not celproj settings: the fastest setting per target ignores them
    # (the ray cast peer would win every target otherwise)
    targets = md.split("## All settings")[0]
    assert "VTK" not in targets.split("PSNR (dB) |", 1)[1]
    peer_lines = [ln for ln in md.splitlines() if ln.startswith("| VTK")]
    # PT (0.005): the fastest celproj row at most as inaccurate is "float b", 2.0 / 0.5 = 4x
    assert "float b (2 s) | 4.00x |" in peer_lines[0]
    assert "(none)" in peer_lines[1]
    evt.plot(rows, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_cli_sizes_bad_arguments():
    from celproj import cli
    from celproj.cli.report import report_command

    p = cli.build_parser()
    for argv, msg in ((["--sizes", "a,b"], "integers"), (["--sizes", "2"], "between"),
                      (["--sizes", "64", "--full"], "own sweep")):
        err = io.StringIO()
        args = p.parse_args(["report", "error-vs-time"] + argv)
        assert report_command(args, err=err) == 2 and msg in err.getvalue(), err.getvalue()


vtk = pytest.importorskip("vtkmodules.vtkRenderingCore", reason="VTK not installed (peers extra)")


def test_vtk_camera_matches_celproj_camera():
    # VTK computes its own matrices from the camera set from ours: they must be ours
    import vtk as _vtk
    from celproj.mesh.generators import box
    from celproj.projection.camera import Camera, ViewCamera

    m = box(3)
    for cam in (Camera.orbit(m.bounds, 64, 64, 30.0, 20.0),
                Camera.orbit(m.bounds, 64, 64, -75.0, 55.0)):
        vc = _vtk.vtkCamera()
        peers.set_vtk_camera(vc, cam)
        mv = np.array([[vc.GetModelViewTransformMatrix().GetElement(i, j) for j in range(4)]
                       for i in range(4)])
        pr = np.array([[vc.GetProjectionTransformMatrix(1.0, -1, 1).GetElement(i, j)
                        for j in range(4)] for i in range(4)])
        np.testing.assert_allclose(mv, cam.modelview, atol=1e-9)
        np.testing.assert_allclose(pr, cam.projection, atol=1e-9)
    # a perspective camera too (VTK's view angle and clipping range)
    v = ViewCamera(position=(2.0, -3.0, 1.5), focal_point=(0.5, 0.5, 0.5), view_up=(0, 0, 1),
                   view_angle=35.0, parallel_projection=False, clipping_range=(1.0, 9.0))
    cam = v.to_camera(64, 64)
    vc = _vtk.vtkCamera()
    peers.set_vtk_camera(vc, cam)
    assert vc.GetViewAngle() == pytest.approx(35.0, abs=1e-9)
    assert vc.GetClippingRange() == pytest.approx((1.0, 9.0), rel=1e-9)
    pr = np.array([[vc.GetProjectionTransformMatrix(1.0, -1, 1).GetElement(i, j)
                    for j in range(4)] for i in range(4)])
    np.testing.assert_allclose(pr, cam.projection, atol=1e-9)


def test_vtk_peers_render_the_reference_image():
    # VTK's projected tetrahedra on a small box: the same picture as the exact reference
    # (its own error is that of its 8-bit framebuffer and per-cell approximations)
    import celproj
    from celproj.mesh.generators import box
    from celproj.optics.transfer import default_tf
    from celproj.projection.camera import Camera
    from celproj.reports.metrics import error_figures

    m = box(4)
    tf = default_tf(m)
    cam = Camera.orbit(m.bounds, 48, 48, 30.0, 20.0)
    ref = celproj.Renderer(m).render(path="reference", tf=tf, camera=cam, size=(48, 48),
                                     progress=False).pixels
    img, info = peers.render_vtk(m, tf, cam, 48, "vtk-pt", repeats=1)
    assert img.shape == (48, 48, 4) and img.dtype == np.float32 and info["seconds"] > 0
    f = error_figures(img, ref)
    assert f["rmse"] < 0.02, f
    # coverage agrees (alpha from the black/white pair); a flipped image would not
    cover, ref_cover = img[..., 3] > 0.02, ref[..., 3] > 0.02
    assert (cover == ref_cover).mean() > 0.97
    assert error_figures(img[::-1].copy(), ref)["rmse"] > 2 * f["rmse"]
    with pytest.raises(ValueError, match="kind"):
        peers.render_vtk(m, tf, cam, 8, "vtk-xx")
