"""The simplest reference policies: hold the initial (trim) controls, or act at random."""

from __future__ import annotations

from typing import Any

import numpy as np

from lucontrol_env.sim.observation import OBS_SLICES, as_observation_batch


class TrimHoldPolicy:
    """Hold the controls the flight started with (the trim or u*(0) of the task).

    The observation carries the previous action; at the start of an episode that is the initial
    control, so holding it keeps the trim controls for the whole flight.
    """

    def __init__(self) -> None:
        self._held: np.ndarray | None = None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style prediction: the initial action, held."""
        obs, single = as_observation_batch(observation, np.float32)
        prev = obs[:, OBS_SLICES["previous_action"]]
        if self._held is None or self._held.shape != prev.shape:
            self._held = prev.copy()
        elif episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            self._held[starts] = prev[starts]
        action = self._held.copy()
        return (action[0] if single else action), state


class RandomPolicy:
    """Uniform random actions in [-1, 1]^2 from a seeded generator."""

    def __init__(self, seed: int = 0) -> None:
        self._rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style prediction: a random action per observation."""
        obs, single = as_observation_batch(observation, np.float32)
        action = self._rng.uniform(-1.0, 1.0, size=(obs.shape[0], 2)).astype(np.float32)
        return (action[0] if single else action), state
