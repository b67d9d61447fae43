"""Emission only: additive, commutative, no sort.

The segment value ``C = l * E(s_f, s_b)`` grows with the length, so on the hardware paths the
texture shader's 3D fetch at (s_back, s_front, l/D) is used (the GeForce3 stage cannot
multiply by l); values above 1 clamp in the RGBA8 table (reported in ``notes``).
"""
from __future__ import annotations

from ...optics.optical import EmissionOnly
from . import ADD, ModelRequest, ModelSetup, no_options, register


def setup(req: ModelRequest) -> ModelSetup:
    no_options(req, "emission")
    tf = req.tf
    if tf is None:
        # The default TF is tuned for emission-absorption; without absorption its emission
        # would saturate the sum: a quarter of it.
        tf = req.default_tf().scaled(1.0 / 4.0)
    return ModelSetup(
        name="emission", optical=EmissionOnly(), tf=tf, table="3d",
        blend=ADD, sort=False, depth_test=False,
        left_out=["visibility sort (commutative blending)", "depth buffer (no depth test)",
                  "lighting instructions (no lights)"])


register("emission", setup, aliases=("emission_only", "emission-only"))
