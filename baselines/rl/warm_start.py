"""A behaviour-cloning warm start of a PPO or SAC agent from a scripted expert's flights (DAgger).

Before PPO takes its first step, ``warm_start`` flies ``rounds`` labelled rollouts of the training
stack (``baselines.rl.demonstrations.fly_labelled``), round ``r`` with the expert flying each step
with probability ``beta_r = beta_decay^r`` and the policy being trained flying the rest, and
after each round fits the policy to every label so far (``baselines.rl.policy_fit``: the policy's
mean action to the labels and its value to the discounted returns; for SAC the actor, both
critics and, with ``log_std`` set, the actor's log standard deviation). VecNormalize's
statistics are first updated with every observation and return of the rollouts, as training
would update them, so PPO starts from the statistics the policy was fitted under. PPO then
trains on its own reward. With ``anchor_batches`` > 0 the labels stay in the objective: before
each PPO rollout (``DemonstrationAnchor``) the policy takes ``anchor_batches`` Adam steps on

    anchor_weight mean_{i in batch} |mu(o'_i) - a*_i|^2

over random batches of the labels, the observations normalised with the statistics of the
moment (a behaviour-cloning term beside PPO's, as in DAPG, Rajeswaran et al. 2018, whose weight
here does not decay). Without it PPO drifts from the cloned policy within the first 0.5 M steps
and its nominal flights get worse (``docs/guide/challenge_agents.md``).

Every transition of the rollouts also goes into SAC's replay buffer, raw as SAC stores its own
(the next observation at an episode's end is its last one; a time-limit end is marked as one), so
SAC's first updates sample the expert's flights, and its ``learning_starts`` can be 0 (SB3 flies
uniformly random actions before it). The anchor acts on the actor alone, before each of SAC's
rollouts (``train_freq`` vector steps) with its own Adam optimiser, so what weighs it against SAC's
actor updates is its step count and step size (``anchor_batches`` per rollout at
``learning_rate``, against ``gradient_steps`` at SAC's), not the scale of either loss.

The expert's env steps are not PPO's: the run's metadata records them apart (``warm_start`` in
``model.json``: rounds, env steps, wall time, the fit's errors), and ``warm_start_model.zip``
beside the model is the policy as the warm start left it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from baselines.registry import POLICIES, make_policy
from baselines.rl.demonstrations import Rollout, fly_labelled
from baselines.rl.policy_fit import (
    Labels,
    actor_parameters,
    check_policy,
    fill_replay_buffer,
    fit_policy,
    mean_action,
    normaliser,
    policy_units,
)
from lucontrol_env.envs.wrappers import INCREMENT_GAIN
from lucontrol_env.io import atomic_write_bytes, atomic_write_text, to_jsonable

#: The warm start's record and labels, and the policy it left, in the run directory.
WARM_START_FILE = "warm_start.json"
WARM_START_LABELS = "warm_start_labels.npz"
WARM_START_MODEL = "warm_start_model.zip"

#: Makes the demonstration env: ``(n_envs, seed) -> VecEnv`` (the training stack, not normalised).
VenvFactory = Callable[[int, int], Any]


@dataclass(frozen=True)
class WarmStartSpec:
    """What a hyperparameter file's ``warm_start`` entry sets (each key optional).

    Attributes:
        expert: The scripted policy cloned (a registered name; flown without the env, so it
            reads only the observation).
        expert_kwargs: Settings passed to the expert's factory (``make_nmpc(env_id, None,
            **expert_kwargs)`` for ``nmpc``); empty: the registered policy as it is.
        n_envs: Env copies per rollout.
        rounds: Labelled rollouts; the first is the expert's alone.
        beta_decay: ``beta_r = beta_decay^r``, the expert's share of round ``r``'s steps.
        epochs: Passes over all labels so far after each round.
        batch_size: Labels per gradient step.
        learning_rate: Adam's step size.
        value_weight: ``c_V``, the weight of the value term.
        anchor_batches: Behaviour-cloning batches before each PPO rollout (0: none).
        anchor_weight: The weight of that term.
        log_std: SAC only: the log standard deviation the actor is fitted to (``None``: left as
            initialised).
    """

    expert: str = "nmpc"
    expert_kwargs: dict[str, Any] = field(default_factory=dict)
    n_envs: int = 32
    rounds: int = 3
    beta_decay: float = 0.5
    epochs: int = 10
    batch_size: int = 1024
    learning_rate: float = 1e-3
    value_weight: float = 1.0
    anchor_batches: int = 0
    anchor_weight: float = 1.0
    log_std: float | None = None

    @classmethod
    def parse(cls, value: Any) -> WarmStartSpec:
        """A spec from the entry's mapping.

        Raises:
            ValueError: Not a mapping, an unknown key, or a value of the wrong type or range.
        """
        if not isinstance(value, dict):
            raise ValueError(f"warm_start must be a mapping of its settings; got {value!r}")
        known = {f.name: f.type for f in fields(cls)}
        unknown = sorted(set(value) - set(known))
        if unknown:
            raise ValueError(f"warm_start: unknown key(s) {unknown}; allowed: {sorted(known)}")
        spec = cls(**value)
        spec.check()
        return spec

    def check(self) -> None:
        """Raise ``ValueError`` naming the first setting out of range."""
        ints = {"n_envs": 1, "rounds": 1, "epochs": 1, "batch_size": 1, "anchor_batches": 0}
        for name, low in ints.items():
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise ValueError(f"warm_start.{name} must be an integer >= {low}; got {v!r}")
        for name, lo, hi in (("beta_decay", 0.0, 1.0), ("learning_rate", 0.0, 1.0),
                             ("value_weight", 0.0, 1e6), ("anchor_weight", 0.0, 1e6)):  # fmt: skip
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not (lo <= v <= hi) or not np.isfinite(v):
                raise ValueError(f"warm_start.{name} must be a number in [{lo}, {hi}]; got {v!r}")
        ls = self.log_std
        if ls is not None and (isinstance(ls, bool) or not isinstance(ls, (int, float))
                               or not (-20.0 <= ls <= 2.0)):  # fmt: skip
            raise ValueError(f"warm_start.log_std must be a number in [-20, 2] or null; got {ls!r}")
        if not isinstance(self.expert, str) or not self.expert:
            raise ValueError(f"warm_start.expert must be a policy name; got {self.expert!r}")
        kwargs = self.expert_kwargs
        if not isinstance(kwargs, dict) or not all(isinstance(k, str) for k in kwargs):
            raise ValueError(
                f"warm_start.expert_kwargs must be a mapping of setting names; got {kwargs!r}"
            )
        if kwargs and self.expert not in POLICIES:
            raise ValueError(
                f"warm_start.expert_kwargs need a registered expert ({', '.join(sorted(POLICIES))}); "
                f"got {self.expert!r}"
            )

    def build_expert(self, env_id: str) -> Any:
        """The expert for ``env_id``, built without the env (it reads only the observation).

        Raises:
            ValueError: ``expert_kwargs`` the expert's factory does not take.
        """
        if not self.expert_kwargs:
            return make_policy(self.expert, env_id)
        try:
            return POLICIES[self.expert](env_id, None, **self.expert_kwargs)
        except TypeError as exc:
            raise ValueError(
                f"warm_start.expert_kwargs {sorted(self.expert_kwargs)} are not settings of "
                f"{self.expert!r}: {exc}"
            ) from exc


def round_reset_seed(seed: int, r: int) -> int:
    """The reset seed of round ``r``'s first env copy in a run with ``seed`` (copy ``i`` resets
    with this ``+ i``, Gymnasium's convention): a 32-bit word of
    ``numpy.random.SeedSequence((seed, 20_000, r))``, so neither two rounds of a run nor two runs
    share a start (consecutive integers would: round ``r + 1``'s copy ``i`` would fly round
    ``r``'s copy ``i + 1``)."""
    return int(np.random.SeedSequence((int(seed), 20_000, int(r))).generate_state(1)[0])


def _update_statistics(vecnorm: Any, rollout: Rollout, gamma: float) -> None:
    """VecNormalize's running statistics updated as its ``step_wait`` would have updated them
    over the rollout: the observations, and the discounted running return of the rewards."""
    if vecnorm is None:
        return
    obs = rollout.observations
    running = np.zeros(obs.shape[1])
    for t in range(obs.shape[0]):
        if vecnorm.norm_obs:
            vecnorm.obs_rms.update(obs[t].astype(np.float64))
        running = running * gamma + rollout.rewards[t]
        if vecnorm.norm_reward:
            vecnorm.ret_rms.update(running)
        running[rollout.dones[t] > 0.5] = 0.0


class DemonstrationAnchor(BaseCallback):
    """The behaviour-cloning term kept beside PPO's (the module docstring): before each rollout,
    ``batches`` Adam steps on ``weight`` times the mean squared error of the policy's mean
    action to the expert's labels, over random batches of ``batch_size`` labels.

    Args:
        labels: The warm start's labels.
        batches: Steps per rollout.
        batch_size: Labels per step.
        learning_rate: Adam's step size.
        weight: The term's weight.
        seed: The batches' draw.
    """

    def __init__(self, labels: Labels, batches: int, batch_size: int, learning_rate: float,
                 weight: float, seed: int) -> None:  # fmt: skip
        super().__init__()
        self.labels = labels
        self.batches = int(batches)
        self.batch_size = int(batch_size)
        self.learning_rate = float(learning_rate)
        self.weight = float(weight)
        self.rng = np.random.default_rng(seed)
        self._optimiser: Any = None
        self.last_mse = float("nan")

    def _on_training_start(self) -> None:
        import torch

        params = actor_parameters(self.model.policy)
        self._optimiser = torch.optim.Adam(params, lr=self.learning_rate)

    def _on_rollout_start(self) -> None:
        import torch

        if self.batches <= 0 or self._optimiser is None:
            return
        policy: Any = self.model.policy
        norm = normaliser(self.model.get_vec_normalize_env())
        total = 0.0
        for _ in range(self.batches):
            idx = self.rng.integers(0, len(self.labels.actions), self.batch_size)
            obs = torch.as_tensor(norm(self.labels.observations[idx]), device=policy.device)
            target = torch.as_tensor(
                policy_units(policy, self.labels.actions[idx]), device=policy.device
            )
            mse = ((mean_action(policy, obs) - target) ** 2).mean()
            self._optimiser.zero_grad()
            (self.weight * mse).backward()
            self._optimiser.step()
            total += mse.item()
        self.last_mse = total / self.batches
        self.logger.record("warm_start/anchor_action_mse", self.last_mse)

    def _on_step(self) -> bool:
        return True


def warm_start(
    model: Any,
    make_venv: VenvFactory,
    env_id: str,
    spec: WarmStartSpec,
    seed: int,
    *,
    gain: float = INCREMENT_GAIN,
    log: Callable[[str], None] | None = print,
) -> tuple[dict[str, Any], Labels]:
    """Fit ``model``'s policy (and its VecNormalize statistics) to ``spec.expert``'s labels
    (the module docstring); the summary for the run's metadata, and the labels.

    Args:
        model: A PPO or SAC model, its env normalised or not (SAC's replay buffer gets every
            transition flown).
        make_venv: Builds the demonstration env ``(n_envs, seed)``.
        env_id: The env id (the expert is built for it).
        spec: The warm start's settings.
        seed: The run's seed (round ``r``'s copies reset from ``round_reset_seed(seed, r)``;
            the expert-or-learner draws from ``seed + 20,000``).
        gain: The agent's incremental action gain.
        log: Where each round's line goes (``None``: nowhere).

    Raises:
        ValueError: A model that is neither an actor-critic with a Gaussian policy (PPO, A2C)
            nor SAC.
    """
    check_policy(model)
    t0 = time.perf_counter()
    vecnorm = model.get_vec_normalize_env()
    gamma = float(getattr(model, "gamma", 0.99))
    expert = spec.build_expert(env_id)
    norm = normaliser(vecnorm)
    rng = np.random.default_rng(seed + 20_000)

    def learner(obs: np.ndarray) -> np.ndarray:
        action, _ = model.policy.predict(norm(obs), deterministic=True)
        return np.asarray(action, dtype=np.float32)

    rollouts: list[Rollout] = []
    rounds: list[dict[str, Any]] = []
    for r in range(spec.rounds):
        beta = float(spec.beta_decay**r)
        reset_seed = round_reset_seed(seed, r)
        venv = make_venv(spec.n_envs, reset_seed)
        try:
            rollout = fly_labelled(venv, expert, None if r == 0 else learner, beta, rng, gain=gain)
        finally:
            venv.close()
        _update_statistics(vecnorm, rollout, gamma)
        rollouts.append(rollout)
        errors = fit_policy(model.policy, rollouts, vecnorm, gamma, spec, rng)
        e_max = rollout.episode_e_max_ft
        row = {
            "round": r,
            "reset_seed": reset_seed,
            "beta": round(beta, 6),
            "env_steps": rollout.n_steps,
            "expert_share": round(float(rollout.expert_steps.mean()), 4),
            "episodes": len(e_max),
            "median_E_max_ft": round(float(np.median(e_max)), 2) if e_max else None,
            **errors,
            "elapsed_s": round(time.perf_counter() - t0, 1),
        }
        rounds.append(row)
        if log is not None:
            log(
                f"warm start round {r}: beta {beta:.3f}, {row['env_steps']} steps, median E_max "
                f"{row['median_E_max_ft']} ft, action MSE {errors['action_mse']:.4f}, value MSE "
                f"{errors['value_mse']:.4f} ({row['elapsed_s']} s)"
            )
    buffered = fill_replay_buffer(model, rollouts)
    record = {
        **asdict(spec),
        **({"replay_buffer_transitions": buffered} if hasattr(model, "replay_buffer") else {}),
        "labels": int(sum(r.n_steps for r in rollouts)),
        "env_steps": int(sum(r.n_steps for r in rollouts)),
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "rounds": rounds,
    }
    return record, Labels.of(rollouts)


def start_from_expert(
    model: Any,
    make_venv: VenvFactory,
    env_id: str,
    spec: WarmStartSpec,
    seed: int,
    run_dir: Path,
    log: Callable[[str], None] | None = print,
) -> dict[str, Any]:
    """``warm_start`` for a training run: its record in ``run_dir/warm_start.json`` and its
    labels in ``run_dir/warm_start_labels.npz`` (which a resumed run's anchor reads back)."""
    record, labels = warm_start(model, make_venv, env_id, spec, seed, gain=INCREMENT_GAIN, log=log)
    atomic_write_bytes(run_dir / WARM_START_LABELS, labels.npz_bytes())
    atomic_write_text(run_dir / WARM_START_FILE, json.dumps(to_jsonable(record), indent=2))
    return record


def read_record(run_dir: Path) -> dict[str, Any] | None:
    """The run's warm-start record, or ``None`` if it had none."""
    path = run_dir / WARM_START_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def anchor_for(
    settings: dict[str, Any] | None, run_dir: Path, seed: int
) -> DemonstrationAnchor | None:
    """The behaviour-cloning term beside PPO's when the entry's ``warm_start`` settings ask for
    one (``anchor_batches`` > 0), on the labels the run's warm start saved.

    Raises:
        FileNotFoundError: The labels are missing.
    """
    if settings is None:
        return None
    spec = WarmStartSpec.parse(settings)
    if spec.anchor_batches == 0:
        return None
    path = run_dir / WARM_START_LABELS
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: the anchor term needs the warm start's labels")
    return DemonstrationAnchor(
        Labels.load(path), spec.anchor_batches, spec.batch_size, spec.learning_rate,
        spec.anchor_weight, seed + 30_000,
    )  # fmt: skip
