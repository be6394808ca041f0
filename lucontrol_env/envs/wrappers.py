"""The incremental action map and the ``Lu...Incremental-v0`` ids built with it.

``IncrementalAction`` is the action map the shipped agents were trained with; the ids
``Lu...Incremental-v0`` (``make_incremental_env``) build an env with it, so an agent's own env
is ``gym.make(id, control_dt_s=..., increment_gain=...)``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from lucontrol_env.sim.metrics import TIME_LIMIT_REASON
from lucontrol_env.sim.observation import OBS_SLICES

__all__ = [
    "INCREMENT_GAIN",
    "TIME_LIMIT_REASON",
    "IncrementalAction",
    "env_to_incremental_action",
    "incremental_to_env_action",
]

#: Largest change of the env action per step under ``IncrementalAction`` (full-scale units).
INCREMENT_GAIN = 0.2
_PREV = OBS_SLICES["previous_action"]


def incremental_to_env_action(
    observation: np.ndarray, action: np.ndarray, gain: float = INCREMENT_GAIN
) -> np.ndarray:
    """The env action of an incremental action: ``a_env = clip(a_prev + gain * clip(a, -1, 1),
    -1, 1)``, with ``a_prev`` the previous env action read from the observation (its ``previous_action`` block).
    Works on single observations (40,) and batches (N, 40)."""
    obs = np.asarray(observation, dtype=np.float32)
    a = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
    prev = obs[..., _PREV]
    return np.clip(prev + np.float32(gain) * a.reshape(prev.shape), -1.0, 1.0).astype(np.float32)


def env_to_incremental_action(
    observation: np.ndarray, env_action: np.ndarray, gain: float = INCREMENT_GAIN
) -> np.ndarray:
    """The incremental action that comes nearest an env action: ``a = clip((a_env - a_prev) /
    gain, -1, 1)``, with ``a_prev`` read from the observation as in ``incremental_to_env_action``,
    of which it is the inverse wherever the move is within ``gain`` (a larger move is cut to
    ``gain``). Single observations (40,) and batches (N, 40)."""
    obs = np.asarray(observation, dtype=np.float32)
    prev = obs[..., _PREV]
    target = np.clip(np.asarray(env_action, dtype=np.float32).reshape(prev.shape), -1.0, 1.0)
    return np.clip((target - prev) / np.float32(gain), -1.0, 1.0).astype(np.float32)


class IncrementalAction(gym.Wrapper):
    """The agent moves the controls instead of setting them (the ``Lu...Incremental-v0`` ids).

    The sections not given here are the plain env's (``LuFlightEnv``).

    ## Description

    The plain task with the action map the shipped agents were trained with. Every episode starts
    at the reference's initial (trim) control, so the zero action holds trim and exploration
    starts from a flyable aircraft, where an absolute action of zero would command mid-range
    throttle (77.5 deg) and accelerate the aircraft away from every reference. A policy trained
    so needs the same map at inference; ``baselines.sb3_loading`` applies it when the model's
    metadata records ``action_transform``.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: a change of the env action,
    ``a_env = clip(a_prev + gain * clip(a, -1, 1), -1, 1)`` (``incremental_to_env_action``, with
    ``a_prev`` the previous env action read from the observation): at most ``gain`` of full scale
    per step, at the default 0.2 4 deg of stabilator and 11.5 deg of throttle. NaN or infinite
    actions raise ``ValueError``.

    ## Arguments

    - ``increment_gain`` (the ids' argument; ``gain`` of the wrapper): the largest change of the
      env action per step, in (0, 2], default 0.2.
    - every argument of the plain env (``control_dt_s``, ``randomisation``, ...).

    Args:
        env: The env to wrap.
        gain: Largest change of the env action per step, in (0, 2].
    """

    def __init__(self, env: gym.Env, gain: float = INCREMENT_GAIN) -> None:
        super().__init__(env)
        g = _gain(gain)
        self.gain = g
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        env_action = incremental_to_env_action(self._obs, _checked_action(action), self.gain)
        obs, reward, terminated, truncated, info = self.env.step(env_action)
        self._obs = obs
        return obs, reward, terminated, truncated, info


def _checked_action(action: Any) -> np.ndarray:
    """An incremental action as a float64 array of two finite numbers (clipping would turn an
    infinity into a full-scale move and hide it).

    Raises:
        ValueError: Not two real numbers, or NaN or infinity among them.
    """
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"action must be two real numbers in [-1, 1] (changes of stabilator, throttle); "
            f"got {action!r}"
        ) from exc
    if a.size != 2:
        raise ValueError(
            f"action must have shape (2,) (changes of stabilator, throttle in [-1, 1]); "
            f"got {np.shape(action)}"
        )
    if not np.isfinite(a).all():
        raise ValueError(f"action contains NaN or infinity: {a.reshape(-1).tolist()}")
    return a.reshape(2)


def _gain(gain: Any) -> float:
    try:
        g = float(gain)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"increment_gain must be a number in (0, 2]; got {gain!r}") from exc
    if not (np.isfinite(g) and 0.0 < g <= 2.0):
        raise ValueError(f"increment_gain must be in (0, 2]; got {gain!r}")
    return g


def make_incremental_env(
    base_id: str, increment_gain: float = INCREMENT_GAIN, **kwargs: Any
) -> gym.Env:
    """Entry point of the ``Lu...Incremental-v0`` ids: ``base_id``'s env behind
    ``IncrementalAction`` with gain ``increment_gain``.

    Args:
        base_id: The registered id of the plain env (``LuClimb-v0``, ...).
        increment_gain: Largest change of the env action per step, in (0, 2].
        **kwargs: The plain env's arguments (``control_dt_s``, ``randomisation``, ...).
    """
    from gymnasium.envs.registration import load_env_creator

    gain = _gain(increment_gain)
    spec = gym.spec(base_id)
    entry = spec.entry_point
    creator: Any = load_env_creator(entry) if isinstance(entry, str) else entry
    return IncrementalAction(creator(**{**spec.kwargs, **kwargs}), gain)
