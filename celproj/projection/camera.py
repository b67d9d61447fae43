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

__all__ = ["Camera", "look_rotation", "ortho", "parse_size"]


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


def look_rotation(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Rotation (3, 3) taking model coordinates to eye coordinates for a viewer on the sphere
    at the given azimuth (about the model's z axis, from +y towards +x... see below) and
    elevation (above the xy plane).

    Azimuth 0 and elevation 0 look along the model's -y axis with +z up; azimuth turns the
    viewer counter-clockwise about +z, elevation raises it towards +z.
    """
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    # Unit vector from the target towards the viewer, in model coordinates.
    back = np.array([np.sin(az) * np.cos(el), -np.cos(az) * np.cos(el), np.sin(el)])
    up_hint = np.array([0.0, 0.0, 1.0]) if abs(np.cos(el)) > 1e-9 else np.array([np.sin(az), -np.cos(az), 0.0]) * -np.sign(np.sin(el))
    right = np.cross(up_hint, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return np.stack([right, up, back])   # rows: eye x, y, z axes in model coordinates


@dataclass
class Camera:
    """Modelview (4, 4), projection (4, 4) float64 matrices and the viewport (x, y, w, h)."""

    modelview: np.ndarray
    projection: np.ndarray
    viewport: tuple

    @classmethod
    def orbit(cls, bounds, width: int, height: int, azimuth: float = 30.0,
              elevation: float = 20.0, zoom: float = 1.0) -> "Camera":
        """An orthographic view of the box ``bounds`` ((2, 3): min, max corners) that fits its
        bounding sphere into the viewport, scaled by ``zoom``."""
        b = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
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
        return cls(mv, proj, (0, 0, int(width), int(height)))

    @property
    def is_perspective(self) -> bool:
        """Whether the projection is not orthographic (its last row is not ``(0, 0, 0, 1)``)."""
        pr = np.asarray(self.projection, np.float64)
        return not (abs(pr[3, 3] - 1.0) <= 1e-12 and np.all(np.abs(pr[3, :3]) <= 1e-12))

    @property
    def mvp(self) -> np.ndarray:
        return self.projection @ self.modelview

    def towards_viewer(self) -> np.ndarray:
        """Unit vector towards the viewer in model coordinates (the program's c[12]):
        the eye-space +z axis taken back through the modelview's linear part."""
        lin = self.modelview[:3, :3]
        v = np.linalg.solve(lin, np.array([0.0, 0.0, 1.0])) if abs(np.linalg.det(lin)) > 0 else lin[2]
        # For a rotation (times a uniform scale) the inverse-transpose direction equals this
        # up to length; normals transform by the inverse transpose, directions by the inverse.
        return v / np.linalg.norm(v)

    def to_dict(self) -> dict:
        return {"modelview": self.modelview.tolist(), "projection": self.projection.tolist(),
                "viewport": list(self.viewport)}

    @classmethod
    def from_dict(cls, d: dict) -> "Camera":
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
        return cls(mv, pr, vp)

    @classmethod
    def load(cls, path) -> "Camera":
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
        cam = data
        if isinstance(data, dict):
            # a camera, or a --json output: its "camera" (the ray caster's output keeps it
            # under "settings")
            settings = data.get("settings") if isinstance(data.get("settings"), dict) else {}
            cam = data.get("camera") or settings.get("camera") or data
        return cls.from_dict(cam)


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
