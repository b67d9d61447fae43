"""Reference ray caster benchmark: rays per second on the combustion chamber.

Run: ``python benchmarks/bench_reference.py`` (prints a Markdown table) or
``pytest benchmarks/bench_reference.py -m benchmark``.

The scene is ``celproj.mesh.generators.default_scene()`` (215,040 cells) seen with
``Camera.orbit(bounds, n, n, 30, 20)``; "rays/s" counts every pixel's ray (most miss the
elongated mesh), "hit rays/s" only those that enter it, "segments/s" the cells walked.
"""
from __future__ import annotations

import time

import numba
import numpy as np
import pytest

from celproj.projection.camera import Camera
from celproj.mesh.generators import default_scene
from celproj.optics.optical import Isosurface
from celproj.reference import render_reference
from celproj.optics.transfer import preset


def run(sizes=(256, 512), repeats=2):
    mesh = default_scene()
    lo, hi = mesh.scalar_range
    tf = preset("cool to warm", (lo, hi), extinction=2.0, ramp=True)
    cases = [("emission-absorption, tol 1e-6", tf, "ea", 1e-6),
             ("emission-absorption, tol 1e-10", tf, "ea", 1e-10),
             ("MIP", tf, "mip", 1e-6),
             ("lit isosurface", None, Isosurface((0.5 * (lo + hi),), lit=True), 1e-6)]
    render_reference(mesh, Camera.orbit(mesh.bounds, 8, 8), tf)              # compile
    rows = []
    for n in sizes:
        cam = Camera.orbit(mesh.bounds, n, n, 30.0, 20.0)
        for name, f, model, tol in cases:
            best = None
            for _ in range(repeats):
                t0 = time.perf_counter()
                img, st = render_reference(mesh, cam, f, model, tol=tol)
                dt = time.perf_counter() - t0
                if best is None or dt < best[0]:
                    best = (dt, st)
            dt, st = best
            rows.append({"size": n, "case": name, "seconds": dt, "rays_per_s": st["rays"] / dt,
                         "hit_rays_per_s": st["rays_hit"] / dt, "segments_per_s": st["segments"] / dt,
                         "hit": st["rays_hit"], "segments": st["segments"],
                         "max_error_bound": st["max_error_bound"]})
    return rows


@pytest.mark.benchmark
def test_reference_rays_per_second():
    rows = run(repeats=1)
    for r in rows:
        print(r)
    assert all(r["rays_per_s"] > 1e3 for r in rows)


def main():
    rows = run()
    print(f"combustion chamber, 215,040 cells, {numba.get_num_threads()} threads")
    print("| image | model | time (s) | rays/s | hit rays/s | segments/s | max error bound |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['size']}x{r['size']} | {r['case']} | {r['seconds']:.2f} | {r['rays_per_s']:.3g} | "
              f"{r['hit_rays_per_s']:.3g} | {r['segments_per_s']:.3g} | {r['max_error_bound']:.1e} |")


if __name__ == "__main__":
    main()
