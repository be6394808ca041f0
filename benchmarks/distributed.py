"""The Monte-Carlo study and the leaderboard on a Ray cluster (extra ``[distributed]``).

Without an address an embedded Ray instance is started on this machine (and stopped at the end;
on Linux a ``benchmarks.ray_watchdog`` ends its processes if the driver is killed);
with one (``ray start --head`` prints it, e.g. ``10.0.0.1:6379``) the driver joins that cluster.
Every node needs this package installed the same way (same version, same tables).

Monte-Carlo: the N flights are cut into shards of consecutive flights ``[a, a + m)``; each shard
is one Ray task that flies its flights at once in one batched vector env, reset with those
flights' own seeds (``lucontrol_env.tasks.scenarios.study_flight_seeds`` of the study seed,
flights ``a .. a + m - 1``), so flight a + i of a shard is flight a + i of the local run, bit for
bit; the driver
concatenates the shards in flight order and computes the statistics with the local study's own
``benchmarks.monte_carlo.flight_statistics``, so they equal the local ones for any number of
workers and shards. A task whose worker process or node dies is re-run by Ray (``max_retries``);
the driver takes every result as soon as its task finishes, so a finished shard is never flown
again.

Leaderboard: one task per (entry, suite), flying that pair's chunks exactly as a local worker
does (``benchmarks.leaderboard.flights.fly_task``); the outputs go through the same
``benchmarks.leaderboard.runner.assemble``, so the numbers equal the local ones.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from benchmarks import ray_watchdog
from benchmarks.leaderboard.config import suite_cases
from benchmarks.leaderboard.flights import fly_task, worker_init
from benchmarks.leaderboard.runner import assemble, leaderboard_tasks
from benchmarks.monte_carlo import POLICIES, batched_monte_carlo, flight_statistics

#: The Ray minor version the extra pins and the tests run on.
RAY_VERSION = "2.60"
BACKENDS = ("local", "ray")
#: A Monte-Carlo shard holds at most this many flights (a batched env is fastest at thousands).
MAX_SHARD_FLIGHTS = 5_000
#: Shards per CPU of the cluster when the shard size is not given (load balance vs. overhead).
SHARDS_PER_CPU = 2
#: How often a lost task is re-run before the run fails.
MAX_RETRIES = 3


def require_ray() -> Any:
    """The ``ray`` module.

    Raises:
        ImportError: Ray is not installed (one line: how to install it).
    """
    try:
        import ray
    except ImportError:
        raise ImportError(
            f"--backend ray needs Ray {RAY_VERSION}: pip install 'lucontrol[distributed]'"
        ) from None
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[Any]:
    """Ray, initialised for the block: the running instance if this process has one, else the
    cluster at ``address``, else an embedded instance with ``num_cpus`` CPUs (default: all);
    shut down at the end only if started here.

    Raises:
        ImportError: Ray is not installed.
        ValueError: ``address`` names no reachable cluster.
    """
    import logging

    if address and "RAY_AUTH_MODE" not in os.environ and _auth_token_available():
        # `ray start` turns on Ray's token authentication; a driver sends the token only in
        # token mode, which Ray reads when it is imported.
        os.environ["RAY_AUTH_MODE"] = "token"
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
    kwargs: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
    if address:
        kwargs["address"] = address
    else:
        # "local": a new instance even if a `ray start` cluster runs on this machine (which a
        # plain ray.init() would join).
        kwargs.update(address="local", num_cpus=num_cpus, include_dashboard=False)
    try:
        context = ray.init(**kwargs)
    except (ConnectionError, RuntimeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(
            f"cannot join the Ray cluster at {address!r}: {first} (a cluster started with "
            "'ray start' needs its token in ~/.ray/auth_token or RAY_AUTH_TOKEN)"
        ) from None
    watchdog = None
    try:
        if not address:  # the embedded instance's processes end with this one, however it ends
            watchdog = _start_watchdog(context.address_info["session_dir"])
        yield ray
    finally:
        ray.shutdown()
        _stop_watchdog(watchdog)


def _start_watchdog(session_dir: str) -> subprocess.Popen[bytes] | None:
    """The ``benchmarks.ray_watchdog`` of the embedded instance whose session directory is
    ``session_dir`` (Linux only: ``None`` elsewhere); its stdin is a pipe only this process
    writes to."""
    if not sys.platform.startswith("linux"):
        return None
    return subprocess.Popen(
        [sys.executable, "-I", "-S", ray_watchdog.__file__, session_dir],
        stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def _stop_watchdog(watchdog: subprocess.Popen[bytes] | None) -> None:
    """Tell the watchdog the session ended normally (one byte), and wait for it to exit."""
    if watchdog is None or watchdog.stdin is None:
        return
    with contextlib.suppress(OSError):
        watchdog.stdin.write(b"0")
        watchdog.stdin.close()
    try:
        watchdog.wait(timeout=10)
    except subprocess.TimeoutExpired:
        watchdog.kill()
        watchdog.wait()


def _auth_token_available() -> bool:
    """A Ray authentication token is set (``RAY_AUTH_TOKEN``) or on disk (``RAY_AUTH_TOKEN_PATH``,
    else ``~/.ray/auth_token``)."""
    from pathlib import Path

    if os.environ.get("RAY_AUTH_TOKEN"):
        return True
    path = os.environ.get("RAY_AUTH_TOKEN_PATH") or Path.home() / ".ray" / "auth_token"
    return Path(path).is_file()


def cluster_cpus(ray: Any) -> int:
    """CPUs of the running cluster (at least 1)."""
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def shard_bounds(n: int, shard_size: int) -> list[tuple[int, int]]:
    """``(first_flight, n_flights)`` of each shard: consecutive flights, every one exactly once.

    Raises:
        ValueError: ``n`` or ``shard_size`` is not a positive integer.
    """
    for name, v in (("n", n), ("shard_size", shard_size)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer; got {v!r}")
    return [(a, min(shard_size, n - a)) for a in range(0, int(n), int(shard_size))]


def default_shard_size(n: int, cpus: int) -> int:
    """``ceil(n / (SHARDS_PER_CPU * cpus))`` flights, at most ``MAX_SHARD_FLIGHTS``."""
    return max(1, min(MAX_SHARD_FLIGHTS, math.ceil(n / (SHARDS_PER_CPU * max(1, cpus)))))


def _log_attempt(path: str | None, **record: Any) -> None:
    """Append one JSON line (one ``write`` on an ``O_APPEND`` file: lines never interleave)."""
    if path is None:
        return
    line = (json.dumps(record) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def _task_threads(ray: Any) -> None:
    """Run the compiled step on as many threads as the task was given CPUs (1 by default)."""
    import numba

    cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", 1.0)
    numba.set_num_threads(max(1, min(int(cpus), getattr(numba.config, "NUMBA_NUM_THREADS", 1))))


def _monte_carlo_shard(
    index: int, first: int, count: int, policy: str, seed: int, env_id: str, log: str | None
) -> dict[str, Any]:
    """Ray task: flights ``first .. first + count - 1`` of the study (see the module docstring)."""
    import ray

    _task_threads(ray)
    who = {"shard": index, "pid": os.getpid(), "node": ray.get_runtime_context().get_node_id()}
    _log_attempt(log, event="start", **who)
    t0 = time.perf_counter()
    r = batched_monte_carlo(count, policy, seed, env_id, per_flight=True, first=first)
    f = r["flights"]
    merged = set(flight_statistics(np.zeros(1), np.zeros(1), np.zeros(1, dtype=bool)))
    merged |= {"flights", "n_flights", "seed", "steps", "wall_time_s", "flights_per_s"}
    merged |= {"aircraft_steps_per_s"}
    out = {
        "meta": {k: v for k, v in r.items() if k not in merged},  # env, policy, interval, ...
        "index": index,
        "first": first,
        "count": count,
        "steps": r["steps"],
        "fly_s": time.perf_counter() - t0,
        "E_bar_ft": np.asarray(f["E_bar_ft"], dtype=float),
        "E_max_ft": np.asarray(f["E_max_ft"], dtype=float),
        "failed": np.asarray(f["failed"], dtype=bool),
        "flight_seeds": list(f["seed"]),
        **who,
    }
    _log_attempt(log, event="done", **who)
    return out


def ray_monte_carlo(
    n: int = 10_000,
    policy: str = "lu3",
    seed: int = 0,
    env_id: str = "LuClimb-v0",
    *,
    address: str | None = None,
    shard_size: int | None = None,
    progress: bool = False,
    per_flight: bool = False,
    max_retries: int = MAX_RETRIES,
    attempt_log: str | None = None,
) -> dict[str, Any]:
    """``benchmarks.monte_carlo.batched_monte_carlo`` on Ray: the same keys and the same
    statistics (flight for flight), plus ``backend``, ``cluster_cpus``, ``shards``,
    ``shard_size``, ``nodes`` (distinct nodes that flew a shard) and ``shard_fly_s`` (sum of the
    shards' flying time; ``cluster_cpus * wall_time_s - shard_fly_s`` is what scheduling, start-up
    and idle CPUs cost).

    Args:
        address: A Ray cluster to join; ``None`` starts an embedded instance.
        shard_size: Flights per task; default ``default_shard_size`` of the cluster's CPUs.
        max_retries: Re-runs of a task whose worker died.
        attempt_log: If given, a file that gets one JSON line as each shard attempt starts and
            one as it finishes (``event``, ``shard``, ``pid``, ``node``): the audit of retries.

    Raises:
        ValueError: As the local study, or a bad ``shard_size`` / ``address``.
        ImportError: Ray is not installed.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer; got {n!r}")
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}; got {policy!r}")
    if shard_size is not None:
        shard_bounds(1, shard_size)
    with ray_session(address) as ray:
        cpus = cluster_cpus(ray)
        size = int(shard_size) if shard_size is not None else default_shard_size(int(n), cpus)
        bounds = shard_bounds(int(n), size)
        remote = ray.remote(_monte_carlo_shard).options(
            num_cpus=1, max_retries=max_retries, retry_exceptions=False,
            name="monte_carlo_shard",
        )  # fmt: skip
        start = time.perf_counter()
        pending = {
            remote.remote(k, a, m, policy, int(seed), env_id, attempt_log): k
            for k, (a, m) in enumerate(bounds)
        }
        shards: list[dict[str, Any] | None] = [None] * len(bounds)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=int(n), desc=f"monte carlo {policy} (ray)", unit="flight")
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                k = pending.pop(ref)
                shards[k] = ray.get(ref)
                del ref
                if bar is not None:
                    bar.update(bounds[k][1])
        wall_s = time.perf_counter() - start
        if bar is not None:
            bar.close()
    done = [s for s in shards if s is not None]
    e_bar = np.concatenate([s["E_bar_ft"] for s in done])
    e_max = np.concatenate([s["E_max_ft"] for s in done])
    failed = np.concatenate([s["failed"] for s in done])
    seeds = [flight_seed for s in done for flight_seed in s["flight_seeds"]]
    steps = max(s["steps"] for s in done)
    out: dict[str, Any] = {
        "policy": policy,
        "env_id": env_id,
        "n_flights": int(n),
        "seed": int(seed),
        "steps": steps,
        "wall_time_s": wall_s,
        "flights_per_s": n / wall_s,
        "aircraft_steps_per_s": n * steps / wall_s,
        **flight_statistics(e_bar, e_max, failed),
        "backend": "ray",
        "cluster_cpus": cpus,
        "shards": len(bounds),
        "shard_size": size,
        "nodes": len({s["node"] for s in done}),
        "shard_fly_s": float(sum(s["fly_s"] for s in done)),
    }
    for k, v in done[0]["meta"].items():  # what the local study also reports (control interval)
        out.setdefault(k, v)
    if per_flight:
        out["flights"] = {
            "seed": seeds,
            "E_bar_ft": e_bar.tolist(),
            "E_max_ft": e_max.tolist(),
            "failed": failed.tolist(),
        }
    return out


# ------------------------------------------------------------------------------------ leaderboard
def _leaderboard_pair(chunks: list[tuple[int, tuple[str, str, str, list[Any]]]]) -> list[Any]:
    """Ray task: every chunk of one (entry, suite), as a local worker flies them."""
    import ray

    _task_threads(ray)
    worker_init()
    return [(i, fly_task(t)) for i, t in chunks]


def ray_leaderboard(cfg: Any, *, address: str | None = None, progress: bool = True) -> Any:
    """``benchmarks.leaderboard.runner.run_leaderboard`` with one Ray task per (entry, suite).

    Raises:
        ImportError: Ray is not installed.
        ValueError: A bad ``address``.
    """
    from tqdm import tqdm

    cases = suite_cases(cfg)
    tasks = leaderboard_tasks(cfg, cases)
    pairs: dict[tuple[str, str], list[tuple[int, Any]]] = {}
    for i, t in enumerate(tasks):
        pairs.setdefault((t[0], t[1]), []).append((i, t))
    outputs: list[Any] = [None] * len(tasks)
    bar = tqdm(total=sum(len(t[3]) for t in tasks), desc="leaderboard (ray)", unit="flight",
               disable=not progress)  # fmt: skip
    with ray_session(address) as ray:
        remote = ray.remote(_leaderboard_pair).options(
            num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False, name="leaderboard_pair"
        )
        # Largest pairs first, as the local pool orders its chunks.
        order = sorted(pairs, key=lambda k: -sum(len(t[3]) for _, t in pairs[k]))
        pending = {remote.remote(pairs[k]): k for k in order}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                pending.pop(ref)
                for i, out in ray.get(ref):
                    outputs[i] = out
                    bar.update(len(tasks[i][3]))
    bar.close()
    return assemble(cfg, cases, tasks, outputs)


def task_overhead_s(n_tasks: int = 200, address: str | None = None) -> dict[str, float]:
    """Round-trip cost of an empty Ray task on the cluster: ``n_tasks`` no-op tasks submitted at
    once (after a warm-up), wall time per task, and the latency of one task alone (median of 20)."""
    with ray_session(address) as ray:

        def noop(x: int) -> int:
            return x

        remote = ray.remote(noop).options(num_cpus=1)
        ray.get([remote.remote(i) for i in range(2 * cluster_cpus(ray))])
        t0 = time.perf_counter()
        ray.get([remote.remote(i) for i in range(n_tasks)])
        batch = (time.perf_counter() - t0) / n_tasks
        single = []
        for i in range(20):
            t0 = time.perf_counter()
            ray.get(remote.remote(i))
            single.append(time.perf_counter() - t0)
    return {"per_task_s_batched": batch, "single_task_latency_s": float(np.median(single))}
