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

import numba
import numpy as np

from gpuemu import programs

from . import TableResources

__all__ = ["PATH", "FloatCellShader", "FloatModulatedShader", "exit_quantities"]


@numba.njit(fastmath=False, nogil=True)
def _np_min(a, b):
    """np.minimum of two float32 scalars: NaN propagates, a tie (-0, +0) gives b."""
    if a < b or a != a:
        return a
    return b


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

    def fused_stage(self, bound):
        """The fused engine's lane of :meth:`shade` (:mod:`gpuemu.pipeline.fused`): the exit
        quantities in the same float32 operations and the same segment integral per fragment
        (:func:`celproj.optical._ea_one`, the function the staged path loops over), for the
        emission-absorption integral; None (staged) for the other models."""
        from gpuemu.pipeline.fused import FusedStage
        from gpuemu.pipeline.lanes import LaneCode

        from ...optics.optical import _GL_W, _GL_X, EmissionAbsorption, _ea_one

        setup = self.setup
        if setup.segment is not None or self.segment != setup.segment_rgba or \
                not isinstance(setup.optical, EmissionAbsorption) or setup.tf is None:
            return None
        tf, model = setup.tf, setup.optical
        lo, hi = self.res.s_range
        lane = LaneCode(key=("celproj float ea", setup.table == "2d"))
        for u, comps in ((0, 4), (1, 3), (2, 3), (3, 3)):
            for k in range(comps):
                lane.inputs[f"a_TEX{u}_{k}"] = f"TEX{u}"
        B = lane.body
        B += ["fl_q = a_TEX0_3",
              "fl_r = a_TEX0_0 / fl_q", "fl_s = a_TEX0_1 / fl_q", "fl_t = a_TEX0_2 / fl_q",
              # exit_quantities: np.minimum (NaN propagates, a tie gives the second operand),
              # then NaN -> 1, else np.clip to [0, 1] (which keeps -0)
              "fl_m = np_min(np_min(fl_r, fl_s), fl_t)",
              "if fl_m != fl_m:", "    fl_m = FL1",
              "elif fl_m < FL0:", "    fl_m = FL0",
              "elif fl_m > FL1:", "    fl_m = FL1",
              "fl_sb = (a_TEX1_0 * fl_m + a_TEX1_1 * fl_m) + a_TEX1_2",
              "fl_sf = (a_TEX2_0 * fl_m + a_TEX2_1 * fl_m) + a_TEX2_2",
              "fl_ld = (a_TEX3_0 * fl_m + a_TEX3_1 * fl_m) + a_TEX3_2"]
        if setup.table == "2d":
            B.append("fl_l = 1.0")
        else:
            # np.maximum(x, 0.0): NaN stays, a tie of -0 and +0 gives +0
            B += ["fl_l = np.float64(fl_ld) * fl_p[2]",
                  "if not fl_l > 0.0 and fl_l == fl_l:", "    fl_l = 0.0"]
        B += ["fl_sft = fl_p[0] + np.float64(fl_sf) * fl_p[1]",
              "fl_sbt = fl_p[0] + np.float64(fl_sb) * fl_p[1]",
              # segment_integral refuses non-finite inputs; the draw reports it afterwards
              "if not (np.isfinite(fl_l) and np.isfinite(fl_sft) and np.isfinite(fl_sbt)):",
              "    fl_err[0] += 1",
              "ea_one(fl_ts, fl_rgb, fl_tau, fl_sft, fl_sbt, fl_l, fl_sep, fl_esc, fl_glx, "
              "fl_glw, fl_tmp)"]
        B += [f"col_{k} = np.float32(fl_tmp[{k}])" for k in range(4)]
        lane.outputs = {f"col_{k}": "color" for k in range(4)}
        lane.setup = ["fl_tmp = np.empty(4)"]
        lane.args = ["fl_p", "fl_ts", "fl_rgb", "fl_tau", "fl_sep", "fl_esc", "fl_glx",
                     "fl_glw", "fl_err"]
        lane.env = {"np": np, "np_min": _np_min, "FL0": np.float32(0.0),
                    "FL1": np.float32(1.0), "ea_one": _ea_one}
        values = {"fl_p": np.array([lo, hi - lo, self.res.thickness], np.float64),
                  "fl_ts": np.ascontiguousarray(tf.s, np.float64),
                  "fl_rgb": np.ascontiguousarray(tf.rgb, np.float64),
                  "fl_tau": np.ascontiguousarray(tf.tau, np.float64),
                  "fl_sep": model.emission == "separate",
                  "fl_esc": float(model.emission_scale), "fl_glx": _GL_X, "fl_glw": _GL_W,
                  "fl_err": np.zeros(1, np.int64)}
        return FusedStage(lane, values, "exact float32 exit point + EA segment integral",
                          errors={"fl_err": "segment lengths and scalars must be finite"})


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
