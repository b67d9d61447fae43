"""Expansion of a texture's own components to RGBA for the stage that consumes them."""

from __future__ import annotations

import numpy as np

from .formats import BASE_COMPONENTS

CONVENTIONS = ("texenv", "shader", "combiner")


def to_rgba(values: np.ndarray, base_format: str, convention: str = "texenv", *,
            compared: bool = False) -> np.ndarray:
    """Expand sampled components (N, C) to RGBA (N, 4), float32.

    Parameters
    ----------
    values : float32 (N, C)
        What :meth:`Texture.sample` returned (C components of ``base_format``).
    base_format : str
        ``Texture.base_format``: ALPHA, LUMINANCE, LUMINANCE_ALPHA, INTENSITY, RGB, RGBA,
        HILO, DSDT, DSDT_MAG or DSDT_MAG_INTENSITY (a depth texture's is its
        DEPTH_TEXTURE_MODE base). DEPTH_COMPONENT itself only with ``"combiner"``.
    convention : {"texenv", "shader", "combiner"}
        ``"shader"``: NV_texture_shader table 3.E, the texture unit RGBA result of a
        texture shader stage (FAITHFULNESS 34, 35): ALPHA -> (1,1,1,A); HILO, DSDT,
        DSDT_MAG -> (0,0,0,0); DSDT_MAG_INTENSITY -> (I,I,I,I), the vibrance used as the
        intensity (TS 3.8.9 additions).
        ``"texenv"``: conventional texturing's Rt, Gt, Bt, At for the texture environment:
        ALPHA -> (0,0,0,A); HILO/DSDT/DSDT_MAG -> (0,0,0,0) (their texture function is
        NONE); DSDT_MAG_INTENSITY -> (I,I,I,I) ("as if the base internal format is
        INTENSITY").
        ``"combiner"``: NV_register_combiners table 2, the texture registers
        (FAITHFULNESS 52): ALPHA -> (0,0,0,A); HILO/DSDT/DSDT_MAG -> (0,0,0,0);
        DSDT_MAG_INTENSITY -> (0,0,0,I); DEPTH_COMPONENT -> (0,0,0,L), or (L,L,L,L) when
        the texture compares (``compared``): the combiners ignore DEPTH_TEXTURE_MODE.
        All: L -> (L,L,L,1), LA -> (L,L,L,A), I -> (I,I,I,I), RGB -> (R,G,B,1).
    compared : bool
        Whether TEXTURE_COMPARE_MODE is COMPARE_R_TO_TEXTURE (DEPTH_COMPONENT only).

    Returns
    -------
    float32 (N, 4)
    """
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, not {convention!r}")
    if base_format not in BASE_COMPONENTS:
        raise ValueError(f"unknown base format {base_format!r}")
    v = np.asarray(values, dtype=np.float32)
    ncomp = len(BASE_COMPONENTS[base_format])
    if v.ndim != 2 or v.shape[1] != ncomp:
        raise ValueError(f"values must have shape (N, {ncomp}) for {base_format}, "
                         f"not {v.shape}")
    n = v.shape[0]
    out = np.zeros((n, 4), dtype=np.float32)
    one = np.float32(1.0)
    if base_format == "DEPTH_COMPONENT":
        if convention != "combiner":
            raise ValueError("a depth texture is treated as its DEPTH_TEXTURE_MODE base: pass "
                             "Texture.base_format (LUMINANCE, INTENSITY or ALPHA)")
        # NV_register_combiners table 2
        if compared:
            out[:, :] = v[:, :1]
        else:
            out[:, 3] = v[:, 0]
    elif base_format == "ALPHA":
        if convention == "shader":
            out[:, :3] = one
        out[:, 3] = v[:, 0]
    elif base_format == "LUMINANCE":
        out[:, :3] = v[:, :1]
        out[:, 3] = one
    elif base_format == "LUMINANCE_ALPHA":
        out[:, :3] = v[:, :1]
        out[:, 3] = v[:, 1]
    elif base_format == "INTENSITY":
        out[:, :] = v[:, :1]
    elif base_format == "RGB":
        out[:, :3] = v
        out[:, 3] = one
    elif base_format == "RGBA":
        out[:, :] = v
    elif base_format == "DSDT_MAG_INTENSITY":
        if convention == "combiner":
            out[:, 3] = v[:, 3]
        else:
            out[:, :] = v[:, 3:4]
    # HILO, DSDT, DSDT_MAG: (0, 0, 0, 0)
    return out
