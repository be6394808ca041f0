"""Speed benchmark: every figure is measured in this process beside a reference run.

* Single env: random-action steps per second (resets included) of a Lu env against Gymnasium's
  ``Pendulum-v1``, both through ``gym.make`` with the default wrappers, each timed over the same
  wall-clock budget after a warm-up, best of ``repeats``; the ratio is what carries across machines.
* Batched: aircraft-steps per second of ``LuVectorEnv`` at N = 1, 8,
  64, 1,024 and 8,192 (random actions, autoreset included) with its memory per environment, beside
  Gymnasium's ``SyncVectorEnv`` of the same env at the same N. The rate of the fastest single
  step is given too: on a machine shared with other work it estimates the idle machine's rate.
* Training: Stable-Baselines3 PPO steps per second on the Lu env against ``Pendulum-v1`` with the
  same hyperparameters and ``DummyVecEnv`` size (and on the batched env through the SB3 adapter).
* Controllers: control evaluations per second of Lu I, II and III, one observation and a batch,
  beside the batched env's aircraft-steps per second at the same N (when ``baselines.lu`` provides
  ``benchmark_control_rate``).
"""

from __future__ import annotations

import gc
import platform
import time
import tracemalloc
from collections.abc import Callable
from functools import partial
from typing import Any, cast

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401  (registers the ids)
from baselines.lu import benchmark_control_rate
from benchmarks.monte_carlo import batched_monte_carlo
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.envs.vector_env import make_vector_env

BATCH_SIZES = (1, 8, 64, 1024, 8192)
QUICK_BATCH_SIZES = (1, 8, 64, 1024)
#: Longest wall time spent on one SyncVectorEnv measurement (large N steps slowly).
SYNC_MAX_SECONDS = 3.0
CONTROLLERS = ("lu1", "lu2", "lu3")


def default_env_id() -> str:
    """``LuClimb-v0`` when its reference data is built, else ``LuChallenge1-v0``."""
    try:
        gym.make("LuClimb-v0")
    except Exception:  # the climb reference is data built by `lucontrol trajopt`
        return "LuChallenge1-v0"
    return "LuClimb-v0"


def steps_per_second(env: gym.Env, seconds: float, seed: int = 0) -> float:
    """Random-action steps per second of ``env`` over about ``seconds`` of wall time."""
    rng = np.random.default_rng(seed)
    space = cast(gym.spaces.Box, env.action_space)
    actions = rng.uniform(-1.0, 1.0, size=(4096, *space.shape)).astype(np.float32)
    high = space.high
    actions *= high
    env.reset(seed=seed)
    for i in range(200):  # warm-up (compilation, caches)
        _, _, term, trunc, _ = env.step(actions[i])
        if term or trunc:
            env.reset()
    n, start = 0, time.perf_counter()
    while True:
        for i in range(1024):
            _, _, term, trunc, _ = env.step(actions[(n + i) & 4095])
            if term or trunc:
                env.reset()
        n += 1024
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return n / elapsed


def single_env_benchmark(
    env_id: str = "LuClimb-v0", seconds: float = 2.0, repeats: int = 3
) -> dict[str, Any]:
    """Steps per second of ``env_id`` and of Pendulum-v1, and their ratio (best of ``repeats``)."""
    lu = gym.make(env_id)
    pendulum = gym.make("Pendulum-v1")
    lu_sps = max(steps_per_second(lu, seconds) for _ in range(repeats))
    pend_sps = max(steps_per_second(pendulum, seconds) for _ in range(repeats))
    return {
        "env_id": env_id,
        "lu_steps_per_s": lu_sps,
        "pendulum_steps_per_s": pend_sps,
        "ratio_to_pendulum": lu_sps / pend_sps,
    }


# ------------------------------------------------------------------------------------ batched
def vector_steps_per_second(
    venv: Any, seconds: float, seed: int = 0, min_steps: int = 3
) -> tuple[float, float]:
    """Environment steps per second (N per call) of a Gymnasium vector env under random actions.

    Ended environments autoreset as the vector env specifies, so resets are included.

    Returns:
        ``(mean, best)``: over the whole run, and from the fastest single call (on a busy machine
        the latter estimates what an idle one gives).
    """
    n = venv.num_envs
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, size=(8, n, 2)).astype(np.float32)
    venv.reset(seed=seed)
    venv.step(actions[0])  # warm-up (compilation, caches)
    calls, fastest, start = 0, float("inf"), time.perf_counter()
    while True:
        t0 = time.perf_counter()
        venv.step(actions[calls & 7])
        t1 = time.perf_counter()
        fastest = min(fastest, t1 - t0)
        calls += 1
        if t1 - start >= seconds and calls >= min_steps:
            return calls * n / (t1 - start), n / fastest


def _rss_bytes() -> int | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _measured_build(build: Callable[[], Any]) -> tuple[Any, dict[str, Any]]:
    """Build (and reset) an env under tracemalloc; memory it took and construction time."""
    gc.collect()
    rss0 = _rss_bytes()
    tracemalloc.start()
    start = time.perf_counter()
    env = build()
    env.reset(seed=0)
    built_s = time.perf_counter() - start
    traced, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss1 = _rss_bytes()
    rss = None if rss0 is None or rss1 is None else rss1 - rss0
    return env, {"construction_s": built_s, "traced_bytes": traced, "rss_delta_bytes": rss}


def batched_benchmark(
    env_id: str, sizes: tuple[int, ...] = BATCH_SIZES, seconds: float = 2.0
) -> list[dict[str, Any]]:
    """Aircraft-steps/s and memory of LuVectorEnv at each N, beside SyncVectorEnv at that N.

    Memory per environment is given three ways: bytes of the per-environment arrays
    (``memory_per_env_bytes``), and the marginal traced allocation and RSS growth per
    environment, ``(M(N) - M(1)) / (N - 1)`` (shared tables and reference excluded by the
    difference). ``parallel_fraction`` is the share of steps LuVectorEnv ran on several threads
    (it picks whichever of one or all threads is faster at the moment). SyncVectorEnv sub-environments share one reference (as LuVectorEnv's do) and
    are wrapped as ``gym.make`` wraps them; its large-N runs are capped at ``SYNC_MAX_SECONDS``.
    """
    rows: list[dict[str, Any]] = []
    one = partial(make_vector_env, 1, env_id=env_id)
    _measured_build(one)  # warm caches and imports
    _, base = _measured_build(one)
    for n in sizes:
        venv, mem = _measured_build(partial(make_vector_env, n, env_id=env_id))
        sps, best = vector_steps_per_second(venv, seconds)
        row: dict[str, Any] = {
            "n_envs": n,
            "aircraft_steps_per_s": sps,
            "aircraft_steps_per_s_fastest_step": best,
            "memory_per_env_bytes": venv.memory_per_env_bytes(),
            "construction_s": mem["construction_s"],
            "traced_bytes_per_env": _marginal(mem["traced_bytes"], base["traced_bytes"], n),
            "rss_bytes_per_env": _marginal(mem["rss_delta_bytes"], base["rss_delta_bytes"], n),
            "threads": venv.n_threads,
            "parallel_fraction": venv.parallel_fraction,
        }
        template = venv.config
        del venv
        sync, sync_mem = _measured_build(partial(_sync_vector_env, template, n))
        sync_sps, _ = vector_steps_per_second(sync, min(seconds, SYNC_MAX_SECONDS))
        row.update(
            {
                "sync_vector_steps_per_s": sync_sps,
                "sync_construction_s": sync_mem["construction_s"],
                "sync_traced_bytes_per_env": sync_mem["traced_bytes"] / n,
                "speedup_over_sync": sps / sync_sps,
            }
        )
        sync.close()
        del sync
        gc.collect()
        rows.append(row)
    return rows


def _marginal(total: int | None, base: int | None, n: int) -> float | None:
    if total is None or base is None or n <= 1:
        return None
    return (total - base) / (n - 1)


def _sync_vector_env(template: Any, n: int) -> gym.vector.SyncVectorEnv:
    """Gymnasium's SyncVectorEnv of n single envs flying the template's configuration."""
    from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker

    def make() -> gym.Env:
        env = LuFlightEnv(
            template.reference, control_dt_s=template.control_dt_s, airframe=template.airframe
        )
        return OrderEnforcing(PassiveEnvChecker(env))

    return gym.vector.SyncVectorEnv([make] * n)


# ------------------------------------------------------------------------------------ training
def ppo_benchmark(
    env_id: str, n_envs: int = 4, total_steps: int = 4096, torch_threads: int = 1
) -> dict[str, Any]:
    """SB3 PPO training steps per second on ``env_id`` and on Pendulum-v1 (same settings).

    Both run ``DummyVecEnv`` of ``n_envs`` ``gym.make`` environments with PPO's MLP policy,
    ``n_steps = total_steps / (2 n_envs)`` (two rollouts and updates), on the CPU with
    ``torch_threads`` threads (one is fastest for these small networks and least disturbed by a
    busy machine); the Lu env is also trained through the batched env's SB3 adapter.
    """
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv

        # The SB3 adapter's module imports Stable-Baselines3 (an optional library) at its top.
        from lucontrol_env.envs.sb3_vec import make_sb3_vec_env
    except ImportError as exc:
        return {"skipped": f"stable-baselines3 is not installed ({exc})"}

    n_steps = max(total_steps // (2 * n_envs), 16)

    def rate(vec_env: Any) -> float:
        model = PPO(
            "MlpPolicy", vec_env, n_steps=n_steps, batch_size=64, n_epochs=4, seed=0, device="cpu"
        )
        model.learn(total_timesteps=n_envs * n_steps)  # warm-up (first rollout, compilation)
        best = 0.0
        for _ in range(2):  # best of two: a busy machine only ever slows a run down
            start = time.perf_counter()
            model.learn(total_timesteps=total_steps, reset_num_timesteps=False)
            best = max(best, total_steps / (time.perf_counter() - start))
        return best

    threads = torch.get_num_threads()
    torch.set_num_threads(torch_threads)
    try:
        lu = rate(DummyVecEnv([lambda: gym.make(env_id)] * n_envs))
        pendulum = rate(DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n_envs))
        batched = rate(make_sb3_vec_env(env_id, n_envs, seed=0))
    finally:
        torch.set_num_threads(threads)
    return {
        "env_id": env_id,
        "n_envs": n_envs,
        "total_steps": total_steps,
        "torch_threads": torch_threads,
        "lu_steps_per_s": lu,
        "pendulum_steps_per_s": pendulum,
        "ratio_to_pendulum": lu / pendulum,
        "lu_batched_adapter_steps_per_s": batched,
    }


# ------------------------------------------------------------------------------------ controllers
def control_benchmark(
    batched: list[dict[str, Any]], seconds: float = 1.0, sizes: tuple[int, ...] = (1, 8192)
) -> dict[str, Any]:
    """Control evaluations per second of Lu I, II, III at each N, beside the env's rate at that N."""
    env_rate = {row["n_envs"]: row["aircraft_steps_per_s"] for row in batched}
    rows = []
    for name in CONTROLLERS:
        for n in sizes:
            try:
                evals = float(benchmark_control_rate(name, n, seconds))
            except Exception as exc:  # a controller that fails is reported, not fatal
                rows.append({"controller": name, "n_envs": n, "error": str(exc).splitlines()[0]})
                continue
            ref = env_rate.get(n)
            rows.append(
                {
                    "controller": name,
                    "n_envs": n,
                    "evaluations_per_s": evals,
                    "env_aircraft_steps_per_s": ref,
                    "ratio_to_env_step": evals / ref if ref else None,
                }
            )
    return {"rows": rows}


def extended_benchmarks(seconds: float = 2.0, quick: bool = False) -> dict[str, Any]:
    """Everything beyond the single-env figure (``lucontrol bench`` calls it).

    Args:
        seconds: Timing budget per measurement.
        quick: Smaller N and a shorter PPO run (for a fast check).
    """
    env_id = default_env_id()
    sizes = QUICK_BATCH_SIZES if quick else BATCH_SIZES
    batched = batched_benchmark(env_id, sizes, seconds)
    return {
        "env_id": env_id,
        "batched": batched,
        "ppo": ppo_benchmark(env_id, total_steps=1024 if quick else 4096),
        "control": control_benchmark(batched, min(seconds, 1.0), (1, sizes[-1])),
        "monte_carlo": monte_carlo_benchmark(env_id, 256 if quick else MONTE_CARLO_FLIGHTS),
        "cold_start": {"skipped": "quick run"} if quick else cold_start_benchmark(),
    }


#: The command whose first run (empty compile cache) ``cold_start_benchmark`` times.
COLD_START_COMMAND = ("fly", "LuClimb-v0", "--policy", "lu3")


def cold_start_benchmark(timeout_s: float = 900.0, runs: int = 3) -> dict[str, Any]:
    """Wall and CPU time of ``lucontrol fly LuClimb-v0 --policy lu3`` with an empty compile cache
    (a fresh install's first run, compiling the flight model and Lu III), ``runs`` times, each in
    a new empty cache, then once warm; the medians are reported with every run.

    Each run is a fresh process with ``LUCONTROL_NUMBA_CACHE`` pointing at a new temporary
    directory; CPU time is the child's user + system time, its second compile process included
    (``lucontrol_env.envs.compile_ahead``): what the compile costs, whatever else the machine
    runs.
    """
    import os
    import resource
    import subprocess
    import sys
    import tempfile

    def timed(env: dict[str, str], label: str) -> tuple[float, float] | str:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "benchmarks.cli", *COLD_START_COMMAND],
                env=env, capture_output=True, text=True, timeout=timeout_s,
            )  # fmt: skip
        except subprocess.TimeoutExpired:
            return f"the {label} run took over {timeout_s:g} s"
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            return f"the {label} run failed: {last}"
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return wall, cpu

    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",)}
    walls: list[float] = []
    cpus: list[float] = []
    warm: tuple[float, float] | str = "not run"
    for run in range(runs):
        with tempfile.TemporaryDirectory(prefix="lucontrol-cold-") as cache:
            env = {**base, "LUCONTROL_NUMBA_CACHE": cache}
            cold = timed(env, "cold")
            if isinstance(cold, str):
                return {"skipped": cold}
            walls.append(cold[0])
            cpus.append(cold[1])
            if run == runs - 1:
                warm = timed(env, "warm")
    if isinstance(warm, str):
        return {"skipped": warm}
    return {
        "command": "lucontrol " + " ".join(COLD_START_COMMAND),
        "cold_wall_s": float(np.median(walls)),
        "cold_cpu_s": float(np.median(cpus)),
        "cold_wall_runs_s": walls,
        "warm_wall_s": warm[0],
        "warm_cpu_s": warm[1],
        "cpus": len(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else os.cpu_count(),
    }


#: Flights of the benchmark's Monte-Carlo study.
MONTE_CARLO_FLIGHTS = 10_000


def monte_carlo_benchmark(env_id: str, n: int) -> dict[str, Any]:
    """Wall time of ``n`` randomised Lu III flights, batched (``benchmarks.monte_carlo``)."""
    try:
        return batched_monte_carlo(n, "lu3", 0, env_id)
    except ImportError as exc:
        return {"skipped": f"the Lu controllers are not available ({exc})"}


def machine_info() -> dict[str, Any]:
    """What the numbers were measured on (and how busy the machine was)."""
    import os

    import numba

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": _cpu_model() or platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "load_average_1min": load[0] if load else None,
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
    }


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        return None
    return None
