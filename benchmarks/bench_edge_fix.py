"""What the edge fix costs: run time of the default render, and error on the stability cases.

Run: ``.venv/bin/python -m pytest benchmarks/bench_edge_fix.py -m benchmark -s`` (or
``.venv/bin/python benchmarks/bench_edge_fix.py [time|error]``).

* **time**: the default render (``celproj`` with no arguments: the combustion chamber,
  256x256, GeForce3 path, emission-absorption), with the fix off and on, in one process,
  alternating (off, on, off, on, ...) after a warm-up of each, so machine load hits both
  alike; prints every render's phase times and the medians.
* **error**: every case of the stability suite (:mod:`celproj.reports.stability`, 32x32),
  each emulated path with the fix off and on, against the case's float64 reference: the
  maximum and the 99th percentile of the absolute channel error.
"""
import json
import statistics
import sys
import time

import pytest

PHASES = ("arrays", "setup", "sort", "vertex", "raster", "fragment", "blend", "fused", "fetch", "total")


def bench_time(repeats: int = 6, size=(256, 256), path: str = "geforce3", out=sys.stdout):
    from celproj.projection.renderer import Renderer

    r = Renderer(None)
    for fix in ("off", "on"):                # compile, build the arrays and the fix's extras
        r.render(size=size, path=path, edge_fix=fix, progress=False)
    runs = {"off": [], "on": []}
    for i in range(repeats):
        for fix in ("off", "on") if i % 2 == 0 else ("on", "off"):
            t0 = time.perf_counter()
            res = r.render(size=size, path=path, edge_fix=fix, progress=False)
            wall = time.perf_counter() - t0
            row = {"edge_fix": fix, "wall": round(wall, 3),
                   **{k: round(res.stats["times"].get(k, 0.0), 3) for k in PHASES}}
            runs[fix].append(row)
            print(json.dumps(row), file=out)
            out.flush()
    med = {fix: {k: round(statistics.median(r_[k] for r_ in rows), 3)
                 for k in ("wall",) + PHASES} for fix, rows in runs.items()}
    med["ratio_wall"] = round(med["on"]["wall"] / med["off"]["wall"], 3)
    print(json.dumps({"median": med}), file=out)
    return med


def bench_error(size: int = 32, paths=("geforce3", "radeon8500", "float"), out=sys.stdout):
    from celproj.projection.renderer import Renderer
    from celproj.reports.metrics import error_figures
    from celproj.reports.stability import _reference, stability_cases

    rows = []
    for case in stability_cases(size):
        ref, _ = _reference(case, 1e-7)
        r = Renderer(case.mesh)
        opts = {k: v for k, v in case.render_options.items() if k != "edge_fix"}
        row = {"case": case.name}
        for p in paths:
            for fix in ("off", "on"):
                res = r.render(path=p, camera=case.camera, tf=case.tf, model=case.model,
                               size=(size, size), progress=False, edge_fix=fix, **opts)
                f = error_figures(res.pixels, ref)
                row[f"{p}_{fix}_max"] = float(f["max"])
                row[f"{p}_{fix}_p99"] = float(f["p99"])
        rows.append(row)
        print(json.dumps(row), file=out)
        out.flush()
    return rows


@pytest.mark.benchmark
def test_bench_edge_fix_time():
    med = bench_time()
    assert med["off"]["total"] > 0 and med["on"]["total"] > 0


@pytest.mark.benchmark
def test_bench_edge_fix_error():
    rows = bench_error()
    assert rows


if __name__ == "__main__":
    what = sys.argv[1:] or ["time", "error"]
    if "time" in what:
        bench_time()
    if "error" in what:
        bench_error()
