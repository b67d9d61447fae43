"""Exact reference renderer: a float64 ray caster through the tetrahedral mesh (``--path reference``).

Every pixel casts one ray (orthographic, or from the eye for a perspective camera) and walks it
cell by cell, as the ray-casting report
(seed 000) describes: in the current cell ``t`` entered through face ``f``, the exit is the
face ``i != f`` with ``n_{t,i} . r > 0`` and the smallest ray parameter
``lambda_i = lambda + (a_{t,i} - n_{t,i} . x) / (n_{t,i} . r)``; the walk continues in the
neighbour ``a_{t,i}`` through its face ``f_{t,i}`` until it leaves the mesh. Each segment's
contribution is evaluated in float64 to a stated accuracy (``tol``) and composited front to
back. Non-convex meshes are re-entered at every boundary crossing: the entry points are the
front-facing boundary triangles that cover the pixel, found with a watertight coverage rule.
See ``docs/reference_renderer.md`` for the algorithm, the accuracy statement and the robustness
rules; the main entry point is :func:`render_reference`.

Image conventions (shared with the emulated renderer): the image is the camera's viewport,
``image[j, i]`` is window pixel ``(vx + i, vy + j)`` (rows bottom to top, like GL's
``ReadPixels``), its ray passes through the window point ``(vx + i + 0.5, vy + j + 0.5)``; the
ray runs from the near to the far clipping plane along ``r = -towards_viewer()`` (model
coordinates, unit length, so ray parameters are lengths in mesh units; a perspective camera's
rays each have their own direction, from the eye through the pixel, :func:`pixel_ray_field`),
and colours are
premultiplied (associated) RGBA as :mod:`celproj.optics.optical` defines them.
"""

from .quadrature import MODEL_CODES, _GW, _GX, gauss_error_constant, quadrature_levels
from .rays import ReferenceSetup, pixel_ray_field, pixel_rays, prepare_mesh
from .segments import _quad
from .render import render_reference

__all__ = ["render_reference", "ReferenceSetup", "prepare_mesh", "pixel_rays", "pixel_ray_field",
           "quadrature_levels",
           "gauss_error_constant", "MODEL_CODES"]
