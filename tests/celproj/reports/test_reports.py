"""celproj.reports: metrics against hand-computed values, the Pareto front, the sweep's
reproducibility, CSV round trip and the `celproj report` command."""
import io
import math

import numpy as np
import pytest

from celproj.reports import error_vs_time as evt
from celproj.reports.metrics import bounded, error_figures, psnr


# ------------------------------------------------------------------ metrics
def test_error_figures_hand_computed():
    ref = np.zeros((2, 5, 4))
    img = np.zeros((2, 5, 4))
    img[0, 0, 0] = 0.5           # red: one error of 0.5 in 10 pixels
    img[..., 3] = 0.1            # alpha: 0.1 everywhere
    f = error_figures(img, ref)
    assert f["rmse_r"] == pytest.approx(math.sqrt(0.25 / 10))
    assert f["max_r"] == 0.5 and f["rmse_g"] == 0.0 and f["max_b"] == 0.0
    assert f["rmse_a"] == pytest.approx(0.1) and f["max_a"] == pytest.approx(0.1)
    # p99 of red: 9 zeros and one 0.5 -> linear interpolation at rank 0.99 * 9 = 8.91
    assert f["p99_r"] == pytest.approx(0.91 * 0.5)
    mse = (0.25 + 10 * 0.01) / 40
    assert f["rmse"] == pytest.approx(math.sqrt(mse))
    assert f["psnr"] == pytest.approx(10 * math.log10(1 / mse))
    assert f["max"] == 0.5 and f["nan"] == 0 and f["inf"] == 0 and f["pixels"] == 10


def test_error_figures_nan_is_infinite_error():
    ref = np.zeros((2, 2, 4))
    img = np.zeros((2, 2, 4), np.float32)
    img[1, 1, 2] = np.nan
    img[0, 1, 1] = np.inf
    f = error_figures(img, ref)
    assert f["nan"] == 1 and f["inf"] == 1
    assert f["max"] == math.inf and f["rmse"] == math.inf and f["psnr"] == -math.inf
    assert f["rmse_r"] == 0.0 and f["max_b"] == math.inf


def test_metrics_edge_cases():
    assert psnr(0.0) == math.inf and psnr(0.01) == pytest.approx(20.0)
    assert bounded(np.array([0.0, 1.0])) and not bounded(np.array([1.1]))
    assert not bounded(np.array([np.nan]))
    with pytest.raises(ValueError, match=r"\(H, W, 4\)"):
        error_figures(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))


# ------------------------------------------------------------------ analysis
def test_pareto_front_and_targets():
    rows = [{"seconds": t, "rmse": e} for t, e in
            [(1.0, 0.1), (2.0, 0.05), (1.5, 0.2), (3.0, 0.05), (4.0, 0.001), (0.5, 0.3)]]
    # by hand: 0.5/0.3, 1.0/0.1, 2.0/0.05, 4.0/0.001; (1.5, 0.2) and (3.0, 0.05) dominated
    assert evt.pareto_front(rows) == [5, 0, 1, 4]
    best = dict(evt.best_for_targets(rows, targets=(0.5, 0.1, 0.01, 1e-4)))
    assert best == {0.5: 5, 0.1: 0, 0.01: 4, 1e-4: None}


def test_sweeps_cover_the_axes():
    short = evt.short_sweep()
    assert {s.path for s in short} == {"geforce3", "radeon8500", "float", "raycast"}
    assert {s.table_size for s in short if s.path == "geforce3"} >= {8, 16, 32, 64}
    assert {s.min_texture_size for s in short if s.path == "geforce3"} >= {8, 16, 32, 64}
    assert {s.precision for s in short if s.path == "radeon8500"} == {"hardware", "float"}
    assert len({s.size for s in short}) >= 2 and any(s.edge_fix for s in short)
    assert len(short) == len(set(short))
    full = evt.full_sweep()
    assert len(full) > 3 * len(short) and any(s.time_limit for s in full)
    # the float path has no table or minimum texture: one setting per size and edge fix
    assert len([s for s in full if s.path == "float" and s.model == "ea"]) == 6
    # the other models at the base setting, on every emulated path
    others = {(s.model, s.path) for s in short if s.model != "ea"}
    assert others == {(m, p) for m in ("mip", "iso") for p in ("geforce3", "radeon8500", "float")}
    assert all(s.model == "ea" for s in short + full if s.path == "raycast")
    with pytest.raises(ValueError, match="emission-absorption only"):
        evt.run_sweep("box:2", [evt.Setting("raycast", size=8, model="mip")], repeats=1)


def test_other_models_rows_accounting_and_report(tmp_path):
    # MIP leaves out the 3D table (one slice serves): measured by forcing it on, warm and
    # cold; the rows are against the MIP reference and kept off the EA plot and front.
    s = [evt.Setting("geforce3", 16, 32, "hardware", 16),
         evt.Setting("geforce3", 16, 32, "hardware", 16, model="mip"),
         evt.Setting("float", size=16, model="mip"),
         evt.Setting("radeon8500", 16, 32, "hardware", 16, model="iso")]
    rows = evt.run_sweep("box:2", s, repeats=1)
    by = {r["label"]: r for r in rows}
    mip = by["mip: geforce3 16px table 16 min 32"]
    assert mip["model"] == "mip" and mip["nan"] == 0 and 0 < mip["rmse"] < 0.1
    assert "3D table" in mip["left_out"]
    assert "(forced)" in mip["time_saved"] and "(forced-cold)" in mip["time_saved"]
    fl = by["mip: float 16px"]
    # the float path has no table to make 3D: that entry is not measured (and not forced)
    assert "3D table" in fl["left_out"] and "(forced-cold)" not in fl["time_saved"]
    assert "not measured" in fl["time_saved"]
    # the MIP reference is not the EA one: the EA image is far from it
    assert by["geforce3 16px table 16 min 32"]["rmse"] != mip["rmse"]
    assert evt.ea_rows(rows) == [rows[0]]
    # isosurfaces: the alpha-tested table alpha (0.5 .. 1) is compared as coverage, so what
    # is left is the RGBA8 colour: 0.9 is stored as round(229.5) = 230 of 255
    iso = by["iso: radeon8500 16px table 16"]
    assert iso["rmse_a"] == 0.0
    assert iso["max_r"] == pytest.approx(230 / 255 - 0.9, abs=1e-6)
    evt.write_report(rows, tmp_path / "report.md", mesh_label="box:2", command="test")
    md = (tmp_path / "report.md").read_text()
    assert "## Other optical models" in md and "mip: geforce3 16px" in md
    evt.write_csv(rows, tmp_path / "r.csv")
    assert [r["model"] for r in evt.read_csv(tmp_path / "r.csv")] == ["ea", "mip", "mip", "iso"]


# ------------------------------------------------------------------ the sweep
TINY = [evt.Setting("geforce3", 16, 32, "hardware", 16), evt.Setting("geforce3", 8, 8, "hardware", 16),
        evt.Setting("radeon8500", 16, 32, "float", 16), evt.Setting("float", size=16)]


def test_sweep_is_reproducible(tmp_path):
    a = evt.run_sweep("box:2", TINY, repeats=1, accounting=False)
    b = evt.run_sweep("box:2", TINY, repeats=1, accounting=False)
    keys = ["rmse", "max", "p99", "psnr"] + [f"{f}_{c}" for f in ("rmse", "max", "p99")
                                             for c in "rgba"]
    for ra, rb in zip(a, b):
        assert ra["label"] == rb["label"]
        for k in keys:
            assert ra[k] == rb[k], (ra["label"], k)
    # the errors are real: the float path is far more accurate than an 8^3 table
    by = {r["label"]: r for r in a}
    assert by["float 16px"]["rmse"] < by["geforce3 16px table 8 min 8"]["rmse"]
    assert all(0 < r["rmse"] < 0.2 and r["nan"] == 0 for r in a)
    # CSV round trip keeps the errors bit for bit
    evt.write_csv(a, tmp_path / "results.csv")
    back = evt.read_csv(tmp_path / "results.csv")
    assert [r["rmse"] for r in back] == [r["rmse"] for r in a]
    assert set(evt.CSV_COLUMNS) <= set(back[0])


def test_error_vs_time_writes_outputs_and_accounting(tmp_path):
    rows = evt.error_vs_time("box:2", tmp_path, settings=TINY[2:], repeats=1)
    for name in ("results.csv", "error_vs_time.png", "report.md"):
        assert (tmp_path / name).stat().st_size > 100
    md = (tmp_path / "report.md").read_text()
    assert "Pareto" in md and "float 16px" in md and "error_vs_time.png" in md
    fl = [r for r in rows if r["path"] == "float"][0]
    assert "pre-integration table" in fl["left_out"]
    assert math.isfinite(fl["time_saved_s"]) and "isolated" in fl["time_saved"]
    # ea on the float path: depth buffer and lighting measured by forcing them on
    assert "depth buffer (no depth test): " in fl["time_saved"]
    assert fl["time_saved"].count("(forced)") == 2 and "not measured" not in fl["time_saved"]
    assert "time saved per left-out part" in md


@pytest.mark.slow
def test_raycast_in_the_sweep():
    s = [evt.Setting("raycast", size=16, passes=1), evt.Setting("raycast", size=16)]
    rows = evt.run_sweep("box:2", s, repeats=1, accounting=False)
    assert rows[0]["rmse"] > rows[1]["rmse"] and rows[0]["seconds"] < rows[1]["seconds"]


# ------------------------------------------------------------------ CLI
def test_cli_registered():
    from celproj import cli

    p = cli.build_parser()
    assert "report" in cli._SUBCOMMANDS
    args = p.parse_args(["report", "stability", "--list"])
    out = io.StringIO()
    assert cli._SUBCOMMANDS["report"][1].__call__ is not None
    from celproj.cli.report import report_command
    assert report_command(args, out=out) == 0
    assert "stiff_extinction" in out.getvalue() and "nz_below_zero" in out.getvalue()


def test_cli_bad_arguments():
    from celproj import cli
    from celproj.cli.report import report_command

    p = cli.build_parser()
    err = io.StringIO()
    args = p.parse_args(["report", "stability", "--case", "nope"])
    assert report_command(args, err=err) == 2
    assert "unknown case" in err.getvalue()
    args = p.parse_args(["report", "error-vs-time", "--view", "1"])
    err = io.StringIO()
    assert report_command(args, err=err) == 2 and "AZIMUTH" in err.getvalue()


def test_update_doc_block(tmp_path):
    from celproj.reports import update_doc_block

    page = tmp_path / "page.md"
    page.write_text("a\n<!-- BEGIN celproj report x -->\nold\n<!-- END celproj report x -->\nb\n")
    assert update_doc_block(page, "x", "new | table\n")
    assert page.read_text() == ("a\n<!-- BEGIN celproj report x -->\nnew | table\n"
                                "<!-- END celproj report x -->\nb\n")
    assert not update_doc_block(page, "y", "z")


def test_cli_doc_must_exist(tmp_path):
    from celproj import cli
    from celproj.cli.report import report_command

    args = cli.build_parser().parse_args(["report", "stability", "--doc", str(tmp_path / "no.md")])
    err = io.StringIO()
    assert report_command(args, err=err) == 2 and "no such file" in err.getvalue()


# ------------------------------------------------------------------ run-time accounting
@pytest.mark.parametrize("model, extra, forced_parts", [
    ("emission", {}, {"sort", "depth_buffer", "lighting"}),
    ("iso", {"iso": [0.3, 0.6], "view": (90.0, 0.0)}, {"sort", "lighting", "blending",
                                                       "table_3d"}),
])
def test_accounting_measures_every_left_out_part_by_forcing_it(model, extra, forced_parts):
    from celproj.mesh import generators
    from celproj.projection.renderer import Renderer
    from celproj.projection.options import left_out_part
    from celproj.reports.accounting import time_saved, total_saved

    mesh = generators.box(2, field=lambda x, y, z: x)
    r = Renderer(mesh)
    kw = dict(size=(16, 16), path="geforce3", model=model, progress=False,
              **{"view": (30.0, 20.0), **extra})
    res = r.render(**kw)
    lo = res.stats["left_out"]
    entries = time_saved(lo, mesh, res.camera, repeats=2, renderer=r, render_kwargs=kw)
    forced = {left_out_part(e["part"]) for e in entries if e["method"] == "forced"}
    assert forced == forced_parts
    for e in entries:
        if e["method"] == "forced":
            assert math.isfinite(e["seconds"])
            assert e["base_seconds"] > 0 and e["forced_seconds"] > 0
            assert e["seconds"] == pytest.approx(e["forced_seconds"] - e["base_seconds"])
    # every left-out part has a measured figure
    for t in lo:
        es = [e for e in entries if e["part"] == t]
        assert es, t
        assert any(e["seconds"] is not None for e in es), t
    # the 3D table: per frame (warm) and with the table built every render (cold)
    t3 = [e for e in entries if left_out_part(e["part"]) == "table_3d"]
    assert [e["method"] for e in t3] == (["forced", "forced-cold"] if model == "iso" else [])
    for e in t3:
        assert math.isfinite(e["seconds"]) and e["forced_seconds"] > 0
    # the sort is forced and also timed alone; the total counts it once
    sort = [e for e in entries if left_out_part(e["part"]) == "sort"]
    assert [e["method"] for e in sort] == ["forced", "isolated"]
    assert total_saved(entries) == pytest.approx(
        sum(e["seconds"] for e in entries if e["method"] == "forced"))
