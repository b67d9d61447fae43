"""The Radeon 8500 fragment stage: an ATI_fragment_shader program with its textures.

:class:`AtiFragmentStage` wraps a :class:`~gpuemu.afs.AtiFragmentShader` for
:meth:`gpuemu.Context.set_fragment_shader`: ``shade`` runs the program's staged kernel (or
interpreter), ``fused_stage`` gives the same program as one lane for the fused engine
(:mod:`gpuemu.pipeline.fused`), routing, the printed texture lookups and the ALU pairs of
every pass inlined. Color sum and fog still follow it (ATI_text_fragment_shader 3.10); the
context adds them after either form.
"""
from __future__ import annotations

import numpy as np

from .. import gl

__all__ = ["AtiFragmentStage"]

_TARGETS = (gl.TEXTURE_3D, gl.TEXTURE_2D, gl.TEXTURE_1D, gl.TEXTURE_CUBE_MAP)


class AtiFragmentStage:
    """An ATI fragment shader as a fragment stage.

    Parameters
    ----------
    program : gpuemu.afs.AtiFragmentShader
    precision : {"hardware", "float"}
    engine : {"numba", "numpy"}
        The staged engine of ``shade``.
    cnd0 : str
        The CND0 variant (see :meth:`AtiFragmentShader.run`).
    targets : dict int -> GL target, optional
        The texture target each sampled unit reads (default: the unit's enabled target, else
        the first bound of TEXTURE_3D, 2D, 1D, CUBE_MAP).
    """

    replaces_color_sum_and_fog = False

    def __init__(self, program, precision: str = "hardware", engine: str = "numba",
                 cnd0: str = "ge", targets: dict | None = None):
        self.program = program
        self.precision = precision
        self.engine = engine
        self.cnd0 = cnd0
        self.targets = dict(targets or {})
        self.texture_units = tuple(program.texture_units)

    def textures(self, bound) -> dict:
        out = {}
        for u in self._sampled_units():
            if u in self.targets:
                tex = bound.get_target(u, self.targets[u])
            else:
                tex = bound.get(u)
                for tgt in _TARGETS:
                    if tex is not None:
                        break
                    tex = bound.get_target(u, tgt)
            if tex is not None:
                out[u] = tex
        return out

    def _sampled_units(self):
        units = set()
        for p in self.program.program.passes:
            for r in p.routes:
                if r.op == "SampleMap":
                    units.add(r.dst)
        return sorted(units)

    def shade(self, frags, bound):
        return self.program.shade(frags, self.textures(bound), precision=self.precision,
                                  engine=self.engine, cnd0=self.cnd0)

    def fused_stage(self, bound):
        """The :class:`~gpuemu.pipeline.fused.FusedStage` of the program with the textures
        bound now, or None where the staged path must run it (a texture without packed
        texels, or one whose base format has no texenv expansion); built once per texture
        state."""
        from .fused import StageCache, texture_key

        texs = self.textures(bound)
        key, keep = texture_key(texs)
        if key is not None:
            key = (key, self.precision, self.cnd0, id(self.program))
        cache = self.__dict__.setdefault("_stage_cache", StageCache())
        return cache.get_with(key, keep, lambda: self._build_fused_stage(texs))

    def _build_fused_stage(self, texs):
        from ..afs import ir
        from ..afs.compiler import TEXENV_RGBA, lane_code
        from ..afs.ops import quantize12
        from ..texture import without_compare
        from ..texture.codegen import sampler_key, texel_storage
        from .fused import FusedStage
        from .lanes import LaneCode

        prog = self.program
        hardware = self.precision == "hardware"
        texs = {u: without_compare(t) for u, t in texs.items()}
        units, samplers, values = {}, {}, {}
        for p, plan in zip(prog.program.passes, prog._plan):
            for r, on in zip(p.routes, plan.routes):
                if not on or r.op != "SampleMap":
                    continue
                tex = texs.get(r.dst)
                if tex is None or not hasattr(tex, "packed") or \
                        tex.base_format not in TEXENV_RGBA:
                    return None
                units[r.dst] = tex.base_format
        for u in units:
            pk = texs[u].packed()
            texels, storage = texel_storage(pk.texels)
            key = sampler_key(pk, storage, lod_constant=True)    # SampleMap passes no lambda
            if key is not None:
                samplers[u] = key
                values.update({f"af_s{u}_tx": texels, f"af_s{u}_lv": pk.levels,
                               f"af_s{u}_fp": pk.fparams})
            else:
                values.update({f"af_texels{u}": pk.texels, f"af_levels{u}": pk.levels,
                               f"af_iparams{u}": pk.iparams, f"af_fparams{u}": pk.fparams})
        consts = prog.constant_values(None, None, None)
        if hardware:
            consts = quantize12(consts)
        values["af_consts"] = np.ascontiguousarray(consts, np.float32)
        af = lane_code(prog.program, prog._plan, hardware, self.cnd0, units, "af_", samplers)
        lane = LaneCode(key=("ati", af.key))
        B = lane.body
        for name in af.inputs:
            base, c = name[len("af_"):].rsplit("_", 1)
            if base.startswith("tc"):
                attr = f"TEX{base[2:]}"
            else:
                attr = "COL0" if base == "primary" else "COL1"
            B.append(f"{name} = a_{attr}_{c}")
            lane.inputs[f"a_{attr}_{c}"] = attr
        B += af.body
        B += [f"col_{k} = af_out{k}" for k in range(4)]
        lane.outputs = {f"col_{k}": "color" for k in range(4)}
        lane.setup, lane.args, lane.env = af.setup, af.args, af.env
        del ir
        return FusedStage(lane, values, "ATI fragment shader")
