"""Throughput of the Monte-Carlo study on a Ray cluster against the local backend.

::

    lucontrol report ray-scaling --n 10000                       # the local backend
    lucontrol report ray-scaling --n 10000 --address HOST:PORT   # the cluster at HOST:PORT

Prints one JSON object: flights per second and wall time, the cluster's CPUs and nodes, the
shards, the cost of an empty task (batched and alone), and the bytes one shard returns (pickled,
as Ray ships it). ``docs/distributed/two_node.sh`` runs it on one machine as two Ray nodes.
"""

from __future__ import annotations

import pickle

from benchmarks.distributed import (
    _monte_carlo_shard,
    cluster_cpus,
    ray_monte_carlo,
    ray_session,
    task_overhead_s,
)
from benchmarks.monte_carlo import batched_monte_carlo


def measure_local(n: int, policy: str, seed: int) -> dict:
    """The local backend: one batched env on this machine's threads."""
    batched_monte_carlo(8, policy, seed)  # compiled code loaded before timing
    r = batched_monte_carlo(n, policy, seed)
    return {"backend": "local", **_rates(r), "threads": _threads()}


def measure_ray(n: int, policy: str, seed: int, address: str, shard_size: int | None) -> dict:
    """The cluster at ``address``: a warm-up run (every worker loads the compiled code), the
    timed run, the empty-task cost and one shard's returned bytes."""
    with ray_session(address) as ray:
        cpus = cluster_cpus(ray)
        ray_monte_carlo(4 * cpus, policy, seed, shard_size=2)
        r = ray_monte_carlo(n, policy, seed, shard_size=shard_size)
        overhead = task_overhead_s()
        one = ray.get(
            ray.remote(_monte_carlo_shard)
            .options(num_cpus=1)
            .remote(0, 0, r["shard_size"], policy, seed, r["env_id"], None)
        )
    return {
        "backend": "ray",
        **_rates(r),
        "cluster_cpus": r["cluster_cpus"],
        "nodes": r["nodes"],
        "shards": r["shards"],
        "shard_size": r["shard_size"],
        "shard_fly_s": round(r["shard_fly_s"], 2),
        "task_overhead_s": {k: round(v, 5) for k, v in overhead.items()},
        "bytes_per_shard": len(pickle.dumps(one)),
    }


def _rates(r: dict) -> dict:
    keys = ("n_flights", "E_bar_mean_ft", "failure_rate")
    return {
        "wall_time_s": round(r["wall_time_s"], 2),
        "flights_per_s": round(r["flights_per_s"], 1),
        **{k: r[k] for k in keys},
    }


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())
