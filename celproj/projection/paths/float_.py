"""The ``float`` path: the method without the hardware's precision limits.

Same vertex program (``cellproj.vp``), same interpolated texture coordinates, and per fragment
the quantities of the GeForce3 stages in float32 arithmetic:

* ``m = clamp(min(s/q, t/q, r/q), 0, 1)`` exactly (no minimum texture, no filtering error),
* ``s_back = TEX1.s m + TEX1.t m + TEX1.r``, ``s_front = TEX2.r``, ``l/D = TEX3.s m`` (the
  dot products with ``(m, m, 1)``),
* the segment RGBA from the model's segment integral (float64, rounded to float32) instead of
  the table (no table resolution, no 8-bit texels), no 9-bit combiners,

into a float32 framebuffer (float32 blending). What remains is the method's own error:
attribute interpolation, the edge artifacts of the invalid-parameter trick, float32 rounding.
"""
from __future__ import annotations

import numpy as np

from gpuemu import programs

from . import TableResources

__all__ = ["PATH", "FloatCellShader", "FloatModulatedShader", "exit_quantities"]


def exit_quantities(tex0, tex1, tex2, tex3):
    """``(m, s_back, s_front, l_over_D)`` float32 (N,) from the interpolated coordinates."""
    f = np.float32
    q = tex0[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (tex0[:, 0] / q).astype(f)
        s = (tex0[:, 1] / q).astype(f)
        t = (tex0[:, 2] / q).astype(f)
    m = np.minimum(np.minimum(r, s), t)
    m = np.where(np.isnan(m), f(1), np.clip(m, f(0), f(1))).astype(f)
    sb = ((tex1[:, 0] * m + tex1[:, 1] * m) + tex1[:, 2]).astype(f)
    sf = ((tex2[:, 0] * m + tex2[:, 1] * m) + tex2[:, 2]).astype(f)
    ld = ((tex3[:, 0] * m + tex3[:, 1] * m) + tex3[:, 2]).astype(f)
    return m, sb, sf, ld


class FloatCellShader:
    """Fragment stage of the float path (see the module docstring)."""

    texture_units = (0, 1, 2, 3)

    def __init__(self, setup, res: TableResources, segment=None):
        self.setup = setup
        self.res = res
        self.segment = segment or setup.segment_rgba

    def segment_values(self, frags) -> np.ndarray:
        """float64 (N, 4): the segment RGBA of each fragment from its exact exit point (the
        length ignored, ``l = 1``, for a model with a 2D table)."""
        a = frags.attrs
        m, sb, sf, ld = exit_quantities(a["TEX0"], a["TEX1"], a["TEX2"], a["TEX3"])
        l = np.maximum(ld.astype(np.float64) * self.res.thickness, 0.0)
        if self.setup.table == "2d":
            l = np.ones_like(l)
        return np.asarray(self.segment(self.res.to_tf_units(sf), self.res.to_tf_units(sb), l),
                          np.float64)

    def shade(self, frags, bound):
        return self.segment_values(frags).astype(np.float32), np.ones(len(frags), bool)


class FloatModulatedShader(FloatCellShader):
    """The float path's stage of a model's :class:`~celproj.projection.models.TableStage`: the
    float path's own (:class:`FloatCellShader`: exact exit point, exact segment value), times
    the interpolated primary colour's RGB when ``modulate``."""

    def __init__(self, setup, res, modulate: bool, exact_segment=None):
        super().__init__(setup, res, exact_segment)
        self.modulate = modulate

    def shade(self, frags, bound):
        rgba = self.segment_values(frags)
        if self.modulate:
            rgba[:, :3] *= frags.attrs["COL0"][:, :3].astype(np.float64)
        return rgba.astype(np.float32), np.ones(len(frags), bool)


class FloatPath:
    name = "float"
    color_format = "float32"
    description = ("exact float32 fragment arithmetic: min without a texture, segment integral "
                   "per fragment instead of a table, float32 framebuffer")

    def vertex_program(self, setup):
        if setup.vertex_program_text is not None:
            return setup.vertex_program_text, "<model program>"
        return programs.read(setup.vertex_program), setup.vertex_program

    def configure(self, ctx, setup, res: TableResources, engine="numba") -> dict:
        if setup.shader is not None:
            cfg = setup.shader(self, setup, res, ctx)
            info = dict(getattr(cfg, "info", {}))
        elif setup.stage is not None:
            cfg = self.table_stage(ctx, setup, res, setup.stage)
            info = dict(cfg.info)
        else:
            cfg = FloatCellShader(setup, res)
            info = {"fragment": "exact float32 exit point, segment integral per fragment"}
        ctx.set_fragment_shader(cfg)
        return info

    def table_stage(self, ctx, setup, res: TableResources, stage) -> FloatModulatedShader:
        """The stage of a model's :class:`~celproj.projection.models.TableStage`: no table, the
        exact segment value per fragment (times the primary colour with ``modulate``)."""
        cfg = FloatModulatedShader(setup, res, stage.modulate, stage.exact_segment)
        cfg.info = {"fragment": "exact float32 exit point, exact segment value per fragment"
                                + (", times the primary colour" if stage.modulate else "")}
        return cfg


PATH = FloatPath()
