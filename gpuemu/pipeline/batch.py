"""The inputs of one draw besides its state: the vertex batch (the 16 attribute streams the
vertex stage reads) and the textures bound to each unit."""
from __future__ import annotations

import numpy as np

__all__ = ["Attribs", "BoundTextures"]


class Attribs:
    """The 16 attribute streams of a batch of n vertices: arrays where they vary, the current
    value (broadcast, never copied) where they do not."""

    #: int64 (n,): the array element of each vertex (None for Begin/End), for draw observers.
    array_elements = None

    def __init__(self, n: int, current: np.ndarray, arrays: dict[int, np.ndarray],
                 edge: np.ndarray | None = None) -> None:
        self.n = int(n)
        self.current = current.copy()
        self.arrays = arrays
        #: bool (n,) edge flags (§2.6.2), or None: every edge is a boundary edge.
        self.edge = edge

    def __getitem__(self, i: int) -> np.ndarray:
        a = self.arrays.get(i)
        return np.broadcast_to(self.current[i], (self.n, 4)) if a is None else a

    def take(self, idx: np.ndarray) -> "Attribs":
        out = Attribs(idx.size, self.current, {k: v[idx] for k, v in self.arrays.items()},
                      None if self.edge is None else self.edge[idx])
        out.array_elements = idx if self.array_elements is None else self.array_elements[idx]
        return out


class BoundTextures(dict):
    """unit -> Texture of that unit's enabled conventional target (what texenv samples).

    ``targets[(unit, target)]`` holds every bound texture, for fragment-shading
    configurations that choose the target themselves (texture shaders, ATI fragment shader).
    """

    def __init__(self, active: dict, targets: dict, lod_for=None) -> None:
        super().__init__(active)
        self.targets = targets
        self._lod_for = lod_for

    def get_target(self, unit: int, target: int):
        """The texture bound to ``target`` on ``unit`` (the default texture if none)."""
        return self.targets.get((unit, target))

    def lod_for(self, unit: int, texture):
        """lambda' (float32 (N,)) of a conventional lookup of ``texture`` with the
        interpolated coordinates of ``unit`` (s/q, t/q, r/q), or None where it is not
        computed (rectangle and cube-map textures, units whose coordinates were not
        interpolated): for shading configurations whose stages do standard texturing."""
        return None if self._lod_for is None else self._lod_for(unit, texture)
