"""Absorption only: ``dst * (1 - alpha)`` on a white background, commutative, no sort."""
from __future__ import annotations

from ...optics.optical import AbsorptionOnly
from . import MULTIPLY, ModelRequest, ModelSetup, no_options, register


def setup(req: ModelRequest) -> ModelSetup:
    no_options(req, "absorption")
    return ModelSetup(
        name="absorption", optical=AbsorptionOnly(), tf=req.transfer_function(), table="3d",
        blend=MULTIPLY, sort=False, depth_test=False, clear_color=(1.0, 1.0, 1.0, 1.0),
        left_out=["visibility sort (commutative blending)", "depth buffer (no depth test)",
                  "lighting instructions (no lights)"])


register("absorption", setup, aliases=("absorption_only", "absorption-only"))
