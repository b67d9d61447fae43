"""Image files through OpenImageIO: 8-bit PNG and OpenEXR (half or float).

Writes are atomic: the image goes to a temporary file in the destination folder, and only a
complete file replaces an existing one (``os.replace``); a failed write leaves the old file
untouched and no temporary behind. Where the system has ``O_TMPFILE`` (Linux: ext4, xfs,
btrfs, tmpfs) the temporary has no name while it is written, so a process killed mid-write
leaves nothing; the complete file is linked under a name of its own (:data:`TEMP_MARK`, with
the host and process id) and renamed onto the target at once. Elsewhere the temporary is
created under that recognisable name, and every later write into the folder removes the
leftovers of processes on this host that no longer run. :func:`check_writable` makes the
same checks before any work is done (a missing folder, a file where the folder should be, no
write permission).

Color space tag. The values are written unchanged; the tag says what they are. Framebuffer
values of a 2002 GL are display-referred (they went to the monitor as they were, with no
color management), so the default tag is sRGB for both formats; pass
``color_space="lin_rec709"`` for data that is linear (e.g. accumulated optical depths).
"""
from __future__ import annotations

import errno
import hashlib
import os
import re
import socket

import numpy as np

from . import __version__

__all__ = ["write_png", "write_exr", "write_image", "write_framebuffer", "read_image",
           "check_writable", "SOFTWARE", "TEMP_MARK"]

SOFTWARE = f"gpuemu {__version__}"

_SRGB = "sRGB"
_LINEAR = "lin_rec709"


def _oiio():
    import OpenImageIO as oiio

    return oiio


def _as_image(pixels) -> np.ndarray:
    a = np.asarray(pixels)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or not 1 <= a.shape[2] <= 4 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"image must have shape (height, width[, 1..4 channels]), got {a.shape}")
    return a


#: The part of a temporary file's name that says what it is:
#: ``.<name>.<host hash>-<pid>-<random>.gpuemu-tmp<ext>`` next to ``<name><ext>``.
TEMP_MARK = ".gpuemu-tmp"


def _host_tag() -> str:
    return hashlib.sha1(socket.gethostname().encode()).hexdigest()[:8]


def _temp_name(base: str, ext: str) -> str:
    return f".{base}.{_host_tag()}-{os.getpid()}-{os.urandom(4).hex()}{TEMP_MARK}{ext}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_temporaries(folder: str, base: str, ext: str) -> None:
    """Delete this target's temporaries left by killed processes of this host (a live writer's
    temporary, or another host's on a shared folder, is left alone)."""
    pat = re.compile(rf"^\.{re.escape(base)}\.([0-9a-f]{{8}})-(\d+)-[0-9a-f]{{8}}"
                     rf"{re.escape(TEMP_MARK)}{re.escape(ext)}$")
    host = _host_tag()
    try:
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        m = pat.match(name)
        if m and m.group(1) == host and not _pid_alive(int(m.group(2))):
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                pass


def _open_unnamed(folder: str):
    """An ``O_TMPFILE`` descriptor in ``folder`` and a path that reopens it, or None where the
    system or the file system has none (then the writer uses a named temporary)."""
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None or not os.path.isdir("/proc/self/fd"):
        return None
    try:
        fd = os.open(folder, flag | os.O_WRONLY, 0o666)
    except OSError as exc:
        if exc.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
            return None
        raise
    return fd, f"/proc/self/fd/{fd}"


def check_writable(path) -> None:
    """Check that an image can be written to ``path`` (before rendering it).

    Raises
    ------
    OSError
        ``FileNotFoundError`` (the folder does not exist), ``NotADirectoryError`` (a file
        stands where a folder of the path should be), ``IsADirectoryError`` (``path`` is a
        folder), ``PermissionError`` (the folder, or an existing file at ``path``, cannot be
        written); the message is one line naming the path.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.exists(folder):
        # the first missing or non-folder part of the path: say which
        part = folder
        while not os.path.exists(os.path.dirname(part)) and os.path.dirname(part) != part:
            part = os.path.dirname(part)
        parent = os.path.dirname(part)
        if os.path.exists(parent) and not os.path.isdir(parent):
            raise NotADirectoryError(f"cannot write {path}: {parent} is a file, not a folder")
        raise FileNotFoundError(f"cannot write {path}: folder {folder} does not exist")
    if not os.path.isdir(folder):
        raise NotADirectoryError(f"cannot write {path}: {folder} is a file, not a folder")
    if os.path.isdir(path):
        raise IsADirectoryError(f"cannot write {path}: it is a folder")
    # The same kind of file the writer makes, made and dropped at once (an unnamed one
    # leaves nothing even if this process dies here).
    try:
        probe = _open_unnamed(folder)
        if probe is not None:
            os.close(probe[0])
        else:
            base, ext = os.path.splitext(os.path.basename(path))
            tmp = os.path.join(folder, _temp_name(base, ext))
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            os.unlink(tmp)
    except OSError as exc:
        raise PermissionError(f"cannot write {path}: folder {folder} is not writable "
                              f"({exc.strerror or exc})") from None
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise PermissionError(f"cannot write {path}: the file is read-only")


def _write(path, pixels: np.ndarray, pixel_type, attributes: dict, strings_only: bool,
           color_space: str) -> None:
    oiio = _oiio()
    path = os.fspath(path)
    check_writable(path)
    folder = os.path.dirname(os.path.abspath(path))
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, pixel_type)
    spec.attribute("Software", SOFTWARE)
    spec.attribute("oiio:ColorSpace", color_space)
    # Framebuffer values are stored as they are: tell the writer they are not premultiplied,
    # or the PNG writer would divide color by alpha.
    spec.attribute("oiio:UnassociatedAlpha", 1)
    for k, v in (attributes or {}).items():
        if strings_only or not isinstance(v, (int, float, str)) or isinstance(v, bool):
            v = str(v)
        spec.attribute(str(k), v)
    base, ext = os.path.splitext(os.path.basename(path))
    _remove_stale_temporaries(folder, base, ext)
    mode = _final_mode(path)
    unnamed = _open_unnamed(folder)
    fd = named = None
    try:
        if unnamed is not None:
            fd, target = unnamed
        else:
            named = os.path.join(folder, _temp_name(base, ext))
            fd = os.open(named, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            target = named
        # The writer is chosen by the real name's extension; it writes to the temporary.
        out = oiio.ImageOutput.create(path)
        if out is None:
            raise OSError(f"cannot write {path}: {oiio.geterror()}")
        if not out.open(target, spec):
            raise OSError(f"cannot write {path}: {out.geterror()}")
        ok = out.write_image(np.ascontiguousarray(pixels))
        err = out.geterror()
        closed = out.close()
        if not ok or not closed:
            raise OSError(f"cannot write {path}: {err or oiio.geterror()}")
        # The mode a plain open() would give (0666 less the umask), or that of the file it
        # replaces.
        os.fchmod(fd, mode)
        if named is None:
            named = os.path.join(folder, _temp_name(base, ext))
            dir_fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
            try:
                # linkat(AT_SYMLINK_FOLLOW) of the /proc link names the unnamed file.
                os.link(target, os.path.basename(named), dst_dir_fd=dir_fd,
                        follow_symlinks=True)
            finally:
                os.close(dir_fd)
        os.close(fd)
        fd = None
        os.replace(named, path)
        named = None
    except BaseException:
        if fd is not None:
            os.close(fd)
        if named is not None and os.path.exists(named):
            os.unlink(named)
        raise


def _final_mode(path) -> int:
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_png(path, pixels, attributes: dict | None = None, color_space: str = _SRGB) -> None:
    """Write an 8-bit PNG.

    Parameters
    ----------
    path : str or PathLike
        Ends in ``.png``.
    pixels : (H, W[, C]) uint8, or float in [0, 1]
        Row 0 is the TOP row (use :meth:`Framebuffer.image`). Floats are clamped and rounded
        to nearest k/255 (0.5 -> 128), like the framebuffer.
    attributes : dict, optional
        Settings to record (stored as text chunks; values become strings).
    color_space : str
        The ``oiio:ColorSpace`` tag (default sRGB).
    """
    from .pipeline.framebuffer import quantize_unorm8

    a = _as_image(pixels)
    if a.dtype != np.uint8:
        if not np.issubdtype(a.dtype, np.floating):
            raise ValueError(f"write_png: pixels must be uint8 or float, got {a.dtype}")
        a = quantize_unorm8(a.astype(np.float32))
    _write(path, a, _oiio().UINT8, attributes or {}, True, color_space)


def write_exr(path, pixels, attributes: dict | None = None, pixel_type: str = "half",
              color_space: str = _SRGB) -> None:
    """Write an OpenEXR file.

    Parameters
    ----------
    pixels : (H, W[, C]) float
        Row 0 is the TOP row. Written as they are (no clamping).
    pixel_type : {"half", "float"}
        Half (values rounded to nearest half) or full float32.
    attributes : dict, optional
        Settings to record; int, float and str values keep their type.
    """
    if pixel_type not in ("half", "float"):
        raise ValueError(f"write_exr: pixel_type must be 'half' or 'float', got {pixel_type!r}")
    a = _as_image(pixels).astype(np.float32)
    oiio = _oiio()
    _write(path, a, oiio.HALF if pixel_type == "half" else oiio.FLOAT, attributes or {}, False,
           color_space)


def write_image(path, pixels, attributes: dict | None = None, **kw) -> None:
    """Write by extension: ``.png`` -> :func:`write_png`, ``.exr`` -> :func:`write_exr`."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext == ".png":
        write_png(path, pixels, attributes, **kw)
    elif ext == ".exr":
        write_exr(path, pixels, attributes, **kw)
    else:
        raise ValueError(f"write_image: unsupported extension {ext!r} (use .png or .exr)")


def write_framebuffer(path, fb, attributes: dict | None = None, **kw) -> None:
    """Write a :class:`~gpuemu.pipeline.framebuffer.Framebuffer`'s color buffer, top row first.

    ``.png``: the 8-bit values (a float32 buffer is rounded to nearest); ``.exr``: the values
    (k/255 for rgba8; float32 buffers exactly with ``pixel_type="float"``). The buffer format
    is recorded as ``gpuemu:framebuffer``.
    """
    attrs = {"gpuemu:framebuffer": f"{fb.format} {fb.width}x{fb.height}"}
    attrs.update(attributes or {})
    ext = os.path.splitext(os.fspath(path))[1].lower()
    write_image(path, fb.image(dtype="uint8" if ext == ".png" else "float32"), attrs, **kw)


def read_image(path) -> tuple[np.ndarray, dict]:
    """Read an image file.

    Returns
    -------
    pixels : (H, W, C) uint8 for 8-bit files, float32 otherwise; row 0 the top row.
    attributes : dict
        The file's metadata (name -> value), including ``"Software"`` and
        ``"oiio:ColorSpace"``.
    """
    oiio = _oiio()
    path = os.fspath(path)
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)  # no premultiplication on reading
    inp = oiio.ImageInput.open(path, config)
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    try:
        spec = inp.spec()
        fmt = oiio.UINT8 if spec.format == oiio.TypeDesc(oiio.UINT8) else oiio.FLOAT
        pixels = inp.read_image(fmt)
        if pixels is None:
            raise OSError(f"cannot read {path}: {inp.geterror()}")
        attrs = {p.name: p.value for p in spec.extra_attribs}
    finally:
        inp.close()
    pixels = np.asarray(pixels)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    return pixels, attrs
