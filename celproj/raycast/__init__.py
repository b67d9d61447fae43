"""Multi-pass ray casting in tetrahedral meshes on the emulated GL (Kraus's report, seed 000).

:mod:`.maps` builds the report's Table 1 (the cell textures, per-ray maps, the widened boundary
faces), :mod:`.caster` runs a frame (:class:`~celproj.raycast.caster.Frame`: the steps of
the report as methods) and :func:`~celproj.raycast.caster.render_raycast`. docs/ray_casting.md.
"""
from __future__ import annotations

from ..errors import RaycastError
from .caster import (PROGRAMS, Frame, RaycastFrame, load_programs, render_for_path,
                     render_raycast)
from .maps import (BIG, MAX_CELL_TEXTURE, UNITS, CellTextures, boundary_edge_neighbours,
                   decode_cells, encode_mesh, is_perspective, perspective_camera, ray_maps,
                   widened_boundary)
from .options import add_arguments, options_from_args

__all__ = ["CellTextures", "encode_mesh", "ray_maps", "perspective_camera", "render_raycast",
           "widened_boundary", "boundary_edge_neighbours", "PROGRAMS", "load_programs",
           "RaycastError", "UNITS", "BIG", "MAX_CELL_TEXTURE", "decode_cells", "is_perspective",
           "RaycastFrame", "Frame", "add_arguments", "options_from_args",
           "render_for_path"]
