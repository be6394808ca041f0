"""The base of the scripted policies: Stable-Baselines3's ``predict`` written once.

A policy takes one observation ``(OBS_DIM,)`` or a batch ``(N, OBS_DIM)`` and returns the action
``(2,)`` or ``(N, 2)`` in [-1, 1]^2 (float32), as SB3's ``BasePolicy.predict`` does. Subclasses
implement ``BasePolicy._predict_batch`` on the batch; the base validates the observation,
batches it, reads ``episode_start`` and unbatches the result. ``state`` is passed through (the
scripted policies keep what they remember on the instance, per batch row).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from lucontrol_env.sim.action import N_ACTIONS
from lucontrol_env.sim.observation import as_observation_batch


def episode_starts(episode_start: Any, n: int) -> np.ndarray:
    """``episode_start`` (``None``, a bool or one per row) as a bool array of ``n`` rows."""
    starts = np.zeros(n, dtype=np.bool_)
    if episode_start is not None:
        starts[:] = np.asarray(episode_start, dtype=bool).reshape(-1)
    return starts


class BasePolicy:
    """A policy with SB3's ``predict(observation, state, episode_start, deterministic)``.

    Attributes:
        observation_dtype: The dtype the batch is handed to ``_predict_batch`` in.
        control_dt_s: The control interval the policy flies at, or ``None`` for the env's.
    """

    observation_dtype: ClassVar[type] = np.float64
    #: The control interval (s) the policy is meant to fly at; ``None``: the env's (the default,
    #: ``lucontrol_env.envs.config.DEFAULT_CONTROL_DT_S`` unless the env says otherwise).
    control_dt_s: float | None = None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style prediction for one observation (OBS_DIM,) or a batch (N, OBS_DIM).

        Returns:
            ``(action, state)``: actions in [-1, 1]^2 (float32), shape (2,) or (N, 2); ``state``
            is passed through.

        Raises:
            ValueError: If the observation has another shape.
        """
        obs, single = as_observation_batch(observation, self.observation_dtype)
        action = self._predict_batch(obs, episode_starts(episode_start, obs.shape[0]))
        action = np.asarray(action, dtype=np.float32)
        if action.shape != (obs.shape[0], N_ACTIONS):
            raise RuntimeError(
                f"{type(self).__name__} returned actions of shape {action.shape} for "
                f"{obs.shape[0]} observations; expected ({obs.shape[0]}, {N_ACTIONS})"
            )
        return (action[0] if single else action), state

    def compile_kernels(self) -> None:
        """Compile the policy's compiled code now, without flying or changing its state, so that a
        caller can overlap it with other work (``lucontrol_env.envs.compile_ahead``); a policy
        without compiled code does nothing."""

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """Actions ``(N, 2)`` of the observations ``obs`` ``(N, OBS_DIM)``.

        Args:
            obs: The batch, of ``observation_dtype``.
            episode_start: Bool ``(N,)``: which rows begin a new episode.
        """
        raise NotImplementedError
