"""A small float64 ray integrator for the renderer's tests, independent of the renderer: the
rays through the pixel centres of an orthographic or perspective camera, their intersection
with every
tetrahedron (from planes computed here), and the front-to-back composite of the segment
values of celproj.optics.optical.segment_integral (the shared float64 ground truth)."""
from __future__ import annotations

import numpy as np

from celproj.optics.optical import get_model, segment_integral


def pixel_rays(cam):
    """Origins (H, W, 3) on the near plane and the unit direction into the scene: (3,) for an
    orthographic camera; for a perspective one (H, W, 3), towards the pixel's far-plane point
    (the ray from the eye through the pixel centre)."""
    x0, y0, w, h = cam.viewport
    mvp = cam.projection @ cam.modelview
    inv = np.linalg.inv(mvp)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = (np.arange(h) + 0.5) / h * 2 - 1
    X, Y = np.meshgrid(xs, ys)                      # row 0 = bottom (GL order)
    ndc = np.stack([X, Y, -np.ones_like(X), np.ones_like(X)], -1)
    p = ndc @ inv.T
    p = p[..., :3] / p[..., 3:4]
    pr = np.asarray(cam.projection, float)
    if abs(pr[3, 3] - 1) > 1e-12 or np.any(np.abs(pr[3, :3]) > 1e-12):
        far = np.concatenate([ndc[..., :2], np.ones_like(X)[..., None], np.ones_like(X)[..., None]], -1) @ inv.T
        far = far[..., :3] / far[..., 3:4]
        d = far - p
        return p, d / np.linalg.norm(d, axis=-1, keepdims=True)
    lin = cam.modelview[:3, :3]
    d = np.linalg.solve(lin, [0.0, 0.0, -1.0])
    return p, d / np.linalg.norm(d)


def cell_segments(mesh, origins, d):
    """Per ray and cell: (lambda_in, lambda_out, s_in, s_out, hit). Arrays (R, C)."""
    P = mesh.points[mesh.cells]                     # (C, 4, 3)
    S = mesh.scalars[mesh.cells]                    # (C, 4)
    o = origins.reshape(-1, 3)
    R, C = o.shape[0], P.shape[0]
    d = np.asarray(d, float)
    per_ray = d.ndim > 1
    if per_ray:
        d = d.reshape(-1, 3)
    lam_in = np.full((R, C), -np.inf)
    lam_out = np.full((R, C), np.inf)
    for k in range(4):
        others = [j for j in range(4) if j != k]
        a, b, c = P[:, others[0]], P[:, others[1]], P[:, others[2]]
        n = np.cross(b - a, c - a)
        # outward: away from the opposite vertex
        sgn = np.sign(np.einsum("ij,ij->i", n, P[:, k] - a))
        n = -n * sgn[:, None]
        off = np.einsum("ij,ij->i", n, a)
        nd = d @ n.T if per_ray else (n @ d)[None, :]     # (R, C) or (1, C)
        nd = np.broadcast_to(nd, (R, C))
        num = off[None, :] - o @ n.T                 # (R, C): a - n.p
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = num / nd
        ent = nd < 0
        lam_in = np.where(ent, np.maximum(lam_in, lam), lam_in)
        lam_out = np.where(~ent & (nd != 0), np.minimum(lam_out, lam), lam_out)
        par = nd == 0
        if par.any():
            lam_out = np.where(par & (num < 0), -np.inf, lam_out)
    hit = lam_out > lam_in
    # linear scalar: s(x) = s0 + g.(x - x0), g from the 3x3 system of the edges
    E = P[:, 1:] - P[:, :1]                          # (C, 3, 3)
    g = np.linalg.solve(E, (S[:, 1:] - S[:, :1])[..., None])[..., 0]   # (C, 3)
    li = np.where(hit, lam_in, 0.0)
    lo_ = np.where(hit, lam_out, 0.0)

    def s_at(lam):
        x = o[:, None, :] + lam[..., None] * (d[:, None, :] if per_ray else d)   # (R, C, 3)
        return S[None, :, 0] + np.einsum("rcj,cj->rc", x - P[None, :, 0], g)

    return li, lo_, s_at(li), s_at(lo_), hit


def integrate(mesh, cam, tf, model="ea", background=(0, 0, 0, 0)):
    """float64 (H, W, 4) in GL row order: the composite the renderer approximates.

    ea: front-to-back over; emission/absorption/mip: sum / product of transmittances / max.
    """
    m = get_model(model)
    origins, d = pixel_rays(cam)
    h, w = origins.shape[:2]
    li, lo_, si, so, hit = cell_segments(mesh, origins, d)
    R = li.shape[0]
    out = np.zeros((R, 4))
    r_idx, c_idx = np.nonzero(hit)
    seg = segment_integral(tf, si[r_idx, c_idx], so[r_idx, c_idx],
                           lo_[r_idx, c_idx] - li[r_idx, c_idx], m)
    name = m.name
    if name == "emission_absorption":
        order = np.lexsort((li[r_idx, c_idx], r_idx))
        T = np.ones(R)
        for j in order:
            r = r_idx[j]
            out[r, :3] += T[r] * seg[j, :3]
            out[r, 3] += T[r] * seg[j, 3]
            T[r] *= 1.0 - seg[j, 3]
        out += (1.0 - out[:, 3:4]) * np.asarray(background, float)
    elif name == "emission_only":
        np.add.at(out, r_idx, seg)
    elif name == "absorption_only":
        T = np.ones(R)
        np.multiply.at(T, r_idx, 1.0 - seg[:, 3])
        out[:] = T[:, None]
    elif name == "mip":
        np.maximum.at(out, r_idx, seg)
    else:
        raise ValueError(name)
    return out.reshape(h, w, 4)


def edge_distance_px(mesh, cam):
    """(H, W) distance in pixels from each pixel centre to the nearest projected cell edge."""
    from celproj.mesh.tetmesh import TET_EDGES

    x0, y0, w, h = cam.viewport
    mvp = cam.projection @ cam.modelview
    pts = np.c_[mesh.points, np.ones(len(mesh.points))] @ mvp.T
    pts = pts / pts[:, 3:4]                          # 1 for orthographic cameras
    win = np.stack([(pts[:, 0] + 1) * w / 2, (pts[:, 1] + 1) * h / 2], -1)
    e = np.unique(np.sort(mesh.cells[:, TET_EDGES].reshape(-1, 2), axis=1), axis=0)
    a, b = win[e[:, 0]], win[e[:, 1]]
    X, Y = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    q = np.stack([X.ravel(), Y.ravel()], -1)
    best = np.full(q.shape[0], np.inf)
    for i in range(0, len(a), 256):
        A, B = a[i:i + 256], b[i:i + 256]
        ab = B - A
        t = np.clip(np.einsum("qk,ek->qe", q, ab) - np.einsum("ek,ek->e", A, ab)[None], 0, None)
        t = np.minimum(t / np.maximum(np.einsum("ek,ek->e", ab, ab), 1e-300)[None], 1)
        c = A[None] + t[..., None] * ab[None]
        best = np.minimum(best, np.linalg.norm(q[:, None] - c, axis=-1).min(axis=1))
    return best.reshape(h, w)
