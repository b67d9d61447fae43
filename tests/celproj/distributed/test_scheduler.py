"""celproj.distributed.scheduler: --scheduler parsing, Dask missing, results in order,
failures and killed workers reported or retried, progress."""
import os
import sys

import pytest

from celproj.distributed import scheduler as sch
from celproj.errors import DistributedError, RenderError


def test_parse_scheduler():
    assert sch.parse_scheduler(None).kind == "none"
    assert sch.parse_scheduler("none") == sch.SchedulerSpec("none")
    assert sch.parse_scheduler("local") == sch.SchedulerSpec("local")
    assert sch.parse_scheduler("local:3") == sch.SchedulerSpec("local", workers=3)
    assert sch.parse_scheduler("tcp://10.0.0.1:8786") == sch.SchedulerSpec(
        "tcp", address="tcp://10.0.0.1:8786")
    assert str(sch.parse_scheduler("local:3")) == "local:3"
    for bad in ("local:0", "local:x", "slurm", "tcp://"):
        with pytest.raises(DistributedError, match="scheduler"):
            sch.parse_scheduler(bad)
    assert issubclass(DistributedError, RenderError)       # the CLI's exit status 2


@pytest.fixture
def no_dask(monkeypatch):
    # What an install without the extra sees: importing dask fails.
    for name in list(sys.modules):
        if name == "dask" or name.startswith(("dask.", "distributed")):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    monkeypatch.setitem(sys.modules, "distributed", None)


def test_dask_missing_names_the_extra(no_dask):
    with pytest.raises(DistributedError, match=r"pip install 'gpuemu\[distributed\]'"):
        sch.require_dask()
    with pytest.raises(DistributedError, match=r"gpuemu\[distributed\]"):
        with sch.open_client("local:2"):
            pass
    # the in-process scheduler needs no Dask
    with sch.open_client("none") as cl:
        assert cl is None
    assert sch.run_tasks(None, pow, [(2, 3), (3, 2)]) == [8, 9]


def test_dask_missing_cli(no_dask, tmp_path):
    import io

    from celproj import cli
    from celproj.cli.report import report_command

    for argv in (["report", "error-vs-time", "box:1", "-o", str(tmp_path), "--size", "8",
                  "--scheduler", "local:2"],
                 ["report", "stability", "-o", str(tmp_path), "--case", "equal_scalars",
                  "--scheduler", "tcp://127.0.0.1:1"]):
        err = io.StringIO()
        assert report_command(cli.build_parser().parse_args(argv), err=err) == 2
        msg = err.getvalue()
        assert "pip install 'gpuemu[distributed]'" in msg and "Traceback" not in msg
    assert not (tmp_path / "results.csv").exists()


def _div(a, b):
    return a / b


def _kill_once(marker, value):
    """Kills its worker process the first time it runs (the marker file says it did)."""
    if not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write(str(os.getpid()))
        os._exit(1)
    return value * 10


def _kill_always(value):
    os._exit(1)


def test_in_process_order_failures_and_progress():
    msgs = []
    res = sch.run_tasks(None, _div, [(1, 2), (1, 0), (3, 4)], labels=["a", "b", "c"],
                        log=msgs.append)
    assert res[0] == 0.5 and res[2] == 0.75
    assert isinstance(res[1], sch.TaskFailure) and res[1].label == "b"
    assert res[1].error == "ZeroDivisionError: division by zero"
    assert "ZeroDivisionError" in res[1].detail
    assert msgs[0] == "[1/3] tasks: a" and msgs[1].startswith("[2/3] tasks: b FAILED (Zero")
    assert msgs[2] == "[3/3] tasks: c"
    msgs = []
    sch.run_tasks(None, _div, [(1, 2)], labels=["a"], log=msgs.append, what="divisions",
                  describe=lambda r: f" = {r}")
    assert msgs == ["[1/1] divisions: a = 0.5"]


def test_cluster_order_failures_and_progress(client):
    msgs = []
    items = [(i, (i % 5) - 2) for i in range(12)]            # b == 0 for i = 2, 7
    res = sch.run_tasks(client, _div, items, labels=[f"t{i}" for i in range(12)],
                        log=msgs.append)
    for i, (a, b) in enumerate(items):
        if b == 0:
            assert isinstance(res[i], sch.TaskFailure) and res[i].label == f"t{i}"
            assert res[i].error.startswith("ZeroDivisionError")
        else:
            assert res[i] == a / b                            # in the items' order
    # one progress line per task, counting up to the total
    assert [m.split("]")[0] for m in msgs] == [f"[{k}/12" for k in range(1, 13)]
    assert sorted(m.split(": ", 1)[1].split(" ")[0] for m in msgs) == \
        sorted(f"t{i}" for i in range(12))


def test_killed_worker_task_is_retried(client, tmp_path):
    marker = str(tmp_path / "killed")
    res = sch.run_tasks(client, _kill_once, [(marker, 4), (marker, 5)], labels=["k4", "k5"])
    # the worker died in the first attempt (the marker was written), the task ran again
    assert os.path.exists(marker)
    assert res == [40, 50]


def test_a_task_that_keeps_killing_workers_is_reported(client):
    res = sch.run_tasks(client, _kill_always, [(1,)], labels=["doomed"], retries=0)
    assert isinstance(res[0], sch.TaskFailure) and "KilledWorker" in res[0].error
    assert sch.run_tasks(client, _div, [(1, 4)]) == [0.25]     # the cluster works on


def _env(name):
    return os.environ.get(name)


def test_workers_keep_the_dynamic_mmap_threshold(client):
    # Dask's nanny would set MALLOC_TRIM_THRESHOLD_ (renders measured 1.7x slower with it);
    # local_cluster leaves it out and keeps the thread caps
    assert "MALLOC_TRIM_THRESHOLD_" not in sch.worker_environ()
    assert set(client.run(_env, "MALLOC_TRIM_THRESHOLD_").values()) == {None}
    assert set(client.run(_env, "OMP_NUM_THREADS").values()) == {"1"}


def _cache_root():
    from gpuemu.runtime import cache_dir
    return cache_dir()


def test_workers_share_this_process_kernel_cache(client):
    # the workers of a LocalCluster inherit the environment: the same (locked, atomic) disk
    # cache as this process, so they load what it compiled instead of compiling again
    from gpuemu.runtime import cache_dir

    assert set(client.run(_cache_root).values()) == {cache_dir()}
