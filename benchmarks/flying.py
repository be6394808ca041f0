"""Flying one policy on N aircraft of one env configuration at once, through the vector env.

``fly_batch`` resets the N lanes of a ``LuVectorEnv``
with one seed and one set of reset options per flight, then steps them in lockstep with one
batched SB3-style ``predict`` per step until every flight has ended, and returns each flight's
metrics (the vector env's ``episode_summaries``, the single env's ``info["episode_metrics"]``).
A lane that ends is autoreset by the vector env and flies on uncounted, so every step still moves
all N. Vector-env lanes are bit for bit single envs with the same seed, options and actions, so
the flights are those of N single envs. The leaderboard, the Monte-Carlo study and the shipped
agents' evaluation fly through it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.envs.vector_env import LuVectorEnv
from lucontrol_env.model.state import IH


class BatchRefused(Exception):
    """The policy's ``predict`` failed on the batch of first observations (it may take one
    observation at a time; fly it with ``one_at_a_time``)."""


def policy_control_dt_s(policy: Any) -> float:
    """The control interval a policy flies at: its ``control_dt_s`` if set, else the env's default."""
    dt = getattr(policy, "control_dt_s", None)
    return float(dt) if dt else DEFAULT_CONTROL_DT_S


@dataclass
class Flights:
    """What ``fly_batch`` returns, in lane order.

    Attributes:
        metrics: Each flight's episode metrics (its first episode).
        steps: Control steps each flight flew.
        vector_steps: Steps of the vector env until every flight had ended.
        predict_s: Wall time spent in ``predict`` (s).
        fly_s: Wall time of the flights from the first step to the last (s).
        history: With ``history_points``: each flight's ``(time_s, altitude_error_ft)`` arrays,
            the start, every ``stride``-th step and the last step.
        call_s_per_lane: Each ``predict`` call's wall time divided by the lanes it computed
            (s), one entry per vector step.
    """

    metrics: list[dict[str, Any]]
    steps: np.ndarray
    vector_steps: int
    predict_s: float
    fly_s: float
    history: list[tuple[np.ndarray, np.ndarray]] | None = None
    call_s_per_lane: np.ndarray = field(default_factory=lambda: np.zeros(0))


def fly_batch(
    policy: Any,
    venv: LuVectorEnv,
    seeds: Sequence[int | None],
    options: Sequence[dict[str, Any] | None] | None = None,
    *,
    one_at_a_time: bool = False,
    episode_start: bool = True,
    predict_kwargs: dict[str, Any] | None = None,
    history_points: int | None = None,
    on_end: Callable[[int], None] | None = None,
) -> Flights:
    """Fly ``policy`` on every lane of ``venv`` until each lane's first episode has ended.

    Args:
        policy: Has ``predict(observations, ...) -> (actions, state)`` (SB3's signature).
        venv: The vector env; one lane per flight.
        seeds: One reset seed per flight.
        options: One dict of reset options (``perturbation``, ``wind``, ``aero_scale``) per
            flight, or ``None`` for the env's own.
        one_at_a_time: ``predict`` takes one observation (shape (40,)); needs one lane.
        episode_start: Pass SB3's ``state`` and ``episode_start`` to ``predict``.
        predict_kwargs: Further ``predict`` keyword arguments (e.g. ``deterministic``).
        history_points: Keep each flight's altitude error at about this many points.
        on_end: Called after each step with the number of flights that ended at it.

    Raises:
        BatchRefused: At the first step of a batch, ``predict`` raised ValueError, TypeError or
            RuntimeError, or its actions were not one row per flight.
        RuntimeError: A flight did not end within the env's episode length.
    """
    n = venv.num_envs
    if one_at_a_time and n != 1:
        raise ValueError(f"one_at_a_time needs a vector env of one lane; got {n}")
    obs = _reset(venv, list(seeds), options)
    reference = venv.reference
    stride = max(1, math.ceil(venv.max_episode_steps / history_points)) if history_points else 0
    hist: list[list[tuple[float, float]]] = [[] for _ in range(n)]
    if stride:
        _record(hist, venv, reference, np.arange(n))
    metrics: list[dict[str, Any]] = [{} for _ in range(n)]
    done = np.zeros(n, dtype=bool)
    starts = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    kwargs = dict(predict_kwargs or {})
    state = None
    step = 0
    predict_s = 0.0
    calls: list[float] = []
    start = time.perf_counter()
    while not done.all():
        if episode_start:
            kwargs.update(state=state, episode_start=starts[:1] if one_at_a_time else starts)
        tic = time.perf_counter()
        try:
            a, state = policy.predict(obs[0] if one_at_a_time else obs, **kwargs)
            actions = np.asarray(a, dtype=np.float64).reshape(n, 2)
        except (ValueError, TypeError, RuntimeError) as exc:
            if one_at_a_time or step > 0:
                raise
            raise BatchRefused(str(exc)) from exc
        took = time.perf_counter() - tic
        predict_s += took
        calls.append(took / n)
        if done.any():  # a flight that ended flies on uncounted: its action must only be finite
            actions[done & ~np.isfinite(actions).all(axis=1)] = 0.0
        steps[~done] += 1
        starts[:] = False
        step += 1
        obs, _, terminated, truncated, _ = venv.step(actions)
        ended = (terminated | truncated) & ~done
        if stride:
            recorded = ~done if step % stride == 0 else ended  # the flights of this step
            _record(hist, venv, reference, np.flatnonzero(recorded))
        for i in np.flatnonzero(ended):
            metrics[int(i)] = dict(venv.episode_summaries[int(i)])
        done |= ended
        if on_end is not None:
            on_end(int(ended.sum()))
        if step > venv.max_episode_steps + 1:
            left = int((~done).sum())
            raise RuntimeError(f"{left} flights did not end in {venv.max_episode_steps} steps")
    fly_s = time.perf_counter() - start
    history = None
    if stride:
        history = [
            (np.array([r[0] for r in rows]), np.array([r[1] for r in rows])) for rows in hist
        ]
    return Flights(metrics, steps, step, predict_s, fly_s, history, np.asarray(calls))


def _reset(
    venv: LuVectorEnv, seeds: list[int | None], options: Sequence[dict[str, Any] | None] | None
) -> np.ndarray:
    """Reset every lane with its seed and options: all at once when the options are the same,
    else one masked reset per distinct set of options."""
    n = venv.num_envs
    if len(seeds) != n:
        raise ValueError(f"{n} lanes need {n} seeds; got {len(seeds)}")
    opts = [dict(o or {}) for o in (options if options is not None else [None] * n)]
    if len(opts) != n:
        raise ValueError(f"{n} lanes need {n} sets of options; got {len(opts)}")
    groups: dict[str, list[int]] = {}
    for i, o in enumerate(opts):
        groups.setdefault(repr(sorted(o.items())), []).append(i)
    if len(groups) == 1:
        obs, _ = venv.reset(seed=seeds, options=opts[0])
        return obs
    for lanes in groups.values():
        mask = np.zeros(n, dtype=bool)
        mask[lanes] = True
        obs, _ = venv.reset(seed=seeds, options={**opts[lanes[0]], "reset_mask": mask})
    return obs


def _record(
    hist: list[list[tuple[float, float]]], venv: LuVectorEnv, reference: Any, lanes: Any
) -> None:
    """Append the time and altitude error of ``lanes`` to their histories."""
    if len(lanes) == 0:
        return
    t, h = venv.time_s, venv.state[:, IH]
    for i in lanes:
        ti = float(t[i])
        hist[int(i)].append((ti, float(h[i] - reference.at(ti)[0][IH])))
