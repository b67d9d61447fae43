"""Peers, measured: VTK's unstructured-grid volume mappers against celproj, one run, one scene.

The scene: a box of ``(n - 1)^3`` voxels cut into 5 tetrahedra each (``celproj.mesh.generators.box``;
n = 32 gives 148,955 cells) carrying two Gaussian blobs inside a spherical shell; a
transfer function given the way VTK users give it (a colour map and a scalar opacity function
with ``ScalarOpacityUnitDistance`` d: extinction = opacity / d, colour associated); an
orthographic camera (``Camera.orbit``, 30 / 20 degrees) given to VTK as position, focal point,
view-up and parallel scale. Each renderer runs in a process of its own (peak memory is the
process's), the processes alternate, and every time is a warm frame (the best of ``repeats``
after one untimed frame):

* ``vtk-pt``: ``vtkProjectedTetrahedraMapper`` (OpenGL on Mesa's llvmpipe, offscreen EGL),
* ``vtk-rc``: ``vtkUnstructuredGridVolumeRayCastMapper`` (its default Bunyk ray caster and
  integrator),
* ``celproj-geforce3``, ``celproj-radeon8500``, ``celproj-float``: ``celproj.render`` through
  the emulated pipeline, the default (fused) engine,
* ``reference``: ``celproj.render(path="reference")``, the exact float64 integration every
  image's RMSE is measured against (RGB of the associated colour over black).

Run: ``python benchmarks/bench_peers.py [--n 32] [--size 512] [--repeats 3]`` or
``python -m pytest benchmarks/bench_peers.py -m benchmark -s``. VTK is an optional extra
(``pip install 'gpuemu[peers]'``); without it the VTK rows are skipped and said so.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

KINDS = ("reference", "vtk-pt", "vtk-rc", "celproj-geforce3", "celproj-radeon8500",
         "celproj-float")
UNIT_DISTANCE = 0.05          # ScalarOpacityUnitDistance, in mesh units (the box is 1 wide)


def field(x, y, z):
    """Two Gaussian blobs and a spherical shell on the unit cube, in [0, 1]."""
    g1 = np.exp(-((x - 0.35) ** 2 + (y - 0.4) ** 2 + (z - 0.5) ** 2) / 0.01)
    g2 = np.exp(-((x - 0.68) ** 2 + (y - 0.62) ** 2 + (z - 0.45) ** 2) / 0.006)
    r = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
    shell = np.exp(-((r - 0.42) ** 2) / 0.0008)
    return np.clip(0.9 * g1 + 0.75 * g2 + 0.5 * shell, 0.0, 1.0)


#: (scalar, r, g, b, opacity): VTK's colour transfer function and scalar opacity function.
POINTS = [(0.0, 0.23, 0.30, 0.75, 0.0), (0.2, 0.40, 0.55, 0.95, 0.0),
          (0.45, 0.87, 0.87, 0.87, 0.25), (0.7, 0.95, 0.60, 0.45, 0.5),
          (1.0, 0.71, 0.02, 0.15, 0.9)]


def scene(n):
    from celproj.mesh.generators import box

    return box(n, field=field)


def transfer_function():
    from celproj.optics.transfer import TransferFunction

    p = np.asarray(POINTS, np.float64)
    return TransferFunction(p[:, 0], p[:, 1:4], p[:, 4] / UNIT_DISTANCE, name="peers",
                            extinction_unit="mesh unit")


def camera(mesh, size):
    from celproj.projection.camera import Camera

    return Camera.orbit(mesh.bounds, size, size, 30.0, 20.0)


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _vtk(kind, mesh, cam, size, repeats):
    """VTK's mapper through :mod:`celproj.reports.peers` (the TF back as VTK's points: its
    unit distance is 0.9 / the largest extinction = ``UNIT_DISTANCE`` for ``POINTS``);
    RGB over black, top row first, and the best warm frame."""
    from celproj.reports.peers import render_vtk

    img, info = render_vtk(mesh, transfer_function(), cam, size, kind, repeats=repeats)
    return img[::-1, :, :3], info["seconds_min"]


def worker(kind, n, size, repeats, out_path):
    mesh = scene(n)
    cam = camera(mesh, size)
    if kind.startswith("vtk"):
        img, best = _vtk(kind, mesh, cam, size, repeats)
    else:
        import celproj

        tf = transfer_function()
        path = "reference" if kind == "reference" else kind.split("-", 1)[1]
        r = celproj.Renderer(mesh)
        reps = 1 if kind == "reference" else repeats
        r.render(path=path, tf=tf, camera=cam, progress=False)
        best = np.inf
        for _ in range(reps):
            t = time.perf_counter()
            res = r.render(path=path, tf=tf, camera=cam, progress=False)
            best = min(best, time.perf_counter() - t)
        img = np.asarray(res.image, np.float32)[..., :3]
    np.save(out_path, img)
    print(json.dumps({"kind": kind, "seconds": best, "peak_rss_mb": _rss_mb(),
                      "cells": int(mesh.n_cells)}))


def bench(n=32, size=512, repeats=3, kinds=KINDS, out=sys.stdout, save=None):
    try:
        import vtk  # noqa: F401
        have_vtk = True
    except ImportError:
        have_vtk = False
        print("VTK is not installed (pip install 'gpuemu[peers]'): VTK rows skipped", file=out)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in kinds:
            if kind.startswith("vtk") and not have_vtk:
                continue
            npy = os.path.join(tmp, kind + ".npy")
            p = subprocess.run([sys.executable, __file__, "--worker", kind, "--n", str(n),
                                "--size", str(size), "--repeats", str(repeats), "--out", npy],
                               capture_output=True, text=True)
            if p.returncode:
                print(f"{kind}: failed\n{p.stderr[-2000:]}", file=out)
                continue
            row = json.loads(p.stdout.strip().splitlines()[-1])
            row["image"] = np.load(npy)
            rows[kind] = row
    if save:
        from gpuemu.imageio import write_image

        os.makedirs(save, exist_ok=True)
        for kind, row in rows.items():
            write_image(os.path.join(save, f"{kind}.png"), np.clip(row["image"], 0, 1))
    ref = rows.get("reference")
    base = rows.get("vtk-pt")
    print(f"{n - 1}^3 x 5 = {next(iter(rows.values()))['cells']} cells, {size}x{size}, "
          f"warm frames, best of {repeats}", file=out)
    print(f"{'renderer':20s} {'s/frame':>9s} {'x VTK PT':>9s} {'RMSE':>9s} {'peak MB':>9s}",
          file=out)
    table = []
    for kind, row in rows.items():
        rmse = None if ref is None else \
            float(np.sqrt(np.mean((row["image"] - ref["image"]) ** 2)))
        ratio = None if base is None else row["seconds"] / base["seconds"]
        table.append({"kind": kind, "seconds": row["seconds"], "ratio_vtk_pt": ratio,
                      "rmse": rmse, "peak_rss_mb": row["peak_rss_mb"]})
        print(f"{kind:20s} {row['seconds']:9.3f} "
              f"{'' if ratio is None else f'{ratio:9.2f}':>9s} "
              f"{'' if rmse is None else f'{rmse:9.5f}':>9s} {row['peak_rss_mb']:9.0f}",
              file=out)
    return table


@pytest.mark.benchmark
def test_bench_peers():
    table = bench(n=int(os.environ.get("PEERS_N", 32)), size=512)
    assert any(r["kind"] == "celproj-geforce3" for r in table)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--worker", default=None)
    ap.add_argument("--out", default=None)
    ap.add_argument("--save", default=None, metavar="DIR", help="write every image as PNG")
    a = ap.parse_args()
    if a.worker:
        worker(a.worker, a.n, a.size, a.repeats, a.out)
    else:
        bench(a.n, a.size, a.repeats, a.kinds.split(","), save=a.save)
