"""Fly one episode with a policy and keep its history (for reports, plots and the CLI)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from lucontrol_env.model.state import IH


class Policy(Protocol):
    """Stable-Baselines3's prediction interface, shared by scripted and learned policies."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass
class FlightRecord:
    """History of one flight.

    Attributes:
        time_s: Times of the samples (K,).
        state: Aircraft states (K, 6), internal units.
        reference: Reference states s(t) (K, 6).
        controls: Actual control positions ``(stabilator_rad, throttle_deg)`` (K, 2).
        rewards: Per-step rewards (K - 1,).
        metrics: The env's episode metrics (E_max, E_bar, ...).
        extras: Per-step series a policy exposes (e.g. Controller II's Delta), each (K - 1,).
    """

    time_s: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    controls: np.ndarray
    rewards: np.ndarray
    metrics: dict[str, Any]
    extras: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def altitude_error_ft(self) -> np.ndarray:
        """h - h_ref over the flight."""
        return self.state[:, IH] - self.reference[:, IH]


def fly(
    env: Any, policy: Policy, *, seed: int | None = 0, options: dict | None = None
) -> FlightRecord:
    """Fly one episode of ``env`` (a ``LuFlightEnv``, possibly wrapped).

    Args:
        env: The environment.
        policy: Anything with SB3's ``predict``.
        seed: Reset seed.
        options: Reset options (perturbation, wind, aero_scale).

    Returns:
        The ``FlightRecord``; ``metrics`` are the env's end-of-episode metrics.
    """
    base = env.unwrapped
    obs, _ = env.reset(seed=seed, options=options)
    times, states, refs, controls, rewards = (
        [0.0],
        [base.state],
        [base.reference.at(0.0)[0]],
        [],
        [],
    )
    controls.append(base._actuator.copy())
    extras: dict[str, list[float]] = {}
    state = None
    episode_start = np.ones((1,), dtype=bool)
    info: dict[str, Any] = {}
    while True:
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        episode_start = np.zeros((1,), dtype=bool)
        for key, value in getattr(policy, "last_extras", {}).items():
            extras.setdefault(key, []).append(float(np.ravel(value)[0]))
        obs, reward, terminated, truncated, info = env.step(action)
        t = base.time_s
        times.append(t)
        states.append(base.state)
        refs.append(base.reference.at(t)[0])
        controls.append(base._actuator.copy())
        rewards.append(reward)
        if terminated or truncated:
            break
    return FlightRecord(
        time_s=np.asarray(times),
        state=np.asarray(states),
        reference=np.asarray(refs),
        controls=np.asarray(controls),
        rewards=np.asarray(rewards),
        # A truncation by an outer limit (gym.make(..., max_episode_steps=N)) ends no episode of
        # the env itself: its metrics of the flight so far are read from it.
        metrics=dict(info.get("episode_metrics") or base.episode_metrics()),
        extras={k: np.asarray(v) for k, v in extras.items()},
    )
