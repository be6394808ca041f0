"""One entry's flights on one chunk of a suite: the env at the entry's control interval, the
policy for it, the flights in lockstep with one batched ``predict`` per step, and the entry's
``predict`` time per control step."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401 - registers the ids
from baselines.registry import make_policy
from benchmarks.leaderboard.config import DEFAULT_CONTROL_DT_S, HISTORY_POINTS
from lucontrol_env.model.state import IH


@dataclass
class FlightResult:
    """One flight's metrics and (downsampled) altitude-error history."""

    case: str
    metrics: dict[str, Any]
    time_s: np.ndarray = field(repr=False)
    altitude_error_ft: np.ndarray = field(repr=False)
    #: Control steps flown, and the chunk's ``predict`` time per flight-step (s); see
    #: :mod:`benchmarks.leaderboard.runner`.
    steps: int = 0
    policy_s_per_step: float = 0.0

    @property
    def failed(self) -> bool:
        """Crashed or departed."""
        return bool(self.metrics["crashed"] or self.metrics["departed"])


def worker_init() -> None:
    """Process-pool initializer: one torch thread per worker (if torch is installed)."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _make_env(env_id: str, control_dt_s: float, env_args: dict[str, Any] | None = None) -> Any:
    return gym.make(env_id, control_dt_s=control_dt_s, **dict(env_args or {})).unwrapped


def resolve_entry(
    spec: str, env_id: str, env_args: dict[str, Any] | None = None
) -> tuple[Any, Any, float]:
    """Build ``(policy, env, control_dt_s)`` for one entry on one env id: the env at the policy's
    control interval (``policy.control_dt_s`` if set, else the default) and the policy for it.

    Raises:
        ValueError: The spec names nothing, or the policy cannot fly this env (e.g. open-loop on
            a reference without stored controls).
    """
    env = _make_env(env_id, DEFAULT_CONTROL_DT_S, env_args)
    policy = make_policy(spec, env_id, env)
    dt = getattr(policy, "control_dt_s", None)
    dt = float(dt) if dt else DEFAULT_CONTROL_DT_S
    if not math.isclose(dt, env.control_dt_s):
        env = _make_env(env_id, dt, env_args)
        policy = make_policy(spec, env_id, env)
    return policy, env, dt


def _history_row(env: Any) -> tuple[float, float]:
    t = env.time_s
    return t, float(env.state[IH] - env.reference.at(t)[0][IH])


def fly_cases(spec: str, env_id: str, cases: list[Any]) -> tuple[float, list[FlightResult]]:
    """Fly ``cases`` (all of ``env_id``) with one entry, in lockstep with batched predictions
    (falling back to one flight at a time if the policy does not take a batch).

    Returns:
        ``(control_dt_s, results)`` in the order of ``cases``.
    """
    # Cases of one chunk share their task arguments (point-to-point tasks; see leaderboard_tasks).
    env_args = dict(getattr(cases[0], "env_args", {}) or {}) if cases else {}
    policy, env0, dt = resolve_entry(spec, env_id, env_args)
    try:
        return dt, _fly_lockstep(policy, env0, env_id, dt, cases, env_args=env_args)
    except _NoBatch:
        out = []
        for case in cases:
            policy, env0, dt = resolve_entry(spec, env_id, env_args)
            out += _fly_lockstep(policy, env0, env_id, dt, [case], single=True, env_args=env_args)
        return dt, out


class _NoBatch(Exception):
    pass


def _fly_lockstep(
    policy: Any,
    env0: Any,
    env_id: str,
    dt: float,
    cases: list[Any],
    single: bool = False,
    env_args: dict[str, Any] | None = None,
) -> list[FlightResult]:
    envs = [env0] + [_make_env(env_id, dt, env_args) for _ in cases[1:]]
    n = len(cases)
    obs = np.stack([
        env.reset(seed=0, options=_options(case))[0] for env, case in zip(envs, cases, strict=True)
    ])  # fmt: skip
    stride = max(1, int(np.ceil(envs[0].max_episode_steps / HISTORY_POINTS)))
    hist: list[list[tuple[float, float]]] = [[_history_row(env)] for env in envs]
    metrics: list[dict[str, Any] | None] = [None] * n
    done = np.zeros(n, dtype=bool)
    starts = np.ones(n, dtype=bool)
    state = None
    step = 0
    policy_s = 0.0
    steps = np.zeros(n, dtype=np.int64)
    while not done.all():
        tic = time.perf_counter()
        try:
            if single:
                a, state = policy.predict(obs[0], state=state, episode_start=starts[:1])
                actions = np.asarray(a, dtype=np.float64).reshape(1, 2)
            else:
                a, state = policy.predict(obs, state=state, episode_start=starts)
                actions = np.asarray(a, dtype=np.float64).reshape(n, 2)
        except (ValueError, TypeError, RuntimeError) as exc:
            if single or step > 0:
                raise
            raise _NoBatch from exc
        policy_s += time.perf_counter() - tic
        steps[~done] += 1
        starts[:] = False
        step += 1
        for i, env in enumerate(envs):
            if done[i]:
                continue
            o, _, terminated, truncated, info = env.step(actions[i])
            obs[i] = o
            if step % stride == 0 or terminated or truncated:
                hist[i].append(_history_row(env))
            if terminated or truncated:
                done[i] = True
                metrics[i] = dict(info["episode_metrics"])
    per_step = policy_s / max(1, int(steps.sum()))
    return [
        FlightResult(case.name, m or {}, np.array([h[0] for h in rows]), np.array([h[1] for h in rows]),
                     int(k), per_step)
        for case, m, rows, k in zip(cases, metrics, hist, steps, strict=True)
    ]  # fmt: skip


def _options(case: Any) -> dict[str, Any]:
    return {
        "perturbation": dict(case.perturbation),
        "wind": case.wind,
        "aero_scale": case.aero_scale,
    }


def fly_task(args: tuple[str, str, str, list[Any]]) -> dict[str, Any]:
    """Process-pool task: fly one chunk; errors become an ``n/a`` reason."""
    spec, suite_name, env_id, cases = args
    try:
        dt, results = fly_cases(spec, env_id, cases)
        return {"ok": True, "control_dt_s": dt, "results": results}
    except Exception as exc:  # noqa: BLE001 - any failure of an entry is reported, not fatal
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return {"ok": False, "reason": f"{type(exc).__name__}: {first}"}
