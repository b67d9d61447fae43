"""The texture-environment, texture and fog queries of GL 1.4 beside the fragment extensions.

``TexEnv[f|i|fv|iv]``, ``TexParameter*`` and ``Fog[f|i|fv|iv]`` are the context's; this mixin
adds the queries: ``GetTexEnvfv`` / ``GetTexEnviv`` (GL 1.4 6.1.3) for TEXTURE_ENV and
TEXTURE_SHADER_NV, ``GetTexParameterfv`` / ``iv`` (with NV_texture_shader's
TEXTURE_BORDER_VALUES_NV), ``GetTexLevelParameterfv`` / ``iv`` (with the HI, LO, DS, DT and
MAG sizes), ``GetBooleanv``, the FOG_* values of ``GetFloatv`` / ``GetIntegerv`` (Table 6.9)
and NV_texture_shader's pixel-transfer scales and biases (PixelTransfer is not emulated, so
they keep their initial values).

Integer queries of floating-point state round to the nearest integer, colours map [-1, 1]
linearly onto the integer range (GL 1.4 6.1.2).
"""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import enum_name, gl_command

__all__ = ["TexEnvCommands"]

def _color_to_int(c: float) -> int:
    # the inverse of Table 2.6's signed integer conversion: 1.0 -> 2^31 - 1, -1.0 -> -2^31
    return int(np.floor((float(c) * 4294967295.0 - 1.0) / 2.0 + 0.5))


def _as_int(values, color: bool) -> np.ndarray:
    if color:
        return np.asarray([_color_to_int(v) for v in values], np.int64)
    return np.asarray([int(np.floor(float(v) + 0.5)) for v in values], np.int64)


class TexEnvCommands:
    """GetTexEnv*, GetBooleanv and the fog queries; mixed into :class:`gpuemu.Context`."""

    def _texenv_values(self, target, pname) -> list:
        if target == gl.TEXTURE_SHADER_NV:
            return self._texture_shader_get(pname)
        if target != gl.TEXTURE_ENV:
            raise GLError(gl.INVALID_ENUM, f"GetTexEnv: target {enum_name(target)}")
        self._fixed_unit("GetTexEnv")
        u = self.tex_units[self.active_texture]
        table = {gl.TEXTURE_ENV_MODE: [u.mode], gl.TEXTURE_ENV_COLOR: list(u.env_color),
                 gl.COMBINE_RGB: [u.combine_rgb], gl.COMBINE_ALPHA: [u.combine_alpha],
                 gl.RGB_SCALE: [u.rgb_scale], gl.ALPHA_SCALE: [u.alpha_scale]}
        for n in range(3):
            table[gl.SOURCE0_RGB + n] = [u.source_rgb[n]]
            table[gl.SOURCE0_ALPHA + n] = [u.source_alpha[n]]
            table[gl.OPERAND0_RGB + n] = [u.operand_rgb[n]]
            table[gl.OPERAND0_ALPHA + n] = [u.operand_alpha[n]]
        if pname not in table:
            raise GLError(gl.INVALID_ENUM, f"GetTexEnv(TEXTURE_ENV): pname {enum_name(pname)}")
        return table[pname]

    @gl_command
    def GetTexEnvfv(self, target: int, pname: int) -> np.ndarray:
        """GetTexEnvfv(target, pname) of the active texture unit (float32 array)."""
        return np.asarray(self._texenv_values(target, pname), np.float32)

    @gl_command
    def GetTexEnviv(self, target: int, pname: int) -> np.ndarray:
        """GetTexEnviv(target, pname) of the active texture unit (int64 array)."""
        vals = self._texenv_values(target, pname)
        return _as_int(vals, target == gl.TEXTURE_ENV and pname == gl.TEXTURE_ENV_COLOR)

    _TEX_TARGETS = (gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_3D, gl.TEXTURE_CUBE_MAP,
                    gl.TEXTURE_RECTANGLE_NV)

    def _query_texture(self, target, what: str, allowed):
        if target not in allowed:
            raise GLError(gl.INVALID_ENUM, f"{what}: target {enum_name(target)}")
        tgt = gl.TEXTURE_CUBE_MAP if gl.TEXTURE_CUBE_MAP_POSITIVE_X <= target <= \
            gl.TEXTURE_CUBE_MAP_NEGATIVE_Z else target
        return self.bound_texture(self.active_texture, tgt)

    def _tex_parameter(self, target, pname) -> list:
        t = self._query_texture(target, "GetTexParameter", self._TEX_TARGETS)
        v = t.get_tex_parameter(pname)
        return list(np.ravel(v))

    @gl_command
    def GetTexParameterfv(self, target: int, pname: int) -> np.ndarray:
        return np.asarray(self._tex_parameter(target, pname), np.float32)

    @gl_command
    def GetTexParameteriv(self, target: int, pname: int) -> np.ndarray:
        color = pname in (gl.TEXTURE_BORDER_COLOR, gl.TEXTURE_BORDER_VALUES_NV)
        return _as_int(self._tex_parameter(target, pname), color)

    def _tex_level_parameter(self, target, level, pname) -> int:
        faces = tuple(range(gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z + 1))
        t = self._query_texture(target, "GetTexLevelParameter",
                                (gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_3D,
                                 gl.TEXTURE_RECTANGLE_NV, *faces))
        return t.get_tex_level_parameter(target, int(level), pname)

    @gl_command
    def GetTexLevelParameterfv(self, target: int, level: int, pname: int) -> np.ndarray:
        return np.asarray([self._tex_level_parameter(target, level, pname)], np.float32)

    @gl_command
    def GetTexLevelParameteriv(self, target: int, level: int, pname: int) -> np.ndarray:
        return np.asarray([self._tex_level_parameter(target, level, pname)], np.int64)

    @gl_command
    def GetBooleanv(self, pname: int) -> np.ndarray:
        """GetBooleanv(pname): the state value as booleans (non-zero is TRUE)."""
        return self._state_value(pname) != 0

    def _texenv_state_value(self, pname):
        """The fog state of GL 1.4 Table 6.9 (beside FOG, a capability), or None."""
        f = self.fog
        table = {gl.FOG_COLOR: lambda: list(f.color), gl.FOG_DENSITY: lambda: [f.density],
                 gl.FOG_START: lambda: [f.start], gl.FOG_END: lambda: [f.end],
                 gl.FOG_MODE: lambda: [f.mode],
                 gl.FOG_COORDINATE_SOURCE: lambda: [f.coord_source],
                 gl.FOG_DISTANCE_MODE_NV: lambda: [f.distance_mode]}
        g = table.get(pname)
        if g is not None:
            return g()
        if pname in _PIXEL_SCALES:
            return [1.0]
        if pname in _PIXEL_BIASES:
            return [0.0]
        return None


# NV_texture_shader's pixel transfer state (Table 6.TextureShaders), at its initial values
_PIXEL_SCALES = (gl.HI_SCALE_NV, gl.LO_SCALE_NV, gl.DS_SCALE_NV, gl.DT_SCALE_NV,
                 gl.MAGNITUDE_SCALE_NV, gl.VIBRANCE_SCALE_NV)
_PIXEL_BIASES = (gl.HI_BIAS_NV, gl.LO_BIAS_NV, gl.DS_BIAS_NV, gl.DT_BIAS_NV,
                 gl.MAGNITUDE_BIAS_NV, gl.VIBRANCE_BIAS_NV)
