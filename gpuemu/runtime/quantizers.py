"""The numeric quantizers: values stored at the precision of a fixed-point register, a
framebuffer, a texture format or a filter weight (public through :mod:`gpuemu.runtime`).

One definition each, read by every stage that stores at that precision: the register
combiners (:func:`quantize9`), the ATI fragment shader (:func:`quantize12`), the framebuffer
(:func:`quantize_unorm8`, :func:`quantize_depth`), the texture environment's optional stage
precision (:func:`quantize_unorm`), the texture formats (:func:`quantize`,
:func:`requantize`) and the samplers' filter weights (:func:`quantize_weight`). Every rounding
is round half up, computed where it is exact (float64 for the fixed-point steps), so NumPy and
Numba give the same bits. The ``*_scalar`` forms and :func:`quantize_weight` are also compiled
into Numba kernels (same operations).
"""
from __future__ import annotations

import numpy as np

__all__ = ["quantize9", "quantize9_scalar", "quantize12", "quantize12_scalar", "clamp01_f32",
           "quantize_unorm8", "quantize_depth", "quantize_unorm", "quantize", "requantize",
           "quantize_weight"]

_F0 = np.float32(0.0)
_F1 = np.float32(1.0)
_FHALF = np.float32(0.5)


# ------------------------------------------------------------------ fixed-point registers
def quantize9(x):
    """NV10/NV20 register precision: the nearest k/255 with k in [-256, 255].

    Rounding rule (NVIDIA did not document it; this is our choice, FAITHFULNESS 57): round
    half up, k = floor(255 x + 1/2), then clamp k to [-256, 255]. Computed in float64, where
    255 x + 1/2 and the floor are exact, so the result is the correctly rounded float32 of
    k/255 on every executor. NaN stays NaN.
    """
    k = np.floor(np.asarray(x, np.float64) * 255.0 + 0.5)
    k = np.minimum(np.maximum(k, -256.0), 255.0)
    return (k / 255.0).astype(np.float32)


def quantize9_scalar(x):
    """:func:`quantize9` for one float32 scalar (the compiled kernels' form; same operations)."""
    k = np.floor(np.float64(x) * 255.0 + 0.5)
    k = np.minimum(np.maximum(k, -256.0), 255.0)
    return np.float32(k / 255.0)


def quantize12(x):
    """Hardware precision (our documented assumption for the R200): 16-bit signed fixed point
    with 12 fraction bits, k/4096 with k in [-32768, 32767], round half up. Exact in float64.
    """
    k = np.floor(np.asarray(x, np.float64) * 4096.0 + 0.5)
    k = np.minimum(np.maximum(k, -32768.0), 32767.0)
    return (k / 4096.0).astype(np.float32)


def quantize12_scalar(x):
    """:func:`quantize12` for one float32 scalar (the compiled kernels' form; same operations)."""
    k = np.floor(np.float64(x) * 4096.0 + 0.5)
    k = np.minimum(np.maximum(k, -32768.0), 32767.0)
    return np.float32(k / 4096.0)


# ------------------------------------------------------------------ framebuffer
def clamp01_f32(c: np.ndarray) -> np.ndarray:
    """Clamp float32 values to [0, 1]; NaN becomes 0 (as a fixed-point conversion would)."""
    # fmax returns the non-NaN operand, so NaN -> 0.
    t = np.asarray(np.fmax(np.asarray(c, dtype=np.float32), np.float32(0)))
    return np.minimum(t, np.float32(1), out=t)


def quantize_unorm8(c: np.ndarray) -> np.ndarray:
    """Round color components to the nearest 8-bit value (section 2.13.9), uint8.

    The product ``c * 255`` of a float32 and 255 is exact in float64, so this is exactly
    round-half-up of the real value (0.5 -> 128). NaN -> 0.
    """
    t = clamp01_f32(c).astype(np.float64)
    t *= 255.0
    t += 0.5
    np.floor(t, out=t)
    return t.astype(np.uint8)


def quantize_depth(z: np.ndarray, bits: int) -> np.ndarray:
    """Window depth in [0, 1] to the ``bits``-bit fixed-point value, uint32 (section 2.10.1).

    z is clamped to [0, 1] first (NaN -> 0) and rounded to nearest (half up); for up to 29 bits
    the product is exact in float64.
    """
    z = np.asarray(z, dtype=np.float32).astype(np.float64)
    z = np.where(z > 0, np.minimum(z, 1.0), 0.0)
    scale = float((1 << bits) - 1)
    return np.floor(z * scale + 0.5).astype(np.uint32)


def _clamp01(v: np.ndarray) -> np.ndarray:
    # NaN -> 0, like a conversion to fixed point.
    return np.where(v > _F0, np.minimum(v, _F1), _F0).astype(np.float32)


def quantize_unorm(c: np.ndarray, bits: int | None) -> np.ndarray:
    """Round values in [0, 1] to the nearest k / (2^bits - 1) (half up); None: unchanged."""
    if bits is None:
        return c
    if not 1 <= int(bits) <= 16:
        raise ValueError(f"stage_bits must be in 1..16 or None, got {bits}")
    m = float((1 << int(bits)) - 1)
    k = np.floor(_clamp01(c).astype(np.float64) * m + 0.5)
    return (k / m).astype(np.float32)


# ------------------------------------------------------------------ texture formats
def quantize(values: np.ndarray, kind: str, bits: int) -> np.ndarray:
    """Store float64 component values at a texture component's precision.

    Parameters
    ----------
    values : ndarray of float64, any shape
        Already clamped to the component's range (unsigned [0,1], signed [-1,1]).
    kind, bits : str, int
        Component storage (see :class:`gpuemu.texture.InternalFormat`).

    Returns
    -------
    ndarray of float32, same shape
        ``"u"``: float32(k / (2^b - 1)) with k = floor(v (2^b - 1) + 1/2) (round to nearest,
        halves up, so 0.5 in 8 bits is 128/255). ``"s"``: k / 2^(b-1) with
        k = clamp(floor(v 2^(b-1) + 1/2), -2^(b-1), 2^(b-1) - 1). ``"f32"``: float32(v).
        ``"f16"``: v rounded to half precision.
    """
    if kind == "u":
        scale = float(2**bits - 1)
        k = np.floor(values * scale + 0.5)
        return (k / scale).astype(np.float32)
    if kind == "s":
        half = float(2 ** (bits - 1))
        k = np.clip(np.floor(values * half + 0.5), -half, half - 1.0)
        return (k / half).astype(np.float32)
    if kind == "f16":
        with np.errstate(over="ignore"):
            return values.astype(np.float16).astype(np.float32)
    with np.errstate(over="ignore"):
        return values.astype(np.float32)


def requantize(values: np.ndarray, fmt) -> np.ndarray:
    """Clamp float64 component values (..., C) to each component's range and store them at
    its precision (:func:`quantize`); float32 (..., C). ``fmt`` is a
    :class:`gpuemu.texture.InternalFormat` (``ncomp``, ``kinds``, ``bits``). Used for derived
    mipmap levels."""
    out = np.empty(values.shape, dtype=np.float32)
    for c in range(fmt.ncomp):
        v = values[..., c]
        if fmt.kinds[c] == "u":
            v = np.clip(v, 0.0, 1.0)
        elif fmt.kinds[c] == "s":
            v = np.clip(v, -1.0, 1.0)
        out[..., c] = quantize(v, fmt.kinds[c], fmt.bits[c])
    return out


# ------------------------------------------------------------------ filter weights
def quantize_weight(a, bits):
    """Round a filter weight to ``bits`` fraction bits (FAITHFULNESS 81); unchanged for
    ``bits <= 0``. One body for float32 arrays (the NumPy sampler) and float32 scalars (the
    compiled sampler, :mod:`gpuemu.texture.kernels`, which jit-compiles this function)."""
    if bits <= 0:
        return a
    scale = np.float32(1 << bits)
    return np.floor(a * scale + _FHALF) / scale
