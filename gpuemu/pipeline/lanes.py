"""One lane's code: the unit the code generators of every stage produce and every kernel
consumes.

A stage's code generator (texture shader, register combiners, ATI fragment shader, ARB
fragment program, per-fragment operations, ...) emits the statements that process *one* lane
(a fragment, a vertex) with its inputs and outputs in local scalar variables. Two kinds of
kernel are built from the same :class:`LaneCode`:

* the stage's own kernel (the staged engine): a loop over the lanes of a batch that loads each
  input from its array into the local, runs the body and stores the outputs
  (:meth:`LaneCode.loop`);
* the fused per-draw kernel (:mod:`gpuemu.pipeline.fused`): the bodies of several stages
  inlined one after the other inside the rasterizer's pixel loop, the outputs of one stage
  being the inputs of the next, with no arrays in between.

Both evaluate the same expressions in the same order on the same float32 / float64 values, so
the two engines give the same bits by construction (a load from an array or a local of the
same dtype is exact).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LaneCode", "merge_env", "indent"]


@dataclass
class LaneCode:
    """The statements of one lane.

    Attributes
    ----------
    body : list of str
        Statements at indentation 0 reading the input locals and assigning the output locals.
        A body may end a lane early with ``continue`` only where the caller's loop allows it
        (the per-fragment operations: a failed test ends the fragment).
    setup : list of str
        Statements run once before the lane loop (scratch buffers, constants unpacked from
        data arguments).
    inputs : dict str -> str
        Input local name -> a description (e.g. ``"tc0[1]"``); what the caller must assign
        before the body.
    outputs : dict str -> str
        Output local name -> a description; what the body assigns.
    args : list of str
        Names of the data arguments (arrays, scalars) the body and setup read; the kernel takes
        them as parameters.
    env : dict
        Globals of the generated source (njit functions, float32 constants). Names must mean
        the same object in every part merged into one kernel (:func:`merge_env`).
    finish : list of str
        Statements run once after the lane loop (counters added to their output array).
    key : tuple
        What changes the code (the cache key of a kernel built from it).
    """

    body: list = field(default_factory=list)
    setup: list = field(default_factory=list)
    inputs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    args: list = field(default_factory=list)
    env: dict = field(default_factory=dict)
    finish: list = field(default_factory=list)
    key: tuple = ()

    def loop(self, name: str, head_args: list, loads: list, stores: list, count: str,
             index: str = "i") -> str:
        """Source of the staged kernel ``name(*head_args, *self.args)``: ``for i in
        range(count)``: the ``loads`` (statements assigning the input locals from arrays), the
        body, the ``stores``."""
        L = [f"def {name}({', '.join(list(head_args) + list(self.args))}):"]
        L += indent(self.setup, 1)
        L.append(f"    for {index} in range({count}):")
        inner = list(loads) + list(self.body) + list(stores)
        L += indent(inner or ["pass"], 2)
        L += indent(self.finish, 1)
        return "\n".join(L) + "\n"


def indent(lines, level: int) -> list:
    """``lines`` indented by ``level`` steps of four spaces."""
    pad = "    " * level
    return [pad + line if line else line for line in lines]


def _same(a, b) -> bool:
    if a is b:
        return True
    if isinstance(a, np.generic) and isinstance(b, np.generic):
        return a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return False


def merge_env(*envs: dict) -> dict:
    """One namespace from several parts' globals; a name bound to two different objects is
    an error (a generator must prefix its names instead)."""
    out: dict = {}
    for env in envs:
        for k, v in env.items():
            if k in out and not _same(out[k], v):
                raise ValueError(f"generated kernels: the global {k!r} means two things "
                                 f"({out[k]!r} and {v!r})")
            out[k] = v
    return out
