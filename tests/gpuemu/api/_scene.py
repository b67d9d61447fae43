"""A small scene for the entry-point tests: a quad over the whole window with per-vertex
colours, secondary colours, fog coordinates and texture coordinates."""
import numpy as np

from gpuemu import Context, gl

W = H = 6
POS = np.array([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]], np.float32)
# texture coordinates s, t over [0, 1] (q = 1), r and q per unit below
ST = (POS + 1) / 2


def context(**kw) -> Context:
    kw.setdefault("color", "float32")
    kw.setdefault("depth", False)
    return Context(W, H, **kw)


def quad(ctx, color=(1, 1, 1, 1), secondary=(0, 0, 0), fog_coord=None, texcoord=None):
    n = POS.shape[0]
    col = np.broadcast_to(np.asarray(color, np.float32), (n, len(color)))
    sec = np.broadcast_to(np.asarray(secondary, np.float32), (n, len(secondary)))
    if texcoord is None:
        texcoord = {u: np.c_[ST, np.full(n, 0.5), np.ones(n)] for u in range(6)}
    fc = None if fog_coord is None else np.full(n, fog_coord, np.float32)
    return ctx.draw(gl.TRIANGLES, POS, color=col, secondary_color=sec, texcoord=texcoord,
                    fog_coord=fc)


def pixels(ctx) -> np.ndarray:
    return ctx.ReadPixels(0, 0, W, H, gl.RGBA, gl.FLOAT)


def texture_2d(ctx, unit, texels, internal=gl.RGBA8, fmt=gl.RGBA, name=None):
    """Bind a single-level NEAREST 2D texture (texels (h, w, c) float) to ``unit``."""
    if name is None:
        name = int(ctx.GenTextures(1)[0])
    h, w = texels.shape[:2]
    ctx.ActiveTexture(gl.TEXTURE0 + unit)
    ctx.BindTexture(gl.TEXTURE_2D, name)
    ctx.TexImage2D(gl.TEXTURE_2D, 0, internal, w, h, 0, fmt, gl.FLOAT,
                   np.ascontiguousarray(texels, np.float32))
    for p, v in ((gl.TEXTURE_MIN_FILTER, gl.NEAREST), (gl.TEXTURE_MAG_FILTER, gl.NEAREST),
                 (gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE), (gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE)):
        ctx.TexParameteri(gl.TEXTURE_2D, p, v)
    ctx.ActiveTexture(gl.TEXTURE0)
    return name


def errors(ctx) -> list:
    """Every recorded error code, oldest first (GetError until NO_ERROR)."""
    out = []
    while True:
        e = ctx.GetError()
        if e == gl.NO_ERROR:
            return out
        out.append(e)
