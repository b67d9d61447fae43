"""A LocalCluster of 2 worker processes per test module that asks for one (started by the
tests; each pytest-xdist process starts its own)."""
import pytest


@pytest.fixture(scope="module")
def client():
    dd = pytest.importorskip("dask.distributed")
    import dask

    # One death of a worker running a task makes it suspicious enough: the killed-worker
    # tests need not wait for three restarts. The scheduler of a LocalCluster runs here and
    # reads the value when it starts.
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        from celproj.distributed.scheduler import local_cluster

        cluster = local_cluster(2, silence_logs=50)
        cl = dd.Client(cluster)
        try:
            yield cl
        finally:
            cl.close()
            cluster.close()
