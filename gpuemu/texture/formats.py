"""Texture internal formats, client pixel formats and the conversion of client data to texels.

GL 1.4 section 3.8.1 (tables 3.15, 3.16), NV_texture_shader (HILO, DSDT and signed formats,
its replacement table 3.15 and additions to table 3.16), ATI_texture_float / ARB_texture_float
(float formats), GL 1.4 / ARB_depth_texture (DEPTH_COMPONENT formats). Texels are stored as float32 values that are exactly representable at the
format's precision:

* unsigned normalised, b bits: the float32 nearest to k / (2^b - 1), k in 0 .. 2^b - 1;
* signed normalised, b bits (sign included): k / 2^(b-1), k in -2^(b-1) .. 2^(b-1) - 1
  (NVIDIA's mapping given in the NV_texture_shader issue on signed fixed point: byte 127 is
  0.99218..., byte -128 is -1.0, zero is exact, 1.0 is not representable);
* float32: the value itself; float16: the value rounded to IEEE half precision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from .._deprecation import renamed
from ..errors import GLError
from ..runtime.quantizers import quantize, requantize

#: Base internal formats and the names of their internal components, in storage order.
BASE_COMPONENTS: dict[str, tuple[str, ...]] = {
    "ALPHA": ("A",),
    "LUMINANCE": ("L",),
    "LUMINANCE_ALPHA": ("L", "A"),
    "INTENSITY": ("I",),
    "RGB": ("R", "G", "B"),
    "RGBA": ("R", "G", "B", "A"),
    "HILO": ("HI", "LO"),
    "DSDT": ("DS", "DT"),
    "DSDT_MAG": ("DS", "DT", "MAG"),
    "DSDT_MAG_INTENSITY": ("DS", "DT", "MAG", "I"),
    "DEPTH_COMPONENT": ("D",),
}

#: The "format type" of NV_texture_shader's table 3.15: which client pixel group feeds it.
FORMAT_TYPE: dict[str, str] = {
    "ALPHA": "RGBA", "LUMINANCE": "RGBA", "LUMINANCE_ALPHA": "RGBA", "INTENSITY": "RGBA",
    "RGB": "RGBA", "RGBA": "RGBA", "HILO": "HILO", "DSDT": "DSDT", "DSDT_MAG": "DSDT_MAG",
    "DSDT_MAG_INTENSITY": "DSDT_MAG_VIB", "DEPTH_COMPONENT": "DEPTH",
}

#: Which element of the expanded client group (R,G,B,A / HI,LO / DS,DT,MAG,VIB) becomes each
#: internal component (table 3.15); the same indices pick components of the border values
#: (NV_texture_shader 3.8.5: border values "interpreted ... in a manner consistent with
#: table 3.15", hi/lo = first/second, ds, dt, mag, vib = first..fourth).
SELECT: dict[str, tuple[int, ...]] = {
    "ALPHA": (3,), "LUMINANCE": (0,), "LUMINANCE_ALPHA": (0, 3), "INTENSITY": (0,),
    "RGB": (0, 1, 2), "RGBA": (0, 1, 2, 3), "HILO": (0, 1), "DSDT": (0, 1),
    "DSDT_MAG": (0, 1, 2), "DSDT_MAG_INTENSITY": (0, 1, 2, 3), "DEPTH_COMPONENT": (0,),
}


@dataclass(frozen=True)
class InternalFormat:
    """One internal format: its base format and the storage of each component.

    Attributes
    ----------
    enum : int
        The internalformat enumerant it was looked up by (the first name for aliases).
    base : str
        Base internal format name, a key of :data:`BASE_COMPONENTS`.
    kinds : tuple of str
        Per component: ``"u"`` unsigned normalised, ``"s"`` signed normalised,
        ``"f32"`` float32, ``"f16"`` float16.
    bits : tuple of int
        Per component storage bits (sign included for ``"s"``; 32/16 for floats).
    """

    enum: int
    base: str
    kinds: tuple[str, ...]
    bits: tuple[int, ...]

    @property
    def components(self) -> tuple[str, ...]:
        return BASE_COMPONENTS[self.base]

    @property
    def ncomp(self) -> int:
        return len(BASE_COMPONENTS[self.base])

    @property
    def format_type(self) -> str:
        return FORMAT_TYPE[self.base]

    @property
    def signed(self) -> tuple[bool, ...]:
        return tuple(k == "s" for k in self.kinds)

    @property
    def is_float(self) -> bool:
        return self.kinds[0] in ("f32", "f16")


def _fmt(base: str, spec: str | tuple[str, ...], bits: int | tuple[int, ...]) -> tuple:
    n = len(BASE_COMPONENTS[base])
    kinds = (spec,) * n if isinstance(spec, str) else tuple(spec)
    b = (bits,) * n if isinstance(bits, int) else tuple(bits)
    return base, kinds, b


# Unsized formats are stored with 8 bits (16 for HILO, as NV_texture_shader asks HILO to be
# kept at high precision); sized formats at exactly the bits of table 3.16.
_TABLE: dict[int, tuple] = {
    # base formats and the GL 1.0 numbers 1..4
    gl.ALPHA: _fmt("ALPHA", "u", 8),
    gl.LUMINANCE: _fmt("LUMINANCE", "u", 8),
    1: _fmt("LUMINANCE", "u", 8),
    gl.LUMINANCE_ALPHA: _fmt("LUMINANCE_ALPHA", "u", 8),
    2: _fmt("LUMINANCE_ALPHA", "u", 8),
    gl.INTENSITY: _fmt("INTENSITY", "u", 8),
    gl.RGB: _fmt("RGB", "u", 8),
    3: _fmt("RGB", "u", 8),
    gl.RGBA: _fmt("RGBA", "u", 8),
    4: _fmt("RGBA", "u", 8),
    # generic compressed formats: the GL has no specific compressed format, so they are
    # replaced by the base format (3.8.1)
    gl.COMPRESSED_ALPHA: _fmt("ALPHA", "u", 8),
    gl.COMPRESSED_LUMINANCE: _fmt("LUMINANCE", "u", 8),
    gl.COMPRESSED_INTENSITY: _fmt("INTENSITY", "u", 8),
    gl.COMPRESSED_RGB: _fmt("RGB", "u", 8),
    gl.COMPRESSED_RGBA: _fmt("RGBA", "u", 8),
    # table 3.16
    gl.ALPHA4: _fmt("ALPHA", "u", 4), gl.ALPHA8: _fmt("ALPHA", "u", 8),
    gl.ALPHA12: _fmt("ALPHA", "u", 12), gl.ALPHA16: _fmt("ALPHA", "u", 16),
    gl.LUMINANCE4: _fmt("LUMINANCE", "u", 4), gl.LUMINANCE8: _fmt("LUMINANCE", "u", 8),
    gl.LUMINANCE12: _fmt("LUMINANCE", "u", 12), gl.LUMINANCE16: _fmt("LUMINANCE", "u", 16),
    gl.LUMINANCE4_ALPHA4: _fmt("LUMINANCE_ALPHA", "u", 4),
    gl.LUMINANCE6_ALPHA2: _fmt("LUMINANCE_ALPHA", "u", (6, 2)),
    gl.LUMINANCE8_ALPHA8: _fmt("LUMINANCE_ALPHA", "u", 8),
    gl.LUMINANCE12_ALPHA4: _fmt("LUMINANCE_ALPHA", "u", (12, 4)),
    gl.LUMINANCE12_ALPHA12: _fmt("LUMINANCE_ALPHA", "u", 12),
    gl.LUMINANCE16_ALPHA16: _fmt("LUMINANCE_ALPHA", "u", 16),
    gl.INTENSITY4: _fmt("INTENSITY", "u", 4), gl.INTENSITY8: _fmt("INTENSITY", "u", 8),
    gl.INTENSITY12: _fmt("INTENSITY", "u", 12), gl.INTENSITY16: _fmt("INTENSITY", "u", 16),
    gl.R3_G3_B2: _fmt("RGB", "u", (3, 3, 2)),
    gl.RGB4: _fmt("RGB", "u", 4), gl.RGB5: _fmt("RGB", "u", 5), gl.RGB8: _fmt("RGB", "u", 8),
    gl.RGB10: _fmt("RGB", "u", 10), gl.RGB12: _fmt("RGB", "u", 12),
    gl.RGB16: _fmt("RGB", "u", 16),
    gl.RGBA2: _fmt("RGBA", "u", 2), gl.RGBA4: _fmt("RGBA", "u", 4),
    gl.RGB5_A1: _fmt("RGBA", "u", (5, 5, 5, 1)), gl.RGBA8: _fmt("RGBA", "u", 8),
    gl.RGB10_A2: _fmt("RGBA", "u", (10, 10, 10, 2)), gl.RGBA12: _fmt("RGBA", "u", 12),
    gl.RGBA16: _fmt("RGBA", "u", 16),
    # NV_texture_shader (asterisked sizes are signed)
    gl.HILO_NV: _fmt("HILO", "u", 16), gl.HILO16_NV: _fmt("HILO", "u", 16),
    gl.SIGNED_HILO_NV: _fmt("HILO", "s", 16), gl.SIGNED_HILO16_NV: _fmt("HILO", "s", 16),
    gl.SIGNED_RGBA_NV: _fmt("RGBA", "s", 8), gl.SIGNED_RGBA8_NV: _fmt("RGBA", "s", 8),
    gl.SIGNED_RGB_UNSIGNED_ALPHA_NV: _fmt("RGBA", ("s", "s", "s", "u"), 8),
    gl.SIGNED_RGB8_UNSIGNED_ALPHA8_NV: _fmt("RGBA", ("s", "s", "s", "u"), 8),
    gl.SIGNED_RGB_NV: _fmt("RGB", "s", 8), gl.SIGNED_RGB8_NV: _fmt("RGB", "s", 8),
    gl.SIGNED_LUMINANCE_NV: _fmt("LUMINANCE", "s", 8),
    gl.SIGNED_LUMINANCE8_NV: _fmt("LUMINANCE", "s", 8),
    gl.SIGNED_LUMINANCE_ALPHA_NV: _fmt("LUMINANCE_ALPHA", "s", 8),
    gl.SIGNED_LUMINANCE8_ALPHA8_NV: _fmt("LUMINANCE_ALPHA", "s", 8),
    gl.SIGNED_ALPHA_NV: _fmt("ALPHA", "s", 8), gl.SIGNED_ALPHA8_NV: _fmt("ALPHA", "s", 8),
    gl.SIGNED_INTENSITY_NV: _fmt("INTENSITY", "s", 8),
    gl.SIGNED_INTENSITY8_NV: _fmt("INTENSITY", "s", 8),
    gl.DSDT_NV: _fmt("DSDT", "s", 8), gl.DSDT8_NV: _fmt("DSDT", "s", 8),
    gl.DSDT_MAG_NV: _fmt("DSDT_MAG", ("s", "s", "u"), 8),
    gl.DSDT8_MAG8_NV: _fmt("DSDT_MAG", ("s", "s", "u"), 8),
    gl.DSDT_MAG_INTENSITY_NV: _fmt("DSDT_MAG_INTENSITY", ("s", "s", "u", "u"), 8),
    gl.DSDT8_MAG8_INTENSITY8_NV: _fmt("DSDT_MAG_INTENSITY", ("s", "s", "u", "u"), 8),
    # NV_texture_shader3
    gl.HILO8_NV: _fmt("HILO", "u", 8), gl.SIGNED_HILO8_NV: _fmt("HILO", "s", 8),
    # ATI_texture_float (same values as ARB_texture_float's *32F_ARB / *16F_ARB)
    gl.RGBA_FLOAT32_ATI: _fmt("RGBA", "f32", 32), gl.RGB_FLOAT32_ATI: _fmt("RGB", "f32", 32),
    gl.ALPHA_FLOAT32_ATI: _fmt("ALPHA", "f32", 32),
    gl.INTENSITY_FLOAT32_ATI: _fmt("INTENSITY", "f32", 32),
    gl.LUMINANCE_FLOAT32_ATI: _fmt("LUMINANCE", "f32", 32),
    gl.LUMINANCE_ALPHA_FLOAT32_ATI: _fmt("LUMINANCE_ALPHA", "f32", 32),
    gl.RGBA_FLOAT16_ATI: _fmt("RGBA", "f16", 16), gl.RGB_FLOAT16_ATI: _fmt("RGB", "f16", 16),
    gl.ALPHA_FLOAT16_ATI: _fmt("ALPHA", "f16", 16),
    gl.INTENSITY_FLOAT16_ATI: _fmt("INTENSITY", "f16", 16),
    gl.LUMINANCE_FLOAT16_ATI: _fmt("LUMINANCE", "f16", 16),
    gl.LUMINANCE_ALPHA_FLOAT16_ATI: _fmt("LUMINANCE_ALPHA", "f16", 16),
    # GL 1.4 table 3.16 (ARB_depth_texture): unsigned normalised depth. The unsized format
    # gets 24 bits, the depth precision of the GeForce3/4 depth textures.
    gl.DEPTH_COMPONENT: _fmt("DEPTH_COMPONENT", "u", 24),
    gl.DEPTH_COMPONENT16: _fmt("DEPTH_COMPONENT", "u", 16),
    gl.DEPTH_COMPONENT24: _fmt("DEPTH_COMPONENT", "u", 24),
    gl.DEPTH_COMPONENT32: _fmt("DEPTH_COMPONENT", "u", 32),
}


def internal_format(internalformat: int) -> InternalFormat:
    """Look up an internalformat argument of TexImage.

    Parameters
    ----------
    internalformat : int
        A base, sized, generic-compressed, NV_texture_shader or float internal format, or
        1..4.

    Returns
    -------
    InternalFormat

    Raises
    ------
    GLError
        INVALID_VALUE for anything else (3.8.1: "Specifying a value for internalformat that
        is not one of the above values generates the error INVALID_VALUE"). Specific
        compressed formats are not emulated and are refused the same way.
    """
    try:
        base, kinds, bits = _TABLE[int(internalformat)]
    except (KeyError, TypeError, ValueError):
        raise GLError(gl.INVALID_VALUE,
                      f"internalformat {gl.name(int(internalformat))} is not a supported "
                      "internal format") from None
    return InternalFormat(int(internalformat), base, kinds, bits)


#: Client pixel formats: (pixel group, positions in the expanded group of each element).
#: Pixel group RGBA expands to (R, G, B, A) with R, G, B = 0 and A = 1 for missing elements
#: (3.6.4 "final expansion to RGBA"); LUMINANCE copies L to R, G and B (3.6.4 "conversion to
#: RGB"). HILO and texture-offset groups have no expansion (NV_texture_shader), nor has the
#: DEPTH_COMPONENT group (one depth value per pixel).
PIXEL_FORMATS: dict[int, tuple[str, tuple[int, ...]]] = {
    gl.RED: ("RGBA", (0,)), gl.GREEN: ("RGBA", (1,)), gl.BLUE: ("RGBA", (2,)),
    gl.ALPHA: ("RGBA", (3,)), gl.RGB: ("RGBA", (0, 1, 2)), gl.RGBA: ("RGBA", (0, 1, 2, 3)),
    gl.BGR: ("RGBA", (2, 1, 0)), gl.BGRA: ("RGBA", (2, 1, 0, 3)),
    gl.LUMINANCE: ("RGBA", (-1,)), gl.LUMINANCE_ALPHA: ("RGBA", (-1, 3)),
    gl.HILO_NV: ("HILO", (0, 1)), gl.DSDT_NV: ("DSDT", (0, 1)),
    gl.DSDT_MAG_NV: ("DSDT_MAG", (0, 1, 2)), gl.DSDT_MAG_VIB_NV: ("DSDT_MAG_VIB", (0, 1, 2, 3)),
    gl.DEPTH_COMPONENT: ("DEPTH", (0,)),
}

#: Client types: (NumPy dtype, kind of the table 2.6 conversion, bits).
PIXEL_TYPES: dict[int, tuple[np.dtype, str, int]] = {
    gl.UNSIGNED_BYTE: (np.dtype(np.uint8), "u", 8),
    gl.BYTE: (np.dtype(np.int8), "s", 8),
    gl.UNSIGNED_SHORT: (np.dtype(np.uint16), "u", 16),
    gl.SHORT: (np.dtype(np.int16), "s", 16),
    gl.UNSIGNED_INT: (np.dtype(np.uint32), "u", 32),
    gl.INT: (np.dtype(np.int32), "s", 32),
    gl.FLOAT: (np.dtype(np.float32), "f", 32),
}


def pixel_format(format: int) -> tuple[str, tuple[int, ...]]:
    """Look up a client ``format``; INVALID_ENUM if it is not a texture image format."""
    try:
        return PIXEL_FORMATS[int(format)]
    except KeyError:
        raise GLError(gl.INVALID_ENUM,
                      f"format {gl.name(int(format))} is not allowed for texture images") from None


def pixel_type(type: int) -> tuple[np.dtype, str, int]:
    """Look up a client ``type``; INVALID_ENUM if it is not supported."""
    try:
        return PIXEL_TYPES[int(type)]
    except KeyError:
        raise GLError(gl.INVALID_ENUM, f"type {gl.name(int(type))} is not supported") from None


def check_format_match(fmt: InternalFormat, format: int) -> None:
    """NV_texture_shader's INVALID_OPERATION rule: the client format's pixel group must be the
    internal format's format type (HILO data only into HILO formats and so on). GL 1.4 3.8.1
    has the same rule for depth: DEPTH_COMPONENT data only into, and only, depth formats."""
    group, _ = pixel_format(format)
    if group != fmt.format_type:
        raise GLError(gl.INVALID_OPERATION,
                      f"format {gl.name(int(format))} does not match internal format "
                      f"{gl.name(fmt.enum)} (format type {fmt.format_type})")


def client_to_float(data: np.ndarray, kind: str, bits: int) -> np.ndarray:
    """Table 2.6: client component values to float64.

    Unsigned c -> c / (2^b - 1); signed c -> (2c + 1) / (2^b - 1); float unchanged.
    """
    if kind == "f":
        return data.astype(np.float64)
    scale = float(2**bits - 1)
    if kind == "u":
        return data.astype(np.float64) / scale
    return (2.0 * data.astype(np.float64) + 1.0) / scale


def convert_pixels(data: np.ndarray, npix: int, format: int, type: int,
                   fmt: InternalFormat) -> np.ndarray:
    """Convert client pixel data to texels of an internal format.

    Parameters
    ----------
    data : ndarray or None
        ``npix`` groups of the client ``format``'s elements, tightly packed, first group the
        lower-left-back corner (any shape with ``npix * n_elements`` items of the dtype of
        ``type``: uint8 for UNSIGNED_BYTE, int8 for BYTE, uint16, int16, uint32, int32,
        float32 for FLOAT). ``None`` gives unspecified contents (here zeros).
    npix : int
        Number of pixel groups.
    format, type : int
        Client format and type enumerants.
    fmt : InternalFormat
        Target internal format.

    Returns
    -------
    ndarray of float32, shape (npix, fmt.ncomp)

    Notes
    -----
    Pipeline: table 2.6 conversion; expansion to the pixel group (RGBA expansion with
    missing R, G, B = 0, A = 1; luminance copied to R, G, B); clamp of each component to
    [0,1] if unsigned or [-1,1] if signed (3.8.1 as amended by NV_texture_shader; float
    internal formats are not clamped); selection by table 3.15; rounding to the component
    precision (:func:`quantize`). Exception: BYTE (SHORT) data into an 8-bit (16-bit) signed
    component is copied as the integer k itself, value k / 2^(b-1), as NVIDIA drivers did;
    the table 2.6 route would turn byte 0 into 1/128.
    """
    group, positions = pixel_format(format)
    dtype, tkind, tbits = pixel_type(type)
    check_format_match(fmt, format)
    nel = len(positions)
    out = np.zeros((npix, fmt.ncomp), dtype=np.float32)
    if data is None:
        return out
    arr = np.asarray(data)
    if arr.dtype != dtype:
        raise ValueError(f"data has dtype {arr.dtype}, but type {gl.name(int(type))} needs "
                         f"{dtype}")
    if arr.size != npix * nel:
        raise ValueError(f"data has {arr.size} values, but {npix} pixels of format "
                         f"{gl.name(int(format))} need {npix * nel}")
    raw = arr.reshape(npix, nel)
    vals = client_to_float(raw, tkind, tbits)
    full = np.zeros((npix, 4), dtype=np.float64)
    if group == "RGBA":
        full[:, 3] = 1.0
    for e, pos in enumerate(positions):
        if pos == -1:
            full[:, 0] = full[:, 1] = full[:, 2] = vals[:, e]
        else:
            full[:, pos] = vals[:, e]
    raw_full = None
    if tkind == "s":
        # the integers themselves, for the direct signed copy
        raw_full = np.zeros((npix, 4), dtype=np.float64)
        for e, pos in enumerate(positions):
            if pos == -1:
                raw_full[:, 0] = raw_full[:, 1] = raw_full[:, 2] = raw[:, e]
            else:
                raw_full[:, pos] = raw[:, e]
    for c, src in enumerate(SELECT[fmt.base]):
        kind, bits = fmt.kinds[c], fmt.bits[c]
        if kind == "s" and tkind == "s" and tbits == bits and raw_full is not None \
                and src in _positions_set(positions):
            out[:, c] = (raw_full[:, src] / float(2 ** (bits - 1))).astype(np.float32)
            continue
        v = full[:, src]
        if kind == "u":
            v = np.clip(v, 0.0, 1.0)
        elif kind == "s":
            v = np.clip(v, -1.0, 1.0)
        out[:, c] = quantize(v, kind, bits)
    return out


def _positions_set(positions: tuple[int, ...]) -> set[int]:
    s = set()
    for p in positions:
        s.update((0, 1, 2) if p == -1 else (p,))
    return s


def border_components(values: np.ndarray, fmt: InternalFormat) -> np.ndarray:
    """The border value of each internal component, float32 (ncomp,).

    NV_texture_shader 3.8.5: the four TEXTURE_BORDER_VALUES are interpreted by table 3.15
    and clamped to [0,1] for unsigned and [-1,1] for signed components. Float formats take
    them unclamped. Border values are not rounded to the texel precision.
    """
    out = np.empty(fmt.ncomp, dtype=np.float32)
    for c, src in enumerate(SELECT[fmt.base]):
        v = np.float32(values[src])
        if fmt.kinds[c] == "u":
            v = np.clip(v, np.float32(0), np.float32(1))
        elif fmt.kinds[c] == "s":
            v = np.clip(v, np.float32(-1), np.float32(1))
        out[c] = v
    return out

__getattr__ = renamed(__name__, {"quantise": "gpuemu.runtime.quantizers:quantize",
                                 "requantise": "gpuemu.runtime.quantizers:requantize"})
