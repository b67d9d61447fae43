"""Draw observers: what a draw does to its fragments, stage by stage (for pixel histories and
debuggers).

An observer is attached to a context with ``ctx.add_draw_observer(obs)`` (and detached with
``ctx.remove_draw_observer(obs)``). During every later draw the staged draw path calls, in
this order, whichever of these methods the observer has (each is optional)::

    obs.draw_begin(DrawBegin)          # once per draw, before the vertex stage
    obs.rasterized(Rasterized)         # the fragments after rasterization and interpolation
    obs.shaded(Shaded)                 # after the fragment stage: colours and the kill mask
    obs.fragment_ops(FragmentOpsOutcome)   # per fragment: the test it failed, pixel before/after

A draw that ends early (nothing assembled, everything culled or clipped, no fragment) calls
``draw_begin`` only, or ``draw_begin`` and ``rasterized``.

Observing changes nothing in the draw: the records are copies or read-only views taken on the
way, the window depth is interpolated for the observer only where the draw itself does not
need it, and the per-fragment outcomes come from a replay of the per-fragment operations
(:func:`~gpuemu.pipeline.fragment_ops.apply_fragment_ops` itself, on the NumPy executor, which
is bit-identical to the compiled one) on a copy of the framebuffer. With no observer attached a
draw pays one truth test of an empty list.

The replay is what costs: it runs once per depth layer of the recorded pixels. An observer
that wants a few pixels says so with an attribute ``pixels`` (an iterable of window ``(x, y)``,
y from the bottom row); :class:`FragmentOpsOutcome` then covers exactly the fragments at those
pixels (the per-fragment operations of different pixels never interact, so the replay of a
pixel's fragments alone is exact). Without ``pixels`` (or ``pixels = None``) every fragment is
recorded. With several observers the outcome record covers the union and each observer gets the
same record.

Outcome codes (:data:`OUTCOME_NAMES`): :data:`PASSED`, :data:`DISCARDED` (by the fragment stage:
KIL, CULL_FRAGMENT, a combiner or ATI discard), :data:`OWNERSHIP` (outside the window),
:data:`SCISSOR`, :data:`ALPHA`, :data:`STENCIL`, :data:`DEPTH`, and :data:`EARLY_DEPTH` (failed the
depth test before shading, ``Context(early_depth_test=True)``; never shaded).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from .. import gl
from .fragments import Fragments
from .outcomes import (ALPHA, DEPTH, DISCARDED, EARLY_DEPTH, OUTCOME_NAMES, OWNERSHIP, PASSED,
                       SCISSOR, STENCIL, outcome_name)

__all__ = ["DrawBegin", "Rasterized", "Shaded", "FragmentOpsOutcome", "ObserverList",
           "DrawObservation", "OUTCOME_NAMES", "PASSED", "DISCARDED", "OWNERSHIP", "SCISSOR",
           "ALPHA", "STENCIL", "DEPTH", "EARLY_DEPTH", "outcome_name"]

# ------------------------------------------------------------------------------ records

@dataclass
class DrawBegin:
    """A draw call starts.

    Attributes
    ----------
    draw : int
        Number of the draw among those this context's observers saw (0 first).
    context : gpuemu.Context
        The context, in the state the draw uses (read it, do not change it).
    mode : int
        The primitive mode (``gl.TRIANGLES``, ...).
    count : int
        Vertices in the sequence.
    elements : int64 (count,) or None
        The array element of each vertex of the sequence (DrawElements' indices, DrawArrays'
        ``first + i``); None for Begin/End, whose vertices are not array elements.
    """

    draw: int
    context: object
    mode: int
    count: int
    elements: np.ndarray | None
    _attribs: object = None
    _rows: np.ndarray | None = None

    def vertex_inputs(self, positions) -> dict:
        """The 16 attributes the vertex stage read for the vertices at sequence
        ``positions``: attribute index -> float32 (k, 4)."""
        pos = np.asarray(positions, np.int64).reshape(-1)
        rows = pos if self._rows is None else self._rows[pos]
        return {i: np.array(self._attribs[i][rows], np.float32) for i in range(16)}

    def primitive_vertices(self, prim: int) -> np.ndarray:
        """Sequence positions (int64) of the vertices of GL primitive ``prim`` (the
        ``Fragments.prim`` of its fragments), in sequence order."""
        p = int(prim)
        if self.mode in (gl.TRIANGLES, gl.TRIANGLE_STRIP, gl.TRIANGLE_FAN, gl.QUADS,
                         gl.QUAD_STRIP, gl.POLYGON):
            from .geometry import assemble

            asm = assemble(self.mode, self.count)
            return np.unique(asm.tris[asm.prim == p])
        if self.mode == gl.POINTS:
            return np.array([p], np.int64)
        if self.mode == gl.LINES:
            return np.array([2 * p, 2 * p + 1], np.int64)
        return np.arange(self.count, dtype=np.int64)     # a strip or loop is one primitive


@dataclass
class Rasterized:
    """The fragments of a draw after rasterization and attribute interpolation, in the order
    the per-fragment operations take them.

    Attributes
    ----------
    draw : int
    fragments : Fragments
        The batch the fragment stage gets (do not change it). Its ``z`` is zero where the draw
        needs no depth (no depth buffer, or no depth test and no fragment program); use
        ``window_z``.
    window_z : float32 (N,)
        Every fragment's window depth, interpolated as the depth test would (a copy).
    depth_offset : float64 (N,) or None
        The polygon offset of each fragment (GL 1.4 section 3.5.5), or None.
    """

    draw: int
    fragments: Fragments
    window_z: np.ndarray
    depth_offset: np.ndarray | None


@dataclass
class Shaded:
    """The fragments after the fragment stage (texture environment or a plugged shading
    configuration).

    Attributes
    ----------
    draw : int
    index : int64 (M,)
        Positions in :attr:`Rasterized.fragments` of the fragments shaded (all of them, unless
        the early depth test removed some).
    rgba : float32 (M, 4)
        Their colours.
    keep : bool (M,)
        False where the fragment stage discarded the fragment.
    z : float32 (M,)
        The depth the per-fragment operations test (a configuration may have replaced it).
    shader : object or None
        The shading configuration (``Context.set_fragment_shader``) or None for texenv.
    textures : BoundTextures
        The textures it was given.
    """

    draw: int
    index: np.ndarray
    rgba: np.ndarray
    keep: np.ndarray
    z: np.ndarray
    shader: object
    textures: object


@dataclass
class FragmentOpsOutcome:
    """What the per-fragment operations did to each recorded fragment.

    Values "before" and "after" are those of the fragment's pixel in the buffers as stored
    (uint8 or float32 colour, uint32 fixed-point depth, uint8 stencil) just before and just
    after that fragment's operations, so a pixel's fragments chain: one's ``after`` is the
    next one's ``before``. A fragment that failed a test has ``after == before`` except for the
    stencil actions (sfail, dpfail) that a failure runs.

    Attributes
    ----------
    draw : int
    index : int64 (K,)
        Positions in :attr:`Rasterized.fragments`, in fragment order: every fragment at the
        observed pixels (every fragment if some observer has no ``pixels``).
    outcome : int8 (K,)
        :data:`PASSED` or the code of the test that removed the fragment.
    color_before, color_after : (K, 4)
    depth_before, depth_after : uint32 (K,) or None
        None without a depth buffer.
    stencil_before, stencil_after : uint8 (K,) or None
        None without a stencil buffer.
    """

    draw: int
    index: np.ndarray
    outcome: np.ndarray
    color_before: np.ndarray
    color_after: np.ndarray
    depth_before: np.ndarray | None
    depth_after: np.ndarray | None
    stencil_before: np.ndarray | None
    stencil_after: np.ndarray | None


# ------------------------------------------------------------------------------ dispatch

class ObserverList(list):
    """The observers of one context, and the number of draws they have seen."""

    draws = 0

    def start(self, context, mode: int, attribs, elements) -> "DrawObservation":
        """Begin observing one draw (the context calls this only when the list is not
        empty); ``attribs`` is the draw's vertex batch, ``elements`` the vertex row of each
        sequence position (None: the identity)."""
        n = int(elements.size) if elements is not None else int(attribs.n)
        array_elements = getattr(attribs, "array_elements", None)
        rows = None if elements is None else np.asarray(elements, np.int64)
        if array_elements is not None:
            array_elements = np.asarray(array_elements, np.int64)
            array_elements = array_elements if rows is None else array_elements[rows]
        obs = DrawObservation(tuple(self), self.draws)
        self.draws += 1
        obs.call("draw_begin", DrawBegin(obs.draw, context, int(mode), n, array_elements,
                                         attribs, rows))
        return obs


def _pixels_of(observers):
    """The union of the observers' ``pixels`` as a set of (x, y), or None for all."""
    out = set()
    for o in observers:
        px = getattr(o, "pixels", None)
        if px is None:
            return None
        out.update((int(x), int(y)) for x, y in px)
    return out


class DrawObservation:
    """One observed draw: the context reports each stage here and this object builds the
    records and calls the observers."""

    def __init__(self, observers: tuple, draw: int):
        self.observers = observers
        self.draw = draw
        #: Window depth interpolated for the observers when the draw does not need it.
        self.window_z = None
        self._pixels = _pixels_of(observers)
        self._selected = None           # positions in the rasterized batch
        self._shaded_index = None
        self._rasterized_xy = None

    def call(self, method: str, record) -> None:
        for o in self.observers:
            fn = getattr(o, method, None)
            if fn is not None:
                fn(record)

    def rasterized(self, frags: Fragments, depth_offset) -> None:
        """The fragment stage is about to take ``frags``."""
        z = self.window_z if self.window_z is not None else frags.z
        z = np.array(z, np.float32)
        n = len(frags)
        if self._pixels is None:
            sel = np.arange(n, dtype=np.int64)
        elif self._pixels:
            x = np.asarray(frags.x, np.int64)
            y = np.asarray(frags.y, np.int64)
            key = x * (1 << 32) + y
            want = np.fromiter((px * (1 << 32) + py for px, py in self._pixels), np.int64)
            sel = np.flatnonzero(np.isin(key, want))
        else:
            sel = np.zeros(0, np.int64)
        self._selected = sel
        self._rasterized_xy = (np.asarray(frags.x, np.int64), np.asarray(frags.y, np.int64))
        self._shaded_index = np.arange(n, dtype=np.int64)
        self.call("rasterized", Rasterized(self.draw, frags, z,
                                           None if depth_offset is None
                                           else np.array(depth_offset, np.float64)))

    def early_depth(self, ok: np.ndarray) -> None:
        """The early depth test kept the fragments where ``ok`` (bool over the batch)."""
        self._shaded_index = np.flatnonzero(ok)

    def shaded(self, frags: Fragments, rgba, keep, shader, textures) -> None:
        m = len(frags)
        k = np.ones(m, bool) if keep is None else np.array(keep, bool)
        self.call("shaded", Shaded(self.draw, self._shaded_index.copy(),
                                   np.array(rgba, np.float32), k,
                                   np.array(frags.z, np.float32), shader, textures))

    def fragment_ops(self, fb, frags: Fragments, rgba, state, keep, depth_offset) -> None:
        """Record the per-fragment operations of the shaded batch ``frags`` by replaying them
        on a copy of ``fb`` (call before the draw's own ``apply_fragment_ops``)."""
        from .fragment_ops import apply_fragment_ops

        index = self._selected                          # rasterized positions, in order
        k_total = index.size
        # where each recorded fragment is in the shaded batch (``shaded`` False: the early
        # depth test removed it before shading)
        si = self._shaded_index
        if si.size:
            spos = np.minimum(np.searchsorted(si, index), si.size - 1)
            shaded = si[spos] == index
        else:
            spos = np.zeros(k_total, np.int64)
            shaded = np.zeros(k_total, bool)
        outcome = np.full(k_total, EARLY_DEPTH, np.int8)
        has_d, has_s = fb.depth is not None, fb.stencil is not None
        bufs = [("color", True), ("depth", has_d), ("stencil", has_s)]
        before = {b: (np.zeros((k_total, 4) if b == "color" else k_total, getattr(fb, b).dtype)
                      if on else None) for b, on in bufs}
        after = {b: (None if v is None else v.copy()) for b, v in before.items()}
        xs, ys = self._rasterized_xy[0][index], self._rasterized_xy[1][index]
        inside = (xs >= 0) & (xs < fb.width) & (ys >= 0) & (ys < fb.height)
        work = copy.deepcopy(fb) if shaded.any() else fb
        rgba = np.asarray(rgba, np.float32)
        keep_all = None if keep is None else np.asarray(keep, bool)

        def read(into, at):
            at = at[inside[at]]
            for b, on in bufs:
                if on:
                    into[b][at] = getattr(work, b)[ys[at], xs[at]]

        if k_total:
            # layer r: the r-th recorded fragment of every pixel, so no pixel repeats in a
            # layer and each layer sees the pixels as the earlier layers left them
            pix = ys * (fb.width + 2) + xs
            order = np.argsort(pix, kind="stable")
            sp = pix[order]
            starts = np.r_[True, sp[1:] != sp[:-1]]
            ar = np.arange(sp.size)
            rank = np.empty(sp.size, np.int64)
            rank[order] = ar - np.maximum.accumulate(np.where(starts, ar, 0))
            for r in range(int(rank.max()) + 1):
                at = np.flatnonzero(rank == r)
                read(before, at)
                run = at[shaded[at]]
                if run.size:
                    sub = spos[run]
                    oc = np.zeros(sub.size, np.int8)
                    apply_fragment_ops(work, frags.subset(sub), rgba[sub], state,
                                       keep=None if keep_all is None else keep_all[sub],
                                       engine="numpy",
                                       depth_offset=None if depth_offset is None
                                       else np.asarray(depth_offset)[sub], outcome=oc)
                    outcome[run] = oc
                read(after, at)
        self.call("fragment_ops", FragmentOpsOutcome(
            self.draw, index.copy(), outcome, before["color"], after["color"], before["depth"],
            after["depth"], before["stencil"], after["stencil"]))
