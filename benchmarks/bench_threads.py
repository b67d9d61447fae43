"""Warm cell projection (combustion chamber, GeForce3 path) with the lane-parallel kernels on
one thread and on all of this process's CPUs, interleaved in one process.

Run: ``.venv/bin/python -m pytest benchmarks/bench_threads.py -m benchmark -s`` (or
``.venv/bin/python benchmarks/bench_threads.py [SIZE] [REPEATS]``). ``GPUEMU_THREADS`` is
read at every kernel call, so the two settings alternate render by render on the same warm
process; the best of the repeats is reported per setting, with its phase times, and the
images are checked to be identical bit for bit.
"""
import json
import os
import sys

import numpy as np
import pytest

PHASES = ("vertex", "raster", "fragment", "blend", "fused", "fetch", "total")


def bench(size: int = 512, repeats: int = 3, out=sys.stdout) -> dict:
    from celproj.projection.renderer import Renderer

    from gpuemu.runtime import thread_count

    saved = os.environ.get("GPUEMU_THREADS")
    os.environ.pop("GPUEMU_THREADS", None)
    many = thread_count()
    r = Renderer(None)
    r.render(size=(64, 64), path="geforce3", progress=False)      # compile / load kernels
    best, images = {}, {}
    try:
        for _ in range(repeats):
            for label, threads in (("1", 1), (str(many), many)):
                os.environ["GPUEMU_THREADS"] = str(threads)
                res = r.render(size=(size, size), path="geforce3", progress=False)
                t = res.stats["times"]
                if label not in best or t["total"] < best[label]["total"]:
                    best[label] = {k: round(t[k], 3) for k in PHASES}
                images[label] = np.ascontiguousarray(res.pixels).view(np.uint32).copy()
    finally:
        if saved is None:
            os.environ.pop("GPUEMU_THREADS", None)
        else:
            os.environ["GPUEMU_THREADS"] = saved
    cells = r.mesh.n_cells
    rows = {k: {"threads": int(k), "cells_per_s": round(cells / v["total"]), **v}
            for k, v in best.items()}
    for row in rows.values():
        print(json.dumps({"size": size, **row}), file=out)
    same = all(np.array_equal(images["1"], v) for v in images.values())
    print(json.dumps({"images_identical": bool(same),
                      "speedup": round(best["1"]["total"] / best[str(many)]["total"], 3)}),
          file=out)
    return {"rows": rows, "identical": same}


@pytest.mark.benchmark
def test_bench_threads():
    res = bench(512, 2)
    assert res["identical"]


if __name__ == "__main__":
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 512
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    bench(size, reps)
