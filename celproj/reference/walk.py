"""The cell-by-cell walk of the reference ray caster and its parallel row loop.

Part of :mod:`celproj.reference` (the package docstring describes the method).
"""
from __future__ import annotations

import math

import numpy as np
from numba import prange
from gpuemu.runtime import jit

from .quadrature import EPS_DIR
from .segments import _seg_absorption, _seg_ea, _seg_emission, _seg_iso, _seg_mip, _tf_at


# ------------------------------------------------------------------ the walk
@jit(fastmath=False)
def _trace(o0, o1, o2, r0, r1, r2, lam_far, zo, z1, k0, k1, e_lam, e_cell, e_face,
           normals, offsets, neighbor, nface, grad, gconst, tie_tol, entry_tol, max_steps,
           model, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z, gx, gw, g3x, g3w,
           dmode, near, far, density, continuous, isov, icol, iop, lit, ldir, lcol, amb, clampl,
           us, ca, cb, pc, cu, ck, st, cnt):
    """Walk one pixel's ray; results in st (colour, optical depth / transmittance, bound,
    terminated, first-hit depth) and cnt (segments, entries used, entries skipped, step cap,
    degenerate exits, fold exits)."""
    for c in range(7):
        st[c] = 0.0
    if model == 4:
        st[3] = 1.0
    st[6] = -1.0
    for c in range(6):
        cnt[c] = 0
    lam_done = -np.inf
    steps = 0
    done = False
    for e in range(k0, k1):
        if done:
            break
        lam = e_lam[e]
        if lam < lam_done - entry_tol:
            cnt[2] += 1               # entry inside a stretch already walked
            continue
        if lam < lam_done:
            lam = lam_done
        if lam >= lam_far:
            break
        cnt[1] += 1
        t = e_cell[e]
        fin = e_face[e]
        s_cur = (grad[t, 0] * (o0 + lam * r0) + grad[t, 1] * (o1 + lam * r1) + grad[t, 2] * (o2 + lam * r2)
                 + gconst[t])
        while True:
            steps += 1
            if steps > max_steps:
                cnt[3] = 1
                done = True
                break
            x0 = o0 + lam * r0
            x1 = o1 + lam * r1
            x2 = o2 + lam * r2
            best = -1
            best_lam = 0.0
            best_d = 0.0
            best_in = False
            tt = tie_tol[t]
            for i in range(4):
                if i == fin:
                    continue
                d = normals[t, i, 0] * r0 + normals[t, i, 1] * r1 + normals[t, i, 2] * r2
                if d <= EPS_DIR:
                    continue
                li = lam + (offsets[t, i] - (normals[t, i, 0] * x0 + normals[t, i, 1] * x1
                                             + normals[t, i, 2] * x2)) / d
                if li < lam:
                    li = lam
                inside = neighbor[t, i] >= 0
                if best < 0 or li < best_lam - tt:
                    take = True
                elif li <= best_lam + tt:
                    # tie (edge or vertex): stay in the mesh, then the most head-on face
                    if inside != best_in:
                        take = inside
                    else:
                        take = d > best_d
                else:
                    take = False
                if take:
                    best = i
                    best_lam = li
                    best_d = d
                    best_in = inside
            if best < 0:
                # no leaving face (numerically flat cell): leave through the most leaving face
                cnt[4] += 1
                bd = -np.inf
                for i in range(4):
                    if i == fin:
                        continue
                    d = normals[t, i, 0] * r0 + normals[t, i, 1] * r1 + normals[t, i, 2] * r2
                    if d > bd:
                        bd = d
                        best = i
                best_lam = lam
            lam_x = best_lam
            s_x = (grad[t, 0] * (o0 + lam_x * r0) + grad[t, 1] * (o1 + lam_x * r1)
                   + grad[t, 2] * (o2 + lam_x * r2) + gconst[t])
            # integrate [lam, lam_x] clipped to [0, lam_far]
            a = lam if lam > 0.0 else 0.0
            b = lam_x if lam_x < lam_far else lam_far
            if b >= a:
                cnt[0] += 1
                sa = s_cur
                sb = s_x
                span = lam_x - lam
                if span > 0.0:
                    if a > lam:
                        sa = s_cur + (s_x - s_cur) * ((a - lam) / span)
                    if b < lam_x:
                        sb = s_cur + (s_x - s_cur) * ((b - lam) / span)
                L = b - a
                if model == 0:
                    _seg_ea(sa, sb, L, lam_far - b, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z,
                            gx, gw, us, ca, cb, pc, st)
                elif model == 1 or model == 5:
                    _seg_emission(sa, sb, L, zo + z1 * a, zo + z1 * b, model == 5, dmode, near, far, density,
                                  continuous, ts, rgb, tau, assoc, escale, delta, econst, Z, gx, gw, g3x, g3w,
                                  us, ca, cb, pc, st)
                elif model == 2:
                    _seg_absorption(sa, sb, L, ts, rgb, tau, us, ca, cb, st)
                    eD = math.exp(-st[3])
                    if eD <= t_stop:
                        st[4] += eD
                        st[5] = 1.0
                elif model == 3:
                    _seg_mip(sa, sb, ts, rgb, tau, ca, st)
                    smax = sa if sa > sb else sb
                    if cnt[0] == 1 or smax > st[6]:
                        st[6] = smax             # largest scalar met (mip_mode="scalar")
                else:
                    _seg_iso(sa, sb, a, L, grad[t, 0], grad[t, 1], grad[t, 2], isov, icol, iop, lit, ldir, lcol,
                             amb, clampl, t_stop, cu, ck, st)
                if st[5] != 0.0:
                    done = True
                    break
            nb = neighbor[t, best]
            lam = lam_x
            if nb < 0:
                lam_done = lam_x
                break
            nf = nface[t, best]
            if normals[nb, nf, 0] * r0 + normals[nb, nf, 1] * r1 + normals[nb, nf, 2] * r2 > EPS_DIR:
                # folded mesh: the ray leaves the neighbour through the same face, so both cells
                # lie behind it: leave the mesh here (the entry list resumes the ray)
                cnt[5] += 1
                lam_done = lam_x
                break
            if lam >= lam_far:
                done = True
                break
            fin = nf
            t = nb
            s_cur = s_x


@jit(fastmath=False)
def _insertion_sort_entries(k0, k1, e_lam, e_cell, e_face):
    for a in range(k0 + 1, k1):
        lv = e_lam[a]
        cv = e_cell[a]
        fv = e_face[a]
        b = a
        while b > k0 and (e_lam[b - 1] > lv or (e_lam[b - 1] == lv and (e_cell[b - 1] > cv or (
                e_cell[b - 1] == cv and e_face[b - 1] > fv)))):
            e_lam[b] = e_lam[b - 1]
            e_cell[b] = e_cell[b - 1]
            e_face[b] = e_face[b - 1]
            b -= 1
        e_lam[b] = lv
        e_cell[b] = cv
        e_face[b] = fv


@jit(parallel=True, fastmath=False)
def _render_rows(p0, p1, origin, r, lam_far, zo, z1, ptr, e_lam, e_cell, e_face,
                 normals, offsets, neighbor, nface, grad, gconst, tie_tol, entry_tol, max_steps,
                 model, ts, rgb, tau, assoc, escale, t_stop, tol, deltas, econsts, Zs, gx, gw, g3x, g3w,
                 dmode, near, far, density, continuous, isov, icol, iop, lit, ldir, lcol, amb, clampl,
                 mip_scalar, out, bound, counts, level):
    """Pixels p0 .. p1-1 (independent: the result does not depend on the thread count)."""
    nts = ts.shape[0]
    niso = isov.shape[0]
    for pid in prange(p0, p1):
        us = np.empty(nts + 6)
        ca = np.empty(4)
        cb = np.empty(4)
        pc = np.empty((3, 3))
        cu = np.empty(niso + 1)
        ck = np.empty(niso + 1, np.int64)
        st = np.empty(7)
        cnt = np.zeros(6, np.int64)
        k0 = ptr[pid]
        k1 = ptr[pid + 1]
        _insertion_sort_entries(k0, k1, e_lam, e_cell, e_face)
        lev = 0
        while True:
            _trace(origin[pid, 0], origin[pid, 1], origin[pid, 2], r[pid, 0], r[pid, 1], r[pid, 2],
                   lam_far[pid], zo[pid], z1[pid],
                   k0, k1, e_lam, e_cell, e_face, normals, offsets, neighbor, nface, grad, gconst, tie_tol,
                   entry_tol, max_steps, model, ts, rgb, tau, assoc, escale, t_stop, deltas[lev], econsts[lev],
                   Zs[lev], gx, gw, g3x, g3w, dmode, near, far, density, continuous, isov, icol, iop, lit, ldir,
                   lcol, amb, clampl, us, ca, cb, pc, cu, ck, st, cnt)
            if st[4] <= tol or lev + 1 >= deltas.shape[0]:
                break
            lev += 1
        if model == 3 and mip_scalar and cnt[0] > 0:
            # colour of the largest scalar met along the ray (equal to the per-channel
            # maximum for a monotone TF)
            _tf_at(st[6], ts, rgb, tau, ca)
            st[0] = ca[0]
            st[1] = ca[1]
            st[2] = ca[2]
            s0 = ts[0]
            s1 = ts[nts - 1]
            u = 1.0
            if s1 > s0:
                u = (st[6] - s0) / (s1 - s0)
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            st[3] = u
        for c in range(7):
            out[pid, c] = st[c]
        bound[pid] = st[4]
        level[pid] = lev
        for c in range(6):
            counts[pid, c] = cnt[c]


