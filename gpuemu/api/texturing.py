"""Texturing (GL 1.4 3.8: texture objects, images, parameters, CopyTex*Image), the texture
environments (3.8.13) and fog (3.10): a mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import any_enum_name as _enum_name, gl_command as _gl_command

_TEX_TARGETS = (gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_3D, gl.TEXTURE_CUBE_MAP,
                gl.TEXTURE_RECTANGLE_NV)


class TexturingCommands:
    """Textures, TexEnv and Fog (3.8-3.10)."""

    # ================================================================== texenv and fog
    @_gl_command
    def TexEnvf(self, target: int, pname: int, param) -> None:
        self._texenv(target, pname, [param])

    TexEnvi = TexEnvf

    @_gl_command
    def TexEnvfv(self, target: int, pname: int, params) -> None:
        self._texenv(target, pname, list(np.ravel(params)))

    TexEnviv = TexEnvfv

    _TEXENV_PNAMES = {
        gl.TEXTURE_ENV_MODE: "mode", gl.COMBINE_RGB: "combine_rgb",
        gl.COMBINE_ALPHA: "combine_alpha", gl.RGB_SCALE: "rgb_scale",
        gl.ALPHA_SCALE: "alpha_scale",
    }

    def add_texenv_target(self, target: int, handler) -> None:
        """Route TexEnv calls for another target (e.g. ``gl.TEXTURE_SHADER_NV``) to
        ``handler(unit, pname, values)``, where values is a list of numbers; the handler
        raises GLError for bad arguments (the context records it). For the fragment-shading
        packages that keep their own per-unit state."""
        self._texenv_handlers[int(target)] = handler

    def _texenv(self, target, pname, vals) -> None:
        h = self._texenv_handlers.get(target)
        if h is not None:
            h(self.active_texture, pname, vals)
            return
        if target != gl.TEXTURE_ENV:
            raise GLError(gl.INVALID_ENUM, f"TexEnv: target {_enum_name(target)}")
        self._fixed_unit("TexEnv")
        u = self.tex_units[self.active_texture]
        old = dict(u.__dict__)
        if pname == gl.TEXTURE_ENV_COLOR:
            if len(vals) != 4:
                raise GLError(gl.INVALID_VALUE, "TexEnv TEXTURE_ENV_COLOR needs 4 values")
            u.set_env_color(*vals)
            return
        if pname in self._TEXENV_PNAMES:
            attr = self._TEXENV_PNAMES[pname]
            setattr(u, attr, float(vals[0]) if "scale" in attr else int(vals[0]))
        else:
            for n in range(3):
                for kind, attr, base in (("SOURCE", "source_rgb", gl.SOURCE0_RGB),
                                         ("SOURCE", "source_alpha", gl.SOURCE0_ALPHA),
                                         ("OPERAND", "operand_rgb", gl.OPERAND0_RGB),
                                         ("OPERAND", "operand_alpha", gl.OPERAND0_ALPHA)):
                    if pname == base + n:
                        t = list(getattr(u, attr))
                        t[n] = int(vals[0])
                        setattr(u, attr, tuple(t))
                        break
                else:
                    continue
                break
            else:
                raise GLError(gl.INVALID_ENUM, f"TexEnv: pname {_enum_name(pname)}")
        try:
            u.validate()
        except ValueError as e:
            u.__dict__.update(old)
            code = gl.INVALID_VALUE if "scale" in str(e).lower() else gl.INVALID_ENUM
            raise GLError(code, str(e)) from None

    @_gl_command
    def Fogf(self, pname: int, param) -> None:
        self._fog(pname, [param])

    Fogi = Fogf

    @_gl_command
    def Fogfv(self, pname: int, params) -> None:
        self._fog(pname, list(np.ravel(params)))

    Fogiv = Fogfv

    def _fog(self, pname, vals) -> None:
        f = self.fog
        old = dict(f.__dict__)
        if pname == gl.FOG_MODE:
            f.mode = int(vals[0])
        elif pname == gl.FOG_DENSITY:
            if float(vals[0]) < 0:
                raise GLError(gl.INVALID_VALUE, "Fog FOG_DENSITY is negative")
            f.density = float(vals[0])
        elif pname == gl.FOG_START:
            f.start = float(vals[0])
        elif pname == gl.FOG_END:
            f.end = float(vals[0])
        elif pname == gl.FOG_COLOR:
            f.set_color(*vals[:4])
        elif pname == gl.FOG_COORDINATE_SOURCE:
            f.coord_source = int(vals[0])
        elif pname == gl.FOG_DISTANCE_MODE_NV:
            f.distance_mode = int(vals[0])
        else:
            raise GLError(gl.INVALID_ENUM, f"Fog: pname {_enum_name(pname)}")
        try:
            f.validate()
        except ValueError as e:
            f.__dict__.update(old)
            raise GLError(gl.INVALID_ENUM, str(e)) from None

    # ================================================================== textures
    @_gl_command
    def GenTextures(self, n: int) -> np.ndarray:
        if n < 0:
            raise GLError(gl.INVALID_VALUE, "GenTextures: negative n")
        start = max([0, *self.textures]) + 1
        names = np.arange(start, start + n, dtype=np.uint32)
        for t in names:
            self.textures.setdefault(int(t), None)
        return names

    @_gl_command
    def BindTexture(self, target: int, texture: int) -> None:
        from ..texture import Texture

        if target not in _TEX_TARGETS:
            raise GLError(gl.INVALID_ENUM, f"BindTexture: target {_enum_name(target)}")
        name = int(texture)
        if name:
            t = self.textures.get(name)
            if t is None:
                self.textures[name] = Texture(target)
            elif t.target != target:
                raise GLError(gl.INVALID_OPERATION, f"BindTexture: texture {name} has target "
                              f"{_enum_name(t.target)}")
        self.bindings[(self.active_texture, target)] = name

    @_gl_command
    def DeleteTextures(self, n: int, textures) -> None:
        for name in np.ravel(textures)[:n]:
            name = int(name)
            if name and name in self.textures:
                del self.textures[name]
                for k, v in list(self.bindings.items()):
                    if v == name:
                        self.bindings[k] = 0

    def bound_texture(self, unit: int, target: int):
        """The Texture object bound to target on unit (the default texture for name 0)."""
        from ..texture import Texture

        name = self.bindings.get((unit, target), 0)
        if name == 0:
            # GL 1.4 §3.8.12: one default texture object per target, shared by all units.
            t = self._default_textures.get(target)
            if t is None:
                t = self._default_textures[target] = Texture(target)
            return t
        return self.textures[name]

    def _tex_target(self, target: int, what: str, allowed) -> object:
        if target not in allowed:
            raise GLError(gl.INVALID_ENUM, f"{what}: target {_enum_name(target)}")
        tgt = gl.TEXTURE_CUBE_MAP if gl.TEXTURE_CUBE_MAP_POSITIVE_X <= target <= \
            gl.TEXTURE_CUBE_MAP_NEGATIVE_Z else target
        return self.bound_texture(self.active_texture, tgt)

    @_gl_command
    def TexImage1D(self, target, level, internalformat, width, border, format, type, pixels):
        t = self._tex_target(target, "TexImage1D", (gl.TEXTURE_1D,))
        t.tex_image_1d(target, level, internalformat, width, border, format, type, pixels)

    @_gl_command
    def TexImage2D(self, target, level, internalformat, width, height, border, format, type,
                   pixels):
        faces = tuple(range(gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z + 1))
        t = self._tex_target(target, "TexImage2D", (gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV,
                                                    *faces))
        t.tex_image_2d(target, level, internalformat, width, height, border, format, type,
                       pixels)

    @_gl_command
    def TexImage3D(self, target, level, internalformat, width, height, depth, border, format,
                   type, pixels):
        t = self._tex_target(target, "TexImage3D", (gl.TEXTURE_3D,))
        t.tex_image_3d(target, level, internalformat, width, height, depth, border, format,
                       type, pixels)

    TexImage3DEXT = TexImage3D

    @_gl_command
    def TexParameteri(self, target, pname, param) -> None:
        t = self._tex_target(target, "TexParameter", _TEX_TARGETS)
        t.tex_parameter(pname, param)

    TexParameterf = TexParameteri

    @_gl_command
    def TexParameterfv(self, target, pname, params) -> None:
        t = self._tex_target(target, "TexParameter", _TEX_TARGETS)
        t.tex_parameter(pname, params)

    TexParameteriv = TexParameterfv
    TexParameter = TexParameteri

    @_gl_command
    def TexSubImage1D(self, target, level, xoffset, width, format, type, pixels) -> None:
        t = self._tex_target(target, "TexSubImage1D", (gl.TEXTURE_1D,))
        t.tex_sub_image_1d(target, level, xoffset, width, format, type, pixels)

    @_gl_command
    def TexSubImage2D(self, target, level, xoffset, yoffset, width, height, format, type,
                      pixels) -> None:
        faces = tuple(range(gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z + 1))
        t = self._tex_target(target, "TexSubImage2D", (gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV,
                                                       *faces))
        t.tex_sub_image_2d(target, level, xoffset, yoffset, width, height, format, type,
                           pixels)

    @_gl_command
    def TexSubImage3D(self, target, level, xoffset, yoffset, zoffset, width, height, depth,
                      format, type, pixels) -> None:
        t = self._tex_target(target, "TexSubImage3D", (gl.TEXTURE_3D,))
        t.tex_sub_image_3d(target, level, xoffset, yoffset, zoffset, width, height, depth,
                           format, type, pixels)

    TexSubImage3DEXT = TexSubImage3D

    @_gl_command
    def CopyTexSubImage2D(self, target, level, xoffset, yoffset, x, y, width, height) -> None:
        """CopyTexSubImage2D (GL 1.4 3.8.2): the read buffer's pixels (x, y, width, height)
        replace a region of the bound texture's image, converted as TexSubImage2D with
        RGBA / FLOAT data would (exact from a float buffer into a float texture: the
        render-to-texture of multi-pass fragment programs)."""
        faces = tuple(range(gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z + 1))
        t = self._tex_target(target, "CopyTexSubImage2D", (gl.TEXTURE_2D,
                                                           gl.TEXTURE_RECTANGLE_NV, *faces))
        block = self._read_block(x, y, width, height, "CopyTexSubImage2D")
        t.tex_sub_image_2d(target, level, xoffset, yoffset, width, height, gl.RGBA, gl.FLOAT,
                           block)

    @_gl_command
    def CopyTexImage2D(self, target, level, internalformat, x, y, width, height,
                       border) -> None:
        """CopyTexImage2D (3.8.2): a new image of ``internalformat`` from the read buffer."""
        faces = tuple(range(gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z + 1))
        t = self._tex_target(target, "CopyTexImage2D", (gl.TEXTURE_2D,
                                                        gl.TEXTURE_RECTANGLE_NV, *faces))
        block = self._read_block(x, y, width, height, "CopyTexImage2D")
        t.tex_image_2d(target, level, internalformat, width, height, border, gl.RGBA,
                       gl.FLOAT, block)
