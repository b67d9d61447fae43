"""Emission-absorption: pre-integrated segments composited back to front with "over"."""
from __future__ import annotations

from ...optics.optical import EmissionAbsorption
from . import OVER, ModelRequest, ModelSetup, no_options, register


def setup(req: ModelRequest) -> ModelSetup:
    no_options(req, "ea")
    return ModelSetup(
        name="ea", optical=EmissionAbsorption(), tf=req.transfer_function(), table="3d",
        blend=OVER, sort=True, depth_test=False,
        left_out=["depth buffer (no depth test)", "lighting instructions (no lights)"])


register("ea", setup, aliases=("emission_absorption", "emission-absorption"))
