"""Textures: images at their format's precision, sampler state, completeness and lookups.

GL 1.4 section 3.8 with EXT_texture3D, ARB_texture_cube_map, NV_texture_rectangle,
ARB_texture_border_clamp, NV_texture_shader formats, ATI_texture_float and depth textures
with their comparison (3.8.5, 3.8.14; ARB_depth_texture, ARB_shadow). See docs/textures.md.

``Texture(target)`` is the texture object; ``without_compare(tex)`` the view of it that the
stages ignoring ARB_shadow sample; ``Texture.sample(coords, lod)`` the vectorised lookup;
``Texture.packed()`` the plain arrays for :func:`gpuemu.texture.kernels.sample`, the per-lane
Numba lookup; ``to_rgba`` the expansion to RGBA by the consumer's table.
"""

from __future__ import annotations

from ..errors import GLError
from .formats import BASE_COMPONENTS, InternalFormat, internal_format
from .packed import PackedTexture
from .rgba import to_rgba
from .texture import CUBE_FACES, Image, IncompleteTextureError, Texture, without_compare

__all__ = ["BASE_COMPONENTS", "CUBE_FACES", "GLError", "Image", "IncompleteTextureError",
           "InternalFormat", "PackedTexture", "Texture", "internal_format", "to_rgba",
           "without_compare"]
