"""Optical models of the slides and the float64 ground truth of a ray segment.

A ray segment through one cell has front scalar ``s_f``, back scalar ``s_b`` and length ``l``;
the scalar is linear along it: ``s(x) = s_f + (s_b - s_f) x / l``, ``0 <= x <= l`` (x from the
front). With a :class:`~celproj.optics.transfer.TransferFunction` giving colour ``c(s)`` and
extinction ``tau(s)`` (per mesh unit):

=====================  =====================================================  ==============  =======
model                  segment value (RGBA)                                   blending         sorted
=====================  =====================================================  ==============  =======
EmissionAbsorption     ``C = int_0^l E(x) exp(-int_0^x tau) dx``,            over, back to    yes
                       ``alpha = 1 - exp(-int_0^l tau)``                     front
EmissionOnly           ``C = int_0^l E(x) dx``, alpha 0                        add              no
AbsorptionOnly         colour 0, ``alpha = 1 - exp(-int_0^l tau)``           dst*(1-alpha)    no
MaximumIntensity       per channel ``max c(s)`` over the segment's scalars,  max              no
                       alpha ``max u(s)``, u the scalar mapped to [0, 1]
Isosurface             colour of the first iso-value crossed (front to        opaque, depth    only if
                       back), alpha its opacity (1: opaque)                   test             opacity<1
DepthCue               EmissionOnly times a depth weight ``w(z)``             add              no
=====================  =====================================================  ==============  =======

Emission ``E``: ``"associated"`` (default) ``E = c(s) tau(s)`` -- the TF colour is the colour
*associated* with the extinction, as the slides' pre-integrated renderer composites with
``C_dst = C + (1 - alpha) C_dst`` back to front; ``"separate"``: ``E = emission_scale * c(s)``
(an emission density per mesh unit independent of ``tau``).

:func:`segment_integral` evaluates these in float64. For emission-absorption it splits the
segment where ``s(x)`` crosses a control point of the TF (so ``c`` and ``tau`` are linear on
every piece), integrates ``tau`` exactly (trapezoid of a linear function), splits each piece
further at equal increments of optical depth ``delta = 1/2`` (roots of the quadratic optical
depth, computed in the cancellation-free form) and applies 8-point Gauss-Legendre quadrature
to ``E(x) exp(-D(x))`` on every sub-piece (the integrand is a quadratic polynomial times
``exp`` of a quadratic whose range is at most 1/2: the quadrature error is below 1e-15
relative). Past an optical depth of 50 the remaining colour (< 2e-22) is dropped; opacity
uses ``-expm1(-D)`` of the exact total optical depth, so large ``tau l`` gives neither
overflow nor NaN. Equal ``s_f`` and ``s_b`` need no special case (one piece).
"""
from __future__ import annotations

from dataclasses import dataclass

from gpuemu.runtime import jit
import numpy as np

from .transfer import TransferFunction

__all__ = ["OpticalModel", "EmissionAbsorption", "EmissionOnly", "AbsorptionOnly", "MaximumIntensity",
           "Isosurface", "DepthCue", "segment_integral", "get_model", "isosurface_lighting"]


@dataclass(frozen=True)
class OpticalModel:
    """Base class. ``needs_sorting``: the blend is not commutative, cells must be drawn in
    visibility order. ``table_kind``: ``"3d"`` (s_f, s_b, l), ``"2d"`` (s_f, s_b) or
    ``"2d_per_length"`` (a 2D table of a value per unit length, multiplied by ``l``)."""

    name = "base"
    blend = ""
    needs_sorting = False
    table_kind = "3d"

    @property
    def key(self) -> tuple:
        return (self.name,) + tuple(repr(v) for v in self.__dict__.values())


@dataclass(frozen=True)
class EmissionAbsorption(OpticalModel):
    """Emission and absorption; ``emission`` is ``"associated"`` or ``"separate"``."""

    emission: str = "associated"
    emission_scale: float = 1.0
    name = "emission_absorption"
    blend = "GL_ONE, GL_ONE_MINUS_SRC_ALPHA (back to front)"
    needs_sorting = True
    table_kind = "3d"

    def __post_init__(self):
        if self.emission not in ("associated", "separate"):
            raise ValueError(f"emission must be 'associated' or 'separate', got {self.emission!r}")


@dataclass(frozen=True)
class EmissionOnly(OpticalModel):
    """Emission without absorption (additive; no sorting)."""

    emission: str = "associated"
    emission_scale: float = 1.0
    name = "emission_only"
    blend = "GL_ONE, GL_ONE"
    table_kind = "2d_per_length"


@dataclass(frozen=True)
class AbsorptionOnly(OpticalModel):
    """Absorption without emission (multiplicative; no sorting)."""

    name = "absorption_only"
    blend = "GL_ZERO, GL_ONE_MINUS_SRC_ALPHA"
    table_kind = "3d"


@dataclass(frozen=True)
class MaximumIntensity(OpticalModel):
    """Maximum intensity projection (``EXT_blend_minmax`` ``MAX``; no sorting)."""

    name = "mip"
    blend = "GL_MAX_EXT"
    table_kind = "2d"


@dataclass(frozen=True)
class Isosurface(OpticalModel):
    """One or several isosurfaces.

    Parameters
    ----------
    isovalues : tuple of float
    colors : tuple of (r, g, b), optional
        One per iso-value (default: white); the flat shading colour, or the material colour
        modulated by :func:`isosurface_lighting` when ``lit``.
    opacities : tuple of float, optional
        Default 1 (opaque: depth test, no sorting). Any opacity < 1 makes the model
        non-commutative (sorted, "over").
    lit : bool
        Per-cell lighting from the scalar gradient (computed by the renderer's vertex
        program as in the slides).
    """

    isovalues: tuple = (0.5,)
    colors: tuple | None = None
    opacities: tuple | None = None
    lit: bool = False
    name = "isosurface"
    table_kind = "2d"

    def __post_init__(self):
        iso = tuple(float(v) for v in np.atleast_1d(self.isovalues))
        if not iso or not all(np.isfinite(iso)):
            raise ValueError("isovalues must be finite and at least one")
        object.__setattr__(self, "isovalues", iso)
        cols = self.colors if self.colors is not None else ((1.0, 1.0, 1.0),) * len(iso)
        cols = tuple(tuple(float(c) for c in col) for col in cols)
        ops = self.opacities if self.opacities is not None else (1.0,) * len(iso)
        ops = tuple(float(o) for o in ops)
        if len(cols) != len(iso) or len(ops) != len(iso) or any(len(c) != 3 for c in cols):
            raise ValueError("need one (r, g, b) colour and one opacity per iso-value")
        object.__setattr__(self, "colors", cols)
        object.__setattr__(self, "opacities", ops)

    @property
    def needs_sorting(self):
        return any(o < 1.0 for o in self.opacities)

    @property
    def blend(self):
        return "GL_ONE, GL_ONE_MINUS_SRC_ALPHA (sorted)" if self.needs_sorting else "opaque, depth test, alpha test"


@dataclass(frozen=True)
class DepthCue(OpticalModel):
    """Intensity depth cueing: emission only, weighted by depth ``z`` (eye distance).

    ``mode="linear"``: ``w = (far - z) / (far - near)`` clamped to [0, 1] (GL_LINEAR fog);
    ``mode="exp"``: ``w = exp(-density * (z - near))`` for ``z >= near``.
    """

    near: float = 0.0
    far: float = 1.0
    mode: str = "linear"
    density: float = 1.0
    emission: str = "associated"
    emission_scale: float = 1.0
    name = "depth_cue"
    blend = "GL_ONE, GL_ONE (weighted by fog / primary colour)"
    table_kind = "2d_per_length"

    def weight(self, z):
        """Depth weight ``w(z)`` (float64, same shape as ``z``)."""
        z = np.asarray(z, dtype=np.float64)
        if self.mode == "linear":
            return np.clip((self.far - z) / (self.far - self.near), 0.0, 1.0)
        if self.mode == "exp":
            return np.exp(-self.density * np.maximum(z - self.near, 0.0))
        raise ValueError(f"unknown depth-cue mode {self.mode!r}")


_NAMES = {"emission_absorption": EmissionAbsorption, "ea": EmissionAbsorption, "emission_only": EmissionOnly,
          "emission": EmissionOnly, "absorption_only": AbsorptionOnly, "absorption": AbsorptionOnly,
          "mip": MaximumIntensity, "maximum_intensity": MaximumIntensity, "depth_cue": DepthCue}


def get_model(model) -> OpticalModel:
    """An :class:`OpticalModel` from an instance or a name (``"emission_absorption"``, ``"ea"``,
    ``"emission_only"``, ``"absorption_only"``, ``"mip"``, ``"depth_cue"``)."""
    if isinstance(model, OpticalModel):
        return model
    if isinstance(model, str) and model.lower() in _NAMES:
        return _NAMES[model.lower()]()
    raise ValueError(f"unknown optical model {model!r}; names: {', '.join(_NAMES)} (isosurfaces: Isosurface(...))")


def isosurface_lighting(gradient, ambient, lights) -> np.ndarray:
    """Double-sided diffuse lighting of isosurfaces from the cell gradients.

    ``color = ambient + sum_k |n . L_k| color_k`` with ``n = g / |g|`` (the slides' listing:
    ``DP3``, ``MAX R2, R2, -R2``; its ``MAD R3, R1, c[33], R2`` is read as the intended
    ``R3 += R2 * c[33]``). ``gradient`` ``(n, 3)``; ``lights`` a list of (direction (3,),
    colour (3,)); returns ``(n, 3)`` float64 (not clamped).
    """
    g = np.asarray(gradient, dtype=np.float64)
    nrm = np.linalg.norm(g, axis=-1, keepdims=True)
    n = np.divide(g, nrm, out=np.zeros_like(g), where=nrm > 0)
    out = np.broadcast_to(np.asarray(ambient, np.float64), g.shape).copy()
    for d, c in lights:
        d = np.asarray(d, np.float64)
        d = d / np.linalg.norm(d)
        out += np.abs(n @ d)[:, None] * np.asarray(c, np.float64)[None, :]
    return out


# ---------------------------------------------------------------- kernels
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = (0.5 * (_GL_X + 1.0)).astype(np.float64)    # nodes on [0, 1]
_GL_W = (0.5 * _GL_W).astype(np.float64)
D_CUT = 50.0
DELTA_D = 0.5


@jit(fastmath=False)
def _interp1(x, xp, fp):
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    t = (x - xp[lo]) / (xp[hi] - xp[lo])
    return fp[lo] + t * (fp[hi] - fp[lo])


@jit(fastmath=False)
def _ea_one(ts, rgb, tau, sf, sb, l, separate, escale, glx, glw, out):
    """Emission-absorption of one segment into out[0:4] (float64)."""
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    out[3] = 0.0
    if not (l > 0.0):
        return
    k = ts.shape[0]
    # piece boundaries in u = x / l in [0, 1]
    us = np.empty(k + 2)
    nu = 0
    us[nu] = 0.0
    nu += 1
    ds = sb - sf
    if ds != 0.0:
        if ds > 0.0:
            for j in range(k):
                if ts[j] > sf and ts[j] < sb:
                    us[nu] = (ts[j] - sf) / ds
                    nu += 1
        else:
            for j in range(k - 1, -1, -1):
                if ts[j] < sf and ts[j] > sb:
                    us[nu] = (ts[j] - sf) / ds
                    nu += 1
    us[nu] = 1.0
    nu += 1
    Dacc = 0.0
    cr = 0.0
    cg = 0.0
    cb = 0.0
    for p in range(nu - 1):
        ua = us[p]
        ub = us[p + 1]
        h = (ub - ua) * l
        if h <= 0.0:
            continue
        sa = sf + ds * ua
        sbb = sf + ds * ub
        ta = _interp1(sa, ts, tau)
        tb = _interp1(sbb, ts, tau)
        ra = _interp1(sa, ts, rgb[:, 0])
        rb = _interp1(sbb, ts, rgb[:, 0])
        ga = _interp1(sa, ts, rgb[:, 1])
        gb = _interp1(sbb, ts, rgb[:, 1])
        ba = _interp1(sa, ts, rgb[:, 2])
        bb = _interp1(sbb, ts, rgb[:, 2])
        Dpiece = 0.5 * (ta + tb) * h
        if Dacc < D_CUT:
            # sub-pieces at equal optical-depth increments; kq = d tau / dx
            kq = (tb - ta) / h
            Duse = Dpiece
            if Dacc + Duse > D_CUT:
                Duse = D_CUT - Dacc
            nsub = int(np.ceil(Duse / DELTA_D))
            if nsub < 1:
                nsub = 1
            x0 = 0.0
            for q in range(nsub):
                if q == nsub - 1 and Duse >= Dpiece:
                    x1 = h
                else:
                    dd = Duse * (q + 1) / nsub
                    disc = ta * ta + 2.0 * kq * dd
                    if disc < 0.0:
                        disc = 0.0
                    den = ta + np.sqrt(disc)
                    x1 = 2.0 * dd / den if den > 0.0 else h
                    if x1 > h:
                        x1 = h
                w = x1 - x0
                if w > 0.0:
                    for g in range(glx.shape[0]):
                        x = x0 + w * glx[g]
                        t = x / h
                        tx = ta + (tb - ta) * t
                        Dx = Dacc + x * (ta + 0.5 * kq * x)
                        att = np.exp(-Dx)
                        e = escale if separate else tx
                        wgt = glw[g] * w * att * e
                        cr += wgt * (ra + (rb - ra) * t)
                        cg += wgt * (ga + (gb - ga) * t)
                        cb += wgt * (ba + (bb - ba) * t)
                x0 = x1
        Dacc += Dpiece
    out[0] = cr
    out[1] = cg
    out[2] = cb
    out[3] = -np.expm1(-Dacc)


@jit(fastmath=False)
def _ea_many(ts, rgb, tau, sf, sb, l, separate, escale, glx, glw, out):
    tmp = np.empty(4)
    for i in range(sf.shape[0]):
        _ea_one(ts, rgb, tau, sf[i], sb[i], l[i], separate, escale, glx, glw, tmp)
        for c in range(4):
            out[i, c] = tmp[c]


def _piece_table(tf: TransferFunction, sf, sb):
    """Exact mean over [sf, sb] (scalar space) of tau, c*tau and c, by Simpson per linear piece.

    Returns (mean_tau (n,), mean_ctau (n, 3), mean_c (n, 3)); at sf == sb the point values.
    """
    sf = np.asarray(sf, np.float64)
    sb = np.asarray(sb, np.float64)
    lo, hi = np.minimum(sf, sb), np.maximum(sf, sb)
    Ft = _cumulative(tf)
    mt = np.empty(sf.shape)
    mct = np.empty(sf.shape + (3,))
    mc = np.empty(sf.shape + (3,))
    eq = hi - lo <= 1e-12 * np.maximum(1.0, np.abs(hi))
    w = np.where(eq, 1.0, hi - lo)
    I_hi, I_lo = Ft(hi), Ft(lo)
    mt[:] = np.where(eq, tf.extinction(lo), (I_hi[0] - I_lo[0]) / w)
    pc, pt = tf.color(0.5 * (lo + hi)), tf.extinction(0.5 * (lo + hi))
    mct[:] = np.where(eq[..., None], pc * pt[..., None], (I_hi[1] - I_lo[1]) / w[..., None])
    mc[:] = np.where(eq[..., None], pc, (I_hi[2] - I_lo[2]) / w[..., None])
    return mt, mct, mc


def _cumulative(tf: TransferFunction):
    """Integral functions s -> (int tau, int c tau (3,), int c (3,)) from s_0 (exact, piecewise)."""
    s, c, t = tf.s, tf.rgb, tf.tau
    # per-piece integrals, exact: tau linear (trapezoid), c*tau quadratic (Simpson)
    h = np.diff(s)
    It = 0.5 * (t[1:] + t[:-1]) * h
    cm = 0.5 * (c[1:] + c[:-1])
    tm = 0.5 * (t[1:] + t[:-1])
    Ict = (h[:, None] / 6.0) * (c[:-1] * t[:-1, None] + 4 * cm * tm[:, None] + c[1:] * t[1:, None])
    Ic = 0.5 * (c[1:] + c[:-1]) * h[:, None]
    Ct = np.r_[0.0, np.cumsum(It)]
    Cct = np.vstack([np.zeros(3), np.cumsum(Ict, axis=0)])
    Cc = np.vstack([np.zeros(3), np.cumsum(Ic, axis=0)])

    def F(x):
        x = np.asarray(x, np.float64)
        j = np.clip(np.searchsorted(s, x, side="right") - 1, 0, max(s.size - 2, 0))
        if s.size == 1:
            return (x - s[0]) * t[0], (x - s[0])[..., None] * c[0] * t[0], (x - s[0])[..., None] * c[0]
        x0 = s[j]
        # below s_0 / above s_{k-1}: constant extension
        xl = np.clip(x, s[0], s[-1])
        d = xl - x0
        hj = h[j]
        u = d / hj
        t0, t1 = t[j], t[j + 1]
        c0, c1 = c[j], c[j + 1]
        tx = t0 + (t1 - t0) * u
        cx = c0 + (c1 - c0) * u[..., None]
        tmid = t0 + (t1 - t0) * u / 2
        cmid = c0 + (c1 - c0) * (u / 2)[..., None]
        It_x = 0.5 * (t0 + tx) * d
        Ict_x = (d / 6.0)[..., None] * (c0 * t0[..., None] + 4 * cmid * tmid[..., None] + cx * tx[..., None])
        Ic_x = 0.5 * (c0 + cx) * d[..., None]
        below = np.minimum(x - s[0], 0.0)
        above = np.maximum(x - s[-1], 0.0)
        ext_t = below * t[0] + above * t[-1]
        ext_ct = below[..., None] * c[0] * t[0] + above[..., None] * c[-1] * t[-1]
        ext_c = below[..., None] * c[0] + above[..., None] * c[-1]
        return (Ct[j] + It_x + ext_t, Cct[j] + Ict_x + ext_ct, Cc[j] + Ic_x + ext_c)

    return F


def _mip(tf: TransferFunction, sf, sb):
    lo, hi = np.minimum(sf, sb), np.maximum(sf, sb)
    rgb = np.maximum(tf.color(lo), tf.color(hi))
    inside = (tf.s[None, :] > lo.reshape(-1, 1)) & (tf.s[None, :] < hi.reshape(-1, 1))
    if inside.any():
        cand = np.where(inside[..., None], tf.rgb[None], 0.0).max(axis=1).reshape(rgb.shape)
        rgb = np.maximum(rgb, cand)
    s0, s1 = tf.domain
    u = np.clip((hi - s0) / (s1 - s0), 0, 1) if s1 > s0 else np.ones_like(hi)
    return np.concatenate([rgb, u[..., None]], axis=-1)


def _iso(model: Isosurface, sf, sb):
    out = np.zeros(sf.shape + (4,))
    iso = np.asarray(model.isovalues)
    cols = np.asarray(model.colors)
    ops = np.asarray(model.opacities)
    ds = sb - sf
    # position of each crossing along the segment (front = 0); inf where not crossed
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (iso[None, :] - sf.reshape(-1, 1)) / ds.reshape(-1, 1)
    flat = (ds.reshape(-1, 1) == 0) & (iso[None, :] == sf.reshape(-1, 1))
    u = np.where(flat, 0.0, u)
    hit = (u >= 0) & (u <= 1) & np.isfinite(u)
    u = np.where(hit, u, np.inf)
    order = np.argsort(u, axis=1, kind="stable")
    acc = np.zeros((sf.size, 4))
    for k in range(iso.size):
        j = order[:, k]
        h = hit[np.arange(sf.size), j]
        a = ops[j] * h
        trans = 1.0 - acc[:, 3]
        acc[:, :3] += (trans * a)[:, None] * cols[j]
        acc[:, 3] += trans * a
    return acc.reshape(sf.shape + (4,))


def segment_integral(tf: TransferFunction | None, sf, sb, l, model="emission_absorption") -> np.ndarray:
    """RGBA contribution of ray segments in float64 (the shared ground truth).

    Parameters
    ----------
    tf : TransferFunction or None
        Not used by :class:`Isosurface` (which carries its own colours).
    sf, sb, l : array_like
        Front scalar, back scalar, length (mesh units), broadcast together; ``l >= 0``.
    model : OpticalModel or str

    Returns
    -------
    ndarray, shape (broadcast shape) + (4,), float64
        Associated colour and opacity (module docstring). For :class:`DepthCue` the
        undecorated emission: multiply by ``model.weight(z)``.
    """
    model = get_model(model)
    sf, sb, l = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (sf, sb, l)))
    shape = sf.shape
    sf, sb, l = sf.ravel(), sb.ravel(), l.ravel()
    if np.any(l < 0) or not np.all(np.isfinite(l)):
        raise ValueError("segment lengths must be finite and >= 0")
    if not (np.all(np.isfinite(sf)) and np.all(np.isfinite(sb))):
        raise ValueError("segment scalars must be finite")
    if isinstance(model, Isosurface):
        return _iso(model, sf, sb).reshape(shape + (4,))
    if tf is None:
        raise ValueError(f"model {model.name} needs a transfer function")
    if isinstance(model, EmissionAbsorption):
        out = np.empty((sf.size, 4))
        _ea_many(tf.s, np.ascontiguousarray(tf.rgb), tf.tau, sf, sb, l, model.emission == "separate",
                 float(model.emission_scale), _GL_X, _GL_W, out)
        return out.reshape(shape + (4,))
    if isinstance(model, (EmissionOnly, DepthCue)):
        mt, mct, mc = _piece_table(tf, sf, sb)
        e = mct if model.emission == "associated" else mc * model.emission_scale
        return np.concatenate([e * l[:, None], np.zeros((sf.size, 1))], axis=1).reshape(shape + (4,))
    if isinstance(model, AbsorptionOnly):
        mt, _, _ = _piece_table(tf, sf, sb)
        a = -np.expm1(-mt * l)
        return np.concatenate([np.zeros((sf.size, 3)), a[:, None]], axis=1).reshape(shape + (4,))
    if isinstance(model, MaximumIntensity):
        return _mip(tf, sf, sb).reshape(shape + (4,))
    raise ValueError(f"no segment integral for model {model!r}")
