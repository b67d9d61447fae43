"""What every renderer returns: :class:`RenderResult` (the image and the ``--json`` statistics).

The cell projection (:mod:`celproj.projection.renderer`), the exact reference
(:mod:`celproj.reference`, through the renderer's ``path="reference"``) and the ray caster
(:mod:`celproj.raycast`) all return one.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .projection.camera import Camera

__all__ = ["RenderResult"]


@dataclass
class RenderResult:
    """An image and how it was made.

    Attributes
    ----------
    pixels : float32 (H, W, 4)
        The framebuffer, GL order (row 0 is the bottom row).
    stats : dict
        Settings (including the camera matrices and viewport), counts, phase times, what was
        left out: the ``--json`` object.
    camera : Camera
    """

    pixels: np.ndarray
    stats: dict
    camera: Camera
    color_format: str = "rgba8"

    @property
    def image(self) -> np.ndarray:
        """float32 (H, W, 4), row 0 the top row (for display and files)."""
        return self.pixels[::-1]

    def rgb_over(self, background=(0.0, 0.0, 0.0)) -> np.ndarray:
        """float32 (H, W, 3), top row first: the associated colour composited over
        ``background`` (``C + (1 - alpha) background``)."""
        img = self.image
        bg = np.asarray(background, np.float32)
        return np.clip(img[..., :3] + (1.0 - img[..., 3:4]) * bg, 0, 1).astype(np.float32)

    def display_image(self) -> np.ndarray:
        """What a viewer should see, top row first, (H, W, 3) float32: over black for the
        additive models, the colour buffer as it is for absorption (cleared to white)."""
        if self.stats.get("settings", {}).get("model") == "absorption":
            return self.image[..., :3].copy()
        return self.rgb_over()

    def save(self, path, attributes: dict | None = None, *, background=None,
             transparent: bool = False) -> None:
        """Write the image, atomically (an existing file is replaced only by a complete one),
        in the format of the extension: any OpenImageIO writes (:mod:`celproj.output`).

        ``.png`` (8-bit RGB of :meth:`display_image`) and ``.exr`` (float RGBA of the
        framebuffer, associated alpha) by default; ``background`` (R, G, B) composites over
        that colour instead of black (for the absorption model: the light behind, default
        white); ``transparent`` writes RGBA (the colour with its coverage as alpha) where the
        format has alpha (PNG, TIFF, EXR, ...).
        """
        from gpuemu.imageio import write_image

        from .output import parse_colour, write_result

        ext = Path(path).suffix.lower()
        attrs = {"celproj:settings": _short_settings(self.stats)}
        attrs.update(attributes or {})
        if background is not None:
            background = parse_colour(background)
        if background is None and not transparent and ext == ".png":
            write_image(path, self.display_image(), attrs)
        elif background is None and not transparent and ext == ".exr":
            write_image(path, self.image, attrs, pixel_type="float")
        else:
            write_result(self, path, attrs, background=background, transparent=transparent)

    def _repr_png_(self) -> bytes:
        import os
        import tempfile

        fd, tmp = tempfile.mkstemp(suffix=".png")
        os.close(fd)
        try:
            self.save(tmp)
            with open(tmp, "rb") as fh:
                return fh.read()
        finally:
            os.unlink(tmp)

    def __repr__(self) -> str:
        s = self.stats.get("settings", {})
        c = self.stats.get("counts", {})
        return (f"<RenderResult {s.get('size')} path={s.get('path')} model={s.get('model')} "
                f"cells={c.get('cells')} fragments={c.get('fragments')} "
                f"{self.stats.get('times', {}).get('total', 0):.2f}s>")


def _short_settings(stats) -> str:
    s = stats.get("settings", {})
    keep = ("mesh", "path", "model", "tf", "size", "view", "zoom", "table_size", "iso")
    return ", ".join(f"{k}={s[k]}" for k in keep if k in s)
