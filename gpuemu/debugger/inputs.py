"""Input, parameter and texture files for ``gpuemu run`` and ``gpuemu debug``.

File formats (see docs/debugger.md):

* ``.npz``: arrays by name. ``.json``: an object ``{name: number, list or nested lists}``.
* Vertex programs. Inputs: attributes named ``OPOS`` .. ``TEX7`` (also ``v[OPOS]``, ``v0`` ..
  ``v15``, ``v[3]``), each (N, 4) ((N, 1..3) are filled like VertexAttrib1/2/3 with
  (., 0, 0, 1); a (4,) array is one vertex). Parameters: ``c`` (96, 4) and/or ``c[k]``
  (4,) entries. A ``!!VSP1.0`` program's ``v[0]`` is ``v0`` in the inputs (default 0).
* Fragment programs. Inputs per fragment: texture coordinates ``tex0`` .. ``tex5`` (also
  ``t0``, ``TEX0``), colors ``col0`` / ``col1`` (also ``primary`` / ``secondary``), ``fog``
  (the combiners' fog register: color and factor; an ARB fragment program's
  ``fragment.fogcoord``), ``position`` (``fragment.position``), optional ``lod0`` .. (lambda
  per unit, (N,)), all (N, 4). Parameters: ``const0`` / ``const1`` (register combiners),
  ``c0`` .. ``c7`` (ATI fragment shader), ``env[i]``, ``local[i]`` (ATI fragment shader,
  ARB fragment program), each (4,).
* Textures: ``--texture UNIT=SPEC`` where SPEC is ``min[:SIZE[:nearest]]`` (the slides'
  minimum texture: a named texture, :func:`named_texture`, that celproj provides as
  :func:`celproj.projection.mintex.make_min_texture`) or ``FILE.npz``, and arrays
  ``texture0`` .. in an inputs ``.npz``. Texel arrays are (W, C) 1D, (H, W, C) 2D (row 0 at
  the bottom, as TexImage2D takes them) or (D, H, W, C) 3D, C = 1..4 components as floats in
  [0, 1]. Settings come from a JSON sidecar (``FILE.json`` next to ``FILE.npz``; for an
  inputs file ``X.npz``, ``X.textures.json`` with one object per unit ``{"0": {...}}``):
  ``target`` (``TEXTURE_1D``, ``TEXTURE_2D``, ``TEXTURE_3D``, ``TEXTURE_RECTANGLE_NV``;
  default from the array's rank), ``internalformat`` (default LUMINANCE8, LUMINANCE8_ALPHA8,
  RGB8, RGBA8 by C), ``format`` (default LUMINANCE, LUMINANCE_ALPHA, RGB, RGBA), ``filter``
  (``LINEAR`` default, or ``NEAREST``; min and mag), ``wrap`` (``CLAMP_TO_EDGE`` default).

Every problem raises :class:`~gpuemu.debugger.sources.UsageError` naming the file and entry.
"""
from __future__ import annotations

import json
import os
import re

import numpy as np

from .sources import UsageError

__all__ = ["read_arrays", "vertex_inputs", "vertex_params", "fragment_inputs",
           "fragment_params", "load_texture_spec", "textures_from_arrays", "Warnings"]


class Warnings(list):
    """Messages for standard error ("warning: ..."), collected while inputs are read."""

    def warn(self, text: str) -> None:
        self.append(f"warning: {text}")


# ------------------------------------------------------------------ files

def read_arrays(path) -> dict:
    """Arrays by name from a ``.npz`` or ``.json`` file.

    Returns
    -------
    dict str -> numpy.ndarray (float64 for JSON numbers)

    Raises
    ------
    UsageError
        Missing file, unknown extension, malformed content, non-numeric entries.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise UsageError(f"{path}: no such file")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                out = {k: np.asarray(z[k]) for k in z.files}
        except (OSError, ValueError) as exc:
            raise UsageError(f"{path}: not a readable .npz file ({exc})") from None
        for k, v in out.items():
            if not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)
                    or v.dtype == bool):
                raise UsageError(f"{path}: array {k!r} is not numeric ({v.dtype})")
        return out
    if ext == ".json":
        try:
            with open(path, encoding="utf-8") as fh:
                data = json.load(fh)
        except json.JSONDecodeError as exc:
            raise UsageError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None
        if not isinstance(data, dict):
            raise UsageError(f"{path}: expected a JSON object {{name: values}}, "
                             f"got {type(data).__name__}")
        out = {}
        for k, v in data.items():
            if k == "textures" and isinstance(v, dict):
                continue         # texture settings, read by textures_from_arrays
            try:
                a = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError):
                raise UsageError(f"{path}: entry {k!r} is not a number or an array of "
                                 f"numbers of equal lengths") from None
            out[k] = a
        return out
    raise UsageError(f"{path}: unknown file type {ext!r} (use .npz or .json)")


def _vec4(path, name, a) -> np.ndarray:
    a = np.asarray(a)
    if a.shape != (4,):
        raise UsageError(f"{path}: {name!r} must be 4 numbers (x, y, z, w), got shape {a.shape}")
    return a.astype(np.float64)


def _lanes(path, name, a, width=4) -> np.ndarray:
    """(N, 4) from (N, 1..4) or (4,); missing components (., 0, 0, 1)."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == width:
        a = a[None]
    if a.ndim != 2 or not 1 <= a.shape[1] <= width or a.shape[0] < 1:
        raise UsageError(f"{path}: {name!r} must have shape (N, {width}), got {a.shape}")
    if a.shape[1] < width:
        full = np.zeros((a.shape[0], width))
        full[:, 3] = 1.0
        full[:, : a.shape[1]] = a
        a = full
    return a


def _check_lengths(path, arrays: dict) -> int:
    n = None
    first = None
    for k, a in arrays.items():
        if n is None:
            n, first = a.shape[0], k
        elif a.shape[0] != n:
            raise UsageError(f"{path}: {k!r} has {a.shape[0]} lanes but {first!r} has {n}")
    return n


# ------------------------------------------------------------------ vertex programs

_ATTR = re.compile(r"^(?:v\[(\w+)\]|v(\d+)|(\w+))$", re.IGNORECASE)


def _attrib(path, key):
    from ..vp import ir

    m = _ATTR.match(key.strip())
    if m:
        token = m.group(1) or m.group(2) or m.group(3)
        t = token.upper()
        if t in ir.ATTRIB_INDEX:
            return ir.ATTRIB_INDEX[t]
        if t.isdigit() and 0 <= int(t) < ir.NUM_ATTRIBS:
            return int(t)
    raise UsageError(f"{path}: unknown vertex attribute {key!r} (use OPOS, WGHT, NRML, COL0, "
                     f"COL1, FOGC, TEX0..TEX7, or v0..v15)")


def vertex_inputs(path, arrays: dict, prog, warnings: Warnings) -> tuple:
    """Attributes of a vertex program from an inputs file's arrays.

    Returns
    -------
    inputs : dict int -> float64 (N, 4)
        By attribute index.
    n : int
        Number of vertices (1 when there are no inputs: every attribute at its default).
    """
    from ..vp import ir

    path = path or "<inputs>"
    got = {}
    for k, a in arrays.items():
        if re.fullmatch(r"texture\d+", k):
            raise UsageError(f"{path}: {k!r}: vertex programs read no textures")
        i = _attrib(path, k)
        if i in got:
            raise UsageError(f"{path}: vertex attribute {ir.ATTRIB_NAMES.get(i, i)} given twice")
        got[i] = _lanes(path, k, a)
    n = _check_lengths(path, {ir.ATTRIB_NAMES.get(i, f"v{i}"): a for i, a in got.items()})
    if prog.program.is_state_program:
        extra = set(got) - {0}
        if extra:
            raise UsageError(f"{path}: a !!VSP1.0 program reads only v[0] (given "
                             f"{', '.join(ir.ATTRIB_NAMES.get(i, f'v{i}') for i in sorted(extra))})")
        return got, (n or 1)
    used = prog.used_attribs
    missing = sorted(used - set(got))
    if missing:
        names = ", ".join(f"v[{ir.ATTRIB_NAMES.get(i, i)}]" for i in missing)
        warnings.warn(f"the program reads {names}, which the inputs do not give; using the "
                      f"GL's default (0, 0, 0, 1)")
        for i in missing:
            got[i] = np.tile([0.0, 0.0, 0.0, 1.0], (n or 1, 1))
    unused = sorted(set(got) - used)
    if unused:
        names = ", ".join(f"v[{ir.ATTRIB_NAMES.get(i, i)}]" for i in unused)
        warnings.warn(f"the program does not read {names}")
    return got, (n or 1)


def vertex_params(path, arrays: dict, prog, warnings: Warnings) -> np.ndarray:
    """c[0..95] (float64 (96, 4)) from a parameters file's arrays."""
    from ..vp import ir

    path = path or "<params>"
    c = np.zeros((ir.NUM_PARAMS, 4))
    given = set()
    for k, a in arrays.items():
        key = k.strip().replace(" ", "")
        if key == "c":
            a = np.asarray(a, dtype=np.float64)
            if a.shape != (ir.NUM_PARAMS, 4):
                raise UsageError(f"{path}: 'c' must have shape (96, 4), got {a.shape}")
            c[:] = a
            given |= set(range(ir.NUM_PARAMS))
            continue
        m = re.fullmatch(r"c\[(\d+)\]", key)
        if not m:
            raise UsageError(f"{path}: unknown parameter {k!r} (use 'c' (96, 4) or 'c[k]')")
        i = int(m.group(1))
        if i >= ir.NUM_PARAMS:
            raise UsageError(f"{path}: {k!r}: program parameters are c[0]..c[95]")
        c[i] = _vec4(path, k, a)
        given.add(i)
    # Relative reads (c[A0.x + k]) may read any c[]; warn only about absolute reads.
    absolute = {s.index for i in prog.program.instructions for s in i.srcs
                if s.file == "c" and not s.relative}
    missing = sorted(absolute - given)
    if missing:
        warnings.warn("the program reads " + _ranges("c", missing) + ", not set; using 0 "
                      "(the initial value of program parameters)")
    return c


def _ranges(prefix, idx) -> str:
    out = []
    start = prev = None
    for i in list(idx) + [None]:
        if start is None:
            start = prev = i
        elif i is not None and i == prev + 1:
            prev = i
        else:
            out.append(f"{prefix}[{start}]" if start == prev else f"{prefix}[{start}..{prev}]")
            start = prev = i
    return ", ".join(out)


# ------------------------------------------------------------------ fragment programs

def _fragment_key(k: str):
    t = k.strip().lower()
    m = re.fullmatch(r"(?:tex|t|texcoord)(\d)", t)
    if m:
        return ("tex", int(m.group(1)))
    if t in ("col0", "color0", "primary"):
        return ("col", 0)
    if t in ("col1", "color1", "secondary"):
        return ("col", 1)
    if t in ("fog", "fogcoord"):
        return ("fog", 0)
    if t in ("position", "wpos"):
        return ("pos", 0)
    m = re.fullmatch(r"lod(\d)", t)
    if m:
        return ("lod", int(m.group(1)))
    m = re.fullmatch(r"texture(\d+)", t)
    if m:
        return ("texture", int(m.group(1)))
    return None


def fragment_inputs(path, arrays: dict, units: int = 6) -> dict:
    """Per-fragment inputs of a fragment-shading configuration.

    Returns
    -------
    dict with ``texcoords`` {unit: (N, 4)}, ``colors`` {0|1: (N, 4)}, ``fog`` (N, 4) or None,
    ``lods`` {unit: (N,)}, ``n`` (1 when nothing fixes it).
    """
    path = path or "<inputs>"
    tc, col, lods = {}, {}, {}
    fog = pos = None
    lanes = {}
    for k, a in arrays.items():
        key = _fragment_key(k)
        if key is None:
            raise UsageError(f"{path}: unknown fragment input {k!r} (use tex0..tex{units - 1}, "
                             f"col0, col1, fog, lod0.., texture0..)")
        what, i = key
        if what == "texture":
            continue
        if what == "tex" and i >= units:
            raise UsageError(f"{path}: {k!r}: texture units are 0..{units - 1}")
        if what == "lod":
            a = np.asarray(a, dtype=np.float64)
            if a.ndim == 0:
                a = a[None]
            if a.ndim != 1:
                raise UsageError(f"{path}: {k!r} must have shape (N,), got {a.shape}")
            lods[i] = a
            lanes[k] = a
            continue
        v = _lanes(path, k, a)
        lanes[k] = v
        if what == "tex":
            if i in tc:
                raise UsageError(f"{path}: texture coordinate set {i} given twice")
            tc[i] = v
        elif what == "col":
            if i in col:
                raise UsageError(f"{path}: color {i} given twice")
            col[i] = v
        elif what == "pos":
            pos = v
        else:
            fog = v
    n = _check_lengths(path, lanes)
    return {"texcoords": tc, "colors": col, "fog": fog, "position": pos, "lods": lods,
            "n": n or 1}


def fragment_params(path, arrays: dict, kind: str) -> dict:
    """Constants of a fragment-shading configuration.

    Returns
    -------
    dict: for ``"rc"``: ``{"const0": (4,), "const1": (4,)}`` (those given); for ``"afs"``:
    ``{"constants": {k: (4,)}, "env": {i: (4,)}, "local": {i: (4,)}}``.
    """
    path = path or "<params>"
    rc, consts, env, local = {}, {}, {}, {}
    for k, a in arrays.items():
        t = k.strip().lower().replace(" ", "")
        if kind in ("rc", "ts+rc") and t in ("const0", "const1"):
            rc[t] = _vec4(path, k, a)
            continue
        if kind in ("afs", "arbfp"):
            m = re.fullmatch(r"c(\d)", t)
            if kind == "afs" and m and int(m.group(1)) < 8:
                consts[int(m.group(1))] = _vec4(path, k, a)
                continue
            m = re.fullmatch(r"(?:program\.)?(env|local)\[(\d+)\]", t)
            if m:
                (env if m.group(1) == "env" else local)[int(m.group(2))] = _vec4(path, k, a)
                continue
        allowed = {"rc": "const0, const1", "ts+rc": "const0, const1",
                   "afs": "c0..c7, env[i], local[i]", "arbfp": "env[i], local[i]",
                   "ts": "none"}[kind]
        raise UsageError(f"{path}: unknown parameter {k!r} for this program (allowed: {allowed})")
    if kind == "afs":
        return {"constants": consts, "env": env, "local": local}
    if kind == "arbfp":
        return {"env": env, "local": local}
    return rc


# ------------------------------------------------------------------ textures

_TARGET_BY_RANK = {2: "TEXTURE_1D", 3: "TEXTURE_2D", 4: "TEXTURE_3D"}
_FORMAT_BY_C = {1: ("LUMINANCE8", "LUMINANCE"), 2: ("LUMINANCE8_ALPHA8", "LUMINANCE_ALPHA"),
                3: ("RGB8", "RGB"), 4: ("RGBA8", "RGBA")}


def _enum(where, what, name):
    from .. import gl

    if not isinstance(name, str) or not hasattr(gl, name.upper()):
        raise UsageError(f"{where}: unknown {what} {name!r}")
    return getattr(gl, name.upper())


def make_texture(where: str, texels, settings: dict | None = None):
    """A complete :class:`gpuemu.texture.Texture` from a texel array and its settings."""
    from .. import gl
    from ..texture import Texture

    settings = dict(settings or {})
    a = np.asarray(texels)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim not in (2, 3, 4) or not 1 <= a.shape[-1] <= 4:
        raise UsageError(f"{where}: texels must have shape (W, C), (H, W, C) or (D, H, W, C) "
                         f"with C = 1..4, got {a.shape}")
    unknown = set(settings) - {"target", "internalformat", "format", "filter", "wrap"}
    if unknown:
        raise UsageError(f"{where}: unknown texture setting(s) {sorted(unknown)} (use target, "
                         f"internalformat, format, filter, wrap)")
    target_name = settings.get("target", _TARGET_BY_RANK[a.ndim])
    target = _enum(where, "texture target", target_name)
    ifmt, fmt = _FORMAT_BY_C[a.shape[-1]]
    internal = _enum(where, "internal format", settings.get("internalformat", ifmt))
    fmt = _enum(where, "format", settings.get("format", fmt))
    filt = _enum(where, "filter", settings.get("filter", "LINEAR"))
    wrap = _enum(where, "wrap mode", settings.get("wrap", "CLAMP_TO_EDGE"))
    data = np.ascontiguousarray(a, dtype=np.float32)
    tex = Texture(target)
    try:
        if target == gl.TEXTURE_3D:
            if a.ndim != 4:
                raise UsageError(f"{where}: a TEXTURE_3D needs (D, H, W, C) texels, got {a.shape}")
            d, h, w = a.shape[:3]
            tex.tex_image_3d(target, 0, internal, w, h, d, 0, fmt, gl.FLOAT, data)
        elif target in (gl.TEXTURE_2D, gl.TEXTURE_RECTANGLE_NV):
            if a.ndim != 3:
                raise UsageError(f"{where}: a 2D texture needs (H, W, C) texels, got {a.shape}")
            h, w = a.shape[:2]
            tex.tex_image_2d(target, 0, internal, w, h, 0, fmt, gl.FLOAT, data)
        elif target == gl.TEXTURE_1D:
            if a.ndim != 2:
                raise UsageError(f"{where}: a TEXTURE_1D needs (W, C) texels, got {a.shape}")
            tex.tex_image_1d(target, 0, internal, a.shape[0], 0, fmt, gl.FLOAT, data)
        else:
            raise UsageError(f"{where}: texture target {target_name} is not supported here")
        tex.tex_parameter(gl.TEXTURE_MIN_FILTER, filt)
        tex.tex_parameter(gl.TEXTURE_MAG_FILTER, filt)
        for p in (gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R):
            tex.tex_parameter(p, wrap)
    except UsageError:
        raise
    except Exception as exc:  # a GL error of the texture object: report it as the user's
        raise UsageError(f"{where}: {exc}") from None
    if not tex.is_complete():
        raise UsageError(f"{where}: the texture is not complete (check its size: TEXTURE_1D/2D/3D "
                         f"sizes must be powers of two)")
    return tex


#: Texture units of each program kind: the GeForce3's four texture shader stages and
#: combiner texture registers, the Radeon 8500's six, and ARB_fragment_program's texture image
#: units (MAX_TEXTURE_IMAGE_UNITS_ARB, 16 as gpuemu.Context).
TEXTURE_UNITS = {"ts": 4, "rc": 4, "ts+rc": 4, "afs": 6, "arbfp": 16}


#: Entry-point group of the named textures of ``--texture UNIT=NAME[:SIZE[:FILTER]]``: each
#: entry is ``make(size, filter) -> Texture``. The application that owns a texture provides it
#: (celproj: ``min``, the minimum texture of Weiler et al.), so gpuemu imports no application.
TEXTURE_ENTRY_POINTS = "gpuemu.debugger.textures"
_NAMED_TEXTURES: dict = {}


def register_texture(name: str, make) -> None:
    """Make ``--texture UNIT=NAME`` build ``make(size, filter)`` (a complete Texture)."""
    _NAMED_TEXTURES[name] = make


def named_texture(name: str, where: str = "--texture"):
    """The builder registered as ``name`` (:func:`register_texture`, or an entry point of
    :data:`TEXTURE_ENTRY_POINTS`)."""
    make = _NAMED_TEXTURES.get(name)
    if make is None:
        from importlib.metadata import entry_points
        for ep in entry_points(group=TEXTURE_ENTRY_POINTS):
            if ep.name == name:
                make = _NAMED_TEXTURES[name] = ep.load()
                break
    if make is None:
        raise UsageError(f"{where}: no texture named {name!r} is installed (the minimum texture "
                         f"'min' comes with celproj: install this project with pip, which "
                         f"registers it as the entry point {TEXTURE_ENTRY_POINTS!r})")
    return make


def load_texture_spec(spec: str, units: int = 16, what_units: str = "texture units"):
    """``UNIT=SPEC`` of ``--texture`` -> (unit, Texture); ``units`` is how many the program
    has (``what_units`` names them in the error)."""
    from .. import gl

    unit, eq, what = spec.partition("=")
    if not eq or not unit.strip().isdigit():
        raise UsageError(f"--texture {spec!r}: expected UNIT=SPEC, e.g. 0=min or 3=table.npz")
    u = int(unit)
    if u >= units:
        raise UsageError(f"--texture {spec!r}: {what_units} are 0..{units - 1}")
    what = what.strip()
    if what == "min" or what.startswith("min:"):
        parts = what.split(":")
        try:
            size = int(parts[1]) if len(parts) > 1 and parts[1] else 32
        except ValueError:
            raise UsageError(f"--texture {spec!r}: size must be an integer") from None
        if size < 1 or size & (size - 1):
            raise UsageError(f"--texture {spec!r}: size must be a power of two")
        filt = parts[2].lower() if len(parts) > 2 else "linear"
        if filt not in ("linear", "nearest") or len(parts) > 3:
            raise UsageError(f"--texture {spec!r}: expected min[:SIZE[:linear|nearest]]")
        make = named_texture("min", f"--texture {spec!r}")
        return u, make(size, gl.LINEAR if filt == "linear" else gl.NEAREST)
    arrays = read_arrays(what)
    if what.lower().endswith(".json"):
        raise UsageError(f"--texture {spec!r}: texels come in a .npz file")
    names = [k for k in ("texels", "texture", f"texture{u}") if k in arrays]
    if not names:
        if len(arrays) != 1:
            raise UsageError(f"{what}: expected one array (or one named 'texels'), found "
                             f"{sorted(arrays)}")
        names = list(arrays)
    sidecar = os.path.splitext(what)[0] + ".json"
    settings = {}
    if os.path.isfile(sidecar):
        settings = _read_json_object(sidecar)
    return u, make_texture(what, arrays[names[0]], settings)


def _read_json_object(path) -> dict:
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise UsageError(f"{path}: expected a JSON object")
    return data


def textures_from_arrays(path, arrays: dict) -> dict:
    """Textures given as ``texture<U>`` arrays of an inputs file (settings in the sidecar
    ``X.textures.json``: ``{"0": {"target": ..., ...}}``)."""
    out = {}
    if not path:
        return out
    sidecar = os.path.splitext(os.fspath(path))[0] + ".textures.json"
    settings = _read_json_object(sidecar) if os.path.isfile(sidecar) else {}
    for k, a in arrays.items():
        m = re.fullmatch(r"texture(\d+)", k.strip().lower())
        if m:
            u = int(m.group(1))
            s = settings.get(str(u), {})
            if not isinstance(s, dict):
                raise UsageError(f"{sidecar}: entry {u!r} must be an object of settings")
            out[u] = make_texture(f"{path}: {k}", a, s)
    return out
