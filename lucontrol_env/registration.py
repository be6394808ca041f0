"""Registration of the environment ids with Gymnasium (versioned, as Gymnasium's own envs).

Every row of ``lucontrol_env.tasks.catalog.TASKS`` is registered with its single entry point
and its natively batched vector entry point, plus an incremental-action variant
``<Name>Incremental-v0`` (arguments ``increment_gain`` and the plain env's, see
``lucontrol_env.envs.wrappers``), the env the shipped agents were trained on.

Version history (every id of the catalog moves together):

* ``-v0``: the ids as they are. Airframe v1 (the F100 engine deck's thrust tables in
  place of the earlier Mattingly thrust lapse) changed the dynamics under these same ids; they
  stay ``-v0`` because the earlier aircraft was never released.
* From the first release on, a change of the dynamics (the airframe tables, whose SHA-256
  ``lucontrol_env.model.provenance.model_stamp`` records with every result) bumps the id.
"""

from __future__ import annotations

import gymnasium as gym

from lucontrol_env.tasks.catalog import ENV_IDS, TASKS, incremental_env_id

__all__ = ["ENV_IDS", "VECTOR_ENTRY_POINTS", "incremental_env_id", "register_envs"]

#: Task kind -> its natively batched entry point in ``lucontrol_env.envs.vector_env``.
_VECTOR_ENTRY = {
    "climb": "make_climb_vector_env",
    "point_to_point": "make_point_to_point_vector_env",
    "challenge": "make_challenge_vector_env",
}
#: The vector entry point of every registered id (``gym.register(vector_entry_point=...)``).
VECTOR_ENTRY_POINTS: dict[str, str] = {
    t.env_id: f"lucontrol_env.envs.vector_env:{_VECTOR_ENTRY[t.kind]}" for t in TASKS
}


def register_envs() -> None:
    """Register every id of the task table (idempotent)."""
    for task in TASKS:
        if task.env_id not in gym.registry:
            gym.register(
                id=task.env_id,
                entry_point=f"lucontrol_env.envs:{task.env_class}",
                kwargs=dict(task.kwargs),
                vector_entry_point=VECTOR_ENTRY_POINTS[task.env_id],
                # Gymnasium's passive checker keeps no data of a first reset that raised and then
                # fails every step with a TypeError; the envs pass gymnasium's check_env instead.
                disable_env_checker=True,
            )
        if task.incremental_id not in gym.registry:
            gym.register(
                id=task.incremental_id,
                entry_point="lucontrol_env.envs.wrappers:make_incremental_env",
                kwargs={"base_id": task.env_id},
                disable_env_checker=True,
            )
