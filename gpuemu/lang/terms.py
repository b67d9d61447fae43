"""Terms: what one result component of an operation is, shared by every language's table.

A language's ``semantics`` module defines each operation once as *terms* built from

* :class:`Src` -- component ``comp`` of operand ``k`` (what the operand is, a register after
  swizzle and negation, an argument after its modifiers, a product, is the language's business);
* :class:`Const` -- a named constant of the language's constants table;
* :class:`Call` -- an element function (:func:`gpuemu._elementwise.element`) of terms, or a
  *name* (a string) that the engine resolves for the current state (the vertex program's
  rounding mode, the ATI shader's CND0 rule, the combiners' register precision).

Two readers walk the same terms: :func:`evaluate` computes them on NumPy arrays (the
interpreters) and :func:`render` prints them as nested calls of the element functions (the code
generators, whose kernels Numba compiles from the same element-function bodies). So an
operation is written once and the engines cannot drift apart.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Src", "Const", "Call", "refs", "evaluate", "render"]


@dataclass(frozen=True)
class Src:
    """Component ``comp`` of operand ``k``."""

    k: int
    comp: int


@dataclass(frozen=True)
class Const:
    """A constant, by its name in the language's constants table."""

    name: str


@dataclass(frozen=True)
class Call:
    """``fn(*args)``; ``out`` picks one value of a function returning a tuple.

    ``fn`` is an element function, or a string the engine resolves (see the module notes).
    """

    fn: object
    args: tuple
    out: int | None = None

    @property
    def base(self) -> "Call":
        """The call without its ``out`` selection (what is evaluated once)."""
        return self if self.out is None else Call(self.fn, self.args)


def refs(term, out: set | None = None) -> set:
    """The :class:`Src` leaves of ``term``."""
    if out is None:
        out = set()
    if isinstance(term, Src):
        out.add(term)
    elif isinstance(term, Call):
        for a in term.args:
            refs(a, out)
    return out


def _identity_arg(term: Call):
    if len(term.args) != 1 or term.out is not None:
        raise ValueError(f"{term.fn!r} resolves to the identity but takes {len(term.args)} "
                         "arguments")
    return term.args[0]


def evaluate(term, sources, constants: dict, resolve=None, memo: dict | None = None):
    """The value of ``term`` on arrays.

    Parameters
    ----------
    term : Src, Const or Call
    sources : sequence of per-component sequences
        ``sources[k][c]``: component c of operand k.
    constants : dict
        Value of each :class:`Const` name.
    resolve : callable, optional
        ``resolve(name)`` -> the function a string ``Call.fn`` stands for, or None for the
        identity (the call's one argument passes unchanged).
    memo : dict, optional
        Shared between terms that share calls (a dot product read by every component), so
        that each call is evaluated once.
    """
    if isinstance(term, Src):
        return sources[term.k][term.comp]
    if isinstance(term, Const):
        return constants[term.name]
    if memo is None:
        memo = {}
    base = term.base
    if base in memo:
        value = memo[base]
    else:
        fn = resolve(term.fn) if isinstance(term.fn, str) else term.fn
        if fn is None:
            value = evaluate(_identity_arg(term), sources, constants, resolve, memo)
        else:
            value = fn(*[evaluate(a, sources, constants, resolve, memo) for a in term.args])
        memo[base] = value
    return value if term.out is None else value[term.out]


def render(term, src, name, tmp=None, memo: dict | None = None) -> str:
    """Source text of ``term``: nested calls of the element functions.

    Parameters
    ----------
    term : Src, Const or Call
    src : callable
        ``src(Src)`` -> the expression of an operand component.
    name : callable
        ``name(fn)`` -> the name generated code calls ``fn`` by (``fn`` an element function
        or a string to resolve), or None for the identity.
    tmp : callable, optional
        ``tmp(expr)`` -> a local assigned ``expr`` (the generator emits the assignment): every
        call is bound to a local, once per ``memo``. Without it calls nest in one expression.
    memo : dict, optional
        Rendered calls (the ``base`` of each) -> their expression, shared like
        :func:`evaluate`'s.
    """
    if isinstance(term, Src):
        return src(term)
    if isinstance(term, Const):
        return term.name
    if memo is None:
        memo = {}
    base = term.base
    if base in memo:
        text = memo[base]
    else:
        fn = name(term.fn)
        if fn is None:
            text = render(_identity_arg(term), src, name, tmp, memo)
        else:
            args = ", ".join(render(a, src, name, tmp, memo) for a in term.args)
            text = f"{fn}({args})"
            if tmp is not None:
                text = tmp(text)
        memo[base] = text
    return text if term.out is None else f"{text}[{term.out}]"
