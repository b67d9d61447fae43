"""The multi-pass ray caster (celproj.raycast) against the cell projection on the same meshes
and views: wall time of a frame, passes, rays alive, fragments shaded and instructions
executed, and the error of each against the float64 reference renderer.

Run as a script (``python benchmarks/bench_raycast.py [--size 128] [--mesh box8|scene]``) or
through pytest (``pytest benchmarks/bench_raycast.py -m benchmark -s``). The first frame of
each configuration compiles the Numba kernels; the times reported are of a second frame.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pytest

from celproj.mesh import generators
from celproj import raycast
from celproj.projection.renderer import Renderer
from celproj.optics.transfer import default_tf
from celproj.mesh.load import load_mesh

MESHES = {
    "box8": lambda: generators.box(8),
    "notched8": lambda: generators.notched_box(8),
    "scene": lambda: load_mesh(None),
}


def _timed(fn, repeat=2):
    out = None
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best


def compare(mesh_name: str = "box8", size: int = 128, view=(30.0, 20.0), reference=True,
            out=print) -> dict:
    """Render one mesh and view with the ray caster (default options, with and without the
    early depth test, RGBA8 and float tables) and the cell projection's ``float`` and
    ``geforce3`` paths; print and return the numbers."""
    mesh = MESHES[mesh_name]()
    enc = raycast.encode_mesh(mesh)
    rows = {}
    for label, kw in (("raycast", {}), ("raycast, no early depth", {"early_depth_test": False}),
                      ("raycast, float table", {"table_format": "float32"}),
                      ("raycast, ERT 0.99", {"opacity_threshold": 0.99})):
        res, sec = _timed(lambda: raycast.render_raycast(mesh, size=(size, size), view=view,
                                                          encoded=enc, **kw))
        rows[label] = (res, sec)
    rend = Renderer(mesh)
    for path in ("float", "geforce3"):
        res, sec = _timed(lambda: rend.render(size=(size, size), view=view, path=path,
                                              progress=False))
        rows[f"cell projection, {path}"] = (res, sec)
    ref = None
    if reference:
        from celproj.reference import render_reference
        cam = rows["raycast"][0].camera
        ref, _ = render_reference(mesh, cam, default_tf(mesh))
    result = {}
    out(f"{mesh_name}: {mesh.n_cells} cells, {size}x{size}, view {view}")
    out(f"{'renderer':32s} {'seconds':>8s} {'passes':>6s} {'shaded':>10s} {'instructions':>13s} "
        f"{'max err':>9s} {'rms err':>9s}")
    for label, (res, sec) in rows.items():
        rc = res.stats.get("raycast", {})
        shaded = sum(rc.get("fragments_shaded", {}).values()) if rc else \
            res.stats["counts"]["fragments"]
        instr = rc.get("instructions_total", 0)
        err = rms = float("nan")
        if ref is not None:
            d = np.abs(res.pixels.astype(np.float64) - ref)
            err, rms = float(d.max()), float(np.sqrt(np.mean(d ** 2)))
        out(f"{label:32s} {sec:8.3f} {rc.get('passes', 0):6d} {shaded:10d} {instr:13d} "
            f"{err:9.5f} {rms:9.5f}")
        result[label] = {"seconds": sec, "passes": rc.get("passes"), "shaded": shaded,
                         "instructions": instr, "max_err": err, "rms_err": rms}
    return result


@pytest.mark.benchmark
def test_bench_raycast_vs_cell_projection():
    r = compare("box8", 96)
    assert r["raycast"]["max_err"] < 0.02


@pytest.mark.benchmark
def test_bench_raycast_nonconvex():
    r = compare("notched8", 96, view=(90.0, 10.0))
    assert r["raycast"]["max_err"] < 0.02


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="box8", choices=sorted(MESHES))
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--no-reference", action="store_true")
    a = ap.parse_args(argv)
    compare(a.mesh, a.size, reference=not a.no_reference)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
