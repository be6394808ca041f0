"""Gymnasium wrappers of the training stack (also named by ``env_wrapper`` in the Zoo YAML files).

``IncrementalAction`` (and ``incremental_to_env_action``, ``INCREMENT_GAIN``) is
``lucontrol_env.envs.wrappers``'s, re-exported here under the name the hyperparameter files and
the shipped agents' metadata give it, ``baselines.rl.wrappers.IncrementalAction``.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from lucontrol_env.envs.wrappers import INCREMENT_GAIN, IncrementalAction, incremental_to_env_action
from lucontrol_env.model.state import IH, ITHETA, IV
from lucontrol_env.sim.observation import decode_observation

__all__ = [
    "INCREMENT_GAIN",
    "METRIC_KEYS",
    "EpisodeMetricsInfo",
    "IncrementalAction",
    "TrainingReward",
    "TrainingRewardWide",
    "WideSpeedReward",
    "AccelerationReward",
    "ManoeuvreReward",
    "PeakAltitudeReward",
    "NoPitchReward",
    "MachFirstReward",
    "MachFirstRampReward",
    "MaxErrorReward",
    "crash_scale",
    "max_error_increment",
    "peak_errors",
    "ramp_fraction",
    "ramped_hinge_reward",
    "hinge_reward",
    "peak_altitude_reward",
    "episode_metric_means",
    "incremental_to_env_action",
    "tracking_reward",
]

#: Episode metrics copied to the top level of ``info`` at episode end (Monitor ``info_keywords``).
METRIC_KEYS: tuple[str, ...] = ("E_bar_ft", "E_max_ft", "crashed", "departed")


class TrainingReward(gym.Wrapper):
    """The reward the agents are trained on: the env's tracking reward made sharper near zero error.

    The env's reward (``lucontrol_env.sim.kernel``) scores altitude with ``exp(-|e_h| / 200 ft)``,
    whose slope at 10 ft of error is a twentieth of its slope at zero; agents trained on it settle
    for tens of feet. The benchmark judges E_bar (Eq. 23), so training adds a narrow altitude term
    and weighs velocity (the Challenge's Mach limit is about 10 ft/s) more:

        r = 0.3 exp(-|e_h| / 25 ft) + 0.2 exp(-|e_h| / 250 ft) + 0.15 exp(-|e_theta| / 2 deg)
            + 0.2 exp(-|e_V| / 10 ft/s) + 0.15 exp(-|e_V| / 100 ft/s) + r_smooth + r_terminal,

    with the errors ``(x - s) * mask`` read from the observation after the step (an undefined
    reference contributes its full weight), and the env's own smoothness and terminal terms
    (``info["reward_smoothness"]``, ``info["reward_terminal"]`` = -50 on a crash or departure). Every
    tracking term lies in (0, 1]: surviving always pays. The env's reward is kept as
    ``info["env_reward"]``. Evaluation never uses this reward; the leaderboard scores E_max and E_bar.
    """

    #: (state index, weight, scale in internal units) of each ``w exp(-|e| / scale)`` term.
    TERMS: tuple[tuple[int, float, float], ...] = (
        (IH, 0.3, 25.0),  # h, ft
        (IH, 0.2, 250.0),
        (ITHETA, 0.15, 2.0 * np.pi / 180.0),  # theta, rad
        (IV, 0.2, 10.0),  # V, ft/s
        (IV, 0.15, 100.0),
    )

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        shaped = float(tracking_reward(obs, self.TERMS))
        shaped += float(info.get("reward_smoothness", 0.0)) + float(
            info.get("reward_terminal", 0.0)
        )
        info["env_reward"] = reward
        return obs, shaped, terminated, truncated, info


class TrainingRewardWide(TrainingReward):
    """``TrainingReward`` with a third, wide altitude term, for the minimum-time climb:

        r = 0.25 exp(-|e_h| / 25 ft) + 0.15 exp(-|e_h| / 250 ft) + 0.15 exp(-|e_h| / 2500 ft)
            + 0.15 exp(-|e_theta| / 2 deg) + 0.15 exp(-|e_V| / 10 ft/s)
            + 0.15 exp(-|e_V| / 100 ft/s) + r_smooth + r_terminal.

    On the climb the errors of a young policy run to thousands of feet (too much energy at full
    afterburner), where the 25 ft and 250 ft terms are flat; the 2,500 ft term keeps a gradient
    there.
    """

    TERMS = (
        (IH, 0.25, 25.0),
        (IH, 0.15, 250.0),
        (IH, 0.15, 2500.0),
        (ITHETA, 0.15, 2.0 * np.pi / 180.0),
        (IV, 0.15, 10.0),
        (IV, 0.15, 100.0),
    )


class WideSpeedReward(gym.Wrapper):
    """The env's own reward plus a wide speed term, for the tasks that hold Mach high or change it:

        r = r_env + 0.2 exp(-|e_V| / 300 ft/s).

    The env's speed term ``0.2 exp(-|e_V| / 20 ft/s)`` is flat beyond about 100 ft/s of error: an
    agent that has let Mach go sees no gradient back. On Challenge task 2 (Mach 1.4 at 40,000 ft)
    PPO on the env's reward alone settles 0.35 Mach below the reference while tracking altitude
    to 80 ft; the wide term keeps a slope out to about 1,000 ft/s. ``info["env_reward"]`` keeps the
    env's reward.
    """

    TERMS: tuple[tuple[int, float, float], ...] = ((IV, 0.2, 300.0),)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info.setdefault("env_reward", reward)
        return obs, float(reward) + float(self.shaping(obs)), terminated, truncated, info

    def shaping(self, observation: np.ndarray) -> np.ndarray:
        """The term added to the inner reward, from the observation after the step."""
        return tracking_reward(observation, self.TERMS)


class AccelerationReward(WideSpeedReward):
    """``WideSpeedReward`` with a stronger, wider speed term, for a task that accelerates far
    (Challenge task 3, Mach 0.5 to 1.4 at 30,000 ft: about 550 ft/s):

        r = r_env + 0.5 exp(-|e_V| / 600 ft/s).

    With ``WideSpeedReward``'s term (slope 9e-5 per ft/s at 600 ft/s of error) PPO held Mach 0.57
    and altitude (E_max 6,720 ft, Mach error 0.83 on the nominal start, seed 0, 3 M steps); this
    one's slope there is 3e-4 per ft/s.
    """

    TERMS = ((IV, 0.5, 600.0),)


class ManoeuvreReward(WideSpeedReward):
    """The env's own reward plus wide altitude and speed terms, for a family of point-to-point
    tasks (altitude steps up to 3,000 ft, Mach changes up to 0.4):

        r = r_env + 0.3 exp(-|e_h| / 2,000 ft) + 0.5 exp(-|e_V| / 600 ft/s).

    The env's altitude term ``exp(-|e_h| / 200 ft)`` is flat beyond about 1,000 ft of error, which
    a fast 3,000 ft step reaches; the wide term keeps a slope to about 10,000 ft. The speed term
    is ``AccelerationReward``'s.
    """

    TERMS = ((IH, 0.3, 2000.0), (IV, 0.5, 600.0))


class NoPitchReward(WideSpeedReward):
    """The inner reward without the env's pitch term, for tasks judged on altitude and Mach alone:

        r = r_in - 0.2 exp(-|e_theta| / 5 deg).

    On a Challenge task the pitch reference moves from trim to trim with a 20 s time constant,
    while a 200 ft step in 1.5 s needs the nose up by several degrees at once: the env's pitch term
    charges about 0.13 per step for 5 deg of that pitch-up, against the 0.14 per step its altitude
    term gains from halving a 200 ft error. Without the term nothing is charged for the attitude a
    manoeuvre needs; altitude, speed, smoothness and the crash penalty remain.
    """

    TERMS = ((ITHETA, -0.2, 5.0 * np.pi / 180.0),)


class PeakAltitudeReward(WideSpeedReward):
    """The inner reward plus a term whose slope grows with the altitude error, for tasks judged by
    their largest error (E_max):

        r = r_in + W max(0, 1 - (e_h / E)^2),   W = 2, E = 500 ft.

    The env's altitude term ``0.6 exp(-|e_h| / 200 ft)`` is concave in the error: its slope falls
    from 0.30 per 100 ft at 0 to 0.11 at 200 ft, so the first seconds of a 200 ft step (where
    E_max is made) pay least for being closed fast. This term's slope is ``2 W e_h / E^2``: 0.16
    per 100 ft at 100 ft of error, 0.32 at 200 ft, 0 at none. It is never negative, so no state
    pays more to stay in than a crash costs. Stacks after another shaping wrapper (which keeps
    ``info["env_reward"]``; this one sets it only when nothing before it has).
    """

    WEIGHT: float = 2.0
    SCALE_FT: float = 500.0

    def shaping(self, observation: np.ndarray) -> np.ndarray:
        return peak_altitude_reward(observation, self.WEIGHT, self.SCALE_FT)


class MachFirstReward(WideSpeedReward):
    """The inner reward plus speed and altitude terms of constant slope, for a task whose Mach
    reference outruns the thrust (Challenge task 3: Mach 0.5 to 1.4 at 30,000 ft with tau_V 20 s,
    where the oracle holds the Mach error to 0.073 by diving 2,197 ft):

        r = r_in + W_V max(0, 1 - |e_V| / E_V) + W_h max(0, 1 - |e_h| / E_h),
        W_V = 8, E_V = 1,200 ft/s;  W_h = 4.4, E_h = 10,000 ft.

    The env's altitude term is worth 0.6 per step and is spent by 600 ft of error, while its
    exponential speed terms pay little for the last 100 ft/s (``AccelerationReward``'s gains 0.07
    per step from 200 to 70 ft/s of error). Here each ft/s is worth 0.0067 per step over the whole
    range of the task (an aircraft that never accelerates is 900 ft/s behind), so the env's
    altitude term is worth 90 ft/s: speed comes first, as in the oracle. The altitude term's
    constant slope prices a dive: 1 ft/s of speed error is worth ``K = (W_V / E_V) / (W_h / E_h)``
    = 15 ft of altitude, half the 30 ft a dive trades for 1 ft/s at Mach 1 (``V / g``). Never
    negative. A reward study, not in a recipe: PPO on it (seed 0) never learnt to accelerate
    (``docs/guide/challenge_agents.md``).
    """

    #: (state index, weight, scale in internal units) of each ``w max(0, 1 - |e| / scale)`` term.
    HINGES: tuple[tuple[int, float, float], ...] = ((IV, 8.0, 1200.0), (IH, 4.4, 10000.0))

    def shaping(self, observation: np.ndarray) -> np.ndarray:
        return hinge_reward(observation, self.HINGES)


class MachFirstRampReward(MachFirstReward):
    """``MachFirstReward`` with the altitude term reaching the ground and phased in over
    training, a curriculum, and the crash penalty scaled to the shaped reward:

        r = r_in + W_V max(0, 1 - |e_V| / E_V) + f(n) W_h max(0, 1 - |e_h| / E_h) + c r_crash,
        W_V = 8, E_V = 1,200 ft/s;  W_h = 13.2, E_h = 30,000 ft;  c = W_V + W_h,
        f(n) = clip((n - n_0) / (n_1 - n_0), 0, 1),   n_0 = 20,000, n_1 = 35,000,

    with ``n`` the steps this env copy has taken (64 copies: the altitude term grows from 1.28 M
    to 2.24 M steps of training) and ``r_crash`` the env's -50 on a crash or departure (which
    ``r_in`` holds once already).
    - The ramp: priced from the start (``MachFirstReward``), the dive keeps PPO from finding out
      how to accelerate (full throttle at trim stabilator climbs and loses speed); unpriced, the
      agent dives as deep as it likes. So it first learns to accelerate with only the env's
      altitude term, then to give the altitude back.
    - ``E_h`` = 30,000 ft, the task's height above the ground, so a dive of any depth has a
      price; ``K`` is ``MachFirstReward``'s 15 ft per ft/s.
    - ``c``: the env charges a crash 50 steps of its best reward (1 per step); here the best
      step is worth ``1 + c`` and a crash ``(1 + c) 50``. Without the factor an agent that dives
      into the ground near the episode's end loses only those last steps.
    """

    HINGES = ((IV, 8.0, 1200.0), (IH, 13.2, 30000.0))
    RAMP_STEPS: tuple[int, int] = (20_000, 35_000)

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.steps_taken = 0

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        self.steps_taken += 1
        obs, reward, terminated, truncated, info = super().step(action)
        crash = float(info.get("reward_terminal", 0.0))
        return obs, reward + crash_scale(self.HINGES) * crash, terminated, truncated, info

    def shaping(self, observation: np.ndarray) -> np.ndarray:
        return ramped_hinge_reward(
            observation, self.HINGES, ramp_fraction(self.steps_taken, self.RAMP_STEPS)
        )


class MaxErrorReward(WideSpeedReward):
    """The inner reward minus each step's growth of the episode's largest altitude and speed
    errors, for tasks judged by their largest error (E_max, and the Mach limit first):

        r_t = r_in - W_h (P_h,t - P_h,t-1) - W_V (P_V,t - P_V,t-1),
        P_h,t = max(P_h,t-1, |e_h,t|),   P_V,t = max(P_V,t-1, max(0, |e_V,t| - V_tol)),

    with ``P`` started at the reset observation's errors, W_h = 0.5 per ft, W_V = 2 per ft/s and
    V_tol = 10 ft/s (Mach 0.010 at 40,000 ft, half the Challenge's 0.02). The increments sum over
    an episode of T steps to ``W_h (P_h,T - P_h,0) + W_V (P_V,T - P_V,0)``, with ``P_h,T`` its
    E_max when the start's error is the smaller: the return
    charges the largest error itself, undiscounted where it is made early, which no per-step
    function of the error does (the env's altitude term pays least per foot where the error is
    largest). W_h makes 40 ft of E_max (a task-2 agent's 127 ft against the 1.5 x target of
    92 ft) worth 20 steps of the env's best reward; W_V makes giving up 0.4 Mach to climb on
    kinetic energy (``PeakAltitudeReward``'s agent) cost about 800. The penalty is never more than
    the growth of the errors, so holding a large error costs nothing more once it is paid: a crash
    still costs the steps it forfeits. ``info["env_reward"]`` keeps the env's reward. A reward
    study, not in a recipe: on task 2 (after ``WideSpeedReward``, seeds 0 and 1) PPO on it did
    worse than without it (``docs/guide/challenge_agents.md``).
    """

    WEIGHTS: tuple[float, float] = (0.5, 2.0)
    SPEED_TOLERANCE_FPS: float = 10.0

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._peak: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._peak = peak_errors(obs, self.SPEED_TOLERANCE_FPS)
        return obs, info

    def shaping(self, observation: np.ndarray) -> np.ndarray:
        if self._peak is None:
            raise RuntimeError("MaxErrorReward: step() before reset()")
        penalty, self._peak = max_error_increment(
            self._peak, peak_errors(observation, self.SPEED_TOLERANCE_FPS), self.WEIGHTS
        )
        return -penalty


def peak_errors(observation: np.ndarray, speed_tolerance_fps: float) -> np.ndarray:
    """``(|e_h|, max(0, |e_V| - speed_tolerance_fps))`` (ft, ft/s) of observation(s) (40,) or
    (N, 40), shape (2,) or (N, 2): the errors ``MaxErrorReward`` keeps the running maxima of."""
    e = np.abs(decode_observation(observation).error)
    return np.stack((e[..., IH], np.maximum(0.0, e[..., IV] - speed_tolerance_fps)), axis=-1)


def max_error_increment(
    peak: np.ndarray, errors: np.ndarray, weights: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_j w_j max(0, e_j - P_j), max(P, e))`` for running maxima ``peak`` and new errors
    ``errors`` ((2,) or (N, 2)): ``MaxErrorReward``'s penalty for a step and the maxima after it."""
    new_peak = np.maximum(peak, errors)
    return (new_peak - peak) @ np.asarray(weights, dtype=np.float64), new_peak


def crash_scale(hinges: tuple[tuple[int, float, float], ...]) -> float:
    """``MachFirstRampReward``'s factor ``c`` on the env's crash penalty added to the reward: the
    hinges' weights summed (with the env's own -50 a crash costs ``(1 + c) 50``, as many steps of
    the best shaped reward, ``1 + c``, as the env's -50 is of its own)."""
    return float(sum(w for _, w, _ in hinges))


def ramp_fraction(steps: int, ramp_steps: tuple[int, int]) -> float:
    """``clip((steps - n_0) / (n_1 - n_0), 0, 1)`` for ``ramp_steps = (n_0, n_1)``."""
    n0, n1 = ramp_steps
    return float(min(1.0, max(0.0, (steps - n0) / (n1 - n0))))


def ramped_hinge_reward(
    observation: np.ndarray, hinges: tuple[tuple[int, float, float], ...], fraction: float
) -> np.ndarray:
    """``MachFirstRampReward``'s terms: the first hinge in full, the others times ``fraction``."""
    return hinge_reward(observation, hinges[:1]) + fraction * hinge_reward(observation, hinges[1:])


def hinge_reward(
    observation: np.ndarray, hinges: tuple[tuple[int, float, float], ...]
) -> np.ndarray:
    """``sum_k w_k max(0, 1 - |e_{i_k}| / scale_k)`` over the masked tracking errors of
    observation(s) (40,) or (N, 40) (``MachFirstReward``'s terms)."""
    e = np.abs(decode_observation(observation).error)
    total = np.zeros(e.shape[:-1])
    for i, w, scale in hinges:
        total = total + w * np.maximum(0.0, 1.0 - e[..., i] / scale)
    return total


def peak_altitude_reward(
    observation: np.ndarray, weight: float = 2.0, scale_ft: float = 500.0
) -> np.ndarray:
    """``PeakAltitudeReward``'s term for observation(s) (40,) or (N, 40):
    ``weight * max(0, 1 - (e_h / scale_ft)^2)`` of the observation's altitude error."""
    e_h = decode_observation(observation).error[..., IH]
    return weight * np.maximum(0.0, 1.0 - (e_h / scale_ft) ** 2)


def tracking_reward(
    observation: np.ndarray, terms: tuple[tuple[int, float, float], ...] = TrainingReward.TERMS
) -> np.ndarray:
    """The tracking part of ``TrainingReward`` (or of ``terms``) for observation(s) (40,) or
    (N, 40): ``sum_k w_k exp(-|e_{i_k}| / scale_k)`` over the masked tracking errors."""
    e = np.abs(decode_observation(observation).error)
    total = np.zeros(e.shape[:-1])
    for i, w, scale in terms:
        total = total + w * np.exp(-e[..., i] / scale)
    return total


class EpisodeMetricsInfo(gym.Wrapper):
    """Copy the env's end-of-episode metrics (``info["episode_metrics"]``: E_bar (Eq. 23) and
    E_max in ft, crash and departure flags) to the top level of ``info``, where SB3's ``Monitor``
    records them (``info_keywords``) in ``monitor.csv``. Observations, actions and rewards pass
    through unchanged."""

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        metrics = info.get("episode_metrics")
        if metrics is not None:
            for key in METRIC_KEYS:
                value = metrics[key]
                info[key] = float(value) if not isinstance(value, bool) else value
        return obs, reward, terminated, truncated, info


def episode_metric_means(infos: list[dict[str, Any]]) -> dict[str, float]:
    """Mean of each metric over the infos that end an episode (empty if none does)."""
    rows = [i["episode_metrics"] for i in infos if "episode_metrics" in i]
    if not rows:
        return {}
    return {k: float(np.mean([float(r[k]) for r in rows])) for k in METRIC_KEYS}
