"""Where one step's time goes: the compiled step, the env's Python around it, and the info.

Each figure is the mean time of one ``step`` over chunks of ``CHUNK`` steps holding the initial
controls (the flight does not end inside a chunk, so every call does a whole step); the flights
are restarted between chunks, outside the timing. For the single env the parts are the compiled
one-aircraft step (``step_one`` on the core's arrays), the
env's own ``step`` around it (per-step info included: the single env always builds it), and
Gymnasium's wrappers that ``gym.make`` adds. For the vector env at N aircraft they are the compiled
batched step (``step``), the vector env's ``step`` around it
without per-step info (the default), and the per-step info of ``step_info=True``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.sim.batch_kernel import step_one
from lucontrol_env.sim.layout import FLIGHT

#: Steps per timed chunk (shorter than any flight holding its initial controls).
CHUNK = 100
#: Vector-env sizes of the split.
SPLIT_SIZES = (1, 8)


def _time_per_call(step: Callable[[], Any], restart: Callable[[], Any], seconds: float) -> float:
    """Mean seconds per ``step()`` over chunks of ``CHUNK`` calls, ``restart()`` between them
    (untimed), for about ``seconds`` of timed calls."""
    restart()
    for _ in range(20):  # warm-up
        step()
    timed, calls = 0.0, 0
    while timed < seconds:
        restart()
        t0 = time.perf_counter()
        for _ in range(CHUNK):
            step()
        timed += time.perf_counter() - t0
        calls += CHUNK
    return timed / calls


def single_env_split(env_id: str, seconds: float = 0.5) -> dict[str, Any]:
    """The single env's step time split (microseconds): compiled, env, Gymnasium wrappers."""
    wrapped = gym.make(env_id)
    env = wrapped.unwrapped
    if not isinstance(env, LuFlightEnv):
        raise ValueError(f"{env_id} is not a LuControl env")
    wrapped.reset(seed=0)
    hold = np.array(env.core.flights[0, FLIGHT.previous_action])
    table, flights, obs = env.core.table.table, env.core.flights, env.core.obs

    def restart() -> None:
        wrapped.reset(seed=0)

    compiled = _time_per_call(lambda: step_one(table, flights, obs, hold), restart, seconds)
    own = _time_per_call(lambda: env.step(hold), restart, seconds)
    full = _time_per_call(lambda: wrapped.step(hold), restart, seconds)
    return {
        "env_id": env_id,
        "step_us": 1e6 * full,
        "compiled_us": 1e6 * compiled,
        "env_python_us": 1e6 * (own - compiled),
        "wrappers_us": 1e6 * (full - own),
    }


def vector_env_split(env_id: str, n: int, seconds: float = 0.5) -> dict[str, Any]:
    """The vector env's step time split at N = ``n`` (microseconds per call): compiled, Python
    wrapper, per-step info."""
    quiet = make_vector_env(n, env_id=env_id)
    loud = make_vector_env(n, env_id=env_id, step_info=True)
    quiet.reset(seed=0)
    hold = np.ascontiguousarray(quiet.core.flights[:, FLIGHT.previous_action])
    core = quiet.core
    compiled = _time_per_call(lambda: core.step(hold), lambda: quiet.reset(seed=0), seconds)
    wrapper = _time_per_call(lambda: quiet.step(hold), lambda: quiet.reset(seed=0), seconds)
    info = _time_per_call(lambda: loud.step(hold), lambda: loud.reset(seed=0), seconds)
    return {
        "n_envs": n,
        "step_us": 1e6 * wrapper,
        "step_with_info_us": 1e6 * info,
        "compiled_us": 1e6 * compiled,
        "python_us": 1e6 * (wrapper - compiled),
        "info_us": 1e6 * (info - wrapper),
    }


def step_split(env_id: str, seconds: float = 0.5) -> dict[str, Any]:
    """``single_env_split`` and ``vector_env_split`` at each of ``SPLIT_SIZES``."""
    return {
        "single": single_env_split(env_id, seconds),
        "vector": [vector_env_split(env_id, n, seconds) for n in SPLIT_SIZES],
    }
