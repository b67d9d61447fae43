"""Conventional fragment shading of GL 1.4: texture environments (section 3.8.13, 3.8.15),
color sum (section 3.9, EXT_secondary_color) and fog (section 3.10, NV_fog_distance).

Used for the texture units that no texture shader, register combiners or ATI fragment shader
takes over. All arithmetic is float32, in the order the spec's formulas are written; each
texture function's result is clamped to [0, 1] (the spec's values are all in [0, 1]; ADD,
ADD_SIGNED, SUBTRACT, DOT3 and the scales need the clamp). By default no intermediate
quantization is applied (the final 8-bit rounding happens in the per-fragment operations);
``stage_bits=8`` rounds every unit's, the color sum's and the fog's result to 8 bits, as the
2002 hardware's fixed-point texture environment did (the exact hardware precision is not
documented; this is an approximation of it).

Texture objects are used through a small interface: ``tex.base_format`` (a base-format name
such as ``"LUMINANCE_ALPHA"`` or its GL enumerant), ``tex.sample(coords, lod)`` with coords
float32 (N, 3) = (s/q, t/q, r/q) and lod float32 (N,), returning float32 (N, ncomp) in the
base format's component order (A / L / L,A / I / R,G,B / R,G,B,A), and optionally
``tex.is_complete()``.
"""
from __future__ import annotations

import math

import numpy as np

from .. import gl
from ..runtime import jit
from ..runtime.quantizers import quantize_unorm
from .fragments import Fragments
from .state import FogState, TexUnitState

__all__ = ["texenv_shade", "texture_source_color", "apply_texenv", "color_sum", "fog_factor",
           "apply_fog", "color_sum_and_fog", "exp_f32", "quantize_unorm", "ConventionalShading"]

_F1 = np.float32(1.0)
_F0 = np.float32(0.0)
_HALF = np.float32(0.5)
_F4 = np.float32(4.0)

_BASE_NAMES = {gl.ALPHA: "ALPHA", gl.LUMINANCE: "LUMINANCE", gl.LUMINANCE_ALPHA:
               "LUMINANCE_ALPHA", gl.INTENSITY: "INTENSITY", gl.RGB: "RGB", gl.RGBA: "RGBA"}
_NCOMP = {"ALPHA": 1, "LUMINANCE": 1, "LUMINANCE_ALPHA": 2, "INTENSITY": 1, "RGB": 3, "RGBA": 4}


#: NV_texture_shader: "If the base internal format of the texture is HILO_NV, DSDT_NV, or
#: DSDT_MAG_NV ... the texture function always operates as if the texture function is NONE";
#: DSDT_MAG_INTENSITY_NV acts as INTENSITY with the vibrance as the intensity.
_NONE_BASES = {"HILO": 2, "DSDT": 2, "DSDT_MAG": 3}
_ALL_NCOMP = dict(_NCOMP, **_NONE_BASES, DSDT_MAG_INTENSITY=4)


def _base_name(base) -> str:
    if isinstance(base, str):
        name = base.upper()
    else:
        name = _BASE_NAMES.get(int(base), gl.name(int(base)))
    if name.endswith("_NV"):
        name = name[:-3]
    if name not in _ALL_NCOMP:
        raise ValueError(f"conventional texturing: unknown base internal format {name} (allowed: "
                         f"{', '.join(_ALL_NCOMP)})")
    return name


def _env_base(name: str) -> str:
    """The base format that selects the texture function ("NONE" for HILO / DSDT formats)."""
    if name in _NONE_BASES:
        return "NONE"
    return "INTENSITY" if name == "DSDT_MAG_INTENSITY" else name


def _clamp_signed(v: np.ndarray) -> np.ndarray:
    # NV_texture_shader: texture function results lie in [-1, 1] (signed texels); for
    # unsigned inputs this is GL 1.4's [0, 1]. NaN -> 0.
    return np.where(np.isnan(v), _F0, np.clip(v, -_F1, _F1)).astype(np.float32)


def _clamp01(v: np.ndarray) -> np.ndarray:
    # NaN -> 0, like a conversion to fixed point.
    return np.where(v > _F0, np.minimum(v, _F1), _F0).astype(np.float32)


def texture_source_color(values: np.ndarray, base) -> np.ndarray:
    """Table 3.21: filtered texture components to the texture source color (Cs, As).

    Parameters
    ----------
    values : float32 (N, ncomp)
        Components in base-format order.
    base : str or int
        Base internal format.

    Returns
    -------
    float32 (N, 4)
        ALPHA -> (0, 0, 0, At); LUMINANCE -> (Lt, Lt, Lt, 1); LUMINANCE_ALPHA -> (Lt, Lt, Lt, At);
        INTENSITY -> (It, It, It, It); RGB -> (Rt, Gt, Bt, 1); RGBA -> (Rt, Gt, Bt, At);
        NV_texture_shader: DSDT_MAG_INTENSITY -> (V, V, V, V) (vibrance as intensity),
        HILO / DSDT / DSDT_MAG -> (0, 0, 0, 0).
    """
    name = _base_name(base)
    v = np.asarray(values, dtype=np.float32)
    if v.ndim == 1:
        v = v[:, None]
    if v.shape[1] != _ALL_NCOMP[name]:
        raise ValueError(f"texture values for {name} must have {_ALL_NCOMP[name]} components, "
                         f"got {v.shape[1]}")
    n = v.shape[0]
    out = np.empty((n, 4), np.float32)
    if name in _NONE_BASES:
        out[:] = 0.0  # never used by their own unit (function NONE); a crossbar reads 0
    elif name == "DSDT_MAG_INTENSITY":
        out[:, :] = v[:, 3:4]
    elif name == "ALPHA":
        out[:, :3] = 0.0
        out[:, 3] = v[:, 0]
    elif name == "LUMINANCE":
        out[:, :3] = v[:, :1]
        out[:, 3] = 1.0
    elif name == "LUMINANCE_ALPHA":
        out[:, :3] = v[:, :1]
        out[:, 3] = v[:, 1]
    elif name == "INTENSITY":
        out[:, :] = v[:, :1]
    elif name == "RGB":
        out[:, :3] = v
        out[:, 3] = 1.0
    else:
        out[:] = v
    return out


def _legacy(mode: int, base: str, cp: np.ndarray, cs: np.ndarray, cc: np.ndarray,
            decal_undefined: str) -> np.ndarray:
    """Tables 3.22 and 3.23 for one base format, with NV_texture_shader's amendments for
    signed texels: the BLEND and DECAL weights are max(0, .), results are clamped to [-1, 1]
    (both no-ops for unsigned texels). cp = previous (Cf, Af), cs = (Cs, As) from Table 3.21,
    cc = TEXTURE_ENV_COLOR; all float32 (N, 4) / (4,)."""
    Cp, Ap = cp[:, :3], cp[:, 3]
    Cs, As = cs[:, :3], cs[:, 3]
    Ws, Was = np.maximum(Cs, _F0), np.maximum(As, _F0)  # weights clamped positive
    Cc, Ac = cc[:3], cc[3]
    out = np.empty_like(cp)
    has_color = base != "ALPHA"
    has_alpha = base in ("ALPHA", "LUMINANCE_ALPHA", "INTENSITY", "RGBA")
    if mode == gl.REPLACE:
        out[:, :3] = Cs if has_color else Cp
        out[:, 3] = As if has_alpha else Ap
    elif mode == gl.MODULATE:
        out[:, :3] = Cp * Cs if has_color else Cp
        out[:, 3] = Ap * As if has_alpha else Ap
    elif mode == gl.DECAL:
        if base == "RGB":
            out[:, :3] = Cs
        elif base == "RGBA":
            out[:, :3] = Cp * (_F1 - Was[:, None]) + Cs * Was[:, None]
        elif decal_undefined == "error":
            raise ValueError(f"TEXTURE_ENV_MODE DECAL is undefined for base format {base} "
                             "(GL 1.4 Table 3.22)")
        else:
            out[:, :3] = Cp  # NV_texture_shader: "Rv = Rf (no longer undefined)"
        out[:, 3] = Ap
    elif mode == gl.BLEND:
        out[:, :3] = Cp * (_F1 - Ws) + Cc * Ws if has_color else Cp
        if base == "INTENSITY":
            out[:, 3] = Ap * (_F1 - Was) + Ac * Was
        else:
            out[:, 3] = Ap * As if has_alpha else Ap
    elif mode == gl.ADD:
        out[:, :3] = Cp + Cs if has_color else Cp
        if base == "INTENSITY":
            out[:, 3] = Ap + As
        else:
            out[:, 3] = Ap * As if has_alpha else Ap
    else:
        raise ValueError(f"TEXTURE_ENV_MODE {gl.name(mode)} is not a legacy texture function")
    return _clamp_signed(out)


def _combine_arg(src: int, operand: int, is_rgb: bool, cp, cf, cs, cc, crossbar):
    """Tables 3.25 / 3.26: one argument, float32 (N, 3) for RGB or (N,) for alpha."""
    if src == gl.TEXTURE:
        c = cs
    elif src == gl.CONSTANT:
        c = np.broadcast_to(cc, cp.shape)
    elif src == gl.PRIMARY_COLOR:
        c = cf
    elif src == gl.PREVIOUS:
        c = cp
    else:
        c = crossbar(src - gl.TEXTURE0)
    # NV_texture_shader: combiner inputs are clamped positive, max(0, .).
    c = np.maximum(c, _F0)
    if operand == gl.SRC_COLOR:
        return c[:, :3]
    if operand == gl.ONE_MINUS_SRC_COLOR:
        return _F1 - c[:, :3]
    a = c[:, 3:4] if is_rgb else c[:, 3]
    if operand == gl.SRC_ALPHA:
        return np.broadcast_to(a, (c.shape[0], 3)) if is_rgb else a
    a1 = _F1 - a  # ONE_MINUS_SRC_ALPHA
    return np.broadcast_to(a1, (c.shape[0], 3)) if is_rgb else a1


def _combine_func(func: int, a0, a1, a2):
    """Table 3.24 for REPLACE .. SUBTRACT (elementwise on RGB (N,3) or alpha (N,))."""
    if func == gl.REPLACE:
        return a0.copy()
    if func == gl.MODULATE:
        return a0 * a1
    if func == gl.ADD:
        return a0 + a1
    if func == gl.ADD_SIGNED:
        return a0 + a1 - _HALF
    if func == gl.INTERPOLATE:
        return a0 * a2 + a1 * (_F1 - a2)
    if func == gl.SUBTRACT:
        return a0 - a1
    raise ValueError(f"COMBINE function {gl.name(func)}")


def _combine(unit: TexUnitState, cp, cf, cs, crossbar) -> np.ndarray:
    cc = np.asarray(unit.env_color, np.float32)
    args_rgb = [_combine_arg(unit.source_rgb[k], unit.operand_rgb[k], True, cp, cf, cs, cc,
                             crossbar) for k in range(3 if unit.combine_rgb == gl.INTERPOLATE
                                                       else 2)]
    out = np.empty_like(cp)
    if unit.combine_rgb in (gl.DOT3_RGB, gl.DOT3_RGBA):
        a0, a1 = args_rgb[0], args_rgb[1]
        d = ((a0[:, 0] - _HALF) * (a1[:, 0] - _HALF) + (a0[:, 1] - _HALF) * (a1[:, 1] - _HALF)
             + (a0[:, 2] - _HALF) * (a1[:, 2] - _HALF))
        dot = _F4 * d
        out[:, :3] = (dot * np.float32(unit.rgb_scale))[:, None]
        if unit.combine_rgb == gl.DOT3_RGBA:
            # COMBINE_ALPHA is ignored; the dot product goes to alpha too. RGB_SCALE applies
            # to it (the EXT/ARB_texture_env_dot3 rule; the 1.4 text is silent).
            out[:, 3] = dot * np.float32(unit.rgb_scale)
            return _clamp01(out)
    else:
        a = args_rgb + [None] * (3 - len(args_rgb))
        out[:, :3] = _combine_func(unit.combine_rgb, *a) * np.float32(unit.rgb_scale)
    args_a = [_combine_arg(unit.source_alpha[k], unit.operand_alpha[k], False, cp, cf, cs, cc,
                           crossbar) for k in range(3 if unit.combine_alpha == gl.INTERPOLATE
                                                     else 2)]
    a = args_a + [None] * (3 - len(args_a))
    out[:, 3] = _combine_func(unit.combine_alpha, *a) * np.float32(unit.alpha_scale)
    return _clamp01(out)


def _usable(tex) -> bool:
    if tex is None:
        return False
    complete = getattr(tex, "is_complete", None)
    return bool(complete()) if callable(complete) else True


def _lookup(frags: Fragments, unit: int, tex) -> np.ndarray:
    """The conventional lookup of one unit: coords (s/q, t/q, r/q), Table 3.21 color."""
    n = len(frags)
    tc = frags.attrs.get(f"TEX{unit}")
    if tc is None:
        # The current texture coordinate's initial value (0, 0, 0, 1) (section 2.7).
        tc = np.tile(np.array([0, 0, 0, 1], np.float32), (n, 1))
    tc = np.asarray(tc, np.float32)
    q = tc[:, 3:4]
    with np.errstate(divide="ignore", invalid="ignore"):    # q = 0: IEEE Inf / NaN
        coords = (tc[:, :3] / q).astype(np.float32)
    lod = frags.lod.get(unit)
    lod = np.zeros(n, np.float32) if lod is None else np.asarray(lod, np.float32)
    values = np.asarray(tex.sample(coords, lod), np.float32)
    return texture_source_color(values, tex.base_format)


def apply_texenv(frags: Fragments, units: list[TexUnitState], textures: dict,
                 primary: np.ndarray, decal_undefined: str = "pass",
                 stage_bits: int | None = None) -> np.ndarray:
    """Run the texture units in order (Figure 3.11) on the primary color.

    Parameters
    ----------
    frags : Fragments
    units : list of TexUnitState
        Unit i's environment; a unit with no enabled target, or whose texture is missing or
        incomplete, passes the previous color unchanged (section 3.8.15).
    textures : dict int -> texture
        The texture bound to unit i's active target.
    primary : float32 (N, 4)
        Cf, the fragment's primary color.
    decal_undefined : {"pass", "error"}
        What DECAL does on base formats where Table 3.22 leaves it undefined.
    stage_bits : int or None
        Optional hardware-style precision: round each unit's result to ``stage_bits`` bits
        (e.g. 8, like the GeForce3/4 texture environment); None keeps float32.

    Returns
    -------
    float32 (N, 4)
    """
    cf = np.asarray(primary, np.float32)
    cache: dict[int, np.ndarray] = {}

    def color_of(u: int):
        if u not in cache:
            tex = textures.get(u)
            ok = (u < len(units) and units[u].active_target() is not None and _usable(tex))
            # A crossbar reference to an unusable unit is undefined (section 3.8.15); it
            # reads (0, 0, 0, 0) here.
            cache[u] = _lookup(frags, u, tex) if ok else np.zeros_like(cf)
        return cache[u]

    cp = cf
    for u, unit in enumerate(units):
        unit.validate()
        if unit.active_target() is None or not _usable(textures.get(u)):
            continue
        env_base = _env_base(_base_name(textures[u].base_format))
        if unit.mode == gl.NONE or env_base == "NONE":
            continue  # NV_texture_shader's NONE: the input color passes unchanged
        cs = color_of(u)
        if unit.mode == gl.COMBINE:
            cp = _combine(unit, cp, cf, cs, color_of)
        else:
            cp = _legacy(unit.mode, env_base, cp, cs,
                         np.asarray(unit.env_color, np.float32), decal_undefined)
        cp = quantize_unorm(cp, stage_bits)
    return cp


def color_sum(primary: np.ndarray, secondary: np.ndarray | None) -> np.ndarray:
    """Section 3.9: c.rgb = cpri.rgb + csec.rgb, c.a = cpri.a, clamped to [0, 1].

    The secondary alpha is unused (in vertex-program mode it counts as 0, VP spec).
    """
    c = np.array(primary, dtype=np.float32, copy=True)
    if secondary is not None:
        c[:, :3] = c[:, :3] + np.asarray(secondary, np.float32)[:, :3]
    return _clamp01(c)


# Splitting ln 2 into a short head and a tail makes n * LN2_HI exact for |n| < 2^20.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
_INV_FACT = [1.0 / float(np.prod(np.arange(1, k + 1, dtype=np.float64))) for k in range(13)]


def exp_f32(x: np.ndarray) -> np.ndarray:
    """exp(x) for float32 input, float32 result, with + - * / and bit operations only.

    float64 range reduction x = n ln2 + r (|r| <= ln2/2), a degree-12 Taylor polynomial for
    e^r (error < 1e-16, far below float32's half ulp except at rare ties), and 2^n built from
    the exponent bits. Results below float32's range flush to 0, above it give +inf.
    """
    x = np.asarray(x, np.float32).astype(np.float64)
    xc = np.where(np.isnan(x), 0.0, np.clip(x, -104.0, 88.72283905206835))
    n = np.floor(xc * _INV_LN2 + 0.5)
    r = (xc - n * _LN2_HI) - n * _LN2_LO
    poly = np.full_like(r, _INV_FACT[12])
    for k in range(11, -1, -1):
        poly = poly * r + _INV_FACT[k]
    two_n = ((n.astype(np.int64) + 1023) << 52).view(np.float64)
    with np.errstate(over="ignore"):
        res = (poly * two_n).astype(np.float32)
    res = np.where(x < -104.0, np.float32(0.0), res)
    res = np.where(x > 88.72283905206835, np.float32(np.inf), res)
    return np.where(np.isnan(x), np.float32(np.nan), res).astype(np.float32)


_INV_FACT_T = tuple(_INV_FACT)


@jit(fastmath=False, nogil=True)
def clamp01_s(v):
    """The scalar twin of ``_clamp01`` (fused kernels): NaN -> 0, else clamp to [0, 1]."""
    if v > _F0:
        return min(v, _F1)
    return _F0


@jit(fastmath=False, nogil=True)
def exp_f32_s(x):
    """The scalar twin of :func:`exp_f32` (fused kernels): the same float64 operations.

    2^n is ``ldexp(1, n)``, the same number as :func:`exp_f32`'s exponent bits for the n that
    occur (|n| <= 150)."""
    xd = np.float64(x)
    if xd != xd:
        return np.float32(np.nan)
    if xd < -104.0:
        return np.float32(0.0)
    if xd > 88.72283905206835:
        return np.float32(np.inf)
    n = np.floor(xd * _INV_LN2 + 0.5)
    r = (xd - n * _LN2_HI) - n * _LN2_LO
    poly = _INV_FACT_T[12]
    for k in range(11, -1, -1):
        poly = poly * r + _INV_FACT_T[k]
    return np.float32(poly * math.ldexp(1.0, int(n)))


def fog_factor(c: np.ndarray, fog: FogState) -> np.ndarray:
    """Section 3.10: f for fog distance c (float32 (N,)), clamped to [0, 1].

    LINEAR f = (e - c) / (e - s); EXP f = exp(-d c); EXP2 f = exp(-(d c)^2), in float32
    (the exponentials through :func:`exp_f32`). e = s is undefined in GL and is rejected.
    """
    fog.validate()
    c = np.asarray(c, np.float32)
    d = np.float32(fog.density)
    if fog.mode == gl.LINEAR:
        e, s = np.float32(fog.end), np.float32(fog.start)
        if e == s:
            raise ValueError("Fog LINEAR with FOG_START == FOG_END is undefined (GL 1.4 "
                             "section 3.10)")
        f = (e - c) / (e - s)
    elif fog.mode == gl.EXP:
        f = exp_f32(-(d * c))
    else:
        dc = d * c
        f = exp_f32(-(dc * dc))
    return _clamp01(np.asarray(f, np.float32))


def apply_fog(color: np.ndarray, c: np.ndarray, fog: FogState) -> np.ndarray:
    """C = f Cr + (1 - f) Cf on RGB; alpha unchanged (section 3.10)."""
    f = fog_factor(c, fog)[:, None]
    cf = np.asarray(fog.color, np.float32)[:3]
    out = np.array(color, dtype=np.float32, copy=True)
    out[:, :3] = f * out[:, :3] + (_F1 - f) * cf
    return out


def texenv_shade(frags: Fragments, units: list[TexUnitState], textures: dict, fog: FogState,
                 color_sum_enabled: bool, vp_mode: bool = False,
                 decal_undefined: str = "pass", stage_bits: int | None = None) -> np.ndarray:
    """Conventional fragment shading: texture environments, color sum, fog.

    Parameters
    ----------
    frags : Fragments
        Uses attrs "COL0" (primary), "COL1" (secondary), "FOGC" (x = fog distance c, see
        :class:`~gpuemu.pipeline.state.FogState`), "TEXn" (s, t, r, q) and lod[n].
    units : list of TexUnitState
    textures : dict int -> texture
    fog : FogState
    color_sum_enabled : bool
        COLOR_SUM enabled, or lighting on (section 3.9: then color sum always applies).
    vp_mode : bool
        Vertex-program mode: color sum always applies (secondary alpha counted as 0).
    decal_undefined, stage_bits
        See :func:`apply_texenv`; ``stage_bits`` also rounds the color sum and fog results.

    Returns
    -------
    float32 (N, 4)
        Colors in [0, 1] for the per-fragment operations.
    """
    n = len(frags)
    if stage_bits is not None and not 1 <= int(stage_bits) <= 16:
        raise ValueError(f"stage_bits must be in 1..16 or None, got {stage_bits}")
    primary = frags.attrs.get("COL0")
    primary = (np.ones((n, 4), np.float32) if primary is None
               else _clamp01(np.asarray(primary, np.float32)))
    # Signed results of the last unit (NV_texture_shader) leave texturing clamped to [0, 1]:
    # color sum, fog and the framebuffer take unsigned colors.
    c = _clamp01(apply_texenv(frags, units, textures, primary, decal_undefined, stage_bits))
    return color_sum_and_fog(frags, c, fog, color_sum_enabled, vp_mode, stage_bits)


def color_sum_and_fog(frags: Fragments, color: np.ndarray, fog: FogState,
                      color_sum_enabled: bool, vp_mode: bool = False,
                      stage_bits: int | None = None) -> np.ndarray:
    """The stages after texturing: color sum (section 3.9), then fog (section 3.10).

    Used after conventional texturing and after a fragment shader that replaces only texture
    application (ATI_fragment_shader: ATI_text_fragment_shader 3.10, "subsequent processing
    is still applied normally, including fog, color sum").

    Parameters
    ----------
    frags : Fragments
        Uses attrs "COL1" (secondary color; absent reads 0) and "FOGC" (x = fog distance c).
    color : float32 (N, 4)
        cpri, the post-texturing primary color.
    fog : FogState
    color_sum_enabled, vp_mode : bool
        Color sum applies when either is true (see :func:`texenv_shade`).
    stage_bits : int or None
        Round the color sum's and the fog's result (see :func:`apply_texenv`).

    Returns
    -------
    float32 (N, 4)
        c = clamp01(cpri + csec) on RGB, clamp01(cpri.a) when color sum applies, else cpri;
        then C = f c + (1 - f) Cf on RGB when fog is enabled.
    """
    c = np.asarray(color, np.float32)
    if color_sum_enabled or vp_mode:
        sec = frags.attrs.get("COL1")
        c = color_sum(c, None if sec is None else _clamp01(np.asarray(sec, np.float32)))
        c = quantize_unorm(c, stage_bits)
    if fog.enabled:
        fc = frags.attrs.get("FOGC")
        dist = (np.zeros(c.shape[0], np.float32) if fc is None
                else np.asarray(fc, np.float32)[:, 0])
        c = quantize_unorm(apply_fog(c, dist, fog), stage_bits)
    return c


class ConventionalShading:
    """The fragment-shading configuration of conventional GL (docs/architecture.md):
    ``shade(frags, textures) -> (rgba float32 (N, 4), keep bool (N,))``; it never discards."""

    def __init__(self, units: list[TexUnitState], fog: FogState, color_sum_enabled: bool,
                 vp_mode: bool = False, decal_undefined: str = "pass",
                 stage_bits: int | None = None):
        self.units = units
        self.stage_bits = stage_bits
        self.fog = fog
        self.color_sum_enabled = color_sum_enabled
        self.vp_mode = vp_mode
        self.decal_undefined = decal_undefined

    def shade(self, frags: Fragments, textures: dict):
        rgba = texenv_shade(frags, self.units, textures, self.fog, self.color_sum_enabled,
                            self.vp_mode, self.decal_undefined, self.stage_bits)
        return rgba, np.ones(len(frags), bool)
