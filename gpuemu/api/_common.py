"""Helpers shared by the extension entry points of :mod:`gpuemu.api`."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .. import gl
from ..errors import GLError

__all__ = ["gl_command", "inside_begin", "any_enum_name", "enum_name", "Call", "enum", "bits",
           "enum_value", "bool_value", "signed_int_to_float", "values_of"]


def enum_name(v) -> str:
    try:
        return gl.name(int(v))
    except (TypeError, ValueError):
        return repr(v)


def any_enum_name(v) -> str:
    """The enumerant's name, or ``repr(v)`` for a value that is none (error messages)."""
    try:
        return gl.name(v)
    except Exception:  # noqa: BLE001 - any non-enum value just prints as is
        return repr(v)


def gl_command(fn):
    """Wrap a GL command: GLError -> error flag (or raise in strict mode); inside Begin/End
    only the commands marked :func:`inside_begin` are allowed (GL 1.4 2.6.3); a GLError is
    recorded by the context (GetError), or raised in strict mode, and the command has no
    other effect (2.5)."""
    allowed_inside = getattr(fn, "_inside_begin", False)

    @functools.wraps(fn)
    def wrapper(self, *args, **kwargs):
        try:
            if self._in_begin and not allowed_inside:
                raise GLError(gl.INVALID_OPERATION,
                              f"{fn.__name__} is not allowed between Begin and End")
            return fn(self, *args, **kwargs)
        except GLError as e:
            self._record(e)
            return None

    wrapper._gl_command = True
    return wrapper


def inside_begin(fn):
    """Mark a command as allowed between Begin and End (apply below :func:`gl_command`)."""
    fn._inside_begin = True
    return fn


@dataclass(frozen=True)
class Call:
    """One GL command of a call sequence: ``ctx.<name>(*args)``; ``str()`` is its C form."""

    name: str
    args: tuple

    def __str__(self) -> str:
        return f"gl{self.name}(" + ", ".join(_c_arg(a) for a in self.args) + ");"

    def python(self, ctx: str = "ctx") -> str:
        """The call as Python on a context named ``ctx``."""
        return f"{ctx}.{self.name}(" + ", ".join(_py_arg(a) for a in self.args) + ")"

    def issue(self, target) -> None:
        getattr(target, self.name)(*self.args)


def _c_name(name: str) -> str:
    # gl.X2_BIT_ATI is GL_2X_BIT_ATI (a Python name cannot start with a digit)
    if name in ("X2_BIT_ATI", "X4_BIT_ATI", "X8_BIT_ATI"):
        name = name[1] + "X" + name[2:]
    return "GL_" + name


def _c_arg(a) -> str:
    if isinstance(a, bool):
        return "GL_TRUE" if a else "GL_FALSE"
    if isinstance(a, _Enum):
        return " | ".join(_c_name(n) for n in a.names)
    if isinstance(a, (tuple, list)):
        return "{" + ", ".join(_c_arg(x) for x in a) + "}"
    if isinstance(a, float):
        return repr(a)
    return str(a)


def _py_arg(a) -> str:
    if isinstance(a, bool):
        return repr(a)
    if isinstance(a, _Enum):
        return " | ".join(f"gl.{n}" for n in a.names)
    if isinstance(a, (tuple, list)):
        return "(" + ", ".join(_py_arg(x) for x in a) + ("," if len(a) == 1 else "") + ")"
    return repr(a)


class _Enum(int):
    """An int that prints as its enumerant name(s) in :class:`Call` listings (several names:
    a bit mask, their OR)."""

    def __new__(cls, value: int, names: tuple):
        obj = int.__new__(cls, value)
        obj.names = tuple(names)
        return obj

    def __repr__(self) -> str:
        return " | ".join(f"gl.{n}" for n in self.names)


def enum(name: str) -> int:
    """``gl.<name>`` as an int that prints as the name (for call listings)."""
    return _Enum(getattr(gl, name), (name,))


def bits(value: int, names: tuple) -> int:
    """The bit mask ``value`` as an int that prints as the OR of the ``names`` (enumerant
    names of single bits) it contains; 0 prints as NONE."""
    parts = tuple(n for n in names if value & getattr(gl, n))
    return _Enum(value, parts or ("NONE",))


def values_of(params, what: str, n: int | None = None) -> list:
    """The values of a C array argument (a scalar counts as one value)."""
    vals = list(np.ravel(np.asarray(params, dtype=object)))
    if n is not None and len(vals) < n:
        raise GLError(gl.INVALID_VALUE, f"{what} needs {n} values, got {len(vals)}")
    return vals


def enum_value(v, what: str) -> int:
    """An enumerant passed as a number (TexEnvf passes enums as floats, as C does)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise GLError(gl.INVALID_ENUM, f"{what}: {v!r} is not an enumerant") from None
    if not np.isfinite(f) or f != int(f):
        raise GLError(gl.INVALID_ENUM, f"{what}: {v!r} is not an enumerant")
    return int(f)


def bool_value(v) -> bool:
    """A GLboolean or a boolean parameter given as a number: any non-zero value is TRUE."""
    return bool(float(v) != 0.0)


def signed_int_to_float(v: int) -> float:
    """GL 1.4 Table 2.6, signed integer to float for colour parameters: (2c + 1)/(2^32 - 1)."""
    return (2.0 * int(v) + 1.0) / 4294967295.0
