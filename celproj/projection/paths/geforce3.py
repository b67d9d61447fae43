"""GeForce3/4 path: NV_texture_shader + NV_register_combiners (the slides' setup).

Stage 0 looks up ``m = min(r, s, t)/q`` in the clamped RGB8 minimum texture
(:mod:`celproj.projection.mintex`), stages 1-3 form ``s_back``, ``s_front`` and ``l/D`` as dot products
with ``(m, m, 1)`` and stage 3 fetches the RGBA8 pre-integration table at them; the register
combiners (``cellproj_geforce3.rc``, 9-bit arithmetic) pass its RGBA to blending. A model's
:class:`~celproj.projection.models.TableStage` gets the same texture shader over its own table,
and the modulating combiners (``cellproj_modulate_geforce3.rc``) when it asks for them.
"""
from __future__ import annotations

from gpuemu import gl, programs, rc, ts
from gpuemu.pipeline.nv_stage import NvFragmentStage

from ..mintex import centred_min_texture_data, min_texture_data
from . import TableResources, forced_3d, table_texels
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
        elif setup.stage is not None:
            cfg = self.table_stage(ctx, setup, res, setup.stage)
            info.update(cfg.info)
        else:
            names = ctx.GenTextures(2)
            n = res.min_texture_size
            if res.edge_fix:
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

    def table_stage(self, ctx, setup, res: TableResources, stage) -> NvCellShader:
        """The stage of a model's :class:`~celproj.projection.models.TableStage`: the minimum
        texture (texel-centred with the edge fix) on unit 0, the stage's table on unit 3, the
        slides' texture shader, and the combiners that pass (or, with ``modulate``, multiply by
        the primary colour) the table's RGBA; ``cfg.info`` names them."""
        names = ctx.GenTextures(2)
        n = res.min_texture_size
        mintex = centred_min_texture_data(n) if res.edge_fix else min_texture_data(n)
        upload_3d(ctx, 0, names[0], gl.RGB8, mintex)
        texels = forced_3d(stage.texels or table_texels, setup, res)
        upload_3d(ctx, 3, names[1], setup.table_format, texels)
        rc_name = "weiler2002/" + ("cellproj_modulate_geforce3.rc" if stage.modulate
                                   else "cellproj_geforce3.rc")
        cfg = NvCellShader(ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"),
                                       "weiler2002/cellproj_geforce3.ts"),
                           rc.assemble(programs.read(rc_name), rc_name), res.precision)
        cfg.info = {"register_combiners": rc_name,
                    "table": f"{gl.name(setup.table_format)} {res.n_s}x{res.n_s}x"
                             f"{texels.shape[0]}"}
        return cfg


PATH = GeForce3Path()
