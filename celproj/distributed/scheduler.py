"""Where a batch of independent tasks runs: in this process, or on a Dask cluster.

``--scheduler`` of ``celproj report error-vs-time``, ``celproj report stability`` and
``celproj render --bricks`` names it (:func:`parse_scheduler`):

* ``none`` (the default): every task in this process, one after the other, as before;
* ``local`` or ``local:N``: a ``dask.distributed.LocalCluster`` of ``N`` worker processes
  (default: the machine's CPU count), one thread each, started and stopped by the command;
* ``tcp://host:port``: an existing cluster's scheduler (``dask scheduler`` / ``dask worker``,
  docs/distributed.md).

:func:`run_tasks` submits one task per item and returns the results **in the items' order**
whatever order the workers finish in, so what is written from them does not depend on the
scheduler. A task that raises gives a :class:`TaskFailure` (its error text) in its place and
the others still finish. A task whose worker dies is resubmitted by Dask (``retries``, and
the scheduler's ``allowed-failures``); if it keeps killing workers it is reported as a
:class:`TaskFailure` (``KilledWorker``), nothing is lost silently.

Dask is an optional dependency (the ``distributed`` extra); asking for a scheduler other than
``none`` without it raises :class:`celproj.errors.DistributedError` naming
``pip install 'gpuemu[distributed]'``.

Kernel caches: a ``LocalCluster``'s worker processes inherit this process's environment, so
they share its compiled-kernel disk cache (``GPUEMU_CACHE_DIR``, ``gpuemu.runtime.cache``):
writes to it are atomic and a kernel's save holds an exclusive ``fcntl`` lock, so workers
compiling the same kernel at once do not race (the second one loads or rewrites the same
file). Workers of a ``tcp://`` cluster use their own environment's cache directory.
"""
from __future__ import annotations

import contextlib
import os
import traceback
from dataclasses import dataclass

from ..errors import DistributedError

__all__ = ["SchedulerSpec", "parse_scheduler", "require_dask", "open_client", "run_tasks",
           "TaskFailure", "INSTALL_HINT", "local_cluster", "worker_environ"]

INSTALL_HINT = "pip install 'gpuemu[distributed]'"


def require_dask():
    """``dask.distributed``, or :class:`DistributedError` naming the extra to install."""
    try:
        import dask.distributed as dd
    except ImportError as exc:
        raise DistributedError(
            f"--scheduler needs Dask (dask.distributed), which is not installed ({exc}); "
            f"install the extra: {INSTALL_HINT}") from None
    return dd


@dataclass(frozen=True)
class SchedulerSpec:
    """A parsed ``--scheduler``: ``kind`` ``"none"``, ``"local"`` (``workers``: N or None for
    the CPU count) or ``"tcp"`` (``address``)."""

    kind: str
    workers: int | None = None
    address: str | None = None

    def __str__(self) -> str:
        if self.kind == "local":
            return "local" if self.workers is None else f"local:{self.workers}"
        return self.address if self.kind == "tcp" else "none"


def parse_scheduler(text) -> SchedulerSpec:
    """``none`` | ``local`` | ``local:N`` | ``tcp://host:port`` (or a :class:`SchedulerSpec`)."""
    if isinstance(text, SchedulerSpec):
        return text
    if text is None:
        return SchedulerSpec("none")
    t = str(text).strip()
    if t.lower() in ("", "none"):
        return SchedulerSpec("none")
    if t.lower() == "local":
        return SchedulerSpec("local")
    if t.lower().startswith("local:"):
        try:
            n = int(t[6:])
        except ValueError:
            n = 0
        if n < 1:
            raise DistributedError(f"--scheduler local:N wants a worker count N >= 1, got {t!r}")
        return SchedulerSpec("local", workers=n)
    if t.startswith(("tcp://", "tls://", "ucx://", "inproc://")):
        rest = t.split("://", 1)[1]
        if not rest:
            raise DistributedError(f"--scheduler {t!r}: no host:port after the protocol")
        return SchedulerSpec("tcp", address=t)
    raise DistributedError(f"--scheduler wants none, local, local:N or tcp://host:port, "
                           f"got {t!r}")


@contextlib.contextmanager
def open_client(spec, *, log=None):
    """A ``dask.distributed.Client`` for the spec (None for ``none``); a ``local`` cluster is
    started here and closed on exit."""
    spec = parse_scheduler(spec)
    if spec.kind == "none":
        yield None
        return
    dd = require_dask()
    if spec.kind == "tcp":
        try:
            client = dd.Client(spec.address, timeout="20s")
        except OSError as exc:
            raise DistributedError(f"--scheduler {spec.address}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = spec.workers if spec.workers is not None else (os.cpu_count() or 1)
    cluster = local_cluster(n)
    client = dd.Client(cluster)
    if log:
        log(f"scheduler: LocalCluster of {n} worker process(es) at {cluster.scheduler_address}")
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def worker_environ() -> dict:
    """The environment Dask's nanny sets before it starts a worker process
    (``distributed.nanny.pre-spawn-environ``) without ``MALLOC_TRIM_THRESHOLD_``: set at all,
    it turns off glibc's dynamic mmap threshold, so every large NumPy temporary of a render is
    a fresh mmap whose pages fault in zeroed; measured here a render of a 40,000-cell box at
    256x256 took 1.24-1.54 s with Dask's 65536 against 0.73-0.90 s without (one thread, three
    warm renders each, two runs of one script). The thread caps (OMP, MKL, OpenBLAS = 1) stay."""
    require_dask()
    import dask

    env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    return env


def local_cluster(n: int, **kw):
    """A ``dask.distributed.LocalCluster`` of ``n`` worker processes, one thread each (the
    renders use their own thread pools, ``gpuemu.runtime.lanes``; processes, so workers do not
    share the GIL), its HTTP server on a free port, and :func:`worker_environ` for the
    workers."""
    dd = require_dask()
    import dask

    # The scheduler's HTTP server (dashboard, metrics) on a free port: two clusters on one
    # machine (two commands, or pytest -n) must not fight over 8787.
    opts = dict(n_workers=int(n), threads_per_worker=1, processes=True,
                dashboard_address=":0", silence_logs=40)
    opts.update(kw)
    with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
        return dd.LocalCluster(**opts)


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised (or whose worker kept dying): ``label``, ``error`` (one line:
    ``ExceptionType: message``) and ``detail`` (the traceback text, when known)."""

    label: str
    error: str
    detail: str = ""


def _call(fn, args, kwargs):
    return fn(*args, **kwargs)


def _guarded(fn, label, args, kwargs):
    """Run one task, turning an exception into a :class:`TaskFailure` (so the error travels as
    data and the rest of the batch is not cancelled)."""
    try:
        return fn(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - reported in the report, per task
        return TaskFailure(label, f"{type(exc).__name__}: {exc}", traceback.format_exc())


def run_tasks(client, fn, items, *, labels=None, kwargs=None, log=None, retries: int = 2,
              what: str = "tasks", describe=None):
    """Run ``fn(*item, **kwargs)`` for every item; results in the items' order.

    Parameters
    ----------
    client : dask.distributed.Client or None
        None: in this process, in order.
    fn : callable
        A module-level function (pickled by reference for the workers).
    items : list of tuple
        Positional arguments per task (Dask futures among them are resolved on the worker).
    labels : list of str, optional
        A name per task (progress lines, failures).
    kwargs : dict, optional
        Keyword arguments common to every task.
    log : callable(str), optional
        Progress: ``"[done/total] label"`` as each task finishes.
    describe : callable(result) -> str, optional
        Appended to a finished task's progress line.
    retries : int
        Resubmissions of a task whose worker died (``KilledWorker`` after the scheduler's
        ``allowed-failures``) or that raised an error Dask saw (our tasks catch their own).

    Returns
    -------
    list
        ``fn``'s results, a :class:`TaskFailure` where a task raised or kept killing workers.
    """
    items = [tuple(it) for it in items]
    labels = list(labels) if labels is not None else [f"task {i}" for i in range(len(items))]
    kwargs = dict(kwargs or {})
    total = len(items)
    out = [None] * total
    if client is None:
        for i, (it, lab) in enumerate(zip(items, labels)):
            out[i] = _guarded(fn, lab, it, kwargs)
            if log:
                log(f"[{i + 1}/{total}] {what}: {lab}" + _note(out[i], describe))
        return out
    dd = require_dask()
    futures = [client.submit(_guarded, fn, lab, it, kwargs, pure=False, retries=retries,
                             key=f"celproj-{what.replace(' ', '-')}-{i}-{os.urandom(4).hex()}")
               for i, (it, lab) in enumerate(zip(items, labels))]
    index = {f.key: i for i, f in enumerate(futures)}
    done = 0
    for fut in dd.as_completed(futures):
        i = index[fut.key]
        try:
            out[i] = fut.result()
        except Exception as exc:  # noqa: BLE001 - KilledWorker, lost data, ...
            out[i] = TaskFailure(labels[i], f"{type(exc).__name__}: {exc}")
        done += 1
        if log:
            log(f"[{done}/{total}] {what}: {labels[i]}" + _note(out[i], describe))
    return out


def _note(res, describe=None) -> str:
    if isinstance(res, TaskFailure):
        return f" FAILED ({res.error})"
    if describe is None:
        return ""
    try:
        return describe(res)
    except Exception:  # noqa: BLE001 - a progress line never fails the batch
        return ""
