"""Past one process: sweeps and suites as Dask tasks, and sort-last rendering (issue 17).

:mod:`.scheduler`: ``--scheduler none|local[:N]|tcp://host:port``, the client, and
:func:`~.scheduler.run_tasks` (one task per configuration, results in a deterministic order,
failures reported per task). :mod:`.sortlast`: k-d bricks, per-brick renders and the
compositing of their images. docs/distributed.md.

Dask is optional (``pip install 'gpuemu[distributed]'``); nothing here imports it until a
scheduler other than ``none`` is asked for.
"""
from __future__ import annotations

from .scheduler import (INSTALL_HINT, SchedulerSpec, TaskFailure, local_cluster, open_client,
                        parse_scheduler, require_dask, run_tasks, worker_environ)

__all__ = ["INSTALL_HINT", "SchedulerSpec", "TaskFailure", "local_cluster", "open_client",
           "parse_scheduler", "require_dask", "run_tasks", "worker_environ"]
