"""Regenerate the pictures and numbers of docs/cell_projection_models.md.

    .venv/bin/python docs/img/make_cell_projection_models.py

Writes docs/img/models_*.png (gpuemu.imageio) and prints the tables of the page.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import celproj
from celproj.mesh import generators
from celproj.optics.transfer import TransferFunction
from gpuemu import imageio

OUT = Path(__file__).resolve().parent


def rays(camera, w, h):
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    ndc = np.stack([(xs.ravel() + 0.5) / w * 2 - 1, (ys.ravel() + 0.5) / h * 2 - 1,
                    -np.ones(w * h), np.ones(w * h)], 1)
    inv = np.linalg.inv(camera.projection @ camera.modelview)
    o = ndc @ inv.T
    far = ndc.copy()
    far[:, 2] = 1
    f = far @ inv.T
    o, f = o[:, :3] / o[:, 3:], f[:, :3] / f[:, 3:]
    d = f - o
    return o, d[0] / np.linalg.norm(d[0])


def label_row(images, scale=2):
    row = np.concatenate([np.clip(i, 0, 1) for i in images], axis=1)
    return np.kron(row, np.ones((scale, scale, 1)))


def isosurfaces():
    mesh = generators.box(6, field="radial", jitter=0.15, seed=2)
    lights = [((1.0, 0.5, 1.0), (0.7, 0.7, 0.7)), ((-1.0, -0.3, 0.2), (0.25, 0.25, 0.35))]
    ims = []
    for model, iso, kw in (("iso", [0.45, 0.7], {}), ("iso-lit", [0.55], {"lights": lights}),
                           ("iso-lit", [0.45, 0.7], {"lights": lights})):
        r = celproj.render(mesh, size=(160, 160), path="geforce3", model=model, iso=iso,
                           edge_fix="on", **kw)
        ims.append(r.display_image())
    imageio.write_png(OUT / "models_iso.png", label_row(ims, 1))


def depth_cue():
    mesh = generators.box(6, field="radial", jitter=0.15, seed=2)
    ims = []
    for model in ("emission", "depthcue"):
        r = celproj.render(mesh, size=(160, 160), path="geforce3", model=model, edge_fix="on")
        ims.append(r.display_image() * 2.5)
    imageio.write_png(OUT / "models_depthcue.png", label_row(ims, 1))


def thickness(path, fix, size=96, view=(30.0, 25.0)):
    mesh = generators.box(2, field=lambda x, y, z: 0.5 + 0.0 * x)
    tf = TransferFunction([0.0, 1.0], [[1, 1, 1], [1, 1, 1]], [0.5, 0.5])
    r = celproj.render(mesh, size=(size, size), path=path, model="emission", tf=tf, view=view,
                       zoom=1.2, edge_fix=fix)
    o, d = rays(r.camera, size, size)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (0 - o) / d, (1 - o) / d
    L = np.clip(np.maximum(t0, t1).min(axis=1) - np.minimum(t0, t1).max(axis=1), 0, None)
    got = r.pixels[..., 0].astype(np.float64).ravel() / 0.5
    return (got - L).reshape(size, size), L.reshape(size, size)


def edges():
    rows = []
    print("| path | edge fix | max error | min error | pixels with abs(error) > 0.01 |")
    print("|---|---|---|---|---|")
    for path in ("geforce3", "radeon8500", "float"):
        pics = []
        for fix in ("off", "on"):
            e, L = thickness(path, fix)
            print(f"| {path} | {fix} | {e.max():+.4f} | {e.min():+.4f} | "
                  f"{int((np.abs(e) > 0.01).sum())} |")
            v = np.clip(0.5 + e / 0.1, 0, 1)[::-1]          # grey 0.5 = exact, +-0.05 saturates
            pics.append(np.stack([v, v, v], -1))
        rows.append(label_row(pics, 2))
    imageio.write_png(OUT / "models_edges_thickness.png", np.concatenate(rows, 0))
    mesh = generators.box(3, field=lambda x, y, z: x)
    pics = []
    for fix in ("off", "on"):
        r = celproj.render(mesh, size=(64, 64), path="geforce3", model="iso", iso=[0.3, 0.6],
                           view=(90.0, 0.0), edge_fix=fix,
                           model_options={"colors": [(1.0, 0.2, 0.1), (0.2, 0.4, 1.0)]})
        red = int(((r.pixels[..., 3] > 0.5) & (r.pixels[..., 0] > 0.5)).sum())
        print(f"iso through edges, fix {fix}: {red} pixels show the surface behind")
        pics.append(r.display_image())
    imageio.write_png(OUT / "models_edges_iso.png", label_row(pics, 3))


def iso_alpha():
    mesh = generators.single_tetrahedron((0.0, 1 / 3, 2 / 3, 1.0))
    grad = np.array([1 / 3, 2 / 3, 1.0])
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    print("| path | table | n_s | pixels differing from the exact plane |")
    print("|---|---|---|---|")
    for path in ("geforce3", "radeon8500"):
        for n_s in (16, 64):
            for alpha in ("binary", "ramp"):
                r = celproj.render(mesh, size=(96, 96), path=path, model="iso", iso=[0.45],
                                   view=(140.0, 40.0), zoom=2.0, table_size=n_s,
                                   model_options={"alpha": alpha})
                o, d = rays(r.camera, 96, 96)
                lo = np.full(len(o), -np.inf)
                hi = np.full(len(o), np.inf)
                for k in range(4):
                    q = [i for i in range(4) if i != k]
                    nrm = np.cross(P[q[1]] - P[q[0]], P[q[2]] - P[q[0]])
                    if nrm @ (P[k] - P[q[0]]) > 0:
                        nrm = -nrm
                    t = (nrm @ P[q[0]] - o @ nrm) / (nrm @ d)
                    lo, hi = (np.maximum(lo, t), hi) if nrm @ d < 0 else (lo, np.minimum(hi, t))
                a, b = (o + lo[:, None] * d) @ grad, (o + hi[:, None] * d) @ grad
                cov = (hi > lo) & (np.minimum(a, b) <= 0.45) & (0.45 <= np.maximum(a, b))
                got = r.pixels[..., 3].ravel() > 0.5
                bad, tot = int((got != cov).sum()), int(cov.sum())
                print(f"| {path} | {alpha} | {n_s} | {bad} of {tot} |")


def multi_iso():
    """s = x in box(4), iso 0.3 (red) and 0.6 (blue), oblique view, edge fix on: pixels whose
    colour differs from the exact first crossing along the ray."""
    mesh = generators.box(4, field=lambda x, y, z: x)
    S = 96
    print("| path | table | n_s | wrong pixels | of which the surface behind shows through |")
    print("|---|---|---|---|---|")
    for path in ("geforce3", "radeon8500", "float"):
        for alpha in ("binary", "ramp"):
            for n_s in (16, 64):
                if path == "float" and (alpha == "ramp" or n_s == 16):
                    continue
                r = celproj.render(mesh, size=(S, S), path=path, model="iso", iso=[0.3, 0.6],
                                   view=(65.0, 25.0), edge_fix="on", table_size=n_s,
                                   model_options={"colors": [(1, 0, 0), (0, 0, 1)],
                                                  "alpha": alpha})
                o, d = rays(r.camera, S, S)
                with np.errstate(divide="ignore", invalid="ignore"):
                    t0, t1 = (0 - o) / d, (1 - o) / d
                ta, tb = np.minimum(t0, t1).max(1), np.maximum(t0, t1).min(1)
                hit = tb > ta
                xa, xb = o[:, 0] + ta * d[0], o[:, 0] + tb * d[0]
                lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
                c3 = hit & (lo <= 0.3) & (0.3 <= hi)
                c6 = hit & (lo <= 0.6) & (0.6 <= hi)
                first6 = np.abs(0.6 - xa) < np.abs(0.3 - xa)
                want = np.where(c3 & c6, np.where(first6, 1, 0),
                                np.where(c6, 1, np.where(c3, 0, -1)))
                px = r.pixels.reshape(-1, 4)
                got = np.where(px[:, 3] > 0.5, np.where(px[:, 2] > px[:, 0], 1, 0), -1)
                bad = int((got != want).sum())
                through = int(((got == 0) & (want == 1)).sum())
                print(f"| {path} | {alpha} | {n_s} | {bad} of {int(hit.sum())} | {through} |")


if __name__ == "__main__":
    which = sys.argv[1:] or ["isosurfaces", "depth_cue", "edges", "iso_alpha", "multi_iso"]
    for name in which:
        globals()[name]()
