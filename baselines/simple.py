"""The simplest reference policies: hold the initial (trim) controls, or act at random."""

from __future__ import annotations

import numpy as np

from baselines.policy import BasePolicy
from lucontrol_env.sim.observation import OBS_SLICES


class TrimHoldPolicy(BasePolicy):
    """Hold the controls the flight started with (the trim or u*(0) of the task).

    The observation carries the previous action; at the start of an episode that is the initial
    control, so holding it keeps the trim controls for the whole flight.
    """

    observation_dtype = np.float32

    def __init__(self) -> None:
        self._held: np.ndarray | None = None

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """The initial action of each row, held."""
        prev = obs[:, OBS_SLICES["previous_action"]]
        if self._held is None or self._held.shape != prev.shape:
            self._held = prev.copy()
        else:
            self._held[episode_start] = prev[episode_start]
        return self._held.copy()


class RandomPolicy(BasePolicy):
    """Uniform random actions in [-1, 1]^2 from a seeded generator."""

    observation_dtype = np.float32

    def __init__(self, seed: int = 0) -> None:
        self._rng = np.random.default_rng(seed)

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """A random action per observation."""
        return self._rng.uniform(-1.0, 1.0, size=(obs.shape[0], 2)).astype(np.float32)
