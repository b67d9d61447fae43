"""Texture coordinate generation (GL 1.4 section 2.10.4, "2.11.4" in later numbering, with
ARB_texture_cube_map's NORMAL_MAP and REFLECTION_MAP): per-unit state and the generation
functions, applied to the current texture coordinates before the texture matrix.

All arithmetic is float32 in the spec's order (plane equations ``((p1 x + p2 y) + p3 z) + p4 w``);
the EYE_LINEAR plane is transformed by the inverse modelview matrix when it is specified
(float64, stored), and rounded to float32 once per draw. A NumPy and a Numba implementation
(``engine=``) give bit-identical results.

Choices the spec leaves open (docs/pipeline.md):

* SPHERE_MAP and REFLECTION_MAP use u = the unit vector of the eye position's (x, y, z)
  (w is not divided out: for w > 0 the direction is the same) and n' = the final normal nf of
  2.10.3 (after RESCALE_NORMAL / NORMALIZE), as the hardware fed its reflection unit.
* SPHERE_MAP with m = 0 (r = (0, 0, -1): then rx = ry = 0) gives s = t = 1/2.
"""
from __future__ import annotations

import numpy as np

from .. import gl
from ..runtime import jit
from ..errors import GLError

__all__ = ["TexGenState", "COORDS", "MODES", "generate", "texgen_command", "get_texgen"]

F32 = np.float32
ZERO = F32(0.0)
ONE = F32(1.0)
HALF = F32(0.5)
TWO = F32(2.0)

#: The coordinates and their enables, in order s, t, r, q.
COORDS = (gl.S, gl.T, gl.R, gl.Q)
ENABLES = (gl.TEXTURE_GEN_S, gl.TEXTURE_GEN_T, gl.TEXTURE_GEN_R, gl.TEXTURE_GEN_Q)
MODES = (gl.OBJECT_LINEAR, gl.EYE_LINEAR, gl.SPHERE_MAP, gl.REFLECTION_MAP, gl.NORMAL_MAP)


class TexGenState:
    """TexGen state of one texture unit (Table 6.14 of GL 1.4).

    Attributes
    ----------
    enabled : list of bool (4)
        TEXTURE_GEN_S, _T, _R, _Q; initially all False.
    mode : list of int (4)
        TEXTURE_GEN_MODE per coordinate; initially EYE_LINEAR.
    object_plane, eye_plane : float64 (4, 4)
        Row c is the plane of coordinate c: s (1, 0, 0, 0), t (0, 1, 0, 0), r and q zero.
        ``eye_plane`` holds p M^-1 (M: the modelview matrix when the plane was specified).
    """

    def __init__(self) -> None:
        self.enabled = [False] * 4
        self.mode = [gl.EYE_LINEAR] * 4
        init = np.zeros((4, 4))
        init[0, 0] = init[1, 1] = 1.0
        self.object_plane = init.copy()
        self.eye_plane = init.copy()

    @property
    def active(self) -> bool:
        return any(self.enabled)


def texgen_command(st: TexGenState, coord: int, pname: int, vals, modelview) -> None:
    """TexGen{ifd}{v}(coord, pname, params) on ``st``; ``modelview`` float32 (4, 4)."""
    if coord not in COORDS:
        raise GLError(gl.INVALID_ENUM, f"TexGen: coord {gl.name(int(coord))}")
    c = COORDS.index(coord)
    vals = list(np.ravel(np.asarray(vals, np.float64)))
    if pname == gl.TEXTURE_GEN_MODE:
        mode = int(vals[0])
        if mode not in MODES:
            raise GLError(gl.INVALID_ENUM, f"TexGen TEXTURE_GEN_MODE {gl.name(mode)}")
        if mode == gl.SPHERE_MAP and c >= 2:
            raise GLError(gl.INVALID_ENUM, "TexGen: SPHERE_MAP for the r or q coordinate")
        if mode in (gl.REFLECTION_MAP, gl.NORMAL_MAP) and c == 3:
            raise GLError(gl.INVALID_ENUM, f"TexGen: {gl.name(mode)} for the q coordinate")
        st.mode[c] = mode
    elif pname in (gl.OBJECT_PLANE, gl.EYE_PLANE):
        if len(vals) != 4:
            raise GLError(gl.INVALID_ENUM, f"TexGen {gl.name(int(pname))} needs 4 values "
                                           "(TexGenfv)")
        p = np.asarray(vals, np.float64)
        if pname == gl.OBJECT_PLANE:
            st.object_plane[c] = p
        else:
            m = np.asarray(modelview, np.float64)
            try:
                minv = np.linalg.inv(m)
            except np.linalg.LinAlgError:
                # singular M: "computed texture coordinates may be ... undefined"; we keep
                # the plane as given rather than fail
                minv = np.eye(4)
            st.eye_plane[c] = p @ minv          # (p1 p2 p3 p4) M^-1, a row vector
    else:
        raise GLError(gl.INVALID_ENUM, f"TexGen: pname {gl.name(int(pname))}")


def get_texgen(st: TexGenState, coord: int, pname: int) -> np.ndarray:
    """GetTexGen{ifd}v(coord, pname) as float64 (1,) or (4,)."""
    if coord not in COORDS:
        raise GLError(gl.INVALID_ENUM, f"GetTexGen: coord {gl.name(int(coord))}")
    c = COORDS.index(coord)
    if pname == gl.TEXTURE_GEN_MODE:
        return np.asarray([st.mode[c]], np.float64)
    if pname == gl.OBJECT_PLANE:
        return st.object_plane[c].copy()
    if pname == gl.EYE_PLANE:
        return st.eye_plane[c].copy()
    raise GLError(gl.INVALID_ENUM, f"GetTexGen: pname {gl.name(int(pname))}")


def _plane(p, v):
    p = np.asarray(p, np.float64).astype(np.float32)
    return ((p[0] * v[:, 0] + p[1] * v[:, 1]) + p[2] * v[:, 2]) + p[3] * v[:, 3]


def _unit(v):
    d = (v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1]) + v[:, 2] * v[:, 2]
    ln = np.sqrt(d)
    ok = ln > ZERO
    inv = np.where(ok, ONE / np.where(ok, ln, ONE), ZERO).astype(np.float32)
    return v[:, :3] * inv[:, None]


def reflection(eye: np.ndarray, nf: np.ndarray) -> np.ndarray:
    """r = u - 2 n' (n'.u), float32 (n, 3), for eye float32 (n, 4) and nf float32 (n, 3)."""
    u = _unit(np.asarray(eye, np.float32))
    n = np.asarray(nf, np.float32)
    d = (n[:, 0] * u[:, 0] + n[:, 1] * u[:, 1]) + n[:, 2] * u[:, 2]
    return u - TWO * n * d[:, None]


def generate(st: TexGenState, tc: np.ndarray, obj: np.ndarray, eye: np.ndarray,
             nf: np.ndarray | None, engine: str = "numpy") -> np.ndarray:
    """The texture coordinates of one unit with generation applied.

    Parameters
    ----------
    st : TexGenState
    tc : float32 (n, 4)
        Current texture coordinates (kept where generation is disabled).
    obj, eye : float32 (n, 4)
        Object and eye coordinates of the vertices.
    nf : float32 (n, 3) or None
        Final transformed normals (needed for SPHERE_MAP, REFLECTION_MAP and NORMAL_MAP).
    engine : {"numpy", "numba"}
        Bit-identical results.

    Returns
    -------
    float32 (n, 4), a new array.
    """
    out = np.array(np.broadcast_to(tc, (obj.shape[0], 4)), np.float32)
    if engine == "numba":
        n = obj.shape[0]
        planes = np.zeros((4, 4), np.float32)
        for c in range(4):
            src = st.eye_plane if st.mode[c] == gl.EYE_LINEAR else st.object_plane
            planes[c] = np.asarray(src[c], np.float64).astype(np.float32)
        used = {st.mode[c] for c in range(4) if st.enabled[c]}
        reflect = bool(used & {gl.SPHERE_MAP, gl.REFLECTION_MAP})
        if nf is not None:
            nn = np.ascontiguousarray(nf, np.float32)
        else:       # no normals: rows only where a mode reads them (as the NumPy path would)
            nn = np.zeros((n if reflect or gl.NORMAL_MAP in used else 0, 3), np.float32)
        _kernel(np.ascontiguousarray(obj, np.float32), np.ascontiguousarray(eye, np.float32),
                nn, np.asarray(st.mode, np.int64), np.asarray(st.enabled, np.bool_), planes,
                reflect, out)
        return out
    if engine != "numpy":
        raise ValueError(f"engine must be 'numba' or 'numpy', not {engine!r}")
    r = sphere = None
    for c in range(4):
        if not st.enabled[c]:
            continue
        mode = st.mode[c]
        if mode == gl.OBJECT_LINEAR:
            out[:, c] = _plane(st.object_plane[c], obj)
        elif mode == gl.EYE_LINEAR:
            out[:, c] = _plane(st.eye_plane[c], eye)
        elif mode == gl.NORMAL_MAP:
            out[:, c] = nf[:, c]
        else:
            if r is None:
                r = reflection(eye, nf)
            if mode == gl.REFLECTION_MAP:
                out[:, c] = r[:, c]
            else:                                   # SPHERE_MAP, s or t
                if sphere is None:
                    z1 = r[:, 2] + ONE
                    m = TWO * np.sqrt((r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1]) + z1 * z1)
                    ok = m > ZERO
                    sm = np.where(ok, m, ONE)
                    sphere = [np.where(ok, r[:, k] / sm + HALF, HALF).astype(np.float32)
                              for k in (0, 1)]
                out[:, c] = sphere[c]
    return out


_OBJ, _EYE, _SPH, _REF, _NRM = (gl.OBJECT_LINEAR, gl.EYE_LINEAR, gl.SPHERE_MAP,
                                gl.REFLECTION_MAP, gl.NORMAL_MAP)


@jit(fastmath=False, error_model="numpy", nogil=True)
def _kernel(obj, eye, nf, mode, enabled, planes, reflect, out):
    # ``reflect``: some enabled coordinate is SPHERE_MAP or REFLECTION_MAP. Otherwise the
    # reflection vector (a square root and a division per vertex) is left out, and ``nf``
    # is read only by NORMAL_MAP (it may have no rows when nothing reads it).
    for i in range(obj.shape[0]):
        rx, ry, rz, m = ZERO, ZERO, ZERO, ZERO
        if reflect:
            ex, ey, ez = eye[i, 0], eye[i, 1], eye[i, 2]
            d = (ex * ex + ey * ey) + ez * ez
            ln = np.sqrt(d)
            inv = ONE / ln if ln > ZERO else ZERO
            ux, uy, uz = ex * inv, ey * inv, ez * inv
            nx, ny, nz = nf[i, 0], nf[i, 1], nf[i, 2]
            nd = (nx * ux + ny * uy) + nz * uz
            rx = ux - TWO * nx * nd
            ry = uy - TWO * ny * nd
            rz = uz - TWO * nz * nd
            z1 = rz + ONE
            m = TWO * np.sqrt((rx * rx + ry * ry) + z1 * z1)
        for c in range(4):
            if not enabled[c]:
                continue
            md = mode[c]
            if md == _OBJ or md == _EYE:
                v = obj if md == _OBJ else eye
                out[i, c] = ((planes[c, 0] * v[i, 0] + planes[c, 1] * v[i, 1])
                             + planes[c, 2] * v[i, 2]) + planes[c, 3] * v[i, 3]
            elif md == _NRM:
                out[i, c] = nf[i, c]
            elif md == _REF:
                out[i, c] = rx if c == 0 else (ry if c == 1 else rz)
            else:
                r = rx if c == 0 else ry
                out[i, c] = r / m + HALF if m > ZERO else HALF
