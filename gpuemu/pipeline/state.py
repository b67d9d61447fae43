"""Plain state objects of the fixed-function fragment back end (GL 1.4 sections 3.8.13-3.10, 4.1,
4.2).

The GL context holds one instance of each and hands them to
:func:`gpuemu.pipeline.texenv.texenv_shade` and
:func:`gpuemu.pipeline.fragment_ops.apply_fragment_ops`. Field names follow the GL state tables
(Tables 6.13-6.21 of GL 1.4); every initial value is the spec's. Values are stored as the GL
command received them after the clamping the spec requires at specification time
("clampf" parameters are clamped to [0, 1] when set: use the ``set_*`` helpers or
:meth:`validate` before use). Enumerants are the integers of :mod:`gpuemu.gl`.

``validate()`` raises :class:`ValueError` naming the GL command and the offending value (the
context turns it into INVALID_ENUM / INVALID_VALUE); the consumers call it too, so a bad value
never yields a silent wrong result.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .. import gl
from . import blending as _blending

__all__ = [
    "COMPARE_FUNCS",
    "BLEND_FACTORS",
    "BLEND_EQUATIONS",
    "ScissorState",
    "AlphaTestState",
    "DepthTestState",
    "BlendState",
    "ClearState",
    "StencilState",
    "LogicOpState",
    "PolygonOffsetState",
    "STENCIL_OPS",
    "LOGIC_OPS",
    "FragmentOpsState",
    "TexUnitState",
    "FogState",
    "clamp01",
]

#: The eight comparison functions of AlphaFunc / DepthFunc.
COMPARE_FUNCS = (gl.NEVER, gl.LESS, gl.EQUAL, gl.LEQUAL, gl.GREATER, gl.NOTEQUAL, gl.GEQUAL,
                 gl.ALWAYS)

#: Table 4.1 blend functions (SRC_ALPHA_SATURATE only as a source factor): the rows of
#: :data:`gpuemu.pipeline.blending.FACTORS`.
BLEND_FACTORS = tuple(_blending.FACTORS)

#: BlendEquation modes (GL 1.4 imaging subset / EXT_blend_minmax / EXT_blend_subtract): the
#: rows of :data:`gpuemu.pipeline.blending.EQUATIONS`.
BLEND_EQUATIONS = tuple(_blending.EQUATIONS)

#: StencilOp actions (section 4.1.5) plus INCR_WRAP / DECR_WRAP of EXT_stencil_wrap.
STENCIL_OPS = (gl.KEEP, gl.ZERO, gl.REPLACE, gl.INCR, gl.DECR, gl.INVERT, gl.INCR_WRAP,
               gl.DECR_WRAP)

#: The sixteen LogicOp operations of Table 4.2, in the order of their enumerant values.
LOGIC_OPS = (gl.CLEAR, gl.AND, gl.AND_REVERSE, gl.COPY, gl.AND_INVERTED, gl.NOOP, gl.XOR, gl.OR,
             gl.NOR, gl.EQUIV, gl.INVERT, gl.OR_REVERSE, gl.COPY_INVERTED, gl.OR_INVERTED,
             gl.NAND, gl.SET)

#: NONE is NV_texture_shader's pass-through texture function.
TEXENV_MODES = (gl.REPLACE, gl.MODULATE, gl.DECAL, gl.BLEND, gl.ADD, gl.COMBINE, gl.NONE)
COMBINE_RGB_FUNCS = (gl.REPLACE, gl.MODULATE, gl.ADD, gl.ADD_SIGNED, gl.INTERPOLATE,
                     gl.SUBTRACT, gl.DOT3_RGB, gl.DOT3_RGBA)
COMBINE_ALPHA_FUNCS = (gl.REPLACE, gl.MODULATE, gl.ADD, gl.ADD_SIGNED, gl.INTERPOLATE,
                       gl.SUBTRACT)
#: TEXTUREn crossbar sources (ARB_texture_env_crossbar, core in GL 1.4) are gl.TEXTURE0 + n.
COMBINE_SOURCES = (gl.TEXTURE, gl.CONSTANT, gl.PRIMARY_COLOR, gl.PREVIOUS)
COMBINE_RGB_OPERANDS = (gl.SRC_COLOR, gl.ONE_MINUS_SRC_COLOR, gl.SRC_ALPHA,
                        gl.ONE_MINUS_SRC_ALPHA)
COMBINE_ALPHA_OPERANDS = (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
#: Texture targets in the precedence order of GL 1.4 section 3.8.15 (highest first).
TARGET_PRECEDENCE = (gl.TEXTURE_CUBE_MAP, gl.TEXTURE_RECTANGLE_NV, gl.TEXTURE_3D, gl.TEXTURE_2D,
                     gl.TEXTURE_1D)
MAX_TEXTURE_UNITS = 8


def clamp01(v) -> float:
    """Clamp a "clampf" parameter to [0, 1] as GL does when it is specified (NaN -> 0)."""
    v = float(v)
    return min(v, 1.0) if v > 0.0 else 0.0


def _clamp4(v) -> tuple[float, float, float, float]:
    t = tuple(v)
    if len(t) != 4:
        raise ValueError(f"expected 4 color components, got {len(t)}")
    return tuple(clamp01(c) for c in t)  # type: ignore[return-value]


def _check(value, allowed, what: str) -> None:
    if value not in allowed:
        shown = gl.name(value) if isinstance(value, int) else repr(value)
        raise ValueError(f"{what}: invalid enumerant {shown} "
                         f"(allowed: {', '.join(gl.name(a) for a in allowed)})")


@dataclass
class ScissorState:
    """Scissor test (GL 1.4 section 4.1.2). ``box`` is (x, y, width, height); ``None`` means
    the initial box, the whole window."""

    enabled: bool = False
    box: tuple[int, int, int, int] | None = None

    def validate(self) -> None:
        if self.box is not None:
            x, y, w, h = self.box
            if w < 0 or h < 0:
                raise ValueError(f"Scissor: negative width or height {w}, {h}")


@dataclass
class AlphaTestState:
    """Alpha test (GL 1.4 section 4.1.4): initially disabled, ALWAYS, ref 0."""

    enabled: bool = False
    func: int = gl.ALWAYS
    ref: float = 0.0

    def set_func(self, func: int, ref: float) -> None:
        """AlphaFunc(func, ref): ref is clamped to [0, 1] when specified."""
        _check(func, COMPARE_FUNCS, "AlphaFunc")
        self.func = func
        self.ref = clamp01(ref)

    def validate(self) -> None:
        _check(self.func, COMPARE_FUNCS, "AlphaFunc")


@dataclass
class DepthTestState:
    """Depth buffer test (section 4.1.6) and DepthMask (section 4.2.2): initially disabled,
    LESS, writes enabled."""

    enabled: bool = False
    func: int = gl.LESS
    mask: bool = True

    def validate(self) -> None:
        _check(self.func, COMPARE_FUNCS, "DepthFunc")


@dataclass
class BlendState:
    """Blending (section 4.1.7): initially disabled, FUNC_ADD, ONE, ZERO, color (0, 0, 0, 0).

    ``BlendFunc(src, dst)`` sets both the RGB and the alpha factors; ``BlendFuncSeparate``
    (GL 1.4) sets them apart.
    """

    enabled: bool = False
    src_rgb: int = gl.ONE
    dst_rgb: int = gl.ZERO
    src_alpha: int = gl.ONE
    dst_alpha: int = gl.ZERO
    equation: int = gl.FUNC_ADD
    color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def set_func(self, src: int, dst: int) -> None:
        """BlendFunc(src, dst)."""
        self.set_func_separate(src, dst, src, dst)

    def set_func_separate(self, src_rgb: int, dst_rgb: int, src_alpha: int, dst_alpha: int) -> None:
        """BlendFuncSeparate(srcRGB, dstRGB, srcAlpha, dstAlpha)."""
        new = BlendState(self.enabled, src_rgb, dst_rgb, src_alpha, dst_alpha, self.equation,
                         self.color)
        new.validate()
        self.src_rgb, self.dst_rgb, self.src_alpha, self.dst_alpha = (src_rgb, dst_rgb,
                                                                      src_alpha, dst_alpha)

    def set_color(self, r: float, g: float, b: float, a: float) -> None:
        """BlendColor: the components are clamped to [0, 1] before being stored."""
        self.color = _clamp4((r, g, b, a))

    def validate(self) -> None:
        for f, what in ((self.src_rgb, "srcRGB"), (self.src_alpha, "srcAlpha")):
            _check(f, BLEND_FACTORS, f"BlendFuncSeparate {what}")
        for f, what in ((self.dst_rgb, "dstRGB"), (self.dst_alpha, "dstAlpha")):
            if f in _blending.SOURCE_ONLY_FACTORS:
                raise ValueError(f"BlendFuncSeparate {what}: {gl.name(f)} is valid only "
                                 "for source blending functions (Table 4.1)")
            _check(f, BLEND_FACTORS, f"BlendFuncSeparate {what}")
        _check(self.equation, BLEND_EQUATIONS, "BlendEquation")
        if len(tuple(self.color)) != 4:
            raise ValueError("BlendColor: expected 4 components")


@dataclass
class StencilState:
    """Stencil test (section 4.1.5) and StencilMask (section 4.2.2).

    Initially disabled, func ALWAYS, ref 0, value mask and write mask all ones, and the three
    actions KEEP. ``ref`` is stored as given; it is clamped to [0, 2^s - 1] and the masks are
    limited to the low s bits where the buffer's s is known (in the per-fragment operations).
    ``fail`` is sfail (the stencil test fails), ``zfail`` dpfail (the stencil test passes and
    the depth test fails), ``zpass`` dppass (both pass, or the depth test is disabled or there
    is no depth buffer).
    """

    enabled: bool = False
    func: int = gl.ALWAYS
    ref: int = 0
    value_mask: int = 0xFFFFFFFF
    fail: int = gl.KEEP
    zfail: int = gl.KEEP
    zpass: int = gl.KEEP
    writemask: int = 0xFFFFFFFF

    def set_func(self, func: int, ref: int, mask: int) -> None:
        """StencilFunc(func, ref, mask)."""
        _check(func, COMPARE_FUNCS, "StencilFunc")
        self.func, self.ref, self.value_mask = func, int(ref), int(mask) & 0xFFFFFFFF

    def set_op(self, fail: int, zfail: int, zpass: int) -> None:
        """StencilOp(sfail, dpfail, dppass)."""
        for v, what in ((fail, "sfail"), (zfail, "dpfail"), (zpass, "dppass")):
            _check(v, STENCIL_OPS, f"StencilOp {what}")
        self.fail, self.zfail, self.zpass = fail, zfail, zpass

    def validate(self) -> None:
        _check(self.func, COMPARE_FUNCS, "StencilFunc")
        for v, what in ((self.fail, "sfail"), (self.zfail, "dpfail"), (self.zpass, "dppass")):
            _check(v, STENCIL_OPS, f"StencilOp {what}")


@dataclass
class LogicOpState:
    """Logical operation on color buffers (section 4.1.10): COLOR_LOGIC_OP initially disabled,
    LOGIC_OP_MODE COPY. When enabled on a fixed-point (rgba8) buffer it replaces blending."""

    enabled: bool = False
    op: int = gl.COPY

    def validate(self) -> None:
        _check(self.op, LOGIC_OPS, "LogicOp")


@dataclass
class PolygonOffsetState:
    """Depth offset (section 3.5.5): PolygonOffset(factor, units) initially (0, 0); the
    POLYGON_OFFSET_FILL / _LINE / _POINT enables initially off."""

    factor: float = 0.0
    units: float = 0.0
    fill: bool = False
    line: bool = False
    point: bool = False

    def enabled_for(self, mode: int) -> bool:
        """Whether o applies to a polygon rasterized in PolygonMode ``mode``."""
        return {gl.FILL: self.fill, gl.LINE: self.line, gl.POINT: self.point}[mode]


@dataclass
class ClearState:
    """ClearColor / ClearDepth / ClearStencil values (section 4.2.3): initially (0, 0, 0, 0),
    1 and 0."""

    color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    depth: float = 1.0
    stencil: int = 0
    #: The values as given, for NV_float_buffer color buffers, which clear unclamped.
    unclamped_color: tuple[float, float, float, float] | None = None

    def set_color(self, r: float, g: float, b: float, a: float) -> None:
        self.color = _clamp4((r, g, b, a))
        self.unclamped_color = tuple(float(v) for v in (r, g, b, a))

    def set_depth(self, d: float) -> None:
        self.depth = clamp01(d)


@dataclass
class FragmentOpsState:
    """Everything the per-fragment operations read.

    ``dither`` is GL state (initially enabled) that the emulator records but does not apply:
    dithering is always off (FAITHFULNESS 87, docs/fragment_ops.md).
    """

    scissor: ScissorState = field(default_factory=ScissorState)
    alpha_test: AlphaTestState = field(default_factory=AlphaTestState)
    depth: DepthTestState = field(default_factory=DepthTestState)
    blend: BlendState = field(default_factory=BlendState)
    color_mask: tuple[bool, bool, bool, bool] = (True, True, True, True)
    dither: bool = True
    clear: ClearState = field(default_factory=ClearState)
    stencil: StencilState = field(default_factory=StencilState)
    logic_op: LogicOpState = field(default_factory=LogicOpState)

    def validate(self) -> None:
        self.scissor.validate()
        self.alpha_test.validate()
        self.stencil.validate()
        self.logic_op.validate()
        self.depth.validate()
        self.blend.validate()
        if len(tuple(self.color_mask)) != 4:
            raise ValueError("ColorMask: expected 4 booleans")


@dataclass
class TexUnitState:
    """One texture unit's conventional texture environment (section 3.8.13) and enables
    (section 3.8.15).

    Attributes
    ----------
    enabled_targets : frozenset of int
        Targets enabled with Enable(TEXTURE_1D/2D/3D/CUBE_MAP/RECTANGLE_NV) on this unit; the
        one used is given by :meth:`active_target` (cube map > rectangle > 3D > 2D > 1D).
    mode : int
        TEXTURE_ENV_MODE.
    env_color : 4 floats
        TEXTURE_ENV_COLOR (clamped to [0, 1]).
    combine_rgb, combine_alpha : int
    source_rgb, source_alpha : 3 ints
        SOURCE0..2_RGB / _ALPHA: TEXTURE, CONSTANT, PRIMARY_COLOR, PREVIOUS or TEXTUREn.
    operand_rgb, operand_alpha : 3 ints
    rgb_scale, alpha_scale : float
        1, 2 or 4.
    """

    enabled_targets: frozenset = frozenset()
    mode: int = gl.MODULATE
    env_color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    combine_rgb: int = gl.MODULATE
    combine_alpha: int = gl.MODULATE
    source_rgb: tuple[int, int, int] = (gl.TEXTURE, gl.PREVIOUS, gl.CONSTANT)
    source_alpha: tuple[int, int, int] = (gl.TEXTURE, gl.PREVIOUS, gl.CONSTANT)
    operand_rgb: tuple[int, int, int] = (gl.SRC_COLOR, gl.SRC_COLOR, gl.SRC_ALPHA)
    operand_alpha: tuple[int, int, int] = (gl.SRC_ALPHA, gl.SRC_ALPHA, gl.SRC_ALPHA)
    rgb_scale: float = 1.0
    alpha_scale: float = 1.0

    def active_target(self) -> int | None:
        """The enabled target that texturing uses (section 3.8.15 precedence), or None."""
        for t in TARGET_PRECEDENCE:
            if t in self.enabled_targets:
                return t
        return None

    def set_env_color(self, r: float, g: float, b: float, a: float) -> None:
        self.env_color = _clamp4((r, g, b, a))

    def validate(self) -> None:
        _check(self.mode, TEXENV_MODES, "TexEnv TEXTURE_ENV_MODE")
        _check(self.combine_rgb, COMBINE_RGB_FUNCS, "TexEnv COMBINE_RGB")
        _check(self.combine_alpha, COMBINE_ALPHA_FUNCS, "TexEnv COMBINE_ALPHA")
        crossbar = tuple(gl.TEXTURE0 + n for n in range(MAX_TEXTURE_UNITS))
        for n in range(3):
            _check(self.source_rgb[n], COMBINE_SOURCES + crossbar, f"TexEnv SOURCE{n}_RGB")
            _check(self.source_alpha[n], COMBINE_SOURCES + crossbar, f"TexEnv SOURCE{n}_ALPHA")
            _check(self.operand_rgb[n], COMBINE_RGB_OPERANDS, f"TexEnv OPERAND{n}_RGB")
            _check(self.operand_alpha[n], COMBINE_ALPHA_OPERANDS, f"TexEnv OPERAND{n}_ALPHA")
        for v, what in ((self.rgb_scale, "RGB_SCALE"), (self.alpha_scale, "ALPHA_SCALE")):
            if float(v) not in (1.0, 2.0, 4.0):
                raise ValueError(f"TexEnv {what}: {v} is not 1.0, 2.0 or 4.0")
        for t in self.enabled_targets:
            _check(t, TARGET_PRECEDENCE, "Enable texture target")


@dataclass
class FogState:
    """Fog (section 3.10, NV_fog_distance): initially disabled, EXP, density 1, start 0, end 1,
    color (0, 0, 0, 0), FOG_COORDINATE_SOURCE = FRAGMENT_DEPTH,
    FOG_DISTANCE_MODE_NV = EYE_PLANE_ABSOLUTE_NV.

    The fog back end reads the fog distance c from the fragments' ``FOGC.x``; the geometry
    stage puts there the fog coordinate or the eye distance chosen by ``coord_source`` and
    ``distance_mode`` (in vertex-program mode, ``o[FOGC].x``).
    """

    enabled: bool = False
    mode: int = gl.EXP
    density: float = 1.0
    start: float = 0.0
    end: float = 1.0
    color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    coord_source: int = gl.FRAGMENT_DEPTH
    distance_mode: int = gl.EYE_PLANE_ABSOLUTE_NV

    def set_color(self, r: float, g: float, b: float, a: float) -> None:
        self.color = _clamp4((r, g, b, a))

    def validate(self) -> None:
        _check(self.mode, (gl.LINEAR, gl.EXP, gl.EXP2), "Fog FOG_MODE")
        _check(self.coord_source, (gl.FRAGMENT_DEPTH, gl.FOG_COORDINATE),
               "Fog FOG_COORDINATE_SOURCE")
        _check(self.distance_mode, (gl.EYE_RADIAL_NV, gl.EYE_PLANE, gl.EYE_PLANE_ABSOLUTE_NV),
               "Fog FOG_DISTANCE_MODE_NV")
        if self.density < 0:
            raise ValueError(f"Fog FOG_DENSITY: {self.density} is negative (INVALID_VALUE)")
