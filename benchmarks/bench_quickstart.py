"""Quick start (``celproj`` with no arguments) with and without the kernel disk cache.

Run: ``.venv/bin/python -m pytest benchmarks/bench_quickstart.py -m benchmark -s`` (or
``.venv/bin/python benchmarks/bench_quickstart.py [REPEATS]``). Each repeat, in one run on
one machine: ``celproj -o OUT`` with the disk cache off (``GPUEMU_CACHE=0``: every kernel
compiled in memory, as before the cache existed), then twice with a fresh, empty cache
directory (the first run compiles and writes it, the second loads it). Prints the wall time
of each process (and its CPU time, less disturbed by other load on a shared machine) and
the ratios; the best of the repeats is reported per case. Another process editing gpuemu's
sources during the run makes a new cache version (a "second" run that compiles again).

The kernels of ``celproj`` itself (optical, connectivity, ordering) and the blending kernel
of ``gpuemu.pipeline.fragment_ops`` are not on the disk cache yet (``numba.njit(cache=False)``
in their modules), so the second run still compiles those (about 4 s on a 2-core machine).
"""
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import pytest


def _run(env: dict, out: str, cpu: dict, case: str) -> float:
    """Wall time of one ``celproj -o out``; its CPU time (user + system) goes to ``cpu``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "celproj", "-o", out],
                         env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    cpu[case] = min(cpu.get(case, float("inf")), used)
    return wall


def bench(repeats: int = 2, out=sys.stdout) -> dict:
    best = {"no_cache": float("inf"), "first": float("inf"), "second": float("inf")}
    cpu: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        png = os.path.join(tmp, "x.png")
        for r in range(repeats):
            base = dict(os.environ)
            base.pop("GPUEMU_CACHE", None)
            off = dict(base, GPUEMU_CACHE="0")
            on = dict(base, GPUEMU_CACHE_DIR=os.path.join(tmp, f"cache{r}"))
            row = {"no_cache": _run(off, png, cpu, "no_cache"), "first": _run(on, png, cpu, "first"),
                   "second": _run(on, png, cpu, "second")}
            for k, v in row.items():
                best[k] = min(best[k], v)
            print(json.dumps({"repeat": r, **{k: round(v, 2) for k, v in row.items()}}),
                  file=out)
    best["second_over_no_cache"] = best["second"] / best["no_cache"]
    best["first_over_no_cache"] = best["first"] / best["no_cache"]
    print(json.dumps({"best": {k: round(v, 3) for k, v in best.items()}}), file=out)
    print(json.dumps({"best_cpu_s": {k: round(v, 2) for k, v in cpu.items()}}), file=out)
    best["cpu"] = cpu
    return best


@pytest.mark.benchmark
def test_bench_quickstart():
    best = bench(1)
    assert best["second"] < best["no_cache"]


if __name__ == "__main__":
    bench(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
