"""Per-fragment operations and the framebuffer (GL 1.4 chapter 4: the tests, blending,
logic op, masks, Clear, DrawBuffer / ReadBuffer, ReadPixels, Finish): a mixin of
:class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import any_enum_name as _enum_name, gl_command as _gl_command


class PerFragmentCommands:
    """Chapter 4: per-fragment state, buffers, Clear, ReadPixels."""

    # ================================================================== per-fragment state
    _COMPARE = (gl.NEVER, gl.LESS, gl.EQUAL, gl.LEQUAL, gl.GREATER, gl.NOTEQUAL, gl.GEQUAL,
                gl.ALWAYS)

    @_gl_command
    def BlendFunc(self, sfactor: int, dfactor: int) -> None:
        self._state_call(lambda: self.ops.blend.set_func(sfactor, dfactor), "BlendFunc")

    @_gl_command
    def BlendFuncSeparate(self, src_rgb: int, dst_rgb: int, src_alpha: int, dst_alpha: int):
        self._state_call(lambda: self.ops.blend.set_func_separate(src_rgb, dst_rgb, src_alpha,
                                                                  dst_alpha), "BlendFuncSeparate")

    @_gl_command
    def BlendEquation(self, mode: int) -> None:
        from ..pipeline.state import BLEND_EQUATIONS
        if mode not in BLEND_EQUATIONS:
            raise GLError(gl.INVALID_ENUM, f"BlendEquation: {_enum_name(mode)}")
        self.ops.blend.equation = mode

    BlendEquationEXT = BlendEquation

    @_gl_command
    def BlendColor(self, r, g, b, a) -> None:
        self.ops.blend.set_color(r, g, b, a)

    @_gl_command
    def DepthFunc(self, func: int) -> None:
        if func not in self._COMPARE:
            raise GLError(gl.INVALID_ENUM, f"DepthFunc: {_enum_name(func)}")
        self.ops.depth.func = func

    @_gl_command
    def DepthMask(self, flag) -> None:
        self.ops.depth.mask = bool(flag)

    @_gl_command
    def ColorMask(self, r, g, b, a) -> None:
        self.ops.color_mask = (bool(r), bool(g), bool(b), bool(a))

    @_gl_command
    def AlphaFunc(self, func: int, ref: float) -> None:
        if func not in self._COMPARE:
            raise GLError(gl.INVALID_ENUM, f"AlphaFunc: {_enum_name(func)}")
        self.ops.alpha_test.set_func(func, ref)

    @_gl_command
    def Scissor(self, x: int, y: int, width: int, height: int) -> None:
        if width < 0 or height < 0:
            raise GLError(gl.INVALID_VALUE, "Scissor: negative width or height")
        self.ops.scissor.box = (int(x), int(y), int(width), int(height))

    @_gl_command
    def ClearColor(self, r, g, b, a) -> None:
        self.ops.clear.set_color(r, g, b, a)

    @_gl_command
    def ClearDepth(self, depth) -> None:
        self.ops.clear.set_depth(depth)

    @_gl_command
    def ClearStencil(self, s) -> None:
        """ClearStencil(s): masked to the stencil buffer's bits when it is used (§4.2.3)."""
        self.ops.clear.stencil = int(s)

    @_gl_command
    def StencilFunc(self, func: int, ref, mask) -> None:
        """StencilFunc(func, ref, mask) (§4.1.5)."""
        if func not in self._COMPARE:
            raise GLError(gl.INVALID_ENUM, f"StencilFunc: {_enum_name(func)}")
        self.ops.stencil.set_func(func, int(ref), int(mask))

    @_gl_command
    def StencilOp(self, fail: int, zfail: int, zpass: int) -> None:
        """StencilOp(sfail, dpfail, dppass); INCR_WRAP / DECR_WRAP of EXT_stencil_wrap."""
        self._state_call(lambda: self.ops.stencil.set_op(fail, zfail, zpass), "StencilOp")

    @_gl_command
    def StencilMask(self, mask) -> None:
        """StencilMask(mask) (§4.2.2): the bits of the stencil buffer that writes change."""
        self.ops.stencil.writemask = int(mask) & 0xFFFFFFFF

    @_gl_command
    def LogicOp(self, opcode: int) -> None:
        """LogicOp(opcode) (§4.1.10, Table 4.2)."""
        from ..pipeline.state import LOGIC_OPS
        if opcode not in LOGIC_OPS:
            raise GLError(gl.INVALID_ENUM, f"LogicOp: {_enum_name(opcode)}")
        self.ops.logic_op.op = opcode

    @_gl_command
    def Clear(self, mask: int) -> None:
        allowed = gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT | \
            gl.ACCUM_BUFFER_BIT
        if mask & ~allowed:
            raise GLError(gl.INVALID_VALUE, f"Clear: unknown bits in mask {mask:#x}")
        self.framebuffer.clear(color=bool(mask & gl.COLOR_BUFFER_BIT),
                               depth=bool(mask & gl.DEPTH_BUFFER_BIT)
                               and self.framebuffer.depth is not None,
                               clear=self.ops.clear, color_mask=self.ops.color_mask,
                               depth_mask=self.ops.depth.mask,
                               scissor=self.ops.scissor if self.ops.scissor.enabled else None,
                               stencil=bool(mask & gl.STENCIL_BUFFER_BIT),
                               stencil_mask=self.ops.stencil.writemask)

    def _state_call(self, fn, what: str) -> None:
        try:
            fn()
        except ValueError as e:
            raise GLError(gl.INVALID_ENUM, f"{what}: {e}") from None

    # ================================================================== color buffers
    def _buffer_name(self, mode: int, what: str, reading: bool) -> str | None:
        """DrawBuffer / ReadBuffer argument to a framebuffer buffer name (GL 1.4 4.2.1,
        4.3.2). The context is single-buffered and monoscopic: FRONT, LEFT, FRONT_LEFT and
        FRONT_AND_BACK name the front buffer; BACK and RIGHT buffers do not exist."""
        from ..pipeline.framebuffer import FRONT, aux_name

        if mode == gl.NONE and not reading:
            return None
        if mode in (gl.FRONT, gl.LEFT, gl.FRONT_LEFT) or (mode == gl.FRONT_AND_BACK
                                                           and not reading):
            return FRONT
        if gl.AUX0 <= mode <= gl.AUX3:
            name = aux_name(mode - gl.AUX0)
            if name not in self.framebuffer.buffers:
                raise GLError(gl.INVALID_OPERATION, f"{what}: {_enum_name(mode)} does not "
                              f"exist (AUX_BUFFERS is {len(self.framebuffer.buffers) - 1})")
            return name
        if mode in (gl.BACK, gl.RIGHT, gl.FRONT_RIGHT, gl.BACK_LEFT, gl.BACK_RIGHT):
            raise GLError(gl.INVALID_OPERATION, f"{what}: {_enum_name(mode)} does not exist "
                          "(the context is single-buffered and monoscopic)")
        raise GLError(gl.INVALID_ENUM, f"{what}: {_enum_name(mode)}")

    @_gl_command
    def DrawBuffer(self, mode: int) -> None:
        """DrawBuffer (4.2.1): the color buffer draws and Clear write (NONE: none)."""
        self.framebuffer.select(draw=self._buffer_name(mode, "DrawBuffer", False))
        self._draw_buffer_enum = int(mode)

    @_gl_command
    def ReadBuffer(self, mode: int) -> None:
        """ReadBuffer (4.3.2): the color buffer ReadPixels and CopyTex*Image read."""
        self.framebuffer.select(read=self._buffer_name(mode, "ReadBuffer", True))
        self._read_buffer_enum = int(mode)

    # ================================================================== copy to texture
    def _read_block(self, x: int, y: int, width: int, height: int, what: str) -> np.ndarray:
        """(height, width, 4) float32 values of the read buffer; pixels outside the window
        are undefined in GL (4.3.2) and read as 0 here."""
        if width < 0 or height < 0:
            raise GLError(gl.INVALID_VALUE, f"{what}: negative width or height")
        fb = self.framebuffer
        out = np.zeros((int(height), int(width), 4), np.float32)
        x0, y0 = max(int(x), 0), max(int(y), 0)
        x1, y1 = min(int(x) + int(width), fb.width), min(int(y) + int(height), fb.height)
        if x1 > x0 and y1 > y0:
            out[y0 - y:y1 - y, x0 - x:x1 - x] = fb.read_pixels(x0, y0, x1 - x0, y1 - y0)
        return out

    # ================================================================== readback
    @_gl_command
    def ReadPixels(self, x, y, width, height, format, type) -> np.ndarray:
        """ReadPixels: (height, width, c) rows bottom to top, as GL returns them."""
        if width < 0 or height < 0:
            raise GLError(gl.INVALID_VALUE, "ReadPixels: negative size")
        if type not in (gl.FLOAT, gl.UNSIGNED_BYTE):
            raise GLError(gl.INVALID_ENUM, f"ReadPixels: type {_enum_name(type)}")
        if format == gl.STENCIL_INDEX:
            if self.framebuffer.stencil is None:
                raise GLError(gl.INVALID_OPERATION, "ReadPixels: no stencil buffer")
            v = self.framebuffer.read_stencil(x, y, width, height)
            # Index values go through as integers (§4.3.2 with the default pixel-transfer
            # state); FLOAT gives the index value itself.
            return v.astype(np.float32) if type == gl.FLOAT else v
        if format == gl.DEPTH_COMPONENT:
            if self.framebuffer.depth is None:
                raise GLError(gl.INVALID_OPERATION, "ReadPixels: no depth buffer")
            d = self.framebuffer.read_depth(x, y, width, height)
            return d.astype(np.float32) if type == gl.FLOAT else \
                np.floor(d * 255.0 + 0.5).astype(np.uint8)
        chans = {gl.RGBA: [0, 1, 2, 3], gl.RGB: [0, 1, 2], gl.RED: [0], gl.GREEN: [1],
                 gl.BLUE: [2], gl.ALPHA: [3]}
        if format not in chans:
            raise GLError(gl.INVALID_ENUM, f"ReadPixels: format {_enum_name(format)}")
        px = self.framebuffer.read_pixels(x, y, width, height,
                                          dtype="float32" if type == gl.FLOAT else "uint8")
        return np.ascontiguousarray(px[..., chans[format]])

    @_gl_command
    def Finish(self) -> None:
        """Every command has completed when it returns; nothing to wait for."""

    Flush = Finish
