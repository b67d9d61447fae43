"""Tetrahedral meshes: the mesh type (:mod:`.tetmesh`), readers and writers (:mod:`.readers`),
built-in meshes (:mod:`.generators`, the hexahedron splits in :mod:`.structured`), validation
and repair (:mod:`.validate`), adjacency and per-cell planes (:mod:`.connectivity`), and
:func:`~celproj.mesh.load.load_mesh` (what a renderer takes as its mesh). docs/celproj_data.md.

``from celproj.mesh import TetMesh`` (and the mesh errors, :data:`TET_EDGES`,
:func:`format_indices`) works as it did when this was one module.
"""
from __future__ import annotations

from ..errors import MeshError, MeshQualityWarning, MeshRepairWarning, format_indices
from .tetmesh import TET_EDGES, TetMesh

__all__ = ["TetMesh", "MeshError", "MeshRepairWarning", "MeshQualityWarning", "TET_EDGES",
           "format_indices"]
