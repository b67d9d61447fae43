"""The context's side of a draw: the :class:`~gpuemu.pipeline.draw_state.DrawState` snapshot
of its state, built when a draw finds none and kept until the state changes.

What changes the state:

* every GL command (a method named like one: ``BlendFunc``, ``TexImage2D``, ``Color4f``...),
  except those that only read state or draw (``Get*``, ``Is*``, ``DrawArrays``,
  ``DrawElements``, ``DrawRangeElements``, ``ReadPixels``, ``Begin``, ``End``, ``Finish``,
  ``Flush``): :func:`invalidating_commands` wraps them when
  the context class is made, so every mixin's commands count, present and future;
* ``set_fragment_shader`` and ``add_texenv_target``;
* the plain attributes a program may assign (``engine``, ``early_depth_test``,
  ``capture_fragments``, ``combiner_precision``, ``ati_precision``, ``ati_cnd0``,
  ``subpixel_bits``, ``guard_band``) and the framebuffer object: compared with the
  snapshot's at every draw.

A texture object changed through its own methods (``tex.tex_image_2d``, ``tex.tex_parameter``)
is noticed too: each bound texture's ``version`` is compared at every draw. A program that
changes another object the context hands out without a command (a plugged configuration's
attributes) calls :meth:`DrawStateSnapshot.invalidate_draw_state` before the next draw.
"""
from __future__ import annotations

import copy
import functools
import inspect

import numpy as np

from .. import gl
from ..pipeline import lighting as _lighting
from ..pipeline.draw_state import KEY_COMPUTATIONS, DrawState
from ..pipeline.limits import MAX_TEXTURE_UNITS

__all__ = ["DrawStateSnapshot", "invalidating_commands"]

#: Depth functions for which a test before shading (against the buffer as it was before
#: the draw) rejects only fragments the test after shading would reject too: the depth
#: buffer moves monotonically under them (or not at all), so a fragment that fails
#: against the old value fails against every later one.
EARLY_DEPTH_FUNCS = (gl.NEVER, gl.LESS, gl.LEQUAL, gl.EQUAL, gl.GREATER, gl.GEQUAL)

#: Commands that leave the draw state as it is.
_KEEP_PREFIXES = ("Get", "Is")
_KEEP = frozenset({"DrawArrays", "DrawElements", "DrawRangeElements", "ReadPixels", "Begin",
                   "End", "Finish", "Flush"})
#: Methods that are not GL commands but change what a draw does.
_ALSO = ("set_fragment_shader", "add_texenv_target")
#: Plain attributes compared at every draw.
_PLAIN = ("engine", "early_depth_test", "capture_fragments", "combiner_precision",
          "ati_precision", "ati_cnd0", "subpixel_bits", "guard_band")


def _changes_state(name: str) -> bool:
    if name in _ALSO:
        return True
    if not name[:1].isupper() or name in _KEEP:
        return False
    return not name.startswith(_KEEP_PREFIXES)


def _invalidating(fn):
    @functools.wraps(fn)
    def command(self, *args, **kwargs):
        self._snapshot = None
        return fn(self, *args, **kwargs)

    # ``Cmd.__wrapped__(self, ...)`` still reaches the undecorated command
    command.__wrapped__ = getattr(fn, "__wrapped__", fn)
    return command


def _texture_versions(s: DrawState) -> tuple:
    return tuple(getattr(t, "version", 0) for t in s.bound_targets.values())


def invalidating_commands(cls):
    """Class decorator: every method of ``cls`` (its own and its bases') that changes the
    state drops the context's draw-state snapshot before it runs."""
    for name in dir(cls):
        if not _changes_state(name):
            continue
        raw = inspect.getattr_static(cls, name)
        if inspect.isfunction(raw):
            setattr(cls, name, _invalidating(raw))
    return cls


class DrawStateSnapshot:
    """The context's draw-state snapshot (a mixin of :class:`gpuemu.Context`)."""

    _snapshot = None
    _snapshot_plain = None
    _snapshot_textures = None

    def invalidate_draw_state(self) -> None:
        """Drop the snapshot: the next draw takes a new one (needed only after changing an
        object the context reads without a command, see the module docstring)."""
        self._snapshot = None

    def _draw_state(self) -> DrawState:
        """The snapshot of the current state, built if the state changed since the last (a
        command, a plain attribute, or a bound texture object changed through its own
        methods: :attr:`gpuemu.texture.Texture.version`)."""
        plain = (id(self.framebuffer),) + tuple(getattr(self, a, None) for a in _PLAIN)
        s = self._snapshot
        if s is None or plain != self._snapshot_plain or \
                _texture_versions(s) != self._snapshot_textures:
            s = self._snapshot = self._take_snapshot()
            self._snapshot_plain = plain
            self._snapshot_textures = _texture_versions(s)
        return s

    def _take_snapshot(self) -> DrawState:
        fb = self.framebuffer
        enables = frozenset(self.enables)
        vp_mode = gl.VERTEX_PROGRAM_NV in enables
        p = self.programs.get(self.bound_program) if vp_mode else None
        program = p[1] if p is not None and p[0] == gl.VERTEX_PROGRAM_NV else None
        lit = not vp_mode and gl.LIGHTING in enables
        # two-sided colour selection: VP two-side mode, or two-sided lighting (2.13.1)
        two_side = bool((vp_mode and gl.VERTEX_PROGRAM_TWO_SIDE_NV in enables) or
                        (lit and self._arb_lighting().two_side))
        light_setup = None
        if lit:
            lights = [i for i in range(_lighting.MAX_LIGHTS) if gl.LIGHT0 + i in enables]
            light_setup = _lighting.setup(self._arb_lighting(), lights,
                                          gl.COLOR_MATERIAL in enables)
        shader = self.active_fragment_shader()
        keeps = self._keeps_color_sum_and_fog(shader)
        # 3.9: "If lighting is enabled the color sum stage is always applied"; in vertex
        # program mode it always is too (NV_vertex_program)
        csum = bool(self.color_sum or (gl.LIGHTING in enables and not vp_mode))
        if shader is not None:
            units = getattr(shader, "texture_units", None)
            used_tex = tuple(range(MAX_TEXTURE_UNITS)) if units is None else \
                tuple(sorted(units))
        else:
            used_tex = tuple(u for u, s in enumerate(self.tex_units)
                             if s.active_target() is not None)
        # Only what the fragment stage reads: the secondary color when color sum applies
        # (always with lighting, 3.9), the fog coordinate when fog is on. A plugged
        # configuration replaces texenv, color sum and fog: it gets both unless it declares
        # ``attributes_read`` (which of "COL1", "FOGC" it reads; COL0 is always there).
        declared = getattr(shader, "attributes_read", None) if shader is not None else None
        if declared is not None:
            declared = frozenset(declared)
            need_sec, need_fog = "COL1" in declared, "FOGC" in declared
            if keeps:
                need_sec = need_sec or vp_mode or self.color_sum or lit
                need_fog = need_fog or self.fog.enabled
        else:
            need_sec = shader is not None or vp_mode or self.color_sum or lit
            need_fog = shader is not None or self.fog.enabled
        cols = ("COL0",) + (("COL1",) if need_sec else ())
        names = cols + (tuple("BFC" + c[3] for c in cols) if two_side else ()) + \
            (("FOGC",) if need_fog else ()) + tuple(f"TEX{u}" for u in used_tex)
        KEY_COMPUTATIONS["vertex"] += 1
        vertex_key = (vp_mode, id(program), names, two_side, bool(need_fog))

        bound = self._bound_textures()
        ops = copy.deepcopy(self.ops)
        from ..pipeline import fragment_ops as fo
        KEY_COMPUTATIONS["ops"] += 1
        ops_key = fo.state_key(fb, ops)
        m = self.matrices
        return DrawState(
            width=self.width, height=self.height, subpixel_bits=self.subpixel_bits,
            guard_band=self.guard_band, staged_engine=self._staged_engine,
            fused_engine=self.engine == "fused", capture_fragments=bool(self.capture_fragments),
            enables=enables,
            vp_mode=vp_mode, program=program, params=self.params.copy(),
            modelview=m.modelview.top.copy(), projection=m.projection.top.copy(),
            texture_matrices=tuple(m.texture[u].top.copy() for u in range(MAX_TEXTURE_UNITS)),
            texgen=tuple(copy.deepcopy(t) for t in self.texgen), light_setup=light_setup,
            two_side=two_side, cols=cols, names=names, need_fog=bool(need_fog),
            vertex_key=vertex_key,
            viewport=tuple(self.viewport), depth_range=tuple(self.depth_range),
            cull_face=self.cull_face, front_face=self.front_face, shade_model=self.shade_model,
            polygon_mode=dict(self.polygon_mode),
            polygon_offset=copy.deepcopy(self.polygon_offset),
            polygon_stipple=np.array(self.polygon_stipple), line_stipple=tuple(self.line_stipple),
            line_width=self.line_width, point_size=self.point_size,
            point_size_min=self.point_size_min, point_size_max=self.point_size_max,
            point_attenuation=tuple(self.point_attenuation),
            max_point_size=self.MAX_POINT_SIZE, max_line_width=self.MAX_LINE_WIDTH,
            tex_units=tuple(copy.deepcopy(u) for u in self.tex_units),
            fog=copy.deepcopy(self.fog),
            active_textures=dict(bound), bound_targets=dict(bound.targets),
            shader=shader, keeps_color_sum_and_fog=bool(keeps), color_sum_applies=csum,
            used_tex=used_tex,
            ops=ops, ops_key=ops_key, early_depth=self._early_depth_applies(shader),
            invalid_fragment_program=(gl.FRAGMENT_PROGRAM_ARB in enables
                                      and self._arb_fragment_configuration() is None),
        )

    def _early_depth_applies(self, shader) -> bool:
        d = self.ops.depth
        if not (self.early_depth_test and d.enabled and self.framebuffer.depth is not None
                and d.func in EARLY_DEPTH_FUNCS):
            return False
        if self.ops.stencil.enabled and self.framebuffer.stencil is not None:
            return False        # a depth failure updates the stencil buffer (dpfail)
        po = self.polygon_offset
        if po.fill or po.line or po.point:
            return False        # the offset is added in the per-fragment operations
        # A configuration that may replace the fragment's depth must be shaded first; one
        # that says it does not (``writes_depth = False``) and texenv may be tested early.
        return shader is None or getattr(shader, "writes_depth", True) is False
