"""Exact reference renderer: a float64 ray caster through the tetrahedral mesh (``--path reference``).

Every pixel casts one ray (orthographic, or from the eye for a perspective camera) and walks it
cell by cell, as the ray-casting report
(seed 000) describes: in the current cell ``t`` entered through face ``f``, the exit is the
face ``i != f`` with ``n_{t,i} . r > 0`` and the smallest ray parameter
``lambda_i = lambda + (a_{t,i} - n_{t,i} . x) / (n_{t,i} . r)``; the walk continues in the
neighbour ``a_{t,i}`` through its face ``f_{t,i}`` until it leaves the mesh. Each segment's
contribution is evaluated in float64 to a stated accuracy (``tol``) and composited front to
back. Non-convex meshes are re-entered at every boundary crossing: the entry points are the
front-facing boundary triangles that cover the pixel, found with a watertight coverage rule.
See ``docs/reference_renderer.md`` for the algorithm, the accuracy statement and the robustness
rules; the main entry point is :func:`render_reference`.

Image conventions (shared with the emulated renderer): the image is the camera's viewport,
``image[j, i]`` is window pixel ``(vx + i, vy + j)`` (rows bottom to top, like GL's
``ReadPixels``), its ray passes through the window point ``(vx + i + 0.5, vy + j + 0.5)``; the
ray runs from the near to the far clipping plane along ``r = -towards_viewer()`` (model
coordinates, unit length, so ray parameters are lengths in mesh units; a perspective camera's
rays each have their own direction, from the eye through the pixel, :func:`pixel_ray_field`),
and colours are
premultiplied (associated) RGBA as :mod:`celproj.optics.optical` defines them.
"""
from __future__ import annotations

import math
import time
import weakref

import numba
from gpuemu.runtime import jit
import numpy as np
from numba import prange

from .projection.camera import Camera
from .mesh.tetmesh import TetMesh
from .optics.optical import (AbsorptionOnly,
                             DepthCue,
                             EmissionAbsorption,
                             EmissionOnly,
                             Isosurface,
                             MaximumIntensity,
                             OpticalModel,
                             get_model)
from .optics.transfer import TransferFunction

__all__ = ["render_reference", "ReferenceSetup", "prepare_mesh", "pixel_rays", "pixel_ray_field",
           "quadrature_levels",
           "gauss_error_constant", "MODEL_CODES"]

#: Kernel codes of the optical models.
MODEL_CODES = {"emission_absorption": 0, "emission_only": 1, "absorption_only": 2, "mip": 3,
               "isosurface": 4, "depth_cue": 5}

N_GAUSS = 8                    # Gauss-Legendre nodes per sub-piece of the exponential integrals
_GX, _GW = np.polynomial.legendre.leggauss(N_GAUSS)
_GX = np.ascontiguousarray(0.5 * (_GX + 1.0))                # nodes on [0, 1]
_GW = np.ascontiguousarray(0.5 * _GW)
_G3X, _G3W = np.polynomial.legendre.leggauss(3)              # exact up to degree 5
_G3X = np.ascontiguousarray(0.5 * (_G3X + 1.0))
_G3W = np.ascontiguousarray(0.5 * _G3W)
N_LEVELS = 12                  # a-posteriori refinement levels (delta halves per level)
EPS_DIR = 1e-13                # |n . r| below this: the face is parallel to the ray (ignored)
TIE_REL = 1e-12                # exit-face ties: within this times the cell's longest edge
ENTRY_REL = 1e-12              # entry/exit overlap tolerance, times the mesh diagonal
AMBIENT = 0.2                  # lit isosurfaces: default ambient and headlight colour, the
HEADLIGHT = 0.8                # same as the emulated model's (celproj.projection.models.iso)


# ------------------------------------------------------------------ quadrature constants
def gauss_error_constant(delta: float, n: int = N_GAUSS) -> tuple[float, float]:
    """Error constant of ``n``-point Gauss-Legendre on a sub-piece with exponent variation
    ``delta``.

    For ``f(y) = P(y) exp(-Q(y))`` on ``[0, w]`` with quadratic ``P`` and ``Q`` and
    ``|Q'(0)| w + |Q''/2| w^2 <= delta``, Trefethen's bound for Gauss quadrature of a function
    analytic in the Bernstein ellipse ``E_rho`` (ATAP, Theorem 19.3:
    ``|I - I_n| <= 64 M / (15 (rho^2 - 1) rho^(2n))`` on ``[-1, 1]``) gives

    ``|error| <= (w / 2) E exp(-Q(0)) (|P(0)| + |P'(0)| w Z + |P''/2| w^2 Z^2)``

    with ``Z = (1 + (rho + 1/rho) / 2) / 2`` (the largest ``|y / w|`` on the ellipse) and
    ``E = 64 exp(delta Z^2) / (15 (rho^2 - 1) rho^(2n))``. ``rho`` is chosen to minimise
    ``E Z^2``. Returns ``(E, Z)``.
    """
    rho = np.exp(np.linspace(np.log(1.05), np.log(400.0), 2000))
    a = 0.5 * (rho + 1.0 / rho)
    Z = 0.5 * (1.0 + a)
    with np.errstate(over="ignore"):
        logE = np.log(64.0 / 15.0) + delta * Z * Z - np.log(rho * rho - 1.0) - 2 * n * np.log(rho)
    k = int(np.argmin(logE + 2 * np.log(Z)))
    return float(np.exp(logE[k])), float(Z[k])


def quadrature_levels(tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-piece sizes ``delta`` (optical-depth variation per Gauss sub-piece) for the
    refinement levels of a tolerance, and their error constants.

    Level 0 takes the largest ``delta`` whose constant ``E Z^2`` is at most ``tol / 8`` (a
    pixel whose emission integral is at most 1 then has a quadrature bound near ``tol / 4``);
    each further level halves ``delta``. Returns ``(delta, E, Z)``, each ``(N_LEVELS,)`` float64.
    """
    grid = np.exp(np.linspace(np.log(1e-3), np.log(24.0), 400))
    best = grid[0]
    for d in grid:
        E, Z = gauss_error_constant(float(d))
        if E * Z * Z <= tol / 8.0:
            best = d
        else:
            break
    deltas = best / 2.0 ** np.arange(N_LEVELS)
    EZ = np.array([gauss_error_constant(float(d)) for d in deltas])
    return deltas.astype(np.float64), np.ascontiguousarray(EZ[:, 0]), np.ascontiguousarray(EZ[:, 1])


# ------------------------------------------------------------------ mesh preparation
class ReferenceSetup:
    """View-independent arrays of a mesh for the walk (built once per mesh, cached).

    Cells of (near-)zero volume (``connectivity.degenerate_gradient``: ``|V| <= 1e-10 l_max^3``)
    are removed first: they have no thickness to contribute, and a flat cell has no inside or
    outside to orient its faces by; the faces they leave open become boundary faces, which the
    entry search re-enters through.

    Attributes
    ----------
    normals : (m, 4, 3) float64, offsets : (m, 4) float64
        Outward unit normals and plane offsets ``n . x = a`` (standard convention).
    neighbor, neighbor_face : (m, 4) int64
    gradient : (m, 3) float64, gradient_constant : (m,) float64
    tie_tol : (m,) float64
        Exit-face tie tolerance per cell (``TIE_REL`` times its longest edge).
    boundary_vertices : (k, 3) int64
        Global vertex ids of the boundary faces, counter-clockwise seen from outside.
    boundary_cell, boundary_face : (k,) int64
    points : (n, 3) float64
    n_removed : int
        Degenerate cells removed.
    n_folded_faces : int
        Shared faces whose two cells lie on the same side of it (a folded mesh; the walk
        treats crossing one as leaving the mesh).
    diagonal : float
        Bounding-box diagonal of the mesh.
    """

    def __init__(self, mesh: TetMesh):
        conn = mesh.connectivity("standard")
        keep = ~conn.degenerate_gradient
        self.n_removed = int(np.count_nonzero(~keep))
        if self.n_removed:
            sub = TetMesh(mesh.points, mesh.cells[keep], mesh.scalars, {}, mesh.scalar_name, mesh.name)
            conn = sub.connectivity("standard")
            cells = sub.cells
            lmax = sub.max_edge_lengths()
            vol = sub.signed_volumes()
        else:
            cells = mesh.cells
            lmax = mesh.max_edge_lengths()
            vol = mesh.signed_volumes()
        self.n_cells = int(cells.shape[0])
        self.points = mesh.points
        self.normals = np.ascontiguousarray(conn.normals)
        self.offsets = np.ascontiguousarray(conn.offsets)
        self.neighbor = np.ascontiguousarray(conn.neighbor)
        self.neighbor_face = np.ascontiguousarray(conn.neighbor_face)
        self.gradient = np.ascontiguousarray(conn.gradient)
        self.gradient_constant = np.ascontiguousarray(conn.gradient_constant)
        self.tie_tol = np.ascontiguousarray(TIE_REL * lmax)
        # shared faces whose two cells lie on the same side (a folded, self-overlapping mesh)
        tt, ff = np.nonzero(self.neighbor >= 0)
        dots = np.einsum("ij,ij->i", self.normals[tt, ff],
                         self.normals[self.neighbor[tt, ff], self.neighbor_face[tt, ff]])
        self.n_folded_faces = int(np.count_nonzero(dots > 0.0)) // 2
        bc = conn.boundary_faces[:, 0].copy()
        bf = conn.boundary_faces[:, 1].copy()
        bv = cells[bc[:, None], conn.face_vertices[bf]]
        # face_vertices are outward for positively oriented cells; flip the others
        neg = vol[bc] < 0
        bv[neg] = bv[neg][:, [0, 2, 1]]
        self.boundary_vertices = np.ascontiguousarray(bv, dtype=np.int64)
        self.boundary_cell = bc.astype(np.int64)
        self.boundary_face = bf.astype(np.int64)
        b = mesh.corners
        self.diagonal = float(np.linalg.norm(b[1] - b[0])) if mesh.n_points else 0.0


_SETUPS: "weakref.WeakKeyDictionary[TetMesh, ReferenceSetup]" = weakref.WeakKeyDictionary()


def prepare_mesh(mesh: TetMesh) -> ReferenceSetup:
    """The cached :class:`ReferenceSetup` of ``mesh`` (treat meshes as immutable)."""
    s = _SETUPS.get(mesh)
    if s is None:
        s = ReferenceSetup(mesh)
        _SETUPS[mesh] = s
    return s


# ------------------------------------------------------------------ camera and rays
def pixel_rays(camera: Camera):
    """Ray geometry of every pixel of the camera's viewport.

    Returns
    -------
    origin : ndarray, shape (H, W, 3), float64
        Model-space point of pixel ``(i, j)`` (``origin[j, i]``) on the near plane
        (normalised device ``z = -1``), through window ``(vx + i + 0.5, vy + j + 0.5)``.
    direction : ndarray, shape (3,), float64
        Unit ray direction (model space), the same for all pixels.
    length : float
        Ray parameter of the far plane (model-space distance near to far).
    """
    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    if persp:
        raise ValueError("pixel_rays is the orthographic camera's (one direction); "
                         "pixel_ray_field gives a perspective camera's rays")
    inv = np.linalg.inv(mvp)
    xn = 2.0 * (np.arange(vw) + 0.5) / vw - 1.0
    yn = 2.0 * (np.arange(vh) + 0.5) / vh - 1.0
    ndc = np.empty((vh, vw, 4))
    ndc[..., 0] = xn[None, :]
    ndc[..., 1] = yn[:, None]
    ndc[..., 2] = -1.0
    ndc[..., 3] = 1.0
    o = ndc @ inv.T
    origin = o[..., :3] / o[..., 3:4]
    d = inv[:3, :3] @ np.array([0.0, 0.0, 2.0])
    length = float(np.linalg.norm(d))
    return np.ascontiguousarray(origin), d / length, length


def pixel_ray_field(camera: Camera):
    """Every pixel's ray, orthographic or perspective: from the near plane to the far plane
    through the pixel centre.

    Returns
    -------
    origin : (H, W, 3) float64
        The ray's point on the near plane (normalised device ``z = -1``).
    direction : (H, W, 3) float64
        Unit direction towards the pixel's point on the far plane (``z = +1``): the same for
        every pixel of an orthographic camera, from the eye through the pixel for a
        perspective one.
    length : (H, W) float64
        Model-space distance from the near to the far point.
    """
    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    if not persp:
        origin, d, length = pixel_rays(camera)
        return (origin, np.ascontiguousarray(np.broadcast_to(d, origin.shape)),
                np.full(origin.shape[:2], length))
    inv = np.linalg.inv(mvp)
    xn = 2.0 * (np.arange(vw) + 0.5) / vw - 1.0
    yn = 2.0 * (np.arange(vh) + 0.5) / vh - 1.0
    ends = []
    for z in (-1.0, 1.0):
        ndc = np.empty((vh, vw, 4))
        ndc[..., 0] = xn[None, :]
        ndc[..., 1] = yn[:, None]
        ndc[..., 2] = z
        ndc[..., 3] = 1.0
        o = ndc @ inv.T
        if not np.all(np.abs(o[..., 3]) > 0.0):
            raise ValueError("the perspective projection's near and far planes must be at "
                             "finite distances in front of the eye")
        ends.append(o[..., :3] / o[..., 3:4])
    d = ends[1] - ends[0]
    length = np.linalg.norm(d, axis=-1)
    return (np.ascontiguousarray(ends[0]), np.ascontiguousarray(d / length[..., None]),
            np.ascontiguousarray(length))


def _check_camera(camera: Camera, with_kind: bool = False):
    mv = np.asarray(camera.modelview, np.float64)
    pr = np.asarray(camera.projection, np.float64)
    if mv.shape != (4, 4) or pr.shape != (4, 4):
        raise ValueError("camera matrices must be 4x4")
    if not (np.all(np.isfinite(mv)) and np.all(np.isfinite(pr))):
        raise ValueError("camera matrices must be finite")
    if np.any(np.abs(mv[3, :3]) > 1e-12) or abs(mv[3, 3] - 1.0) > 1e-12:
        raise ValueError("the modelview's last row must be (0, 0, 0, 1)")
    persp = abs(pr[3, 3] - 1.0) > 1e-12 or bool(np.any(np.abs(pr[3, :3]) > 1e-12))
    if persp and abs(np.linalg.det(pr)) == 0.0:
        raise ValueError("the camera's projection is singular")
    vx, vy, vw, vh = (int(v) for v in camera.viewport)
    if vw <= 0 or vh <= 0:
        raise ValueError(f"viewport must have positive width and height, got {camera.viewport}")
    mvp = pr @ mv
    if abs(np.linalg.det(mvp if persp else mvp[:3, :3])) == 0.0:
        raise ValueError("the camera's modelview-projection is singular")
    if with_kind:
        return mvp, (vx, vy, vw, vh), persp
    return mvp, (vx, vy, vw, vh)


# ------------------------------------------------------------------ entry search (coverage)
@jit(fastmath=False)
def _edge(ia, ib, xw, yw, px, py):
    """Edge function of the directed edge ia -> ib at (px, py), with the symbolic perturbation
    p + (eps, -eps^2) deciding exact zeros (the emulated rasterizer's top-left rule, y up: a
    centre on a left or a top edge is inside, docs/pipeline.md). The value is computed from the edge's vertices in a
    canonical order (lower vertex id first), so the two triangles sharing an edge get exactly
    opposite values and every point is covered by exactly one of them."""
    if ia < ib:
        u, v, sg = ia, ib, 1.0
    else:
        u, v, sg = ib, ia, -1.0
    dx = xw[v] - xw[u]
    dy = yw[v] - yw[u]
    e = dx * (py - yw[u]) - dy * (px - xw[u])
    if e == 0.0:
        # e at p + (eps, -eps^2) is -dy eps - dx eps^2: the sign of -dy, or of -dx where
        # dy == 0 (a horizontal edge: the point moves down)
        if dy != 0.0:
            s = -1.0 if dy > 0.0 else 1.0
        else:
            s = -1.0 if dx > 0.0 else 1.0
        return 0.0, sg * s
    return sg * e, (sg if e > 0.0 else -sg)


@jit(fastmath=False)
def _entries(bv, bcell, bface, xw, yw, lamv, orient, W, H, count_only, ptr, e_lam, e_cell, e_face,
             persp, wv, P, org, rdir):
    """Front-facing boundary triangles covering each pixel centre (two passes: count, fill).

    Orthographic: the entry's ray parameter is the window-space barycentric interpolation of
    the vertices' (``lamv``, exact: it is affine there). Perspective (``persp``): the
    barycentrics are made perspective-correct (each divided by its vertex's clip ``w``), which
    gives the entry point's barycentrics on the model-space triangle exactly; the point is
    then projected on the pixel's ray (``org``, ``rdir``)."""
    fill = np.zeros(W * H, np.int64)
    total = 0
    for k in range(bv.shape[0]):
        a, b, c = bv[k, 0], bv[k, 1], bv[k, 2]
        A2 = (xw[b] - xw[a]) * (yw[c] - yw[a]) - (yw[b] - yw[a]) * (xw[c] - xw[a])
        if not (A2 * orient < 0.0):
            continue                   # back-facing or edge-on
        sgn = 1.0 if A2 > 0.0 else -1.0
        xmin = min(xw[a], min(xw[b], xw[c]))
        xmax = max(xw[a], max(xw[b], xw[c]))
        ymin = min(yw[a], min(yw[b], yw[c]))
        ymax = max(yw[a], max(yw[b], yw[c]))
        # clamp before converting: a huge projected triangle must not overflow the int
        xmin = max(xmin, -2.0)
        ymin = max(ymin, -2.0)
        xmax = min(xmax, W + 2.0)
        ymax = min(ymax, H + 2.0)
        if not (xmin <= xmax and ymin <= ymax):
            continue
        i0 = max(0, int(math.ceil(xmin - 0.5)) - 1)
        i1 = min(W - 1, int(math.floor(xmax - 0.5)) + 1)
        j0 = max(0, int(math.ceil(ymin - 0.5)) - 1)
        j1 = min(H - 1, int(math.floor(ymax - 0.5)) + 1)
        for j in range(j0, j1 + 1):
            py = j + 0.5
            for i in range(i0, i1 + 1):
                px = i + 0.5
                eab, sab = _edge(a, b, xw, yw, px, py)
                if sab != sgn:
                    continue
                ebc, sbc = _edge(b, c, xw, yw, px, py)
                if sbc != sgn:
                    continue
                eca, sca = _edge(c, a, xw, yw, px, py)
                if sca != sgn:
                    continue
                pid = j * W + i
                if count_only:
                    ptr[pid + 1] += 1
                else:
                    if persp:
                        ba = ebc / wv[a]
                        bb = eca / wv[b]
                        bc = eab / wv[c]
                        ssum = ba + bb + bc
                        if ssum != 0.0:
                            ba /= ssum
                            bb /= ssum
                            bc /= ssum
                        else:
                            ba = 1.0 / 3.0
                            bb = 1.0 / 3.0
                            bc = 1.0 / 3.0
                        lam = 0.0
                        for q3 in range(3):
                            x = ba * P[a, q3] + bb * P[b, q3] + bc * P[c, q3]
                            lam += (x - org[pid, q3]) * rdir[pid, q3]
                    else:
                        ssum = eab + ebc + eca
                        if ssum != 0.0:
                            lam = (ebc * lamv[a] + eca * lamv[b] + eab * lamv[c]) / ssum
                        else:
                            lam = (lamv[a] + lamv[b] + lamv[c]) / 3.0
                    q = ptr[pid] + fill[pid]
                    fill[pid] += 1
                    e_lam[q] = lam
                    e_cell[q] = bcell[k]
                    e_face[q] = bface[k]
                total += 1
    return total


def _find_entries(setup: ReferenceSetup, mvp, vw, vh, length, persp=False, origin=None,
                  rdir=None):
    P = setup.points
    if persp:
        clip = P @ mvp[:3, :3].T + mvp[:3, 3]
        w = P @ mvp[3, :3] + mvp[3, 3]
        used = np.unique(setup.boundary_vertices)
        if used.size and not np.all(w[used] > 0.0):
            raise ValueError("perspective: part of the mesh is at or behind the eye; the "
                             "reference renders perspective views with the whole mesh in "
                             "front of the eye (move the camera out, or use a parallel one)")
        wv = np.ascontiguousarray(np.where(w > 0.0, w, 1.0))
        xw = np.ascontiguousarray((clip[:, 0] / wv + 1.0) * (0.5 * vw))
        yw = np.ascontiguousarray((clip[:, 1] / wv + 1.0) * (0.5 * vh))
        lamv = np.zeros(P.shape[0])
        # the map x -> (M x) / w has Jacobian determinant det(M) / w^4: its sign is det(M)'s
        orient = 1.0 if np.linalg.det(mvp) > 0 else -1.0
        org = np.ascontiguousarray(origin.reshape(-1, 3))
        rd = np.ascontiguousarray(rdir.reshape(-1, 3))
    else:
        lin, tr = mvp[:3, :3], mvp[:3, 3]
        clip = P @ lin.T + tr
        xw = np.ascontiguousarray((clip[:, 0] + 1.0) * (0.5 * vw))
        yw = np.ascontiguousarray((clip[:, 1] + 1.0) * (0.5 * vh))
        lamv = np.ascontiguousarray((clip[:, 2] + 1.0) * (0.5 * length))
        orient = 1.0 if np.linalg.det(lin) > 0 else -1.0
        wv = np.ones(P.shape[0])
        org = np.zeros((1, 3))
        rd = np.zeros((1, 3))
    ptr = np.zeros(vw * vh + 1, np.int64)
    dummy_f = np.empty(0)
    dummy_i = np.empty(0, np.int64)
    _entries(setup.boundary_vertices, setup.boundary_cell, setup.boundary_face, xw, yw, lamv, orient,
             vw, vh, True, ptr, dummy_f, dummy_i, dummy_i, persp, wv, P, org, rd)
    np.cumsum(ptr, out=ptr)
    n = int(ptr[-1])
    e_lam = np.empty(n)
    e_cell = np.empty(n, np.int64)
    e_face = np.empty(n, np.int64)
    _entries(setup.boundary_vertices, setup.boundary_cell, setup.boundary_face, xw, yw, lamv, orient,
             vw, vh, False, ptr, e_lam, e_cell, e_face, persp, wv, P, org, rd)
    return ptr, e_lam, e_cell, e_face


# ------------------------------------------------------------------ segment integrals
@jit(fastmath=False)
def _tf_at(s, ts, rgb, tau, out):
    """Colour (out[0:3]) and extinction (out[3]) of the piecewise-linear TF at s (clamped)."""
    n = ts.shape[0]
    if n == 1 or s <= ts[0]:
        out[0] = rgb[0, 0]
        out[1] = rgb[0, 1]
        out[2] = rgb[0, 2]
        out[3] = tau[0]
        return
    if s >= ts[n - 1]:
        out[0] = rgb[n - 1, 0]
        out[1] = rgb[n - 1, 1]
        out[2] = rgb[n - 1, 2]
        out[3] = tau[n - 1]
        return
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= s:
            lo = mid
        else:
            hi = mid
    t = (s - ts[lo]) / (ts[hi] - ts[lo])
    for c in range(3):
        out[c] = rgb[lo, c] + t * (rgb[hi, c] - rgb[lo, c])
    out[3] = tau[lo] + t * (tau[hi] - tau[lo])


@jit(fastmath=False)
def _insert(us, nu, u):
    """Insert u (0 < u < 1) into the sorted us[0:nu] (us[0] = 0, us[nu-1] = 1)."""
    k = nu - 1
    while k > 0 and us[k - 1] > u:
        k -= 1
    for m in range(nu, k, -1):
        us[m] = us[m - 1]
    us[k] = u
    return nu + 1


@jit(fastmath=False)
def _breaks(sf, sb, ts, us):
    """u in [0, 1] where the linear scalar sf -> sb crosses a TF control point (sorted)."""
    us[0] = 0.0
    nu = 1
    ds = sb - sf
    k = ts.shape[0]
    if ds > 0.0:
        for j in range(k):
            if ts[j] > sf and ts[j] < sb:
                us[nu] = (ts[j] - sf) / ds
                nu += 1
    elif ds < 0.0:
        for j in range(k - 1, -1, -1):
            if ts[j] < sf and ts[j] > sb:
                us[nu] = (ts[j] - sf) / ds
                nu += 1
    us[nu] = 1.0
    return nu + 1


@jit(fastmath=False, inline="always")
def _emission_poly(ca, cb, h, ta, k, assoc, escale, pc):
    """Coefficients ``pc[0..2, c]`` (in the distance along a piece of length ``h``) of the
    emission term of one linear transfer-function piece from ``ca`` to ``cb``: associated
    colour ``c(x) tau(x)`` (quadratic; ``ta`` is tau at the start, ``k`` its slope) or plain
    emission ``escale c(x)`` (linear)."""
    for c in range(3):
        m = (cb[c] - ca[c]) / h
        if assoc:
            pc[0, c] = ca[c] * ta
            pc[1, c] = ca[c] * k + m * ta
            pc[2, c] = m * k
        else:
            pc[0, c] = escale * ca[c]
            pc[1, c] = escale * m
            pc[2, c] = 0.0


@jit(fastmath=False)
def _quad(h, pc, q0, q1, q2, assoc, escale, rem_after, t_stop, delta, econst, Z, gx, gw, st):
    """st[0:3] += int_0^h P(x) exp(-Q(x)) dx per channel, P(x) = pc[0] + pc[1] x + pc[2] x^2,
    Q(x) = q0 + q1 x + q2 x^2 (non-decreasing where it is an optical depth), by Gauss-Legendre
    on sub-pieces with |Q'| w + |q2| w^2 <= delta; st[4] += the error bound of
    :func:`gauss_error_constant`. Stops the ray (st[5] = 1, st[3] = Q there) where what is
    left of it is provably below t_stop (t_stop < 0: never)."""
    x = 0.0
    aq2 = abs(q2)
    while x < h:
        Qx = q0 + x * (q1 + q2 * x)
        eQ = math.exp(-Qx)
        if t_stop >= 0.0:
            R = eQ if assoc else eQ * escale * ((h - x) + rem_after)
            if R <= t_stop:
                st[4] += R
                st[5] = 1.0
                st[3] = Qx
                return
        dQ = abs(q1 + 2.0 * q2 * x)
        den = dQ + math.sqrt(dQ * dQ + 4.0 * aq2 * delta)
        last = False
        w = 2.0 * delta / den if den > 0.0 else h - x
        if w >= h - x:
            w = h - x
            last = True
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for g in range(gx.shape[0]):
            X = x + w * gx[g]
            e = gw[g] * math.exp(-(q0 + X * (q1 + q2 * X)))
            s0 += e * (pc[0, 0] + X * (pc[1, 0] + X * pc[2, 0]))
            s1 += e * (pc[0, 1] + X * (pc[1, 1] + X * pc[2, 1]))
            s2 += e * (pc[0, 2] + X * (pc[1, 2] + X * pc[2, 2]))
        st[0] += w * s0
        st[1] += w * s1
        st[2] += w * s2
        pm = 0.0
        for c in range(3):
            Pj = pc[0, c] + x * (pc[1, c] + x * pc[2, c])
            dP = pc[1, c] + 2.0 * pc[2, c] * x
            v = abs(Pj) + abs(dP) * w * Z + abs(pc[2, c]) * w * w * Z * Z
            if v > pm:
                pm = v
        st[4] += 0.5 * w * econst * eQ * pm
        if last:
            break
        xn = x + w
        if xn <= x:
            break
        x = xn


@jit(fastmath=False)
def _seg_ea(sf, sb, L, rem_after, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z, gx, gw,
            us, ca, cb, pc, st):
    """Emission-absorption of one segment, attenuated by the ray's optical depth st[3] so far."""
    nu = _breaks(sf, sb, ts, us)
    ds = sb - sf
    for p in range(nu - 1):
        ua = us[p]
        ub = us[p + 1]
        h = (ub - ua) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * ua, ts, rgb, tau, ca)
        _tf_at(sf + ds * ub, ts, rgb, tau, cb)
        ta = ca[3]
        tb = cb[3]
        Dp = 0.5 * (ta + tb) * h
        D0 = st[3]
        k = (tb - ta) / h
        rem = rem_after + (1.0 - ub) * L
        if assoc and ca[0] == cb[0] and ca[1] == cb[1] and ca[2] == cb[2]:
            # constant colour: int c tau exp(-D) = c (exp(-D0) - exp(-D0 - Dp)), exact
            f = math.exp(-D0) * -math.expm1(-Dp)
            for c in range(3):
                st[c] += ca[c] * f
        else:
            _emission_poly(ca, cb, h, ta, k, assoc, escale, pc)
            _quad(h, pc, D0, ta, 0.5 * k, assoc, escale, rem, t_stop, delta, econst, Z, gx, gw, st)
            if st[5] != 0.0:
                return
        st[3] = D0 + Dp
        if t_stop >= 0.0:
            eD = math.exp(-st[3])
            R = eD if assoc else eD * escale * rem
            if R <= t_stop:
                st[4] += R
                st[5] = 1.0
                return


@jit(fastmath=False)
def _dc_weight(z, mode, near, far, density):
    if mode == 0:
        if far == near:
            return 1.0 if z <= near else 0.0
        w = (far - z) / (far - near)
        return 0.0 if w < 0.0 else (1.0 if w > 1.0 else w)
    return math.exp(-density * (z - near)) if z > near else 1.0


@jit(fastmath=False)
def _seg_emission(sf, sb, L, za, zb, dc, dmode, near, far, density, continuous, ts, rgb, tau, assoc, escale,
                  delta, econst, Z, gx, gw, g3x, g3w, us, ca, cb, pc, st):
    """Emission only (dc False) or depth-cued emission of one segment into st[0:3] (exact for
    the polynomial cases; exp depth cueing by :func:`_quad`)."""
    nu = _breaks(sf, sb, ts, us)
    dz = zb - za
    if dc and continuous and dz != 0.0:
        u = (near - za) / dz
        if u > 0.0 and u < 1.0:
            nu = _insert(us, nu, u)
        if dmode == 0:
            u = (far - za) / dz
            if u > 0.0 and u < 1.0:
                nu = _insert(us, nu, u)
    ds = sb - sf
    wf = 1.0
    if dc and not continuous:
        wf = _dc_weight(za, dmode, near, far, density)
        if wf == 0.0:
            return
    for p in range(nu - 1):
        ua = us[p]
        ub = us[p + 1]
        h = (ub - ua) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * ua, ts, rgb, tau, ca)
        _tf_at(sf + ds * ub, ts, rgb, tau, cb)
        ta = ca[3]
        k = (cb[3] - ta) / h
        _emission_poly(ca, cb, h, ta, k, assoc, escale, pc)
        z0 = za + dz * ua
        z1 = za + dz * ub
        zmid = 0.5 * (z0 + z1)
        if dc and continuous and dmode == 1 and zmid > near:
            # exp(-density (z - near)), z linear in x: Gauss with the error bound
            _quad(h, pc, density * (z0 - near), density * (z1 - z0) / h, 0.0, assoc, escale, 0.0, -1.0,
                  delta, econst, Z, gx, gw, st)
            continue
        # polynomial integrand of degree <= 3 (linear weight): 3-point Gauss is exact
        w0 = 1.0
        w1 = 0.0
        if dc and continuous and dmode == 0:
            w0 = _dc_weight(z0, 0, near, far, density)
            w1 = (_dc_weight(z1, 0, near, far, density) - w0) / h
        for g in range(g3x.shape[0]):
            X = h * g3x[g]
            wt = g3w[g] * h * wf * (w0 + w1 * X)
            for c in range(3):
                st[c] += wt * (pc[0, c] + X * (pc[1, c] + X * pc[2, c]))


@jit(fastmath=False)
def _seg_absorption(sf, sb, L, ts, rgb, tau, us, ca, cb, st):
    nu = _breaks(sf, sb, ts, us)
    ds = sb - sf
    for p in range(nu - 1):
        h = (us[p + 1] - us[p]) * L
        if not (h > 0.0):
            continue
        _tf_at(sf + ds * us[p], ts, rgb, tau, ca)
        _tf_at(sf + ds * us[p + 1], ts, rgb, tau, cb)
        st[3] += 0.5 * (ca[3] + cb[3]) * h


@jit(fastmath=False)
def _seg_mip(sf, sb, ts, rgb, tau, ca, st):
    lo = min(sf, sb)
    hi = max(sf, sb)
    _tf_at(lo, ts, rgb, tau, ca)
    for c in range(3):
        if ca[c] > st[c]:
            st[c] = ca[c]
    _tf_at(hi, ts, rgb, tau, ca)
    for c in range(3):
        if ca[c] > st[c]:
            st[c] = ca[c]
    for j in range(ts.shape[0]):
        if ts[j] > lo and ts[j] < hi:
            for c in range(3):
                if rgb[j, c] > st[c]:
                    st[c] = rgb[j, c]
    n = ts.shape[0]
    s0 = ts[0]
    s1 = ts[n - 1]
    u = 1.0
    if s1 > s0:
        u = (hi - s0) / (s1 - s0)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
    if u > st[3]:
        st[3] = u


@jit(fastmath=False)
def _seg_iso(sf, sb, lam_a, L, gx_, gy_, gz_, isov, icol, iop, lit, ldir, lcol, amb, clampl, t_stop, cu, ck,
             st):
    """Isosurface crossings of one segment, composited front to back into st (st[3] =
    transmittance). A crossing of iso-value v is where the side (s >= v) changes between the
    segment's ends, which counts every crossing of a continuous field exactly once."""
    ds = sb - sf
    n = 0
    for k in range(isov.shape[0]):
        v = isov[k]
        if (sf >= v) != (sb >= v):
            u = (v - sf) / ds
            # insertion by (u, k)
            q = n
            while q > 0 and cu[q - 1] > u:
                cu[q] = cu[q - 1]
                ck[q] = ck[q - 1]
                q -= 1
            cu[q] = u
            ck[q] = k
            n += 1
    if n == 0:
        return
    l0 = 1.0
    l1 = 1.0
    l2 = 1.0
    if lit:
        g = math.sqrt(gx_ * gx_ + gy_ * gy_ + gz_ * gz_)
        nx = 0.0
        ny = 0.0
        nz = 0.0
        if g > 0.0:
            nx = gx_ / g
            ny = gy_ / g
            nz = gz_ / g
        l0 = amb[0]
        l1 = amb[1]
        l2 = amb[2]
        for m in range(ldir.shape[0]):
            d = abs(nx * ldir[m, 0] + ny * ldir[m, 1] + nz * ldir[m, 2])
            l0 += d * lcol[m, 0]
            l1 += d * lcol[m, 1]
            l2 += d * lcol[m, 2]
        if clampl:
            l0 = min(max(l0, 0.0), 1.0)
            l1 = min(max(l1, 0.0), 1.0)
            l2 = min(max(l2, 0.0), 1.0)
    for q in range(n):
        k = ck[q]
        a = iop[k]
        T = st[3]
        st[0] += T * a * icol[k, 0] * l0
        st[1] += T * a * icol[k, 1] * l1
        st[2] += T * a * icol[k, 2] * l2
        st[3] = T * (1.0 - a)
        if st[6] < 0.0:
            st[6] = lam_a + cu[q] * L          # depth of the first hit
        if st[3] <= t_stop:
            st[4] += st[3]
            st[5] = 1.0
            return


# ------------------------------------------------------------------ the walk
@jit(fastmath=False)
def _trace(o0, o1, o2, r0, r1, r2, lam_far, zo, z1, k0, k1, e_lam, e_cell, e_face,
           normals, offsets, neighbor, nface, grad, gconst, tie_tol, entry_tol, max_steps,
           model, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z, gx, gw, g3x, g3w,
           dmode, near, far, density, continuous, isov, icol, iop, lit, ldir, lcol, amb, clampl,
           us, ca, cb, pc, cu, ck, st, cnt):
    """Walk one pixel's ray; results in st (colour, optical depth / transmittance, bound,
    terminated, first-hit depth) and cnt (segments, entries used, entries skipped, step cap,
    degenerate exits, fold exits)."""
    for c in range(7):
        st[c] = 0.0
    if model == 4:
        st[3] = 1.0
    st[6] = -1.0
    for c in range(6):
        cnt[c] = 0
    lam_done = -np.inf
    steps = 0
    done = False
    for e in range(k0, k1):
        if done:
            break
        lam = e_lam[e]
        if lam < lam_done - entry_tol:
            cnt[2] += 1               # entry inside a stretch already walked
            continue
        if lam < lam_done:
            lam = lam_done
        if lam >= lam_far:
            break
        cnt[1] += 1
        t = e_cell[e]
        fin = e_face[e]
        s_cur = (grad[t, 0] * (o0 + lam * r0) + grad[t, 1] * (o1 + lam * r1) + grad[t, 2] * (o2 + lam * r2)
                 + gconst[t])
        while True:
            steps += 1
            if steps > max_steps:
                cnt[3] = 1
                done = True
                break
            x0 = o0 + lam * r0
            x1 = o1 + lam * r1
            x2 = o2 + lam * r2
            best = -1
            best_lam = 0.0
            best_d = 0.0
            best_in = False
            tt = tie_tol[t]
            for i in range(4):
                if i == fin:
                    continue
                d = normals[t, i, 0] * r0 + normals[t, i, 1] * r1 + normals[t, i, 2] * r2
                if d <= EPS_DIR:
                    continue
                li = lam + (offsets[t, i] - (normals[t, i, 0] * x0 + normals[t, i, 1] * x1
                                             + normals[t, i, 2] * x2)) / d
                if li < lam:
                    li = lam
                inside = neighbor[t, i] >= 0
                if best < 0 or li < best_lam - tt:
                    take = True
                elif li <= best_lam + tt:
                    # tie (edge or vertex): stay in the mesh, then the most head-on face
                    if inside != best_in:
                        take = inside
                    else:
                        take = d > best_d
                else:
                    take = False
                if take:
                    best = i
                    best_lam = li
                    best_d = d
                    best_in = inside
            if best < 0:
                # no leaving face (numerically flat cell): leave through the most leaving face
                cnt[4] += 1
                bd = -np.inf
                for i in range(4):
                    if i == fin:
                        continue
                    d = normals[t, i, 0] * r0 + normals[t, i, 1] * r1 + normals[t, i, 2] * r2
                    if d > bd:
                        bd = d
                        best = i
                best_lam = lam
            lam_x = best_lam
            s_x = (grad[t, 0] * (o0 + lam_x * r0) + grad[t, 1] * (o1 + lam_x * r1)
                   + grad[t, 2] * (o2 + lam_x * r2) + gconst[t])
            # integrate [lam, lam_x] clipped to [0, lam_far]
            a = lam if lam > 0.0 else 0.0
            b = lam_x if lam_x < lam_far else lam_far
            if b >= a:
                cnt[0] += 1
                sa = s_cur
                sb = s_x
                span = lam_x - lam
                if span > 0.0:
                    if a > lam:
                        sa = s_cur + (s_x - s_cur) * ((a - lam) / span)
                    if b < lam_x:
                        sb = s_cur + (s_x - s_cur) * ((b - lam) / span)
                L = b - a
                if model == 0:
                    _seg_ea(sa, sb, L, lam_far - b, ts, rgb, tau, assoc, escale, t_stop, delta, econst, Z,
                            gx, gw, us, ca, cb, pc, st)
                elif model == 1 or model == 5:
                    _seg_emission(sa, sb, L, zo + z1 * a, zo + z1 * b, model == 5, dmode, near, far, density,
                                  continuous, ts, rgb, tau, assoc, escale, delta, econst, Z, gx, gw, g3x, g3w,
                                  us, ca, cb, pc, st)
                elif model == 2:
                    _seg_absorption(sa, sb, L, ts, rgb, tau, us, ca, cb, st)
                    eD = math.exp(-st[3])
                    if eD <= t_stop:
                        st[4] += eD
                        st[5] = 1.0
                elif model == 3:
                    _seg_mip(sa, sb, ts, rgb, tau, ca, st)
                    smax = sa if sa > sb else sb
                    if cnt[0] == 1 or smax > st[6]:
                        st[6] = smax             # largest scalar met (mip_mode="scalar")
                else:
                    _seg_iso(sa, sb, a, L, grad[t, 0], grad[t, 1], grad[t, 2], isov, icol, iop, lit, ldir, lcol,
                             amb, clampl, t_stop, cu, ck, st)
                if st[5] != 0.0:
                    done = True
                    break
            nb = neighbor[t, best]
            lam = lam_x
            if nb < 0:
                lam_done = lam_x
                break
            nf = nface[t, best]
            if normals[nb, nf, 0] * r0 + normals[nb, nf, 1] * r1 + normals[nb, nf, 2] * r2 > EPS_DIR:
                # folded mesh: the ray leaves the neighbour through the same face, so both cells
                # lie behind it: leave the mesh here (the entry list resumes the ray)
                cnt[5] += 1
                lam_done = lam_x
                break
            if lam >= lam_far:
                done = True
                break
            fin = nf
            t = nb
            s_cur = s_x


@jit(fastmath=False)
def _insertion_sort_entries(k0, k1, e_lam, e_cell, e_face):
    for a in range(k0 + 1, k1):
        lv = e_lam[a]
        cv = e_cell[a]
        fv = e_face[a]
        b = a
        while b > k0 and (e_lam[b - 1] > lv or (e_lam[b - 1] == lv and (e_cell[b - 1] > cv or (
                e_cell[b - 1] == cv and e_face[b - 1] > fv)))):
            e_lam[b] = e_lam[b - 1]
            e_cell[b] = e_cell[b - 1]
            e_face[b] = e_face[b - 1]
            b -= 1
        e_lam[b] = lv
        e_cell[b] = cv
        e_face[b] = fv


@jit(parallel=True, fastmath=False)
def _render_rows(p0, p1, origin, r, lam_far, zo, z1, ptr, e_lam, e_cell, e_face,
                 normals, offsets, neighbor, nface, grad, gconst, tie_tol, entry_tol, max_steps,
                 model, ts, rgb, tau, assoc, escale, t_stop, tol, deltas, econsts, Zs, gx, gw, g3x, g3w,
                 dmode, near, far, density, continuous, isov, icol, iop, lit, ldir, lcol, amb, clampl,
                 mip_scalar, out, bound, counts, level):
    """Pixels p0 .. p1-1 (independent: the result does not depend on the thread count)."""
    nts = ts.shape[0]
    niso = isov.shape[0]
    for pid in prange(p0, p1):
        us = np.empty(nts + 6)
        ca = np.empty(4)
        cb = np.empty(4)
        pc = np.empty((3, 3))
        cu = np.empty(niso + 1)
        ck = np.empty(niso + 1, np.int64)
        st = np.empty(7)
        cnt = np.zeros(6, np.int64)
        k0 = ptr[pid]
        k1 = ptr[pid + 1]
        _insertion_sort_entries(k0, k1, e_lam, e_cell, e_face)
        lev = 0
        while True:
            _trace(origin[pid, 0], origin[pid, 1], origin[pid, 2], r[pid, 0], r[pid, 1], r[pid, 2],
                   lam_far[pid], zo[pid], z1[pid],
                   k0, k1, e_lam, e_cell, e_face, normals, offsets, neighbor, nface, grad, gconst, tie_tol,
                   entry_tol, max_steps, model, ts, rgb, tau, assoc, escale, t_stop, deltas[lev], econsts[lev],
                   Zs[lev], gx, gw, g3x, g3w, dmode, near, far, density, continuous, isov, icol, iop, lit, ldir,
                   lcol, amb, clampl, us, ca, cb, pc, cu, ck, st, cnt)
            if st[4] <= tol or lev + 1 >= deltas.shape[0]:
                break
            lev += 1
        if model == 3 and mip_scalar and cnt[0] > 0:
            # colour of the largest scalar met along the ray (equal to the per-channel
            # maximum for a monotone TF)
            _tf_at(st[6], ts, rgb, tau, ca)
            st[0] = ca[0]
            st[1] = ca[1]
            st[2] = ca[2]
            s0 = ts[0]
            s1 = ts[nts - 1]
            u = 1.0
            if s1 > s0:
                u = (st[6] - s0) / (s1 - s0)
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            st[3] = u
        for c in range(7):
            out[pid, c] = st[c]
        bound[pid] = st[4]
        level[pid] = lev
        for c in range(6):
            counts[pid, c] = cnt[c]


# ------------------------------------------------------------------ public API
def _resolve_model(model, iso, mesh):
    if isinstance(model, OpticalModel):
        if iso is not None and not isinstance(model, Isosurface):
            raise ValueError("iso= is only used by the isosurface models")
        return model
    if isinstance(model, str):
        key = model.lower().replace("-", "_")
        if key in ("iso", "isosurface", "iso_flat", "isosurface_flat", "iso_lit", "isosurface_lit", "lit"):
            if iso is None:
                lo, hi = mesh.scalar_range
                iso = (0.5 * (lo + hi),)
            return Isosurface(isovalues=tuple(np.atleast_1d(np.asarray(iso, np.float64)).tolist()),
                              lit=key in ("iso_lit", "isosurface_lit", "lit"))
        if iso is not None:
            raise ValueError(f"iso= is only used by the isosurface models, not {model!r}")
        return get_model(key)
    raise ValueError(f"unknown optical model {model!r}")


def _lights(lights, ambient, camera, lit):
    if not lit:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3)
    if not lights:
        lights = [(camera.towards_viewer(), (HEADLIGHT,) * 3)]
    if ambient is None:
        ambient = (AMBIENT,) * 3
    ambient = np.broadcast_to(np.asarray(ambient, np.float64), (3,)) if np.ndim(ambient) == 0 else ambient
    dirs = []
    cols = []
    for item in lights:
        try:
            d, c = item
        except (TypeError, ValueError):
            raise ValueError("lights must be a list of (direction (3,), colour (3,)) pairs") from None
        d = np.asarray(d, np.float64).reshape(-1)
        c = np.asarray(c, np.float64).reshape(-1)
        if d.size != 3 or c.size != 3 or not np.all(np.isfinite(d)) or not np.all(np.isfinite(c)):
            raise ValueError("each light needs a finite direction (3,) and colour (3,)")
        nd = np.linalg.norm(d)
        if nd == 0:
            raise ValueError("a light direction must not be the zero vector")
        dirs.append(d / nd)
        cols.append(c)
    amb = np.asarray(ambient, np.float64).reshape(-1)
    if amb.size != 3:
        raise ValueError("ambient must be an (r, g, b) colour")
    return (np.array(np.reshape(dirs, (-1, 3)), order="C"), np.array(np.reshape(cols, (-1, 3)), order="C"),
            np.array(amb, order="C"))


def render_reference(mesh: TetMesh, camera: Camera, tf: TransferFunction | None = None, model="ea", *,
                     iso=None, lights=None, ambient=None, tol: float = 1e-6, background=(0.0, 0.0, 0.0, 0.0),
                     progress=None, depth_cue_sampling: str = "continuous", depth_reference=None,
                     clamp_lighting: bool = True, mip_mode: str = "channel",
                     max_steps: int | None = None, tile_rows: int = 32):
    """Render ``mesh`` by exact ray casting in float64.

    Parameters
    ----------
    mesh : TetMesh
    camera : Camera
        Orthographic (``Camera.orbit`` or any GL-style matrices with last rows (0, 0, 0, 1))
        or perspective (glFrustum-style projection; the whole mesh in front of the eye):
        every pixel's ray runs from the near to the far plane through its centre
        (:func:`pixel_ray_field`).
    tf : TransferFunction
        Colour and extinction per mesh unit (:mod:`celproj.optics.transfer`); not needed for
        isosurfaces.
    model : OpticalModel or str
        ``"ea"`` / ``"emission_absorption"``, ``"emission_only"``, ``"absorption_only"``,
        ``"mip"``, ``"depth_cue"``, ``"iso"`` (flat) or ``"iso_lit"`` (with ``iso=`` the
        iso-value(s)), or an instance of :mod:`celproj.optics.optical`'s models.
    iso : float or sequence of float, optional
        Iso-values when ``model`` is given by an isosurface name (default: the mid-range).
    lights : list of (direction (3,), colour (3,)), optional
        Directional lights of lit isosurfaces, model coordinates (double-sided, so the sign of
        a direction does not matter). Default (``None`` or empty): one headlight
        ``towards_viewer()`` of colour 0.8.
    ambient : float or (r, g, b), optional
        Ambient light colour of lit isosurfaces (default 0.2).
    tol : float
        Bound on the absolute error of every channel of every pixel from the evaluation of the
        volume rendering integral (quadrature and early ray termination), ``1e-15 <= tol <=
        0.5``. Geometry is exact up to float64 rounding (docs/reference_renderer.md).
    background : (r, g, b, a)
        Premultiplied; combined as the model's blending combines fragments with the cleared
        framebuffer (over, add, multiply, max).
    progress : callable(done_rows, total_rows), optional
        Called after each tile of rows.
    depth_cue_sampling : {"continuous", "front"}
        Depth cueing weight integrated along the ray (``"continuous"``, the definition) or
        taken at each cell's entry point (``"front"``: what a per-fragment fog does).
    depth_reference : (3,) array_like, optional
        Depth cueing: the depth ``z`` of a point ``x`` is its eye distance ``-z_eye``
        (default), or, with a model-space point ``c`` given, ``(x - c) . r``: the distance
        beyond the plane through ``c`` perpendicular to the rays (``celproj.projection.models.depthcue``
        measures from the bounding-sphere centre).
    clamp_lighting : bool
        Clamp the lit isosurface light colour to [0, 1] (GL clamps the vertex program's
        primary colour).
    mip_mode : {"channel", "scalar"}
        Maximum intensity projection: per channel the largest TF colour met along the ray and
        alpha the largest mapped scalar (``"channel"``, :mod:`celproj.optics.optical`'s definition,
        what MAX blending of the per-cell table values gives), or the TF colour of the
        largest scalar met (``"scalar"``); the same for a monotone TF.
    max_steps : int, optional
        Cell steps per pixel before the walk is abandoned (default ``2 n_cells + 64``);
        abandoned pixels are counted in ``stats["step_cap_pixels"]``.
    tile_rows : int
        Rows per kernel call (granularity of ``progress``).

    Returns
    -------
    image : ndarray, shape (H, W, 4), float64
        Premultiplied RGBA, rows bottom to top, not clamped.
    stats : dict
        Counters, the largest per-pixel error bound, timing, and per-pixel planes
        ``"error_bound"`` (H, W) float64, ``"transmittance"`` (H, W) float64 (EA, absorption,
        isosurfaces: the fraction of the background that shows through), ``"segments"``
        (H, W) int64, ``"entries"`` (H, W) int64, ``"first_hit"`` (H, W) float64 (isosurfaces:
        ray parameter of the first crossing, -1 where none).
    """
    t_start = time.perf_counter()
    if not isinstance(mesh, TetMesh):
        raise TypeError(f"mesh must be a TetMesh, got {type(mesh).__name__}")
    tol = float(tol)
    if not (1e-15 <= tol <= 0.5):
        raise ValueError(f"tol must lie in [1e-15, 0.5], got {tol!r}")
    if mip_mode not in ("channel", "scalar"):
        raise ValueError(f"mip_mode must be 'channel' or 'scalar', got {mip_mode!r}")
    if depth_cue_sampling not in ("continuous", "front"):
        raise ValueError(f"depth_cue_sampling must be 'continuous' or 'front', got {depth_cue_sampling!r}")
    m = _resolve_model(model, iso, mesh)
    bg = np.asarray(background, np.float64).reshape(-1)
    if bg.size != 4 or not np.all(np.isfinite(bg)):
        raise ValueError("background must be a finite (r, g, b, a)")
    if isinstance(m, EmissionAbsorption):
        code = 0
    elif isinstance(m, DepthCue):
        code = 5
    elif isinstance(m, EmissionOnly):
        code = 1
    elif isinstance(m, AbsorptionOnly):
        code = 2
    elif isinstance(m, MaximumIntensity):
        code = 3
    elif isinstance(m, Isosurface):
        code = 4
    else:
        raise ValueError(f"the reference renderer has no rule for model {m!r}")
    if code != 4:
        if not isinstance(tf, TransferFunction):
            raise ValueError(f"model {m.name} needs a TransferFunction (tf=)")
        # writable copies: Numba types read-only arrays separately (one more compilation)
        ts, rgb, tau = (np.array(a, dtype=np.float64, order="C", copy=True) for a in (tf.s, tf.rgb, tf.tau))
    else:
        ts, rgb, tau = np.zeros(1), np.zeros((1, 3)), np.zeros(1)
    emission = getattr(m, "emission", "associated")
    assoc = emission == "associated"
    escale = float(getattr(m, "emission_scale", 1.0))
    dmode, near, far, density = 0, 0.0, 1.0, 1.0
    if code == 5:
        if m.mode not in ("linear", "exp"):
            raise ValueError(f"unknown depth-cue mode {m.mode!r}")
        dmode = 0 if m.mode == "linear" else 1
        near, far, density = float(m.near), float(m.far), float(m.density)
    if code == 4:
        isov = np.array(m.isovalues, dtype=np.float64)
        icol = np.array(m.colors, dtype=np.float64).reshape(-1, 3).copy()
        iop = np.array(m.opacities, dtype=np.float64)
        lit = bool(m.lit)
    else:
        isov, icol, iop, lit = np.zeros(0), np.zeros((0, 3)), np.zeros(0), False
    ldir, lcol, amb = _lights(lights, ambient, camera, lit)

    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    setup = prepare_mesh(mesh)
    origin, r, lam_far = pixel_ray_field(camera)
    mv = np.asarray(camera.modelview, np.float64)
    if depth_reference is None:
        zo = -(origin @ mv[2, :3] + mv[2, 3])                  # eye distance at the near plane
        z1 = -(r @ mv[2, :3])
    else:
        c = np.asarray(depth_reference, np.float64).reshape(-1)
        if c.size != 3 or not np.all(np.isfinite(c)):
            raise ValueError("depth_reference must be a finite model-space point (3,)")
        zo = np.einsum("hwk,hwk->hw", origin - c, r)
        z1 = np.ones(zo.shape)
    if persp:
        ptr, e_lam, e_cell, e_face = _find_entries(setup, mvp, vw, vh, None, True, origin, r)
    else:
        ptr, e_lam, e_cell, e_face = _find_entries(setup, mvp, vw, vh, float(lam_far.flat[0]))
    deltas, econsts, Zs = quadrature_levels(tol)
    t_stop = 0.5 * tol if code in (0, 2, 4) else -1.0
    if max_steps is None:
        max_steps = 2 * setup.n_cells + 64
    entry_tol = ENTRY_REL * max(setup.diagonal, 1e-300)

    npx = vw * vh
    origin_f = np.ascontiguousarray(origin.reshape(npx, 3))
    r_f = np.ascontiguousarray(r.reshape(npx, 3))
    lam_f = np.ascontiguousarray(lam_far.reshape(npx))
    z1_f = np.ascontiguousarray(np.asarray(z1, np.float64).reshape(npx))
    zo_f = np.ascontiguousarray(zo.reshape(npx))
    out = np.zeros((npx, 7))
    bound = np.zeros(npx)
    counts = np.zeros((npx, 6), np.int64)
    level = np.zeros(npx, np.int64)
    tile_rows = max(1, int(tile_rows))
    t_kernel = time.perf_counter()
    for j0 in range(0, vh, tile_rows):
        j1 = min(vh, j0 + tile_rows)
        _render_rows(j0 * vw, j1 * vw, origin_f, r_f, lam_f, zo_f, z1_f, ptr, e_lam, e_cell, e_face,
                     setup.normals, setup.offsets, setup.neighbor, setup.neighbor_face, setup.gradient,
                     setup.gradient_constant, setup.tie_tol, entry_tol, int(max_steps), code, ts, rgb, tau,
                     assoc, escale, t_stop, tol, deltas, econsts, Zs, _GX, _GW, _G3X, _G3W, dmode, near, far,
                     density, depth_cue_sampling == "continuous", isov, icol, iop, lit, ldir, lcol, amb,
                     bool(clamp_lighting), mip_mode == "scalar", out, bound, counts, level)
        if progress is not None:
            progress(j1, vh)
    t_done = time.perf_counter()

    raw = out.reshape(vh, vw, 7)
    img = np.empty((vh, vw, 4))
    if code == 0:
        T = np.exp(-raw[..., 3])
        alpha = -np.expm1(-raw[..., 3])
        img[..., :3] = raw[..., :3] + T[..., None] * bg[:3]
        img[..., 3] = alpha + T * bg[3]
    elif code == 4:
        T = raw[..., 3].copy()
        img[..., :3] = raw[..., :3] + T[..., None] * bg[:3]
        img[..., 3] = (1.0 - T) + T * bg[3]
    elif code in (1, 5):
        T = np.ones((vh, vw))
        img[..., :3] = raw[..., :3] + bg[:3]
        img[..., 3] = bg[3]
    elif code == 2:
        T = np.exp(-raw[..., 3])
        img[...] = T[..., None] * bg
    else:
        T = np.ones((vh, vw))
        img[...] = np.maximum(raw[..., :4], bg)
    cnt = counts.reshape(vh, vw, 6)
    nseg = int(cnt[..., 0].sum())
    elapsed = t_done - t_kernel
    stats = {
        "path": "reference", "model": m.name, "tol": tol, "delta": float(deltas[0]),
        "width": vw, "height": vh, "rays": npx,
        "rays_hit": int(np.count_nonzero(cnt[..., 1])), "segments": nseg,
        "entries_used": int(cnt[..., 1].sum()), "entries_found": int(ptr[-1]),
        "entries_skipped": int(cnt[..., 2].sum()), "step_cap_pixels": int(cnt[..., 3].sum()),
        "flat_exits": int(cnt[..., 4].sum()), "fold_exits": int(cnt[..., 5].sum()),
        "folded_faces": setup.n_folded_faces, "max_error_bound": float(bound.max()) if npx else 0.0,
        "refined_pixels": int(np.count_nonzero(level)), "unconverged_pixels": int(np.count_nonzero(bound > tol)),
        "degenerate_cells_removed": setup.n_removed, "time_total_s": time.perf_counter() - t_start,
        "time_kernel_s": elapsed, "rays_per_second": npx / elapsed if elapsed > 0 else float("inf"),
        "threads": numba.get_num_threads(),
        "error_bound": bound.reshape(vh, vw), "transmittance": T, "segments_per_pixel": cnt[..., 0].copy(),
        "entries": cnt[..., 1].copy(), "first_hit": raw[..., 6].copy() if code == 4 else np.full((vh, vw), -1.0),
    }
    return img, stats
