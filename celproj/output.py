"""Writing a render's image in every format OpenImageIO writes, chosen by the extension, over a
background colour or with its coverage as alpha (``--background``, ``--transparent``).

What a file holds:

* ``.exr``: the framebuffer as it is, float RGBA with associated alpha (the default; with a
  background: float RGB composited over it);
* formats that keep floats (``.hdr``, ``.pfm``, ``.fits``): float RGB composited over the
  background; ``.tif``: 8-bit like PNG;
* 8-bit formats (``.png``, ``.tif``, ``.jpg``, ``.bmp``, ``.tga``, ``.webp``, ...): RGB composited
  over the background (default black), rounded to nearest k/255;
* ``transparent``: RGBA, the colour with its alpha (associated in EXR and TIFF; PNG and the
  other 8-bit formats store straight alpha, OpenImageIO dividing the colour by alpha on
  writing). Only for the models whose alpha is the coverage of what was drawn (emission-
  absorption, isosurfaces); formats without alpha (JPEG, BMP, HDR) refuse it.

The absorption model's colour buffer is a transmittance per channel (cleared to white): its
picture is that transmittance times the background (default white), and it has no single alpha.

Writes are atomic: the image goes to a temporary file in the destination's folder, then
replaces the destination (an existing file is replaced only by a complete image).
"""
from __future__ import annotations

import functools
import os
import re
import tempfile

import numpy as np

from .errors import RenderError

__all__ = ["output_formats", "check_output", "composite", "write_result",
           "parse_colour", "write_legend", "ALPHA_MODELS"]

#: Models whose alpha is the coverage of what was drawn (over-compositing is meaningful).
ALPHA_MODELS = ("ea", "emission_absorption", "iso", "isosurface")
#: Extensions written as floats (the rest 8-bit).
_FLOAT_EXTS = {".exr", ".sxr", ".mxr", ".hdr", ".rgbe", ".pfm", ".fits"}
#: OpenImageIO formats that are no image files.
_NOT_FILES = {"null", "term"}


def _oiio():
    import OpenImageIO as oiio
    return oiio


@functools.lru_cache(maxsize=1)
def output_formats() -> dict:
    """Extension (with the dot) -> OpenImageIO format name, for every format it can write."""
    oiio = _oiio()
    out = {}
    for item in oiio.get_string_attribute("extension_list").split(";"):
        fmt, _, exts = item.partition(":")
        if fmt in _NOT_FILES:
            continue
        for e in exts.split(","):
            if e:
                out["." + e.lower()] = fmt
    writable = {}
    for ext, fmt in out.items():
        o = oiio.ImageOutput.create("x" + ext)
        if o is not None:
            writable[ext] = fmt
        else:
            oiio.geterror()          # a reader-only format: clear OpenImageIO's message
    return writable


def _supports_alpha(ext: str) -> bool:
    oiio = _oiio()
    o = oiio.ImageOutput.create("x" + ext)
    if o is None:
        oiio.geterror()
        return False
    return bool(o.supports("alpha"))


def check_output(path, transparent: bool = False) -> str:
    """The lower-case extension of ``path`` if OpenImageIO writes it (and, with
    ``transparent``, keeps an alpha channel in it); a RenderError naming the formats otherwise."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    fmts = output_formats()
    if ext not in fmts:
        raise RenderError(f"cannot write {os.fspath(path)!r}: no image format for "
                          f"{ext or 'a name without extension'}; OpenImageIO writes "
                          f"{', '.join(sorted(fmts))}")
    if transparent and not _supports_alpha(ext):
        raise RenderError(f"--transparent: {fmts[ext]} files ({ext}) have no alpha channel; "
                          f"use .png, .tif or .exr")
    return ext


def parse_colour(text) -> tuple:
    """``"R,G,B"`` in [0, 1], ``"#rrggbb"``, or a matplotlib colour name -> (r, g, b) floats."""
    if isinstance(text, (tuple, list, np.ndarray)):
        vals = [float(v) for v in text]
    else:
        t = str(text).strip()
        vals = None
        if re.fullmatch(r"#?[0-9a-fA-F]{6}", t):
            h = t.lstrip("#")
            vals = [int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4)]
        elif "," in t:
            try:
                vals = [float(v) for v in t.split(",")]
            except ValueError:
                vals = None
        else:
            try:
                from matplotlib.colors import to_rgb
                vals = list(to_rgb(t))
            except (ImportError, ValueError):
                vals = None
        if vals is None:
            raise RenderError(f"a colour is R,G,B in [0, 1], #rrggbb or a colour name, got "
                              f"{text!r}")
    if len(vals) != 3 or not all(np.isfinite(vals)) or min(vals) < 0 or max(vals) > 1:
        raise RenderError(f"a colour is three numbers in [0, 1], got {text!r}")
    return tuple(float(v) for v in vals)


def composite(result, background=None, transparent: bool = False) -> np.ndarray:
    """The picture of ``result`` (top row first), float32: RGB over ``background`` (default
    black; white for the absorption model), or RGBA with associated alpha (``transparent``)."""
    model = result.stats.get("settings", {}).get("model")
    img = result.image
    if model == "absorption":
        if transparent:
            raise RenderError("--transparent: the absorption model's picture is a "
                              "transmittance per channel, with no single alpha; give a "
                              "--background instead")
        bg = np.asarray(background if background is not None else (1.0, 1.0, 1.0), np.float32)
        return np.clip(img[..., :3] * bg, 0, 1).astype(np.float32)
    if transparent:
        if model not in ALPHA_MODELS:
            raise RenderError(f"--transparent: the {model!r} model's alpha is no coverage "
                              f"(only {', '.join(ALPHA_MODELS[::2])} have one); give a "
                              f"--background instead")
        return np.ascontiguousarray(img, np.float32)
    bg = np.asarray(background if background is not None else (0.0, 0.0, 0.0), np.float32)
    return np.clip(img[..., :3] + (1.0 - img[..., 3:4]) * bg, 0, 1).astype(np.float32)


def write_result(result, path, attributes: dict | None = None, *, background=None,
                 transparent: bool = False) -> None:
    """Write ``result`` to ``path`` in the format of its extension (module docstring)."""
    oiio = _oiio()
    path = os.fspath(path)
    ext = check_output(path, transparent)
    if ext == ".exr" and background is None and not transparent:
        pixels = np.ascontiguousarray(result.image, np.float32)
    else:
        pixels = composite(result, background, transparent)
    floats = ext in _FLOAT_EXTS
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.FLOAT if floats else oiio.UINT8)
    spec.attribute("Software", "celproj")
    spec.attribute("oiio:ColorSpace", "sRGB")
    # the colour is associated with alpha: the writers of straight-alpha formats (PNG)
    # divide it out, the others (EXR, TIFF) store it as it is
    spec.attribute("oiio:UnassociatedAlpha", 0)
    for k, v in (attributes or {}).items():
        spec.attribute(str(k), str(v))
    if not floats:
        pixels = np.floor(np.clip(pixels, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OSError(f"cannot write {path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=ext,
                               dir=folder)
    os.close(fd)
    try:
        out = oiio.ImageOutput.create(path)
        if out is None or not out.open(tmp, spec):
            raise OSError(f"cannot write {path}: "
                          f"{(out.geterror() if out is not None else '') or oiio.geterror()}")
        ok = out.write_image(pixels)
        err = out.geterror()
        if not out.close() or not ok:
            raise OSError(f"cannot write {path}: {err or oiio.geterror()}")
        try:
            mode = os.stat(path).st_mode & 0o7777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_legend(tf, path, *, label: str = "scalar", unit_distance: float | None = None,
                 height_px: int = 400) -> None:
    """A colour legend of ``tf`` as its own image (matplotlib: PNG, PDF, SVG, ... by the
    extension): the colour bar over the transfer function's scalar range, labelled, and beside
    it the opacity that one ``unit_distance`` of each scalar has, ``1 - exp(-tau u)`` (default
    u: one mesh unit), which is what VTK's opacity function shows for its unit distance."""
    from matplotlib.figure import Figure        # no pyplot: no backend is switched

    lo, hi = tf.domain
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    u = 1.0 if unit_distance is None else float(unit_distance)
    s = np.linspace(lo, hi, 256)
    dpi = 100
    fig = Figure(figsize=(2.6, height_px / dpi), dpi=dpi)
    ax = fig.add_axes((0.12, 0.05, 0.18, 0.9))
    ax.imshow(tf.color(s)[::-1, None, :].repeat(8, axis=1), aspect="auto",
              extent=(0, 1, lo, hi), interpolation="nearest")
    ax.set_xticks([])
    ax.set_ylabel(label)
    ax2 = fig.add_axes((0.55, 0.05, 0.4, 0.9), sharey=ax)
    ax2.plot(-np.expm1(-tf.extinction(s) * u), s, color="k")
    ax2.set_xlim(0, 1)
    ax2.set_xlabel(f"opacity per {u:g}")
    ax2.tick_params(labelleft=False)
    ext = os.path.splitext(os.fspath(path))[1].lower()
    folder = os.path.dirname(os.path.abspath(os.fspath(path)))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(os.fspath(path)) + ".",
                               suffix=ext, dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, format=ext.lstrip(".") or "png")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
