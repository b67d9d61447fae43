"""Segment integrals of the reference ray caster, one per optical model (float64).

Part of :mod:`celproj.reference` (the package docstring describes the method).
"""
from __future__ import annotations

import math

from gpuemu.runtime import jit


# ------------------------------------------------------------------ segment integrals
@jit(fastmath=False)
def _tf_at(s, ts, rgb, tau, out):
    """Colour (out[0:3]) and extinction (out[3]) of the piecewise-linear TF at s (clamped)."""
    n = ts.shape[0]
    if n == 1 or s <= ts[0]:
        out[0] = rgb[0, 0]
        out[1] = rgb[0, 1]
        out[2] = rgb[0, 2]
        out[3] = tau[0]
        return
    if s >= ts[n - 1]:
        out[0] = rgb[n - 1, 0]
        out[1] = rgb[n - 1, 1]
        out[2] = rgb[n - 1, 2]
        out[3] = tau[n - 1]
        return
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= s:
            lo = mid
        else:
            hi = mid
    t = (s - ts[lo]) / (ts[hi] - ts[lo])
    for c in range(3):
        out[c] = rgb[lo, c] + t * (rgb[hi, c] - rgb[lo, c])
    out[3] = tau[lo] + t * (tau[hi] - tau[lo])


@jit(fastmath=False)
def _insert(us, nu, u):
    """Insert u (0 < u < 1) into the sorted us[0:nu] (us[0] = 0, us[nu-1] = 1)."""
    k = nu - 1
    while k > 0 and us[k - 1] > u:
        k -= 1
    for m in range(nu, k, -1):
        us[m] = us[m - 1]
    us[k] = u
    return nu + 1


@jit(fastmath=False)
def _breaks(sf, sb, ts, us):
    """u in [0, 1] where the linear scalar sf -> sb crosses a TF control point (sorted)."""
    us[0] = 0.0
    nu = 1
    ds = sb - sf
    k = ts.shape[0]
    if ds > 0.0:
        for j in range(k):
            if ts[j] > sf and ts[j] < sb:
                us[nu] = (ts[j] - sf) / ds
                nu += 1
    elif ds < 0.0:
        for j in range(k - 1, -1, -1):
            if ts[j] < sf and ts[j] > sb:
                us[nu] = (ts[j] - sf) / ds
                nu += 1
    us[nu] = 1.0
    return nu + 1


@jit(fastmath=False, inline="always")
def _emission_poly(ca, cb, h, ta, k, assoc, escale, pc):
    """Coefficients ``pc[0..2, c]`` (in the distance along a piece of length ``h``) of the
    emission term of one linear transfer-function piece from ``ca`` to ``cb``: associated
    colour ``c(x) tau(x)`` (quadratic; ``ta`` is tau at the start, ``k`` its slope) or plain
    emission ``escale c(x)`` (linear)."""
    for c in range(3):
        m = (cb[c] - ca[c]) / h
        if assoc:
            pc[0, c] = ca[c] * ta
            pc[1, c] = ca[c] * k + m * ta
            pc[2, c] = m * k
        else:
            pc[0, c] = escale * ca[c]
            pc[1, c] = escale * m
            pc[2, c] = 0.0


@jit(fastmath=False)
def _quad(h, pc, q0, q1, q2, assoc, escale, rem_after, t_stop, delta, econst, Z, gx, gw, st):
    """st[0:3] += int_0^h P(x) exp(-Q(x)) dx per channel, P(x) = pc[0] + pc[1] x + pc[2] x^2,
    Q(x) = q0 + q1 x + q2 x^2 (non-decreasing where it is an optical depth), by Gauss-Legendre
    on sub-pieces with |Q'| w + |q2| w^2 <= delta; st[4] += the error bound of
    :func:`gauss_error_constant`. Stops the ray (st[5] = 1, st[3] = Q there) where what is
    left of it is provably below t_stop (t_stop < 0: never)."""
    x = 0.0
    aq2 = abs(q2)
    while x < h:
        Qx = q0 + x * (q1 + q2 * x)
        eQ = math.exp(-Qx)
        if t_stop >= 0.0:
            R = eQ if assoc else eQ * escale * ((h - x) + rem_after)
            if R <= t_stop:
                st[4] += R
                st[5] = 1.0
                st[3] = Qx
                return
        dQ = abs(q1 + 2.0 * q2 * x)
        den = dQ + math.sqrt(dQ * dQ + 4.0 * aq2 * delta)
        last = False
        w = 2.0 * delta / den if den > 0.0 else h - x
        if w >= h - x:
            w = h - x
            last = True
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for g in range(gx.shape[0]):
            X = x + w * gx[g]
            e = gw[g] * math.exp(-(q0 + X * (q1 + q2 * X)))
            s0 += e * (pc[0, 0] + X * (pc[1, 0] + X * pc[2, 0]))
            s1 += e * (pc[0, 1] + X * (pc[1, 1] + X * pc[2, 1]))
            s2 += e * (pc[0, 2] + X * (pc[1, 2] + X * pc[2, 2]))
        st[0] += w * s0
        st[1] += w * s1
        st[2] += w * s2
        pm = 0.0
        for c in range(3):
            Pj = pc[0, c] + x * (pc[1, c] + x * pc[2, c])
            dP = pc[1, c] + 2.0 * pc[2, c] * x
            v = abs(Pj) + abs(dP) * w * Z + abs(pc[2, c]) * w * w * Z * Z
            if v > pm:
                pm = v
        st[4] += 0.5 * w * econst * eQ * pm
        if last:
            break
        xn = x + w
        if xn <= x:
            break
        x = xn


@jit(fastmath=False)
def _seg_ea(sf, sb, L, rem_after, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z, gx, gw,
            us, ca, cb, pc, st):
    """Emission-absorption of one segment, attenuated by the ray's optical depth st[3] so far."""
    nu = _breaks(sf, sb, ts, us)
    ds = sb - sf
    for p in range(nu - 1):
        ua = us[p]
        ub = us[p + 1]
        h = (ub - ua) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * ua, ts, rgb, tau, ca)
        _tf_at(sf + ds * ub, ts, rgb, tau, cb)
        ta = ca[3]
        tb = cb[3]
        Dp = 0.5 * (ta + tb) * h
        D0 = st[3]
        k = (tb - ta) / h
        rem = rem_after + (1.0 - ub) * L
        if assoc and ca[0] == cb[0] and ca[1] == cb[1] and ca[2] == cb[2]:
            # constant colour: int c tau exp(-D) = c (exp(-D0) - exp(-D0 - Dp)), exact
            f = math.exp(-D0) * -math.expm1(-Dp)
            for c in range(3):
                st[c] += ca[c] * f
        else:
            _emission_poly(ca, cb, h, ta, k, assoc, escale, pc)
            _quad(h, pc, D0, ta, 0.5 * k, assoc, escale, rem, t_stop, delta, econst, Z, gx, gw, st)
            if st[5] != 0.0:
                return
        st[3] = D0 + Dp
        if t_stop >= 0.0:
            eD = math.exp(-st[3])
            R = eD if assoc else eD * escale * rem
            if R <= t_stop:
                st[4] += R
                st[5] = 1.0
                return


@jit(fastmath=False)
def _dc_weight(z, mode, near, far, density):
    if mode == 0:
        if far == near:
            return 1.0 if z <= near else 0.0
        w = (far - z) / (far - near)
        return 0.0 if w < 0.0 else (1.0 if w > 1.0 else w)
    return math.exp(-density * (z - near)) if z > near else 1.0


@jit(fastmath=False)
def _seg_emission(sf, sb, L, za, zb, dc, dmode, near, far, density, continuous, ts, rgb, tau, assoc, escale,
                  delta, econst, Z, gx, gw, g3x, g3w, us, ca, cb, pc, st):
    """Emission only (dc False) or depth-cued emission of one segment into st[0:3] (exact for
    the polynomial cases; exp depth cueing by :func:`_quad`)."""
    nu = _breaks(sf, sb, ts, us)
    dz = zb - za
    if dc and continuous and dz != 0.0:
        u = (near - za) / dz
        if u > 0.0 and u < 1.0:
            nu = _insert(us, nu, u)
        if dmode == 0:
            u = (far - za) / dz
            if u > 0.0 and u < 1.0:
                nu = _insert(us, nu, u)
    ds = sb - sf
    wf = 1.0
    if dc and not continuous:
        wf = _dc_weight(za, dmode, near, far, density)
        if wf == 0.0:
            return
    for p in range(nu - 1):
        ua = us[p]
        ub = us[p + 1]
        h = (ub - ua) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * ua, ts, rgb, tau, ca)
        _tf_at(sf + ds * ub, ts, rgb, tau, cb)
        ta = ca[3]
        k = (cb[3] - ta) / h
        _emission_poly(ca, cb, h, ta, k, assoc, escale, pc)
        z0 = za + dz * ua
        z1 = za + dz * ub
        zmid = 0.5 * (z0 + z1)
        if dc and continuous and dmode == 1 and zmid > near:
            # exp(-density (z - near)), z linear in x: Gauss with the error bound
            _quad(h, pc, density * (z0 - near), density * (z1 - z0) / h, 0.0, assoc, escale, 0.0, -1.0,
                  delta, econst, Z, gx, gw, st)
            continue
        # polynomial integrand of degree <= 3 (linear weight): 3-point Gauss is exact
        w0 = 1.0
        w1 = 0.0
        if dc and continuous and dmode == 0:
            w0 = _dc_weight(z0, 0, near, far, density)
            w1 = (_dc_weight(z1, 0, near, far, density) - w0) / h
        for g in range(g3x.shape[0]):
            X = h * g3x[g]
            wt = g3w[g] * h * wf * (w0 + w1 * X)
            for c in range(3):
                st[c] += wt * (pc[0, c] + X * (pc[1, c] + X * pc[2, c]))


@jit(fastmath=False)
def _seg_absorption(sf, sb, L, ts, rgb, tau, us, ca, cb, st):
    nu = _breaks(sf, sb, ts, us)
    ds = sb - sf
    for p in range(nu - 1):
        h = (us[p + 1] - us[p]) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * us[p], ts, rgb, tau, ca)
        _tf_at(sf + ds * us[p + 1], ts, rgb, tau, cb)
        st[3] += 0.5 * (ca[3] + cb[3]) * h


@jit(fastmath=False)
def _seg_mip(sf, sb, ts, rgb, tau, ca, st):
    lo = min(sf, sb)
    hi = max(sf, sb)
    _tf_at(lo, ts, rgb, tau, ca)
    for c in range(3):
        if ca[c] > st[c]:
            st[c] = ca[c]
    _tf_at(hi, ts, rgb, tau, ca)
    for c in range(3):
        if ca[c] > st[c]:
            st[c] = ca[c]
    for j in range(ts.shape[0]):
        if ts[j] > lo and ts[j] < hi:
            for c in range(3):
                if rgb[j, c] > st[c]:
                    st[c] = rgb[j, c]
    n = ts.shape[0]
    s0 = ts[0]
    s1 = ts[n - 1]
    u = 1.0
    if s1 > s0:
        u = (hi - s0) / (s1 - s0)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
    if u > st[3]:
        st[3] = u


@jit(fastmath=False)
def _seg_iso(sf, sb, lam_a, L, gx_, gy_, gz_, isov, icol, iop, lit, ldir, lcol, amb, clampl, t_stop, cu, ck,
             st):
    """Isosurface crossings of one segment, composited front to back into st (st[3] =
    transmittance). A crossing of iso-value v is where the side (s >= v) changes between the
    segment's ends, which counts every crossing of a continuous field exactly once."""
    ds = sb - sf
    n = 0
    for k in range(isov.shape[0]):
        v = isov[k]
        if (sf >= v) != (sb >= v):
            u = (v - sf) / ds
            # insertion by (u, k)
            q = n
            while q > 0 and cu[q - 1] > u:
                cu[q] = cu[q - 1]
                ck[q] = ck[q - 1]
                q -= 1
            cu[q] = u
            ck[q] = k
            n += 1
    if n == 0:
        return
    l0 = 1.0
    l1 = 1.0
    l2 = 1.0
    if lit:
        g = math.sqrt(gx_ * gx_ + gy_ * gy_ + gz_ * gz_)
        nx = 0.0
        ny = 0.0
        nz = 0.0
        if g > 0.0:
            nx = gx_ / g
            ny = gy_ / g
            nz = gz_ / g
        l0 = amb[0]
        l1 = amb[1]
        l2 = amb[2]
        for m in range(ldir.shape[0]):
            d = abs(nx * ldir[m, 0] + ny * ldir[m, 1] + nz * ldir[m, 2])
            l0 += d * lcol[m, 0]
            l1 += d * lcol[m, 1]
            l2 += d * lcol[m, 2]
        if clampl:
            l0 = min(max(l0, 0.0), 1.0)
            l1 = min(max(l1, 0.0), 1.0)
            l2 = min(max(l2, 0.0), 1.0)
    for q in range(n):
        k = ck[q]
        a = iop[k]
        T = st[3]
        st[0] += T * a * icol[k, 0] * l0
        st[1] += T * a * icol[k, 1] * l1
        st[2] += T * a * icol[k, 2] * l2
        st[3] = T * (1.0 - a)
        if st[6] < 0.0:
            st[6] = lam_a + cu[q] * L          # depth of the first hit
        if st[3] <= t_stop:
            st[4] += st[3]
            st[5] = 1.0
            return


