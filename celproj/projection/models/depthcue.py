"""Intensity depth cueing (slide "Intensity Depth Cuing: enhancing perception of depth").

Emission only (additive, commutative, no sort), every segment's emission multiplied by a depth
weight ``w`` that falls linearly with the distance from the viewer:

* ``d = (v - c) . e``: the depth of a point ``v`` towards the viewer, measured from the centre
  ``c`` of the mesh's bounding sphere (radius ``R``) along the unit vector ``e`` towards the
  viewer (the program's ``c[12]``); ``d`` runs from ``+R`` (nearest) to ``-R`` (farthest).
* ``w = clamp(A d + B, 0, 1)`` with ``A = (1 - w_far) / (2R)``, ``B = (1 + w_far) / 2``: 1 on
  the sphere's nearest point, ``w_far`` (option ``far_weight``, default 0.25) on its farthest.
  In eye distance ``z`` this is GL's linear fog ramp :class:`celproj.optics.optical.DepthCue` with
  ``near = z_c - R`` and ``far = near + 2R / (1 - w_far)`` (``z_c`` the centre's distance).

Implementation: the vertex program (``programs/weiler2002/cellproj_depthcue.vp``) computes
``w`` per vertex as the primary colour (clamped to [0, 1] at the vertex, as GL clamps colours);
the fragment stage multiplies the emission table's colour by it (``cellproj_modulate_
geforce3.rc`` / ``cellproj_modulate_radeon8500.afs``). ``w`` is linear in the position and the
projection orthographic, so the interpolated weight is exactly ``w`` of the fragment's entry
point: each segment is weighted by its *front* depth. The exact depth-cued integral
``int E(x) w(x) dx`` differs by at most ``|A| l / 2`` relative per segment (``w`` changes by
``A l`` across a segment of length ``l``); docs/cell_projection_models.md measures it against
:func:`celproj.reference.render_reference` (``depth_cue_sampling="continuous"`` vs
``"front"``). Everything is view independent except ``c[12]``, which the renderer sets per view
anyway: ``c[40] = (c, 0)``, ``c[41] = (A, B, 0, 0)`` (``c - o`` where the arrays are re-centred on
``o``, ``ModelRequest.origin``).
"""
from __future__ import annotations

import numpy as np

from ...optics.optical import DepthCue, segment_integral
from . import ADD, ModelRequest, ModelSetup, TableStage, register

__all__ = ["depthcue_parameters", "depth_weight", "setup", "FAR_WEIGHT"]

FAR_WEIGHT = 0.25


def _sphere(bounds):
    from ...mesh.tetmesh import as_corner_bounds
    b = as_corner_bounds(bounds)
    centre = b.mean(axis=0)
    radius = 0.5 * float(np.linalg.norm(b[1] - b[0]))
    return centre, (radius if radius > 0 else 1.0)


def depthcue_parameters(bounds, far_weight: float = FAR_WEIGHT) -> dict:
    """``{40: (centre, 0), 41: (A, B, 0, 0)}`` (float32 (4,)) for ``cellproj_depthcue.vp``."""
    fw = float(far_weight)
    if not (np.isfinite(fw) and 0.0 <= fw <= 1.0):
        raise ValueError(f"depth cue far_weight must be in [0, 1], got {far_weight!r}")
    c, r = _sphere(bounds)
    return {40: np.array([*c, 0.0], np.float32),
            41: np.array([(1.0 - fw) / (2.0 * r), 0.5 * (1.0 + fw), 0.0, 0.0], np.float32)}


def depth_weight(points, towards_viewer, bounds, far_weight: float = FAR_WEIGHT) -> np.ndarray:
    """``w`` of model-space ``points`` ``(n, 3)`` in float64 (the definition above)."""
    c, r = _sphere(bounds)
    e = np.asarray(towards_viewer, np.float64)
    d = (np.asarray(points, np.float64) - c) @ (e / np.linalg.norm(e))
    fw = float(far_weight)
    return np.clip((1.0 - fw) / (2.0 * r) * d + 0.5 * (1.0 + fw), 0.0, 1.0)


def setup(req: ModelRequest) -> ModelSetup:
    """Depth-cued emission; options ``far_weight`` (default 0.25)."""
    opts = dict(req.options or {})
    fw = opts.pop("far_weight", FAR_WEIGHT)
    bounds = opts.pop("bounds", None)
    if bounds is None:
        bounds = getattr(req, "bounds", None)
    if opts:
        raise ValueError(f"unknown depth cue options: {', '.join(sorted(opts))}")
    if bounds is None:
        raise ValueError("the depth cue model needs the mesh's bounds (ModelRequest.bounds)")
    params = depthcue_parameters(bounds, fw)
    origin = getattr(req, "origin", None)
    if origin is not None and np.any(origin):
        # the vertex arrays are relative to ``origin`` (re-centred): so is the centre c[40]
        centre = _sphere(bounds)[0] - np.asarray(origin, np.float64)
        params[40] = np.array([*centre, 0.0], np.float32)
    _, r = _sphere(bounds)
    tf = req.tf
    if tf is None:
        # as the emission model: the default TF is tuned for emission-absorption; without
        # absorption an eighth of its extinction keeps the sum from saturating
        tf = req.default_tf().scaled(1.0 / 8.0)
    # DepthCue's depth measured from the bounding-sphere centre towards the far side
    optical = DepthCue(near=-r, far=-r + 2.0 * r / (1.0 - float(fw)) if fw < 1 else np.inf)

    def segment(sf, sb, l):
        return segment_integral(tf, sf, sb, l, optical)

    return ModelSetup(
        name="depthcue", optical=optical, tf=tf, vertex_program="weiler2002/cellproj_depthcue.vp",
        parameters=params, table="3d", segment=segment, blend=ADD, sort=False, depth_test=False,
        stage=TableStage(modulate=True),        # the standard table, times the weight
        # --path reference: depth from the bounding-sphere centre (as c[40]) and the weight of
        # each segment's entry point (what the interpolated primary colour gives)
        reference_options={"depth_reference": _sphere(bounds)[0],
                           "depth_cue_sampling": "front"},
        left_out=["visibility sort (commutative blending)", "depth buffer (no depth test)",
                  "lighting instructions (no lights)"],
        notes=[f"emission weighted by its entry depth: 1 at the bounding sphere's nearest "
               f"point, {float(fw):g} at its farthest"])


register("depthcue", setup, aliases=("depth_cue", "depth-cue", "depthcueing"))
