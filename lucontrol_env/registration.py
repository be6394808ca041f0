"""Registration of the environment ids with Gymnasium (versioned, as Gymnasium's own envs)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS: tuple[str, ...] = (
    "LuClimb-v0",
    "LuPointToPoint-v0",
    "LuChallenge1-v0",
    "LuChallenge2-v0",
    "LuChallenge3-v0",
)


def register_envs() -> None:
    """Register every id (idempotent). Version history: v0 - first release.

    Every id has an incremental-action variant ``<Name>Incremental-v0``
    (:func:`incremental_env_id`; arguments ``increment_gain`` and the plain env's, see
    :mod:`lucontrol_env.envs.wrappers`), the env the shipped agents were trained on.
    """
    # id -> (single entry point, its kwargs, natively batched entry point)
    specs = {
        "LuClimb-v0": ("LuClimbEnv", {}, "make_climb_vector_env"),
        "LuPointToPoint-v0": ("LuPointToPointEnv", {}, "make_point_to_point_vector_env"),
        "LuChallenge1-v0": ("LuChallengeEnv", {"task": 1}, "make_challenge_vector_env"),
        "LuChallenge2-v0": ("LuChallengeEnv", {"task": 2}, "make_challenge_vector_env"),
        "LuChallenge3-v0": ("LuChallengeEnv", {"task": 3}, "make_challenge_vector_env"),
    }
    for env_id, (entry, kwargs, vector) in specs.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"lucontrol_env.envs:{entry}",
                kwargs=kwargs,
                vector_entry_point=f"lucontrol_env.vector:{vector}",
                # Gymnasium's passive checker keeps no data of a first reset that raised and then
                # fails every step with a TypeError; the envs pass gymnasium's check_env instead.
                disable_env_checker=True,
            )
        incremental_id = incremental_env_id(env_id)
        if incremental_id not in gym.registry:
            gym.register(
                id=incremental_id,
                entry_point="lucontrol_env.envs.wrappers:make_incremental_env",
                kwargs={"base_id": env_id},
                disable_env_checker=True,
            )


def incremental_env_id(env_id: str) -> str:
    """The id of ``env_id``'s incremental-action variant: ``LuClimb-v0`` -> ``LuClimbIncremental-v0``."""
    name, _, version = env_id.rpartition("-")
    return f"{name}Incremental-{version}"
