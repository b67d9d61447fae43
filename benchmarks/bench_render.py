"""Cell projection of the combustion chamber (215,040 cells), emission-absorption, per path.

Run: ``.venv/bin/python -m pytest benchmarks/bench_render.py -m benchmark -s`` (or
``.venv/bin/python benchmarks/bench_render.py [SIZE ...]``). Prints cells per second and the
time of each phase; the first render of a process also compiles the Numba kernels, so every
case is rendered twice and the second (warm) run is reported. For scale: a 2003 Quadro FX 3000
ran this method at 0.6-0.7 million cells per second at 800x800.
"""
import json
import sys
import time

import pytest

PHASES = ("setup", "sort", "vertex", "raster", "fragment", "blend", "fused", "fetch", "total")


def bench(sizes=(512, 800), paths=("geforce3", "radeon8500", "float"), out=sys.stdout):
    from celproj.projection.renderer import Renderer

    t0 = time.perf_counter()
    r = Renderer(None)
    load = time.perf_counter() - t0
    print(f"mesh load {load:.2f} s, {r.mesh.n_cells} cells", file=out)
    rows = []
    for size in sizes:
        for path in paths:
            r.render(size=(64, 64), path=path, progress=False)       # compile, build arrays
            res = r.render(size=(size, size), path=path, progress=False)
            t = res.stats["times"]
            c = res.stats["counts"]
            draw = t["total"] - t["setup"]
            row = {"size": size, "path": path, "fragments": c["fragments"],
                   "front_faces": c["front_faces"],
                   "cells_per_s": round(c["cells"] / t["total"]),
                   "cells_per_s_draw": round(c["cells"] / max(draw - t["sort"], 1e-9)),
                   **{k: round(t.get(k, 0.0), 3) for k in PHASES}}
            rows.append(row)
            print(json.dumps(row), file=out)
            out.flush()
    return rows


@pytest.mark.benchmark
def test_bench_render():
    rows = bench()
    assert all(r["fragments"] > 0 for r in rows)


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or (512, 800)
    bench(sizes)
