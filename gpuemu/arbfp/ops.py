"""Per-instruction float32 semantics of ARB_fragment_program 1.0 as callable functions.

Nothing is defined here: every operation is written once in :mod:`gpuemu.arbfp.semantics`.

* Array functions (``add``, ``ex2``, ``sin``, ``dp3``, ...): the element functions on float32
  NumPy arrays (operands are converted to float32); composite operations (``mad``, ``dp3``,
  ``xpd``, ...) evaluate the opcode's :data:`~.semantics.TABLE` entry. Results are float32
  arrays.
* Scalar functions with the suffix ``_s`` (``ex2_s``, ``lit_z_s``, ...): ``numba.njit`` of the
  same element functions, callable from Python and from other kernels.

:func:`fog_factor` (the ARB_fog_* options' appended arithmetic) is composed of them.
Numeric policy: docs/arb_fragment_program.md. Not shared with :mod:`gpuemu.vp.ops`: the
policies differ (VP flushes denormals, makes 0 * anything = +0, may round toward zero, and its
EXP/LOG are the spec's APPX).
"""
from __future__ import annotations

import numba
import numpy as np

from .._errstate import quiet as _q
from . import semantics as _sem
from .semantics import LIT_W_MAX, LOG2E, ONE, ZERO

__all__ = [
    "F32", "ZERO", "ONE", "LIT_W_MAX", "add", "sub", "mul", "mad", "dp3", "dp4", "dph",
    "xpd", "lrp", "cmp", "vmin", "vmax", "sge", "slt", "absolute", "flr", "frc", "rcp",
    "rsq", "ex2", "lg2", "power", "sin", "cos", "lit_z", "saturate", "fog_factor",
    "ex2_s", "lg2_s", "pow_s", "sin_s", "cos_s", "rcp_s", "rsq_s", "flr_s", "frc_s",
    "min_s", "max_s", "sge_s", "slt_s", "cmp_s", "abs_s", "lit_z_s", "sat_s", "lrp_s",
]

F32 = np.float32


def _a(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32)


def _elementwise(fn):
    @_q
    def array_fn(*args):
        return _a(fn(*[_a(a) for a in args]))
    array_fn.__name__ = fn.__name__
    array_fn.__qualname__ = fn.__name__
    array_fn.__doc__ = fn.__doc__
    return array_fn


add = _elementwise(_sem.add)
sub = _elementwise(_sem.sub)
mul = _elementwise(_sem.mul)
lrp = _elementwise(_sem.lrp)
cmp = _elementwise(_sem.cmp)
vmax = _elementwise(_sem.vmax)
vmin = _elementwise(_sem.vmin)
sge = _elementwise(_sem.sge)
slt = _elementwise(_sem.slt)
absolute = _elementwise(_sem.absolute)
flr = _elementwise(_sem.flr)
frc = _elementwise(_sem.frc)
rcp = _elementwise(_sem.rcp)
rsq = _elementwise(_sem.rsq)
saturate = _elementwise(_sem.saturate)
ex2 = _elementwise(_sem.ex2)
lg2 = _elementwise(_sem.lg2)
power = _elementwise(_sem.power)
sin = _elementwise(_sem.sin)
cos = _elementwise(_sem.cos)
lit_z = _elementwise(_sem.lit_z)


def _component(opcode: str, c: int, *sources):
    return _a(_sem.evaluate(_sem.TABLE[opcode].results[c], [[_a(x) for x in s] for s in sources]))


@_q
def mad(a, b, c):
    """MAD: ``(a * b) + c``, rounded after each operation."""
    return _component("MAD", 0, [a], [b], [c])


@_q
def dp3(t, u):
    """DP3 of component lists: ``((t0 u0 + t1 u1) + t2 u2)``."""
    return _component("DP3", 0, t[:3], u[:3])


@_q
def dp4(t, u):
    """DP4: ``(((t0 u0 + t1 u1) + t2 u2) + t3 u3)``."""
    return _component("DP4", 0, t[:4], u[:4])


@_q
def dph(t, u):
    """DPH: ``((t0 u0 + t1 u1) + t2 u2) + u3``."""
    return _component("DPH", 0, t[:4], u[:4])


@_q
def xpd(t, u):
    """XPD: the cross product (x, y, z); each ``a*b - c*d`` rounded per operation."""
    return tuple(_component("XPD", c, t[:3], u[:3]) for c in range(3))


@_q
def fog_factor(c, mode: str, params):
    """The fog factor of an ARB_fog_* option (3.11.4.5.1, GL 3.10), clamped to [0, 1].

    Parameters
    ----------
    c : float32 (N,)
        The fog coordinate (fragment.fogcoord.x).
    mode : {"ARB_fog_exp", "ARB_fog_exp2", "ARB_fog_linear"}
    params : float32 (4,)
        state.fog.params (density, start, end, 1/(end-start)).

    Returns
    -------
    float32 (N,)
        EXP: ``EX2(-(d c) log2 e)``; EXP2: ``EX2(-(d c)^2 log2 e)``; LINEAR:
        ``(end - c) * (1/(end - start))`` — what a driver's appended instructions compute.
    """
    c = _a(c)
    d, end, inv = F32(params[0]), F32(params[2]), F32(params[3])
    if mode == "ARB_fog_exp":
        f = ex2(-(d * c) * LOG2E)
    elif mode == "ARB_fog_exp2":
        dc = d * c
        f = ex2(-(dc * dc) * LOG2E)
    elif mode == "ARB_fog_linear":
        f = (end - c) * inv
    else:
        raise ValueError(f"unknown fog option {mode!r}")
    return saturate(f)


# -- scalar bindings: numba.njit of the same element functions ---------------------------------

_jit = numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)

rcp_s = _jit(_sem.rcp)
rsq_s = _jit(_sem.rsq)
flr_s = _jit(_sem.flr)
frc_s = _jit(_sem.frc)
min_s = _jit(_sem.vmin)
max_s = _jit(_sem.vmax)
sge_s = _jit(_sem.sge)
slt_s = _jit(_sem.slt)
cmp_s = _jit(_sem.cmp)
abs_s = _jit(_sem.absolute)
sat_s = _jit(_sem.saturate)
lrp_s = _jit(_sem.lrp)
ex2_s = _jit(_sem.ex2)
lg2_s = _jit(_sem.lg2)
pow_s = _jit(_sem.power)
sin_s = _jit(_sem.sin)
cos_s = _jit(_sem.cos)
lit_z_s = _jit(_sem.lit_z)
