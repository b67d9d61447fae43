"""The GL context: GL state plus the entry points of the emulated subset under their GL names.

>>> from gpuemu import Context, gl
>>> ctx = Context(64, 64, color="float32")
>>> ctx.Begin(gl.TRIANGLES)
>>> ctx.Color4f(1, 0, 0, 1); ctx.Vertex2f(-1, -1); ctx.Vertex2f(1, -1); ctx.Vertex2f(-1, 1)
>>> ctx.End()
>>> ctx.ReadPixels(0, 0, 64, 64, gl.RGBA, gl.FLOAT).shape
(64, 64, 4)

Methods carry the GL names without the ``gl`` prefix and take the C arguments, arrays where C
takes pointers, so a C program of 2002 ports line by line. Errors GL reports through GetError
are recorded (the first one until GetError reads it, as GL 1.4 §2.5) and the offending command
is ignored; with ``strict=True`` they raise :class:`gpuemu.errors.GLError` instead.

A Pythonic layer takes whole NumPy arrays: :meth:`Context.draw`.

Every draw runs only the stages its state needs (texture coordinates are interpolated only for
units that are used, depth is skipped when neither tested nor written, the fragment back end
specialises its kernels by state) and records :class:`DrawStats` in ``ctx.last_draw``.

The class is the composition of the GL API's mixins (:mod:`gpuemu.api`, one per chapter of
the GL 1.4 specification and one per extension family) and the state containers made in
``__init__``. A draw hands a snapshot of the state
(:class:`~gpuemu.pipeline.draw_state.DrawState`, kept until a command changes the state) with
the vertex batch to the pipeline driver (:class:`~gpuemu.pipeline.driver.PipelineDriver`),
which never sees the context.
"""
from __future__ import annotations

import numpy as np

from . import gl
from .api import AtiFragmentShaderCommands, FragmentStateSelection, RegisterCombinersCommands, \
    TexEnvCommands, TextureShaderCommands
from .api._common import any_enum_name as _enum_name
from .api.draw_snapshot import DrawStateSnapshot, invalidating_commands
from .api.fragment_selection import FRAGMENT_CAPS, FragmentShaderSelection
from .api.occlusion_query import OcclusionQueryCommands, _Query
from .api.per_fragment import PerFragmentCommands
from .api.rasterization import RasterizationCommands
from .api.state import StateCommands
from .api.texturing import _TEX_TARGETS, TexturingCommands
from .api.transform import CoordinateTransformCommands
from .api.vertex import _TYPES, VertexSpecificationCommands, _ArrayState, _distinct_elements
from .api.vertex_program import VertexProgramCommands
from .arb_program_state import ArbFragmentProgramMixin
from .errors import GLError
from .pipeline import geometry
from .pipeline import observers as _observers
from .pipeline import texgen as _texgen
from .pipeline.batch import Attribs as _Attribs
from .pipeline.batch import BoundTextures
from .pipeline.clip_lines import LINE_MODES
from .pipeline.limits import A_COLOR, A_FOG, A_NORMAL, A_POS, A_SECONDARY, A_TEX0, A_WEIGHT, \
    ENGINES, MAX_TEXTURE_IMAGE_UNITS, MAX_TEXTURE_LOD_BIAS, MAX_TEXTURE_UNITS, NUM_ATTRIBS, \
    NUM_PARAMS
from .pipeline.driver import PipelineDriver, depth_resolution
from .pipeline.stats import DrawStats
from .pipeline.transform import MatrixStacks

__all__ = ["Context", "DrawStats", "BoundTextures"]

# Re-exported for the code and tests that import them from here.
_REEXPORTED = (FRAGMENT_CAPS, _Query, _TEX_TARGETS, _TYPES, _ArrayState, _distinct_elements,
               _Attribs, A_FOG, A_TEX0, MAX_TEXTURE_IMAGE_UNITS, NUM_PARAMS, _texgen, GLError)


@invalidating_commands
class Context(DrawStateSnapshot, StateCommands, VertexSpecificationCommands,
              VertexProgramCommands, CoordinateTransformCommands, RasterizationCommands,
              TexturingCommands, PerFragmentCommands, OcclusionQueryCommands,
              FragmentShaderSelection, RegisterCombinersCommands, TextureShaderCommands,
              AtiFragmentShaderCommands, TexEnvCommands, FragmentStateSelection,
              ArbFragmentProgramMixin):
    """A GL rendering context with its own framebuffer.

    Parameters
    ----------
    width, height : int
        Window size.
    color : {"rgba8", "float32", "float_nv"}
        Color buffer format ("float_nv": NV_float_buffer's unclamped 32-bit float buffer, the
        render target of multi-pass fragment programs; no alpha test or blending).
    depth : bool
        Whether there is a depth buffer.
    strict : bool
        Raise GLError at the offending command instead of only recording it.
    engine : {"numba", "numpy"}
        Executor for the rasterizer, vertex programs and per-fragment operations (identical
        results).
    subpixel_bits : int
        Fixed-point fraction bits of window coordinates for coverage (8, like 2002 hardware).
    depth_bits : int
        Depth buffer precision (24).
    alpha : bool
        Whether the color buffer has destination alpha.
    guard_band : float
        x and y are clipped against -g w <= x, y <= g w (g = 16, like the hardware's guard
        band); 1 clips exactly as the spec writes it. Coverage is the same either way (the
        rasterizer stays inside the window); attributes differ by rounding only.
    aux_buffers : int
        Auxiliary color buffers AUX0.. (0..4) next to the front buffer, sharing its depth
        buffer (DrawBuffer / ReadBuffer select them; CopyTexSubImage2D copies from them).
    early_depth_test : bool
        Run the depth test before fragment shading where that cannot change the result (the
        configuration does not replace depth, the function is monotone); fragments that fail
        it are never shaded. Images are identical either way; only the shading work (and
        ``last_draw.counters["early_depth_killed"]``) differs. Also settable later as the
        attribute of the same name. See docs/ray_casting.md ("GL additions"). It does not
        apply while the stencil test or a polygon offset is active.
    stencil : bool
        Whether there is a stencil buffer (section 4.1.5).
    stencil_bits : int
        Its precision, 1..8 (8, as the D24S8 format of the 2002 hardware).
    """

    def __init__(self, width: int, height: int, color: str = "rgba8", depth: bool = True, *,
                 strict: bool = False, engine: str = "fused", subpixel_bits: int = 8,
                 depth_bits: int = 24, alpha: bool = True, guard_band: float = 16.0,
                 aux_buffers: int = 0, early_depth_test: bool = False, stencil: bool = False,
                 stencil_bits: int = 8) -> None:
        from .pipeline.framebuffer import Framebuffer
        from .pipeline.state import FogState, FragmentOpsState, PolygonOffsetState, \
            TexUnitState

        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {engine!r}")
        self.width, self.height = int(width), int(height)
        self.framebuffer = Framebuffer(width, height, color=color, depth=depth,
                                       depth_bits=depth_bits, alpha=alpha,
                                       aux_buffers=aux_buffers, stencil=stencil,
                                       stencil_bits=stencil_bits)
        self.early_depth_test = bool(early_depth_test)
        self.strict = bool(strict)
        self.engine = engine
        self.subpixel_bits = int(subpixel_bits)
        if not float(guard_band) >= 1.0:
            raise ValueError(f"guard_band must be >= 1, not {guard_band}")
        self.guard_band = float(guard_band)
        self._errors: list[GLError] = []
        self.error_log: list[GLError] = []   # every error, for the debugger / reports
        self._in_begin = False

        # ---- per-fragment and texturing state (the fragment back end's dataclasses)
        self.ops = FragmentOpsState()
        self.tex_units = [TexUnitState() for _ in range(MAX_TEXTURE_UNITS)]
        #: TexGen state per texture unit (2.10.4).
        self.texgen = [_texgen.TexGenState() for _ in range(MAX_TEXTURE_UNITS)]
        self.fog = FogState()
        self._texenv_handlers: dict[int, object] = {}
        self.color_sum = False
        self.enables: set[int] = {gl.DITHER}

        # ---- transform and geometry state
        self.matrices = MatrixStacks(MAX_TEXTURE_UNITS)
        self.matrix_mode = gl.MODELVIEW
        self.active_texture = 0
        self.client_active_texture = 0
        self.viewport = (0, 0, self.width, self.height)
        self.depth_range = (0.0, 1.0)
        self.cull_face = gl.BACK
        self.front_face = gl.CCW
        self.shade_model = gl.SMOOTH
        # ---- rasterization state of points, lines and polygon modes (§3.3-3.5)
        self.point_size = 1.0
        # PointParameter (§3.3): size clamp, distance attenuation (a, b, c), fade threshold.
        self.point_size_min = 0.0
        self.point_size_max = self.MAX_POINT_SIZE
        self.point_attenuation = (1.0, 0.0, 0.0)
        self.point_fade_threshold = 1.0
        self.line_width = 1.0
        self.line_stipple = (1, 0xFFFF)               # (repeat count r, pattern p)
        self.polygon_mode = {gl.FRONT: gl.FILL, gl.BACK: gl.FILL}
        self.polygon_offset = PolygonOffsetState()
        self.edge_flag = True
        #: PolygonStipple as bits (32, 32) bool, [y mod 32, x mod 32]; initially all ones.
        self.polygon_stipple = np.ones((32, 32), bool)

        # ---- current vertex attributes (conventional ones alias NV attributes, Table X.2)
        self.current = np.zeros((NUM_ATTRIBS, 4), np.float32)
        self.current[:, 3] = 1.0
        self.current[A_COLOR] = 1.0
        self.current[A_NORMAL] = (0.0, 0.0, 1.0, 1.0)
        self.current[A_WEIGHT] = (1.0, 0.0, 0.0, 1.0)
        self._begin_mode = None
        self._begin_rows: list[np.ndarray] = []
        self._begin_edges: list[bool] = []

        # ---- vertex arrays
        self.arrays = {k: _ArrayState() for k in (gl.VERTEX_ARRAY, gl.COLOR_ARRAY,
                                                  gl.NORMAL_ARRAY, gl.SECONDARY_COLOR_ARRAY,
                                                  gl.FOG_COORDINATE_ARRAY)}
        self.edge_flag_array = _ArrayState()
        self.texcoord_arrays = [_ArrayState() for _ in range(MAX_TEXTURE_UNITS)]
        self.attrib_arrays = [_ArrayState() for _ in range(NUM_ATTRIBS)]

        # ---- NV_vertex_program
        self.programs: dict[int, object] = {}
        self._reserved_programs: set[int] = set()
        self.bound_program = 0
        self.params = np.zeros((NUM_PARAMS, 4), np.float32)
        self.tracking: dict[int, tuple[int, int]] = {}   # a/4 -> (matrix, transform)

        # ---- textures
        self.textures: dict[int, object] = {}
        self.bindings: dict[tuple[int, int], int] = {}     # (unit, target) -> name
        self._default_textures: dict[int, object] = {}

        # ---- fragment shading configurations
        self._fragment_shader = None
        self._fragment_configs: list[tuple[tuple[int, ...], object]] = []

        # ---- occlusion queries (ARB_occlusion_query and NV_occlusion_query share them)
        self.queries: dict[int, _Query] = {}
        self._reserved_queries: set[int] = set()
        self._active_query: _Query | None = None

        self.last_draw = DrawStats()
        self.totals = DrawStats()
        #: The pipeline driver (and the fused engine's caches it keeps across draws).
        self._driver = PipelineDriver()
        #: Draws per engine that ran them, e.g. {"fused": 40, "numba (two-sided colors)": 2}.
        self.engine_draws: dict[str, int] = {}
        #: Set True to keep the last draw's fragments for a debugger: ``last_fragments`` is
        #: then (Fragments, shaded rgba float32 (N, 4), keep bool (N,) or None).
        self.capture_fragments = False
        self.last_fragments = None
        # draw observers (gpuemu.pipeline.observers) and the one observing the current draw
        self._draw_observers = _observers.ObserverList()
        self._observation = None

        # ---- the fragment extensions' GL state (gpuemu.api)
        self._init_register_combiners()
        self._init_texture_shader()
        self._init_ati_fragment_shader()

    def add_draw_observer(self, observer) -> None:
        """Report every later draw's stages to ``observer`` (its methods ``draw_begin``,
        ``rasterized``, ``shaded``, ``fragment_ops``, each optional; see
        :mod:`gpuemu.pipeline.observers`). Observing does not change what a draw renders."""
        if observer not in self._draw_observers:
            self._draw_observers.append(observer)

    def remove_draw_observer(self, observer) -> None:
        """Stop reporting draws to ``observer`` (a ValueError if it is not attached)."""
        self._draw_observers.remove(observer)

    # ================================================================== Pythonic layer
    def draw(self, mode: int, position: np.ndarray, *, color: np.ndarray | None = None,
             secondary_color: np.ndarray | None = None, texcoord: dict | None = None,
             attribs: dict | None = None, fog_coord: np.ndarray | None = None,
             indices: np.ndarray | None = None,
             edge_flag: np.ndarray | None = None) -> DrawStats:
        """Draw whole NumPy arrays at once (the Pythonic layer over DrawArrays/DrawElements).

        Parameters
        ----------
        mode : gl.TRIANGLES, ...
        position : float (N, 2..4)
            Vertex positions (attribute 0).
        color, secondary_color : float (N, 3 or 4), optional
        texcoord : dict unit -> float (N, 1..4), optional
        attribs : dict index -> float (N, 1..4), optional
            NV_vertex_program attributes (override the conventional ones they alias).
        fog_coord : float (N,), optional
        indices : int (M,), optional
            Draw these elements (DrawElements) instead of 0..N-1.
        edge_flag : bool (N,), optional
            Edge flags (EdgeFlagPointer): False marks the edge starting at a vertex as
            non-boundary for PolygonMode LINE / POINT (§2.6.2).

        Returns
        -------
        DrawStats
            The counters of this draw (also in ``ctx.last_draw``).
        """
        if self._in_begin:
            self._record(GLError(gl.INVALID_OPERATION, "draw between Begin and End"))
            return DrawStats()
        if mode not in geometry.TRIANGLE_MODES and mode != gl.POINTS and mode not in LINE_MODES:
            raise ValueError(f"draw: {_enum_name(mode)} is not a primitive mode")
        pos = np.asarray(position, np.float32)
        if pos.ndim != 2 or not 1 <= pos.shape[1] <= 4:
            raise ValueError(f"draw: position must have shape (N, 2..4), got {pos.shape}")
        n = pos.shape[0]
        arrays: dict[int, np.ndarray] = {}

        def put(i, v, name):
            v = np.asarray(v, np.float32)
            if v.ndim == 1:
                v = v[:, None]
            if v.shape[0] != n or not 1 <= v.shape[1] <= 4:
                raise ValueError(f"draw: {name} must have shape ({n}, 1..4), got {v.shape}")
            if v.shape[1] < 4:
                full = np.zeros((n, 4), np.float32)
                full[:, 3] = 1.0
                full[:, :v.shape[1]] = v
                v = full
            arrays[i] = v

        put(A_POS, pos, "position")
        if color is not None:
            put(A_COLOR, color, "color")
        if secondary_color is not None:
            put(A_SECONDARY, np.asarray(secondary_color)[:, :3], "secondary_color")
        if fog_coord is not None:
            put(A_FOG, fog_coord, "fog_coord")
        for u, tc in (texcoord or {}).items():
            put(A_TEX0 + int(u), tc, f"texcoord[{u}]")
        for i, v in (attribs or {}).items():
            put(int(i), v, f"attribs[{i}]")
        edge = None
        if edge_flag is not None:
            edge = np.asarray(edge_flag, bool).reshape(-1)
            if edge.shape != (n,):
                raise ValueError(f"draw: edge_flag must have shape ({n},), got {edge.shape}")
        attr = _Attribs(n, self.current, arrays, edge)
        try:
            if indices is None:
                self._draw(mode, attr, None)
            else:
                ind = np.asarray(indices).reshape(-1).astype(np.int64)
                if ind.size and (ind.min() < 0 or ind.max() >= n):
                    raise ValueError(f"draw: indices must lie in 0..{n - 1}")
                uniq, inv = np.unique(ind, return_inverse=True)
                self._draw(mode, attr.take(uniq), inv.reshape(-1))
        except GLError as e:
            # the GL-named draws record it; so does the Pythonic one (or raise when strict)
            self.last_draw = DrawStats()
            self._record(e)
        return self.last_draw


    # ================================================================== the draw
    def _draw(self, mode: int, attribs: _Attribs, elements: np.ndarray | None) -> None:
        """Run one draw through the pipeline driver with the snapshot of the state."""
        self._observation = self._draw_observers.start(self, mode, attribs, elements) \
            if self._draw_observers else None
        # COLOR_MATERIAL: the tracked material is the current color (2.13.3); store it so
        # that state bindings read during this draw see it
        self._sync_color_material()
        state = self._draw_state()
        if state.invalid_fragment_program:
            # ARBfp 2.14.1: drawing with fragment program mode on and no valid program.
            self._record(GLError(gl.INVALID_OPERATION, "draw: FRAGMENT_PROGRAM_ARB is enabled "
                                 "but the bound program object holds no valid program"))
            st = DrawStats()
            st.engine = self._staged_engine
            self._finish_draw(st)
            return
        drv = self._driver
        st = drv.run(state, mode, attribs, elements, self.framebuffer, self._observation)
        if drv.captured is not None:
            self.last_fragments = drv.captured
            drv.captured = None
        self._finish_draw(st)

    @property
    def _staged_engine(self) -> str:
        """The stage-at-a-time engine: the context's own, or Numba's behind the fused one."""
        return "numba" if self.engine == "fused" else self.engine

    @property
    def depth_resolution(self) -> float:
        """r of §3.5.5, the minimum resolvable difference: one step 1 / (2^b - 1) of the b-bit
        fixed-point depth buffer (2^-24 without one)."""
        return depth_resolution(self.framebuffer)

    def _finish_draw(self, st: DrawStats) -> None:
        if not st.engine:
            st.engine = self._staged_engine
        q = self._active_query
        if q is not None:
            # Samples passed: fragments that passed the depth test (and every test before it,
            # stencil included; no multisampling, so one fragment is one sample).
            q.count = min(q.count + int(st.counters.get("passed", 0)), 0xFFFFFFFF)
        self.last_draw = st
        self.totals.add(st)
        key = st.engine if not st.fallback else f"{st.engine} ({st.fallback})"
        self.engine_draws[key] = self.engine_draws.get(key, 0) + 1

    #: MAX_TEXTURE_LOD_BIAS (GL 1.4 §3.8.8); 4 is the spec's minimum maximum.
    MAX_TEXTURE_LOD_BIAS = MAX_TEXTURE_LOD_BIAS
