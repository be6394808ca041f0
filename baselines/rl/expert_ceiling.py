"""A warm start's expert flown through the agents' action map: the flight a perfect clone flies.

The agents act through ``IncrementalAction``: each step moves the env action by at most ``gain``
of full scale, ``a_env = clip(a_prev + gain clip(a, -1, 1), -1, 1)``. Their warm start fits them
to the expert's labels ``a* = clip((u* - a_prev) / gain, -1, 1)`` (``baselines.rl.demonstrations``),
so a clone that matched every label would fly

    u = clip(a_prev + gain a*, -1, 1) = a_prev + clip(u* - a_prev, -gain, gain),

the expert's action ``u*`` with each move cut to ``gain``. ``ThroughActionMap`` flies that policy:
its flights are what a perfect clone of the expert makes on a task (the guides' "expert's
ceiling"; training after the clone may move an agent either way). It is a policy spec like any
other, e.g.

    lucontrol report point-to-point-agents baselines.rl.expert_ceiling:point_to_point_warm_expert \\
        --scripted --out <folder>
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from baselines.policy import BasePolicy
from baselines.rl.config import HYPERPARAMS_DIR
from baselines.rl.warm_start import WarmStartSpec
from baselines.rl.zoo import read_entry, split_entry
from lucontrol_env.envs.wrappers import (
    INCREMENT_GAIN,
    env_to_incremental_action,
    incremental_to_env_action,
)
from lucontrol_env.tasks.point_to_point_suite import POINT_TO_POINT_ENV_ID

#: The recipe whose expert ``point_to_point_warm_expert`` flies (the shipped point-to-point groups').
POINT_TO_POINT_RECIPE = HYPERPARAMS_DIR / "ppo_point_to_point_warm_speed_rounds6.yml"


class ThroughActionMap(BasePolicy):
    """``expert`` with each step's move of the env action cut to ``gain`` (the module docstring).

    Args:
        expert: A policy giving env actions (SB3's ``predict``).
        gain: The incremental action's gain, in (0, 2].
        control_dt_s: The interval it flies at (the agents' own; ``None``: the expert's).

    Raises:
        ValueError: A gain outside (0, 2].
    """

    def __init__(self, expert: Any, gain: float = INCREMENT_GAIN,
                 control_dt_s: float | None = None) -> None:  # fmt: skip
        if not (0.0 < float(gain) <= 2.0):
            raise ValueError(f"gain must be in (0, 2] (full scale per step); got {gain!r}")
        self.expert = expert
        self.gain = float(gain)
        self.control_dt_s = (
            getattr(expert, "control_dt_s", None) if control_dt_s is None else float(control_dt_s)
        )

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        u_star, _ = self.expert.predict(obs, episode_start=episode_start, deterministic=True)
        label = env_to_incremental_action(obs, u_star, self.gain)
        return incremental_to_env_action(obs, label, self.gain)


def recipe_expert_alone(recipe: str | Path, env_id: str) -> Any:
    """The expert of a recipe's ``warm_start``, built without the env as the warm start builds it
    (each move its own, at its own interval).

    Raises:
        ValueError: The entry has no ``warm_start``.
    """
    entry = read_entry(recipe, env_id)
    if not entry.get("warm_start"):
        raise ValueError(f"{recipe}: the {env_id} entry has no warm_start, so no expert")
    return WarmStartSpec.parse(entry["warm_start"]).build_expert(env_id)


def recipe_expert(recipe: str | Path, env_id: str) -> ThroughActionMap:
    """``recipe_expert_alone`` through the agents' action map, at the recipe's control interval.

    Raises:
        ValueError: The entry has no ``warm_start``.
    """
    dt = split_entry(read_entry(recipe, env_id)).env_kwargs.get("control_dt_s")
    return ThroughActionMap(recipe_expert_alone(recipe, env_id), INCREMENT_GAIN, dt)


def point_to_point_warm_expert() -> ThroughActionMap:
    """The shipped point-to-point groups' expert (``POINT_TO_POINT_RECIPE``'s ``nmpc``, s_h 5 ft,
    s_V 0.5 ft/s) through the agents' action map, at 0.1 s."""
    return recipe_expert(POINT_TO_POINT_RECIPE, POINT_TO_POINT_ENV_ID)


def point_to_point_warm_expert_unmapped() -> Any:
    """The same expert alone, each move its own (``nmpc`` flies at 0.1 s too)."""
    return recipe_expert_alone(POINT_TO_POINT_RECIPE, POINT_TO_POINT_ENV_ID)
