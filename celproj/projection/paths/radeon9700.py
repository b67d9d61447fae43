"""The ``radeon9700`` path: the perspective cell projection on ARB_fragment_program hardware
(Radeon 9700 / R300 class, 2002), emulated.

Vertex stage ``programs/weiler2002/cellproj_perspective.vp`` (NV_vertex_program 1.0), fragment
stage ``programs/weiler2002/cellproj_perspective_r300.fp`` (ARB_fragment_program 1.0 within
the R300 limits): the exit ``m = min(rho)``, ``u = m / (1 - m)`` (RCP), ``l = u |x - E|``
(RSQ), ``s_back``, then the RGBA8 pre-integration table of the orthographic paths, RGBA8
framebuffer. Perspective cameras only (the slides' orthographic programs run on the geforce3
and radeon8500 paths), and the models with the 3D table and the default program (ea,
absorption). docs/cell_projection.md, "Perspective".
"""
from __future__ import annotations

import numpy as np

from gpuemu import gl, programs

from . import TableResources, table_texels
from .common import upload_3d

__all__ = ["PATH", "VERTEX_PROGRAM", "FRAGMENT_PROGRAM"]

VERTEX_PROGRAM = "weiler2002/cellproj_perspective.vp"
FRAGMENT_PROGRAM = "weiler2002/cellproj_perspective_r300.fp"
#: The largest m the program takes (below 1: u = m / (1 - m) stays finite).
M_MAX = 1.0 - 2.0 ** -12

_PROGRAM = {}


def _program():
    if "p" not in _PROGRAM:
        from gpuemu import arbfp
        _PROGRAM["p"] = arbfp.assemble(programs.read(FRAGMENT_PROGRAM), FRAGMENT_PROGRAM,
                                       limits="radeon9700")
    return _PROGRAM["p"]


class Radeon9700Path:
    name = "radeon9700"
    color_format = "rgba8"
    description = ("perspective: ARB_fragment_program (R300 limits), RGBA8 3D table, RGBA8 "
                   "framebuffer")

    def vertex_program(self, setup):
        return programs.read(VERTEX_PROGRAM), VERTEX_PROGRAM

    def configure(self, ctx, setup, res: TableResources, engine="numba") -> dict:
        if setup.shader is not None or setup.stage is not None or setup.table != "3d":
            raise ValueError(f"the radeon9700 path renders the models with the 3D table and "
                             f"the default program (ea, absorption), not {setup.name!r}")
        name = ctx.GenTextures(1)[0]
        texels = table_texels(setup, res)
        upload_3d(ctx, 0, name, setup.table_format, texels)
        env = {0: np.array([1.0 / res.thickness, M_MAX, 0.0, 1.0], np.float32)}
        shader = _program().bind(env=env, engine=engine)
        ctx.set_fragment_shader(shader)
        return {"fragment_program": FRAGMENT_PROGRAM,
                "table": f"{gl.name(setup.table_format)} {res.n_s}x{res.n_s}x{texels.shape[0]}"}


PATH = Radeon9700Path()
