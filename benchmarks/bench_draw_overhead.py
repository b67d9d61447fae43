"""Warm cell-projection render at 512x512, this tree against another one, alternating.

Run: ``.venv/bin/python benchmarks/bench_draw_overhead.py OLD_TREE [ROUNDS [SIZE]]`` where
OLD_TREE holds a ``gpuemu`` and a ``celproj`` package (for instance
``git archive <commit> gpuemu celproj | tar -x -C /tmp/old``). Each round starts one process
per tree (old, then new), which renders the default scene once to compile and warm up and then
twice more; the best total per tree over all rounds is reported with its phase times, plus the
SHA-256 of every image (they must agree: the change under test may not move a bit). On a
shared machine the absolute times are noisy; the ratio of the best totals is the number to
quote. Or under pytest: ``-m benchmark`` (needs ``GPUEMU_BENCH_OLD_TREE``).
"""
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent.parent
PHASES = ("vertex", "raster", "fragment", "blend", "fused", "fetch", "total")

_CHILD = r"""
import hashlib, json, sys
import numpy as np
from celproj import Renderer
size, path = int(sys.argv[1]), sys.argv[2]
r = Renderer(None)
r.render(size=(size, size), path=path, progress=False)
best = None
for _ in range(2):
    res = r.render(size=(size, size), path=path, progress=False)
    t = res.stats["times"]
    if best is None or t["total"] < best["times"]["total"]:
        best = {"times": t, "cells": res.stats["counts"]["cells"],
                "sha": hashlib.sha256(np.ascontiguousarray(res.image).tobytes()).hexdigest()}
print("RESULT " + json.dumps(best))
"""


def _run(tree: Path, size: int, path: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), GPUEMU_THREADS=os.environ.get(
        "GPUEMU_THREADS", "1"))
    out = subprocess.run([sys.executable, "-c", _CHILD, str(size), path], env=env, cwd=tree,
                         capture_output=True, text=True, check=True).stdout
    line = [ln for ln in out.splitlines() if ln.startswith("RESULT ")][-1]
    return json.loads(line[7:])


def compare(old_tree, rounds=3, size=512, path="geforce3", out=sys.stdout):
    trees = {"old": Path(old_tree).resolve(), "new": HERE}
    best, shas = {}, {k: set() for k in trees}
    for i in range(rounds):
        for name, tree in trees.items():
            res = _run(tree, size, path)
            shas[name].add(res["sha"])
            print(f"round {i} {name}: total {res['times']['total']:.3f} s", file=out)
            if name not in best or res["times"]["total"] < best[name]["times"]["total"]:
                best[name] = res
    rows = {}
    for name, res in best.items():
        t = res["times"]
        rows[name] = {"cells_per_s": round(res["cells"] / t["total"]),
                      **{k: round(t.get(k, 0.0), 3) for k in PHASES}}
        print(name, json.dumps(rows[name]), file=out)
    ratio = best["old"]["times"]["total"] / best["new"]["times"]["total"]
    same = shas["old"] == shas["new"] and len(shas["new"]) == 1
    print(f"speed-up (best total old / new): {ratio:.3f}; images identical: {same}", file=out)
    return rows, ratio, same


@pytest.mark.benchmark
def test_bench_draw_overhead():
    old = os.environ.get("GPUEMU_BENCH_OLD_TREE")
    if not old:
        pytest.skip("set GPUEMU_BENCH_OLD_TREE to a tree with the old gpuemu and celproj")
    _, _, same = compare(old, rounds=2)
    assert same


if __name__ == "__main__":
    a = sys.argv[1:]
    compare(a[0], int(a[1]) if len(a) > 1 else 3, int(a[2]) if len(a) > 2 else 512)
