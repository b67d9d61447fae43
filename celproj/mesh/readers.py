"""Readers (and writers) of tetrahedral meshes.

- :func:`read_off`: the ASCII tetrahedral ``.off`` format of the unstructured volume rendering
  literature: vertex count, tet count, one ``x y z s`` line per vertex, then four 0-based
  vertex indices per tet (a leading ``4`` per tet, as in polygon OFF files, is accepted);
  ``#`` starts a comment and an optional first line ``OFF`` / ``TOFF`` is skipped.
- :func:`read_plot3d`: PLOT3D whole-file binary XYZ + Q (single block, 32-bit, no IBLANK,
  with or without Fortran record markers; big- or little-endian, detected from the record
  markers where there are some, else from the sizes; data in another byte order than the
  header is an error), split into tetrahedra (5 or 6 per hexahedron, see
  :mod:`celproj.mesh.generators`).
- :func:`read_meshio`: ``.vtu``, ``.vtk``, ``.msh``, ``.xdmf`` ... through meshio (tetra cells;
  lower-dimensional cells such as boundary triangles are ignored; other volume cells are an
  error).
- :func:`read_mesh`: dispatch on the file extension.
- :func:`load_combustion_chamber`: the shipped VTK combustor data (215,040 tetrahedra).

All readers raise :class:`~celproj.mesh.MeshError` with the file name for malformed input and
return meshes with positively oriented cells (the grid splitters orient silently, since the
split is theirs; other readers leave orientation to :func:`celproj.mesh.validate.validate`).
"""
from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from .structured import structured_tets
from ..errors import MeshError, MeshRepairWarning, format_indices
from .tetmesh import TetMesh

__all__ = ["read_off", "write_off", "read_plot3d", "read_plot3d_xyz", "read_plot3d_q",
           "read_meshio", "write_meshio", "read_mesh", "load_combustion_chamber",
           "combustion_chamber_paths", "PLOT3D_FIELDS"]


# ----------------------------------------------------------------------- OFF
_BLANK = b" \t\n\r\v\f"
#: Bytes a number of an .off file may hold: ASCII digits, signs, the point, the exponent.
_NUMBER = b"0123456789+-.eE"
_IS_BLANK = np.zeros(256, bool)
_IS_BLANK[list(_BLANK)] = True
_IS_ALLOWED = _IS_BLANK.copy()
_IS_ALLOWED[list(_NUMBER)] = True
_IS_NOT_INTEGER = np.zeros(256, bool)
_IS_NOT_INTEGER[list(b".eE")] = True
#: One ASCII number (what the reader accepts; for locating a token NumPy did not parse).
_NUMBER_RE = re.compile(rb"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def read_off(path, *, validate: bool = True) -> TetMesh:
    """Read an ASCII tetrahedral ``.off`` file.

    Parameters
    ----------
    path : str or Path
    validate : bool
        Run :func:`celproj.mesh.validate.validate` (default) on the result.

    Returns
    -------
    TetMesh
        ``scalar_name`` is ``"s"``.

    Raises
    ------
    MeshError
        For anything but ASCII numbers, blanks, ``#`` comments (which may hold any bytes) and
        the optional ``OFF`` line; for counts and vertex indices that are not non-negative
        integers (indices below the vertex count); for missing or surplus numbers. The message
        names the file, and the line and column where it can.

    Notes
    -----
    The file is parsed with NumPy over its bytes (about 8 bytes of memory per byte of file,
    where a token per Python string took 30): numbers are ASCII only, so ``1_0`` or
    ``\u0664`` (an Arabic-Indic four), which Python's ``int`` and ``float`` accept, are errors.
    """
    path = Path(path)
    buf = np.frombuffer(path.read_bytes(), np.uint8).copy()
    _blank_comments(buf)
    _blank_header(buf)
    blank = _IS_BLANK[buf]
    tok = ~blank
    starts = np.flatnonzero(tok & ~np.concatenate(([False], tok[:-1])))
    del tok
    bad = np.flatnonzero(~_IS_ALLOWED[buf])
    nonint = np.unique(np.searchsorted(starts, np.flatnonzero(_IS_NOT_INTEGER[buf]), "right") - 1)
    del blank

    def where(k, pos=None):                  # "file:line:col" of token k (or byte pos)
        pos = int(starts[k]) if pos is None else pos
        line = int(np.count_nonzero(buf[:pos] == 10)) + 1
        col = pos - (int(np.flatnonzero(buf[:pos] == 10)[-1]) + 1 if line > 1 else 0) + 1
        return f"{path}:{line}:{col}"

    def raw(k):
        end = int(starts[k + 1]) if k + 1 < starts.size else buf.size
        return bytes(buf[int(starts[k]):end]).split()[0]

    def text(k):
        t = raw(k).decode("utf-8", "replace")
        return t if len(t) <= 24 else t[:20] + "..."

    def got(k):
        t = text(k)
        return f", got {t!r}" if t.isascii() and t.isprintable() else ""

    def what(k, nv):
        if k < 2:
            return "the first two numbers must be the vertex and tet counts"
        if nv is None or k < 2 + 4 * nv:
            return "bad vertex value"
        return "tet indices must be integers"

    if bad.size:
        k = int(np.searchsorted(starts, bad[0], "right") - 1)
        t0 = text(0) if k >= 1 else ""
        nv = int(t0) if k >= 2 and t0.isdigit() else None
        ch = _describe_byte(buf, int(bad[0]))
        raise MeshError(f"{where(k, int(bad[0]))}: {what(k, nv)}{got(k)}: {ch} (an .off "
                        f"file holds ASCII numbers, blanks and '#' comments only)")
    if starts.size < 2:
        raise MeshError(f"{path}: expected a vertex count and a tet count")
    for k in (0, 1):
        t = text(k)
        if not t.isdigit():
            if t.startswith("-") and t[1:].isdigit():
                raise MeshError(f"{where(k)}: negative count {t}")
            raise MeshError(f"{where(k)}: {what(k, None)}, got {t!r} (non-negative integers)")
    nv = int(text(0))
    nt = int(text(1))
    ntok = int(starts.size)
    if ntok - 2 < 4 * nv:
        raise MeshError(f"{path}: expected {nv} vertex lines of 'x y z s' ({4 * nv} numbers), "
                        f"found only {ntok - 2} numbers")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")      # older NumPy warns where newer raises
            vals = np.fromstring(buf.tobytes().decode("ascii"), dtype=np.float64, sep=" ")
    except (ValueError, DeprecationWarning):
        vals = None
    if vals is None or vals.size != ntok:
        for k in range(ntok):
            if not _NUMBER_RE.fullmatch(raw(k)):
                raise MeshError(f"{where(k)}: {what(k, nv)}, got {text(k)!r}")
        raise MeshError(f"{path}: could not read the numbers")   # pragma: no cover
    first_index = 2 + 4 * nv
    v = vals[2:first_index].reshape(nv, 4)
    rest = vals[first_index:]
    late = nonint[nonint >= first_index]
    if late.size:
        k = int(late[0])
        raise MeshError(f"{where(k)}: {what(k, nv)}, got {text(k)!r}")
    per, lead = 4, 0
    if rest.size == 5 * nt and nt and np.all(rest.reshape(nt, 5)[:, 0] == 4):
        rest = rest.reshape(nt, 5)[:, 1:]
        per, lead = 5, 1
    elif rest.size != 4 * nt:
        raise MeshError(f"{path}: expected {nt} tets of 4 vertex indices ({4 * nt} numbers), "
                        f"found {rest.size}")
    rest = rest.reshape(nt, 4)
    out = (rest < 0) | (rest >= nv)
    if np.any(out):
        t = np.flatnonzero(out.any(axis=1))
        j = int(np.flatnonzero(out[t[0]])[0])
        k = first_index + per * int(t[0]) + lead + j
        raise MeshError(f"{where(k)}: vertex index {text(k)} out of range [0, {nv}) in {t.size} "
                        f"tets (tets {format_indices(t)})")
    mesh = TetMesh(v[:, :3], rest.astype(np.int64), v[:, 3], {}, "s", path.name)
    if validate:
        from .validate import validate as _validate
        mesh = _validate(mesh)
    return mesh


def _blank_comments(buf: np.ndarray) -> None:
    """Overwrite every ``#`` comment (to the end of its line) with blanks, in place."""
    hashes = np.flatnonzero(buf == ord("#"))
    if not hashes.size:
        return
    nl = np.flatnonzero(buf == ord("\n"))
    line = np.searchsorted(nl, hashes)
    first = np.concatenate(([True], line[1:] != line[:-1]))
    begin, line = hashes[first], line[first]
    end = np.where(line < nl.size, nl[np.minimum(line, nl.size - 1)], buf.size)
    mark = np.zeros(buf.size + 1, np.int8)
    np.add.at(mark, begin, 1)
    np.add.at(mark, end, -1)
    buf[np.cumsum(mark[:-1], dtype=np.int8) > 0] = ord(" ")


def _blank_header(buf: np.ndarray) -> None:
    """Blank the optional first word ``OFF`` / ``TOFF`` / ``TETOFF``, in place."""
    nonblank = np.flatnonzero(~_IS_BLANK[buf[:4096]])
    if not nonblank.size:
        return
    i = int(nonblank[0])
    j = i
    while j < buf.size and not _IS_BLANK[buf[j]]:
        j += 1
    if bytes(buf[i:j]).upper() in (b"OFF", b"TOFF", b"TETOFF"):
        buf[i:j] = ord(" ")


def _describe_byte(buf: np.ndarray, pos: int) -> str:
    """``"character '_'"``, ``"character '\u0664' (U+0664)"`` or ``"byte 0x92 (not UTF-8 text)"``."""
    b = int(buf[pos])
    if b < 128:
        return f"character {chr(b)!r}" if 32 <= b < 127 else f"control byte 0x{b:02x}"
    for n in (2, 3, 4):
        try:
            ch = bytes(buf[pos:pos + n]).decode("utf-8")
        except UnicodeDecodeError:
            continue
        if len(ch) == 1:
            return f"character {ch!r} (U+{ord(ch):04X}, not ASCII)"
    return f"byte 0x{b:02x} (not ASCII text)"


def write_off(mesh: TetMesh, path) -> None:
    """Write ``mesh`` as ASCII tetrahedral ``.off`` (17 significant digits, round-trips float64)."""
    with open(path, "w") as f:
        f.write(f"{mesh.n_points} {mesh.n_cells}\n")
        np.savetxt(f, np.column_stack([mesh.points, mesh.scalars]), fmt="%.17g")
        np.savetxt(f, mesh.cells, fmt="%d")


# -------------------------------------------------------------------- PLOT3D
#: Largest grid dimension the layout search accepts (a larger value is a wrong byte order).
_PLOT3D_MAX_DIM = 100000


def _plot3d_layout(raw: bytes, path: Path, n_float_per_point: int, n_extra_float: int):
    """The byte order, dimensions and record markers of a whole-file PLOT3D file.

    With Fortran record markers the byte order is the one in which the first marker reads 12
    (the three dimensions), and every marker must then equal its record's length, the same
    before and after it. Without markers it is the order whose dimensions give the file's size.

    Returns
    -------
    order : ">" or "<"
    dims : (ni, nj, nk)
    marked : bool
    """
    what = "Q" if n_extra_float else "XYZ"
    found = []
    for order in (">", "<"):
        for marked in (False, True):
            off = 4 if marked else 0
            if len(raw) < off + 12:
                continue
            dims = np.frombuffer(raw, dtype=order + "i4", count=3, offset=off)
            if np.any(dims <= 0) or np.any(dims > _PLOT3D_MAX_DIM):
                continue
            n = int(np.prod(dims.astype(np.int64)))
            records = [12] + ([4 * n_extra_float] if n_extra_float else []) + \
                [4 * n_float_per_point * n]
            size = sum(records) + (8 * len(records) if marked else 0)
            if size == len(raw):
                found.append((order, tuple(int(d) for d in dims), marked, records))
    if not found:
        raise MeshError(f"{path}: not a single-block 32-bit whole-file PLOT3D {what} file "
                        f"(size {len(raw)} bytes matches no layout)")
    # A file with markers: the marker's own byte order decides (an unmarked reading that also
    # fits the size would take the marker 12 for a dimension).
    for order, dims, marked, records in found:
        if marked and np.frombuffer(raw, order + "i4", 1, 0)[0] == 12:
            _check_markers(raw, path, order, records)
            return order, dims, marked
    order, dims, marked, records = found[0]
    if marked:
        _check_markers(raw, path, order, records)
    return order, dims, marked


def _check_markers(raw: bytes, path: Path, order: str, records) -> None:
    off = 0
    for k, length in enumerate(records):
        for where in ("before", "after"):
            at = off if where == "before" else off + 4 + length
            got = int(np.frombuffer(raw, order + "i4", 1, at)[0])
            if got != length:
                raise MeshError(f"{path}: Fortran record marker {got} at byte {at} ({where} "
                                f"record {k + 1}), expected its length {length}: not a PLOT3D "
                                f"file with record markers, or a damaged one")
        off += length + 8


def _plot3d_floats(raw: bytes, path: Path, order: str, count: int, offset: int, what: str):
    """``count`` float32 values in ``order``, as float64, rejecting values that show the data
    was written in another byte order than the header (subnormal numbers: a float written
    in one order and read in the other is tiny, huge or NaN; grid and flow data are none)."""
    a = np.frombuffer(raw, dtype=order + "f4", count=count, offset=offset)
    tiny = np.finfo(np.float32).tiny
    bad = ~np.isfinite(a) | ((a != 0) & (np.abs(a) < tiny))
    if np.any(bad):
        other = np.frombuffer(raw, dtype=("<" if order == ">" else ">") + "f4", count=count,
                              offset=offset)
        swapped_ok = not np.any(~np.isfinite(other) | ((other != 0) & (np.abs(other) < tiny)))
        endian = {">": "big", "<": "little"}
        hint = (f"; read {endian['<' if order == '>' else '>']}-endian they are all normal "
                f"numbers: the file mixes byte orders (its header is {endian[order]}-endian)"
                if swapped_ok else "")
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{path}: {int(bad.sum())} of the {count} {what} values are NaN, "
                        f"infinite or subnormal (the first, value {i}, is {float(a[i]):.3g})"
                        f"{hint}")
    return a.astype(np.float64)


def read_plot3d_xyz(path):
    """Read a PLOT3D XYZ file.

    Returns
    -------
    points : ndarray, shape (ni*nj*nk, 3), float64
        i fastest, then j, then k.
    dims : (ni, nj, nk)

    Raises
    ------
    MeshError
        No layout fits the file's size, a record marker differs from its record's length, or
        coordinates are NaN, infinite or subnormal (the sign of data in the other byte order).
    """
    path = Path(path)
    raw = path.read_bytes()
    order, dims, marked = _plot3d_layout(raw, path, 3, 0)
    n = int(np.prod(dims))
    off = 20 + 4 if marked else 12     # marked: [4 | 12 | 4] then the data record's 4
    xyz = _plot3d_floats(raw, path, order, 3 * n, off, "coordinate")
    return xyz.reshape(3, n).T.copy(), dims


def read_plot3d_q(path):
    """Read a PLOT3D Q file.

    Returns
    -------
    q : ndarray, shape (5, ni*nj*nk), float64
        rho, rho*u, rho*v, rho*w, e.
    dims : (ni, nj, nk)
    header : dict
        ``fsmach``, ``alpha``, ``re``, ``time``.

    Raises
    ------
    MeshError
        As :func:`read_plot3d_xyz`, for the solution values.
    """
    path = Path(path)
    raw = path.read_bytes()
    order, dims, marked = _plot3d_layout(raw, path, 5, 4)
    n = int(np.prod(dims))
    hoff = 20 + 4 if marked else 12
    h = np.frombuffer(raw, dtype=order + "f4", count=4, offset=hoff).astype(np.float64)
    off = hoff + 16 + (8 if marked else 0)
    q = _plot3d_floats(raw, path, order, 5 * n, off, "solution")
    return q.reshape(5, n), dims, dict(zip(("fsmach", "alpha", "re", "time"), h.tolist()))


#: Point fields derived from a PLOT3D Q file.
PLOT3D_FIELDS = ("density", "momentum_x", "momentum_y", "momentum_z", "energy",
                 "velocity_x", "velocity_y", "velocity_z", "velocity_magnitude", "momentum_magnitude")


def read_plot3d(xyz_path, q_path=None, *, scalar: str | None = None, split: int = 5,
                parity="auto", validate: bool = True) -> TetMesh:
    """Read a PLOT3D curvilinear grid (and solution) and split it into tetrahedra.

    Parameters
    ----------
    xyz_path, q_path : str or Path
        Grid and (optional) solution files.
    scalar : str, optional
        One of :data:`PLOT3D_FIELDS` (or ``"x"``, ``"y"``, ``"z"``); all are kept as point
        fields (``mesh.with_scalar(name)`` switches). Default: ``"density"`` with a Q file;
        without one, ``"z"`` (a grid alone has only its coordinates to show), with a
        :class:`~celproj.mesh.MeshRepairWarning` saying so.
    split : {5, 6}
        Tetrahedra per hexahedron.
    parity : {"auto", 0, 1}
        Variant of the 5-split (:func:`celproj.mesh.generators.structured_tets`): ``"auto"`` avoids
        inverted tetrahedra at hexahedra folded at one corner where the other variant can.
    validate : bool
        Run :func:`celproj.mesh.validate.validate` (default), as the other readers do: a flat grid
        (all cells of zero volume), folded cells and the rest are found there.

    Returns
    -------
    TetMesh
    """
    pts, dims = read_plot3d_xyz(xyz_path)
    fields = {"x": pts[:, 0].copy(), "y": pts[:, 1].copy(), "z": pts[:, 2].copy()}
    if q_path is not None:
        q, qdims, _ = read_plot3d_q(q_path)
        if qdims != dims:
            raise MeshError(f"{q_path}: grid dimensions {qdims} differ from {xyz_path}'s {dims}")
        rho = q[0]
        fields.update(density=rho, momentum_x=q[1], momentum_y=q[2], momentum_z=q[3], energy=q[4])
        with np.errstate(invalid="ignore", divide="ignore"):
            vel = q[1:4] / np.where(rho != 0, rho, np.nan)
        if np.any(rho == 0):
            raise MeshError(f"{q_path}: density is zero at {int(np.sum(rho == 0))} points; velocity undefined")
        fields.update(velocity_x=vel[0], velocity_y=vel[1], velocity_z=vel[2],
                      velocity_magnitude=np.sqrt((vel * vel).sum(axis=0)),
                      momentum_magnitude=np.sqrt((q[1:4] ** 2).sum(axis=0)))
    if scalar is None:
        scalar = "density" if q_path is not None else "z"
        if q_path is None:
            warnings.warn(f"{Path(xyz_path).name}: no PLOT3D Q file, so no flow field: rendering "
                          f"the coordinate 'z' (choose x, y or z as the scalar, or give the Q "
                          f"file for {', '.join(PLOT3D_FIELDS)})", MeshRepairWarning,
                          stacklevel=2)
    if scalar not in fields:
        hint = "" if q_path is not None else \
            f" (without a Q file; with one also {', '.join(PLOT3D_FIELDS)})"
        raise MeshError(f"no field {scalar!r}; available: {', '.join(fields)}{hint}")
    cells = structured_tets(pts, dims, split, parity=parity)
    mesh = TetMesh(pts, cells, fields[scalar], fields, scalar,
                   f"{Path(xyz_path).name} ({dims[0]}x{dims[1]}x{dims[2]}, {split} tets/hex)")
    if validate:
        from .validate import validate as _validate
        mesh = _validate(mesh)
    return mesh


def combustion_chamber_paths() -> tuple[Path, Path]:
    """Paths of the shipped ``combxyz.bin`` and ``combq.bin``."""
    # In the celproj package (works for editable and regular installs alike).
    d = Path(__file__).resolve().parent.parent / "data"        # celproj/data
    return d / "combxyz.bin", d / "combq.bin"


def load_combustion_chamber(scalar: str = "density", split: int = 5, parity="auto") -> TetMesh:
    """The VTK combustion chamber (57x33x25 points): 215,040 tetrahedra with ``split=5``.

    Two of its hexahedra are folded at one corner (see ``docs/celproj_data.md``); the default
    ``parity="auto"`` takes the 5-split variant (``parity=1``) without inverted, overlapping
    tetrahedra there. ``parity=0`` gives the variant with 4 folded faces.
    """
    xyz, q = combustion_chamber_paths()
    # The shipped file is known good (tests/celproj/mesh/test_readers.py checks it): the default
    # scene does not pay validate's half second on every load.
    return read_plot3d(xyz, q, scalar=scalar, split=split, parity=parity, validate=False)


# -------------------------------------------------------------------- meshio
_VOLUME_TYPES = {"tetra", "tetra10", "hexahedron", "hexahedron20", "hexahedron27", "wedge",
                 "wedge15", "pyramid", "pyramid13"}


def read_meshio(path, *, scalar: str | None = None, validate: bool = True, file_format: str | None = None) -> TetMesh:
    """Read a mesh through meshio (``.vtu``, ``.vtk``, ``.msh``, ...).

    Hexahedra, wedges, pyramids (and voxels, quadratic cells by their corners) are split
    into tetrahedra conformingly, cell data becomes point data as VTK's CellDataToPointData
    makes it (:mod:`celproj.mesh.convert`; the mesh's ``notes`` say so).

    Parameters
    ----------
    path : str or Path
    scalar : str, optional
        Field to render; default: the first scalar point field (vector fields give a
        ``<name>_magnitude`` field), then the converted cell fields, or a zero field named
        ``"zero"`` when there is none.
    validate : bool
        Run :func:`celproj.mesh.validate.validate`.
    file_format : str, optional
        Passed to meshio when the extension is ambiguous.

    Returns
    -------
    TetMesh
    """
    path = Path(path)
    if not path.exists():
        raise MeshError(f"{path}: no such file")
    m = _meshio_read(path, file_format)
    from .convert import from_meshio
    if not any(b.type in _VOLUME_TYPES for b in m.cells) and \
            not any(b.type in ("tetra", "tetra10") for b in m.cells):
        raise MeshError(f"{path}: no volume cells (tetrahedra, hexahedra, wedges, pyramids)")
    if np.asarray(m.points).ndim == 2 and np.asarray(m.points).shape[1] == 2:
        raise MeshError(f"{path}: 2D points; a tetrahedral mesh needs 3D points")
    try:
        return from_meshio(m, scalar, name=path.name, validate=validate)
    except MeshError as exc:
        text = str(exc)
        if text.startswith(path.name + ":"):
            text = text[len(path.name) + 1:].strip()
        raise MeshError(f"{path}: {text}") from None


def _meshio_read(path: Path, file_format):
    """``meshio.read`` with the reason for a failure in the error.

    meshio's ``read`` prints a failing reader's message, then "Couldn't read file" and calls
    ``sys.exit(1)``; its readers often raise an empty ``ReadError`` whose cause (an XML
    parser's "no element found: line 5, column 0") is only in the exception's context. The
    readers are called here one format at a time, and the message is the first non-empty one
    along that chain; what meshio prints on its way (warnings) is caught and passed on as a
    warning.
    """
    import contextlib
    import io

    import meshio
    try:
        from meshio._helpers import reader_map
    except ImportError:                               # pragma: no cover (meshio's layout)
        reader_map = None
    if file_format is not None:
        formats = [file_format]
    else:
        formats = meshio.extension_to_filetypes.get(path.suffix.lower(), [])
        if not formats:
            raise MeshError(f"{path}: unknown mesh file extension {path.suffix!r} (.off, "
                            f"PLOT3D .xyz/.bin with --q, or one of meshio's: "
                            f"{', '.join(sorted(meshio.extension_to_filetypes))})")
    reasons = []
    for fmt in formats:
        printed = io.StringIO()
        try:
            with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
                if reader_map is not None and fmt in reader_map:
                    m = reader_map[fmt](str(path))
                else:
                    m = meshio.read(path, file_format=fmt)
        except (Exception, SystemExit) as e:     # meshio raises many types and may sys.exit
            reasons.append(f"as {fmt}: {_exception_reason(e, printed.getvalue())}")
            continue
        said = " ".join(printed.getvalue().split())
        if said:
            warnings.warn(f"{path.name}: meshio: {said}", MeshRepairWarning, stacklevel=3)
        return m
    raise MeshError(f"{path}: meshio could not read it {'; '.join(reasons)}")


def _exception_reason(exc: BaseException, printed: str) -> str:
    """The first non-empty message along ``exc``'s cause and context chain, with its type."""
    seen = set()
    e = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        text = " ".join(str(e).split())
        if text and not isinstance(e, SystemExit):
            return f"{text} ({type(e).__name__})"
        e = e.__cause__ or e.__context__
    said = " ".join(printed.split())
    return said or f"{type(exc).__name__} without a message (the file is damaged or not this format)"


def write_meshio(mesh: TetMesh, path, file_format: str | None = None) -> None:
    """Write ``mesh`` (tetra cells and all point fields) through meshio."""
    import meshio
    pd = dict(mesh.point_data)
    pd.setdefault(mesh.scalar_name, mesh.scalars)
    meshio.write(path, meshio.Mesh(mesh.points, [("tetra", mesh.cells)], point_data=pd), file_format=file_format)


def read_mesh(path, q_path=None, **kw) -> TetMesh:
    """Read a mesh, choosing the reader by extension (``.off``; PLOT3D when ``q_path`` is given
    or the extension is ``.xyz``/``.bin``/``.x``/``.g``; meshio otherwise)."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".off":
        return read_off(path, **kw)
    if q_path is not None or ext in (".xyz", ".bin", ".x", ".g", ".p3d"):
        return read_plot3d(path, q_path, **kw)
    return read_meshio(path, **kw)
