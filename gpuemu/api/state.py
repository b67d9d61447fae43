"""Errors (GL 1.4 2.5), enables (2.x, 6.1.1: Enable, Disable, IsEnabled) and the state
queries of chapter 6 (GetFloatv, GetIntegerv): a mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ..pipeline import lighting as _lighting
from ..pipeline import texgen as _texgen
from ..pipeline.limits import A_COLOR, A_NORMAL, A_SECONDARY, A_TEX0, MAX_TEXTURE_UNITS
from ._common import any_enum_name as _enum_name, gl_command as _gl_command
from .fragment_selection import FRAGMENT_CAPS
from .texturing import _TEX_TARGETS

#: Caps of the conventional vertex stage (2.10.3, 2.10.4, 2.13): global ones and the
#: per-texture-unit TEXTURE_GEN_{S,T,R,Q}.
_LIGHT_CAPS = (gl.NORMALIZE, gl.RESCALE_NORMAL, gl.COLOR_MATERIAL,
               *range(gl.LIGHT0, gl.LIGHT0 + _lighting.MAX_LIGHTS))


class StateCommands:
    """Errors, capabilities and the Get* state table."""

    # ================================================================== errors
    def _record(self, e: GLError) -> None:
        self.error_log.append(e)
        if self.strict:
            raise e
        if not any(p.code == e.code for p in self._errors):
            self._errors.append(e)

    def GetError(self) -> int:
        """The oldest recorded error code (and clear it), or NO_ERROR (GL 1.4 §2.5)."""
        if self._in_begin:
            # GetError between Begin and End is itself INVALID_OPERATION (§2.6.3).
            self._record(GLError(gl.INVALID_OPERATION, "GetError between Begin and End"))
            return gl.NO_ERROR
        if not self._errors:
            return gl.NO_ERROR
        return self._errors.pop(0).code

    # ================================================================== enables
    def _caps(self):
        return {gl.DEPTH_TEST, gl.BLEND, gl.ALPHA_TEST, gl.SCISSOR_TEST, gl.CULL_FACE, gl.FOG,
                gl.DITHER, gl.LIGHTING, gl.COLOR_SUM, gl.VERTEX_PROGRAM_NV,
                gl.VERTEX_PROGRAM_TWO_SIDE_NV, gl.VERTEX_PROGRAM_POINT_SIZE_NV,
                gl.FRAGMENT_PROGRAM_ARB, gl.STENCIL_TEST, gl.COLOR_LOGIC_OP, gl.INDEX_LOGIC_OP,
                gl.POLYGON_OFFSET_FILL, gl.POLYGON_OFFSET_LINE, gl.POLYGON_OFFSET_POINT,
                gl.LINE_STIPPLE, gl.POINT_SMOOTH, gl.LINE_SMOOTH, gl.POLYGON_SMOOTH,
                gl.POLYGON_STIPPLE, *_LIGHT_CAPS, *_texgen.ENABLES,
                *FRAGMENT_CAPS, *_TEX_TARGETS, gl.PER_STAGE_CONSTANTS_NV,
                gl.TEXT_FRAGMENT_SHADER_ATI}

    def _set_cap(self, cap: int, on: bool, what: str) -> None:
        if cap not in self._caps():
            raise GLError(gl.INVALID_ENUM, f"{what}: {_enum_name(cap)} is not a capability")
        if cap in _TEX_TARGETS:
            self._fixed_unit(f"{what} of a texture target")
        if cap in _texgen.ENABLES:
            # per texture unit (2.10.4): the active unit's bit, not a global enable
            self._fixed_unit(f"{what} of a texture coordinate generation")
            self.texgen[self.active_texture].enabled[_texgen.ENABLES.index(cap)] = on
            return
        if cap == gl.COLOR_MATERIAL:
            # the tracked values stay when tracking stops; tracking starts from the current
            # color (2.13.3)
            self._sync_color_material()
        if on:
            self.enables.add(cap)
        else:
            self.enables.discard(cap)
        o = self.ops
        if cap == gl.DEPTH_TEST:
            o.depth.enabled = on
        elif cap == gl.BLEND:
            o.blend.enabled = on
        elif cap == gl.ALPHA_TEST:
            o.alpha_test.enabled = on
        elif cap == gl.SCISSOR_TEST:
            o.scissor.enabled = on
            if o.scissor.box is None:
                o.scissor.box = (0, 0, self.width, self.height)
        elif cap == gl.DITHER:
            o.dither = on
        elif cap == gl.STENCIL_TEST:
            o.stencil.enabled = on
        elif cap == gl.COLOR_LOGIC_OP:
            o.logic_op.enabled = on
        elif cap == gl.POLYGON_OFFSET_FILL:
            self.polygon_offset.fill = on
        elif cap == gl.POLYGON_OFFSET_LINE:
            self.polygon_offset.line = on
        elif cap == gl.POLYGON_OFFSET_POINT:
            self.polygon_offset.point = on
        elif cap == gl.FOG:
            self.fog.enabled = on
        elif cap == gl.COLOR_SUM:
            self.color_sum = on
        elif cap == gl.COLOR_MATERIAL:
            self._sync_color_material()
        elif cap in _TEX_TARGETS:
            u = self.tex_units[self.active_texture]
            t = set(u.enabled_targets)
            (t.add if on else t.discard)(cap)
            u.enabled_targets = frozenset(t)

    @_gl_command
    def Enable(self, cap: int) -> None:
        """Enable(cap)."""
        self._set_cap(cap, True, "Enable")

    @_gl_command
    def Disable(self, cap: int) -> None:
        """Disable(cap)."""
        self._set_cap(cap, False, "Disable")

    @_gl_command
    def IsEnabled(self, cap: int) -> bool:
        if cap not in self._caps():
            raise GLError(gl.INVALID_ENUM, f"IsEnabled: {_enum_name(cap)} is not a capability")
        if cap in _texgen.ENABLES:
            return self._texgen_enabled(cap)
        return cap in self.enables

    # ================================================================== queries
    def _state_value(self, pname: int) -> np.ndarray:
        m = self.matrices
        cur = self.current
        table = {
            gl.MODELVIEW_MATRIX: lambda: m.modelview.top.T.reshape(-1),      # column-major
            gl.PROJECTION_MATRIX: lambda: m.projection.top.T.reshape(-1),
            gl.TEXTURE_MATRIX: lambda: m.texture[min(self.active_texture,
                                                     MAX_TEXTURE_UNITS - 1)].top.T.reshape(-1),
            gl.VIEWPORT: lambda: np.asarray(self.viewport, np.float64),
            gl.DEPTH_RANGE: lambda: np.asarray(self.depth_range, np.float64),
            gl.CURRENT_COLOR: lambda: cur[A_COLOR],
            gl.CURRENT_SECONDARY_COLOR: lambda: cur[A_SECONDARY],
            gl.CURRENT_NORMAL: lambda: cur[A_NORMAL][:3],
            gl.CURRENT_TEXTURE_COORDS: lambda: cur[A_TEX0 + min(self.active_texture,
                                                                 MAX_TEXTURE_UNITS - 1)],
            gl.COLOR_CLEAR_VALUE: lambda: np.asarray(self.ops.clear.color, np.float64),
            gl.MATRIX_MODE: lambda: np.asarray([self.matrix_mode]),
            gl.CULL_FACE_MODE: lambda: np.asarray([self.cull_face]),
            gl.FRONT_FACE: lambda: np.asarray([self.front_face]),
            gl.SHADE_MODEL: lambda: np.asarray([self.shade_model]),
            gl.MAX_TEXTURE_UNITS: lambda: np.asarray([MAX_TEXTURE_UNITS]),
            gl.MAX_TRACK_MATRICES_NV: lambda: np.asarray([8]),
            gl.VERTEX_PROGRAM_BINDING_NV: lambda: np.asarray([self.bound_program]),
            gl.AUX_BUFFERS: lambda: np.asarray([len(self.framebuffer.buffers) - 1]),
            gl.DRAW_BUFFER: lambda: np.asarray([getattr(self, "_draw_buffer_enum", gl.FRONT)]),
            gl.READ_BUFFER: lambda: np.asarray([getattr(self, "_read_buffer_enum", gl.FRONT)]),
            gl.PIXEL_COUNTER_BITS_NV: lambda: np.asarray([self.QUERY_COUNTER_BITS]),
            gl.CURRENT_OCCLUSION_QUERY_ID_NV: lambda: np.asarray(
                [0 if self._active_query is None else self._active_query.name]),
            gl.STENCIL_BITS: lambda: np.asarray([self.framebuffer.stencil_bits]),
            gl.STENCIL_FUNC: lambda: np.asarray([self.ops.stencil.func]),
            gl.STENCIL_REF: lambda: np.asarray([self.ops.stencil.ref]),
            gl.STENCIL_VALUE_MASK: lambda: np.asarray([self.ops.stencil.value_mask]),
            gl.STENCIL_WRITEMASK: lambda: np.asarray([self.ops.stencil.writemask]),
            gl.STENCIL_FAIL: lambda: np.asarray([self.ops.stencil.fail]),
            gl.STENCIL_PASS_DEPTH_FAIL: lambda: np.asarray([self.ops.stencil.zfail]),
            gl.STENCIL_PASS_DEPTH_PASS: lambda: np.asarray([self.ops.stencil.zpass]),
            gl.STENCIL_CLEAR_VALUE: lambda: np.asarray([self.ops.clear.stencil]),
            gl.LOGIC_OP_MODE: lambda: np.asarray([self.ops.logic_op.op]),
            gl.POLYGON_OFFSET_FACTOR: lambda: np.asarray([self.polygon_offset.factor]),
            gl.POLYGON_OFFSET_UNITS: lambda: np.asarray([self.polygon_offset.units]),
            gl.POLYGON_MODE: lambda: np.asarray([self.polygon_mode[gl.FRONT],
                                                 self.polygon_mode[gl.BACK]]),
            gl.POINT_SIZE: lambda: np.asarray([self.point_size]),
            gl.LINE_WIDTH: lambda: np.asarray([self.line_width]),
            gl.LINE_STIPPLE_REPEAT: lambda: np.asarray([self.line_stipple[0]]),
            gl.LINE_STIPPLE_PATTERN: lambda: np.asarray([self.line_stipple[1]]),
            gl.EDGE_FLAG: lambda: np.asarray([1.0 if self.edge_flag else 0.0]),
            gl.ALIASED_POINT_SIZE_RANGE: lambda: np.asarray([1.0, self.MAX_POINT_SIZE]),
            gl.ALIASED_LINE_WIDTH_RANGE: lambda: np.asarray([1.0, self.MAX_LINE_WIDTH]),
            gl.MAX_LIGHTS: lambda: np.asarray([_lighting.MAX_LIGHTS]),
            gl.LIGHT_MODEL_AMBIENT: lambda: self._arb_lighting().model_ambient,
            gl.LIGHT_MODEL_LOCAL_VIEWER: lambda: np.asarray([float(
                self._arb_lighting().local_viewer)]),
            gl.LIGHT_MODEL_TWO_SIDE: lambda: np.asarray([float(self._arb_lighting().two_side)]),
            gl.LIGHT_MODEL_COLOR_CONTROL: lambda: np.asarray(
                [self._arb_lighting().color_control]),
            gl.COLOR_MATERIAL_FACE: lambda: np.asarray(
                [self._arb_lighting().color_material_face]),
            gl.COLOR_MATERIAL_PARAMETER: lambda: np.asarray(
                [self._arb_lighting().color_material_mode]),
        }
        f = table.get(pname)
        if f is None and pname in _texgen.ENABLES:
            return np.asarray([1.0 if self._texgen_enabled(pname) else 0.0])
        if f is None and pname in self._caps():
            return np.asarray([1.0 if pname in self.enables else 0.0])
        if f is None:
            v = self._extension_state_value(pname)
            if v is not None:
                return np.asarray(v, np.float64)
        if f is None:
            raise GLError(gl.INVALID_ENUM, f"Get: {_enum_name(pname)} is not a queryable "
                          "state of this emulator")
        return np.asarray(f(), np.float64)

    @_gl_command
    def GetFloatv(self, pname: int) -> np.ndarray:
        """GetFloatv(pname): the state value as float32 (matrices column-major, as GL)."""
        return self._state_value(pname).astype(np.float32)

    GetDoublev = GetFloatv

    @_gl_command
    def GetIntegerv(self, pname: int) -> np.ndarray:
        return np.round(self._state_value(pname)).astype(np.int64)
