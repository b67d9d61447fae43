"""gpuemu's runtime: what every stage's executors share, and what an application that compiles
kernels of its own (``celproj``) may use.

* **Kernel caches** (:mod:`gpuemu.runtime.cache`): :class:`KernelCache` (in memory, by key),
  :func:`jit` (``numba.njit`` plus gpuemu's disk cache, for functions defined in a module) and
  :func:`jit_generated` (the same for generated source), :func:`cache_dir`,
  :func:`version_dir`, :func:`disk_cache_info`, :func:`fingerprint`, :func:`package_hash`.
  The version directory hashes every ``.py`` file of the ``gpuemu`` package; a kernel of
  another package is keyed by that package's files too. docs/performance.md.
* **Lane scheduling** (:mod:`gpuemu.runtime.lanes`): :func:`thread_count`,
  :func:`lane_chunks`, :func:`run_lanes` (contiguous chunks of independent lanes on a shared
  thread pool; the bits of one call).
* **Quantizers** (:mod:`gpuemu.runtime.quantizers`): the register combiners' 9 bits, the ATI
  fragment shader's 12 fraction bits, the framebuffer's unsigned normalized colours and fixed
  point depth, texture formats and filter weights.
"""
from __future__ import annotations

from .cache import (KernelCache, cache_dir, disk_cache_info, fingerprint, jit, jit_generated,
                    package_hash, version_dir)
from .lanes import MIN_LANES_PER_THREAD, lane_chunks, run_lanes, thread_count
from .quantizers import (clamp01_f32, quantize, quantize9, quantize9_scalar, quantize12,
                       quantize12_scalar, quantize_depth, quantize_unorm, quantize_unorm8,
                       quantize_weight, requantize)

__all__ = ["KernelCache", "jit", "jit_generated", "cache_dir", "version_dir", "disk_cache_info",
           "fingerprint", "package_hash", "MIN_LANES_PER_THREAD", "thread_count", "lane_chunks",
           "run_lanes", "quantize9", "quantize9_scalar", "quantize12", "quantize12_scalar",
           "clamp01_f32", "quantize_unorm8", "quantize_depth", "quantize_unorm", "quantize",
           "requantize", "quantize_weight"]
