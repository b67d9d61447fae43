"""Internal alias of :mod:`gpuemu.runtime.cache` and :mod:`gpuemu.runtime.lanes` (their former
home), kept for gpuemu modules that still import it. New code imports :mod:`gpuemu.runtime`;
code outside gpuemu must (tests/test_imports.py)."""
from __future__ import annotations

from .runtime.cache import *            # noqa: F401,F403
from .runtime.cache import __all__ as _cache_all
from .runtime.cache import _reset_for_tests  # noqa: F401
from .runtime.lanes import *            # noqa: F401,F403
from .runtime.lanes import __all__ as _lanes_all

__all__ = list(_cache_all) + list(_lanes_all)
