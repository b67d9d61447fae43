"""Sort-last rendering on a Dask LocalCluster of 1, 2 and 4 worker processes (issue 17).

Run: ``.venv/bin/python -m pytest benchmarks/bench_distributed.py -m benchmark -s`` (or
``.venv/bin/python benchmarks/bench_distributed.py [CELLS [SIZE]]``). Needs the
``distributed`` extra.

A generated box (:func:`celproj.mesh.generators.box` with jittered interior vertices, so the
k-d planes cut cells) is rendered on the float path, emission-absorption, at ``SIZE`` x
``SIZE``: once in this process (the baseline), then sort-last with one brick per worker on
LocalClusters of 1, 2 and 4 workers (one thread each, ``GPUEMU_THREADS=1`` everywhere, so
the baseline and every worker draw with one thread). Per cluster it reports the partition and
scatter (once per mesh), the wall time of a warm frame (median of ``REPEATS``; the first frame
on a cluster compiles or loads the kernels on each worker), the slowest and the summed brick
render (and the same bricks rendered one after the other in this process: the work each
worker gets, free of the contention of workers for this machine's cores), the bytes of brick
images the composite moves (``K * W * H * 16``), and the speed-up
against the baseline. Then the cost model fitted to these numbers
(docs/distributed.md) predicts a 10M-tetrahedron box.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np
import pytest

REPEATS = 3


def _median(xs):
    return float(np.median(np.asarray(xs, np.float64)))


def bench(cells: int = 100_000, size: int = 256, workers=(1, 2, 4), out=sys.stdout) -> dict:
    os.environ["GPUEMU_THREADS"] = "1"            # this process and (inherited) the workers
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    import dask.distributed as dd

    from celproj.distributed.scheduler import local_cluster
    from celproj.distributed.sortlast import SortLastScene
    from celproj.mesh.generators import box
    from celproj.projection.renderer import Renderer

    mesh = box(cells=cells, field="radial", jitter=0.3, seed=1)
    kw = dict(path="float", model="ea", size=(size, size))
    r = Renderer(mesh)
    r.render(progress=False, **kw)                                    # compile, arrays

    def timed(kw):
        ts = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            res = r.render(progress=False, **kw)
            ts.append(time.perf_counter() - t0)
        return _median(ts), res
    baseline, ref = timed(kw)
    half, ref_half = timed({**kw, "size": (size // 2, size // 2)})
    frags = (int(ref.stats["counts"]["fragments"]), int(ref_half.stats["counts"]["fragments"]))
    print(json.dumps({"case": "single process", "cells": mesh.n_cells, "size": size,
                      "seconds": round(baseline, 3), "fragments": frags[0],
                      "half_size_seconds": round(half, 3), "half_size_fragments": frags[1]}),
          file=out, flush=True)
    rows = []
    for w in workers:
        cluster = local_cluster(w)
        client = dd.Client(cluster)
        try:
            t0 = time.perf_counter()
            scene = SortLastScene(mesh, w, client=client)
            setup = time.perf_counter() - t0
            t0 = time.perf_counter()
            scene.render(**kw)                                        # kernels on each worker
            first = time.perf_counter() - t0
            walls, bricks = [], []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                res = scene.render(**kw)
                walls.append(time.perf_counter() - t0)
                bricks.append(res.stats["sort_last"]["brick_seconds"])
            # the same bricks rendered one after the other in this process (no contention
            # between workers for the cores): the work the partition hands each worker
            alone = SortLastScene(mesh, w)
            alone.render(**kw)
            seq = [alone.render(**kw).stats["sort_last"]["brick_seconds"] for _ in range(2)]
            d = np.abs(res.pixels.astype(np.float64) - ref.pixels)
            slb = res.stats["sort_last"]
            wall = _median(walls)
            row = {"workers": w, "bricks": w, "cells": mesh.n_cells,
                   "brick_cells": slb["cells"], "cells_cut": slb["cells_cut"],
                   "partition_s": round(scene.info["seconds"], 3),
                   "scatter_s": round(scene.info["scatter_seconds"], 3),
                   "setup_s": round(setup, 3), "first_frame_s": round(first, 3),
                   "frame_s": round(wall, 3),
                   "max_brick_s": round(_median([max(b) for b in bricks]), 3),
                   "sum_brick_s": round(_median([sum(b) for b in bricks]), 3),
                   "alone_max_brick_s": round(_median([max(b) for b in seq]), 3),
                   "alone_sum_brick_s": round(_median([sum(b) for b in seq]), 3),
                   "image_bytes": int(w * size * size * 16),
                   "speedup": round(baseline / wall, 2),
                   "max_diff": float(d.max()), "p99_diff": float(np.quantile(d, 0.99))}
            rows.append(row)
            print(json.dumps(row), file=out, flush=True)
        finally:
            client.close()
            cluster.close()
    model = cost_model((baseline, half), frags, mesh.n_cells, rows, size)
    print(json.dumps({"model": model}), file=out, flush=True)
    return {"baseline_s": baseline, "rows": rows, "model": model}


def cost_model(times, frags, n: int, rows, size: int, target_cells: int = 10_000_000,
               target_size: int = 800) -> dict:
    """The frame time of K bricks: ``max brick + K images + composite`` with a brick's render
    ``a * cells + f * fragments`` (``a``, ``f`` fitted to the single-process frames at two
    image sizes, the same mesh: the cell part does not change with the size, the fragment
    part does), the image part (round trips, ``K * W * H * 16`` bytes, the composites) per
    image byte from the largest cluster measured; once per mesh the partition and the scatter
    (per cell). For the target: fragments scale with the pixels and with the cells a ray
    crosses, ``N ** (1/3)`` for a box; a balanced partition gives each brick ``1 / K`` of both."""
    (t1, t2), (f1, f2) = times, frags
    f = (t1 - t2) / (f1 - f2) if f1 != f2 else 0.0                 # s per fragment
    f = max(f, 0.0)
    a = max(t1 - f * f1, 0.0) / n                                   # s per cell
    big = max(rows, key=lambda r: r["workers"])
    per_byte = max(big["frame_s"] - big["max_brick_s"], 0.0) / big["image_bytes"]
    part = max(r["partition_s"] for r in rows) / n
    scat = big["scatter_s"] / n
    frag_t = f1 * (target_size / size) ** 2 * (target_cells / n) ** (1.0 / 3.0)
    out = {"per_cell_s": a, "per_fragment_s": f, "per_image_byte_s": per_byte,
           "per_cell_partition_s": part, "per_cell_scatter_s": scat,
           "target_cells": target_cells, "target_size": target_size,
           "target_fragments": int(frag_t), "predicted": []}
    for k in (1, 2, 4, 8, 16, 32):
        brick = (a * target_cells + f * frag_t) / k
        images = per_byte * k * target_size * target_size * 16
        out["predicted"].append({
            "bricks": k, "once_s": round((part + scat) * target_cells, 1),
            "frame_s": round(brick + images, 1), "brick_s": round(brick, 1),
            "images_s": round(images, 2),
            # the vertex arrays: 12 vertices x (3 float32 attributes x 16 bytes + an int64
            # cell index) + the float64 face normals (4 x 3 x 8) = 768 bytes per cell
            "brick_arrays_gb": round(target_cells / k * 768 / 1e9, 2)})
    return out


@pytest.mark.benchmark
def test_bench_distributed():
    pytest.importorskip("dask.distributed")
    res = bench()
    assert all(r["p99_diff"] <= 1e-3 for r in res["rows"])
    assert math.isfinite(res["baseline_s"])


if __name__ == "__main__":
    a = [int(x) for x in sys.argv[1:]]
    bench(*a)
