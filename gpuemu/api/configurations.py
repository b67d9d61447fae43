"""Fragment-shading configurations built from the GL state of the fragment extensions.

The context asks :meth:`FragmentStateSelection._state_fragment_configuration` for the
configuration of the enabled caps when no Python object is plugged for them
(``set_fragment_shader``). The objects are the existing executors' (``gpuemu.ts``,
``gpuemu.rc``, ``gpuemu.afs``, :class:`gpuemu.pipeline.nv_stage.NvFragmentStage`) built from
the IR of the state, and are cached until a command changes the state they depend on.

Which configuration the caps select (docs/gl_entry_points.md, "Which state a draw uses"):

=====================================================  ========================================
enabled                                                configuration
=====================================================  ========================================
TEXT_FRAGMENT_SHADER_ATI                               the bound ``!!ATIfs1.0`` program
FRAGMENT_SHADER_ATI                                    the bound ATI fragment shader
TEXTURE_SHADER_NV and REGISTER_COMBINERS_NV            texture shader feeding the combiners
REGISTER_COMBINERS_NV                                  conventional texture fetches (the
                                                       enabled units) feeding the combiners
TEXTURE_SHADER_NV                                      texture shader feeding the texture
                                                       environments, then color sum and fog
=====================================================  ========================================

FRAGMENT_PROGRAM_ARB wins over all of them (the context checks it first); no 2002 driver
offered the NVIDIA and the ATI extensions together, so their order is a choice.
"""
from __future__ import annotations

import copy

import numpy as np

from .. import gl
from ..errors import GLError
from ..pipeline.nv_stage import NvFragmentStage
from ..pipeline.state import TARGET_PRECEDENCE

__all__ = ["FragmentStateSelection", "CombinerStage", "TextureShaderCombinerStage",
           "TextureShaderTexenvStage", "AtiShaderStage", "InvalidShaderStage", "PRECISIONS"]

PRECISIONS = ("float", "hardware")
_STATE_CAPS = (gl.TEXT_FRAGMENT_SHADER_ATI, gl.FRAGMENT_SHADER_ATI, gl.TEXTURE_SHADER_NV,
               gl.REGISTER_COMBINERS_NV)


def _clamp01(v):
    # NaN -> 0, like a conversion to fixed point
    return np.where(v > 0, np.minimum(v, np.float32(1)), np.float32(0)).astype(np.float32)


def _fog_register(frags, fog) -> np.ndarray:
    """RC Table 1's FOG register: the fog colour Cf, and as alpha the fog factor f while fog
    is enabled, else 1 (RC 3.8.12.2)."""
    n = len(frags)
    out = np.empty((n, 4), np.float32)
    out[:, :3] = np.asarray(fog.color[:3], np.float32)
    if fog.enabled:
        from ..pipeline.texenv import fog_factor
        fc = frags.attrs.get("FOGC")
        dist = np.zeros(n, np.float32) if fc is None else np.asarray(fc, np.float32)[:, 0]
        out[:, 3] = fog_factor(dist, fog)
    else:
        out[:, 3] = 1.0
    return out


def _writes_depth(shader) -> bool:
    return any(st.operation == "DOT_PRODUCT_DEPTH_REPLACE" for st in shader.program.stages)


def _replace_depth(frags, res) -> None:
    # TS 3.8.13.1.21: the fragment's depth is replaced (the fragment's own z in place, as the
    # other depth-replacing configurations do)
    if res.depth is not None and frags.z is not None:
        frags.z[...] = res.depth


class TextureShaderCombinerStage(NvFragmentStage):
    """TEXTURE_SHADER_NV + REGISTER_COMBINERS_NV: the texture shader's RGBA results are the
    combiners' texture registers. Adds to :class:`NvFragmentStage` what the GL state can ask
    for: the FOG register (fog colour and factor) and DOT_PRODUCT_DEPTH_REPLACE's new depth;
    with either the fused engine's lane is declined (the staged kernels run)."""

    replaces_color_sum_and_fog = True

    def __init__(self, shader, combiners, precision, engine, fog):
        self._fog = fog
        self._reads_fog = "fog" in combiners.registers_read
        super().__init__(shader, combiners, precision, engine)
        self.writes_depth = _writes_depth(shader)

    @property
    def attributes_read(self):
        extra = {"FOGC"} if self._reads_fog and self._fog.enabled else set()
        return frozenset(self._attributes | extra)

    @attributes_read.setter
    def attributes_read(self, value):
        self._attributes = frozenset(value)

    def shade(self, frags, bound):
        if not (self._reads_fog or self.writes_depth):
            return super().shade(frags, bound)
        res = self.ts.shade(frags, self.textures(bound), engine=self.engine,
                            outputs=self.outputs)
        if self.writes_depth:
            _replace_depth(frags, res)
        fog = _fog_register(frags, self._fog) if self._reads_fog else None
        rgba, _ = self.rc.shade(frags, tex=res.rgba, fog=fog, precision=self.precision,
                                engine=self.engine)
        return rgba, res.keep

    def fused_stage(self, bound):
        if self._reads_fog or self.writes_depth:
            return None
        return super().fused_stage(bound)


class CombinerStage:
    """REGISTER_COMBINERS_NV without texture shaders: the texture registers hold the
    conventional lookups of the units with an enabled target (RC Table 2 for the base
    formats), the FOG register the fog colour and factor."""

    replaces_color_sum_and_fog = True
    writes_depth = False

    def __init__(self, combiners, precision, engine, tex_units, fog):
        self.rc = combiners
        self.precision = precision
        self.engine = engine
        self._units = tex_units
        self._fog = fog
        self._regs = combiners.registers_read

    @property
    def texture_units(self):
        return tuple(u for u in range(4) if f"tex{u}" in self._regs
                     and self._units[u].active_target() is not None)

    @property
    def attributes_read(self):
        out = {k for r, k in (("col0", "COL0"), ("col1", "COL1")) if r in self._regs}
        if "fog" in self._regs and self._fog.enabled:
            out.add("FOGC")
        return frozenset(out)

    def _lookup(self, frags, bound, u):
        from ..texture.rgba import to_rgba
        tex = bound.get(u)
        if tex is None or not tex.is_complete():
            return None          # the register is undefined (RC 3.8.12): absent reads 0
        n = len(frags)
        tc = frags.attrs.get(f"TEX{u}")
        if tc is None:
            tc = np.tile(np.array([0, 0, 0, 1], np.float32), (n, 1))
        tc = np.asarray(tc, np.float32)
        with np.errstate(divide="ignore", invalid="ignore"):
            coords = (tc[:, :3] / tc[:, 3:4]).astype(np.float32)
        lod = bound.lod_for(u, tex)
        if lod is None:
            lod = np.zeros(n, np.float32)
        values = np.asarray(tex.sample(coords, lod), np.float32)
        if getattr(tex, "is_depth", False):
            return to_rgba(values[:, :1], "DEPTH_COMPONENT", "combiner", compared=tex.compares)
        return to_rgba(values, tex.base_format, "combiner")

    def shade(self, frags, bound):
        tex = {}
        for u in self.texture_units:
            v = self._lookup(frags, bound, u)
            if v is not None:
                tex[u] = v
        fog = _fog_register(frags, self._fog) if "fog" in self._regs else None
        return self.rc.shade(frags, tex=tex, fog=fog, precision=self.precision,
                             engine=self.engine)


class _ShaderResultTexture:
    """A texture stand-in for the texture environment of one unit in texture-shader mode:
    its 'texels' are the unit's texture shader RGBA result, its base format the one that
    selects the texture function (TS 3.8.9 additions)."""

    _COMPONENTS = {"ALPHA": [3], "LUMINANCE": [0], "LUMINANCE_ALPHA": [0, 3], "INTENSITY": [0],
                   "RGB": [0, 1, 2], "RGBA": [0, 1, 2, 3]}

    def __init__(self, rgba, base_format):
        self._rgba = rgba
        self.base_format = base_format

    def is_complete(self):
        return True

    def sample(self, coords, lod=None):
        return self._rgba[:, self._COMPONENTS[self.base_format]]


class TextureShaderTexenvStage:
    """TEXTURE_SHADER_NV without combiners: each unit's texture shader RGBA result goes to its
    texture environment, whose function the stage's result type selects (NONE for NONE,
    CULL_FRAGMENT, DOT_PRODUCT, DEPTH_REPLACE, HILO/DSDT fetches and inconsistent stages:
    TS 3.8.9 additions); the texture enables are ignored (TS 3.8.13.1). Colour sum and fog
    follow as after conventional texturing."""

    replaces_color_sum_and_fog = False
    attributes_read = frozenset()

    def __init__(self, shader, engine, tex_units):
        self.ts = shader
        self.engine = engine
        self._units = tex_units
        self.writes_depth = _writes_depth(shader)
        self.texture_units = tuple(range(len(shader.program.stages)))
        self.precision = "float"

    def textures(self, bound) -> dict:
        return NvFragmentStage.textures(self, bound)

    def shade(self, frags, bound):
        from ..pipeline.texenv import apply_texenv
        res = self.ts.shade(frags, self.textures(bound), engine=self.engine)
        if self.writes_depth:
            _replace_depth(frags, res)
        units, stand_ins = [], {}
        for u, unit in enumerate(self._units):
            unit = copy.copy(unit)
            fmt = res.texenv_format[u] if u < len(res.texenv_format) else None
            if fmt is None:
                unit.enabled_targets = frozenset()
            else:
                unit.enabled_targets = frozenset({gl.TEXTURE_2D})
                stand_ins[u] = _ShaderResultTexture(res.rgba[u], fmt)
            units.append(unit)
        n = len(frags)
        primary = frags.attrs.get("COL0")
        primary = (np.ones((n, 4), np.float32) if primary is None
                   else _clamp01(np.asarray(primary, np.float32)))
        with np.errstate(divide="ignore", invalid="ignore"):
            rgba = apply_texenv(frags, units, stand_ins, primary)
        # NV_texture_shader: the primary colour is clamped before the color sum
        return _clamp01(rgba), res.keep


class _NoTexture:
    """What a SampleMapATI of a unit without a complete texture reads: (0, 0, 0, 0)."""

    base_format = "RGBA"

    def sample(self, coords, lod=None):
        return np.zeros((np.asarray(coords).shape[0], 4), np.float32)


class AtiShaderStage:
    """FRAGMENT_SHADER_ATI / TEXT_FRAGMENT_SHADER_ATI: an ATI fragment shader built from the
    state; colour sum and fog follow (ATI_text_fragment_shader 3.10)."""

    replaces_color_sum_and_fog = False
    writes_depth = False

    def __init__(self, shader, precision, cnd0, engine, env=None, local=None):
        self.program = shader
        self.precision = precision
        self.cnd0 = cnd0
        self.engine = engine
        self.env = env
        self.local = local
        self.texture_units = tuple(sorted({r.src for p in shader.program.passes
                                           for r in p.routes if r.src_kind == "t"}))

    def textures(self, bound) -> dict:
        """Per sampled unit: the texture of its enabled target, else of the first target in
        GL's precedence (cube map, rectangle, 3D, 2D, 1D) with a complete texture bound."""
        out = {}
        for u in self.program.texture_units:
            tex = bound.get(u)
            if tex is None or not tex.is_complete():
                tex = None
                for t in TARGET_PRECEDENCE:
                    cand = bound.get_target(u, t)
                    if cand is not None and cand.is_complete():
                        tex = cand
                        break
            out[u] = tex if tex is not None else _NoTexture()
        return out

    def shade(self, frags, bound):
        env = None if self.env is None else {i: v for i, v in enumerate(self.env)}
        local = None if self.local is None else {i: v for i, v in enumerate(self.local)}
        return self.program.shade(frags, self.textures(bound), precision=self.precision,
                                  engine=self.engine, cnd0=self.cnd0, env=env, local=local)


class InvalidShaderStage:
    """An enabled ATI fragment shader that cannot run (being defined, failed, never defined:
    "the results of drawing commands are undefined"): nothing is drawn and the draw records
    INVALID_OPERATION."""

    replaces_color_sum_and_fog = True
    writes_depth = False
    texture_units = ()
    attributes_read = frozenset()

    def __init__(self, ctx, why: str):
        self._ctx = ctx
        self.why = why

    def shade(self, frags, bound):
        self._ctx._record(GLError(gl.INVALID_OPERATION, f"draw with {self.why} (undefined in "
                                  "the specification; nothing is drawn)"))
        n = len(frags)
        return np.zeros((n, 4), np.float32), np.zeros(n, bool)


class FragmentStateSelection:
    """The configuration the GL state of the fragment extensions selects; mixed into
    :class:`gpuemu.Context` (its ``_fragment_config`` asks :meth:`_state_fragment_configuration`
    when no plugged Python object matches the enabled caps).

    Attributes (switches, set on the context)
    ----------------------------------------
    combiner_precision : {"float", "hardware"}
        The register combiners' arithmetic (:meth:`gpuemu.rc.RegisterCombiners.run`):
        the specification's float (default) or NV2x's 9-bit registers.
    ati_precision : {"float", "hardware"}
        The ATI fragment shader's (:meth:`gpuemu.afs.AtiFragmentShader.run`).
    ati_cnd0 : {"ge", "gt"}
        CND0's comparison (rev 1.3's ``>= 0``, default, or the earlier ``> 0``).
    """

    combiner_precision = "float"
    ati_precision = "float"
    ati_cnd0 = "ge"

    def _state_cache(self) -> dict:
        c = self.__dict__.get("_state_config_cache")
        if c is None:
            c = self.__dict__["_state_config_cache"] = {}
        return c

    def _cached(self, kind: str, key, build):
        cache = self._state_cache()
        hit = cache.get(kind)
        if hit is not None and hit[0] == key:
            return hit[1]
        obj = build()
        cache[kind] = (key, obj)
        return obj

    def _check_precision(self) -> None:
        for name in ("combiner_precision", "ati_precision"):
            if getattr(self, name) not in PRECISIONS:
                raise ValueError(f"{name} must be one of {PRECISIONS}, not "
                                 f"{getattr(self, name)!r}")
        if self.ati_cnd0 not in ("ge", "gt"):
            raise ValueError(f"ati_cnd0 must be 'ge' or 'gt', not {self.ati_cnd0!r}")

    def _state_fragment_configuration(self):
        """(caps, configuration) for the enabled fragment extensions, or (None, None)."""
        e = self.enables
        if not any(c in e for c in _STATE_CAPS):
            return None, None
        self._check_precision()
        engine = self._staged_engine
        if gl.TEXT_FRAGMENT_SHADER_ATI in e:
            return (gl.TEXT_FRAGMENT_SHADER_ATI,), self._text_shader_stage(engine)
        if gl.FRAGMENT_SHADER_ATI in e:
            return (gl.FRAGMENT_SHADER_ATI,), self._ati_shader_stage(engine)
        ts_on, rc_on = gl.TEXTURE_SHADER_NV in e, gl.REGISTER_COMBINERS_NV in e
        if not (ts_on or rc_on):
            return None, None
        per_stage = gl.PER_STAGE_CONSTANTS_NV in e
        rc_key = (self.combiners.version, per_stage, self.combiner_precision, engine)
        ts_key = (self.texture_shader_version, tuple(self.depth_range), engine)
        if ts_on and rc_on:
            return ((gl.TEXTURE_SHADER_NV, gl.REGISTER_COMBINERS_NV),
                    self._cached("ts+rc", rc_key + ts_key, lambda: TextureShaderCombinerStage(
                        self._state_texture_shader(), self._state_combiners(),
                        self.combiner_precision, engine, self.fog)))
        if rc_on:
            return ((gl.REGISTER_COMBINERS_NV,),
                    self._cached("rc", rc_key, lambda: CombinerStage(
                        self._state_combiners(), self.combiner_precision, engine,
                        self.tex_units, self.fog)))
        return ((gl.TEXTURE_SHADER_NV,),
                self._cached("ts", ts_key, lambda: TextureShaderTexenvStage(
                    self._state_texture_shader(), engine, self.tex_units)))

    def _state_combiners(self):
        from ..rc import RegisterCombiners
        return RegisterCombiners(self.register_combiners_program())

    def _state_texture_shader(self):
        from ..ts import TextureShader
        return TextureShader(self.texture_shader_program(), self.depth_range)

    def _ati_shader_stage(self, engine):
        from ..afs import AtiFragmentShader
        sid = self.fragment_shader_binding_ati
        obj = self.fragment_shaders_ati.get(sid)
        if obj is None or obj.defining or obj.definition is None:
            why = ("an ATI fragment shader that is being defined" if obj is not None
                   and obj.defining else f"ATI fragment shader {sid}, which holds no valid "
                   "definition")
            return InvalidShaderStage(self, why)
        key = (sid, obj.version, self._afs_constants_version, self.ati_precision,
               self.ati_cnd0, engine)
        return self._cached("afs", key, lambda: AtiShaderStage(
            AtiFragmentShader(obj.definition.program(self.fragment_shader_constants_ati)),
            self.ati_precision, self.ati_cnd0, engine))

    def _text_shader_stage(self, engine):
        from ..afs import AtiFragmentShader
        pid = self.text_fragment_program_binding
        obj = self.text_fragment_programs.get(pid)
        if obj is None or obj.definition is None:
            return InvalidShaderStage(self, f"TEXT_FRAGMENT_SHADER_ATI program {pid}, which "
                                      "holds no valid program")
        key = (pid, obj.version, self.ati_precision, self.ati_cnd0, engine)
        return self._cached("atfs", key, lambda: AtiShaderStage(
            AtiFragmentShader(obj.definition.program()), self.ati_precision, self.ati_cnd0,
            engine, env=self.text_fragment_env, local=obj.local))

    # -- Get -------------------------------------------------------------------------------
    def _extension_state_value(self, pname):
        """Values of GetFloatv/GetIntegerv/GetBooleanv for the state of these extensions and
        the conventional state the context's table lacks (fog), or None."""
        for f in (self._register_combiners_state_value, self._ati_state_value,
                  self._texenv_state_value):
            v = f(pname)
            if v is not None:
                return v
        return None

