"""The packed, plain-array form of a complete texture that both samplers read.

:meth:`gpuemu.texture.Texture.packed` builds a :class:`PackedTexture`; the NumPy sampler
(:mod:`gpuemu.texture.sampling`) and the per-lane Numba functions
(:mod:`gpuemu.texture.kernels`) take its four arrays, so a compiled fragment kernel passes
them as ordinary arguments (textures are data, not part of a kernel's cache key).

Layout
------
``texels`` : float32 (T, C)
    Every stored texel of every face and level, border included, C = number of internal
    components of the base format. Image (face f, level base + l) starts at row
    ``levels[f * L + l, 0]`` and is stored x fastest, then y, then z, with its border
    (``bs`` texels on each side of each axis the image has: 1D images have no border in y
    and z, 2D images none in z).
``levels`` : int64 (F * L, 4)
    Per image: row offset, width, height, depth, all without border. F = 6 faces for cube
    maps (POSITIVE_X, NEGATIVE_X, POSITIVE_Y, NEGATIVE_Y, POSITIVE_Z, NEGATIVE_Z), else 1.
    L = q - levelbase + 1 images per face: only the levels a lookup can reach.
``iparams`` : int64 (N_IPARAMS,)
    Integer state, indexed by the ``IP_*`` constants.
``fparams`` : float32 (N_FPARAMS,)
    Border values of the C components (``FP_BORDER`` + c), the switch-over point c, lodmin
    and lodmax.

Depth comparison (GL 1.4 3.8.14, ARB_shadow): ``iparams[IP_COMPARE]`` is ``COMPARE_NONE``, or
``COMPARE_LEQUAL`` / ``COMPARE_GEQUAL`` for a DEPTH_COMPONENT texture whose
TEXTURE_COMPARE_MODE is COMPARE_R_TO_TEXTURE. Then every texel (border values included) a
lookup reads is replaced by the result of comparing R = clamp(r, 0, 1) with it, 1.0 or 0.0,
before the filter weights apply; r is the third coordinate of the lookup (depth textures
are 1D, 2D or rectangles, whose lookups make no other use of it; 3D lookups never compare).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import gl

# iparams indices
IP_DIMS = 0        # 1, 2 or 3 (cube maps and rectangles: 2)
IP_CUBE = 1        # 1 for TEXTURE_CUBE_MAP
IP_RECT = 2        # 1 for TEXTURE_RECTANGLE_NV (unnormalised coordinates)
IP_NLEVELS = 3     # L
IP_BASE = 4        # levelbase
IP_Q = 5           # q = min(p, levelmax)
IP_BORDER = 6      # bs, 0 or 1
IP_MIN_FILTER = 7  # FILTER_* code
IP_MAG_FILTER = 8
IP_WRAP_S = 9      # WRAP_* code
IP_WRAP_T = 10
IP_WRAP_R = 11
IP_WEIGHT_BITS = 12  # 0: exact float32 weights; b > 0: weights rounded to b fraction bits
IP_NCOMP = 13
IP_COMPARE = 14    # COMPARE_* code
N_IPARAMS = 15

# fparams indices
FP_BORDER = 0      # 4 slots, the first C used
FP_C = 4           # minification / magnification switch-over point
FP_MIN_LOD = 5
FP_MAX_LOD = 6
N_FPARAMS = 7

# depth comparison codes
COMPARE_NONE = 0
COMPARE_LEQUAL = 1   # 1.0 where R <= Dt
COMPARE_GEQUAL = 2   # 1.0 where R >= Dt

COMPARE_CODES = {gl.LEQUAL: COMPARE_LEQUAL, gl.GEQUAL: COMPARE_GEQUAL}

# filter codes
FILTER_NEAREST = 0
FILTER_LINEAR = 1
FILTER_NEAREST_MIPMAP_NEAREST = 2
FILTER_LINEAR_MIPMAP_NEAREST = 3
FILTER_NEAREST_MIPMAP_LINEAR = 4
FILTER_LINEAR_MIPMAP_LINEAR = 5

FILTER_CODES = {
    gl.NEAREST: FILTER_NEAREST, gl.LINEAR: FILTER_LINEAR,
    gl.NEAREST_MIPMAP_NEAREST: FILTER_NEAREST_MIPMAP_NEAREST,
    gl.LINEAR_MIPMAP_NEAREST: FILTER_LINEAR_MIPMAP_NEAREST,
    gl.NEAREST_MIPMAP_LINEAR: FILTER_NEAREST_MIPMAP_LINEAR,
    gl.LINEAR_MIPMAP_LINEAR: FILTER_LINEAR_MIPMAP_LINEAR,
}

# wrap codes
WRAP_REPEAT = 0
WRAP_CLAMP = 1
WRAP_CLAMP_TO_EDGE = 2
WRAP_CLAMP_TO_BORDER = 3
WRAP_MIRRORED_REPEAT = 4

WRAP_CODES = {
    gl.REPEAT: WRAP_REPEAT, gl.CLAMP: WRAP_CLAMP, gl.CLAMP_TO_EDGE: WRAP_CLAMP_TO_EDGE,
    gl.CLAMP_TO_BORDER: WRAP_CLAMP_TO_BORDER, gl.MIRRORED_REPEAT: WRAP_MIRRORED_REPEAT,
}


class PackedTexture(NamedTuple):
    """Plain arrays of a complete texture; see the module docstring for the layout.

    Attributes
    ----------
    texels : ndarray of float32, shape (T, C)
    levels : ndarray of int64, shape (F * L, 4)
    iparams : ndarray of int64, shape (N_IPARAMS,)
    fparams : ndarray of float32, shape (N_FPARAMS,)
    """

    texels: np.ndarray
    levels: np.ndarray
    iparams: np.ndarray
    fparams: np.ndarray

    @property
    def ncomp(self) -> int:
        return int(self.iparams[IP_NCOMP])
