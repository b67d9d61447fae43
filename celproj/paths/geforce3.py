"""GeForce3/4 path: NV_texture_shader + NV_register_combiners (the slides' setup).

Stage 0 looks up ``m = min(r, s, t)/q`` in the clamped RGB8 minimum texture
(:mod:`gpuemu.ts.mintex`), stages 1-3 form ``s_back``, ``s_front`` and ``l/D`` as dot products
with ``(m, m, 1)`` and stage 3 fetches the RGBA8 pre-integration table at them; the register
combiners (``cellproj_geforce3.rc``, 9-bit arithmetic) pass its RGBA to blending.
"""
from __future__ import annotations

from gpuemu import gl, programs, rc, ts
from gpuemu.pipeline.nv_stage import NvFragmentStage
from gpuemu.ts.mintex import min_texture_data

from . import TableResources, table_texels
from .common import upload_3d

__all__ = ["PATH", "NvCellShader"]


class NvCellShader(NvFragmentStage):
    """The texture shader and the register combiners chained as one fragment stage
    (:class:`gpuemu.pipeline.nv_stage.NvFragmentStage`: the staged kernels in ``shade``, one
    lane of both in ``fused_stage`` for the fused engine).

    ``texture_units`` and ``attributes_read`` tell the context which texture coordinates and
    colours to interpolate.
    """

    texture_units = (0, 1, 2, 3)

    def __init__(self, shader, combiners, precision="hardware", engine="numba"):
        super().__init__(shader, combiners, precision, engine, outputs=(3,))
        self.texture_units = NvCellShader.texture_units


class GeForce3Path:
    name = "geforce3"
    color_format = "rgba8"
    description = ("NV_texture_shader (RGB8 min texture, dot products, RGBA8 3D table) + "
                   "NV_register_combiners (9-bit), RGBA8 framebuffer")

    def vertex_program(self, setup):
        if setup.vertex_program_text is not None:
            return setup.vertex_program_text, "<model program>"
        return programs.read(setup.vertex_program), setup.vertex_program

    def configure(self, ctx, setup, res: TableResources, engine="numba") -> dict:
        info = {"texture_shader": "weiler2002/cellproj_geforce3.ts",
                "register_combiners": "weiler2002/cellproj_geforce3.rc",
                "min_texture": f"RGB8 {res.min_texture_size}^3 LINEAR CLAMP_TO_EDGE"}
        if setup.shader is not None:
            cfg = setup.shader(self, setup, res, ctx)
            info.update(getattr(cfg, "info", {}))
        else:
            names = ctx.GenTextures(2)
            n = res.min_texture_size
            if res.edge_fix:
                from ..edges import centred_min_texture_data
                upload_3d(ctx, 0, names[0], gl.RGB8, centred_min_texture_data(n))
                info["min_texture"] += " texel-centred (edge fix)"
            else:
                upload_3d(ctx, 0, names[0], gl.RGB8, min_texture_data(n))
            texels = table_texels(setup, res)
            upload_3d(ctx, 3, names[1], setup.table_format, texels)
            info["table"] = f"{gl.name(setup.table_format)} {res.n_s}x{res.n_s}x{texels.shape[0]}"
            shader = ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"),
                                 "weiler2002/cellproj_geforce3.ts")
            comb = rc.assemble(programs.read("weiler2002/cellproj_geforce3.rc"),
                               "weiler2002/cellproj_geforce3.rc")
            cfg = NvCellShader(shader, comb, res.precision, engine)
        ctx.set_fragment_shader(cfg, when=(gl.TEXTURE_SHADER_NV, gl.REGISTER_COMBINERS_NV))
        ctx.Enable(gl.TEXTURE_SHADER_NV)
        ctx.Enable(gl.REGISTER_COMBINERS_NV)
        return info


PATH = GeForce3Path()
