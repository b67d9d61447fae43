"""Visibility ordering of cells for non-commutative blending (emission-absorption "over").

All orders are **back to front**: ``order[0]`` is drawn first (farthest). The view is given
either as an orthographic viewing direction ``direction`` (from the eye into the scene) or as
a perspective ``eye`` point.

``"centroid"``
    Sort by the depth of the cell centroids (``direction . c`` or ``|c - eye|``). Cheap, not
    exact: adjacent cells of different size can be swapped.
``"mpvo"``
    Williams' (1992) Meshed Polyhedra Visibility Ordering: each interior face gives a
    relation between its two cells (the cell behind the face, as seen from the eye, is drawn
    first); a topological sort (Kahn's algorithm, FIFO) of this acyclic graph is an exact
    visibility order **for convex meshes** (and for views without cycles).
``"mpvonc"``
    Williams' heuristic for non-convex meshes in the form we implement: the same
    topological sort, but among the cells whose predecessors are all drawn, the one with the
    farthest centroid goes first (a heap). It keeps every adjacency relation (so it equals an
    exact order wherever MPVO is exact) and uses the centroid order only where the mesh
    graph says nothing (across gaps and cavities of non-convex meshes). Not exact in general;
    its error is measured by :func:`ray_order_errors`.

If the relation graph has a cycle (possible for perspective views and for non-Delaunay
meshes), the farthest remaining cell is emitted to break it; :class:`Ordering` counts these.
The exactness of an order is measured against the exact visibility along sample rays
(:func:`ray_order_errors`) and against the adjacency relations (:func:`order_violations`).
Commutative models (emission only, absorption only, MIP, opaque isosurfaces with the depth
test) need no order: :func:`needs_ordering` says so and :func:`visibility_order` returns the
identity order for them when given a model.
"""
from __future__ import annotations

from dataclasses import dataclass

from gpuemu.runtime import jit
import numpy as np

from ..mesh.tetmesh import TetMesh

__all__ = ["Ordering", "visibility_order", "centroid_order", "face_relations", "order_violations",
           "ray_order_errors", "needs_ordering"]


@dataclass
class Ordering:
    """A back-to-front drawing order.

    Attributes
    ----------
    order : ndarray, shape (n_cells,), int64
        Cell indices, first drawn first.
    method : str
    cycles_broken : int
        Times a cycle had to be broken (0 for an acyclic relation graph).
    exact : bool
        True when the method is exact for this mesh and view (MPVO on a convex mesh with an
        acyclic graph, or MPVONC in the same case).
    """

    order: np.ndarray
    method: str
    cycles_broken: int = 0
    exact: bool = False


def needs_ordering(model) -> bool:
    """Whether an optical model (:mod:`celproj.optics.optical`) needs a visibility order."""
    from ..optics.optical import get_model
    return bool(get_model(model).needs_sorting)


def _depth(mesh: TetMesh, direction, eye) -> np.ndarray:
    c = mesh.centroids()
    if (direction is None) == (eye is None):
        raise ValueError("give exactly one of direction (orthographic) or eye (perspective)")
    if direction is not None:
        r = np.asarray(direction, np.float64)
        if r.shape != (3,) or not np.all(np.isfinite(r)) or not np.any(r):
            raise ValueError(f"direction must be a finite non-zero 3-vector, got {direction}")
        return c @ (r / np.linalg.norm(r))
    e = np.asarray(eye, np.float64)
    d = c - e
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def centroid_order(mesh: TetMesh, direction=None, eye=None) -> np.ndarray:
    """``(n_cells,)`` int64 back-to-front order by centroid depth."""
    return np.argsort(-_depth(mesh, direction, eye), kind="stable").astype(np.int64)


@jit()
def _relations(nb, nf, normals, offsets, r, eye, perspective, eps):
    m = nb.shape[0]
    rel = np.zeros((m, 4), np.int8)
    for t in range(m):
        for i in range(4):
            a = nb[t, i]
            if a < 0:
                continue
            # evaluate on the cell with the smaller index so both sides agree
            if a > t:
                c, j, sg = t, i, 1
            else:
                c, j, sg = a, nf[t, i], -1
            n0, n1, n2 = normals[c, j, 0], normals[c, j, 1], normals[c, j, 2]
            if perspective:
                w = offsets[c, j] - (n0 * eye[0] + n1 * eye[1] + n2 * eye[2])
            else:
                w = n0 * r[0] + n1 * r[1] + n2 * r[2]
            if w > eps:
                rel[t, i] = sg
            elif w < -eps:
                rel[t, i] = -sg
    return rel


def face_relations(mesh: TetMesh, direction=None, eye=None, conn=None, rel_eps: float = 1e-12) -> np.ndarray:
    """``(n_cells, 4)`` int8: +1 where the neighbour across face ``i`` is behind the cell (drawn
    first), -1 where it is in front, 0 on the boundary or for faces seen edge-on.

    The sign is computed once per shared face (from the cell with the smaller index) so the
    two cells of a face always agree.
    """
    conn = conn if conn is not None else mesh.connectivity()
    if direction is not None and eye is None:
        r = np.asarray(direction, np.float64)
        r = r / np.linalg.norm(r)
        return _relations(conn.neighbor, conn.neighbor_face, conn.normals, conn.offsets, r, r, False, rel_eps)
    if eye is not None and direction is None:
        e = np.asarray(eye, np.float64)
        eps = rel_eps * max(1.0, float(np.abs(mesh.points).max()))
        return _relations(conn.neighbor, conn.neighbor_face, conn.normals, conn.offsets, e, e, True, eps)
    raise ValueError("give exactly one of direction (orthographic) or eye (perspective)")


@jit(inline="always")
def _heap_push(q, nheap, depth, t):
    """Push cell ``t`` onto the max-heap ``q[:nheap]`` keyed by ``depth``; new size."""
    j = nheap
    q[j] = t
    while j > 0:
        p = (j - 1) // 2
        if depth[q[p]] < depth[q[j]]:
            tmp = q[p]
            q[p] = q[j]
            q[j] = tmp
            j = p
        else:
            break
    return nheap + 1


@jit()
def _kahn(nb, rel, depth, use_heap):
    m = nb.shape[0]
    indeg = np.zeros(m, np.int64)
    for t in range(m):
        for i in range(4):
            if rel[t, i] > 0:
                indeg[t] += 1
    done = np.zeros(m, np.bool_)
    order = np.empty(m, np.int64)
    # queue (FIFO) or max-heap on depth
    q = np.empty(m, np.int64)
    qh = 0
    qt = 0
    nheap = 0
    for t in range(m):
        if indeg[t] == 0:
            if use_heap:
                nheap = _heap_push(q, nheap, depth, t)
            else:
                q[qt] = t
                qt += 1
    cycles = 0
    k = 0
    while k < m:
        t = -1
        if use_heap:
            while nheap > 0:
                c = q[0]
                nheap -= 1
                q[0] = q[nheap]
                j = 0
                while True:
                    l = 2 * j + 1
                    if l >= nheap:
                        break
                    r = l + 1
                    b = l
                    if r < nheap and depth[q[r]] > depth[q[l]]:
                        b = r
                    if depth[q[b]] > depth[q[j]]:
                        tmp = q[b]
                        q[b] = q[j]
                        q[j] = tmp
                        j = b
                    else:
                        break
                if not done[c]:
                    t = c
                    break
        else:
            while qh < qt:
                c = q[qh]
                qh += 1
                if not done[c]:
                    t = c
                    break
        if t < 0:
            # cycle: emit the farthest cell not yet drawn (rare, so a linear scan)
            best = -np.inf
            for c in range(m):
                if not done[c] and (t < 0 or depth[c] > best):
                    best = depth[c]
                    t = c
            cycles += 1
        done[t] = True
        order[k] = t
        k += 1
        for i in range(4):
            if rel[t, i] < 0:
                a = nb[t, i]
                if not done[a]:
                    indeg[a] -= 1
                    if indeg[a] == 0:
                        if use_heap:
                            nheap = _heap_push(q, nheap, depth, a)
                        else:
                            q[qt] = a
                            qt += 1
    return order, cycles


def visibility_order(mesh: TetMesh, direction=None, eye=None, method: str = "auto", conn=None,
                     model=None) -> Ordering:
    """Back-to-front order of the cells.

    Parameters
    ----------
    mesh : TetMesh
    direction : (3,) array_like, optional
        Orthographic viewing direction (eye into scene).
    eye : (3,) array_like, optional
        Perspective eye point.
    method : {"auto", "mpvo", "mpvonc", "centroid"}
        ``"auto"``: MPVO for convex meshes, MPVONC otherwise.
    conn : Connectivity, optional
        Default ``mesh.connectivity()`` (cached).
    model : OpticalModel or str, optional
        If given and commutative, no sorting is done (identity order, ``method="none"``).

    Returns
    -------
    Ordering
    """
    if model is not None and not needs_ordering(model):
        return Ordering(np.arange(mesh.n_cells, dtype=np.int64), "none", 0, True)
    depth = _depth(mesh, direction, eye)
    if method == "centroid":
        return Ordering(np.argsort(-depth, kind="stable").astype(np.int64), "centroid", 0, False)
    conn = conn if conn is not None else mesh.connectivity()
    if method == "auto":
        method = "mpvo" if conn.is_convex() else "mpvonc"
    if method not in ("mpvo", "mpvonc"):
        raise ValueError(f"unknown ordering method {method!r} (auto, mpvo, mpvonc, centroid)")
    rel = face_relations(mesh, direction, eye, conn)
    order, cycles = _kahn(conn.neighbor, rel, depth, method == "mpvonc")
    exact = cycles == 0 and conn.is_convex()
    return Ordering(order, method, int(cycles), bool(exact))


def order_violations(order: np.ndarray, mesh: TetMesh, direction=None, eye=None, conn=None) -> dict:
    """Adjacency relations an order violates.

    Returns
    -------
    dict
        ``violated`` (number of interior faces whose behind cell is drawn after the front
        cell), ``relations`` (interior faces with a relation) and ``fraction``.
    """
    conn = conn if conn is not None else mesh.connectivity()
    rel = face_relations(mesh, direction, eye, conn)
    pos = np.empty(mesh.n_cells, np.int64)
    pos[np.asarray(order)] = np.arange(mesh.n_cells)
    t, i = np.nonzero(rel > 0)
    b = conn.neighbor[t, i]
    bad = int(np.count_nonzero(pos[b] > pos[t]))
    n = int(t.size)
    return {"violated": bad, "relations": n, "fraction": bad / n if n else 0.0}


def ray_order_errors(order: np.ndarray, mesh: TetMesh, direction, n_rays: int = 256, seed: int = 0,
                     conn=None) -> dict:
    """Measure an order against exact visibility along random orthographic rays.

    Each ray (uniform over the mesh's projected bounding box) is intersected with every cell
    (the report's plane-clipping: entry = max of the face parameters of faces facing the
    eye, exit = min of the others); along the ray the cells are exactly ordered by their
    entry parameters. A pair of consecutive cells along a ray is an error when the nearer one
    is drawn first.

    Returns
    -------
    dict
        ``pairs`` (consecutive pairs tested), ``wrong_pairs``, ``pair_fraction``,
        ``rays`` (rays that hit the mesh), ``wrong_rays``, ``ray_fraction``.
    """
    conn = conn if conn is not None else mesh.connectivity()
    r = np.asarray(direction, np.float64)
    r = r / np.linalg.norm(r)
    # orthonormal frame (u, v, r)
    a = np.array([1.0, 0, 0]) if abs(r[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(r, a)
    u /= np.linalg.norm(u)
    v = np.cross(r, u)
    P = mesh.points
    pu, pv, pr = P @ u, P @ v, P @ r
    rng = np.random.default_rng(seed)
    ou = rng.uniform(pu.min(), pu.max(), n_rays)
    ov = rng.uniform(pv.min(), pv.max(), n_rays)
    origins = ou[:, None] * u + ov[:, None] * v + (pr.min() - 1.0) * r
    pos = np.empty(mesh.n_cells, np.int64)
    pos[np.asarray(order)] = np.arange(mesh.n_cells)
    nr = conn.normals @ r                                      # (m, 4)
    pairs = wrong = rays_hit = rays_wrong = 0
    for o in origins:
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (conn.offsets - conn.normals @ o) / nr            # (m, 4)
        entering = nr < 0
        t_in = np.where(entering, lam, -np.inf).max(axis=1)
        t_out = np.where(nr > 0, lam, np.inf).min(axis=1)
        # parallel faces: the ray must be on the inner side
        par = nr == 0
        outside = np.any(par & ((conn.normals @ o) > conn.offsets), axis=1)
        span = t_out - t_in
        hit = (span > 1e-9 * max(1.0, float(np.abs(pr).max()))) & ~outside
        idx = np.flatnonzero(hit)
        if idx.size == 0:
            continue
        rays_hit += 1
        seq = idx[np.argsort(t_in[idx], kind="stable")]            # front to back
        p = pos[seq]
        bad = int(np.count_nonzero(p[:-1] < p[1:]))                # nearer drawn before farther
        pairs += seq.size - 1
        wrong += bad
        rays_wrong += bad > 0
    return {"pairs": pairs, "wrong_pairs": wrong, "pair_fraction": wrong / pairs if pairs else 0.0,
            "rays": rays_hit, "wrong_rays": rays_wrong, "ray_fraction": rays_wrong / rays_hit if rays_hit else 0.0}
