"""Running lane-parallel kernels on several threads (public through :mod:`gpuemu.runtime`).

A lane is one independent unit of work (a vertex, a fragment, a pixel): every lane's result
depends on that lane alone, so splitting ``n`` lanes into contiguous chunks run on a thread
pool gives bit for bit the results of one call over all lanes.
"""
from __future__ import annotations

import logging
import os
import threading
from typing import Any, Callable

__all__ = ["MIN_LANES_PER_THREAD", "thread_count", "lane_chunks", "run_lanes"]

log = logging.getLogger("gpuemu.kernel_cache")

#: Fewest lanes per thread: below this a batch runs on the calling thread alone.
MIN_LANES_PER_THREAD = 32768
_pool_lock = threading.Lock()
_pool: list = []


def thread_count() -> int:
    """Threads for lane-parallel kernels: ``$GPUEMU_THREADS``, else the CPUs this process may
    run on (1 disables threading)."""
    env = os.environ.get("GPUEMU_THREADS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            log.info("GPUEMU_THREADS=%r is not an integer; using 1", env)
            return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):     # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def lane_chunks(n: int, threads: int | None = None,
                min_lanes: int | None = None) -> list:
    """``[(start, stop), ...]`` splitting ``n`` lanes into at most ``threads`` contiguous
    chunks of at least ``min_lanes`` lanes (one chunk when ``n`` is small)."""
    threads = thread_count() if threads is None else threads
    min_lanes = MIN_LANES_PER_THREAD if min_lanes is None else min_lanes
    k = max(1, min(threads, n // max(min_lanes, 1)))
    bounds = [n * i // k for i in range(k + 1)]
    return [(bounds[i], bounds[i + 1]) for i in range(k)]


def _block_interrupts() -> None:
    """A lane thread blocks SIGINT, so the kernel delivers Ctrl-C to the main thread (the only
    one where Python runs signal handlers): delivered to a lane thread, it would not interrupt
    the main thread's blocking read of a terminal, and an interactive session (``gpuemu
    debug``) would not see it until the next key."""
    import signal
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})


def run_lanes(call: Callable[[int, int], Any], n: int, threads: int | None = None,
              min_lanes: int | None = None) -> None:
    """Run ``call(start, stop)`` over contiguous chunks of ``n`` independent lanes, on a
    shared thread pool when there is more than one chunk.

    The kernels are compiled with ``nogil=True`` and every lane's result depends on that lane
    alone, so the chunks give bit for bit the results of one call over all lanes. Compile a
    kernel (or call it once) before splitting, so the threads do not all wait for Numba's
    compiler lock.
    """
    chunks = lane_chunks(n, threads, min_lanes)
    if len(chunks) == 1:
        call(0, n)
        return
    with _pool_lock:
        # A forked child inherits the pool object but not its threads: make a new one there.
        if not _pool or _pool[0][1] < len(chunks) or _pool[0][2] != os.getpid():
            from concurrent.futures import ThreadPoolExecutor
            if _pool:
                if _pool[0][2] == os.getpid():
                    _pool[0][0].shutdown(wait=False)
                _pool.clear()
            _pool.append((ThreadPoolExecutor(max_workers=len(chunks),
                                             thread_name_prefix="gpuemu-lanes",
                                             initializer=_block_interrupts),
                          len(chunks), os.getpid()))
        pool = _pool[0][0]
    futures = [pool.submit(call, a, b) for a, b in chunks[1:]]
    call(*chunks[0])
    for f in futures:
        f.result()
