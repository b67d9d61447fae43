"""Coordinate transformations (GL 1.4 2.10-2.11: Viewport, DepthRange, the matrix stacks,
ActiveTexture), texture coordinate generation (2.10.4: TexGen) and ShadeModel (2.13.7): a
mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ..pipeline import texgen as _texgen
from ..pipeline.limits import MAX_TEXTURE_IMAGE_UNITS, MAX_TEXTURE_UNITS
from ..pipeline.transform import frustum, ortho, rotate, scale, translate
from ._common import any_enum_name as _enum_name, gl_command as _gl_command


class CoordinateTransformCommands:
    """Viewport, matrices, texture coordinate generation."""

    def _texgen_enabled(self, cap: int) -> bool:
        u = min(self.active_texture, MAX_TEXTURE_UNITS - 1)
        return self.texgen[u].enabled[_texgen.ENABLES.index(cap)]

    # ================================================================== texture coordinate
    # generation (2.10.4); the lighting commands come from pipeline.lighting.LightingCommands
    def _texgen_call(self, coord, pname, vals, what: str) -> None:
        self._fixed_unit(what)
        _texgen.texgen_command(self.texgen[self.active_texture], coord, pname, vals,
                               self.matrices.modelview.top)

    @_gl_command
    def TexGeni(self, coord: int, pname: int, param) -> None:
        """TexGeni(coord, TEXTURE_GEN_MODE, mode) for the active texture unit."""
        if pname != gl.TEXTURE_GEN_MODE:
            raise GLError(gl.INVALID_ENUM, f"TexGeni: {_enum_name(pname)} needs TexGenfv")
        self._texgen_call(coord, pname, [param], "TexGen")

    TexGenf = TexGend = TexGeni

    @_gl_command
    def TexGenfv(self, coord: int, pname: int, params) -> None:
        """TexGenfv(coord, pname, params): TEXTURE_GEN_MODE, OBJECT_PLANE or EYE_PLANE (the
        eye plane is multiplied by the inverse of the current modelview matrix now)."""
        self._texgen_call(coord, pname, params, "TexGen")

    TexGeniv = TexGendv = TexGenfv

    @_gl_command
    def GetTexGenfv(self, coord: int, pname: int) -> np.ndarray:
        """GetTexGenfv(coord, pname) of the active texture unit (eye plane: as stored)."""
        self._fixed_unit("GetTexGen")
        return _texgen.get_texgen(self.texgen[self.active_texture], coord,
                                  pname).astype(np.float32)

    @_gl_command
    def GetTexGeniv(self, coord: int, pname: int) -> np.ndarray:
        self._fixed_unit("GetTexGen")
        return np.round(_texgen.get_texgen(self.texgen[self.active_texture], coord,
                                           pname)).astype(np.int64)

    @_gl_command
    def GetTexGendv(self, coord: int, pname: int) -> np.ndarray:
        self._fixed_unit("GetTexGen")
        return _texgen.get_texgen(self.texgen[self.active_texture], coord, pname)

    # ================================================================== geometry state
    @_gl_command
    def Viewport(self, x: int, y: int, width: int, height: int) -> None:
        """Viewport (§2.10.1); width/height clamped to the maximum (4096 here)."""
        if width < 0 or height < 0:
            raise GLError(gl.INVALID_VALUE, "Viewport: negative width or height")
        self.viewport = (int(x), int(y), min(int(width), 4096), min(int(height), 4096))

    @_gl_command
    def DepthRange(self, near, far) -> None:
        """DepthRange: both values clamped to [0, 1] (§2.10.1)."""
        c = lambda v: min(max(float(v), 0.0), 1.0)  # noqa: E731
        self.depth_range = (c(near), c(far))

    @_gl_command
    def ShadeModel(self, mode: int) -> None:
        if mode not in (gl.FLAT, gl.SMOOTH):
            raise GLError(gl.INVALID_ENUM, f"ShadeModel: {_enum_name(mode)}")
        self.shade_model = mode

    # ================================================================== matrices
    def _stack(self):
        if self.matrix_mode == gl.TEXTURE:
            self._fixed_unit("a texture matrix command")
        return self.matrices.stack(self.matrix_mode, self.active_texture)

    @_gl_command
    def MatrixMode(self, mode: int) -> None:
        if mode == gl.TEXTURE:
            self._fixed_unit("MatrixMode(TEXTURE)")
        self.matrices.stack(mode, self.active_texture)  # validates
        self.matrix_mode = mode

    def _changed(self) -> None:
        self._refresh_tracking()

    @_gl_command
    def LoadIdentity(self) -> None:
        self._stack().load(np.eye(4))
        self._changed()

    @_gl_command
    def LoadMatrixf(self, m) -> None:
        """LoadMatrix: 16 values in GL's column-major order."""
        a = np.asarray(m, np.float64).reshape(-1)
        if a.size != 16:
            raise GLError(gl.INVALID_VALUE, f"LoadMatrix needs 16 values, got {a.size}")
        self._stack().load(a.reshape(4, 4).T)
        self._changed()

    LoadMatrixd = LoadMatrixf

    @_gl_command
    def MultMatrixf(self, m) -> None:
        a = np.asarray(m, np.float64).reshape(-1)
        if a.size != 16:
            raise GLError(gl.INVALID_VALUE, f"MultMatrix needs 16 values, got {a.size}")
        self._stack().mult(a.reshape(4, 4).T)
        self._changed()

    MultMatrixd = MultMatrixf

    @_gl_command
    def LoadTransposeMatrixf(self, m) -> None:
        a = np.asarray(m, np.float64).reshape(-1)
        if a.size != 16:
            raise GLError(gl.INVALID_VALUE, f"LoadTransposeMatrix needs 16 values, got {a.size}")
        self._stack().load(a.reshape(4, 4))
        self._changed()

    @_gl_command
    def Ortho(self, l, r, b, t, n, f) -> None:
        self._stack().mult(ortho(l, r, b, t, n, f))
        self._changed()

    @_gl_command
    def Frustum(self, l, r, b, t, n, f) -> None:
        self._stack().mult(frustum(l, r, b, t, n, f))
        self._changed()

    @_gl_command
    def Translatef(self, x, y, z) -> None:
        self._stack().mult(translate(x, y, z))
        self._changed()

    Translated = Translatef

    @_gl_command
    def Scalef(self, x, y, z) -> None:
        self._stack().mult(scale(x, y, z))
        self._changed()

    Scaled = Scalef

    @_gl_command
    def Rotatef(self, angle, x, y, z) -> None:
        self._stack().mult(rotate(angle, x, y, z))
        self._changed()

    Rotated = Rotatef

    @_gl_command
    def PushMatrix(self) -> None:
        self._stack().push()

    @_gl_command
    def PopMatrix(self) -> None:
        self._stack().pop()
        self._changed()

    # ================================================================== multitexture
    @_gl_command
    def ActiveTexture(self, texture: int) -> None:
        """ActiveTexture: units 0..MAX_TEXTURE_IMAGE_UNITS-1 (ARB_fragment_program); the
        fixed-function texture state exists only on the first MAX_TEXTURE_UNITS."""
        if not gl.TEXTURE0 <= texture < gl.TEXTURE0 + MAX_TEXTURE_IMAGE_UNITS:
            raise GLError(gl.INVALID_ENUM, f"ActiveTexture: {_enum_name(texture)}")
        self.active_texture = texture - gl.TEXTURE0

    def _fixed_unit(self, what: str) -> None:
        """ARB_fragment_program: fixed-function texture state of a unit at or above
        MAX_TEXTURE_UNITS is INVALID_OPERATION."""
        if self.active_texture >= MAX_TEXTURE_UNITS:
            raise GLError(gl.INVALID_OPERATION, f"{what} on texture unit "
                          f"{self.active_texture}: only units 0..{MAX_TEXTURE_UNITS - 1} have "
                          "fixed-function texture state")

    ActiveTextureARB = ActiveTexture
