"""Edge artifacts of the view-independent cell projection, and their fix (``--edge-fix``).

The slides ("Edge Artifacts: Caused by zero thickness along the edges. Can be solved") name two
effects; docs/cell_projection_models.md, "Edge artifacts", derives them and shows pictures.

1. **Interpolated invalid value.** On a front face ``F`` with vertices ``w_0, w_1, w_2`` the
   vertex program routes ``t_j = lambda_{G_j}(w_j)`` (the ray parameter of the face ``G_j``
   opposite ``w_j``) to texture component ``j`` and 0 to the other two vertices, so the
   rasterizer gives ``beta_j t_j`` (``beta_j`` the barycentric coordinate). That is exact for a
   leaving face. An entering face has its ``t_j`` overwritten by the invalid value ``V = 1000``
   at ``w_j`` only, and ``V beta_j`` goes to 0 at the edge of ``F`` opposite ``w_j`` (the edge
   ``F`` shares with ``G_j``, where two front faces meet): within ``beta_j < lambda_exit / V``
   of it the minimum picks ``V beta_j`` and the segment is too short (dark dots and lines on
   emission, missing absorption). No per-vertex constant can help: whatever ``w_j`` gets,
   the other two vertices give 0 there.
2. **Clamped first half texel.** The GeForce3 minimum texture holds ``min`` of its texel
   centres ``(i + 1/2) / n``; with CLAMP_TO_EDGE a coordinate in ``[0, 1/(2n)]`` returns the
   first texel, so where the true thickness goes to 0 (the edges a front face shares with a
   leaving face: the outline of every cell) the lookup gives ``scale / (2n)`` instead of 0,
   and the far end ``1 - 1/(2n)`` instead of 1. Every cell outline gets a thin extra segment
   (bright lines of the projected mesh on emission).

The fix (``mode="on"``), per effect:

1. **Constant invalid components.** Each vertex of ``F`` also carries the outward normals of
   the three faces ``G_0, G_1, G_2`` (``v[TEX1..3]``, 9 more floats, view independent). The
   vertex program marks the components whose face is not leaving (``n_out . r <= 0``) at
   *every* vertex of ``F`` and writes ``V`` there, so the invalid component is the constant
   ``V`` over the whole face and never undercuts the real exit. Six more instructions.
2. **Texel-centred minimum texture.** The texture holds ``min(i, j, k) / (n - 1)`` (nodes on
   the texel centres) and the vertex program maps a parameter ``x`` to ``(1 - 1/n) x / scale +
   1/(2n)``, so 0 and 1 fall on the first and last texel centres and are exact; invalid values
   still clamp to 1. Two instructions and ``c[9] = (1 - 1/n, 1/(2n), 0, 0)``. The Radeon 8500
   path computes the minimum with CND0 and needs only part 1.
3. **Texel-centred length axis** (3D tables, both cards). The table's length coordinate ``l/D``
   has the same first half texel: a zero-length segment reads the table at ``l = D/(2 n_l)``.
   With ``centred_length_axis`` the program writes ``o[TEX3] = ((1 - 1/n_l) scale/D, 0,
   1/(2 n_l))``, the table holds lengths ``k D / (n_l - 1)`` (:func:`centred_length_nodes`),
   and the Radeon program adds ``t3.r`` (:func:`centred_length_afs`); the GeForce3 dot product
   with ``(m, m, 1)`` adds it by itself.

:func:`apply_edge_fix` rewrites a cell-projection vertex program (the routing instruction of
``programs/weiler2002/cellproj.vp``), :func:`edge_fix_attributes` builds the extra vertex
arrays, :func:`~celproj.projection.mintex.make_centred_min_texture` the texture (the
minimum texture's one definition, :mod:`celproj.projection.mintex`, re-exported here);
:func:`ray_segments` casts float64 rays through a mesh for the measurements and the tests.
"""
from __future__ import annotations

import re

import numpy as np

from .mintex import centred_min_texture_data, make_centred_min_texture

__all__ = ["EDGE_FIX_MODES", "EDGE_FIX_ATTRIBS", "EDGE_FIX_PARAMETER", "apply_edge_fix",
           "edge_fix_attributes", "edge_fix_parameters", "centred_length_nodes",
           "centred_length_afs", "centred_min_texture_data",
           "make_centred_min_texture", "outward_normals", "ray_segments", "pixel_rays"]

#: Values of ``--edge-fix``.
EDGE_FIX_MODES = ("off", "on")
#: Vertex attributes the fixed program reads: v[TEX1], v[TEX2], v[TEX3] (NV_vertex_program
#: Table X.2: attributes 9, 10, 11) = outward normals of G_0, G_1, G_2.
EDGE_FIX_ATTRIBS = (9, 10, 11)
#: Program parameter of the texel-centred mapping.
EDGE_FIX_PARAMETER = 9

_TEX3 = re.compile(r"^(?P<indent>[ \t]*)MUL[ \t]+o\[TEX3\]\.x[ \t]*,[ \t]*v\[TEX0\]\.w[ \t]*,"
                   r"[ \t]*c\[8\]\.y[ \t]*;(?P<rest>.*)$", re.M)
_ROUTING = re.compile(r"^(?P<indent>[ \t]*)MUL[ \t]+(?P<dst>[^,;#]+?)[ \t]*,[ \t]*R5\.x[ \t]*,"
                      r"[ \t]*c\[[ \t]*A0\.x[ \t]*\+[ \t]*18[ \t]*\][ \t]*;(?P<rest>.*)$", re.M)


def apply_edge_fix(vp_text: str, *, centred_min_texture: bool = True,
                   centred_length_axis: bool = True, source: str = "<program>") -> str:
    """Rewrite a cell-projection vertex program so that it has no edge artifacts.

    The routing instruction ``MUL <dst>, R5.x, c[A0.x + 18];`` of ``cellproj.vp`` (and of every
    program derived from it) is replaced by the routing into ``R11``, the constant invalid
    components (part 1 of the module docstring) and, with ``centred_min_texture``, the mapping
    onto the texel-centred minimum texture (part 2). It uses the first two temporary
    registers the program does not use.

    Parameters
    ----------
    vp_text : str
        ``!!VP1.0`` / ``!!VP1.1`` program text.
    centred_min_texture : bool
        True for the GeForce3 path (TEXTURE_3D minimum texture); False for the Radeon 8500
        path, whose CND0 minimum is exact at 0 and 1 already.
    centred_length_axis : bool
        Also map ``l/D`` onto a 3D table whose length nodes lie on the texel centres
        (``l_k = k D / (n_l - 1)``, :func:`centred_length_nodes`): the TEX3 instruction
        ``MUL o[TEX3].x, v[TEX0].w, c[8].y;`` becomes ``(1 - 1/n_l) scale/D`` with
        ``o[TEX3].z = 1/(2 n_l)``, so a zero-length segment reads the ``l = 0`` node instead of
        the first texel centre (the same half-texel effect as in the minimum texture). Needs
        ``c[9].zw`` (:func:`edge_fix_parameters`).
    source : str
        Name for the error message.

    Returns
    -------
    str
        The fixed program text (assemble it with :func:`gpuemu.vp.assemble`).

    Raises
    ------
    ValueError
        The text has no (or more than one) routing instruction, or fewer than two free
        temporaries.
    """
    hits = list(_ROUTING.finditer(vp_text))
    if len(hits) != 1:
        raise ValueError(f"{source}: the edge fix needs exactly one routing instruction "
                         f"'MUL <dst>, R5.x, c[A0.x + 18];' (found {len(hits)})")
    body = re.sub(r"#.*", "", vp_text)
    used = {int(k) for k in re.findall(r"\bR(\d+)\b", body)}
    free = [f"R{k}" for k in range(12) if k not in used]
    if len(free) < 2:
        raise ValueError(f"{source}: the edge fix needs two temporary registers the program "
                         f"does not use (free: {', '.join(free) or 'none'})")
    d, t = free[:2]             # dot products / invalid values, routed parameter
    m = hits[0]
    ind, dst = m.group("indent"), m.group("dst").strip()
    # After the slides' overwrite every routed value is in [0, V] (V = c[8].x), so
    # max(routed, V * flag) is V where the flag is set and the routed value elsewhere.
    last = dst if not centred_min_texture else f"{t}.xyz"
    lines = [
        "# Edge fix (celproj/projection/edges.py): invalid components constant over the face",
        f"MUL {t}.xyz, R5.x, c[A0.x + 18];    # routed parameter, 0 in the other components",
        f"DP3 {d}.x, v[TEX1], c[12];          # n_out(G_0) . (-r)",
        f"DP3 {d}.y, v[TEX2], c[12];          # n_out(G_1) . (-r)",
        f"DP3 {d}.z, v[TEX3], c[12];          # n_out(G_2) . (-r)",
        f"SGE {d}.xyz, {d}, c[8].w;            # 1 where G_k is not a leaving face",
        f"MUL {d}.xyz, {d}, c[8].x;            # the invalid value there, 0 elsewhere",
        f"MAX {last}, {t}, {d};{' ' * max(1, 27 - len(last) - len(t) - len(d))}"
        f"# the invalid value at every vertex of the face",
    ]
    if centred_min_texture:
        lines += [
            f"MUL {t}.xyz, {t}, c[9].x;          # (1 - 1/n) x: texel-centred minimum texture",
            f"MAD {dst}, v[TEX0].w, c[9].y, {t};   # + scale / (2n)",
        ]
    block = "\n".join(ind + ln for ln in lines)
    text = vp_text[:m.start()] + block + vp_text[m.end():]
    if centred_length_axis:
        hits = list(_TEX3.finditer(text))
        if len(hits) != 1:
            raise ValueError(f"{source}: the centred length axis needs exactly one instruction "
                             f"'MUL o[TEX3].x, v[TEX0].w, c[8].y;' (found {len(hits)})")
        m = hits[0]
        ind = m.group("indent")
        block = "\n".join(ind + ln for ln in (
            f"MUL {d}.w, v[TEX0].w, c[8].y;       # scale / D",
            f"MUL o[TEX3].x, {d}.w, c[9].z;       # (1 - 1/n_l) scale / D: centred length axis",
            "MOV o[TEX3].z, c[9].w;             # + 1/(2 n_l)"))
        text = text[:m.start()] + block + text[m.end():]
    return text


_AFS_LENGTH = re.compile(r"^(?P<indent>[ \t]*)MUL[ \t]+r5\.b[ \t]*,[ \t]*r3\.r[ \t]*,"
                         r"[ \t]*r4[ \t]*;(?P<rest>.*)$", re.M)


def centred_length_afs(afs_text: str, source: str = "<program>") -> str:
    """The Radeon 8500 program for the texel-centred length axis.

    ``cellproj_radeon8500.afs`` forms ``l/D = (scale/D) m`` with ``MUL r5.b, r3.r, r4;``; with
    :func:`apply_edge_fix` (``centred_length_axis=True``) t3 carries ``((1 - 1/n_l) scale/D, 0,
    1/(2 n_l))``, so ``MAD r5.b, r3.r, r4, r3.b;`` gives the centred coordinate (the shipped
    ``programs/weiler2002/cellproj_radeon8500_edgefix.afs``).
    """
    hits = list(_AFS_LENGTH.finditer(afs_text))
    if len(hits) != 1:
        raise ValueError(f"{source}: the centred length axis needs exactly one instruction "
                         f"'MUL r5.b, r3.r, r4;' (found {len(hits)})")
    m = hits[0]
    return (afs_text[:m.start()] + m.group("indent")
            + "MAD  r5.b, r3.r, r4, r3.b;        # l/D on the texel-centred length axis (edge fix)"
            + afs_text[m.end():])


def edge_fix_parameters(min_texture_size: int = 32, length_texels: int | None = None) -> dict:
    """Program parameters of the fixed program.

    Returns
    -------
    dict
        ``{9: (1 - 1/n, 1/(2n), 1 - 1/n_l, 1/(2 n_l))}`` (float32 (4,)); ``n`` the minimum
        texture's size, ``n_l`` the 3D table's length texels (``None``: a 2D table, or no
        centred length axis: ``(1, 0)``).
    """
    n = int(min_texture_size)
    zw = (1.0, 0.0) if length_texels is None else (1.0 - 1.0 / length_texels, 0.5 / length_texels)
    return {EDGE_FIX_PARAMETER: np.array([1.0 - 1.0 / n, 0.5 / n, *zw], np.float32)}


def centred_length_nodes(n_l: int, thickness: float) -> np.ndarray:
    """Segment lengths of the 3D table's length texels for the centred length axis:
    ``k D / (n_l - 1)``, ``k = 0 .. n_l - 1`` (float64 (n_l,))."""
    return np.arange(n_l, dtype=np.float64) * (float(thickness) / (n_l - 1))


def outward_normals(arrays) -> np.ndarray:
    """Outward unit normals of the faces ``G_0, G_1, G_2`` opposite each triangle's vertices.

    Reconstructed from the arrays themselves: vertex ``w_j`` of a triangle stores the plane
    ``n . x = a`` of ``G_j`` with ``n_z >= 0``; ``G_j`` is oriented outward when ``w_j`` (the
    tetrahedron's vertex off that plane) lies on its negative side.

    Parameters
    ----------
    arrays : celproj.projection.attributes.CellProjectionArrays

    Returns
    -------
    float64 (n_triangles, 3, 3)
        ``[triangle, j]`` = outward normal of ``G_j``.
    """
    pos = arrays.position.astype(np.float64).reshape(-1, 3, 4)
    tc = arrays.texcoord.astype(np.float64).reshape(-1, 3, 4)
    nx, ny = tc[..., 0], tc[..., 1]
    nz = np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))
    n = np.stack([nx, ny, nz], axis=-1)                       # (tri, j, 3)
    # n . w - a, one product after the other (CellTable.edge_normals: the same operations)
    side = n[..., 0] * pos[..., 0] + n[..., 1] * pos[..., 1] + n[..., 2] * pos[..., 2] \
        - pos[..., 3]
    return np.where((side > 0)[..., None], -n, n)


def edge_fix_attributes(arrays) -> dict:
    """The extra vertex arrays of the fixed program.

    Returns
    -------
    dict int -> float32 (12 n_cells, 4)
        Attribute ``9 + j`` = ``(n_out(G_j), 0)`` at every vertex of the triangle (the same for
        its three vertices).
    """
    n = outward_normals(arrays)                                # (tri, 3, 3)
    out = {}
    for j, attrib in enumerate(EDGE_FIX_ATTRIBS):
        a = np.zeros((n.shape[0], 3, 4), np.float32)
        a[:, :, :3] = n[:, None, j, :]
        out[attrib] = a.reshape(-1, 4)
    return out


# ------------------------------------------------------------------ float64 ray casting

def pixel_rays(camera, width: int, height: int):
    """Orthographic rays through the pixel centres, in model coordinates (float64).

    Returns
    -------
    origin : (height * width, 3)
        The ray's point on the near plane (row-major, row 0 = bottom, as ReadPixels).
    direction : (3,)
        Unit ray direction ``r = -camera.towards_viewer()``.
    """
    vx, vy, vw, vh = camera.viewport
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float64)
    nx = 2.0 * (xs + 0.5 - vx) / vw - 1.0
    ny = 2.0 * (ys + 0.5 - vy) / vh - 1.0
    inv = np.linalg.inv(camera.mvp)
    h = np.stack([nx.ravel(), ny.ravel(), -np.ones(nx.size), np.ones(nx.size)], axis=1) @ inv.T
    origin = h[:, :3] / h[:, 3:]
    return origin, -np.asarray(camera.towards_viewer(), np.float64)


def ray_segments(mesh, camera, width: int, height: int, cells=None):
    """Every (pixel, cell) ray segment of an orthographic view, in float64.

    Parameters
    ----------
    mesh : celproj.mesh.TetMesh
    camera : celproj.projection.camera.Camera
    width, height : int
    cells : array_like of int, optional
        Only these cells (default all; meant for small meshes: O(cells x pixels)).

    Returns
    -------
    dict of ndarrays, one entry per segment
        ``pixel`` (int64, row-major index), ``cell`` (int64), ``lam_in``, ``lam_out``
        (ray parameters from the near plane, model units), ``s_in``, ``s_out`` (the linear
        field of the cell at the entry and exit point), ``gradient`` (``(k, 3)``).
    """
    origin, r = pixel_rays(camera, width, height)
    conn = mesh.connectivity("standard")
    ids = np.arange(mesh.n_cells) if cells is None else np.asarray(cells, np.int64)
    out = {k: [] for k in ("pixel", "cell", "lam_in", "lam_out", "s_in", "s_out", "gradient")}
    for c in ids:
        P = mesh.points[mesh.cells[c]]
        lo = np.full(origin.shape[0], -np.inf)
        hi = np.full(origin.shape[0], np.inf)
        for k in range(4):
            o = [i for i in range(4) if i != k]
            n = np.cross(P[o[1]] - P[o[0]], P[o[2]] - P[o[0]])
            if n @ (P[k] - P[o[0]]) > 0:
                n = -n                                   # outward
            num = n @ P[o[0]] - origin @ n               # n.(o + lam r) <= n.p0
            den = float(n @ r)
            if den > 0:
                hi = np.minimum(hi, num / den)
            elif den < 0:
                lo = np.maximum(lo, num / den)
            else:
                lo = np.where(num < 0, np.inf, lo)
        hit = hi > lo
        if not hit.any():
            continue
        g = conn.gradient[c]
        s0 = mesh.scalars[mesh.cells[c][0]]
        pix = np.nonzero(hit)[0]
        pin = origin[pix] + lo[pix, None] * r
        pout = origin[pix] + hi[pix, None] * r
        out["pixel"].append(pix)
        out["cell"].append(np.full(pix.size, c))
        out["lam_in"].append(lo[pix])
        out["lam_out"].append(hi[pix])
        out["s_in"].append(s0 + (pin - P[0]) @ g)
        out["s_out"].append(s0 + (pout - P[0]) @ g)
        out["gradient"].append(np.broadcast_to(g, (pix.size, 3)))
    if not out["pixel"]:
        return {k: np.zeros((0, 3) if k == "gradient" else 0) for k in out}
    return {k: np.concatenate(v) for k, v in out.items()}
