"""Visibility-ordering benchmark: time for 10^6 cells and errors of the approximate orders.

Run: ``python benchmarks/bench_ordering.py`` (prints a Markdown table) or
``pytest benchmarks/bench_ordering.py -m benchmark``.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

from celproj.mesh.generators import box, hollow_box, notched_box
from celproj.projection.ordering import order_violations, ray_order_errors, visibility_order
from celproj.mesh.readers import load_combustion_chamber

DIRECTION = np.array([0.3, 0.5, 0.8])


def time_orders(n_hex=(100, 100, 20), repeats=3):
    m = box(n_hex)
    t0 = time.perf_counter()
    conn = m.connectivity()
    t_conn = time.perf_counter() - t0
    m.centroids()
    out = {"cells": m.n_cells, "connectivity_s": t_conn}
    for method in ("centroid", "mpvo", "mpvonc"):
        visibility_order(m, DIRECTION, method=method, conn=conn)       # compile / warm up
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            visibility_order(m, DIRECTION, method=method, conn=conn)
            best = min(best, time.perf_counter() - t0)
        out[method] = best
    return out


def order_errors(n_rays=400):
    rows = []
    scenes = [("jittered box (convex)", box(12, jitter=0.25, seed=1)), ("notched box", notched_box(12)),
              ("hollow box", hollow_box(12)), ("combustion chamber", load_combustion_chamber())]
    for name, m in scenes:
        conn = m.connectivity()
        for method in ("mpvo", "mpvonc", "centroid"):
            o = visibility_order(m, DIRECTION, method=method, conn=conn)
            v = order_violations(o.order, m, DIRECTION, conn=conn)
            r = ray_order_errors(o.order, m, DIRECTION, n_rays=n_rays if m.n_cells < 50000 else 60, conn=conn)
            rows.append((name, m.n_cells, conn.is_convex(), method, v["fraction"], r["pair_fraction"],
                         r["ray_fraction"], o.cycles_broken))
    return rows


@pytest.mark.benchmark
def test_sort_million_cells_under_a_second():
    t = time_orders()
    print(t)
    assert t["centroid"] < 1.0 and t["mpvo"] < 1.0 and t["mpvonc"] < 1.0


def main():
    t = time_orders()
    print(f"{t['cells']} cells; connectivity (view-independent, once) {t['connectivity_s']:.2f} s")
    print("| method | time per view (s) |\n|---|---|")
    for k in ("centroid", "mpvo", "mpvonc"):
        print(f"| {k} | {t[k]:.3f} |")
    print()
    print("| mesh | cells | convex | method | adjacency relations violated | wrong pairs along rays | rays with an error | cycles broken |")
    print("|---|---|---|---|---|---|---|---|")
    for name, n, cvx, meth, vf, pf, rf, cyc in order_errors():
        print(f"| {name} | {n} | {cvx} | {meth} | {vf:.4%} | {pf:.4%} | {rf:.2%} | {cyc} |")


if __name__ == "__main__":
    main()
