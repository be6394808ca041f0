"""Point-to-point flight over a family of tasks: a new task drawn at every reset.

``PointToPointFamily`` wraps ``LuPointToPoint-v0`` (plain or incremental) so that every episode
flies a task drawn by the point-to-point suite's generator
(``lucontrol_env.tasks.point_to_point_suite.draw_task``: the five kinds in equal proportion, start
and end across the flyable envelope, time constants on either side of what the aircraft can
follow). It is the training distribution of a point-to-point agent: the suite's own tasks are
never drawn (``exclude``), so a suite score is a score on unseen tasks.

Seeding: ``reset(seed=s)`` seeds the task draw with ``s`` as well as the flight's own draws, so a
seeded reset gives the same task and start every time; ``reset()`` without a seed draws the next
task of the stream.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.tasks.point_to_point import build_point_to_point
from lucontrol_env.tasks.point_to_point_suite import KINDS, draw_task, point_to_point_tasks

__all__ = ["PointToPointFamily", "make_point_to_point_family"]


def _key(task: Mapping[str, float]) -> tuple[float, ...]:
    return tuple(float(task[k]) for k in sorted(task))


class PointToPointFamily(gym.Wrapper):
    """A ``LuPointToPoint-v0`` env that flies a new generator task at every reset.

    Args:
        env: A point-to-point env (``gym.make("LuPointToPoint-v0", ...)`` or its incremental
            id); its scenario arguments (control interval, randomisation, wind, ground, ...)
            hold for every task.
        kinds: Task kinds to draw, in turn at random (default all of ``KINDS``).
        exclude: Tasks (``LuPointToPoint-v0`` arguments) never flown; default the point-to-point
            suite's 20 tasks.

    ``info["task"]`` at reset gives the task drawn.
    """

    def __init__(
        self,
        env: gym.Env,
        kinds: Iterable[str] = KINDS,
        exclude: Iterable[Mapping[str, float]] | None = None,
    ) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, LuFlightEnv) or base.reference.name != "point-to-point":
            raise ValueError(
                "PointToPointFamily wraps a LuPointToPoint-v0 env (plain or incremental); "
                f"got {type(base).__name__} with reference {getattr(base, 'reference', None)!r}"
            )
        self.kinds = tuple(kinds)
        bad = [k for k in self.kinds if k not in KINDS]
        if not self.kinds or bad:
            raise ValueError(f"kinds must be some of {', '.join(KINDS)}; got {list(kinds)!r}")
        if exclude is None:
            exclude = [t["env_args"] for t in point_to_point_tasks()]
        self._excluded = {_key(t) for t in exclude}
        self._rng = np.random.default_rng()
        self.task: dict[str, float] | None = None

    def draw(self) -> dict[str, float]:
        """The next task of the stream (not one of ``exclude``)."""
        while True:
            kind = self.kinds[int(self._rng.integers(len(self.kinds)))]
            task = draw_task(self._rng, kind)
            if _key(task) not in self._excluded:
                return task

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Draw a task, rebuild the env's reference for it, and start the flight."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        task = self.draw()
        base = self.env.unwrapped
        assert isinstance(base, LuFlightEnv)
        args: dict[str, Any] = dict(task)
        reference = build_point_to_point(base.airframe, **args)
        base._setup(dataclasses.replace(base.config, reference=reference))
        self.task = task
        obs, info = self.env.reset(seed=seed, options=options)
        info["task"] = dict(task)
        return obs, info


def make_point_to_point_family(
    env_id: str = "LuPointToPoint-v0", kinds: Iterable[str] = KINDS, **kwargs: Any
) -> PointToPointFamily:
    """``PointToPointFamily(gym.make(env_id, **kwargs), kinds)``."""
    return PointToPointFamily(gym.make(env_id, **kwargs), kinds=kinds)
