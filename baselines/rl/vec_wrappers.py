"""Batched versions of the training wrappers, for LuControl's native vector env.

``baselines.rl.train.make_vec_env`` uses them when it trains on
``lucontrol_env.envs.sb3_vec.make_sb3_vec_env`` (one compiled step for all copies) instead of a
``DummyVecEnv`` of single envs; they compute exactly what the per-env wrappers of
``baselines.rl.wrappers`` compute.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs

from baselines.rl.wrappers import (
    INCREMENT_GAIN,
    AccelerationReward,
    MachFirstRampReward,
    MachFirstReward,
    MaxErrorReward,
    NoPitchReward,
    PeakAltitudeReward,
    TrainingReward,
    TrainingRewardWide,
    WideSpeedReward,
    crash_scale,
    hinge_reward,
    incremental_to_env_action,
    max_error_increment,
    peak_altitude_reward,
    peak_errors,
    ramp_fraction,
    ramped_hinge_reward,
    tracking_reward,
)
from lucontrol_env.sim.kernel import TERMINAL_PENALTY, W_SMOOTH
from lucontrol_env.sim.observation import OBS_SLICES

_PREV = OBS_SLICES["previous_action"]


def _array(obs: VecEnvObs) -> np.ndarray:
    """The observations of a LuControl VecEnv (one array; no dict or tuple spaces)."""
    return np.asarray(obs)


def terminal_penalties(dones: np.ndarray, infos: list[dict[str, Any]]) -> np.ndarray:
    """The env's terminal term per environment: ``TERMINAL_PENALTY`` where an episode ended by a
    crash or departure (a termination that is not a time limit), 0 elsewhere."""
    out = np.zeros(len(dones))
    for i in np.flatnonzero(dones):
        if not infos[i].get("TimeLimit.truncated", False):
            out[i] = TERMINAL_PENALTY
    return out


class VecIncrementalAction(VecEnvWrapper):
    """``baselines.rl.wrappers.IncrementalAction`` for a VecEnv: the agent's actions change
    the previous env actions read from the last observations (of the new episode after a reset)."""

    def __init__(self, venv: Any, gain: float = INCREMENT_GAIN) -> None:
        super().__init__(venv)
        self.gain = float(gain)
        self._obs: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = _array(self.venv.reset())
        self._obs = obs
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        self.venv.step_async(incremental_to_env_action(self._obs, actions, self.gain))

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        self._obs = _array(obs)
        return obs, rewards, dones, infos


class VecTrainingReward(VecEnvWrapper):
    """``baselines.rl.wrappers.TrainingReward`` for a VecEnv. The smoothness term is formed
    from the previous actions in the observations before and after the step (the env's own
    ``-W_SMOOTH * mean((a_k - a_{k-1})^2)``), the terminal term from terminations that are not
    time limits; ended environments are scored on ``infos[i]["terminal_observation"]``."""

    TERMS = TrainingReward.TERMS

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self._obs: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = _array(self.venv.reset())
        self._obs = obs
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        after = np.array(obs, dtype=np.float32, copy=True)
        for i in np.flatnonzero(dones):
            after[i] = infos[i]["terminal_observation"]
        terminal = terminal_penalties(dones, infos)
        before = self._obs if self._obs is not None else after
        d = after[:, _PREV] - before[:, _PREV]
        smooth = -W_SMOOTH * 0.5 * (d * d).sum(axis=1)
        shaped = tracking_reward(after, self.TERMS) + smooth + terminal
        for info, reward in zip(infos, rewards, strict=True):
            info["env_reward"] = float(reward)
        self._obs = _array(obs)
        return obs, shaped.astype(np.float32), dones, infos


class VecTrainingRewardWide(VecTrainingReward):
    """``baselines.rl.wrappers.TrainingRewardWide`` for a VecEnv."""

    TERMS = TrainingRewardWide.TERMS


class VecWideSpeedReward(VecEnvWrapper):
    """``baselines.rl.wrappers.WideSpeedReward`` for a VecEnv (ended environments are scored on
    ``infos[i]["terminal_observation"]``)."""

    TERMS = WideSpeedReward.TERMS

    def reset(self) -> np.ndarray:
        return _array(self.venv.reset())

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        after = np.array(obs, dtype=np.float32, copy=True)
        for i in np.flatnonzero(dones):
            after[i] = infos[i]["terminal_observation"]
        for info, reward in zip(infos, rewards, strict=True):
            info.setdefault("env_reward", float(reward))
        shaped = np.asarray(rewards, dtype=np.float64) + self.shaping(after)
        return obs, shaped.astype(np.float32), dones, infos

    def shaping(self, observations: np.ndarray) -> np.ndarray:
        """The term added to each environment's reward, from its observation after the step."""
        return tracking_reward(observations, self.TERMS)


class VecAccelerationReward(VecWideSpeedReward):
    """``baselines.rl.wrappers.AccelerationReward`` for a VecEnv."""

    TERMS = AccelerationReward.TERMS


class VecNoPitchReward(VecWideSpeedReward):
    """``baselines.rl.wrappers.NoPitchReward`` for a VecEnv."""

    TERMS = NoPitchReward.TERMS


class VecPeakAltitudeReward(VecWideSpeedReward):
    """``baselines.rl.wrappers.PeakAltitudeReward`` for a VecEnv."""

    def shaping(self, observations: np.ndarray) -> np.ndarray:
        return peak_altitude_reward(
            observations, PeakAltitudeReward.WEIGHT, PeakAltitudeReward.SCALE_FT
        )


class VecMachFirstReward(VecWideSpeedReward):
    """``baselines.rl.wrappers.MachFirstReward`` for a VecEnv."""

    HINGES = MachFirstReward.HINGES

    def shaping(self, observations: np.ndarray) -> np.ndarray:
        return hinge_reward(observations, self.HINGES)


class VecMachFirstRampReward(VecMachFirstReward):
    """``baselines.rl.wrappers.MachFirstRampReward`` for a VecEnv (every copy steps at once, so
    the vector env's step count is each copy's)."""

    HINGES = MachFirstRampReward.HINGES
    RAMP_STEPS = MachFirstRampReward.RAMP_STEPS

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self.steps_taken = 0

    def step_wait(self) -> Any:
        self.steps_taken += 1
        obs, rewards, dones, infos = super().step_wait()
        crash = terminal_penalties(dones, infos)
        shaped = np.asarray(rewards, dtype=np.float64) + crash_scale(self.HINGES) * crash
        return obs, shaped.astype(np.float32), dones, infos

    def shaping(self, observations: np.ndarray) -> np.ndarray:
        return ramped_hinge_reward(
            observations, self.HINGES, ramp_fraction(self.steps_taken, self.RAMP_STEPS)
        )


class VecMaxErrorReward(VecWideSpeedReward):
    """``baselines.rl.wrappers.MaxErrorReward`` for a VecEnv: each copy's running maxima, scored
    on its terminal observation at an episode's end and started again from its reset one."""

    WEIGHTS = MaxErrorReward.WEIGHTS
    SPEED_TOLERANCE_FPS = MaxErrorReward.SPEED_TOLERANCE_FPS

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self._peak: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = super().reset()
        self._peak = peak_errors(obs, self.SPEED_TOLERANCE_FPS)
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = super().step_wait()
        assert self._peak is not None
        done = np.flatnonzero(dones)
        if done.size:
            self._peak[done] = peak_errors(_array(obs)[done], self.SPEED_TOLERANCE_FPS)
        return obs, rewards, dones, infos

    def shaping(self, observations: np.ndarray) -> np.ndarray:
        if self._peak is None:
            raise RuntimeError("VecMaxErrorReward: step_wait() before reset()")
        penalty, self._peak = max_error_increment(
            self._peak, peak_errors(observations, self.SPEED_TOLERANCE_FPS), self.WEIGHTS
        )
        return -penalty


#: Per-env wrapper (class name) -> its batched version (``None``: nothing to do on the vector env,
#: whose infos carry ``episode_metrics`` already).
VEC_EQUIVALENTS: dict[str, type[VecEnvWrapper] | None] = {
    "IncrementalAction": VecIncrementalAction,
    "TrainingReward": VecTrainingReward,
    "TrainingRewardWide": VecTrainingRewardWide,
    "WideSpeedReward": VecWideSpeedReward,
    "AccelerationReward": VecAccelerationReward,
    "PeakAltitudeReward": VecPeakAltitudeReward,
    "NoPitchReward": VecNoPitchReward,
    "MachFirstReward": VecMachFirstReward,
    "MachFirstRampReward": VecMachFirstRampReward,
    "MaxErrorReward": VecMaxErrorReward,
    "EpisodeMetricsInfo": None,
}
