"""The framebuffer: color buffers, an optional fixed-point depth buffer and an optional stencil
buffer (GL 1.4 chapter 4).

Storage is row-major with row 0 the bottom row (y = 0), like window coordinates; pixel
``(x, y)`` has the flat index ``y * width + x``.

* ``color="rgba8"``: 8 bits per component, stored as uint8 ``k``; the value is exactly
  ``k / 255`` (GL 1.4 section 2.13.9). Colors are rounded to the nearest 8-bit value on the way
  in and after every blend (FAITHFULNESS 83, 86).
* ``color="float32"``: float32 components for exact paths. It clamps only where GL 1.4 does:
  incoming fragment colors, the blend result, the clear color and the constant colors to
  [0, 1]; it never quantizes.
* ``color="float_nv"``: NV_float_buffer's 32-bit floating-point RGBA buffer (FLOAT_RGBA32_NV):
  fragment colors, the clear color and stored values are never clamped or quantized; the
  alpha test and blending do not apply to it (they are bypassed, as NV_float_buffer has
  them; see docs/ray_casting.md). It is the render target of multi-pass fragment programs.
* auxiliary color buffers (``aux_buffers=n``, GL 1.4 section 4.2.1): ``AUX0 .. AUXn-1`` of the
  same format next to the front buffer, sharing the one depth buffer; :meth:`select` picks
  the buffer draws write (DrawBuffer) and the one ReadPixels / CopyTexSubImage read
  (ReadBuffer).
* depth: unsigned integers of ``depth_bits`` bits (1..32); a window z in [0, 1] is stored as
  ``round(z * (2**depth_bits - 1))`` (section 2.10.1) and compared at that precision
  (FAITHFULNESS 85).
* stencil: unsigned integers of ``stencil_bits`` bits (1..8, 8 like the GeForce3/4's
  depth-stencil format D24S8), uint8 storage; Clear(STENCIL_BUFFER_BIT) writes the clear value
  under StencilMask (section 4.2.3), ReadPixels(STENCIL_INDEX) reads it back.
"""
from __future__ import annotations

import numpy as np

from ..runtime.quantizers import clamp01_f32, quantize_depth, quantize_unorm8

from .state import ClearState, ScissorState

__all__ = ["Framebuffer", "quantize_unorm8", "quantize_depth", "UNORM8_TO_FLOAT", "FRONT",
           "aux_name", "MAX_AUX_BUFFERS"]

#: Names of the color buffers: "FRONT" (the window's, FRONT_LEFT) and "AUX0".."AUX3".
FRONT = "FRONT"
#: AUX_BUFFERS at most (GL 1.4 leaves it to the implementation; 4 like the 2002 pbuffers).
MAX_AUX_BUFFERS = 4


def aux_name(i: int) -> str:
    """The name of auxiliary buffer ``i`` ("AUX0" ...)."""
    return f"AUX{int(i)}"

#: uint8 k -> float32(k / 255), the implied conversion to floating point before blending
#: (section 4.1.7); 0 and 1 are invariant.
UNORM8_TO_FLOAT = (np.arange(256, dtype=np.float64) / 255.0).astype(np.float32)


class Framebuffer:
    """A window-sized color buffer and optional depth buffer.

    Parameters
    ----------
    width, height : int
        Window size in pixels (both >= 1).
    color : {"rgba8", "float32"}
        Color buffer format.
    depth : bool
        Whether there is a depth buffer. Without one the depth test always passes
        (section 4.1.6).
    depth_bits : int
        Depth buffer precision, 1..32 (24 like the 2002 hardware).
    alpha : bool
        Whether the color buffer has an alpha component. Without one, destination alpha reads
        as 1 (section 4.1.7) and alpha writes are dropped.
    aux_buffers : int
        Number of auxiliary color buffers (0 .. MAX_AUX_BUFFERS).
    stencil : bool
        Whether there is a stencil buffer. Without one the stencil test always passes and
        nothing is modified (section 4.1.5).
    stencil_bits : int
        Stencil precision s, 1..8 (8).

    Attributes
    ----------
    color : ndarray (height, width, 4)
        The buffer draws write (the draw buffer): uint8 for "rgba8", float32 otherwise; row 0
        is the bottom row.
    buffers : dict str -> ndarray (height, width, 4)
        Every color buffer by name ("FRONT", "AUX0", ...).
    draw_buffer, read_buffer : str or None
        Names of the selected buffers (None: DrawBuffer(NONE), color writes go nowhere).
    depth : ndarray (height, width) uint32 or None
    stencil : ndarray (height, width) uint8 or None
        Values 0 .. 2^stencil_bits - 1.

    The initial contents are undefined in GL; here they are color 0, the maximum depth and
    stencil 0.
    """

    FORMATS = ("rgba8", "float32", "float_nv")

    def __init__(self, width: int, height: int, color: str = "rgba8", depth: bool = True,
                 depth_bits: int = 24, alpha: bool = True, aux_buffers: int = 0,
                 stencil: bool = False, stencil_bits: int = 8):
        if int(width) < 1 or int(height) < 1:
            raise ValueError(f"Framebuffer: size must be at least 1x1, got {width}x{height}")
        if color not in self.FORMATS:
            raise ValueError(f"Framebuffer: color format must be one of {self.FORMATS}, "
                             f"got {color!r}")
        if not 0 <= int(aux_buffers) <= MAX_AUX_BUFFERS:
            raise ValueError(f"Framebuffer: aux_buffers must be in 0..{MAX_AUX_BUFFERS}, "
                             f"got {aux_buffers}")
        if not 1 <= int(depth_bits) <= 32:
            raise ValueError(f"Framebuffer: depth_bits must be in 1..32, got {depth_bits}")
        if not 1 <= int(stencil_bits) <= 8:
            raise ValueError(f"Framebuffer: stencil_bits must be in 1..8, got {stencil_bits}")
        self.width = int(width)
        self.height = int(height)
        self.format = color
        self.has_alpha = bool(alpha)
        self.depth_bits = int(depth_bits)
        self.depth_max = (1 << self.depth_bits) - 1
        dtype = np.uint8 if color == "rgba8" else np.float32
        self.buffers: dict[str, np.ndarray] = {}
        for name in [FRONT] + [aux_name(i) for i in range(int(aux_buffers))]:
            buf = np.zeros((self.height, self.width, 4), dtype=dtype)
            if not self.has_alpha:
                buf[..., 3] = 255 if color == "rgba8" else 1.0
            self.buffers[name] = buf
        self._discard = None
        self.draw_buffer: str | None = FRONT
        self.read_buffer: str = FRONT
        self.color = self.buffers[FRONT]
        self.depth = (np.full((self.height, self.width), self.depth_max, dtype=np.uint32)
                      if depth else None)
        self.stencil_bits = int(stencil_bits) if stencil else 0
        #: 2^s - 1: the largest stencil value (0 without a stencil buffer).
        self.stencil_max = (1 << self.stencil_bits) - 1
        self.stencil = (np.zeros((self.height, self.width), dtype=np.uint8) if stencil
                        else None)

    @property
    def is_float(self) -> bool:
        """Whether this is an NV_float_buffer (unclamped, no alpha test, no blending)."""
        return self.format == "float_nv"

    # ------------------------------------------------------------------ buffer selection
    def select(self, draw: str | None = ..., read: str | None = None) -> None:
        """Select the draw buffer (DrawBuffer; None = NONE) and/or the read buffer.

        Raises
        ------
        ValueError
            If a named buffer does not exist in this framebuffer.
        """
        if draw is not ...:
            if draw is not None and draw not in self.buffers:
                raise ValueError(f"Framebuffer: no color buffer {draw!r} (has "
                                 f"{', '.join(self.buffers)})")
            self.draw_buffer = draw
            if draw is None:
                # DrawBuffer(NONE): fragments are still processed (depth writes happen), the
                # color goes to a scratch buffer nobody reads.
                if self._discard is None:
                    self._discard = np.zeros_like(self.buffers[FRONT])
                self.color = self._discard
            else:
                self.color = self.buffers[draw]
        if read is not None:
            if read not in self.buffers:
                raise ValueError(f"Framebuffer: no color buffer {read!r} (has "
                                 f"{', '.join(self.buffers)})")
            self.read_buffer = read

    # ------------------------------------------------------------------ conversions
    def encode_color(self, rgba: np.ndarray) -> np.ndarray:
        """Fragment colors (N, 4) float32 to the buffer's storage: clamp to [0, 1], and for
        rgba8 round to 8 bits (float_nv: unchanged). Returns (N, 4) uint8 or float32."""
        rgba = np.asarray(rgba, dtype=np.float32)
        if self.format == "rgba8":
            return quantize_unorm8(rgba)
        if self.format == "float_nv":
            return rgba.copy()
        return clamp01_f32(rgba)

    def decode_color(self, stored: np.ndarray) -> np.ndarray:
        """Stored components to float32 values (k/255 for rgba8)."""
        if self.format == "rgba8":
            return UNORM8_TO_FLOAT[stored]
        return np.asarray(stored, dtype=np.float32).copy()

    def encode_depth(self, z) -> np.ndarray:
        """Window z in [0, 1] to the depth buffer's fixed point (uint32)."""
        return quantize_depth(z, self.depth_bits)

    # ------------------------------------------------------------------ Clear
    def clear(self, color: bool = True, depth: bool = True, clear: ClearState | None = None,
              color_mask=(True, True, True, True), depth_mask: bool = True,
              scissor: ScissorState | None = None, stencil: bool = False,
              stencil_mask: int = 0xFFFFFFFF) -> None:
        """Clear(COLOR_BUFFER_BIT | DEPTH_BUFFER_BIT | STENCIL_BUFFER_BIT) (section 4.2.3).

        The scissor test and the write masks (ColorMask, DepthMask, StencilMask) apply;
        dithering is off.

        Parameters
        ----------
        color, depth, stencil : bool
            Which buffers the mask names (a buffer that does not exist is left alone).
        clear : ClearState
            ClearColor / ClearDepth / ClearStencil values (initial (0, 0, 0, 0), 1 and 0).
        stencil_mask : int
            StencilMask: only its set bits (of the low stencil_bits) are written.
        """
        clear = clear if clear is not None else ClearState()
        ys, xs = self._scissor_slices(scissor)
        if color:
            raw = clear.unclamped_color if self.is_float and clear.unclamped_color is not None \
                else clear.color
            cc = np.asarray([raw], dtype=np.float32)
            value = self.encode_color(cc)[0]
            for ch in range(4):
                if color_mask[ch] and (ch < 3 or self.has_alpha):
                    self.color[ys, xs, ch] = value[ch]
        if depth and depth_mask and self.depth is not None:
            self.depth[ys, xs] = self.encode_depth(np.float32(clear.depth))
        if stencil and self.stencil is not None:
            # ClearStencil: the value is masked to s bits (section 4.2.3); the write mask
            # keeps the bits it does not name.
            value = int(clear.stencil) & self.stencil_max
            wm = int(stencil_mask) & self.stencil_max
            if wm:
                old = self.stencil[ys, xs]
                self.stencil[ys, xs] = (old & np.uint8(~wm & 0xFF)) | np.uint8(value & wm)

    def _scissor_slices(self, scissor: ScissorState | None):
        if scissor is None or not scissor.enabled or scissor.box is None:
            return slice(0, self.height), slice(0, self.width)
        x, y, w, h = (int(v) for v in scissor.box)
        x0, y0 = max(x, 0), max(y, 0)
        x1, y1 = min(x + w, self.width), min(y + h, self.height)
        if x1 <= x0 or y1 <= y0:
            return slice(0, 0), slice(0, 0)
        return slice(y0, y1), slice(x0, x1)

    # ------------------------------------------------------------------ readback
    def read_pixels(self, x: int = 0, y: int = 0, width: int | None = None,
                    height: int | None = None, dtype="float32") -> np.ndarray:
        """ReadPixels(x, y, w, h, RGBA, type): (h, w, 4), row 0 the bottom row.

        ``dtype="float32"`` gives the values (k/255 for rgba8); ``"uint8"`` gives the 8-bit
        values (for float32 buffers: rounded to nearest, like ReadPixels UNSIGNED_BYTE).
        Pixels outside the window are not returned (the region is clipped to the window).
        """
        ys, xs = self._region(x, y, width, height)
        block = self.buffers[self.read_buffer][ys, xs]
        if dtype in ("float32", np.float32):
            return self.decode_color(block)
        if dtype in ("uint8", np.uint8):
            return block.copy() if self.format == "rgba8" else quantize_unorm8(block)
        raise ValueError(f"read_pixels: dtype must be 'float32' or 'uint8', got {dtype!r}")

    def read_depth(self, x: int = 0, y: int = 0, width: int | None = None,
                   height: int | None = None, raw: bool = False) -> np.ndarray:
        """ReadPixels(DEPTH_COMPONENT): (h, w) float64 values k / (2^bits - 1), or the raw
        uint32 fixed-point values; row 0 the bottom row."""
        if self.depth is None:
            raise ValueError("read_depth: this framebuffer has no depth buffer")
        ys, xs = self._region(x, y, width, height)
        block = self.depth[ys, xs]
        return block.copy() if raw else block.astype(np.float64) / float(self.depth_max)

    def read_stencil(self, x: int = 0, y: int = 0, width: int | None = None,
                     height: int | None = None) -> np.ndarray:
        """ReadPixels(STENCIL_INDEX): (h, w) uint8 stencil values, row 0 the bottom row."""
        if self.stencil is None:
            raise ValueError("read_stencil: this framebuffer has no stencil buffer")
        ys, xs = self._region(x, y, width, height)
        return self.stencil[ys, xs].copy()

    def image(self, dtype="float32") -> np.ndarray:
        """The whole color buffer as an image, (height, width, 4), row 0 the TOP row."""
        return np.ascontiguousarray(self.read_pixels(dtype=dtype)[::-1])

    def _region(self, x, y, width, height):
        width = self.width - x if width is None else width
        height = self.height - y if height is None else height
        if width < 0 or height < 0:
            raise ValueError(f"ReadPixels: negative size {width}x{height}")
        return (slice(max(y, 0), max(min(y + height, self.height), 0)),
                slice(max(x, 0), max(min(x + width, self.width), 0)))

    def __repr__(self) -> str:
        d = f"depth{self.depth_bits}" if self.depth is not None else "no depth"
        if self.stencil is not None:
            d += f", stencil{self.stencil_bits}"
        return f"Framebuffer({self.width}x{self.height}, {self.format}, {d})"
