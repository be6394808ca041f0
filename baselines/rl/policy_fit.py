"""Fitting an SB3 policy to an expert's labels: the warm start's loss (``baselines.rl.warm_start``)
for PPO's actor-critic and for SAC's actor and critics.

PPO (an ``ActorCriticPolicy``):

    minimise  mean_i |mu(o'_i) - a*_i|^2  +  c_V mean_{i complete} (V(o'_i) - G_i)^2,

with ``o'`` the observation as VecNormalize gives it to the policy, ``mu`` the policy's mean
action, ``a*`` the expert's label, ``G`` the discounted return of the training reward scaled as
VecNormalize scales it (an episode cut by the rollout's end is left out of the value term), and
the log standard deviation left as the recipe sets it.

SAC (``SACPolicy``): its deterministic action ``tanh(mu(o'))`` to the label (in the policy's
``[-1, 1]`` action units), each critic ``Q_j(o', a)`` at the action ``a`` the step was flown with
to the same return ``G`` (the return of the flights flown, expert's and learner's mixed, as a
first estimate of the soft Q of a policy near the expert's), and, with ``log_std`` set, the
actor's log standard deviation (SAC's actor outputs it per state, so a recipe's ``log_std_init``
does not reach it):

    + mean_i (log sigma(o'_i) - log_std)^2;

the target critics are copied from the critics after each fit. ``fill_replay_buffer`` puts every
labelled transition into SAC's replay buffer as SAC stores its own.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from baselines.rl.demonstrations import Rollout


class FitSettings(Protocol):
    """What ``fit_policy`` reads of a warm start's settings (``WarmStartSpec``)."""

    @property
    def epochs(self) -> int: ...
    @property
    def batch_size(self) -> int: ...
    @property
    def learning_rate(self) -> float: ...
    @property
    def value_weight(self) -> float: ...
    @property
    def log_std(self) -> float | None: ...


def normaliser(vecnorm: Any) -> Callable[[np.ndarray], np.ndarray]:
    """Observations as the policy sees them: VecNormalize's current statistics applied (if any)."""
    if vecnorm is None:
        return lambda o: np.asarray(o, dtype=np.float32)
    return lambda o: np.asarray(vecnorm.normalize_obs(np.asarray(o)), dtype=np.float32)


def reward_scale(vecnorm: Any) -> Callable[[np.ndarray], np.ndarray]:
    """Rewards as VecNormalize scales them for training (unchanged without reward normalisation)."""
    if vecnorm is None or not vecnorm.norm_reward:
        return lambda r: np.asarray(r, dtype=np.float64)
    return lambda r: np.asarray(vecnorm.normalize_reward(np.asarray(r)), dtype=np.float64)


def is_sac(policy: Any) -> bool:
    from stable_baselines3.sac.policies import SACPolicy

    return isinstance(policy, SACPolicy)


def check_policy(model: Any) -> None:
    """Raise ``ValueError`` unless ``model``'s policy is one the warm start fits: an actor-critic
    with a Gaussian policy (PPO, A2C) or SAC's actor and critics."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    if not (isinstance(model.policy, ActorCriticPolicy) or is_sac(model.policy)):
        raise ValueError(
            f"warm_start needs an actor-critic policy (PPO) or SAC's; {type(model).__name__} has "
            f"{type(model.policy).__name__}"
        )


def mean_action(policy: Any, obs: Any) -> Any:
    """The policy's deterministic action as a tensor, in the units its labels are fitted in:
    PPO's Gaussian mean (the env's action), SAC's squashed mean ``tanh(mu)`` (the action space
    scaled to ``[-1, 1]``)."""
    if is_sac(policy):
        return policy.actor(obs, deterministic=True)
    return policy.get_distribution(obs).distribution.mean


def policy_units(policy: Any, actions: np.ndarray) -> np.ndarray:
    """Env actions in the units of ``mean_action`` (SAC's ``scale_action``; PPO's are the env's)."""
    if is_sac(policy):
        return np.asarray(policy.scale_action(np.asarray(actions)), dtype=np.float32)
    return np.asarray(actions, dtype=np.float32)


def actor_parameters(policy: Any) -> list[Any]:
    """The parameters the anchor moves: the actor's (PPO: every one but the log standard
    deviation and the value's)."""
    if is_sac(policy):
        return list(policy.actor.parameters())
    return [p for name, p in policy.named_parameters()
            if name != "log_std" and "value" not in name]  # fmt: skip


def fit_policy(
    policy: Any,
    rollouts: list[Rollout],
    vecnorm: Any,
    gamma: float,
    spec: FitSettings,
    rng: np.random.Generator,
) -> dict[str, float]:
    """Fit an SB3 ``ActorCriticPolicy`` or ``SACPolicy`` to the labels and returns of
    ``rollouts`` (the module's loss) for ``spec.epochs`` passes: the mean action error before the
    fit, and the last pass's mean action and value errors (SAC: the mean over its critics)."""
    import torch

    sac = is_sac(policy)
    norm = normaliser(vecnorm)
    scale = reward_scale(vecnorm)
    every = Labels.of(rollouts)
    obs, labels = norm(every.observations), policy_units(policy, every.actions)
    returns = np.concatenate([r.returns(gamma, scale).reshape(-1) for r in rollouts])
    complete = np.concatenate([r.complete.reshape(-1) for r in rollouts]).astype(np.float32)
    device = policy.device
    to = lambda a: torch.as_tensor(a, dtype=torch.float32, device=device)  # noqa: E731
    obs_t, lab_t, ret_t, mask_t = to(obs), to(labels), to(returns), to(complete)
    if sac:
        flown = np.concatenate([r.actions.reshape(-1, 2) for r in rollouts])
        act_t = to(policy_units(policy, flown))
        params = list(policy.actor.parameters()) + list(policy.critic.parameters())
    else:
        params = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimiser = torch.optim.Adam(params, lr=spec.learning_rate)
    with torch.no_grad():
        before = float(((mean_action(policy, obs_t) - lab_t) ** 2).mean())
    policy.set_training_mode(True)
    n = obs.shape[0]
    action_err = value_err = float("nan")
    for _ in range(spec.epochs):
        order = torch.as_tensor(rng.permutation(n), device=device)
        sums = np.zeros(3)
        for start in range(0, n, spec.batch_size):
            idx = order[start : start + spec.batch_size]
            o, m = obs_t[idx], mask_t[idx]
            if sac:
                mu, log_std, _ = policy.actor.get_action_dist_params(o)
                action_loss = ((torch.tanh(mu) - lab_t[idx]) ** 2).mean()
                values = policy.critic(o, act_t[idx])
                errors = [(((q.flatten() - ret_t[idx]) ** 2) * m).sum() for q in values]
                value_loss = sum(errors) / (len(values) * m.sum().clamp(min=1.0))
                loss = action_loss + spec.value_weight * value_loss
                if spec.log_std is not None:
                    loss = loss + ((log_std - float(spec.log_std)) ** 2).mean()
            else:
                action_loss = ((mean_action(policy, o) - lab_t[idx]) ** 2).mean()
                value = policy.predict_values(o).flatten()
                value_loss = (((value - ret_t[idx]) ** 2) * m).sum() / m.sum().clamp(min=1.0)
                loss = action_loss + spec.value_weight * value_loss
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            weight = float(m.sum().item())
            sums += (action_loss.item() * len(idx), value_loss.item() * weight, weight)
        action_err = sums[0] / n
        value_err = sums[1] / max(sums[2], 1.0)
    if sac:
        policy.critic_target.load_state_dict(policy.critic.state_dict())
    policy.set_training_mode(False)
    return {
        "action_mse_before": round(before, 6),
        "action_mse": round(action_err, 6),
        "value_mse": round(value_err, 6),
    }


def fill_replay_buffer(model: Any, rollouts: list[Rollout]) -> int:
    """Add every transition of ``rollouts`` to ``model``'s replay buffer as SB3's off-policy
    algorithms store their own (raw observations and rewards, actions in ``[-1, 1]``, a
    time-limit end marked ``TimeLimit.truncated``), ``n_envs`` rows at a time; the number added
    (a remainder of fewer than ``n_envs`` is left out). A model without one: 0."""
    buffer = getattr(model, "replay_buffer", None)
    if buffer is None:
        return 0
    dim = rollouts[0].observations.shape[-1]
    obs = np.concatenate([r.observations.reshape(-1, dim) for r in rollouts])
    nxt = np.concatenate([r.next_observations.reshape(-1, dim) for r in rollouts])
    act = policy_units(model.policy, np.concatenate([r.actions.reshape(-1, 2) for r in rollouts]))
    rew = np.concatenate([r.rewards.reshape(-1) for r in rollouts]).astype(np.float32)
    done = np.concatenate([r.dones.reshape(-1) for r in rollouts]).astype(np.float32)
    timeout = np.concatenate([r.timeouts.reshape(-1) for r in rollouts])
    k = int(buffer.n_envs)
    added = (len(rew) // k) * k
    for s in range(0, added, k):
        infos = [{"TimeLimit.truncated": bool(t)} for t in timeout[s : s + k]]
        buffer.add(obs[s : s + k], nxt[s : s + k], act[s : s + k], rew[s : s + k],
                   done[s : s + k], infos)  # fmt: skip
    return added


@dataclass
class Labels:
    """Every label of a warm start: ``observations`` (M, 40) as the env gave them (not
    normalised) and the expert's incremental ``actions`` (M, 2)."""

    observations: np.ndarray
    actions: np.ndarray

    @classmethod
    def of(cls, rollouts: list[Rollout]) -> Labels:
        obs = np.concatenate(
            [r.observations.reshape(-1, r.observations.shape[-1]) for r in rollouts]
        )
        return cls(
            obs.astype(np.float32), np.concatenate([r.labels.reshape(-1, 2) for r in rollouts])
        )

    def npz_bytes(self) -> bytes:
        """``observations`` and ``actions`` as the bytes of an ``.npz`` file."""
        buf = io.BytesIO()
        np.savez_compressed(buf, observations=self.observations, actions=self.actions)
        return buf.getvalue()

    @classmethod
    def load(cls, path: Any) -> Labels:
        with np.load(path) as data:
            return cls(data["observations"], data["actions"])
