"""The minimum texture of Weiler, Kraus & Ertl 2002 ("Determine Minimum (GeForce3)").

Unit 0 of the slides' texture shader looks up min(r, s, t) of the three ray parameters in a
3D texture whose texel at (r, s, t) holds (min(r,s,t), min(r,s,t), 1.0). Texel values are
taken at the texel centres ((i + 1/2) / n); the texture is RGB8 with CLAMP_TO_EDGE so ray
parameters beyond 1 ("invalid") clamp to the last texel. The lookup is exact only where min is
linear over the whole filter footprint: with LINEAR filtering the kink of min inside a texel
and the clamped half texel at the edges give an error (see :func:`min_lookup_error` and
docs/texture_shader.md); with NEAREST the error is up to half a texel everywhere.

The edge fix (:mod:`celproj.projection.edges`) uses the texel-centred variant: texel ``i``
holds ``min`` of the nodes ``i / (n - 1)``, so 0 and 1 fall on texel centres
(:func:`centred_min_texture_data`). Both are :func:`min_texels` of their nodes: one definition.
The cell projection owns the texture (it is Weiler's method, not the GL's); gpuemu's debugger
finds :func:`make_min_texture` as its ``--texture UNIT=min`` through the entry point
``gpuemu.debugger.textures`` (pyproject.toml), without gpuemu importing celproj.
"""
from __future__ import annotations

import numpy as np

from gpuemu import gl

__all__ = ["min_texels", "min_texture_data", "centred_min_texture_data", "make_min_texture",
           "make_centred_min_texture", "min_lookup_error"]


def min_texels(nodes: np.ndarray) -> np.ndarray:
    """Texels ``(m, m, 1)`` with ``m = min(r, s, t)`` of the node coordinates along each axis.

    Parameters
    ----------
    nodes : float64 (n,)
        The coordinate each texel stands for, the same on the three axes.

    Returns
    -------
    float32 (n, n, n, 3)
        Indexed [r, t, s] (depth, height, width) as TexImage3D takes them.
    """
    r, t, s = np.meshgrid(nodes, nodes, nodes, indexing="ij")
    m = np.minimum(np.minimum(r, s), t)
    return np.stack([m, m, np.ones_like(m)], axis=-1).astype(np.float32)


def min_texture_data(size: int) -> np.ndarray:
    """Texel values of the minimum texture before quantization: :func:`min_texels` of the
    texel centres ``(i + 1/2) / size``.

    Parameters
    ----------
    size : int
        Texels per axis (a power of two for TEXTURE_3D).

    Returns
    -------
    float32 (size, size, size, 3)
        Indexed [r, t, s] (depth, height, width) as TexImage3D takes them:
        (min, min, 1) with min = min of the three texel-centre coordinates.
    """
    return min_texels((np.arange(size, dtype=np.float64) + 0.5) / size)


def centred_min_texture_data(size: int) -> np.ndarray:
    """Texels of the texel-centred minimum texture (the edge fix): :func:`min_texels` of the
    nodes ``i / (size - 1)``, ``(m, m, 1)`` with ``m = min(i, j, k) / (n-1)``.

    Returns
    -------
    float32 (size, size, size, 3)
        Indexed [r, t, s] as TexImage3D takes them.
    """
    return min_texels(np.arange(size, dtype=np.float64) / (size - 1))


def make_min_texture(size: int = 32, filter: int = gl.LINEAR, internalformat: int = gl.RGB8,
                     centred: bool = False):
    """A complete :class:`gpuemu.texture.Texture` (TEXTURE_3D) holding the minimum texture.

    Parameters
    ----------
    size : int
        Texels per axis.
    filter : int
        gl.LINEAR or gl.NEAREST, used for MIN and MAG (single level, so it is complete).
    internalformat : int
        gl.RGB8 as on a GeForce3; gl.RGB16 etc. to study precision.
    centred : bool
        The texel-centred texture of the edge fix (:func:`centred_min_texture_data`).
    """
    from gpuemu.texture import Texture

    tex = Texture(gl.TEXTURE_3D)
    texels = centred_min_texture_data(size) if centred else min_texture_data(size)
    tex.tex_image_3d(gl.TEXTURE_3D, 0, internalformat, size, size, size, 0, gl.RGB, gl.FLOAT,
                     texels)
    tex.tex_parameter(gl.TEXTURE_MIN_FILTER, filter)
    tex.tex_parameter(gl.TEXTURE_MAG_FILTER, filter)
    for p in (gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R):
        tex.tex_parameter(p, gl.CLAMP_TO_EDGE)
    return tex


def make_centred_min_texture(size: int = 32, filter: int = gl.LINEAR,
                             internalformat: int = gl.RGB8):
    """:func:`make_min_texture` of the texel-centred texels (:func:`centred_min_texture_data`)."""
    return make_min_texture(size, filter, internalformat, centred=True)


def min_lookup_error(size: int, filter: int = gl.LINEAR, samples: int = 20000, seed: int = 0,
                     internalformat: int = gl.RGB8) -> dict:
    """Measure |lookup - min(s,t,r)| of the minimum texture over random points of [0,1]^3.

    Returns
    -------
    dict
        ``max`` and ``mean`` absolute error over uniform points, ``max_interior`` over points
        at least one texel away from the faces of the unit cube (kink error only).
    """
    tex = make_min_texture(size, filter, internalformat)
    rng = np.random.default_rng(seed)
    p = rng.uniform(0.0, 1.0, (samples, 3)).astype(np.float32)
    got = tex.sample(p)[:, 0].astype(np.float64)
    exact = p.astype(np.float64).min(axis=1)
    err = np.abs(got - exact)
    inner = np.all((p > 1.0 / size) & (p < 1.0 - 1.0 / size), axis=1)
    return {"max": float(err.max()), "mean": float(err.mean()),
            "max_interior": float(err[inner].max()) if inner.any() else float("nan")}
