"""Colour interpolation as ParaView's vtkColorTransferFunction does it: in RGB, HSV, CIE
L*a*b* or Moreland's diverging (Msh) space, sampled into piecewise-linear RGB.

A celproj transfer function is piecewise linear in RGB (the pre-integration tables integrate
linear colour along a segment). A colour map interpolated in another space is therefore
sampled: :func:`resample` puts ``per_segment`` RGB nodes in every interval of the map, each
exactly the colour ParaView computes there; between nodes the colour is linear in RGB. The
difference from ParaView's curve between nodes is measured by :func:`sampling_error` (below
1/255 with the default 128 nodes per interval for the shipped maps; the tests check it).

The formulas (written from the published definitions):

* sRGB <-> linear RGB: the sRGB transfer curve (IEC 61966-2-1: 12.92 below 0.0031308 /
  0.04045, the 2.4 power above), as vtkMath::RGBToXYZ uses;
* linear RGB <-> XYZ: the sRGB primaries with the D65 white (0.9505, 1.0, 1.089), and
  XYZ <-> L*a*b* (CIE 1976, the (6/29)^3 threshold);
* Msh (Moreland, "Diverging Color Maps for Scientific Visualization", ISVC 2009): M the
  length of (L, a, b), s = arccos(L / M), h = atan2(b, a); between two saturated colours
  whose hues differ by more than pi/3 a white of M = max(M1, M2, 88) is put in the middle,
  and the hue of an unsaturated end is adjusted towards the other (Moreland's rules);
* HSV: the hexcone model, hue interpolated the short way round the circle (ParaView's
  HSVWrap, on by default).
"""
from __future__ import annotations

import numpy as np

__all__ = ["COLOR_SPACES", "interpolate", "resample", "sampling_error", "rgb_to_lab",
           "lab_to_rgb", "rgb_to_hsv", "hsv_to_rgb"]

#: ParaView's ColorSpace names this module interpolates in ("CIELAB" is ParaView's older name
#: for Lab; "Step" holds each node's colour up to the next node).
COLOR_SPACES = ("RGB", "HSV", "Lab", "CIELAB", "Diverging", "Step")

_WHITE = np.array([0.9505, 1.0, 1.089])
_M = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
_MI = np.linalg.inv(_M)


def _to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c > 0.04045, ((c + 0.055) / 1.055) ** 2.4, c / 12.92)


def _to_srgb(c):
    c = np.asarray(c, np.float64)
    return np.where(c > 0.0031308, 1.055 * np.abs(c) ** (1 / 2.4) - 0.055, 12.92 * c)


def _f(t):
    d = 6.0 / 29.0
    return np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4.0 / 29.0)


def _finv(t):
    d = 6.0 / 29.0
    return np.where(t > d, t ** 3, 3 * d * d * (t - 4.0 / 29.0))


def rgb_to_lab(rgb) -> np.ndarray:
    """sRGB in [0, 1] (..., 3) -> CIE L*a*b* (..., 3)."""
    xyz = _to_linear(rgb) @ _M.T / _WHITE
    fx, fy, fz = (_f(xyz[..., i]) for i in range(3))
    return np.stack([116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)], axis=-1)


def lab_to_rgb(lab) -> np.ndarray:
    """CIE L*a*b* (..., 3) -> sRGB in [0, 1] (out of gamut: divided by the largest channel
    where that is over 1, negative channels 0)."""
    lab = np.asarray(lab, np.float64)
    fy = (lab[..., 0] + 16) / 116
    xyz = np.stack([_finv(fy + lab[..., 1] / 500), _finv(fy), _finv(fy - lab[..., 2] / 200)],
                   axis=-1) * _WHITE
    rgb = _to_srgb(xyz @ _MI.T)
    # out of gamut: scaled down by its largest channel (keeps the hue, as VTK's XYZ to RGB
    # does), then negative channels set to 0
    top = rgb.max(axis=-1, keepdims=True)
    rgb = np.where(top > 1.0, rgb / np.where(top > 1.0, top, 1.0), rgb)
    return np.clip(rgb, 0.0, 1.0)


def rgb_to_hsv(rgb) -> np.ndarray:
    """RGB (..., 3) -> HSV (..., 3), hue in [0, 1)."""
    rgb = np.asarray(rgb, np.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    d = mx - mn
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(mx == r, (g - b) / d, np.where(mx == g, 2 + (b - r) / d, 4 + (r - g) / d))
        h = np.where(d > 0, (h / 6.0) % 1.0, 0.0)
        s = np.where(mx > 0, d / mx, 0.0)
    return np.stack([h, s, mx], axis=-1)


def hsv_to_rgb(hsv) -> np.ndarray:
    hsv = np.asarray(hsv, np.float64)
    h, s, v = hsv[..., 0] % 1.0 * 6.0, hsv[..., 1], hsv[..., 2]
    i = np.floor(h)
    f = h - i
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    i = i.astype(int) % 6
    sel = [np.stack(c, axis=-1) for c in ((v, t, p), (q, v, p), (p, v, t), (p, q, v),
                                          (t, p, v), (v, p, q))]
    out = np.zeros(hsv.shape)
    for k in range(6):
        out = np.where((i == k)[..., None], sel[k], out)
    return out


def _lab_to_msh(lab):
    m = np.linalg.norm(lab, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(m > 0, np.arccos(np.clip(lab[..., 0] / m, -1, 1)), 0.0)
    h = np.arctan2(lab[..., 2], lab[..., 1])
    return np.stack([m, s, h], axis=-1)


def _msh_to_lab(msh):
    m, s, h = msh[..., 0], msh[..., 1], msh[..., 2]
    return np.stack([m * np.cos(s), m * np.sin(s) * np.cos(h), m * np.sin(s) * np.sin(h)],
                    axis=-1)


def _adjust_hue(msh, m_unsat):
    """Moreland's hue of an unsaturated end, spun towards the saturated colour ``msh``."""
    m, s, h = msh
    if m >= m_unsat - 0.1:
        return h
    spin = s * np.sqrt(m_unsat ** 2 - m ** 2) / (m * np.sin(s))
    return h + spin if h > -np.pi / 3 else h - spin


def _msh_path(msh1, msh2, t):
    """Msh a fraction ``t`` of the way from ``msh1`` to ``msh2`` (Moreland's rules)."""
    if msh1[1] > 0.05 and msh2[1] > 0.05 and \
            abs(((msh1[2] - msh2[2] + np.pi) % (2 * np.pi)) - np.pi) > np.pi / 3:
        white = np.array([max(msh1[0], msh2[0], 88.0), 0.0, 0.0])
        out = np.empty(t.shape + (3,))
        first = t < 0.5
        if np.any(first):
            out[first] = _msh_path(msh1, white, 2 * t[first])
        if np.any(~first):
            out[~first] = _msh_path(white, msh2, 2 * t[~first] - 1)
        return out
    msh1, msh2 = msh1.copy(), msh2.copy()
    if msh1[1] < 0.05 and msh2[1] > 0.05:
        msh1[2] = _adjust_hue(msh2, msh1[0])
    elif msh2[1] < 0.05 and msh1[1] > 0.05:
        msh2[2] = _adjust_hue(msh1, msh2[0])
    return (1 - t)[..., None] * msh1 + t[..., None] * msh2


def _diverging(c1, c2, t):
    msh1 = _lab_to_msh(rgb_to_lab(c1))
    msh2 = _lab_to_msh(rgb_to_lab(c2))
    return lab_to_rgb(_msh_to_lab(_msh_path(msh1, msh2, np.asarray(t, np.float64))))


def interpolate(c1, c2, t, space: str = "RGB") -> np.ndarray:
    """The colour a fraction ``t`` (array) of the way from ``c1`` to ``c2`` (RGB in [0, 1])
    in ``space`` (:data:`COLOR_SPACES`); (..., 3) RGB."""
    c1, c2 = np.asarray(c1, np.float64), np.asarray(c2, np.float64)
    t = np.asarray(t, np.float64)
    if space == "RGB":
        return c1 + t[..., None] * (c2 - c1)
    if space == "Step":
        return np.where((t < 1.0)[..., None], c1, c2) * np.ones(t.shape + (1,))
    if space in ("Lab", "CIELAB"):
        l1, l2 = rgb_to_lab(c1), rgb_to_lab(c2)
        return lab_to_rgb(l1 + t[..., None] * (l2 - l1))
    if space == "HSV":
        h1, h2 = rgb_to_hsv(c1), rgb_to_hsv(c2)      # a grey's hue is 0, as in VTK
        dh = h2[0] - h1[0]
        if dh > 0.5:            # the short way round (HSVWrap)
            dh -= 1.0
        elif dh < -0.5:
            dh += 1.0
        hsv = h1 + t[..., None] * (np.array([dh, h2[1] - h1[1], h2[2] - h1[2]]))
        return hsv_to_rgb(hsv)
    if space == "Diverging":
        return _diverging(c1, c2, t)
    raise ValueError(f"colour space {space!r} is not one of {', '.join(COLOR_SPACES)}")


def resample(x, rgb, space: str = "RGB", per_segment: int = 128):
    """Nodes ``(x', rgb')`` of a piecewise-linear RGB map that follows the map with nodes
    ``x`` (increasing), ``rgb`` interpolated in ``space``: the nodes themselves plus
    ``per_segment - 1`` samples inside every interval (none for RGB, which is linear
    already; Step puts a node just below each next node)."""
    x = np.asarray(x, np.float64)
    rgb = np.asarray(rgb, np.float64).reshape(-1, 3)
    if space == "RGB" or x.size < 2:
        return x, rgb
    xs, cs = [x[:1]], [rgb[:1]]
    for j in range(x.size - 1):
        if space == "Step":
            t = np.array([1.0 - 1e-9, 1.0])
            px = x[j] + t * (x[j + 1] - x[j])
            px[0] = np.nextafter(x[j + 1], -np.inf) if px[0] >= x[j + 1] else px[0]
            cs.append(np.stack([rgb[j], rgb[j + 1]]))
            xs.append(px)
            continue
        t = np.arange(1, per_segment + 1) / per_segment
        xs.append(x[j] + t * (x[j + 1] - x[j]))
        c = interpolate(rgb[j], rgb[j + 1], t, space)
        c[-1] = rgb[j + 1]
        cs.append(c)
    xx = np.concatenate(xs)
    keep = np.concatenate([[True], np.diff(xx) > 0])
    return xx[keep], np.clip(np.concatenate(cs), 0.0, 1.0)[keep]


def sampling_error(x, rgb, space: str, per_segment: int = 128, probes: int = 16) -> float:
    """The largest difference (per channel) between the map interpolated in ``space`` and
    its :func:`resample`-d piecewise-linear RGB version, probed between the nodes."""
    xr, cr = resample(x, rgb, space, per_segment)
    x = np.asarray(x, np.float64)
    rgb = np.asarray(rgb, np.float64).reshape(-1, 3)
    worst = 0.0
    for j in range(x.size - 1):
        t = (np.arange(per_segment * probes) + 0.5) / (per_segment * probes)
        exact = interpolate(rgb[j], rgb[j + 1], t, space)
        px = x[j] + t * (x[j + 1] - x[j])
        lin = np.stack([np.interp(px, xr, cr[:, c]) for c in range(3)], axis=-1)
        worst = max(worst, float(np.abs(exact - lin).max()))
    return worst
