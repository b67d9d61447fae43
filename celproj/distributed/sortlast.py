"""Sort-last rendering: a k-d partition of the mesh into bricks, one render per brick, and the
images composited in the tree's visibility order.

``celproj render --bricks K [--scheduler ...]`` and :func:`render_sort_last` (one image) or
:class:`SortLastScene` (the bricks made and, on a cluster, scattered once; every view reuses
them).

**Partition** (:func:`kd_partition`): the node's region is split by a plane perpendicular to its
longest side, at the quantile of the cell centroids that gives the two children ``K // 2`` and
``K - K // 2`` bricks' worth of cells. Cells on one side go there whole; a cell that the plane
crosses is **clipped** (:func:`clip_by_plane`): each side keeps its part as tetrahedra (the
vertices on that side and the points where the crossing edges meet the plane, the scalar
interpolated linearly along the edge, so a field linear on the cell is the same field on its
pieces, and the new points lie on the plane exactly). A piece that is a prism is split into
three tetrahedra with the diagonal of each quadrilateral face through its lowest vertex id
(Dompierre et al. 1999), so two neighbouring pieces split their shared face the same way and
each brick stays a conforming mesh (its visibility sort needs the neighbours). A region with
no cells is still split: its bricks are empty and add the clear colour.

**Bricks** are :class:`BrickMesh` objects: a :class:`~celproj.mesh.tetmesh.TetMesh` that
answers ``bounds``, ``scalar_range`` and ``max_edge_length()`` with the whole mesh's values,
so a brick's render uses the whole mesh's camera, vertex-array origin, scalar mapping, default
transfer function and length normalisation ``D`` (the pre-integration table's length axis):
an unclipped cell gets the same vertex arrays, bit for bit, in its brick as in the whole mesh.

**Compositing** (:func:`composite`): premultiplied RGBA float32 images, combined by the model's
blending: ``over`` (emission-absorption: ``front + (1 - front.a) * back``, front-to-back in
the k-d order for the camera: at each node the child on the viewer's side of the plane is in
front), and the commutative ones with their own operators: ``add`` (emission, depth cue;
clamped to 1 as the framebuffer clamps each blend), ``multiply`` (absorption: every channel
is the product of ``1 - alpha``, cleared to white), ``max`` (MIP), and ``first`` (the opaque isosurfaces: the front-most brick with coverage,
which is where the depth test would have put the nearest surface). The images combine as a
tree reduction following the k-d tree (on a cluster each composite is a task next to its
inputs); only the final image comes back.

**Accuracy** (measured in ``tests/celproj/distributed/test_sortlast.py`` and
docs/distributed.md): on the float path the composite differs from the single-process render
only by the float32 rounding of the reassociated "over" (and of the clipped cells' two
segments instead of one): a few float32 ulps. The hardware paths' framebuffers are RGBA8 (the
path's own framebuffer, as the issue asks): each brick is rounded to k/255 on its own, so the
composite carries up to one rounding (0.5/255) per brick a ray crosses on top of the single
render's own roundings; the measured difference is stated there.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import DistributedError, RenderError
from ..mesh.tetmesh import TetMesh

__all__ = ["BrickMesh", "KdNode", "kd_partition", "clip_by_plane", "composite",
           "composite_operator", "visibility_order", "SortLastScene", "render_sort_last",
           "OPERATORS"]

#: Vertices within this fraction of the mesh's extent along the plane's axis are taken to lie
#: on a splitting plane (:func:`clip_by_plane`).
SNAP = 1e-12

#: The compositing operators by the model's blend state.
OPERATORS = ("over", "add", "multiply", "max", "first")


# ------------------------------------------------------------------------------ bricks
@dataclass(eq=False)
class BrickMesh(TetMesh):
    """A brick of a larger mesh: its own cells and points, the whole mesh's ``bounds`` /
    ``corners``, ``scalar_range`` and longest edge (module docstring). ``region``: the
    brick's box ``(2, 3)`` (the k-d cell it fills); ``index``: its place among the bricks."""

    frame_bounds: np.ndarray = None       # (2, 3) corners of the whole mesh
    frame_scalar_range: tuple = None
    frame_max_edge: float = None
    region: np.ndarray = None
    index: int = 0

    @property
    def corners(self) -> np.ndarray:
        return np.array(self.frame_bounds, np.float64)

    @property
    def bounds(self) -> np.ndarray:
        """The whole mesh's bounds in VTK's order (as :attr:`TetMesh.bounds`)."""
        return self.corners.T.reshape(-1)

    @property
    def scalar_range(self) -> tuple[float, float]:
        return (float(self.frame_scalar_range[0]), float(self.frame_scalar_range[1]))

    def max_edge_length(self) -> float:
        return float(self.frame_max_edge)

    def own_max_edge_length(self) -> float:
        """The longest edge of the brick's own cells (0 for an empty brick)."""
        return float(self.max_edge_lengths().max()) if self.n_cells else 0.0


@dataclass
class KdNode:
    """A node of the k-d tree: a leaf (``brick`` is its index) or a split by the plane
    ``x[axis] = value`` into ``low`` (``x[axis] <= value``) and ``high``."""

    region: np.ndarray
    brick: int | None = None
    axis: int | None = None
    value: float | None = None
    low: "KdNode | None" = None
    high: "KdNode | None" = None

    def leaves(self) -> list[int]:
        if self.brick is not None:
            return [self.brick]
        return self.low.leaves() + self.high.leaves()


# Dompierre et al.: the prism (V1 V2 V3 / V4 V5 V6, edges Vi - Vi+3) turned so its lowest
# vertex id is first; each row is the permutation that puts vertex i first.
_PRISM_TURNS = ((0, 1, 2, 3, 4, 5), (1, 2, 0, 4, 5, 3), (2, 0, 1, 5, 3, 4),
                (3, 5, 4, 0, 2, 1), (4, 3, 5, 1, 0, 2), (5, 4, 3, 2, 1, 0))


def _split_prism(v) -> list:
    """Three tetrahedra of the prism ``v`` (6 vertex ids), every quadrilateral face split by
    the diagonal through its lowest id; tetrahedra with a repeated id (a collapsed vertical
    edge) are left out (they have no volume)."""
    v = [int(x) for x in v]
    # lowest id first (the first of equal ones; equal ids only come from a collapsed edge)
    r = [v[j] for j in _PRISM_TURNS[v.index(min(v))]]
    if min(r[1], r[5]) < min(r[2], r[4]):
        tets = ((r[0], r[1], r[2], r[5]), (r[0], r[1], r[5], r[4]), (r[0], r[4], r[5], r[3]))
    else:
        tets = ((r[0], r[1], r[2], r[4]), (r[0], r[4], r[2], r[5]), (r[0], r[4], r[5], r[3]))
    return [t for t in tets if len(set(t)) == 4]


def _side_pieces(cell, d, edge_id) -> list:
    """Tetrahedra of the part of ``cell`` (4 ids) with ``d <= 0`` (``d``: signed distances of
    its vertices, some < 0 and some > 0); ``edge_id(i, j)`` is the id of the point where edge
    (i, j) meets the plane."""
    inside = [k for k in range(4) if d[k] <= 0]
    out = [k for k in range(4) if d[k] > 0]

    def p(a, b):                       # the plane point on edge a-b (a inside, b outside)
        return cell[a] if d[a] == 0 else edge_id(cell[a], cell[b])
    if len(out) == 3:
        a = inside[0]
        return [(cell[a], p(a, out[0]), p(a, out[1]), p(a, out[2]))]
    if len(out) == 2:
        a, b = inside
        c, e = out
        return _split_prism([cell[a], p(a, c), p(a, e), cell[b], p(b, c), p(b, e)])
    a, b, c = inside
    e = out[0]
    return _split_prism([cell[a], cell[b], cell[c], p(a, e), p(b, e), p(c, e)])


def clip_by_plane(points, cells, fields: dict, axis: int, value: float):
    """Split a tetrahedral mesh by the plane ``x[axis] = value``.

    Parameters
    ----------
    points : float64 (n, 3)
    cells : int64 (m, 4)
    fields : dict of str -> float64 (n,)
        Per-point fields (the scalar among them), interpolated linearly at the new points.
    axis : int
    value : float

    Returns
    -------
    (low, high, n_cut)
        ``low`` and ``high`` are ``(points, cells, fields)`` of the parts with ``x[axis] <= value``
        and ``>= value`` (points renumbered, only those used), each cell positively oriented;
        ``n_cut``: how many cells the plane crossed.
    """
    points = np.asarray(points, np.float64)
    cells = np.asarray(cells, np.int64)
    d_all = points[:, axis] - float(value)
    # A vertex within rounding of the plane is on it (moved onto it, by at most SNAP of the
    # extent): a point an earlier plane made where a mesh edge crosses two planes' common
    # line would otherwise be cut again a few ulps away, leaving slivers of no volume.
    if points.shape[0]:
        tol = SNAP * float(np.ptp(points[:, axis]) or 1.0)
        near = (d_all != 0) & (np.abs(d_all) <= tol)
        if np.any(near):
            points = points.copy()
            points[near, axis] = float(value)
            d_all = points[:, axis] - float(value)
    dc = d_all[cells]
    low_whole = np.all(dc <= 0, axis=1)
    high_whole = ~low_whole & np.all(dc >= 0, axis=1)
    cut = ~low_whole & ~high_whole
    cut_idx = np.nonzero(cut)[0]
    n = points.shape[0]
    ids: dict = {}                     # crossing edge (lower id, higher id) -> new point id

    def edge_id(i, j):
        key = (i, j) if i < j else (j, i)
        k = ids.get(key)
        if k is None:
            k = ids[key] = n + len(ids)
        return k
    # The pieces, one cut cell at a time (Python: the cut cells are a thin layer); the new
    # points after, all at once.
    low_cut, high_cut = [], []
    for cell, d in zip(cells[cut_idx].tolist(), dc[cut_idx].tolist()):
        low_cut += _side_pieces(cell, d, edge_id)
        high_cut += _side_pieces(cell, [-x for x in d], edge_id)
    if ids:
        ab = np.array(list(ids), np.int64)                 # in the order of their ids
        a, b = ab[:, 0], ab[:, 1]
        t = d_all[a] / (d_all[a] - d_all[b])
        q = points[a] + t[:, None] * (points[b] - points[a])
        q[:, axis] = value                                 # on the plane exactly
        all_pts = np.vstack([points, q])
        all_fields = {k: np.concatenate([np.asarray(f, np.float64),
                                         np.asarray(f, np.float64)[a] + t * (
                                             np.asarray(f, np.float64)[b]
                                             - np.asarray(f, np.float64)[a])])
                      for k, f in fields.items()}
    else:
        all_pts = points
        all_fields = {k: np.asarray(f, np.float64) for k, f in fields.items()}

    def part(whole_mask, pieces):
        c = np.vstack([cells[whole_mask]] + ([np.array(pieces, np.int64)] if pieces else []))
        c = c.reshape(-1, 4)
        used, inv = np.unique(c.ravel(), return_inverse=True)
        c = inv.reshape(-1, 4).astype(np.int64)
        p = all_pts[used]
        vol = np.einsum("ij,ij->i", np.cross(p[c[:, 1]] - p[c[:, 0]], p[c[:, 2]] - p[c[:, 0]]),
                        p[c[:, 3]] - p[c[:, 0]])
        neg = vol < 0
        c[neg] = c[neg][:, [0, 2, 1, 3]]
        return p, c, {k: v[used] for k, v in all_fields.items()}
    return part(low_whole, low_cut), part(high_whole, high_cut), int(cut_idx.size)


def kd_partition(mesh: TetMesh, k: int, split: str = "cells"):
    """``k`` bricks of ``mesh`` and the k-d tree that separates them (module docstring).

    ``split``: ``"cells"`` (the plane at the centroid quantile that balances the cells, the
    default) or ``"middle"`` (the middle of the region's longest side: bricks of equal size,
    some empty where the mesh does not fill its box).

    Returns
    -------
    (bricks, tree, info)
        ``bricks``: list of :class:`BrickMesh` (some may have no cells); ``tree``: the root
        :class:`KdNode`; ``info``: ``cells_cut`` (cells crossing a plane, per split, summed),
        ``cells`` per brick, ``seconds``.
    """
    try:
        k = int(k)
    except (TypeError, ValueError):
        k = 0
    if k < 1:
        raise DistributedError(f"--bricks wants a positive number of bricks, got {k!r}")
    if split not in ("cells", "middle"):
        raise DistributedError(f"split must be 'cells' or 'middle', got {split!r}")
    t0 = time.perf_counter()
    whole_bounds = np.asarray(mesh.corners, np.float64)
    whole_range = mesh.scalar_range
    whole_edge = mesh.max_edge_length()
    name = mesh.scalar_name
    fields = dict(mesh.point_data)
    fields[name] = mesh.scalars
    bricks, cut_total = [], [0]

    def build(points, cells, flds, region, kk):
        if kk == 1:
            idx = len(bricks)
            others = {f: v for f, v in flds.items() if f != name}
            bricks.append(BrickMesh(points, cells, flds[name], others, name,
                                    f"{mesh.name or 'mesh'} brick {idx}",
                                    frame_bounds=whole_bounds, frame_scalar_range=whole_range,
                                    frame_max_edge=whole_edge, region=region, index=idx))
            return KdNode(region=region, brick=idx)
        axis = int(np.argmax(region[1] - region[0]))
        k_low = kk // 2
        if cells.shape[0] and split == "cells":
            cen = points[cells].mean(axis=1)[:, axis]
            value = float(np.quantile(cen, k_low / kk))
            # keep the plane inside the region (a flat region's quantile is its edge)
            value = min(max(value, float(region[0, axis])), float(region[1, axis]))
        else:
            value = 0.5 * float(region[0, axis] + region[1, axis])
        (pl, cl, fl), (ph, ch, fh), n_cut = clip_by_plane(points, cells, flds, axis, value)
        cut_total[0] += n_cut
        r_low, r_high = region.copy(), region.copy()
        r_low[1, axis] = value
        r_high[0, axis] = value
        node = KdNode(region=region, axis=axis, value=value)
        node.low = build(pl, cl, fl, r_low, k_low)
        node.high = build(ph, ch, fh, r_high, kk - k_low)
        return node
    tree = build(mesh.points, mesh.cells, fields, whole_bounds.copy(), k)
    info = {"bricks": k, "cells_cut": cut_total[0], "cells": [b.n_cells for b in bricks],
            "seconds": time.perf_counter() - t0}
    return bricks, tree, info


# ------------------------------------------------------------------------------ compositing
def composite(front, back, op: str) -> np.ndarray:
    """Two premultiplied RGBA float32 images, ``front`` nearer the viewer, combined by ``op``
    (:data:`OPERATORS`) in float32."""
    f = np.asarray(front, np.float32)
    b = np.asarray(back, np.float32)
    if op == "over":
        return f + (np.float32(1.0) - f[..., 3:4]) * b
    if op == "add":
        # the framebuffer clamps every blend's result to [0, 1] (RGBA8, and the float path's
        # float32 buffer as well); with non-negative terms the clamps of the running sums
        # come to one clamp of the total
        return np.minimum(f + b, np.float32(1.0))
    if op == "multiply":
        return f * b
    if op == "max":
        return np.maximum(f, b)
    if op == "first":
        return np.where(f[..., 3:4] > 0, f, b)
    raise ValueError(f"unknown compositing operator {op!r}; operators: {', '.join(OPERATORS)}")


def visibility_order(tree: KdNode, towards_viewer) -> list[int]:
    """The bricks front to back for an orthographic view (``towards_viewer``: unit vector from
    the scene to the viewer): at each split the side the viewer is on comes first."""
    v = np.asarray(towards_viewer, np.float64)

    def walk(node):
        if node.brick is not None:
            return [node.brick]
        low_first = v[node.axis] < 0       # viewer on the low side: low is nearer
        a, b = (node.low, node.high) if low_first else (node.high, node.low)
        return walk(a) + walk(b)
    return walk(tree)


def _reduce(node, images, towards_viewer, op, combine):
    """Fold the images up the tree, front child first at each split; ``combine(front, back)``
    is called once per inner node (an image, or a future of one)."""
    if node.brick is not None:
        return images[node.brick]
    low_first = towards_viewer[node.axis] < 0
    a, b = (node.low, node.high) if low_first else (node.high, node.low)
    return combine(_reduce(a, images, towards_viewer, op, combine),
                   _reduce(b, images, towards_viewer, op, combine))


# ------------------------------------------------------------------------------ rendering
_RENDERERS: dict = {}


def _brick_renderer(brick):
    from ..projection.renderer import Renderer

    hit = _RENDERERS.get(id(brick))
    if hit is None or hit[0] is not brick:
        if len(_RENDERERS) > 64:
            _RENDERERS.clear()
        hit = _RENDERERS[id(brick)] = (brick, Renderer(brick))
    return hit[1]


def _render_brick(brick, kw: dict, clear) -> tuple:
    """One brick's premultiplied RGBA float32 image (the clear colour for an empty brick) and
    its render time."""
    t0 = time.perf_counter()
    if brick.n_cells == 0:
        cam = kw["camera"]
        w, h = cam.viewport[2] + cam.viewport[0], cam.viewport[3] + cam.viewport[1]
        img = np.empty((h, w, 4), np.float32)
        img[...] = np.asarray(clear, np.float32)
        return img, 0.0
    res = _brick_renderer(brick).render(**kw)
    return np.ascontiguousarray(res.pixels, np.float32), time.perf_counter() - t0


def _image(x):
    return x[0]


def _combine(front, back, op):
    return composite(front, back, op)


@dataclass
class SortLastScene:
    """A mesh partitioned into bricks once (and, with a client, scattered to the workers
    once); :meth:`render` composites any view from them.

    Parameters
    ----------
    mesh : TetMesh, path or None
    bricks : int
        K, the number of bricks.
    client : dask.distributed.Client, optional
        None: the bricks render in this process, one after the other.
    """

    mesh: object
    bricks: int
    client: object = None
    scalar: str | None = None
    split: str = "cells"
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        from ..mesh.load import load_mesh

        self.mesh = load_mesh(self.mesh, self.scalar)
        if self.mesh.n_cells == 0:
            raise RenderError("the mesh has no cells")
        self.brick_meshes, self.tree, self.info = kd_partition(self.mesh, self.bricks,
                                                                  self.split)
        self._futures = None
        if self.client is not None:
            t0 = time.perf_counter()
            # Each brick goes to one worker (spread over them), once; views reuse them.
            self._futures = self.client.scatter(self.brick_meshes, hash=False)
            # each brick's render runs where the brick is (no work stealing copies a brick to
            # a second worker: a worker holds only its bricks)
            held = self.client.who_has(self._futures)
            self._homes = [sorted(held[f.key])[0] if held.get(f.key) else None
                           for f in self._futures]
            self.info["scatter_seconds"] = time.perf_counter() - t0

    def _camera(self, size, view, zoom, camera):
        from ..projection.options import _camera_option

        cam, _w, _h = _camera_option(self.mesh, camera, size, view, zoom, "float")
        return cam

    def render(self, *, path: str = "float", model: str = "ea", size=None, view=(30.0, 20.0),
               zoom: float = 1.0, camera=None, **kw):
        """The composited image of one view, as a
        :class:`~celproj.result.RenderResult` (``stats["sort_last"]``: bricks, cells per
        brick, cells cut, operator, visibility order, per-brick render times, composite
        time). ``kw``: further :meth:`celproj.projection.renderer.Renderer.render` options
        (tf, table_size, precision, iso, ...); ``path`` must be an emulated path."""
        from ..projection.paths import PATHS as EMULATED_PATHS
        from ..projection.renderer import Renderer
        from ..result import RenderResult

        if path not in EMULATED_PATHS:
            raise RenderError(f"sort-last rendering composites the emulated paths "
                              f"({', '.join(EMULATED_PATHS)}), not {path!r}")
        t_start = time.perf_counter()
        cam = self._camera(size, view, zoom, camera)
        if getattr(cam, "is_perspective", False):
            raise RenderError("sort-last rendering orders the bricks by the view direction: "
                              "orthographic cameras only (a perspective camera needs the "
                              "order from the eye point)")
        kw = dict(kw)
        kw.update(path=path, model=model, camera=cam, progress=False)
        # The model's state from the whole mesh: the operator and the clear colour.
        opts = _validated(self.mesh, kw)
        setup, _req, _note = Renderer(self.mesh)._model(opts)
        op = composite_operator(setup)
        clear = tuple(float(c) for c in setup.clear_color)
        towards = cam.towards_viewer()
        order = visibility_order(self.tree, towards)
        if self._futures is None:
            outs = [_render_brick(b, kw, clear) for b in self.brick_meshes]
            t0 = time.perf_counter()
            img = _reduce(self.tree, [o[0] for o in outs], towards, op,
                          lambda f, b: composite(f, b, op))
            t_comp = time.perf_counter() - t0
            brick_seconds = [o[1] for o in outs]
        else:
            cl = self.client
            outs = [cl.submit(_render_brick, f, kw, clear, pure=False, retries=2,
                              **({"workers": [home], "allow_other_workers": False}
                                 if home is not None else {}))
                    for f, home in zip(self._futures, self._homes)]
            imgs = [cl.submit(_image, o, pure=False) for o in outs]
            final = _reduce(self.tree, imgs, towards, op,
                            lambda f, b: cl.submit(_combine, f, b, op, pure=False))
            img = final.result() if hasattr(final, "result") else final
            brick_seconds = [o[1] for o in cl.gather(outs)]
            t_comp = float("nan")
        total = time.perf_counter() - t_start
        w, h = cam.viewport[2] + cam.viewport[0], cam.viewport[3] + cam.viewport[1]
        stats = {"settings": {"size": f"{w}x{h}", "path": path, "model": model,
                              "bricks": len(self.brick_meshes),
                              "scheduler": "none" if self.client is None else
                              str(getattr(self.client, "scheduler", None) and
                                  self.client.scheduler.address)},
                 "counts": {"cells": int(self.mesh.n_cells),
                            "brick_cells": int(sum(b.n_cells for b in self.brick_meshes)),
                            "pixels": int(w * h)},
                 "sort_last": {"bricks": len(self.brick_meshes),
                               "cells": [b.n_cells for b in self.brick_meshes],
                               "cells_cut": self.info["cells_cut"], "operator": op,
                               "order": order, "brick_seconds": brick_seconds,
                               "composite_seconds": t_comp,
                               "partition_seconds": self.info["seconds"],
                               "scatter_seconds": self.info.get("scatter_seconds", 0.0)},
                 "times": {"total": total}}
        fmt = "float32" if path == "float" else "rgba8"
        return RenderResult(np.ascontiguousarray(img, np.float32), stats, cam, fmt)


def _validated(mesh, kw):
    from ..projection.options import validate_force, validate_options

    opts_kw = {k: v for k, v in kw.items() if k not in ("force",)}
    force = validate_force(kw.get("force", ()), kw["path"])
    return validate_options(mesh, force=force, **opts_kw)


def composite_operator(setup) -> str:
    """The compositing operator (:data:`OPERATORS`) of a model's
    :class:`~celproj.projection.models.ModelSetup`, from its blend state: OVER -> ``over``,
    ADD -> ``add``, MULTIPLY -> ``multiply``, MAX -> ``max``, no blending with a depth test
    -> ``first``."""
    from gpuemu import gl

    b = setup.blend
    if not b.enabled:
        if setup.depth_test:
            return "first"
    elif b.equation == gl.MAX:
        return "max"
    elif b.equation == gl.FUNC_ADD:
        pair = (b.src, b.dst)
        if pair == (gl.ONE, gl.ONE_MINUS_SRC_ALPHA):
            return "over"
        if pair == (gl.ONE, gl.ONE):
            return "add"
        if pair == (gl.ZERO, gl.ONE_MINUS_SRC_ALPHA):
            return "multiply"
    raise RenderError(f"no sort-last compositing for the blend state {b.describe()} "
                      f"(depth test {setup.depth_test})")


def render_sort_last(mesh=None, *, bricks: int = 2, scheduler=None, client=None,
                     split: str = "cells", **kw):
    """Render ``mesh`` sort-last: ``bricks`` k-d bricks, each rendered (on ``scheduler`` /
    ``client``, :mod:`celproj.distributed.scheduler`, or here), composited in visibility
    order. ``kw``: :meth:`SortLastScene.render`'s options. Returns a
    :class:`~celproj.result.RenderResult`."""
    import contextlib

    from .scheduler import open_client

    ctx = contextlib.nullcontext(client) if client is not None else open_client(scheduler)
    with ctx as cl:
        return SortLastScene(mesh, bricks, client=cl, split=split).render(**kw)
