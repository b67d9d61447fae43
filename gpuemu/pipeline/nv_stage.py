"""The GeForce3/4 fragment stage: NV_texture_shader feeding NV_register_combiners.

:class:`NvFragmentStage` chains a :class:`~gpuemu.ts.TextureShader` and a
:class:`~gpuemu.rc.RegisterCombiners` as one fragment configuration for
:meth:`gpuemu.Context.set_fragment_shader`: the texture shader's RGBA results of the units the
combiners read are their ``tex0`` .. ``tex3`` registers, the interpolated colours their
``col0`` / ``col1``. ``shade`` runs the two staged kernels; ``fused_stage`` gives the same
arithmetic as one lane for the fused engine (:mod:`gpuemu.pipeline.fused`): the texture
shader's lane code followed by the combiners', the texture results passed in locals.
"""
from __future__ import annotations

import numpy as np

from .. import gl
from .lanes import LaneCode, merge_env

__all__ = ["NvFragmentStage"]

_TARGET_ENUM = {"TEXTURE_1D": gl.TEXTURE_1D, "TEXTURE_2D": gl.TEXTURE_2D,
                "TEXTURE_3D": gl.TEXTURE_3D, "TEXTURE_CUBE_MAP": gl.TEXTURE_CUBE_MAP,
                "TEXTURE_RECTANGLE": gl.TEXTURE_RECTANGLE_NV}


class NvFragmentStage:
    """A texture shader and register combiners as one fragment stage.

    Parameters
    ----------
    shader : gpuemu.ts.TextureShader
    combiners : gpuemu.rc.RegisterCombiners
    precision : {"hardware", "float"}
        The combiners' arithmetic (:meth:`RegisterCombiners.run`).
    engine : {"numba", "numpy"}
        The staged kernels' engine (``shade``).
    outputs : tuple of int, optional
        Texture units whose RGBA results the combiners read (default: the ``tex{u}``
        registers they read).

    Attributes
    ----------
    texture_units, attributes_read
        What the context interpolates for this stage.
    """

    def __init__(self, shader, combiners, precision: str = "hardware", engine: str = "numba",
                 outputs=None):
        self.ts = shader
        self.rc = combiners
        self.precision = precision
        self.engine = engine
        regs = combiners.registers_read
        if outputs is None:
            outputs = tuple(u for u in range(len(shader.program.stages)) if f"tex{u}" in regs)
        self.outputs = tuple(int(u) for u in outputs)
        self.texture_units = tuple(range(len(shader.program.stages)))
        # The interpolated colours the combiners read (the texture shader reads none, and no
        # fog register is passed): the context interpolates nothing else for this stage.
        self.attributes_read = frozenset(k for r, k in (("col0", "COL0"), ("col1", "COL1"))
                                         if r in regs)

    def textures(self, bound) -> dict:
        """The texture each fetching unit's operation accesses (its target's binding)."""
        from ..ts import ir
        out = {}
        for u, st in enumerate(self.ts.program.stages):
            target = ir.FETCH_TARGET.get(st.operation)
            if target is not None:
                tex = bound.get_target(u, _TARGET_ENUM[target])
                if tex is not None:
                    out[u] = tex
        return out

    def shade(self, frags, bound):
        res = self.ts.shade(frags, self.textures(bound), engine=self.engine,
                            outputs=self.outputs)
        rgba, _ = self.rc.shade(frags, tex=res.rgba, precision=self.precision,
                                engine=self.engine)
        return rgba, res.keep

    def fused_stage(self, bound):
        """The :class:`~gpuemu.pipeline.fused.FusedStage` of this configuration for the
        textures bound now (the texture shader's consistency depends on them); built once
        per texture state (:class:`~gpuemu.pipeline.fused.StageCache`)."""
        from .fused import StageCache, texture_key

        texs = self.textures(bound)
        key, keep = texture_key(texs)
        if key is not None:
            key = (key, self.precision, self.ts.depth_range, self.outputs)
        cache = self.__dict__.setdefault("_stage_cache", StageCache())
        return cache.get_with(key, keep, lambda: self._build_fused_stage(texs))

    def _build_fused_stage(self, texs):
        from ..rc import ops as rc_ops
        from ..rc.compiler import _registers_read, lane_code as rc_lane
        from ..rc.program import REGISTER_INPUTS
        from ..ts.compiler import lane_code as ts_lane
        from ..ts.consistency import analyse
        from ..ts.plan import build_plan, params_array
        from .fused import FusedStage

        from ..texture.codegen import sampler_key, texel_storage

        program = self.ts.program
        plans = build_plan(program, analyse(program, texs), self.outputs)
        values = {"ts_params": params_array(program),
                  "ts_lo": np.float32(min(self.ts.depth_range)),
                  "ts_hi": np.float32(max(self.ts.depth_range))}
        samplers = {}
        for p in plans:
            if p.fetch:
                pk = texs[p.unit].packed()
                u = p.unit
                texels, storage = texel_storage(pk.texels)
                # no lambda reaches a plugged configuration's lookups (as in shade)
                key = sampler_key(pk, storage, lod_constant=True)
                if key is not None:
                    samplers[u] = key
                    values.update({f"ts_s{u}_tx": texels, f"ts_s{u}_lv": pk.levels,
                                   f"ts_s{u}_fp": pk.fparams})
                else:
                    values.update({f"ts_tx{u}": pk.texels, f"ts_lv{u}": pk.levels,
                                   f"ts_ip{u}": pk.iparams, f"ts_fp{u}": pk.fparams})
        ts = ts_lane(plans, "ts_", samplers)
        hardware = self.precision == "hardware"
        supplied = {"col0", "col1"} | {f"tex{u}" for u in self.outputs}
        read = _registers_read(self.rc.program)
        present = tuple(k for k in REGISTER_INPUTS if k in supplied and k in read)
        rc = rc_lane(self.rc.program, hardware, present, "rc_")
        st, fin = self.rc.constants(None, "clamp")
        if hardware:
            st, fin = rc_ops.quantize9(st), rc_ops.quantize9(fin)
        values["rc_consts"] = np.ascontiguousarray(np.concatenate([st, fin[None]]))

        lane = LaneCode(key=("nv", ts.key, rc.key))
        B = lane.body
        for name in ts.inputs:
            if name.startswith("ts_lod"):
                B.append(f"{name} = FNAN")        # no lambda for a plugged configuration
            else:
                u, k = name[len("ts_tc"):].split("_")
                B.append(f"{name} = a_TEX{u}_{k}")
                lane.inputs[f"a_TEX{u}_{k}"] = f"TEX{u}"
        B += ts.body
        for name in rc.inputs:
            reg, ch = name[len("rc_"):].rsplit("_", 1)
            if reg in ("col0", "col1"):
                B.append(f"{name} = a_COL{reg[-1]}_{ch}")
                lane.inputs[f"a_COL{reg[-1]}_{ch}"] = reg.upper()
            elif reg.startswith("tex"):
                src = f"ts_rgba{reg[3:]}_{ch}"
                # a unit without an RGBA result gives (0, 0, 0, 0) (TextureShader.run)
                B.append(f"{name} = {src if src in ts.outputs else 'F0'}")
            else:  # pragma: no cover - fog is never supplied here
                raise AssertionError(reg)
        B += rc.body
        B += [f"col_{k} = rc_out{k}" for k in range(4)]
        lane.outputs = {f"col_{k}": "color" for k in range(4)}
        if "ts_keep" in ts.outputs:
            B.append("keep = ts_keep")
            lane.outputs["keep"] = "keep"
        lane.setup = ts.setup + rc.setup
        lane.args = ts.args + rc.args
        lane.env = merge_env(ts.env, rc.env)
        return FusedStage(lane, values, "texture shader + register combiners")
