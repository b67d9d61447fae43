"""Maximum intensity projection: the segment maximum from a 2D table, BlendEquation(MAX)."""
from __future__ import annotations

from ...optics.optical import MaximumIntensity
from . import MAX, ModelRequest, ModelSetup, no_options, register


def setup(req: ModelRequest) -> ModelSetup:
    no_options(req, "mip")
    tf = req.tf
    if tf is None:
        # The maximum of a diverging colour map is its light middle everywhere: by default the
        # classic grey ramp (the image is the normalised maximum scalar along each ray).
        from ...optics.transfer import preset
        tf = preset("grayscale", req.default_tf().domain)
    return ModelSetup(
        name="mip", optical=MaximumIntensity(), tf=tf, table="2d",
        blend=MAX, sort=False, depth_test=False,
        left_out=["visibility sort (commutative MAX blending)", "depth buffer (no depth test)",
                  "3D table (the segment maximum does not depend on the length: a 2D table, "
                  "one slice of a 3D texture)", "lighting instructions (no lights)"])


register("mip", setup, aliases=("maximum_intensity", "max"))
