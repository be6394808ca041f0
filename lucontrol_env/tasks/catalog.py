"""The one table of tasks: every environment id, what it flies, and what controllers need of it.

A row (``TaskSpec``) names the id, the environment class that builds the task, its keyword
arguments, and the variables the paper's controllers track on it (Sec. V: altitude and pitch on
the climb; Sec. VI: altitude, velocity and pitch on the Eq. 37 tasks). Registration, the command
line, the controllers and the benchmarks read this table; nothing else spells an id.

Ids carry a version (``-v0``; the history is in ``lucontrol_env.registration``): airframe v1
changed the dynamics under the unreleased ``-v0`` ids, and from the first release on a change of
the dynamics bumps every id.

The controlled variables are a property of the task, not of the observation's reference mask:
on the climb every reference entry is defined (the mask is all ones) while Lu's laws control
``h`` and ``theta`` only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: Variables Lu's laws control on the climb (Sec. V).
CLIMB_CONTROLLED: tuple[str, ...] = ("h", "theta")
#: Variables Lu's laws control on the Eq. 37 tasks (Sec. VI).
POINT_TO_POINT_CONTROLLED: tuple[str, ...] = ("h", "V", "theta")


@dataclass(frozen=True)
class TaskSpec:
    """One registered task.

    Attributes:
        env_id: Gymnasium id, ``<Name>-v<version>``.
        kind: ``"climb"``, ``"challenge"`` or ``"point_to_point"``.
        env_class: Name of the class in ``lucontrol_env.envs`` that builds it.
        kwargs: Keyword arguments of that class for this id.
        controlled: State symbols Lu's controllers track on it.
        challenge_task: The paper's Challenge task number (1-3), or ``None``.
    """

    env_id: str
    kind: str
    env_class: str
    controlled: tuple[str, ...]
    kwargs: dict[str, Any] = field(default_factory=dict)
    challenge_task: int | None = None

    @property
    def incremental_id(self) -> str:
        """The id of the incremental-action variant: ``LuClimb-v0`` -> ``LuClimbIncremental-v0``."""
        return incremental_env_id(self.env_id)


def _challenge(k: int) -> TaskSpec:
    return TaskSpec(
        f"LuChallenge{k}-v0", "challenge", "LuChallengeEnv", POINT_TO_POINT_CONTROLLED,
        {"task": k}, challenge_task=k,
    )  # fmt: skip


#: Every task, in the order people read them.
TASKS: tuple[TaskSpec, ...] = (
    TaskSpec("LuClimb-v0", "climb", "LuClimbEnv", CLIMB_CONTROLLED),
    TaskSpec("LuPointToPoint-v0", "point_to_point", "LuPointToPointEnv", POINT_TO_POINT_CONTROLLED),
    _challenge(1),
    _challenge(2),
    _challenge(3),
)
ENV_IDS: tuple[str, ...] = tuple(t.env_id for t in TASKS)
CLIMB_ID: str = TASKS[0].env_id
POINT_TO_POINT_ID: str = TASKS[1].env_id
#: Challenge task number -> its id.
CHALLENGE_IDS: dict[int, str] = {
    t.challenge_task: t.env_id for t in TASKS if t.challenge_task is not None
}


def incremental_env_id(env_id: str) -> str:
    """The id of ``env_id``'s incremental-action variant: ``LuClimb-v0`` -> ``LuClimbIncremental-v0``."""
    name, _, version = env_id.rpartition("-")
    return f"{name}Incremental-{version}"


_BY_ID: dict[str, TaskSpec] = {t.env_id: t for t in TASKS}
_BY_ID.update({t.incremental_id: t for t in TASKS})


def task_spec(env_id: str) -> TaskSpec:
    """The task of ``env_id`` (also of its incremental variant).

    Raises:
        ValueError: If ``env_id`` is not one of ours, with the ids allowed.
    """
    spec = _BY_ID.get(env_id) if isinstance(env_id, str) else None
    if spec is None:
        raise ValueError(f"unknown env {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    return spec


def challenge_env_id(task: int) -> str:
    """The id of the paper's Challenge task ``task`` (1-3)."""
    if task not in CHALLENGE_IDS:
        raise ValueError(f"Challenge task must be one of {sorted(CHALLENGE_IDS)}; got {task!r}")
    return CHALLENGE_IDS[task]
