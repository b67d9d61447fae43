"""GL helpers shared by the paths."""
from __future__ import annotations

import numpy as np

from gpuemu import gl

__all__ = ["upload_3d", "CLAMP_LINEAR"]

CLAMP_LINEAR = ((gl.TEXTURE_MIN_FILTER, gl.LINEAR), (gl.TEXTURE_MAG_FILTER, gl.LINEAR),
                (gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE), (gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE),
                (gl.TEXTURE_WRAP_R, gl.CLAMP_TO_EDGE))


def upload_3d(ctx, unit: int, name: int, internalformat: int, texels: np.ndarray,
              params=CLAMP_LINEAR) -> None:
    """Bind texture ``name`` to TEXTURE_3D of ``unit`` and load ``texels`` (depth, height,
    width, channels), single level, with ``params`` (CLAMP_TO_EDGE, LINEAR by default)."""
    d, h, w, c = texels.shape
    fmt = {3: gl.RGB, 4: gl.RGBA}[c]
    ctx.ActiveTexture(gl.TEXTURE0 + unit)
    ctx.BindTexture(gl.TEXTURE_3D, int(name))
    ctx.TexImage3D(gl.TEXTURE_3D, 0, internalformat, w, h, d, 0, fmt, gl.FLOAT,
                   np.ascontiguousarray(texels, np.float32))
    for p, v in params:
        ctx.TexParameteri(gl.TEXTURE_3D, p, v)
    ctx.ActiveTexture(gl.TEXTURE0)
