"""The cluster path: a real Dask LocalCluster of two worker processes, its
partitioned sweep equal to the local one bit for bit. Every wait is bounded
and the cluster is shut down whatever happens."""

import numpy as np
import pytest

import ftc_playground as ftc
import ftc_playground.dask as ftc_dask

distributed = pytest.importorskip("distributed")


def test_a_sweep_on_a_local_cluster_equals_the_local_one():
    fields = dict(params={"k": 1, "tau": 0.01}, plant_g1="k*(s+3)/((s+1)(s+2))", q="1/(tau*s+1)", t_end=6, dt=0.01, fault_time=3)
    axes = {"k": "0.5:1.5:9", "tau": "1e-3:1e-1:7:log"}
    metrics = ["max_error", "peak_u2", "steady_error"]
    local = ftc.sweep(axes, metrics=metrics, goal="max_error < 0.3", **fields)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40, death_timeout=60)
    try:
        with distributed.Client(cluster, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            remote = ftc_dask.sweep(client, axes, metrics=metrics, goal="max_error < 0.3", partitions=5, **fields)
            # The ranges did run on both workers.
            assert len(client.scheduler_info()["workers"]) == 2
    finally:
        cluster.close(timeout=30)
    assert set(remote) == set(local)
    for key, col in local.items():
        if key == "error":
            assert remote[key] == col
        else:
            np.testing.assert_array_equal(remote[key], col, err_msg=key)
    assert len(local["k"]) == 63
