"""Hardware paths of the cell projection: how each 2002 card (or the exact float reference)
runs the fragment stage of the method.

================  ==========================================  =================  ===========
path              fragment stage                              table              framebuffer
================  ==========================================  =================  ===========
``geforce3``      NV_texture_shader (min texture, 3 dot       RGBA8 3D texture   RGBA8
                  products, 3D fetch) + NV_register_combiners
                  (9-bit, ``precision="hardware"``)
``radeon8500``    ATI_fragment_shader: CND0 minimum, then     RGBA8 3D texture   RGBA8
                  the dependent table read (second pass)
``float``         the same quantities in exact float32 (no    none: the segment  float32
                  min texture, no 8/9-bit steps), the          integral per
                  segment integral evaluated per fragment      fragment
``radeon9700``    perspective only: ARB_fragment_program       RGBA8 3D texture   RGBA8
                  (``cellproj_perspective_r300.fp``: MIN,
                  RCP, RSQ, the 3D fetch)
================  ==========================================  =================  ===========

A path is an object with ``name``, ``color_format``, ``vertex_program(setup)`` (the text the
context loads) and ``configure(ctx, setup, res)`` (textures and the plugged fragment stage);
:func:`get_path` finds them by name.
"""
from __future__ import annotations

import importlib

import numpy as np

__all__ = ["get_path", "PATHS", "PERSPECTIVE_PATHS", "TableResources", "table_texels", "forced_3d",
           "clear_table_cache"]

PATHS = ("geforce3", "radeon8500", "float")
#: Paths for perspective cameras only (not in PATHS: every model renders on those):
#: ``radeon9700``, the perspective program on ARB_fragment_program hardware.
PERSPECTIVE_PATHS = ("radeon9700",)

_TABLE_CACHE: dict = {}
_TABLE_CACHE_MAX = 8


class TableResources:
    """What a path needs besides the model: the scalar mapping and the table geometry.

    Attributes
    ----------
    s_range : (float, float)
        The TF-unit scalars that the vertex attributes map to 0 and 1 (the table's scalar axes
        widened by half a texel on each side, so that texel centres fall on the nodes).
    nodes : (float, float)
        TF-unit scalars of the first and last table node.
    n_s, n_l : int
        Table texels along the scalar axes and the length axis.
    thickness : float
        ``D``: the length the table's length axis covers (``c[8].y = 1/D``).
    min_texture_size : int
        Texels per axis of the GeForce3 minimum texture.
    precision : str
        ``"hardware"`` (8/9/12-bit steps of the card) or ``"float"``.
    edge_fix : bool
        The edge-artifact fix is on (:mod:`celproj.projection.edges`).
    centred_length : bool
        The 3D table's length texels hold ``l_k = k D / (n_l - 1)`` (the edge fix's
        texel-centred length axis, GeForce3) instead of ``(k + 1/2) D / n_l``.
    force_3d : bool
        ``force=("table_3d",)``: a model that needs one slice gets a full ``n_l``-slice 3D
        table anyway (:func:`table_texels`, :func:`forced_3d`), to measure what the 2D table
        saves.
    """

    def __init__(self, nodes, n_s, n_l, thickness, min_texture_size=32, precision="hardware",
                 edge_fix=False, centred_length=False, force_3d=False):
        self.nodes = (float(nodes[0]), float(nodes[1]))
        self.n_s, self.n_l = int(n_s), int(n_l)
        span = self.nodes[1] - self.nodes[0]
        pad = 0.5 * span / (self.n_s - 1)
        self.s_range = (self.nodes[0] - pad, self.nodes[1] + pad)
        self.thickness = float(thickness)
        self.min_texture_size = int(min_texture_size)
        self.precision = precision
        self.edge_fix = bool(edge_fix)
        self.centred_length = bool(centred_length)
        self.force_3d = bool(force_3d)

    def to_tf_units(self, s_mapped):
        """Mapped scalars ([0, 1] over ``s_range``, float32) back to TF units (float64)."""
        lo, hi = self.s_range
        return lo + np.asarray(s_mapped, np.float64) * (hi - lo)


def table_texels(setup, res: TableResources) -> np.ndarray:
    """The pre-integration table as TexImage3D texels.

    Texel ``(i_b, i_f, k)`` (width = s = s_back, height = t = s_front, depth = r = l/D) holds
    the segment RGBA at the texel centre: scalars ``nodes[0] + i (nodes[1] - nodes[0]) /
    (n_s - 1)`` (the attributes' mapping puts them on the centres), length ``(k + 1/2) D /
    n_l`` (with ``res.centred_length``: ``k D / (n_l - 1)``). A 2D table is one slice
    (depth 1), its length ignored by the segment (it passes
    ``l = 1``); with ``res.force_3d`` it gets ``n_l`` slices at the 3D table's lengths anyway
    (the segment evaluated at each: the work a 3D table costs). Cached by (model, TF,
    geometry).

    Returns
    -------
    float32 (depth, n_s, n_s, 4), values clamped to [0, 1] only by the texture format.
    """
    three = setup.table == "3d" or getattr(res, "force_3d", False)
    depth = res.n_l if three else 1
    key = (setup.name, repr(getattr(setup.optical, "key", None)),
           getattr(setup.tf, "key", None), res.nodes, res.n_s, depth, res.thickness,
           bool(res.centred_length and setup.table == "3d"),
           id(setup.segment) if setup.segment is not None else None)
    hit = _TABLE_CACHE.get(key)
    if hit is not None:
        return hit
    s = np.linspace(res.nodes[0], res.nodes[1], res.n_s)
    if setup.table == "3d" and res.centred_length:
        from ..edges import centred_length_nodes
        ln = centred_length_nodes(depth, res.thickness)
    elif three:
        ln = (np.arange(depth) + 0.5) / depth * res.thickness
    else:
        ln = np.ones(1)
    L, SF, SB = np.meshgrid(ln, s, s, indexing="ij")           # [k, i_f, i_b]
    data = np.ascontiguousarray(setup.segment_rgba(SF, SB, L), np.float32)
    if len(_TABLE_CACHE) >= _TABLE_CACHE_MAX:
        _TABLE_CACHE.pop(next(iter(_TABLE_CACHE)))
    _TABLE_CACHE[key] = data
    return data


def clear_table_cache() -> None:
    """Forget every cached table (:func:`table_texels`): the next render builds its own."""
    _TABLE_CACHE.clear()


def forced_3d(texels_fn, setup, res) -> np.ndarray:
    """The table of a custom builder ``texels_fn(setup, res)``, as a 3D table of ``res.n_l``
    slices when ``res.force_3d`` and the builder gives one slice (a builder without a length
    axis is run once per slice: the work a 3D table of it costs); else its own table."""
    texels = texels_fn(setup, res)
    if getattr(res, "force_3d", False) and texels.shape[0] == 1 and res.n_l > 1:
        texels = np.concatenate([texels] + [texels_fn(setup, res) for _ in range(res.n_l - 1)])
    return np.ascontiguousarray(texels, np.float32)


def get_path(name: str):
    """The path object called ``name`` (one of :data:`PATHS`)."""
    if name not in PATHS + PERSPECTIVE_PATHS:
        raise ValueError(f"unknown path {name!r}; paths: {', '.join(PATHS + PERSPECTIVE_PATHS)}")
    mod = importlib.import_module(f"{__name__}.{'float_' if name == 'float' else name}")
    return mod.PATH
