"""Vertex specification and vertex arrays (GL 1.4 2.6-2.8: Begin / End, the current
attributes, EdgeFlag, the array pointers, ArrayElement, DrawArrays / DrawElements /
DrawRangeElements): a mixin of :class:`gpuemu.Context`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from ..errors import GLError
from ..pipeline import geometry
from ..pipeline.batch import Attribs as _Attribs
from ..pipeline.clip_lines import LINE_MODES
from ..pipeline.limits import A_COLOR, A_FOG, A_NORMAL, A_POS, A_SECONDARY, A_TEX0, \
    MAX_TEXTURE_UNITS, NUM_ATTRIBS
from ._common import any_enum_name as _enum_name, gl_command as _gl_command, \
    inside_begin as _inside_begin

_TYPES = {
    gl.BYTE: (np.int8, 8, True), gl.UNSIGNED_BYTE: (np.uint8, 8, False),
    gl.SHORT: (np.int16, 16, True), gl.UNSIGNED_SHORT: (np.uint16, 16, False),
    gl.INT: (np.int32, 32, True), gl.UNSIGNED_INT: (np.uint32, 32, False),
    gl.FLOAT: (np.float32, 0, True), gl.DOUBLE: (np.float64, 0, True),
}


def _distinct_elements(ind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct elements of int64 (n,) ``ind`` and each index's row among them:
    ``ind == uniq[inv]``.

    Where the indices span a range of at most ~64 n, a mark array replaces the sort of
    ``np.unique``: when every index is distinct (celproj's batches) the indices themselves, in
    their order, with ``inv = arange(n)``; else the sorted distinct values, as ``np.unique``.
    The vertex stage computes every vertex on its own, so the order of the rows changes no
    result."""
    n = ind.size
    if n and int(ind.min()) >= 0:
        top = int(ind.max()) + 1
        if top <= 64 * n + 65536:
            mark = np.zeros(top, bool)
            mark[ind] = True
            if np.count_nonzero(mark) == n:
                return ind, np.arange(n, dtype=np.int64)
            row = np.cumsum(mark, dtype=np.int64) - 1
            return np.flatnonzero(mark), row[ind]
    uniq, inv = np.unique(ind, return_inverse=True)
    return uniq, inv.reshape(-1)

@dataclass
class _ArrayState:
    enabled: bool = False
    size: int = 4
    type: int = gl.FLOAT
    stride: int = 0
    pointer: np.ndarray | None = None


class VertexSpecificationCommands:
    """Begin/End, current attributes, vertex arrays and the array draws."""

    @_gl_command
    @_inside_begin
    def EdgeFlag(self, flag) -> None:
        """EdgeFlag(flag) (§2.6.2): whether edges starting at the next vertices are
        boundary edges."""
        self.edge_flag = bool(flag)

    EdgeFlagv = EdgeFlag

    @_gl_command
    def EdgeFlagPointer(self, stride, pointer) -> None:
        """EdgeFlagPointer(stride, pointer) (§2.8): booleans (one byte each)."""
        if stride < 0:
            raise GLError(gl.INVALID_VALUE, "EdgeFlagPointer: negative stride")
        a = self.edge_flag_array
        a.size, a.type, a.stride, a.pointer = 1, gl.UNSIGNED_BYTE, int(stride), pointer

    @_gl_command
    def ClientActiveTexture(self, texture: int) -> None:
        if not gl.TEXTURE0 <= texture < gl.TEXTURE0 + MAX_TEXTURE_UNITS:
            raise GLError(gl.INVALID_ENUM, f"ClientActiveTexture: {_enum_name(texture)}")
        self.client_active_texture = texture - gl.TEXTURE0

    ClientActiveTextureARB = ClientActiveTexture

    # ================================================================== immediate mode
    @_gl_command
    def Begin(self, mode: int) -> None:
        if mode not in geometry.TRIANGLE_MODES and mode != gl.POINTS and mode not in LINE_MODES:
            raise GLError(gl.INVALID_ENUM, f"Begin: {_enum_name(mode)} is not a primitive mode")
        self._in_begin = True
        self._begin_mode = mode
        self._begin_rows = []
        self._begin_edges = []

    @_gl_command
    @_inside_begin
    def End(self) -> None:
        if not self._in_begin:
            raise GLError(gl.INVALID_OPERATION, "End without Begin")
        self._in_begin = False
        mode, rows = self._begin_mode, self._begin_rows
        edges = np.asarray(self._begin_edges, bool)
        self._begin_rows = []
        self._begin_edges = []
        if rows:
            stacked = np.stack(rows, axis=1)          # (16, N, 4)
            self._draw(mode, _Attribs(stacked.shape[1], self.current,
                                      {i: stacked[i] for i in range(NUM_ATTRIBS)},
                                      None if edges.all() else edges), None)

    def _provoke(self) -> None:
        """Writing attribute 0 provokes a vertex (VP §2.14.1.8, FAITHFULNESS 31)."""
        if self._in_begin:
            self._begin_rows.append(self.current.copy())
            self._begin_edges.append(self.edge_flag)
        # Outside Begin/End a vertex has no effect on rendering (§2.6.3: undefined); we
        # keep the current position updated and draw nothing.

    def _set_attr(self, index: int, values, fill=(0.0, 0.0, 0.0, 1.0)) -> None:
        v = list(np.ravel(np.asarray(values, np.float64)))
        out = list(fill)
        out[:len(v)] = v
        self.current[index] = np.asarray(out, np.float64).astype(np.float32)
        if index == A_POS:
            self._provoke()

    # Vertex
    @_gl_command
    @_inside_begin
    def Vertex2f(self, x, y) -> None:
        self._set_attr(A_POS, (x, y))

    @_gl_command
    @_inside_begin
    def Vertex3f(self, x, y, z) -> None:
        self._set_attr(A_POS, (x, y, z))

    @_gl_command
    @_inside_begin
    def Vertex4f(self, x, y, z, w) -> None:
        self._set_attr(A_POS, (x, y, z, w))

    @_gl_command
    @_inside_begin
    def Vertex3fv(self, v) -> None:
        self._set_attr(A_POS, np.asarray(v)[:3])

    @_gl_command
    @_inside_begin
    def Vertex4fv(self, v) -> None:
        self._set_attr(A_POS, np.asarray(v)[:4])

    Vertex2d, Vertex3d, Vertex4d = Vertex2f, Vertex3f, Vertex4f
    Vertex2i, Vertex3i, Vertex4i = Vertex2f, Vertex3f, Vertex4f
    Vertex3dv, Vertex4dv = Vertex3fv, Vertex4fv

    # Color (float forms; the ubyte forms normalise, Table 2.6)
    @_gl_command
    @_inside_begin
    def Color3f(self, r, g, b) -> None:
        self._set_attr(A_COLOR, (r, g, b), (0.0, 0.0, 0.0, 1.0))

    @_gl_command
    @_inside_begin
    def Color4f(self, r, g, b, a) -> None:
        self._set_attr(A_COLOR, (r, g, b, a))

    @_gl_command
    @_inside_begin
    def Color4fv(self, v) -> None:
        self._set_attr(A_COLOR, np.asarray(v)[:4])

    @_gl_command
    @_inside_begin
    def Color3fv(self, v) -> None:
        self._set_attr(A_COLOR, np.asarray(v)[:3])

    Color3d, Color4d, Color3dv, Color4dv = Color3f, Color4f, Color3fv, Color4fv

    @_gl_command
    @_inside_begin
    def Color4ub(self, r, g, b, a) -> None:
        self._set_attr(A_COLOR, np.array([r, g, b, a], np.float64) / 255.0)

    @_gl_command
    @_inside_begin
    def Color3ub(self, r, g, b) -> None:
        self._set_attr(A_COLOR, np.array([r, g, b], np.float64) / 255.0)

    @_gl_command
    @_inside_begin
    def SecondaryColor3f(self, r, g, b) -> None:
        # Aliased as (r, g, b, 1) (Table X.2).
        self._set_attr(A_SECONDARY, (r, g, b))

    SecondaryColor3fEXT = SecondaryColor3f

    @_gl_command
    @_inside_begin
    def Normal3f(self, x, y, z) -> None:
        self._set_attr(A_NORMAL, (x, y, z))

    @_gl_command
    @_inside_begin
    def FogCoordf(self, f) -> None:
        self._set_attr(A_FOG, (f,))

    FogCoordfEXT = FogCoordf

    # TexCoord / MultiTexCoord
    @_gl_command
    @_inside_begin
    def TexCoord1f(self, s) -> None:
        self._set_attr(A_TEX0, (s,))

    @_gl_command
    @_inside_begin
    def TexCoord2f(self, s, t) -> None:
        self._set_attr(A_TEX0, (s, t))

    @_gl_command
    @_inside_begin
    def TexCoord3f(self, s, t, r) -> None:
        self._set_attr(A_TEX0, (s, t, r))

    @_gl_command
    @_inside_begin
    def TexCoord4f(self, s, t, r, q) -> None:
        self._set_attr(A_TEX0, (s, t, r, q))

    @_gl_command
    @_inside_begin
    def TexCoord2fv(self, v) -> None:
        self._set_attr(A_TEX0, np.asarray(v)[:2])

    @_gl_command
    @_inside_begin
    def TexCoord3fv(self, v) -> None:
        self._set_attr(A_TEX0, np.asarray(v)[:3])

    @_gl_command
    @_inside_begin
    def TexCoord4fv(self, v) -> None:
        self._set_attr(A_TEX0, np.asarray(v)[:4])

    def _unit(self, texture: int) -> int:
        if not gl.TEXTURE0 <= texture < gl.TEXTURE0 + MAX_TEXTURE_UNITS:
            raise GLError(gl.INVALID_ENUM, f"MultiTexCoord: {_enum_name(texture)}")
        return texture - gl.TEXTURE0

    @_gl_command
    @_inside_begin
    def MultiTexCoord1f(self, texture, s) -> None:
        self._set_attr(A_TEX0 + self._unit(texture), (s,))

    @_gl_command
    @_inside_begin
    def MultiTexCoord2f(self, texture, s, t) -> None:
        self._set_attr(A_TEX0 + self._unit(texture), (s, t))

    @_gl_command
    @_inside_begin
    def MultiTexCoord3f(self, texture, s, t, r) -> None:
        self._set_attr(A_TEX0 + self._unit(texture), (s, t, r))

    @_gl_command
    @_inside_begin
    def MultiTexCoord4f(self, texture, s, t, r, q) -> None:
        self._set_attr(A_TEX0 + self._unit(texture), (s, t, r, q))

    @_gl_command
    @_inside_begin
    def MultiTexCoord4fv(self, texture, v) -> None:
        self._set_attr(A_TEX0 + self._unit(texture), np.asarray(v)[:4])

    MultiTexCoord2fARB, MultiTexCoord3fARB, MultiTexCoord4fARB = (MultiTexCoord2f,
                                                                   MultiTexCoord3f,
                                                                   MultiTexCoord4f)

    # ================================================================== vertex arrays
    def _check_pointer(self, what, size, type_, stride, pointer, sizes, types):
        if size not in sizes:
            raise GLError(gl.INVALID_VALUE, f"{what}: size {size} not in {sizes}")
        if type_ not in types:
            raise GLError(gl.INVALID_ENUM, f"{what}: type {_enum_name(type_)}")
        if stride < 0:
            raise GLError(gl.INVALID_VALUE, f"{what}: negative stride")
        return _ArrayState(False, int(size), int(type_), int(stride), np.asarray(pointer))

    def _keep_enable(self, old: _ArrayState, new: _ArrayState) -> _ArrayState:
        new.enabled = old.enabled
        return new

    _FLOATS = (gl.SHORT, gl.INT, gl.FLOAT, gl.DOUBLE)
    _ALL = (gl.BYTE, gl.UNSIGNED_BYTE, gl.SHORT, gl.UNSIGNED_SHORT, gl.INT, gl.UNSIGNED_INT,
            gl.FLOAT, gl.DOUBLE)

    @_gl_command
    def VertexPointer(self, size, type, stride, pointer) -> None:
        a = self._check_pointer("VertexPointer", size, type, stride, pointer, (2, 3, 4),
                                self._FLOATS)
        self.arrays[gl.VERTEX_ARRAY] = self._keep_enable(self.arrays[gl.VERTEX_ARRAY], a)

    @_gl_command
    def ColorPointer(self, size, type, stride, pointer) -> None:
        a = self._check_pointer("ColorPointer", size, type, stride, pointer, (3, 4), self._ALL)
        self.arrays[gl.COLOR_ARRAY] = self._keep_enable(self.arrays[gl.COLOR_ARRAY], a)

    @_gl_command
    def SecondaryColorPointer(self, size, type, stride, pointer) -> None:
        a = self._check_pointer("SecondaryColorPointer", size, type, stride, pointer, (3,),
                                self._ALL)
        k = gl.SECONDARY_COLOR_ARRAY
        self.arrays[k] = self._keep_enable(self.arrays[k], a)

    SecondaryColorPointerEXT = SecondaryColorPointer

    @_gl_command
    def NormalPointer(self, type, stride, pointer) -> None:
        a = self._check_pointer("NormalPointer", 3, type, stride, pointer, (3,),
                                (gl.BYTE, gl.SHORT, gl.INT, gl.FLOAT, gl.DOUBLE))
        self.arrays[gl.NORMAL_ARRAY] = self._keep_enable(self.arrays[gl.NORMAL_ARRAY], a)

    @_gl_command
    def FogCoordPointer(self, type, stride, pointer) -> None:
        a = self._check_pointer("FogCoordPointer", 1, type, stride, pointer, (1,),
                                (gl.FLOAT, gl.DOUBLE))
        k = gl.FOG_COORDINATE_ARRAY
        self.arrays[k] = self._keep_enable(self.arrays[k], a)

    @_gl_command
    def TexCoordPointer(self, size, type, stride, pointer) -> None:
        a = self._check_pointer("TexCoordPointer", size, type, stride, pointer, (1, 2, 3, 4),
                                self._FLOATS)
        u = self.client_active_texture
        self.texcoord_arrays[u] = self._keep_enable(self.texcoord_arrays[u], a)

    def _client_state(self, array: int, on: bool) -> None:
        if array in self.arrays:
            self.arrays[array].enabled = on
        elif array == gl.EDGE_FLAG_ARRAY:
            self.edge_flag_array.enabled = on
        elif array == gl.TEXTURE_COORD_ARRAY:
            self.texcoord_arrays[self.client_active_texture].enabled = on
        else:
            raise GLError(gl.INVALID_ENUM, f"EnableClientState: {_enum_name(array)}")

    @_gl_command
    def EnableClientState(self, array: int) -> None:
        if gl.VERTEX_ATTRIB_ARRAY0_NV <= array < gl.VERTEX_ATTRIB_ARRAY0_NV + 16:
            self.attrib_arrays[array - gl.VERTEX_ATTRIB_ARRAY0_NV].enabled = True
            return
        self._client_state(array, True)

    @_gl_command
    def DisableClientState(self, array: int) -> None:
        if gl.VERTEX_ATTRIB_ARRAY0_NV <= array < gl.VERTEX_ATTRIB_ARRAY0_NV + 16:
            self.attrib_arrays[array - gl.VERTEX_ATTRIB_ARRAY0_NV].enabled = False
            return
        self._client_state(array, False)

    @staticmethod
    def _fetch(a: _ArrayState, idx: np.ndarray, normalise: bool, fill) -> np.ndarray:
        """Elements ``idx`` of a client array, converted to float32 (n, 4) with ``fill``."""
        dtype, bits, signed = _TYPES[a.type]
        raw = np.ascontiguousarray(a.pointer)
        fast = VertexSpecificationCommands._fetch_float32_rows(a, raw, idx, dtype, fill)
        if fast is not None:
            return fast
        buf = raw.reshape(-1).view(np.uint8)
        item = np.dtype(dtype).itemsize
        stride = a.stride or a.size * item
        need = (int(idx.max()) * stride + a.size * item) if idx.size else 0
        if need > buf.size:
            raise GLError(gl.INVALID_OPERATION,
                          f"array element {int(idx.max())} lies beyond the client array "
                          f"({buf.size} bytes)")
        offs = idx.astype(np.int64)[:, None] * stride + np.arange(a.size) * item
        b = buf[offs[..., None] + np.arange(item)].reshape(-1)
        vals = b.view(dtype).reshape(idx.size, a.size).astype(np.float64)
        if normalise and bits:
            m = float((1 << bits) - 1)
            vals = (2.0 * vals + 1.0) / m if signed else vals / m   # Table 2.6
        out = np.tile(np.asarray(fill, np.float64), (idx.size, 1))
        out[:, :a.size] = vals
        return out.astype(np.float32)

    @staticmethod
    def _fetch_float32_rows(a: _ArrayState, raw: np.ndarray, idx: np.ndarray, dtype,
                            fill) -> np.ndarray | None:
        """:meth:`_fetch` of a tightly packed float32 array (``a.pointer`` float32, rows of
        ``a.size`` components, stride 0 or ``4 a.size``) as a row gather ``rows[idx]``: the
        same values as the byte-level path (float32 -> float64 -> float32 is exact), about
        10x faster. NaNs go through the float64 round trip, so a signalling NaN comes out
        quieted as there. None where the fast path does not apply."""
        if (dtype != np.float32 or raw.dtype != np.float32 or not idx.size
                or (a.stride not in (0, 4 * a.size)) or raw.size % a.size):
            return None
        rows = raw.reshape(-1, a.size)
        if int(idx.max()) >= rows.shape[0] or int(idx.min()) < 0:
            return None                     # the byte-level path reports the error
        vals = np.take(rows, idx, axis=0)   # = rows[idx]; several times faster for (n, k)
        if np.isnan(vals).any():
            with np.errstate(invalid="ignore"):     # a signalling NaN raises 'invalid'
                vals = vals.astype(np.float64).astype(np.float32)
        if a.size == 4:
            return vals
        out = np.empty((idx.size, 4), np.float32)
        out[:] = np.asarray(fill, np.float64).astype(np.float32)
        out[:, :a.size] = vals
        return out

    def _gather(self, idx: np.ndarray) -> np.ndarray:
        """ArrayElement for every index: the (16, n, 4) attributes (§2.8, VP §2.14.6)."""
        n = idx.size
        arrays: dict[int, np.ndarray] = {}
        vp = self._vp_enabled()
        conv = {A_POS: (gl.VERTEX_ARRAY, False, (0, 0, 0, 1)),
                A_COLOR: (gl.COLOR_ARRAY, True, (0, 0, 0, 1)),
                A_NORMAL: (gl.NORMAL_ARRAY, True, (0, 0, 0, 1)),
                A_SECONDARY: (gl.SECONDARY_COLOR_ARRAY, True, (0, 0, 0, 1)),
                A_FOG: (gl.FOG_COORDINATE_ARRAY, False, (0, 0, 0, 1))}
        for i in range(NUM_ATTRIBS):
            src = None
            if vp and self.attrib_arrays[i].enabled:
                a = self.attrib_arrays[i]
                src = self._fetch(a, idx, a.type == gl.UNSIGNED_BYTE, (0, 0, 0, 1))
            elif i in conv and self.arrays[conv[i][0]].enabled:
                k, norm, fill = conv[i]
                src = self._fetch(self.arrays[k], idx, norm, fill)
            elif i >= A_TEX0 and self.texcoord_arrays[i - A_TEX0].enabled:
                src = self._fetch(self.texcoord_arrays[i - A_TEX0], idx, False, (0, 0, 0, 1))
            if src is not None:
                arrays[i] = src
        if not (self.arrays[gl.VERTEX_ARRAY].enabled or (vp and self.attrib_arrays[0].enabled)):
            return _Attribs(0, self.current, {})   # no vertex array: nothing provoked (§2.8)
        # The last element leaves its values as the current ones (GL leaves them
        # indeterminate; we keep the current values unchanged).
        edge = None
        ef = self.edge_flag_array
        if ef.enabled and ef.pointer is not None:
            # EdgeFlagPointer: one boolean byte per element at the given stride (§2.8).
            buf = np.ascontiguousarray(ef.pointer).reshape(-1).view(np.uint8)
            offs = idx.astype(np.int64) * (ef.stride or 1)
            if offs.size and int(offs.max()) >= buf.size:
                raise GLError(gl.INVALID_OPERATION, "edge flag array element beyond the array")
            edge = buf[offs] != 0
        batch = _Attribs(n, self.current, arrays, edge)
        batch.array_elements = idx
        return batch

    @_gl_command
    def DrawArrays(self, mode: int, first: int, count: int) -> None:
        if count < 0:
            raise GLError(gl.INVALID_VALUE, "DrawArrays: negative count")
        self._check_mode(mode, "DrawArrays")
        idx = np.arange(int(first), int(first) + int(count), dtype=np.int64)
        self._draw(mode, self._gather(idx), None)

    @_gl_command
    def DrawElements(self, mode: int, count: int, type: int, indices) -> None:
        if count < 0:
            raise GLError(gl.INVALID_VALUE, "DrawElements: negative count")
        self._check_mode(mode, "DrawElements")
        if type not in (gl.UNSIGNED_BYTE, gl.UNSIGNED_SHORT, gl.UNSIGNED_INT):
            raise GLError(gl.INVALID_ENUM, f"DrawElements: type {_enum_name(type)}")
        dt = _TYPES[type][0]
        ind = np.asarray(indices)
        if ind.dtype != dt:
            ind = ind.astype(dt)
        ind = ind.reshape(-1)[:int(count)].astype(np.int64)
        # Each distinct element runs the vertex stage once (a post-transform cache of
        # unlimited size; the results are the same as running it per reference).
        uniq, inv = _distinct_elements(ind)
        attribs = self._gather(uniq)
        self._draw(mode, attribs, inv.reshape(-1))

    @_gl_command
    def DrawRangeElements(self, mode, start, end, count, type, indices) -> None:
        if end < start:
            raise GLError(gl.INVALID_VALUE, "DrawRangeElements: end < start")
        self.DrawElements.__wrapped__(self, mode, count, type, indices)

    def _check_mode(self, mode, what) -> None:
        if mode not in geometry.TRIANGLE_MODES and mode != gl.POINTS and mode not in LINE_MODES:
            raise GLError(gl.INVALID_ENUM, f"{what}: {_enum_name(mode)} is not a primitive mode")
