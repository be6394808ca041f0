"""One entry's flights on one chunk of a suite: the env at the entry's control interval, the
policy for it, the flights in one vector env with one batched ``predict`` per step
(``benchmarks.flying.fly_batch``), and the entry's ``predict`` time per control step."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401 - registers the ids
from baselines.registry import make_policy
from benchmarks.flying import BatchRefused, fly_batch, policy_control_dt_s
from benchmarks.leaderboard.config import HISTORY_POINTS
from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.model.provenance import OtherModelWarning


@dataclass
class FlightResult:
    """One flight's metrics and (downsampled) altitude-error history."""

    case: str
    metrics: dict[str, Any]
    time_s: np.ndarray = field(repr=False)
    altitude_error_ft: np.ndarray = field(repr=False)
    #: Control steps flown, and the chunk's ``predict`` time per flight-step (s); see
    #: ``benchmarks.leaderboard.runner``.
    steps: int = 0
    policy_s_per_step: float = 0.0
    #: The chunk's compute time of single control steps (s), on its first flight only (empty on
    #: the others): the policy's own per-flight solve times where it keeps them
    #: (``policy.step_times_s``), else each ``predict`` call's time over its lanes.
    step_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def failed(self) -> bool:
        """Crashed or departed."""
        return bool(self.metrics["crashed"] or self.metrics["departed"])


def worker_init() -> None:
    """Process-pool initializer: one torch thread per worker (if torch is installed); an agent's
    note that it comes from other airframe tables is given once by the parent
    (``benchmarks.leaderboard.scoring.entry_info``), not by every worker."""
    warnings.filterwarnings("ignore", category=OtherModelWarning)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _make_env(env_id: str, control_dt_s: float, env_args: dict[str, Any] | None = None) -> Any:
    return gym.make(env_id, control_dt_s=control_dt_s, **dict(env_args or {})).unwrapped


def resolve_entry(
    spec: str,
    env_id: str,
    env_args: dict[str, Any] | None = None,
    make: Callable[[str, str, Any], Any] = make_policy,
) -> tuple[Any, float]:
    """Build ``(policy, control_dt_s)`` for one entry on one env id: the policy's control interval
    (``policy.control_dt_s`` if set, else the default) and the policy for the env at it, built by
    ``make(spec, env_id, env)`` (the registry's ``make_policy``, or a variant's factory).

    Raises:
        ValueError: The spec names nothing, or the policy cannot fly this env (e.g. open-loop on
            a reference without stored controls).
    """
    env = _make_env(env_id, DEFAULT_CONTROL_DT_S, env_args)
    policy = make(spec, env_id, env)
    dt = policy_control_dt_s(policy)
    if not math.isclose(dt, env.control_dt_s):
        env = _make_env(env_id, dt, env_args)
        policy = make(spec, env_id, env)
    return policy, dt


def fly_cases(
    spec: str,
    env_id: str,
    cases: list[Any],
    make: Callable[[str, str, Any], Any] = make_policy,
) -> tuple[float, list[FlightResult]]:
    """Fly ``cases`` (all of ``env_id``) with one entry (built by ``make``, see ``resolve_entry``)
    in one vector env, with batched predictions (falling back to one flight at a time if the
    policy does not take a batch).

    Returns:
        ``(control_dt_s, results)`` in the order of ``cases``.
    """
    # Cases of one chunk share their task arguments (point-to-point tasks; see leaderboard_tasks).
    env_args = dict(getattr(cases[0], "env_args", {}) or {}) if cases else {}
    policy, dt = resolve_entry(spec, env_id, env_args, make)
    try:
        return dt, _fly(policy, env_id, dt, cases, env_args)
    except BatchRefused:
        out = []
        for case in cases:
            policy, dt = resolve_entry(spec, env_id, env_args, make)
            out += _fly(policy, env_id, dt, [case], env_args, one_at_a_time=True)
        return dt, out


def _fly(
    policy: Any,
    env_id: str,
    dt: float,
    cases: list[Any],
    env_args: dict[str, Any],
    one_at_a_time: bool = False,
) -> list[FlightResult]:
    venv = make_vector_env(len(cases), env_id=env_id, control_dt_s=dt, **env_args)
    flights = fly_batch(
        policy, venv, [0] * len(cases), [_options(case) for case in cases],
        one_at_a_time=one_at_a_time, history_points=HISTORY_POINTS,
    )  # fmt: skip
    assert flights.history is not None
    per_step = flights.predict_s / max(1, int(flights.steps.sum()))
    own = getattr(policy, "step_times_s", None)
    samples = np.asarray(own, dtype=np.float64) if own else flights.call_s_per_lane
    out = [
        FlightResult(case.name, m, t, err, int(k), per_step)
        for case, m, (t, err), k in zip(
            cases, flights.metrics, flights.history, flights.steps, strict=True
        )
    ]
    if out:
        out[0].step_times_s = samples
    return out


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
