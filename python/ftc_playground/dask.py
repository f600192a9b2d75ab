"""Sweeps on a Dask cluster: the points are cut into contiguous ranges, each
range runs on a worker (the same Rust core, ``threads`` per task), and the
columns come back concatenated in point order: equal, bit for bit, to the
local :func:`ftc_playground.sweep`, since a point's row depends on its
scenario only.

    from dask.distributed import Client
    client = Client("tcp://scheduler:8786")      # or LocalCluster(), SLURMCluster(), ...
    cols = ftc_playground.dask.sweep(client, {"k": "0.5:1.5:41"}, plant_g1="k*(s+3)/((s+1)(s+2))", params={"k": 1})
"""

import numpy as np

from . import _core, _axes, _fields


def _run_range(fields, axes, metrics, goal, threads, start, stop):
    # Runs on a worker: module-level, so it pickles by reference.
    from ftc_playground import _core as core
    return core.sweep(fields, axes, metrics, goal, threads, start, stop)


def sweep(client, axes, metrics=None, goal=None, partitions=None, threads=1, **fields):
    """:func:`ftc_playground.sweep` with the points spread over ``client``'s
    workers in ``partitions`` ranges (default: 4 per worker thread)."""
    f, a, m = _fields(fields), _axes(axes), list(metrics or [])
    total = _core.sweep_points(f, a, m, goal)
    if partitions is None:
        cores = sum(client.nthreads().values()) or 1
        partitions = 4 * cores
    partitions = max(1, min(int(partitions), total))
    bounds = np.linspace(0, total, partitions + 1).round().astype(np.int64)
    futures = [client.submit(_run_range, f, a, m, goal, int(threads), int(lo), int(hi), pure=False)
               for lo, hi in zip(bounds[:-1], bounds[1:]) if hi > lo]
    parts = client.gather(futures)
    out = {}
    for key in parts[0]:
        if key == "error":
            out[key] = [e for p in parts for e in p[key]]
        else:
            out[key] = np.concatenate([p[key] for p in parts])
    return out
