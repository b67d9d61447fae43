"""Per-operation float32 semantics of NV_vertex_program as callable functions.

Nothing is defined here: every function is a view of :mod:`gpuemu.vp.semantics`, where each
operation is written once.

* Array functions (``add``, ``mul``, ``rcp``, ``exp``, ...): the element functions on float32
  NumPy arrays, with the signatures the rest of gpuemu uses (a ``rounding`` argument for the
  arithmetic, component lists for the dot products, tuples for EXP/LOG/LIT). Composite
  operations (``mad``, ``dp3``, ``dst``, ...) evaluate the opcode's :data:`~.semantics.TABLE`
  entry.
* Scalar functions with the suffix ``_s`` (``mul_s``, ``exp_s``, ...): ``numba.njit`` of the
  same element functions, callable from Python and from other kernels
  (``gpuemu.pipeline.lighting`` uses ``exp_s``/``log_s``/``mul_s``).

See docs/vp_semantics.md for the numeric policy.
"""
from __future__ import annotations

import numba
import numpy as np

from .._errstate import quiet as _quiet
from . import semantics as _sem
from .semantics import (ARL_MAX, ARL_MIN, EXP_COEFFS, FLT_MAX, FLT_MIN, INF, LIT_POWER_MAX,
                        LOG_COEFFS, NAN, ONE, RCC_MAX, RCC_MIN, ROUNDINGS, ZERO,
                        flush_denormals)

__all__ = [
    "FLT_MIN", "FLT_MAX", "NAN", "INF", "ZERO", "ONE", "LIT_POWER_MAX", "RCC_MAX", "RCC_MIN",
    "ARL_MIN", "ARL_MAX", "ROUNDINGS", "EXP_COEFFS", "LOG_COEFFS", "flush_denormals",
    "canonical", "add", "sub", "mul", "mad", "dp3", "dp4", "dph", "dst", "rcp", "rsq", "rcc",
    "vmin", "vmax", "slt", "sge", "floor", "arl", "exp", "log", "lit", "absolute",
    "exp_appx", "log_appx",
    "add_s", "mul_s", "add_rz_s", "mul_rz_s", "rcp_s", "rsq_s", "rcc_s", "min_s", "max_s",
    "slt_s", "sge_s", "floor_s", "arl_s", "exp_s", "log_s", "lit_z_s", "abs_s", "fix_s",
]

_check_rounding = _sem.check_rounding


def _f(x) -> np.ndarray:
    return np.asarray(x, np.float32)


def _list(t) -> list:
    return [None if c is None else _f(c) for c in t]


def _table(opcode: str, component: int, sources, rounding: str):
    _check_rounding(rounding)
    return _sem.evaluate(_sem.TABLE[opcode].results[component], sources, rounding)


def _fresh(x) -> np.ndarray:
    return np.array(x, dtype=np.float32, copy=True)


@_quiet
def canonical(r: np.ndarray) -> np.ndarray:
    """Flush denormal results to signed zero and replace any NaN by ``+NaN``, in place.

    ``r`` must be a writable float32 array.
    """
    r[...] = _sem.canon(r)
    return r


# -- arithmetic (rounding mode) ----------------------------------------------------------------

@_quiet
def add(a, b, rounding: str = "nearest") -> np.ndarray:
    """``a + b`` (ADD), canonical; ``rounding`` is ``"nearest"`` or ``"zero"``."""
    _check_rounding(rounding)
    return _sem.ARITHMETIC[rounding]["add"](_f(a), _f(b))


@_quiet
def sub(a, b, rounding: str = "nearest") -> np.ndarray:
    """``a - b`` (VP1.1 SUB), computed as ``a + (-b)``, which IEEE makes identical."""
    return _table("SUB", 0, [[_f(a)], [_f(b)]], rounding)


@_quiet
def mul(a, b, rounding: str = "nearest") -> np.ndarray:
    """``a * b`` with "(+/-)0 times anything is +0" (Inf and NaN included)."""
    _check_rounding(rounding)
    return _sem.ARITHMETIC[rounding]["mul"](_f(a), _f(b))


@_quiet
def mad(a, b, c, rounding: str = "nearest") -> np.ndarray:
    """MAD: ``mul(a, b) + c``, two roundings (never fused)."""
    return _table("MAD", 0, [[_f(a)], [_f(b)], [_f(c)]], rounding)


@_quiet
def dp3(t, u, rounding: str = "nearest") -> np.ndarray:
    """DP3 of component lists ``t``, ``u`` (sequences of >= 3 arrays): ``(x*x + y*y) + z*z``."""
    return _table("DP3", 0, [_list(t), _list(u)], rounding)


@_quiet
def dp4(t, u, rounding: str = "nearest") -> np.ndarray:
    """DP4, summed in the RTL's order: ``((x*x + y*y) + z*z) + w*w``."""
    return _table("DP4", 0, [_list(t), _list(u)], rounding)


@_quiet
def dph(t, u, rounding: str = "nearest") -> np.ndarray:
    """VP1.1 DPH: ``((x*x + y*y) + z*z) + u.w``; source0's w is not read."""
    return _table("DPH", 0, [_list(t), _list(u)], rounding)


@_quiet
def dst(t, u, rounding: str = "nearest"):
    """DST: ``(1, t.y*u.y, t.z, u.w)``, each a fresh array or the scalar ``1.0``."""
    s = [_list(t), _list(u)]
    return (ONE, _table("DST", 1, s, rounding), _fresh(_table("DST", 2, s, rounding)),
            _fresh(_table("DST", 3, s, rounding)))


# -- the other operations ----------------------------------------------------------------------

@_quiet
def rcp(x) -> np.ndarray:
    """RCP: ``1/x`` correctly rounded; ``RCP(+-0) = +-Inf``, ``RCP(+-Inf) = +-0``."""
    return _sem.rcp(_f(x))


@_quiet
def rsq(x) -> np.ndarray:
    """RSQ: ``float32(1.0 / sqrt(float64(|x|)))``; ``RSQ(+-0) = +Inf``, ``RSQ(-4) = 0.5``."""
    return _sem.rsq(_f(x))


@_quiet
def rcc(x) -> np.ndarray:
    """VP1.1 RCC: RCP clamped to [2^-64, 2^64] in magnitude, the sign of Positive()."""
    return _sem.rcc(_f(x))


@_quiet
def vmin(t, u) -> np.ndarray:
    """MIN: ``(t < u) ? t : u``."""
    return _fresh(_sem.vmin(_f(t), _f(u)))


@_quiet
def vmax(t, u) -> np.ndarray:
    """MAX: ``(t >= u) ? t : u``."""
    return _fresh(_sem.vmax(_f(t), _f(u)))


@_quiet
def slt(t, u) -> np.ndarray:
    """SLT: 1.0 where ``t < u`` in the spec's non-IEEE order, else 0.0 (float32)."""
    return _fresh(_sem.slt(_f(t), _f(u)))


@_quiet
def sge(t, u) -> np.ndarray:
    """SGE: 1.0 where ``t >= u`` in the spec's non-IEEE order (the complement of SLT)."""
    return _fresh(_sem.sge(_f(t), _f(u)))


@_quiet
def absolute(t) -> np.ndarray:
    """VP1.1 ABS: ``(t >= 0) ? t : -t`` (ABS(-0) = -0, ABS(NaN) flips the sign)."""
    return _fresh(_sem.absolute(_f(t)))


@_quiet
def floor(x) -> np.ndarray:
    """The floor ARL and EXP use (exact float32 floor, toward -Inf)."""
    return np.floor(_f(x))


@_quiet
def arl(x) -> np.ndarray:
    """ARL: ``floor(x)`` clamped to [-64, 160]; NaN loads -64. int32 array."""
    return _sem.arl(_f(x))


@_quiet
def exp_appx(y) -> np.ndarray:
    """APPX(y) ~ 2^y for y in [0, 1] (see ``EXP_COEFFS``)."""
    return _fresh(_sem.exp_appx(_f(y)))


@_quiet
def log_appx(m) -> np.ndarray:
    """APPX(m) ~ log2(m) for m in [1, 2) (see ``LOG_COEFFS``)."""
    return _fresh(_sem.log_appx(_f(m)))


@_quiet
def exp(t):
    """EXP of a scalar source: (x, y, z) float32 arrays (w is 1.0); see
    :func:`gpuemu.vp.semantics.exp3`."""
    return tuple(_fresh(v) for v in _sem.exp3(_f(t)))


@_quiet
def log(t):
    """LOG of ``|t|``: (x, y, z) float32 arrays (w is 1.0); see
    :func:`gpuemu.vp.semantics.log3`."""
    return tuple(_fresh(v) for v in _sem.log3(_f(t)))


@_quiet
def lit(t):
    """LIT of component list ``t`` (x, y, w read): ``(y, z)`` fresh float32 arrays (x and w
    are 1.0)."""
    s = [_list(t)]
    z = _fresh(_table("LIT", 2, s, "nearest"))
    y = _table("LIT", 1, s, "nearest")
    return _fresh(np.broadcast_to(y, np.broadcast_shapes(np.shape(y), z.shape))), z


# -- scalar bindings: numba.njit of the same element functions ---------------------------------

_jit = numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)


def _canon_scalar(r):
    return _sem.canon(r)


def _floor_scalar(x):
    return np.floor(x)


add_s = _jit(_sem.fadd_n)
mul_s = _jit(_sem.fmul_n)
add_rz_s = _jit(_sem.fadd_z)
mul_rz_s = _jit(_sem.fmul_z)
rcp_s = _jit(_sem.rcp)
rsq_s = _jit(_sem.rsq)
rcc_s = _jit(_sem.rcc)
min_s = _jit(_sem.vmin)
max_s = _jit(_sem.vmax)
slt_s = _jit(_sem.slt)
sge_s = _jit(_sem.sge)
abs_s = _jit(_sem.absolute)
floor_s = _jit(_floor_scalar)
arl_s = _jit(_sem.arl)
exp_s = _jit(_sem.exp3)
log_s = _jit(_sem.log3)
lit_z_s = _jit(_sem.lit_z)
fix_s = _jit(_canon_scalar)
