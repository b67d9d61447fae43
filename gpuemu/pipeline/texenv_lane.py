"""The conventional texture environment as lane code for the fused engine.

:func:`texenv_stage` prints the statements of one fragment of
:func:`gpuemu.pipeline.texenv.texenv_shade` for the draw's static state: every texture unit's
lookup (coordinates s/q, t/q, r/q; the lookup printed for its sampler state by
:func:`gpuemu.texture.codegen.lookup_lane`, else a call of the generic
:func:`gpuemu.texture.kernels.sample`), Table 3.21's source colour, the legacy texture
functions (Tables 3.22, 3.23 with NV_texture_shader's signed amendments) or COMBINE (Tables
3.24-3.26, the crossbar included), then the clamp to [0, 1], color sum and fog
(:func:`gpuemu.pipeline.fused.color_sum_fog_lines`). The float32 operations are texenv.py's,
in its order; where a NumPy function and a Python / Numba scalar operation disagree on
special values, the statements call the scalar twins below, which have NumPy's semantics:

* ``np.maximum(x, 0)`` (the weights of BLEND and DECAL, every COMBINE input) propagates NaN
  and, on a tie of -0 and +0, returns its second operand (+0); Python's ``max`` does neither
  (:func:`max0_s`);
* ``np.where(np.isnan(v), 0, np.clip(v, -1, 1))`` (a legacy function's result) keeps -0
  (:func:`clamp_signed_s`);
* ``np.where(v > 0, np.minimum(v, 1), 0)`` is :func:`gpuemu.pipeline.texenv.clamp01_s`.

``tests/gpuemu/pipeline/test_texenv_lane.py`` checks the twins against the NumPy
expressions on special values (+-0, NaN, +-inf, denormals) over arrays long enough for
NumPy's SIMD loops, and the lane against :func:`texenv_shade` bit for bit.

What the kernel is specialised on (the lane's ``key``): each texturing unit's mode (or COMBINE
functions, sources resolved to the unit whose colour they read, operands), the base format
of every texture looked up (which components the functions read) and its sampler key (or
the generic sampler). Data (passed at run time): TEXTURE_ENV_COLOR, RGB_SCALE / ALPHA_SCALE,
the textures' texels and parameters, the fog parameters.

Level of detail: a lookup reads lambda only where the texture's ``lod_matters`` (a mipmap
filter, or different minification and magnification filters) and the staged engine computes
one (not for rectangle and cube-map textures, whose lambda is 0 there). That lambda is a
float64 ``np.log2`` per fragment (:func:`gpuemu.pipeline.raster.texture_lod`), for which no
scalar twin is known to give the same bits on every machine (NumPy dispatches log2 to SIMD
code of its own), so such draws stay staged (:class:`~gpuemu.pipeline.fused.Unsupported`,
"mipmapped texturing: lambda ..."). Everywhere else lambda cannot change a lookup
(:attr:`gpuemu.texture.Texture.lod_matters`), and the lane passes none.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from ..runtime import jit
from .lanes import LaneCode

__all__ = ["texenv_stage", "max0_s", "clamp_signed_s", "SOURCE_COLOR", "TexenvPlan"]

_F0 = np.float32(0.0)
_F1 = np.float32(1.0)
_FM1 = np.float32(-1.0)


@jit(fastmath=False, nogil=True)
def max0_s(x):
    """``np.maximum(x, np.float32(0))`` on one float32: NaN stays NaN, a zero of either sign
    gives +0 (NumPy returns the second operand on a tie)."""
    if x != x:
        return x
    if x > _F0:
        return x
    return _F0


@jit(fastmath=False, nogil=True)
def clamp_signed_s(v):
    """``np.where(np.isnan(v), 0, np.clip(v, -1, 1))`` on one float32 (-0 stays -0)."""
    if v != v:
        return _F0
    if v < _FM1:
        return _FM1
    if v > _F1:
        return _F1
    return v


#: Table 3.21 (and NV_texture_shader's formats) as texenv.texture_source_color writes it: the
#: source colour's (R, G, B, A) per base format, each the index of a filtered component or a
#: constant name. HILO / DSDT / DSDT_MAG read (0, 0, 0, 0) (only a crossbar reads them).
SOURCE_COLOR = {
    "ALPHA": ("F0", "F0", "F0", 0), "LUMINANCE": (0, 0, 0, "F1"),
    "LUMINANCE_ALPHA": (0, 0, 0, 1), "INTENSITY": (0, 0, 0, 0), "RGB": (0, 1, 2, "F1"),
    "RGBA": (0, 1, 2, 3), "HILO": ("F0",) * 4, "DSDT": ("F0",) * 4, "DSDT_MAG": ("F0",) * 4,
    "DSDT_MAG_INTENSITY": (3, 3, 3, 3),
}

_SOURCE_NAMES = {gl.TEXTURE: "tex", gl.CONSTANT: "const", gl.PRIMARY_COLOR: "primary",
                 gl.PREVIOUS: "prev"}


@dataclass(frozen=True)
class TexenvPlan:
    """What changes the code of the lane (its cache key): hashable, texels and colours apart.

    Attributes
    ----------
    lookups : tuple of (unit, base name, ncomp, SamplerKey or None)
        The units whose texture colour is read (None: the generic sampler).
    steps : tuple
        Per texturing unit in order, ``("legacy", unit, mode, env base)`` or ``("combine",
        unit, combine_rgb, rgb args, combine_alpha, alpha args)``, an argument being
        ``(source, operand)`` with the source ``("tex", n)``, ``("zero",)`` (a crossbar
        reference to an unusable unit), ``("const",)``, ``("primary",)`` or ``("prev",)``;
        no alpha args (and combine_alpha None) for DOT3_RGBA.
    """

    lookups: tuple
    steps: tuple


def _unsupported(msg):
    from .fused import Unsupported
    return Unsupported(msg)


def plan(units, bound, decal_undefined: str = "pass") -> TexenvPlan:
    """The :class:`TexenvPlan` of ``units`` with the textures ``bound`` (unit -> texture of
    its enabled target), or :class:`~gpuemu.pipeline.fused.Unsupported` where the staged
    engine must run the draw (it raises for invalid state; lambda needed; a texture without
    packed arrays)."""
    from .texenv import _ALL_NCOMP, _base_name, _env_base, _usable

    usable = {}
    for u, unit in enumerate(units):
        if unit.active_target() is not None and _usable(bound.get(u)):
            usable[u] = bound.get(u)

    def base_of(u):
        try:
            return _base_name(usable[u].base_format)
        except ValueError as exc:
            raise _unsupported(f"texture unit {u}: {exc} (the staged engine reports it)") \
                from None

    def source(src, u):
        if src in _SOURCE_NAMES:
            kind = _SOURCE_NAMES[src]
            return ("tex", u) if kind == "tex" else (kind,)
        n = src - gl.TEXTURE0
        # a crossbar reference to a unit that does not texture reads (0, 0, 0, 0) (texenv)
        return ("tex", n) if n in usable else ("zero",)

    steps = []
    read = set()
    for u, unit in enumerate(units):
        try:
            unit.validate()
        except ValueError as exc:
            raise _unsupported(f"texture unit {u}: {exc} (the staged engine reports it)") \
                from None
        if u not in usable:
            continue
        env_base = _env_base(base_of(u))
        if unit.mode == gl.NONE or env_base == "NONE":
            continue
        if unit.mode != gl.COMBINE:
            if unit.mode == gl.DECAL and env_base not in ("RGB", "RGBA") and \
                    decal_undefined != "pass":
                raise _unsupported(f"texture unit {u}: DECAL on {env_base} with "
                                   f"decal_undefined={decal_undefined!r}")
            steps.append(("legacy", u, int(unit.mode), env_base))
            read.add(u)
            continue
        crgb, calpha = int(unit.combine_rgb), int(unit.combine_alpha)
        nrgb = 3 if crgb == gl.INTERPOLATE else 2
        args_rgb = tuple((source(unit.source_rgb[k], u), int(unit.operand_rgb[k]))
                         for k in range(nrgb))
        if crgb == gl.DOT3_RGBA:
            calpha, args_a = None, ()
        else:
            na = 3 if calpha == gl.INTERPOLATE else 2
            args_a = tuple((source(unit.source_alpha[k], u), int(unit.operand_alpha[k]))
                           for k in range(na))
            if any(op not in (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA) for _, op in args_a):
                raise _unsupported(f"texture unit {u}: an alpha operand that is not "
                                   "SRC_ALPHA / ONE_MINUS_SRC_ALPHA")
        for s, _ in args_rgb + args_a:
            if s[0] == "tex":
                read.add(s[1])
        steps.append(("combine", u, crgb, args_rgb, calpha, args_a))

    from ..texture.codegen import sampler_key, texel_storage

    lookups = []
    for n in sorted(read):
        tex = usable[n]
        name = base_of(n)
        if SOURCE_COLOR[name] == ("F0",) * 4:
            lookups.append((n, name, 0, None))     # nothing of the texture is read
            continue
        if not callable(getattr(tex, "packed", None)) or not hasattr(tex, "lod_matters"):
            raise _unsupported(f"texture unit {n}: {type(tex).__name__} has no packed "
                               "arrays")
        rect, cube = bool(getattr(tex, "rect", False)), bool(getattr(tex, "cube", False))
        if tex.lod_matters and not (rect or cube):
            why = ("a mipmap filter" if tex.mipmapped else
                   "different minification and magnification filters")
            raise _unsupported(f"mipmapped texturing: lambda (texture unit {n}: {why}; the "
                               "staged engine's np.log2 per fragment has no bit-identical "
                               "scalar twin)")
        pk = tex.packed()
        if pk.ncomp != _ALL_NCOMP[name]:
            raise _unsupported(f"texture unit {n}: {pk.ncomp} components for {name} (the "
                               "staged engine reports it)")
        _, storage = texel_storage(pk.texels)
        # no lambda reaches the lookup: lambda = 0 (rectangles, cube maps), or one that
        # cannot change it (lod_matters is False)
        lookups.append((n, name, pk.ncomp, sampler_key(pk, storage, lod_constant=True)))
    return TexenvPlan(tuple(lookups), tuple(steps))


def _lane(p: TexenvPlan) -> LaneCode:
    """The statements of :class:`TexenvPlan` ``p`` (a function of ``p`` alone), from the
    inputs ``a_COL0_k`` / ``a_TEX{u}_k`` to ``c_0`` .. ``c_3`` (before color sum and fog)."""
    from ..texture import codegen as tcg
    from ..texture import kernels
    from .texenv import clamp01_s

    lane = LaneCode(key=("texenv", p))
    B = lane.body
    lane.args.append("te_k")
    lane.env.update(tcg.ENV)
    lane.env.update({"clamp01": clamp01_s, "te_max0": max0_s, "te_sclamp": clamp_signed_s,
                     "sample": kernels.sample, "TE_F4": np.float32(4.0),
                     "TE_NAN": np.float32(np.nan)})
    for k in range(4):
        lane.inputs[f"a_COL0_{k}"] = "COL0"
        B.append(f"te_cf{k} = clamp01(a_COL0_{k})")
    cf = [f"te_cf{k}" for k in range(4)]

    # lookups: Table 3.21's colour of every unit read, as expressions
    cs: dict = {}
    for n, name, ncomp, key in p.lookups:
        table = SOURCE_COLOR[name]
        if ncomp == 0:
            cs[n] = ["F0"] * 4
            continue
        P = f"te_s{n}_"
        need = 3 if key is None else key.dims     # generic: all three (cube, depth compare)
        comps = list(range(need)) + [3]
        for c in comps:
            lane.inputs[f"a_TEX{n}_{c}"] = f"TEX{n}"
        B.append(f"{P}q = a_TEX{n}_3")
        crd = []
        for c, nm in zip(range(3), "str"):
            if c < need:
                B.append(f"{P}{nm}q = a_TEX{n}_{c} / {P}q")
                crd.append(f"{P}{nm}q")
            else:
                crd.append("F0")
        outs = [f"{P}v{c}" for c in range(ncomp)]
        if key is not None:
            setup, look, args = tcg.lookup_lane(key, P, crd[0], crd[1], crd[2], None, outs)
            lane.setup += setup
            lane.args += args
            B += look
        else:
            if "te_buf = np.empty(4, np.float32)" not in lane.setup:
                lane.setup.append("te_buf = np.empty(4, np.float32)")
            lane.args += [f"te_tx{n}", f"te_lv{n}", f"te_ip{n}", f"te_fp{n}"]
            # lambda = 0 (NaN: none), as texenv._lookup's zeros
            B.append(f"sample(te_tx{n}, te_lv{n}, te_ip{n}, te_fp{n}, {crd[0]}, {crd[1]}, "
                     f"{crd[2]}, TE_NAN, te_buf)")
            B += [f"{outs[c]} = te_buf[{c}]" for c in range(ncomp)]
        cs[n] = [t if isinstance(t, str) else outs[t] for t in table]

    # Locals known to lie in [0, 1] (no NaN, no -0: clamp01's results) and in [-1, 1] (no
    # NaN: the signed clamp's): on them max(x, 0), the signed clamp and clamp01 are the
    # identity, bit for bit, so their calls are left out (each call site costs compile time).
    unit = {"F0", "F1"} | set(cf)
    signed = set(unit)
    cp = list(cf)
    for step in p.steps:
        u = step[1]
        cc = [f"te_cc{u}_{k}" for k in range(4)]
        lane.setup += [f"{cc[k]} = te_k[{u}, {k}]" for k in range(4)]
        lane.setup += [f"te_rs{u} = te_k[{u}, 4]", f"te_as{u} = te_k[{u}, 5]"]
        if step[0] == "legacy":
            exprs = _legacy(B, u, step[2], step[3], cp, cs[u], cc)
            new = []
            for k, e in enumerate(exprs):
                if e in signed:
                    new.append(e)
                else:
                    B.append(f"te_p{u}_{k} = te_sclamp({e})")
                    new.append(f"te_p{u}_{k}")
            signed |= set(new)
        else:
            new = _combine(B, u, step, cp, cf, cs, cc, unit)
            unit |= set(new)
            signed |= set(new)
        cp = new
    B += [f"c_{k} = {cp[k]}" if cp[k] in unit else f"c_{k} = clamp01({cp[k]})"
          for k in range(4)]
    return lane


def _legacy(B, u, mode, base, cp, cs, cc) -> list:
    """Tables 3.22, 3.23 (texenv._legacy) for one unit: the four result expressions before
    the signed clamp."""
    has_color = base != "ALPHA"
    has_alpha = base in ("ALPHA", "LUMINANCE_ALPHA", "INTENSITY", "RGBA")
    Cp, Ap, Cs, As, Cc, Ac = cp[:3], cp[3], cs[:3], cs[3], cc[:3], cc[3]
    W = f"te_w{u}_"

    def weights():
        B.extend(f"{W}{k} = te_max0({Cs[k]})" for k in range(3))
        return [f"{W}{k}" for k in range(3)]

    def weight_a():
        B.append(f"{W}a = te_max0({As})")
        return f"{W}a"

    if mode == gl.REPLACE:
        rgb = list(Cs) if has_color else list(Cp)
        a = As if has_alpha else Ap
    elif mode == gl.MODULATE:
        rgb = [f"{Cp[k]} * {Cs[k]}" for k in range(3)] if has_color else list(Cp)
        a = f"{Ap} * {As}" if has_alpha else Ap
    elif mode == gl.DECAL:
        if base == "RGB":
            rgb = list(Cs)
        elif base == "RGBA":
            wa = weight_a()
            rgb = [f"{Cp[k]} * (F1 - {wa}) + {Cs[k]} * {wa}" for k in range(3)]
        else:
            rgb = list(Cp)          # NV_texture_shader: "Rv = Rf (no longer undefined)"
        a = Ap
    elif mode == gl.BLEND:
        if has_color:
            ws = weights()
            rgb = [f"{Cp[k]} * (F1 - {ws[k]}) + {Cc[k]} * {ws[k]}" for k in range(3)]
        else:
            rgb = list(Cp)
        if base == "INTENSITY":
            wa = weight_a()
            a = f"{Ap} * (F1 - {wa}) + {Ac} * {wa}"
        else:
            a = f"{Ap} * {As}" if has_alpha else Ap
    elif mode == gl.ADD:
        rgb = [f"{Cp[k]} + {Cs[k]}" for k in range(3)] if has_color else list(Cp)
        if base == "INTENSITY":
            a = f"{Ap} + {As}"
        else:
            a = f"{Ap} * {As}" if has_alpha else Ap
    else:  # pragma: no cover - TexUnitState.validate allows no other mode
        raise AssertionError(mode)
    return rgb + [a]


def _func(func, a0, a1, a2) -> str:
    """Table 3.24 (texenv._combine_func) on one component."""
    if func == gl.REPLACE:
        return a0
    if func == gl.MODULATE:
        return f"{a0} * {a1}"
    if func == gl.ADD:
        return f"{a0} + {a1}"
    if func == gl.ADD_SIGNED:
        return f"{a0} + {a1} - FHALF"
    if func == gl.INTERPOLATE:
        return f"{a0} * {a2} + {a1} * (F1 - {a2})"
    if func == gl.SUBTRACT:
        return f"{a0} - {a1}"
    raise AssertionError(func)  # pragma: no cover - validated


def _combine(B, u, step, cp, cf, cs, cc, unit) -> list:
    """Tables 3.24-3.26 (texenv._combine) for one unit: statements, and the four result
    locals (clamped to [0, 1]). ``unit``: locals in [0, 1] (max(x, 0) is x there)."""
    _, _, crgb, args_rgb, calpha, args_a = step
    P = f"te_x{u}_"
    loaded: dict = {}

    def channel(src, ch) -> str:
        """max(0, source channel ch) (NV_texture_shader: inputs clamped positive)."""
        key = (src, ch)
        if key not in loaded:
            kind = src[0]
            if kind == "tex":
                v = cs[src[1]][ch]
            elif kind == "const":
                v = cc[ch]
            elif kind == "primary":
                v = cf[ch]
            elif kind == "prev":
                v = cp[ch]
            else:
                v = "F0"
            if v in unit:
                loaded[key] = v
            else:
                name = f"{P}m{len(loaded)}"
                B.append(f"{name} = te_max0({v})")
                loaded[key] = name
        return loaded[key]

    def arg(src, operand, k) -> list:
        """Components 0..2 (rgb operand) or [alpha] (alpha operand) of argument k."""
        if operand == gl.SRC_COLOR:
            return [channel(src, c) for c in range(3)]
        if operand == gl.ONE_MINUS_SRC_COLOR:
            out = []
            for c in range(3):
                B.append(f"{P}o{k}_{c} = F1 - {channel(src, c)}")
                out.append(f"{P}o{k}_{c}")
            return out
        if operand == gl.SRC_ALPHA:
            return [channel(src, 3)] * 3
        B.append(f"{P}o{k}_a = F1 - {channel(src, 3)}")      # ONE_MINUS_SRC_ALPHA
        return [f"{P}o{k}_a"] * 3

    rgb_args = [arg(s, op, k) for k, (s, op) in enumerate(args_rgb)]
    res = [f"{P}r{k}" for k in range(4)]
    if crgb in (gl.DOT3_RGB, gl.DOT3_RGBA):
        a0, a1 = rgb_args
        B.append(f"{P}d = (({a0[0]} - FHALF) * ({a1[0]} - FHALF) + ({a0[1]} - FHALF) * "
                 f"({a1[1]} - FHALF)) + ({a0[2]} - FHALF) * ({a1[2]} - FHALF)")
        B.append(f"{P}dot = TE_F4 * {P}d")
        B.append(f"{P}dots = {P}dot * te_rs{u}")
        B += [f"{res[c]} = clamp01({P}dots)" for c in range(3)]
        if crgb == gl.DOT3_RGBA:
            # COMBINE_ALPHA is ignored; RGB_SCALE applies to the alpha too (texenv._combine)
            B.append(f"{res[3]} = clamp01({P}dots)")
            return res
    else:
        a = rgb_args + [None] * (3 - len(rgb_args))
        for c in range(3):
            B.append(f"{res[c]} = clamp01(({_func(crgb, *[x[c] if x else None for x in a])})"
                     f" * te_rs{u})")
    alpha_args = []
    for k, (s, op) in enumerate(args_a, start=3):
        if op == gl.SRC_ALPHA:
            alpha_args.append(channel(s, 3))
        else:
            B.append(f"{P}o{k}_a = F1 - {channel(s, 3)}")
            alpha_args.append(f"{P}o{k}_a")
    a = alpha_args + [None] * (3 - len(alpha_args))
    B.append(f"{res[3]} = clamp01(({_func(calpha, *a)}) * te_as{u})")
    return res


def texenv_stage(units, bound_textures, fog, color_sum: bool, vp_mode: bool,
                 decal_undefined: str = "pass"):
    """The conventional fragment stage with texturing as a fused-engine stage.

    Parameters
    ----------
    units : list of TexUnitState
    bound_textures : mapping unit -> texture
        The texture of each unit's enabled target (:class:`gpuemu.context.BoundTextures`).
    fog : FogState
    color_sum, vp_mode : bool
        As :func:`gpuemu.pipeline.texenv.texenv_shade`'s ``color_sum_enabled`` and
        ``vp_mode``: color sum applies when either is true.
    decal_undefined : {"pass", "error"}

    Returns
    -------
    FusedStage
        Inputs ``a_COL0_k``, ``a_TEX{u}_k`` (the components its lookups read), ``a_COL1_k``
        (color sum), ``a_FOGC_0`` (fog); outputs ``col_0`` .. ``col_3``.

    Raises
    ------
    Unsupported
        Where the staged engine must run the draw (see :func:`plan`).
    """
    from .fused import FusedStage, color_sum_fog_lines, conventional_stage

    csum = bool(color_sum or vp_mode)
    p = plan(units, bound_textures, decal_undefined)
    if not p.steps:
        # every unit passes the primary colour on: the untextured stage (its kernel too)
        return conventional_stage([], fog, csum)
    lane = _lane(p)
    k = np.zeros((max(len(units), 1), 6), np.float32)
    for u, unit in enumerate(units):
        k[u, :4] = np.asarray(unit.env_color, np.float32)
        k[u, 4] = np.float32(unit.rgb_scale)
        k[u, 5] = np.float32(unit.alpha_scale)
    values = {"te_k": k}
    from ..texture.codegen import texel_storage
    for n, _name, ncomp, key in p.lookups:
        if ncomp == 0:
            continue
        pk = bound_textures.get(n).packed()
        if key is not None:
            values.update({f"te_s{n}_tx": texel_storage(pk.texels)[0],
                           f"te_s{n}_lv": pk.levels, f"te_s{n}_fp": pk.fparams})
        else:
            values.update({f"te_tx{n}": pk.texels, f"te_lv{n}": pk.levels,
                           f"te_ip{n}": pk.iparams, f"te_fp{n}": pk.fparams})
    color_sum_fog_lines(lane, values, csum, fog)
    return FusedStage(lane, values, "conventional texturing")
