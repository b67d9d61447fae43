"""Cameras: orthographic for the cell projection (the slides' method is orthographic only),
perspective too for the ray caster (:mod:`celproj.raycast`).

A :class:`Camera` is the GL state a render uses: the modelview and projection matrices and the
viewport, exactly as passed to the emulated context, so a render can be reproduced from its
``--json`` output (``Camera.to_dict`` / ``Camera.from_dict``). A camera file may hold a
perspective projection (a ``--path raycast --perspective`` render's); the renderers that are
orthographic only (the cell projection, the reference) refuse it (:attr:`Camera.is_perspective`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..errors import RenderError

__all__ = ["Camera", "ViewCamera", "look_rotation", "ortho", "frustum", "rotation_about", "load_camera",
           "parse_size"]


def ortho(left, right, bottom, top, near, far) -> np.ndarray:
    """The matrix of glOrtho (GL 1.4 section 2.11.2), float64 (4, 4)."""
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    m[3, 3] = 1.0
    return m


def frustum(left, right, bottom, top, near, far) -> np.ndarray:
    """The matrix of glFrustum (GL 1.4 section 2.11.2), float64 (4, 4)."""
    if not (near > 0 and far > near):
        raise ValueError(f"frustum needs 0 < near < far, got near {near}, far {far}")
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * near / (right - left)
    m[1, 1] = 2.0 * near / (top - bottom)
    m[0, 2] = (right + left) / (right - left)
    m[1, 2] = (top + bottom) / (top - bottom)
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def rotation_about(axis, angle_deg: float) -> np.ndarray:
    """The (3, 3) right-handed rotation by ``angle_deg`` about ``axis`` (any length; Rodrigues'
    formula, the rotation of glRotate and of vtkTransform::RotateWXYZ)."""
    a = np.asarray(axis, np.float64)
    n = float(np.linalg.norm(a))
    if not n > 0:
        raise ValueError("rotation axis must be non-zero")
    x, y, z = a / n
    t = np.radians(angle_deg)
    c, s = np.cos(t), np.sin(t)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) * c + s * k + (1.0 - c) * np.outer((x, y, z), (x, y, z))


def look_rotation(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Rotation (3, 3) taking model coordinates to eye coordinates for a viewer on the sphere
    at the given azimuth and elevation (degrees) about the focal point.

    Azimuth 0 and elevation 0 put the viewer on the model's -y side of the focal point,
    looking along +y, with +z up on the screen and +x to the right. Azimuth turns the viewer
    counter-clockwise about +z seen from above (azimuth 90: the viewer on the +x side, looking
    along -x); elevation raises it towards +z (elevation 90: looking down along -z).

    In VTK's terms (:class:`ViewCamera`): a camera on the -y side of its focal point with
    view-up +z, then ``Azimuth(azimuth)`` and ``Elevation(elevation)``; the rows are the
    rotation part of ``vtkCamera::GetModelViewTransformMatrix()`` (VTK keeps the view-up +z
    and orthogonalizes it in the view transform, as here). Only at elevation +-90 exactly,
    where VTK's view-up would be parallel to the view direction, does this pick the up vector
    itself: the screen's up is then the direction the viewer faced at elevation 0.

    The rows are the eye's x (right), y (up) and z (towards the viewer) axes in model
    coordinates.
    """
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    # Unit vector from the target towards the viewer, in model coordinates.
    back = np.array([np.sin(az) * np.cos(el), -np.cos(az) * np.cos(el), np.sin(el)])
    up_hint = np.array([0.0, 0.0, 1.0]) if abs(np.cos(el)) > 1e-9 else np.array([np.sin(az), -np.cos(az), 0.0]) * -np.sign(np.sin(el))
    right = np.cross(up_hint, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return np.stack([right, up, back])   # rows: eye x, y, z axes in model coordinates


def _vec3(v, what: str) -> np.ndarray:
    try:
        a = np.asarray(v, np.float64).reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f"{what} wants 3 numbers (x, y, z), got {v!r}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {v!r}")
    return a


def _unit(v) -> np.ndarray:
    return v / np.linalg.norm(v)


#: vtkCamera's limits of the view angle (vtkCamera::SetViewAngle clamps to them).
VIEW_ANGLE_RANGE = (1e-8, 179.0)


class ViewCamera:
    """A camera with vtkCamera's parameters and operations, turned into GL matrices by
    :meth:`to_camera`.

    Parameters (vtkCamera's names and defaults)
    ----------
    position, focal_point : (3,) float
        Where the eye is and what it looks at, model coordinates (default (0, 0, 1), origin).
    view_up : (3,) float
        The up direction (default (0, 1, 0)); kept as given (normalized) and orthogonalized
        only in the view transform, as VTK does (:meth:`orthogonalize_view_up` makes it so).
    view_angle : float
        The vertical field of view in degrees (default 30), or the horizontal one with
        ``use_horizontal_view_angle``; perspective projection only, and what :meth:`reset`
        uses to place the eye.
    parallel_scale : float
        Half the viewport's height in model units (default 1); parallel projection only.
    parallel_projection : bool
        Orthographic (True) or perspective (False, VTK's default).
    clipping_range : (near, far) or None
        Distances from the eye along the view direction; None: computed from the bounds given
        to :meth:`to_camera` (:meth:`reset_clipping_range`).
    use_horizontal_view_angle : bool

    The matrices are VTK's: the view transform is ``vtkPerspectiveTransform::SetupCamera``
    (rows: ``right = normalize(view_up x n)``, ``up = n x right``, ``n = normalize(position -
    focal_point)``, then the translation by ``-position``), the projection
    ``vtkCamera::GetProjectionTransformMatrix(aspect, -1, 1)``: glOrtho(+-parallel_scale *
    aspect, +-parallel_scale, near, far) or glFrustum(+-near tan(angle/2) aspect,
    +-near tan(angle/2), near, far) (a window centre of (0, 0), no shear, no stereo). The
    operations change the camera in place and return it (so they chain):
    :meth:`azimuth`, :meth:`elevation`, :meth:`roll`, :meth:`yaw`, :meth:`pitch`,
    :meth:`zoom`, :meth:`dolly`, :meth:`orthogonalize_view_up`, and :meth:`reset` (what
    ``vtkRenderer::ResetCamera(bounds)`` does).
    """

    def __init__(self, position=(0.0, 0.0, 1.0), focal_point=(0.0, 0.0, 0.0),
                 view_up=(0.0, 1.0, 0.0), view_angle: float = 30.0, parallel_scale: float = 1.0,
                 parallel_projection: bool = False, clipping_range=None,
                 use_horizontal_view_angle: bool = False):
        self.position = _vec3(position, "position")
        self.focal_point = _vec3(focal_point, "focal point")
        up = _vec3(view_up, "view up")
        if not np.linalg.norm(up) > 0:
            raise ValueError("view up must be non-zero")
        self.view_up = _unit(up)
        if not np.linalg.norm(self.position - self.focal_point) > 0:
            raise ValueError("position and focal point must differ (they give the view "
                             "direction)")
        va = float(view_angle)
        if not VIEW_ANGLE_RANGE[0] <= va <= VIEW_ANGLE_RANGE[1]:
            raise ValueError(f"view angle must be in (0, 179] degrees, got {view_angle!r}")
        self.view_angle = va
        ps = float(parallel_scale)
        if not (np.isfinite(ps) and ps > 0):
            raise ValueError(f"parallel scale must be positive, got {parallel_scale!r}")
        self.parallel_scale = ps
        self.parallel_projection = bool(parallel_projection)
        self.use_horizontal_view_angle = bool(use_horizontal_view_angle)
        self.clipping_range = None
        if clipping_range is not None:
            self.set_clipping_range(*clipping_range)
        # The up vector the view transform was last computed with, where it is not view_up:
        # vtkCamera::Elevation and ::Pitch compute the transform with the view up rotated
        # along and then put the old view up back without recomputing it, so until the next
        # operation that recomputes it (any that moves the position or focal point or sets the
        # view up) VTK renders with this one. It only matters past the pole (the right axis
        # keeps its sign where the old view up would flip it).
        self._transform_up = None

    # ------------------------------------------------------------------ derived values
    @property
    def distance(self) -> float:
        """From the position to the focal point."""
        return float(np.linalg.norm(self.focal_point - self.position))

    @property
    def direction_of_projection(self) -> np.ndarray:
        """Unit vector from the position towards the focal point."""
        return _unit(self.focal_point - self.position)

    @property
    def view_plane_normal(self) -> np.ndarray:
        """Unit vector from the focal point towards the position (the eye's +z)."""
        return -self.direction_of_projection

    def view_rotation(self) -> np.ndarray:
        """(3, 3): rows right, orthogonalized up, view-plane normal (model coordinates)."""
        n = self.view_plane_normal
        up = self.view_up if self._transform_up is None else self._transform_up
        right = np.cross(up, n)
        norm = float(np.linalg.norm(right))
        if not norm > 1e-12:
            raise ValueError("view up is parallel to the view direction: no up on the screen "
                             "(choose another view up)")
        right /= norm
        return np.stack([right, np.cross(n, right), n])

    def view_matrix(self) -> np.ndarray:
        """The modelview (4, 4): ``vtkCamera::GetModelViewTransformMatrix()``."""
        r = self.view_rotation()
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = -r @ self.position
        return m

    def projection_matrix(self, aspect: float, clipping_range=None) -> np.ndarray:
        """``vtkCamera::GetProjectionTransformMatrix(aspect, -1, 1)`` (4, 4)."""
        near, far = clipping_range if clipping_range is not None else self.clipping_range
        aspect = float(aspect)
        if self.parallel_projection:
            h = self.parallel_scale
            return ortho(-h * aspect, h * aspect, -h, h, near, far)
        t = np.tan(np.radians(self.view_angle) / 2.0) * near
        if self.use_horizontal_view_angle:
            w, h = t, t / aspect
        else:
            w, h = t * aspect, t
        return frustum(-w, w, -h, h, near, far)

    # ------------------------------------------------------------------ setters
    def set_clipping_range(self, near: float, far: float) -> "ViewCamera":
        near, far = float(near), float(far)
        if not (np.isfinite(near) and np.isfinite(far) and far > near):
            raise ValueError(f"clipping range wants near < far, got ({near}, {far})")
        if not self.parallel_projection and not near > 0:
            raise ValueError(f"a perspective clipping range needs near > 0, got {near}")
        self.clipping_range = (near, far)
        return self

    def _set_position(self, p) -> None:
        p = np.asarray(p, np.float64)
        if not np.linalg.norm(p - self.focal_point) > 0:
            raise ValueError("position and focal point must differ")
        self.position = p
        self._transform_up = None

    # ------------------------------------------------------------------ operations (VTK's)
    def azimuth(self, angle: float) -> "ViewCamera":
        """Rotate the position about the view up through the focal point (vtkCamera::Azimuth)."""
        r = rotation_about(self.view_up, angle)
        self._set_position(self.focal_point + r @ (self.position - self.focal_point))
        return self

    def elevation(self, angle: float) -> "ViewCamera":
        """Rotate the position about the negated right axis through the focal point; the view
        up stays as it was (vtkCamera::Elevation)."""
        axis = -self.view_rotation()[0]
        r = rotation_about(axis, angle)
        self._set_position(self.focal_point + r @ (self.position - self.focal_point))
        self._transform_up = _unit(r @ self.view_up)
        return self

    def roll(self, angle: float) -> "ViewCamera":
        """Rotate the view up about the direction of projection (vtkCamera::Roll)."""
        self.view_up = _unit(rotation_about(self.direction_of_projection, angle) @ self.view_up)
        self._transform_up = None
        return self

    def yaw(self, angle: float) -> "ViewCamera":
        """Rotate the focal point about the view up through the position (vtkCamera::Yaw)."""
        r = rotation_about(self.view_up, angle)
        self.focal_point = self.position + r @ (self.focal_point - self.position)
        self._transform_up = None
        return self

    def pitch(self, angle: float) -> "ViewCamera":
        """Rotate the focal point about the right axis through the position; the view up stays
        (vtkCamera::Pitch)."""
        r = rotation_about(self.view_rotation()[0], angle)
        self.focal_point = self.position + r @ (self.focal_point - self.position)
        self._transform_up = _unit(r @ self.view_up)
        return self

    def zoom(self, factor: float) -> "ViewCamera":
        """Divide the parallel scale (parallel projection) or the view angle (perspective) by
        ``factor`` (vtkCamera::Zoom; the view angle is clamped to VTK's (1e-8, 179])."""
        f = float(factor)
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"zoom wants a positive factor, got {factor!r}")
        if self.parallel_projection:
            self.parallel_scale /= f
        else:
            self.view_angle = min(max(self.view_angle / f, VIEW_ANGLE_RANGE[0]),
                                  VIEW_ANGLE_RANGE[1])
        return self

    def dolly(self, factor: float) -> "ViewCamera":
        """Move the position towards the focal point, dividing the distance by ``factor``
        (vtkCamera::Dolly; VTK ignores a factor <= 0, this refuses it)."""
        f = float(factor)
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"dolly wants a positive factor, got {factor!r}")
        self._set_position(self.focal_point - self.direction_of_projection * (self.distance / f))
        return self

    def orthogonalize_view_up(self) -> "ViewCamera":
        """The view up made perpendicular to the view direction (vtkCamera::OrthogonalizeViewUp)."""
        self.view_up = self.view_rotation()[1]
        self._transform_up = None
        return self

    # ------------------------------------------------------------------ fitting to the data
    @staticmethod
    def _bounds6(bounds) -> np.ndarray:
        from ..mesh.tetmesh import as_vtk_bounds
        return as_vtk_bounds(bounds)

    def reset(self, bounds, aspect: float = 1.0) -> "ViewCamera":
        """What ``vtkRenderer::ResetCamera(bounds)`` does: keep the view direction, move the
        focal point to the centre of ``bounds`` and the position back so that the bounding
        sphere fits the view angle (vertical for a window at least as wide as high, horizontal
        otherwise), set the parallel scale to the sphere's radius (divided by ``aspect`` when
        the window is higher than wide) and the clipping range to the bounds.

        ``bounds`` is VTK's (xmin, xmax, ymin, ymax, zmin, zmax) or the (2, 3) corners.
        """
        b = self._bounds6(bounds)
        centre = 0.5 * (b[0::2] + b[1::2])
        w2 = float(np.sum((b[1::2] - b[0::2]) ** 2))
        radius = 0.5 * np.sqrt(w2 if w2 > 0 else 1.0)
        angle = np.radians(self.view_angle)
        scale = radius
        aspect = float(aspect)
        if aspect >= 1.0:
            if self.use_horizontal_view_angle:
                angle = 2.0 * np.arctan(np.tan(angle / 2.0) / aspect)
        else:
            if not self.use_horizontal_view_angle:
                angle = 2.0 * np.arctan(np.tan(angle / 2.0) * aspect)
            scale = scale / aspect
        dist = radius / np.sin(angle / 2.0)
        n = self.view_plane_normal
        if abs(float(self.view_up @ n)) > 0.999:
            # VTK's own fallback (with a warning): a view up that is not parallel
            u = self.view_up
            self.view_up = _unit(np.array([-u[2], u[0], u[1]]))
            import warnings
            warnings.warn(f"resetting the view up to {tuple(round(float(x), 6) for x in self.view_up)}: "
                          f"it was parallel to the view direction (as vtkRenderer::ResetCamera "
                          f"does)", UserWarning, stacklevel=2)
        self.focal_point = centre
        self.position = centre + dist * n
        self._transform_up = None
        self.parallel_scale = float(scale)
        self.reset_clipping_range(b)
        return self

    def reset_clipping_range(self, bounds, expansion: float = 0.5,
                             near_tolerance: float = 0.01) -> "ViewCamera":
        """The clipping range of ``vtkRenderer::ResetCameraClippingRange(bounds)``: the nearest
        and farthest corner of the box along the view direction, at least a minimum gap
        apart, near not behind the eye, widened by ``expansion`` of the depth on either side
        (VTK's ClippingRangeExpansion, default 0.5), and near at least ``near_tolerance``
        of far (VTK's NearClippingPlaneTolerance without a render window: 0.01)."""
        b = self._bounds6(bounds)
        d = -self.view_plane_normal
        corners = np.array([[x, y, z] for z in b[4:6] for y in b[2:4] for x in b[0:2]])
        depth = (corners - self.position) @ d
        lo, hi = float(depth.min()), max(float(depth.max()), 1e-18)
        if self.parallel_projection:
            gap = 0.1 * self.parallel_scale
        else:
            gap = 0.2 * np.tan(np.radians(self.view_angle) / 2.0) * hi
        if hi - lo < gap:
            extra = gap - hi + lo
            hi += extra / 2.0
            lo -= extra / 2.0
        lo = max(lo, 0.0)
        lo = 0.99 * lo - (hi - lo) * expansion
        hi = 1.01 * hi + (hi - lo) * expansion
        if lo >= hi:
            lo = 0.01 * hi
        lo = max(lo, near_tolerance * hi)
        self.clipping_range = (lo, hi)
        return self

    # ------------------------------------------------------------------ GL matrices
    def to_camera(self, width: int, height: int, bounds=None) -> "Camera":
        """The GL state of this camera for a ``width`` x ``height`` window: a :class:`Camera`
        whose :attr:`Camera.view` is a copy of this one (the clipping range computed from
        ``bounds`` when none is set)."""
        cam = self.copy()
        if cam.clipping_range is None:
            if bounds is None:
                raise ValueError("the camera has no clipping range: give the bounds to fit it")
            cam.reset_clipping_range(bounds)
        aspect = int(width) / float(int(height))
        return Camera(cam.view_matrix(), cam.projection_matrix(aspect),
                      (0, 0, int(width), int(height)), cam)

    def copy(self) -> "ViewCamera":
        c = ViewCamera(self.position, self.focal_point, self.view_up, self.view_angle,
                       self.parallel_scale, self.parallel_projection, self.clipping_range,
                       self.use_horizontal_view_angle)
        c._transform_up = None if self._transform_up is None else self._transform_up.copy()
        return c

    def to_dict(self) -> dict:
        """ParaView's state names (CameraPosition, ...) in snake case."""
        d = {"position": self.position.tolist(), "focal_point": self.focal_point.tolist(),
             "view_up": self.view_up.tolist(), "view_angle": self.view_angle,
             "parallel_scale": self.parallel_scale,
             "parallel_projection": self.parallel_projection,
             "use_horizontal_view_angle": self.use_horizontal_view_angle}
        if self.clipping_range is not None:
            d["clipping_range"] = list(self.clipping_range)
        if self._transform_up is not None:
            d["transform_view_up"] = self._transform_up.tolist()
        return d

    #: to_dict's keys, and the ParaView state file's names for them (``CameraPosition``...).
    KEYS = ("position", "focal_point", "view_up", "view_angle", "parallel_scale",
            "parallel_projection", "use_horizontal_view_angle", "clipping_range",
            "transform_view_up")
    PARAVIEW_KEYS = {"CameraPosition": "position", "CameraFocalPoint": "focal_point",
                     "CameraViewUp": "view_up", "CameraViewAngle": "view_angle",
                     "CameraParallelScale": "parallel_scale",
                     "CameraParallelProjection": "parallel_projection"}

    @classmethod
    def from_dict(cls, d: dict) -> "ViewCamera":
        """From :meth:`to_dict`'s keys or ParaView's (``CameraPosition``, ``CameraFocalPoint``,
        ``CameraViewUp``, ``CameraViewAngle``, ``CameraParallelScale``,
        ``CameraParallelProjection``); unknown keys are an error."""
        if not isinstance(d, dict):
            raise ValueError(f"a camera wants an object of {', '.join(cls.KEYS)}")
        kw = {}
        for k, v in d.items():
            key = cls.PARAVIEW_KEYS.get(k, k)
            if key not in cls.KEYS:
                raise ValueError(f"unknown camera key {k!r}; keys: {', '.join(cls.KEYS)} "
                                 f"(or ParaView's {', '.join(cls.PARAVIEW_KEYS)})")
            kw[key] = v
        t_up = kw.pop("transform_view_up", None)
        cam = cls(**kw)
        if t_up is not None:
            cam._transform_up = _unit(_vec3(t_up, "transform view up"))
        return cam

    @classmethod
    def build(cls, bounds, aspect: float = 1.0, *, position=None, focal_point=None,
              view_up=None, view_angle=None, parallel_scale=None, projection=None,
              azimuth: float = 0.0, elevation: float = 0.0, roll: float = 0.0,
              dolly: float = 1.0, zoom: float = 1.0, base: "ViewCamera | None" = None
              ) -> "ViewCamera":
        """The camera of ``celproj render``'s VTK options, for data with ``bounds`` in a
        window of ``aspect`` = width / height.

        Starting from ``base`` (a camera file's) or VTK's default camera (position (0, 0, 1),
        focal point at the origin, view up (0, 1, 0), view angle 30), the given ``position``,
        ``focal_point``, ``view_up``, ``view_angle``, ``parallel_scale`` and ``projection``
        ("parallel" or "perspective"; None: ``base``'s, else parallel, unlike VTK, since the
        cell-projection paths are parallel only) are set. Without a position (and without ``base``) the
        camera is reset to the bounds as ``vtkRenderer::ResetCamera`` does, keeping its view
        direction (VTK's default: looking down -z, with a focal point given: from +z of it);
        with a position but no focal point the focal point is the centre of the bounds; with
        neither a parallel scale nor ``base`` the parallel scale is ResetCamera's (the bounding
        sphere's radius). Then the relative operations, in this order: ``Azimuth(azimuth)``,
        ``Elevation(elevation)``, ``Roll(roll)``, ``Dolly(dolly)``, ``Zoom(zoom)``; the
        clipping range is fitted to the bounds at the end (as ``ResetCameraClippingRange``).
        """
        from ..mesh.tetmesh import as_corner_bounds
        c = as_corner_bounds(bounds)
        centre = c.mean(axis=0)
        cam = base.copy() if base is not None else cls()
        if projection not in ("parallel", "perspective", None):
            raise ValueError(f"projection must be 'parallel' or 'perspective', got {projection!r}")
        if projection is not None:
            cam.parallel_projection = projection == "parallel"
        elif base is None:
            cam.parallel_projection = True
        if view_angle is not None:
            va = float(view_angle)
            if not VIEW_ANGLE_RANGE[0] <= va <= VIEW_ANGLE_RANGE[1]:
                raise ValueError(f"view angle must be in (0, 179] degrees, got {view_angle!r}")
            cam.view_angle = va
        if view_up is not None:
            up = _vec3(view_up, "view up")
            if not np.linalg.norm(up) > 0:
                raise ValueError("view up must be non-zero")
            cam.view_up = _unit(up)
        if focal_point is not None:
            cam.focal_point = _vec3(focal_point, "focal point")
        if position is not None:
            p = _vec3(position, "position")
            if focal_point is None and base is None:
                cam.focal_point = centre
            if not np.linalg.norm(p - cam.focal_point) > 0:
                raise ValueError("position and focal point must differ")
            cam.position = p
        elif base is None:
            if focal_point is not None:
                cam.position = cam.focal_point + np.array([0.0, 0.0, 1.0])
            cam.reset(c, aspect)
        cam._transform_up = None
        if parallel_scale is not None:
            ps = float(parallel_scale)
            if not (np.isfinite(ps) and ps > 0):
                raise ValueError(f"parallel scale must be positive, got {parallel_scale!r}")
            cam.parallel_scale = ps
        elif position is not None and base is None:
            r = 0.5 * float(np.linalg.norm(c[1] - c[0])) or 0.5
            cam.parallel_scale = r if aspect >= 1.0 else r / float(aspect)
        cam.view_rotation()      # a view up along the view direction: say so now
        if azimuth:
            cam.azimuth(azimuth)
        if elevation:
            cam.elevation(elevation)
        if roll:
            cam.roll(roll)
        if dolly != 1.0:
            cam.dolly(dolly)
        if zoom != 1.0:
            cam.zoom(zoom)
        cam.reset_clipping_range(c)
        return cam

    def __repr__(self) -> str:
        f = lambda v: "(" + ", ".join(f"{x:g}" for x in v) + ")"  # noqa: E731
        proj = (f"parallel_scale={self.parallel_scale:g}" if self.parallel_projection else
                f"view_angle={self.view_angle:g}")
        return (f"ViewCamera(position={f(self.position)}, focal_point={f(self.focal_point)}, "
                f"view_up={f(self.view_up)}, {proj})")


@dataclass
class Camera:
    """Modelview (4, 4), projection (4, 4) float64 matrices and the viewport (x, y, w, h);
    ``view`` is the :class:`ViewCamera` (VTK's parameters) the matrices came from, if any."""

    modelview: np.ndarray
    projection: np.ndarray
    viewport: tuple
    view: "ViewCamera | None" = None

    @classmethod
    def orbit(cls, bounds, width: int, height: int, azimuth: float = 30.0,
              elevation: float = 20.0, zoom: float = 1.0) -> "Camera":
        """An orthographic view of the box ``bounds`` that fits its bounding sphere into the
        viewport, scaled by ``zoom`` (``--view AZIMUTH,ELEVATION --zoom F``).

        ``bounds``: the (2, 3) min, max corners or VTK's (xmin, xmax, ymin, ymax, zmin, zmax).

        In VTK's terms this is a parallel-projection camera looking at the centre of the box
        from its -y side with view-up +z, then ``ResetCamera(bounds)`` (the parallel scale
        is the bounding sphere's radius, divided by the aspect when the window is higher than
        wide), ``Azimuth(azimuth)``, ``Elevation(elevation)`` and ``Zoom(zoom)``; the eye sits
        at twice the radius from the centre and the clipping range is (0.5, 3.5) radii (VTK's
        own distance and clipping range differ, which changes nothing in a parallel view of
        the box). :attr:`Camera.view` holds that :class:`ViewCamera`.
        """
        from ..mesh.tetmesh import as_corner_bounds
        b = as_corner_bounds(bounds)
        centre = b.mean(axis=0)
        radius = 0.5 * float(np.linalg.norm(b[1] - b[0])) or 1.0
        rot = look_rotation(azimuth, elevation)
        mv = np.eye(4)
        mv[:3, :3] = rot
        mv[:3, 3] = -rot @ centre - np.array([0.0, 0.0, 2.0 * radius])
        half = radius / float(zoom)
        aspect = width / float(height)
        hx, hy = (half * aspect, half) if aspect >= 1 else (half, half / aspect)
        proj = ortho(-hx, hx, -hy, hy, radius * 0.5, radius * 3.5)
        # The same view in VTK's terms (the matrices above, up to rounding): see look_rotation.
        up_hint = rot[1] if abs(np.cos(np.radians(elevation))) <= 1e-9 else (0.0, 0.0, 1.0)
        view = ViewCamera(centre + 2.0 * radius * rot[2], centre, up_hint,
                          parallel_scale=hy, parallel_projection=True,
                          clipping_range=(radius * 0.5, radius * 3.5))
        return cls(mv, proj, (0, 0, int(width), int(height)), view)

    @property
    def is_perspective(self) -> bool:
        """Whether the projection is not orthographic (its last row is not ``(0, 0, 0, 1)``)."""
        pr = np.asarray(self.projection, np.float64)
        return not (abs(pr[3, 3] - 1.0) <= 1e-12 and np.all(np.abs(pr[3, :3]) <= 1e-12))

    @property
    def mvp(self) -> np.ndarray:
        return self.projection @ self.modelview

    def eye_point(self) -> np.ndarray:
        """The eye in model coordinates: the modelview's inverse applied to the eye-space
        origin (a perspective camera's centre of projection)."""
        e = np.linalg.solve(np.asarray(self.modelview, np.float64), [0.0, 0.0, 0.0, 1.0])
        return e[:3] / e[3]

    def towards_viewer(self) -> np.ndarray:
        """Unit vector towards the viewer in model coordinates (the program's c[12]):
        the eye-space +z axis taken back through the modelview's linear part."""
        lin = self.modelview[:3, :3]
        v = np.linalg.solve(lin, np.array([0.0, 0.0, 1.0])) if abs(np.linalg.det(lin)) > 0 else lin[2]
        # For a rotation (times a uniform scale) the inverse-transpose direction equals this
        # up to length; normals transform by the inverse transpose, directions by the inverse.
        return v / np.linalg.norm(v)

    def to_dict(self) -> dict:
        """The matrices and viewport (what the render used) and, when the camera came from
        VTK's parameters, those under ``"view"`` (:meth:`ViewCamera.to_dict`)."""
        d = {"modelview": self.modelview.tolist(), "projection": self.projection.tolist(),
             "viewport": list(self.viewport)}
        if self.view is not None:
            d["view"] = self.view.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Camera":
        """From :meth:`to_dict`'s form. The matrices are what a render uses; a ``"view"``
        alongside them is kept as :attr:`view`. (A camera given by VTK's parameters only is
        read by :func:`load_camera`, which returns a :class:`ViewCamera`.)"""
        if not isinstance(d, dict):
            raise ValueError("a camera wants an object with 'modelview', 'projection' and "
                             "'viewport'")
        view = None
        if d.get("view") is not None:
            view = ViewCamera.from_dict(d["view"])
        try:
            mv = np.asarray(d["modelview"], dtype=np.float64)
            pr = np.asarray(d["projection"], dtype=np.float64)
            vp = tuple(int(v) for v in d["viewport"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"camera needs 'modelview' and 'projection' (4x4) and 'viewport' "
                             f"(x, y, w, h): {exc}") from None
        if mv.shape != (4, 4) or pr.shape != (4, 4) or len(vp) != 4:
            raise ValueError("camera needs 4x4 'modelview' and 'projection' and a 4-element 'viewport'")
        if not (np.all(np.isfinite(mv)) and np.all(np.isfinite(pr))):
            raise ValueError("camera matrices must be finite")
        if not np.any(pr[3]) or abs(np.linalg.det(pr)) == 0.0:
            raise ValueError("camera projection must be invertible")
        if vp[2] <= 0 or vp[3] <= 0:
            raise ValueError(f"camera viewport must have positive width and height, got {vp}")
        return cls(mv, pr, vp, view)

    @classmethod
    def load(cls, path) -> "Camera":
        """The matrices of a camera file or a ``--json`` output (see :func:`load_camera` for
        files that give VTK's parameters only)."""
        cam = load_camera(path)
        if isinstance(cam, ViewCamera):
            raise ValueError(f"{path}: the camera gives VTK's parameters, not matrices: "
                             f"render with it (the window and the mesh's bounds complete it)")
        return cam

    def with_size(self, width: int, height: int) -> "Camera":
        """The same camera for a ``width`` x ``height`` window: from its :attr:`view` when it
        has one (the projection follows the new aspect, as VTK's does), else the same
        matrices with the new viewport."""
        if self.view is not None:
            return self.view.to_camera(width, height)
        return Camera(self.modelview, self.projection, (0, 0, int(width), int(height)))


def load_camera(path_or_dict):
    """A :class:`Camera` or a :class:`ViewCamera` from a JSON file (or its parsed object).

    Accepted forms: ``{"modelview", "projection", "viewport"[, "view"]}`` (:meth:`Camera.to_dict`;
    the matrices are used), a ``--json`` output (its ``"camera"``, or ``settings.camera``), or
    VTK's parameters alone: ``{"view": {...}}`` or the keys of :meth:`ViewCamera.to_dict`
    / ParaView's ``CameraPosition``, ``CameraFocalPoint``, ``CameraViewUp``,
    ``CameraViewAngle``, ``CameraParallelScale``, ``CameraParallelProjection`` at the top
    level (a :class:`ViewCamera`: the render's window size and the mesh's bounds complete it).
    """
    if isinstance(path_or_dict, dict):
        data = path_or_dict
    else:
        with open(path_or_dict, encoding="utf-8") as fh:
            data = json.load(fh)
    cam = data
    if isinstance(data, dict):
        # a camera, or a --json output: its "camera" (the ray caster's output keeps it
        # under "settings")
        settings = data.get("settings") if isinstance(data.get("settings"), dict) else {}
        cam = data.get("camera") or settings.get("camera") or data
    if isinstance(cam, dict) and "modelview" not in cam and "projection" not in cam:
        if isinstance(cam.get("view"), dict) and set(cam) <= {"view", "viewport"}:
            return ViewCamera.from_dict(cam["view"])
        if any(k in cam for k in ViewCamera.KEYS + tuple(ViewCamera.PARAVIEW_KEYS)):
            return ViewCamera.from_dict(cam)
    return Camera.from_dict(cam)


def parse_size(size) -> tuple:
    """``"WxH"`` or ``(w, h)`` -> ``(w, h)`` ints in 1..8192; a :class:`~celproj.errors.RenderError`
    otherwise."""
    try:
        if isinstance(size, str):
            w, h = (int(v) for v in size.lower().split("x"))
        else:
            w, h = (int(v) for v in size)
    except (ValueError, TypeError):
        raise RenderError(f"size wants WxH (e.g. 512x512), got {size!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise RenderError(f"size must be between 1x1 and 8192x8192, got {w}x{h}")
    return w, h
