"""PPO from RLlib (Ray's RL library, extra ``[distributed]``) on a LuControl env with remote env
runners.

RLlib's env runners are separate processes (Ray actors, possibly on other nodes) that build the
env themselves with ``gym.make_vec(config.env, ...)``. A plain id such as ``"LuClimb-v0"`` is
unknown there because nothing imported ``lucontrol_env`` in that process. Two forms work:

* the module-qualified id ``"lucontrol_env:LuClimb-v0"`` (Gymnasium imports the module first) -
  what ``ppo_config`` passes;
* the plain id after ``register_rllib_envs`` in the driver: it enters every LuControl id in
  Ray Tune's env registry, which the cluster shares with every runner (``ppo_config(...,
  register=True)`` does that and passes the plain id).

With ``native_vector=True`` each runner's ``num_envs_per_env_runner`` copies are LuControl's
batched vector env (``gym_env_vectorize_mode="vector_entry_point"``; one compiled step for all
copies) instead of Gymnasium's ``SyncVectorEnv`` of single envs::

    from baselines.rl.rllib_ppo import ppo_config

    algo = ppo_config("LuClimb-v0", num_env_runners=2).build_algo()
    for _ in range(100):
        result = algo.train()
    print(result["env_runners"]["episode_return_mean"])
"""

from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium as gym

# Importing any lucontrol_env module registers the ids, also in a runner process that unpickles
# this module's env creator.
from lucontrol_env.tasks.catalog import CLIMB_ID, ENV_IDS


def rllib_env_id(env_id: str) -> str:
    """``env_id`` in the form a remote env runner can make: ``lucontrol_env:<id>``.

    Raises:
        ValueError: ``env_id`` is not a LuControl id.
    """
    plain = env_id.split(":", 1)[1] if env_id.startswith("lucontrol_env:") else env_id
    if plain not in ENV_IDS:
        raise ValueError(f"unknown env {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    return f"lucontrol_env:{plain}"


def _make_env(env_id: str, env_config: Any) -> Any:
    """The env for RLlib's registry: one env, or with ``num_envs`` in ``env_config`` (RLlib's
    ``vector_entry_point`` mode) LuControl's batched vector env of that many copies."""
    kwargs = dict(env_config or {})
    num_envs = kwargs.pop("num_envs", None)
    if num_envs is None:
        return gym.make(env_id, **kwargs)
    return gym.make_vec(
        env_id, num_envs=int(num_envs), vectorization_mode="vector_entry_point", **kwargs
    )


def register_rllib_envs() -> list[str]:
    """Enter every LuControl id in Ray Tune's env registry so RLlib's remote runners can make the
    plain id (``config.environment("LuClimb-v0")``); call it in the driver before building the
    algorithm. Returns the ids registered."""
    from ray.tune.registry import register_env

    for env_id in ENV_IDS:
        register_env(env_id, partial(_make_env, env_id))
    return list(ENV_IDS)


def ppo_config(
    env_id: str = CLIMB_ID,
    *,
    num_env_runners: int = 2,
    num_envs_per_env_runner: int = 8,
    native_vector: bool = True,
    env_config: dict[str, Any] | None = None,
    train_batch_size: int = 4096,
    minibatch_size: int = 256,
    num_epochs: int = 10,
    lr: float = 3e-4,
    gamma: float = 0.995,
    seed: int | None = 0,
    register: bool = False,
    sample_timeout_s: float = 600.0,
) -> Any:
    """An RLlib ``PPOConfig`` for ``env_id`` with ``num_env_runners`` remote runners.

    With ``register`` the plain id is used after ``register_rllib_envs``; else the
    module-qualified id (``rllib_env_id``). The env gets ``env_config`` as keyword arguments (default ``{"control_dt_s": 0.1}``, the
    control interval the shipped agents learn at). Rewards and observations are the env's own
    (no incremental actions or normalisation: those are the SB3 stack's, see
    ``baselines.rl.train``).

    ``sample_timeout_s`` is how long the algorithm waits for a runner's first samples: RLlib's
    60 s default is shorter than compiling the flight model on a fresh install or after a source
    change (each runner process loads or compiles it before its first step).

    Raises:
        ValueError: ``env_id`` is not a LuControl id.
        ImportError: Ray RLlib is not installed.
    """
    try:
        from ray.rllib.algorithms.ppo import PPOConfig
    except ImportError:
        raise ImportError("RLlib needs Ray: pip install 'lucontrol[distributed]'") from None
    qualified = rllib_env_id(env_id)
    if register:
        register_rllib_envs()
    config = (
        PPOConfig()
        .environment(
            qualified.split(":", 1)[1] if register else qualified,
            env_config=env_config or {"control_dt_s": 0.1},
        )
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs_per_env_runner,
            gym_env_vectorize_mode="vector_entry_point" if native_vector else "sync",
            sample_timeout_s=sample_timeout_s,
        )
        .training(
            train_batch_size_per_learner=train_batch_size,
            minibatch_size=minibatch_size,
            num_epochs=num_epochs,
            lr=lr,
            gamma=gamma,
        )
    )
    if seed is not None:
        config = config.debugging(seed=seed)
    return config
