"""Peak memory and seconds per frame of large meshes: the box of ``bench_peers.py`` at n = 32
(163,840 cells) and n = 64 (1,310,720 cells), 512x512, ``--path geforce3`` and ``float``.

Each case runs in a process of its own, so its peak RSS (``resource.getrusage``,
``ru_maxrss``) is the whole process's: interpreter, Numba kernels, the mesh built, its
connectivity, the cell table, the visibility order and the draws. The frame time is the best
warm frame of ``repeats`` after one untimed frame (which compiles and builds the table);
the vertex invocations are the pipeline's count (``stats["counts"]["vertices"]``).

Run: ``python benchmarks/bench_memory.py [--n 32,64] [--paths geforce3,float] [--repeats 2]``
or ``python -m pytest benchmarks/bench_memory.py -m benchmark -s``. ``--no-precull`` culls in GL
only; ``--whole-arrays`` binds the whole mesh's 12-vertex arrays instead of each draw's own
(``Renderer.stream_arrays = False``), as before the arrays were streamed.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))


def worker(n, path, size, repeats, precull, whole):
    sys.path.insert(0, HERE)
    import bench_peers as bp

    import celproj

    t = time.perf_counter()
    mesh = bp.scene(n)
    cam = bp.camera(mesh, size)
    tf = bp.transfer_function()
    r = celproj.Renderer(mesh)
    mesh_s = time.perf_counter() - t
    kw = {} if precull else {"precull": False}
    if whole:
        r.stream_arrays = False
    t = time.perf_counter()
    res = r.render(path=path, tf=tf, camera=cam, progress=False, **kw)
    first = time.perf_counter() - t
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        res = r.render(path=path, tf=tf, camera=cam, progress=False, **kw)
        best = min(best, time.perf_counter() - t)
    c = res.stats["counts"]
    print(json.dumps({"n": n, "path": path, "cells": int(mesh.n_cells), "mesh_s": mesh_s,
                      "first_s": first, "seconds": best, "vertices": c["vertices"],
                      "fragments": c["fragments"], "back_faces": c.get("back_faces"),
                      "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def bench(ns=(32, 64), paths=("geforce3", "float"), size=512, repeats=2, precull=True,
          whole=False, out=sys.stdout):
    rows = []
    print(f"{'cells':>9s} {'path':9s} {'s/frame':>8s} {'first s':>8s} {'peak MB':>8s} "
          f"{'vertices':>10s} {'fragments':>10s}", file=out)
    for n in ns:
        for path in paths:
            cmd = [sys.executable, __file__, "--worker", "--n", str(n), "--paths", path,
                   "--size", str(size), "--repeats", str(repeats)]
            cmd += [] if precull else ["--no-precull"]
            cmd += ["--whole-arrays"] if whole else []
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode:
                print(f"n={n} {path}: failed\n{p.stderr[-2000:]}", file=out)
                continue
            row = json.loads(p.stdout.strip().splitlines()[-1])
            rows.append(row)
            print(f"{row['cells']:9d} {path:9s} {row['seconds']:8.2f} {row['first_s']:8.2f} "
                  f"{row['peak_rss_mb']:8.0f} {row['vertices']:10d} {row['fragments']:10d}",
                  file=out, flush=True)
    return rows


@pytest.mark.benchmark
def test_bench_memory():
    rows = bench(ns=tuple(int(v) for v in os.environ.get("MEMORY_N", "32,64").split(",")))
    assert rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="32,64")
    ap.add_argument("--paths", default="geforce3,float")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--no-precull", action="store_true")
    ap.add_argument("--whole-arrays", action="store_true")
    ap.add_argument("--worker", action="store_true")
    a = ap.parse_args()
    if a.worker:
        worker(int(a.n), a.paths, a.size, a.repeats, not a.no_precull, a.whole_arrays)
    else:
        bench(tuple(int(v) for v in a.n.split(",")), tuple(a.paths.split(",")), a.size,
              a.repeats, not a.no_precull, a.whole_arrays)
