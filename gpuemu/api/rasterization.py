"""Rasterization state of points, lines and polygons (GL 1.4 3.3-3.6: PointSize,
PointParameter, LineWidth, LineStipple, CullFace, FrontFace, PolygonMode, PolygonOffset,
PolygonStipple): a mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import any_enum_name as _enum_name, gl_command as _gl_command


class RasterizationCommands:
    """Points, lines and polygons (3.3-3.6)."""

    @_gl_command
    def PolygonOffset(self, factor, units) -> None:
        """PolygonOffset(factor, units) (§3.5.5)."""
        self.polygon_offset.factor = float(np.float32(factor))
        self.polygon_offset.units = float(np.float32(units))

    @_gl_command
    def PolygonStipple(self, pattern) -> None:
        """PolygonStipple(pattern) (§3.5.2): 32 x 32 bits, unpacked like a bitmap with the
        initial unpack state (rows of 4 bytes bottom to top, most significant bit first)."""
        b = np.ascontiguousarray(pattern).reshape(-1).view(np.uint8)
        if b.size < 128:
            raise GLError(gl.INVALID_VALUE, f"PolygonStipple: 128 bytes needed, got {b.size}")
        self.polygon_stipple = np.unpackbits(b[:128].reshape(32, 4), axis=1).astype(bool)

    @_gl_command
    def GetPolygonStipple(self) -> np.ndarray:
        """The stipple packed back into 128 bytes (uint8), as PolygonStipple took it."""
        return np.packbits(self.polygon_stipple, axis=1).reshape(-1)

    @_gl_command
    def PolygonMode(self, face: int, mode: int) -> None:
        """PolygonMode(face, mode) (§3.5.4)."""
        if face not in (gl.FRONT, gl.BACK, gl.FRONT_AND_BACK):
            raise GLError(gl.INVALID_ENUM, f"PolygonMode: face {_enum_name(face)}")
        if mode not in (gl.POINT, gl.LINE, gl.FILL):
            raise GLError(gl.INVALID_ENUM, f"PolygonMode: mode {_enum_name(mode)}")
        for f in ((gl.FRONT, gl.BACK) if face == gl.FRONT_AND_BACK else (face,)):
            self.polygon_mode[f] = mode

    #: ALIASED_POINT_SIZE_RANGE and ALIASED_LINE_WIDTH_RANGE (implementation dependent;
    #: 64 and 10 like the GeForce3/4 drivers of 2002).
    MAX_POINT_SIZE = 64.0
    MAX_LINE_WIDTH = 10.0

    @_gl_command
    def PointSize(self, size) -> None:
        """PointSize(size) (§3.3); size <= 0 is INVALID_VALUE."""
        if not float(size) > 0.0:
            raise GLError(gl.INVALID_VALUE, f"PointSize: {size} is not positive")
        self.point_size = float(np.float32(size))

    @_gl_command
    def PointParameterfv(self, pname: int, params) -> None:
        """PointParameter (§3.3): POINT_SIZE_MIN, POINT_SIZE_MAX, POINT_FADE_THRESHOLD_SIZE
        (negative values are INVALID_VALUE) and POINT_DISTANCE_ATTENUATION (a, b, c)."""
        v = [float(np.float32(x)) for x in np.ravel(np.asarray(params, np.float64))]
        if pname == gl.POINT_DISTANCE_ATTENUATION:
            if len(v) != 3:
                raise GLError(gl.INVALID_VALUE, "PointParameter: POINT_DISTANCE_ATTENUATION "
                              "takes three coefficients")
            self.point_attenuation = tuple(v)
            return
        if pname not in (gl.POINT_SIZE_MIN, gl.POINT_SIZE_MAX, gl.POINT_FADE_THRESHOLD_SIZE):
            raise GLError(gl.INVALID_ENUM, f"PointParameter: {_enum_name(pname)}")
        if len(v) != 1:
            raise GLError(gl.INVALID_VALUE, "PointParameter: one value expected")
        if v[0] < 0:
            raise GLError(gl.INVALID_VALUE, f"PointParameter {_enum_name(pname)}: {v[0]} < 0")
        if pname == gl.POINT_SIZE_MIN:
            self.point_size_min = v[0]
        elif pname == gl.POINT_SIZE_MAX:
            self.point_size_max = v[0]
        else:
            self.point_fade_threshold = v[0]

    @_gl_command
    def PointParameterf(self, pname: int, param) -> None:
        self.PointParameterfv.__wrapped__(self, pname, [param])

    PointParameteri = PointParameterf
    PointParameteriv = PointParameterfv

    @_gl_command
    def LineWidth(self, width) -> None:
        """LineWidth(width) (§3.4); width <= 0 is INVALID_VALUE."""
        if not float(width) > 0.0:
            raise GLError(gl.INVALID_VALUE, f"LineWidth: {width} is not positive")
        self.line_width = float(np.float32(width))

    @_gl_command
    def LineStipple(self, factor, pattern) -> None:
        """LineStipple(factor, pattern) (§3.4.2): factor clamped to [1, 256], the low 16
        bits of pattern."""
        self.line_stipple = (min(max(int(factor), 1), 256), int(pattern) & 0xFFFF)

    @_gl_command
    def CullFace(self, mode: int) -> None:
        if mode not in (gl.FRONT, gl.BACK, gl.FRONT_AND_BACK):
            raise GLError(gl.INVALID_ENUM, f"CullFace: {_enum_name(mode)}")
        self.cull_face = mode

    @_gl_command
    def FrontFace(self, mode: int) -> None:
        if mode not in (gl.CW, gl.CCW):
            raise GLError(gl.INVALID_ENUM, f"FrontFace: {_enum_name(mode)}")
        self.front_face = mode
