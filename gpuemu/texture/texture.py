"""Texture objects: images per face and level, sampler state, completeness (GL 1.4 3.8)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from ..errors import GLError
from . import sampling
from .formats import (
    BASE_COMPONENTS, InternalFormat, border_components, check_format_match, convert_pixels,
    internal_format, pixel_format, pixel_type, requantize,
)
from .packed import (
    COMPARE_CODES, COMPARE_NONE, FILTER_CODES, N_FPARAMS, N_IPARAMS, WRAP_CODES, FP_BORDER,
    FP_C, FP_MAX_LOD, FP_MIN_LOD, IP_BASE, IP_BORDER, IP_COMPARE, IP_CUBE, IP_DIMS,
    IP_MAG_FILTER, IP_MIN_FILTER, IP_NCOMP, IP_NLEVELS, IP_Q, IP_RECT, IP_WEIGHT_BITS,
    IP_WRAP_R, IP_WRAP_S, IP_WRAP_T, PackedTexture,
)

#: Implementation limits (GeForce3/4 class): MAX_TEXTURE_SIZE, MAX_3D_TEXTURE_SIZE,
#: MAX_CUBE_MAP_TEXTURE_SIZE, MAX_RECTANGLE_TEXTURE_SIZE_NV.
MAX_TEXTURE_SIZE = 4096
MAX_3D_TEXTURE_SIZE = 512
MAX_CUBE_MAP_TEXTURE_SIZE = 4096
MAX_RECTANGLE_TEXTURE_SIZE = 4096

CUBE_FACES = (gl.TEXTURE_CUBE_MAP_POSITIVE_X, gl.TEXTURE_CUBE_MAP_NEGATIVE_X,
              gl.TEXTURE_CUBE_MAP_POSITIVE_Y, gl.TEXTURE_CUBE_MAP_NEGATIVE_Y,
              gl.TEXTURE_CUBE_MAP_POSITIVE_Z, gl.TEXTURE_CUBE_MAP_NEGATIVE_Z)

_DIMS = {gl.TEXTURE_1D: 1, gl.TEXTURE_2D: 2, gl.TEXTURE_3D: 3, gl.TEXTURE_CUBE_MAP: 2,
         gl.TEXTURE_RECTANGLE_NV: 2}
_MIPMAP_FILTERS = (gl.NEAREST_MIPMAP_NEAREST, gl.LINEAR_MIPMAP_NEAREST,
                   gl.NEAREST_MIPMAP_LINEAR, gl.LINEAR_MIPMAP_LINEAR)
#: DEPTH_TEXTURE_MODE values and the base format a depth texture is then treated as (3.8.5).
_DEPTH_MODES = {gl.LUMINANCE: "LUMINANCE", gl.INTENSITY: "INTENSITY", gl.ALPHA: "ALPHA"}


class IncompleteTextureError(ValueError):
    """Sampling was asked of a texture that is not complete (check ``is_complete()``)."""


@dataclass
class Image:
    """One image array: format, size without border, border width and texels.

    ``texels`` is float32 (depth + 2 bz, height + 2 by, width + 2 bs, C) where by = bs for
    2D and 3D images (else 0) and bz = bs for 3D images; texel (i, j, k) of 3.8.1 is
    ``texels[k + bz, j + by, i + bs]``.
    """

    fmt: InternalFormat
    width: int
    height: int
    depth: int
    border: int
    texels: np.ndarray

    @property
    def null(self) -> bool:
        return self.width == 0 or self.height == 0 or self.depth == 0


def _is_pow2(n: int) -> bool:
    return n > 0 and (n & (n - 1)) == 0


def _log2(n: int) -> int:
    return n.bit_length() - 1


class Texture:
    """A GL texture object of one target.

    Parameters
    ----------
    target : int
        gl.TEXTURE_1D, TEXTURE_2D, TEXTURE_3D, TEXTURE_CUBE_MAP or TEXTURE_RECTANGLE_NV.
    weight_bits : int or None
        None (default): filter weights (alpha, beta, gamma, frac(lambda)) exact in float32.
        b > 0: rounded to b fraction bits, as hardware did (FAITHFULNESS 81; 8 is typical).

    Notes
    -----
    GL commands are methods (``tex_image_2d`` for TexImage2D and so on). GL errors raise
    :class:`gpuemu.errors.GLError` with ``.code`` and leave the object unchanged. Misuse
    of the Python API itself (wrong dtype or element count of ``data``) raises ValueError.
    """

    def __init__(self, target: int, *, weight_bits: int | None = None) -> None:
        if target not in _DIMS:
            raise GLError(gl.INVALID_ENUM, f"target {gl.name(target)} is not a texture target")
        self.target = target
        self.dims = _DIMS[target]
        self.cube = target == gl.TEXTURE_CUBE_MAP
        self.rect = target == gl.TEXTURE_RECTANGLE_NV
        self._faces: list[dict[int, Image]] = [{} for _ in range(6 if self.cube else 1)]
        # initial state (3.8.11; NV_texture_rectangle for rectangles)
        self.min_filter = gl.LINEAR if self.rect else gl.NEAREST_MIPMAP_LINEAR
        self.mag_filter = gl.LINEAR
        wrap = gl.CLAMP_TO_EDGE if self.rect else gl.REPEAT
        self.wrap_s = self.wrap_t = self.wrap_r = wrap
        self.border_values = np.zeros(4, dtype=np.float32)
        self.base_level = 0
        self.max_level = 1000
        self.min_lod = -1000.0
        self.max_lod = 1000.0
        self.lod_bias = 0.0
        self.priority = 1.0
        self.generate_mipmap = False
        # GL 1.4 3.8.5 and 3.8.14 (ARB_depth_texture, ARB_shadow)
        self.depth_texture_mode = gl.LUMINANCE
        self.compare_mode = gl.NONE
        self.compare_func = gl.LEQUAL
        self._weight_bits = 0
        #: Counts the changes made through the object's methods (images, parameters,
        #: weight bits): a context's cached draw state compares it at every draw.
        self.version = 0
        self.weight_bits = weight_bits
        self._packed: PackedTexture | None = None

    # -- state -----------------------------------------------------------------------
    def _changed(self) -> None:
        self._packed = None
        self.version += 1

    @property
    def weight_bits(self) -> int | None:
        return self._weight_bits or None

    @weight_bits.setter
    def weight_bits(self, bits: int | None) -> None:
        if bits is not None and not (isinstance(bits, int) and 1 <= bits <= 23):
            raise ValueError(f"weight_bits must be None or an int in 1..23, not {bits!r}")
        self._weight_bits = bits or 0
        self._changed()

    def image(self, level: int = 0, face: int = 0) -> Image | None:
        """The image of a level (and cube face index 0..5), or None if never specified."""
        return self._faces[face].get(level)

    @property
    def internal_format(self) -> InternalFormat | None:
        img = self.image(self.base_level)
        return img.fmt if img is not None else None

    @property
    def base_format(self) -> str | None:
        """Base internal format name of the levelbase image as texture application sees it
        (None if there is none): a DEPTH_COMPONENT texture is treated as the LUMINANCE,
        INTENSITY or ALPHA texture its DEPTH_TEXTURE_MODE names (3.8.5); its one component
        is Dt, or the comparison's result (3.8.14)."""
        fmt = self.internal_format
        if fmt is None:
            return None
        if fmt.base == "DEPTH_COMPONENT":
            return _DEPTH_MODES[self.depth_texture_mode]
        return fmt.base

    @property
    def is_depth(self) -> bool:
        """Whether the levelbase image has base internal format DEPTH_COMPONENT."""
        fmt = self.internal_format
        return fmt is not None and fmt.base == "DEPTH_COMPONENT"

    @property
    def compares(self) -> bool:
        """Whether lookups return the depth comparison of 3.8.14 instead of Dt: a
        DEPTH_COMPONENT texture with TEXTURE_COMPARE_MODE COMPARE_R_TO_TEXTURE."""
        return self.is_depth and self.compare_mode == gl.COMPARE_R_TO_TEXTURE

    @property
    def ncomp(self) -> int:
        fmt = self.internal_format
        return fmt.ncomp if fmt is not None else 0

    # -- image specification ---------------------------------------------------------
    def _face_index(self, target: int, command: str, allowed: tuple[int, ...]) -> int:
        if self.cube and target in CUBE_FACES:
            return CUBE_FACES.index(target)
        if target not in allowed and target not in CUBE_FACES:
            raise GLError(gl.INVALID_ENUM, f"{command}: target {gl.name(target)} is not allowed")
        if target != self.target:
            raise GLError(gl.INVALID_OPERATION,
                          f"{command}: target {gl.name(target)} does not match the texture "
                          f"object's target {gl.name(self.target)}")
        return 0

    def _check_level(self, level: int, command: str) -> None:
        if level < 0:
            raise GLError(gl.INVALID_VALUE, f"{command}: level {level} is negative")
        if self.rect and level != 0:
            raise GLError(gl.INVALID_VALUE, f"{command}: rectangle textures have only level 0")
        limit = MAX_3D_TEXTURE_SIZE if self.dims == 3 else MAX_TEXTURE_SIZE
        if level > _log2(limit):
            raise GLError(gl.INVALID_VALUE, f"{command}: level {level} exceeds log2 of the "
                          f"maximum texture size {limit}")

    def _check_size(self, name: str, size: int, border: int, level: int, command: str) -> None:
        if size < 0:
            raise GLError(gl.INVALID_VALUE, f"{command}: {name} {size} is negative")
        if size == 0:
            return  # the null texture (3.8.1)
        inner = size - 2 * border
        if self.rect:
            limit = MAX_RECTANGLE_TEXTURE_SIZE
        else:
            if not _is_pow2(inner):
                raise GLError(gl.INVALID_VALUE, f"{command}: {name} {size} is not 2^k + 2*border "
                              f"(border {border})")
            limit = {3: MAX_3D_TEXTURE_SIZE}.get(self.dims, MAX_TEXTURE_SIZE)
            if self.cube:
                limit = MAX_CUBE_MAP_TEXTURE_SIZE
            limit = max(limit >> level, 1)
        if inner > limit:
            raise GLError(gl.INVALID_VALUE, f"{command}: {name} {size} exceeds the maximum "
                          f"{limit} (+ border) at level {level}")

    def _tex_image(self, command: str, target: int, allowed: tuple[int, ...], level: int,
                   internalformat: int, size: tuple[int, int, int], border: int,
                   format: int, type: int, data) -> None:
        face = self._face_index(target, command, allowed)
        self._check_level(level, command)
        fmt = internal_format(internalformat)
        pixel_format(format)
        pixel_type(type)
        if fmt.base == "DEPTH_COMPONENT" and (self.cube or self.dims == 3):
            # 3.8.1: only 1D and 2D targets (NV_texture_rectangle adds rectangles: its issue
            # on SGIX_shadow-style shadow mapping)
            raise GLError(gl.INVALID_OPERATION, f"{command}: depth component textures are "
                          f"not supported by target {gl.name(target)}")
        check_format_match(fmt, format)
        if border not in (0, 1):
            raise GLError(gl.INVALID_VALUE, f"{command}: border {border} is not 0 or 1")
        if self.rect and border != 0:
            raise GLError(gl.INVALID_VALUE, f"{command}: rectangle textures have no border")
        names = ("width", "height", "depth")
        for a in range(self.dims):
            self._check_size(names[a], size[a], border, level, command)
        if self.cube and size[0] != size[1]:
            raise GLError(gl.INVALID_VALUE, f"{command}: cube map faces must be square "
                          f"(width {size[0]}, height {size[1]})")
        bs = border
        by = border if self.dims >= 2 else 0
        bz = border if self.dims == 3 else 0
        # stored sizes including border; the size without border of a null image is 0
        ws, hs, ds = size
        null = ws == 0 or hs == 0 or ds == 0
        inner = (max(ws - 2 * bs, 0), max(hs - 2 * by, 0), max(ds - 2 * bz, 0))
        if null:
            texels = np.zeros((0, 0, 0, fmt.ncomp), dtype=np.float32)
            if data is not None and np.asarray(data).size != 0:
                raise ValueError(f"{command}: a null image takes no data")
        else:
            texels = convert_pixels(data, ws * hs * ds, format, type, fmt)
            texels = texels.reshape(ds, hs, ws, fmt.ncomp)
        self._faces[face][level] = Image(fmt, inner[0], inner[1], inner[2], border, texels)
        if self.generate_mipmap and level == self.base_level:
            self._generate_mipmaps(face)
        self._changed()

    def tex_image_1d(self, target: int, level: int, internalformat: int, width: int,
                     border: int, format: int, type: int, data) -> None:
        """TexImage1D. ``data``: width groups of ``format`` (NumPy array of ``type``) or None."""
        self._tex_image("TexImage1D", target, (gl.TEXTURE_1D,), level, internalformat,
                        (width, 1, 1), border, format, type, data)

    def tex_image_2d(self, target: int, level: int, internalformat: int, width: int,
                     height: int, border: int, format: int, type: int, data) -> None:
        """TexImage2D (targets TEXTURE_2D, TEXTURE_RECTANGLE_NV, the six cube faces).

        ``data``: (height, width, elements) groups, row 0 at the bottom, or None."""
        self._tex_image("TexImage2D", target, (gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV), level,
                        internalformat, (width, height, 1), border, format, type, data)

    def tex_image_3d(self, target: int, level: int, internalformat: int, width: int,
                     height: int, depth: int, border: int, format: int, type: int,
                     data) -> None:
        """TexImage3D. ``data``: (depth, height, width, elements) groups, back slice first."""
        self._tex_image("TexImage3D", target, (gl.TEXTURE_3D,), level, internalformat,
                        (width, height, depth), border, format, type, data)

    def _tex_sub_image(self, command: str, target: int, allowed: tuple[int, ...], level: int,
                       offset: tuple[int, int, int], size: tuple[int, int, int],
                       format: int, type: int, data) -> None:
        face = self._face_index(target, command, allowed)
        self._check_level(level, command)
        pixel_format(format)
        pixel_type(type)
        img = self._faces[face].get(level)
        if img is None:
            raise GLError(gl.INVALID_OPERATION, f"{command}: level {level} has not been "
                          "defined by a TexImage command")
        check_format_match(img.fmt, format)
        borders = (img.border, img.border if self.dims >= 2 else 0,
                   img.border if self.dims == 3 else 0)
        inner = (img.width, img.height, img.depth)
        for a, name in enumerate(("x", "y", "z")[:self.dims]):
            if size[a] < 0:
                raise GLError(gl.INVALID_VALUE, f"{command}: negative {name} size")
            b = borders[a]
            if offset[a] < -b or offset[a] + size[a] > inner[a] + b:
                raise GLError(gl.INVALID_VALUE, f"{command}: {name} region "
                              f"[{offset[a]}, {offset[a] + size[a]}) is outside "
                              f"[{-b}, {inner[a] + b})")
        npix = size[0] * size[1] * size[2]
        if npix == 0:
            return
        texels = convert_pixels(data, npix, format, type, img.fmt)
        texels = texels.reshape(size[2], size[1], size[0], img.fmt.ncomp)
        x0, y0, z0 = (offset[a] + borders[a] for a in range(3))
        new = img.texels.copy()
        new[z0:z0 + size[2], y0:y0 + size[1], x0:x0 + size[0]] = texels
        img.texels = new
        if self.generate_mipmap and level == self.base_level:
            self._generate_mipmaps(face)
        self._changed()

    def _generate_mipmaps(self, face: int) -> None:
        """Automatic mipmap generation (3.8.8): levels levelbase + 1 .. p replaced by
        repeated 2x2(x2) box-filter reductions, each from the stored (rounded) level above;
        border texels are reduced along the border like interior ones. Rectangles have no
        mipmaps and are left alone."""
        img = self._faces[face].get(self.base_level)
        if self.rect or img is None or img.null:
            return
        sizes = [img.width, img.height, img.depth]
        borders = [img.border, img.border if self.dims >= 2 else 0,
                   img.border if self.dims == 3 else 0]
        cur = img.texels
        for level in range(self.base_level + 1, self._p(img) + 1):
            red = cur.astype(np.float64)
            for a in range(self.dims):
                n, b, axis = sizes[a], borders[a], 2 - a
                if n == 1:
                    continue
                inner = np.take(red, np.arange(b, b + n), axis=axis)
                half = 0.5 * (np.take(inner, np.arange(0, n, 2), axis=axis)
                              + np.take(inner, np.arange(1, n, 2), axis=axis))
                parts = [half]
                if b:
                    parts = [np.take(red, [0], axis=axis), half,
                             np.take(red, [b + n], axis=axis)]
                red = np.concatenate(parts, axis=axis)
                sizes[a] = n // 2
            cur = requantize(red, img.fmt)
            self._faces[face][level] = Image(img.fmt, sizes[0], sizes[1], sizes[2], img.border,
                                             cur)

    def tex_sub_image_1d(self, target: int, level: int, xoffset: int, width: int,
                         format: int, type: int, data) -> None:
        """TexSubImage1D."""
        self._tex_sub_image("TexSubImage1D", target, (gl.TEXTURE_1D,), level,
                            (xoffset, 0, 0), (width, 1, 1), format, type, data)

    def tex_sub_image_2d(self, target: int, level: int, xoffset: int, yoffset: int,
                         width: int, height: int, format: int, type: int, data) -> None:
        """TexSubImage2D."""
        self._tex_sub_image("TexSubImage2D", target, (gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV),
                            level, (xoffset, yoffset, 0), (width, height, 1), format, type,
                            data)

    def tex_sub_image_3d(self, target: int, level: int, xoffset: int, yoffset: int,
                         zoffset: int, width: int, height: int, depth: int, format: int,
                         type: int, data) -> None:
        """TexSubImage3D."""
        self._tex_sub_image("TexSubImage3D", target, (gl.TEXTURE_3D,), level,
                            (xoffset, yoffset, zoffset), (width, height, depth), format,
                            type, data)

    # -- parameters ------------------------------------------------------------------
    def tex_parameter(self, pname: int, value) -> None:
        """TexParameter[if][v].

        pname: TEXTURE_MIN_FILTER, TEXTURE_MAG_FILTER, TEXTURE_WRAP_S/T/R,
        TEXTURE_BORDER_COLOR (4 values clamped to [0,1]), TEXTURE_BORDER_VALUES_NV
        (unclamped), TEXTURE_BASE_LEVEL, TEXTURE_MAX_LEVEL, TEXTURE_MIN_LOD,
        TEXTURE_MAX_LOD, TEXTURE_LOD_BIAS, TEXTURE_PRIORITY, GENERATE_MIPMAP,
        DEPTH_TEXTURE_MODE (LUMINANCE, INTENSITY, ALPHA), TEXTURE_COMPARE_MODE (NONE,
        COMPARE_R_TO_TEXTURE), TEXTURE_COMPARE_FUNC (LEQUAL, GEQUAL): table 3.19. The depth
        parameters are state of every texture; they act only on DEPTH_COMPONENT images.
        """
        def enum_value() -> int:
            v = np.asarray(value).reshape(-1)
            if v.size < 1:
                raise GLError(gl.INVALID_VALUE, f"{gl.name(pname)}: no value")
            return int(v[0])

        def float_value() -> float:
            v = np.asarray(value, dtype=np.float64).reshape(-1)
            if v.size < 1:
                raise GLError(gl.INVALID_VALUE, f"{gl.name(pname)}: no value")
            return float(v[0])

        if pname == gl.TEXTURE_MIN_FILTER:
            v = enum_value()
            if v not in FILTER_CODES:
                raise GLError(gl.INVALID_ENUM, f"TEXTURE_MIN_FILTER {gl.name(v)} is not a filter")
            if self.rect and v not in (gl.NEAREST, gl.LINEAR):
                raise GLError(gl.INVALID_ENUM, "rectangle textures allow only NEAREST and "
                              "LINEAR minification")
            self.min_filter = v
        elif pname == gl.TEXTURE_MAG_FILTER:
            v = enum_value()
            if v not in (gl.NEAREST, gl.LINEAR):
                raise GLError(gl.INVALID_ENUM, f"TEXTURE_MAG_FILTER {gl.name(v)} is not "
                              "NEAREST or LINEAR")
            self.mag_filter = v
        elif pname in (gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R):
            v = enum_value()
            if v not in WRAP_CODES:
                raise GLError(gl.INVALID_ENUM, f"{gl.name(pname)} {gl.name(v)} is not a wrap mode")
            if self.rect and v in (gl.REPEAT, gl.MIRRORED_REPEAT):
                raise GLError(gl.INVALID_ENUM, f"rectangle textures do not allow {gl.name(v)}")
            attr = {gl.TEXTURE_WRAP_S: "wrap_s", gl.TEXTURE_WRAP_T: "wrap_t",
                    gl.TEXTURE_WRAP_R: "wrap_r"}[pname]
            setattr(self, attr, v)
        elif pname in (gl.TEXTURE_BORDER_COLOR, gl.TEXTURE_BORDER_VALUES_NV):
            v = np.asarray(value, dtype=np.float64).reshape(-1)
            if v.size != 4:
                raise GLError(gl.INVALID_VALUE, f"{gl.name(pname)} takes 4 values")
            if pname == gl.TEXTURE_BORDER_COLOR:
                v = np.clip(v, 0.0, 1.0)
            self.border_values = v.astype(np.float32)
        elif pname in (gl.TEXTURE_BASE_LEVEL, gl.TEXTURE_MAX_LEVEL):
            v = enum_value()
            if v < 0:
                raise GLError(gl.INVALID_VALUE, f"{gl.name(pname)} {v} is negative")
            if pname == gl.TEXTURE_BASE_LEVEL:
                if self.rect and v != 0:
                    raise GLError(gl.INVALID_VALUE, "rectangle textures need "
                                  "TEXTURE_BASE_LEVEL 0")
                self.base_level = v
            else:
                self.max_level = v
        elif pname == gl.TEXTURE_MIN_LOD:
            self.min_lod = float_value()
        elif pname == gl.TEXTURE_MAX_LOD:
            self.max_lod = float_value()
        elif pname == gl.TEXTURE_LOD_BIAS:
            self.lod_bias = float_value()
        elif pname == gl.TEXTURE_PRIORITY:
            self.priority = min(max(float_value(), 0.0), 1.0)
        elif pname == gl.GENERATE_MIPMAP:
            v = enum_value()
            if v not in (gl.TRUE, gl.FALSE):
                raise GLError(gl.INVALID_VALUE, f"GENERATE_MIPMAP {v} is not TRUE or FALSE")
            self.generate_mipmap = bool(v)
        elif pname == gl.DEPTH_TEXTURE_MODE:
            v = enum_value()
            if v not in _DEPTH_MODES:
                raise GLError(gl.INVALID_ENUM, f"DEPTH_TEXTURE_MODE {gl.name(v)} is not "
                              "LUMINANCE, INTENSITY or ALPHA")
            self.depth_texture_mode = v
        elif pname == gl.TEXTURE_COMPARE_MODE:
            v = enum_value()
            if v not in (gl.NONE, gl.COMPARE_R_TO_TEXTURE):
                raise GLError(gl.INVALID_ENUM, f"TEXTURE_COMPARE_MODE {gl.name(v)} is not "
                              "NONE or COMPARE_R_TO_TEXTURE")
            self.compare_mode = v
        elif pname == gl.TEXTURE_COMPARE_FUNC:
            v = enum_value()
            if v not in COMPARE_CODES:
                raise GLError(gl.INVALID_ENUM, f"TEXTURE_COMPARE_FUNC {gl.name(v)} is not "
                              "LEQUAL or GEQUAL")
            self.compare_func = v
        else:
            raise GLError(gl.INVALID_ENUM, f"TexParameter: pname {gl.name(pname)} is not "
                          "accepted")
        self._changed()

    def get_tex_parameter(self, pname: int):
        """GetTexParameter: an int, a float, or 4 floats for the border values."""
        values = {
            gl.TEXTURE_MIN_FILTER: self.min_filter, gl.TEXTURE_MAG_FILTER: self.mag_filter,
            gl.TEXTURE_WRAP_S: self.wrap_s, gl.TEXTURE_WRAP_T: self.wrap_t,
            gl.TEXTURE_WRAP_R: self.wrap_r, gl.TEXTURE_BASE_LEVEL: self.base_level,
            gl.TEXTURE_MAX_LEVEL: self.max_level, gl.TEXTURE_MIN_LOD: self.min_lod,
            gl.TEXTURE_MAX_LOD: self.max_lod, gl.TEXTURE_LOD_BIAS: self.lod_bias,
            gl.TEXTURE_PRIORITY: self.priority,
            gl.GENERATE_MIPMAP: gl.TRUE if self.generate_mipmap else gl.FALSE,
            gl.TEXTURE_RESIDENT: gl.TRUE,
            gl.DEPTH_TEXTURE_MODE: self.depth_texture_mode,
            gl.TEXTURE_COMPARE_MODE: self.compare_mode,
            gl.TEXTURE_COMPARE_FUNC: self.compare_func,
        }
        if pname in (gl.TEXTURE_BORDER_COLOR, gl.TEXTURE_BORDER_VALUES_NV):
            # NV_texture_shader: both return the border values unclamped
            return self.border_values.copy()
        if pname not in values:
            raise GLError(gl.INVALID_ENUM, f"GetTexParameter: pname {gl.name(pname)}")
        return values[pname]

    _SIZE_PNAMES = {
        gl.TEXTURE_RED_SIZE: "R", gl.TEXTURE_GREEN_SIZE: "G", gl.TEXTURE_BLUE_SIZE: "B",
        gl.TEXTURE_ALPHA_SIZE: "A", gl.TEXTURE_LUMINANCE_SIZE: "L",
        gl.TEXTURE_INTENSITY_SIZE: "I", gl.TEXTURE_HI_SIZE_NV: "HI", gl.TEXTURE_LO_SIZE_NV: "LO",
        gl.TEXTURE_DS_SIZE_NV: "DS", gl.TEXTURE_DT_SIZE_NV: "DT", gl.TEXTURE_MAG_SIZE_NV: "MAG",
        gl.TEXTURE_DEPTH_SIZE: "D",
    }

    def get_tex_level_parameter(self, target: int, level: int, pname: int) -> int:
        """GetTexLevelParameter: TEXTURE_WIDTH/HEIGHT/DEPTH (with border), TEXTURE_BORDER,
        TEXTURE_INTERNAL_FORMAT and the component sizes. Unspecified levels answer 0 (and
        internal format 1, the initial value)."""
        face = self._face_index(target, "GetTexLevelParameter",
                                (gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_3D,
                                 gl.TEXTURE_RECTANGLE_NV))
        if level < 0:
            raise GLError(gl.INVALID_VALUE, f"GetTexLevelParameter: level {level} is negative")
        img = self._faces[face].get(level)
        if pname == gl.TEXTURE_INTERNAL_FORMAT:
            return img.fmt.enum if img is not None else 1
        dims = {gl.TEXTURE_WIDTH: 0, gl.TEXTURE_HEIGHT: 1, gl.TEXTURE_DEPTH: 2}
        if pname in dims:
            if img is None or img.null:
                return 0
            a = dims[pname]
            b = img.border if a < self.dims else 0
            return (img.width, img.height, img.depth)[a] + 2 * b
        if pname == gl.TEXTURE_BORDER:
            return img.border if img is not None else 0
        if pname in self._SIZE_PNAMES:
            if img is None:
                return 0
            comps = BASE_COMPONENTS[img.fmt.base]
            name = self._SIZE_PNAMES[pname]
            return img.fmt.bits[comps.index(name)] if name in comps else 0
        raise GLError(gl.INVALID_ENUM, f"GetTexLevelParameter: pname {gl.name(pname)}")

    @property
    def base_size(self) -> tuple[int, int, int]:
        """(w, h, d) of the levelbase image without border: the 2^n, 2^m, 2^l of
        u = 2^n s (3.8.8), for computing rho and lambda. (0, 0, 0) if there is none."""
        img = self.image(self.base_level)
        if img is None or img.null:
            return (0, 0, 0)
        return (img.width, img.height, img.depth)

    # -- completeness (3.8.10) --------------------------------------------------------
    @property
    def mipmapped(self) -> bool:
        """Whether TEXTURE_MIN_FILTER is one that requires a mipmap."""
        return self.min_filter in _MIPMAP_FILTERS

    @property
    def lod_matters(self) -> bool:
        """Whether lambda can change a lookup of this texture.

        False when the minification filter needs no mipmap and equals the magnification
        filter: on both sides of the switch-over point c (3.8.9) the lookup then reads the
        levelbase image with the same filter (3.8.8), whatever lambda is, so a caller may
        leave the level-of-detail computation out (pass no lambda) without changing a bit.
        """
        return self.mipmapped or self.min_filter != self.mag_filter

    def _p(self, img: Image) -> int:
        """p = max{n, m, l} + levelbase for the levelbase image."""
        sizes = (img.width, img.height, img.depth)[:self.dims]
        return max(_log2(s) for s in sizes) + self.base_level

    def q(self) -> int:
        """q = min{p, levelmax}, the last level a lookup can use (levelbase if no mipmap
        filter is selected)."""
        img = self.image(self.base_level)
        if img is None or img.null:
            return self.base_level
        if not self.mipmapped:
            return self.base_level
        return min(self._p(img), self.max_level)

    def _face_mipmap_complete(self, face: int) -> bool:
        base = self.base_level
        img = self._faces[face].get(base)
        if img is None or img.null:
            return False
        if base > self.max_level:
            return False
        p = self._p(img)
        q = min(p, self.max_level)
        size = [img.width, img.height, img.depth][:self.dims]
        for lv in range(base + 1, q + 1):
            size = [max(s // 2, 1) for s in size]
            li = self._faces[face].get(lv)
            if li is None or li.fmt.enum != img.fmt.enum or li.border != img.border:
                return False
            if [li.width, li.height, li.depth][:self.dims] != size:
                return False
        return True

    def is_cube_complete(self) -> bool:
        """The six levelbase images: identical positive square sizes, format and border."""
        if not self.cube:
            return False
        imgs = [f.get(self.base_level) for f in self._faces]
        if any(i is None or i.null for i in imgs):
            return False
        a = imgs[0]
        return all(i.width == a.width and i.height == a.height and i.width == i.height
                   and i.fmt.enum == a.fmt.enum and i.border == a.border for i in imgs)

    def is_mipmap_complete(self) -> bool:
        """3.8.10 completeness of the mipmap chain levelbase .. q, regardless of the filter
        (cube maps: "mipmap cube complete")."""
        if self.rect:
            return False
        if self.cube:
            return self.is_cube_complete() and all(
                self._face_mipmap_complete(f) for f in range(6))
        return self._face_mipmap_complete(0)

    def is_complete(self) -> bool:
        """Whether the texture can be used: False makes conventional texturing act as if
        the unit were disabled and a texture shader stage inconsistent (FAITHFULNESS 37/80).

        Needs a non-null levelbase image (the null texture disables texturing, 3.8.1); cube
        maps must be cube complete; if TEXTURE_MIN_FILTER requires a mipmap, the mipmap
        chain must be complete (so a single level under the default NEAREST_MIPMAP_LINEAR
        is incomplete).
        """
        img = self.image(self.base_level)
        if img is None or img.null:
            return False
        if self.cube and not self.is_cube_complete():
            return False
        if self.mipmapped:
            return self.is_mipmap_complete()
        return True

    # -- sampling ---------------------------------------------------------------------
    @property
    def switch_over_c(self) -> float:
        """c of 3.8.9: 0.5 if MAG is LINEAR and MIN is NEAREST_MIPMAP_*, else 0."""
        if self.mag_filter == gl.LINEAR and self.min_filter in (
                gl.NEAREST_MIPMAP_NEAREST, gl.NEAREST_MIPMAP_LINEAR):
            return 0.5
        return 0.0

    def packed(self, compare: bool = True) -> PackedTexture:
        """The plain-array form both samplers read (see :mod:`gpuemu.texture.packed`).

        Parameters
        ----------
        compare : bool
            False: lookups return Dt even if the texture :attr:`compares` (the stage acts
            as if TEXTURE_COMPARE_MODE were NONE, as ATI_fragment_shader and
            ARB_fragment_program require); the texel arrays are shared.

        Cached until the texture changes. Raises IncompleteTextureError if not complete.
        """
        p = self._packed_full()
        if not compare and p.iparams[IP_COMPARE] != COMPARE_NONE:
            ip = p.iparams.copy()
            ip[IP_COMPARE] = COMPARE_NONE
            return p._replace(iparams=ip)
        return p

    def _packed_full(self) -> PackedTexture:
        if self._packed is not None:
            return self._packed
        if not self.is_complete():
            raise IncompleteTextureError(
                f"{gl.name(self.target)} texture is not complete (min filter "
                f"{gl.name(self.min_filter)}, levels {sorted(self._faces[0])})")
        base = self.base_level
        q = self.q()
        nlev = q - base + 1
        fmt = self.image(base).fmt
        ncomp = fmt.ncomp
        rows = []
        levels = np.zeros((len(self._faces) * nlev, 4), dtype=np.int64)
        off = 0
        for f, face in enumerate(self._faces):
            for lv in range(base, q + 1):
                img = face[lv]
                flat = img.texels.reshape(-1, ncomp)
                levels[f * nlev + lv - base] = (off, img.width, img.height, img.depth)
                rows.append(flat)
                off += flat.shape[0]
        texels = np.ascontiguousarray(np.concatenate(rows, axis=0), dtype=np.float32)
        ip = np.zeros(N_IPARAMS, dtype=np.int64)
        ip[IP_DIMS] = self.dims
        ip[IP_CUBE] = int(self.cube)
        ip[IP_RECT] = int(self.rect)
        ip[IP_NLEVELS] = nlev
        ip[IP_BASE] = base
        ip[IP_Q] = q
        ip[IP_BORDER] = self.image(base).border
        ip[IP_MIN_FILTER] = FILTER_CODES[self.min_filter]
        ip[IP_MAG_FILTER] = FILTER_CODES[self.mag_filter]
        ip[IP_WRAP_S] = WRAP_CODES[self.wrap_s]
        ip[IP_WRAP_T] = WRAP_CODES[self.wrap_t]
        ip[IP_WRAP_R] = WRAP_CODES[self.wrap_r]
        ip[IP_WEIGHT_BITS] = self._weight_bits
        ip[IP_NCOMP] = ncomp
        ip[IP_COMPARE] = COMPARE_CODES[self.compare_func] if self.compares else COMPARE_NONE
        fp = np.zeros(N_FPARAMS, dtype=np.float32)
        fp[FP_BORDER:FP_BORDER + ncomp] = border_components(self.border_values, fmt)
        fp[FP_C] = self.switch_over_c
        fp[FP_MIN_LOD] = self.min_lod
        fp[FP_MAX_LOD] = self.max_lod
        self._packed = PackedTexture(texels, levels, ip, fp)
        return self._packed

    @property
    def coord_count(self) -> int:
        """Coordinates a lookup reads: 1 (1D), 2 (2D, rectangle), 3 (3D, cube map)."""
        return 3 if self.cube else self.dims

    def sample(self, coords: np.ndarray, lod: np.ndarray | None = None, *,
               compare: bool = True) -> np.ndarray:
        """Texture lookups (vectorised NumPy path).

        Parameters
        ----------
        coords : float32 (N, k)
            k = :attr:`coord_count` (extra columns are ignored): (s) for 1D, (s, t) for 2D,
            (s, t) in texels for rectangles, (s, t, r) for 3D, the direction (s, t, r) for
            cube maps. Already divided by q. A depth texture that :attr:`compares` also
            reads r, the reference R, from column 2: pass (s, t, r) (1D: (s, t, r) too).
        lod : float32 (N,) or None
            Per-fragment lambda' (log2 rho plus the clamped biases; this method clamps it
            to [TEXTURE_MIN_LOD, TEXTURE_MAX_LOD]). None: lambda = 0, the magnification
            rule on levelbase (and NaN entries likewise).
        compare : bool
            False: return Dt, as if TEXTURE_COMPARE_MODE were NONE (see :meth:`packed`).

        Returns
        -------
        float32 (N, C)
            The base format's own components (see :data:`formats.BASE_COMPONENTS`); for a
            depth texture the one component D: Dt, or the comparison's result in [0, 1].
        """
        c = np.asarray(coords)
        if c.ndim == 1 and self.coord_count == 1:
            c = c[:, None]
        if c.ndim != 2 or c.shape[1] < self.coord_count:
            raise ValueError(f"coords must have shape (N, {self.coord_count}) for "
                             f"{gl.name(self.target)}, not {c.shape}")
        p = self.packed(compare)
        if p.iparams[IP_COMPARE] != COMPARE_NONE and c.shape[1] < 3:
            raise ValueError(f"a depth comparison reads the r coordinate: coords must have "
                             f"shape (N, 3), not {c.shape}")
        if lod is not None:
            lod = np.asarray(lod, dtype=np.float32)
            if lod.shape != (c.shape[0],):
                raise ValueError(f"lod must have shape ({c.shape[0]},), not {lod.shape}")
        return sampling.sample(p, c.astype(np.float32, copy=False), lod)


class _UncomparedTexture:
    """A texture as a stage for which TEXTURE_COMPARE_MODE acts as NONE sees it: lookups
    return Dt; everything else is the texture's own (read-only use)."""

    def __init__(self, texture: Texture) -> None:
        self._texture = texture

    def __getattr__(self, name):
        return getattr(self._texture, name)

    @property
    def compares(self) -> bool:
        return False

    def packed(self, compare: bool = True) -> PackedTexture:
        return self._texture.packed(False)

    def sample(self, coords: np.ndarray, lod: np.ndarray | None = None, *,
               compare: bool = True) -> np.ndarray:
        return self._texture.sample(coords, lod, compare=False)


def without_compare(texture):
    """``texture`` with its depth comparison off, for the stages that ignore ARB_shadow.

    ATI_fragment_shader and ARB_fragment_program (their "Interactions with ARB_shadow"): "if
    fragment shader [program] mode is enabled, the GL behaves as if TEXTURE_COMPARE_MODE_ARB
    is NONE"; texture shader stages too (docs/textures.md). A texture that does not compare
    (any other object, None included) is returned unchanged.
    """
    if isinstance(texture, Texture) and texture.compares:
        return _UncomparedTexture(texture)
    return texture
