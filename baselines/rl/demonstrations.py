"""Demonstrations: a scripted expert's actions on the states a rollout visits, in an agent's
action space (the data of a behaviour-cloning warm start, ``baselines.rl.warm_start``).

A rollout flies a vector env of ``N`` copies (the training stack's, incremental action included)
for ``T`` steps. At every step the expert sees each copy's observation ``o_t`` and gives its env
action ``u*_t``; its *label* is the incremental action that comes nearest it,

    a*_t = clip((u*_t - a_prev,t) / gain, -1, 1)         (``env_to_incremental_action``),

and the copy is stepped with ``a*_t`` with probability ``beta``, else with the learner's own
action (DAgger's mixture policy, Ross et al. 2011, drawn per copy and step). ``beta = 1`` is plain
behaviour cloning; with ``beta < 1`` the labels cover the states the learner itself reaches,
which is what keeps a cloned policy's errors from compounding. The expert reads only the
observation (``nmpc`` without the env at hand extrapolates the reference from it), so what it
knows the learner can know too.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from baselines.policy import BasePolicy
from lucontrol_env.envs.wrappers import INCREMENT_GAIN, env_to_incremental_action

#: A learner: observations (N, 40) -> incremental actions (N, 2).
Learner = Callable[[np.ndarray], np.ndarray]


@dataclass
class Rollout:
    """One labelled rollout of ``N`` env copies over ``T`` steps.

    Attributes:
        observations: ``(T, N, 40)`` the observation each label was given for (unnormalised).
        labels: ``(T, N, 2)`` the expert's incremental actions ``a*_t``.
        rewards: ``(T, N)`` the reward of the step taken (the training stack's).
        dones: ``(T, N)`` the step ended an episode (the next observation is a new episode's).
        complete: ``(T, N)`` the step belongs to an episode that ended within the rollout (its
            return is known).
        expert_steps: ``(T, N)`` the step was flown with the expert's action.
        episode_e_max_ft: E_max of each episode that ended, in the order they ended.
        actions: ``(T, N, 2)`` the incremental action each copy was stepped with (the label where
            the expert flew, the learner's action elsewhere).
        next_observations: ``(T, N, 40)`` the observation the step led to (at an episode's end
            the episode's last one, not the new episode's first).
        timeouts: ``(T, N)`` the step ended its episode by the time limit, not by a termination.
    """

    observations: np.ndarray
    labels: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    complete: np.ndarray
    expert_steps: np.ndarray
    episode_e_max_ft: list[float]
    actions: np.ndarray
    next_observations: np.ndarray
    timeouts: np.ndarray

    @property
    def n_steps(self) -> int:
        """Env steps the rollout flew (all copies)."""
        return int(self.rewards.size)

    def returns(self, gamma: float, reward_scale: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """``G_t = sum_k gamma^k r'_{t+k}`` to each episode's end, ``(T, N)``, of the rewards
        ``r' = reward_scale(r)`` (VecNormalize's scaling); an episode cut by the rollout's end
        gets the partial sum (``complete`` tells which)."""
        scaled = reward_scale(self.rewards)
        out = np.zeros_like(scaled)
        running = np.zeros(scaled.shape[1])
        for t in range(scaled.shape[0] - 1, -1, -1):
            running = scaled[t] + gamma * running * (1.0 - self.dones[t])
            out[t] = running
        return out


def _complete_mask(dones: np.ndarray) -> np.ndarray:
    """``(T, N)``: steps at or before each copy's last episode end."""
    t = dones.shape[0]
    last = np.where(dones.any(axis=0), t - 1 - np.argmax(dones[::-1], axis=0), -1)
    return np.arange(t)[:, None] <= last[None, :]


def fly_labelled(
    venv,
    expert: BasePolicy,
    learner: Learner | None,
    beta: float,
    rng: np.random.Generator,
    *,
    gain: float = INCREMENT_GAIN,
    max_steps: int = 100_000,
) -> Rollout:
    """Fly ``venv`` (an SB3 VecEnv taking incremental actions, not normalised) from a reset
    until every copy has ended an episode, labelling each step with ``expert``'s action and
    stepping with it with probability ``beta`` (else ``learner``'s).

    Args:
        venv: The vector env (the training stack without VecNormalize).
        expert: A scripted policy giving env actions (``predict`` with ``episode_start``).
        learner: The learner's incremental actions of raw observations; ``None`` with ``beta`` 1.
        beta: Probability of the expert's action, in [0, 1].
        rng: The draw of who flies each step.
        gain: The incremental action's gain (the agent's action map).
        max_steps: Steps after which a rollout stops even if some copy has not ended.

    Raises:
        ValueError: ``beta`` outside [0, 1], or ``beta`` < 1 without a learner.
    """
    if not (0.0 <= beta <= 1.0):
        raise ValueError(f"beta must be in [0, 1]; got {beta!r}")
    if beta < 1.0 and learner is None:
        raise ValueError("a rollout with beta < 1 needs a learner")
    obs = np.asarray(venv.reset())
    n = obs.shape[0]
    starts = np.ones(n, dtype=bool)
    ended = np.zeros(n, dtype=bool)
    keys = ("obs", "lab", "rew", "done", "exp", "act", "next", "timeout")
    record: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    e_max: list[float] = []
    for _ in range(max_steps):
        u_star, _ = expert.predict(obs, episode_start=starts, deterministic=True)
        label = env_to_incremental_action(obs, u_star, gain)
        by_expert = np.asarray(rng.random(n) < beta, dtype=bool)
        action = label
        if not by_expert.all():
            assert learner is not None
            action = np.where(by_expert[:, None], label, np.asarray(learner(obs), np.float32))
        next_obs, rewards, dones, infos = venv.step(action)
        last_obs = np.array(next_obs, dtype=np.float32)
        timeout = np.zeros(n, dtype=bool)
        for i in np.flatnonzero(dones):
            metrics = infos[i].get("episode_metrics")
            if metrics is not None:
                e_max.append(float(metrics["E_max_ft"]))
            if infos[i].get("terminal_observation") is not None:
                last_obs[i] = infos[i]["terminal_observation"]
            timeout[i] = bool(infos[i].get("TimeLimit.truncated", False))
        for key, value in (("obs", obs), ("lab", label), ("rew", rewards), ("done", dones),
                           ("exp", by_expert), ("act", action), ("next", last_obs),
                           ("timeout", timeout)):  # fmt: skip
            record[key].append(np.array(value))
        obs = np.asarray(next_obs)
        starts = np.asarray(dones, dtype=bool)
        ended |= starts
        if ended.all():
            break
    dones_arr = np.stack(record["done"]).astype(np.float64)
    return Rollout(
        observations=np.stack(record["obs"]).astype(np.float32),
        labels=np.stack(record["lab"]).astype(np.float32),
        rewards=np.stack(record["rew"]).astype(np.float64),
        dones=dones_arr,
        complete=_complete_mask(dones_arr > 0.5),
        expert_steps=np.stack(record["exp"]),
        episode_e_max_ft=e_max,
        actions=np.stack(record["act"]).astype(np.float32),
        next_observations=np.stack(record["next"]).astype(np.float32),
        timeouts=np.stack(record["timeout"]),
    )
