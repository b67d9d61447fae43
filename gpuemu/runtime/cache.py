"""Caches of compiled Numba kernels: in memory (per process) and on disk (across processes).

Public through :mod:`gpuemu.runtime`.

In memory
    :class:`KernelCache` (used by the vp and arbfp compilers; the others keep a dict): a
    kernel is built (source generated, ``exec``-ed, ``numba.njit``-ed) on the first request
    for its key and reused afterwards. The build runs outside the lock because compiling
    takes seconds and other keys must not wait for it; two threads asking for the same new
    key at once may both build it, and the later kernel replaces the earlier (they are
    identical).

On disk
    Numba compiles every kernel again in each process (7-8 s for the `celproj` quick start).
    :func:`jit` (for kernels defined in gpuemu's modules) and :func:`jit_generated` (for
    kernels generated as source text) give a dispatcher Numba's file cache, in a directory
    of gpuemu's own (:func:`cache_dir`) instead of ``__pycache__``:

    * ``<root>/<version>/``, where *version* hashes the text of every ``.py`` file of the
      ``gpuemu`` package and the versions of Python, NumPy, Numba and llvmlite. Numba's own
      file cache checks only the source of the function it compiles, not of the functions it
      calls (``gpuemu.vp.ops.mul_s`` inside a generated kernel); a new version directory on
      any change of gpuemu's code makes that sound. The three most recently used version
      directories are kept, older ones removed when a new one is made.
    * a kernel of another package (``celproj`` using :func:`jit`) is stored under a
      subdirectory that also hashes that package's ``.py`` files (:func:`package_hash`).
    * generated kernels are written to ``<root>/<version>/generated/<prefix>_<hash>.py``,
      *hash* covering the source and a fingerprint of the globals it is executed with
      (Numba freezes global scalars and arrays into the machine code), and compiled from
      that file, so Numba's locator finds a real source file.
    * Numba's index and data files go to ``<root>/<version>/numba/``; Numba's key adds the
      signature, the CPU name and features, and the function's bytecode.

    Writes are atomic (a uniquely named temporary file, then ``os.replace``), and saving a
    compiled kernel holds an exclusive ``fcntl`` lock on the function's lock file, so two
    processes at once cannot give one data file two meanings. The cache is never required:
    when the directory cannot be created or written, or ``GPUEMU_CACHE=0``, kernels are
    compiled in memory as before and the reason is logged once (logger
    ``gpuemu.kernel_cache``, level INFO); a cache file that cannot be read is treated as a
    miss (logged).

    Root directory (:func:`cache_dir`): ``$GPUEMU_CACHE_DIR``; else
    ``$NUMBA_CACHE_DIR/gpuemu``; else the platform's per-user cache directory
    (``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux, ``~/Library/Caches`` on macOS,
    ``%LOCALAPPDATA%`` on Windows) + ``/gpuemu``. Deleting it at any time is safe.
"""
from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import sys
import tempfile
import threading
import types
from typing import Any, Callable, Hashable

import numpy as np

__all__ = ["KernelCache", "jit", "jit_generated", "cache_dir", "version_dir", "disk_cache_info",
           "fingerprint", "package_hash"]

log = logging.getLogger("gpuemu.kernel_cache")

#: Version directories kept under the root (the most recently used ones).
KEEP_VERSIONS = 3
_FORMAT = "1"       # bump when the layout of the cache changes
#: The gpuemu package directory: every ``.py`` file under it is part of the version hash.
GPUEMU_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class KernelCache:
    """Kernels by key (whatever the generated code depends on)."""

    def __init__(self) -> None:
        self._kernels: dict = {}
        self._lock = threading.Lock()

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The kernel cached under ``key``, or ``build()``'s result, cached under it."""
        with self._lock:
            hit = self._kernels.get(key)
        if hit is not None:
            return hit
        kernel = build()
        with self._lock:
            self._kernels[key] = kernel
        return kernel

    def __len__(self) -> int:
        return len(self._kernels)

    def clear(self) -> None:
        """Forget every kernel."""
        with self._lock:
            self._kernels.clear()


# ---------------------------------------------------------------------------------------------
# on-disk cache

_state_lock = threading.Lock()
_state: dict = {}          # "version_dir": str | None, "reason": str, "logged": set
_stats = {"generated_written": 0, "fallbacks": 0, "load_errors": 0}


def cache_dir() -> str | None:
    """The root of gpuemu's kernel cache, or None when disabled (``GPUEMU_CACHE=0``)."""
    if os.environ.get("GPUEMU_CACHE", "1").strip().lower() in ("0", "off", "no", "false"):
        return None
    explicit = os.environ.get("GPUEMU_CACHE_DIR")
    if explicit:
        return os.path.abspath(os.path.expanduser(explicit))
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        return os.path.join(os.path.abspath(os.path.expanduser(numba_dir)), "gpuemu")
    if sys.platform.startswith("win"):
        base = os.environ.get("LOCALAPPDATA") or os.path.expanduser(r"~\AppData\Local")
    elif sys.platform == "darwin":
        base = os.path.expanduser("~/Library/Caches")
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return os.path.join(base, "gpuemu")


def _tree_hash(pkg: str) -> str:
    """SHA-256 over the relative paths and contents of the ``.py`` files under ``pkg``."""
    h = hashlib.sha256()
    files = []
    for dirpath, dirnames, filenames in os.walk(pkg, followlinks=False):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        files += [os.path.join(dirpath, f) for f in filenames if f.endswith(".py")]
    for path in sorted(files):
        h.update(os.path.relpath(path, pkg).replace(os.sep, "/").encode() + b"\0")
        with open(path, "rb") as f:
            h.update(hashlib.sha256(f.read()).digest())
    return h.hexdigest()


def _code_version() -> str:
    """Hash of gpuemu's source files and the versions of what compiles them."""
    import llvmlite
    import numba

    h = hashlib.sha256()
    h.update(f"{_FORMAT}|{sys.version}|{getattr(sys, 'abiflags', '')}|{np.__version__}|"
             f"{numba.__version__}|{llvmlite.__version__}".encode())
    h.update(_tree_hash(GPUEMU_DIR).encode())
    return h.hexdigest()[:20]


_package_hashes: dict = {}


def package_hash(module: str) -> str | None:
    """Hash of the source files of the top-level package of ``module`` ("" for gpuemu, which
    the version directory covers; None when it has no package directory on disk).

    A kernel of another package (``celproj``) compiled with :func:`jit` may call functions in
    other files of its package; its cache location includes this hash so that an edit to any
    of them is a miss, as for gpuemu's own kernels."""
    top = (module or "").split(".")[0]
    if top == "gpuemu":
        return ""
    if top in _package_hashes:
        return _package_hashes[top]
    mod = sys.modules.get(top)
    path = getattr(mod, "__file__", None)
    res = None
    if path and os.path.basename(path) == "__init__.py":
        try:
            res = _tree_hash(os.path.dirname(os.path.abspath(path)))[:16]
        except OSError:
            res = None
    _package_hashes[top] = res
    return res


def _log_once(reason: str) -> None:
    logged = _state.setdefault("logged", set())
    if reason not in logged:
        logged.add(reason)
        log.info("gpuemu kernel disk cache off: %s (kernels are compiled in memory)", reason)


def _writable_dir(path: str) -> None:
    os.makedirs(path, exist_ok=True)
    tempfile.TemporaryFile(dir=path).close()


def _prune(root: str, keep: str) -> None:
    """Remove version directories other than the KEEP_VERSIONS most recently used."""
    try:
        entries = [e for e in os.scandir(root) if e.is_dir() and e.name.startswith("v")]
    except OSError:
        return
    entries.sort(key=lambda e: e.stat().st_mtime, reverse=True)
    kept = 0
    for e in entries:
        if e.name == keep:
            continue
        kept += 1
        if kept >= KEEP_VERSIONS:
            shutil.rmtree(e.path, ignore_errors=True)


def version_dir() -> str | None:
    """``<root>/v<version>`` for this code (created; its mtime marks it used), or None when the
    disk cache is off or unusable (the reason is logged once)."""
    with _state_lock:
        if "version_dir" in _state:
            return _state["version_dir"]
        path = None
        root = cache_dir()
        if root is None:
            _log_once("GPUEMU_CACHE=0")
        else:
            try:
                path = os.path.join(root, "v" + _code_version())
                new = not os.path.isdir(path)
                _writable_dir(path)
                os.utime(path)
                if new:
                    _prune(root, os.path.basename(path))
            except (OSError, ImportError) as exc:
                _log_once(f"cannot use {root!r}: {exc}")
                path = None
        _state["version_dir"] = path
        return path


def _reset_for_tests() -> None:
    """Forget the resolved directory (tests change GPUEMU_CACHE_DIR)."""
    with _state_lock:
        _state.clear()


def disk_cache_info() -> dict:
    """The cache directory in use (None when off) and counters of this process."""
    return {"dir": version_dir(), **_stats}


def _numba_cache_class():
    """Numba's FunctionCache with gpuemu's locator (built lazily: imports numba internals)."""
    cls = _state.get("cache_class")
    if cls is not None:
        return cls
    import warnings as _warnings

    from numba.core import caching

    class _Locator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            sub = self.get_suitable_cache_subpath(py_file)
            pkg = package_hash(py_func.__module__)
            if pkg:                 # another package: its own sources are part of the key
                sub = f"{sub}_{pkg}"
            self._cache_path = os.path.join(_state["version_dir"], "numba", sub)

        def get_cache_path(self):
            return self._cache_path

    class _Impl(caching.CompileResultCacheImpl):
        _locator_classes = [_Locator]

        def check_cachable(self, cres):
            # Numba warns (an error under the tests' filter); a kernel that cannot be cached
            # is compiled in memory each time, which is worth a log line, not a warning.
            with _warnings.catch_warnings():
                _warnings.simplefilter("ignore")
                ok = super().check_cachable(cres)
            if not ok:
                log.info("kernel %s cannot be cached on disk", cres.fndesc.qualname)
            return ok

    class _FunctionCache(caching.FunctionCache):
        _impl_class = _Impl

        def load_overload(self, sig, target_context):
            try:
                return super().load_overload(sig, target_context)
            except Exception as exc:        # a damaged or foreign file: compile instead
                _stats["load_errors"] += 1
                log.info("kernel cache read failed for %s: %s", self._name, exc, exc_info=True)
                return None

        def save_overload(self, sig, data):
            try:
                with _file_lock(os.path.join(self._cache_path,
                                             self._impl.filename_base + ".lock")):
                    super().save_overload(sig, data)
            except Exception as exc:        # full disk, removed directory, ...
                log.info("kernel cache write failed for %s: %s", self._name, exc)

    _state["cache_class"] = _FunctionCache
    return _FunctionCache


@contextlib.contextmanager
def _file_lock(path: str):
    """An exclusive advisory lock (POSIX ``fcntl``; elsewhere only Numba's atomic replaces)."""
    try:
        import fcntl
    except ImportError:         # pragma: no cover - Windows
        yield
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)            # closing releases the lock


def _enable_disk(dispatcher):
    """Give ``dispatcher`` gpuemu's file cache if the cache is usable; return it."""
    if version_dir() is None:
        _stats["fallbacks"] += 1
        return dispatcher
    try:
        dispatcher._cache = _numba_cache_class()(dispatcher.py_func)
    except Exception as exc:         # no locator (read-only dir appeared), numba internals moved
        _stats["fallbacks"] += 1
        _log_once(f"{type(exc).__name__}: {exc}")
    return dispatcher


def jit(fn=None, **options):
    """``numba.njit(**options)`` plus gpuemu's disk cache (for functions in gpuemu modules).

    Use as ``@jit(fastmath=False, nogil=True)`` or ``jit(**opts)(fn)``. ``cache`` must not be
    given (the cache is gpuemu's, see the module docstring). ``error_model`` defaults to
    ``"numpy"``: a float division by zero gives the IEEE Inf / NaN the emulated hardware
    gives, never a Python ``ZeroDivisionError`` (Numba's default model raises one).
    """
    import numba

    if "cache" in options:
        raise TypeError("jit() manages caching itself; do not pass cache=")
    options.setdefault("error_model", "numpy")

    def wrap(f):
        return _enable_disk(numba.njit(**options)(f))

    return wrap if fn is None else wrap(fn)


# -- generated kernels ------------------------------------------------------------------------

def fingerprint(value, _depth: int = 0):
    """A hashable, process-independent description of a global a generated kernel sees, or
    None when there is none (the kernel is then not cached on disk).

    Functions and dispatchers are named by module and qualified name (their code is part of
    the version directory when they are gpuemu's; other modules' files are hashed), scalars
    and arrays by their bytes.
    """
    if _depth > 4:
        return None
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes)):
        return (type(value).__name__, repr(value))
    if isinstance(value, np.generic):
        return ("np", value.dtype.str, value.tobytes().hex())
    if isinstance(value, np.ndarray):
        return ("nd", value.dtype.str, value.shape,
                hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest())
    if isinstance(value, types.ModuleType):
        return ("module", value.__name__)
    if isinstance(value, tuple):
        parts = tuple(fingerprint(v, _depth + 1) for v in value)
        return None if any(p is None for p in parts) else ("tuple", parts)
    py_func = getattr(value, "py_func", None)
    if py_func is not None and hasattr(value, "targetoptions"):     # a numba dispatcher
        fp = fingerprint(py_func, _depth + 1)
        opts = repr(sorted((k, repr(v)) for k, v in value.targetoptions.items()))
        return None if fp is None else ("dispatcher", fp, opts)
    if isinstance(value, types.FunctionType):
        mod = value.__module__ or ""
        closure = ()
        if value.__closure__:
            closure = tuple(fingerprint(c.cell_contents, _depth + 1) for c in value.__closure__)
            if any(c is None for c in closure):
                return None
        src = package_hash(mod)
        if src is None:             # a module outside any package: hash its own file
            try:
                with open(value.__code__.co_filename, "rb") as f:
                    src = hashlib.sha256(f.read()).hexdigest()
            except OSError:
                return None
        return ("function", mod, value.__qualname__, closure, src,
                hashlib.sha256(value.__code__.co_code).hexdigest())
    mod = getattr(value, "__module__", None)
    name = getattr(value, "__qualname__", None) or getattr(value, "__name__", None)
    if mod and name and (mod.startswith("numba") or mod == "builtins"):
        return ("object", mod, name)       # numba.prange, builtin functions
    return None


def _write_atomic(path: str, text: str) -> None:
    d = os.path.dirname(path)
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=d)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def jit_generated(source: str, name: str, namespace: dict, prefix: str, label: str = "",
                  **options):
    """Execute generated ``source`` in ``namespace`` and ``numba.njit(**options)`` its
    function ``name``, with the disk cache when it is usable.

    Parameters
    ----------
    source : str
        Python source defining ``name``.
    name : str
    namespace : dict
        The globals it runs with (copied). Every value must have a :func:`fingerprint` for
        the kernel to be cached on disk.
    prefix : str
        Letters for the file name (``"vp"``, ``"ts"``, ...).
    label : str
        The pseudo file name used when the kernel is compiled in memory (tracebacks).

    Returns
    -------
    numba dispatcher
    """
    import numba

    options.setdefault("error_model", "numpy")      # as jit(): IEEE division

    ns = dict(namespace)
    path = None
    vdir = version_dir()
    if vdir is not None:
        prints = []
        for k in sorted(ns):
            fp = fingerprint(ns[k])
            if fp is None:
                log.info("%s kernel not cached on disk: global %r has no fingerprint", prefix, k)
                prints = None
                break
            prints.append((k, fp))
        if prints is not None:
            h = hashlib.sha256(source.encode())
            h.update(repr((name, prints, sorted((k, repr(v)) for k, v in options.items())))
                     .encode())
            path = os.path.join(vdir, "generated", f"{prefix}_{h.hexdigest()[:24]}.py")
            try:
                if not os.path.exists(path):
                    _write_atomic(path, source)
                    _stats["generated_written"] += 1
            except OSError as exc:
                _log_once(f"cannot write {path!r}: {exc}")
                path = None
    if path is None:
        exec(compile(source, label or f"<{prefix} kernel>", "exec"), ns)
        return numba.njit(**options)(ns[name])
    # A module of its own, registered in sys.modules: a cached kernel's environment names its
    # module, and Numba imports that module by name when it loads the kernel from disk.
    modname = "_gpuemu_kernel_" + os.path.splitext(os.path.basename(path))[0]
    mod = sys.modules.get(modname)
    if mod is None or getattr(mod, "__file__", None) != path:
        mod = types.ModuleType(modname)
        mod.__dict__.update(ns)
        mod.__file__ = path
        exec(compile(source, path, "exec"), mod.__dict__)
        sys.modules[modname] = mod
    return _enable_disk(numba.njit(**options)(getattr(mod, name)))
