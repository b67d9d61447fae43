"""The texture-environment and fog queries of GL 1.4 beside the fragment extensions.

``TexEnv[f|i|fv|iv]`` and ``Fog[f|i|fv|iv]`` are the context's; this mixin adds the queries:
``GetTexEnvfv`` / ``GetTexEnviv`` (GL 1.4 6.1.3) for TEXTURE_ENV and TEXTURE_SHADER_NV,
``GetBooleanv``, and the FOG_* values of ``GetFloatv`` / ``GetIntegerv`` (Table 6.9).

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
        return None if g is None else g()
