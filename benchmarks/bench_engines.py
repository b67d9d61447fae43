"""The fused engine against the staged one, per phase, on the peers' box (one run, one process).

The scene is ``benchmarks/bench_peers.py``'s: a box of ``(n - 1)^3`` voxels cut 5 tetrahedra
each (n = 32: 148,955 cells) with two blobs in a shell, its transfer function and camera,
512x512, emission-absorption. For each path the staged engine (``engine="numba"``: every
stage over the whole draw, results in arrays) and the fused engine (the default: one routine
per draw state, fragments straight into the framebuffer) render alternately, warm (one
untimed render each first), ``repeats`` times; printed: the median of each phase
(``stats["times"]``), the frame, fragments per second, cells per second, and whether the two
engines' images are equal bit for bit.

Run: ``python benchmarks/bench_engines.py [--n 32] [--size 512] [--repeats 3]`` or
``python -m pytest benchmarks/bench_engines.py -m benchmark -s``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

PHASES = ("setup", "sort", "vertex", "raster", "fragment", "blend", "fused", "fetch")


def bench(n=32, size=512, repeats=3, paths=("geforce3", "float"), out=sys.stdout):
    import celproj
    from bench_peers import camera, scene, transfer_function

    mesh = scene(n)
    cam = camera(mesh, size)
    tf = transfer_function()
    r = celproj.Renderer(mesh)
    rows = []
    for path in paths:
        kw = dict(path=path, tf=tf, camera=cam, size=(size, size), progress=False)
        imgs, runs = {}, {"numba": [], "fused": []}
        for eng in runs:
            imgs[eng] = r.render(engine=eng, **kw)                  # warm: compile, tables
        for _ in range(repeats):
            for eng in runs:
                t0 = time.perf_counter()
                res = r.render(engine=eng, **kw)
                runs[eng].append((time.perf_counter() - t0, res.stats))
        same = np.array_equal(imgs["numba"].pixels.view(np.uint32),
                              imgs["fused"].pixels.view(np.uint32))
        print(f"{path}: {mesh.n_cells} cells, {size}x{size}, median of {repeats}; "
              f"images bit-identical: {same}", file=out)
        print(f"  {'engine':7s} " + " ".join(f"{p:>8s}" for p in PHASES)
              + f" {'frame':>8s} {'Mfrag/s':>8s} {'cells/s':>9s}", file=out)
        for eng, rs in runs.items():
            med = {p: float(np.median([s["times"].get(p, 0.0) for _, s in rs])) for p in PHASES}
            frame = float(np.median([t for t, _ in rs]))
            frags = rs[0][1]["counts"].get("fragments", 0)
            row = {"path": path, "engine": eng, **med, "frame": frame, "fragments": frags,
                   "mfrag_s": frags / frame / 1e6, "cells_s": mesh.n_cells / frame,
                   "engines": dict(rs[0][1].get("engines", {})), "identical": same}
            rows.append(row)
            print(f"  {eng:7s} " + " ".join(f"{med[p]:8.3f}" for p in PHASES)
                  + f" {frame:8.3f} {row['mfrag_s']:8.2f} {row['cells_s']:9.0f}"
                  + f"  {row['engines']}", file=out)
    return rows


@pytest.mark.benchmark
def test_bench_engines():
    rows = bench(n=int(os.environ.get("PEERS_N", 32)))
    assert all(r["identical"] for r in rows)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--paths", default="geforce3,float")
    a = ap.parse_args()
    bench(a.n, a.size, a.repeats, tuple(a.paths.split(",")))
