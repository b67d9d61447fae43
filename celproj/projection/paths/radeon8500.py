"""Radeon 8500 path: ATI_fragment_shader (``cellproj_radeon8500.afs``).

Pass 1 finds ``m = min(r, s, t)`` with the slide's SUB/CND0 pairs (saturated to [0, 1] as the
GeForce3 minimum texture clamps) and forms ``(s_back, s_front, l/D)``; pass 2 reads the RGBA8
3D pre-integration table at them (dependent ``SampleMap``). ``precision="hardware"`` runs the
registers at the card's [-8, 8] range with a 12-bit fraction (docs/ati_fragment_shader.md).

The program's t0 must hold the ray parameters already divided by the maximum edge length
(ATIfs cannot read t0 both as ``.str`` and as ``.stq_dq``). Models that use ``cellproj.vp``
get the shipped ``programs/weiler2002/cellproj_radeon8500.vp`` (``RCP R8.x``/``MUL R5.x``
before the routing); the models' own programs (depth cue, lit isosurfaces) get the same two
instructions inserted by :func:`radeon_vertex_program` (``RCP R5.y``/``MUL R5.x``: the same
float32 operations, so the same bits). Both keep the routing line ``MUL o[TEX0].xyz, R5.x,
c[A0.x + 18];`` and the TEX3 line, so the edge fix (:func:`celproj.projection.edges.apply_edge_fix`)
rewrites either.
"""
from __future__ import annotations

from gpuemu import afs, gl, programs
from gpuemu.pipeline.ati_stage import AtiFragmentStage

from ..edges import centred_length_afs
from . import TableResources, forced_3d, table_texels
from .common import upload_3d

__all__ = ["PATH", "radeon_vertex_program", "AtiCellShader"]

_PLAIN = "weiler2002/cellproj.vp"
#: The shipped Radeon 8500 variant of cellproj.vp (t0 = t e_idx / scale).
SHIPPED = "weiler2002/cellproj_radeon8500.vp"
_ROUTING = "MUL o[TEX0].xyz, R5.x, c[A0.x + 18];"
# R5.y is free here (only R5.x is read after the overwrite block), so the division needs no
# new temporary (the edge fix needs three unused ones).
_DIVIDE = ("RCP R5.y, v[TEX0].w;                # Radeon 8500: 1 / scale (t0 is read without\n"
           "MUL R5.x, R5.x, R5.y;               # a division by q), so t0 = (t e_idx) / scale\n")


def radeon_vertex_program(text: str) -> str:
    """``text`` (cellproj.vp or a program with the same routing line) with the ray parameter
    divided by the maximum edge length before the routing."""
    if text.count(_ROUTING) != 1:
        raise ValueError("the Radeon 8500 path needs a vertex program with the routing line "
                         f"{_ROUTING!r} exactly once")
    return text.replace(_ROUTING, _DIVIDE + _ROUTING)


class AtiCellShader(AtiFragmentStage):
    """ATI fragment shader as the context's fragment stage (interpolates t0, t1, t3; the
    table on unit 0's TEXTURE_3D): :class:`gpuemu.pipeline.ati_stage.AtiFragmentStage`, the
    staged kernel in ``shade``, one lane of the whole program in ``fused_stage``."""

    def __init__(self, program, precision="hardware", engine="numba"):
        super().__init__(program, precision, engine, targets={0: gl.TEXTURE_3D})
        self.texture_units = (0, 1, 3)


class Radeon8500Path:
    name = "radeon8500"
    color_format = "rgba8"
    description = ("ATI_fragment_shader (CND0 minimum, dependent read of the RGBA8 3D table in "
                   "the second pass, 12-bit fraction registers), RGBA8 framebuffer")

    def vertex_program(self, setup):
        # cellproj.vp has a shipped Radeon variant (the division into R8.x); the models' own
        # programs (depth cue, lit isosurfaces) get the division inserted by
        # radeon_vertex_program. Both keep the routing line, so the edge fix rewrites either.
        if setup.vertex_program_text is None and setup.vertex_program == _PLAIN:
            return programs.read(SHIPPED), SHIPPED
        if setup.vertex_program_text is not None:
            text, src = setup.vertex_program_text, "<model program>"
        else:
            text, src = programs.read(setup.vertex_program), setup.vertex_program
        return radeon_vertex_program(text), src + " (t0 divided by scale)"

    def configure(self, ctx, setup, res: TableResources, engine="numba") -> dict:
        info = {"fragment_shader": "weiler2002/cellproj_radeon8500.afs"}
        if setup.shader is not None:
            cfg = setup.shader(self, setup, res, ctx)
            info.update(getattr(cfg, "info", {}))
        elif setup.stage is not None:
            cfg = self.table_stage(ctx, setup, res, setup.stage)
            info.update(cfg.info)
        else:
            name = ctx.GenTextures(1)[0]
            texels = table_texels(setup, res)
            upload_3d(ctx, 0, name, setup.table_format, texels)
            info["table"] = f"{gl.name(setup.table_format)} {res.n_s}x{res.n_s}x{texels.shape[0]}"
            # The edge fix's texel-centred length axis (t3.b = 1/(2 n_l)): the shipped
            # variant with one MAD instead of the MUL (= edges.centred_length_afs of the
            # plain program; tests/celproj/projection/test_edges.py checks that they agree).
            afs_name = ("weiler2002/cellproj_radeon8500_edgefix.afs" if res.centred_length
                        else "weiler2002/cellproj_radeon8500.afs")
            info["fragment_shader"] = afs_name
            text = programs.read(afs_name)
            prog = afs.assemble(text, afs_name)
            cfg = AtiCellShader(prog, res.precision, engine)
        ctx.set_fragment_shader(cfg, when=gl.FRAGMENT_SHADER_ATI)
        ctx.Enable(gl.FRAGMENT_SHADER_ATI)
        return info

    def table_stage(self, ctx, setup, res: TableResources, stage) -> AtiCellShader:
        """The stage of a model's :class:`~celproj.projection.models.TableStage`: the stage's
        table on unit 0 and the slides' ATI shader, or with ``modulate`` the one that multiplies
        by the primary colour; with the texel-centred length axis its first pass adds ``t3.r``
        (:func:`celproj.projection.edges.centred_length_afs`)."""
        name = ctx.GenTextures(1)[0]
        texels = forced_3d(stage.texels or table_texels, setup, res)
        upload_3d(ctx, 0, name, setup.table_format, texels)
        afs_name = "weiler2002/" + ("cellproj_modulate_radeon8500.afs" if stage.modulate
                                    else "cellproj_radeon8500.afs")
        afs_text = programs.read(afs_name)
        if res.centred_length and setup.table == "3d":
            afs_text = centred_length_afs(afs_text, afs_name)
            afs_name += " (texel-centred length axis)"
        cfg = AtiCellShader(afs.assemble(afs_text, afs_name), res.precision)
        cfg.info = {"fragment_shader": afs_name,
                    "table": f"{gl.name(setup.table_format)} {res.n_s}x{res.n_s}x"
                             f"{texels.shape[0]}"}
        return cfg


PATH = Radeon8500Path()
